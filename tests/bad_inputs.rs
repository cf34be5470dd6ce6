//! A corpus of bad inputs for every parser (configs of each command, samples, checkpoints, sweeps,
//! Rockable files, images, detection and measurement CSVs, options): each is refused with exit status 1
//! and one line naming the file (and the record, key or field), before any work and without writing.

mod common;
use common::{assert_one_line_error, bin, sample_of};
use serde_json::Value;
use shellcrush::config::Model;
use shellcrush::engine::Engine;
use shellcrush::io::sample::CellGeometry;
use shellcrush::io::{Sample, read_compressed_or_json, write_compressed_atomic};
use shellcrush::math::{DQuat, DVec3};
use shellcrush::model::link_law::LinkStrength;
use shellcrush::protocols::deposit::checkpoint::SETTLE_CHECKPOINT_FILE;
use shellcrush::protocols::deposit::oedometer_shell;
use shellcrush::protocols::oedometer::{self, OedometerConfig};
use shellcrush::protocols::packing::tube_scene;
use shellcrush::scene::StrengthModel;
use std::ffi::OsStr;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::Output;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shellcrush-bad-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the binary with `args`; expects exit 1 and one line holding every needle.
fn refused(args: &[&OsStr], needles: &[&str]) -> Output {
    let out = bin().args(args).output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_one_line_error(&out, needles);
    out
}

fn os(s: &str) -> &OsStr {
    OsStr::new(s)
}

/// Four tubes of the oedometer shell standing apart on the floor of a 10 cm cell.
fn cell_sample() -> Sample {
    let tube = oedometer_shell();
    let z = tube.length / 2.0 + 1e-3;
    let poses: Vec<(DVec3, DQuat)> = [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)]
        .iter()
        .map(|&(x, y)| (DVec3::new(0.015 * x, 0.015 * y, z), DQuat::IDENTITY))
        .collect();
    let mut s = sample_of(&tube, &poses);
    // The engine's own state of these tubes (links and interfaces included), as a deposit writes it.
    let mut strengths = StrengthModel::Uniform(LinkStrength {
        normal: 1e9,
        tangential: 1e9,
    });
    let placed: Vec<(DQuat, DVec3)> = poses.iter().map(|&(c, q)| (q, c)).collect();
    let scene = tube_scene(&tube, &placed, &mut strengths).unwrap().scene;
    let cfg = OedometerConfig::default();
    let model = Model {
        tube: &tube,
        links: &cfg.links,
        contact: &cfg.contact,
        engine: &cfg.engine,
    };
    let engine = Engine::new(scene, model.engine_params().unwrap()).unwrap();
    s.state = engine.state().without_walls();
    s.cell = Some(CellGeometry {
        radius: 0.05,
        bottom: 0.0,
        top: tube.length + 2e-3,
    });
    s
}

fn write_json(path: &Path, v: &Value) {
    std::fs::write(path, serde_json::to_string_pretty(v).unwrap()).unwrap();
}

/// A copy of the sample file with `edit` applied to its JSON.
fn spoiled(dir: &Path, name: &str, good: &Value, edit: impl FnOnce(&mut Value)) -> PathBuf {
    let mut v = good.clone();
    edit(&mut v);
    let p = dir.join(name);
    write_json(&p, &v);
    p
}

#[test]
fn bad_samples_are_refused_naming_the_file_and_record() {
    let d = scratch("samples");
    let good_path = d.join("good.json");
    cell_sample().write(&good_path).unwrap();
    let good: Value = serde_json::from_str(&std::fs::read_to_string(&good_path).unwrap()).unwrap();
    let cases: Vec<(&str, Box<dyn FnOnce(&mut Value)>, Vec<&str>)> = vec![
        (
            "zero-quaternion.json",
            Box::new(|v| {
                v["state"]["bodies"][3]["orientation"] = serde_json::json!([0.0, 0.0, 0.0, 0.0])
            }),
            vec!["sector 3", "unit quaternion"],
        ),
        (
            "far.json",
            Box::new(|v| {
                let x = v["state"]["bodies"][5]["position"][0].as_f64().unwrap();
                v["state"]["bodies"][5]["position"][0] = Value::from(x + 1.0);
            }),
            vec!["sector 5", "outside the cell"],
        ),
        (
            "count.json",
            Box::new(|v| v["n_tubes"] = Value::from(5)),
            vec!["sectors for 5 tubes"],
        ),
        (
            "version.json",
            Box::new(|v| v["version"] = Value::from(99)),
            vec!["version", "99"],
        ),
        (
            "format.json",
            Box::new(|v| v["format"] = Value::from("something-else")),
            vec!["format"],
        ),
        (
            "type.json",
            Box::new(|v| v["state"]["bodies"][0]["velocity"] = Value::from("fast")),
            vec!["invalid type"],
        ),
        (
            "contact.json",
            Box::new(|v| {
                v["state"]["contacts"] = serde_json::json!([{
                    "a": 0, "b": 999, "kind": "VertexVertex", "fa": 0, "fb": 0, "gap": 0.0,
                    "overlap": 0.0, "tangential": [0.0, 0.0, 0.0], "viscosity": 0.0,
                    "force": [0.0, 0.0, 0.0], "point": [0.0, 0.0, 0.0]
                }])
            }),
            vec!["contact 0"],
        ),
        (
            "cell.json",
            Box::new(|v| v["cell"]["radius"] = Value::from(-0.1)),
            vec!["cell radius"],
        ),
        // A cell in other units, a count that overflows, a break outside the sample's time, a sector
        // faster than any test.
        (
            "cell-huge.json",
            Box::new(|v| v["cell"]["radius"] = Value::from(1e300)),
            vec!["cell radius 1e300", "metres"],
        ),
        (
            "cell-far.json",
            Box::new(|v| v["cell"]["bottom"] = Value::from(-1e300)),
            vec!["bottom -1e300", "metres"],
        ),
        (
            "count-overflow.json",
            Box::new(|v| v["n_tubes"] = Value::from(10_000_000_000_000_000_000u64)),
            vec!["for 10000000000000000000 tubes", "more than any memory"],
        ),
        (
            "break-negative.json",
            Box::new(|v| v["state"]["broken_at"][0] = Value::from(-5.0)),
            vec!["interface 0", "broken_at = -5"],
        ),
        (
            "break-future.json",
            Box::new(|v| v["state"]["broken_at"][0] = Value::from(1e300)),
            vec!["interface 0", "broken_at = 1e300"],
        ),
        (
            "fast.json",
            Box::new(|v| {
                v["state"]["bodies"][2]["velocity"] = serde_json::json!([1e300, 0.0, 0.0])
            }),
            vec!["sector 2", "velocity", "faster"],
        ),
        // Tube 0's sectors given tube 1's poses: the two tubes in one place.
        (
            "overlap.json",
            Box::new(|v| {
                let bodies = v["state"]["bodies"].as_array_mut().unwrap();
                let n = bodies.len() / 4;
                for k in 0..n {
                    bodies[k] = bodies[n + k].clone();
                }
            }),
            vec!["tubes 0 and 1 overlap", "import-shells"],
        ),
        // The tube's diameter grown: its sectors reach into the next tubes (blamed on the sample).
        (
            "diameter.json",
            Box::new(|v| v["tube"]["outer_diameter"] = Value::from(0.1)),
            vec!["reaches beyond the cell", "[tube]"],
        ),
        // The wall made 1.5 times thicker: the glued sectors' interfaces open by 0.25 mm.
        (
            "thick.json",
            Box::new(|v| {
                let w = v["tube"]["wall_thickness"].as_f64().unwrap();
                v["tube"]["wall_thickness"] = Value::from(1.5 * w);
            }),
            vec!["are glued but", "[tube]"],
        ),
        (
            "millimetres.json",
            Box::new(|v| v["tube"]["length"] = Value::from(17.0)),
            vec!["tube.length", "metres"],
        ),
        // Fields of the state one entry short: blamed on the sample's field, not on the config.
        (
            "broken-at.json",
            Box::new(|v| {
                v["state"]["broken_at"].as_array_mut().unwrap().pop();
            }),
            vec!["state.broken_at", "one per interface"],
        ),
        (
            "links.json",
            Box::new(|v| {
                v["state"]["links"].as_array_mut().unwrap().pop();
            }),
            vec!["state.links", "per interface that holds"],
        ),
        // A tube geometry that does not fit the sample's own sectors: wider (the sectors of one tube
        // overlap), narrower (glued sectors apart). Blamed on the sample's [tube], not on a config key.
        (
            "doubled.json",
            Box::new(|v| {
                let d = v["tube"]["outer_diameter"].as_f64().unwrap();
                v["tube"]["outer_diameter"] = Value::from(2.0 * d);
            }),
            vec!["tube 0", "overlap each other", "[tube]", "outer_diameter"],
        ),
        (
            "narrowed.json",
            Box::new(|v| {
                let d = v["tube"]["outer_diameter"].as_f64().unwrap();
                v["tube"]["outer_diameter"] = Value::from(0.8 * d);
            }),
            vec!["tube 0", "glued", "apart", "[tube]"],
        ),
    ];
    for (name, edit, needles) in cases {
        let p = spoiled(&d, name, &good, edit);
        let out = d.join(format!("out-{name}"));
        let mut n = needles.clone();
        n.push(name);
        refused(
            &[
                os("oedometer"),
                os("--sample"),
                p.as_os_str(),
                os("--out"),
                out.as_os_str(),
                os("--stop-after-steps"),
                os("10"),
            ],
            &n,
        );
        assert!(!out.exists(), "{name}: an output directory");
        // The same file is refused the same way by every command that reads samples.
        refused(
            &[
                os("export-rockable"),
                p.as_os_str(),
                os("--out"),
                d.join("x").as_os_str(),
            ],
            &[name],
        );
    }
    // What a command finds wrong with a sample after reading it names the sample, not the config
    // (nor "built-in defaults"): a URC sample without its plates, an oedometer export without a cell.
    let out = refused(
        &[
            os("urc"),
            os("--sample"),
            good_path.as_os_str(),
            os("--out"),
            d.join("urc").as_os_str(),
        ],
        &["sample", "good.json", "0 walls"],
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("built-in defaults"));
    assert!(!d.join("urc/urc.csv").exists(), "urc: nothing written");
    let no_cell = spoiled(&d, "no-cell.json", &good, |v| {
        v.as_object_mut().unwrap().remove("cell");
    });
    let out = refused(
        &[
            os("export-rockable"),
            no_cell.as_os_str(),
            os("--oedometer"),
            os("--out"),
            d.join("native").as_os_str(),
        ],
        &["sample", "no-cell.json", "no cell"],
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("built-in defaults"));
    // A sample of poses alone (what voxelize reads) is refused by a run, naming the sample.
    let poses_only = spoiled(&d, "poses-only.json", &good, |v| {
        v["state"]["broken_at"] = serde_json::json!([]);
        v["state"]["links"] = serde_json::json!([]);
    });
    let out = refused(
        &[
            os("oedometer"),
            os("--sample"),
            poses_only.as_os_str(),
            os("--out"),
            d.join("poses-oedometer").as_os_str(),
        ],
        &["sample", "poses-only.json", "poses alone", "import-shells"],
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("built-in defaults"));
    assert!(!d.join("poses-oedometer/oedometer.csv").exists());
    let text = std::fs::read_to_string(&good_path).unwrap();
    let cut = d.join("truncated.json");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    refused(
        &[
            os("voxelize"),
            cut.as_os_str(),
            os("--voxel"),
            os("1e-3"),
            os("--out"),
            d.join("img.json").as_os_str(),
        ],
        &["truncated.json", "truncated"],
    );
    refused(
        &[
            os("oedometer"),
            os("--sample"),
            d.join("missing.json").as_os_str(),
            os("--out"),
            d.join("m").as_os_str(),
        ],
        &["missing.json"],
    );
}

fn read_json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn bad_checkpoints_are_refused_and_nothing_is_written() {
    let d = scratch("checkpoints");
    let sample = d.join("sample.json");
    cell_sample().write(&sample).unwrap();
    let out = d.join("run");
    let base = |extra: &[&str]| {
        let mut a: Vec<std::ffi::OsString> = vec![
            "oedometer".into(),
            "--sample".into(),
            sample.clone().into(),
            "--out".into(),
            out.clone().into(),
        ];
        a.extend(extra.iter().map(|s| s.into()));
        a
    };
    let ok = bin()
        .args(base(&["--stop-after-steps", "300"]))
        .output()
        .unwrap();
    common::assert_success(&ok);
    let cp = out.join(oedometer::CHECKPOINT_FILE);
    let good = common::read_checkpoint(&out);
    let csv = std::fs::read(out.join("oedometer.csv")).unwrap();
    let cases: Vec<(Box<dyn FnOnce(&mut Value)>, Vec<&str>)> = vec![
        (
            Box::new(|v| {
                v["progress"]["levels_done"].as_array_mut().unwrap().pop();
            }),
            vec!["levels_done"],
        ),
        (
            Box::new(|v| v["progress"]["csv_bytes"] = Value::from(10_000_000)),
            vec!["csv_bytes"],
        ),
        (
            Box::new(|v| v["progress"]["phase"] = Value::from(7)),
            vec!["progress.phase"],
        ),
        (
            Box::new(|v| v["sample_fingerprint"] = Value::from("0000000000000000")),
            vec!["another sample"],
        ),
        (
            Box::new(|v| {
                v["state"]["bodies"][2]["orientation"] = serde_json::json!([0.0, 0.0, 0.0, 0.0])
            }),
            vec!["sector 2", "unit quaternion"],
        ),
        (
            Box::new(|v| v["version"] = Value::from(1)),
            vec!["version 1"],
        ),
        (
            Box::new(|v| {
                v["state"]["neighbours"]["reference_position"]
                    .as_array_mut()
                    .unwrap()
                    .truncate(5)
            }),
            vec!["neighbours", "5 reference positions"],
        ),
        (
            Box::new(|v| v["state"]["bodies"].as_array_mut().unwrap().truncate(5)),
            vec!["state has 5 bodies"],
        ),
        // Values edited in a checkpoint whose checksum is made again: the clock against the step, and
        // both against the CSV.
        (
            Box::new(|v| v["state"]["steps"] = Value::from(1_u64 << 62)),
            vec!["state.steps = 4611686018427387904", "state.time"],
        ),
        (
            Box::new(|v| v["state"]["time"] = Value::from(0.0)),
            vec!["state.time = 0"],
        ),
        (
            Box::new(|v| {
                let s = &mut v["state"];
                s["steps"] = Value::from(s["steps"].as_u64().unwrap() * 1000);
                s["time"] = Value::from(s["time"].as_f64().unwrap() * 1000.0);
            }),
            vec!["state.steps = 300000", "oedometer.csv", "output_every"],
        ),
    ];
    for (edit, needles) in cases {
        let mut v = good.clone();
        edit(&mut v);
        common::write_checkpoint(&out, &v);
        let mut n = needles.clone();
        n.push(oedometer::CHECKPOINT_FILE);
        let args = base(&["--resume"]);
        let args: Vec<&OsStr> = args.iter().map(|a| a.as_os_str()).collect();
        refused(&args, &n);
        assert_eq!(
            std::fs::read(out.join("oedometer.csv")).unwrap(),
            csv,
            "{needles:?}: rows kept"
        );
    }
    std::fs::write(&cp, "{ \"format\": ").unwrap();
    let args = base(&["--resume"]);
    let args: Vec<&OsStr> = args.iter().map(|a| a.as_os_str()).collect();
    refused(&args, &[oedometer::CHECKPOINT_FILE]);
    // A compressed checkpoint cut short.
    common::write_checkpoint(&out, &good);
    let whole = std::fs::read(&cp).unwrap();
    std::fs::write(&cp, &whole[..whole.len() / 2]).unwrap();
    refused(&args, &[oedometer::CHECKPOINT_FILE, "cut or corrupt"]);
    // A bit flipped anywhere (the zstd header, the record, the checksum), or a byte appended: the
    // checksum refuses it.
    let len = whole.len();
    for at in [4, 40, len / 3, len / 2, len - 30, len - 1, len] {
        let mut bad = whole.clone();
        match bad.get_mut(at) {
            Some(b) => *b ^= 0x10,
            None => bad.push(0),
        }
        std::fs::write(&cp, &bad).unwrap();
        refused(&args, &[oedometer::CHECKPOINT_FILE, "corrupt"]);
        assert_eq!(
            std::fs::read(out.join("oedometer.csv")).unwrap(),
            csv,
            "byte {at} spoiled: rows kept"
        );
    }
    // Resuming on another sample of the same size.
    common::write_checkpoint(&out, &good);
    let mut other = cell_sample();
    other.state.bodies[0].position.z += 1e-4;
    let other_path = d.join("other.json");
    other.write(&other_path).unwrap();
    refused(
        &[
            os("oedometer"),
            os("--sample"),
            other_path.as_os_str(),
            os("--out"),
            out.as_os_str(),
            os("--resume"),
        ],
        &[oedometer::CHECKPOINT_FILE, "another sample"],
    );
}

/// A deposit's checkpoint with a bit flipped, cut short or edited is refused on resume, naming the file
/// and the record, and the deposit writes no sample.
#[test]
fn bad_settle_checkpoints_are_refused_and_no_sample_is_written() {
    let d = scratch("settle");
    let out = d.join("deposit");
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/deposit-20.toml");
    let args = |extra: &str| -> Vec<std::ffi::OsString> {
        vec![
            "deposit".into(),
            cfg.clone().into(),
            "--out".into(),
            out.clone().into(),
            extra.into(),
        ]
    };
    let mut stop = args("--stop-after-steps");
    stop.push("50".into());
    common::assert_success(&bin().args(stop).output().unwrap());
    let cp = out.join(SETTLE_CHECKPOINT_FILE);
    let whole = std::fs::read(&cp).unwrap();
    let good: Value = read_compressed_or_json(&cp).unwrap();
    let resume = args("--resume");
    let resume: Vec<&OsStr> = resume.iter().map(|a| a.as_os_str()).collect();
    let refused_here = |needles: &[&str]| {
        let mut n = needles.to_vec();
        n.push(SETTLE_CHECKPOINT_FILE);
        refused(&resume, &n);
        assert!(!out.join("sample.json").exists(), "{needles:?}: a sample");
    };
    let len = whole.len();
    for at in [4, len / 2, len - 1] {
        let mut bad = whole.clone();
        bad[at] ^= 0x01;
        std::fs::write(&cp, &bad).unwrap();
        refused_here(&["corrupt"]);
    }
    std::fs::write(&cp, &whole[..len / 2]).unwrap();
    refused_here(&["corrupt"]);
    let cases: Vec<(Box<dyn FnOnce(&mut Value)>, &[&str])> = vec![
        (
            Box::new(|v| v["state"]["steps"] = Value::from(1_u64 << 62)),
            &["state.steps = 4611686018427387904"],
        ),
        (
            Box::new(|v| v["state"]["time"] = Value::from(1e3)),
            &["state.time"],
        ),
        (
            Box::new(|v| v["poses"][3][0] = serde_json::json!([0.0, 0.0, 0.0, 0.0])),
            &["poses[3]", "unit quaternion"],
        ),
        (
            Box::new(|v| v["wall_time_s"] = Value::from(-1.0)),
            &["wall_time_s"],
        ),
    ];
    for (edit, needles) in cases {
        let mut v = good.clone();
        edit(&mut v);
        write_compressed_atomic(&cp, &v).unwrap();
        refused_here(needles);
    }
    // The checkpoint as it was written resumes.
    std::fs::write(&cp, &whole).unwrap();
    common::assert_success(&bin().args(&resume).output().unwrap());
    assert!(out.join("sample.json").exists());
}

/// (command, config text, needles): each config is refused before any work.
const CONFIGS: &[(&str, &str, &[&str])] = &[
    ("urc", "[links]\nk_nromal = 1.0\n", &["k_nromal", ":2"]),
    ("urc", "[links]\nk_normal = -5.5e6\n", &["links.k_normal"]),
    (
        "urc",
        "[links]\nk_normal = \"stiff\"\n",
        &["invalid type", ":2", "links.k_normal"],
    ),
    ("urc", "[engine]\ndt = 1.0\n", &["engine.dt", "critical"]),
    // Above the critical step of the tube's sectors: refused before the deposit's fall (a deposit,
    // an oedometer on the built-in deposit), not when the DEM engine is built after it.
    (
        "deposit",
        "[engine]\ndt = 1e-3\n",
        &["engine.dt", "critical"],
    ),
    // A deposit falling up or sideways, shaken at 1e300 m/s, in Rapier steps of 1e300 s, with a gap
    // wider than its cell.
    (
        "deposit",
        "[engine]\ngravity = [0.0, 0.0, 9.81]\n",
        &["engine.gravity", "along -z"],
    ),
    (
        "deposit",
        "[engine]\ngravity = [9.81, 0.0, 0.0]\n",
        &["engine.gravity", "along -z"],
    ),
    (
        "deposit",
        "[packing]\nshaking_speed = 1e300\n",
        &["packing.shaking_speed", "1e300"],
    ),
    (
        "deposit",
        "[deposit]\nrapier_dt = 1e300\n",
        &["deposit.rapier_dt", "1e300"],
    ),
    (
        "deposit",
        "[deposit]\nrapier_damping = 1e300\n",
        &["deposit.rapier_damping", "1e300"],
    ),
    ("deposit", "[cell]\ngap = 1e300\n", &["cell.gap = 1e300"]),
    (
        "oedometer",
        "[engine]\ndt = 1e-3\n",
        &["engine.dt", "critical"],
    ),
    (
        "urc",
        "[contact.sector]\nmu = -0.3\n",
        &["contact.sector.mu"],
    ),
    (
        "urc",
        "[urc]\nstop_fragments = 1\n",
        &["urc.stop_fragments"],
    ),
    ("urc", "[tube]\nn_circ = 2\n", &["n_circ"]),
    (
        "urc",
        "[links]\nstrength_tangential = 1.0\nstrength_ratio = 0.3\n",
        &["not both"],
    ),
    (
        "urc",
        "[links]\nweibull_modulus = \"off\"\n",
        &["weibull_modulus", "none"],
    ),
    ("urc", "include = \"nowhere.toml\"\n", &["nowhere.toml"]),
    ("urc", "[links\n", &[":1"]),
    ("shear", "[shear]\nvelocity = 0.0\n", &["shear.velocity"]),
    ("shear", "[shaer]\nvelocity = 0.1\n", &["shaer"]),
    ("deposit", "[packing]\ntubes = 0\n", &["packing.tubes"]),
    ("deposit", "[cell]\ndiameter = 0.02\n", &["cell.diameter"]),
    (
        "deposit",
        "[deposit]\nengine = \"bullet\"\n",
        &["deposit.engine", "bullet", "rapier"],
    ),
    (
        "deposit",
        "[contact.wall]\ndamping_ratio = 2.0\n",
        &["contact.wall.damping_ratio"],
    ),
    (
        "oedometer",
        "[oedometer]\nplate_speed = 1.0\n",
        &["plate_speed"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"load\", until_strain = -0.1 }]\n",
        &["oedometer.phases[0].until_strain"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"unload\", until_stress_fraction = 0.5 }]\n",
        &["oedometer.phases[0]", "unload"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"load\", until_strain = 0.1 }, { action = \"seat\", stress = 1e4 }]\n",
        &["oedometer.phases[1]", "seat", "first"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"seat\", stress = -1.0 }, { action = \"load\", until_strain = 0.1 }]\n",
        &["oedometer.phases[0].stress"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"seat\", stress = 1e4, approach = { velocity = 0.01, until_stress = 1e3 } }, { action = \"load\", until_strain = 0.1 }]\n",
        &["oedometer.phases[0].approach.velocity", "plate_velocity"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"seat\", stress = 1e4, approach = { velocity = 2.0, until_stress = 1e3 } }, { action = \"load\", until_strain = 0.1 }]\n",
        &[
            "oedometer.phases[0].approach.velocity",
            "max_plate_velocity",
        ],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"seat\", stress = 1e4, approach = { velocity = 0.5, until_stress = 2e4 } }, { action = \"load\", until_strain = 0.1 }]\n",
        &["oedometer.phases[0].approach.until_stress", "below"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"seat\", stress = 1e4, approach = { speed = 0.5 } }, { action = \"load\", until_strain = 0.1 }]\n",
        &["speed"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"seat\", stress = 1e4 }, { action = \"unload\", until_stress_fraction = 0.5 }]\n",
        &["oedometer.phases[1]", "unload"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = []\n",
        &["oedometer.phases"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"hold\", stress = 1e5 }]\n",
        &["duration"],
    ),
    (
        "oedometer",
        "[oedometer]\noutput_every = 0\n",
        &["oedometer.output_every"],
    ),
    (
        "oedometer",
        "[engine]\ncundall_damping = 1.5\n",
        &["engine.cundall_damping"],
    ),
    ("oedometer", "[links]\nq = 0.0\n", &["links.q"]),
    // Sizes that drive an allocation: refused with the largest value that fits.
    (
        "deposit",
        "[packing]\ntubes = 1000000000000\n",
        &["packing.tubes", "at most"],
    ),
    (
        "deposit",
        "[cell]\ndiameter = 1e308\n",
        &["cell.diameter", "metres"],
    ),
    (
        "urc",
        "[tube]\nn_circ = 100000000\nn_axial = 100000000\nsphere_radius = 1e-30\n",
        &["tube.n_circ x tube.n_axial", "at most"],
    ),
    // Magnitudes and units no experiment has.
    (
        "urc",
        "[tube]\nouter_diameter = 20.0\nlength = 20.0\nwall_thickness = 2.4\n",
        &["tube.outer_diameter", "metres"],
    ),
    (
        "shear",
        "[tube]\nlength = 1e-7\n",
        &["tube.length", "metres"],
    ),
    (
        "urc",
        "[tube]\ndensity = 2e6\n",
        &["tube.density", "kg/m^3"],
    ),
    // Plausible ranges of the other physical keys: the key, the value, the range and the unit.
    (
        "urc",
        "[links]\nk_normal = 5.5e13\n",
        &["links.k_normal = 5.5e13 N/m", "[1, 1e12] N/m"],
    ),
    (
        "shear",
        "[links]\nk_tangential = 0.5\n",
        &["links.k_tangential", "[1, 1e12] N/m"],
    ),
    (
        "urc",
        "[contact.sector]\nkn = 1e15\n",
        &["contact.sector.kn", "1e12", "N/m"],
    ),
    (
        "deposit",
        "[contact.wall]\nkt = 1e300\n",
        &["contact.wall.kt", "1e12", "N/m"],
    ),
    (
        "urc",
        "[links]\nstrength_normal = 1e12\n",
        &["links.strength_normal", "1e9", "N"],
    ),
    (
        "urc",
        "[links]\nstrength_tangential = 1e308\n",
        &["links.strength_tangential", "1e9", "N"],
    ),
    (
        "oedometer",
        "[links]\nstrength_ratio = 1e-5\n",
        &["links.strength_ratio", "[0.001, 1000]"],
    ),
    ("urc", "[links]\nq = 1e6\n", &["links.q", "[0.1, 100]"]),
    (
        "oedometer",
        "[links]\nweibull_modulus = 1e9\n",
        &["links.weibull_modulus", "1000"],
    ),
    (
        "oedometer",
        "[contact.sector]\nmu = 30.0\n",
        &["contact.sector.mu = 30", "[0, 10]"],
    ),
    (
        "deposit",
        "[contact.wall]\nmu = 1e308\n",
        &["contact.wall.mu", "[0, 10]"],
    ),
    (
        "deposit",
        "[contact.sector]\ndamping_ratio = 1.5\n",
        &["contact.sector.damping_ratio", "[0, 1]"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"seat\", stress = 1e12 }, { action = \"load\", until_strain = 0.1 }]\n",
        &["oedometer.phases[0].stress", "1e10", "Pa"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"seat\", stress = 1e4, approach = { velocity = 0.25, until_stress = 1e300 } }, { action = \"load\", until_strain = 0.1 }]\n",
        &["oedometer.phases[0].approach.until_stress", "1e10", "Pa"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"load\", until_stress = 1e11 }]\n",
        &["oedometer.phases[0].until_stress", "1e10", "Pa"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"load\", until_strain = 0.1 }, { action = \"unload\", until_stress = 1e11 }]\n",
        &["oedometer.phases[1].until_stress", "1e10", "Pa"],
    ),
    (
        "oedometer",
        "[oedometer]\nphases = [{ action = \"load\", until_strain = 0.1 }, { action = \"hold\", stress = 1e11, duration = 0.01 }]\n",
        &["oedometer.phases[1].stress", "1e10", "Pa"],
    ),
    (
        "oedometer",
        "[oedometer]\nstress_levels = [1e4, 1e12]\n",
        &["oedometer.stress_levels = 1e12 Pa", "1e10"],
    ),
    (
        "oedometer",
        "[oedometer]\nstress_levels = [1e5, 1e5]\n",
        &["oedometer.stress_levels", "increasing order"],
    ),
    (
        "oedometer",
        "[oedometer]\ncontrol = \"inertial\"\ninertial_target = 100.0\n",
        &["oedometer.inertial_target", "[1e-9, 1]"],
    ),
    (
        "urc",
        "[engine]\ndt = 1e-20\n",
        &["engine.dt = 1e-20 s", "1e-12"],
    ),
    (
        "shear",
        "[engine]\nskin = 10.0\n",
        &["engine.skin", "0.1", "m"],
    ),
    (
        "deposit",
        "[engine]\ngravity = [0.0, 0.0, -1e308]\n",
        &["engine.gravity", "m/s^2"],
    ),
    (
        "urc",
        "[urc]\nmax_displacement = 1e308\n",
        &["urc.max_displacement", "m"],
    ),
    (
        "shear",
        "[shear]\ncollapse_window = 5.0\n",
        &["shear.collapse_window", "m"],
    ),
    (
        "calibrate",
        concat!(
            "[measurements]\nurc_csv = \"",
            env!("CARGO_MANIFEST_DIR"),
            "/calibration/urc-shells.csv\"\nshear_failure_force = 2000.0\n[calibrate]\ntarget_stiffness = 1e20\n"
        ),
        &["calibrate.target_stiffness", "1e12", "N/m"],
    ),
    (
        "calibrate",
        concat!(
            "[measurements]\nurc_csv = \"",
            env!("CARGO_MANIFEST_DIR"),
            "/calibration/urc-shells.csv\"\nshear_failure_force = 2e12\n"
        ),
        &["measurements.shear_failure_force", "1e9", "N"],
    ),
    // The model a calibration simulates is checked as urc's is, before any work and naming the file.
    (
        "calibrate",
        concat!(
            "[measurements]\nurc_csv = \"",
            env!("CARGO_MANIFEST_DIR"),
            "/calibration/urc-shells.csv\"\nshear_failure_force = 2000.0\n[links]\nk_normal = 1e13\n"
        ),
        &["links.k_normal", "1e12", "N/m"],
    ),
    // Enum keys given a value they do not take: the key and the values it takes.
    (
        "calibrate",
        concat!(
            "[measurements]\nurc_csv = \"",
            env!("CARGO_MANIFEST_DIR"),
            "/calibration/urc-shells.csv\"\nshear_failure_force = 2000.0\n[calibrate]\nweibull_fit = \"moments\"\n"
        ),
        &[
            "calibrate.weibull_fit",
            "moments",
            "maximum-likelihood",
            "regression",
        ],
    ),
    (
        "oedometer",
        "[oedometer]\ncontrol = \"fast\"\n",
        &["oedometer.control", "fast", "constant", "inertial", ":2"],
    ),
    (
        "urc",
        "[urc]\norientation = \"diagonal\"\n",
        &["urc.orientation", "interface", "sector"],
    ),
    (
        "urc",
        "[links]\nweibull_modulus = 3.0\nstrength_scatter = \"tube\"\n",
        &["links.strength_scatter", "cluster"],
    ),
    (
        "deposit",
        "[packing]\norientation = \"sideways\"\n",
        &["packing.orientation", "random"],
    ),
    (
        "urc",
        "[urc]\nplate_velocity = 1e308\n",
        &["urc.plate_velocity", "m/s"],
    ),
    (
        "shear",
        "[shear]\nvelocity = 1e308\n",
        &["shear.velocity", "m/s"],
    ),
    (
        "oedometer",
        "[oedometer]\nmax_plate_velocity = 50.0\n",
        &["oedometer.max_plate_velocity", "m/s"],
    ),
    // Huge values are written as the docs write them (1e308), not as their 309 digits.
    (
        "deposit",
        "[packing]\nfraction = 1e308\n",
        &["packing.fraction", "1e308"],
    ),
    (
        "deposit",
        "[tube]\nlength = -1e308\n",
        &["tube.length", "-1e308"],
    ),
    (
        "urc",
        "[contact.sector]\ndamping_ratio = 1e308\n",
        &["damping_ratio", "1e308"],
    ),
    (
        "shear",
        "[shear]\nvelocity = -1e308\n",
        &["shear.velocity", "-1e308"],
    ),
];

#[test]
fn bad_configs_of_every_command_are_refused_before_any_work() {
    let d = scratch("configs");
    for (k, (command, text, needles)) in CONFIGS.iter().enumerate() {
        let cfg = d.join(format!("c{k}.toml"));
        std::fs::write(&cfg, text).unwrap();
        let out = d.join(format!("out{k}"));
        let started = std::time::Instant::now();
        let mut n = needles.to_vec();
        let name = format!("c{k}.toml");
        n.push(&name);
        // The oedometer without --sample would make the built-in deposit first: it must not start.
        refused(
            &[os(command), cfg.as_os_str(), os("--out"), out.as_os_str()],
            &n,
        );
        assert!(
            started.elapsed().as_secs_f64() < 20.0,
            "{command} {text}: refused late"
        );
        assert!(
            !out.join("deposit").exists(),
            "{command} {text}: work started"
        );
        // Refused before its output directory is made (a calibration's model included).
        assert!(!out.exists(), "{command} {text}: an output directory");
    }
}

#[test]
fn bad_sweeps_are_refused_before_the_first_run() {
    let d = scratch("sweeps");
    let sweep = d.join("sweep.toml");
    let cases: &[(&str, &[&str])] = &[
        (
            "command = \"urc\"\n[[parameter]]\nkey = \"links.k_normal\"\nvalues = [5.5e6, -1.0]\n",
            &["links.k_normal = -1"],
        ),
        (
            "command = \"urc\"\n[[parameter]]\nkey = \"links.k_nromal\"\nvalues = [1.0]\n",
            &["k_nromal"],
        ),
        ("command = \"urc\"\nparameters = 3\n", &["parameters"]),
        (
            "command = \"oedometer\"\n[[parameter]]\nkey = \"links.q\"\nvalues = [2.0]\n",
            &["sample"],
        ),
        // More threads per run than the machine takes, checked before any run starts.
        (
            "command = \"urc\"\nthreads_per_run = 100000\n[[parameter]]\nkey = \"links.q\"\nvalues = [2.0]\n",
            &["threads_per_run 100000", "per core"],
        ),
        // A count that would allocate a trillion runs.
        (
            "command = \"urc\"\n[[parameter]]\nkey = \"links.q\"\nrange = { from = 1.0, to = 3.0, count = 1000000000000 }\n",
            &["count = 1000000000000", "typo"],
        ),
    ];
    for (text, needles) in cases {
        std::fs::write(&sweep, text).unwrap();
        let out = d.join("out");
        let mut n = needles.to_vec();
        n.push("sweep.toml");
        refused(
            &[os("batch"), sweep.as_os_str(), os("--out"), out.as_os_str()],
            &n,
        );
        assert!(!out.join("runs").exists(), "{text}: a run started");
    }
}

#[test]
fn bad_files_of_the_other_parsers_are_refused() {
    let d = scratch("files");
    // A Rockable configuration.
    let conf = d.join("conf0");
    std::fs::write(&conf, "Rockable 20.02.2017\nt 0\ndt banana\n").unwrap();
    refused(
        &[
            os("import-rockable"),
            conf.as_os_str(),
            os("--out"),
            d.join("s.json").as_os_str(),
        ],
        &["conf0"],
    );
    // A raw image whose header is not JSON, and a missing image.
    let header = d.join("image.json");
    std::fs::write(&header, "{ \"dims\": [1, 2").unwrap();
    let find = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/find-shells.toml");
    let find_shells = |image: &Path, needles: &[&str]| {
        refused(
            &[
                os("find-shells"),
                image.as_os_str(),
                find.as_os_str(),
                os("--out"),
                d.join("f").as_os_str(),
            ],
            needles,
        );
    };
    find_shells(&header, &["image.json"]);
    find_shells(&d.join("none.tif"), &["none.tif"]);
    // A detections CSV with a word for a number.
    let det = d.join("detections.csv");
    std::fs::write(&det, "shell,cx,cy,cz,ax,ay,az\n0,0.1,0.2,zero,0,0,1\n").unwrap();
    refused(
        &[
            os("import-shells"),
            det.as_os_str(),
            os("--out"),
            d.join("i").as_os_str(),
        ],
        &["detections.csv"],
    );
    // Detections with a negative count, and with centres in millimetres.
    for (rows, needles) in [
        ("0,0.1,0.2,0.05,0,0,1,0.1,-3\n", &["n_zoi"][..]),
        ("0,100.0,200.0,50.0,0,0,1,0.1,3\n", &["x_m", "metres"][..]),
        ("0,1e308,0.2,0.05,0,0,1,0.1,3\n", &["x_m", "metres"][..]),
        // A row longer than the header, a negative id, an id given twice (named on its second line).
        (
            "0,0,0,0.05,0,0,1,0.1,3,7,8\n",
            &["11 values, the header 9"][..],
        ),
        ("-1,0,0,0.05,0,0,1,0.1,3\n", &["'-1' is not an id"][..]),
        (
            "0,0,0,0.05,0,0,1,0.1,3\n0,0.1,0,0.05,0,0,1,0.1,3\n",
            &["shell 0 is given twice (lines 2 and 3)"][..],
        ),
    ] {
        std::fs::write(
            &det,
            format!("shell,x_m,y_m,z_m,axis_x,axis_y,axis_z,error,n_zoi\n{rows}"),
        )
        .unwrap();
        let mut n = needles.to_vec();
        n.push("detections.csv:");
        refused(
            &[
                os("import-shells"),
                det.as_os_str(),
                os("--out"),
                d.join("i").as_os_str(),
            ],
            &n,
        );
        assert!(!d.join("i").exists(), "{rows}: an output");
    }
    // An import's cell out of any plausible size or place (named with the config), or cutting a
    // shell (named with the detections' line).
    std::fs::write(
        &det,
        "shell,x_m,y_m,z_m,axis_x,axis_y,axis_z,error,n_zoi\n0,0,0,0.05,0,0,1,0.1,3\n1,0.3,0,0.05,0,0,1,0.1,3\n",
    )
    .unwrap();
    let import_cfg = d.join("import-cell.toml");
    for (cell, needles) in [
        (
            "diameter = 1e308",
            &["import-cell.toml", "cell.diameter", "range"][..],
        ),
        (
            "centre = [1e300, 0.0]",
            &["import-cell.toml", "cell.centre[0]"][..],
        ),
        ("bottom = nan", &["import-cell.toml", "cell.bottom"][..]),
        (
            "gap = 1e300",
            &["import-cell.toml", "cell.gap", "1e300"][..],
        ),
        ("diameter = 0.1", &["cell.diameter", "detections.csv:2"][..]),
        ("bottom = 0.2", &["cell.bottom", "detections.csv:2"][..]),
    ] {
        std::fs::write(&import_cfg, format!("[cell]\n{cell}\n")).unwrap();
        refused(
            &[
                os("import-shells"),
                det.as_os_str(),
                os("--config"),
                import_cfg.as_os_str(),
                os("--out"),
                d.join("i").as_os_str(),
            ],
            needles,
        );
        assert!(!d.join("i").exists(), "[cell] {cell}: an output");
    }
    // Counts announced beyond what a file holds or memory takes: a Rockable block, raw image dims.
    let conf = d.join("conf1");
    std::fs::write(
        &conf,
        "Rockable 29-01-2018\nt 0\nParticles 1000000000000000\n",
    )
    .unwrap();
    refused(
        &[
            os("import-rockable"),
            conf.as_os_str(),
            os("--out"),
            d.join("s.json").as_os_str(),
        ],
        &["conf1", "Particles 1000000000000000"],
    );
    std::fs::write(
        &header,
        r#"{"format": "shellcrush-volume", "version": 1, "dims": [100000, 100000, 100000], "voxel_size_m": 1e-3, "dtype": "u8"}"#,
    )
    .unwrap();
    find_shells(&header, &["image.json", "dims 100000 x 100000 x 100000"]);
    // Measurement CSVs of the calibration: a word, and strengths all equal.
    for (name, rows) in [
        ("word.csv", "peak_force_n\n100\nstrong\n"),
        ("equal.csv", "peak_force_n\n100\n100\n100\n"),
    ] {
        std::fs::write(d.join(name), rows).unwrap();
        let cfg = d.join(format!("{name}.toml"));
        std::fs::write(
            &cfg,
            format!("[measurements]\nurc_csv = \"{name}\"\nshear_failure_force = 2000.0\n"),
        )
        .unwrap();
        refused(
            &[
                os("calibrate"),
                cfg.as_os_str(),
                os("--out"),
                d.join("c").as_os_str(),
            ],
            &[name],
        );
    }
    // Prediction from a run directory without its CSV.
    refused(
        &[os("predict"), os("--run"), d.as_os_str()],
        &["summary.json"],
    );
}

/// Every numeric flag is checked as a config key is: refused in one line naming the flag, before any
/// output is written.
#[test]
fn bad_numeric_flags_are_refused_naming_the_flag() {
    let d = scratch("flags");
    let sample = d.join("sample.json");
    let mut later = cell_sample();
    later.state.time = 1.0;
    later.write(&sample).unwrap();
    let find = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/find-shells.toml");
    let (s, f, out) = (
        sample.to_str().unwrap(),
        find.to_str().unwrap(),
        d.join("out"),
    );
    let o = out.to_str().unwrap();
    let image = d.join("image.json");
    let i = image.to_str().unwrap();
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["export-rockable", s, "--tmax=-1", "--out", o],
            &["--tmax", "> 0"],
        ),
        (
            &["export-rockable", s, "--tmax", "nan", "--out", o],
            &["--tmax"],
        ),
        (
            &["export-rockable", s, "--tmax", "0.5", "--out", o],
            &["--tmax 0.5 s", "sample's time 1 s"],
        ),
        (
            &["find-shells", s, f, "--out", o, "--threshold", "nan"],
            &["--threshold"],
        ),
        (
            &["find-shells", s, f, "--out", o, "--voxel-size=-1"],
            &["--voxel-size"],
        ),
        (
            &["compare", o, o, "--max-peak-difference", "nan"],
            &["--max-peak-difference"],
        ),
        (&["bench", "--steps", "0"], &["--steps", ">= 1"]),
        (
            &["bench", "--thread-counts", "1,100000"],
            &["--thread-counts 100000", "per core"],
        ),
        (&["bench", "--repeats", "0"], &["--repeats", ">= 1"]),
        (
            &["deposit", "--out", o, "--stop-after-steps", "0"],
            &["--stop-after-steps", ">= 1"],
        ),
        (
            &["oedometer", "--out", o, "--stop-after-minutes", "nan"],
            &["--stop-after-minutes"],
        ),
        (&["predict", "--e0", "nan"], &["--e0"]),
        (
            &["predict", "--e0", "3.8", "--max-strain", "5"],
            &["--max-strain 5", "ln(1 + e0)"],
        ),
        (
            &["predict", "--e0", "0.5"],
            &["--tube-void-ratio", "below --e0 0.5"],
        ),
        (
            &[
                "voxelize",
                s,
                "--voxel",
                "1e-3",
                "--out",
                i,
                "--dents",
                "1000000000000000000",
            ],
            &["--dents", "at most"],
        ),
        (
            &["synthetic-shells", "--sd-force=-1", "--out", o],
            &["--sd-force"],
        ),
        (
            &["synthetic-shells", "--mean-force", "nan", "--out", o],
            &["--mean-force"],
        ),
        (
            &["synthetic-shells", "--count", "100000000000000", "--out", o],
            &["--count", "at most"],
        ),
    ];
    for (args, needles) in cases {
        let args: Vec<&OsStr> = args.iter().map(OsStr::new).collect();
        refused(&args, needles);
        assert!(!out.exists() && !image.exists(), "{args:?}: an output");
    }
}

/// A command line clap refuses (an unknown or misspelt flag, a missing argument) exits 1 with what is
/// wrong and the fix on the first line, then clap's usage line.
#[test]
fn bad_command_lines_say_what_is_wrong_and_the_fix_first() {
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["urc", "--outt", "x"],
            &["'--outt'", "similar argument", "'--out'"],
        ),
        (&["urc", "--foo"], &["'--foo'", "shellcrush urc --help"]),
        (
            &["import-rockable"],
            &["--out <OUT>", "<CONF>", "import-rockable --help"],
        ),
        (
            &["predict", "--e0", "1", "--slope", "-1"],
            &["'-1'", "--flag=-1"],
        ),
        (&["bogus"], &["'bogus'", "shellcrush --help"]),
    ];
    for (args, needles) in cases {
        let out = bin().args(*args).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 2, "{args:?}: {err}");
        for n in *needles {
            assert!(lines[0].contains(n), "{args:?}: '{}' lacks '{n}'", lines[0]);
        }
        assert!(lines[1].starts_with("Usage: shellcrush"), "{args:?}: {err}");
    }
}

#[test]
fn bad_options_and_outputs_are_refused_at_once() {
    let d = scratch("options");
    refused(
        &[
            os("--threads"),
            os("100000"),
            os("urc"),
            os("--out"),
            d.join("u").as_os_str(),
        ],
        &["--threads"],
    );
    // An output directory that cannot be made (a file stands in its way): refused before the deposit.
    let file = d.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/deposit-20.toml");
    let started = std::time::Instant::now();
    refused(
        &[
            os("deposit"),
            cfg.as_os_str(),
            os("--out"),
            file.join("out").as_os_str(),
        ],
        &["a-file"],
    );
    assert!(
        started.elapsed().as_secs_f64() < 5.0,
        "refused only after the deposit"
    );
    // An output directory named by an existing file: said so, not "File exists".
    refused(
        &[os("urc"), os("--out"), file.as_os_str()],
        &["a-file", "not a directory", "give --out a directory"],
    );
}

/// A run whose figures cannot be written (a file where plots/ should be, as a full disk would) exits 1
/// and says so in run.json instead of `ok`.
#[test]
fn a_run_whose_figures_fail_is_recorded_as_failed() {
    let d = scratch("plots");
    std::fs::create_dir_all(d.join("out")).unwrap();
    std::fs::write(d.join("out/plots"), "in the way").unwrap();
    let cfg = d.join("urc.toml");
    std::fs::write(&cfg, "[urc]\nmax_displacement = 1e-5\n").unwrap();
    refused(
        &[
            os("--quiet"),
            os("urc"),
            cfg.as_os_str(),
            os("--out"),
            d.join("out").as_os_str(),
        ],
        &["plots"],
    );
    let run = read_json(&d.join("out/run.json"));
    assert_eq!(run["exit_status"], "error", "{run}");
    assert!(run["error"].as_str().unwrap().contains("plots"), "{run}");
}

/// Images and their options: voxelize's flags out of any plausible range (a dent larger than the
/// shell, a wall deviating by 200 %, a box or a voxel in other units), find-shells' threshold outside
/// the image's grey values, its voxel size and its config's lengths and counts (a count that would
/// allocate beyond memory, a shell in millimetres): each refused in one line naming the flag or key,
/// and no image or output written.
#[test]
fn bad_image_options_and_search_configs_are_refused() {
    let d = scratch("images");
    let sample = d.join("sample.json");
    cell_sample().write(&sample).unwrap();
    let image = d.join("image.tif");
    let s = sample.to_str().unwrap();
    let im = image.to_str().unwrap();
    let voxelize = |extra: &[&'static str]| -> Vec<&str> {
        let mut args = vec!["voxelize", s, "--voxel", "1e-3", "--out", im];
        args.extend_from_slice(extra);
        args
    };
    let truth_dir = d.join("truth-dir");
    std::fs::create_dir_all(&truth_dir).unwrap();
    let cases: &[(Vec<&str>, &[&str])] = &[
        (
            voxelize(&["--thickness-variation", "2"]),
            &["--thickness-variation", "0.5"],
        ),
        (
            voxelize(&["--thickness-variation", "1e300"]),
            &["--thickness-variation", "1e300"],
        ),
        (
            voxelize(&["--dent-radius=-1"]),
            &["--dent-radius", "without --dents"],
        ),
        (
            voxelize(&["--dents", "5", "--dent-radius", "1e300"]),
            &["--dent-radius", "outer radius"],
        ),
        (
            voxelize(&["--box", "0,0,0,1e300,1e300,1e300"]),
            &["--box", "metres"],
        ),
        (
            vec!["voxelize", s, "--voxel", "1e-300", "--out", im],
            &["--voxel", "1e-300", "metres"],
        ),
        (
            [voxelize(&["--truth"]), vec![truth_dir.to_str().unwrap()]].concat(),
            &["--truth", "directory"],
        ),
    ];
    for (args, needles) in cases {
        let args: Vec<&OsStr> = args.iter().map(OsStr::new).collect();
        refused(&args, needles);
        assert!(!image.exists(), "{args:?}: an image");
    }
    // A good image, then the searches in it.
    let made = bin()
        .args(voxelize(&[]).iter().map(OsStr::new))
        .output()
        .unwrap();
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let paper = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/find-shells.toml"),
    )
    .unwrap();
    let out = d.join("found");
    let find = |config: &Path, extra: &[&str], needles: &[&str]| {
        let mut args: Vec<&OsStr> = vec![
            os("find-shells"),
            image.as_os_str(),
            config.as_os_str(),
            os("--out"),
            out.as_os_str(),
        ];
        args.extend(extra.iter().map(OsStr::new));
        refused(&args, needles);
        assert!(!out.exists(), "{extra:?} {}: an output", config.display());
    };
    let good = d.join("find.toml");
    std::fs::write(&good, &paper).unwrap();
    find(
        &good,
        &["--threshold", "300"],
        &["--threshold 300", "8-bit", "image.tif"],
    );
    find(&good, &["--threshold", "0"], &["--threshold 0", "8-bit"]);
    find(
        &good,
        &["--voxel-size", "1e-300"],
        &["--voxel-size 1e-300", "metres"],
    );
    for (k, (section, key, value)) in [
        ("search", "points_around", "100000000000"),
        ("search", "points_along", "100000000000"),
        ("seeds", "sphere_points", "10000000000000"),
        ("seeds", "fit_passes", "100000000000"),
    ]
    .into_iter()
    .enumerate()
    {
        let cfg = d.join(format!("count{k}.toml"));
        std::fs::write(&cfg, format!("[{section}]\n{key} = {value}\n")).unwrap();
        find(
            &cfg,
            &[],
            &[
                &format!("{section}.{key}"),
                "beyond",
                &format!("count{k}.toml"),
            ],
        );
    }
    let mm = d.join("mm.toml");
    std::fs::write(
        &mm,
        "[shell]\nouter_diameter = 17.0\nwall_thickness = 2.4\nlength = 17.0\n",
    )
    .unwrap();
    find(&mm, &[], &["shell.outer_diameter", "metres", "mm.toml"]);
}

/// A device, a pipe or a directory given for an input file is refused at once, naming it: /dev/zero
/// read whole would fill the memory, a pipe would block for ever.
#[test]
fn devices_pipes_and_directories_given_as_inputs_are_refused_at_once() {
    let d = scratch("devices");
    let pipe = d.join("pipe.toml");
    let made = std::process::Command::new("mkfifo")
        .arg(&pipe)
        .status()
        .unwrap();
    assert!(made.success());
    let include = d.join("include.toml");
    std::fs::write(&include, "include = \"/dev/zero\"\n").unwrap();
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let (p, i, dir) = (
        pipe.to_str().unwrap(),
        include.to_str().unwrap(),
        d.to_str().unwrap(),
    );
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["urc", "/dev/zero", "--out", o],
            &["/dev/zero", "regular file"],
        ),
        (&["urc", p, "--out", o], &["pipe.toml", "regular file"]),
        (&["urc", dir, "--out", o], &["regular file"]),
        (&["urc", i, "--out", o], &["/dev/zero", "regular file"]),
        (
            &["oedometer", "--sample", "/dev/zero", "--out", o],
            &["sample /dev/zero", "regular file"],
        ),
        (
            &["import-shells", "/dev/zero", "--out", o],
            &["/dev/zero", "regular file"],
        ),
    ];
    for (args, needles) in cases {
        let started = std::time::Instant::now();
        let args: Vec<&OsStr> = args.iter().map(OsStr::new).collect();
        refused(&args, needles);
        assert!(
            started.elapsed().as_secs_f64() < 10.0,
            "{args:?}: refused late"
        );
    }
}

/// A run pointed at the directory of another command's run (its run.json says which) is refused, with
/// or without --resume, and leaves that run's files as they were.
#[test]
fn a_run_into_another_commands_directory_is_refused_and_leaves_it_alone() {
    let d = scratch("other-command");
    let record = r#"{"command": "deposit", "exit_status": "ok"}"#;
    let summary = r#"{"n_tubes": 20}"#;
    let cases: &[(&[&str], &str)] = &[
        (&["urc"], "deposit"),
        (&["shear"], "deposit"),
        (&["oedometer", "--resume"], "deposit"),
        (&["deposit", "--resume"], "urc"),
    ];
    for (k, (args, other)) in cases.iter().enumerate() {
        let dir = d.join(format!("run{k}"));
        std::fs::create_dir_all(&dir).unwrap();
        let record = record.replace("deposit", other);
        std::fs::write(dir.join("run.json"), &record).unwrap();
        std::fs::write(dir.join("summary.json"), summary).unwrap();
        let mut a: Vec<&OsStr> = args.iter().map(OsStr::new).collect();
        a.extend([os("--out"), dir.as_os_str()]);
        refused(&a, &[&format!("`{other}` run"), "another --out"]);
        assert_eq!(
            std::fs::read_to_string(dir.join("run.json")).unwrap(),
            record
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("summary.json")).unwrap(),
            summary
        );
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            2,
            "{args:?}: files added"
        );
    }
}

/// An output path that is a symbolic link, a pipe or a device is refused, and left as it was: the
/// atomic rename would replace it (a device, as root), a pipe would block.
#[test]
fn outputs_that_are_not_regular_files_are_left_alone() {
    let d = scratch("special-outputs");
    let target = d.join("target.csv");
    std::fs::write(&target, "kept\n").unwrap();
    let link = d.join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let pipe = d.join("pipe.csv");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&pipe)
            .status()
            .unwrap()
            .success()
    );
    for out in [&link, &pipe] {
        refused(
            &[os("synthetic-shells"), os("--out"), out.as_os_str()],
            &[out.to_str().unwrap(), "not a regular file"],
        );
    }
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "kept\n");
    assert!(
        std::fs::symlink_metadata(&pipe)
            .unwrap()
            .file_type()
            .is_fifo()
    );
}

/// A native conf whose sector stands at 1e300 m (far from every place of its tube) is refused naming
/// the line, not a panic.
#[test]
fn a_native_sector_far_from_its_tube_is_refused_naming_its_line() {
    let d = scratch("rockable-far");
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/rockable/urc12-interface");
    for f in ["shapes.shp", "drivingSystem.txt"] {
        std::fs::copy(case.join(f), d.join(f)).unwrap();
    }
    let input = std::fs::read_to_string(case.join("input.txt")).unwrap();
    let mut edited = false;
    let lines: Vec<String> = input
        .lines()
        .map(|l| {
            let mut words: Vec<&str> = l.split_whitespace().collect();
            if !edited && words.first() == Some(&"Sector12") {
                edited = true;
                words[4] = "1e300";
                return words.join(" ");
            }
            l.to_string()
        })
        .collect();
    assert!(edited);
    let conf = d.join("input.txt");
    std::fs::write(&conf, lines.join("\n") + "\n").unwrap();
    refused(
        &[
            os("import-rockable"),
            conf.as_os_str(),
            os("--out"),
            d.join("s.json").as_os_str(),
        ],
        &["input.txt:", "cluster 0"],
    );
}

/// A bad value echoed in the error is shown readable: a NUL escaped, a 3 MB string cut, on one line.
#[test]
fn an_echoed_bad_value_is_escaped_and_cut() {
    let d = scratch("echo");
    let nul = d.join("nul.toml");
    std::fs::write(&nul, "[urc]\norientation = \"inter\\u0000face\"\n").unwrap();
    let out = refused(
        &[
            os("urc"),
            nul.as_os_str(),
            os("--out"),
            d.join("o").as_os_str(),
        ],
        &["urc.orientation", "inter\\u{0}face"],
    );
    assert!(!out.stderr.contains(&0u8), "a raw NUL on stderr");
    let long = d.join("long.toml");
    std::fs::write(
        &long,
        format!("[urc]\norientation = \"{}\"\n", "a".repeat(3_000_000)),
    )
    .unwrap();
    let out = refused(
        &[
            os("urc"),
            long.as_os_str(),
            os("--out"),
            d.join("o").as_os_str(),
        ],
        &["long.toml", "(cut)"],
    );
    assert!(
        out.stderr.len() < 2100,
        "{} bytes of stderr",
        out.stderr.len()
    );
}
