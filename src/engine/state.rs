//! A snapshot of everything that evolves in an engine, for samples, checkpoints and exact resumes.
//!
//! What the scene defines (shapes, masses, link topology and strengths, laws) is not part of the state:
//! the same scene rebuilt from its config plus an [`EngineState`] gives back the same engine. Restoring
//! schedules a neighbour-list rebuild for the next step; a run that writes a checkpoint schedules one at
//! the same point (see [`crate::engine::Engine::request_neighbour_rebuild`]), so that a resumed run and an
//! uninterrupted one take bit-identical steps.

use super::contacts::SubContact;
use super::wall_contacts::WallContact;
use crate::math::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

/// Evolving state of one body.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BodyState {
    /// Centre of mass, m.
    pub position: DVec3,
    /// Rotation from the principal frame to the world frame.
    pub orientation: DQuat,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Angular momentum about the centre of mass, world frame, kg m^2/s.
    pub angular_momentum: DVec3,
    /// Resultant force of the last step (after damping), N: the next half kick uses it.
    pub force: DVec3,
    /// Resultant torque of the last step, N m.
    pub torque: DVec3,
}

/// Evolving state of one link of a holding interface (in the engine's link order).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkState {
    /// Accumulated tangential force f_II, N.
    pub tangential: DVec3,
    /// Normal force of the last evaluation, N.
    pub normal_force: f64,
    /// Total force on b of the last evaluation, N.
    pub force: DVec3,
    /// Point of application of the last evaluation, m.
    pub point: DVec3,
    /// Yield function of the last evaluation.
    pub yield_value: f64,
}

/// Evolving state of one wall.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallState {
    /// Reference point, m.
    pub position: DVec3,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Contact force received in the last step, N.
    pub force: DVec3,
}

/// Everything that evolves in an engine.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EngineState {
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Bodies, in engine order.
    pub bodies: Vec<BodyState>,
    /// Per interface: the time it broke, s, or None while it holds.
    pub broken_at: Vec<Option<f64>>,
    /// Links of the holding interfaces, in engine order.
    pub links: Vec<LinkState>,
    /// Sector-sector feature pairs with their history.
    pub contacts: Vec<SubContact>,
    /// Walls; empty when the state is meant for a scene with other walls (a sample).
    pub walls: Vec<WallState>,
    /// Wall feature pairs; empty together with `walls`.
    pub wall_contacts: Vec<WallContact>,
}
