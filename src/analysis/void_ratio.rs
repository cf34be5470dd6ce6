//! Void ratio e, modified void ratio e* (the paper's Eqs. 16-18) and breakage ratio b (Eq. 15).

/// e = (V_tot - V_s) / V_s.
pub fn void_ratio(total_volume: f64, solid_volume: f64) -> f64 {
    (total_volume - solid_volume) / solid_volume
}

/// e* = (V_tot - (V_s + V*)) / (V_s + V*), with V* the void still enclosed in intact tubes.
pub fn modified_void_ratio(total_volume: f64, solid_volume: f64, enclosed_void: f64) -> f64 {
    let inaccessible = solid_volume + enclosed_void;
    (total_volume - inaccessible) / inaccessible
}

/// V* = (1 - b) sum_i V_v^i for tubes of equal enclosed void `void_per_tube`.
pub fn enclosed_void(breakage_ratio: f64, n_tubes: usize, void_per_tube: f64) -> f64 {
    (1.0 - breakage_ratio) * n_tubes as f64 * void_per_tube
}

/// b = N_broken / N_0.
pub fn breakage_ratio(primarily_broken: usize, n_tubes: usize) -> f64 {
    primarily_broken as f64 / n_tubes as f64
}

/// The extremes of e*(strain) the paper discusses, from a curve in strain order: its minimum (the end
/// of rearrangement) and the maximum after it (breakage opening the shells' inner voids faster than
/// compression closes the voids between them), each as (strain, e*). The initial e* of a loose sample
/// can exceed the later maximum, so the maximum is sought after the minimum only; it is (NaN, NaN)
/// while e* has not risen after its minimum.
pub fn modified_void_ratio_extremes(curve: &[(f64, f64)]) -> ((f64, f64), (f64, f64)) {
    let none = (f64::NAN, f64::NAN);
    let Some(imin) = (0..curve.len()).min_by(|&i, &j| curve[i].1.total_cmp(&curve[j].1)) else {
        return (none, none);
    };
    let after = curve[imin + 1..]
        .iter()
        .copied()
        .filter(|p| p.1 > curve[imin].1)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or(none);
    (curve[imin], after)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_calculation() {
        // V_tot = 10, V_s = 4: e = 6/4. Two tubes of void 1.5, one broken: V* = 1.5, e* = 4.5/5.5.
        assert_eq!(void_ratio(10.0, 4.0), 1.5);
        let b = breakage_ratio(1, 2);
        assert_eq!(b, 0.5);
        let vstar = enclosed_void(b, 2, 1.5);
        assert_eq!(vstar, 1.5);
        assert!((modified_void_ratio(10.0, 4.0, vstar) - 4.5 / 5.5).abs() < 1e-15);
        // Every tube broken: e* = e.
        assert_eq!(
            modified_void_ratio(10.0, 4.0, enclosed_void(1.0, 2, 1.5)),
            void_ratio(10.0, 4.0)
        );
    }

    #[test]
    fn extremes_of_e_star_by_hand() {
        // Loose start (1.1), minimum 0.7 at 0.2, breakage peak 1.0 at 0.5, then down again.
        let c = [
            (0.0, 1.1),
            (0.1, 0.9),
            (0.2, 0.7),
            (0.3, 0.8),
            (0.5, 1.0),
            (0.6, 0.9),
        ];
        assert_eq!(modified_void_ratio_extremes(&c), ((0.2, 0.7), (0.5, 1.0)));
        // Still falling: no maximum yet.
        let (min, max) = modified_void_ratio_extremes(&c[..3]);
        assert_eq!(min, (0.2, 0.7));
        assert!(max.0.is_nan() && max.1.is_nan());
    }
}
