//! A snapshot of everything that evolves in an engine, for samples, checkpoints and exact resumes.
//!
//! What the scene defines (shapes, masses, link topology and strengths, laws) is not part of the state:
//! the same scene rebuilt from its config plus an [`EngineState`] gives back the same engine. A state
//! taken from a running engine carries its neighbour list (pairs and the reference poses they were built
//! from) and its feature pairs in their order, so that the restored engine rebuilds its lists when and
//! as the original does: a run split at any step and resumed takes bit-identical steps, and taking a
//! snapshot changes nothing. A state without lists (a sample, meant for a scene with other walls)
//! schedules a rebuild at the next step.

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
    /// The neighbour list as it stands; None in a sample (its walls are not the scene's), which makes
    /// the restored engine rebuild its lists at the next step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub neighbours: Option<NeighbourState>,
}

/// How far from 1 the norm of a stored orientation may be.
pub const UNIT_QUATERNION_TOLERANCE: f64 = 1e-9;

/// The fastest body a restored state may hold, m/s: a hundred times the fastest plate a test takes
/// (loose fragments of the main job's last states fly at a few m/s).
pub const MAX_BODY_SPEED: f64 = 1e3;

impl EngineState {
    /// Checks what a file could have spoiled: every number finite, every orientation a unit quaternion
    /// (within [`UNIT_QUATERNION_TOLERANCE`]), every index within the state's bodies and walls. The
    /// error names the first bad record.
    pub fn check(&self) -> Result<(), String> {
        if !(self.time.is_finite() && self.time >= 0.0) {
            return Err(format!("time = {} must be a finite time >= 0", self.time));
        }
        for (i, b) in self.bodies.iter().enumerate() {
            let q = b.orientation;
            if !q.is_finite() || (q.length() - 1.0).abs() > UNIT_QUATERNION_TOLERANCE {
                return Err(format!(
                    "sector {i}: orientation {:?} is not a unit quaternion (|q| - 1 beyond {UNIT_QUATERNION_TOLERANCE:e})",
                    q.to_array()
                ));
            }
            let vectors = [
                ("position", b.position),
                ("velocity", b.velocity),
                ("angular_momentum", b.angular_momentum),
                ("force", b.force),
                ("torque", b.torque),
            ];
            if let Some((name, v)) = vectors.iter().find(|(_, v)| !v.is_finite()) {
                return Err(format!(
                    "sector {i}: {name} {:?} is not finite",
                    v.to_array()
                ));
            }
        }
        if let Some(i) = self
            .bodies
            .iter()
            .position(|b| b.velocity.length() > MAX_BODY_SPEED)
        {
            return Err(format!(
                "sector {i}: velocity {:?} m/s is faster than {MAX_BODY_SPEED} m/s, which no quasi-static test reaches",
                self.bodies[i].velocity.to_array()
            ));
        }
        // An interface breaks during a run: between time 0 and the state's time.
        if let Some(k) = self
            .broken_at
            .iter()
            .position(|t| t.is_some_and(|t| !(t >= 0.0 && t <= self.time)))
        {
            return Err(format!(
                "interface {k}: broken_at = {} s lies outside 0 to the state's time {} s",
                crate::math::shown(self.broken_at[k].unwrap_or_default()),
                crate::math::shown(self.time)
            ));
        }
        if let Some(k) = self.links.iter().position(|l| {
            !(l.tangential.is_finite()
                && l.normal_force.is_finite()
                && l.force.is_finite()
                && l.point.is_finite()
                && !l.yield_value.is_nan())
        }) {
            return Err(format!(
                "link {k}: a force, point or yield value is not finite"
            ));
        }
        let n = self.bodies.len() as u32;
        if let Some(k) = self.contacts.iter().position(|c| {
            !(c.a < n
                && c.b < n
                && c.a != c.b
                && c.overlap.is_finite()
                && c.tangential.is_finite()
                && c.force.is_finite()
                && c.point.is_finite()
                && c.viscosity.is_finite()
                && !c.gap.is_nan())
        }) {
            return Err(format!(
                "contact {k}: a body index out of range (of {n} sectors) or a number not finite"
            ));
        }
        if let Some(k) = self.walls.iter().position(|w| {
            !(w.position.is_finite() && w.velocity.is_finite() && w.force.is_finite())
        }) {
            return Err(format!(
                "wall {k}: a position, velocity or force is not finite"
            ));
        }
        let walls = self.walls.len() as u32;
        if let Some(k) = self.wall_contacts.iter().position(|c| {
            !(c.body < n
                && c.wall < walls
                && c.overlap.is_finite()
                && c.tangential.is_finite()
                && c.force.is_finite())
        }) {
            return Err(format!(
                "wall contact {k}: a wall or body index out of range or a number not finite"
            ));
        }
        Ok(())
    }

    /// The state without what belongs to the scene's walls (walls, wall feature pairs and the neighbour
    /// list built against them): a sample's state, for a scene with other walls.
    pub fn without_walls(mut self) -> Self {
        self.walls.clear();
        self.wall_contacts.clear();
        self.neighbours = None;
        self
    }
}

/// A neighbour list and the reference state it was built from (see [`crate::engine::neighbours::NeighbourList`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NeighbourState {
    /// The body-pair list that earlier versions kept (and wrote here): read and ignored, since the
    /// sub-contact blocks say which body pairs are listed.
    #[serde(default, rename = "pairs", skip_serializing)]
    pub earlier_pairs: serde::de::IgnoredAny,
    /// Body positions at the build, m.
    pub reference_position: Vec<DVec3>,
    /// Body orientations at the build.
    pub reference_orientation: Vec<DQuat>,
    /// Wall positions at the build, m.
    pub reference_wall_position: Vec<DVec3>,
}
