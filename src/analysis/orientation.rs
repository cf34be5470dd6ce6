//! Orientation of tube axes relative to the vertical (the loading direction): |cos alpha| statistics.

use crate::math::DVec3;

/// Histogram density of |cos alpha| over [0, 1] in `bins` equal bins, normalised so that it integrates
/// to 1 (axes uniform on the sphere give a density of 1 everywhere). Returns (bin centre, density).
pub fn abs_cos_pdf(axes: &[DVec3], vertical: DVec3, bins: usize) -> Vec<(f64, f64)> {
    let mut counts = vec![0usize; bins];
    for a in axes {
        let c = (a.normalize().dot(vertical.normalize())).abs().min(1.0);
        counts[((c * bins as f64) as usize).min(bins - 1)] += 1;
    }
    let n = axes.len().max(1) as f64;
    counts
        .iter()
        .enumerate()
        .map(|(k, &c)| ((k as f64 + 0.5) / bins as f64, c as f64 * bins as f64 / n))
        .collect()
}

/// Summary of axis orientations.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct OrientationStats {
    /// Number of axes.
    pub count: usize,
    /// Mean |cos alpha| (1/2 for axes uniform on the sphere).
    pub mean_abs_cos: f64,
    /// Order parameter <P2(cos alpha)> = <(3 cos^2 alpha - 1)/2>: 1 all vertical, -1/2 all horizontal,
    /// 0 isotropic.
    pub order_parameter: f64,
    /// Fraction with |cos alpha| >= cos 30 deg (near vertical).
    pub fraction_near_vertical: f64,
    /// Fraction with |cos alpha| <= cos 60 deg (near horizontal).
    pub fraction_near_horizontal: f64,
}

/// Orientation statistics of `axes` with respect to `vertical`.
pub fn orientation_stats(axes: &[DVec3], vertical: DVec3) -> OrientationStats {
    let n = axes.len().max(1) as f64;
    let cos: Vec<f64> = axes
        .iter()
        .map(|a| a.normalize().dot(vertical.normalize()).abs())
        .collect();
    let frac = |f: &dyn Fn(f64) -> bool| cos.iter().filter(|&&c| f(c)).count() as f64 / n;
    OrientationStats {
        count: axes.len(),
        mean_abs_cos: cos.iter().sum::<f64>() / n,
        order_parameter: cos.iter().map(|c| 1.5 * c * c - 0.5).sum::<f64>() / n,
        fraction_near_vertical: frac(&|c| c >= 30f64.to_radians().cos()),
        fraction_near_horizontal: frac(&|c| c <= 60f64.to_radians().cos()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pdf_and_stats_by_hand() {
        let axes = [DVec3::Z, -DVec3::Z, DVec3::X, DVec3::new(1.0, 0.0, 1.0)];
        let pdf = abs_cos_pdf(&axes, DVec3::Z, 4);
        // |cos| = 1, 1, 0, 0.7071: bins [0,.25) 1, [.5,.75) 1, [.75,1] 2; density = count * 4 / 4.
        assert_eq!(
            pdf,
            vec![(0.125, 1.0), (0.375, 0.0), (0.625, 1.0), (0.875, 2.0)]
        );
        let s = orientation_stats(&axes, DVec3::Z);
        assert!((s.mean_abs_cos - (2.0 + 0.5f64.sqrt()) / 4.0).abs() < 1e-12);
        assert!((s.order_parameter - (1.0 + 1.0 - 0.5 + 0.25) / 4.0).abs() < 1e-12);
        assert_eq!(s.fraction_near_vertical, 0.5);
        assert_eq!(s.fraction_near_horizontal, 0.25);
    }
}
