//! URC reference case against the native code, and its independence of dt, rate and partition.

use shellcrush::config::default_engine_params;
use shellcrush::engine::Engine;
use shellcrush::math::DVec3;
use shellcrush::model::walls::Wall;
use shellcrush::protocols::single_shell::{TestSummary, single_tube_scene};
use shellcrush::protocols::urc::{Orientation, UrcConfig, run};

/// Reduced run: stop a little past primary breakage.
fn urc(edit: impl FnOnce(&mut UrcConfig)) -> TestSummary {
    let mut cfg = UrcConfig::default();
    cfg.urc.max_displacement = 2.6e-4;
    edit(&mut cfg);
    run(&cfg, None, None, false).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn reference_case_matches_the_native_code() {
    // Rockable, data/rockable/urc12-interface: 94.9 N at 0.2235 mm.
    let s = urc(|_| {});
    assert!(
        rel(s.peak_force_n, 94.9) < 0.03,
        "peak {} N",
        s.peak_force_n
    );
    assert!(
        rel(s.displacement_at_peak_m, 0.2235e-3) < 0.05,
        "at {} m",
        s.displacement_at_peak_m
    );
    // Primary breakage: the two interfaces under the plates, together.
    let first: Vec<f64> = s
        .broken_interfaces
        .iter()
        .take(2)
        .map(|b| b.angle_deg.unwrap())
        .collect();
    assert!(
        first.iter().any(|a| (a - 90.0).abs() < 1e-6)
            && first.iter().any(|a| (a - 270.0).abs() < 1e-6),
        "{first:?}"
    );
    assert!(
        rel(
            s.broken_interfaces[0].displacement_m,
            s.broken_interfaces[1].displacement_m
        ) < 1e-3
    );
    // Linear before breakage: the native code's secant stiffness is 85.07 N / 0.2 mm = 4.25e5 N/m.
    assert!(
        rel(s.stiffness_n_per_m, 4.25e5) < 0.03,
        "stiffness {}",
        s.stiffness_n_per_m
    );
}

#[test]
fn primary_breakage_starts_in_the_inner_links_under_the_plates() {
    let cfg = UrcConfig::default();
    let model = cfg.model();
    let (mut scene, lo, hi) = single_tube_scene(&model, std::f64::consts::FRAC_PI_2).unwrap();
    scene.walls = vec![
        Wall::plane("bottom", DVec3::new(0.0, lo.y, 0.0), DVec3::Y),
        Wall::plane("top", DVec3::new(0.0, hi.y, 0.0), -DVec3::Y)
            .with_velocity(DVec3::new(0.0, -0.01, 0.0)),
    ];
    let mut e = Engine::new(scene, default_engine_params()).unwrap();
    // Body-frame vertices 0, 3, 4, 7 are the inner ones (radius R_in + r).
    let inner = |v: u16| matches!(v, 0 | 3 | 4 | 7);
    // Primary breakage comes at 0.2235 mm of plate travel; give up (and fail) at 0.3 mm.
    loop {
        e.step();
        assert!(e.time() * 0.01 < 3e-4, "no link came close to yielding");
        let worst = e
            .links()
            .iter()
            .max_by(|a, b| a.yield_value.total_cmp(&b.yield_value))
            .unwrap();
        if worst.yield_value > -0.05 {
            assert!(
                inner(worst.va) && inner(worst.vb),
                "most loaded link is not an inner one"
            );
            assert!(
                worst.normal_force < 0.0,
                "it must be in tension, f_I = {}",
                worst.normal_force
            );
            // The interfaces under the plates lie in the plane x = 0.
            let p = worst.point;
            assert!(
                p.x.abs() < 1e-4 && p.y.abs() > 0.007,
                "it must lie under a plate, at {p}"
            );
            break;
        }
    }
}

#[test]
fn peak_does_not_depend_on_dt() {
    let auto = urc(|_| {});
    let half =
        urc(|c| c.engine.dt_safety = Some(shellcrush::engine::params::DEFAULT_DT_SAFETY / 2.0));
    assert!(rel(half.dt_s, auto.dt_s / 2.0) < 1e-12);
    assert!(
        rel(auto.peak_force_n, half.peak_force_n) < 0.01,
        "{} vs {}",
        auto.peak_force_n,
        half.peak_force_n
    );
}

#[test]
fn peak_does_not_depend_on_the_loading_rate_in_the_quasi_static_range() {
    let base = urc(|_| {}).peak_force_n;
    for v in [0.005, 0.02] {
        let p = urc(|c| c.urc.plate_velocity = v).peak_force_n;
        assert!(rel(p, base) < 0.01, "v = {v}: {p} vs {base}");
    }
}

#[test]
fn scaling_rules_keep_the_shell_strength() {
    let base = urc(|_| {});
    // 24 sectors: k_I doubled by the rule; the shell strength and stiffness stay close.
    let n24 = urc(|c| c.tube.n_circ = 24);
    assert_eq!(n24.link_k_normal_n_per_m, 1.1e7);
    assert!(
        rel(n24.peak_force_n, base.peak_force_n) < 0.03,
        "24 sectors: {}",
        n24.peak_force_n
    );
    assert!(rel(n24.stiffness_n_per_m, base.stiffness_n_per_m) < 0.1);
    // Two axial slices: f_I* halved by the rule, so that the shell strength is unchanged.
    let ax2 = urc(|c| c.tube.n_axial = 2);
    assert_eq!(ax2.reference_strength_n, 42.5);
    assert!(
        rel(ax2.peak_force_n, base.peak_force_n) < 0.03,
        "2 axial slices: {}",
        ax2.peak_force_n
    );
}

#[test]
fn sector_orientation_breaks_symmetrically_beside_the_loaded_sectors() {
    let s = urc(|c| {
        c.urc.orientation = Orientation::Sector;
        c.urc.max_displacement = 3.5e-4;
    });
    // The loaded sectors are centred on 90 and 270 degrees; their sides are at 75, 105, 255 and 285.
    // All four break together: primary breakage beside the loaded sectors, symmetric about the load axis.
    let first: Vec<f64> = {
        let mut f: Vec<f64> = s
            .broken_interfaces
            .iter()
            .take(4)
            .filter_map(|b| b.angle_deg)
            .collect();
        f.sort_by(f64::total_cmp);
        f
    };
    let expected = [75.0, 105.0, 255.0, 285.0];
    assert!(
        first.len() == 4
            && first
                .iter()
                .zip(expected)
                .all(|(a, b)| (a - b).abs() < 1e-6),
        "{first:?}"
    );
    assert!(
        s.peak_force_n > urc(|_| {}).peak_force_n,
        "a sector under the plate is the stronger orientation"
    );
}

/// Mean of `f` over the records whose displacement lies within `half` of `d`.
fn mean_force_near(curve: &[(f64, f64)], d: f64, half: f64) -> f64 {
    let near: Vec<f64> = curve
        .iter()
        .filter(|(x, _)| (x - d).abs() <= half)
        .map(|(_, f)| *f)
        .collect();
    assert!(!near.is_empty(), "no record near {d}");
    near.iter().sum::<f64>() / near.len() as f64
}

fn read_curve(path: &std::path::Path) -> Vec<(f64, f64)> {
    let mut r = csv::Reader::from_path(path).unwrap();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            (rec[1].parse().unwrap(), rec[2].parse().unwrap())
        })
        .collect()
}

#[test]
fn whole_curve_follows_the_native_code_before_and_after_primary_breakage() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let reference = read_curve(&root.join("data/reference/rockable-urc12-interface.csv"));
    let dir = std::env::temp_dir().join(format!("shellcrush-urc-curve-{}", std::process::id()));
    let mut cfg = UrcConfig::default();
    cfg.urc.max_displacement = 5.0e-4;
    run(&cfg, None, Some(&dir), false).unwrap();
    let ours = read_curve(&dir.join("urc.csv"));
    // Loading branch (linear elastic ring), then the two half-rings after primary breakage.
    for (d, tol) in [
        (0.05e-3, 0.02),
        (0.10e-3, 0.02),
        (0.15e-3, 0.02),
        (0.20e-3, 0.02),
        (0.30e-3, 0.05),
        (0.35e-3, 0.05),
        (0.40e-3, 0.05),
        (0.45e-3, 0.05),
    ] {
        let (a, b) = (
            mean_force_near(&ours, d, 1e-5),
            mean_force_near(&reference, d, 1e-5),
        );
        assert!(rel(a, b) < tol, "at {d} m: {a} N vs native {b} N");
    }
}
