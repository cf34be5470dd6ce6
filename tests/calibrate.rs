//! Calibration: the stiffness root finder on the reduced URC case, the whole `calibrate` command and
//! its includable parameter file, the synthetic data's provenance, and one-line errors for bad inputs.

mod common;
use common::{assert_figure, assert_one_line_error, assert_success, bin};
use shellcrush::calibrate::config::CalibrationConfig;
use shellcrush::calibrate::shell_tests::{TrialLinks, find_link_stiffness, run_urc};
use shellcrush::config::{LinkConfig, load};
use shellcrush::protocols::oedometer::OedometerConfig;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shellcrush-cal-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The reduced URC case: the default 12-sector, 20 mm shell.
fn reduced(dir: &Path, extra: &str) -> PathBuf {
    let cfg = dir.join("calibration.toml");
    std::fs::write(
        &cfg,
        format!(
            "[measurements]\nurc_csv = \"shells.csv\"\nshear_failure_force = 2000.0\n{extra}\n[urc]\nstop_fragments = 2\n"
        ),
    )
    .unwrap();
    cfg
}

fn shells_csv(dir: &Path, rows: &str) {
    std::fs::write(
        dir.join("shells.csv"),
        format!("shell,peak_force_n,displacement_at_peak_m\n{rows}"),
    )
    .unwrap();
}

/// Runs `shellcrush calibrate` on `reduced(dir, extra)` with outputs in DIR/out.
fn calibrate_cli(dir: &Path, extra: &str) -> std::process::Output {
    bin()
        .arg("calibrate")
        .arg(reduced(dir, extra))
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap()
}

const TEN_SHELLS: &str = "1,101,1.6e-4\n2,115,1.9e-4\n3,122,1.8e-4\n4,96,1.5e-4\n5,131,2.1e-4\n6,140,2.0e-4\n7,109,1.7e-4\n8,125,1.9e-4\n9,118,1.8e-4\n10,88,1.4e-4\n";

#[test]
fn the_root_finder_reaches_a_target_urc_stiffness() {
    let dir = scratch("root");
    shells_csv(&dir, TEN_SHELLS);
    let cfg: CalibrationConfig =
        shellcrush::calibrate::load(&reduced(&dir, "[calibrate]\nstiffness_tolerance = 0.002\n"))
            .unwrap();
    let start = TrialLinks {
        k_normal: 5.5e6,
        strength_normal: 85.0,
        strength_tangential: 250.0,
    };
    // The starting stiffness, then a target 35 % above it: k_I must move well away from its start.
    let first = run_urc(&cfg, start, &dir.join("first")).unwrap();
    let target = 1.35 * first.stiffness_n_per_m;
    let s = find_link_stiffness(&cfg, start, target, &dir.join("search")).unwrap();
    let best = s.best();
    assert!(
        (best.stiffness_n_per_m / target - 1.0).abs() <= 0.002,
        "{:?}",
        s.runs
    );
    assert!(s.runs.len() >= 2 && s.runs.len() <= cfg.calibrate.max_urc_runs);
    // The plates' contacts are in series with the links: K grows less than in proportion to k_I.
    assert!(best.links.k_normal > 1.35 * 5.5e6, "{:?}", best.links);
    // An independent run at the k_I found gives the same stiffness (the search reports what it ran).
    let again = run_urc(&cfg, best.links, &dir.join("again")).unwrap();
    assert_eq!(again.stiffness_n_per_m, best.stiffness_n_per_m);
}

#[test]
fn calibrate_writes_an_includable_parameter_file_and_its_report() {
    let dir = scratch("whole");
    shells_csv(&dir, TEN_SHELLS);
    let cfg = reduced(&dir, "[calibrate]\nbootstrap_replicates = 200\n");
    let out = bin()
        .args(["--quiet", "calibrate"])
        .arg(&cfg)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_success(&out);
    let o = dir.join("out");
    let cal: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("calibration.json")).unwrap())
            .unwrap();
    let c = &cal["calibrated"];
    let num = |v: &serde_json::Value| v.as_f64().unwrap();
    // f_II* = 2000 N / (2 cracks x 4 links).
    assert_eq!(num(&c["strength_tangential"]), 250.0);
    // alpha is the solution run's peak over its f_I*, and the mean-f_I* URC peaks at the mean F_I.
    let alpha = num(&c["alpha"]);
    assert!(alpha > 1.0 && alpha < 2.0, "{alpha}");
    let mean_f = 1145.0 / 10.0;
    let v = num(&cal["verification"]["peak_force_n"]);
    assert!((v / mean_f - 1.0).abs() < 0.02, "{v} vs {mean_f}");
    // The parameter file, included by an oedometer config, gives exactly the calibrated links.
    std::fs::write(
        o.join("oedometer.toml"),
        "include = \"parameters.toml\"\n[oedometer]\noutput_every = 500\n",
    )
    .unwrap();
    let oed: OedometerConfig = load(Some(&o.join("oedometer.toml"))).unwrap();
    let l: &LinkConfig = &oed.links;
    assert_eq!(l.k_normal, num(&c["k_normal"]));
    assert_eq!(l.strength_normal, num(&c["strength_normal_scale"]));
    assert_eq!(l.weibull_modulus, Some(num(&c["strength_normal_modulus"])));
    assert_eq!(l.strength_tangential, Some(250.0));
    assert_eq!((l.reference_n_circ, l.reference_n_axial), (12, 1));
    assert_eq!(oed.oedometer.output_every, 500);
    let report = std::fs::read_to_string(o.join("report.md")).unwrap();
    for needle in ["Hazen", "profile likelihood", "Brent", "alpha", "| f_II* |"] {
        assert!(report.contains(needle), "report lacks {needle}");
    }
    for fig in [
        "peak_force_weibull",
        "peak_force_weibull_linearised",
        "link_strength_weibull",
        "urc_calibration",
        "shear_check",
    ] {
        assert_figure(&o, fig);
    }
}

#[test]
fn the_shipped_synthetic_shells_are_redrawn_from_their_seed() {
    let dir = scratch("synthetic");
    let path = dir.join("shells.csv");
    let out = bin()
        .args(["synthetic-shells", "--out"])
        .arg(&path)
        .output()
        .unwrap();
    assert_success(&out);
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("calibration/urc-shells.csv");
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        std::fs::read_to_string(&shipped).unwrap(),
        "calibration/urc-shells.csv is not what its header says"
    );
    let text = std::fs::read_to_string(&shipped).unwrap();
    assert!(text.starts_with("# SYNTHETIC DATA, NOT MEASUREMENTS"));
    assert_eq!(
        text.lines().filter(|l| !l.starts_with('#')).count(),
        52,
        "header + 51 shells"
    );
}

#[test]
fn bad_measurements_give_one_line_errors_naming_the_row_or_column() {
    let cases: [(&str, &str, &[&str]); 4] = [
        (
            "missing",
            "shell,force\n1,100\n",
            &["peak_force_n", "force"],
        ),
        (
            "negative",
            "peak_force_n\n100\n110\n-5\n120\n130\n",
            &["shell 3", "positive"],
        ),
        (
            "text",
            "peak_force_n\n100\n110\n120\nlots\n130\n",
            &["shell 4", "not a number"],
        ),
        (
            "few",
            "peak_force_n\n100\n110\n120\n",
            &["3 shell(s)", "at least 5"],
        ),
    ];
    for (name, csv, needles) in cases {
        let dir = scratch(name);
        std::fs::write(dir.join("shells.csv"), csv).unwrap();
        let out = calibrate_cli(&dir, "");
        assert_one_line_error(&out, needles);
    }
    // Without displacements the stiffness is unknown unless given.
    let dir = scratch("nodisp");
    std::fs::write(
        dir.join("shells.csv"),
        "peak_force_n\n100\n110\n120\n130\n140\n",
    )
    .unwrap();
    let out = calibrate_cli(&dir, "");
    assert_one_line_error(
        &out,
        &["displacement_at_peak_m", "calibrate.target_stiffness"],
    );
    // An unknown key names itself.
    let out = calibrate_cli(&dir, "[calibrate]\nstifness_tolerance = 0.01\n");
    assert_one_line_error(&out, &["stifness_tolerance"]);
}
