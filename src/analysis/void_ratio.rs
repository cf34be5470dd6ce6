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

/// e* from e, b and the tube-scale void ratio E0 = V_v^i / V_s^i (tubes all alike):
/// e* = (e - (1 - b) E0) / (1 + (1 - b) E0), since V_tot = V_s (1 + e) and V* = (1 - b) E0 V_s.
pub fn modified_void_ratio_of(void_ratio: f64, breakage_ratio: f64, tube_void_ratio: f64) -> f64 {
    let enclosed = (1.0 - breakage_ratio) * tube_void_ratio;
    (void_ratio - enclosed) / (1.0 + enclosed)
}

/// V* = (1 - b) sum_i V_v^i for tubes of equal enclosed void `void_per_tube`.
pub fn enclosed_void(breakage_ratio: f64, n_tubes: usize, void_per_tube: f64) -> f64 {
    (1.0 - breakage_ratio) * n_tubes as f64 * void_per_tube
}

/// b = N_broken / N_0.
pub fn breakage_ratio(primarily_broken: usize, n_tubes: usize) -> f64 {
    primarily_broken as f64 / n_tubes as f64
}

/// The extremes of e*(strain) the paper discusses, from the virgin loading curve in strain order: the
/// largest rise of e* along it (breakage opening the shells' inner voids faster than compression closes
/// the voids between them), as its start (the minimum: the end of rearrangement) and its top (the
/// maximum), each (strain, e*). A rise, not the lowest and highest points: a loose sample's initial e*
/// can exceed the later maximum, and a thick-walled sample's final e* (all tubes broken, e* = e) can
/// fall below the earlier minimum. While e* has only fallen, the minimum is its lowest point and the
/// maximum (NaN, NaN).
pub fn modified_void_ratio_extremes(curve: &[(f64, f64)]) -> ((f64, f64), (f64, f64)) {
    let none = (f64::NAN, f64::NAN);
    if curve.is_empty() {
        return (none, none);
    }
    // The lowest point so far, and the largest rise above it: (start, top).
    let mut low = 0;
    let mut rise: Option<(usize, usize)> = None;
    for i in 1..curve.len() {
        if curve[i].1 < curve[low].1 {
            low = i;
        }
        let height = curve[i].1 - curve[low].1;
        if height > 0.0 && rise.is_none_or(|(s, t)| height > curve[t].1 - curve[s].1) {
            rise = Some((low, i));
        }
    }
    match rise {
        Some((start, top)) => (curve[start], curve[top]),
        None => (curve[low], none),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// e = 2, b = 0.5, E0 = 1: V_s = 1, V_tot = 3, V* = 0.5, e* = 1.5 / 1.5 = 1.
    #[test]
    fn modified_void_ratio_from_e_and_b_by_hand() {
        assert_eq!(modified_void_ratio_of(2.0, 0.5, 1.0), 1.0);
        assert_eq!(modified_void_ratio(3.0, 1.0, 0.5), 1.0);
        // Every tube broken: e* = e.
        assert_eq!(modified_void_ratio_of(2.7, 1.0, 1.06), 2.7);
    }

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
        // A thick wall: the hump (0.7 up to 0.8) ends lower than it started, e* = e at the end.
        let thick = [
            (0.0, 1.0),
            (0.2, 0.75),
            (0.3, 0.7),
            (0.4, 0.8),
            (0.6, 0.6),
            (0.7, 0.5),
        ];
        assert_eq!(
            modified_void_ratio_extremes(&thick),
            ((0.3, 0.7), (0.4, 0.8))
        );
        // Of two rises the larger counts, even from a higher start: 0.9 -> 1.0 (0.1) against
        // 0.95 -> 1.0 and 0.6 -> 0.65 (0.05).
        let two = [
            (0.0, 0.9),
            (0.1, 1.0),
            (0.2, 0.95),
            (0.3, 1.0),
            (0.4, 0.6),
            (0.5, 0.65),
        ];
        assert_eq!(modified_void_ratio_extremes(&two), ((0.0, 0.9), (0.1, 1.0)));
        assert!(modified_void_ratio_extremes(&[]).0.0.is_nan());
    }

    #[test]
    fn the_virgin_curve_leaves_out_the_seat_and_the_cycle() {
        // Seat rows, loading to 0.3, an unload (strain back to 0.28, e* up by the rebound), the reload
        // back past 0.3.
        let rows = [
            (-0.01, 1.3),
            (0.0, 1.2),
            (0.1, 1.0),
            (0.3, 0.9),
            (0.29, 0.95),
            (0.28, 0.97),
            (0.29, 0.94),
            (0.3, 0.9),
            (0.31, 0.89),
        ];
        let strains: Vec<f64> = rows.iter().map(|r| r.0).collect();
        let v: Vec<(f64, f64)> = crate::analysis::prediction::virgin_loading(&strains)
            .into_iter()
            .map(|k| rows[k])
            .filter(|r| r.0 >= 0.0)
            .collect();
        assert_eq!(
            v,
            [(0.0, 1.2), (0.1, 1.0), (0.3, 0.9), (0.3, 0.9), (0.31, 0.89)]
        );
        // Without the rebound e* has only fallen: no maximum.
        assert!(modified_void_ratio_extremes(&v).1.0.is_nan());
        assert!(!modified_void_ratio_extremes(&rows).1.0.is_nan());
    }
}
