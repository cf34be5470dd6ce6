//! `shellcrush batch`: sweep expansion (factorial, zip, one at a time, ranges, two-stage routing), one-line errors for
//! bad sweeps before any run starts, a two-run oedometer batch with one child killed by SIGKILL and
//! resumed by the next call, and the Slurm job array (its scripts run as a task would).

mod common;
use common::{assert_one_line_error, assert_png, assert_success, assert_svg, bin};
use shellcrush::batch::plan::Plan;
use shellcrush::batch::stage::Protocol;
use shellcrush::protocols::deposit::{self, DepositConfig};
use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shellcrush-batch-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A 12-tube deposit written once for the oedometer batches of this file.
fn sample12() -> &'static Path {
    static S: OnceLock<PathBuf> = OnceLock::new();
    S.get_or_init(|| {
        let mut cfg = DepositConfig::default();
        cfg.cell.diameter = 0.07;
        cfg.packing.tubes = 12;
        cfg.packing.seed = 3;
        cfg.contact.sector.mu = 0.08;
        let (sample, _) = deposit::run(&cfg, None, false).unwrap();
        let path = scratch("sample").join("sample.json");
        sample.write(&path).unwrap();
        path
    })
}

/// Writes `files` (name, text) into `dir`.
fn write_files(dir: &Path, files: &[(&str, &str)]) {
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
}

/// `shellcrush batch DIR/sweep.toml --out DIR/out ARGS...`.
fn batch(dir: &Path, args: &[&str]) -> Output {
    bin()
        .arg("batch")
        .arg(dir.join("sweep.toml"))
        .arg("--out")
        .arg(dir.join("out"))
        .args(args)
        .output()
        .unwrap()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// summary.csv as rows of (column, cell) maps.
fn summary_rows(path: &Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut rd = csv::Reader::from_path(path).unwrap();
    let headers: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    rd.records()
        .map(|r| {
            headers
                .iter()
                .cloned()
                .zip(r.unwrap().iter().map(String::from))
                .collect()
        })
        .collect()
}

const URC_BASE: &str = "[urc]\nmax_displacement = 2.6e-4\n";

#[test]
fn factorial_zip_and_ranges_expand_to_checked_runs() {
    let dir = scratch("expand");
    write_files(
        &dir,
        &[
            ("urc.toml", URC_BASE),
            (
                "sweep.toml",
                "command = \"urc\"\nconfig = \"urc.toml\"\n\
                 [[parameter]]\nkey = \"links.strength_ratio\"\nvalues = [0.34, 1.0]\n\
                 [[parameter]]\nkey = \"links.strength_normal\"\nrange = { from = 80.0, to = 100.0, count = 3 }\n",
            ),
        ],
    );
    let plan = Plan::new(&dir.join("sweep.toml"), None).unwrap();
    assert_eq!(plan.out, dir.join("out").join("sweep"), "default OUT");
    let ids: Vec<&str> = plan.runs.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "r000-strength_ratio-0.34_strength_normal-80.0",
            "r001-strength_ratio-0.34_strength_normal-90.0",
            "r002-strength_ratio-0.34_strength_normal-100.0",
            "r003-strength_ratio-1.0_strength_normal-80.0",
            "r004-strength_ratio-1.0_strength_normal-90.0",
            "r005-strength_ratio-1.0_strength_normal-100.0",
        ]
    );
    let r4 = &plan.runs[4].stages[0];
    assert_eq!(r4.protocol, Protocol::Urc);
    assert_eq!(r4.table["links"]["strength_ratio"].as_float(), Some(1.0));
    assert_eq!(r4.table["links"]["strength_normal"].as_float(), Some(90.0));
    assert_eq!(r4.table["urc"]["max_displacement"].as_float(), Some(2.6e-4));
    // Zipped: the i-th values together; integer ranges stay integers.
    write_files(
        &dir,
        &[(
            "sweep.toml",
            "command = \"urc\"\nconfig = \"urc.toml\"\ncombine = \"zip\"\n\
             [[parameter]]\nkey = \"contact.sector.mu\"\nvalues = [0.1, 0.2, 0.3]\n\
             [[parameter]]\nkey = \"tube.n_axial\"\nrange = { from = 1, to = 3, count = 3 }\n",
        )],
    );
    let plan = Plan::new(&dir.join("sweep.toml"), Some(&dir.join("o"))).unwrap();
    assert_eq!(plan.runs.len(), 3);
    let t = &plan.runs[2].stages[0].table;
    assert_eq!(t["contact"]["sector"]["mu"].as_float(), Some(0.3));
    assert_eq!(t["tube"]["n_axial"].as_integer(), Some(3));
    assert_eq!(plan.runs[2].dir, dir.join("o/runs/r002-mu-0.3_n_axial-3"));
    // One at a time: one base run, then each other value alone, named by the parameter it moves.
    write_files(
        &dir,
        &[(
            "sweep.toml",
            "command = \"urc\"\nconfig = \"urc.toml\"\ncombine = \"one-at-a-time\"\n\
             [[parameter]]\nkey = \"links.strength_ratio\"\nvalues = [0.34, 1.0, 1.7]\n\
             [[parameter]]\nkey = \"links.strength_normal\"\nvalues = [190.0, 92.4]\n",
        )],
    );
    let plan = Plan::new(&dir.join("sweep.toml"), Some(&dir.join("o"))).unwrap();
    let ids: Vec<&str> = plan.runs.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "r000-base",
            "r001-strength_ratio-1.0",
            "r002-strength_ratio-1.7",
            "r003-strength_normal-92.4",
        ]
    );
    let t = &plan.runs[3].stages[0].table;
    assert_eq!(t["links"]["strength_ratio"].as_float(), Some(0.34));
    assert_eq!(t["links"]["strength_normal"].as_float(), Some(92.4));
}

#[test]
fn deposit_and_oedometer_keys_go_to_their_stage() {
    let dir = scratch("two-stage");
    write_files(
        &dir,
        &[
            (
                "deposit.toml",
                "[packing]\ntubes = 12\n[cell]\ndiameter = 0.07\n",
            ),
            ("oedometer.toml", "[oedometer]\nmax_strain = 0.5\n"),
            (
                "sweep.toml",
                "command = \"deposit+oedometer\"\ndeposit_config = \"deposit.toml\"\noedometer_config = \"oedometer.toml\"\n\
                 [[parameter]]\nkey = \"deposit.packing.orientation\"\nvalues = [\"random\", \"vertical\"]\n\
                 [[parameter]]\nkey = \"oedometer.contact.wall.mu\"\nvalues = [0.15]\n",
            ),
        ],
    );
    let plan = Plan::new(&dir.join("sweep.toml"), None).unwrap();
    let run = &plan.runs[1];
    assert_eq!(
        run.id, "r001-orientation-vertical",
        "the one-value parameter names no run"
    );
    let [d, o] = &run.stages[..] else {
        panic!("two stages")
    };
    assert_eq!(
        (d.protocol, o.protocol),
        (Protocol::Deposit, Protocol::Oedometer)
    );
    assert_eq!(d.table["packing"]["orientation"].as_str(), Some("vertical"));
    assert!(d.table.get("contact").is_none());
    assert_eq!(o.table["contact"]["wall"]["mu"].as_float(), Some(0.15));
    // The rest of the [contact] the base lacked is the oedometer's default (the packing contacts).
    assert_eq!(
        o.table["contact"]["sector"]["damping_ratio"].as_float(),
        Some(0.95)
    );
    assert_eq!(d.dir, run.dir.join("deposit"));
    assert_eq!(
        o.sample.as_deref(),
        Some(run.dir.join("deposit/sample.json").as_path())
    );
}

#[test]
fn bad_sweeps_fail_in_one_line_before_any_run() {
    let dir = scratch("bad");
    write_files(&dir, &[("urc.toml", URC_BASE), ("sample.json", "{}")]);
    let cases: [(&str, &[&str]); 10] = [
        (
            "command = \"oedometer\"\nsample = \"sample.json\"\n[[parameter]]\nkey = \"links.strenght_ratio\"\nvalues = [1.0]\n",
            &[
                "sweep.toml: parameter \"links.strenght_ratio\" = 1.0",
                "unknown field `strenght_ratio`",
            ],
        ),
        (
            "command = \"urc\"\ncombine = \"zip\"\n[[parameter]]\nkey = \"links.q\"\nvalues = [1.0, 2.0]\n[[parameter]]\nkey = \"links.strength_normal\"\nvalues = [80.0, 90.0, 100.0]\n",
            &[
                "combine = \"zip\"",
                "\"links.strength_normal\" has 3 values and \"links.q\" 2",
            ],
        ),
        (
            "command = \"urc\"\n[[parameter]]\nkey = \"links.q\"\nvalues = []\n",
            &["parameter \"links.q\"", "values is empty"],
        ),
        (
            "command = \"urc\"\n[[parameter]]\nkey = \"links.q\"\nrange = { from = 1.0, to = 2.0, count = 0 }\n",
            &["parameter \"links.q\"", "count = 0"],
        ),
        (
            "comand = \"urc\"\n",
            &["sweep.toml", "unknown field `comand`"],
        ),
        (
            "command = \"urc\"\n[[parameter]]\nkey = \"tube.n_axial\"\nvalues = [2.5]\n",
            &["parameter \"tube.n_axial\" = 2.5", "n_axial"],
        ),
        (
            "command = \"deposit+oedometer\"\n[[parameter]]\nkey = \"packing.orientation\"\nvalues = [\"random\"]\n",
            &[
                "parameter \"packing.orientation\"",
                "deposit. or oedometer.",
            ],
        ),
        (
            "command = \"oedometer\"\nsample = \"nowhere.json\"\n[[parameter]]\nkey = \"links.q\"\nvalues = [2.0]\n",
            &["sample = \"nowhere.json\"", "no file"],
        ),
        (
            "command = \"urc\"\nconfig = \"urc.toml\"\n",
            &["no [[parameter]]"],
        ),
        (
            "command = \"urc\"\ncombine = \"one-at-a-time\"\n[[parameter]]\nkey = \"links.q\"\nvalues = [2.0, 1.5, 2.0]\n",
            &["one-at-a-time", "\"links.q\" repeats its first value 2.0"],
        ),
    ];
    for (sweep, needles) in cases {
        write_files(&dir, &[("sweep.toml", sweep)]);
        let out = batch(&dir, &[]);
        assert_one_line_error(&out, needles);
        assert!(!dir.join("out").exists(), "nothing written for {sweep}");
    }
}

/// Waits for `path` (a file a child writes), up to two minutes.
fn wait_for(path: &Path) {
    let t0 = Instant::now();
    while !path.exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "no {} within two minutes",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn killed_run_is_reported_then_resumed_without_redoing_the_finished_one() {
    let dir = scratch("kill");
    let sample = sample12();
    let sweep = format!(
        "command = \"oedometer\"\nconfig = \"oedometer.toml\"\nsample = \"{}\"\n\
         [[parameter]]\nkey = \"oedometer.phases.0.until_strain\"\nvalues = [0.01, 0.04]\n",
        sample.display()
    );
    let base = "[oedometer]\ncontrol = \"constant\"\nplate_velocity = 0.5\nmax_plate_velocity = 0.5\noutput_every = 50\ncheckpoint_every = 300\nstress_levels = []\nphases = [{ action = \"load\", until_strain = 0.3 }]\n";
    write_files(&dir, &[("sweep.toml", &sweep), ("oedometer.toml", base)]);
    let runs = dir.join("out/runs");
    let (short, long) = (
        runs.join("r000-until_strain-0.01"),
        runs.join("r001-until_strain-0.04"),
    );
    let child = bin()
        .arg("batch")
        .arg(dir.join("sweep.toml"))
        .arg("--out")
        .arg(dir.join("out"))
        .args(["--jobs", "2"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Kill the long run once it has a checkpoint; the pid the batch recorded is the one to kill.
    wait_for(&long.join(shellcrush::protocols::oedometer::CHECKPOINT_FILE));
    let pid = std::fs::read_to_string(long.join("pid")).unwrap();
    let pid = pid.trim();
    let state = json(&long.join("state.json"));
    assert_eq!(state["status"], "running");
    assert_eq!(state["attempts"][0]["pid"].to_string(), pid);
    assert_success(
        &std::process::Command::new("kill")
            .args(["-KILL", pid])
            .output()
            .unwrap(),
    );
    let out = child.wait_with_output().unwrap();
    assert_one_line_error(
        &out,
        &[
            "1 of 2 runs did not finish",
            "r001-until_strain-0.04 (killed by signal 9 (SIGKILL))",
        ],
    );
    let state = json(&long.join("state.json"));
    assert_eq!(state["status"], "failed");
    assert_eq!(state["attempts"][0]["exit"], "killed by signal 9 (SIGKILL)");
    let batch_state = json(&dir.join("out/batch.json"));
    assert_eq!(batch_state["runs"][0]["status"], "done");
    assert_eq!(batch_state["runs"][1]["status"], "failed");
    assert_eq!(
        batch_state["runs"][1]["parameters"]["oedometer.phases.0.until_strain"],
        0.04
    );
    let rows = summary_rows(&dir.join("out/summary.csv"));
    assert_eq!(rows[1]["status"], "failed");
    assert_eq!(rows[1]["final_strain"], "");
    // The finished run's files, to check that the next call leaves them alone.
    let files = [
        "oedometer.csv",
        "summary.json",
        shellcrush::protocols::oedometer::CHECKPOINT_FILE,
        "state.json",
    ];
    let stamp = |d: &Path| -> Vec<(Vec<u8>, std::time::SystemTime)> {
        files
            .iter()
            .map(|f| {
                let p = d.join(f);
                (
                    std::fs::read(&p).unwrap(),
                    std::fs::metadata(&p).unwrap().modified().unwrap(),
                )
            })
            .collect()
    };
    let before = stamp(&short);
    let out = batch(&dir, &["--jobs", "2"]);
    assert_success(&out);
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("1 of 2 runs to run"), "{said}");
    assert!(
        said.contains("r001-until_strain-0.04: oedometer started, resumed from its checkpoint"),
        "{said}"
    );
    assert!(stamp(&short) == before, "the finished run was left alone");
    let state = json(&long.join("state.json"));
    assert_eq!(state["status"], "done");
    assert_eq!(state["attempts"].as_array().unwrap().len(), 2);
    assert_eq!(state["attempts"][1]["resumed"], true);
    assert_eq!(state["attempts"][1]["exit"], "exit code 0");
    assert!(!long.join("pid").exists(), "no pid once the run ended");
    let log = std::fs::read_to_string(long.join("stderr.log")).unwrap();
    assert!(
        log.contains(
            "oedometer attempt 2 of run r001-until_strain-0.04, resumed from its checkpoint"
        ),
        "{log}"
    );
    assert_eq!(
        json(&short.join("state.json"))["attempts"]
            .as_array()
            .unwrap()
            .len(),
        1
    );
    let rows = summary_rows(&dir.join("out/summary.csv"));
    assert_eq!(rows.len(), 2);
    for (row, (id, strain)) in rows.iter().zip([
        ("r000-until_strain-0.01", 0.01),
        ("r001-until_strain-0.04", 0.04),
    ]) {
        assert_eq!(row["run"], id);
        assert_eq!(row["status"], "done");
        assert_eq!(row["oedometer.phases.0.until_strain"], strain.to_string());
        let reached: f64 = row["final_strain"].parse().unwrap();
        assert!((reached - strain).abs() < 1e-3, "{id}: strain {reached}");
        let max_stress: f64 = row["max_stress_pa"].parse().unwrap();
        assert!(max_stress > 0.0, "{id}: max stress {max_stress}");
        assert!(row["steps"].parse::<u64>().unwrap() > 300);
    }
    assert_eq!(rows[1]["attempts"], "2");
    for stem in ["overlay", "overlay_breakage", "overlay_modified_void_ratio"] {
        assert_png(&dir.join(format!("out/{stem}.png")), (900, 600));
        assert_svg(&dir.join(format!("out/{stem}.svg")), (900, 600));
    }
    // A third call has nothing to run; --summarize rewrites the summary alone.
    let out = batch(&dir, &[]);
    assert_success(&out);
    assert!(String::from_utf8_lossy(&out.stdout).contains("0 of 2 runs to run"));
    std::fs::remove_file(dir.join("out/summary.csv")).unwrap();
    assert_success(&batch(&dir, &["--summarize"]));
    assert_eq!(summary_rows(&dir.join("out/summary.csv")).len(), 2);
    // A changed base config no longer matches the runs' configs: an error naming the run, nothing run.
    write_files(
        &dir,
        &[(
            "oedometer.toml",
            &base.replace("output_every = 50", "output_every = 60"),
        )],
    );
    let out = batch(&dir, &[]);
    assert_one_line_error(
        &out,
        &[
            "run r000-until_strain-0.01",
            "config.toml differs",
            "another --out",
        ],
    );
    assert!(stamp(&short) == before);
}

#[test]
fn slurm_array_runs_each_run_as_a_task_and_a_job_collects_the_summary() {
    let dir = scratch("slurm");
    write_files(
        &dir,
        &[
            ("urc.toml", URC_BASE),
            (
                "sweep.toml",
                "command = \"urc\"\nconfig = \"urc.toml\"\nthreads_per_run = 2\n\
                 [[parameter]]\nkey = \"links.strength_normal\"\nvalues = [80.0, 85.0, 90.0]\n\
                 [slurm]\npartition = \"short\"\ntime = \"00:10:00\"\nmem = \"2G\"\naccount = \"dem\"\nextra = [\"--mail-type=END\"]\n",
            ),
        ],
    );
    let out = batch(&dir, &["--emit", "slurm", "--jobs", "2"]);
    assert_success(&out);
    let script = dir.join("out/batch.slurm");
    let summary = dir.join("out/summarize.slurm");
    let text = std::fs::read_to_string(&script).unwrap();
    assert!(text.starts_with("#!/bin/bash\n"), "{text}");
    let exe = Path::new(env!("CARGO_BIN_EXE_shellcrush"));
    for line in [
        "#SBATCH --array=0-2%2".to_string(),
        "#SBATCH --cpus-per-task=2".into(),
        "#SBATCH --time=00:10:00".into(),
        "#SBATCH --partition=short".into(),
        "#SBATCH --account=dem".into(),
        "#SBATCH --mem=2G".into(),
        "#SBATCH --mail-type=END".into(),
        "#SBATCH --job-name=shellcrush-sweep".into(),
        format!(
            "exec '{}' batch '{}' --out '{}' --run-index \"$SLURM_ARRAY_TASK_ID\"",
            exe.display(),
            dir.join("sweep.toml").display(),
            dir.join("out").display()
        ),
    ] {
        assert!(
            text.lines().any(|l| l == line),
            "no line {line} in:\n{text}"
        );
    }
    let collect = std::fs::read_to_string(&summary).unwrap();
    assert!(
        collect
            .lines()
            .any(|l| l.starts_with("exec ") && l.ends_with(" --summarize"))
    );
    assert!(collect.contains("#SBATCH --partition=short"));
    if let Some(sbatch) = which("sbatch") {
        assert_success(
            &std::process::Command::new(sbatch)
                .arg("--test-only")
                .arg(&script)
                .output()
                .unwrap(),
        );
    }
    // Task 1 as Slurm would run it (the #SBATCH lines are comments to bash), then the summary job:
    // one run done, the others pending, which the summary job reports by failing.
    let task = std::process::Command::new("bash")
        .arg(&script)
        .env("SLURM_ARRAY_TASK_ID", "1")
        .output()
        .unwrap();
    assert_success(&task);
    let runs = dir.join("out/runs");
    assert_eq!(
        json(&runs.join("r001-strength_normal-85.0/state.json"))["status"],
        "done"
    );
    assert!(
        !runs.join("r000-strength_normal-80.0").exists(),
        "a task runs its run only"
    );
    assert!(
        !dir.join("out/summary.csv").exists(),
        "a task writes no summary"
    );
    let collected = std::process::Command::new("bash")
        .arg(&summary)
        .output()
        .unwrap();
    assert_one_line_error(&collected, &["2 of 3 runs did not finish", "never started"]);
    let rows = summary_rows(&dir.join("out/summary.csv"));
    let status: Vec<&str> = rows.iter().map(|r| r["status"].as_str()).collect();
    assert_eq!(status, ["pending", "done", "pending"]);
    let peak: f64 = rows[1]["peak_force_n"].parse().unwrap();
    assert!(peak > 10.0, "URC peak {peak} N");
    assert_png(&dir.join("out/overlay.png"), (900, 600));
    let out = batch(&dir, &["--run-index", "3"]);
    assert_one_line_error(&out, &["--run-index 3", "3 runs"]);
}

#[test]
fn a_one_at_a_time_batch_overlays_each_parameter_with_the_shared_base_run() {
    let dir = scratch("one-at-a-time");
    write_files(
        &dir,
        &[
            ("urc.toml", URC_BASE),
            (
                "sweep.toml",
                "command = \"urc\"\nconfig = \"urc.toml\"\ncombine = \"one-at-a-time\"\n\
                 [[parameter]]\nkey = \"links.strength_normal\"\nvalues = [85.0, 80.0]\n\
                 [[parameter]]\nkey = \"links.strength_ratio\"\nvalues = [0.34, 1.0]\n",
            ),
        ],
    );
    assert_success(&batch(&dir, &["--jobs", "2"]));
    let rows = summary_rows(&dir.join("out/summary.csv"));
    let ids: Vec<&str> = rows.iter().map(|r| r["run"].as_str()).collect();
    assert_eq!(
        ids,
        [
            "r000-base",
            "r001-strength_normal-80.0",
            "r002-strength_ratio-1.0"
        ]
    );
    assert!(rows.iter().all(|r| r["status"] == "done"));
    for stem in [
        "overlay",
        "overlay_links_strength_normal",
        "overlay_links_strength_ratio",
    ] {
        assert_png(&dir.join(format!("out/{stem}.png")), (900, 600));
        assert_svg(&dir.join(format!("out/{stem}.svg")), (900, 600));
    }
    // Each parameter's figure holds the base run and that parameter's runs, not the other's.
    let ratio = std::fs::read_to_string(dir.join("out/overlay_links_strength_ratio.svg")).unwrap();
    assert!(ratio.contains("r000-base") && ratio.contains("r002-strength_ratio-1.0"));
    assert!(!ratio.contains("r001-strength_normal-80.0"));
}

/// The path of `program` on PATH.
fn which(program: &str) -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|p| {
        std::env::split_paths(&p)
            .map(|d| d.join(program))
            .find(|p| p.is_file())
    })
}

#[test]
fn shipped_sweeps_resolve() {
    // The configs tree copied next to a stand-in for the 200-tube sample (a fresh clone has none; the
    // checks before a run read no sample).
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = scratch("shipped");
    std::fs::create_dir_all(dir.join("configs/sweeps")).unwrap();
    std::fs::create_dir_all(dir.join("out/deposit-200")).unwrap();
    std::fs::write(dir.join("out/deposit-200/sample.json"), "{}").unwrap();
    for sub in ["configs", "configs/sweeps"] {
        for e in std::fs::read_dir(root.join(sub)).unwrap().flatten() {
            if e.path().extension().is_some_and(|x| x == "toml") {
                std::fs::copy(e.path(), dir.join(sub).join(e.file_name())).unwrap();
            }
        }
    }
    let runs = |name: &str| {
        let plan = Plan::new(&dir.join("configs/sweeps").join(name), None)
            .unwrap_or_else(|e| panic!("{e}"));
        plan.runs.iter().map(|r| r.id.clone()).collect::<Vec<_>>()
    };
    assert_eq!(
        runs("strength-ratio-200.toml"),
        [
            "r000-strength_ratio-0.34",
            "r001-strength_ratio-1.0",
            "r002-strength_ratio-1.7"
        ]
    );
    assert_eq!(runs("friction-200.toml").len(), 9);
    assert_eq!(
        runs("strength-normal-200.toml")[4],
        "r004-strength_normal-230.0"
    );
    assert_eq!(
        runs("packing-200.toml")[1],
        "r001-mu-0.08_orientation-vertical"
    );
    assert_eq!(
        runs("quick-orientation-20.toml"),
        ["r000-orientation-random", "r001-orientation-vertical"]
    );
    assert_eq!(
        runs("wall-thickness-200.toml"),
        [
            "r000-wall_thickness-0.0024",
            "r001-wall_thickness-0.0036",
            "r002-wall_thickness-0.0048"
        ]
    );
}
