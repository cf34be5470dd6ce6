//! Rendering a sample into a binary volume with known truth, with optional imperfections.
//!
//! Every sector is a sphero-polyhedron (convex 8-vertex core dilated by r): a voxel is solid when its
//! centre lies within r of the core. The volume is filled in z slabs of [`SLAB`] slices, one rayon task
//! per slab, each sector visited over its bounding box only; slabs never share voxels and the random
//! draws of a slab are seeded by its index, so the image does not depend on the thread count.
//!
//! Imperfections, applied in this order (all drawn from `seed`):
//! 1. wall-thickness variation: a factor max(1 + sd N(0,1), 0.1) per shell thickens or thins its wall
//!    by 2 r (factor - 1), the wall scaled radially about its mid-surface (the sectors stay joined and
//!    the ends stay put);
//! 2. removal of shells cut by the volume boundary (a sector reaching outside the box);
//! 3. dents: balls of void centred on random points of the shells' outer surfaces;
//! 4. blur and threshold: a Gaussian blur of `sigma` voxels then solid where the blurred value >= 0.5,
//!    done slab by slab (an f32 window of the slab and its kernel margin, never the whole volume);
//! 5. salt-and-pepper noise: every voxel flipped with probability p.

use super::BinaryVolume;
use crate::engine::state::BodyState;
use crate::geometry::{Face, SpheroPolyhedron};
use crate::io::Sample;
use crate::math::shown;
use crate::math::{DMat3, DVec3};
use crate::model::walls::MAX_CELL_DIAMETER;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

/// z slices per parallel task: fixed, so the per-slab random streams do not depend on the threads.
pub const SLAB: usize = 8;
/// Largest blur sigma, voxels: a 1000^2-voxel slice then blurs in windows of at most 38 slices of f32.
pub const MAX_BLUR_SIGMA: f64 = 5.0;
/// Largest relative deviation of the wall-thickness factor (`--thickness-variation`): beyond, most
/// shells would be drawn at the factor's floor of 0.1.
pub const MAX_THICKNESS_VARIATION: f64 = 0.5;
/// Slabs blurred at once, at most: bounds the f32 windows in memory whatever the core count.
pub const BLUR_WAVE: usize = 8;

/// Imperfections added to a rendered image.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Imperfections {
    /// Probability that a voxel is flipped (salt-and-pepper noise), in [0, 1).
    pub noise: f64,
    /// Gaussian blur standard deviation, voxels (0: none), followed by a threshold at 0.5.
    pub blur_sigma: f64,
    /// Number of dents over all kept shells.
    pub dents: usize,
    /// Dent (ball) radius, m.
    pub dent_radius: f64,
    /// Wall-thickness variation: standard deviation of the per-shell factor f, the wall changing by
    /// 2 r (f - 1) (as if the sector radius r were f r, without opening the sectors' interfaces).
    pub thickness_sd: f64,
}

/// What to render and how.
#[derive(Clone, Debug, PartialEq)]
pub struct VoxelizeOptions {
    /// Voxel side, m.
    pub voxel: f64,
    /// Volume box (lower, upper corner), m; None for the sample's bounding box plus `margin_voxels`.
    pub bounds: Option<(DVec3, DVec3)>,
    /// Void voxels around the sample's bounding box when `bounds` is None.
    pub margin_voxels: usize,
    /// Leave out the shells that the box boundary cuts.
    pub remove_cut: bool,
    /// Imperfections.
    pub imperfections: Imperfections,
    /// Seed of every random draw.
    pub seed: u64,
}

/// The known truth of one shell of the rendered image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TubeTruth {
    /// Tube index in the sample.
    pub tube: usize,
    /// Centre (mean of its sectors' centres of mass), m.
    pub centre: DVec3,
    /// Unit axis (mean of its sectors' axes).
    pub axis: DVec3,
    /// Factor applied to its sphere radius (1 without thickness variation).
    pub radius_factor: f64,
    /// Whether the box boundary cuts it.
    pub cut: bool,
    /// Whether it is in the image (false when cut and removed).
    pub kept: bool,
}

/// One sector placed in the world, ready for inside tests.
struct PlacedSector {
    shape: SpheroPolyhedron,
    lo: DVec3,
    hi: DVec3,
    /// The shell's wall scaling, None for the nominal wall.
    wall: Option<WallScale>,
}

/// A shell's wall scaled radially about its mid-surface: a point at radial distance rho from the axis
/// is solid when the point at mid + (rho - mid) / scale is solid in the nominal shell. The wall changes
/// thickness by the factor `scale` everywhere while its sectors stay joined and its ends stay put.
#[derive(Clone, Copy, Debug)]
struct WallScale {
    centre: DVec3,
    axis: DVec3,
    mid: f64,
    scale: f64,
}

impl WallScale {
    /// The point of the nominal shell that `p` of the scaled one stands for.
    fn nominal(&self, p: DVec3) -> DVec3 {
        let d = p - self.centre;
        let along = d.dot(self.axis);
        let radial = d - along * self.axis;
        let rho = radial.length();
        if rho == 0.0 {
            return p;
        }
        let nominal = self.mid + (rho - self.mid) / self.scale;
        self.centre + along * self.axis + radial * (nominal / rho)
    }
}

impl PlacedSector {
    /// Whether `p` is within the dilation radius of the core (after the wall scaling). The signed plane
    /// distances bound the core distance from below, which settles most voxels without the exact
    /// closest-point search.
    fn contains(&self, p: DVec3) -> bool {
        let p = self.wall.map_or(p, |w| w.nominal(p));
        let s = &self.shape;
        let plane = s
            .faces
            .iter()
            .map(|f| (p - s.vertices[f.vertices[0]]).dot(f.normal))
            .fold(f64::NEG_INFINITY, f64::max);
        if plane <= 0.0 {
            return true;
        }
        if plane > s.radius {
            return false;
        }
        s.core_distance(p).0 <= s.radius
    }
}

/// A point as the docs write numbers (see [`shown`]).
fn shown_point(p: DVec3) -> String {
    format!("[{}, {}, {}]", shown(p.x), shown(p.y), shown(p.z))
}

/// A ball of void.
#[derive(Clone, Copy)]
struct Dent {
    centre: DVec3,
    radius: f64,
}

impl VoxelizeOptions {
    /// Checks the values for shells of outer radius `tube_radius` (m); the error names the option and
    /// the fix.
    pub fn validate(&self, tube_radius: f64) -> Result<(), String> {
        let im = &self.imperfections;
        crate::config::voxel_size("--voxel", self.voxel)?;
        if !(0.0..1.0).contains(&im.noise) {
            return Err(format!("--noise {} must be in [0, 1)", shown(im.noise)));
        }
        // The cap keeps the blur windows (slab + 6 sigma slices of f32) within the memory budget.
        if !(im.blur_sigma.is_finite() && (0.0..=MAX_BLUR_SIGMA).contains(&im.blur_sigma)) {
            return Err(format!(
                "--blur {} must be a sigma in voxels between 0 and {MAX_BLUR_SIGMA}",
                shown(im.blur_sigma)
            ));
        }
        crate::memory::fits(
            "--dents",
            im.dents as u64,
            std::mem::size_of::<Dent>() as u64,
            "dents",
        )?;
        if im.dents > 0
            && !(im.dent_radius.is_finite()
                && im.dent_radius > 0.0
                && im.dent_radius <= tube_radius)
        {
            return Err(format!(
                "--dent-radius {} must be a positive size in m, at most the shells' outer radius {} m (a larger dent removes the shell)",
                shown(im.dent_radius),
                shown(tube_radius)
            ));
        }
        if !(im.thickness_sd.is_finite()
            && (0.0..=MAX_THICKNESS_VARIATION).contains(&im.thickness_sd))
        {
            return Err(format!(
                "--thickness-variation {} must be a relative deviation from 0 to {MAX_THICKNESS_VARIATION}",
                shown(im.thickness_sd)
            ));
        }
        if let Some((lo, hi)) = self.bounds {
            let within = |v: DVec3| v.is_finite() && v.abs().max_element() <= MAX_CELL_DIAMETER;
            if !(within(lo) && within(hi) && hi.cmpgt(lo).all()) {
                return Err(format!(
                    "--box {} .. {}: the corners must lie within {MAX_CELL_DIAMETER} m of the origin (lengths are in metres), the upper one above the lower one on every axis",
                    shown_point(lo),
                    shown_point(hi)
                ));
            }
        }
        Ok(())
    }
}

/// Renders `sample` into a binary volume; returns it with the truth of every shell.
pub fn voxelize(
    sample: &Sample,
    opts: &VoxelizeOptions,
) -> Result<(BinaryVolume, Vec<TubeTruth>), String> {
    opts.validate(sample.tube.outer_diameter / 2.0)?;
    let geom = &sample.tube;
    let body = geom
        .sector_body()
        .map_err(|e| format!("sample tube: {e}"))?;
    let axis_in_body = body.body_to_reference.inverse() * DVec3::Z;
    let per_tube = geom.n_circ * geom.n_axial;
    let im = &opts.imperfections;
    // One sequential stream for the per-shell draws (factors, dents): independent of threads.
    let mut rng = StdRng::seed_from_u64(opts.seed);
    let mut tubes: Vec<(TubeTruth, Vec<PlacedSector>)> = Vec::with_capacity(sample.n_tubes);
    for t in 0..sample.n_tubes {
        let bodies = &sample.state.bodies[t * per_tube..(t + 1) * per_tube];
        let factor = if im.thickness_sd > 0.0 {
            let z: f64 = StandardNormal.sample(&mut rng);
            (1.0 + im.thickness_sd * z).max(0.1)
        } else {
            1.0
        };
        let radius = body.shape.radius;
        let centre = bodies.iter().map(|b| b.position).sum::<DVec3>() / per_tube as f64;
        let axis = bodies
            .iter()
            .map(|b| b.orientation * axis_in_body)
            .sum::<DVec3>()
            .normalize();
        // The wall changes by 2 r (factor - 1): scaled about its mid-surface rather than by changing the
        // sectors' r, which would open slits of 2 r (1 - factor) between thinned sectors.
        let wall = (factor != 1.0).then(|| WallScale {
            centre,
            axis,
            mid: 0.5 * (geom.inner_radius() + geom.outer_radius()),
            scale: 1.0 + 2.0 * radius * (factor - 1.0) / geom.wall_thickness,
        });
        // A thickened wall reaches r (factor - 1) beyond the nominal surfaces.
        let reach = radius * factor.max(1.0);
        let sectors: Vec<PlacedSector> = bodies
            .iter()
            .map(|b| placed_sector(b, &body.shape, reach, wall))
            .collect();
        let truth = TubeTruth {
            tube: t,
            centre,
            axis,
            radius_factor: factor,
            cut: false,
            kept: true,
        };
        tubes.push((truth, sectors));
    }
    let h = opts.voxel;
    let (lo, hi) = opts.bounds.unwrap_or_else(|| {
        let lo = tubes
            .iter()
            .flat_map(|(_, s)| s.iter().map(|s| s.lo))
            .fold(DVec3::INFINITY, DVec3::min);
        let hi = tubes
            .iter()
            .flat_map(|(_, s)| s.iter().map(|s| s.hi))
            .fold(DVec3::NEG_INFINITY, DVec3::max);
        let m = opts.margin_voxels as f64 * h;
        (lo - m, hi + m)
    });
    // The tolerance keeps a box of a whole number of voxels from gaining one by rounding.
    let n = ((hi - lo) / h - 1e-9).ceil();
    let dims = [n.x as usize, n.y as usize, n.z as usize];
    let mut volume = BinaryVolume::new(dims, h, lo)
        .map_err(|e| format!("{e} (--voxel {h} m over a box of {} m)", hi - lo))?;
    let upper = volume.upper_corner();
    for (truth, sectors) in &mut tubes {
        truth.cut = sectors
            .iter()
            .any(|s| s.lo.cmplt(lo).any() || s.hi.cmpgt(upper).any());
        truth.kept = !(truth.cut && opts.remove_cut);
    }
    let kept: Vec<usize> = (0..tubes.len()).filter(|&t| tubes[t].0.kept).collect();
    let mut dents = Vec::with_capacity(im.dents);
    if !kept.is_empty() {
        for _ in 0..im.dents {
            let (truth, _) = &tubes[kept[rng.random_range(0..kept.len())]];
            let (u, v) = truth.axis.any_orthonormal_pair();
            let theta = rng.random_range(0.0..std::f64::consts::TAU);
            let s = rng.random_range(-0.5..0.5) * geom.length;
            let outer = geom.outer_radius() + body.shape.radius * (truth.radius_factor - 1.0);
            dents.push(Dent {
                centre: truth.centre + s * truth.axis + outer * (theta.cos() * u + theta.sin() * v),
                radius: im.dent_radius,
            });
        }
    }
    let sectors: Vec<&PlacedSector> = kept.iter().flat_map(|&t| tubes[t].1.iter()).collect();
    render(&mut volume, &sectors, &dents);
    if im.blur_sigma > 0.0 {
        blur_threshold(&mut volume, im.blur_sigma);
    }
    if im.noise > 0.0 {
        add_noise(&mut volume, im.noise, opts.seed);
    }
    Ok((volume, tubes.into_iter().map(|(t, _)| t).collect()))
}

/// The sector `shape` (body frame) placed at body `b`, with its bounding box grown by `reach` and the
/// wall scaling of its tube.
fn placed_sector(
    b: &BodyState,
    shape: &SpheroPolyhedron,
    reach: f64,
    wall: Option<WallScale>,
) -> PlacedSector {
    let rot = DMat3::from_quat(b.orientation);
    let vertices: Vec<DVec3> = shape
        .vertices
        .iter()
        .map(|v| b.position + rot * *v)
        .collect();
    let lo = vertices.iter().copied().fold(DVec3::INFINITY, DVec3::min) - reach;
    let hi = vertices
        .iter()
        .copied()
        .fold(DVec3::NEG_INFINITY, DVec3::max)
        + reach;
    let placed = SpheroPolyhedron {
        vertices,
        edges: shape.edges.clone(),
        faces: shape
            .faces
            .iter()
            .map(|f| Face {
                vertices: f.vertices.clone(),
                normal: rot * f.normal,
            })
            .collect(),
        radius: shape.radius,
    };
    PlacedSector {
        shape: placed,
        lo,
        hi,
        wall,
    }
}

/// Index range of the voxel centres within [a, b] along one axis of `n` voxels from `o`.
fn centre_range(a: f64, b: f64, o: f64, h: f64, n: usize) -> std::ops::Range<usize> {
    let first = ((a - o) / h - 0.5).ceil().max(0.0);
    let last = ((b - o) / h - 0.5).floor() + 1.0;
    let last = last.min(n as f64);
    if last <= first {
        0..0
    } else {
        first as usize..last as usize
    }
}

/// Sets the voxels inside the sectors, then clears those inside the dents, slab by slab in parallel.
fn render(volume: &mut BinaryVolume, sectors: &[&PlacedSector], dents: &[Dent]) {
    let [nx, ny, nz] = volume.dims;
    let (o, h) = (volume.origin, volume.voxel_size);
    let slice = nx * ny;
    volume
        .data_mut()
        .par_chunks_mut(slice * SLAB)
        .enumerate()
        .for_each(|(slab, data)| {
            let k0 = slab * SLAB;
            let k1 = (k0 + SLAB).min(nz);
            // Only the z range of this slab: voxel centres z in [zlo, zhi].
            let zlo = o.z + (k0 as f64 + 0.5) * h;
            let zhi = o.z + (k1 as f64 - 0.5) * h;
            let mut visit = |lo: DVec3, hi: DVec3, f: &mut dyn FnMut(DVec3, &mut u8)| {
                if hi.z < zlo || lo.z > zhi {
                    return;
                }
                let (ri, rj) = (
                    centre_range(lo.x, hi.x, o.x, h, nx),
                    centre_range(lo.y, hi.y, o.y, h, ny),
                );
                for k in centre_range(lo.z, hi.z, o.z, h, nz).filter(|k| (k0..k1).contains(k)) {
                    for j in rj.clone() {
                        for i in ri.clone() {
                            let p = o + (DVec3::new(i as f64, j as f64, k as f64) + 0.5) * h;
                            f(p, &mut data[(k - k0) * slice + j * nx + i]);
                        }
                    }
                }
            };
            for s in sectors {
                visit(s.lo, s.hi, &mut |p, v| {
                    if *v == 0 && s.contains(p) {
                        *v = 1;
                    }
                });
            }
            for d in dents {
                let r = DVec3::splat(d.radius);
                visit(d.centre - r, d.centre + r, &mut |p, v| {
                    if (p - d.centre).length_squared() <= d.radius * d.radius {
                        *v = 0;
                    }
                });
            }
        });
}

/// Normalised Gaussian kernel of `sigma` voxels over +-ceil(3 sigma).
fn gaussian_kernel(sigma: f64) -> Vec<f32> {
    let half = (3.0 * sigma).ceil() as i64;
    let w: Vec<f64> = (-half..=half)
        .map(|x| (-0.5 * (x as f64 / sigma).powi(2)).exp())
        .collect();
    let sum: f64 = w.iter().sum();
    w.iter().map(|x| (x / sum) as f32).collect()
}

/// 1D convolution of `n` values read at `src[start + m stride]` into `dst` (same layout); outside the
/// volume is void.
fn convolve_line(
    src: &[f32],
    dst: &mut [f32],
    start: usize,
    stride: usize,
    n: usize,
    kernel: &[f32],
) {
    let half = kernel.len() / 2;
    for m in 0..n {
        let mut acc = 0.0f32;
        for (q, &w) in kernel.iter().enumerate() {
            let at = m + q;
            if at >= half && at - half < n {
                acc += w * src[start + (at - half) * stride];
            }
        }
        dst[start + m * stride] = acc;
    }
}

/// Gaussian blur of `sigma` voxels then threshold at 0.5, slab by slab: each slab blurs in x and y the
/// slices it needs (its own and the kernel's margin) as f32, then in z, so memory stays one extra byte
/// per voxel plus at most [`BLUR_WAVE`] windows.
fn blur_threshold(volume: &mut BinaryVolume, sigma: f64) {
    let kernel = gaussian_kernel(sigma);
    let half = kernel.len() / 2;
    let [nx, ny, nz] = volume.dims;
    let slice = nx * ny;
    let src = &*volume;
    let mut out = vec![0u8; src.data().len()];
    // Waves of BLUR_WAVE slabs: each running slab holds an f32 window, so on many cores an unbounded
    // number of them would exceed the memory budget (64 windows of 1000^2 slices at sigma 2: 5 GB).
    for (wave, slabs) in out.chunks_mut(slice * SLAB * BLUR_WAVE).enumerate() {
        slabs
            .par_chunks_mut(slice * SLAB)
            .enumerate()
            .for_each(|(s, dst)| {
                let k0 = (wave * BLUR_WAVE + s) * SLAB;
                let k1 = (k0 + SLAB).min(nz);
                let (w0, w1) = (k0.saturating_sub(half), (k1 + half).min(nz));
                let mut window = vec![0f32; (w1 - w0) * slice];
                let mut tmp = vec![0f32; slice];
                for k in w0..w1 {
                    let plane = &mut window[(k - w0) * slice..(k - w0 + 1) * slice];
                    for (p, &v) in tmp.iter_mut().zip(src.slice(k)) {
                        *p = v as f32;
                    }
                    for j in 0..ny {
                        convolve_line(&tmp, plane, j * nx, 1, nx, &kernel);
                    }
                    tmp.copy_from_slice(plane);
                    for i in 0..nx {
                        convolve_line(&tmp, plane, i, nx, ny, &kernel);
                    }
                }
                for k in k0..k1 {
                    for c in 0..slice {
                        let mut acc = 0.0f32;
                        for (q, &w) in kernel.iter().enumerate() {
                            let kk = k + q;
                            if kk >= half && kk - half < nz {
                                acc += w * window[(kk - half - w0) * slice + c];
                            }
                        }
                        dst[(k - k0) * slice + c] = (acc >= 0.5) as u8;
                    }
                }
            });
    }
    volume.replace_data(out);
}

/// Flips every voxel with probability `p`, one random stream per slab (seeded by `seed` and the slab).
fn add_noise(volume: &mut BinaryVolume, p: f64, seed: u64) {
    let chunk = volume.slice_len() * SLAB;
    volume
        .data_mut()
        .par_chunks_mut(chunk)
        .enumerate()
        .for_each(|(slab, data)| {
            // Distinct from the shell stream (seed itself) and from one another.
            let mut rng =
                StdRng::seed_from_u64(seed ^ (slab as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            for v in data {
                if rng.random::<f64>() < p {
                    *v ^= 1;
                }
            }
        });
}
