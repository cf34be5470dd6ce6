//! Walls with imposed force, Cundall damping, and the neighbour-list skin.

use shellcrush::config::default_engine_params;
use shellcrush::engine::{Engine, EngineParams};
use shellcrush::geometry::TubeGeometry;
use shellcrush::math::DVec3;
use shellcrush::model::contact_law::NormalDamping;
use shellcrush::model::walls::{AxisDrive, Wall};
use shellcrush::protocols::urc::{UrcConfig, run};
use shellcrush::scene::{Scene, SceneBody};

fn one_sector(gravity: DVec3) -> (Scene, EngineParams, f64) {
    let tube = TubeGeometry::default();
    let sector = tube.sector_body().unwrap();
    let mut scene = Scene::default();
    let shape = scene.add_shape(sector.shape.clone());
    let q = sector.body_to_reference;
    scene.bodies.push(SceneBody {
        shape,
        mass: sector.mass.mass,
        inertia: sector.mass.principal_inertia,
        position: DVec3::ZERO,
        orientation: q,
        velocity: DVec3::ZERO,
        angular_velocity: DVec3::ZERO,
        cluster: 0,
    });
    let params = EngineParams {
        gravity,
        ..default_engine_params()
    };
    (scene, params, sector.mass.mass)
}

#[test]
fn force_driven_plate_presses_with_the_imposed_force() {
    let (mut scene, mut params, _) = one_sector(DVec3::ZERO);
    params.wall_contact.damping = NormalDamping::CriticalFraction(0.9);
    params.cundall_damping = 0.3;
    // The reference sector's radial axis is world x: its inner face rests on a plate of normal +x,
    // its outer face under a plate of normal -x pushed with 10 N.
    let (lo, hi) = {
        let xs: Vec<f64> = (0..8).map(|v| scene.vertex(0, v).x).collect();
        let r = scene.shapes[0].radius;
        (
            xs.iter().copied().fold(f64::INFINITY, f64::min) - r,
            xs.iter().copied().fold(f64::NEG_INFINITY, f64::max) + r,
        )
    };
    let mut top = Wall::plane("top", DVec3::new(hi, 0.0, 0.0), -DVec3::X);
    top.drive = [
        AxisDrive::Force(-10.0),
        AxisDrive::Velocity(0.0),
        AxisDrive::Velocity(0.0),
    ];
    top.mass = 0.01;
    scene.walls = vec![
        Wall::plane("bottom", DVec3::new(lo, 0.0, 0.0), DVec3::X),
        top,
    ];
    let mut e = Engine::new(scene, params).unwrap();
    for _ in 0..200_000 {
        e.step();
    }
    let bottom = e.walls()[0].normal_load().unwrap();
    let top = e.walls()[1].normal_load().unwrap();
    assert!(
        (bottom - 10.0).abs() < 0.05,
        "bottom plate carries {bottom} N"
    );
    assert!((top - 10.0).abs() < 0.05, "top plate carries {top} N");
    assert!(
        e.kinetic_energy() < 1e-12,
        "not at rest: {}",
        e.kinetic_energy()
    );
}

#[test]
fn cundall_damping_scales_the_resultant_against_the_motion() {
    let g = DVec3::new(0.0, -9.81, 0.0);
    let (scene, mut params, _) = one_sector(g);
    params.cundall_damping = 0.3;
    let mut e = Engine::new(scene, params).unwrap();
    // First step: v = 0, F.v = 0, no damping on the first half kick; afterwards F . v > 0, so the
    // falling body accelerates at (1 - 0.3) g.
    for _ in 0..1000 {
        e.step();
    }
    let v1 = e.bodies().velocity[0].y;
    for _ in 0..1000 {
        e.step();
    }
    let a = (e.bodies().velocity[0].y - v1) / (1000.0 * e.dt());
    assert!((a / (0.7 * g.y) - 1.0).abs() < 1e-9, "acceleration {a}");
}

#[test]
fn skin_changes_rebuild_count_but_not_the_result() {
    let run_with = |skin: f64| {
        let mut cfg = UrcConfig::default();
        cfg.engine.skin = skin;
        run(&cfg, None, None, false).unwrap()
    };
    let (a, b) = (run_with(2.5e-5), run_with(1e-4));
    // Secondary breakage happens with the half-rings in sector-sector contact: the lists must hold
    // every contact whatever the skin.
    let (sa, sb) = (
        a.broken_interfaces[2].displacement_m,
        b.broken_interfaces[2].displacement_m,
    );
    assert!(
        (sa / sb - 1.0).abs() < 1e-3,
        "secondary breakage at {sa} vs {sb} m"
    );
    assert_eq!((a.fragments, b.fragments), (4, 4));
    assert!(
        (a.peak_force_n / b.peak_force_n - 1.0).abs() < 1e-6,
        "{} vs {}",
        a.peak_force_n,
        b.peak_force_n
    );
    assert!(
        a.neighbour_rebuilds > 2 * b.neighbour_rebuilds,
        "{} vs {}",
        a.neighbour_rebuilds,
        b.neighbour_rebuilds
    );
    // Lists are rebuilt only when motion uses up the skin, not every step.
    assert!(
        b.neighbour_rebuilds * 100 < b.steps,
        "{} rebuilds in {} steps",
        b.neighbour_rebuilds,
        b.steps
    );
}

#[test]
fn cylindrical_cavity_pushes_radially_inward() {
    // The reference sector's outer vertices sit at radius R_out - r = 9.5 mm, at +-beta about the x axis:
    // a cavity of radius R_out - 1 um overlaps each of the four by 1 um.
    let (mut scene, params, _) = one_sector(DVec3::ZERO);
    let tube = TubeGeometry::default();
    let com = tube.sector_body().unwrap().com_in_reference;
    scene.bodies[0].position = com;
    let radius = tube.outer_radius() - 1e-6;
    scene.walls = vec![Wall::cylinder_inside("cell", DVec3::ZERO, DVec3::Z, radius)];
    let e = Engine::new(scene, params).unwrap();
    let v = tube.reference_core_vertices()[1];
    let beta = v.y.atan2(v.x).abs();
    let expected = 4.0 * 5.5e6 * 1e-6 * beta.cos();
    let f = e.walls()[0].force;
    assert!(
        (f.x / expected - 1.0).abs() < 1e-6 && f.y.abs() < 1e-9 && f.z.abs() < 1e-9,
        "wall force {f}"
    );
    assert!(e.walls()[0].normal_load().is_none());
}
