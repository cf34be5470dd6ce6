//! In-plane shear of one shell caged in a two-part box: the paper's mode-II calibration.
//!
//! The ring lies in the xy-plane (tube axis z) with interfaces at 0 and 180 degrees, on the shear plane
//! y = 0. Each half of the box grips its half-ring: the sectors above the plane move with the upper half
//! at constant velocity along +x, those below stay with the fixed lower half, and neither half rotates.
//! Only the two interfaces on the shear plane deform, so two axial cracks form there in mode II.
//!
//! Why grips and not walls: walls that only touch the ring (flat plates at the sides, or a split
//! cylindrical cavity) were tried first. They push the two half-rings at opposite ends of a diameter, so
//! the ring ovalises in diametral compression and fails in mode I (or, with a high f_I*, keeps
//! deforming past 1200 N without shearing); a cage that fits the shell has to hold it.

use super::RunError;
use super::single_shell::{
    LoadFrame, TestControl, TestSummary, require_even_sectors, run_test, single_tube_scene,
    validate_test,
};
use crate::config::{ContactsConfig, EngineConfig, LinkConfig, Model};
use crate::engine::Engine;
use crate::geometry::TubeGeometry;
use crate::math::DVec3;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `[shear]` section: the test's stopping and output settings, with `velocity` the speed of the upper
/// half-box and the displacements those of the halves relative to each other.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
#[serde(transparent)]
pub struct ShearParams(pub TestControl);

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

/// The two grips: sectors held by the moving upper half and by the fixed lower half.
struct ShearBox {
    upper: Vec<usize>,
    lower: Vec<usize>,
    velocity: f64,
}

impl LoadFrame for ShearBox {
    fn displacement(&self, e: &Engine) -> f64 {
        self.velocity * e.time()
    }

    /// The x-force resisting the moving half, and the x-force pushing the fixed half: the resultants of
    /// the interactions across the shear plane on each grip.
    fn forces(&self, e: &Engine) -> (f64, f64) {
        let f = &e.bodies().force;
        (
            -self.upper.iter().map(|&i| f[i].x).sum::<f64>(),
            self.lower.iter().map(|&i| f[i].x).sum::<f64>(),
        )
    }
}

impl ShearConfig {
    /// The stopping and output settings of `[shear]`.
    pub fn control(&self) -> TestControl {
        self.shear.0.clone()
    }

    /// Checks every value before any work: the model's laws and strengths, and `[shear]`.
    pub fn validate(&self) -> Result<(), String> {
        validate_test(&self.model(), &self.control(), "shear")
    }

    /// The model part of the config (everything but the `[shear]` section).
    pub fn model(&self) -> Model<'_> {
        Model::new(&self.tube, &self.links, &self.contact, &self.engine)
    }
}

/// Runs the shear test; writes DIR/shear.csv and DIR/summary.json when `out` is given.
pub fn run(cfg: &ShearConfig, out: Option<&Path>, progress: bool) -> Result<TestSummary, RunError> {
    let model = cfg.model();
    let params = model.engine_params().map_err(RunError::Config)?;
    require_even_sectors(
        cfg.tube.n_circ,
        "the shear test needs an interface at 0 and at 180 degrees",
    )?;
    let (scene, _, _) = single_tube_scene(&model, 0.0)?;
    let control = cfg.control();
    let (upper, lower): (Vec<usize>, Vec<usize>) =
        (0..scene.bodies.len()).partition(|&i| scene.bodies[i].position.y > 0.0);
    let mut grips = Vec::new();
    grips.extend(
        upper
            .iter()
            .map(|&i| (i, DVec3::new(control.velocity, 0.0, 0.0))),
    );
    grips.extend(lower.iter().map(|&i| (i, DVec3::ZERO)));
    let strength = model
        .nominal_strength()
        .map_err(RunError::Config)?
        .tangential;
    let frame = ShearBox {
        upper,
        lower,
        velocity: control.velocity,
    };
    run_test(
        "shear",
        params,
        scene,
        Vec::new(),
        &grips,
        None,
        &frame,
        &control,
        strength,
        out,
        progress,
    )
}
