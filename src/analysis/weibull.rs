//! Weibull statistics of strengths: the empirical survival probability by rank, the paper's linearised
//! regression ln(ln(1/Ps)) = m ln x - m ln x0 (its section 3), the maximum-likelihood fit with
//! profile-likelihood confidence intervals, goodness-of-fit statistics and parametric bootstraps.

use super::roots::{RootError, brent};
use rand::SeedableRng;
use rand_distr::{Distribution, Weibull};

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

/// ln Gamma(x) for x > 0: Lanczos' approximation (g = 7, 9 terms; relative error below 1e-13).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection keeps the series in its accurate range.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + G + 0.5;
    let sum: f64 = C[0] + (1..9).map(|k| C[k] / (x + k as f64)).sum::<f64>();
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// Quantile of the standard normal law (Acklam's rational approximation, relative error below 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        let q = (-2.0 * q.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail(p)
    } else if p > 1.0 - 0.02425 {
        -tail(1.0 - p)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// A two-parameter Weibull law, P_failure(x) = 1 - exp(-(x/x0)^m).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WeibullLaw {
    /// Modulus m.
    pub modulus: f64,
    /// Scale x0.
    pub scale: f64,
}

impl WeibullLaw {
    /// Failure probability at `x`.
    pub fn cdf(&self, x: f64) -> f64 {
        1.0 - (-(x / self.scale).powf(self.modulus)).exp()
    }

    /// Mean, x0 Gamma(1 + 1/m).
    pub fn mean(&self) -> f64 {
        self.scale * ln_gamma(1.0 + 1.0 / self.modulus).exp()
    }

    /// Standard deviation, x0 sqrt(Gamma(1 + 2/m) - Gamma(1 + 1/m)^2).
    pub fn std_dev(&self) -> f64 {
        let m = self.modulus;
        let g1 = ln_gamma(1.0 + 1.0 / m).exp();
        let g2 = ln_gamma(1.0 + 2.0 / m).exp();
        self.scale * (g2 - g1 * g1).sqrt()
    }

    /// The law of the given mean and standard deviation (the coefficient of variation fixes m, which it
    /// decreases monotonically; then the mean fixes x0). Errors for a coefficient of variation outside
    /// what m in [0.1, 1000] gives.
    pub fn from_mean_and_std_dev(mean: f64, std_dev: f64) -> Result<Self, String> {
        if !(mean > 0.0 && std_dev > 0.0 && mean.is_finite() && std_dev.is_finite()) {
            return Err(format!(
                "Weibull law of mean {mean} and standard deviation {std_dev}: both must be positive"
            ));
        }
        let cv = std_dev / mean;
        let law = |m: f64| WeibullLaw {
            modulus: m,
            scale: 1.0,
        };
        let r = brent(
            |lm: f64| -> Result<f64, RootError> {
                let l = law(lm.exp());
                Ok((l.std_dev() / l.mean()).ln() - cv.ln())
            },
            0.1f64.ln(),
            1000f64.ln(),
            1e-13,
            0.0,
            200,
        )
        .map_err(|e| format!("no Weibull law has the coefficient of variation {cv}: {e}"))?;
        let m = r.x.exp();
        Ok(WeibullLaw {
            modulus: m,
            scale: mean / law(m).mean(),
        })
    }

    /// `n` draws from the law.
    pub fn sample(&self, n: usize, rng: &mut impl rand::Rng) -> Vec<f64> {
        let d = Weibull::new(self.scale, self.modulus).expect("positive parameters");
        (0..n).map(|_| d.sample(rng)).collect()
    }
}

impl From<WeibullFit> for WeibullLaw {
    fn from(f: WeibullFit) -> Self {
        WeibullLaw {
            modulus: f.modulus,
            scale: f.scale,
        }
    }
}

/// Maximum-likelihood fit with profile-likelihood confidence intervals.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MaximumLikelihoodFit {
    /// The fitted law.
    pub law: WeibullLaw,
    /// Log-likelihood at the maximum (densities in the samples' unit).
    pub log_likelihood: f64,
    /// Confidence level of the intervals.
    pub confidence: f64,
    /// Interval of m: where the profile log-likelihood drops by chi2_1(confidence)/2.
    pub modulus_interval: (f64, f64),
    /// Interval of x0, likewise.
    pub scale_interval: (f64, f64),
}

/// The samples divided by their largest, so that (x/x_ref)^m never overflows, and ln of each.
struct Standardised {
    x_ref: f64,
    y: Vec<f64>,
    ln_y: Vec<f64>,
}

impl Standardised {
    fn new(samples: &[f64]) -> Result<Self, String> {
        if samples.len() < 2 {
            return Err(format!(
                "a Weibull fit needs at least 2 samples, got {}",
                samples.len()
            ));
        }
        if let Some(bad) = samples.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
            return Err(format!(
                "Weibull samples must be positive numbers, got {bad}"
            ));
        }
        let x_ref = samples.iter().copied().fold(0.0, f64::max);
        let y: Vec<f64> = samples.iter().map(|x| x / x_ref).collect();
        if y.iter().all(|v| *v == 1.0) {
            return Err("all Weibull samples are equal: the modulus is unbounded".into());
        }
        let ln_y = y.iter().map(|v| v.ln()).collect();
        Ok(Self { x_ref, y, ln_y })
    }

    fn n(&self) -> f64 {
        self.y.len() as f64
    }

    /// Log-likelihood at (m, scale lambda in standardised units), without the constant -n ln x_ref.
    fn log_likelihood(&self, m: f64, lambda: f64) -> f64 {
        let n = self.n();
        let sum_ln: f64 = self.ln_y.iter().sum();
        let sum_t: f64 = self.y.iter().map(|y| (y / lambda).powf(m)).sum();
        n * m.ln() - n * m * lambda.ln() + (m - 1.0) * sum_ln - sum_t
    }

    /// The scale maximising the likelihood at modulus m: lambda^m = mean(y^m).
    fn scale_at(&self, m: f64) -> f64 {
        (self.y.iter().map(|y| y.powf(m)).sum::<f64>() / self.n()).powf(1.0 / m)
    }

    /// The modulus maximising the likelihood at scale lambda (its score decreases in m).
    fn modulus_at(&self, lambda: f64) -> Result<f64, String> {
        let n = self.n();
        let score = |m: f64| -> Result<f64, RootError> {
            let (mut su, mut stu) = (0.0, 0.0);
            for ly in &self.ln_y {
                let u = ly - lambda.ln();
                su += u;
                stu += (m * u).exp() * u;
            }
            Ok(n / m + su - stu)
        };
        brent(score, 1e-2, 1e3, 1e-12, 0.0, 300)
            .map(|r| r.x)
            .map_err(|e| format!("Weibull likelihood at fixed scale: {e}"))
    }
}

/// The maximum-likelihood modulus of standardised samples: the root of the profile score
/// sum(y^m ln y) / sum(y^m) - 1/m - mean(ln y), which increases in m.
fn likelihood_modulus(s: &Standardised) -> Result<f64, String> {
    const M_MAX: f64 = 1e3;
    let mean_ln = s.ln_y.iter().sum::<f64>() / s.n();
    let score = |m: f64| -> Result<f64, RootError> {
        let (mut sw, mut swl) = (0.0, 0.0);
        for (y, ly) in s.y.iter().zip(&s.ln_y) {
            let w = y.powf(m);
            sw += w;
            swl += w * ly;
        }
        Ok(swl / sw - 1.0 / m - mean_ln)
    };
    if score(M_MAX)? < 0.0 {
        return Err(format!(
            "the Weibull samples scatter too little for a fit (modulus above {M_MAX}): check their units and values"
        ));
    }
    Ok(brent(score, 1e-2, M_MAX, 1e-12, 0.0, 300)
        .map_err(|e| format!("Weibull maximum likelihood: {e}"))?
        .x)
}

/// The maximum-likelihood law alone, without intervals (for bootstraps).
pub fn maximum_likelihood_law(samples: &[f64]) -> Result<WeibullLaw, String> {
    let s = Standardised::new(samples)?;
    let m = likelihood_modulus(&s)?;
    Ok(WeibullLaw {
        modulus: m,
        scale: s.scale_at(m) * s.x_ref,
    })
}

/// Maximum-likelihood fit of a two-parameter Weibull law. m solves the profile score equation
/// sum(x^m ln x) / sum(x^m) - 1/m - mean(ln x) = 0 (increasing in m, so Brent finds it on a bracket
/// unless the samples scatter so little that m > 1000, an error), then x0 = mean(x^m)^(1/m). Intervals at
/// `confidence` from the profile likelihood, which keeps its nominal coverage better than the Wald
/// (Fisher information) interval at the sample sizes of shell tests.
pub fn fit_maximum_likelihood(
    samples: &[f64],
    confidence: f64,
) -> Result<MaximumLikelihoodFit, String> {
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(format!("confidence = {confidence} must be in (0, 1)"));
    }
    let s = Standardised::new(samples)?;
    let m = likelihood_modulus(&s)?;
    let lambda = s.scale_at(m);
    let l_max = s.log_likelihood(m, lambda);
    let z = normal_quantile(0.5 + confidence / 2.0);
    let drop = z * z / 2.0;
    let profile_m = |mm: f64| s.log_likelihood(mm, s.scale_at(mm));
    let profile_lambda =
        |ll: f64| -> Result<f64, String> { Ok(s.log_likelihood(s.modulus_at(ll)?, ll)) };
    let modulus_interval = (
        likelihood_bound(|v| Ok(profile_m(v)), m, l_max - drop, 0.5)?,
        likelihood_bound(|v| Ok(profile_m(v)), m, l_max - drop, 2.0)?,
    );
    let scale_interval = (
        likelihood_bound(profile_lambda, lambda, l_max - drop, 0.9)? * s.x_ref,
        likelihood_bound(profile_lambda, lambda, l_max - drop, 1.0 / 0.9)? * s.x_ref,
    );
    let n = s.n();
    Ok(MaximumLikelihoodFit {
        law: WeibullLaw {
            modulus: m,
            scale: lambda * s.x_ref,
        },
        log_likelihood: l_max - n * s.x_ref.ln(),
        confidence,
        modulus_interval,
        scale_interval,
    })
}

/// Where the profile log-likelihood `profile` falls to `level`, starting from the maximum at `at` and
/// moving by the factor `step` until the level is bracketed.
fn likelihood_bound(
    profile: impl Fn(f64) -> Result<f64, String>,
    at: f64,
    level: f64,
    step: f64,
) -> Result<f64, String> {
    let mut far = at * step;
    for _ in 0..60 {
        if profile(far)? < level {
            let r = brent(
                |v: f64| -> Result<f64, String> { Ok(profile(v)? - level) },
                at,
                far,
                1e-12 * at,
                0.0,
                200,
            )?;
            return Ok(r.x);
        }
        far *= step;
    }
    Err(format!(
        "the Weibull likelihood does not fall to its confidence level beyond {at}"
    ))
}

/// Goodness of fit of a law to samples: the Kolmogorov-Smirnov distance D and the Anderson-Darling A^2.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct FitDistance {
    /// max |F_n(x) - F(x)|.
    pub kolmogorov_smirnov: f64,
    /// Anderson-Darling A^2 (weights the tails).
    pub anderson_darling: f64,
}

/// D and A^2 of `samples` against `law`.
pub fn fit_distance(samples: &[f64], law: &WeibullLaw) -> FitDistance {
    let mut x = samples.to_vec();
    x.sort_by(f64::total_cmp);
    let n = x.len() as f64;
    // ln F and ln(1 - F) = -t from t = (x/x0)^m directly: 1 - F computed as a difference would stop
    // at 1e-16 and cap the weight of a far upper outlier.
    let t: Vec<f64> = x
        .iter()
        .map(|v| (v / law.scale).powf(law.modulus))
        .collect();
    let f: Vec<f64> = t.iter().map(|t| -(-t).exp_m1()).collect();
    let ks = f
        .iter()
        .enumerate()
        .map(|(i, fi)| (fi - i as f64 / n).max((i as f64 + 1.0) / n - fi))
        .fold(0.0, f64::max);
    let k = f.len();
    let ad: f64 = (0..k)
        .map(|i| (2.0 * i as f64 + 1.0) * (f[i].max(f64::MIN_POSITIVE).ln() - t[k - 1 - i]))
        .sum::<f64>();
    FitDistance {
        kolmogorov_smirnov: ks,
        anderson_darling: -n - ad / n,
    }
}

/// A parametric bootstrap: `replicates` samples of the size of the data drawn from `law` (seeded), each
/// refitted by `fit`. Gives the spread of an estimator (its confidence interval by percentiles) and the
/// null distribution of a goodness-of-fit statistic when the law's parameters were themselves fitted
/// (Lilliefors' correction: the textbook KS and AD tables assume known parameters).
pub fn parametric_bootstrap<T: Send>(
    law: &WeibullLaw,
    n: usize,
    replicates: usize,
    seed: u64,
    fit: impl Fn(&[f64]) -> Option<T> + Sync,
) -> Vec<T> {
    use rayon::prelude::*;
    // One seeded stream per replicate: the result does not depend on the thread count.
    (0..replicates)
        .into_par_iter()
        .filter_map(|r| {
            let mut rng = rand::rngs::StdRng::seed_from_u64(
                seed ^ (r as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15),
            );
            fit(&law.sample(n, &mut rng))
        })
        .collect()
}

/// The basic bootstrap interval of a positive estimate `est` at `confidence` from its bootstrap
/// replicates `v`, taken on the log scale: (est^2 / q_hi, est^2 / q_lo). For the Weibull modulus the
/// ratio estimate / truth is a pivot (its law is free of the parameters), their difference is not: at 5
/// to 8 samples the raw-scale interval 2 est - q goes negative.
pub fn basic_interval(v: &mut [f64], est: f64, confidence: f64) -> (f64, f64) {
    let tail = (1.0 - confidence) / 2.0;
    (
        est * est / quantile(v, 1.0 - tail),
        est * est / quantile(v, tail),
    )
}

/// The bootstrap interval of the scale of `est` from replicates `boot` (each refitted from a sample of
/// `est`): m ln(x0_hat / x0) is a pivot (its law depends on neither parameter, since ln x = ln x0 + W/m
/// with W standard), so its replicate quantiles q give x0 in (x0_hat exp(-q_hi / m_hat),
/// x0_hat exp(-q_lo / m_hat)), exact up to the Monte-Carlo error at any sample size.
pub fn pivotal_scale_interval(
    boot: &[WeibullLaw],
    est: &WeibullLaw,
    confidence: f64,
) -> (f64, f64) {
    let tail = (1.0 - confidence) / 2.0;
    let mut p: Vec<f64> = boot
        .iter()
        .map(|b| b.modulus * (b.scale / est.scale).ln())
        .collect();
    (
        est.scale * (-quantile(&mut p, 1.0 - tail) / est.modulus).exp(),
        est.scale * (-quantile(&mut p, tail) / est.modulus).exp(),
    )
}

/// The `p`-quantile of `v` (linear interpolation between order statistics); `v` is sorted in place.
pub fn quantile(v: &mut [f64], p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let h = p * (v.len() - 1) as f64;
    let (i, frac) = (h.floor() as usize, h - h.floor());
    if i + 1 < v.len() {
        v[i] + frac * (v[i + 1] - v[i])
    } else {
        v[v.len() - 1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

#[cfg(test)]
mod likelihood_tests {
    use super::*;

    #[test]
    fn gamma_and_normal_quantile_by_hand() {
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-13);
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-13);
        assert!((ln_gamma(1.0)).abs() < 1e-14);
        assert!((normal_quantile(0.975) - 1.959_963_984_540_054).abs() < 1e-8);
        assert!((normal_quantile(0.5)).abs() < 1e-12);
        assert!((normal_quantile(0.001) + 3.090_232_306_167_813).abs() < 1e-8);
    }

    #[test]
    fn moments_round_trip() {
        // m = 1: exponential law, mean = sd = x0.
        let e = WeibullLaw {
            modulus: 1.0,
            scale: 3.0,
        };
        assert!((e.mean() - 3.0).abs() < 1e-12 && (e.std_dev() - 3.0).abs() < 1e-11);
        let l = WeibullLaw::from_mean_and_std_dev(122.5, 19.4).unwrap();
        assert!(
            (l.mean() - 122.5).abs() < 1e-9 && (l.std_dev() - 19.4).abs() < 1e-9,
            "{l:?}"
        );
        assert!(l.modulus > 7.0 && l.modulus < 8.0, "{l:?}");
    }

    #[test]
    fn maximum_likelihood_solves_the_score_equations() {
        let law = WeibullLaw {
            modulus: 7.2,
            scale: 130.0,
        };
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let x = law.sample(51, &mut rng);
        let f = fit_maximum_likelihood(&x, 0.95).unwrap();
        let (m, l) = (f.law.modulus, f.law.scale);
        // Both partial derivatives of the log-likelihood vanish at the fit.
        let n = x.len() as f64;
        let u: Vec<f64> = x.iter().map(|v| (v / l).ln()).collect();
        let dm = n / m + u.iter().sum::<f64>() - u.iter().map(|u| (m * u).exp() * u).sum::<f64>();
        let dl = -n * m / l + m / l * u.iter().map(|u| (m * u).exp()).sum::<f64>();
        assert!(dm.abs() < 1e-8 && dl.abs() < 1e-8, "{dm} {dl}");
        // The likelihood at the interval ends is lower by chi2_1(0.95)/2 = 1.92.
        let ll = |m: f64, l: f64| {
            x.iter()
                .map(|v| m.ln() - l.ln() + (m - 1.0) * (v / l).ln() - (v / l).powf(m))
                .sum::<f64>()
        };
        assert!((ll(m, l) - f.log_likelihood).abs() < 1e-8);
        let (m_lo, m_hi) = f.modulus_interval;
        assert!(m_lo < m && m < m_hi);
        let profile = |mm: f64| {
            let lam = (x.iter().map(|v| v.powf(mm)).sum::<f64>() / n).powf(1.0 / mm);
            ll(mm, lam)
        };
        for b in [m_lo, m_hi] {
            assert!(
                (f.log_likelihood - profile(b) - 1.920_729_4).abs() < 1e-5,
                "{b}"
            );
        }
    }

    /// Property: over many data sets of the paper's size (51 shells) drawn from a known law, the 95 %
    /// intervals of both fits contain the true m and x0 about 95 % of the time. The band [0.90, 0.99] is
    /// 4 standard errors of a 300-trial proportion wide on each side.
    #[test]
    fn intervals_cover_the_true_parameters() {
        let truth = WeibullLaw {
            modulus: 7.2,
            scale: 130.7,
        };
        let trials = 300;
        let mut covered = [0usize; 4];
        for t in 0..trials {
            let mut rng = rand::rngs::StdRng::seed_from_u64(1000 + t);
            let x = truth.sample(51, &mut rng);
            let f = fit_maximum_likelihood(&x, 0.95).unwrap();
            let inside = |(a, b): (f64, f64), v: f64| (a <= v && v <= b) as usize;
            covered[0] += inside(f.modulus_interval, truth.modulus);
            covered[1] += inside(f.scale_interval, truth.scale);
            let reg: WeibullLaw = fit_linearised(&x).unwrap().into();
            let boot: Vec<WeibullLaw> =
                parametric_bootstrap(&reg, x.len(), 400, t, |s| fit_linearised(s).map(Into::into));
            let mut ms: Vec<f64> = boot.iter().map(|b| b.modulus).collect();
            covered[2] += inside(basic_interval(&mut ms, reg.modulus, 0.95), truth.modulus);
            covered[3] += inside(pivotal_scale_interval(&boot, &reg, 0.95), truth.scale);
        }
        for (what, c) in ["MLE m", "MLE x0", "regression m", "regression x0"]
            .iter()
            .zip(covered)
        {
            let rate = c as f64 / trials as f64;
            assert!((0.90..=0.99).contains(&rate), "{what}: coverage {rate}");
        }
    }

    /// At the fewest shells a calibration accepts (5), the regression's bootstrap intervals keep their
    /// coverage (raw-scale basic intervals cover about 87 % there, and the one of m goes negative).
    #[test]
    fn regression_intervals_hold_at_five_samples() {
        let truth = WeibullLaw {
            modulus: 7.2,
            scale: 130.7,
        };
        let trials = 300;
        let mut covered = [0usize; 2];
        for t in 0..trials {
            let mut rng = rand::rngs::StdRng::seed_from_u64(5000 + t);
            let x = truth.sample(5, &mut rng);
            let reg: WeibullLaw = fit_linearised(&x).unwrap().into();
            let boot: Vec<WeibullLaw> =
                parametric_bootstrap(&reg, 5, 400, t, |s| fit_linearised(s).map(Into::into));
            let mut ms: Vec<f64> = boot.iter().map(|b| b.modulus).collect();
            let (lo, hi) = basic_interval(&mut ms, reg.modulus, 0.95);
            assert!(lo > 0.0);
            covered[0] += (lo <= 7.2 && 7.2 <= hi) as usize;
            let (lo, hi) = pivotal_scale_interval(&boot, &reg, 0.95);
            covered[1] += (lo <= 130.7 && 130.7 <= hi) as usize;
        }
        for (what, c) in ["m", "x0"].iter().zip(covered) {
            let rate = c as f64 / trials as f64;
            assert!((0.90..=0.99).contains(&rate), "{what}: coverage {rate}");
        }
    }

    #[test]
    fn large_samples_recover_the_law() {
        let truth = WeibullLaw {
            modulus: 7.2,
            scale: 92.4,
        };
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        let x = truth.sample(20_000, &mut rng);
        let f = fit_maximum_likelihood(&x, 0.95).unwrap();
        assert!(
            (f.law.modulus - 7.2).abs() < 0.1 && (f.law.scale - 92.4).abs() < 0.2,
            "{f:?}"
        );
        let d = fit_distance(&x, &truth);
        assert!(
            d.kolmogorov_smirnov < 0.015 && d.anderson_darling < 2.5,
            "{d:?}"
        );
        let wrong = WeibullLaw {
            modulus: 4.0,
            scale: 92.4,
        };
        let dw = fit_distance(&x, &wrong);
        assert!(
            dw.kolmogorov_smirnov > 0.05 && dw.anderson_darling > 50.0,
            "{dw:?}"
        );
    }

    #[test]
    fn bad_samples_are_refused() {
        assert!(fit_maximum_likelihood(&[1.0], 0.95).is_err());
        assert!(
            fit_maximum_likelihood(&[1.0, -2.0, 3.0], 0.95)
                .unwrap_err()
                .contains("positive")
        );
        assert!(
            fit_maximum_likelihood(&[2.0, 2.0, 2.0], 0.95)
                .unwrap_err()
                .contains("equal")
        );
    }
}
