//! `shellcrush bench --state RUN_DIR`: the cost of a real run's state, and `--project RUN_DIR`: the
//! wall time of a whole run from the costs of its states.
//!
//! Synthetic scenes (all links intact, or all broken, at rest) miss what a run's dense, half-broken,
//! rattling states cost. A state bench resumes an oedometer run directory from its checkpoint, in a
//! scratch copy (the run directory is only read), and takes a number of steps of the run's own
//! programme (the plate driven as the run drove it), as `oedometer --resume` would; it reports the
//! same record as a scene. A packed run directory (its sample as `deposit/sample.json.zst`) is read as
//! it is.

use super::projection::Projection;
use super::{BenchRecord, BenchReport, Machine, Repeat, over_threads, pool_of};
use crate::io::{OedometerRow, Sample};
use crate::protocols::RunError;
use crate::protocols::oedometer::{self, CHECKPOINT_FILE, read_series};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What `bench --state` runs.
#[derive(Clone, Debug)]
pub struct StateBenchOptions {
    /// Run directories (each with its checkpoint, oedometer.csv and the sample it started from).
    pub runs: Vec<PathBuf>,
    /// The sample the runs started from (default: RUN/deposit/sample.json, or its .zst).
    pub sample: Option<PathBuf>,
    /// Thread counts.
    pub threads: Vec<usize>,
    /// Steps per repeat.
    pub steps: u64,
    /// Repeats (each resumes the checkpoint again); the median is reported.
    pub repeats: usize,
    /// A run whose whole wall time is projected from the states' costs (see [`Projection`]).
    pub project: Option<PathBuf>,
}

/// The state a record of `bench --state` resumed.
#[derive(Clone, Debug, Serialize)]
pub struct StateOf {
    /// The run directory.
    pub run_dir: String,
    /// The checkpoint's step.
    pub step: u64,
    /// Axial strain of the last row of oedometer.csv at or before that step.
    pub strain: f64,
    /// Breakage ratio of that row.
    pub breakage_ratio: f64,
    /// Top stress of that row, Pa.
    pub stress_top_pa: f64,
    /// Kinetic energy of that row, J.
    pub kinetic_energy_j: f64,
}

/// Times every run state of `opts` on each thread count, printing each record as it comes.
pub fn run_states(opts: &StateBenchOptions) -> Result<BenchReport, RunError> {
    let machine = Machine::here();
    println!(
        "bench: {} ({} cores); run states resumed for {} steps, median of {} repeats; times are wall-clock",
        machine.cpu, machine.cores, opts.steps, opts.repeats
    );
    let mut records = Vec::new();
    for run in &opts.runs {
        let scratch = Scratch::new()?;
        let sample = read_sample(run, opts.sample.as_deref(), &scratch.0)?;
        let cfg = oedometer::checkpoint_config(run)?;
        records.extend(over_threads(&opts.threads, |threads| {
            let repeats = (0..opts.repeats.max(1))
                .map(|_| -> Result<(Repeat, oedometer::ResumedSteps), RunError> {
                    scratch.copy_run(run)?;
                    let done = pool_of(threads)?.install(|| {
                        oedometer::resume_steps(&cfg, &sample, &scratch.run(), opts.steps)
                    })?;
                    Ok((Repeat::of(&done.counters, done.wall_time_s), done))
                })
                .collect::<Result<Vec<_>, _>>()?;
            let steps = repeats[0].1.counters.steps;
            if steps == 0 {
                return Err(RunError::input(
                    run,
                    "the run is finished (its programme has no step left): bench a state it packed before its end",
                ));
            }
            let from_step = repeats[0].1.from_step;
            let (timed, mut engines): (Vec<Repeat>, Vec<_>) = repeats.into_iter().unzip();
            let engine = engines.pop().expect("at least one repeat").engine;
            let mut r = BenchRecord::of(&engine, threads, steps, timed);
            r.scene = run.display().to_string();
            r.state = Some(state_of(run, from_step, &scratch.run())?);
            Ok(r)
        })?);
    }
    let projection = match &opts.project {
        Some(run) => {
            let p = Projection::of(run, &records)?;
            for line in p.lines() {
                println!("{line}");
            }
            Some(p)
        }
        None => None,
    };
    Ok(BenchReport {
        machine: Machine::here(),
        records,
        projection,
    })
}

/// The strain, breakage ratio, stress and kinetic energy of the run at `step`, from the last row of
/// the (scratch copy's) oedometer.csv at or before it.
fn state_of(run: &Path, step: u64, scratch_run: &Path) -> Result<StateOf, RunError> {
    let rows = read_series(&scratch_run.join("oedometer.csv"))?;
    let row: &OedometerRow = rows
        .iter()
        .rev()
        .find(|r| r.step <= step as f64)
        .ok_or_else(|| {
            RunError::input(
                run.join("oedometer.csv"),
                "no row at or before the checkpoint's step",
            )
        })?;
    Ok(StateOf {
        run_dir: run.display().to_string(),
        step,
        strain: row.strain_axial,
        breakage_ratio: row.breakage_ratio,
        stress_top_pa: row.stress_top_pa,
        kinetic_energy_j: row.kinetic_energy_j,
    })
}

/// The sample a run started from: `given`, or the run's deposit (plain or zstd-compressed, then
/// decompressed into `scratch`).
fn read_sample(run: &Path, given: Option<&Path>, scratch: &Path) -> Result<Sample, RunError> {
    let read = |p: &Path| Sample::read(p).map_err(RunError::Config);
    if let Some(p) = given {
        return read(p);
    }
    let plain = run.join("deposit").join("sample.json");
    if plain.exists() {
        return read(&plain);
    }
    let packed = run.join("deposit").join("sample.json.zst");
    if !packed.exists() {
        return Err(RunError::input(
            &plain,
            "no sample (nor sample.json.zst beside it): give the sample the run started from with --sample",
        ));
    }
    let bytes = std::fs::read(&packed).map_err(|e| RunError::input(&packed, e.to_string()))?;
    let text = zstd::decode_all(bytes.as_slice())
        .map_err(|e| RunError::input(&packed, format!("not a zstd file ({e})")))?;
    let unpacked = scratch.join("sample.json");
    std::fs::write(&unpacked, text).map_err(|e| RunError::input(&unpacked, e.to_string()))?;
    read(&unpacked)
}

/// A scratch directory, removed when dropped, holding a copy of the files a resume reads and writes.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Result<Self, RunError> {
        use std::sync::atomic::{AtomicU32, Ordering};
        static NEXT: AtomicU32 = AtomicU32::new(0);
        let dir = std::env::temp_dir().join(format!(
            "shellcrush-bench-{}-{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(dir.join("run")).map_err(|e| {
            RunError::input(&dir, format!("cannot create a scratch directory: {e}"))
        })?;
        Ok(Self(dir))
    }

    fn run(&self) -> PathBuf {
        self.0.join("run")
    }

    /// Replaces the scratch run by the files of `run` that a resume needs (checkpoint, CSV, cost).
    fn copy_run(&self, run: &Path) -> Result<(), RunError> {
        let to = self.run();
        let _ = std::fs::remove_dir_all(&to);
        std::fs::create_dir_all(&to).map_err(|e| RunError::input(&to, e.to_string()))?;
        let json_checkpoint = CHECKPOINT_FILE.replace(".cbor.zst", ".json");
        for name in [
            CHECKPOINT_FILE,
            &json_checkpoint,
            "oedometer.csv",
            "cost.json",
        ] {
            let from = run.join(name);
            if from.exists() {
                std::fs::copy(&from, to.join(name))
                    .map_err(|e| RunError::input(&from, e.to_string()))?;
            }
        }
        Ok(())
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
