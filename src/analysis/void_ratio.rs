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
}
