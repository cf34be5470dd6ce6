//! What several commands share: the options splitting a long run over invocations, the config file
//! named in errors, the run.json record, the figures, and the single-shell tests' summary.

use crate::config::flags;
use crate::io::run_record::RunClock;
use crate::protocols::RunOptions;
use crate::protocols::single_shell::TestSummary;
use serde::Serialize;

/// How a long run is split over invocations: the options `deposit` and `oedometer` share.
#[derive(clap::Args, Debug)]
pub struct SplitArgs {
    /// Continue from OUT's checkpoint (same config; for the oedometer, the same sample).
    #[arg(long)]
    resume: bool,
    /// Stop after this many steps in total, writing a checkpoint (the deposit counts its DEM steps,
    /// the oedometer those of the compression; to split a run and resume it later).
    #[arg(long, value_parser = flags::count::<u64>)]
    stop_after_steps: Option<u64>,
    /// Stop after this many minutes of wall time in this invocation (counted from its start; the
    /// oedometer's built-in deposit stops too), writing a checkpoint: for a batch scheduler's time
    /// limit or a laptop about to be closed (the outputs do not depend on where it stops).
    #[arg(long, value_name = "MINUTES", value_parser = flags::positive)]
    stop_after_minutes: Option<f64>,
}

impl SplitArgs {
    /// The options of an invocation started at `started`; installs the SIGINT/SIGTERM handler, from
    /// which on a signal stops the run after its current step, checkpointed.
    pub fn options(
        &self,
        started: std::time::Instant,
        progress: bool,
    ) -> Result<RunOptions, String> {
        Ok(RunOptions {
            resume: self.resume,
            stop_after_steps: self.stop_after_steps,
            stop_at: stop_instant(started, self.stop_after_minutes)?,
            stop_flag: Some(crate::interrupt::install()),
            progress,
        })
    }
}

/// A config error, prefixed with the file it came from (or "built-in defaults").
pub fn in_config(config: &Option<std::path::PathBuf>, e: String) -> String {
    match config {
        Some(p) => format!("{}: {e}", p.display()),
        None => format!("built-in defaults: {e}"),
    }
}

/// A run's error; one the engine or a config value caused is prefixed with the config file.
pub fn run_error(config: &Option<std::path::PathBuf>, e: crate::protocols::RunError) -> String {
    use crate::protocols::RunError;
    match e {
        RunError::Engine(_) | RunError::Config(_) => in_config(config, e.to_string()),
        other => other.to_string(),
    }
}

/// A run's error on `sample` (the file of `--sample`): one the sample caused names that file, the
/// others are as [`run_error`] puts them.
pub fn run_error_on(
    config: &Option<std::path::PathBuf>,
    sample: &std::path::Path,
    e: crate::protocols::RunError,
) -> String {
    match e {
        crate::protocols::RunError::Sample(m) => format!("sample {}: {m}", sample.display()),
        other => run_error(config, other),
    }
}

/// The instant `--stop-after-minutes` stops at, counted from `started`.
fn stop_instant(
    started: std::time::Instant,
    minutes: Option<f64>,
) -> Result<Option<std::time::Instant>, String> {
    minutes
        .map(|m| {
            std::time::Duration::try_from_secs_f64(m * 60.0)
                .ok()
                .filter(|d| !d.is_zero())
                .and_then(|d| started.checked_add(d))
                .ok_or_else(|| {
                    format!(
                        "--stop-after-minutes {}: give a number of minutes > 0 (at most a few years)",
                        crate::config::shown(m)
                    )
                })
        })
        .transpose()
}

/// Writes `dir/run.json` for the outcome (when the run got as far as making its directory), then
/// passes the outcome on.
pub fn recorded<C: Serialize>(
    clock: &RunClock,
    dir: &std::path::Path,
    command: &str,
    config: &C,
    result: Result<Option<u64>, String>,
) -> Result<(), String> {
    if dir.is_dir() {
        let outcome = result.as_ref().map(|_| ()).map_err(String::as_str);
        let steps = result.as_ref().ok().copied().flatten();
        clock.write(dir, command, config, steps, outcome)?;
    }
    result.map(|_| ())
}

/// Draws a run's figures once its run.json is written; a failure (a full disk) is recorded there as
/// the run's error, so that run.json never says `ok` for a run whose figures are missing.
pub fn draw_plots_recorded<C: Serialize>(
    clock: &RunClock,
    dir: &std::path::Path,
    command: &str,
    config: &C,
    steps: u64,
) -> Result<(), String> {
    let drawn = draw_plots(dir);
    if let Err(e) = &drawn {
        clock.write(dir, command, config, Some(steps), Err(e))?;
    }
    drawn
}

/// Draws the run's figures and says where they are.
pub fn draw_plots(dir: &std::path::Path) -> Result<(), String> {
    let (files, notes) = crate::plot::plot_run(dir)?;
    for n in notes {
        eprintln!("note: {n}");
    }
    println!(
        "  plots: {} files in {}",
        files.len(),
        dir.join("plots").display()
    );
    Ok(())
}

/// Prints the summary of a single-shell test (URC or shear): `strength` names its link strength.
pub fn print_summary(s: &TestSummary, out: &std::path::Path, strength: &str) {
    println!(
        "{}: peak force {:.2} N at {:.4} mm (alpha = peak/{strength} = {:.3})",
        s.test,
        s.peak_force_n,
        s.displacement_at_peak_m * 1e3,
        s.alpha
    );
    println!(
        "  secant stiffness to 30 % of peak: {:.4e} N/m",
        s.stiffness_n_per_m
    );
    let angles: Vec<String> = s
        .broken_interfaces
        .iter()
        .map(|b| match (b.angle_deg, b.z_m) {
            (Some(a), _) => format!("{a:.0} deg @ {:.4} mm", b.displacement_m * 1e3),
            (None, Some(z)) => format!("z = {:.2} mm @ {:.4} mm", z * 1e3, b.displacement_m * 1e3),
            _ => "?".into(),
        })
        .collect();
    println!(
        "  broken interfaces: {} [{}]",
        s.broken_interfaces.len(),
        angles.join(", ")
    );
    println!(
        "  fragments: {}, stopped: {} at {:.4} mm",
        s.fragments,
        s.stop_reason,
        s.final_displacement_m * 1e3
    );
    println!(
        "  dt {:.3e} s (critical {:.3e} s), {} steps, {:.2} s wall, {:.2} us/step",
        s.dt_s, s.critical_dt_s, s.steps, s.wall_time_s, s.time_per_step_us
    );
    let stages: Vec<String> = s
        .stage_ms
        .iter()
        .map(|(k, v)| format!("{k} {v:.1}"))
        .collect();
    println!(
        "  {} neighbour rebuilds; ms per stage: {}",
        s.neighbour_rebuilds,
        stages.join(", ")
    );
    println!("  outputs: {}", out.display());
}
