//! Shell detection in a binary image: the paper's 3DShellFinder (section 4.1).
//!
//! The search, stage by stage ([`find_shells`]):
//! 1. [`CoarseGrid`]: the image reduced to cells of about a third of the wall, and the distance from
//!    every void cell to the nearest solid one;
//! 2. [`find_seeds`]: hollow centres (void cells at about R_in from solid), each with an axis from the
//!    sphere probe, best first, near-duplicates on one axis suppressed;
//! 3. [`fit_wall`]: each seed's pose fitted to the inner wall and end faces in the full image, in
//!    parallel over seeds (the last pass, or an earlier one when only that one passes E);
//! 4. the paper's error E of the fitted pose with the [`SearchTube`], and acceptance at E <= max_error;
//! 5. masking ([`mask`]): fits of one shell merged, then among fits that interpenetrate (real shells
//!    touch but do not) the set that keeps the most shells.
//!
//! Every parallel stage collects in input order and the sequential stages sort with total orders, so
//! the detections do not depend on the thread count.

pub mod coarse_grid;
pub mod command;
pub mod compare;
pub mod config;
pub mod search_tube;
pub mod seeds;
pub mod wall_fit;
pub mod zone;

pub use coarse_grid::CoarseGrid;
pub use command::{FindShellsArgs, find_shells_main};
pub use config::{FindConfig, SearchTubeConfig, SeedConfig, ShellShape, ZoneConfig};
pub use search_tube::{PoseError, SearchTube};
pub use seeds::{Seed, SeedCounts, find_seeds};
pub use wall_fit::{WallFit, fit_wall};
pub use zone::Zone;

use crate::math::DVec3;
use crate::xray::BinaryVolume;
use rayon::prelude::*;
use std::time::Instant;

/// Largest fraction of one shell's search points that may lie in another's wall: above it the two are
/// the same shell (or a fit straddling two). Touching shells share none, within the fit errors.
pub const MAX_OVERLAP_FRACTION: f64 = 0.1;

/// Fraction of the search points of `a` in the wall of `b`, or of `b` in that of `a`, the larger.
pub fn overlap_fraction(
    shell: &ShellShape,
    tube: &SearchTube,
    a: &Detection,
    b: &Detection,
) -> f64 {
    if (a.centre - b.centre).length() > shell.outer_diameter.hypot(shell.length) {
        return 0.0;
    }
    let inside = |p: &Detection, q: &Detection| {
        let (u, v) = p.axis.any_orthonormal_pair();
        let n = tube
            .points
            .iter()
            .filter(|t| {
                let d = p.centre + t.x * u + t.y * v + t.z * p.axis - q.centre;
                let along = d.dot(q.axis);
                let radial = (d - along * q.axis).length();
                along.abs() <= shell.length / 2.0
                    && radial >= shell.inner_radius()
                    && radial <= shell.outer_radius()
            })
            .count();
        n as f64 / tube.points.len() as f64
    };
    inside(a, b).max(inside(b, a))
}

/// The detections among accepted fits sorted by error. Fits of one shell (centres within R_in/2, axes
/// within 10 degrees) keep the best. Two of the remaining conflict when more than
/// [`MAX_OVERLAP_FRACTION`] of the search points of one lie in the wall of the other. A fit across the
/// junction of two shells stacked end to end has an error as low as theirs and conflicts with both, so
/// the conflicts are resolved for the most shells rather than by error: repeatedly the fit with the
/// fewest conflicts left (then the lower error) is kept and its conflicting fits dropped.
pub fn mask(shell: &ShellShape, tube: &SearchTube, accepted: &[Detection]) -> Vec<Detection> {
    let same = |a: &Detection, b: &Detection| {
        (a.centre - b.centre).length() < shell.inner_radius() / 2.0
            && a.axis.dot(b.axis).abs() > 10f64.to_radians().cos()
    };
    let mut shells: Vec<Detection> = Vec::new();
    for d in accepted {
        if !shells.iter().any(|o| same(o, d)) {
            shells.push(*d);
        }
    }
    let n = shells.len();
    let conflicts: Vec<Vec<usize>> = (0..n)
        .into_par_iter()
        .map(|i| {
            (0..n)
                .filter(|&j| {
                    j != i
                        && overlap_fraction(shell, tube, &shells[i], &shells[j])
                            > MAX_OVERLAP_FRACTION
                })
                .collect()
        })
        .collect();
    let mut alive = vec![true; n];
    let mut kept = Vec::new();
    // `shells` is in order of error, so the first minimum has the lowest error.
    while let Some(best) = (0..n)
        .filter(|&i| alive[i])
        .min_by_key(|&i| conflicts[i].iter().filter(|&&j| alive[j]).count())
    {
        kept.push(shells[best]);
        alive[best] = false;
        for &j in &conflicts[best] {
            alive[j] = false;
        }
    }
    kept.sort_by(|a, b| a.error.total_cmp(&b.error));
    kept
}

/// One detected shell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// Centre, m.
    pub centre: DVec3,
    /// Unit axis, with a non-negative z component (a shell's axis has no sense).
    pub axis: DVec3,
    /// The paper's error E of this pose.
    pub error: f64,
    /// Search points in the zone of interest.
    pub n_zoi: usize,
}

/// Wall time of each stage, s.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct FindTimings {
    /// Coarse grid and distance transform.
    pub coarse_grid_s: f64,
    /// Hollow centres, sphere probes and suppression.
    pub seeds_s: f64,
    /// Wall fits and errors.
    pub fits_s: f64,
    /// Acceptance and masking.
    pub masking_s: f64,
}

/// Counts of every stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct FindCounts {
    /// The global search.
    pub seeds: SeedCounts,
    /// Seeds whose wall fit converged.
    pub fitted: usize,
    /// Of those, with E <= max_error and enough points in the zone.
    pub accepted: usize,
    /// Accepted fits dropped as duplicates of a better one.
    pub duplicates: usize,
    /// Shells detected.
    pub detected: usize,
    /// Distinct failed fits (see [`FindResult::rejected`]).
    pub rejected: usize,
}

/// The result of a search.
#[derive(Clone, Debug, PartialEq)]
pub struct FindResult {
    /// Detected shells, in order of increasing error.
    pub detections: Vec<Detection>,
    /// Distinct fits that failed the acceptance (error or zone), on no detected shell, in order of
    /// increasing error: the shells a looser threshold would add, or none at all.
    pub rejected: Vec<Detection>,
    /// The zone of interest.
    pub zone: Zone,
    /// Voxels per coarse cell side.
    pub coarse_factor: usize,
    /// Counts.
    pub counts: FindCounts,
    /// Stage times.
    pub timings: FindTimings,
}

/// Finds the shells of `volume`.
pub fn find_shells(volume: &BinaryVolume, cfg: &FindConfig) -> Result<FindResult, String> {
    cfg.validate()?;
    let zone = Zone::new(&cfg.zone, volume)?;
    let shell = &cfg.shell;
    let coarse_cell = cfg.seeds.coarse_cell.unwrap_or(shell.wall_thickness / 3.0);
    let factor = ((coarse_cell / volume.voxel_size).round() as usize).max(1);
    if shell.wall_thickness < 2.0 * volume.voxel_size {
        return Err(format!(
            "the wall ({} m) is thinner than two voxels ({} m): the image is too coarse to find shells in",
            shell.wall_thickness, volume.voxel_size
        ));
    }
    let mut timings = FindTimings::default();
    let t = Instant::now();
    let grid = CoarseGrid::new(volume, factor);
    timings.coarse_grid_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let (seeds, seed_counts) = find_seeds(
        volume,
        &grid,
        shell,
        cfg.seeds.sphere_points,
        cfg.seeds.min_sphere_score,
    );
    timings.seeds_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let tube = SearchTube::new(
        cfg.ring_radii(),
        cfg.search.points_around,
        cfg.search.points_along,
        cfg.search_length(),
    );
    let fits: Vec<Detection> = seeds
        .par_iter()
        .filter_map(|s| {
            let error = |f: &WallFit| tube.error(volume, &zone, f.centre, f.axis);
            let (fit, e) = fit_wall(
                volume,
                shell,
                s.centre,
                s.axis,
                cfg.seeds.fit_passes,
                error,
                cfg.search.max_error,
            )?;
            let axis = if fit.axis.z < 0.0 {
                -fit.axis
            } else {
                fit.axis
            };
            Some(Detection {
                centre: fit.centre,
                axis,
                error: e.error,
                n_zoi: e.n_zoi,
            })
        })
        .collect();
    timings.fits_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let min_zoi = (cfg.search.min_zone_fraction * tube.points.len() as f64).ceil() as usize;
    let order = |a: &Detection, b: &Detection| {
        a.error
            .total_cmp(&b.error)
            .then(a.centre.x.total_cmp(&b.centre.x))
            .then(a.centre.y.total_cmp(&b.centre.y))
            .then(a.centre.z.total_cmp(&b.centre.z))
    };
    let (mut accepted, mut failed): (Vec<Detection>, Vec<Detection>) = fits
        .iter()
        .partition(|d| d.error <= cfg.search.max_error && d.n_zoi >= min_zoi);
    let n_accepted = accepted.len();
    accepted.sort_by(order);
    failed.sort_by(order);
    let distinct = |d: &Detection, kept: &[Detection]| {
        kept.iter()
            .all(|o| overlap_fraction(shell, &tube, o, d) <= MAX_OVERLAP_FRACTION)
    };
    let detections = mask(shell, &tube, &accepted);
    // Failed fits, once each and none on a detected shell: what a lower threshold would add.
    let mut rejected: Vec<Detection> = Vec::new();
    for d in failed {
        if distinct(&d, &detections) && distinct(&d, &rejected) {
            rejected.push(d);
        }
    }
    timings.masking_s = t.elapsed().as_secs_f64();
    let counts = FindCounts {
        seeds: seed_counts,
        fitted: fits.len(),
        accepted: n_accepted,
        duplicates: n_accepted - detections.len(),
        detected: detections.len(),
        rejected: rejected.len(),
    };
    Ok(FindResult {
        detections,
        rejected,
        zone,
        coarse_factor: factor,
        counts,
        timings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(z: f64, error: f64) -> Detection {
        Detection {
            centre: DVec3::new(0.0, 0.0, z),
            axis: DVec3::Z,
            error,
            n_zoi: 1080,
        }
    }

    #[test]
    fn masking_keeps_two_stacked_shells_over_the_fit_across_their_junction() {
        let shell = ShellShape::default();
        let tube = SearchTube::new([0.007, 0.008], 18, 30, 0.012);
        let l = shell.length;
        // Two shells end to end, a fit across their junction with the lowest error, and a second fit
        // of the lower shell.
        let accepted = [
            at(l / 2.0, 0.0),
            at(0.0, 0.004),
            at(0.0002, 0.005),
            at(l, 0.006),
        ];
        assert!(overlap_fraction(&shell, &tube, &accepted[0], &accepted[1]) > MAX_OVERLAP_FRACTION);
        assert_eq!(
            overlap_fraction(&shell, &tube, &accepted[1], &accepted[3]),
            0.0
        );
        let kept = mask(&shell, &tube, &accepted);
        assert_eq!(kept, vec![at(0.0, 0.004), at(l, 0.006)]);
    }
}
