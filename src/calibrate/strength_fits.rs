//! The Weibull statistics of measured shell strengths: both fits, their intervals and goodness of fit.

use crate::analysis::weibull::{
    FitDistance, MaximumLikelihoodFit, WeibullLaw, basic_interval, fit_distance, fit_linearised,
    fit_maximum_likelihood, maximum_likelihood_law, parametric_bootstrap, pivotal_scale_interval,
};
use serde::Serialize;

/// The survival estimator, as written in reports.
pub const SURVIVAL_ESTIMATOR: &str =
    "Hazen: Ps(i) = 1 - (i - 1/2)/n, i = 1..n by increasing strength";

/// The paper's linearised least-squares fit with parametric-bootstrap intervals.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct RegressionFit {
    /// The fitted law.
    pub law: WeibullLaw,
    /// Coefficient of determination of the line.
    pub r_squared: f64,
    /// Interval of m: basic bootstrap on the log scale (m^2 / q_hi, m^2 / q_lo of the refitted moduli).
    pub modulus_interval: (f64, f64),
    /// Interval of x0: bootstrap of the pivot m ln(x0_hat / x0).
    pub scale_interval: (f64, f64),
}

/// Goodness of fit of the maximum-likelihood law, with p-values from a parametric bootstrap that
/// refits every replicate (so that the fitted parameters are accounted for, as Lilliefors showed).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct GoodnessOfFit {
    /// Distances of the data to the fitted law.
    pub distance: FitDistance,
    /// (Replicates with a distance at least as large + 1) / (replicates + 1), Kolmogorov-Smirnov.
    pub kolmogorov_smirnov_p_value: f64,
    /// The same for Anderson-Darling.
    pub anderson_darling_p_value: f64,
}

/// Everything fitted on one set of strengths.
#[derive(Clone, Debug, Serialize)]
pub struct StrengthFits {
    /// Number of samples.
    pub n: usize,
    /// Sample mean, N.
    pub mean: f64,
    /// Sample standard deviation, N.
    pub std_dev: f64,
    /// How the survival probability of each sample is estimated.
    pub survival_estimator: &'static str,
    /// Linearised regression.
    pub regression: RegressionFit,
    /// Maximum likelihood, profile-likelihood intervals.
    pub maximum_likelihood: MaximumLikelihoodFit,
    /// Goodness of fit of the maximum-likelihood law.
    pub goodness_of_fit: GoodnessOfFit,
    /// Bootstrap replicates and seed used.
    pub bootstrap: (usize, u64),
}

/// Fits `x` both ways at `confidence`, bootstraps with `replicates` draws from `seed`.
pub fn fit_strengths(
    x: &[f64],
    confidence: f64,
    replicates: usize,
    seed: u64,
) -> Result<StrengthFits, String> {
    let mle = fit_maximum_likelihood(x, confidence)?;
    let line =
        fit_linearised(x).ok_or("the linearised Weibull fit needs two distinct strengths")?;
    let reg_law: WeibullLaw = line.into();
    let boot: Vec<WeibullLaw> = parametric_bootstrap(&reg_law, x.len(), replicates, seed, |s| {
        fit_linearised(s).map(Into::into)
    });
    let mut moduli: Vec<f64> = boot.iter().map(|b| b.modulus).collect();
    let regression = RegressionFit {
        law: reg_law,
        r_squared: line.r_squared,
        modulus_interval: basic_interval(&mut moduli, reg_law.modulus, confidence),
        scale_interval: pivotal_scale_interval(&boot, &reg_law, confidence),
    };
    let distance = fit_distance(x, &mle.law);
    let null = parametric_bootstrap(&mle.law, x.len(), replicates, seed ^ 0xD15, |s| {
        maximum_likelihood_law(s).ok().map(|l| fit_distance(s, &l))
    });
    if null.len() < replicates {
        return Err(format!(
            "{} of {replicates} goodness-of-fit bootstrap replicates could not be fitted",
            replicates - null.len()
        ));
    }
    // (k + 1) / (N + 1): the data set counts as one draw of the null, so p is never 0.
    let share = |pick: fn(&FitDistance) -> f64| {
        (null.iter().filter(|d| pick(d) >= pick(&distance)).count() + 1) as f64
            / (null.len() + 1) as f64
    };
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let std_dev = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
    Ok(StrengthFits {
        n,
        mean,
        std_dev,
        survival_estimator: SURVIVAL_ESTIMATOR,
        regression,
        maximum_likelihood: mle,
        goodness_of_fit: GoodnessOfFit {
            distance,
            kolmogorov_smirnov_p_value: share(|d| d.kolmogorov_smirnov),
            anderson_darling_p_value: share(|d| d.anderson_darling),
        },
        bootstrap: (replicates, seed),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn both_fits_bracket_the_true_law_and_accept_it() {
        let truth = WeibullLaw {
            modulus: 7.2,
            scale: 130.7,
        };
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let x = truth.sample(51, &mut rng);
        let f = fit_strengths(&x, 0.95, 500, 1).unwrap();
        let inside = |(a, b): (f64, f64), v: f64| a <= v && v <= b;
        assert!(inside(f.maximum_likelihood.modulus_interval, 7.2), "{f:?}");
        assert!(inside(f.maximum_likelihood.scale_interval, 130.7), "{f:?}");
        assert!(inside(f.regression.modulus_interval, 7.2), "{f:?}");
        assert!(inside(f.regression.scale_interval, 130.7), "{f:?}");
        assert!(f.goodness_of_fit.kolmogorov_smirnov_p_value > 0.05, "{f:?}");
        // Strengths from another law (uniform) are rejected by Anderson-Darling.
        let u: Vec<f64> = (0..200).map(|i| 50.0 + i as f64).collect();
        let g = fit_strengths(&u, 0.95, 500, 1).unwrap();
        assert!(g.goodness_of_fit.anderson_darling_p_value < 0.05, "{g:?}");
    }
}
