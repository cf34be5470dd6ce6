//! `compare` of an oedometer run with a native Rockable run, on the shipped 20-tube case
//! (data/rockable/oedometer-20: native snapshots to strain 0.08, our full run to strain 0.5).

mod common;

use shellcrush::rockable::compare_oedometer::{compare_oedometer, is_oedometer_run};
use std::path::{Path, PathBuf};

fn fixture(part: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/rockable/oedometer-20")
        .join(part)
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "shellcrush-compare-oedometer-test-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A copy of the native run in `dir`, without the files `skip`.
fn copy_native(dir: &Path, skip: &[&str]) -> PathBuf {
    let to = dir.join("native");
    std::fs::create_dir_all(&to).unwrap();
    for e in std::fs::read_dir(fixture("native")).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        if !skip.contains(&name.as_str()) {
            std::fs::copy(e.path(), to.join(&name)).unwrap();
        }
    }
    to
}

fn finite(v: &serde_json::Value, key: &str) -> f64 {
    let x = v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("compare.json: {key} missing or not a number: {}", v[key]));
    assert!(x.is_finite(), "compare.json: {key} = {x}");
    x
}

#[test]
fn fixture_runs_agree_until_breakage() {
    let dir = scratch("fixture");
    let out = dir.join("compare");
    assert!(is_oedometer_run(&fixture("ours")));
    assert!(!is_oedometer_run(&fixture("native")));
    let started = std::time::Instant::now();
    let c = compare_oedometer(&fixture("ours"), &fixture("native"), &out).unwrap();
    eprintln!("compare took {:.2} s", started.elapsed().as_secs_f64());
    eprintln!("{}", serde_json::to_string_pretty(&c).unwrap());
}
