//! Uniaxial radial compression (URC) of one shell between two plates: the paper's mode-I calibration.
//!
//! Tube axis z, plate normal y; the bottom plate is fixed, the top plate moves down at constant velocity.

use super::RunError;
use super::packing::sample_scene;
use super::single_shell::{
    LoadFrame, TestControl, TestSummary, require_even_sectors, run_test, single_tube_scene,
    validate_test,
};
use crate::config::{ContactsConfig, EngineConfig, LinkConfig, Model};
use crate::engine::{Engine, EngineParams, EngineState};
use crate::geometry::TubeGeometry;
use crate::io::Sample;
use crate::math::DVec3;
use crate::model::walls::Wall;
use crate::scene::{InterfaceKind, Scene};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;
use std::path::Path;

/// What sits under each plate.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Orientation {
    /// An interface under each plate (the reference case).
    Interface,
    /// A sector centred under each plate.
    Sector,
}

/// `[urc]` section.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct UrcParams {
    /// "interface" or "sector".
    pub orientation: Orientation,
    /// Speed of the top plate, m/s.
    pub plate_velocity: f64,
    /// Stop at this plate travel, m.
    pub max_displacement: f64,
    /// Stop once the shell is in this many fragments (0: never).
    pub stop_fragments: usize,
    /// After primary breakage, stop when the force stays below this fraction of the peak...
    pub collapse_force_fraction: f64,
    /// ...over this much further plate travel, m.
    pub collapse_window: f64,
    /// Series row every this many steps.
    pub output_every: usize,
    /// ParaView snapshot every this many steps (0: none).
    pub vtk_every: u64,
}

impl Default for UrcParams {
    fn default() -> Self {
        Self {
            orientation: Orientation::Interface,
            plate_velocity: 0.01,
            max_displacement: 1.5e-3,
            stop_fragments: 4,
            collapse_force_fraction: 0.01,
            collapse_window: 1e-4,
            output_every: 100,
            vtk_every: 0,
        }
    }
}

/// A URC run: the model and the `[urc]` section.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct UrcConfig {
    /// `[tube]`.
    pub tube: TubeGeometry,
    /// `[links]`.
    pub links: LinkConfig,
    /// `[contact]`.
    pub contact: ContactsConfig,
    /// `[engine]`.
    pub engine: EngineConfig,
    /// `[urc]`.
    pub urc: UrcParams,
}

/// Plates as walls 0 (bottom, fixed) and 1 (top, driven); displacement is the top plate's travel.
struct Plates {
    top_start: f64,
}

impl LoadFrame for Plates {
    fn displacement(&self, e: &Engine) -> f64 {
        self.top_start - e.walls()[1].position.y
    }

    fn forces(&self, e: &Engine) -> (f64, f64) {
        let load = |w: usize| e.walls()[w].normal_load().expect("plates are planes");
        (load(1), load(0))
    }
}

impl UrcConfig {
    /// The stopping and output settings of `[urc]`.
    pub fn control(&self) -> TestControl {
        let p = &self.urc;
        TestControl {
            velocity: p.plate_velocity,
            max_displacement: p.max_displacement,
            stop_fragments: p.stop_fragments,
            collapse_force_fraction: p.collapse_force_fraction,
            collapse_window: p.collapse_window,
            output_every: p.output_every,
            vtk_every: p.vtk_every,
        }
    }

    /// Checks every value before any work: the model's laws and strengths, and `[urc]`.
    pub fn validate(&self) -> Result<(), String> {
        validate_test(&self.model(), &self.control(), "urc")
    }

    /// The model part of the config (everything but the `[urc]` section).
    pub fn model(&self) -> Model<'_> {
        Model::new(&self.tube, &self.links, &self.contact, &self.engine)
    }
}

/// The URC set-up: engine parameters, the tube's scene, its two plates (the top one moving down at
/// `urc.plate_velocity`) and the top plate's start.
pub fn setup(cfg: &UrcConfig) -> Result<(EngineParams, Scene, Vec<Wall>, f64), RunError> {
    let model = cfg.model();
    let params = model.engine_params().map_err(RunError::Config)?;
    require_even_sectors(
        cfg.tube.n_circ,
        "the URC needs the same feature (interface or sector) under both plates",
    )?;
    let first = match cfg.urc.orientation {
        Orientation::Interface => FRAC_PI_2,
        Orientation::Sector => FRAC_PI_2 - cfg.tube.sector_angle() / 2.0,
    };
    let (scene, lo, hi) = single_tube_scene(&model, first)?;
    let walls = vec![
        Wall::plane("bottom", DVec3::new(0.0, lo.y, 0.0), DVec3::Y),
        Wall::plane("top", DVec3::new(0.0, hi.y, 0.0), -DVec3::Y).with_velocity(DVec3::new(
            0.0,
            -cfg.urc.plate_velocity,
            0.0,
        )),
    ];
    Ok((params, scene, walls, hi.y))
}

/// The URC set-up of a sample that brings its own plates (an imported native case): the sample's tube
/// at its state's poses, walls 0 (bottom, normal +y, fixed) and 1 (top, normal -y) from the sample, the
/// top one driven down at `urc.plate_velocity`. The config's `[tube]` must be the default or the
/// sample's. Returns the state to start from as well.
pub fn setup_from_sample(
    cfg: &UrcConfig,
    sample: &Sample,
) -> Result<(EngineParams, Scene, Vec<Wall>, f64, EngineState), RunError> {
    if cfg.tube != TubeGeometry::default() && cfg.tube != sample.tube {
        return Err(RunError::Config(
            "[tube] differs from the sample's tube: with --sample the tube is the sample's; remove [tube] or make it equal".into(),
        ));
    }
    let cfg = UrcConfig {
        tube: sample.tube.clone(),
        ..cfg.clone()
    };
    let model = cfg.model();
    let params = model.engine_params().map_err(RunError::Config)?;
    let [bottom, top] = sample.walls.as_slice() else {
        return Err(RunError::Sample(format!(
            "the sample has {} walls; the URC needs two plates (bottom then top), as an imported native URC has",
            sample.walls.len()
        )));
    };
    if !(bottom.normal.abs_diff_eq(DVec3::Y, 1e-12) && top.normal.abs_diff_eq(-DVec3::Y, 1e-12)) {
        return Err(RunError::Sample(
            "the sample's plates are not normal to y (bottom +y, top -y), as the URC measures along y".into(),
        ));
    }
    let mut strengths = model.strength_model().map_err(RunError::Config)?;
    sample.require_interface_state().map_err(RunError::Sample)?;
    let mut scene = sample_scene(sample, &mut strengths)?.scene;
    // Interface angles in the world frame, about the tube's centre, for the breakage report.
    let centre = scene.bodies.iter().map(|b| b.position).sum::<DVec3>() / scene.bodies.len() as f64;
    for f in &mut scene.interfaces {
        if let InterfaceKind::Circumferential { angle, .. } = &mut f.kind {
            let mid = (scene.bodies[f.a as usize].position + scene.bodies[f.b as usize].position)
                / 2.0
                - centre;
            *angle = mid.y.atan2(mid.x);
        }
    }
    let walls: Vec<Wall> = scene.walls.drain(..).collect();
    let mut walls = walls;
    walls[0] = walls[0].clone().with_velocity(DVec3::ZERO);
    walls[1] = walls[1]
        .clone()
        .with_velocity(DVec3::new(0.0, -cfg.urc.plate_velocity, 0.0));
    let state = EngineState {
        steps: 0,
        ..sample.state.clone()
    };
    Ok((params, scene, walls, top.point.y, state))
}

/// Runs the URC (on `sample` when given, see [`setup_from_sample`]); writes DIR/urc.csv and
/// DIR/summary.json when `out` is given.
pub fn run(
    cfg: &UrcConfig,
    sample: Option<&Sample>,
    out: Option<&Path>,
    progress: bool,
) -> Result<TestSummary, RunError> {
    let (params, scene, walls, top_start, initial) = match sample {
        Some(s) => {
            let (p, sc, w, t, st) = setup_from_sample(cfg, s)?;
            (p, sc, w, t, Some(st))
        }
        None => {
            let (p, sc, w, t) = setup(cfg)?;
            (p, sc, w, t, None)
        }
    };
    // The reference strength of alpha follows the tube actually tested (the sample's, with --sample).
    let tested = UrcConfig {
        tube: sample.map_or_else(|| cfg.tube.clone(), |s| s.tube.clone()),
        ..cfg.clone()
    };
    let model = tested.model();
    let control = cfg.control();
    let strength = model.nominal_strength().map_err(RunError::Config)?.normal;
    run_test(
        "urc",
        params,
        scene,
        walls,
        &[],
        initial.as_ref(),
        &Plates { top_start },
        &control,
        strength,
        out,
        progress,
    )
}
