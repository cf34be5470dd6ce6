//! Command-line interface.

use crate::bench;
use crate::config::{flags, load};
use crate::io::Sample;
use crate::io::check_output_dir;
use crate::io::run_record::RunClock;
use crate::io::status::{ProgressMode, set_progress_mode};
use crate::protocols::single_shell::TestSummary;
use crate::protocols::{RunEnd, RunOptions, deposit, oedometer, shear, urc};
use crate::rockable;
use clap::error::{ContextKind, ErrorKind};
use clap::{Parser, Subcommand};
use serde::Serialize;
use std::io::IsTerminal;
use std::path::PathBuf;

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
    Urc {
        /// TOML config; built-in defaults (the paper's reference case) when omitted.
        config: Option<PathBuf>,
        /// Run on this sample (an imported native URC case with its two plates) instead of a fresh tube.
        #[arg(long)]
        sample: Option<PathBuf>,
        /// Output directory for urc.csv and summary.json.
        #[arg(long, default_value = "out/urc")]
        out: PathBuf,
    },
    /// In-plane shear of one shell in a two-part box (mode-II calibration).
    Shear {
        /// TOML config; built-in defaults when omitted.
        config: Option<PathBuf>,
        /// Output directory for shear.csv and summary.json.
        #[arg(long, default_value = "out/shear")]
        out: PathBuf,
    },
    /// Sample preparation: tubes fall under gravity into a cylindrical cell and settle.
    ///
    /// The DEM relaxation after the Rapier fall keeps a checkpoint in OUT (when the fall ends, every 10
    /// minutes, and on a stop); Ctrl-C (SIGINT) or SIGTERM stops it after the current step (during the
    /// fall: when the fall ends), with status 130 or 143, and --resume continues exactly. The
    /// checkpoint is removed once sample.json is written.
    Deposit {
        /// TOML config; built-in defaults (2,000 tubes in the paper's 35 cm cell) when omitted.
        config: Option<PathBuf>,
        /// Output directory for sample.json and summary.json.
        #[arg(long, default_value = "out/deposit")]
        out: PathBuf,
        #[command(flatten)]
        split: SplitArgs,
    },
    /// Oedometric compression of a sample, with unload-reload and the paper's state variables.
    ///
    /// Ctrl-C (SIGINT) or SIGTERM during the compression writes a checkpoint at the next step and ends
    /// with status 130 or 143; --resume continues exactly. A second signal ends it at once. During the
    /// built-in deposit (no --sample) the deposit stops as `deposit` does, and --resume continues it,
    /// then starts the compression.
    Oedometer {
        /// TOML config; built-in defaults (the paper's Table 2) when omitted.
        config: Option<PathBuf>,
        /// Sample file written by `deposit`. Without it the built-in deposit (2,000 tubes, the paper's cell)
        /// is made first into OUT/deposit (reused by --resume).
        #[arg(long)]
        sample: Option<PathBuf>,
        /// Output directory.
        #[arg(long, default_value = "out/oedometer")]
        out: PathBuf,
        #[command(flatten)]
        split: SplitArgs,
    },
    /// Performance benchmark: median time per step of reproducible scenes on several thread counts, one
    /// line per measurement (deposits are made once and cached).
    Bench {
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
    },
    /// (Re)draws every figure a run directory's outputs allow into DIR/plots (PNG and SVG).
    Plot {
        /// Run directory.
        dir: PathBuf,
    },
    /// Reads a Rockable configuration (and its shape library and driving system) as a sample, plus the
    /// model config its laws map to (OUT with the extension .toml) and an import report (.import.json).
    ImportRockable {
        /// The native configuration (input.txt, conf<N>).
        conf: PathBuf,
        /// Shape library (default: the conf's shapeFile, next to the conf).
        #[arg(long)]
        shapes: Option<PathBuf>,
        /// Driving system (default: drivingSystem.txt next to the conf, if present).
        #[arg(long)]
        driving: Option<PathBuf>,
        /// Sample file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Writes a sample as a Rockable case: DIR/input.txt, DIR/shapes.shp, DIR/drivingSystem.txt.
    ExportRockable {
        /// Sample file.
        sample: PathBuf,
        /// Model config ([links], [contact], [engine], [urc]); with --oedometer an oedometer config;
        /// laid over the built-in defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Export the oedometer test of the config (its defaults, Table 2, with the file laid over them):
        /// the top plate driven at the programme's velocity to its final strain, both plates tracked.
        #[arg(long)]
        oedometer: bool,
        /// With --oedometer: a native snapshot (conf file) every this much strain.
        #[arg(long, default_value_t = 0.01, requires = "oedometer", value_parser = flags::positive)]
        snapshot_strain: f64,
        /// End time of the native run, s (default: the URC's travel for a URC sample, else 0.05 s; with
        /// --oedometer the programme's final strain sets it).
        #[arg(long, conflicts_with = "oedometer", value_parser = flags::positive)]
        tmax: Option<f64>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Compares a URC or shear run of ours with a native run: peaks, curve distances, breakage; writes
    /// compare.json, compare.csv, compare.png and compare.svg.
    Compare {
        /// Our run directory (urc.csv or shear.csv, summary.json).
        ours: PathBuf,
        /// The native run directory (drivingSystem.txt, dataExtractors.txt, its TrackBody files, conf*).
        theirs: PathBuf,
        /// Output directory (default: OURS/compare).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Fail (exit 1) when the peak forces differ by more than this fraction.
        #[arg(long, value_parser = flags::non_negative)]
        max_peak_difference: Option<f64>,
    },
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
    Predict {
        /// Oedometer output directory: e0 and E0 from its summary.json, the strains of its oedometer.csv,
        /// the slope of b fitted in phase II unless --slope is given; writes prediction.csv there.
        #[arg(long)]
        run: Option<PathBuf>,
        /// Initial void ratio e0 (without --run).
        #[arg(long, value_parser = flags::positive)]
        e0: Option<f64>,
        /// Tube-scale void ratio E0 (without --run; default: the paper's 17 mm shell, nominal).
        #[arg(long, value_parser = flags::positive)]
        tube_void_ratio: Option<f64>,
        /// Slope of b vs strain (default: fitted with --run, else the paper's 2).
        #[arg(long, value_parser = flags::positive)]
        slope: Option<f64>,
        /// Largest strain (without --run).
        #[arg(long, default_value_t = 0.7, value_parser = flags::positive)]
        max_strain: f64,
        /// Output CSV (without --run; default: standard output).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// More worker threads than this per core only slow a run down (and thousands exhaust the machine).
const MAX_THREADS_PER_CORE: usize = 4;

/// How a long run is split over invocations: the options `deposit` and `oedometer` share.
#[derive(clap::Args, Debug)]
struct SplitArgs {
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
    fn options(&self, started: std::time::Instant, progress: bool) -> Result<RunOptions, String> {
        Ok(RunOptions {
            resume: self.resume,
            stop_after_steps: self.stop_after_steps,
            stop_at: stop_instant(started, self.stop_after_minutes)?,
            stop_flag: Some(crate::interrupt::install()),
            progress,
        })
    }
}

/// Runs the CLI; returns the one-line error to print on failure (for a command line clap refuses, the
/// line and clap's usage line).
pub fn run() -> Result<(), String> {
    let cli = Cli::try_parse().map_err(clap_error)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cli.threads > MAX_THREADS_PER_CORE * cores {
        return Err(format!(
            "--threads {} is more than {MAX_THREADS_PER_CORE} per core of the {cores} cores available: use at most {} (0 = all cores)",
            cli.threads,
            MAX_THREADS_PER_CORE * cores
        ));
    }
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
        Command::Urc {
            config,
            sample,
            out,
        } => {
            let cfg: urc::UrcConfig = load(config.as_deref()).map_err(|e| e.to_string())?;
            cfg.validate().map_err(|e| in_config(&config, e))?;
            let sample = sample.map(|p| Sample::read(&p)).transpose()?;
            check_output_dir(&out).map_err(|e| e.to_string())?;
            let s = urc::run(&cfg, sample.as_ref(), Some(&out), progress)
                .map_err(|e| run_error(&config, e));
            let steps = s.as_ref().map(|s| Some(s.steps)).map_err(String::clone);
            recorded(&clock, &out, "urc", &cfg, steps)?;
            let s = s?;
            print_summary(&s, &out, "f_I*");
            draw_plots_recorded(&clock, &out, "urc", &cfg, s.steps)?;
        }
        Command::Shear { config, out } => {
            let cfg: shear::ShearConfig = load(config.as_deref()).map_err(|e| e.to_string())?;
            cfg.validate().map_err(|e| in_config(&config, e))?;
            check_output_dir(&out).map_err(|e| e.to_string())?;
            let s = shear::run(&cfg, Some(&out), progress).map_err(|e| run_error(&config, e));
            let steps = s.as_ref().map(|s| Some(s.steps)).map_err(String::clone);
            recorded(&clock, &out, "shear", &cfg, steps)?;
            let s = s?;
            print_summary(&s, &out, "f_II*");
            draw_plots_recorded(&clock, &out, "shear", &cfg, s.steps)?;
        }
        Command::Deposit { config, out, split } => {
            let opts = split.options(std::time::Instant::now(), progress)?;
            let cfg: deposit::DepositConfig = load(config.as_deref()).map_err(|e| e.to_string())?;
            cfg.validate().map_err(|e| in_config(&config, e))?;
            check_output_dir(&out).map_err(|e| e.to_string())?;
            let r = deposit::run_with(&cfg, Some(&out), &opts).map_err(|e| run_error(&config, e));
            let steps = r.as_ref().map(deposit_steps).map_err(String::clone);
            recorded(&clock, &out, "deposit", &cfg, steps)?;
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
            if let Some(r) = s.rapier {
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
        Command::Oedometer {
            config,
            sample,
            out,
            split,
        } => {
            // Time counted from here: the deposit and the sample's reading are part of the
            // invocation. A signal stops the run after its current step, checkpointed (the
            // deposit's Rapier fall: when the fall ends).
            let mut opts = split.options(std::time::Instant::now(), progress)?;
            let cfg: oedometer::OedometerConfig =
                load(config.as_deref()).map_err(|e| e.to_string())?;
            cfg.validate(None).map_err(|e| in_config(&config, e))?;
            check_output_dir(&out).map_err(|e| e.to_string())?;
            let deposit_cfg = deposit::DepositConfig::default();
            let Some(sample) =
                oedometer_sample(sample.as_deref(), &out, &deposit_cfg, &mut opts, &clock)?
            else {
                deposit_stopped("oedometer", &out.join("deposit"));
                return Ok(());
            };
            let r = oedometer::run(&cfg, &sample, &out, &opts).map_err(|e| match e {
                // The time step (the config's) against the sample's sectors.
                crate::protocols::RunError::Engine(_) => in_config(&config, e.to_string()),
                other => other.to_string(),
            });
            let steps = r.as_ref().map(|s| Some(s.steps)).map_err(String::clone);
            recorded(&clock, &out, "oedometer", &cfg, steps)?;
            let s = r?;
            println!(
                "oedometer: {} tubes, e0 = {:.4}, strain {:.4}, max stress {:.4e} Pa, b = {:.3}, {} steps (dt {:.3e} s), {:.1} s wall{}{}",
                s.n_tubes,
                s.initial_void_ratio,
                s.final_strain,
                s.max_stress_pa,
                s.final_breakage_ratio,
                s.steps,
                s.dt_s,
                s.cost.wall_time_s,
                match (s.cost.invocations, s.cost.from_step) {
                    (0 | 1, 0) => String::new(),
                    (n, 0) => format!(" over {n} invocations"),
                    (n, step) => format!(" over {n} invocation(s) since step {step}"),
                },
                if s.interrupted {
                    " (stopped on request; --resume continues)"
                } else {
                    ""
                }
            );
            if let Some((slope, _)) = s.breakage_slope {
                println!("  slope of b vs strain in phase II: {slope:.3}");
            }
            let (min, max) = (s.min_modified_void_ratio, s.max_modified_void_ratio);
            let peak = if max.1.is_nan() {
                "no maximum after it yet".to_string()
            } else {
                format!("max e* = {:.4} at strain {:.4} after it", max.1, max.0)
            };
            if min.1.is_nan() {
                // Stopped inside the seat: no test row yet.
                println!(
                    "  no test row yet (still seating); outputs: {}",
                    out.display()
                );
            } else {
                println!(
                    "  min e* = {:.4} at strain {:.4}, {peak}; outputs: {}",
                    min.1,
                    min.0,
                    out.display()
                );
            }
            // A prediction.csv of an earlier invocation stops at its final strain: the plots write it
            // again from this run's rows.
            let stale = out.join("prediction.csv");
            if stale.exists() {
                std::fs::remove_file(&stale)
                    .map_err(|e| format!("cannot remove {}: {e}", stale.display()))?;
            }
            draw_plots_recorded(&clock, &out, "oedometer", &cfg, s.steps)?;
            if let Some((number, name)) = crate::interrupt::caught() {
                eprintln!(
                    "oedometer: stopped by {name} after writing its checkpoint at step {}; --resume continues",
                    s.steps
                );
                std::process::exit(128 + number);
            }
        }
        Command::Plot { dir } => draw_plots(&dir)?,
        Command::Bench {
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
        } => {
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
        }
        Command::ImportRockable {
            conf,
            shapes,
            driving,
            out,
        } => import_rockable(&conf, shapes, driving, &out)?,
        Command::ExportRockable {
            sample,
            config,
            oedometer,
            snapshot_strain,
            tmax,
            out,
        } => {
            let sample = Sample::read(&sample)?;
            let r = if oedometer {
                let cfg: oedometer::OedometerConfig =
                    load(config.as_deref()).map_err(|e| e.to_string())?;
                let r = rockable::export::export_oedometer(&sample, &cfg, snapshot_strain, &out)
                    .map_err(|e| run_error(&config, e));
                let status = r.as_ref().map(|_| None).map_err(String::clone);
                recorded(&clock, &out, "export-rockable", &cfg, status)?;
                r
            } else {
                let cfg: urc::UrcConfig = load(config.as_deref()).map_err(|e| e.to_string())?;
                let r = rockable::export::export(&sample, &cfg, tmax, &out)
                    .map_err(|e| run_error(&config, e));
                let status = r.as_ref().map(|_| None).map_err(String::clone);
                recorded(&clock, &out, "export-rockable", &cfg, status)?;
                r
            };
            let r = r?;
            for w in &r.warnings {
                eprintln!("warning: {w}");
            }
            println!(
                "export-rockable: {} particles ({} driven), {} interfaces, dt {:e} s, tmax {:e} s -> {}",
                r.particles,
                r.driven,
                r.interfaces,
                r.dt_s,
                r.tmax_s,
                out.display()
            );
        }
        Command::Compare {
            ours,
            theirs,
            out,
            max_peak_difference,
        } => {
            let out = out.unwrap_or_else(|| ours.join("compare"));
            if rockable::compare_oedometer::is_oedometer_run(&ours) {
                if max_peak_difference.is_some() {
                    return Err("--max-peak-difference applies to URC and shear comparisons; an oedometer run has no peak".into());
                }
                let c = rockable::compare_oedometer::compare_oedometer(&ours, &theirs, &out);
                let what = serde_json::json!({ "ours": ours, "theirs": theirs });
                let status = c.as_ref().map(|_| None).map_err(String::clone);
                recorded(&clock, &out, "compare", &what, status)?;
                print_oedometer_comparison(&c?, &out);
                return Ok(());
            }
            let c = rockable::compare::compare(&ours, &theirs, &out);
            let what = serde_json::json!({ "ours": ours, "theirs": theirs });
            recorded(
                &clock,
                &out,
                "compare",
                &what,
                c.as_ref().map(|_| None).map_err(String::clone),
            )?;
            let c = c?;
            print_comparison(&c, &out);
            if let Some(tol) = max_peak_difference
                && c.peak_force_relative_difference.abs() > tol
            {
                return Err(format!(
                    "peak forces differ by {:.2} %, more than --max-peak-difference {:.2} %",
                    100.0 * c.peak_force_relative_difference.abs(),
                    100.0 * tol
                ));
            }
        }
        Command::Calibrate(args) => crate::calibrate::main(&args)?,
        Command::SyntheticShells(args) => crate::calibrate::synthetic::main(&args)?,
        Command::Batch(args) => crate::batch::main(&args)?,
        Command::Voxelize(args) => crate::xray::voxelize_main(&args)?,
        Command::FindShells(args) => crate::xray::find_shells_main(&args)?,
        Command::ImportShells(args) => crate::xray::import_shells_main(&args)?,
        Command::Predict {
            run,
            e0,
            tube_void_ratio,
            slope,
            max_strain,
            out,
        } => {
            crate::protocols::predict::run(
                run.as_deref(),
                e0,
                tube_void_ratio,
                slope,
                max_strain,
                out.as_deref(),
            )?;
        }
    }
    Ok(())
}

fn print_summary(s: &TestSummary, out: &std::path::Path, strength: &str) {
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

fn import_rockable(
    conf: &std::path::Path,
    shapes: Option<PathBuf>,
    driving: Option<PathBuf>,
    out: &std::path::Path,
) -> Result<(), String> {
    let opts = rockable::import::ImportOptions { shapes, driving };
    let imp = rockable::import::import(conf, &opts).map_err(|e| e.to_string())?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        crate::io::ensure_dir(dir).map_err(|e| e.to_string())?;
    }
    imp.sample.write(out).map_err(|e| e.to_string())?;
    let toml_path = out.with_extension("toml");
    std::fs::write(&toml_path, imp.config_toml())
        .map_err(|e| format!("cannot write {}: {e}", toml_path.display()))?;
    let report_path = out.with_extension("import.json");
    crate::io::write_json_atomic(&report_path, &imp.report).map_err(|e| e.to_string())?;
    let r = &imp.report;
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    println!(
        "import-rockable: {} particles -> {} tube(s) of {} sectors and {} wall(s); {} interfaces holding ({} bonds), {} broken; {} contact records",
        r.particles,
        r.tubes,
        r.sectors_per_tube,
        r.walls,
        r.interfaces_holding,
        r.bonds,
        r.interfaces_broken,
        r.contacts_in_file
    );
    println!(
        "  tube {:?}; vertices match this program's sector to {:.1e} m; bond gaps up to {:.1e} m",
        imp.sample.tube, r.max_vertex_mismatch_m, r.max_bond_gap_m
    );
    if let (Some(vf), Some(i)) = (r.volume_file_m3, r.inertia_per_mass_file_m2) {
        println!(
            "  sector volume {vf:e} m3 from the shape file (ours {:e}, {:+.3} %); I/m {:?} m2 (ours {:?}): the file's values are kept",
            r.volume_ours_m3,
            100.0 * (r.volume_ours_m3 - vf) / vf,
            i,
            r.inertia_per_mass_ours_m2
        );
    }
    println!(
        "  outputs: {} (sample), {} (model config{}), {}",
        out.display(),
        toml_path.display(),
        if imp.is_urc {
            " with [urc]: run `shellcrush urc CONFIG --sample SAMPLE`"
        } else {
            ""
        },
        report_path.display()
    );
    Ok(())
}

fn print_oedometer_comparison(
    c: &rockable::compare_oedometer::OedometerComparison,
    out: &std::path::Path,
) {
    let s = |x: Option<f64>| x.map_or("none".to_string(), |x| format!("{x:.4}"));
    println!(
        "compare (oedometer): strain {:.4} to {:.4} in common, RMS log10(stress ours/native) {} ({} up to the first break)",
        c.strain_from,
        c.strain_to,
        s(c.stress_log10_rms),
        s(c.stress_log10_rms_to_first_break)
    );
    println!(
        "  first break at strain {} (ours) vs {} (native, between snapshots from {}); 10 % broken at {} vs {}",
        s(c.first_break_strain_ours),
        s(c.first_break_strain_theirs),
        s(c.first_break_strain_theirs_after),
        s(c.strain_at_10_percent_broken_ours),
        s(c.strain_at_10_percent_broken_theirs)
    );
    println!("  outputs: {}", out.display());
}

fn print_comparison(c: &rockable::compare::Comparison, out: &std::path::Path) {
    println!(
        "compare: peak {:.3} N at {:.4} mm (ours) vs {:.3} N at {:.4} mm (native): {:+.2} % force, {:+.2} % displacement",
        c.peak_force_ours_n,
        c.displacement_at_peak_ours_m * 1e3,
        c.peak_force_theirs_n,
        c.displacement_at_peak_theirs_m * 1e3,
        100.0 * c.peak_force_relative_difference,
        100.0 * c.displacement_at_peak_relative_difference
    );
    let mm = |d: Option<f64>| d.map_or("none".to_string(), |d| format!("{:.4} mm", d * 1e3));
    println!(
        "  primary breakage (force drop below 80 % of its maximum): ours {}, native {}",
        mm(c.primary_breakage_ours_m),
        mm(c.primary_breakage_theirs_m)
    );
    for (name, d) in [
        ("to the peak", &c.distance_to_peak),
        ("whole", &c.distance_whole),
    ] {
        println!(
            "  curve distance {name} (0-{:.4} mm): max {:.3} N ({:.2} % of the native peak), RMS {:.3} N ({:.2} %)",
            d.to_m * 1e3,
            d.max_n,
            100.0 * d.max_relative,
            d.rms_n,
            100.0 * d.rms_relative
        );
    }
    let ours: Vec<String> = c
        .breakage_ours
        .iter()
        .map(|b| format!("{:.4} mm", b.displacement_m * 1e3))
        .collect();
    println!(
        "  breakage, ours: {} interfaces at [{}]",
        ours.len(),
        ours.join(", ")
    );
    let theirs: Vec<String> = c
        .breakage_theirs
        .iter()
        .map(|b| {
            format!(
                "{} by t = {:e} s ({:.4} mm)",
                b.broken_interfaces,
                b.time_s,
                b.displacement_m * 1e3
            )
        })
        .collect();
    println!("  breakage, native (snapshots): [{}]", theirs.join(", "));
    println!("  outputs: {}", out.display());
}

/// Writes `dir/run.json` for the outcome (when the run got as far as making its directory), then
/// passes the outcome on.
/// A config error, prefixed with the file it came from (or "built-in defaults").
fn in_config(config: &Option<std::path::PathBuf>, e: String) -> String {
    match config {
        Some(p) => format!("{}: {e}", p.display()),
        None => format!("built-in defaults: {e}"),
    }
}

/// A run's error; one the engine or a config value caused is prefixed with the config file.
fn run_error(config: &Option<std::path::PathBuf>, e: crate::protocols::RunError) -> String {
    use crate::protocols::RunError;
    match e {
        RunError::Engine(_) | RunError::Config(_) => in_config(config, e.to_string()),
        other => other.to_string(),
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
                        "--stop-after-minutes {m}: give a number of minutes > 0 (at most a few years)"
                    )
                })
        })
        .transpose()
}

/// The sample `oedometer` compresses: the file of `--sample`, or without it the built-in deposit
/// (`deposit_cfg`) made in, continued in or read from OUT/deposit, its run.json written there. None
/// when that deposit stopped before its end (its checkpoint written: `--resume` continues it). On
/// return `opts.resume` says whether the compression itself resumes: not when it starts from a
/// deposit finished in this invocation or finished before its first checkpoint.
fn oedometer_sample(
    sample: Option<&std::path::Path>,
    out: &std::path::Path,
    deposit_cfg: &deposit::DepositConfig,
    opts: &mut RunOptions,
    clock: &RunClock,
) -> Result<Option<Sample>, String> {
    let resume_asked = opts.resume;
    let deposit_dir = out.join("deposit");
    Ok(Some(match sample {
        Some(path) => Sample::read(path)?,
        None if resume_asked && deposit_dir.join("sample.json").exists() => {
            // Killed after the deposit, before the compression's first checkpoint: the
            // compression starts again from step 0, which is where it would resume.
            let started = oedometer::checkpoint_in(out).is_some();
            if !started {
                eprintln!(
                    "no checkpoint of the compression in {}: starting it from the deposit in {}",
                    out.display(),
                    deposit_dir.display()
                );
            }
            opts.resume = started;
            Sample::read(&deposit_dir.join("sample.json"))?
        }
        None if resume_asked
            && oedometer::checkpoint_in(out).is_some()
            && !deposit_dir
                .join(deposit::checkpoint::SETTLE_CHECKPOINT_FILE)
                .exists() =>
        {
            return Err(format!(
                "{}: the compression there has a checkpoint but {} holds no deposit: it was started with --sample; resume it with the same --sample",
                out.display(),
                deposit_dir.display()
            ));
        }
        None => {
            eprintln!(
                "no --sample: {} the built-in deposit in {}",
                if resume_asked { "continuing" } else { "making" },
                deposit_dir.display()
            );
            // --stop-after-steps counts the compression's steps: the deposit ignores it.
            let deposit_opts = RunOptions {
                stop_after_steps: None,
                ..opts.clone()
            };
            let r = deposit::run_with(deposit_cfg, Some(&deposit_dir), &deposit_opts)
                .map_err(|e| e.to_string());
            // The deposit's own record, beside its sample or checkpoint.
            let steps = r.as_ref().map(deposit_steps).map_err(String::clone);
            recorded(clock, &deposit_dir, "deposit", deposit_cfg, steps)?;
            match r? {
                // The compression starts now, whether the deposit was resumed or not.
                RunEnd::Finished((sample, _)) => {
                    opts.resume = false;
                    sample
                }
                RunEnd::Stopped { .. } => return Ok(None),
            }
        }
    }))
}

/// Says that a deposit stopped with its checkpoint in `dir`, and ends the process with 128 + the
/// signal's number if a signal stopped it (as a shell reports a killed command), else returns.
fn deposit_stopped(command: &str, dir: &std::path::Path) {
    let signal = crate::interrupt::caught();
    let why = match signal {
        Some((_, name)) => format!("by {name}"),
        None => "on request".to_string(),
    };
    eprintln!(
        "{command}: the deposit stopped {why} after writing its checkpoint in {}; --resume continues",
        dir.display()
    );
    if let Some((number, _)) = signal {
        std::process::exit(128 + number);
    }
}

/// The DEM steps a deposit took in total, finished or stopped (for its run.json).
fn deposit_steps<T>(end: &RunEnd<(T, deposit::DepositSummary)>) -> Option<u64> {
    Some(match end {
        RunEnd::Finished((_, s)) => s.dem_steps,
        RunEnd::Stopped { steps } => *steps,
    })
}

fn recorded<C: Serialize>(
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
fn draw_plots_recorded<C: Serialize>(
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
fn draw_plots(dir: &std::path::Path) -> Result<(), String> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;
    use std::sync::atomic::AtomicBool;

    /// The shipped quick deposit (configs/deposit-20.toml), in place of the built-in 2,000 tubes.
    fn deposit20() -> deposit::DepositConfig {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/deposit-20.toml");
        load(Some(&path)).unwrap()
    }

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("shellcrush-cli-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn record(dir: &Path) -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap()
    }

    /// `oedometer` without --sample: a deposit stopped by a signal leaves its checkpoint and its
    /// run.json and no sample; a resume with another seed fails and is recorded in run.json as an
    /// error; --resume continues it from that checkpoint (past --stop-after-steps, which counts the
    /// compression's steps) to its sample and starts the compression from step 0; resumed again
    /// before the compression's first checkpoint it starts from that sample again, and after it
    /// resumes the compression; a compression's checkpoint beside no deposit is refused, naming
    /// --sample.
    #[test]
    fn oedometer_without_sample_stops_and_continues_its_deposit() {
        static RAISED: AtomicBool = AtomicBool::new(true);
        let cfg = deposit20();
        let clock = RunClock::start();
        let out = scratch("built-in-deposit");
        let dir = out.join("deposit");
        let mut signalled = RunOptions {
            stop_flag: Some(&RAISED),
            ..RunOptions::default()
        };
        let stopped = oedometer_sample(None, &out, &cfg, &mut signalled, &clock).unwrap();
        assert!(stopped.is_none(), "the signalled deposit ran to its end");
        assert!(
            dir.join(deposit::checkpoint::SETTLE_CHECKPOINT_FILE)
                .exists()
        );
        assert!(!dir.join("sample.json").exists());
        let stopped_at = record(&dir)["steps"].as_u64().unwrap();
        assert_eq!(record(&dir)["command"], "deposit");
        assert_eq!(record(&dir)["exit_status"], "ok");
        assert_eq!(record(&dir)["config"]["packing"]["tubes"], 20);

        // --stop-after-steps counts the compression's steps: the deposit goes on past it.
        let resumed_with = |out: &Path, cfg: &deposit::DepositConfig| {
            let mut opts = RunOptions {
                resume: true,
                stop_after_steps: Some(1),
                ..RunOptions::default()
            };
            let sample = oedometer_sample(None, out, cfg, &mut opts, &clock);
            (sample, opts.resume)
        };
        let resumed = |out: &Path| resumed_with(out, &cfg);
        // The deposit resumes from its checkpoint (a restart would not read it).
        let mut other_seed = cfg.clone();
        other_seed.packing.seed += 1;
        let err = resumed_with(&out, &other_seed).0.unwrap_err();
        assert!(err.contains("written by another settling"), "{err}");
        // The failed deposit is recorded as an error beside its checkpoint, with its seed.
        let failed = record(&dir);
        assert_eq!(failed["exit_status"], "error");
        assert_eq!(failed["error"].as_str(), Some(err.as_str()));
        assert_eq!(failed["config"]["packing"]["seed"], other_seed.packing.seed);
        let (sample, compression_resumes) = resumed(&out);
        let sample = sample.unwrap().expect("the resumed deposit stopped again");
        assert!(
            !compression_resumes,
            "a compression with no checkpoint resumes"
        );
        assert_eq!(sample.n_tubes, 20);
        let finished_at = record(&dir)["steps"].as_u64().unwrap();
        assert!(
            finished_at > stopped_at,
            "run.json counts {finished_at} steps after {stopped_at}"
        );
        let written = std::fs::read(dir.join("sample.json")).unwrap();

        // Killed before the compression's first checkpoint: it starts again from the deposit's sample.
        let (again, compression_resumes) = resumed(&out);
        assert_eq!(again.unwrap().unwrap().state.steps, sample.state.steps);
        assert!(!compression_resumes);
        assert_eq!(std::fs::read(dir.join("sample.json")).unwrap(), written);
        // Once the compression has a checkpoint, it resumes (the checkpoint's content is read later).
        std::fs::write(out.join(oedometer::CHECKPOINT_FILE), b"").unwrap();
        let (_, compression_resumes) = resumed(&out);
        assert!(compression_resumes);

        let other = scratch("checkpoint-without-deposit");
        std::fs::write(other.join(oedometer::CHECKPOINT_FILE), b"").unwrap();
        let err = resumed(&other).0.unwrap_err();
        assert!(err.contains("holds no deposit"), "{err}");
        for d in [out, other] {
            std::fs::remove_dir_all(d).unwrap();
        }
    }
}
