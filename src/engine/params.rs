//! Engine parameters, in one documented struct.

use crate::math::DVec3;
use crate::model::contact_law::ContactLaw;
use crate::model::link_law::LinkLaw;

/// Fraction of the critical step used by the automatic time step unless told otherwise. At this value
/// a collision of two sectors spans about 20 steps and an undamped one keeps its energy to 1e-3.
pub const DEFAULT_DT_SAFETY: f64 = 0.35;

/// How the time step is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeStep {
    /// `safety` times the critical step estimate.
    Auto {
        /// Fraction of the critical step, in (0, 1].
        safety: f64,
    },
    /// A fixed step, s; an error if above the critical estimate.
    Fixed(f64),
}

/// Everything the engine needs besides the scene. SI units. Its defaults live with the config's, in
/// one place: [`crate::config::default_engine_params`].
#[derive(Clone, Debug, PartialEq)]
pub struct EngineParams {
    /// Time step choice.
    pub time_step: TimeStep,
    /// Verlet skin, m: neighbour pairs and feature pairs are kept within this distance, and lists are
    /// rebuilt when accumulated motion could close it.
    pub skin: f64,
    /// Cundall non-local damping coefficient alpha in [0, 1): F <- F (1 - alpha sign(F . v)), same for the
    /// torque with the angular velocity.
    pub cundall_damping: f64,
    /// Gravity, m/s^2.
    pub gravity: DVec3,
    /// Law between unglued sectors.
    pub sector_contact: ContactLaw,
    /// Law between sectors and walls.
    pub wall_contact: ContactLaw,
    /// Law of the cohesive links.
    pub link_law: LinkLaw,
}

/// Sub-springs that may act at one vertex at once, for the critical step. Two flat faces pressed together
/// (the faces of a broken interface, or two tubes' flat faces) meet corner to corner through a
/// vertex-vertex pair and a vertex-face pair each way, three springs at one point, and the vertex may
/// touch a third body. With one spring per vertex, a packing whose interfaces are all broken was
/// measured to blow up within 15 steps at the automatic step (damping ratio 0.95, explicit dashpots).
pub const SUBSPRINGS_PER_VERTEX: f64 = 4.0;

impl EngineParams {
    /// Stiffness one vertex may carry at once, N/m: [`SUBSPRINGS_PER_VERTEX`] springs of the stiffest
    /// link or contact law. Sets the critical step.
    pub fn max_vertex_stiffness(&self) -> f64 {
        let link = self.link_law.k_normal.max(self.link_law.k_tangential);
        let contact = [self.sector_contact, self.wall_contact]
            .iter()
            .map(|c| c.kn.max(c.kt))
            .fold(0.0, f64::max);
        SUBSPRINGS_PER_VERTEX * link.max(contact)
    }
}
