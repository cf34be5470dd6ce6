//! Damping-implicit velocity update: the contact dashpots do not limit the time step.
//!
//! With explicit viscous damping the stable step shrinks with the damping ratio, to
//! 2 (sqrt(1 + zeta^2) - zeta) / omega, and a vertex pressed by several feature pairs at once carries their
//! dampers in parallel (ratio sqrt(N) zeta): at the paper's zeta = 0.95 the step was a quarter of the
//! undamped one. Here the dashpots of each body are treated implicitly in that body's own velocity (a
//! block-Jacobi splitting): the step's velocity increment is h P^-1 F instead of h M^-1 F, with
//! P = M + h D and D = sum over the body's touching contacts of c u u^T, u = (n, r x n) the generalised
//! direction of the contact normal n at lever arm r. F is the explicit resultant (springs, dashpots at the
//! half-step velocity, Cundall damping), as before.
//!
//! Why this is stable whatever the damping: the system's damping matrix satisfies C <= 2 blockdiag(D)
//! (each contact's (u_a.x_a + u_b.x_b)^2 <= 2 (u_a.x_a)^2 + 2 (u_b.x_b)^2), so h P^-1 C has its
//! eigenvalues in [0, 2 hD / (M + hD)) and never reaches the explicit limit 2; P >= M only lowers the
//! frequencies of the springs. The step is then set by the stiffness alone. Where h D << M (a lightly
//! damped contact, or the small steps of the explicit scheme) P = M and nothing changes; equilibria are
//! those of the explicit scheme, since F = 0 there whatever P. What changes is the transient of
//! heavily overdamped modes, whose effective mass grows: they relax as fast as their dashpots let them
//! instead of overshooting. Momentum is conserved only to O(hD/M): the two bodies of a contact divide
//! its equal and opposite forces by different P.

use crate::math::{DMat3, DQuat, DVec3};

/// The damping matrix D of one body (6x6, symmetric, packed lower triangle), in the world frame, with
/// translation first and rotation about the centre of mass second. N s/m, N s, N s m.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DampingMatrix {
    lower: [f64; 21],
    dashpots: u32,
}

/// Index of entry (r, c), r >= c, in the packed lower triangle.
#[inline]
const fn packed(r: usize, c: usize) -> usize {
    r * (r + 1) / 2 + c
}

impl DampingMatrix {
    /// Adds a dashpot of coefficient `viscosity` acting along the unit `normal` at lever arm `arm` (contact
    /// point minus centre of mass).
    #[inline]
    pub fn add(&mut self, viscosity: f64, normal: DVec3, arm: DVec3) {
        self.dashpots += 1;
        let m = arm.cross(normal);
        let u = [normal.x, normal.y, normal.z, m.x, m.y, m.z];
        for r in 0..6 {
            let cu = viscosity * u[r];
            for c in 0..=r {
                self.lower[packed(r, c)] += cu * u[c];
            }
        }
    }

    /// Whether no dashpot was added.
    #[inline]
    pub fn is_zero(&self) -> bool {
        self.dashpots == 0
    }

    /// The force and torque whose explicit kick equals the damping-implicit one: with
    /// P = diag(m, m, m, I_world) + h D, solves P (a, alpha) = (force, torque) and returns (m a, I_world alpha),
    /// so that v += h F'/m and L += h T' give the velocity increment h P^-1 (F, T). `inertia` holds the
    /// principal moments, `orientation` turns the principal frame to the world.
    pub fn kick_force(
        &self,
        h: f64,
        mass: f64,
        orientation: DQuat,
        inertia: DVec3,
        force: DVec3,
        torque: DVec3,
    ) -> (DVec3, DVec3) {
        let [kick] = kick_forces(
            [self],
            h,
            [KickBody {
                mass,
                orientation,
                inertia,
                force,
                torque,
            }],
        );
        kick
    }
}

/// One body's part of [`DampingMatrix::kick_force`].
#[derive(Clone, Copy, Debug)]
pub struct KickBody {
    /// Mass, kg.
    pub mass: f64,
    /// Turns the principal frame to the world.
    pub orientation: DQuat,
    /// Principal moments of inertia, kg m^2.
    pub inertia: DVec3,
    /// Explicit resultant force, N.
    pub force: DVec3,
    /// Explicit resultant torque, N m.
    pub torque: DVec3,
}

/// [`DampingMatrix::kick_force`] of `N` bodies, solved side by side. Each body's Cholesky solve is a
/// chain of dependent square roots and divisions; interleaving independent bodies keeps the core busy
/// instead of waiting on their latency. Each body's arithmetic is that of the one-body call.
#[inline(always)]
pub fn kick_forces<const N: usize>(
    damping: [&DampingMatrix; N],
    h: f64,
    bodies: [KickBody; N],
) -> [(DVec3, DVec3); N] {
    let inertia_world: [DMat3; N] = std::array::from_fn(|n| {
        let rot = DMat3::from_quat(bodies[n].orientation);
        rot * DMat3::from_diagonal(bodies[n].inertia) * rot.transpose()
    });
    // Lane-minor layout (entry, then body): each operation of the solve is then one loop over the
    // bodies on contiguous numbers, which the compiler turns into vector instructions.
    let mut p: [[f64; N]; 21] =
        std::array::from_fn(|e| std::array::from_fn(|n| h * damping[n].lower[e]));
    for n in 0..N {
        for k in 0..3 {
            p[packed(k, k)][n] += bodies[n].mass;
            for c in 0..=k {
                p[packed(3 + k, 3 + c)][n] += inertia_world[n].col(c)[k];
            }
        }
    }
    let x = solve_spd(
        &mut p,
        std::array::from_fn(|r| {
            std::array::from_fn(|n| {
                let (f, t) = (bodies[n].force, bodies[n].torque);
                [f.x, f.y, f.z, t.x, t.y, t.z][r]
            })
        }),
    );
    std::array::from_fn(|n| {
        let a = DVec3::new(x[0][n], x[1][n], x[2][n]);
        let alpha = DVec3::new(x[3][n], x[4][n], x[5][n]);
        (a * bodies[n].mass, inertia_world[n] * alpha)
    })
}

/// Solves A x = b for `N` symmetric positive definite 6x6 A, each given as its packed lower triangle
/// (overwritten by its Cholesky factor), entry-major: `a[e][n]` is entry e of system n, `b[r][n]` row r
/// of its right-hand side. One operation of all `N` systems after another; each system's arithmetic is
/// that of a solve on its own.
#[inline(always)]
fn solve_spd<const N: usize>(a: &mut [[f64; N]; 21], b: [[f64; N]; 6]) -> [[f64; N]; 6] {
    for j in 0..6 {
        let mut d = a[packed(j, j)];
        for k in 0..j {
            let ajk = a[packed(j, k)];
            for n in 0..N {
                d[n] -= ajk[n] * ajk[n];
            }
        }
        for dn in &mut d {
            *dn = dn.sqrt();
        }
        a[packed(j, j)] = d;
        for i in j + 1..6 {
            let mut s = a[packed(i, j)];
            for k in 0..j {
                let (aik, ajk) = (a[packed(i, k)], a[packed(j, k)]);
                for n in 0..N {
                    s[n] -= aik[n] * ajk[n];
                }
            }
            for n in 0..N {
                s[n] /= d[n];
            }
            a[packed(i, j)] = s;
        }
    }
    let mut y = b;
    for i in 0..6 {
        for k in 0..i {
            let (aik, yk) = (a[packed(i, k)], y[k]);
            for n in 0..N {
                y[i][n] -= aik[n] * yk[n];
            }
        }
        let aii = a[packed(i, i)];
        for n in 0..N {
            y[i][n] /= aii[n];
        }
    }
    for i in (0..6).rev() {
        for k in i + 1..6 {
            let (aki, yk) = (a[packed(k, i)], y[k]);
            for n in 0..N {
                y[i][n] -= aki[n] * yk[n];
            }
        }
        let aii = a[packed(i, i)];
        for n in 0..N {
            y[i][n] /= aii[n];
        }
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_dashpots_the_kick_is_the_explicit_one() {
        let q = DQuat::from_rotation_y(0.7) * DQuat::from_rotation_x(-0.3);
        let (f, t) = (DVec3::new(1.0, -2.0, 3.0), DVec3::new(1e-3, 2e-3, -5e-4));
        let (fe, te) =
            DampingMatrix::default().kick_force(1e-7, 2e-3, q, DVec3::new(1e-8, 2e-8, 3e-8), f, t);
        assert!((fe - f).length() < 1e-12 * f.length());
        assert!((te - t).length() < 1e-12 * t.length());
    }

    /// One dashpot through the centre along x: the x kick is that of mass m + h c, the others unchanged.
    #[test]
    fn central_dashpot_adds_h_c_to_the_mass_along_its_normal() {
        let (m, c, h) = (2e-3, 30.0, 1e-5);
        let mut d = DampingMatrix::default();
        d.add(c, DVec3::X, DVec3::ZERO);
        let f = DVec3::new(4.0, 5.0, 6.0);
        let (fe, te) = d.kick_force(h, m, DQuat::IDENTITY, DVec3::splat(1e-8), f, DVec3::ZERO);
        // m a = m f / (m + h c) = 2e-3 * 4 / (2e-3 + 3e-4)
        assert!((fe.x - 4.0 * 2e-3 / 2.3e-3).abs() < 1e-12, "{fe}");
        assert!((fe.y - 5.0).abs() < 1e-12 && (fe.z - 6.0).abs() < 1e-12);
        assert!(te.length() < 1e-18);
    }

    /// Bodies solved side by side get the same bits as each alone.
    #[test]
    fn side_by_side_kicks_equal_one_body_at_a_time() {
        let h = 4e-7;
        let setup = |n: usize| {
            let f = n as f64;
            let mut d = DampingMatrix::default();
            for k in 0..=n {
                let g = k as f64;
                let normal = DVec3::new(1.0 + g, -0.5 * f, 0.3).normalize();
                d.add(10.0 + g, normal, DVec3::new(4e-3, -2e-3 * g, 1e-3 * f));
            }
            let body = KickBody {
                mass: 2e-3 * (1.0 + 0.1 * f),
                orientation: DQuat::from_rotation_z(0.4 * f) * DQuat::from_rotation_x(1.0 - f),
                inertia: DVec3::new(1e-7, 2e-7 + 1e-8 * f, 4e-7),
                force: DVec3::new(0.3, -f, 2.0),
                torque: DVec3::new(1e-3, -4e-3, 2e-3 * f),
            };
            (d, body)
        };
        let cases: [(DampingMatrix, KickBody); 4] = std::array::from_fn(setup);
        let together = kick_forces(std::array::from_fn(|n| &cases[n].0), h, cases.map(|c| c.1));
        let bits =
            |(f, t): (DVec3, DVec3)| [f.to_array(), t.to_array()].map(|v| v.map(f64::to_bits));
        for (n, (d, b)) in cases.iter().enumerate() {
            let alone = d.kick_force(h, b.mass, b.orientation, b.inertia, b.force, b.torque);
            assert_eq!(bits(together[n]), bits(alone), "body {n}");
            assert_ne!(
                alone.0, b.force,
                "body {n}: the dashpots must change the kick"
            );
        }
    }

    /// A dashpot off the centre couples translation and rotation: the kick solves the full system.
    #[test]
    fn the_kick_solves_the_coupled_system() {
        let (m, h) = (3e-3, 2e-6);
        let inertia = DVec3::new(1e-7, 2e-7, 4e-7);
        let q = DQuat::from_rotation_z(1.1) * DQuat::from_rotation_x(0.4);
        let mut d = DampingMatrix::default();
        d.add(
            50.0,
            DVec3::new(0.0, 0.6, 0.8),
            DVec3::new(5e-3, -2e-3, 1e-3),
        );
        d.add(
            20.0,
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, 4e-3, -3e-3),
        );
        let (f, t) = (DVec3::new(0.3, -1.0, 2.0), DVec3::new(1e-3, -4e-3, 2e-3));
        let (fe, te) = d.kick_force(h, m, q, inertia, f, t);
        // Check P (a, alpha) = (f, t) with a = fe / m, alpha = I_w^-1 te.
        let rot = DMat3::from_quat(q);
        let iw = rot * DMat3::from_diagonal(inertia) * rot.transpose();
        let x = [fe / m, iw.inverse() * te];
        let full = |r: usize, c: usize| {
            let (r, c) = if r >= c { (r, c) } else { (c, r) };
            d.lower[packed(r, c)]
        };
        let xs = [x[0].x, x[0].y, x[0].z, x[1].x, x[1].y, x[1].z];
        let rhs = [f.x, f.y, f.z, t.x, t.y, t.z];
        for r in 0..6 {
            let mut lhs = (0..6).map(|c| h * full(r, c) * xs[c]).sum::<f64>();
            lhs += if r < 3 { m * xs[r] } else { (iw * x[1])[r - 3] };
            assert!(
                (lhs - rhs[r]).abs() < 1e-9 * rhs[r].abs().max(1e-3),
                "row {r}: {lhs} vs {}",
                rhs[r]
            );
        }
    }
}
