//! `export-rockable --oedometer`: the shipped 20-tube sample with the laws of our run of it reproduces the
//! native reference's input (data/rockable/oedometer-20/native, made by hand from an older export):
//! every line but the date, the end time and the list-update intervals the same, the driving and the
//! extractors the same; what the native driving cannot express is refused naming the key.

mod common;
use common::{assert_one_line_error, assert_success, bin};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/rockable/oedometer-20")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "shellcrush-export-oedo-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The `key value...` option and law lines of a native input (before its particles), as numbers where
/// they are numbers.
fn options(path: &Path) -> BTreeMap<String, Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .take_while(|l| !l.starts_with("Particles"))
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let mut w = l.split_whitespace();
            let key = w.next().unwrap().to_string();
            let rest: Vec<&str> = w.collect();
            // Law lines carry their groups: the key is the name with the groups.
            let (key, values) = if rest.len() == 3 && key.ends_with("Contact")
                || key.ends_with("InnerBond")
                || key == "density"
            {
                let n = rest.len() - 1;
                (format!("{key} {}", rest[..n].join(" ")), vec![rest[n]])
            } else {
                (key, rest)
            };
            let values = values
                .iter()
                .map(|v| v.parse::<f64>().map_or(v.to_string(), |x| format!("{x:e}")))
                .collect();
            (key, values)
        })
        .collect()
}

fn export(dir: &Path, config: &Path) -> std::process::Output {
    bin()
        .arg("export-rockable")
        .arg(fixture().join("sample.json"))
        .arg("--oedometer")
        .arg("--config")
        .arg(config)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap()
}

#[test]
fn the_export_reproduces_the_native_reference_input() {
    let d = scratch("export");
    let out = export(&d, &fixture().join("ours/oedometer.toml"));
    assert_success(&out);
    let native = fixture().join("native");
    let (ours, theirs) = (
        options(&d.join("input.txt")),
        options(&native.join("input.txt")),
    );
    // Set by hand in the reference; ours follow from the programme (see below).
    let by_hand = ["tmax", "interConf"];
    for (k, v) in &theirs {
        if !by_hand.contains(&k.as_str()) {
            assert_eq!(ours.get(k), Some(v), "{k}");
        }
    }
    assert_eq!(ours.len(), theirs.len());
    let lines = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .skip_while(|l| !l.starts_with("Particles"))
            .map(String::from)
            .collect()
    };
    assert_eq!(
        lines(&d.join("input.txt")),
        lines(&native.join("input.txt")),
        "particles, interactions, interfaces"
    );
    assert_eq!(
        std::fs::read_to_string(d.join("shapes.shp")).unwrap(),
        std::fs::read_to_string(native.join("shapes.shp")).unwrap()
    );
    for f in ["drivingSystem.txt", "dataExtractors.txt"] {
        let words = |p: &Path| -> Vec<String> {
            std::fs::read_to_string(p)
                .unwrap()
                .split_whitespace()
                .map(|w| w.parse::<f64>().map_or(w.to_string(), |x| format!("{x:e}")))
                .collect()
        };
        assert_eq!(words(&d.join(f)), words(&native.join(f)), "{f}");
    }
    // The end: strain 0.5 between the plates' faces, H0 = 0.034267 m, at 0.05 m/s from t0. The
    // reference's hand-set 0.3336 s is 2.4 % later (strain 0.519).
    let num = |m: &BTreeMap<String, Vec<String>>, k: &str| m[k][0].parse::<f64>().unwrap();
    let (t0, h0) = (num(&ours, "t"), 0.034267);
    let expected = t0 + h0 * (1.0 - (-0.5f64).exp()) / 0.05;
    assert!(
        (num(&ours, "tmax") / expected - 1.0).abs() < 1e-5,
        "{}",
        num(&ours, "tmax")
    );
    assert!((num(&theirs, "tmax") / num(&ours, "tmax") - 1.0).abs() < 0.03);
    // A snapshot every 0.01 of strain.
    let every = h0 * (1.0 - (-0.01f64).exp()) / 0.05;
    assert!((num(&ours, "interConf") / every - 1.0).abs() < 1e-5);
}

#[test]
fn what_the_native_driving_cannot_express_is_refused() {
    let d = scratch("refused");
    let cases = [
        ("control = \"inertial\"\n", "oedometer.control"),
        (
            "control = \"constant\"\nphases = [{ action = \"load\", until_strain = 0.2 }, { action = \"unload\", until_stress_fraction = 0.5 }]\n",
            "oedometer.phases[1]",
        ),
        (
            "control = \"constant\"\nphases = [{ action = \"load\", until_stress = 1e6 }]\n",
            "oedometer.phases[0].until_stress",
        ),
    ];
    for (k, (line, needle)) in cases.iter().enumerate() {
        let cfg = d.join(format!("c{k}.toml"));
        std::fs::write(
            &cfg,
            format!("[links]\nweibull_modulus = \"none\"\n[oedometer]\n{line}"),
        )
        .unwrap();
        assert_one_line_error(&export(&d.join(format!("o{k}")), &cfg), &[needle]);
    }
    // The oedometer's default Weibull strengths cannot be carried by one native f_I*.
    let cfg = d.join("weibull.toml");
    std::fs::write(&cfg, "[engine]\ndt = 9.5e-8\n").unwrap();
    assert_one_line_error(
        &export(&d.join("w"), &cfg),
        &["links.weibull_modulus", "none"],
    );
}
