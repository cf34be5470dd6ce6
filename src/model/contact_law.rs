//! Penalty contact law between unglued sectors and between sectors and walls.

use crate::math::DVec3;
use serde::{Deserialize, Serialize};

/// How viscous normal damping is specified.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum NormalDamping {
    /// Square of the normal restitution coefficient e_n^2 of a binary collision, in (0, 1].
    RestitutionSquared(f64),
    /// Fraction of critical damping zeta, in [0, 1].
    CriticalFraction(f64),
}

impl NormalDamping {
    /// Fraction of critical damping zeta. From restitution: zeta = -ln e / sqrt(ln^2 e + pi^2).
    pub fn critical_fraction(self) -> f64 {
        match self {
            NormalDamping::CriticalFraction(z) => z,
            NormalDamping::RestitutionSquared(e2) => {
                if e2 >= 1.0 {
                    0.0
                } else {
                    let ln_e = 0.5 * e2.ln();
                    -ln_e / (ln_e * ln_e + std::f64::consts::PI.powi(2)).sqrt()
                }
            }
        }
    }
}

/// Parameters of the frictional penalty law (SI units).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ContactLaw {
    /// Normal stiffness k_n (N/m).
    pub kn: f64,
    /// Tangential stiffness k_t (N/m).
    pub kt: f64,
    /// Coulomb friction coefficient mu.
    pub mu: f64,
    /// Viscous normal damping.
    pub damping: NormalDamping,
}

impl ContactLaw {
    /// Viscous coefficient c = 2 zeta sqrt(k_n m_eff) (N s/m) for a pair of effective mass `m_eff`.
    #[inline]
    pub fn viscosity(&self, m_eff: f64) -> f64 {
        2.0 * self.damping.critical_fraction() * (self.kn * m_eff).sqrt()
    }

    /// Normal force (N, >= 0): f_n = max(0, k_n overlap + c v_approach); `approach_speed` > 0 when the
    /// surfaces move towards each other. Never tensile: the viscous term cannot make the contact attract.
    #[inline]
    pub fn normal_force(&self, overlap: f64, approach_speed: f64, viscosity: f64) -> f64 {
        (self.kn * overlap + viscosity * approach_speed).max(0.0)
    }

    /// Tangential force after one step: the previous force is turned into the current tangent plane
    /// (keeping its magnitude), incremented by -k_t v_t dt, and capped at mu f_n (sliding).
    /// `vt` is the tangential velocity of the body receiving the force relative to the other one.
    #[inline]
    pub fn tangential_force(
        &self,
        previous: DVec3,
        normal: DVec3,
        vt: DVec3,
        dt: f64,
        fn_: f64,
    ) -> DVec3 {
        let ft = rotate_into_plane(previous, normal) - vt * (self.kt * dt);
        let cap = self.mu * fn_;
        let mag2 = ft.length_squared();
        // mag2 > cap^2 >= 0 here, so the square root is positive.
        if mag2 > cap * cap {
            ft * (cap / mag2.sqrt())
        } else {
            ft
        }
    }
}

/// Removes the component of `v` along the unit `normal` and rescales to the original length: the
/// tangential history follows the rotation of the contact frame.
#[inline]
pub fn rotate_into_plane(v: DVec3, normal: DVec3) -> DVec3 {
    let mag2 = v.length_squared();
    if mag2 == 0.0 {
        return v;
    }
    let t = v - normal * v.dot(normal);
    let t2 = t.length_squared();
    if t2 > 0.0 {
        t * (mag2 / t2).sqrt()
    } else {
        DVec3::ZERO
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law(mu: f64) -> ContactLaw {
        ContactLaw {
            kn: 1e6,
            kt: 5e5,
            mu,
            damping: NormalDamping::CriticalFraction(0.0),
        }
    }

    #[test]
    fn normal_force_is_linear_and_never_tensile() {
        let l = law(0.3);
        assert_eq!(l.normal_force(1e-6, 0.0, 0.0), 1.0);
        assert_eq!(l.normal_force(-1e-6, 0.0, 0.0), 0.0);
        // Fast separation: viscous term would pull, the force is clipped to zero.
        assert_eq!(l.normal_force(1e-6, -10.0, 1.0), 0.0);
        assert!((l.normal_force(1e-6, 0.5, 1.0) - 1.5).abs() < 1e-12);
    }

    #[test]
    fn restitution_to_damping_ratio() {
        // e = 0.5: zeta = ln2 / sqrt(ln2^2 + pi^2) = 0.693147 / 3.217150 = 0.215454
        let z = NormalDamping::RestitutionSquared(0.25).critical_fraction();
        assert!((z - 0.215_454).abs() < 1e-6, "{z}");
        assert_eq!(
            NormalDamping::RestitutionSquared(1.0).critical_fraction(),
            0.0
        );
        let l = ContactLaw {
            damping: NormalDamping::CriticalFraction(0.95),
            ..law(0.3)
        };
        assert!((l.viscosity(4.0) - 2.0 * 0.95 * (1e6f64 * 4.0).sqrt()).abs() < 1e-9);
    }

    #[test]
    fn stick_accumulates_kt_times_displacement() {
        let l = law(0.3);
        let n = DVec3::Z;
        let mut ft = DVec3::ZERO;
        for _ in 0..10 {
            ft = l.tangential_force(ft, n, DVec3::new(1e-3, 0.0, 0.0), 1e-4, 100.0);
        }
        // 10 steps of 1e-7 m: |ft| = kt * 1e-6 = 0.5 N, opposing the motion.
        assert!((ft - DVec3::new(-0.5, 0.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn slip_caps_at_mu_fn() {
        let l = law(0.3);
        let ft = l.tangential_force(DVec3::ZERO, DVec3::Z, DVec3::new(1.0, 1.0, 0.0), 1.0, 2.0);
        assert!((ft.length() - 0.6).abs() < 1e-12);
        assert!((ft.normalize() + DVec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-12);
    }

    #[test]
    fn frame_rotation_keeps_magnitude_and_tangency() {
        let l = law(1e9);
        let n_new = DVec3::new(0.0, 0.1, 1.0).normalize();
        let ft = l.tangential_force(DVec3::new(0.0, 2.0, 0.0), n_new, DVec3::ZERO, 1.0, 1.0);
        assert!(ft.dot(n_new).abs() < 1e-12);
        assert!((ft.length() - 2.0).abs() < 1e-12);
    }
}
