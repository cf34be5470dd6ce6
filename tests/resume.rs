//! A checkpoint is an observation: an oedometer run stopped and resumed at any step (right after an
//! interface broke, in the middle of a neighbour-list interval, many times over), written with any
//! checkpoint interval, or extended by an appended phase, writes the same bytes as the uninterrupted run,
//! on 1 and 2 threads.

mod common;

use shellcrush::config::load;
use shellcrush::io::Sample;
use shellcrush::protocols::RunEnd;
use shellcrush::protocols::deposit::{self, DepositConfig};
use shellcrush::protocols::oedometer::{self, OedometerConfig, Phase, RateControl, RunOptions};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shellcrush-resume-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The shipped quick sample (configs/deposit-20.toml), made once.
fn sample() -> &'static Sample {
    static S: OnceLock<Sample> = OnceLock::new();
    S.get_or_init(|| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/deposit-20.toml");
        let cfg: DepositConfig = load(Some(&path)).unwrap();
        deposit::run(&cfg, None, false).unwrap().0
    })
}

/// Table 2 laws (Weibull strengths), a fast plate so that interfaces break within a few thousand steps
/// (about 9,300 steps in all at the automatic step), and a load-unload-reload programme.
fn programme() -> OedometerConfig {
    let mut cfg = OedometerConfig::default();
    let o = &mut cfg.oedometer;
    o.control = RateControl::Constant;
    o.plate_velocity = 0.5;
    o.max_plate_velocity = 0.5;
    o.output_every = 100;
    o.checkpoint_every = 0;
    o.stress_levels = vec![0.14e6];
    o.phases = vec![
        Phase::Load {
            until_strain: Some(0.045),
            until_stress: None,
        },
        Phase::Unload {
            until_stress: None,
            until_stress_fraction: Some(0.5),
            until_strain: None,
        },
        Phase::Load {
            until_strain: Some(0.055),
            until_stress: None,
        },
    ];
    cfg
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn run(
    cfg: &OedometerConfig,
    dir: &Path,
    resume: bool,
    stop: Option<u64>,
) -> oedometer::OedometerSummary {
    let opts = RunOptions {
        resume,
        stop_after_steps: stop,
        ..RunOptions::default()
    };
    oedometer::run(cfg, sample(), dir, &opts).unwrap()
}

fn bytes(dir: &Path, file: &str) -> Vec<u8> {
    std::fs::read(dir.join(file)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(file).display()))
}

/// The outputs that must not depend on how the run was split (summary.json holds wall times).
const OUTPUTS: [&str; 4] = [
    "oedometer.csv",
    oedometer::CHECKPOINT_FILE,
    "link_strengths.csv",
    "gsd_0.14MPa.csv",
];

fn assert_same(a: &Path, b: &Path, what: &str) {
    for f in OUTPUTS {
        assert!(bytes(a, f) == bytes(b, f), "{what}: {f} differs");
    }
}

/// summary.json of a run split into `invocations` parts counts the work of the run done in one go: the
/// same neighbour rebuilds and refreshes (a resumed engine keeps its lists), every part, and a wall time
/// that is the parts' sum (more than the longest part, none of them lost).
fn assert_same_work(
    whole: &oedometer::OedometerSummary,
    split: &oedometer::OedometerSummary,
    invocations: usize,
) {
    let (w, s) = (&whole.cost, &split.cost);
    assert_eq!(
        (s.neighbour_rebuilds, s.neighbour_refreshes),
        (w.neighbour_rebuilds, w.neighbour_refreshes),
        "rebuilds and refreshes of {invocations} parts"
    );
    assert_eq!((s.from_step, s.invocations as usize), (0, invocations));
    assert_eq!((w.from_step, w.invocations), (0, 1));
    assert!(s.wall_time_s > 0.0 && s.stage_ms["links"] > 0.0, "{s:?}");
}

/// Steps at which interfaces broke in a finished run (from its final checkpoint).
fn break_steps(dir: &Path) -> Vec<u64> {
    let cp = common::read_checkpoint(dir);
    let dt =
        serde_json::from_slice::<serde_json::Value>(&bytes(dir, "summary.json")).unwrap()["dt_s"]
            .as_f64()
            .unwrap();
    let mut steps: Vec<u64> = cp["state"]["broken_at"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|t| t.as_f64())
        .map(|t| (t / dt).round() as u64)
        .collect();
    steps.sort_unstable();
    steps.dedup();
    steps
}

#[test]
fn split_resumed_and_extended_runs_write_the_uninterrupted_bytes() {
    let cfg = programme();
    let straight = scratch("straight");
    let first = pool(2).install(|| run(&cfg, &straight, false, None));
    let total = first.steps;
    let breaks = break_steps(&straight);
    assert!(breaks.len() >= 3, "only {} break steps", breaks.len());
    assert!(total > 8_000, "{total} steps");

    // Many splits in one chain: right after breaks (and the step after), in the middle of neighbour-list
    // intervals, at an output step, and near the end.
    let mut splits = vec![
        1,
        1237,
        5000,
        breaks[0],
        breaks[0] + 1,
        breaks[1],
        breaks[breaks.len() / 2],
        total / 2 + 17,
        total - 3,
    ];
    splits.sort_unstable();
    splits.dedup();
    for threads in [1, 2] {
        let chain = scratch(&format!("chain-{threads}"));
        pool(threads).install(|| {
            let mut wall_time = 0.0;
            for (k, &s) in splits.iter().enumerate() {
                let r = run(&cfg, &chain, k > 0, Some(s));
                assert!(
                    r.interrupted && r.steps == s,
                    "stopped at {} for {s}",
                    r.steps
                );
                // Each part adds its time to the parts' before it.
                assert!(r.cost.wall_time_s > wall_time, "part {k}: {:?}", r.cost);
                assert_eq!(r.cost.invocations as usize, k + 1);
                wall_time = r.cost.wall_time_s;
            }
            let r = run(&cfg, &chain, true, None);
            assert_eq!(r.steps, total);
            assert_same_work(&first, &r, splits.len() + 1);
        });
        assert_same(
            &straight,
            &chain,
            &format!("split at {splits:?} on {threads} threads"),
        );
    }

    // Parts of a quarter of the run's wall time each (--stop-after-minutes): they stop wherever the
    // clock says, and the outputs are the same.
    let budget = std::time::Duration::from_secs_f64(first.cost.wall_time_s / 4.0);
    let timed = scratch("timed");
    let parts = pool(2).install(|| {
        let mut parts = 0;
        loop {
            let opts = RunOptions {
                resume: parts > 0,
                stop_at: Some(std::time::Instant::now() + budget),
                ..RunOptions::default()
            };
            parts += 1;
            let r = oedometer::run(&cfg, sample(), &timed, &opts).unwrap();
            if !r.interrupted {
                assert_same_work(&first, &r, parts);
                break parts;
            }
            assert!(parts < 100, "no end after 100 parts of {budget:?}");
        }
    });
    assert!(parts >= 2, "{parts} part(s) of {budget:?}");
    assert_same(
        &straight,
        &timed,
        &format!("{parts} parts of {budget:?} each"),
    );

    // Checkpoints written often or rarely change no row and no state.
    for every in [200, 7000] {
        let mut c = cfg.clone();
        c.oedometer.checkpoint_every = every;
        let dir = scratch(&format!("every-{every}"));
        pool(2).install(|| run(&c, &dir, false, None));
        assert!(
            bytes(&straight, "oedometer.csv") == bytes(&dir, "oedometer.csv"),
            "checkpoint_every = {every}: rows differ"
        );
        let state = |d: &Path| common::read_checkpoint(d)["state"].clone();
        assert!(
            state(&straight) == state(&dir),
            "checkpoint_every = {every}: final state differs"
        );
    }

    // A finished run extended by an appended phase ends as the longer programme run at once.
    let mut short = cfg.clone();
    short.oedometer.phases.pop();
    let extended = scratch("extended");
    let r = pool(2).install(|| {
        run(&short, &extended, false, None);
        run(&cfg, &extended, true, None)
    });
    assert_same(&straight, &extended, "extended by a phase");
    assert_same_work(&first, &r, 2);

    // A finished run resumed as it is takes no step and adds no cost.
    let again = pool(2).install(|| run(&cfg, &straight, true, None));
    assert_eq!(again.cost, first.cost);

    // Without the cost of the checkpoint's step on record (cost.json removed, as for a checkpoint
    // written before it existed), the count starts there and says so.
    let unknown = scratch("unknown-cost");
    let r = pool(2).install(|| {
        run(&cfg, &unknown, false, Some(total / 2));
        std::fs::remove_file(unknown.join("cost.json")).unwrap();
        run(&cfg, &unknown, true, None)
    });
    assert_eq!((r.cost.from_step, r.cost.invocations), (total / 2, 1));
    assert!(r.cost.neighbour_rebuilds < first.cost.neighbour_rebuilds);
}

/// The rate control and the hold servo change the control state after a step's plate velocity is
/// decided (the speed at an output step, the filtered stress at every step). A run split at output
/// steps and inside a hold must still drive every step as the uninterrupted run does.
#[test]
fn an_inertial_run_split_at_output_steps_and_in_a_hold_writes_the_uninterrupted_bytes() {
    let mut cfg = programme();
    let o = &mut cfg.oedometer;
    o.control = RateControl::Inertial;
    o.inertial_target = 1e-3;
    // Between 0.25 and 0.5 m/s: the speed changes (by 5 % an output step) while the run stays short.
    o.min_plate_velocity = 0.25;
    o.phases = vec![
        Phase::Load {
            until_strain: None,
            until_stress: Some(5e4),
        },
        Phase::Hold {
            stress: 5e4,
            duration: 5e-4,
        },
        Phase::Load {
            until_strain: Some(0.045),
            until_stress: None,
        },
    ];
    let straight = scratch("inertial-straight");
    let total = pool(2).install(|| run(&cfg, &straight, false, None)).steps;
    let rows = oedometer::read_series(&straight.join("oedometer.csv")).unwrap();
    // The speed changes at the output steps: the case where a resumed step decided again would differ.
    let mut speeds: Vec<u64> = rows
        .iter()
        .filter(|r| r.phase != 1.0)
        .map(|r| r.plate_velocity_m_s.to_bits())
        .collect();
    speeds.sort_unstable();
    speeds.dedup();
    assert!(
        speeds.len() >= 10,
        "{} plate speeds in the loads",
        speeds.len()
    );
    let hold: Vec<u64> = rows
        .iter()
        .filter(|r| r.phase == 1.0)
        .map(|r| r.step as u64)
        .collect();
    assert!(hold.len() >= 4, "{} rows in the hold", hold.len());
    let every = cfg.oedometer.output_every;
    let mut splits = vec![
        every * 5,
        hold[1],
        hold[1] + 1,
        hold[hold.len() / 2] + 37,
        (total / 2 / every) * every,
        (total - 200) / every * every,
    ];
    splits.sort_unstable();
    splits.dedup();
    let chain = scratch("inertial-chain");
    pool(2).install(|| {
        for (k, &s) in splits.iter().enumerate() {
            assert!(run(&cfg, &chain, k > 0, Some(s)).interrupted);
        }
        assert_eq!(run(&cfg, &chain, true, None).steps, total);
    });
    assert_same(&straight, &chain, &format!("inertial, split at {splits:?}"));
}

/// The shipped quick deposit (configs/deposit-20.toml).
fn deposit20() -> DepositConfig {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/deposit-20.toml");
    load(Some(&path)).unwrap()
}

/// A deposit stopped right after its Rapier fall, then inside a criterion block, then across a check,
/// and resumed each time writes the sample of the deposit made in one go, byte for byte, and removes its
/// checkpoint at the end. Each resume goes on from its checkpoint (a restart would stop elsewhere).
/// Its summary counts the DEM steps of the whole relaxation and the wall time of every part.
#[test]
fn a_deposit_split_and_resumed_writes_the_uninterrupted_sample() {
    let cfg = deposit20();
    let straight = scratch("deposit-straight");
    sample().write(&straight.join("sample.json")).unwrap();
    let dir = scratch("deposit-split");
    let part = |resume: bool, stop: Option<u64>| {
        let opts = RunOptions {
            resume,
            stop_after_steps: stop,
            ..RunOptions::default()
        };
        deposit::run_with(&cfg, Some(&dir), &opts).unwrap()
    };
    let checkpoint = dir.join(deposit::checkpoint::SETTLE_CHECKPOINT_FILE);
    let in_checkpoint = || {
        let cp: serde_json::Value = shellcrush::io::read_compressed_or_json(&checkpoint).unwrap();
        (
            cp["state"]["steps"].as_u64().unwrap(),
            cp["wall_time_s"].as_f64().unwrap(),
        )
    };
    // The step a part stopped at.
    let stop = |resume: bool, at: u64| match part(resume, Some(at)) {
        RunEnd::Stopped { steps } => steps,
        RunEnd::Finished(_) => panic!("asked to stop at step {at}, the deposit ran to its end"),
    };
    // Stop at step 0: after the Rapier fall, before the first DEM step.
    assert_eq!(stop(false, 0), 0);
    assert_eq!(in_checkpoint().0, 0);
    // Inside the first criterion block (about 5,100 steps), then across its check.
    assert_eq!(stop(true, 1000), 1000);
    assert_eq!(in_checkpoint().0, 1000);
    assert_eq!(stop(true, 7000), 7000);
    assert_eq!(in_checkpoint().0, 7000);
    // Already past the stop: a resume takes one step (a restart would stop at step 1).
    assert_eq!(stop(true, 1), 7001);
    let (steps, wall) = in_checkpoint();
    assert_eq!(steps, 7001);
    let RunEnd::Finished((_, summary)) = part(true, None) else {
        panic!("the resumed deposit stopped again");
    };
    assert!(
        bytes(&straight, "sample.json") == bytes(&dir, "sample.json"),
        "the split deposit's sample differs from the deposit made in one go"
    );
    assert!(
        !checkpoint.exists(),
        "the checkpoint is left after the sample is written"
    );
    assert_eq!(summary.dem_steps, sample().state.steps);
    assert!(summary.dem_steps > 7001, "{} steps", summary.dem_steps);
    assert!(
        summary.wall_time_s > wall,
        "{} s after {wall} s",
        summary.wall_time_s
    );
    assert!(summary.rapier.is_some_and(|r| r.settled));
    // A finished deposit has nothing to resume.
    let resume = RunOptions {
        resume: true,
        ..RunOptions::default()
    };
    let err = deposit::run_with(&cfg, Some(&dir), &resume)
        .unwrap_err()
        .to_string();
    assert!(err.contains("nothing to resume"), "{err}");
    // A new deposit into the directory first removes the earlier one's sample: stopped before it
    // finishes, it leaves no sample a resume could take for its own.
    assert_eq!(stop(false, 0), 0);
    assert!(!dir.join("sample.json").exists() && checkpoint.exists());
    // A checkpoint of another config is refused, naming the key.
    let mut changed = cfg.clone();
    changed.packing.seed += 1;
    let err = deposit::run_with(&changed, Some(&dir), &resume)
        .unwrap_err()
        .to_string();
    assert!(err.contains("config.packing.seed"), "{err}");
}
