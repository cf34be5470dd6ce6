//! Detections against the truth of a rendered image (the CSV `voxelize` writes): detection rate, false
//! positives, axis and position errors, and the |cos alpha| distributions.

use super::{Detection, Zone};
use crate::io::Table;
use crate::math::DVec3;
use std::path::Path;

/// One shell of a truth CSV.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TruthShell {
    /// Tube index in the sample.
    pub tube: usize,
    /// Centre, m.
    pub centre: DVec3,
    /// Unit axis.
    pub axis: DVec3,
    /// Cut by the image boundary.
    pub cut: bool,
    /// In the image.
    pub kept: bool,
}

/// Reads a truth CSV (columns tube, x_m, y_m, z_m, axis_x, axis_y, axis_z, cut, kept) with the
/// project's CSV reader; the error names the file and the missing column or the row.
pub fn read_truth(path: &Path) -> Result<Vec<TruthShell>, String> {
    let hint = |e: String| format!("{e}: give the truth CSV that voxelize writes");
    let table = Table::read(path).map_err(hint)?;
    let names = [
        "tube", "x_m", "y_m", "z_m", "axis_x", "axis_y", "axis_z", "cut", "kept",
    ];
    let cols: Vec<Vec<f64>> = names
        .iter()
        .map(|n| table.column(n))
        .collect::<Result<_, _>>()
        .map_err(hint)?;
    (0..cols[0].len())
        .map(|r| {
            let v: Vec<f64> = cols.iter().map(|c| c[r]).collect();
            if !v.iter().all(|x| x.is_finite()) {
                return Err(format!(
                    "{}: row {}: not a finite number",
                    path.display(),
                    r + 2
                ));
            }
            Ok(TruthShell {
                tube: v[0] as usize,
                centre: DVec3::new(v[1], v[2], v[3]),
                axis: DVec3::new(v[4], v[5], v[6]).normalize(),
                cut: v[7] != 0.0,
                kept: v[8] != 0.0,
            })
        })
        .collect()
}

/// How one truth shell was found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Match {
    /// The truth shell.
    pub truth: TruthShell,
    /// Counted in the detection rate: in the image, not cut by its boundary, centre in the zone.
    pub countable: bool,
    /// Index of the matching detection.
    pub detection: Option<usize>,
    /// Angle between the axes, degrees.
    pub axis_error_deg: f64,
    /// Distance between the centres, voxels.
    pub position_error_voxels: f64,
}

/// The comparison's figures.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Comparison {
    /// Shells counted in the rate.
    pub countable: usize,
    /// Of those, detected.
    pub detected_countable: usize,
    /// detected_countable / countable.
    pub detection_rate: f64,
    /// Cut shells (in the image) that were detected too.
    pub detected_cut: usize,
    /// Detections matching no shell of the image.
    pub false_positives: usize,
    /// Median axis error over the detected countable shells, degrees.
    pub median_axis_error_deg: f64,
    /// Largest axis error, degrees.
    pub max_axis_error_deg: f64,
    /// Median centre error, voxels.
    pub median_position_error_voxels: f64,
    /// Largest centre error, voxels.
    pub max_position_error_voxels: f64,
    /// Total-variation distance between the |cos alpha| histograms (the pdf's bins) of the detected
    /// countable shells and of all countable shells: the fraction of shells that would have to change
    /// bin, 0 for equal histograms. (A Kolmogorov-Smirnov distance would not do: deposits hold many
    /// shells exactly flat or upright, and a tenth of a degree of error splits such an atom.)
    pub abs_cos_histogram_distance: f64,
    /// Mean |cos alpha| of the detected countable shells minus that of all countable shells.
    pub mean_abs_cos_difference: f64,
}

/// Matches `detections` to `truth`: each shell in the image takes the nearest free detection within
/// `max_distance`, closest pairs first; the |cos alpha| histograms have `bins` bins.
pub fn compare(
    detections: &[Detection],
    truth: &[TruthShell],
    zone: &Zone,
    voxel: f64,
    max_distance: f64,
    bins: usize,
) -> (Vec<Match>, Comparison) {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (t, s) in truth.iter().enumerate().filter(|(_, s)| s.kept) {
        for (d, det) in detections.iter().enumerate() {
            let dist = (det.centre - s.centre).length();
            if dist <= max_distance {
                pairs.push((dist, t, d));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut of_truth = vec![None; truth.len()];
    let mut used = vec![false; detections.len()];
    for (_, t, d) in pairs {
        if of_truth[t].is_none() && !used[d] {
            of_truth[t] = Some(d);
            used[d] = true;
        }
    }
    let matches: Vec<Match> = truth
        .iter()
        .zip(&of_truth)
        .map(|(s, &d)| {
            let (axis_error_deg, position_error_voxels) = d.map_or((f64::NAN, f64::NAN), |d| {
                let det = &detections[d];
                let c = det.axis.dot(s.axis).abs().min(1.0);
                (
                    c.acos().to_degrees(),
                    (det.centre - s.centre).length() / voxel,
                )
            });
            Match {
                truth: *s,
                countable: s.kept && !s.cut && zone.contains(s.centre),
                detection: d,
                axis_error_deg,
                position_error_voxels,
            }
        })
        .collect();
    let found: Vec<&Match> = matches
        .iter()
        .filter(|m| m.countable && m.detection.is_some())
        .collect();
    let countable = matches.iter().filter(|m| m.countable).count();
    let stat = |f: fn(&Match) -> f64| -> (f64, f64) {
        let v: Vec<f64> = found.iter().map(|m| f(m)).collect();
        if v.is_empty() {
            return (f64::NAN, f64::NAN);
        }
        (
            crate::math::median(&v),
            v.iter().copied().fold(f64::MIN, f64::max),
        )
    };
    let (median_axis_error_deg, max_axis_error_deg) = stat(|m| m.axis_error_deg);
    let (median_position_error_voxels, max_position_error_voxels) =
        stat(|m| m.position_error_voxels);
    let abs_cos = |a: DVec3| a.z.abs().min(1.0);
    let detected_cos: Vec<f64> = found
        .iter()
        .map(|m| abs_cos(detections[m.detection.unwrap()].axis))
        .collect();
    let truth_cos: Vec<f64> = matches
        .iter()
        .filter(|m| m.countable)
        .map(|m| abs_cos(m.truth.axis))
        .collect();
    let comparison = Comparison {
        countable,
        detected_countable: found.len(),
        detection_rate: found.len() as f64 / countable.max(1) as f64,
        detected_cut: matches
            .iter()
            .filter(|m| m.truth.cut && m.detection.is_some())
            .count(),
        false_positives: used.iter().filter(|u| !**u).count(),
        median_axis_error_deg,
        max_axis_error_deg,
        median_position_error_voxels,
        max_position_error_voxels,
        abs_cos_histogram_distance: histogram_distance(&detected_cos, &truth_cos, bins),
        mean_abs_cos_difference: mean(&detected_cos) - mean(&truth_cos),
    };
    (matches, comparison)
}

/// Mean of a slice (NaN when empty).
fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Total-variation distance between the histograms of `a` and `b` over `bins` equal bins of [0, 1]:
/// half the sum of the differences of the bin fractions. NaN when a sample is empty.
pub fn histogram_distance(a: &[f64], b: &[f64], bins: usize) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::NAN;
    }
    let fractions = |v: &[f64]| {
        let mut h = vec![0.0; bins];
        for &x in v {
            h[((x * bins as f64) as usize).min(bins - 1)] += 1.0 / v.len() as f64;
        }
        h
    };
    let (ha, hb) = (fractions(a), fractions(b));
    0.5 * ha.iter().zip(&hb).map(|(x, y)| (x - y).abs()).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_distance_of_hand_samples() {
        assert_eq!(
            histogram_distance(&[0.01, 0.5, 1.0], &[0.02, 0.55, 0.95], 10),
            0.0
        );
        assert_eq!(histogram_distance(&[0.1, 0.2], &[0.5, 0.6], 10), 1.0);
        // Fractions (1/2, 1/2) against (1/4, 3/4) over two bins: half of 1/4 + 1/4.
        let d = histogram_distance(&[0.1, 0.9], &[0.2, 0.6, 0.7, 0.8], 2);
        assert!((d - 0.25).abs() < 1e-12, "{d}");
    }
}
