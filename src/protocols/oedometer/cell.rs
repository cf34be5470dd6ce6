//! The oedometer cell: a sample with the config's laws between two plates in a cylinder.

use super::config::OedometerConfig;
use crate::analysis::inertial_number::TubeScale;
use crate::analysis::packing::TubeLayout;
use crate::engine::Engine;
use crate::engine::state::EngineState;
use crate::io::Sample;
use crate::math::DVec3;
use crate::model::walls::Wall;
use crate::protocols::RunError;
use crate::protocols::packing::scene_from_state;

/// Index of the bottom plate among the engine's walls in [`build_cell`] (the cylindrical cell wall is
/// the next one).
pub const BOTTOM: usize = 0;
/// Index of the top plate.
pub const TOP: usize = 2;

/// A sample in the oedometer cell, ready to be compressed.
pub struct CellSetup {
    /// The engine: the sample's tubes with the config's laws and the sample's state at t = 0, walls
    /// [`BOTTOM`], the cell wall and [`TOP`] (at rest, at the top of the sample).
    pub engine: Engine,
    /// Body-to-tube map and volumes.
    pub layout: TubeLayout,
    /// Cross-section of the cell, m^2.
    pub area: f64,
    /// The deposit's height (the initial height H0 unless a `seat` phase sets it), m.
    pub h0: f64,
    /// The void ratio at the deposit's height (e0 unless a `seat` phase sets it).
    pub e0: f64,
    /// Mass, diameter and density of one tube, for the inertial number.
    pub tube_scale: TubeScale,
}

/// Puts `sample` in the oedometer cell with the laws of `cfg` and checks the test against it.
pub fn build_cell(cfg: &OedometerConfig, sample: &Sample) -> Result<CellSetup, RunError> {
    let model = cfg.model(sample);
    let params = model.engine_params().map_err(RunError::Config)?;
    let mut strengths = model.strength_model().map_err(RunError::Config)?;
    let cell = sample.cell().map_err(RunError::Sample)?;
    sample.require_interface_state().map_err(RunError::Sample)?;
    let packing = scene_from_state(&sample.tube, sample.n_tubes, &sample.state, &mut strengths)?;
    let layout: TubeLayout = packing.layout;
    let mut scene = packing.scene;
    sample.apply_sector_mass(&mut scene);
    let tube_scale = TubeScale {
        mass: scene.bodies[..layout.sectors_per_tube()]
            .iter()
            .map(|b| b.mass)
            .sum(),
        diameter: sample.tube.outer_diameter,
        density: sample.tube.density,
    };
    let area = std::f64::consts::PI * cell.radius.powi(2);
    let h0 = cell.top - cell.bottom;
    let solid = layout.solid_per_tube * layout.n_tubes as f64;
    let e0 = cell.volume_to(cell.top) / solid - 1.0;
    cfg.validate(Some(e0)).map_err(RunError::Config)?;
    // The floor is wall BOTTOM: the scene has no wall before it.
    scene
        .walls
        .extend(Wall::cell_floor_and_side(cell.radius, cell.bottom));
    scene
        .walls
        .push(Wall::plane("top", DVec3::Z * cell.top, -DVec3::Z));
    let mut engine = Engine::new(scene, params)?;
    // The sample's own state (contact and link springs, velocities, resultants): the packing starts in
    // the equilibrium the deposit left it in. The test's clock and step count start at zero.
    let start = EngineState {
        time: 0.0,
        steps: 0,
        ..sample.state.clone()
    };
    engine.restore(&start)?;
    Ok(CellSetup {
        engine,
        layout,
        area,
        h0,
        e0,
        tube_scale,
    })
}
