//! Samples and the oedometer: grid placement, deposit equilibrium and friction, state variables by hand,
//! exact sample round trip, checkpoint/resume equality, and one-line errors for bad inputs.

mod common;
use common::{assert_figure, assert_one_line_error, assert_success, bin, run_in};
use shellcrush::analysis::packing::measure;
use shellcrush::engine::{Engine, EngineState};
use shellcrush::io::Sample;
use shellcrush::protocols::deposit::{self, DepositConfig, DepositEngine};
use shellcrush::protocols::oedometer::{
    self, Approach, OedometerConfig, Phase, RateControl, RunOptions,
};
use shellcrush::protocols::packing::{scene_from_state, tube_scene};
use shellcrush::scene::StrengthModel;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shellcrush-oedo-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn small_deposit(tubes: usize, mu: f64, seed: u64) -> DepositConfig {
    let mut cfg = DepositConfig::default();
    cfg.cell.diameter = 0.08;
    cfg.packing.tubes = tubes;
    cfg.packing.seed = seed;
    cfg.contact.sector.mu = mu;
    cfg
}

/// The 20-tube sample shared by the tests of this file (made once).
fn sample20() -> &'static (Sample, deposit::DepositSummary) {
    static S: OnceLock<(Sample, deposit::DepositSummary)> = OnceLock::new();
    S.get_or_init(|| deposit::run(&small_deposit(20, 0.08, 3), None, false).unwrap())
}

fn uniform() -> StrengthModel {
    StrengthModel::Uniform(shellcrush::model::link_law::LinkStrength {
        normal: f64::INFINITY,
        tangential: f64::INFINITY,
    })
}

#[test]
fn grid_placement_has_no_contacts() {
    let mut cfg = small_deposit(60, 0.08, 9);
    cfg.cell.diameter = 0.12;
    let (poses, reach) = deposit::initial_poses(&cfg).unwrap();
    assert!(reach > 0.0117 && reach < 0.0125, "bounding radius {reach}");
    let p = tube_scene(&cfg.tube, &poses, &mut uniform()).unwrap();
    let engine = Engine::new(p.scene, cfg.validate().unwrap()).unwrap();
    // Sectors of different tubes within the skin of each other's bounding spheres: the placement is
    // tight enough for their pairs to be examined, yet no feature pair touches.
    let (b, skin) = (engine.bodies(), engine.params().skin);
    let bounding = engine.shapes()[0].bounding_radius();
    let listed = (0..b.len()).any(|i| {
        (i + 1..b.len()).any(|j| {
            b.cluster[i] != b.cluster[j]
                && (b.position[i] - b.position[j]).length() < 2.0 * bounding + skin
        })
    });
    assert!(listed, "close enough to be listed");
    assert!(
        engine.contacts().iter().all(|c| c.overlap <= 0.0),
        "no two tubes touch"
    );
}

#[test]
fn deposit_reaches_static_equilibrium_by_the_criterion() {
    let (sample, s) = sample20();
    let cfg = small_deposit(20, 0.08, 3);
    assert!(s.kinetic_energy_ratio < cfg.deposit.kinetic_energy_ratio);
    assert!(s.unbalanced_force_ratio < cfg.deposit.unbalanced_force_ratio);
    assert_eq!(s.packing.primarily_broken, 0);
    assert!(s.packing.coordination > 1.0, "tubes rest on each other");
    // Every sector inside the cell, above the bottom, below the recorded top.
    let r = cfg.tube.sphere_radius;
    let (engine, _) = restored(sample);
    let b = engine.bodies();
    for i in 0..b.len() {
        for v in &engine.shapes()[0].vertices {
            let p = b.position[i] + b.orientation[i] * *v;
            assert!(p.truncate().length() + r <= sample.cell.unwrap().radius + 1e-5);
            assert!(p.z - r >= -1e-5 && p.z + r <= sample.cell.unwrap().top + 1e-12);
        }
    }
    // A static packing: a further 2000 steps in the DEM engine hardly move it.
    let (mut engine, _) = restored(sample);
    let before = engine.bodies().position.clone();
    for _ in 0..2000 {
        engine.step();
    }
    let moved = engine
        .bodies()
        .position
        .iter()
        .zip(&before)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(moved < 2e-6, "largest sector motion {moved} m");
}

fn restored(sample: &Sample) -> (Engine, shellcrush::analysis::packing::TubeLayout) {
    let cfg = small_deposit(sample.n_tubes, 0.08, 3);
    let p = scene_from_state(&sample.tube, sample.n_tubes, &sample.state, &mut uniform()).unwrap();
    let mut scene = p.scene;
    use shellcrush::math::DVec3;
    use shellcrush::model::walls::Wall;
    scene
        .walls
        .push(Wall::plane("bottom", DVec3::ZERO, DVec3::Z));
    scene.walls.push(Wall::cylinder_inside(
        "cell",
        DVec3::ZERO,
        DVec3::Z,
        sample.cell.unwrap().radius,
    ));
    let mut engine = Engine::new(scene, cfg.validate().unwrap()).unwrap();
    engine.restore(&sample.state).unwrap();
    (engine, p.layout)
}

#[test]
fn more_deposit_friction_gives_a_looser_packing() {
    // A looser equilibrium bar than the default keeps this test short; the density differs by ~15 %.
    let void_ratio = |mu: f64| {
        let mut cfg = small_deposit(30, mu, 5);
        cfg.deposit.kinetic_energy_ratio = 1e-5;
        cfg.deposit.unbalanced_force_ratio = 0.1;
        cfg.deposit.rapier_max_time = 2.0;
        deposit::run(&cfg, None, false)
            .unwrap()
            .1
            .packing
            .void_ratio
    };
    let (smooth, rough) = (void_ratio(0.0), void_ratio(0.8));
    assert!(
        rough > smooth * 1.08,
        "e = {smooth} at mu 0, {rough} at mu 0.8"
    );
}

#[test]
fn sample_round_trips_exactly_and_restores_bit_identically() {
    let (sample, _) = sample20();
    let dir = scratch("roundtrip");
    let path = dir.join("sample.json");
    sample.write(&path).unwrap();
    let back = Sample::read(&path).unwrap();
    assert_eq!(&back, sample, "every number back bit for bit");
    let (engine, _) = restored(&back);
    let s: EngineState = engine.state();
    assert_eq!(s.bodies, sample.state.bodies);
    assert_eq!(s.links, sample.state.links);
    assert_eq!(s.contacts, sample.state.contacts);
}

#[test]
fn state_variables_by_hand() {
    let (sample, _) = sample20();
    let (mut engine, layout) = restored(sample);
    let v_s = layout.solid_per_tube * 20.0;
    let v_v = layout.void_per_tube;
    let total = 3.0 * v_s;
    let m = measure(&engine, &layout, total);
    assert_eq!(
        (m.breakage_ratio, m.broken_interfaces, m.fragments),
        (0.0, 0, 20)
    );
    assert!((m.void_ratio - 2.0).abs() < 1e-12);
    let expect = (total - v_s - 20.0 * v_v) / (v_s + 20.0 * v_v);
    assert!((m.modified_void_ratio - expect).abs() < 1e-12);
    // Break tubes 0 and 1 in two places (two fragments each) and tube 2 in one place (still one piece):
    // b = 2/20, V* = 18 V_v.
    let per_tube = 12;
    engine
        .restore(&with_broken(&engine, sample, &[0, 5, 12, 18, 24]))
        .unwrap();
    let m = measure(&engine, &layout, total);
    assert_eq!(m.broken_interfaces, 5);
    assert_eq!(m.primarily_broken, 2, "tube 2 has one crack only");
    assert_eq!(m.fragments, 22);
    assert!((m.breakage_ratio - 0.1).abs() < 1e-15);
    let expect = (total - v_s - 18.0 * v_v) / (v_s + 18.0 * v_v);
    assert!((m.modified_void_ratio - expect).abs() < 1e-12);
    assert!((m.bonded_fraction - (1.0 - 5.0 / (20.0 * per_tube as f64))).abs() < 1e-15);
    // Every tube broken: e* = e.
    let all: Vec<usize> = (0..20)
        .flat_map(|t| [t * per_tube, t * per_tube + 6])
        .collect();
    let state = with_broken(&engine, sample, &all);
    assert!(
        engine.restore(&state).is_err(),
        "broken interfaces cannot heal"
    );
    let (mut engine, _) = restored(sample);
    engine.restore(&state).unwrap();
    let m = measure(&engine, &layout, total);
    assert_eq!(m.breakage_ratio, 1.0);
    assert_eq!(m.modified_void_ratio, m.void_ratio);
}

/// The engine's state with exactly the interfaces `broken` broken (the sample has all intact, so link
/// i belongs to interface i / 4).
fn with_broken(engine: &Engine, sample: &Sample, broken: &[usize]) -> EngineState {
    let mut state = engine.state();
    // The interfaces broken here change which pairs the neighbour list holds: rebuild it.
    state.neighbours = None;
    state.broken_at = (0..state.broken_at.len())
        .map(|k| broken.contains(&k).then_some(0.0))
        .collect();
    state.links = sample
        .state
        .links
        .iter()
        .enumerate()
        .filter(|(i, _)| !broken.contains(&(i / 4)))
        .map(|(_, l)| *l)
        .collect();
    state
}

fn quick_oedometer() -> OedometerConfig {
    let mut cfg = OedometerConfig::default();
    let o = &mut cfg.oedometer;
    o.control = RateControl::Constant;
    o.plate_velocity = 0.5;
    o.max_plate_velocity = 0.5;
    o.output_every = 100;
    o.checkpoint_every = 1500;
    o.phases = vec![
        Phase::Load {
            until_strain: Some(0.01),
            until_stress: None,
        },
        Phase::Unload {
            until_stress: None,
            until_stress_fraction: None,
            until_strain: Some(0.005),
        },
        Phase::Load {
            until_strain: Some(0.02),
            until_stress: None,
        },
    ];
    cfg
}

#[test]
fn a_seat_phase_sets_h0_where_the_plate_reaches_the_seating_stress() {
    let (sample, _) = sample20();
    let seat = 2e4;
    let mut cfg = quick_oedometer();
    cfg.oedometer.phases.insert(
        0,
        Phase::Seat {
            stress: seat,
            approach: None,
        },
    );
    let dir = scratch("seat");
    let s = oedometer::run(&cfg, sample, &dir, &RunOptions::default()).unwrap();
    let cell = sample.cell().unwrap();
    assert_eq!(s.deposit_height_m, cell.top - cell.bottom);
    assert!(
        s.initial_height_m < s.deposit_height_m,
        "seated {} m, deposit {} m",
        s.initial_height_m,
        s.deposit_height_m
    );
    assert!(s.initial_void_ratio < s.deposit_void_ratio);
    // e0 at H0 on the same basis as the rows' e.
    let text = std::fs::read_to_string(dir.join("oedometer.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let (strain, stress, e, phase) = (1, 2, 5, 14);
    // The seating rows come first, with strains from H0 (negative) and stresses below the seat.
    let seating: Vec<&Vec<f64>> = rows.iter().filter(|r| r[phase] == 0.0).collect();
    assert!(seating.len() >= 2, "{} seating rows", seating.len());
    assert!(seating.iter().all(|r| r[strain] < 0.0 && r[stress] < seat));
    assert_eq!(rows[0][phase], 0.0);
    let first_test = rows.iter().find(|r| r[phase] == 1.0).unwrap();
    assert!(first_test[strain] >= 0.0 && first_test[strain] < 0.01);
    // e of the first seating row, carried back from e0 by the strain: (1 + e) = (1 + e0) exp(-strain).
    let r0 = &rows[0];
    let carried = (1.0 + s.initial_void_ratio) * (-r0[strain]).exp() - 1.0;
    assert!((carried - r0[e]).abs() < 1e-9, "{carried} vs {}", r0[e]);
    // The test's own strains count from H0: the final strain is the last load's target.
    assert!((s.final_strain - 0.02).abs() < 2e-3, "{}", s.final_strain);

    // Split inside the seat and resumed: the same bytes.
    let seat_steps = seating.last().unwrap()[15] as u64;
    assert_split_is_exact(&cfg, sample, &dir, seat_steps / 2 + 1, "seat-split");
}

/// Runs `cfg` stopped after `stop` steps in the scratch directory `name`, resumes it to the end, and
/// asserts that its rows and final checkpoint are those of the uninterrupted run in `straight`.
fn assert_split_is_exact(
    cfg: &OedometerConfig,
    sample: &Sample,
    straight: &Path,
    stop: u64,
    name: &str,
) {
    let split = scratch(name);
    let stopped = RunOptions {
        stop_after_steps: Some(stop),
        ..RunOptions::default()
    };
    assert!(
        oedometer::run(cfg, sample, &split, &stopped)
            .unwrap()
            .interrupted
    );
    let resume = RunOptions {
        resume: true,
        ..RunOptions::default()
    };
    oedometer::run(cfg, sample, &split, &resume).unwrap();
    for f in ["oedometer.csv", oedometer::CHECKPOINT_FILE] {
        assert!(
            std::fs::read(straight.join(f)).unwrap() == std::fs::read(split.join(f)).unwrap(),
            "{f} differs after a split at step {stop} ({name})"
        );
    }
}

#[test]
fn a_seat_approach_crosses_the_heap_at_its_speed_then_seats_at_the_plate_speed_and_resumes_exactly()
{
    let (sample, _) = sample20();
    let seat = 2e4;
    let with_seat = |approach: Option<Approach>| {
        let mut cfg = quick_oedometer();
        cfg.oedometer.plate_velocity = 0.1;
        cfg.oedometer.phases.insert(
            0,
            Phase::Seat {
                stress: seat,
                approach,
            },
        );
        cfg
    };
    let seat_rows = |dir: &Path| -> Vec<shellcrush::io::OedometerRow> {
        let rows = oedometer::read_series(&dir.join("oedometer.csv")).unwrap();
        rows.into_iter().filter(|r| r.phase == 0.0).collect()
    };
    let plain = scratch("approach-plain");
    oedometer::run(&with_seat(None), sample, &plain, &RunOptions::default()).unwrap();
    let cfg = with_seat(Some(Approach {
        velocity: 0.5,
        until_stress: seat / 10.0,
    }));
    let dir = scratch("approach");
    let s = oedometer::run(&cfg, sample, &dir, &RunOptions::default()).unwrap();
    assert!(s.initial_height_m < s.deposit_height_m);
    let (slow, fast) = (seat_rows(&plain), seat_rows(&dir));
    // The approach at five times the plate speed first, then the plate speed to the end of the seat.
    assert_eq!(fast[0].plate_velocity_m_s, -0.5);
    assert_eq!(fast.last().unwrap().plate_velocity_m_s, -0.1);
    assert!(
        fast.iter()
            .all(|r| [-0.5, -0.1].contains(&r.plate_velocity_m_s))
    );
    let approach_rows = fast
        .iter()
        .take_while(|r| r.plate_velocity_m_s == -0.5)
        .count();
    assert!(
        fast[approach_rows..]
            .iter()
            .all(|r| r.plate_velocity_m_s == -0.1),
        "the approach came back"
    );
    // Whether the approach also shortens the seat depends on the gap above the heap: this sample's
    // plate bears from its first rows at either speed, so the two seats end within a few rows of each
    // other, on either side as round-off has it (9,500 against 9,300 steps; 9,600 against 10,100 with
    // another summation order). Only the seat's speeds are this test's; the main job's dome is where
    // the approach saves steps.
    assert!(
        slow.iter().all(|r| r.plate_velocity_m_s == -0.1),
        "a seat without approach goes at the plate speed"
    );
    // Split inside the approach and resumed: the same bytes.
    let stop = fast[approach_rows / 2].step as u64 + 1;
    assert_split_is_exact(&cfg, sample, &dir, stop, "approach-split");
}

#[test]
fn resumed_run_equals_uninterrupted_run_bit_for_bit() {
    let (sample, _) = sample20();
    let cfg = quick_oedometer();
    let (a, b) = (scratch("straight"), scratch("resumed"));
    let opts = RunOptions::default();
    let sa = oedometer::run(&cfg, sample, &a, &opts).unwrap();
    assert!(!sa.interrupted && sa.steps > 3000, "{} steps", sa.steps);
    let stop = RunOptions {
        stop_after_steps: Some(3000),
        ..RunOptions::default()
    };
    let sb = oedometer::run(&cfg, sample, &b, &stop).unwrap();
    assert!(sb.interrupted && sb.steps == 3000);
    let resume = RunOptions {
        resume: true,
        ..RunOptions::default()
    };
    let sb = oedometer::run(&cfg, sample, &b, &resume).unwrap();
    assert_eq!(sb.steps, sa.steps);
    let read = |d: &Path, f: &str| std::fs::read(d.join(f)).unwrap();
    assert_eq!(
        read(&a, "oedometer.csv"),
        read(&b, "oedometer.csv"),
        "same rows, bit for bit"
    );
    assert_eq!(
        read(&a, oedometer::CHECKPOINT_FILE),
        read(&b, oedometer::CHECKPOINT_FILE),
        "same final state"
    );
}

/// A finished run resumed as it is changes nothing; taken further by appending a phase it continues from
/// its last checkpoint and ends where a run with the longer phase list from the start ends, bit for bit;
/// any other change is refused.
#[test]
fn a_finished_run_extended_by_a_phase_equals_the_longer_run() {
    let (sample, _) = sample20();
    let short = quick_oedometer();
    let mut long = short.clone();
    long.oedometer.phases.push(Phase::Load {
        until_strain: Some(0.03),
        until_stress: None,
    });
    let (a, b) = (scratch("long"), scratch("extended"));
    let sa = oedometer::run(&long, sample, &a, &RunOptions::default()).unwrap();
    oedometer::run(&short, sample, &b, &RunOptions::default()).unwrap();
    let resume = RunOptions {
        resume: true,
        ..RunOptions::default()
    };
    // Resuming the finished run changes nothing but rewrites its summary (a run killed between its
    // final checkpoint and its summary is completed that way).
    let read = |d: &Path, f: &str| std::fs::read(d.join(f)).unwrap();
    let (csv, cp) = (
        read(&b, "oedometer.csv"),
        read(&b, oedometer::CHECKPOINT_FILE),
    );
    std::fs::remove_file(b.join("summary.json")).unwrap();
    let again = oedometer::run(&short, sample, &b, &resume).unwrap();
    assert!(b.join("summary.json").exists() && !again.interrupted);
    assert_eq!(read(&b, "oedometer.csv"), csv);
    assert_eq!(read(&b, oedometer::CHECKPOINT_FILE), cp);
    let mut other = long.clone();
    other.oedometer.output_every = 200;
    let changed = oedometer::run(&other, sample, &b, &resume)
        .unwrap_err()
        .to_string();
    assert!(changed.contains("config differs"), "{changed}");
    let sb = oedometer::run(&long, sample, &b, &resume).unwrap();
    assert_eq!(sb.steps, sa.steps);
    assert_eq!(read(&a, "oedometer.csv"), read(&b, "oedometer.csv"));
    assert_eq!(
        read(&a, oedometer::CHECKPOINT_FILE),
        read(&b, oedometer::CHECKPOINT_FILE)
    );
}

fn oedometer_cli(name: &str, sample: &Path, toml: &str) -> Output {
    run_in(
        &scratch(name),
        "oedometer",
        toml,
        &["--sample".as_ref(), sample.as_os_str()],
    )
}

#[test]
fn bad_samples_and_tests_give_one_line_errors() {
    let (sample, _) = sample20();
    let dir = scratch("bad");
    let good = dir.join("sample.json");
    sample.write(&good).unwrap();
    let text = std::fs::read_to_string(&good).unwrap();
    let truncated = dir.join("truncated.json");
    std::fs::write(&truncated, &text[..text.len() / 2]).unwrap();
    let out = oedometer_cli("truncated", &truncated, "");
    assert_one_line_error(&out, &["truncated.json", "truncated"]);
    let other = dir.join("other.json");
    std::fs::write(
        &other,
        text.replacen("\"version\": 2", "\"version\": 99", 1),
    )
    .unwrap();
    assert_one_line_error(&oedometer_cli("version", &other, ""), &["version", "99"]);
    // Strain beyond what the geometry allows.
    let out = oedometer_cli(
        "strain",
        &good,
        "[oedometer]\nphases = [{ action = \"load\", until_strain = 5.0 }]\n",
    );
    assert_one_line_error(&out, &["phases[0].until_strain", "ln(1 + e0)"]);
    // A stress never reached before max_strain.
    let toml = "[oedometer]\ncontrol = \"constant\"\nplate_velocity = 0.5\nmax_plate_velocity = 0.5\nmax_strain = 0.004\noutput_every = 100\nphases = [{ action = \"load\", until_stress = 1e9 }]\n";
    let out = oedometer_cli("stress", &good, toml);
    assert_one_line_error(&out, &["until_stress", "not reached", "max_strain"]);
    let rows = std::fs::read_to_string(dir.parent().unwrap().join(format!(
        "shellcrush-oedo-{}-stress/out/oedometer.csv",
        std::process::id()
    )))
    .unwrap();
    assert!(
        rows.lines().count() > 2,
        "rows written before the error are kept"
    );
    // A cell too small for the tubes.
    let cfg = dir.join("deposit.toml");
    std::fs::write(&cfg, "[cell]\ndiameter = 0.02\n").unwrap();
    let out = bin()
        .args(["deposit", cfg.to_str().unwrap(), "--out"])
        .arg(dir.join("d"))
        .output()
        .unwrap();
    assert_one_line_error(&out, &["cell.diameter", "too small"]);
    // Unknown key.
    let out = oedometer_cli("key", &good, "[oedometer]\nplate_speed = 1.0\n");
    assert_one_line_error(&out, &["plate_speed"]);
}

#[test]
fn shipped_configs_validate() {
    for name in ["deposit-200.toml", "deposit-20.toml"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs")
            .join(name);
        let cfg: DepositConfig = shellcrush::config::load(Some(&path)).unwrap();
        cfg.validate().unwrap();
        assert_eq!(cfg.deposit.engine, DepositEngine::Rapier);
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/oedometer-200.toml");
    let _: OedometerConfig = shellcrush::config::load(Some(&path)).unwrap();
}

#[test]
fn killed_run_keeps_its_rows_and_checkpoint_and_resumes_to_the_same_result() {
    let (sample, _) = sample20();
    let dir = scratch("kill");
    let sample_path = dir.join("sample.json");
    sample.write(&sample_path).unwrap();
    let cfg = dir.join("oedometer.toml");
    std::fs::write(
        &cfg,
        "[oedometer]\ncontrol = \"constant\"\nplate_velocity = 0.5\nmax_plate_velocity = 0.5\noutput_every = 50\ncheckpoint_every = 400\nvtk_every = 300\nstress_levels = [1e3]\nphases = [{ action = \"load\", until_strain = 0.03 }]\n",
    )
    .unwrap();
    let args = |out: &str| {
        let mut c = bin();
        c.arg("oedometer")
            .arg(&cfg)
            .arg("--sample")
            .arg(&sample_path)
            .arg("--out")
            .arg(dir.join(out));
        c
    };
    assert!(args("straight").output().unwrap().status.success());
    let mut child = args("killed").spawn().unwrap();
    let checkpoint = dir.join("killed").join(oedometer::CHECKPOINT_FILE);
    let t0 = std::time::Instant::now();
    while !checkpoint.exists() {
        assert!(t0.elapsed().as_secs() < 60, "no checkpoint within a minute");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    std::thread::sleep(std::time::Duration::from_millis(100));
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run was killed before its end");
    // Every row written is whole, and the checkpoint is readable.
    let rows = std::fs::read_to_string(dir.join("killed/oedometer.csv")).unwrap();
    assert!(rows.ends_with('\n'));
    for line in rows.lines().skip(1) {
        assert_eq!(
            line.split(',').filter(|v| v.parse::<f64>().is_ok()).count(),
            <shellcrush::io::OedometerRow as shellcrush::io::Row>::COLUMNS.len(),
            "{line}"
        );
    }
    let _ = common::read_checkpoint(&dir.join("killed"));
    let out = args("killed").arg("--resume").output().unwrap();
    assert_success(&out);
    let read = |d: &str, f: &str| std::fs::read(dir.join(d).join(f)).unwrap();
    assert_eq!(
        read("straight", "oedometer.csv"),
        read("killed", "oedometer.csv")
    );
    assert_eq!(
        read("straight", oedometer::CHECKPOINT_FILE),
        read("killed", oedometer::CHECKPOINT_FILE)
    );
    // The ParaView series of the resumed run lists the same snapshots, each written once.
    assert_eq!(
        read("straight", "oedometer.pvd"),
        read("killed", "oedometer.pvd")
    );
    for name in [
        "oedometer_stress_strain",
        "oedometer_stress_strain_linear",
        "oedometer_breakage",
        "oedometer_void_ratios",
        "grading_0.001MPa",
        "orientation_0.001MPa",
        "link_strengths_weibull",
        "link_strengths_weibull_linearised",
    ] {
        assert_figure(&dir.join("killed"), name);
    }
    let run: serde_json::Value = serde_json::from_slice(&read("killed", "run.json")).unwrap();
    assert_eq!(run["exit_status"], "ok");
    assert_eq!(run["command"], "oedometer");
    assert_eq!(run["config"]["oedometer"]["vtk_every"], 300);
    // A series written by a version with other columns (same length) cannot take this version's rows.
    let csv = dir.join("killed/oedometer.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    std::fs::write(
        &csv,
        text.replacen("inertial_number_paper", "inertial_number_older", 1),
    )
    .unwrap();
    let out = args("killed").arg("--resume").output().unwrap();
    assert_one_line_error(&out, &["oedometer.csv", "columns", "another version"]);
}

/// The named columns of a CSV file, row by row (through the program's own CSV reader).
fn csv_columns(path: &Path, names: &[&str]) -> Vec<Vec<f64>> {
    let table = shellcrush::io::Table::read(path).unwrap();
    let columns: Vec<Vec<f64>> = names.iter().map(|n| table.column(n).unwrap()).collect();
    (0..columns[0].len())
        .map(|k| columns.iter().map(|c| c[k]).collect())
        .collect()
}

#[test]
fn inertial_control_holds_the_chosen_inertial_number() {
    use shellcrush::analysis::inertial_number::InertialNumber;
    let (sample, _) = sample20();
    for (kind, column, target) in [
        (InertialNumber::Paper, "inertial_number_paper", 1e-3),
        (InertialNumber::Dimensionless, "inertial_number", 1e-2),
    ] {
        let mut cfg = OedometerConfig::default();
        let o = &mut cfg.oedometer;
        o.control = RateControl::Inertial;
        o.inertial_number = kind;
        o.inertial_target = target;
        o.plate_velocity = 0.2;
        o.min_plate_velocity = 1e-3;
        o.max_plate_velocity = 0.5;
        o.output_every = 100;
        o.phases = vec![Phase::Load {
            until_strain: Some(0.02),
            until_stress: None,
        }];
        let dir = scratch(&format!("inertial-{column}"));
        oedometer::run(&cfg, sample, &dir, &RunOptions::default()).unwrap();
        let rows = csv_columns(&dir.join("oedometer.csv"), &[column, "plate_velocity_m_s"]);
        // The second half, after the speed has followed the stress (5 % per output step at most).
        let late = &rows[rows.len() / 2..];
        assert!(late.len() > 20, "{} rows", rows.len());
        // The median: a row where the plate has just lost its last contact has I = inf.
        let mut values: Vec<f64> = late.iter().map(|r| r[0]).collect();
        values.sort_by(f64::total_cmp);
        let median = values[values.len() / 2];
        assert!(
            (median / target - 1.0).abs() < 0.25,
            "{kind:?}: median {column} {median:.3e} against the target {target:e}"
        );
        // The speed moved away from its start and stayed inside its bounds: the controller set it.
        let speed = late.last().unwrap()[1].abs();
        assert!(
            (speed / 0.2 - 1.0).abs() > 0.2 && speed < 0.5 && speed > 1e-3,
            "{kind:?}: final speed {speed} m/s"
        );
    }
}

#[test]
fn servo_holds_the_top_stress() {
    let (sample, _) = sample20();
    let mut cfg = OedometerConfig::default();
    let o = &mut cfg.oedometer;
    o.control = RateControl::Constant;
    o.plate_velocity = 0.2;
    o.output_every = 50;
    o.servo_gain = 5e-6;
    o.phases = vec![
        Phase::Load {
            until_strain: None,
            until_stress: Some(2e4),
        },
        Phase::Hold {
            stress: 2e4,
            duration: 0.01,
        },
    ];
    let dir = scratch("servo");
    oedometer::run(&cfg, sample, &dir, &RunOptions::default()).unwrap();
    let rows = csv_columns(
        &dir.join("oedometer.csv"),
        &["time_s", "stress_top_pa", "phase"],
    );
    let hold: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r[2] == 1.0)
        .map(|r| (r[0], r[1]))
        .collect();
    let t0 = hold[0].0;
    let late: Vec<f64> = hold
        .iter()
        .filter(|h| h.0 > t0 + 0.005)
        .map(|h| h.1)
        .collect();
    assert!(late.len() > 10);
    for s in &late {
        assert!(
            (s / 2e4 - 1.0).abs() < 0.05,
            "stress {s} Pa during the second half of the hold"
        );
    }
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    assert!((mean / 2e4 - 1.0).abs() < 0.01, "mean stress {mean} Pa");
}

#[test]
fn predict_writes_the_analytic_curve() {
    let dir = scratch("predict");
    let path = dir.join("prediction.csv");
    let out = bin()
        .args([
            "predict",
            "--e0",
            "2.0",
            "--tube-void-ratio",
            "1.062",
            "--slope",
            "2",
            "--out",
        ])
        .arg(&path)
        .output()
        .unwrap();
    assert_success(&out);
    let text = std::fs::read_to_string(&path).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 141);
    assert!(
        (rows[0][3] - 0.938 / 2.062).abs() < 1e-12,
        "e*(0) = (e0 - E0)/(1 + E0)"
    );
    let last = rows.last().unwrap();
    assert_eq!((last[0], last[1]), (0.7, 1.0));
    assert_eq!(last[3], last[2], "e* = e once b = 1");
    // The maximum of e* lies where b reaches 1 (strain 0.5 for a slope of 2).
    let max = rows.iter().max_by(|a, b| a[3].total_cmp(&b[3])).unwrap();
    assert!((max[0] - 0.5).abs() < 0.006, "max e* at strain {}", max[0]);
    let missing = bin().args(["predict"]).output().unwrap();
    assert_one_line_error(&missing, &["--e0"]);
}

#[test]
fn oedometer_starts_from_the_sample_state_at_time_zero() {
    let (sample, _) = sample20();
    let dir = scratch("start");
    let opts = RunOptions {
        stop_after_steps: Some(0),
        ..RunOptions::default()
    };
    let s = oedometer::run(&quick_oedometer(), sample, &dir, &opts).unwrap();
    assert!(s.interrupted && s.steps == 0);
    let cp = common::read_checkpoint(&dir);
    let state: EngineState = serde_json::from_value(cp["state"].clone()).unwrap();
    assert_eq!((state.time, state.steps), (0.0, 0));
    assert_eq!(
        state.bodies, sample.state.bodies,
        "positions, velocities, spins and resultants"
    );
    assert_eq!(state.links, sample.state.links, "link springs");
    assert_eq!(state.contacts, sample.state.contacts, "contact springs");
    let rows = std::fs::read_to_string(dir.join("oedometer.csv")).unwrap();
    let first: Vec<f64> = rows
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(
        (first[0], first[1]),
        (0.0, 0.0),
        "time and strain start at zero"
    );
}
