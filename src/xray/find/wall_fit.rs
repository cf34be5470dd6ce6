//! Local refinement of a candidate: the pose of the shell fitted to its wall in the full-resolution
//! image.
//!
//! The paper's error E is a count, flat over a few voxels around the best pose (the search rings sit
//! well inside the wall), so minimising it alone places a shell anywhere on that plateau. The pose is
//! fitted to the wall instead, and E then judges it:
//! 1. rays from the axis estimate, at stations along it, find the inner wall (the first run of solid):
//!    the inner surface belongs to the shell alone, since no neighbour can enter its hollow;
//! 2. a circle fitted to each station's inner points (algebraic fit, outliers beyond three median
//!    deviations dropped) gives a point of the axis;
//! 3. a line fitted through those points gives the axis and the centre across it;
//! 4. lines parallel to the axis through the middle of the wall find the two end faces, which place the
//!    centre along it.
//!
//! Runs of at least a quarter of the wall thickness count as solid or void, so isolated noise voxels
//! neither start nor end a wall.

use super::{PoseError, ShellShape};
use crate::math::{DMat3, DVec3, median, symmetric_eigen};
use crate::xray::BinaryVolume;
use crate::xray::find::zone::voxel_at;

/// Stations along the axis for the circle fits.
const STATIONS: usize = 7;
/// Rays per station.
const RAYS: usize = 32;
/// Lines parallel to the axis for the end faces.
const END_LINES: usize = 16;

/// A fitted pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallFit {
    /// Centre, m.
    pub centre: DVec3,
    /// Unit axis.
    pub axis: DVec3,
    /// Mean inner radius of the fitted circles, m.
    pub inner_radius: f64,
}

/// What a step found along a sampled line: solid, void, or out of the image.
fn sample(volume: &BinaryVolume, p: DVec3) -> Option<bool> {
    voxel_at(volume, p).map(|[i, j, k]| volume.get(i, j, k))
}

/// Marches from `start` along unit `dir` in steps of `step` up to `reach`, and returns the distance at
/// which the first run of at least `run` samples of state `want` begins (mid-way between the last
/// sample of the other state and the run's first). Outside the image the samples are `outside`, or the
/// march gives up when that is None. None when no such run is met.
#[allow(clippy::too_many_arguments)] // one marching routine for rays and end lines
fn first_run(
    volume: &BinaryVolume,
    start: DVec3,
    dir: DVec3,
    step: f64,
    reach: f64,
    run: usize,
    want: bool,
    outside: Option<bool>,
) -> Option<f64> {
    let n = (reach / step).ceil() as usize;
    let mut count = 0usize;
    for m in 0..=n {
        let s = m as f64 * step;
        let v = sample(volume, start + s * dir).or(outside)?;
        if v == want {
            count += 1;
            if count >= run {
                let first = m + 1 - run;
                return Some((first as f64 - 0.5).max(0.0) * step);
            }
        } else {
            count = 0;
        }
    }
    None
}

/// A circle in a station plane: centre (in the plane's axes) and radius, m.
type Circle = ((f64, f64), f64);

/// Algebraic (Kasa) circle fit of 2D points, None when singular.
fn fit_circle(points: &[(f64, f64)]) -> Option<Circle> {
    // x^2 + y^2 = 2 a x + 2 b y + c, least squares in (a, b, c).
    let mut m = DMat3::ZERO;
    let mut rhs = DVec3::ZERO;
    for &(x, y) in points {
        let row = DVec3::new(2.0 * x, 2.0 * y, 1.0);
        m += DMat3::from_cols(row * row.x, row * row.y, row * row.z);
        rhs += row * (x * x + y * y);
    }
    if m.determinant().abs() < 1e-30 {
        return None;
    }
    let s = m.inverse() * rhs;
    let r2 = s.z + s.x * s.x + s.y * s.y;
    (r2 > 0.0).then(|| ((s.x, s.y), r2.sqrt()))
}

/// Circle fit that drops the points farther than three median absolute deviations (and a voxel) from
/// the fit and refits, three times, so that one wild point that skews the first fit is still dropped.
fn robust_circle(points: &[(f64, f64)], voxel: f64) -> Option<Circle> {
    let mut fit = fit_circle(points)?;
    for _ in 0..3 {
        let ((a, b), r) = fit;
        let res: Vec<f64> = points
            .iter()
            .map(|&(x, y)| (((x - a).powi(2) + (y - b).powi(2)).sqrt() - r).abs())
            .collect();
        let cut = (3.0 * median(&res)).max(voxel);
        let keep: Vec<(f64, f64)> = points
            .iter()
            .zip(&res)
            .filter(|&(_, &e)| e <= cut)
            .map(|(&p, _)| p)
            .collect();
        if keep.len() < points.len() / 2 {
            return None;
        }
        fit = fit_circle(&keep)?;
    }
    Some(fit)
}

/// One pass: circles, axis line, end faces. None when too few rays or stations succeed.
fn fit_pass(
    volume: &BinaryVolume,
    shell: &ShellShape,
    centre: DVec3,
    axis: DVec3,
) -> Option<WallFit> {
    let h = volume.voxel_size;
    let step = 0.5 * h;
    let t = shell.wall_thickness;
    let run = ((0.25 * t / step).ceil() as usize).max(2);
    let (u, v) = axis.any_orthonormal_pair();
    let r_start = 0.3 * shell.inner_radius();
    let reach = shell.outer_radius() + t - r_start;
    let mut axis_points: Vec<DVec3> = Vec::with_capacity(STATIONS);
    let mut radii: Vec<f64> = Vec::with_capacity(STATIONS);
    for k in 0..STATIONS {
        let s = shell.length * 0.35 * (2.0 * k as f64 / (STATIONS - 1) as f64 - 1.0);
        let q = centre + s * axis;
        let points: Vec<(f64, f64)> = (0..RAYS)
            .filter_map(|j| {
                let th = std::f64::consts::TAU * j as f64 / RAYS as f64;
                let (c, sn) = (th.cos(), th.sin());
                let dir = c * u + sn * v;
                let r = r_start
                    + first_run(volume, q + r_start * dir, dir, step, reach, run, true, None)?;
                Some((r * c, r * sn))
            })
            .collect();
        if points.len() < RAYS / 2 {
            continue;
        }
        if let Some(((a, b), r)) = robust_circle(&points, h) {
            axis_points.push(q + a * u + b * v);
            radii.push(r);
        }
    }
    if axis_points.len() < 3 {
        return None;
    }
    let mean = axis_points.iter().sum::<DVec3>() / axis_points.len() as f64;
    let mut cov = DMat3::ZERO;
    for p in &axis_points {
        let d = *p - mean;
        cov += DMat3::from_cols(d * d.x, d * d.y, d * d.z);
    }
    let (_, vecs) = symmetric_eigen(cov);
    let mut new_axis = vecs.z_axis.normalize();
    if new_axis.dot(axis) < 0.0 {
        new_axis = -new_axis;
    }
    let inner = radii.iter().sum::<f64>() / radii.len() as f64;
    let centre = mean + along_offset(volume, shell, mean, new_axis, inner, run);
    Some(WallFit {
        centre,
        axis: new_axis,
        inner_radius: inner,
    })
}

/// Longest column of shells end to end on one axis that the end lines follow, in shell lengths.
pub const MAX_COLUMN: usize = 16;

/// Shift of `centre` along `axis` that centres it between the two end faces, found on lines through the
/// middle of the wall (`inner` + t/2). The ends are medians over the lines, so a neighbour against part
/// of an end does not move it. When the wall runs on for longer than a shell, the shell is one of a
/// column of n shells end to end on the same axis (upright shells stack so): the shells of the column
/// are then at L/2, 3L/2, ... from its lower end, and the centre moves to the nearest of them, so seeds
/// all along a column find each of its shells rather than the junctions between them. Outside the image
/// counts as void, so a shell on the image's floor (a deposit imaged with a thin margin) has its end
/// there. In a column the junctions are looked for first ([`junction_offset`]): shells stacked with a
/// tilt meet at an angle and the end lines then stop at different junctions. Zero when no line finds an
/// end (a column longer than [`MAX_COLUMN`] shells).
fn along_offset(
    volume: &BinaryVolume,
    shell: &ShellShape,
    centre: DVec3,
    axis: DVec3,
    inner: f64,
    run: usize,
) -> DVec3 {
    let (u, v) = axis.any_orthonormal_pair();
    let r_mid = inner + 0.5 * shell.wall_thickness;
    let (step, len) = (volume.voxel_size, shell.length);
    let reach = MAX_COLUMN as f64 * len;
    let run = run.div_ceil(2).max(2);
    let (mut plus, mut minus) = (Vec::new(), Vec::new());
    for j in 0..END_LINES {
        let th = std::f64::consts::TAU * (j as f64 + 0.5) / END_LINES as f64;
        let p = centre + r_mid * (th.cos() * u + th.sin() * v);
        if let Some(s) = first_run(volume, p, axis, step, reach, run, false, Some(false)) {
            plus.push(s);
        }
        if let Some(s) = first_run(volume, p, -axis, step, reach, run, false, Some(false)) {
            minus.push(s);
        }
    }
    if plus.is_empty() || minus.is_empty() {
        return DVec3::ZERO;
    }
    let (p, m) = (median(&plus), median(&minus));
    let shells = ((p + m) / len).round().max(1.0);
    if shells > 1.0
        && let Some(shift) = junction_offset(volume, shell, centre, axis, inner)
    {
        return shift * axis;
    }
    // The k-th shell of the column is centred at -m + (k + 1/2) L; take the one nearest the centre.
    let k = ((m - 0.5 * len) / len).round().clamp(0.0, shells - 1.0);
    let shift = if shells == 1.0 {
        0.5 * (p - m)
    } else {
        -m + (k + 0.5) * len
    };
    shift * axis
}

/// Shift along `axis` that centres the shell between the two junctions or free ends nearest `centre`,
/// found on a profile of the inner wall along the axis. At stations one voxel apart over three lengths,
/// rays find the inner wall and a circle is fitted to it. Within the shell the circles line up on one
/// centre and radius (the medians of the middle stations); past a free end the rays find no wall, and
/// past a junction they find the neighbour's wall, off-centre (stacked shells are offset across the
/// axis) or in the groove that the sectors' rounded edges leave where two shells meet. A station whose
/// circle is missing or departs by more than 6 % of the wall (and a voxel) is flagged, and two flagged
/// stations in a row make an end. Runs of two voxels count as wall, so noise does not. None unless an end lies on each side about a length apart.
fn junction_offset(
    volume: &BinaryVolume,
    shell: &ShellShape,
    centre: DVec3,
    axis: DVec3,
    inner: f64,
) -> Option<f64> {
    let (h, t, len) = (volume.voxel_size, shell.wall_thickness, shell.length);
    let (u, v) = axis.any_orthonormal_pair();
    let (r0, r1) = (inner - 0.25 * t, inner + 0.6 * t);
    let stations = (3.0 * len / h).round() as usize;
    // (s, circle), the circle None when too few rays find a wall.
    let profile: Vec<(f64, Option<Circle>)> = (0..=stations)
        .map(|i| {
            let s = -1.5 * len + i as f64 * h;
            let q = centre + s * axis;
            let points: Vec<(f64, f64)> = (0..END_LINES)
                .filter_map(|j| {
                    let th = std::f64::consts::TAU * j as f64 / END_LINES as f64;
                    let dir = th.cos() * u + th.sin() * v;
                    let found = first_run(
                        volume,
                        q + r0 * dir,
                        dir,
                        0.5 * h,
                        r1 - r0,
                        4,
                        true,
                        Some(false),
                    )?;
                    let r = r0 + found;
                    Some((r * th.cos(), r * th.sin()))
                })
                .collect();
            let circle = (points.len() >= END_LINES * 3 / 4)
                .then(|| fit_circle(&points))
                .flatten();
            (s, circle)
        })
        .collect();
    let middle: Vec<Circle> = profile
        .iter()
        .filter(|p| p.0.abs() < 0.25 * len)
        .filter_map(|p| p.1)
        .collect();
    if middle.len() < 3 {
        return None;
    }
    let ref_a = median(&middle.iter().map(|c| c.0.0).collect::<Vec<_>>());
    let ref_b = median(&middle.iter().map(|c| c.0.1).collect::<Vec<_>>());
    let ref_r = median(&middle.iter().map(|c| c.1).collect::<Vec<_>>());
    let limit = (0.06 * t).max(h);
    let flagged: Vec<bool> = profile
        .iter()
        .map(|p| {
            p.1.is_none_or(|((a, b), r)| {
                (a - ref_a).hypot(b - ref_b) > limit || (r - ref_r).abs() > limit
            })
        })
        .collect();
    // An end is two flagged stations in a row (one can be the fits' scatter); its inner edge is taken,
    // the same offset for both ends.
    let ends: Vec<f64> = (1..flagged.len())
        .filter(|&i| flagged[i] && flagged[i - 1])
        .flat_map(|i| [profile[i - 1].0, profile[i].0])
        .collect();
    let below = ends.iter().copied().filter(|&s| s < 0.0).reduce(f64::max)?;
    let above = ends
        .iter()
        .copied()
        .filter(|&s| s >= 0.0)
        .reduce(f64::min)?;
    ((above - below - len).abs() <= 0.15 * len).then_some(0.5 * (above + below))
}

/// Fits the shell's pose from the seed (`centre`, `axis`) in `passes` passes and returns the last pass
/// with its `score` (the caller's search-tube error), unless that error exceeds `good` while an earlier
/// pass's does not: then the best earlier pass. In a column a pass can step by half a length onto a
/// junction, and the error shows it; otherwise the last pass is the most refined. None when a pass
/// fails or the fit wanders off by more than an outer radius and a half length.
pub fn fit_wall(
    volume: &BinaryVolume,
    shell: &ShellShape,
    centre: DVec3,
    axis: DVec3,
    passes: usize,
    score: impl Fn(&WallFit) -> PoseError,
    good: f64,
) -> Option<(WallFit, PoseError)> {
    let mut fit = WallFit {
        centre,
        axis,
        inner_radius: shell.inner_radius(),
    };
    let mut best: Option<(WallFit, PoseError)> = None;
    let mut last = None;
    for _ in 0..passes {
        fit = fit_pass(volume, shell, fit.centre, fit.axis)?;
        if (fit.centre - centre).length() > shell.outer_radius() + shell.length / 2.0 {
            return None;
        }
        let e = score(&fit);
        if best.is_none_or(|(_, b)| e.error < b.error) {
            best = Some((fit, e));
        }
        last = Some((fit, e));
    }
    match (last, best) {
        (Some((_, e)), Some(b)) if e.error > good && b.1.error <= good => Some(b),
        _ => last,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_fit_recovers_centre_and_radius() {
        let pts: Vec<(f64, f64)> = (0..20)
            .map(|k| {
                let t = k as f64 * 0.3;
                (1.0 + 2.0 * t.cos(), -0.5 + 2.0 * t.sin())
            })
            .collect();
        let ((a, b), r) = fit_circle(&pts).unwrap();
        assert!((a - 1.0).abs() < 1e-9 && (b + 0.5).abs() < 1e-9 && (r - 2.0).abs() < 1e-9);
        // A ray that ran 30 % too far (into a dent) is dropped by the robust fit.
        let mut bad = pts.clone();
        let t3 = 0.9f64;
        bad[3] = (1.0 + 2.6 * t3.cos(), -0.5 + 2.6 * t3.sin());
        assert!(
            fit_circle(&bad).unwrap().1 - 2.0 > 1e-3,
            "the plain fit is skewed"
        );
        let ((a, b), r) = robust_circle(&bad, 0.01).unwrap();
        assert!((a - 1.0).abs() < 1e-9 && (b + 0.5).abs() < 1e-9 && (r - 2.0).abs() < 1e-9);
    }
}
