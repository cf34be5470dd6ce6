//! The global search: candidate shells from the coarse grid.
//!
//! 1. Hollow centres: on a shell's axis the distance to the nearest solid is the inner radius R_in, so
//!    the void cells whose distance is within a cell or so of R_in are candidates.
//! 2. Axis: a sphere of radius rho between R_in and R_out around a point of the axis lies inside the
//!    shell's own wall and hollow, whatever the neighbours: it is solid on a band around the equator
//!    perpendicular to the axis (where rho sin(polar) >= R_in) and void on the two caps. The axis is the
//!    direction least represented among the solid samples (smallest eigenvector of sum d d^T), and the
//!    agreement of the samples with the band of that axis is the candidate's score.
//! 3. Suppression: candidates sorted by score; one is dropped when it lies on the axis of a better one
//!    within a quarter of the length, so each shell keeps a few seeds and pores keep none that score.

use super::ShellShape;
use super::coarse_grid::CoarseGrid;
use crate::math::{DMat3, DVec3, symmetric_eigen};
use crate::xray::BinaryVolume;
use rayon::prelude::*;

/// A candidate shell: a point near its axis, an axis estimate and the sphere score.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seed {
    /// Point near the axis, m.
    pub centre: DVec3,
    /// Unit axis estimate.
    pub axis: DVec3,
    /// Fraction of the sphere samples that agree with the band of `axis`.
    pub score: f64,
}

/// Counts of the global search.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct SeedCounts {
    /// Void cells whose distance to solid is near R_in.
    pub hollow_cells: usize,
    /// Of those, with a sphere score above the threshold.
    pub scored: usize,
    /// Seeds left after suppression.
    pub kept: usize,
}

/// `n` directions spread evenly on the unit sphere (Fibonacci lattice).
pub fn sphere_directions(n: usize) -> Vec<DVec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|k| {
            let z = 1.0 - (2 * k + 1) as f64 / n as f64;
            let s = (1.0 - z * z).sqrt();
            let phi = golden * k as f64;
            DVec3::new(s * phi.cos(), s * phi.sin(), z)
        })
        .collect()
}

/// Radius of the probing sphere: the middle of the wall, kept inside the half length so the caps stay
/// within the shell's hollow.
pub fn probe_radius(shell: &ShellShape) -> f64 {
    (0.5 * (shell.inner_radius() + shell.outer_radius())).min(0.95 * shell.length / 2.0)
}

/// Whether a point at `rho d` from a point of the axis `axis` falls in the wall of a shell centred there.
fn in_wall(shell: &ShellShape, rho: f64, d: DVec3, axis: DVec3) -> bool {
    let c = d.dot(axis);
    let radial = rho * (1.0 - c * c).max(0.0).sqrt();
    radial >= shell.inner_radius()
        && radial <= shell.outer_radius()
        && (rho * c).abs() <= shell.length / 2.0
}

/// Axis and score of a candidate at `centre` from the coarse grid; None when too few samples fall in
/// the grid or none is solid.
fn probe(
    grid: &CoarseGrid,
    origin: DVec3,
    shell: &ShellShape,
    dirs: &[DVec3],
    centre: DVec3,
) -> Option<Seed> {
    let rho = probe_radius(shell);
    let mut samples: Vec<(DVec3, bool)> = Vec::with_capacity(dirs.len());
    for &d in dirs {
        let q = (centre + rho * d - origin) / grid.cell;
        if q.cmplt(DVec3::ZERO).any() {
            continue;
        }
        let (i, j, k) = (q.x as usize, q.y as usize, q.z as usize);
        if i >= grid.dims[0] || j >= grid.dims[1] || k >= grid.dims[2] {
            continue;
        }
        samples.push((d, grid.solid[grid.index(i, j, k)] != 0));
    }
    if samples.len() < dirs.len() / 2 {
        return None;
    }
    let mut m = DMat3::ZERO;
    for &(d, s) in &samples {
        if s {
            m += DMat3::from_cols(d * d.x, d * d.y, d * d.z);
        }
    }
    if m == DMat3::ZERO {
        return None;
    }
    let (_, vecs) = symmetric_eigen(m);
    let axis = vecs.x_axis.normalize();
    let agree = samples
        .iter()
        .filter(|&&(d, s)| s == in_wall(shell, rho, d, axis))
        .count();
    Some(Seed {
        centre,
        axis,
        score: agree as f64 / samples.len() as f64,
    })
}

/// The seeds of `volume` (with its coarse `grid`), best first, and the counts.
pub fn find_seeds(
    volume: &BinaryVolume,
    grid: &CoarseGrid,
    shell: &ShellShape,
    sphere_points: usize,
    min_score: f64,
) -> (Vec<Seed>, SeedCounts) {
    let r_in = shell.inner_radius() / grid.cell;
    let (lo, hi) = ((r_in - 1.5) as f32, (r_in + 1.0) as f32);
    let hollow: Vec<usize> = grid
        .distance
        .par_iter()
        .enumerate()
        .filter(|&(_, &d)| d >= lo && d <= hi)
        .map(|(c, _)| c)
        .collect();
    let dirs = sphere_directions(sphere_points);
    let [nx, ny, _] = grid.dims;
    let mut scored: Vec<Seed> = hollow
        .par_iter()
        .filter_map(|&c| {
            let (i, j, k) = (c % nx, (c / nx) % ny, c / (nx * ny));
            let centre =
                volume.origin + (DVec3::new(i as f64, j as f64, k as f64) + 0.5) * grid.cell;
            probe(grid, volume.origin, shell, &dirs, centre).filter(|s| s.score >= min_score)
        })
        .collect();
    let counts_scored = scored.len();
    // Best first; ties in cell order (the filter kept it), so the result is thread-independent.
    scored.sort_by(|a, b| b.score.total_cmp(&a.score));
    let kept = suppress(&scored, shell);
    let counts = SeedCounts {
        hollow_cells: hollow.len(),
        scored: counts_scored,
        kept: kept.len(),
    };
    (kept, counts)
}

/// Keeps a seed unless it lies within a quarter length along, and half the inner radius across, the
/// axis of a better kept seed. A hash of cells of the outer diameter finds the neighbours.
fn suppress(sorted: &[Seed], shell: &ShellShape) -> Vec<Seed> {
    let cell = shell.outer_diameter.max(shell.length);
    let key = |p: DVec3| {
        let q = (p / cell).floor();
        (q.x as i64, q.y as i64, q.z as i64)
    };
    let mut hash: std::collections::HashMap<(i64, i64, i64), Vec<usize>> =
        std::collections::HashMap::new();
    let mut kept: Vec<Seed> = Vec::new();
    for s in sorted {
        let (a, b, c) = key(s.centre);
        let covered = (-1..=1).any(|x| {
            (-1..=1).any(|y| {
                (-1..=1).any(|z| {
                    hash.get(&(a + x, b + y, c + z)).is_some_and(|list| {
                        list.iter().any(|&k| {
                            let o = &kept[k];
                            let d = s.centre - o.centre;
                            let along = d.dot(o.axis);
                            along.abs() < shell.length / 4.0
                                && (d - along * o.axis).length() < shell.inner_radius() / 2.0
                        })
                    })
                })
            })
        });
        if !covered {
            hash.entry((a, b, c)).or_default().push(kept.len());
            kept.push(*s);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_directions_are_unit_and_balanced() {
        let d = sphere_directions(400);
        assert!(d.iter().all(|v| (v.length() - 1.0).abs() < 1e-12));
        let mean = d.iter().sum::<DVec3>() / 400.0;
        assert!(mean.length() < 1e-2, "{mean}");
        // The second moment of a uniform sphere is I/3.
        let zz = d.iter().map(|v| v.z * v.z).sum::<f64>() / 400.0;
        assert!((zz - 1.0 / 3.0).abs() < 1e-2, "{zz}");
    }

    #[test]
    fn wall_band_is_the_equator_of_the_probe_sphere() {
        let shell = ShellShape::default();
        let rho = probe_radius(&shell);
        assert!(rho > shell.inner_radius() && rho < shell.outer_radius());
        assert!(in_wall(&shell, rho, DVec3::X, DVec3::Z));
        assert!(!in_wall(&shell, rho, DVec3::Z, DVec3::Z));
        // The band's edge: rho sin(polar) = R_in.
        let edge = (shell.inner_radius() / rho).asin();
        let just_in = DVec3::new((edge + 0.01).sin(), 0.0, (edge + 0.01).cos());
        let just_out = DVec3::new((edge - 0.01).sin(), 0.0, (edge - 0.01).cos());
        assert!(in_wall(&shell, rho, just_in, DVec3::Z));
        assert!(!in_wall(&shell, rho, just_out, DVec3::Z));
    }
}
