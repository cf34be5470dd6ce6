//! `shellcrush oedometer`: oedometric compression of a sample, with unload-reload and the paper's
//! state variables.

use super::common::{SplitArgs, draw_plots_recorded, in_config, recorded};
use super::deposit::{deposit_steps, deposit_stopped};
use crate::config::load;
use crate::io::Sample;
use crate::io::check_run_dir;
use crate::io::run_record::RunClock;
use crate::protocols::{RunEnd, RunOptions, deposit, oedometer};
use std::path::PathBuf;

/// `shellcrush oedometer` arguments.
#[derive(clap::Args, Debug)]
pub struct OedometerArgs {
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
}

/// Compresses the sample (without --sample, made first by the built-in deposit) into OUT, records it
/// in OUT/run.json, prints its summary and draws its figures; a signal ends the process with 128 +
/// its number once the checkpoint is written.
pub fn run(args: OedometerArgs, progress: bool, clock: &RunClock) -> Result<(), String> {
    let OedometerArgs {
        config,
        sample,
        out,
        split,
    } = args;
    // Time counted from here: the deposit and the sample's reading are part of the
    // invocation. A signal stops the run after its current step, checkpointed (the
    // deposit's Rapier fall is abandoned, to be made again).
    let mut opts = split.options(std::time::Instant::now(), progress)?;
    let cfg: oedometer::OedometerConfig = load(config.as_deref()).map_err(|e| e.to_string())?;
    cfg.validate(None).map_err(|e| in_config(&config, e))?;
    let deposit_cfg = deposit::DepositConfig::default();
    if sample.is_none() {
        // The built-in deposit's sectors are the compression's: a fixed dt above their critical
        // step is refused now, not after the deposit.
        crate::config::Model::new(&deposit_cfg.tube, &cfg.links, &cfg.contact, &cfg.engine)
            .engine_params_for_tube_bodies()
            .map_err(|e| in_config(&config, e))?;
    }
    // A given sample is read (and refused) before the output directory is made.
    let given = sample.as_deref().map(Sample::read).transpose()?;
    check_run_dir(&out, "oedometer")?;
    let sample_file = sample
        .clone()
        .unwrap_or_else(|| out.join("deposit").join("sample.json"));
    let Some(sample) = oedometer_sample(given, &out, &deposit_cfg, &mut opts, clock)? else {
        deposit_stopped("oedometer", &out.join("deposit"));
        return Ok(());
    };
    let r = oedometer::run(&cfg, &sample, &out, &opts).map_err(|e| match e {
        // The time step (the config's) against the sample's sectors.
        crate::protocols::RunError::Engine(_) => in_config(&config, e.to_string()),
        crate::protocols::RunError::Sample(m) => {
            format!("sample {}: {m}", sample_file.display())
        }
        // A value of the config that this sample does not allow (a strain beyond its voids).
        crate::protocols::RunError::Config(m) => format!(
            "{} (sample {})",
            in_config(&config, m),
            sample_file.display()
        ),
        other => other.to_string(),
    });
    let steps = r.as_ref().map(|s| Some(s.steps)).map_err(String::clone);
    recorded(clock, &out, "oedometer", &cfg, steps)?;
    let s = r?;
    print_summary(&s, &out);
    // A prediction.csv of an earlier invocation stops at its final strain: the plots write it
    // again from this run's rows.
    let stale = out.join("prediction.csv");
    if stale.exists() {
        std::fs::remove_file(&stale)
            .map_err(|e| format!("cannot remove {}: {e}", stale.display()))?;
    }
    draw_plots_recorded(clock, &out, "oedometer", &cfg, s.steps)?;
    if let Some((number, name)) = crate::interrupt::caught() {
        eprintln!(
            "oedometer: stopped by {name} after writing its checkpoint at step {}; --resume continues",
            s.steps
        );
        std::process::exit(128 + number);
    }
    Ok(())
}

/// Prints the compression's summary.
fn print_summary(s: &oedometer::OedometerSummary, out: &std::path::Path) {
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
}

/// The sample `oedometer` compresses: the one read from `--sample`, or without it the built-in deposit
/// (`deposit_cfg`) made in, continued in or read from OUT/deposit, its run.json written there. None
/// when that deposit stopped before its end (its checkpoint written: `--resume` continues it). On
/// return `opts.resume` says whether the compression itself resumes: not when it starts from a
/// deposit finished in this invocation or finished before its first checkpoint.
fn oedometer_sample(
    sample: Option<Sample>,
    out: &std::path::Path,
    deposit_cfg: &deposit::DepositConfig,
    opts: &mut RunOptions,
    clock: &RunClock,
) -> Result<Option<Sample>, String> {
    let resume_asked = opts.resume;
    let deposit_dir = out.join("deposit");
    Ok(Some(match sample {
        Some(sample) => sample,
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
                resume: super::deposit::settling_resumes(&deposit_dir, resume_asked),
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

    /// `oedometer` without --sample: a deposit stopped by a signal after its fall leaves its checkpoint and its
    /// run.json and no sample; a resume with another seed fails and is recorded in run.json as an
    /// error; --resume continues it from that checkpoint (past --stop-after-steps, which counts the
    /// compression's steps) to its sample and starts the compression from step 0; resumed again
    /// before the compression's first checkpoint it starts from that sample again, and after it
    /// resumes the compression; a compression's checkpoint beside no deposit is refused, naming
    /// --sample.
    #[test]
    fn oedometer_without_sample_stops_and_continues_its_deposit() {
        static RAISED: AtomicBool = AtomicBool::new(false);
        let cfg = deposit20();
        let clock = RunClock::start();
        let out = scratch("built-in-deposit");
        let dir = out.join("deposit");
        // Signalled once the fall has ended (its checkpoint written): a signal during the fall
        // abandons it, with no checkpoint.
        let first_checkpoint = dir.join(deposit::checkpoint::SETTLE_CHECKPOINT_FILE);
        std::thread::spawn(move || {
            while !first_checkpoint.exists() {
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            RAISED.store(true, std::sync::atomic::Ordering::Relaxed);
        });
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
