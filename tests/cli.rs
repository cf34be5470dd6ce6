//! The command line: the default run and its outputs, and one-line errors for bad inputs.

mod common;
use common::{assert_one_line_error, assert_success, bin, run_in};
use shellcrush::config::Model;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Output;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shellcrush-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn run_with_config(name: &str, command: &str, toml: &str) -> Output {
    run_in(&scratch(name), command, toml, &[])
}

#[test]
fn unknown_key_is_rejected_with_its_name_and_line() {
    let out = run_with_config(
        "unknown",
        "urc",
        "[tube]\nouter_diameter = 0.02\nouter_diamter = 0.02\n",
    );
    assert_one_line_error(&out, &["outer_diamter", ":3:"]);
}

#[test]
fn negative_stiffness_is_rejected() {
    let out = run_with_config("kneg", "urc", "[links]\nk_normal = -5.5e6\n");
    assert_one_line_error(&out, &["links.k_normal"]);
    let out = run_with_config(
        "kcontact",
        "shear",
        "[contact.sector]\nkn = -1.0\nkt = 5.5e6\nmu = 0.3\n",
    );
    assert_one_line_error(&out, &["contact.sector.kn"]);
}

#[test]
fn sphere_radius_of_half_the_wall_is_rejected() {
    let out = run_with_config(
        "radius",
        "urc",
        "[tube]\nwall_thickness = 0.0024\nsphere_radius = 0.0012\n",
    );
    assert_one_line_error(&out, &["tube.sphere_radius", "wall_thickness/2"]);
}

#[test]
fn time_step_above_critical_is_rejected_with_both_numbers() {
    let out = run_with_config("dt", "urc", "[engine]\ndt = 1e-4\n");
    assert_one_line_error(&out, &["engine.dt", "1e-4", "critical time step", "auto"]);
}

#[test]
fn contradicting_or_useless_settings_are_rejected() {
    let out = run_with_config("dtsafety", "urc", "[engine]\ndt = 1e-7\ndt_safety = 0.5\n");
    assert_one_line_error(&out, &["engine.dt_safety"]);
    let out = run_with_config("seed", "urc", "[links]\nseed = 3\n");
    assert_one_line_error(&out, &["links.seed", "weibull_modulus"]);
    let out = run_with_config("frag1", "urc", "[urc]\nstop_fragments = 1\n");
    assert_one_line_error(&out, &["urc.stop_fragments"]);
    let out = run_with_config(
        "collapse",
        "shear",
        "[shear]\ncollapse_force_fraction = nan\n",
    );
    assert_one_line_error(&out, &["shear.collapse_force_fraction"]);
    let out = run_with_config("odd", "shear", "[tube]\nn_circ = 13\n");
    assert_one_line_error(&out, &["tube.n_circ", "odd"]);
    let out = run_with_config("oddurc", "urc", "[tube]\nn_circ = 11\n");
    assert_one_line_error(&out, &["tube.n_circ", "odd"]);
}

#[test]
fn missing_config_file_is_reported() {
    let out = bin()
        .args(["urc", "/nonexistent/urc.toml"])
        .output()
        .unwrap();
    assert_one_line_error(&out, &["cannot read config", "/nonexistent/urc.toml"]);
}

/// The model of a shipped config passes validation.
fn check_model(file: &str, m: Model) {
    m.engine_params().unwrap_or_else(|e| panic!("{file}: {e}"));
    m.strength_model().unwrap_or_else(|e| panic!("{file}: {e}"));
}

#[test]
fn shipped_configs_parse_and_validate() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for f in [
        "calibration/urc.toml",
        "calibration/urc-sector.toml",
        "calibration/urc-24.toml",
    ] {
        let text = std::fs::read_to_string(root.join(f)).unwrap();
        let c: shellcrush::protocols::urc::UrcConfig =
            toml::from_str(&text).unwrap_or_else(|e| panic!("{f}: {e}"));
        check_model(f, c.model());
    }
    for f in ["calibration/shear.toml", "calibration/shear-mode2.toml"] {
        let text = std::fs::read_to_string(root.join(f)).unwrap();
        let c: shellcrush::protocols::shear::ShearConfig =
            toml::from_str(&text).unwrap_or_else(|e| panic!("{f}: {e}"));
        check_model(f, c.model());
    }
}

#[test]
fn default_urc_run_writes_the_documented_outputs() {
    // In a directory whose name is not UTF-8: its run record holds it, lossily.
    let dir = scratch("default").join(<OsStr as std::os::unix::ffi::OsStrExt>::from_bytes(
        b"out-\xff",
    ));
    let out = bin().arg("urc").arg("--out").arg(&dir).output().unwrap();
    assert_success(&out);
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    assert!(
        record["arguments"][3]
            .as_str()
            .unwrap()
            .ends_with("out-\u{fffd}"),
        "{}",
        record["arguments"]
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("peak force"), "{stdout}");
    let csv = std::fs::read_to_string(dir.join("urc.csv")).unwrap();
    assert_eq!(
        csv.lines().next().unwrap(),
        "time_s,displacement_m,force_top_n,force_bottom_n,broken_interfaces,kinetic_energy_j"
    );
    assert!(csv.lines().count() > 100);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "peak_force_n",
        "displacement_at_peak_m",
        "stiffness_n_per_m",
        "alpha",
        "broken_interfaces",
        "fragments",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(summary["fragments"], 4);
}

/// `bench` on the one-tube scene: one documented line per link state and thread count, a stage line,
/// and the same records in the JSON report with the machine.
#[test]
fn bench_prints_its_performance_lines_and_json() {
    let dir = scratch("bench");
    let json = dir.join("bench.json");
    let out = bin()
        .args(["bench", "--scenes", "urc", "--thread-counts", "1,2"])
        .args([
            "--steps",
            "2000",
            "--repeats",
            "3",
            "--warmup",
            "100",
            "--json",
        ])
        .arg(&json)
        .output()
        .unwrap();
    assert_success(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("cores"), "no machine line: {text}");
    let lines: Vec<&str> = text.lines().filter(|l| l.starts_with("urc ")).collect();
    assert_eq!(lines.len(), 4, "{text}");
    for field in [
        "threads",
        "bodies 12",
        "links",
        "active sub-contacts",
        "neighbour entries",
        "3 x 2000 steps",
        "ms/step",
        "steps/s",
        "simulated s/wall s",
        "body-steps/s",
        "sub-contact-steps/s",
        "rebuild",
        "B/body",
    ] {
        assert!(
            lines[0].contains(field),
            "'{field}' missing from: {}",
            lines[0]
        );
    }
    assert!(lines[1].contains("vs 1 thread"), "{}", lines[1]);
    assert_eq!(text.matches("ms/step by stage").count(), 4, "{text}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let records = report["records"].as_array().unwrap();
    assert_eq!(records.len(), 4);
    assert!(report["machine"]["cores"].as_u64().unwrap() >= 1);
    // An intact tube under the plates carries its 48 links and touches both plates.
    assert_eq!(records[0]["links"], 48);
    assert!(records[0]["active_sub_contacts"].as_u64().unwrap() > 0);
    assert!(records[0]["ms_per_step"].as_f64().unwrap() > 0.0);
    for r in records {
        let (dt, rate) = (
            r["dt_s"].as_f64().unwrap(),
            r["steps_per_s"].as_f64().unwrap(),
        );
        let simulated = r["simulated_s_per_wall_s"].as_f64().unwrap();
        assert!((simulated / (dt * rate) - 1.0).abs() < 1e-12, "{r}");
    }
    assert_eq!(records[2]["bonds"], "broken");
    assert_eq!(records[2]["links"], 0);
}

/// A reader that goes away (`shellcrush urc | head -1`) ends the program quietly, without a panic.
/// A stdout on a full disk ends the run with one line and status 1, not a panic's backtrace.
#[test]
fn a_full_stdout_is_one_line_not_a_panic() {
    let dir = scratch("full");
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = bin()
        .args(["--quiet", "urc", "--out"])
        .arg(dir.join("out"))
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_one_line_error(&out, &["stdout", "No space left"]);
}

#[test]
fn a_closed_stdout_ends_the_run_without_a_panic() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    let dir = scratch("pipe");
    let mut child = bin()
        .args(["--quiet", "urc", "--out"])
        .arg(dir.join("out"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("urc: peak force"), "{first}");
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_wall_time_limit_that_is_no_duration_is_rejected() {
    for (k, minutes) in ["0", "-5", "1e300", "nan"].iter().enumerate() {
        let arg = format!("--stop-after-minutes={minutes}");
        let out = run_in(
            &scratch(&format!("minutes-{k}")),
            "oedometer",
            "",
            &[OsStr::new(&arg)],
        );
        assert_one_line_error(&out, &["--stop-after-minutes"]);
    }
}

#[test]
fn sigterm_checkpoints_the_oedometer_and_a_resume_writes_the_uninterrupted_rows() {
    use shellcrush::config::load;
    use shellcrush::protocols::deposit::{self, DepositConfig};
    use std::process::Stdio;
    let dir = scratch("sigterm");
    let cfg: DepositConfig = load(Some(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/deposit-20.toml"),
    ))
    .unwrap();
    deposit::run(&cfg, Some(&dir.join("deposit")), false).unwrap();
    let sample = dir.join("deposit").join("sample.json");
    // About 7,000 steps of 20 tubes, no regular checkpoint: only the signal writes one.
    let config = dir.join("oedometer.toml");
    std::fs::write(
        &config,
        "[oedometer]\ncontrol = \"constant\"\nplate_velocity = 0.5\nmax_plate_velocity = 0.5\n\
         output_every = 100\ncheckpoint_every = 0\nstress_levels = [0.14e6]\n\
         phases = [{ action = \"load\", until_strain = 0.045 }]\n",
    )
    .unwrap();
    let oedometer = |out: &str| {
        let mut c = bin();
        c.arg("--quiet")
            .arg("oedometer")
            .arg(&config)
            .arg("--sample")
            .arg(&sample)
            .arg("--out")
            .arg(dir.join(out));
        c
    };
    let straight = oedometer("straight").output().unwrap();
    assert_success(&straight);

    let child = oedometer("cut")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Signalled once it writes rows, at a step nobody chose.
    let csv = dir.join("cut").join("oedometer.csv");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 3 {
        assert!(started.elapsed().as_secs() < 120, "no rows after 2 minutes");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // SAFETY: kill(2) on the child's pid, which has not been waited for.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let cut = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&cut.stderr);
    assert_eq!(cut.status.code(), Some(143), "{err}");
    let line = err
        .lines()
        .find(|l| l.contains("stopped by SIGTERM after writing its checkpoint at step"))
        .unwrap_or_else(|| panic!("no stop line in: {err}"));
    let step: u64 = line
        .split("at step ")
        .nth(1)
        .and_then(|t| t.split(';').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no step in: {line}"));
    let summary = std::fs::read_to_string(dir.join("straight").join("summary.json")).unwrap();
    let total = serde_json::from_str::<serde_json::Value>(&summary).unwrap()["steps"].as_u64();
    assert!(
        step > 0 && Some(step) < total,
        "stopped at {step} of {total:?}"
    );
    assert!(dir.join("cut").join("checkpoint.cbor.zst").exists());

    let resumed = oedometer("cut").arg("--resume").output().unwrap();
    assert_success(&resumed);
    let bytes = |run: &str| std::fs::read(dir.join(run).join("oedometer.csv")).unwrap();
    assert!(
        bytes("straight") == bytes("cut"),
        "rows after a SIGTERM at step {step} and a resume differ from the uninterrupted run"
    );
    let state = |run: &str| common::read_checkpoint(&dir.join(run))["state"].clone();
    assert!(state("straight") == state("cut"), "final state differs");

    // A run without --sample killed after its deposit, before the compression's first checkpoint:
    // --resume starts the compression from OUT/deposit and writes the uninterrupted rows.
    std::fs::create_dir_all(dir.join("builtin").join("deposit")).unwrap();
    std::fs::copy(
        &sample,
        dir.join("builtin").join("deposit").join("sample.json"),
    )
    .unwrap();
    let mut c = bin();
    c.arg("--quiet")
        .arg("oedometer")
        .arg(&config)
        .arg("--out")
        .arg(dir.join("builtin"))
        .arg("--resume");
    let out = c.output().unwrap();
    assert_success(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no checkpoint of the compression"), "{err}");
    assert!(bytes("straight") == bytes("builtin"), "rows differ");
}

/// The README's main job, `oedometer` on its built-in defaults (the built-in deposit of 2,000 tubes),
/// as far as a test's time allows: `--stop-after-minutes` stops it inside its deposit's Rapier fall
/// (which takes about 14 minutes on 2 cores) with status 0, leaving the deposit's run.json and no
/// checkpoint; the same command with `--resume` makes the fall again; SIGTERM during the fall ends
/// it at once with status 143.
#[test]
fn the_main_job_on_its_defaults_stops_inside_its_deposit_fall_and_makes_it_again() {
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    let dir = scratch("main-job");
    let out = dir.join("run");
    let _ = std::fs::remove_dir_all(&out);
    let main_job = |extra: &[&str]| {
        let mut c = bin();
        c.arg("--quiet").arg("oedometer").arg("--out").arg(&out);
        c.args(extra);
        c
    };
    let started = Instant::now();
    let first = main_job(&["--stop-after-minutes", "0.2"]).output().unwrap();
    assert_success(&first);
    let err = String::from_utf8_lossy(&first.stderr);
    assert!(err.contains("making the built-in deposit"), "{err}");
    assert!(
        err.contains("the deposit stopped on request during its Rapier fall"),
        "{err}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(120),
        "a 12 s limit stopped the fall only after {:?}",
        started.elapsed()
    );
    let record: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("deposit").join("run.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(record["steps"].as_u64(), Some(0), "{record}");
    assert_eq!(record["config"]["packing"]["tubes"].as_u64(), Some(2000));
    let checkpoint = out.join("deposit").join("settle-checkpoint.cbor.zst");
    assert!(!checkpoint.exists() && !out.join("deposit").join("sample.json").exists());

    let child = main_job(&["--resume"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(10));
    let signalled = Instant::now();
    // SAFETY: kill(2) on the child's pid, which has not been waited for.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let cut = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&cut.stderr);
    assert_eq!(cut.status.code(), Some(143), "{err}");
    assert!(
        err.contains("no checkpoint (the settling stopped during its Rapier fall"),
        "{err}"
    );
    assert!(
        err.contains("the deposit stopped by SIGTERM during its Rapier fall"),
        "{err}"
    );
    assert!(
        signalled.elapsed() < Duration::from_secs(60),
        "SIGTERM ended the fall only after {:?}",
        signalled.elapsed()
    );
    assert!(!checkpoint.exists());
}

/// SIGTERM during a deposit's DEM relaxation stops it after its current step with its checkpoint and
/// status 143; --resume then writes the sample of the deposit made without a stop.
#[test]
fn sigterm_stops_the_deposit_and_a_resume_writes_the_uninterrupted_sample() {
    use std::process::Stdio;
    let dir = scratch("deposit-sigterm");
    let _ = std::fs::remove_dir_all(dir.join("cut"));
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/deposit-20.toml");
    let deposit = |out: &str| {
        let mut c = bin();
        c.arg("--quiet")
            .arg("deposit")
            .arg(&config)
            .arg("--out")
            .arg(dir.join(out));
        c
    };
    let child = deposit("cut")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The first checkpoint is written when the Rapier fall ends: signalled in the DEM relaxation.
    let checkpoint = dir.join("cut").join("settle-checkpoint.cbor.zst");
    let started = std::time::Instant::now();
    while !checkpoint.exists() {
        assert!(
            started.elapsed().as_secs() < 300,
            "no checkpoint after 5 minutes"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // SAFETY: kill(2) on the child's pid, which has not been waited for.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    let cut = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&cut.stderr);
    assert_eq!(cut.status.code(), Some(143), "{err}");
    assert!(
        err.contains("the deposit stopped by SIGTERM after writing its checkpoint"),
        "{err}"
    );
    assert!(checkpoint.exists() && !dir.join("cut").join("sample.json").exists());
    // run.json records the step the deposit stopped at, the checkpoint's.
    let json = |path: PathBuf| -> serde_json::Value {
        shellcrush::io::read_compressed_or_json(&path).unwrap()
    };
    let stopped_at = json(checkpoint.clone())["state"]["steps"].as_u64();
    assert!(stopped_at.is_some());
    assert_eq!(
        json(dir.join("cut").join("run.json"))["steps"].as_u64(),
        stopped_at
    );

    let resumed = deposit("cut").arg("--resume").output().unwrap();
    assert_success(&resumed);
    let straight = deposit("straight").output().unwrap();
    assert_success(&straight);
    let bytes = |run: &str| std::fs::read(dir.join(run).join("sample.json")).unwrap();
    assert!(
        bytes("straight") == bytes("cut"),
        "the sample after a SIGTERM and a resume differs from the uninterrupted deposit's"
    );
    assert!(!checkpoint.exists());
}
