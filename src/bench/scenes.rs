//! The benchmark's scenes, built reproducibly from seeds: one tube in the URC, and deposited samples of
//! 200 and 2,000 tubes in the oedometer cell, each with its links intact or all broken.

use crate::engine::EngineParams;
use crate::engine::{Engine, EngineState};
use crate::io::Sample;
use crate::model::walls::AxisDrive;
use crate::protocols::RunError;
use crate::protocols::deposit::{CellConfig, DepositConfig, DepositParams, PackingConfig};
use crate::protocols::oedometer::{self, OedometerConfig, TOP};
use crate::protocols::urc::{self, UrcConfig};
use crate::scene::Scene;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Which scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SceneKind {
    /// One 12-sector tube of the paper's reference case between the URC plates, loaded to 85 % of its
    /// peak displacement, plates then held.
    Urc,
    /// 200 tubes (17 mm shell) deposited in a 16 cm cell, under the top plate of the oedometer.
    #[value(name = "tubes-200")]
    Tubes200,
    /// 2,000 tubes deposited in the paper's 35 cm cell, under the top plate of the oedometer.
    #[value(name = "tubes-2000")]
    Tubes2000,
}

impl SceneKind {
    /// Name as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Urc => "urc",
            SceneKind::Tubes200 => "tubes-200",
            SceneKind::Tubes2000 => "tubes-2000",
        }
    }

    /// Steps per timed repeat when not given: about a second of work on one core.
    pub fn default_steps(self) -> u64 {
        match self {
            SceneKind::Urc => 50_000,
            SceneKind::Tubes200 => 2_000,
            SceneKind::Tubes2000 => 300,
        }
    }

    fn tubes(self) -> usize {
        match self {
            SceneKind::Urc => 1,
            SceneKind::Tubes200 => 200,
            SceneKind::Tubes2000 => 2000,
        }
    }
}

/// Links intact, or every interface broken (sectors held only by frictional contacts).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Bonds {
    /// Every interface holds (the start of a compression).
    Intact,
    /// Every interface broken at the start of the timing (the end of a compression: pure contacts).
    Broken,
}

/// Plate travel of the URC pre-load before the timing, m: 85 % of the reference shell's peak
/// displacement (0.2235 mm), so that links and plate contacts carry load. The steps follow from the
/// plate speed and the engine's time step.
const URC_PRELOAD_DISPLACEMENT: f64 = 0.85 * 0.2235e-3;
/// Steps of top-plate travel before the timing of a packing scene.
const PACKING_PRELOAD_STEPS: u64 = 2_000;
/// Plate speed of the packing pre-load and of the timed steps, m/s (the oedometer config's upper bound).
const PACKING_PLATE_SPEED: f64 = 0.25;

/// No bound on the unbalanced force ratio of the bench deposits (see [`deposit_config`]).
const BENCH_UNBALANCED_FORCE_RATIO: f64 = f64::MAX;

/// A scene at the state the timing starts from, and the way to build fresh engines in that state.
pub struct PreparedScene {
    /// Which scene.
    pub kind: SceneKind,
    /// Links intact or broken.
    pub bonds: Bonds,
    source: Source,
    state: EngineState,
}

enum Source {
    /// The URC's engine parameters, scene and plate speed (m/s).
    Urc(Box<(EngineParams, Scene, f64)>),
    Packing(Box<Sample>),
}

impl PreparedScene {
    /// Loads or builds the scene (deposits are cached in `cache`) and runs its pre-load on the current
    /// thread pool.
    pub fn prepare(kind: SceneKind, bonds: Bonds, cache: &Path) -> Result<Self, RunError> {
        let source = match kind {
            SceneKind::Urc => {
                let cfg = UrcConfig::default();
                let (params, mut scene, walls, _) = urc::setup(&cfg)?;
                scene.walls = walls;
                Source::Urc(Box::new((params, scene, cfg.urc.plate_velocity)))
            }
            _ => Source::Packing(Box::new(cached_sample(kind, cache)?)),
        };
        let mut engine = source.engine(None)?;
        let preload = match &source {
            Source::Urc(setup) => {
                (URC_PRELOAD_DISPLACEMENT / (setup.2 * engine.dt())).round() as u64
            }
            Source::Packing(_) => PACKING_PRELOAD_STEPS,
        };
        for _ in 0..preload {
            engine.step();
        }
        // Without its neighbour list: the restored engine lists the pairs of the interfaces broken here.
        let mut state = engine.state();
        state.neighbours = None;
        if bonds == Bonds::Broken {
            for b in &mut state.broken_at {
                b.get_or_insert(state.time);
            }
            state.links.clear();
        }
        Ok(Self {
            kind,
            bonds,
            source,
            state,
        })
    }

    /// A fresh engine in the state the timing starts from. The URC's plates are held still from there
    /// (a moving plate would break the tube within the timed steps); a packing's top plate goes on down.
    pub fn engine(&self) -> Result<Engine, RunError> {
        let mut engine = self.source.engine(Some(&self.state))?;
        if let Source::Urc(..) = self.source {
            for w in 0..engine.walls().len() {
                engine.wall_mut(w).drive = [AxisDrive::Velocity(0.0); 3];
            }
        }
        Ok(engine)
    }
}

impl Source {
    /// An engine in `state` (or at the start of the pre-load when None), built on the current pool.
    fn engine(&self, state: Option<&EngineState>) -> Result<Engine, RunError> {
        let mut engine = match self {
            Source::Urc(setup) => Engine::new(setup.1.clone(), setup.0.clone())?,
            Source::Packing(sample) => {
                let mut e = oedometer::build_cell(&OedometerConfig::default(), sample)?.engine;
                e.wall_mut(TOP).drive = [
                    AxisDrive::Velocity(0.0),
                    AxisDrive::Velocity(0.0),
                    AxisDrive::Velocity(-PACKING_PLATE_SPEED),
                ];
                e
            }
        };
        if let Some(s) = state {
            engine.restore(s)?;
        }
        Ok(engine)
    }
}

/// The deposit of a packing scene: the built-in deposit (random orientations, mu_shell 0.08, Rapier
/// fall) with `tubes` tubes in a cell scaled from the paper's 35 cm / 2,000 tubes by (N/2000)^(1/3),
/// and a short DEM relaxation: until the kinetic energy ratio is below 1e-3, checked every 0.5 ms (the
/// timing needs a packing at rest, not the static equilibrium a compression starts from).
pub fn deposit_config(tubes: usize) -> DepositConfig {
    let diameter = 0.35 * (tubes as f64 / 2000.0).cbrt();
    DepositConfig {
        cell: CellConfig {
            diameter,
            ..CellConfig::default()
        },
        packing: PackingConfig {
            tubes,
            ..PackingConfig::default()
        },
        deposit: DepositParams {
            kinetic_energy_ratio: 1e-3,
            unbalanced_force_ratio: BENCH_UNBALANCED_FORCE_RATIO,
            check_every: 5e-4,
            ..DepositParams::default()
        },
        ..DepositConfig::default()
    }
}

fn cached_sample(kind: SceneKind, cache: &Path) -> Result<Sample, RunError> {
    let dir: PathBuf = cache.join(kind.name());
    let path = dir.join("sample.json");
    if path.exists() {
        return Sample::read(&path).map_err(|e| {
            RunError::Config(format!(
                "{e} (a stale bench cache? delete {} to rebuild it)",
                dir.display()
            ))
        });
    }
    eprintln!(
        "bench: making the {} deposit into {} (once)",
        kind.name(),
        dir.display()
    );
    let (sample, _) =
        crate::protocols::deposit::run(&deposit_config(kind.tubes()), Some(&dir), false)?;
    Ok(sample)
}
