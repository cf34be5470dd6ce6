//! Scenes of many tubes, shared by the deposit and the oedometer.

use super::RunError;
use crate::analysis::packing::TubeLayout;
use crate::engine::state::EngineState;
use crate::geometry::TubeGeometry;
use crate::math::{DQuat, DVec3};
use crate::scene::{Scene, StrengthModel};

/// A scene of tubes and the layout that maps its bodies to tubes.
pub struct PackingScene {
    /// Bodies, interfaces (walls still to add).
    pub scene: Scene,
    /// Body-to-tube map and volumes.
    pub layout: TubeLayout,
}

/// Builds `poses.len()` tubes, tube t placed by (rotation, translation) from its own frame, with link
/// strengths from `strengths` (drawn in tube order, so a seed gives the same strengths every time).
pub fn tube_scene(
    geom: &TubeGeometry,
    poses: &[(DQuat, DVec3)],
    strengths: &mut StrengthModel,
) -> Result<PackingScene, RunError> {
    let sector = geom.sector_body()?;
    let mut scene = Scene::default();
    let shape = scene.add_shape(sector.shape.clone());
    for &(rotation, translation) in poses {
        scene.add_tube(geom, &sector, shape, rotation, translation, 0.0, strengths)?;
    }
    let solid_per_tube = sector.mass.volume * (geom.n_circ * geom.n_axial) as f64;
    let layout = TubeLayout::new(geom, poses.len(), solid_per_tube, sector.body_to_reference);
    Ok(PackingScene { scene, layout })
}

/// Builds the tubes of a sample's state: the scene is made at the state's sector poses, so that the
/// engine built from it finds the right neighbours before [`crate::engine::Engine::restore`].
pub fn scene_from_state(
    geom: &TubeGeometry,
    n_tubes: usize,
    state: &EngineState,
    strengths: &mut StrengthModel,
) -> Result<PackingScene, RunError> {
    let mut p = tube_scene(
        geom,
        &vec![(DQuat::IDENTITY, DVec3::ZERO); n_tubes],
        strengths,
    )?;
    if p.scene.bodies.len() != state.bodies.len() {
        return Err(RunError::Sample(format!(
            "state has {} sectors, {n_tubes} tubes have {}",
            state.bodies.len(),
            p.scene.bodies.len()
        )));
    }
    for (b, s) in p.scene.bodies.iter_mut().zip(&state.bodies) {
        b.position = s.position;
        b.orientation = s.orientation;
        b.velocity = s.velocity;
    }
    Ok(p)
}

/// The scene of a sample: its tubes at the state's poses, its own sector mass properties and walls.
pub fn sample_scene(
    sample: &crate::io::Sample,
    strengths: &mut StrengthModel,
) -> Result<PackingScene, RunError> {
    let mut p = scene_from_state(&sample.tube, sample.n_tubes, &sample.state, strengths)?;
    sample.apply_sector_mass(&mut p.scene);
    p.scene.walls = sample.walls.iter().map(|w| w.wall()).collect();
    Ok(p)
}
