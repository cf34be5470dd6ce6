//! A config file is its command's built-in defaults with the file's keys laid over them, key by key at
//! every depth: for every command and every key of its defaults, a file changing that one key resolves
//! to the defaults with that key changed and nothing else (files, includes and batch sweeps alike).

mod common;
use serde::Serialize;
use serde::de::DeserializeOwned;
use shellcrush::batch::stage::Protocol;
use shellcrush::calibrate::config::CalibrationConfig;
use shellcrush::config::{ContactConfig, defaults_table, load, resolve};
use shellcrush::protocols::deposit::DepositConfig;
use shellcrush::protocols::oedometer::OedometerConfig;
use shellcrush::protocols::shear::ShearConfig;
use shellcrush::protocols::urc::UrcConfig;
use shellcrush::xray::find::config::FindConfig;
use shellcrush::xray::import::ImportConfig;
use std::path::PathBuf;
use toml::{Table, Value};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shellcrush-defaults-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every leaf of a table (a value that is not a table), by its path of keys.
fn leaves(t: &Table, prefix: &[String], out: &mut Vec<(Vec<String>, Value)>) {
    for (k, v) in t {
        let mut path = prefix.to_vec();
        path.push(k.clone());
        match v {
            Value::Table(sub) => leaves(sub, &path, out),
            other => out.push((path, other.clone())),
        }
    }
}

/// A value of the same type that differs (strings, which name enum variants, stay as they are).
fn altered(v: &Value) -> Value {
    match v {
        Value::Float(x) => Value::Float(if *x == 0.0 { 0.125 } else { x * 1.5 }),
        Value::Integer(i) => Value::Integer(i + 1),
        Value::Boolean(b) => Value::Boolean(!b),
        Value::Array(a) if a.iter().all(|x| matches!(x, Value::Float(_))) => {
            Value::Array(a.iter().map(altered).collect())
        }
        other => other.clone(),
    }
}

fn set(t: &mut Table, path: &[String], v: Value) {
    if path.len() == 1 {
        t.insert(path[0].clone(), v);
        return;
    }
    let sub = t
        .entry(path[0].clone())
        .or_insert_with(|| Value::Table(Table::new()));
    set(sub.as_table_mut().unwrap(), &path[1..], v);
}

/// For every key of T's defaults: a file holding only that key, changed, resolves to the defaults with
/// that key changed; returns how many keys were tried.
fn every_key_keeps_the_other_defaults<T: Serialize + DeserializeOwned + Default>(
    what: &str,
) -> usize {
    let defaults = defaults_table::<T>().unwrap();
    let mut keys = Vec::new();
    leaves(&defaults, &[], &mut keys);
    assert!(keys.len() > 5, "{what}: {} keys", keys.len());
    for (path, value) in &keys {
        let mut file = Table::new();
        let v = altered(value);
        set(&mut file, path, v.clone());
        let resolved: T = resolve(file, what).unwrap_or_else(|e| panic!("{what} {path:?}: {e}"));
        let got = Table::try_from(&resolved).unwrap();
        let mut expected = defaults.clone();
        set(&mut expected, path, v);
        assert_eq!(
            got,
            expected,
            "{what}: changing {} changed others",
            path.join(".")
        );
    }
    keys.len()
}

#[test]
fn every_command_keeps_its_defaults_around_one_changed_key() {
    let n = every_key_keeps_the_other_defaults::<OedometerConfig>("oedometer")
        + every_key_keeps_the_other_defaults::<DepositConfig>("deposit")
        + every_key_keeps_the_other_defaults::<UrcConfig>("urc")
        + every_key_keeps_the_other_defaults::<ShearConfig>("shear")
        + every_key_keeps_the_other_defaults::<FindConfig>("find-shells")
        + every_key_keeps_the_other_defaults::<ImportConfig>("import-shells");
    assert!(n > 150, "{n} keys tried");
}

#[test]
fn the_issue_cases_keep_the_oedometer_table_3_defaults() {
    let d = scratch("issue");
    let read = |name: &str, text: &str| -> OedometerConfig {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        load(Some(&p)).unwrap()
    };
    let base = OedometerConfig::default();
    let c = read("links.toml", "[links]\nstrength_normal = 200.0\n");
    assert_eq!(c.links.strength_normal, 200.0);
    assert_eq!(c.links.weibull_modulus, Some(7.2));
    assert_eq!(c.links.strength_ratio, Some(0.34));
    assert_eq!(c.links.seed, base.links.seed);
    assert_eq!(c.links.strength_scatter, base.links.strength_scatter);
    let c = read("engine.toml", "[engine]\ndt = 9e-8\n");
    assert_eq!(c.engine.gravity, [0.0, 0.0, -9.81]);
    assert_eq!(c.engine.cundall_damping, 0.3);
    let c = read("contact.toml", "[contact.sector]\nmu = 0.5\n");
    assert_eq!(c.contact.sector.mu, 0.5);
    assert_eq!(c.contact.sector.damping_ratio, Some(0.95));
    assert_eq!(c.contact.wall, base.contact.wall);
    // An exclusive key given by the file replaces its partner's default...
    let c = read("tangential.toml", "[links]\nstrength_tangential = 300.0\n");
    assert_eq!(
        (c.links.strength_tangential, c.links.strength_ratio),
        (Some(300.0), None)
    );
    let c = read(
        "restitution.toml",
        "[contact.wall]\nrestitution_squared = 0.2\n",
    );
    assert_eq!(
        (
            c.contact.wall.restitution_squared,
            c.contact.wall.damping_ratio
        ),
        (Some(0.2), None)
    );
    assert_eq!(c.contact.wall.mu, 0.15);
    // ...and "none" turns the default Weibull scatter off, with its seed and scatter mode.
    let c = read("uniform.toml", "[links]\nweibull_modulus = \"none\"\n");
    assert_eq!(
        (
            c.links.weibull_modulus,
            c.links.seed,
            c.links.strength_scatter
        ),
        (None, None, None)
    );
    assert_eq!(c.links.strength_ratio, Some(0.34));
    // Both partners in one file are still refused, as is a bad "none".
    let p = d.join("both.toml");
    std::fs::write(
        &p,
        "[links]\nstrength_tangential = 3.0\nstrength_ratio = 0.3\n",
    )
    .unwrap();
    let c: OedometerConfig = load(Some(&p)).unwrap();
    assert!(c.validate(None).unwrap_err().contains("not both"));
    let p = d.join("bad.toml");
    std::fs::write(&p, "[links]\nweibull_modulus = \"off\"\n").unwrap();
    let e = load::<OedometerConfig>(Some(&p)).unwrap_err().0;
    assert!(e.contains("bad.toml:2") && e.contains("\"none\""), "{e}");
}

#[test]
fn includes_and_sweep_tables_are_laid_over_the_defaults_too() {
    let d = scratch("include");
    std::fs::write(d.join("params.toml"), "[links]\nk_normal = 6e6\n").unwrap();
    std::fs::write(
        d.join("run.toml"),
        "include = \"params.toml\"\n[contact.sector]\nmu = 0.4\n",
    )
    .unwrap();
    let c: OedometerConfig = load(Some(&d.join("run.toml"))).unwrap();
    let base = OedometerConfig::default();
    assert_eq!(c.links.k_normal, 6e6);
    assert_eq!(c.links.weibull_modulus, base.links.weibull_modulus);
    assert_eq!(c.contact.sector.damping_ratio, Some(0.95));
    assert_eq!(c.contact.sector.kn, base.contact.sector.kn);
    // A sweep's run table holds only the keys the sweep and its base set.
    let mut t = Table::new();
    set(
        &mut t,
        &["links".into(), "strength_normal".into()],
        Value::Float(150.0),
    );
    Protocol::Oedometer.check(&t, "sweep").unwrap();
    let c: OedometerConfig = resolve(t, "sweep").unwrap();
    assert_eq!(c.links.weibull_modulus, Some(7.2));
    assert_eq!(c.links.strength_normal, 150.0);
}

#[test]
fn calibrate_keeps_its_section_defaults() {
    let d = scratch("calibrate");
    std::fs::write(d.join("urc.csv"), "peak_force_n\n100\n110\n").unwrap();
    std::fs::write(
        d.join("cal.toml"),
        "[measurements]\nurc_csv = \"urc.csv\"\nshear_failure_force = 2000.0\n[urc]\nplate_velocity = 0.02\n",
    )
    .unwrap();
    let c: CalibrationConfig = shellcrush::calibrate::load(&d.join("cal.toml")).unwrap();
    assert_eq!(c.urc.plate_velocity, 0.02);
    assert_eq!(
        c.urc.stop_fragments, 2,
        "the calibration's own default, kept"
    );
}

#[test]
fn a_partial_contact_section_is_complete() {
    let d = scratch("contact");
    std::fs::write(d.join("c.toml"), "[contact.sector]\nmu = 0.5\n").unwrap();
    let c: UrcConfig = load(Some(&d.join("c.toml"))).unwrap();
    assert_eq!(
        c.contact.sector,
        ContactConfig {
            mu: 0.5,
            ..UrcConfig::default().contact.sector
        }
    );
}

#[test]
fn run_json_records_the_resolved_config() {
    let d = scratch("run-json");
    let out = common::run_in(
        &d,
        "urc",
        "[links]\nstrength_normal = 90.0\n[urc]\nmax_displacement = 1e-5\n",
        &[],
    );
    common::assert_success(&out);
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/run.json")).unwrap()).unwrap();
    let links = &run["config"]["links"];
    assert_eq!(links["strength_normal"], 90.0);
    assert_eq!(links["k_normal"], 5.5e6, "{run}");
    assert_eq!(run["config"]["urc"]["stop_fragments"], 4);
}
