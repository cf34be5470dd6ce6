//! Rigid-tube deposit with Rapier: containment in the true cell, packing at the bottom, determinism,
//! mass properties of the rigid tube, parameter errors.

use parry3d_f64::math::Pose;
use parry3d_f64::query;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use shellcrush::geometry::TubeGeometry;
use shellcrush::math::{DQuat, DVec3};
use shellcrush::protocols::deposit::rapier_settle::{
    Cell, RapierSettleParams, RigidTubeModel, TubePose, settle,
};
use std::time::Instant;

/// The 17 mm shell with 2.4 mm walls, 12 x 1 sectors.
fn geometry() -> TubeGeometry {
    TubeGeometry {
        outer_diameter: 0.017,
        length: 0.017,
        wall_thickness: 0.0024,
        n_circ: 12,
        n_axial: 1,
        sphere_radius: 0.0005,
        density: 2000.0,
    }
}

const CELL: Cell = Cell {
    radius: 0.04,
    bottom: 0.0,
    lid: None,
};

/// 20 tubes on a 2 x 2 x 5 grid with 26 mm spacing (their bounding spheres, 12.5 mm in radius, do not
/// overlap), random orientations from a fixed seed, at rest.
fn initial_poses() -> Vec<TubePose> {
    let mut rng = StdRng::seed_from_u64(7);
    let mut poses = Vec::new();
    for layer in 0..5 {
        for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
            let axis = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            )
            .normalize();
            let angle = rng.random_range(0.0..std::f64::consts::TAU);
            poses.push(TubePose {
                position: DVec3::new(0.013 * x, 0.013 * y, 0.015 + 0.026 * layer as f64),
                orientation: DQuat::from_axis_angle(axis, angle),
                velocity: DVec3::ZERO,
                angular_velocity: DVec3::ZERO,
            });
        }
    }
    poses
}

/// World positions of every sector's core vertices, with the sphere radius.
fn world_vertices<'a>(
    model: &'a RigidTubeModel,
    pose: &'a TubePose,
) -> impl Iterator<Item = (DVec3, f64)> + 'a {
    model.sectors.iter().flat_map(move |s| {
        s.vertices
            .iter()
            .map(move |v| (pose.position + pose.orientation * *v, s.radius))
    })
}

#[test]
fn rigid_tubes_settle_inside_the_cell_deterministically() {
    let geom = geometry();
    let model = RigidTubeModel::new(&geom, 0.0).unwrap();
    let initial = initial_poses();
    // The last tubes creep for a few seconds before all stay under 1 mm/s (1.3 to 4.1 s seen while
    // tuning): allow 10 s.
    let params = RapierSettleParams {
        max_time: 10.0,
        ..Default::default()
    };
    let start = Instant::now();
    let mut calls = 0;
    let report = settle(
        &model,
        &CELL,
        &initial,
        &params,
        &mut |_, _| calls += 1,
        &|| true,
    )
    .unwrap()
    .expect("never asked to stop");
    let elapsed = start.elapsed();
    assert!(
        report.settled,
        "not settled: max speed {} m/s",
        report.max_speed
    );
    assert!(calls >= report.steps / 100 && calls > 0);

    // Containment in the true cylinder and above the floor. Rapier's soft contacts leave resting
    // overlaps (seen: under 0.3 um into the walls, under 2.1 um between tubes, over 7 seeds); the walls
    // stand one rapier slop (5 um) inside the true cell, so the shapes stay in it, 1e-6 m being only
    // a round-off allowance.
    let (mut wall_pen, mut floor_pen) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for pose in &report.poses {
        for (p, r) in world_vertices(&model, pose) {
            wall_pen = wall_pen.max(p.truncate().length() + r - CELL.radius);
            floor_pen = floor_pen.max(CELL.bottom - (p.z - r));
        }
    }
    // Tube-tube overlap from parry's exact distance between the round sector shapes (in mm).
    let shapes: Vec<_> = model
        .sectors
        .iter()
        .map(|s| s.to_parry(1e-3).unwrap())
        .collect();
    let mut tube_pen: f64 = 0.0;
    for (i, a) in report.poses.iter().enumerate() {
        for b in &report.poses[i + 1..] {
            if (a.position - b.position).length() > 0.03 {
                continue;
            }
            let (pa, pb) = (
                Pose::from_parts(a.position * 1e3, a.orientation),
                Pose::from_parts(b.position * 1e3, b.orientation),
            );
            for sa in &shapes {
                for sb in &shapes {
                    if let Some(c) = query::contact(&pa, &**sa, &pb, &**sb, 0.0).unwrap() {
                        tube_pen = tube_pen.max(-c.dist * 1e-3);
                    }
                }
            }
        }
    }
    let top = report
        .poses
        .iter()
        .map(|p| p.position.z)
        .fold(f64::MIN, f64::max);
    eprintln!(
        "settle: {} steps, {:.3} s simulated, {:.2?} wall clock; max speed {:.2e} m/s; \
         max outside cylinder {wall_pen:.3e} m, below floor {floor_pen:.3e} m, tube overlap {tube_pen:.3e} m; top centre {top:.4} m",
        report.steps, report.time, elapsed, report.max_speed
    );
    assert!(
        wall_pen <= 1e-6,
        "a tube pokes {wall_pen} m out of the cylinder"
    );
    assert!(
        floor_pen <= 1e-6,
        "a tube pokes {floor_pen} m below the floor"
    );
    let initial_top = initial
        .iter()
        .map(|p| p.position.z)
        .fold(f64::MIN, f64::max);
    // 20 tubes of 17 mm fill the 80 mm cell about 3 layers deep: centres well under the initial 119 mm.
    assert!(
        top < 0.6 * initial_top,
        "top tube centre at {top} m, initially {initial_top} m"
    );

    let again = settle(&model, &CELL, &initial, &params, &mut |_, _| {}, &|| true)
        .unwrap()
        .expect("never asked to stop");
    assert_eq!(again.poses, report.poses);
    assert_eq!(
        (again.steps, again.time.to_bits()),
        (report.steps, report.time.to_bits())
    );
}

#[test]
fn rigid_tube_mass_properties() {
    let geom = geometry();
    let model = RigidTubeModel::new(&geom, 0.1).unwrap();
    let sector = geom.sector_body().unwrap();
    assert_eq!(model.sectors.len(), 12);
    assert!((model.mass - 12.0 * sector.mass.mass).abs() <= 1e-14 * model.mass);
    // The full ring's centre of mass is its centre, up to the sector quadrature's round-off.
    assert!(model.center_of_mass.length() < 1e-9);
    let i = model.inertia;
    for (a, b) in [
        (i.x_axis.y, i.y_axis.x),
        (i.x_axis.z, i.z_axis.x),
        (i.y_axis.z, i.z_axis.y),
    ] {
        assert!((a - b).abs() <= 1e-12 * i.z_axis.z);
    }
    let (vals, _) = shellcrush::math::symmetric_eigen(i);
    assert!(vals.x > 0.0);
    // A thick ring: I_zz close to m (R_in^2 + R_out^2) / 2 (the sectors' rounded edges remove a little).
    let (ri, ro) = (geom.inner_radius(), geom.outer_radius());
    let izz = model.mass * (ri * ri + ro * ro) / 2.0;
    assert!(
        (i.z_axis.z - izz).abs() < 0.05 * izz,
        "I_zz = {}, ring {izz}",
        i.z_axis.z
    );
}

/// A fall asked to stop is abandoned after the step it was asked at: no report, and the asking is
/// done after every step (not only at the progress reports, every 100).
#[test]
fn a_fall_asked_to_stop_is_abandoned_after_that_step() {
    let model = RigidTubeModel::new(&geometry(), 0.0).unwrap();
    let asked = std::cell::Cell::new(0);
    let stop_at_third = || {
        asked.set(asked.get() + 1);
        asked.get() < 3
    };
    let params = RapierSettleParams::default();
    let end = settle(
        &model,
        &CELL,
        &initial_poses(),
        &params,
        &mut |_, _| {},
        &stop_at_third,
    )
    .unwrap();
    assert!(end.is_none(), "a stopped fall gave a report");
    assert_eq!(asked.get(), 3);
}

#[test]
fn non_positive_dt_is_rejected() {
    let model = RigidTubeModel::new(&geometry(), 0.0).unwrap();
    let initial = &initial_poses()[..1];
    for dt in [0.0, -1e-4, f64::NAN] {
        let params = RapierSettleParams {
            dt,
            ..Default::default()
        };
        let err = settle(&model, &CELL, initial, &params, &mut |_, _| {}, &|| true)
            .err()
            .unwrap();
        assert!(err.starts_with("dt = "), "{err}");
    }
    let outside = [TubePose {
        position: DVec3::new(0.035, 0.0, 0.02),
        ..initial[0]
    }];
    let err = settle(
        &model,
        &CELL,
        &outside,
        &RapierSettleParams::default(),
        &mut |_, _| {},
        &|| true,
    )
    .err()
    .unwrap();
    assert!(err.starts_with("initial[0]"), "{err}");
}
