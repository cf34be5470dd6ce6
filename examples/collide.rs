use shellcrush::engine::contact_law::NormalDamping;
use shellcrush::engine::{Engine, EngineParams};
use shellcrush::geometry::TubeGeometry;
use shellcrush::math::{DQuat, DVec3};
use shellcrush::scene::{Scene, SceneBody};
fn main() {
    let a: Vec<f64> = std::env::args().skip(1).map(|x| x.parse().unwrap()).collect();
    let (mu, offset, tilt, safety) = (a[0], a[1], a[2], a[3]);
    let tube = TubeGeometry::default();
    let sector = tube.sector_body().unwrap();
    let q = sector.body_to_reference;
    let reach = |s: f64| sector.shape.vertices.iter().map(|p| s * (q * *p).x).fold(f64::NEG_INFINITY, f64::max) + tube.sphere_radius;
    let d = reach(1.0) + reach(-1.0) + 2e-4;
    let mut scene = Scene::default();
    let shape = scene.add_shape(sector.shape.clone());
    for (k, (pos, rot, vel)) in [(DVec3::ZERO, q, DVec3::new(0.05, 0.0, 0.0)), (DVec3::new(d, 0.0, offset), DQuat::from_rotation_y(tilt) * q, DVec3::ZERO)].into_iter().enumerate() {
        scene.bodies.push(SceneBody { shape, mass: sector.mass.mass, inertia: sector.mass.principal_inertia, position: pos, orientation: rot, velocity: vel, angular_velocity: DVec3::ZERO, cluster: k as u32, sector: (0, 0) });
    }
    let mut p = EngineParams::default();
    p.sector_contact.damping = NormalDamping::CriticalFraction(0.0);
    p.sector_contact.mu = mu;
    p.time_step = shellcrush::engine::TimeStep::Auto { safety };
    let mut e = Engine::new(scene, p).unwrap();
    let e0 = e.kinetic_energy();
    let mut touched = false; let mut maxn = 0;
    for _ in 0..2_000_000 { e.step(); let n = e.contacts().iter().filter(|c| c.overlap > 0.0).count(); maxn = maxn.max(n); touched |= n > 0; if touched && n == 0 { break; } }
    let kinds: Vec<_> = e.contacts().iter().map(|c| c.kind).collect();
    println!("mu {mu} off {offset} tilt {tilt} safety {safety}: rel {:.3e} steps {} max active {maxn} touched {touched} {:?}", (e.kinetic_energy() - e0) / e0, e.counters().steps, kinds.len());
}
