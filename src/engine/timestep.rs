//! Critical time step estimate of the explicit scheme.

use crate::geometry::SpheroPolyhedron;
use crate::math::DVec3;

/// Critical step of one rigid body: omega_max^2 = 2 lambda_max(M^-1/2 K M^-1/2), where K is the 6x6
/// stiffness of an isotropic spring of stiffness `k_vertex` on every core vertex (neighbours held fixed)
/// and M = diag(m, m, m, I1, I2, I3); the factor 2 covers neighbours moving in antiphase. Velocity
/// Verlet is stable for omega dt < 2. Viscous damping does not lower this limit: the engine integrates
/// the dashpots implicitly (see [`super::implicit_damping`]); explicitly, a damping ratio zeta would lower
/// it to omega dt < 2 (sqrt(1 + zeta^2) - zeta).
pub fn critical_time_step(
    shape: &SpheroPolyhedron,
    mass: f64,
    inertia: DVec3,
    k_vertex: f64,
) -> f64 {
    let k_max = k_vertex;
    let mut k = [[0.0f64; 6]; 6];
    for l in &shape.vertices {
        // Displacement of the vertex u = t + theta x l = [I, -S] (t, theta), S = [l]x.
        let s = [[0.0, -l.z, l.y], [l.z, 0.0, -l.x], [-l.y, l.x, 0.0]];
        let mut j = [[0.0f64; 6]; 3];
        for r in 0..3 {
            j[r][r] = 1.0;
            for c in 0..3 {
                j[r][3 + c] = -s[r][c];
            }
        }
        for a in 0..6 {
            for b in 0..6 {
                k[a][b] += k_max * (0..3).map(|r| j[r][a] * j[r][b]).sum::<f64>();
            }
        }
    }
    let m = [mass, mass, mass, inertia.x, inertia.y, inertia.z];
    let mut a = [[0.0f64; 6]; 6];
    for r in 0..6 {
        for c in 0..6 {
            a[r][c] = k[r][c] / (m[r] * m[c]).sqrt();
        }
    }
    let lambda = largest_eigenvalue(&a);
    (2.0 / lambda).sqrt()
}

/// Largest eigenvalue of a symmetric positive semi-definite 6x6 matrix by power iteration.
fn largest_eigenvalue(a: &[[f64; 6]; 6]) -> f64 {
    let mut v = [1.0, 0.9, 0.8, 0.7, 0.6, 0.5];
    let mut lambda = 0.0;
    for _ in 0..1000 {
        let mut w = [0.0f64; 6];
        for r in 0..6 {
            w[r] = (0..6).map(|c| a[r][c] * v[c]).sum();
        }
        let norm = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        let next = norm / v.iter().map(|x| x * x).sum::<f64>().sqrt();
        for r in 0..6 {
            v[r] = w[r] / norm;
        }
        if (next - lambda).abs() <= 1e-12 * next {
            return next;
        }
        lambda = next;
    }
    lambda
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_vertex_point_mass_gives_the_spring_mass_limit() {
        // A tiny box (vertices at ~0) behaves as 8 springs on a point mass: lambda = 8k/m,
        // dt_crit = sqrt(2/lambda) = sqrt(m/(4k)).
        let s = SpheroPolyhedron::sphero_box(DVec3::splat(1e-9), 1.0).unwrap();
        let dt = critical_time_step(&s, 1.0, DVec3::splat(1.0), 4.0);
        assert!((dt - (1.0f64 / 16.0).sqrt()).abs() < 1e-6, "{dt}");
    }
}
