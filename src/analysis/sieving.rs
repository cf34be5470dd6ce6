//! Grading by simulated sieving (the paper's section 5.3). A fragment is a connected group of sectors
//! of one tube. It is assumed to pass a square mesh axis first, so its sieve size is that of its annular
//! cross-section: an arc of k sectors of angle theta = k 2 pi / N_circ has a bounding rectangle of width
//! the outer chord 2 R_out sin(theta/2) and depth R_out - R_in cos(theta/2); its sieve size is the larger
//! of the two. Arcs of half a ring or more have the intact tube's size, D_out. A fragment whose size
//! equals a mesh both passes and is retained, so the curve is a band between "passes" (size <= mesh)
//! and "retained" (size < mesh).

use crate::geometry::TubeGeometry;
use std::f64::consts::PI;

/// The experimental sieves of the paper (French standard), m.
pub const EXPERIMENTAL_SIEVES: [f64; 4] = [3.15e-3, 5e-3, 12.5e-3, 16e-3];

/// Number of consecutive sectors spanned by a fragment occupying the circumferential positions `circ`
/// (any order, repeats allowed for several axial layers): N_circ minus the longest cyclic run of empty
/// positions.
pub fn arc_sectors(circ: &[usize], n_circ: usize) -> usize {
    let mut occupied = vec![false; n_circ];
    for &c in circ {
        occupied[c % n_circ] = true;
    }
    if occupied.iter().all(|&o| o) {
        return n_circ;
    }
    let Some(start) = occupied.iter().position(|&o| o) else {
        return 0;
    };
    let (mut longest, mut run) = (0, 0);
    for k in 1..=n_circ {
        if occupied[(start + k) % n_circ] {
            run = 0;
        } else {
            run += 1;
            longest = longest.max(run);
        }
    }
    n_circ - longest
}

/// Sieve size of an arc of `k` sectors, m.
pub fn sieve_size(geom: &TubeGeometry, k: usize) -> f64 {
    let theta = k as f64 * 2.0 * PI / geom.n_circ as f64;
    if theta >= PI {
        return geom.outer_diameter;
    }
    let (r_out, r_in) = (geom.outer_radius(), geom.inner_radius());
    let chord = 2.0 * r_out * (theta / 2.0).sin();
    let depth = r_out - r_in * (theta / 2.0).cos();
    chord.max(depth)
}

/// One mesh of the grading band.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GradingPoint {
    /// Mesh size, m.
    pub sieve_m: f64,
    /// Mass fraction strictly smaller than the mesh (lower edge of the band).
    pub passing_min: f64,
    /// Mass fraction not larger than the mesh (upper edge of the band).
    pub passing_max: f64,
    /// Whether the mesh is one of the experimental sieves.
    pub experimental: bool,
}

/// Grading band of fragments given as (sieve size m, mass), at every fragment size and every
/// experimental sieve, sorted by mesh size.
pub fn grading(fragments: &[(f64, f64)], experimental: &[f64]) -> Vec<GradingPoint> {
    let total: f64 = fragments.iter().map(|f| f.1).sum();
    let mut meshes: Vec<(f64, bool)> = fragments.iter().map(|f| (f.0, false)).collect();
    meshes.extend(experimental.iter().map(|&s| (s, true)));
    meshes.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
    meshes.dedup_by(|a, b| a.0 == b.0);
    meshes
        .into_iter()
        .map(|(s, exp)| GradingPoint {
            sieve_m: s,
            // Folded from +0: an empty sum starts at -0 and would print as "-0e0".
            passing_min: fragments
                .iter()
                .filter(|f| f.0 < s)
                .fold(0.0, |a, f| a + f.1)
                / total,
            passing_max: fragments
                .iter()
                .filter(|f| f.0 <= s)
                .fold(0.0, |a, f| a + f.1)
                / total,
            experimental: exp || experimental.contains(&s),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shell() -> TubeGeometry {
        TubeGeometry {
            outer_diameter: 0.017,
            length: 0.017,
            wall_thickness: 0.0024,
            ..TubeGeometry::default()
        }
    }

    #[test]
    fn arcs_count_the_span_around_the_ring() {
        assert_eq!(arc_sectors(&[3], 12), 1);
        assert_eq!(arc_sectors(&[11, 0, 1], 12), 3);
        assert_eq!(arc_sectors(&[0, 2], 12), 3);
        assert_eq!(arc_sectors(&(0..12).collect::<Vec<_>>(), 12), 12);
        assert_eq!(arc_sectors(&[0, 6], 12), 7);
    }

    #[test]
    fn sizes_by_hand_give_six_classes() {
        let g = shell();
        // One sector: chord 2 * 8.5 * sin 15 deg = 4.3998 mm > depth 8.5 - 6.1 cos 15 deg = 2.6078 mm.
        assert!((sieve_size(&g, 1) - 0.017 * 15f64.to_radians().sin()).abs() < 1e-12);
        // Five sectors: chord 17 sin 75 deg = 16.421 mm.
        assert!((sieve_size(&g, 5) - 0.017 * 75f64.to_radians().sin()).abs() < 1e-12);
        for k in 6..=12 {
            assert_eq!(sieve_size(&g, k), 0.017);
        }
        let mut sizes: Vec<f64> = (1..=12).map(|k| sieve_size(&g, k)).collect();
        sizes.dedup();
        assert_eq!(sizes.len(), 6, "the paper's six fragment classes");
    }

    #[test]
    fn band_by_hand() {
        // Masses: 1 of size 4 mm, 2 of size 10 mm, 3 of size 17 mm (total 6).
        let f = [(4e-3, 1.0), (10e-3, 2.0), (17e-3, 3.0)];
        let g = grading(&f, &[5e-3]);
        let at = |s: f64| *g.iter().find(|p| p.sieve_m == s).unwrap();
        assert_eq!(
            (at(4e-3).passing_min, at(4e-3).passing_max),
            (0.0, 1.0 / 6.0)
        );
        assert_eq!(
            (at(5e-3).passing_min, at(5e-3).passing_max),
            (1.0 / 6.0, 1.0 / 6.0)
        );
        assert!(at(5e-3).experimental && !at(10e-3).experimental);
        assert_eq!((at(17e-3).passing_min, at(17e-3).passing_max), (0.5, 1.0));
        assert_eq!(g.len(), 4);
    }
}
