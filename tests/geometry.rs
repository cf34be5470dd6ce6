//! Geometry: sector cores, exact volumes, mass properties, tube void ratio, parry conversion.
#![allow(clippy::excessive_precision)] // reference values copied digit for digit from Rockable files

use shellcrush::geometry::{MassProperties, SpheroPolyhedron, TubeGeometry};
use shellcrush::math::DVec3;
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Exact second moments of a sphero-box (half extents a, b, c; radius r), by decomposition into the
/// box, 6 slabs, 12 quarter-cylinders and 8 sphere octants. Returns (volume, Ixx/rho, Iyy/rho, Izz/rho).
fn sphero_box_exact(a: f64, b: f64, c: f64, r: f64) -> (f64, f64, f64, f64) {
    // Integral of x^2 over each piece, for the x half-extent `a` and the two other extents p, q.
    let sxx = |a: f64, p: f64, q: f64| {
        let box_ = 2.0 * a.powi(3) / 3.0 * 4.0 * p * q;
        let slabs_x = 2.0 * ((a + r).powi(3) - a.powi(3)) / 3.0 * 4.0 * p * q;
        let slabs_yz = 2.0 * a.powi(3) / 3.0 * (2.0 * r * 2.0 * q + 2.0 * r * 2.0 * p);
        // Quarter disc of radius r at offset a: a^2 A + 2 a int(u) + int(u^2).
        let qd = a * a * PI * r * r / 4.0 + 2.0 * a * r.powi(3) / 3.0 + PI * r.powi(4) / 16.0;
        let edges_across_x = 4.0 * qd * (2.0 * p) + 4.0 * qd * (2.0 * q);
        let edges_along_x = 4.0 * (2.0 * a.powi(3) / 3.0) * (PI * r * r / 4.0);
        let octant =
            a * a * PI * r.powi(3) / 6.0 + 2.0 * a * PI * r.powi(4) / 16.0 + PI * r.powi(5) / 30.0;
        box_ + slabs_x + slabs_yz + edges_across_x + edges_along_x + 8.0 * octant
    };
    let (x2, y2, z2) = (sxx(a, b, c), sxx(b, c, a), sxx(c, a, b));
    let v = 8.0 * a * b * c
        + 8.0 * (a * b + b * c + c * a) * r
        + 2.0 * PI * (a + b + c) * r * r
        + 4.0 / 3.0 * PI * r.powi(3);
    (v, y2 + z2, z2 + x2, x2 + y2)
}

#[test]
fn sphero_box_volume_and_inertia_match_the_exact_decomposition() {
    for (a, b, c, r) in [
        (1.0, 1.0, 1.0, 0.3),
        (2.0, 0.5, 1.0, 0.25),
        (3e-3, 1e-3, 8e-3, 5e-4),
    ] {
        let s = SpheroPolyhedron::sphero_box(DVec3::new(a, b, c), r).unwrap();
        let (v, ixx, iyy, izz) = sphero_box_exact(a, b, c, r);
        assert!(
            rel(s.volume(), v) < 1e-12,
            "Steiner volume {} vs {v}",
            s.volume()
        );
        let m = MassProperties::of(&s, 1000.0);
        assert!(
            rel(m.volume_numeric, v) < 5e-3,
            "numerical volume {} vs {v}",
            m.volume_numeric
        );
        assert!(m.center_of_mass.length() < 1e-3 * (a + b + c));
        let diag = [m.inertia.x_axis.x, m.inertia.y_axis.y, m.inertia.z_axis.z];
        for (got, want) in diag.iter().zip([ixx, iyy, izz]) {
            assert!(
                rel(*got, 1000.0 * want) < 5e-3,
                "inertia {got} vs {}",
                1000.0 * want
            );
        }
    }
}

#[test]
fn sphere_limit_of_a_sphero_box() {
    // A vanishing core leaves a sphere: I = 2/5 m r^2.
    let s = SpheroPolyhedron::sphero_box(DVec3::splat(1e-6), 1.0).unwrap();
    let m = MassProperties::of(&s, 1.0);
    assert!(rel(m.principal_inertia.x, 0.4 * m.mass) < 5e-3);
    assert!(rel(m.volume, 4.0 / 3.0 * PI) < 1e-4);
}

#[test]
fn reference_sector_matches_rockable_shape_file() {
    // data/rockable/urc12-interface/shapes.shp, Sector12: volume 2.1105635780739139e-07 m^3,
    // I/m = (3.4646770318746650e-05, 3.3369855740357242e-05, 2.1613753524697396e-06) m^2.
    let tube = TubeGeometry::default();
    let shape = tube.reference_sector().unwrap();
    assert!(
        rel(shape.volume(), 2.1105635780739139e-07) < 2e-3,
        "volume {}",
        shape.volume()
    );
    let body = tube.sector_body().unwrap();
    let im = body.mass.principal_inertia / body.mass.mass;
    let mut got = [im.x, im.y, im.z];
    got.sort_by(f64::total_cmp);
    let want = [
        2.1613753524697396e-06,
        3.3369855740357242e-05,
        3.4646770318746650e-05,
    ];
    for (g, w) in got.iter().zip(want) {
        assert!(rel(*g, w) < 5e-3, "I/m {g} vs {w}");
    }
    // Rockable's vertices about the centre of mass: inner at x = -7.1885629950645472e-04 with half-width
    // 1.6094734190588008e-03, outer at x = 6.3564198266843723e-04 with half-width 1.9724101399169061e-03.
    let v = &body.shape.vertices;
    let (mut inner, mut outer): (Vec<DVec3>, Vec<DVec3>) = (Vec::new(), Vec::new());
    for p in v {
        let radial = p.dot(body.body_to_reference.inverse() * DVec3::X);
        if radial < 0.0 {
            inner.push(*p)
        } else {
            outer.push(*p)
        }
    }
    assert_eq!((inner.len(), outer.len()), (4, 4));
    let to_ref = |p: DVec3| body.body_to_reference * p;
    for (set, x, w) in [
        (&inner, -7.1885629950645472e-04, 1.6094734190588008e-03),
        (&outer, 6.3564198266843723e-04, 1.9724101399169061e-03),
    ] {
        for p in set.iter().map(|p| to_ref(*p)) {
            assert!((p.x - x).abs() < 5e-6, "radial coordinate {} vs {x}", p.x);
            assert!(
                (p.y.abs() - w).abs() < 1e-12,
                "half-width {} vs {w}",
                p.y.abs()
            );
        }
    }
}

#[test]
fn adjacent_sectors_touch_with_zero_gap() {
    let tube = TubeGeometry {
        n_axial: 2,
        ..TubeGeometry::default()
    };
    let v = tube.reference_core_vertices();
    let r = tube.sphere_radius;
    let half = tube.sector_angle() / 2.0;
    // Distance of each vertex from the bounding radial plane at +half, and from the end planes.
    for p in v {
        let d_plane = (p.x * half.sin() - p.y.abs() * half.cos()).abs();
        assert!(
            (d_plane - r).abs() < 1e-12,
            "radial plane distance {d_plane}"
        );
        assert!((tube.sector_length() / 2.0 - p.z.abs() - r).abs() < 1e-12);
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        let ok = (rho - (tube.inner_radius() + r)).abs() < 1e-12
            || (rho - (tube.outer_radius() - r)).abs() < 1e-12;
        assert!(ok, "vertex radius {rho}");
    }
}

#[test]
fn cluster_void_ratio_of_the_paper_shells() {
    // The paper's E0 = 1.062, 0.498, 0.234 for walls of 2.4, 3.6, 4.8 mm on the 17 mm x 17 mm shell.
    for (t, e0) in [(0.0024, 1.062), (0.0036, 0.498), (0.0048, 0.234)] {
        let tube = TubeGeometry {
            outer_diameter: 0.017,
            length: 0.017,
            wall_thickness: t,
            ..TubeGeometry::default()
        };
        let got = tube.cluster_void_ratio();
        assert!(rel(got, e0) < 0.002, "t = {t}: E0 {got} vs {e0}");
    }
    let big = TubeGeometry::default().cluster_void_ratio();
    assert!((big - 1.37).abs() < 0.01, "20 mm shell E0 {big}");
    // The model's sectors of the 17 mm shell: Rockable's ShellSector12 has 1.4832125100195655e-07 m^3.
    let tube = TubeGeometry {
        outer_diameter: 0.017,
        length: 0.017,
        ..TubeGeometry::default()
    };
    let v = tube.model_solid_volume().unwrap() / 12.0;
    assert!(rel(v, 1.4832125100195655e-07) < 2e-3, "sector volume {v}");
    assert!(tube.model_solid_volume().unwrap() < tube.nominal_solid_volume());
}

#[test]
fn parry_round_polyhedron_has_the_same_extent() {
    let tube = TubeGeometry::default();
    let body = tube.sector_body().unwrap();
    let mm = 1e-3;
    let shape = body.shape.to_parry(mm).expect("convex hull");
    let aabb = shape.compute_local_aabb();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for v in &body.shape.vertices {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    let r = tube.sphere_radius;
    let want_lo = (lo - DVec3::splat(r)) / mm;
    let want_hi = (hi + DVec3::splat(r)) / mm;
    assert!((aabb.mins - want_lo).length() < 1e-6 && (aabb.maxs - want_hi).length() < 1e-6);
    // Parry's mass properties of a round shape are those of its core only (the rounding is ignored):
    // a Rapier collider of a sector must be given the sector's own mass properties.
    let mp = shape.mass_properties(1.0);
    let core_mm3 = body.shape.core_volume() / mm.powi(3);
    assert!(
        rel(mp.mass(), core_mm3) < 1e-6,
        "parry {} vs core {core_mm3}",
        mp.mass()
    );
    assert!(body.shape.volume() / mm.powi(3) > 2.0 * core_mm3);
}

#[test]
fn bad_shapes_are_rejected() {
    assert!(SpheroPolyhedron::sphero_box(DVec3::ONE, 0.0).is_err());
    let bad = TubeGeometry {
        sphere_radius: 0.0012,
        ..TubeGeometry::default()
    };
    let err = bad.validate("tube.").unwrap_err();
    assert!(err.contains("tube.sphere_radius"), "{err}");
}

/// Distance from `p` to the convex polygon `poly` (counter-clockwise), 0 inside.
fn distance_to_convex_polygon(p: [f64; 2], poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    let mut inside = true;
    let mut best = f64::INFINITY;
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let (px, py) = (p[0] - a[0], p[1] - a[1]);
        if ex * py - ey * px < 0.0 {
            inside = false;
        }
        let t = ((px * ex + py * ey) / (ex * ex + ey * ey)).clamp(0.0, 1.0);
        best = best.min(((px - t * ex).powi(2) + (py - t * ey).powi(2)).sqrt());
    }
    if inside { 0.0 } else { best }
}

#[test]
fn model_enclosed_void_by_hand_and_by_grid() {
    // Without rounding the hole is the regular N-gon inscribed in R_in: (N/2) R_in^2 sin(2 pi / N).
    let sharp = TubeGeometry {
        outer_diameter: 0.017,
        length: 0.017,
        sphere_radius: 1e-9,
        ..TubeGeometry::default()
    };
    let r_in = sharp.inner_radius();
    let polygon = 6.0 * r_in * r_in * (std::f64::consts::PI / 6.0).sin() * sharp.length;
    let got = sharp.model_enclosed_void_volume();
    assert!(rel(got, polygon) < 1e-6, "{got} vs {polygon}");

    // The 17 mm shell (r = 0.5 mm): count grid points of the mid cross-section that are farther than r
    // from every placed core and closer to the axis than the wall's mid radius.
    let tube = TubeGeometry {
        outer_diameter: 0.017,
        length: 0.017,
        ..TubeGeometry::default()
    };
    let core = tube.reference_core_vertices();
    let quad: Vec<[f64; 2]> = core[..4].iter().map(|v| [v.x, v.y]).collect();
    let cores: Vec<Vec<[f64; 2]>> = (0..tube.n_circ)
        .map(|k| {
            let (s, c) = tube.sector_mid_angle(k, 0.0).sin_cos();
            quad.iter()
                .map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]])
                .collect()
        })
        .collect();
    let r_mid = tube.inner_radius() + tube.wall_thickness / 2.0;
    let n = 1200;
    let cell = 2.0 * r_mid / n as f64;
    let mut hole = 0usize;
    for i in 0..n {
        for j in 0..n {
            let p = [
                -r_mid + (i as f64 + 0.5) * cell,
                -r_mid + (j as f64 + 0.5) * cell,
            ];
            if p[0].hypot(p[1]) < r_mid
                && cores
                    .iter()
                    .all(|q| distance_to_convex_polygon(p, q) > tube.sphere_radius)
            {
                hole += 1;
            }
        }
    }
    let by_grid = hole as f64 * cell * cell * tube.length;
    let got = tube.model_enclosed_void_volume();
    assert!(
        rel(got, by_grid) < 1e-3,
        "{got} vs grid {by_grid}, circle {}",
        tube.enclosed_void_volume()
    );
    // Below the circle of radius R_in, which the nominal E0 (1.062) assumes.
    let circle = tube.enclosed_void_volume();
    assert!(
        got < circle * 0.995 && got > circle * 0.98,
        "{got} vs {circle}"
    );
    let e0 = tube.model_cluster_void_ratio().unwrap();
    println!(
        "17 mm shell: model void {got:e} m^3 = {:.4} of pi R_in^2 H; E0 model {e0:.4}, nominal {:.4}",
        got / circle,
        tube.cluster_void_ratio()
    );
}
