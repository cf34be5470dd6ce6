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

/// The model's breakage ratio: b = slope (strain - onset), clamped to [0, 1]. The paper's Eq. 18 is
/// onset 0 and slope 2 ([`BreakageLine::PAPER`]); a run's own line is its phase-II fit, whose onset is
/// where that fitted line crosses b = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BreakageLine {
    /// db / d strain.
    pub slope: f64,
    /// Strain at which b leaves 0.
    pub onset: f64,
}

impl BreakageLine {
    /// The paper's b = 2 strain (Eq. 18, "which corresponds to the slope 2.093" of its Fig. 18).
    pub const PAPER: BreakageLine = BreakageLine {
        slope: 2.0,
        onset: 0.0,
    };

    /// b at `strain`.
    pub fn breakage_ratio(&self, strain: f64) -> f64 {
        (self.slope * (strain - self.onset)).clamp(0.0, 1.0)
    }
}

/// The model at `strain` for an initial void ratio e0, a breakage line and E0.
pub fn predict(strain: f64, e0: f64, breakage: BreakageLine, tube_void_ratio: f64) -> Predicted {
    let b = breakage.breakage_ratio(strain);
    let e = (1.0 + e0) / strain.exp() - 1.0;
    Predicted {
        strain_axial: strain,
        breakage_ratio: b,
        void_ratio: e,
        modified_void_ratio: modified_void_ratio(e, b, tube_void_ratio),
    }
}

/// Indices of the rows of the virgin loading: each row whose strain is a new maximum (an unload and
/// its reload, below the largest strain reached before them, are left out).
pub fn virgin_loading(strain: &[f64]) -> Vec<usize> {
    let mut reached = f64::NEG_INFINITY;
    (0..strain.len())
        .filter(|&k| {
            let virgin = strain[k] >= reached;
            reached = reached.max(strain[k]);
            virgin
        })
        .collect()
}

/// The points of phase II on the virgin loading, where `b_min <= b <= b_max` (the paper's phase II lies
/// between b = 0.05 and b = 0.8).
fn phase_two(strain: &[f64], b: &[f64], b_min: f64, b_max: f64) -> Vec<(f64, f64)> {
    virgin_loading(strain)
        .into_iter()
        .filter(|&k| b[k] >= b_min && b[k] <= b_max)
        .map(|k| (strain[k], b[k]))
        .collect()
}

/// Least-squares line b = slope * strain + intercept through the points of phase II. None with fewer
/// than two points or no spread in strain.
pub fn fit_breakage_slope(strain: &[f64], b: &[f64], b_min: f64, b_max: f64) -> Option<(f64, f64)> {
    super::fit::line(&phase_two(strain, b, b_min, b_max))
}

/// The same points fitted through the origin, b = slope * strain: the form the paper's model applies.
pub fn fit_breakage_slope_through_origin(
    strain: &[f64],
    b: &[f64],
    b_min: f64,
    b_max: f64,
) -> Option<f64> {
    super::fit::line_through_origin(&phase_two(strain, b, b_min, b_max))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_by_hand() {
        // e0 = 2, slope 2, E0 = 1.062 at strain 0.1: b = 0.2, e = 3/e^0.1 - 1 = 1.714512,
        // e* = (1.714512 - 0.8496)/(1.8496) = 0.467621.
        let p = predict(0.1, 2.0, BreakageLine::PAPER, 1.062);
        assert!((p.breakage_ratio - 0.2).abs() < 1e-15);
        assert!((p.void_ratio - (3.0 / 0.1f64.exp() - 1.0)).abs() < 1e-15);
        assert!((p.modified_void_ratio - 0.467621).abs() < 1e-6);
        // At strain 0: e* = (e0 - E0)/(1 + E0); past b = 1, e* = e.
        let p0 = predict(0.0, 2.0, BreakageLine::PAPER, 1.062);
        assert!((p0.modified_void_ratio - 0.938 / 2.062).abs() < 1e-12);
        let p1 = predict(0.6, 2.0, BreakageLine::PAPER, 1.062);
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
        // An unload-reload loop at strain 0.3 (b constant) does not bend the fit.
        let (mut s2, mut b2) = (strain.clone(), b.clone());
        let at = s2.iter().position(|&x| x > 0.3).unwrap();
        let loop_strains = [0.29, 0.28, 0.27, 0.28, 0.29];
        for (k, x) in loop_strains.iter().enumerate() {
            s2.insert(at + k, *x);
            b2.insert(at + k, b[at - 1]);
        }
        let (slope2, _) = fit_breakage_slope(&s2, &b2, 0.05, 0.8).unwrap();
        assert!((slope2 - 2.093).abs() < 1e-9, "{slope2}");
        // Through the origin the same points give a shallower line: the onset at 0.03 is folded in.
        let origin = fit_breakage_slope_through_origin(&strain, &b, 0.05, 0.8).unwrap();
        assert!(origin < slope && origin > 1.5, "{origin}");
        // The fitted line as the model's: b leaves 0 at its onset.
        let line = BreakageLine {
            slope,
            onset: -intercept / slope,
        };
        assert!((line.onset - 0.03).abs() < 1e-9);
        assert_eq!(line.breakage_ratio(0.02), 0.0);
        assert!((line.breakage_ratio(0.2) - 2.093 * 0.17).abs() < 1e-9);
    }
}
