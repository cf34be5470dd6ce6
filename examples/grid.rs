use shellcrush::engine::link_law::LinkStrength;
use shellcrush::engine::{Engine, EngineParams};
use shellcrush::geometry::TubeGeometry;
use shellcrush::math::{DQuat, DVec3};
use shellcrush::scene::{Scene, StrengthModel};
fn main() {
    let n: usize = std::env::args().nth(1).map(|a| a.parse().unwrap()).unwrap_or(6);
    let tube = TubeGeometry::default();
    let sector = tube.sector_body().unwrap();
    let mut scene = Scene::default();
    let shape = scene.add_shape(sector.shape.clone());
    let mut strengths = StrengthModel::weibull(LinkStrength { normal: 85.0, tangential: 250.0 }, 5.0, 7);
    let pitch = 0.0201;
    for i in 0..n { for j in 0..n {
        let at = DVec3::new(i as f64 * pitch, j as f64 * pitch, 0.0);
        let rot = DQuat::from_rotation_z(0.1 * (i + j) as f64);
        let range = scene.add_tube(&tube, &sector, shape, rot, at, 0.0, &mut strengths).unwrap();
        for b in range { scene.bodies[b].velocity = DVec3::new(0.5 * sign(i), 0.5 * sign(j), 0.01 * j as f64); }
    }}
    let t = std::time::Instant::now();
    let mut e = Engine::new(scene, EngineParams::default()).unwrap();
    println!("init {:?} pairs {} contacts {}", t.elapsed(), e.neighbour_pairs(), e.contacts().len());
    let mut nb = 0; for _ in 0..1500 { e.step(); if !e.broken_last_step().is_empty() { nb += 1; } }
    println!("steps with breaks {nb}, holding {}", e.interfaces().iter().filter(|i| i.holds()).count());
    println!("{}", e.counters().summary());
    println!("pairs {} contacts {} active {}", e.neighbour_pairs(), e.contacts().len(), e.contacts().iter().filter(|c| c.overlap > 0.0).count());
}

/// +1 for even, -1 for odd indices.
fn sign(i: usize) -> f64 {
    if i % 2 == 0 { 1.0 } else { -1.0 }
}
