//! The zone of interest: a box within the image where search points count and shells are counted.

use super::ZoneConfig;
use crate::math::DVec3;
use crate::xray::BinaryVolume;

/// A box of the image, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Zone {
    /// Lower corner, m.
    pub lower: DVec3,
    /// Upper corner, m.
    pub upper: DVec3,
}

impl Zone {
    /// The whole image.
    pub fn whole(volume: &BinaryVolume) -> Self {
        Self {
            lower: volume.origin,
            upper: volume.upper_corner(),
        }
    }

    /// The configured zone within `volume`; the error says when it misses the image.
    pub fn new(cfg: &ZoneConfig, volume: &BinaryVolume) -> Result<Self, String> {
        let image = Self::whole(volume);
        let (lower, upper) = match (cfg.lower, cfg.upper) {
            (Some(lo), Some(hi)) => (
                DVec3::from_array(lo).max(image.lower),
                DVec3::from_array(hi).min(image.upper),
            ),
            _ => (
                image.lower + DVec3::splat(cfg.margin),
                image.upper - DVec3::splat(cfg.margin),
            ),
        };
        if !upper.cmpgt(lower).all() {
            return Err(format!(
                "the zone of interest {lower} .. {upper} m is empty within the image {} .. {} m: change [zone]",
                image.lower, image.upper
            ));
        }
        Ok(Self { lower, upper })
    }

    /// Whether `p` lies in the zone.
    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.lower).all() && p.cmplt(self.upper).all()
    }

    /// Volume of the zone, m^3.
    pub fn volume(&self) -> f64 {
        (self.upper - self.lower).element_product()
    }

    /// The voxel holding `p` when `p` is in the zone: whether it is solid; None outside the zone.
    pub fn solid_at(&self, volume: &BinaryVolume, p: DVec3) -> Option<bool> {
        if !self.contains(p) {
            return None;
        }
        voxel_at(volume, p).map(|[i, j, k]| volume.get(i, j, k))
    }
}

/// Indices of the voxel holding `p`, None outside the image.
pub fn voxel_at(volume: &BinaryVolume, p: DVec3) -> Option<[usize; 3]> {
    let q = (p - volume.origin) / volume.voxel_size;
    if !(q.cmpge(DVec3::ZERO).all()) {
        return None;
    }
    let idx = [q.x as usize, q.y as usize, q.z as usize];
    (0..3).all(|a| idx[a] < volume.dims[a]).then_some(idx)
}
