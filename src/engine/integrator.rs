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

/// Per-body items zipped for the closing half kick: ((velocity, L), (omega, driven)), ((force, torque),
/// (mass, (orientation, inertia))).
type ClosingItem<'a> = (
    ((&'a mut DVec3, &'a mut DVec3), (&'a mut DVec3, &'a bool)),
    ((&'a DVec3, &'a DVec3), (&'a f64, (&'a DQuat, &'a DVec3))),
);

/// The step's second half kick fused with the refresh of the angular velocity (one pass over bodies).
pub fn closing_half_kick(b: &mut BodyStore, dt: f64) {
    let h = 0.5 * dt;
    let kick = |(((v, l), (w, d)), ((f, t), (m, (q, inertia)))): ClosingItem| {
        if !*d {
            *v += *f * (h / *m);
            *l += *t * h;
        }
        *w = angular_velocity(*q, *l, *inertia);
    };
    if b.len() < PARALLEL_MIN {
        b.velocity
            .iter_mut()
            .zip(b.angular_momentum.iter_mut())
            .zip(b.angular_velocity.iter_mut().zip(b.driven.iter()))
            .zip(
                b.force.iter().zip(b.torque.iter()).zip(
                    b.mass
                        .iter()
                        .zip(b.orientation.iter().zip(b.principal_inertia.iter())),
                ),
            )
            .for_each(kick);
    } else {
        b.velocity
            .par_iter_mut()
            .zip(b.angular_momentum.par_iter_mut())
            .zip(b.angular_velocity.par_iter_mut().zip(b.driven.par_iter()))
            .zip(
                b.force.par_iter().zip(b.torque.par_iter()).zip(
                    b.mass
                        .par_iter()
                        .zip(b.orientation.par_iter().zip(b.principal_inertia.par_iter())),
                ),
            )
            .with_min_len(512)
            .for_each(kick);
    }
}

/// Drift: x += v dt, and the exact-splitting free rotation over dt; refreshes the angular velocity.
pub fn drift(b: &mut BodyStore, dt: f64) {
    let BodyStore {
        position,
        orientation,
        angular_velocity,
        velocity,
        angular_momentum,
        principal_inertia,
        ..
    } = b;
    if position.len() < PARALLEL_MIN {
        drift_range(
            position,
            orientation,
            angular_velocity,
            velocity,
            angular_momentum,
            principal_inertia,
            dt,
        );
    } else {
        const CHUNK: usize = 512;
        position
            .par_chunks_mut(CHUNK)
            .zip(orientation.par_chunks_mut(CHUNK))
            .zip(angular_velocity.par_chunks_mut(CHUNK))
            .zip(
                velocity
                    .par_chunks(CHUNK)
                    .zip(angular_momentum.par_chunks(CHUNK))
                    .zip(principal_inertia.par_chunks(CHUNK)),
            )
            .for_each(|(((x, q), w), ((v, l), inertia))| drift_range(x, q, w, v, l, inertia, dt));
    }
}

/// Bodies rotated side by side in the drift. The five sub-steps of one body are a chain of dependent
/// operations (each angle needs the momentum the previous sub-step turned), so one body at a time leaves
/// the core waiting on latency; independent chains interleave. Each body's arithmetic is the same.
const LANES: usize = 4;

/// [`drift`] of a range of bodies (positions, orientations and angular velocities written; velocities,
/// angular momenta and principal inertias read), `LANES` at a time, then the rest one by one.
fn drift_range(
    position: &mut [DVec3],
    orientation: &mut [DQuat],
    angular_velocity: &mut [DVec3],
    v: &[DVec3],
    l: &[DVec3],
    inertia: &[DVec3],
    dt: f64,
) {
    for (x, v) in position.iter_mut().zip(v) {
        *x += *v * dt;
    }
    let full = orientation.len() - orientation.len() % LANES;
    for s in (0..full).step_by(LANES) {
        let (q, lb) = free_rotation_lanes::<LANES>(
            std::array::from_fn(|j| orientation[s + j]),
            std::array::from_fn(|j| l[s + j]),
            std::array::from_fn(|j| inertia[s + j]),
            dt,
        );
        for j in 0..LANES {
            orientation[s + j] = q[j];
            angular_velocity[s + j] = q[j] * (lb[j] / inertia[s + j]);
        }
    }
    for i in full..orientation.len() {
        let (q, lb) = free_rotation_with_body_momentum(orientation[i], l[i], inertia[i], dt);
        orientation[i] = q;
        angular_velocity[i] = q * (lb / inertia[i]);
    }
}

/// Refreshes the angular velocity of every body from its angular momentum (after the final half kick).
pub fn refresh_angular_velocity(b: &mut BodyStore) {
    let refresh = |((w, q), (l, inertia)): ((&mut DVec3, &DQuat), (&DVec3, &DVec3))| {
        *w = angular_velocity(*q, *l, *inertia);
    };
    if b.len() < PARALLEL_MIN {
        b.angular_velocity
            .iter_mut()
            .zip(b.orientation.iter())
            .zip(b.angular_momentum.iter().zip(b.principal_inertia.iter()))
            .for_each(refresh);
    } else {
        b.angular_velocity
            .par_iter_mut()
            .zip(b.orientation.par_iter())
            .zip(
                b.angular_momentum
                    .par_iter()
                    .zip(b.principal_inertia.par_iter()),
            )
            .with_min_len(512)
            .for_each(refresh);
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
    free_rotation_with_body_momentum(q, l_world, inertia, h).0
}

/// [`free_rotation`], also returning the angular momentum in the new body frame. Each sub-step turns
/// about one principal axis k by angle a: the quaternion is multiplied by (cos a/2, sin a/2 e_k) and the
/// body-frame momentum turned by -a about e_k, written out per axis (a full quaternion product and
/// rotation cost three times as much, and this is most of the integration's time).
#[inline]
pub fn free_rotation_with_body_momentum(
    q: DQuat,
    l_world: DVec3,
    inertia: DVec3,
    h: f64,
) -> (DQuat, DVec3) {
    let ([q], [lb]) = free_rotation_lanes([q], [l_world], [inertia], h);
    (q, lb)
}

/// [`free_rotation_with_body_momentum`] of `N` bodies, interleaved sub-step by sub-step (see [`LANES`]).
#[inline(always)]
fn free_rotation_lanes<const N: usize>(
    q: [DQuat; N],
    l_world: [DVec3; N],
    inertia: [DVec3; N],
    h: f64,
) -> ([DQuat; N], [DVec3; N]) {
    let mut w: [f64; N] = std::array::from_fn(|j| q[j].w);
    let mut v: [DVec3; N] = std::array::from_fn(|j| DVec3::new(q[j].x, q[j].y, q[j].z));
    let mut lb: [DVec3; N] = std::array::from_fn(|j| q[j].inverse() * l_world[j]);
    // Divisions off the chain of dependent sub-steps.
    let rate: [DVec3; N] = std::array::from_fn(|j| DVec3::splat(h) / inertia[j]);
    for (k, tau) in [(0usize, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)] {
        let e = DVec3::AXES[k];
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        for n in 0..N {
            let angle = tau * rate[n][k] * lb[n][k];
            let (s, c) = sin_cos(0.5 * angle);
            let w_next = w[n] * c - s * v[n][k];
            v[n] = e * (w[n] * s) + v[n] * c + v[n].cross(e) * s;
            w[n] = w_next;
            // Turn lb by -angle about e_k: sin(angle) = 2 s c, cos(angle) = 1 - 2 s^2.
            let (sin_a, cos_a) = (2.0 * s * c, 1.0 - 2.0 * s * s);
            let (li, lj) = (lb[n][i], lb[n][j]);
            lb[n][i] = cos_a * li + sin_a * lj;
            lb[n][j] = -sin_a * li + cos_a * lj;
        }
    }
    (
        std::array::from_fn(|n| DQuat::from_xyzw(v[n].x, v[n].y, v[n].z, w[n]).normalize()),
        lb,
    )
}

/// sin and cos of x. Below |x| = 1e-3 (every sub-step of a DEM body: omega dt is about 1e-6) a short
/// Taylor series, exact to round-off there (the first omitted terms are x^7/5040 and x^6/720, below
/// 1e-16 of the result); libm above.
#[inline]
fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() < 1e-3 {
        let x2 = x * x;
        (
            x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0)),
            1.0 - x2 / 2.0 * (1.0 - x2 / 12.0),
        )
    } else {
        x.sin_cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_angle_sin_cos_matches_libm_to_round_off() {
        for k in 0..2000 {
            let x = (k as f64 - 1000.0) * 1e-6 + 1e-9;
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() <= 2.0 * f64::EPSILON * x.abs(),
                "sin {x}"
            );
            assert!((c - x.cos()).abs() <= 2.0 * f64::EPSILON, "cos {x}");
        }
    }

    /// Bodies rotated side by side (and the tail of a range, one by one) get the same bits as each alone,
    /// for small angles (the series) and large ones (libm).
    #[test]
    fn interleaved_drift_equals_one_body_at_a_time() {
        let n = 2 * LANES + 3;
        let dt = 1e-6;
        let body = |i: usize| {
            let f = i as f64;
            let q = DQuat::from_euler(glam::EulerRot::XYZ, 0.3 * f, -1.1 + 0.2 * f, 2.0 - f);
            // Every third body spins fast enough for its sub-step angles to leave the series.
            let spin = if i.is_multiple_of(3) { 1e4 } else { 1.0 };
            let l = DVec3::new(1e-8, -3e-8 * f, 2e-8) * spin;
            (q, l, DVec3::new(2e-9, 5e-9 + 1e-10 * f, 7e-9))
        };
        let (q0, l, inertia): (Vec<_>, Vec<_>, Vec<_>) = (0..n).map(body).fold(
            (Vec::new(), Vec::new(), Vec::new()),
            |(mut q, mut l, mut i), (a, b, c)| {
                q.push(a);
                l.push(b);
                i.push(c);
                (q, l, i)
            },
        );
        let v: Vec<DVec3> = (0..n).map(|i| DVec3::new(i as f64, 1.0, -2.0)).collect();
        let (mut x, mut q, mut w) = (vec![DVec3::ONE; n], q0.clone(), vec![DVec3::ZERO; n]);
        drift_range(&mut x, &mut q, &mut w, &v, &l, &inertia, dt);
        let large = (0..n).filter(|&i| {
            let lb = q0[i].inverse() * l[i];
            (0..3).any(|k| (0.25 * dt * lb[k] / inertia[i][k]).abs() >= 1e-3)
        });
        assert!(
            large.count() >= 2,
            "some sub-steps must take the libm branch"
        );
        for i in 0..n {
            let (qi, lb) = free_rotation_with_body_momentum(q0[i], l[i], inertia[i], dt);
            let bits = |q: DQuat| q.to_array().map(f64::to_bits);
            assert_eq!(bits(q[i]), bits(qi), "orientation of body {i}");
            assert_eq!(
                w[i].to_array().map(f64::to_bits),
                (qi * (lb / inertia[i])).to_array().map(f64::to_bits),
                "angular velocity of body {i}"
            );
            assert_eq!(x[i], DVec3::ONE + v[i] * dt);
        }
    }

    /// The per-axis formulas equal the composition of glam's axis rotations (quaternion product and
    /// vector rotation), for small and large angles.
    #[test]
    fn per_axis_splitting_equals_quaternion_composition() {
        let inertia = DVec3::new(2e-9, 5e-9, 7e-9);
        for (k, h) in [(0, 1e-7), (1, 1e-4), (2, 3e-3)] {
            let q0 = DQuat::from_euler(glam::EulerRot::XYZ, 0.3 + k as f64, -1.1, 2.0);
            let l = DVec3::new(1e-8, -3e-8, 2e-8) * (k + 1) as f64;
            let (q, lb) = free_rotation_with_body_momentum(q0, l, inertia, h);
            let mut qr = q0;
            let mut lr = q0.inverse() * l;
            for (axis, tau) in [(0usize, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)] {
                let angle = h * tau * lr[axis] / inertia[axis];
                let rot = DQuat::from_axis_angle(DVec3::AXES[axis], angle);
                qr *= rot;
                lr = rot.inverse() * lr;
            }
            let qr = qr.normalize();
            let dq = [q.x - qr.x, q.y - qr.y, q.z - qr.z, q.w - qr.w];
            assert!(dq.iter().all(|d| d.abs() < 1e-14), "case {k}: {q} vs {qr}");
            assert!((lb - lr).length() < 1e-13 * l.length(), "case {k}");
            // The body-frame momentum is the world momentum seen from the new orientation.
            assert!((q * lb - l).length() < 1e-13 * l.length(), "case {k}");
        }
    }
}
