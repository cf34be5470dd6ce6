//! The largest stable time step of the fully broken 200-tube packing, the stiffest state the oedometer
//! reaches (every interface broken: coincident faces meet through many feature pairs at once).
//!
//!     cargo run --release --example stable_step -- [SAMPLE.json] [--damping 0.95] [--steps 20000]
//!
//! SAMPLE defaults to the bench's cached deposit (target/bench-cache/tubes-200/sample.json: run
//! `shellcrush bench --scenes tubes-200` once). For each fraction of the critical step estimate, the
//! oedometer's laws (damping ratio `--damping`, Cundall 0.3) run `--steps` steps with every interface
//! broken and the top plate pressing down at 0.25 m/s; the run is unstable when a sector reaches 10 m/s
//! or the kinetic energy is not finite. Prints one line per step fraction.

use shellcrush::config::DtSetting;
use shellcrush::io::Sample;
use shellcrush::model::walls::AxisDrive;
use shellcrush::protocols::oedometer::{OedometerConfig, TOP, build_cell};
use std::path::PathBuf;

/// A sector faster than this has been thrown by a numerical instability (the plate moves at 0.25 m/s).
const UNSTABLE_SPEED: f64 = 10.0;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let mut sample_path = PathBuf::from("target/bench-cache/tubes-200/sample.json");
    let (mut damping, mut steps) = (0.95, 20_000u64);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--damping" => damping = args.next().ok_or("--damping needs a value")?.parse()?,
            "--steps" => steps = args.next().ok_or("--steps needs a value")?.parse()?,
            _ => sample_path = PathBuf::from(a),
        }
    }
    let sample = Sample::read(&sample_path)?;
    println!(
        "sample {} ({} sectors), damping ratio {damping}, {steps} steps",
        sample_path.display(),
        sample.state.bodies.len()
    );
    println!("dt_safety,dt_s,critical_dt_s,max_speed_m_s,kinetic_energy_j,stable");
    for safety in [0.35, 0.5, 0.7, 0.85, 1.0] {
        let mut cfg = OedometerConfig::default();
        cfg.engine.dt = DtSetting::Auto;
        cfg.engine.dt_safety = Some(safety);
        for law in [&mut cfg.contact.sector, &mut cfg.contact.wall] {
            law.damping_ratio = Some(damping);
            law.restitution_squared = None;
        }
        let mut engine = build_cell(&cfg, &sample)?.engine;
        let mut state = engine.state();
        state.neighbours = None;
        for b in &mut state.broken_at {
            b.get_or_insert(state.time);
        }
        state.links.clear();
        engine.restore(&state)?;
        engine.wall_mut(TOP).drive = [
            AxisDrive::Velocity(0.0),
            AxisDrive::Velocity(0.0),
            AxisDrive::Velocity(-0.25),
        ];
        let mut max_speed: f64 = 0.0;
        for k in 0..steps {
            engine.step();
            if k % 100 == 0 || k + 1 == steps {
                let v = engine
                    .bodies()
                    .velocity
                    .iter()
                    .map(|v| v.length())
                    .fold(0.0, f64::max);
                max_speed = max_speed.max(v);
                if !(v < UNSTABLE_SPEED) {
                    break;
                }
            }
        }
        let ke = engine.kinetic_energy();
        println!(
            "{safety},{:.4e},{:.4e},{max_speed:.3e},{ke:.3e},{}",
            engine.dt(),
            engine.critical_dt(),
            max_speed < UNSTABLE_SPEED && ke.is_finite()
        );
    }
    Ok(())
}
