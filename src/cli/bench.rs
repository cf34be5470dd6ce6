//! `shellcrush bench`: the median time per step of reproducible scenes, or of real runs' states, on
//! several thread counts.

use crate::bench;
use crate::config::flags;
use std::path::PathBuf;

/// `shellcrush bench` arguments.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Scenes.
    #[arg(long, value_delimiter = ',', default_values = ["urc", "tubes-200", "tubes-2000"])]
    scenes: Vec<bench::SceneKind>,
    /// Link states.
    #[arg(long, value_delimiter = ',', default_values = ["intact", "broken"])]
    bonds: Vec<bench::Bonds>,
    /// Thread counts to time (default: 1 and all cores).
    #[arg(long, value_delimiter = ',')]
    thread_counts: Vec<usize>,
    /// Steps per timed repeat (default: per scene, about a second of one core; 1,500 for a state).
    #[arg(long, value_parser = flags::count::<u64>)]
    steps: Option<u64>,
    /// Timed repeats (the median is reported; default 3 for scenes, 1 for states).
    #[arg(long, value_parser = flags::count::<usize>)]
    repeats: Option<usize>,
    /// Times a real oedometer run's state instead of the scenes: resumes the run directory
    /// (unpacked, or packed with its sample as deposit/sample.json.zst) from its checkpoint in a
    /// scratch copy and takes --steps steps of its programme. Repeat the flag for several states.
    #[arg(long = "state", value_name = "RUN_DIR")]
    states: Vec<PathBuf>,
    /// The sample the --state runs started from (default: RUN_DIR/deposit/sample.json[.zst]).
    #[arg(long, requires = "states")]
    sample: Option<PathBuf>,
    /// Projects the whole wall time of this oedometer run directory (deposit included, as
    /// recorded) from the --state costs and the steps its oedometer.csv took in each phase.
    #[arg(long, value_name = "RUN_DIR", requires = "states")]
    project: Option<PathBuf>,
    /// Untimed steps before the timing.
    #[arg(long, default_value_t = 200)]
    warmup: u64,
    /// Cache of the deposited samples.
    #[arg(long, default_value = "target/bench-cache")]
    cache: PathBuf,
    /// Also write the report as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
}

/// Times the scenes (or the --state runs) and prints one line per measurement; writes the report to
/// --json if given.
pub fn run(args: BenchArgs) -> Result<(), String> {
    let BenchArgs {
        scenes,
        bonds,
        thread_counts,
        steps,
        repeats,
        states,
        sample,
        project,
        warmup,
        cache,
        json,
    } = args;
    let threads = if thread_counts.is_empty() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let mut t = vec![1, cores];
        t.dedup();
        t
    } else {
        thread_counts
    };
    if threads.contains(&0) {
        return Err("--thread-counts: a thread count must be >= 1".into());
    }
    for &n in &threads {
        crate::machine::check_thread_count("--thread-counts", n)?;
    }
    let report = if states.is_empty() {
        bench::run(&bench::BenchOptions {
            scenes,
            bonds,
            threads,
            steps,
            repeats: repeats.unwrap_or(3),
            warmup,
            cache,
        })
    } else {
        bench::run_states(&bench::StateBenchOptions {
            runs: states,
            sample,
            threads,
            steps: steps.unwrap_or(1500),
            repeats: repeats.unwrap_or(1),
            project,
        })
    }
    .map_err(|e| e.to_string())?;
    if let Some(path) = json {
        crate::io::write_json_atomic(&path, &report).map_err(|e| e.to_string())?;
    }
    Ok(())
}
