//! Rigid-body state as structure-of-arrays.

use crate::math::{DQuat, DVec3};

/// State of all rigid bodies (sectors). Index i of every vector refers to body i. SI units; vectors in
/// the world frame unless named otherwise.
#[derive(Clone, Debug, Default)]
pub struct BodyStore {
    /// Centre of mass, m.
    pub position: Vec<DVec3>,
    /// Rotation from the body's principal frame to the world frame.
    pub orientation: Vec<DQuat>,
    /// Velocity of the centre of mass, m/s.
    pub velocity: Vec<DVec3>,
    /// Angular momentum about the centre of mass, world frame, kg m^2/s (the integrated variable).
    pub angular_momentum: Vec<DVec3>,
    /// Angular velocity, world frame, rad/s (derived from the angular momentum and orientation).
    pub angular_velocity: Vec<DVec3>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// Principal moments of inertia, kg m^2.
    pub principal_inertia: Vec<DVec3>,
    /// Index of the body's shape in the engine's shape table.
    pub shape: Vec<u32>,
    /// Cluster (tube) the body belongs to.
    pub cluster: Vec<u32>,
    /// Whether the body moves at an imposed velocity without rotating (a grip), instead of under its forces.
    pub driven: Vec<bool>,
    /// Resultant force of the current step, N.
    pub force: Vec<DVec3>,
    /// Resultant torque about the centre of mass, N m.
    pub torque: Vec<DVec3>,
}

impl BodyStore {
    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are no bodies.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends a body at rest.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        position: DVec3,
        orientation: DQuat,
        velocity: DVec3,
        angular_velocity: DVec3,
        mass: f64,
        principal_inertia: DVec3,
        shape: u32,
        cluster: u32,
    ) {
        let l_body = principal_inertia * (orientation.inverse() * angular_velocity);
        self.position.push(position);
        self.orientation.push(orientation);
        self.velocity.push(velocity);
        self.angular_momentum.push(orientation * l_body);
        self.angular_velocity.push(angular_velocity);
        self.mass.push(mass);
        self.principal_inertia.push(principal_inertia);
        self.shape.push(shape);
        self.cluster.push(cluster);
        self.driven.push(false);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
    }

    /// Translational plus rotational kinetic energy of body i, J.
    pub fn kinetic_energy_of(&self, i: usize) -> f64 {
        0.5 * self.mass[i] * self.velocity[i].length_squared()
            + 0.5 * self.angular_velocity[i].dot(self.angular_momentum[i])
    }

    /// Total kinetic energy, J (summed in index order).
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len()).map(|i| self.kinetic_energy_of(i)).sum()
    }

    /// Total linear momentum, kg m/s.
    pub fn linear_momentum(&self) -> DVec3 {
        (0..self.len())
            .map(|i| self.velocity[i] * self.mass[i])
            .sum()
    }

    /// Total angular momentum about the origin, kg m^2/s.
    pub fn angular_momentum_about_origin(&self) -> DVec3 {
        (0..self.len())
            .map(|i| {
                self.angular_momentum[i] + self.position[i].cross(self.velocity[i] * self.mass[i])
            })
            .sum()
    }
}
