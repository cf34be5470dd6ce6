//! What people look at: the ParaView series read back by an independent reader (the VTK library, from
//! Python), the figures of the single-shell tests, run.json, and outputs untouched by progress display.

mod common;

use common::{assert_figure, assert_success, bin};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shellcrush-outputs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `shellcrush COMMAND CONFIG --out DIR EXTRA...` with `toml` as the config; returns stdout and
/// stderr.
fn run(dir: &Path, command: &str, toml: &str, extra: &[&str]) -> (String, String) {
    let cfg = dir.join("config.toml");
    std::fs::write(&cfg, toml).unwrap();
    let out = bin()
        .arg(command)
        .arg(&cfg)
        .arg("--out")
        .arg(dir.join("run"))
        .args(extra)
        .output()
        .unwrap();
    assert_success(&out);
    (
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

/// Set to 1 (as .ci/run does) to make the VTK check fail where Python's vtk is missing instead of
/// skipping it: CI must never skip it, a user's plain `cargo test` need not install it.
const REQUIRE_VTK: &str = "SHELLCRUSH_REQUIRE_VTK";

/// The datasets of a collection as the Python VTK library reads them; None (the check skipped, said in
/// one line) where python3 or its vtk package is missing and REQUIRE_VTK is not 1.
fn read_with_vtk(pvd: &Path) -> Option<Vec<serde_json::Value>> {
    let required = std::env::var(REQUIRE_VTK).is_ok_and(|v| v == "1");
    let vtk_found = Command::new("python3")
        .args(["-c", "import vtk"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !vtk_found && !required {
        // Straight to stderr, past the test harness's capture, so that the skip is seen.
        writeln!(
            std::io::stderr(),
            "VTK check skipped: Python's vtk not found (pip install -r tests/python/requirements.txt, then {REQUIRE_VTK}=1 makes it required, as .ci/run does)"
        )
        .unwrap();
        return None;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/vtk_check.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg(pvd)
        .output()
        .unwrap_or_else(|e| panic!("python3 is needed for the VTK check: {e}"));
    assert!(
        out.status.success(),
        "the VTK check needs Python's vtk package (pip install -r tests/python/requirements.txt, as .ci/run does): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(serde_json::from_slice(&out.stdout).unwrap())
}

#[test]
fn urc_series_reads_back_in_vtk_with_its_counts_and_values() {
    let dir = scratch("vtk");
    let (stdout, stderr) = run(&dir, "urc", "[urc]\nvtk_every = 40000\n", &[]);
    let run_dir = dir.join("run");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap())
            .unwrap();
    let steps = summary["steps"].as_u64().unwrap();
    if let Some(sets) = read_with_vtk(&run_dir.join("urc.pvd")) {
        assert_urc_series(&sets, steps, &format!("{stdout}{stderr}"));
    }
    assert_figure(&run_dir, "urc_force_displacement");
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("run.json")).unwrap()).unwrap();
    assert_eq!(record["exit_status"], "ok");
    assert_eq!(record["steps"].as_u64(), Some(steps));
    assert_eq!(record["config"]["urc"]["vtk_every"], 40000);
    assert!(record["machine_cores"].as_u64().unwrap() >= 1);
    assert!(record["started"].as_str().unwrap().ends_with('Z'));
    assert!(
        record["program_version"]
            .as_str()
            .unwrap()
            .starts_with(env!("CARGO_PKG_VERSION"))
    );
}

/// The URC run's ParaView series as VTK reads it: sectors, links and plates at every snapshot of
/// `steps` (every 40,000).
fn assert_urc_series(sets: &[serde_json::Value], steps: u64, log: &str) {
    let snapshots = 1 + steps / 40_000;
    assert_eq!(sets.len() as u64, 3 * snapshots, "{log}");
    let mut last_time = -1.0;
    for (k, s) in sets.iter().enumerate() {
        assert_eq!(s["part"], (k % 3) as u64);
        let t = s["timestep"].as_f64().unwrap();
        assert!(t >= last_time);
        last_time = t;
        match k % 3 {
            0 => {
                // 12 sectors of 8 core vertices and 6 faces.
                assert_eq!(s["class"], "vtkUnstructuredGrid");
                assert_eq!(
                    (s["points"].as_u64(), s["cells"].as_u64()),
                    (Some(96), Some(72))
                );
                let a = &s["arrays"];
                assert_eq!(
                    (a["sector"]["min"].as_f64(), a["sector"]["max"].as_f64()),
                    (Some(0.0), Some(11.0))
                );
                assert_eq!(
                    (a["cluster"]["min"].as_f64(), a["cluster"]["max"].as_f64()),
                    (Some(0.0), Some(0.0))
                );
                assert_eq!(a["velocity"]["components"], 3);
                assert_eq!(a["velocity"]["tuples"], 72);
                if k == 0 {
                    assert_eq!(a["cluster_intact"]["min"].as_f64(), Some(1.0));
                    assert_eq!(a["fragment"]["max"].as_f64(), Some(0.0));
                    // The tube: outer diameter 20 mm, the core 0.5 mm inside.
                    let b: Vec<f64> = serde_json::from_value(s["bounds"].clone()).unwrap();
                    assert!((b[1] - b[0] - 0.019).abs() < 1e-4, "{b:?}");
                }
            }
            1 => {
                assert_eq!(s["class"], "vtkPolyData");
                let lines = s["lines"].as_u64().unwrap();
                assert_eq!(lines, s["arrays"]["kind"]["tuples"].as_u64().unwrap());
                if k == 1 {
                    // The 48 links of the intact tube, none yielding.
                    assert_eq!(s["arrays"]["kind"]["counts"]["0"], 48);
                    assert!(s["arrays"]["yield_value"]["max"].as_f64().unwrap() < 0.0);
                }
            }
            _ => {
                assert_eq!(s["class"], "vtkPolyData");
                assert_eq!(s["polys"], 2, "two plates");
            }
        }
    }
    // After the primary breakage the last snapshot holds broken interfaces: fewer links.
    let last = &sets[sets.len() - 2];
    assert!(
        last["arrays"]["kind"]["max"].as_f64().unwrap() >= 1.0,
        "contacts appear after breakage"
    );
}

#[test]
fn shear_draws_its_figure() {
    let dir = scratch("shear");
    run(&dir, "shear", "", &[]);
    assert_figure(&dir.join("run"), "shear_force_displacement");
}

#[test]
fn progress_never_reaches_piped_outputs() {
    for mode in [&[][..], &["--quiet"][..], &["--verbose"][..]] {
        let dir = scratch(&format!("progress{}", mode.len()));
        let (stdout, stderr) = run(&dir, "urc", "", mode);
        // Not a terminal: no bar, no escape sequences, nothing on stderr for a run this short.
        assert!(
            !stdout.contains('\u{1b}') && !stdout.contains('\r'),
            "{stdout}"
        );
        assert!(stderr.is_empty(), "{mode:?}: {stderr}");
        let csv = std::fs::read_to_string(dir.join("run/urc.csv")).unwrap();
        let width = csv.lines().next().unwrap().split(',').count();
        for line in csv.lines().skip(1) {
            assert_eq!(
                line.split(',').filter(|v| v.parse::<f64>().is_ok()).count(),
                width,
                "{line}"
            );
        }
        let _: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("run/summary.json")).unwrap())
                .unwrap();
    }
}

#[test]
fn plot_redraws_a_run_and_refuses_an_empty_directory() {
    let dir = scratch("plot");
    run(&dir, "urc", "", &[]);
    std::fs::remove_dir_all(dir.join("run/plots")).unwrap();
    let out = bin().arg("plot").arg(dir.join("run")).output().unwrap();
    assert_success(&out);
    assert_figure(&dir.join("run"), "urc_force_displacement");
    let empty = scratch("plot-empty");
    let out = bin().arg("plot").arg(&empty).output().unwrap();
    common::assert_one_line_error(&out, &["no output to plot"]);
}
