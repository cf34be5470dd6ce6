//! The coarse grid of the global search: the image reduced by an integer factor (a cell is solid when
//! at least half its voxels are) and the exact Euclidean distance from each void cell to the nearest
//! solid cell. A few cells across the wall are enough to find hollow centres, and the grid stays a few
//! MB for a 1000^3 image.

use crate::xray::BinaryVolume;
use rayon::prelude::*;

/// A reduced binary image with its distance transform.
#[derive(Clone, Debug)]
pub struct CoarseGrid {
    /// Voxels per cell side.
    pub factor: usize,
    /// Cells along x, y, z.
    pub dims: [usize; 3],
    /// Cell side, m.
    pub cell: f64,
    /// Cells, 1 solid, x fastest.
    pub solid: Vec<u8>,
    /// Distance from each cell centre to the nearest solid cell centre, cells (0 in solid; infinite
    /// when the grid holds no solid).
    pub distance: Vec<f32>,
}

impl CoarseGrid {
    /// Reduces `volume` by `factor` (>= 1) and takes the distance transform.
    pub fn new(volume: &BinaryVolume, factor: usize) -> Self {
        let f = factor.max(1);
        let [nx, ny, nz] = volume.dims;
        let dims = [nx.div_ceil(f), ny.div_ceil(f), nz.div_ceil(f)];
        let [cx, cy, _] = dims;
        let mut solid = vec![0u8; dims.iter().product()];
        solid
            .par_chunks_mut(cx * cy)
            .enumerate()
            .for_each(|(kc, layer)| {
                let mut count = vec![0u32; cx * cy];
                let mut total = vec![0u32; cx * cy];
                for k in kc * f..((kc + 1) * f).min(nz) {
                    let slice = volume.slice(k);
                    for j in 0..ny {
                        let row = &slice[j * nx..(j + 1) * nx];
                        let base = (j / f) * cx;
                        for (i, &v) in row.iter().enumerate() {
                            count[base + i / f] += v as u32;
                            total[base + i / f] += 1;
                        }
                    }
                }
                for (c, out) in layer.iter_mut().enumerate() {
                    *out = (2 * count[c] >= total[c]) as u8;
                }
            });
        let distance = distance_transform(&solid, dims);
        Self {
            factor: f,
            dims,
            cell: volume.voxel_size * f as f64,
            solid,
            distance,
        }
    }

    /// Linear index of cell (i, j, k).
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }
}

/// Squared distance transform of one line (Felzenszwalb and Huttenlocher, "Distance transforms of
/// sampled functions", 2012): d[q] = min_p (q - p)^2 + f[p]. `v` and `z` are scratch of len n and n + 1.
fn transform_line(f: &[f32], d: &mut [f32], v: &mut [usize], z: &mut [f32]) {
    let n = f.len();
    let mut k = 0usize;
    // Skip leading infinite samples: a parabola of infinite height never wins.
    let Some(first) = f.iter().position(|x| x.is_finite()) else {
        d.fill(f32::INFINITY);
        return;
    };
    v[0] = first;
    z[0] = f32::NEG_INFINITY;
    z[1] = f32::INFINITY;
    for q in first + 1..n {
        if !f[q].is_finite() {
            continue;
        }
        // z[0] is -inf, so the pop stops at k = 0.
        let s = loop {
            let p = v[k];
            let s = ((f[q] + (q * q) as f32) - (f[p] + (p * p) as f32)) / (2.0 * (q - p) as f32);
            if s <= z[k] {
                k -= 1;
            } else {
                break s;
            }
        };
        k += 1;
        v[k] = q;
        z[k] = s;
        z[k + 1] = f32::INFINITY;
    }
    let mut k = 0usize;
    for (q, out) in d.iter_mut().enumerate() {
        while z[k + 1] < q as f32 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f32 - p as f32;
        *out = dq * dq + f[p];
    }
}

/// Euclidean distance (cells) from every cell of a `dims` grid to the nearest cell where `solid` is 1,
/// by three separable passes of [`transform_line`], each parallel over its lines.
pub fn distance_transform(solid: &[u8], dims: [usize; 3]) -> Vec<f32> {
    let [nx, ny, nz] = dims;
    let mut g: Vec<f32> = solid
        .iter()
        .map(|&s| if s != 0 { 0.0 } else { f32::INFINITY })
        .collect();
    // Axis x: contiguous rows.
    g.par_chunks_mut(nx).for_each(|row| {
        let f = row.to_vec();
        let (mut v, mut z) = (vec![0; nx], vec![0.0; nx + 1]);
        transform_line(&f, row, &mut v, &mut z);
    });
    // Axes y and z: gather each line, transform, scatter; one z slice (y) or one x-y column set (z) per
    // task so that the writes never overlap.
    g.par_chunks_mut(nx * ny).for_each(|slice| {
        let (mut f, mut d) = (vec![0.0; ny], vec![0.0; ny]);
        let (mut v, mut z) = (vec![0; ny], vec![0.0; ny + 1]);
        for i in 0..nx {
            for j in 0..ny {
                f[j] = slice[i + nx * j];
            }
            transform_line(&f, &mut d, &mut v, &mut z);
            for j in 0..ny {
                slice[i + nx * j] = d[j];
            }
        }
    });
    let columns: Vec<Vec<f32>> = (0..nx * ny)
        .into_par_iter()
        .map(|c| {
            let f: Vec<f32> = (0..nz).map(|k| g[c + nx * ny * k]).collect();
            let mut d = vec![0.0; nz];
            let (mut v, mut z) = (vec![0; nz], vec![0.0; nz + 1]);
            transform_line(&f, &mut d, &mut v, &mut z);
            d
        })
        .collect();
    for (c, col) in columns.iter().enumerate() {
        for (k, &x) in col.iter().enumerate() {
            g[c + nx * ny * k] = x.sqrt();
        }
    }
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute-force distance to the nearest solid cell.
    fn brute(solid: &[u8], dims: [usize; 3]) -> Vec<f32> {
        let [nx, ny, nz] = dims;
        let mut out = vec![f32::INFINITY; solid.len()];
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let mut best = f32::INFINITY;
                    for (s, &v) in solid.iter().enumerate() {
                        if v != 0 {
                            let (a, b, c) = (s % nx, (s / nx) % ny, s / (nx * ny));
                            let d2 = (a as f32 - i as f32).powi(2)
                                + (b as f32 - j as f32).powi(2)
                                + (c as f32 - k as f32).powi(2);
                            best = best.min(d2.sqrt());
                        }
                    }
                    out[i + nx * (j + ny * k)] = best;
                }
            }
        }
        out
    }

    #[test]
    fn distance_transform_matches_brute_force() {
        let dims = [9, 7, 6];
        let solid: Vec<u8> = (0..9 * 7 * 6)
            .map(|s: usize| ((s * 7919).is_multiple_of(23)) as u8)
            .collect();
        let fast = distance_transform(&solid, dims);
        let slow = brute(&solid, dims);
        for (a, b) in fast.iter().zip(&slow) {
            assert!((a - b).abs() < 1e-4, "{a} vs {b}");
        }
        assert!(
            distance_transform(&[0; 8], [2, 2, 2])
                .iter()
                .all(|d| d.is_infinite())
        );
    }

    #[test]
    fn coarse_cells_are_solid_when_half_their_voxels_are() {
        let mut vol = BinaryVolume::new([4, 4, 2], 1e-3, crate::math::DVec3::ZERO).unwrap();
        // Cell (0, 0, 0) of factor 2: 4 of 8 voxels solid; cell (1, 0, 0): 3 of 8.
        for (i, j, k) in [
            (0, 0, 0),
            (1, 0, 0),
            (0, 1, 0),
            (1, 1, 1),
            (2, 0, 0),
            (3, 0, 0),
            (2, 1, 0),
        ] {
            vol.set(i, j, k, true);
        }
        let g = CoarseGrid::new(&vol, 2);
        assert_eq!(g.dims, [2, 2, 1]);
        assert_eq!(g.solid, vec![1, 0, 0, 0]);
        assert!((g.cell - 2e-3).abs() < 1e-15);
        assert_eq!(g.distance[1], 1.0);
        assert!((g.distance[3] - 2f32.sqrt()).abs() < 1e-6);
    }
}
