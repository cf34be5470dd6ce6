//! The paper's analytic model of e*(strain) (Eqs. 20-27): b = slope * strain capped at 1,
//! e = (1 + e0) / exp(strain) - 1, e* = (e - (1 - b) E0) / (1 + (1 - b) E0), and e* = e once b = 1.

/// One point of the prediction.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Predicted {
    /// Natural axial strain.
    pub strain_axial: f64,
    /// Predicted breakage ratio.
    pub breakage_ratio: f64,
    /// Predicted void ratio.
    pub void_ratio: f64,
    /// Predicted modified void ratio.
    pub modified_void_ratio: f64,
}

/// e* from e, b and the tube-scale void ratio E0 (Eq. 21/27).
pub fn modified_void_ratio(e: f64, b: f64, tube_void_ratio: f64) -> f64 {
    if b >= 1.0 {
        return e;
    }
    let v = (1.0 - b) * tube_void_ratio;
    (e - v) / (1.0 + v)
}

/// The model at `strain` for an initial void ratio e0, a breakage slope and E0.
pub fn predict(strain: f64, e0: f64, slope: f64, tube_void_ratio: f64) -> Predicted {
    let b = (slope * strain).clamp(0.0, 1.0);
    let e = (1.0 + e0) / strain.exp() - 1.0;
    Predicted {
        strain_axial: strain,
        breakage_ratio: b,
        void_ratio: e,
        modified_void_ratio: modified_void_ratio(e, b, tube_void_ratio),
    }
}

/// Least-squares line b = slope * strain + intercept through the points of phase II, where
/// `b_min <= b <= b_max` (the paper's phase II lies between b = 0.05 and b = 0.8). None with fewer than
/// two points or no spread in strain.
pub fn fit_breakage_slope(strain: &[f64], b: &[f64], b_min: f64, b_max: f64) -> Option<(f64, f64)> {
    let pts: Vec<(f64, f64)> = strain
        .iter()
        .zip(b)
        .filter(|&(_, &b)| b >= b_min && b <= b_max)
        .map(|(&x, &y)| (x, y))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let slope = sxy / sxx;
    Some((slope, my - slope * mx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_by_hand() {
        // e0 = 2, slope 2, E0 = 1.062 at strain 0.1: b = 0.2, e = 3/e^0.1 - 1 = 1.714512,
        // e* = (1.714512 - 0.8496)/(1.8496) = 0.467621.
        let p = predict(0.1, 2.0, 2.0, 1.062);
        assert!((p.breakage_ratio - 0.2).abs() < 1e-15);
        assert!((p.void_ratio - (3.0 / 0.1f64.exp() - 1.0)).abs() < 1e-15);
        assert!((p.modified_void_ratio - 0.467621).abs() < 1e-6);
        // At strain 0: e* = (e0 - E0)/(1 + E0); past b = 1, e* = e.
        let p0 = predict(0.0, 2.0, 2.0, 1.062);
        assert!((p0.modified_void_ratio - 0.938 / 2.062).abs() < 1e-12);
        let p1 = predict(0.6, 2.0, 2.0, 1.062);
        assert_eq!(p1.breakage_ratio, 1.0);
        assert_eq!(p1.modified_void_ratio, p1.void_ratio);
    }

    #[test]
    fn slope_fit_recovers_a_line_and_ignores_other_phases() {
        let strain: Vec<f64> = (0..100).map(|i| i as f64 * 0.006).collect();
        let b: Vec<f64> = strain
            .iter()
            .map(|&x: &f64| {
                if x < 0.05 {
                    0.01
                } else {
                    (2.093 * (x - 0.03)).min(1.0)
                }
            })
            .collect();
        let (slope, intercept) = fit_breakage_slope(&strain, &b, 0.05, 0.8).unwrap();
        assert!((slope - 2.093).abs() < 1e-9, "{slope}");
        assert!((intercept + 2.093 * 0.03).abs() < 1e-9);
        assert!(fit_breakage_slope(&strain, &b, 2.0, 3.0).is_none());
    }
}
