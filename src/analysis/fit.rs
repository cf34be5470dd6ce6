//! Least-squares lines, the fits behind the slope of b in phase II and the tangent moduli.

/// Least-squares line y = slope x + intercept through `points`. None with fewer than two points or no
/// spread in x.
pub fn line(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if !(sxx > 0.0) {
        return None;
    }
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let slope = sxy / sxx;
    Some((slope, my - slope * mx))
}

/// Least-squares line y = slope x through the origin: sum(x y) / sum(x^2). None without points or with
/// every x zero.
pub fn line_through_origin(points: &[(f64, f64)]) -> Option<f64> {
    let sxx: f64 = points.iter().map(|p| p.0 * p.0).sum();
    (sxx > 0.0).then(|| points.iter().map(|p| p.0 * p.1).sum::<f64>() / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_by_hand() {
        // (0, 1), (1, 3), (2, 5): y = 2x + 1 exactly.
        let (s, c) = line(&[(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)]).unwrap();
        assert!((s - 2.0).abs() < 1e-15 && (c - 1.0).abs() < 1e-15);
        // (1, 1), (2, 3): through the origin sum(xy)/sum(x^2) = 7/5.
        assert_eq!(line_through_origin(&[(1.0, 1.0), (2.0, 3.0)]), Some(1.4));
        assert!(line(&[(1.0, 1.0), (1.0, 2.0)]).is_none());
        assert!(line(&[(1.0, 1.0)]).is_none());
        assert!(line_through_origin(&[(0.0, 1.0)]).is_none());
    }
}
