//! The paper's search tube (its eq. for E): a perfect tube of search points inscribed in the shell's
//! wall, and the error E = 1 - (1/N_ZOI) sum I[P_i] over the points in the zone of interest, with
//! I = 1 in solid and 0 in void.

use super::Zone;
use crate::math::DVec3;
use crate::xray::BinaryVolume;

/// Search points in the tube frame (axis z, centred on the shell centre), m.
#[derive(Clone, Debug, PartialEq)]
pub struct SearchTube {
    /// Points in the tube frame, m.
    pub points: Vec<DVec3>,
}

/// The error of one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseError {
    /// E = 1 - (points in solid)/(points in the zone); 1 when no point is in the zone.
    pub error: f64,
    /// Number of search points in the zone of interest, N_ZOI.
    pub n_zoi: usize,
}

impl SearchTube {
    /// `around` points on each of the two rings of radii `radii`, at `along` stations evenly spread over
    /// `length` (one station at the centre when `along` is 1). Ring points of successive stations are
    /// staggered by half a step so that the tube samples the wall at twice the angular density.
    pub fn new(radii: [f64; 2], around: usize, along: usize, length: f64) -> Self {
        let mut points = Vec::with_capacity(2 * around * along);
        for k in 0..along {
            let z = if along == 1 {
                0.0
            } else {
                -length / 2.0 + length * k as f64 / (along - 1) as f64
            };
            let stagger = 0.5 * (k % 2) as f64;
            for r in radii {
                for j in 0..around {
                    let theta = std::f64::consts::TAU * (j as f64 + stagger) / around as f64;
                    points.push(DVec3::new(r * theta.cos(), r * theta.sin(), z));
                }
            }
        }
        Self { points }
    }

    /// E and N_ZOI of the tube centred at `centre` with its axis along the unit `axis`.
    pub fn error(
        &self,
        volume: &BinaryVolume,
        zone: &Zone,
        centre: DVec3,
        axis: DVec3,
    ) -> PoseError {
        let (u, v) = axis.any_orthonormal_pair();
        let (mut inside, mut solid) = (0usize, 0usize);
        for p in &self.points {
            let w = centre + p.x * u + p.y * v + p.z * axis;
            if let Some(s) = zone.solid_at(volume, w) {
                inside += 1;
                solid += s as usize;
            }
        }
        PoseError {
            error: if inside == 0 {
                1.0
            } else {
                1.0 - solid as f64 / inside as f64
            },
            n_zoi: inside,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_lie_on_the_two_rings_over_the_length() {
        let t = SearchTube::new([0.007, 0.008], 18, 30, 0.012);
        assert_eq!(t.points.len(), 1080);
        let radii: Vec<f64> = t.points.iter().map(|p| p.truncate().length()).collect();
        assert!(
            radii
                .iter()
                .all(|r| (r - 0.007).abs() < 1e-12 || (r - 0.008).abs() < 1e-12)
        );
        let z: Vec<f64> = t.points.iter().map(|p| p.z).collect();
        let (lo, hi) = z
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &z| (a.min(z), b.max(z)));
        assert!((lo + 0.006).abs() < 1e-12 && (hi - 0.006).abs() < 1e-12);
    }

    #[test]
    fn error_counts_points_in_void_over_points_in_the_zone() {
        // A 10 x 10 x 10 volume of 1 mm voxels, solid for x < 5 mm.
        let mut vol = BinaryVolume::new([10, 10, 10], 1e-3, DVec3::ZERO).unwrap();
        for k in 0..10 {
            for j in 0..10 {
                for i in 0..5 {
                    vol.set(i, j, k, true);
                }
            }
        }
        let zone = Zone::whole(&vol);
        // One ring of 4 points, radius 2 mm, axis z, centred at x = 5 mm: the point at theta = 0 lies
        // at x = 7 mm (void), theta = pi at 3 mm (solid), the two at x = 5 mm fall in voxel 5 (void).
        let t = SearchTube::new([2e-3, 2e-3], 4, 1, 0.0);
        let e = t.error(&vol, &zone, DVec3::new(5e-3, 5e-3, 5e-3), DVec3::Z);
        assert_eq!(e.n_zoi, 8);
        assert!((e.error - 0.75).abs() < 1e-12, "{e:?}");
        // Axis x: the ring lies in the void slice x = 5 mm.
        let e = t.error(&vol, &zone, DVec3::new(5e-3, 5e-3, 5e-3), DVec3::X);
        assert_eq!(e.n_zoi, 8);
        assert!(
            (e.error - 1.0).abs() < 1e-12,
            "all in the void slice x = 5 mm: {e:?}"
        );
        // Moved so that two points leave the volume: only the others count.
        let e = t.error(&vol, &zone, DVec3::new(1e-3, 5e-3, 5e-3), DVec3::Z);
        assert_eq!(e.n_zoi, 6, "the points at x = -1 mm are outside");
        assert!(e.error.abs() < 1e-12, "{e:?}");
    }
}
