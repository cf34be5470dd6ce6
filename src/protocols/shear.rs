//! In-plane shear of one shell caged in a two-part box: the paper's mode-II calibration.
//!
//! The ring lies in the xy-plane (tube axis z) with interfaces at 0 and 180 degrees, on the shear plane
//! y = 0. Each half-box is three walls (two sides and a lid) acting only on its side of y = 0; the lower
//! half is fixed, the upper half moves along +x, so that two axial cracks form at the shear plane.

use super::single_shell::{LoadFrame, RunError, TestControl, TestSummary, run_test, single_tube_scene};
use crate::config::{ContactsConfig, EngineConfig, LinkConfig, Model};
use crate::engine::Engine;
use crate::engine::walls::{Wall, WallBand};
use crate::geometry::TubeGeometry;
use crate::math::DVec3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `[shear]` section.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ShearParams {
    /// Speed of the upper half-box, m/s.
    pub velocity: f64,
    /// Stop at this relative displacement of the halves, m.
    pub max_displacement: f64,
    /// Stop once the shell is in this many fragments (0: never).
    pub stop_fragments: usize,
    /// After primary breakage, stop when the force stays below this fraction of the peak...
    pub collapse_force_fraction: f64,
    /// ...over this much further displacement, m.
    pub collapse_window: f64,
    /// Series row every this many steps.
    pub output_every: usize,
}

impl Default for ShearParams {
    fn default() -> Self {
        Self {
            velocity: 0.01,
            max_displacement: 1.0e-3,
            stop_fragments: 2,
            collapse_force_fraction: 0.01,
            collapse_window: 1e-4,
            output_every: 100,
        }
    }
}

/// A shear run: the model and the `[shear]` section.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ShearConfig {
    /// `[tube]`.
    pub tube: TubeGeometry,
    /// `[links]`.
    pub links: LinkConfig,
    /// `[contact]`.
    pub contact: ContactsConfig,
    /// `[engine]`.
    pub engine: EngineConfig,
    /// `[shear]`.
    pub shear: ShearParams,
}

/// Walls 0-2 form the fixed lower half, 3-5 the moving upper half.
struct ShearBox {
    start_x: f64,
}

const MOVING: std::ops::Range<usize> = 3..6;
const FIXED: std::ops::Range<usize> = 0..3;

impl LoadFrame for ShearBox {
    fn displacement(&self, e: &Engine) -> f64 {
        e.walls()[MOVING.start].position.x - self.start_x
    }

    /// The x-force resisting the moving half, and the x-force pushing the fixed half.
    fn forces(&self, e: &Engine) -> (f64, f64) {
        let w = e.walls();
        let moving: f64 = w[MOVING].iter().map(|w| -w.force.x).sum();
        let fixed: f64 = w[FIXED].iter().map(|w| w.force.x).sum();
        (moving, fixed)
    }
}

/// Runs the shear test; writes DIR/shear.csv and DIR/summary.json when `out` is given.
pub fn run(cfg: &ShearConfig, out: Option<&Path>, progress: bool) -> Result<TestSummary, RunError> {
    let model = Model { tube: &cfg.tube, links: &cfg.links, contact: &cfg.contact, engine: &cfg.engine };
    model.tube.validate("tube.").map_err(RunError::Config)?;
    let (scene, lo, hi) = single_tube_scene(&model, 0.0)?;
    let p = &cfg.shear;
    let below = WallBand { axis: DVec3::Y, min: f64::NEG_INFINITY, max: 0.0 };
    let above = WallBand { axis: DVec3::Y, min: 0.0, max: f64::INFINITY };
    let v = DVec3::new(p.velocity, 0.0, 0.0);
    let walls = vec![
        Wall::fixed("lower_left", DVec3::new(lo.x, 0.0, 0.0), DVec3::X).with_band(below),
        Wall::fixed("lower_right", DVec3::new(hi.x, 0.0, 0.0), -DVec3::X).with_band(below),
        Wall::fixed("bottom", DVec3::new(0.0, lo.y, 0.0), DVec3::Y),
        Wall::fixed("upper_left", DVec3::new(lo.x, 0.0, 0.0), DVec3::X).with_band(above).with_velocity(v),
        Wall::fixed("upper_right", DVec3::new(hi.x, 0.0, 0.0), -DVec3::X).with_band(above).with_velocity(v),
        Wall::fixed("top", DVec3::new(0.0, hi.y, 0.0), -DVec3::Y).with_velocity(v),
    ];
    let control = TestControl {
        velocity: p.velocity,
        max_displacement: p.max_displacement,
        stop_fragments: p.stop_fragments,
        collapse_force_fraction: p.collapse_force_fraction,
        collapse_window: p.collapse_window,
        output_every: p.output_every,
    };
    let strength = model.nominal_strength().map_err(RunError::Config)?.tangential;
    run_test("shear", &model, scene, walls, &ShearBox { start_x: lo.x }, &control, strength, out, progress)
}
