//! Command-line interface: the global flags and the dispatch to the commands, one module each (its
//! arguments, its run and its printed summary); `common` holds what several commands share.

mod batch;
mod bench;
mod breakage;
mod calibrate;
mod common;
mod compare;
mod deposit;
mod export_rockable;
mod find_shells;
mod import_rockable;
mod import_shells;
mod oedometer;
mod plot;
mod predict;
mod shear;
mod synthetic_shells;
mod urc;
mod voxelize;

use crate::io::run_record::RunClock;
use crate::io::status::{ProgressMode, set_progress_mode};
use clap::error::{ContextKind, ErrorKind};
use clap::{Parser, Subcommand};
use std::io::IsTerminal;

/// shellcrush: DEM of brittle hollow tubes crushed in an oedometer.
#[derive(Parser, Debug)]
#[command(version, about)]
pub struct Cli {
    /// Worker threads (0: all cores).
    #[arg(long, global = true, default_value_t = 0)]
    pub threads: usize,
    /// No progress output at all (no bar, no periodic log records).
    #[arg(long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Periodic one-line log records every 10 s instead of a progress bar (deposit, oedometer; the
    /// single-shell tests, a few seconds long, show no progress then).
    #[arg(long, global = true)]
    pub verbose: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Uniaxial radial compression of one shell between two plates (mode-I calibration).
    Urc(urc::UrcArgs),
    /// In-plane shear of one shell in a two-part box (mode-II calibration).
    Shear(shear::ShearArgs),
    /// Sample preparation: tubes fall under gravity into a cylindrical cell and settle.
    ///
    /// The DEM relaxation after the Rapier fall keeps a checkpoint in OUT (when the fall ends, every 10
    /// minutes, and on a stop); Ctrl-C (SIGINT) or SIGTERM stops it after the current step, with
    /// status 130 or 143, and --resume continues exactly. A stop during the fall abandons the fall,
    /// which keeps no checkpoint: the same command, with or without --resume, makes it again. The
    /// checkpoint is removed once sample.json is written.
    Deposit(deposit::DepositArgs),
    /// Oedometric compression of a sample, with unload-reload and the paper's state variables.
    ///
    /// Ctrl-C (SIGINT) or SIGTERM during the compression writes a checkpoint at the next step and ends
    /// with status 130 or 143; --resume continues exactly. A second signal ends it at once. During the
    /// built-in deposit (no --sample) the deposit stops as `deposit` does, and --resume continues it,
    /// then starts the compression.
    Oedometer(oedometer::OedometerArgs),
    /// Performance benchmark: median time per step of reproducible scenes on several thread counts, one
    /// line per measurement (deposits are made once and cached).
    Bench(bench::BenchArgs),
    /// (Re)draws every figure a run directory's outputs allow into DIR/plots (PNG and SVG).
    Plot(plot::PlotArgs),
    /// Reads a Rockable configuration (and its shape library and driving system) as a sample, plus the
    /// model config its laws map to (OUT with the extension .toml) and an import report (.import.json).
    ImportRockable(import_rockable::ImportRockableArgs),
    /// Writes a sample as a Rockable case: DIR/input.txt, DIR/shapes.shp, DIR/drivingSystem.txt.
    ExportRockable(export_rockable::ExportRockableArgs),
    /// Compares a URC or shear run of ours with a native run: peaks, curve distances, breakage; writes
    /// compare.json, compare.csv, compare.png and compare.svg.
    Compare(compare::CompareArgs),
    /// Calibrates the link parameters on measured single-shell tests (the paper's section 3): Weibull fits of
    /// the URC strengths, k_I by a root finder on simulated URCs, alpha, f_II* from the shear failure force;
    /// writes a parameter file that configs can include, and a report.
    Calibrate(crate::calibrate::CalibrateArgs),
    /// Writes synthetic URC results (peak force, displacement at peak) drawn from published statistics
    /// (default: the paper's 51 shells, F_I = 122.5 +- 19.4 N), clearly labelled as synthetic.
    SyntheticShells(crate::calibrate::synthetic::SyntheticArgs),
    /// Runs a parameter sweep: one process per run, at most --jobs at a time, killed runs resumed on the
    /// next call, a summary table and overlay plots; or writes a Slurm job array for it.
    Batch(crate::batch::BatchArgs),
    /// Renders a sample into a 3D binary image (TIFF stack or JSON header + raw data) with optional
    /// imperfections (noise, blur, dents, wall-thickness variation, shells cut by the box removed), and
    /// writes the truth CSV of its shells.
    Voxelize(crate::xray::VoxelizeArgs),
    /// Finds the shells of a 3D binary image (the paper's 3DShellFinder): writes their centres, axes and
    /// errors, the |cos alpha| pdf and the number density; with --truth, the comparison with a rendered
    /// image's truth.
    FindShells(crate::xray::FindShellsArgs),
    /// A sample from detected shells (the CSV of `find-shells`, or voxelize's truth CSV): tubes at the
    /// detected poses, small overlaps resolved, ready for `oedometer`.
    ImportShells(crate::xray::ImportShellsArgs),
    /// The paper's analytic model e*(strain) (Eqs. 23-27), alone or next to an oedometer run.
    Predict(predict::PredictArgs),
    /// b and e* of a finished oedometer run by both definitions of a broken tube (two fragments, or a
    /// whole generator cracked), from the break times its last checkpoint holds.
    Breakage(breakage::BreakageArgs),
}

/// Runs the CLI; returns the one-line error to print on failure (for a command line clap refuses, the
/// line and clap's usage line).
pub fn run() -> Result<(), String> {
    let cli = Cli::try_parse().map_err(clap_error)?;
    crate::machine::check_thread_count("--threads", cli.threads)
        .map_err(|e| e + " (0 = all cores)")?;
    // The command runs inside the pool, on one of its workers: a parallel loop called from outside a
    // pool hands its work to the pool and sleeps until it is done, two thread switches per loop and
    // several loops per step (12 % of a 1-thread oedometer run went to the kernel's scheduler).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cli.threads)
        .build()
        .map_err(|e| e.to_string())?;
    pool.install(|| run_command(cli))
}

/// clap's error in the form of the others: what is wrong and how to fix it on the first line (clap's
/// tip, else the command's --help), then clap's usage line. Help and version are printed as clap
/// prints them.
fn clap_error(e: clap::Error) -> String {
    if !e.use_stderr() {
        e.exit();
    }
    let text = e.render().to_string();
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let first = lines.next().unwrap_or_default();
    let what = first.strip_prefix("error: ").unwrap_or(first);
    let rest: Vec<&str> = lines.collect();
    let trailer = |l: &&str| {
        ["tip:", "Usage:", "For more information"]
            .iter()
            .any(|p| l.starts_with(p))
    };
    // The arguments clap lists under its first line (those missing).
    let listed: Vec<&str> = rest.iter().take_while(|l| !trailer(l)).copied().collect();
    let usage = rest.iter().find(|l| l.starts_with("Usage:"));
    let command: Vec<&str> = usage
        .map_or("Usage: shellcrush", |u| u)
        .split_whitespace()
        .skip(1)
        .take_while(|w| !w.starts_with(['-', '<', '[']))
        .collect();
    let help = format!("see `{} --help`", command.join(" "));
    let fix = match e.kind() {
        // The value parser's message says what the value must be.
        ErrorKind::ValueValidation => None,
        ErrorKind::UnknownArgument
            if e.get(ContextKind::InvalidArg)
                .is_some_and(|a| a.to_string().parse::<f64>().is_ok()) =>
        {
            Some(format!("a negative value is given as --flag=-1; {help}"))
        }
        _ => Some(
            rest.iter()
                .filter_map(|l| l.strip_prefix("tip: "))
                .find(|tip| tip.contains("similar"))
                .map_or(help, str::to_string),
        ),
    };
    let mut line = what.to_string();
    if !listed.is_empty() {
        line = format!("{line} {}", listed.join(", "));
    }
    if let Some(fix) = fix {
        line = format!("{line}; {fix}");
    }
    match usage {
        Some(usage) => format!("{line}\n{usage}"),
        None => line,
    }
}

/// Runs one parsed command.
fn run_command(cli: Cli) -> Result<(), String> {
    let mode = match (cli.quiet, cli.verbose) {
        (true, _) => ProgressMode::Quiet,
        (_, true) => ProgressMode::Verbose,
        _ => ProgressMode::Auto,
    };
    set_progress_mode(mode);
    let progress = mode == ProgressMode::Auto && std::io::stderr().is_terminal();
    let clock = RunClock::start();
    match cli.command {
        Command::Urc(args) => urc::run(args, progress, &clock),
        Command::Shear(args) => shear::run(args, progress, &clock),
        Command::Deposit(args) => deposit::run(args, progress, &clock),
        Command::Oedometer(args) => oedometer::run(args, progress, &clock),
        Command::Bench(args) => bench::run(args),
        Command::Plot(args) => plot::run(args),
        Command::ImportRockable(args) => import_rockable::run(args),
        Command::ExportRockable(args) => export_rockable::run(args, &clock),
        Command::Compare(args) => compare::run(args, &clock),
        Command::Calibrate(args) => calibrate::run(args),
        Command::SyntheticShells(args) => synthetic_shells::run(args),
        Command::Batch(args) => batch::run(args),
        Command::Voxelize(args) => voxelize::run(args),
        Command::FindShells(args) => find_shells::run(args),
        Command::ImportShells(args) => import_shells::run(args),
        Command::Predict(args) => predict::run(args),
        Command::Breakage(args) => breakage::run(args),
    }
}
