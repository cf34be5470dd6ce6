//! Velocity-Verlet time integration: translation, and rigid rotation with non-spherical inertia.
//!
//! Rotation uses the angular momentum as the integrated variable and the symplectic splitting of
//! Dullweber, Leimkuhler and McLachlan (1997): the free-body flow over one step is composed of exact
//! rotations about the principal axes x(h/2) y(h/2) z(h) y(h/2) x(h/2). It conserves |L| to round-off
//! and the kinetic energy to O((omega h)^2) without drift, which a plain quaternion Euler update does not.

use super::bodies::BodyStore;
use crate::math::{DQuat, DVec3};
use rayon::prelude::*;

/// Bodies below this count are integrated sequentially (thread start-up would dominate).
const PARALLEL_MIN: usize = 2048;

/// Per-body items zipped for the half kick: ((velocity, angular momentum), driven), ((force, torque), mass).
type KickItem<'a> = (
    ((&'a mut DVec3, &'a mut DVec3), &'a bool),
    ((&'a DVec3, &'a DVec3), &'a f64),
);
/// Per-body items zipped for the drift: ((position, orientation), angular velocity), ((velocity, L), inertia).
type DriftItem<'a> = (
    ((&'a mut DVec3, &'a mut DQuat), &'a mut DVec3),
    ((&'a DVec3, &'a DVec3), &'a DVec3),
);

/// Half kick: v += F/m dt/2, L += T dt/2 (driven bodies keep their imposed motion).
pub fn half_kick(b: &mut BodyStore, dt: f64) {
    let h = 0.5 * dt;
    let kick = |(((v, l), d), ((f, t), m)): KickItem| {
        if !*d {
            *v += *f * (h / *m);
            *l += *t * h;
        }
    };
    if b.len() < PARALLEL_MIN {
        b.velocity
            .iter_mut()
            .zip(b.angular_momentum.iter_mut())
            .zip(b.driven.iter())
            .zip(b.force.iter().zip(b.torque.iter()).zip(b.mass.iter()))
            .for_each(kick);
    } else {
        b.velocity
            .par_iter_mut()
            .zip(b.angular_momentum.par_iter_mut())
            .zip(b.driven.par_iter())
            .zip(
                b.force
                    .par_iter()
                    .zip(b.torque.par_iter())
                    .zip(b.mass.par_iter()),
            )
            .for_each(kick);
    }
}

/// Drift: x += v dt, and the exact-splitting free rotation over dt; refreshes the angular velocity.
pub fn drift(b: &mut BodyStore, dt: f64) {
    let step = |(((x, q), w), ((v, l), inertia)): DriftItem| {
        *x += *v * dt;
        *q = free_rotation(*q, *l, *inertia, dt);
        *w = angular_velocity(*q, *l, *inertia);
    };
    if b.len() < PARALLEL_MIN {
        b.position
            .iter_mut()
            .zip(b.orientation.iter_mut())
            .zip(b.angular_velocity.iter_mut())
            .zip(
                b.velocity
                    .iter()
                    .zip(b.angular_momentum.iter())
                    .zip(b.principal_inertia.iter()),
            )
            .for_each(step);
    } else {
        b.position
            .par_iter_mut()
            .zip(b.orientation.par_iter_mut())
            .zip(b.angular_velocity.par_iter_mut())
            .zip(
                b.velocity
                    .par_iter()
                    .zip(b.angular_momentum.par_iter())
                    .zip(b.principal_inertia.par_iter()),
            )
            .for_each(step);
    }
}

/// Refreshes the angular velocity of every body from its angular momentum (after the final half kick).
pub fn refresh_angular_velocity(b: &mut BodyStore) {
    for i in 0..b.len() {
        b.angular_velocity[i] = angular_velocity(
            b.orientation[i],
            b.angular_momentum[i],
            b.principal_inertia[i],
        );
    }
}

/// World angular velocity omega = R I^-1 R^T L.
#[inline]
pub fn angular_velocity(q: DQuat, l_world: DVec3, inertia: DVec3) -> DVec3 {
    q * ((q.inverse() * l_world) / inertia)
}

/// Orientation after a torque-free step of length h with world angular momentum `l_world`.
#[inline]
pub fn free_rotation(q: DQuat, l_world: DVec3, inertia: DVec3, h: f64) -> DQuat {
    let mut q = q;
    let mut lb = q.inverse() * l_world;
    for (axis, tau) in [(0usize, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)] {
        let angle = h * tau * lb[axis] / inertia[axis];
        let rot = match axis {
            0 => DQuat::from_rotation_x(angle),
            1 => DQuat::from_rotation_y(angle),
            _ => DQuat::from_rotation_z(angle),
        };
        q *= rot;
        lb = rot.inverse() * lb;
    }
    q.normalize()
}
