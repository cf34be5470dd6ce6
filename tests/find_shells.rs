//! `find-shells` on rendered images with known truth: the acceptance figures (>= 98 % of the
//! shells not cut by the boundary, no false positives, median axis error <= 2 degrees, median position
//! error <= 1 voxel, the |cos alpha| pdf of the truth) on a small packing that holds the hard cases (a
//! column of two shells end to end, two shells side by side, exactly flat and upright shells, random
//! axes) imaged at 0.25 mm with noise, blur, dents and wall-thickness variation; shells cut by the box;
//! the same detections on 1 and 2 threads; and one-line errors for bad images and configs.

mod common;
use common::{assert_figure, assert_one_line_error, assert_success, bin, sample_of};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use shellcrush::math::{DQuat, DVec3};
use shellcrush::protocols::deposit::oedometer_shell;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shellcrush-find-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn config() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/find-shells.toml")
}

/// The tube frame's z axis turned onto `axis`, spun by `spin` about it.
fn along(axis: DVec3, spin: f64) -> DQuat {
    DQuat::from_rotation_arc(DVec3::Z, axis.normalize()) * DQuat::from_rotation_z(spin)
}

/// 16 shells of the paper's oedometer shell (17 x 17 mm), m: a column of two upright shells end to end,
/// two flat ones side by side, one flat and one at 45 degrees alone, and ten with random axes on a
/// lattice of 26 mm (more than a shell's 24 mm diagonal, so none overlap).
fn packing() -> Vec<(DVec3, DQuat)> {
    let mm = 1e-3;
    let mut rng = StdRng::seed_from_u64(7);
    let mut poses = vec![
        (DVec3::new(0.0, 0.0, 9.0) * mm, along(DVec3::Z, 0.1)),
        (DVec3::new(0.0, 0.0, 26.02) * mm, along(DVec3::Z, 0.4)),
        (DVec3::new(30.0, 0.0, 9.0) * mm, along(DVec3::X, 0.0)),
        (DVec3::new(30.0, 17.02, 9.0) * mm, along(DVec3::X, 0.2)),
        (DVec3::new(0.0, 30.0, 9.0) * mm, along(DVec3::Y, 0.3)),
        (
            DVec3::new(30.0, 40.0, 14.0) * mm,
            along(DVec3::new(1.0, 0.0, 1.0), 0.0),
        ),
    ];
    for k in 0..10 {
        let (i, j, l) = (k % 5, (k / 5) % 2, k / 10);
        let axis = loop {
            let a = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            if a.length() > 0.1 && a.length() <= 1.0 {
                break a;
            }
        };
        let centre = DVec3::new(
            60.0 + 26.0 * (i % 3) as f64,
            26.0 * (j + 2 * (i / 3)) as f64,
            13.0 + 26.0 * l as f64,
        );
        poses.push((centre * mm, along(axis, rng.random_range(0.0..6.0))));
    }
    poses
}

/// Writes the packing, renders it at `voxel` with `extra` voxelize options, and returns the image.
fn render(dir: &Path, voxel: &str, extra: &[&str]) -> PathBuf {
    let sample = sample_of(&oedometer_shell(), &packing());
    sample.write(&dir.join("sample.json")).unwrap();
    let image = dir.join("img.json");
    let out = bin()
        .arg("voxelize")
        .arg(dir.join("sample.json"))
        .args(["--voxel", voxel, "--out"])
        .arg(&image)
        .args(extra)
        .output()
        .unwrap();
    assert_success(&out);
    image
}

fn find(image: &Path, out: &Path, truth: bool, threads: &str) -> serde_json::Value {
    let mut cmd = bin();
    cmd.env("RAYON_NUM_THREADS", threads)
        .arg("find-shells")
        .arg(image)
        .arg(config())
        .arg("--out")
        .arg(out);
    if truth {
        cmd.arg("--truth")
            .arg(image.with_file_name("img_truth.csv"));
    }
    let run = cmd.output().unwrap();
    assert_success(&run);
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn noisy_image_meets_the_acceptance_figures_on_any_thread_count() {
    let dir = scratch("noisy");
    let image = render(
        &dir,
        "2.5e-4",
        &[
            "--noise",
            "0.005",
            "--blur",
            "0.7",
            "--dents",
            "30",
            "--thickness-variation",
            "0.05",
        ],
    );
    let summary = find(&image, &dir.join("find"), true, "2");
    let c = &summary["comparison"];
    let n = packing().len() as u64;
    assert_eq!(c["countable"], n, "{c}");
    assert_eq!(c["detected_countable"], n, "every shell is found: {c}");
    assert_eq!(c["false_positives"], 0, "{c}");
    assert!(c["median_axis_error_deg"].as_f64().unwrap() <= 2.0, "{c}");
    assert!(
        c["median_position_error_voxels"].as_f64().unwrap() <= 1.0,
        "{c}"
    );
    // One shell in a different bin would be 1/16.
    assert!(
        c["abs_cos_histogram_distance"].as_f64().unwrap() <= 1.5 / n as f64,
        "{c}"
    );
    assert_eq!(summary["detected"], n);
    let zone = summary["zone_volume_m3"].as_f64().unwrap();
    let density = summary["number_density_per_m3"].as_f64().unwrap();
    assert!(
        (density * zone - n as f64).abs() < 1e-6,
        "{density} x {zone}"
    );
    // The detections' CSV: one row per shell, unit axes with z >= 0, errors within the threshold.
    let text = std::fs::read_to_string(dir.join("find/detections.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "shell,x_m,y_m,z_m,axis_x,axis_y,axis_z,error,n_zoi"
    );
    for row in lines {
        let v: Vec<f64> = row.split(',').map(|x| x.parse().unwrap()).collect();
        let axis = DVec3::new(v[4], v[5], v[6]);
        assert!((axis.length() - 1.0).abs() < 1e-9 && axis.z >= 0.0, "{row}");
        assert!(v[7] <= 0.02 && v[8] == 1080.0, "{row}");
    }
    let pdf = std::fs::read_to_string(dir.join("find/orientation_pdf.csv")).unwrap();
    assert_eq!(pdf.lines().count(), 11, "{pdf}");
    assert_figure(&dir.join("find"), "orientation_pdf");
    // Same detections, byte for byte, on one thread.
    find(&image, &dir.join("find-1"), true, "1");
    assert_eq!(
        std::fs::read(dir.join("find/detections.csv")).unwrap(),
        std::fs::read(dir.join("find-1/detections.csv")).unwrap()
    );
}

#[test]
fn shells_cut_by_the_box_are_not_counted_and_give_no_false_positive() {
    let dir = scratch("cut");
    // The box stops at y = 30 mm: it cuts the flat shell at y = 30 mm, the one at 45 degrees and the
    // upper row of the lattice.
    let image = render(
        &dir,
        "2.5e-4",
        &[
            "--box=-0.015,-0.015,-0.002,0.12,0.03,0.05",
            "--noise",
            "0.005",
        ],
    );
    let summary = find(&image, &dir.join("find"), true, "2");
    let c = &summary["comparison"];
    let countable = c["countable"].as_u64().unwrap();
    assert!(countable >= 6 && countable < packing().len() as u64, "{c}");
    assert_eq!(c["detected_countable"].as_u64().unwrap(), countable, "{c}");
    assert_eq!(c["false_positives"], 0, "{c}");
    let matches = std::fs::read_to_string(dir.join("find/matches.csv")).unwrap();
    assert_eq!(matches.lines().count(), packing().len() + 1);
}

#[test]
fn paper_resolution_places_shells_within_a_voxel() {
    let dir = scratch("fine");
    let image = render(&dir, "1e-4", &["--noise", "0.002"]);
    let summary = find(&image, &dir.join("find"), true, "2");
    let c = &summary["comparison"];
    assert_eq!(c["detected_countable"], packing().len() as u64, "{c}");
    assert_eq!(c["false_positives"], 0, "{c}");
    assert!(c["median_axis_error_deg"].as_f64().unwrap() <= 0.5, "{c}");
    assert!(
        c["median_position_error_voxels"].as_f64().unwrap() <= 1.0,
        "{c}"
    );
    // The paper's search tube at 0.1 mm: rings of 70 and 80 voxels.
    let radii = &summary["ring_radii_m"];
    assert_eq!(radii[0].as_f64().unwrap() / 1e-4, 70.0);
    assert_eq!(radii[1].as_f64().unwrap() / 1e-4, 80.0);
}

#[test]
fn empty_image_finds_nothing() {
    let dir = scratch("empty");
    let header = serde_json::json!({
        "format": "shellcrush-volume", "version": 1, "dims": [60, 60, 60],
        "voxel_size_m": 2.5e-4, "origin_m": [0.0, 0.0, 0.0], "dtype": "u8",
    });
    std::fs::write(dir.join("img.json"), header.to_string()).unwrap();
    std::fs::write(dir.join("img.raw"), vec![0u8; 60 * 60 * 60]).unwrap();
    let summary = find(&dir.join("img.json"), &dir.join("find"), false, "2");
    assert_eq!(summary["detected"], 0);
    assert_eq!(summary["number_density_per_m3"], 0.0);
}

#[test]
fn bad_images_and_configs_give_one_line_errors() {
    let dir = scratch("bad");
    let header = |dims: [usize; 3], voxel: f64| {
        serde_json::json!({
            "format": "shellcrush-volume", "version": 1, "dims": dims,
            "voxel_size_m": voxel, "origin_m": [0.0, 0.0, 0.0], "dtype": "u8",
        })
        .to_string()
    };
    let run = |image: &Path, cfg: &Path, extra: &[&str]| {
        bin()
            .arg("find-shells")
            .arg(image)
            .arg(cfg)
            .arg("--out")
            .arg(dir.join("out"))
            .args(extra)
            .output()
            .unwrap()
    };
    // Data shorter than the header's dimensions.
    std::fs::write(dir.join("short.json"), header([20, 20, 20], 2.5e-4)).unwrap();
    std::fs::write(dir.join("short.raw"), vec![0u8; 20 * 20 * 19]).unwrap();
    assert_one_line_error(
        &run(&dir.join("short.json"), &config(), &[]),
        &["short.raw"],
    );
    // Grey values without a threshold.
    std::fs::write(dir.join("grey.json"), header([4, 4, 4], 2.5e-4)).unwrap();
    std::fs::write(dir.join("grey.raw"), (0..64u8).collect::<Vec<_>>()).unwrap();
    assert_one_line_error(&run(&dir.join("grey.json"), &config(), &[]), &["threshold"]);
    // A missing image.
    assert_one_line_error(&run(&dir.join("none.json"), &config(), &[]), &["none"]);
    // An image too coarse for the wall: 1.5 mm voxels against a 2.4 mm wall.
    std::fs::write(dir.join("coarse.json"), header([8, 8, 8], 1.5e-3)).unwrap();
    std::fs::write(dir.join("coarse.raw"), vec![0u8; 512]).unwrap();
    assert_one_line_error(
        &run(&dir.join("coarse.json"), &config(), &[]),
        &["coarse.json", "thinner than two voxels"],
    );
    // Configs: an unknown key, rings outside the wall.
    let empty = dir.join("empty.json");
    std::fs::write(&empty, header([8, 8, 8], 2.5e-4)).unwrap();
    std::fs::write(dir.join("empty.raw"), vec![0u8; 512]).unwrap();
    for (toml, needle) in [
        ("[search]\nring_radius = 0.007\n", "ring_radius"),
        (
            "[search]\nring_radii = [0.005, 0.008]\n",
            "search.ring_radii",
        ),
        ("[search]\nmax_error = 1.5\n", "search.max_error"),
        ("[shell]\nwall_thickness = -1.0\n", "shell.wall_thickness"),
        ("[zone]\nlower = [0.0, 0.0, 0.0]\n", "zone"),
    ] {
        let cfg = dir.join("bad.toml");
        std::fs::write(&cfg, toml).unwrap();
        assert_one_line_error(&run(&empty, &cfg, &[]), &[needle]);
    }
    // A truth file without the truth's columns.
    std::fs::write(dir.join("truth.csv"), "tube,x_m\n0,1\n").unwrap();
    let truth = dir.join("truth.csv");
    assert_one_line_error(
        &run(&empty, &config(), &["--truth", truth.to_str().unwrap()]),
        &["truth.csv", "no column y_m"],
    );
}
