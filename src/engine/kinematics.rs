//! Read-only view of the body state that every interaction kernel uses.

use super::bodies::BodyStore;
use crate::geometry::SpheroPolyhedron;
use crate::math::{DQuat, DVec3};

/// Positions, velocities and world-frame vertices of all bodies, borrowed for one force evaluation.
#[derive(Clone, Copy)]
pub struct Kinematics<'a> {
    /// Centres of mass.
    pub position: &'a [DVec3],
    /// Orientations (body to world).
    pub orientation: &'a [DQuat],
    /// Velocities.
    pub velocity: &'a [DVec3],
    /// Angular velocities (world).
    pub angular_velocity: &'a [DVec3],
    /// Shape index of each body.
    pub shape: &'a [u32],
    /// Shapes in their body frames.
    pub shapes: &'a [SpheroPolyhedron],
    /// First entry of each body in `world_vertices`.
    pub vertex_start: &'a [u32],
    /// Core vertices of all bodies in the world frame, refreshed once per step.
    pub world_vertices: &'a [DVec3],
}

impl<'a> Kinematics<'a> {
    /// Borrows the engine's state.
    pub fn of(
        bodies: &'a BodyStore,
        shapes: &'a [SpheroPolyhedron],
        vertex_start: &'a [u32],
        world_vertices: &'a [DVec3],
    ) -> Self {
        Self {
            position: &bodies.position,
            orientation: &bodies.orientation,
            velocity: &bodies.velocity,
            angular_velocity: &bodies.angular_velocity,
            shape: &bodies.shape,
            shapes,
            vertex_start,
            world_vertices,
        }
    }

    /// World position of vertex `v` of body `b`.
    #[inline]
    pub fn vertex(&self, b: u32, v: u16) -> DVec3 {
        self.world_vertices[self.vertex_start[b as usize] as usize + v as usize]
    }

    /// Shape of body `b`.
    #[inline]
    pub fn shape_of(&self, b: u32) -> &SpheroPolyhedron {
        &self.shapes[self.shape[b as usize] as usize]
    }

    /// Velocity of the material point of body `b` at world point `p`.
    #[inline]
    pub fn point_velocity(&self, b: u32, p: DVec3) -> DVec3 {
        let i = b as usize;
        self.velocity[i] + self.angular_velocity[i].cross(p - self.position[i])
    }
}
