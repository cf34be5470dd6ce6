//! The paper's cohesive link law between vertex spheres of adjacent sectors, and its scaling rules.

use super::contact_law::rotate_into_plane;
use crate::math::DVec3;

/// Elastic law of one link: f_I = -k_I d_I along the branch, f_II = -k_II d_II across it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkLaw {
    /// Mode-I (normal) stiffness k_I, N/m.
    pub k_normal: f64,
    /// Mode-II (tangential) stiffness k_II, N/m.
    pub k_tangential: f64,
    /// Exponent q of the yield function.
    pub q: f64,
}

/// Strength of one link: the thresholds f_I* (tension) and f_II* (shear), both positive, N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkStrength {
    /// Tensile threshold f_I*.
    pub normal: f64,
    /// Shear threshold f_II*.
    pub tangential: f64,
}

impl LinkLaw {
    /// Normal force f_I = -k_I d_I for elongation d_I (m, > 0 in tension). Negative f_I is tension.
    #[inline]
    pub fn normal_force(&self, elongation: f64) -> f64 {
        -self.k_normal * elongation
    }

    /// Tangential force after one step: previous force turned into the current tangent plane, then
    /// incremented by -k_II v_t dt; equivalent to f_II = -k_II d_II with d_II the accumulated tangential
    /// displacement carried with the frame.
    #[inline]
    pub fn tangential_force(&self, previous: DVec3, normal: DVec3, vt: DVec3, dt: f64) -> DVec3 {
        rotate_into_plane(previous, normal) - vt * (self.k_tangential * dt)
    }

    /// Yield function phi = f_I / (-f_I*) + (|f_II| / f_II*)^q - 1; the link fails when phi >= 0.
    #[inline]
    pub fn yield_value(&self, f_normal: f64, f_tangential: f64, strength: LinkStrength) -> f64 {
        let shear = f_tangential.abs() / strength.tangential;
        // q = 2 (the paper's value) is a product: powf costs a tenth of a link evaluation.
        let shear_term = if self.q == 2.0 {
            shear * shear
        } else {
            shear.powf(self.q)
        };
        f_normal / (-strength.normal) + shear_term - 1.0
    }
}

/// Paper's rule: k_I grows in proportion to N_circ. `k_reference` is the stiffness that holds for
/// `n_circ_reference` sectors (the paper: 1.1e7 N/m at 24, hence 5.5e6 N/m at 12).
pub fn scaled_link_stiffness(k_reference: f64, n_circ_reference: usize, n_circ: usize) -> f64 {
    k_reference * n_circ as f64 / n_circ_reference as f64
}

/// Paper's rule: f_I* is divided among axial slices so that the shell keeps the tensile strength of the
/// undivided reference: with N_axial slices each interface has 4 links over H/N_axial instead of 4 over H,
/// so the tensile strength per link is f_I*(ref) * N_axial(ref) / N_axial.
pub fn scaled_tensile_strength(f_reference: f64, n_axial_reference: usize, n_axial: usize) -> f64 {
    f_reference * n_axial_reference as f64 / n_axial as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAW: LinkLaw = LinkLaw {
        k_normal: 5.5e6,
        k_tangential: 5.5e6,
        q: 2.0,
    };
    const S: LinkStrength = LinkStrength {
        normal: 85.0,
        tangential: 250.0,
    };

    #[test]
    fn normal_force_sign_convention() {
        // 1 um elongation: tension of 5.5 N, reported negative.
        assert!((LAW.normal_force(1e-6) + 5.5).abs() < 1e-12);
        assert!((LAW.normal_force(-1e-6) - 5.5).abs() < 1e-12);
    }

    #[test]
    fn yield_in_pure_modes() {
        assert!((LAW.yield_value(-85.0, 0.0, S)).abs() < 1e-12);
        assert!(LAW.yield_value(-84.0, 0.0, S) < 0.0);
        assert!((LAW.yield_value(0.0, 250.0, S)).abs() < 1e-12);
        assert!((LAW.yield_value(0.0, -250.0, S)).abs() < 1e-12);
        // Compression strengthens against shear: phi = 85/(-85) + 1 - 1 = -1.
        assert!((LAW.yield_value(85.0, 250.0, S) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn yield_mixed_mode_hand_calculation() {
        // Half the tensile strength and 0.6 of the shear strength with q = 2: 0.5 + 0.36 - 1 = -0.14.
        assert!((LAW.yield_value(-42.5, 150.0, S) + 0.14).abs() < 1e-12);
    }

    #[test]
    fn yield_shape_q1_is_a_cone_and_large_q_a_rectangle() {
        let cone = LinkLaw { q: 1.0, ..LAW };
        // On the straight line from (-f_I*, 0) to (0, f_II*): phi = 0 everywhere.
        for s in [0.1, 0.5, 0.9] {
            assert!(cone.yield_value(-85.0 * (1.0 - s), 250.0 * s, S).abs() < 1e-12);
        }
        let rect = LinkLaw { q: 200.0, ..LAW };
        // Inside the rectangle the shear term vanishes; tension alone decides.
        assert!(rect.yield_value(-84.0, 240.0, S) < 0.0);
        assert!((rect.yield_value(-84.0, 240.0, S) - (84.0 / 85.0 - 1.0)).abs() < 1e-3);
        assert!(rect.yield_value(0.0, 251.0, S) > 0.0);
    }

    #[test]
    fn tangential_force_accumulates_displacement() {
        let mut f = DVec3::ZERO;
        for _ in 0..100 {
            f = LAW.tangential_force(f, DVec3::Y, DVec3::new(0.0, 0.0, 1e-2), 1e-6);
        }
        // d_II = 100 * 1e-8 m = 1e-6 m -> f_II = -5.5 N along z.
        assert!((f - DVec3::new(0.0, 0.0, -5.5)).length() < 1e-9);
    }

    #[test]
    fn scaling_rules_match_the_paper() {
        assert_eq!(scaled_link_stiffness(1.1e7, 24, 12), 5.5e6);
        assert_eq!(scaled_link_stiffness(5.5e6, 12, 24), 1.1e7);
        assert_eq!(scaled_tensile_strength(85.0, 1, 2), 42.5);
        assert_eq!(scaled_tensile_strength(85.0, 1, 1), 85.0);
    }
}
