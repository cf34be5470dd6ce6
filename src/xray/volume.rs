//! A 3D binary image: one byte per voxel (0 void, 1 solid), x fastest, then y, then z.

use crate::math::DVec3;

/// Largest number of voxels a volume may hold: 2^31 bytes, so that a blurred copy (one more byte per
/// voxel) still fits in 4 GB.
pub const MAX_VOXELS: usize = 1 << 31;

/// A binary volume of `dims = [nx, ny, nz]` cubic voxels of side `voxel_size` (m).
///
/// One byte per voxel rather than one bit: a 1000^3 image is 1 GB, well under the 4 GB budget, and
/// slabs of whole z slices can be handed to threads as plain mutable slices.
#[derive(Clone, Debug, PartialEq)]
pub struct BinaryVolume {
    /// Number of voxels along x, y, z.
    pub dims: [usize; 3],
    /// Voxel side, m.
    pub voxel_size: f64,
    /// Lower corner of voxel (0, 0, 0), m: voxel (i, j, k) spans origin + [i, i+1] x voxel_size, etc.
    pub origin: DVec3,
    data: Vec<u8>,
}

impl BinaryVolume {
    /// An all-void volume; the error names the bad dimension or voxel size.
    pub fn new(dims: [usize; 3], voxel_size: f64, origin: DVec3) -> Result<Self, String> {
        let n = Self::voxel_count(dims)?;
        if !(voxel_size.is_finite() && voxel_size > 0.0) {
            return Err(format!(
                "voxel size {voxel_size} m must be a positive number"
            ));
        }
        if !origin.is_finite() {
            return Err(format!("origin {origin} m must be finite"));
        }
        Ok(Self {
            dims,
            voxel_size,
            origin,
            data: vec![0; n],
        })
    }

    /// nx ny nz, checked: every dimension at least 1, at most [`MAX_VOXELS`] voxels in all, and the
    /// volume with its blurred copy within this machine's memory.
    pub fn voxel_count(dims: [usize; 3]) -> Result<usize, String> {
        let [nx, ny, nz] = dims;
        if dims.contains(&0) {
            return Err(format!(
                "dims {nx} x {ny} x {nz}: every dimension must be at least 1"
            ));
        }
        nx.checked_mul(ny)
            .and_then(|v| v.checked_mul(nz))
            .filter(|&v| v <= MAX_VOXELS)
            .ok_or_else(|| {
                format!(
                    "dims {nx} x {ny} x {nz} exceed {MAX_VOXELS} voxels: use a larger voxel or a smaller box"
                )
            })
            .and_then(|n| {
                crate::memory::fits(&format!("dims {nx} x {ny} x {nz}"), n as u64, 2, "voxels")
                    .map(|()| n)
            })
    }

    /// Voxels in one z slice, nx ny.
    pub fn slice_len(&self) -> usize {
        self.dims[0] * self.dims[1]
    }

    /// Linear index of voxel (i, j, k).
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Whether voxel (i, j, k) is solid.
    pub fn get(&self, i: usize, j: usize, k: usize) -> bool {
        self.data[self.index(i, j, k)] != 0
    }

    /// Makes voxel (i, j, k) solid or void.
    pub fn set(&mut self, i: usize, j: usize, k: usize, solid: bool) {
        let at = self.index(i, j, k);
        self.data[at] = solid as u8;
    }

    /// Centre of voxel (i, j, k), m.
    pub fn voxel_centre(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.origin + (DVec3::new(i as f64, j as f64, k as f64) + 0.5) * self.voxel_size
    }

    /// Upper corner of the volume, m.
    pub fn upper_corner(&self) -> DVec3 {
        self.origin
            + DVec3::new(
                self.dims[0] as f64,
                self.dims[1] as f64,
                self.dims[2] as f64,
            ) * self.voxel_size
    }

    /// The voxels, 0 or 1, x fastest then y then z.
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    /// The voxels, mutable; writers must keep every byte 0 or 1.
    pub fn data_mut(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// Replaces the voxels by `data` (same length, bytes 0 or 1).
    pub fn replace_data(&mut self, data: Vec<u8>) {
        assert_eq!(data.len(), self.data.len(), "voxel buffer length");
        self.data = data;
    }

    /// z slice `k`.
    pub fn slice(&self, k: usize) -> &[u8] {
        let n = self.slice_len();
        &self.data[k * n..(k + 1) * n]
    }

    /// z slice `k`, mutable.
    pub fn slice_mut(&mut self, k: usize) -> &mut [u8] {
        let n = self.slice_len();
        &mut self.data[k * n..(k + 1) * n]
    }

    /// Number of solid voxels.
    pub fn solid_count(&self) -> usize {
        self.data.iter().map(|&v| v as usize).sum()
    }

    /// Solid voxels over all voxels.
    pub fn solid_fraction(&self) -> f64 {
        self.solid_count() as f64 / self.data.len() as f64
    }

    /// Solid volume, m^3.
    pub fn solid_volume(&self) -> f64 {
        self.solid_count() as f64 * self.voxel_size.powi(3)
    }
}
