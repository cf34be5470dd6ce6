//! Rockable interoperability: the shipped native URC case imports without loss, round-trips through
//! export, runs in our engine to the native peak force, and malformed files are refused with file and
//! line.

mod common;

use common::{assert_one_line_error, assert_success, bin};
use shellcrush::io::Sample;
use shellcrush::math::{DQuat, DVec3};
use shellcrush::protocols::urc;
use shellcrush::rockable::compare::compare;
use shellcrush::rockable::conf_file::{format_conf, parse_conf, read_conf};
use shellcrush::rockable::export::export;
use shellcrush::rockable::import::{ImportOptions, import, infer_geometry};
use shellcrush::rockable::shape_file::{format_shapes, parse_shapes, read_shapes};
use shellcrush::rockable::tokens::Tokens;
use std::path::{Path, PathBuf};

const URC_CASE: &str = "data/rockable/urc12-interface";

fn case(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(URC_CASE)
        .join(file)
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shellcrush-rockable-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn quat(q: [f64; 4]) -> DQuat {
    DQuat::from_xyzw(q[1], q[2], q[3], q[0])
}

#[test]
fn shipped_urc_case_imports_without_loss() {
    let conf = read_conf(&case("conf0_initial")).unwrap();
    let shapes = read_shapes(&case("shapes.shp")).unwrap();
    let imp = import(&case("conf0_initial"), &ImportOptions::default()).unwrap();
    let (s, r) = (&imp.sample, &imp.report);
    assert_eq!(
        (r.particles, r.walls, r.tubes, r.sectors_per_tube),
        (14, 2, 1, 12)
    );
    assert_eq!(
        (r.interfaces_holding, r.bonds, r.interfaces_broken),
        (12, 48, 0)
    );
    assert_eq!(s.state.broken_at.len(), 12);
    assert_eq!(s.state.links.len(), 48);
    // Every particle of the cluster is one body; the cluster is the tube.
    let mut of_body = r.particle_of_body.clone();
    of_body.sort_unstable();
    assert_eq!(of_body, (2..14).collect::<Vec<_>>());
    assert!(conf.particles[2..].iter().all(|p| p.cluster == 0));
    // Volume and inertia: the file's values, exactly (the inertia about our body axes).
    let sector = shapes.iter().find(|s| s.name == "Sector12").unwrap();
    let m = s.sector_mass.unwrap();
    assert_eq!(m.volume, sector.volume.unwrap());
    let mut ours = m.inertia_per_mass.to_array();
    let mut theirs = sector.inertia_per_mass.unwrap();
    ours.sort_by(f64::total_cmp);
    theirs.sort_by(f64::total_cmp);
    assert_eq!(ours, theirs);
    // Positions and orientations: every vertex of every body is where the file puts it.
    let body_shape = s.tube.sector_body().unwrap().shape;
    for (b, &k) in r.particle_of_body.iter().enumerate() {
        let p = &conf.particles[k];
        let (pos, q) = (DVec3::from_array(p.position), quat(p.orientation));
        let st = &s.state.bodies[b];
        for v in &sector.vertices {
            let w = pos + q * DVec3::from_array(*v);
            let nearest = body_shape
                .vertices
                .iter()
                .map(|&u| (st.position + st.orientation * u - w).length())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-15, "body {b}: vertex off by {nearest} m");
        }
        assert_eq!(st.velocity, DVec3::from_array(p.velocity));
    }
    // The 48 bonds: each joins the vertex spheres of one of our links (touching: centres 2r apart).
    assert!(r.max_bond_gap_m < 1e-15, "{}", r.max_bond_gap_m);
    assert_eq!(
        conf.interfaces.iter().map(|f| f.links.len()).sum::<usize>(),
        48
    );
    // The plates: planes on the plates' dilated faces, the top one driven down at 0.01 m/s.
    assert_eq!(s.walls.len(), 2);
    assert_eq!(s.walls[0].normal, DVec3::Y);
    assert_eq!(s.walls[1].normal, -DVec3::Y);
    assert!((s.walls[1].point.y - (conf.particles[1].position[1] - 5e-4)).abs() < 1e-15);
    assert_eq!(s.walls[1].velocity, DVec3::new(0.0, -0.01, 0.0));
    // Laws: the StickedLinks tables.
    let c = &imp.config;
    assert!(imp.is_urc);
    assert_eq!(
        (
            c.links.k_normal,
            c.links.strength_normal,
            c.links.strength_tangential
        ),
        (5.5e6, 85.0, Some(250.0))
    );
    assert_eq!((c.contact.sector.mu, c.contact.wall.mu), (0.3, 0.24));
    assert_eq!(c.contact.wall.restitution_squared, Some(0.1));
    assert_eq!(c.urc.max_displacement, 0.01 * 0.05);
}

/// Exports, imports again, and requires the same sample: the body's angular momentum goes through the
/// native angular velocity and back (a few ulp) and the resultants are recomputed; all else is exact.
fn assert_round_trip(conf: &str, name: &str) {
    let first = import(&case(conf), &ImportOptions::default()).unwrap();
    let dir = scratch(name);
    export(&first.sample, &first.config, None, &dir).unwrap();
    let again = import(&dir.join("input.txt"), &ImportOptions::default()).unwrap();
    let (a, b) = (&first.sample, &again.sample);
    assert_eq!(a.tube, b.tube);
    assert_eq!(a.walls, b.walls);
    assert_eq!(a.sector_mass, b.sector_mass);
    assert_eq!(a.n_tubes, b.n_tubes);
    assert_eq!(a.state.broken_at, b.state.broken_at);
    assert_eq!(a.state.time, b.state.time);
    for (x, y) in a.state.bodies.iter().zip(&b.state.bodies) {
        assert_eq!(
            (x.position, x.orientation, x.velocity),
            (y.position, y.orientation, y.velocity)
        );
        let scale = x.angular_momentum.length().max(1e-30);
        assert!((x.angular_momentum - y.angular_momentum).length() <= 1e-12 * scale);
    }
    let (c, d) = (&first.config, &again.config);
    assert_eq!(
        (&c.tube, &c.links, &c.contact, &c.engine),
        (&d.tube, &d.links, &d.contact, &d.engine)
    );
    // The URC's travel comes back through the native tmax - t.
    let (x, y) = (c.urc.max_displacement, d.urc.max_displacement);
    assert!((x - y).abs() <= 1e-12 * x, "{x} vs {y}");
}

#[test]
fn export_then_import_round_trips() {
    assert_round_trip("conf0_initial", "rt-initial");
    // The end of the native test: two interfaces broken, bodies moving and turning.
    let fin = import(&case("conf_final"), &ImportOptions::default()).unwrap();
    assert_eq!(
        (fin.report.interfaces_holding, fin.report.interfaces_broken),
        (10, 2)
    );
    assert!(
        fin.sample
            .state
            .bodies
            .iter()
            .any(|b| b.angular_momentum != DVec3::ZERO)
    );
    assert_round_trip("conf_final", "rt-final");
}

#[test]
fn files_round_trip_through_their_writers() {
    let text = std::fs::read_to_string(case("conf_final")).unwrap();
    let conf = parse_conf(&mut Tokens::new(Path::new("conf_final"), &text)).unwrap();
    let again = parse_conf(&mut Tokens::new(Path::new("again"), &format_conf(&conf))).unwrap();
    // Lines differ; the records do not.
    let strip = |mut c: shellcrush::rockable::conf_file::RockableConf| {
        c.options.iter_mut().for_each(|o| o.2 = 0);
        c.particles.iter_mut().for_each(|p| p.line = 0);
        c.interactions.iter_mut().for_each(|p| p.line = 0);
        c.interfaces.iter_mut().for_each(|p| p.line = 0);
        c
    };
    assert!(
        strip(conf) == strip(again),
        "conf_final changed through format_conf"
    );
    let shapes = read_shapes(&case("../paper-oedometer-shapes.shp")).unwrap();
    let text = format_shapes(&shapes);
    assert!(
        parse_shapes(&mut Tokens::new(Path::new("x"), &text)).unwrap() == shapes,
        "shapes changed"
    );
}

#[test]
fn the_paper_oedometer_sector_is_recognised() {
    let shapes = read_shapes(&case("../paper-oedometer-shapes.shp")).unwrap();
    let s = shapes.iter().find(|s| s.name == "ShellSector12").unwrap();
    let g = infer_geometry(s, 12, 2000.0).unwrap();
    assert_eq!(
        (g.outer_diameter, g.length, g.wall_thickness),
        (0.017, 0.017, 0.0024)
    );
    assert_eq!((g.n_circ, g.n_axial, g.sphere_radius), (12, 1, 0.0005));
    assert!(
        infer_geometry(s, 18, 2000.0)
            .unwrap_err()
            .contains("multiple of N_circ")
    );
}

#[test]
fn imported_urc_runs_to_the_native_peak() {
    let imp = import(&case("conf0_initial"), &ImportOptions::default()).unwrap();
    let dir = scratch("urc");
    let ours = dir.join("ours");
    let s = urc::run(&imp.config, Some(&imp.sample), Some(&ours), false).unwrap();
    let c = compare(&ours, &case(""), &dir.join("compare")).unwrap();
    // The native run: 94.917 N at 0.2235 mm.
    assert!(
        (c.peak_force_theirs_n - 94.917).abs() < 1e-3,
        "{}",
        c.peak_force_theirs_n
    );
    assert!(c.peak_force_relative_difference.abs() < 0.03, "{c:?}");
    assert!(
        c.displacement_at_peak_relative_difference.abs() < 0.03,
        "{c:?}"
    );
    assert!(c.distance_to_peak.rms_relative < 0.01, "{c:?}");
    assert_eq!(s.broken_interfaces.len(), 2);
    // Both break under the plates, at +-90 degrees.
    let mut a = s.broken_angles_deg();
    a.iter_mut().for_each(|x| *x = x.abs());
    assert!(a.iter().all(|x| (x - 90.0).abs() < 1.0), "{a:?}");
    assert_eq!(c.breakage_theirs.last().unwrap().broken_interfaces, 2);
    for f in ["compare.json", "compare.csv", "compare.svg", "compare.png"] {
        assert!(dir.join("compare").join(f).exists(), "{f}");
    }
    common::assert_png(&dir.join("compare/compare.png"), (900, 600));
    let svg = std::fs::read_to_string(dir.join("compare/compare.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("Rockable") && svg.contains("shellcrush"));
}

/// Runs the binary with `args`; fails on a non-zero exit. Returns stdout.
fn shellcrush<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> String {
    let out = bin().args(args).output().unwrap();
    assert_success(&out);
    String::from_utf8_lossy(&out.stdout).to_string()
}

#[test]
fn cli_imports_runs_and_compares() {
    let dir = scratch("cli");
    let (sample, config, run, native) = (
        dir.join("urc12.json"),
        dir.join("urc12.toml"),
        dir.join("run"),
        dir.join("native"),
    );
    let conf = case("conf0_initial");
    let stdout = shellcrush(&[
        "import-rockable".as_ref(),
        conf.as_os_str(),
        "--out".as_ref(),
        sample.as_os_str(),
    ]);
    assert!(stdout.contains("48 bonds"), "{stdout}");
    assert!(Sample::read(&sample).is_ok());
    shellcrush(&[
        "urc".as_ref(),
        config.as_os_str(),
        "--sample".as_ref(),
        sample.as_os_str(),
        "--out".as_ref(),
        run.as_os_str(),
    ]);
    let native_dir = case("");
    let stdout = shellcrush(&[
        "compare".as_ref(),
        run.as_os_str(),
        native_dir.as_os_str(),
        "--max-peak-difference".as_ref(),
        "0.03".as_ref(),
    ]);
    assert!(stdout.contains("compare: peak"), "{stdout}");
    shellcrush(&[
        "export-rockable".as_ref(),
        sample.as_os_str(),
        "--config".as_ref(),
        config.as_os_str(),
        "--out".as_ref(),
        native.as_os_str(),
    ]);
    for f in ["input.txt", "shapes.shp", "drivingSystem.txt"] {
        assert!(native.join(f).exists(), "{f}");
    }
}

/// Writes `text` as DIR/NAME next to copies of the case's other files, and imports DIR/input.txt.
fn import_modified(name: &str, conf: Option<String>, shapes: Option<String>) -> String {
    let dir = scratch(name);
    let conf = conf.unwrap_or_else(|| std::fs::read_to_string(case("conf0_initial")).unwrap());
    let shapes = shapes.unwrap_or_else(|| std::fs::read_to_string(case("shapes.shp")).unwrap());
    std::fs::write(dir.join("input.txt"), conf).unwrap();
    std::fs::write(dir.join("shapes.shp"), shapes).unwrap();
    match import(&dir.join("input.txt"), &ImportOptions::default()) {
        Ok(_) => panic!("{name}: the import should fail"),
        Err(e) => e.to_string(),
    }
}

fn conf_text() -> String {
    std::fs::read_to_string(case("conf0_initial")).unwrap()
}

#[test]
fn malformed_files_are_refused_with_file_and_line() {
    let shapes = std::fs::read_to_string(case("shapes.shp")).unwrap();
    // Truncated shape block: the file stops before the closing '>'.
    let cut = &shapes[..shapes.rfind("volume").unwrap()];
    let e = import_modified("truncated", None, Some(cut.to_string()));
    assert!(
        e.contains("shapes.shp:") && e.contains("not closed by '>'"),
        "{e}"
    );
    // A vertex count that does not match the vertices.
    let e = import_modified("nv", None, Some(shapes.replacen("nv 8", "nv 9", 1)));
    assert!(e.contains("shapes.shp:") && e.contains("nv = 9"), "{e}");
    // A block count that does not match the records.
    let e = import_modified(
        "count",
        Some(conf_text().replacen("Particles 14", "Particles 15", 1)),
        None,
    );
    assert!(
        e.contains("input.txt:69:")
            && e.contains("Particles 15 announced at line 53, but only 14 records follow"),
        "{e}"
    );
    let e = import_modified(
        "interactions",
        Some(conf_text().replacen("Interactions 48", "Interactions 47", 1)),
        None,
    );
    assert!(
        e.contains("input.txt:") && e.contains("more records than it announces"),
        "{e}"
    );
    // An unknown keyword, with its line.
    let e = import_modified(
        "keyword",
        Some(conf_text().replacen("tmax 0.05", "tmaxx 0.05", 1)),
        None,
    );
    assert!(
        e.contains("input.txt:7:") && e.contains("unknown keyword 'tmaxx'"),
        "{e}"
    );
    // NaN in a record and in an option.
    let e = import_modified(
        "nan",
        Some(conf_text().replacen("6.0876142900872066e-01", "nan", 1)),
        None,
    );
    assert!(
        e.contains("input.txt:57:") && e.contains("not a finite number"),
        "{e}"
    );
    let e = import_modified(
        "nan-option",
        Some(conf_text().replacen("dt 1e-07", "dt NaN", 1)),
        None,
    );
    assert!(
        e.contains("input.txt:8:") && e.contains("not a finite number"),
        "{e}"
    );
    // A short record.
    let mut lines: Vec<String> = conf_text().lines().map(String::from).collect();
    let k = lines
        .iter()
        .position(|l| l.starts_with("Sector12"))
        .unwrap();
    let mut fields: Vec<&str> = lines[k].split_whitespace().collect();
    fields.pop();
    lines[k] = fields.join(" ");
    let e = import_modified("short", Some(lines.join("\n")), None);
    assert!(
        e.contains(&format!("input.txt:{}:", k + 1)) && e.contains("22 values, expected 23"),
        "{e}"
    );
    // Not a Rockable file at all.
    let e = import_modified(
        "header",
        Some(format!("Rock 01-01-2020\n{}", conf_text())),
        None,
    );
    assert!(
        e.contains("input.txt:1:") && e.contains("not a Rockable configuration"),
        "{e}"
    );
}

#[test]
fn cli_import_error_is_one_line() {
    let dir = scratch("cli-error");
    std::fs::write(
        dir.join("input.txt"),
        conf_text().replacen("tmax 0.05", "tmaxx 0.05", 1),
    )
    .unwrap();
    let out = bin()
        .arg("import-rockable")
        .arg(dir.join("input.txt"))
        .arg("--shapes")
        .arg(case("shapes.shp"))
        .arg("--out")
        .arg(dir.join("s.json"))
        .output()
        .unwrap();
    assert_one_line_error(&out, &["input.txt:7:", "unknown keyword 'tmaxx'"]);
}

#[test]
fn native_input_file_is_glued_by_its_set_up_command() {
    // input.txt has no Interfaces block: `stickVerticesInClusters 0.0001` glues the cluster at loading.
    let imp = import(&case("input.txt"), &ImportOptions::default()).unwrap();
    assert_eq!((imp.report.interfaces_holding, imp.report.bonds), (12, 48));
    assert!(imp.sample.state.broken_at.iter().all(|b| b.is_none()));
    // Only the controlled plate moves; the other driven body is held still, as in the native code.
    assert_eq!(imp.sample.walls[0].velocity, DVec3::ZERO);
    assert_eq!(imp.sample.walls[1].velocity, DVec3::new(0.0, -0.01, 0.0));
}

#[test]
fn exported_shapes_and_plates_are_recognised_without_the_exact_comments() {
    let first = import(&case("conf0_initial"), &ImportOptions::default()).unwrap();
    let dir = scratch("no-comments");
    export(&first.sample, &first.config, None, &dir).unwrap();
    let text = std::fs::read_to_string(dir.join("input.txt")).unwrap();
    let stripped: String = text
        .lines()
        .filter(|l| !l.starts_with("# shellcrush"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(dir.join("input.txt"), stripped).unwrap();
    let again = import(&dir.join("input.txt"), &ImportOptions::default()).unwrap();
    // The tube inferred from the exported sector, the planes from the exported plates.
    assert_eq!(again.sample.tube, first.sample.tube);
    for (a, b) in first.sample.walls.iter().zip(&again.sample.walls) {
        assert!(a.normal.abs_diff_eq(b.normal, 1e-15));
        assert!((a.point - b.point).dot(a.normal).abs() < 1e-15);
    }
    assert_eq!(again.report.bonds, 48);
}
