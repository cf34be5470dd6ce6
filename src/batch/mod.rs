//! `shellcrush batch`: parameter sweeps (docs/batch.md). A sweep file names a base config and the
//! parameters to vary; every run is resolved and checked before any starts, then runs as a child
//! process of this program in OUT/runs/<id>, at most --jobs at a time. A run that fails or is killed is
//! reported and taken up again by the next call (an oedometer or a deposit from its checkpoint); finished runs are
//! never redone. OUT/summary.csv and overlay figures compare the runs; `--emit slurm` writes a job array
//! doing the same on a cluster.

pub mod parameter;
pub mod plan;
pub mod runner;
pub mod slurm;
pub mod stage;
pub mod state;
pub mod summary;
pub mod sweep;

use crate::io::status::{ProgressMode, progress_mode};
use clap::Args;
use plan::Plan;
use runner::Runner;
use state::{BatchState, RunState, Status};
use std::path::PathBuf;
use sweep::SweepFile;

/// `shellcrush batch` arguments.
#[derive(Args, Debug)]
pub struct BatchArgs {
    /// Sweep file (TOML; see docs/batch.md).
    pub sweep: PathBuf,
    /// Runs at a time (default: cores / threads_per_run); with --emit slurm, the array's throttle
    /// (default: every run at once).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output directory (default: out/<sweep stem> in the sweep file's directory).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write job scripts instead of running: `slurm` writes OUT/batch.slurm (a job array, one task per
    /// run) and OUT/summarize.slurm.
    #[arg(long, value_enum)]
    pub emit: Option<Emit>,
    /// Run only the run of this index (0-based, the order of summary.csv), without writing the summary:
    /// what a Slurm array task does.
    #[arg(long, conflicts_with_all = ["emit", "summarize"])]
    pub run_index: Option<usize>,
    /// Run nothing: rewrite OUT/batch.json, OUT/summary.csv and the overlays from the runs' states.
    #[arg(long, conflicts_with = "emit")]
    pub summarize: bool,
}

/// Job scripts `--emit` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Emit {
    /// A Slurm job array.
    Slurm,
}

/// Runs `shellcrush batch`.
pub fn main(args: &BatchArgs) -> Result<(), String> {
    let file = SweepFile::read(&args.sweep)?;
    let plan = Plan::of_file(&args.sweep, &file, args.out.as_deref())?;
    let n = plan.runs.len();
    if args.jobs == Some(0) {
        return Err("--jobs 0: give 1 or more".into());
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this program: {e}"))?;
    let quiet = progress_mode() == ProgressMode::Quiet;
    if args.emit == Some(Emit::Slurm) {
        let [array, summary] = slurm::emit(&plan, &file.slurm, &exe, args.jobs.unwrap_or(n))?;
        println!(
            "batch: {n} runs as a Slurm job array in {}; submit with\n  jid=$(sbatch --parsable {}) && sbatch --dependency=afterany:$jid {}",
            array.display(),
            array.display(),
            summary.display()
        );
        return Ok(());
    }
    let selection: Vec<usize> = match args.run_index {
        Some(i) if i >= n => {
            return Err(format!(
                "--run-index {i}: {} has {n} runs (indices 0 to {})",
                plan.origin,
                n - 1
            ));
        }
        Some(i) => vec![i],
        None => (0..n).collect(),
    };
    let mut states: Vec<RunState> = plan
        .runs
        .iter()
        .map(|r| RunState::load(r, &plan))
        .collect::<Result<_, _>>()?;
    if !args.summarize {
        // Every selected run checked against its directory before any starts.
        for &i in &selection {
            plan.runs[i].prepare(&plan.origin)?;
            states[i].recover(&plan.runs[i])?;
        }
        let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
        let jobs = args.jobs.unwrap_or((cores / plan.threads_per_run).max(1));
        // Each job is a process on this machine.
        crate::machine::check_thread_count("--jobs", jobs)?;
        let runner = Runner {
            plan: &plan,
            exe,
            quiet,
            write_batch: args.run_index.is_none(),
        };
        runner.run(&mut states, &selection, jobs)?;
    }
    if args.run_index.is_none() {
        warn_foreign_runs(&plan);
        BatchState::write(&plan, &states)?;
        let files = summary::write(&plan, &states)?;
        if !quiet {
            println!(
                "batch: summary and {} figure file(s) in {}",
                files.len() - 1,
                plan.out.display()
            );
        }
    }
    let unfinished: Vec<String> = selection
        .iter()
        .filter(|&&i| states[i].status != Status::Done)
        .map(|&i| format!("{} ({})", plan.runs[i].id, states[i].last_exit()))
        .collect();
    if unfinished.is_empty() {
        return Ok(());
    }
    Err(format!(
        "{} of {} runs did not finish: {}; logs in {}/runs/<run>/stderr.log; the same command again takes them up (an oedometer or a deposit from its checkpoint)",
        unfinished.len(),
        selection.len(),
        unfinished.join(", "),
        plan.out.display()
    ))
}

/// Says which directories of OUT/runs no run of the sweep uses (left by an earlier version of the
/// sweep): they are not in the summary.
fn warn_foreign_runs(plan: &Plan) {
    let Ok(entries) = std::fs::read_dir(plan.out.join("runs")) else {
        return;
    };
    let mut foreign: Vec<String> = entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|name| plan.runs.iter().all(|r| &r.id != name))
        .collect();
    if !foreign.is_empty() {
        foreign.sort();
        eprintln!(
            "warning: {}/runs holds directories of no run of this sweep (an earlier version of it?), left out of the summary: {}",
            plan.out.display(),
            foreign.join(", ")
        );
    }
}
