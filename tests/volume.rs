//! X-ray volumes: raw and TIFF round trips, one-line errors for bad images, and `voxelize` checked
//! against the shells' analytic solid volume, with each imperfection changing it by the expected amount,
//! cut shells removed and reported, and the same image on 1 and 2 threads.

mod common;
use common::{assert_one_line_error, assert_success, bin};
use shellcrush::geometry::TubeGeometry;
use shellcrush::io::Sample;
use shellcrush::math::{DQuat, DVec3};
use shellcrush::xray::{
    BinaryVolume, Imperfections, TiffBits, TiffReadOptions, VoxelizeOptions, read_raw, read_tiff,
    read_volume, voxelize, write_raw, write_tiff,
};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shellcrush-volume-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small volume with an irregular pattern, off-origin.
fn pattern() -> BinaryVolume {
    let mut v = BinaryVolume::new([7, 5, 3], 1.5e-4, DVec3::new(-1e-3, 2e-3, 0.5e-3)).unwrap();
    for k in 0..3 {
        for j in 0..5 {
            for i in 0..7 {
                v.set(i, j, k, (i * 3 + j * 5 + k * 7) % 4 == 1);
            }
        }
    }
    v
}

fn write_header(path: &Path, dims: [usize; 3], dtype: &str, threshold: Option<f64>) {
    let mut h = serde_json::json!({
        "format": "shellcrush-volume", "version": 1, "dims": dims,
        "voxel_size_m": 1e-4, "origin_m": [0.0, 0.0, 0.0], "dtype": dtype,
    });
    if let Some(t) = threshold {
        h["threshold"] = t.into();
    }
    std::fs::write(path, h.to_string()).unwrap();
}

#[test]
fn raw_round_trip_and_u16_with_threshold() {
    let dir = scratch("raw");
    let v = pattern();
    let path = dir.join("img.json");
    write_raw(&v, &path).unwrap();
    assert_eq!(std::fs::metadata(dir.join("img.raw")).unwrap().len(), 105);
    assert_eq!(read_raw(&path).unwrap(), v);
    assert_eq!(read_volume(&path, &TiffReadOptions::default()).unwrap(), v);
    // Grey u16 data, little-endian, binarized at the header's threshold.
    let grey: Vec<u16> = (0..24).map(|x| x * 1000).collect();
    let bytes: Vec<u8> = grey.iter().flat_map(|g| g.to_le_bytes()).collect();
    std::fs::write(dir.join("grey.raw"), bytes).unwrap();
    write_header(&dir.join("grey.json"), [4, 3, 2], "u16", Some(11_500.0));
    let g = read_raw(&dir.join("grey.json")).unwrap();
    let expected: Vec<u8> = grey.iter().map(|&x| (x >= 11_500) as u8).collect();
    assert_eq!(g.data(), &expected[..]);
    assert_eq!(g.solid_count(), 12);
}

#[test]
fn tiff_round_trips_8_and_16_bit() {
    let dir = scratch("tiff");
    let v = pattern();
    for bits in [TiffBits::Eight, TiffBits::Sixteen] {
        let path = dir.join(format!("img{bits:?}.tif"));
        write_tiff(&v, &path, bits).unwrap();
        let back = read_tiff(&path, &TiffReadOptions::default()).unwrap();
        assert_eq!(back, v, "{bits:?}");
    }
    // An explicit voxel size overrides the stack's own.
    let opts = TiffReadOptions {
        voxel_size: Some(2e-4),
        ..Default::default()
    };
    let back = read_tiff(&dir.join("imgEight.tif"), &opts).unwrap();
    assert_eq!((back.voxel_size, back.data()), (2e-4, v.data()));
}

/// A grey 16-bit stack from elsewhere: no description, values 0, 100, 200, ...
fn foreign_grey_tiff(path: &Path) {
    let file = std::fs::File::create(path).unwrap();
    let mut enc = tiff::encoder::TiffEncoder::new(file).unwrap();
    for k in 0..2u16 {
        let page: Vec<u16> = (0..12u16).map(|x| (x + k) % 3 * 100).collect();
        enc.write_image::<tiff::encoder::colortype::Gray16>(4, 3, &page)
            .unwrap();
    }
}

#[test]
fn bad_images_give_clear_errors() {
    let dir = scratch("bad");
    let v = pattern();
    let json = dir.join("img.json");
    write_raw(&v, &json).unwrap();
    // Header dims that do not match the data.
    write_header(&json, [7, 5, 4], "u8", None);
    let e = read_raw(&json).unwrap_err();
    assert!(
        e.contains("expected 140 bytes") && e.contains("found 105"),
        "{e}"
    );
    // Truncated data.
    write_header(&json, [7, 5, 3], "u8", None);
    let raw = std::fs::read(dir.join("img.raw")).unwrap();
    std::fs::write(dir.join("img.raw"), &raw[..100]).unwrap();
    let e = read_raw(&json).unwrap_err();
    assert!(
        e.contains("expected 105 bytes") && e.contains("found 100"),
        "{e}"
    );
    // Unknown dtype.
    write_header(&json, [7, 5, 3], "f32", None);
    let e = read_raw(&json).unwrap_err();
    assert!(e.contains("dtype \"f32\"") && e.contains("\"u16\""), "{e}");
    // Non-binary raw data without a threshold.
    std::fs::write(dir.join("img.raw"), [0u8, 3, 3, 7].repeat(2)).unwrap();
    write_header(&json, [2, 2, 2], "u8", None);
    let e = read_raw(&json).unwrap_err();
    assert!(e.contains("not binary") && e.contains("threshold"), "{e}");
    // Truncated TIFF.
    let tif = dir.join("img.tif");
    write_tiff(&v, &tif, TiffBits::Eight).unwrap();
    let bytes = std::fs::read(&tif).unwrap();
    std::fs::write(&tif, &bytes[..bytes.len() / 2]).unwrap();
    let e = read_tiff(&tif, &TiffReadOptions::default()).unwrap_err();
    assert!(e.contains("img.tif") && e.contains("truncated"), "{e}");
    // A grey TIFF: needs its voxel size, then a threshold.
    let grey = dir.join("grey.tif");
    foreign_grey_tiff(&grey);
    let e = read_tiff(&grey, &TiffReadOptions::default()).unwrap_err();
    assert!(e.contains("voxel size"), "{e}");
    let sized = TiffReadOptions {
        voxel_size: Some(1e-4),
        threshold: None,
    };
    let e = read_tiff(&grey, &sized).unwrap_err();
    assert!(e.contains("not binary") && e.contains("--threshold"), "{e}");
    let thresholded = TiffReadOptions {
        threshold: Some(150.0),
        ..sized
    };
    let g = read_tiff(&grey, &thresholded).unwrap();
    assert_eq!((g.dims, g.solid_count()), ([4, 3, 2], 8));
    for e in [
        read_raw(&json).unwrap_err(),
        read_tiff(&tif, &TiffReadOptions::default()).unwrap_err(),
    ] {
        assert_eq!(e.lines().count(), 1, "{e}");
    }
}

/// A sample of default tubes (D = H = 20 mm, t = 2.4 mm, 12 sectors) at the given centres and rotations
/// of their axis from z.
fn sample_of(poses: &[(DVec3, DQuat)]) -> Sample {
    common::sample_of(&TubeGeometry::default(), poses)
}

fn one_tube() -> Sample {
    let q = DQuat::from_axis_angle(DVec3::new(1.0, 0.3, 0.0).normalize(), 0.7);
    sample_of(&[(DVec3::new(0.001, -0.002, 0.015), q)])
}

/// Three separate tubes: upright, lying along x, tilted.
fn three_tubes() -> Sample {
    sample_of(&[
        (DVec3::new(0.0, 0.0, 0.0), DQuat::IDENTITY),
        (
            DVec3::new(0.025, 0.0, 0.0),
            DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2),
        ),
        (
            DVec3::new(0.052, 0.003, 0.002),
            DQuat::from_axis_angle(DVec3::new(1.0, 1.0, 0.0).normalize(), 0.6),
        ),
    ])
}

fn options(voxel: f64) -> VoxelizeOptions {
    VoxelizeOptions {
        voxel,
        bounds: None,
        margin_voxels: 2,
        remove_cut: false,
        imperfections: Imperfections::default(),
        seed: 7,
    }
}

fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b
}

#[test]
fn one_tube_matches_the_analytic_solid_volume() {
    let s = one_tube();
    let analytic = s.tube.model_solid_volume().unwrap();
    let (v, truth) = voxelize(&s, &options(1.5e-4)).unwrap();
    let err = relative(v.solid_volume(), analytic);
    assert!(err < 0.01, "voxel volume off by {err}");
    assert_eq!(truth.len(), 1);
    let expected_axis =
        DQuat::from_axis_angle(DVec3::new(1.0, 0.3, 0.0).normalize(), 0.7) * DVec3::Z;
    assert!(truth[0].axis.dot(expected_axis).abs() > 1.0 - 1e-12);
    assert!((truth[0].centre - DVec3::new(0.001, -0.002, 0.015)).length() < 1e-12);
    assert!(truth[0].kept && !truth[0].cut);
    // The box holds the tube with its margin: its faces are void.
    let [nx, ny, nz] = v.dims;
    let face_solid = (0..nz)
        .flat_map(|k| (0..ny).flat_map(move |j| (0..nx).map(move |i| (i, j, k))))
        .filter(|&(i, j, k)| {
            i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1
        })
        .any(|(i, j, k)| v.get(i, j, k));
    assert!(!face_solid);
}

#[test]
fn multi_tube_volume_and_threads() {
    let s = three_tubes();
    let analytic = 3.0 * s.tube.model_solid_volume().unwrap();
    let (v, _) = voxelize(&s, &options(2e-4)).unwrap();
    let err = relative(v.solid_volume(), analytic);
    assert!(err < 0.015, "voxel volume off by {err}");
    // All imperfections at once: the same image on 1 and 2 threads.
    let mut o = options(2.5e-4);
    o.imperfections = Imperfections {
        noise: 0.01,
        blur_sigma: 1.0,
        dents: 5,
        dent_radius: 1e-3,
        thickness_sd: 0.1,
    };
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| voxelize(&s, &o).unwrap())
    };
    let (a, ta) = on(1);
    let (b, tb) = on(2);
    assert_eq!(ta, tb);
    assert!(a == b, "images differ between 1 and 2 threads");
}

#[test]
fn noise_blur_and_dents_change_the_volume_as_expected() {
    let s = one_tube();
    let base = options(2e-4);
    let (clean, _) = voxelize(&s, &base).unwrap();
    let phi = clean.solid_fraction();
    let n = clean.data().len() as f64;
    let with = |im: Imperfections| {
        let mut o = base.clone();
        o.imperfections = im;
        voxelize(&s, &o).unwrap().0
    };
    // Noise flips a fraction p of the voxels either way: phi' = phi (1 - p) + (1 - phi) p.
    let p = 0.02;
    let noisy = with(Imperfections {
        noise: p,
        ..Default::default()
    });
    let expected = phi * (1.0 - p) + (1.0 - phi) * p;
    let sd = (p * (1.0 - p) / n).sqrt();
    assert!(
        (noisy.solid_fraction() - expected).abs() < 5.0 * sd,
        "noisy {} expected {expected}",
        noisy.solid_fraction()
    );
    let flipped = noisy
        .data()
        .iter()
        .zip(clean.data())
        .filter(|(a, b)| a != b)
        .count() as f64;
    assert!((flipped / n - p).abs() < 5.0 * sd);
    // Blur + threshold 0.5 moves the surfaces, keeps the volume within a few %.
    let blurred = with(Imperfections {
        blur_sigma: 1.5,
        ..Default::default()
    });
    assert!(blurred != clean);
    let err = relative(blurred.solid_volume(), clean.solid_volume());
    assert!(err < 0.03, "blur changed the volume by {err}");
    // A dent is a ball centred on the outer surface of a 2.4 mm wall: a bit under half of it is solid.
    let rho = 0.8e-3;
    let dents = 3;
    let dented = with(Imperfections {
        dents,
        dent_radius: rho,
        ..Default::default()
    });
    let removed = clean.solid_volume() - dented.solid_volume();
    let ball = 4.0 / 3.0 * std::f64::consts::PI * rho.powi(3);
    let per_dent = removed / dents as f64 / ball;
    assert!(
        per_dent > 0.3 && per_dent < 0.6,
        "a dent removes {per_dent} of its ball"
    );
    assert!(
        dented.data().iter().zip(clean.data()).all(|(d, c)| d <= c),
        "dents only remove"
    );
}

#[test]
fn thickness_variation_erodes_or_dilates_each_shell() {
    let s = one_tube();
    let mut o = options(1.5e-4);
    let nominal = voxelize(&s, &o).unwrap().0;
    o.imperfections.thickness_sd = 0.15;
    let g = &s.tube;
    for thinner in [true, false] {
        let (v, truth) = (1..)
            .map(|seed| {
                o.seed = seed;
                voxelize(&s, &o).unwrap()
            })
            .find(|(_, t)| {
                (t[0].radius_factor < 0.9) == thinner && (t[0].radius_factor > 1.1) != thinner
            })
            .unwrap();
        let f = truth[0].radius_factor;
        // The wall scales radially about its mid-surface by 1 + 2 r (f - 1) / t, so does the volume
        // (to first order: the section is nearly symmetric about the mid-radius).
        let scale = 1.0 + 2.0 * g.sphere_radius * (f - 1.0) / g.wall_thickness;
        let err = relative(v.solid_volume(), scale * nominal.solid_volume());
        assert!(err < 0.01, "factor {f}: volume off by {err}");
        // The sectors stay joined: the mid-wall circle of the middle slice is solid all round.
        let c = truth[0].centre;
        let (u, w) = truth[0].axis.any_orthonormal_pair();
        let mid = 0.5 * (g.inner_radius() + g.outer_radius());
        for k in 0..720 {
            let th = std::f64::consts::TAU * k as f64 / 720.0;
            let p = c + mid * (th.cos() * u + th.sin() * w) - v.origin;
            let [i, j, l] = [p.x, p.y, p.z].map(|x| (x / v.voxel_size) as usize);
            assert!(v.get(i, j, l), "factor {f}: a slit at {} degrees", k / 2);
        }
    }
}

#[test]
fn shells_cut_by_the_box_are_removed_and_reported() {
    let s = three_tubes();
    let mut o = options(2.5e-4);
    // The box ends through the third tube (centred at x = 52 mm).
    o.bounds = Some((DVec3::splat(-0.015), DVec3::new(0.05, 0.015, 0.015)));
    let (cut, truth) = voxelize(&s, &o).unwrap();
    assert_eq!(
        truth.iter().map(|t| (t.cut, t.kept)).collect::<Vec<_>>(),
        [(false, true), (false, true), (true, true)]
    );
    o.remove_cut = true;
    let (removed, truth) = voxelize(&s, &o).unwrap();
    assert_eq!(
        truth.iter().map(|t| (t.cut, t.kept)).collect::<Vec<_>>(),
        [(false, true), (false, true), (true, false)]
    );
    let two = 2.0 * s.tube.model_solid_volume().unwrap();
    assert!(relative(removed.solid_volume(), two) < 0.015);
    assert!(cut.solid_volume() > removed.solid_volume() * 1.05);
}

#[test]
fn voxelize_command_writes_the_image_and_the_truth() {
    let dir = scratch("cli");
    let sample = dir.join("sample.json");
    three_tubes().write(&sample).unwrap();
    let out = dir.join("img.tif");
    let run = bin()
        .arg("voxelize")
        .arg(&sample)
        .args(["--voxel", "4e-4", "--remove-cut", "--noise", "0.001"])
        .args([
            "--box=-0.015,-0.015,-0.015,0.05,0.015,0.015",
            "--bits",
            "16",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_success(&run);
    let v = read_volume(&out, &TiffReadOptions::default()).unwrap();
    assert_eq!(v.dims, [163, 75, 75]);
    assert_eq!(v.voxel_size, 4e-4);
    let truth = std::fs::read_to_string(dir.join("img_truth.csv")).unwrap();
    let rows: Vec<&str> = truth.lines().collect();
    assert_eq!(
        rows[0],
        "tube,x_m,y_m,z_m,axis_x,axis_y,axis_z,radius_factor,cut,kept"
    );
    assert_eq!(rows.len(), 4);
    let fields = |row: &str| -> Vec<f64> { row.split(',').map(|x| x.parse().unwrap()).collect() };
    let (t0, t1, t2) = (fields(rows[1]), fields(rows[2]), fields(rows[3]));
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
    // tube, centre, axis, radius factor, cut, kept.
    assert!(
        close(&t0, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 1.0]),
        "{t0:?}"
    );
    assert!(
        close(&t1[..4], &[1.0, 0.025, 0.0, 0.0]) && close(&t1[7..], &[1.0, 0.0, 1.0]),
        "{t1:?}"
    );
    assert!(t1[4].abs() > 1.0 - 1e-12, "lying along x: {t1:?}");
    assert!(
        close(&t2[..1], &[2.0]) && close(&t2[7..], &[1.0, 1.0, 0.0]),
        "{t2:?}"
    );
    // One-line errors for a bad output name and a missing sample.
    let bad = bin()
        .arg("voxelize")
        .arg(&sample)
        .args(["--voxel", "4e-4", "--out"])
        .arg(dir.join("img.png"))
        .output()
        .unwrap();
    assert_one_line_error(&bad, &["--out", "img.png", ".tif"]);
    let missing = bin()
        .arg("voxelize")
        .arg(dir.join("none.json"))
        .args(["--voxel", "4e-4", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_one_line_error(&missing, &["none.json"]);
}
