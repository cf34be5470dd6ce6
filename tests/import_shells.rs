//! `shellcrush import-shells`: round trip of a deposit, perturbed detections, bad inputs.

mod common;

use common::{assert_one_line_error, assert_success, bin};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use shellcrush::io::Sample;
use shellcrush::math::{DQuat, DVec3};
use shellcrush::protocols::deposit::{self, DepositConfig};
use shellcrush::xray::import::tube_spin;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shellcrush-import-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A deposit of 8 tubes in a 6 cm cell, made once.
fn sample8() -> &'static Sample {
    static S: OnceLock<Sample> = OnceLock::new();
    S.get_or_init(|| {
        let mut cfg = DepositConfig::default();
        cfg.cell.diameter = 0.06;
        cfg.packing.tubes = 8;
        cfg.packing.seed = 4;
        deposit::run(&cfg, None, false).unwrap().0
    })
}

/// Per tube of `sample`: centre (mean of the sector centres of mass), tube-frame rotation.
fn tube_poses(sample: &Sample) -> Vec<(DVec3, DQuat)> {
    let geom = &sample.tube;
    let body = geom.sector_body().unwrap();
    let p0 = geom.placements(&body, 0.0)[0].orientation;
    let n = geom.n_circ * geom.n_axial;
    sample
        .state
        .bodies
        .chunks(n)
        .map(|s| {
            let c = s.iter().map(|b| b.position).sum::<DVec3>() / n as f64;
            (c, (s[0].orientation * p0.inverse()).normalize())
        })
        .collect()
}

/// Writes `rows` of (centre, axis, optional spin in degrees) as a find-shells CSV.
fn write_detections(path: &Path, rows: &[(DVec3, DVec3, Option<f64>)]) {
    let spin = rows[0].2.is_some();
    let mut s = String::from("# detections\nshell,x_m,y_m,z_m,axis_x,axis_y,axis_z,error,n_zoi");
    s += if spin { ",spin_deg\n" } else { "\n" };
    for (i, (c, a, sp)) in rows.iter().enumerate() {
        s += &format!(
            "{},{},{},{},{},{},{},0.01,3",
            i + 10,
            c.x,
            c.y,
            c.z,
            a.x,
            a.y,
            a.z
        );
        if let Some(sp) = sp {
            s += &format!(",{sp}");
        }
        s += "\n";
    }
    std::fs::write(path, s).unwrap();
}

fn import(dir: &Path, csv: &Path, toml: Option<&str>) -> std::process::Output {
    std::fs::create_dir_all(dir).unwrap();
    let mut cmd = bin();
    cmd.arg("import-shells")
        .arg(csv)
        .arg("--out")
        .arg(dir.join("out"));
    if let Some(t) = toml {
        let cfg = dir.join("import.toml");
        std::fs::write(&cfg, t).unwrap();
        cmd.arg("--config").arg(cfg);
    }
    cmd.output().unwrap()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap()).unwrap()
}

#[test]
fn round_trip_of_a_deposit_moves_nothing() {
    let sample = sample8();
    let dir = scratch("round-trip");
    let poses = tube_poses(sample);
    let rows: Vec<_> = poses
        .iter()
        .map(|&(c, q)| (c, q * DVec3::Z, Some(tube_spin(q).to_degrees())))
        .collect();
    let csv = dir.join("detections.csv");
    write_detections(&csv, &rows);
    // The deposit's cell.
    let cell = "[cell]\ndiameter = 0.06\ncentre = [0.0, 0.0]\nbottom = 0.0\n";
    let out = import(&dir, &csv, Some(cell));
    assert_success(&out);
    let s = summary(&dir);
    let f = |k: &str| s[k].as_f64().unwrap();
    assert!(f("max_overlap_before_m") < 1e-6, "{s}");
    assert!(f("max_overlap_after_m") < 1e-6, "{s}");
    assert!(f("max_displacement_m") < 1e-6, "{s}");
    assert!(f("max_rotation_deg") < 1e-3, "{s}");
    let imported = Sample::read(&dir.join("out/sample.json")).unwrap();
    assert_eq!(imported.n_tubes, sample.n_tubes);
    for ((c0, q0), (c1, q1)) in poses.iter().zip(tube_poses(&imported)) {
        assert!((*c0 - c1).length() < 1e-6, "{c0} vs {c1}");
        assert!(q0.angle_between(q1).to_degrees() < 1e-3);
    }
    // The truth CSV of voxelize (of the imported sample, moved by < 1e-6 m) reads back as its centres
    // and axes.
    let truth = dir.join("image_truth.csv");
    let out = bin()
        .arg("voxelize")
        .arg(dir.join("out/sample.json"))
        .args(["--voxel", "0.002", "--out"])
        .arg(dir.join("image.json"))
        .output()
        .unwrap();
    assert_success(&out);
    let read = shellcrush::xray::import::read_detections(&truth).unwrap();
    for (d, (c, q)) in read.iter().zip(&poses) {
        assert!((d.centre - *c).length() < 1e-6, "{} vs {c}", d.centre);
        assert!(d.axis.dot(*q * DVec3::Z) > 1.0 - 1e-9);
    }
}

#[test]
fn perturbed_detections_are_resolved_and_compress() {
    let sample = sample8();
    let dir = scratch("perturbed");
    let mut rng = StdRng::seed_from_u64(7);
    let mut unit = || {
        let z: f64 = rng.random_range(-1.0..=1.0);
        let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let s = (1.0 - z * z).sqrt();
        DVec3::new(s * a.cos(), s * a.sin(), z)
    };
    // The truth CSV's columns (tube id, no error/n_zoi), centres 0.2 mm and axes 1 degree off.
    let mut s = String::from("tube,x_m,y_m,z_m,axis_x,axis_y,axis_z,radius_factor,cut,kept\n");
    for (i, (c, q)) in tube_poses(sample).into_iter().enumerate() {
        let c = c + unit() * 2e-4;
        let a = q * DVec3::Z;
        let tilt = a.cross(unit()).normalize();
        let a = DQuat::from_axis_angle(tilt, 1f64.to_radians()) * a;
        s += &format!(
            "{i},{},{},{},{},{},{},1,0,1\n",
            c.x, c.y, c.z, a.x, a.y, a.z
        );
    }
    let csv = dir.join("truth.csv");
    std::fs::write(&csv, s).unwrap();
    let out = import(&dir, &csv, None);
    assert_success(&out);
    let s = summary(&dir);
    let f = |k: &str| s[k].as_f64().unwrap();
    assert!(f("max_overlap_before_m") > 1e-5, "overlaps to resolve: {s}");
    assert!(f("max_overlap_after_m") < 1e-5, "{s}");
    assert!(f("max_displacement_m") < 2e-3, "{s}");
    assert!(f("median_displacement_m") < 1e-3, "{s}");
    assert!(f("number_density_per_m3") > 0.0);
    let rows = std::fs::read_to_string(dir.join("out/tubes.csv")).unwrap();
    assert_eq!(rows.lines().count(), 9);
    Sample::read(&dir.join("out/sample.json")).unwrap();
    // A few oedometer steps on it.
    let oedo = bin()
        .arg("oedometer")
        .arg("--sample")
        .arg(dir.join("out/sample.json"))
        .args(["--stop-after-steps", "300", "--out"])
        .arg(dir.join("oedo"))
        .output()
        .unwrap();
    assert_success(&oedo);
    assert!(dir.join("oedo/oedometer.csv").is_file());
}

#[test]
fn bad_detections_give_one_line_errors() {
    let dir = scratch("bad");
    let header = "shell,x_m,y_m,z_m,axis_x,axis_y,axis_z,error,n_zoi\n";
    let case = |name: &str, text: &str, needles: &[&str]| {
        let csv = dir.join(format!("{name}.csv"));
        std::fs::write(&csv, text).unwrap();
        let out = import(&dir.join(name), &csv, None);
        let mut all = vec![name];
        all.extend_from_slice(needles);
        assert_one_line_error(&out, &all);
    };
    case(
        "missing",
        "shell,x_m,y_m,axis_x,axis_y,axis_z\n1,0,0,0,0,1\n",
        &[":1:", "'z_m'", "shell, x_m, y_m, axis_x"],
    );
    case(
        "text",
        &format!("{header}1,0,0,0.01,0,0,1,0.1,2\n2,0.05,abc,0.01,0,0,1,0.1,2\n"),
        &[":3:", "'y_m'", "abc"],
    );
    case(
        "infinite",
        &format!("{header}1,0,0,inf,0,0,1,0.1,2\n"),
        &[":2:", "'z_m'", "finite"],
    );
    case(
        "zero-axis",
        &format!("#c\n{header}1,0,0,0.01,0,0,0,0.1,2\n"),
        &[":3:", "axis", "zero"],
    );
    case("empty", "", &["no header"]);
    case(
        "no-rows",
        &format!("# only a header\n{header}"),
        &["no rows"],
    );
    case(
        "duplicate",
        &format!(
            "{header}4,0,0,0.01,0,0,1,0.1,2\n5,0.1,0,0.01,0,0,1,0.1,2\n7,0,0,0.01,0,0,1,0.1,2\n"
        ),
        &["shells 4 and 7", "overlap", "duplicate"],
    );
    // A cell that cuts a tube.
    let csv = dir.join("cut.csv");
    std::fs::write(&csv, format!("{header}3,0,0,0.01,0,0,1,0.1,2\n")).unwrap();
    let out = import(&dir.join("cut"), &csv, Some("[cell]\ndiameter = 0.015\n"));
    assert_one_line_error(&out, &["cell.diameter", "shell 3"]);
    let out = import(&dir.join("key"), &csv, Some("[import]\nsed = 3\n"));
    assert_one_line_error(&out, &["sed"]);
}
