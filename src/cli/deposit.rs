//! `shellcrush deposit`: sample preparation, tubes falling under gravity into a cylindrical cell.

use super::common::{SplitArgs, in_config, recorded, run_error};
use crate::config::load;
use crate::io::check_run_dir;
use crate::io::run_record::RunClock;
use crate::protocols::deposit::checkpoint::SETTLE_CHECKPOINT_FILE;
use crate::protocols::{RunEnd, RunOptions, deposit};
use std::path::{Path, PathBuf};

/// `shellcrush deposit` arguments.
#[derive(clap::Args, Debug)]
pub struct DepositArgs {
    /// TOML config; built-in defaults (2,000 tubes in the paper's 35 cm cell) when omitted.
    config: Option<PathBuf>,
    /// Output directory for sample.json and summary.json.
    #[arg(long, default_value = "out/deposit")]
    out: PathBuf,
    #[command(flatten)]
    split: SplitArgs,
}

/// Makes the sample in OUT (or stops it there, checkpointed), records it in OUT/run.json and prints
/// its summary.
pub fn run(args: DepositArgs, progress: bool, clock: &RunClock) -> Result<(), String> {
    let DepositArgs { config, out, split } = args;
    let opts = split.options(std::time::Instant::now(), progress)?;
    let cfg: deposit::DepositConfig = load(config.as_deref()).map_err(|e| e.to_string())?;
    cfg.validate().map_err(|e| in_config(&config, e))?;
    check_run_dir(&out, "deposit")?;
    let opts = RunOptions {
        resume: settling_resumes(&out, opts.resume),
        ..opts
    };
    let r = deposit::run_with(&cfg, Some(&out), &opts).map_err(|e| run_error(&config, e));
    let steps = r.as_ref().map(deposit_steps).map_err(String::clone);
    recorded(clock, &out, "deposit", &cfg, steps)?;
    let (_, s) = match r? {
        RunEnd::Finished(done) => done,
        RunEnd::Stopped { .. } => {
            deposit_stopped("deposit", &out);
            return Ok(());
        }
    };
    if let Some((_, name)) = crate::interrupt::caught() {
        eprintln!("deposit: {name} came as the deposit ended: its sample is written");
    }
    print_summary(&s, &out);
    Ok(())
}

/// Prints a finished deposit's summary.
fn print_summary(s: &deposit::DepositSummary, out: &std::path::Path) {
    println!(
        "deposit ({:?}): {} tubes, height {:.4} m, n = {:.0} /m3, e = {:.4}, e* = {:.4}, coordination {:.2}, mean |cos alpha| {:.3}",
        s.engine,
        s.n_tubes,
        s.height_m,
        s.number_density_per_m3,
        s.packing.void_ratio,
        s.packing.modified_void_ratio,
        s.packing.coordination,
        s.orientation.mean_abs_cos
    );
    println!(
        "  DEM {:.4} s in {} steps (dt {:.3e} s), KE ratio {:.2e}, unbalanced force ratio {:.2e}, {:.1} s wall",
        s.dem_time_s,
        s.dem_steps,
        s.dt_s,
        s.kinetic_energy_ratio,
        s.unbalanced_force_ratio,
        s.wall_time_s
    );
    if let Some(r) = &s.rapier {
        println!(
            "  rapier: {:.3} s in {} steps, {}",
            r.time_s,
            r.steps,
            if r.settled {
                "came to rest"
            } else {
                "not at rest at deposit.rapier_max_time: the DEM relaxation went on from there"
            }
        );
    }
    println!("  outputs: {}", out.display());
}

/// Says that a deposit stopped, with its checkpoint in `dir` (or during its Rapier fall, which keeps
/// none), and ends the process with 128 + the signal's number if a signal stopped it (as a shell
/// reports a killed command), else returns.
pub fn deposit_stopped(command: &str, dir: &Path) {
    let signal = crate::interrupt::caught();
    let why = match signal {
        Some((_, name)) => format!("by {name}"),
        None => "on request".to_string(),
    };
    if dir.join(SETTLE_CHECKPOINT_FILE).exists() {
        eprintln!(
            "{command}: the deposit stopped {why} after writing its checkpoint in {}; --resume continues",
            dir.display()
        );
    } else {
        // Only the clock stops a fall on request: a limit shorter than the fall would never let it end.
        let limit = if signal.is_none() {
            " (give --stop-after-minutes more than the fall takes: about 14 min for the 2,000 built-in tubes on 2 cores)"
        } else {
            ""
        };
        eprintln!(
            "{command}: the deposit stopped {why} during its Rapier fall, which keeps no checkpoint: the same command (with or without --resume) makes the fall again{limit}"
        );
    }
    if let Some((number, _)) = signal {
        std::process::exit(128 + number);
    }
}

/// Whether `--resume` (`resume`) continues the settling in `dir`: not one stopped during its Rapier
/// fall (its run.json written, neither a checkpoint nor a sample), which is made again from its start.
pub fn settling_resumes(dir: &Path, resume: bool) -> bool {
    let fall_stopped = dir.join("run.json").exists()
        && !dir.join(SETTLE_CHECKPOINT_FILE).exists()
        && !dir.join("sample.json").exists();
    if resume && fall_stopped {
        eprintln!(
            "{}: no checkpoint (the settling stopped during its Rapier fall, which keeps none): making it from its start",
            dir.display()
        );
    }
    resume && !fall_stopped
}

/// The DEM steps a deposit took in total, finished or stopped (for its run.json).
pub fn deposit_steps<T>(end: &RunEnd<(T, deposit::DepositSummary)>) -> Option<u64> {
    Some(match end {
        RunEnd::Finished((_, s)) => s.dem_steps,
        RunEnd::Stopped { steps } => *steps,
    })
}
