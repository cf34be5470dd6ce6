//! Integration and interaction physics: free rotation, energy in collisions, thread-count independence.

use shellcrush::config::default_engine_params;
use shellcrush::engine::{Engine, EngineParams};
use shellcrush::geometry::TubeGeometry;
use shellcrush::math::{DQuat, DVec3};
use shellcrush::model::contact_law::NormalDamping;
use shellcrush::scene::{Scene, SceneBody, StrengthModel, StrengthScatter, TangentialStrength};

fn sector_scene(bodies: &[(DVec3, DQuat, DVec3, DVec3)]) -> Scene {
    let tube = TubeGeometry::default();
    let sector = tube.sector_body().unwrap();
    let mut scene = Scene::default();
    let shape = scene.add_shape(sector.shape.clone());
    for (k, &(position, orientation, velocity, angular_velocity)) in bodies.iter().enumerate() {
        scene.bodies.push(SceneBody {
            shape,
            mass: sector.mass.mass,
            inertia: sector.mass.principal_inertia,
            position,
            orientation,
            velocity,
            angular_velocity,
            cluster: k as u32,
        });
    }
    scene
}

fn undamped() -> EngineParams {
    let mut p = default_engine_params();
    p.sector_contact.damping = NormalDamping::CriticalFraction(0.0);
    p.wall_contact.damping = NormalDamping::CriticalFraction(0.0);
    p
}

#[test]
fn free_sector_spinning_about_a_non_principal_axis_conserves_energy_and_momentum() {
    let w0 = DVec3::new(40.0, -25.0, 90.0);
    let scene = sector_scene(&[(DVec3::ZERO, DQuat::from_rotation_y(0.3), DVec3::ZERO, w0)]);
    let mut e = Engine::new(scene, default_engine_params()).unwrap();
    let (k0, l0) = (e.kinetic_energy(), e.bodies().angular_momentum[0]);
    let mut worst_k = 0.0f64;
    for _ in 0..100_000 {
        e.step();
        worst_k = worst_k.max((e.kinetic_energy() - k0).abs() / k0);
    }
    let l = e.bodies().angular_momentum[0];
    assert!(worst_k < 1e-6, "kinetic energy drift {worst_k:e}");
    assert!((l - l0).length() / l0.length() < 1e-6);
    // The body really tumbles: its angular velocity is no longer the initial one.
    assert!((e.bodies().angular_velocity[0] - w0).length() > 1.0);
}

/// Euler's equations in the body frame and dq/dt = q (0, w)/2, by classical RK4 at a tiny step.
fn reference_tumble(q0: DQuat, w0_world: DVec3, inertia: DVec3, t_end: f64) -> DQuat {
    let deriv = |q: DQuat, w: DVec3| {
        let dw = DVec3::new(
            (inertia.y - inertia.z) * w.y * w.z / inertia.x,
            (inertia.z - inertia.x) * w.z * w.x / inertia.y,
            (inertia.x - inertia.y) * w.x * w.y / inertia.z,
        );
        let dq = q * DQuat::from_xyzw(w.x, w.y, w.z, 0.0) * 0.5;
        (dq, dw)
    };
    let (mut q, mut w) = (q0, q0.inverse() * w0_world);
    let n = 200_000;
    let h = t_end / n as f64;
    for _ in 0..n {
        let (k1q, k1w) = deriv(q, w);
        let (k2q, k2w) = deriv(q + k1q * (h / 2.0), w + k1w * (h / 2.0));
        let (k3q, k3w) = deriv(q + k2q * (h / 2.0), w + k2w * (h / 2.0));
        let (k4q, k4w) = deriv(q + k3q * h, w + k3w * h);
        q = (q + (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (h / 6.0)).normalize();
        w += (k1w + k2w * 2.0 + k3w * 2.0 + k4w) * (h / 6.0);
    }
    q
}

#[test]
fn tumbling_sector_follows_eulers_equations() {
    // Spin close to the intermediate axis (unstable): the orientation after many turns is sensitive to
    // the sense and the accuracy of the rotation update.
    let q0 = DQuat::from_rotation_y(0.3);
    let w0 = DVec3::new(40.0, -25.0, 90.0);
    let scene = sector_scene(&[(DVec3::ZERO, q0, DVec3::ZERO, w0)]);
    let mut e = Engine::new(scene, default_engine_params()).unwrap();
    for _ in 0..20_000 {
        e.step();
    }
    let reference = reference_tumble(q0, w0, e.bodies().principal_inertia[0], e.time());
    let d = e.bodies().orientation[0].inverse() * reference;
    let angle = 2.0 * DVec3::new(d.x, d.y, d.z).length().asin();
    assert!(
        angle < 1e-6,
        "orientation differs from Euler's equations by {angle:e} rad"
    );
}

#[test]
fn rotation_about_a_principal_axis_matches_the_exact_solution() {
    let w = 50.0;
    let scene = sector_scene(&[(
        DVec3::ZERO,
        DQuat::IDENTITY,
        DVec3::ZERO,
        DVec3::new(0.0, 0.0, w),
    )]);
    let mut e = Engine::new(scene, default_engine_params()).unwrap();
    for _ in 0..10_000 {
        e.step();
    }
    let expected = DQuat::from_rotation_z(w * e.time());
    assert!(e.bodies().orientation[0].dot(expected).abs() > 1.0 - 1e-12);
}

/// Two sectors meeting nearly face to face (the struck one tilted by 0.02 rad), without viscosity, at the
/// automatic dt: frictionless with an axial offset (both translate and spin after the impact), and
/// frictional head-on (no sliding). The total energy after separation equals the initial one.
///
/// Not covered, on purpose: exactly coincident faces. Their corners sit on the boundary of the other
/// face, so edge-edge and vertex-face feature pairs switch on and off from one step to the next (the
/// feature-pair model of Rockable double-counts a corner there) and an undamped impact gains about 1 %.
/// With friction and an offset the sectors slide, and friction dissipates energy, as it should.
#[test]
fn undamped_collision_of_two_sectors_conserves_energy() {
    for (mu, offset) in [(0.0, 6e-3), (0.3, 0.0)] {
        let v = 0.05;
        let gap = 3e-4; // clears the tilted end of the struck sector
        // Both sectors in the reference orientation (world x radial): the outer face of one meets the
        // inner face of the other, offset along the axis z so that the impact is eccentric.
        let tube = TubeGeometry::default();
        let sector = tube.sector_body().unwrap();
        let q = sector.body_to_reference;
        let reach = |s: f64| {
            sector
                .shape
                .vertices
                .iter()
                .map(|p| s * (q * *p).x)
                .fold(f64::NEG_INFINITY, f64::max)
                + tube.sphere_radius
        };
        let d = reach(1.0) + reach(-1.0) + gap;
        let scene = sector_scene(&[
            (DVec3::ZERO, q, DVec3::new(v, 0.0, 0.0), DVec3::ZERO),
            (
                DVec3::new(d, 0.0, offset),
                DQuat::from_rotation_y(0.02) * q,
                DVec3::ZERO,
                DVec3::ZERO,
            ),
        ]);
        let mut p = undamped();
        p.sector_contact.mu = mu;

        let mut e = Engine::new(scene, p).unwrap();
        let e0 = e.kinetic_energy();
        let p0 = e.bodies().linear_momentum();
        let l0 = e.bodies().angular_momentum_about_origin();
        let mut touched = false;
        for _ in 0..200_000 {
            e.step();
            let active = e.contacts().iter().any(|c| c.overlap > 0.0);
            touched |= active;
            if touched && !active && e.elastic_energy() == 0.0 {
                break;
            }
        }
        assert!(touched, "the sectors never met");
        let e1 = e.kinetic_energy();
        assert!(
            (e1 - e0).abs() / e0 < 1e-3,
            "mu = {mu}: energy {e0} -> {e1}"
        );
        assert!((e.bodies().linear_momentum() - p0).length() < 1e-9 * p0.length().max(1e-12));
        let l1 = e.bodies().angular_momentum_about_origin();
        // Scale: momentum times the sector length.
        assert!(
            (l1 - l0).length() < 1e-9 * p0.length() * 0.02,
            "angular momentum {l0} -> {l1}"
        );
        assert!(e.bodies().velocity[1].x > 0.0, "the struck sector moves");
        if offset != 0.0 {
            assert!(
                e.bodies().angular_velocity[1].length() > 1.0,
                "an eccentric impact makes it spin"
            );
        }
    }
}

/// A grid of tubes thrown at each other, large enough for every parallel path (integration, motion
/// check, interactions, reduction), with gravity, Cundall damping and breaking links: the whole state
/// after 1,000 steps is bit-identical on one, two and three threads.
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let tube = TubeGeometry::default();
            let sector = tube.sector_body().unwrap();
            let mut scene = Scene::default();
            let shape = scene.add_shape(sector.shape.clone());
            let mut strengths = StrengthModel::weibull(
                40.0,
                5.0,
                TangentialStrength::Fixed(120.0),
                StrengthScatter::Link,
                7,
            );
            let pitch = 0.0201;
            // 12 x 15 tubes: 2160 bodies, above every parallel threshold (integration: 2048 bodies).
            for i in 0..12 {
                for j in 0..15 {
                    let at = DVec3::new(i as f64 * pitch, j as f64 * pitch, 0.0);
                    let rot = DQuat::from_rotation_z(0.1 * (i + j) as f64);
                    let range = scene
                        .add_tube(&tube, &sector, shape, rot, at, 0.0, &mut strengths)
                        .unwrap();
                    for b in range {
                        // Neighbouring tubes approach each other pairwise at 2 m/s.
                        scene.bodies[b].velocity =
                            DVec3::new(1.0 * sign(i), 1.0 * sign(j), 0.01 * j as f64);
                    }
                }
            }
            let params = EngineParams {
                gravity: DVec3::new(0.0, 0.0, -9.81),
                cundall_damping: 0.3,
                ..default_engine_params()
            };
            let mut e = Engine::new(scene, params).unwrap();
            let mut touched = false;
            assert!(e.bodies().len() >= 2048);
            for _ in 0..1000 {
                e.step();
                touched |= e.contacts().iter().any(|c| c.overlap > 0.0);
            }
            assert!(touched, "no contact formed");
            let broken = e.interfaces().iter().filter(|i| !i.holds()).count();
            assert!(broken > 0, "no interface broke");
            e.state()
        })
    };
    let one = run(1);
    assert!(one == run(2), "states differ between 1 and 2 threads");
    assert!(one == run(3), "states differ between 1 and 3 threads");
}

/// +1 for even, -1 for odd indices.
fn sign(i: usize) -> f64 {
    if i.is_multiple_of(2) { 1.0 } else { -1.0 }
}
