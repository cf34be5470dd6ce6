//! Weibull statistics of strengths: the empirical survival probability by rank and the paper's
//! linearised regression ln(ln(1/Ps)) = m ln x - m ln x0 (its section 3).

/// A fitted two-parameter Weibull law, P_failure(x) = 1 - exp(-(x/x0)^m).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct WeibullFit {
    /// Modulus m.
    pub modulus: f64,
    /// Scale x0, in the unit of the samples.
    pub scale: f64,
    /// Coefficient of determination of the linearised regression.
    pub r_squared: f64,
}

impl WeibullFit {
    /// Failure probability at `x`.
    pub fn cdf(&self, x: f64) -> f64 {
        1.0 - (-(x / self.scale).powf(self.modulus)).exp()
    }
}

/// Survival probability of the i-th smallest of n samples (0-based), Hazen's estimator
/// Ps = 1 - (i + 1/2) / n: unbiased for the median and never 0 or 1, so ln(ln(1/Ps)) stays finite.
pub fn hazen_survival(i: usize, n: usize) -> f64 {
    1.0 - (i as f64 + 0.5) / n as f64
}

/// The linearised points (ln x, ln ln(1/Ps)) of `samples`, sorted.
pub fn linearised_points(samples: &[f64]) -> Vec<(f64, f64)> {
    let mut x: Vec<f64> = samples.iter().copied().filter(|v| *v > 0.0).collect();
    x.sort_by(f64::total_cmp);
    let n = x.len();
    x.iter()
        .enumerate()
        .map(|(i, &v)| (v.ln(), (1.0 / hazen_survival(i, n)).ln().ln()))
        .collect()
}

/// Least-squares fit of the linearised points: slope m, intercept -m ln x0. None with fewer than two
/// distinct positive samples.
pub fn fit_linearised(samples: &[f64]) -> Option<WeibullFit> {
    let p = linearised_points(samples);
    let n = p.len() as f64;
    if p.len() < 2 {
        return None;
    }
    let (mx, my) = (
        p.iter().map(|q| q.0).sum::<f64>() / n,
        p.iter().map(|q| q.1).sum::<f64>() / n,
    );
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let syy: f64 = p.iter().map(|q| (q.1 - my).powi(2)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let m = sxy / sxx;
    let intercept = my - m * mx;
    Some(WeibullFit {
        modulus: m,
        scale: (-intercept / m).exp(),
        r_squared: sxy * sxy / (sxx * syy),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Weibull};

    #[test]
    fn hazen_by_hand() {
        // n = 4: Ps = 7/8, 5/8, 3/8, 1/8.
        let ps: Vec<f64> = (0..4).map(|i| hazen_survival(i, 4)).collect();
        assert_eq!(ps, vec![0.875, 0.625, 0.375, 0.125]);
    }

    #[test]
    fn exact_quantiles_give_the_law_back() {
        // Samples at the Hazen quantiles of m = 7.2, x0 = 190 lie exactly on the line.
        let (m, x0) = (7.2, 190.0);
        let n = 51;
        let x: Vec<f64> = (0..n)
            .map(|i| x0 * (1.0 / hazen_survival(i, n)).ln().powf(1.0 / m))
            .collect();
        let f = fit_linearised(&x).unwrap();
        assert!(
            (f.modulus - m).abs() < 1e-9 && (f.scale - x0).abs() < 1e-9,
            "{f:?}"
        );
        assert!((f.r_squared - 1.0).abs() < 1e-12);
        assert!((f.cdf(x0) - (1.0 - (-1.0f64).exp())).abs() < 1e-12);
    }

    #[test]
    fn random_draws_recover_modulus_and_scale() {
        let law = Weibull::new(190.0, 7.2).unwrap();
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let x: Vec<f64> = (0..5000).map(|_| law.sample(&mut rng)).collect();
        let f = fit_linearised(&x).unwrap();
        assert!((f.modulus - 7.2).abs() < 0.3, "{f:?}");
        assert!((f.scale - 190.0).abs() < 2.0, "{f:?}");
    }
}
