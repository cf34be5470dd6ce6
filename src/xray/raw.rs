//! Raw volumes: a JSON header `NAME.json` next to the voxel data `NAME.raw`.
//!
//! Header fields (all required unless said):
//! - `format`: always `"shellcrush-volume"`; `version`: 1;
//! - `dims`: `[nx, ny, nz]`, voxels along x, y, z;
//! - `voxel_size_m`: voxel side, m; `origin_m`: `[x, y, z]`, lower corner of voxel (0, 0, 0), m
//!   (optional, default 0);
//! - `dtype`: `"u8"` (one byte per voxel) or `"u16"` (two bytes, little-endian);
//! - `threshold`: optional grey value; a voxel >= threshold is solid. Without it the data must be binary
//!   (0 and one other value).
//!
//! The data are the nx ny nz values with x fastest, then y, then z (z slices one after the other), and
//! nothing else: a file of another size is an error naming the expected and found bytes.

use super::{Binarizer, BinaryVolume};
use crate::math::DVec3;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// Format tag of raw volume headers.
pub const VOLUME_FORMAT: &str = "shellcrush-volume";
/// Current raw volume header version.
pub const VOLUME_VERSION: u32 = 1;

/// The JSON header of a raw volume.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawHeader {
    /// Always [`VOLUME_FORMAT`].
    pub format: String,
    /// [`VOLUME_VERSION`].
    pub version: u32,
    /// Voxels along x, y, z.
    pub dims: [usize; 3],
    /// Voxel side, m.
    pub voxel_size_m: f64,
    /// Lower corner of voxel (0, 0, 0), m.
    #[serde(default)]
    pub origin_m: [f64; 3],
    /// `"u8"` or `"u16"` (little-endian).
    pub dtype: String,
    /// Grey value at and above which a voxel is solid; None for binary data.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
}

/// The data file of header `path`: the same name with extension `.raw`.
pub fn raw_data_path(path: &Path) -> PathBuf {
    path.with_extension("raw")
}

/// Writes `volume` as header `path` (`NAME.json`) and data `NAME.raw`, one byte 0/1 per voxel.
pub fn write_raw(volume: &BinaryVolume, path: &Path) -> Result<(), String> {
    let data_path = raw_data_path(path);
    let io_err = |p: &Path, e: std::io::Error| format!("cannot write {}: {e}", p.display());
    let file = File::create(&data_path).map_err(|e| io_err(&data_path, e))?;
    let mut w = BufWriter::new(file);
    w.write_all(volume.data())
        .and_then(|_| w.flush())
        .map_err(|e| io_err(&data_path, e))?;
    let o = volume.origin;
    let header = RawHeader {
        format: VOLUME_FORMAT.into(),
        version: VOLUME_VERSION,
        dims: volume.dims,
        voxel_size_m: volume.voxel_size,
        origin_m: [o.x, o.y, o.z],
        dtype: "u8".into(),
        threshold: None,
    };
    crate::io::write_json_atomic(path, &header).map_err(|e| e.to_string())
}

/// Reads a raw volume from its header `path`; errors are one line naming the file and the fix.
pub fn read_raw(path: &Path) -> Result<BinaryVolume, String> {
    let bad = |msg: String| format!("volume header {}: {msg}", path.display());
    let text = crate::io::read_input_text(path)
        .map_err(|e| format!("cannot read volume header {}: {e}", path.display()))?;
    let h: RawHeader = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if h.format != VOLUME_FORMAT {
        return Err(bad(format!(
            "format is {:?}, expected \"{VOLUME_FORMAT}\"",
            h.format
        )));
    }
    if h.version != VOLUME_VERSION {
        return Err(bad(format!(
            "version {} is not supported (only {VOLUME_VERSION})",
            h.version
        )));
    }
    let bytes_per_voxel = match h.dtype.as_str() {
        "u8" => 1,
        "u16" => 2,
        other => {
            return Err(bad(format!(
                "dtype {other:?} is not supported: use \"u8\" or \"u16\""
            )));
        }
    };
    crate::config::voxel_size("header field voxel_size_m", h.voxel_size_m).map_err(bad)?;
    let voxels = BinaryVolume::voxel_count(h.dims).map_err(bad)?;
    let mut binarizer = Binarizer::new(
        h.threshold,
        8 * bytes_per_voxel as u32,
        "header field threshold",
    )
    .map_err(bad)?;
    let data_path = raw_data_path(path);
    let bad_data = |msg: String| format!("volume data {}: {msg}", data_path.display());
    let file = crate::io::open_input(&data_path)
        .map_err(|e| format!("cannot read volume data {}: {e}", data_path.display()))?;
    let found = file.metadata().map_err(|e| bad_data(e.to_string()))?.len();
    let [nx, ny, nz] = h.dims;
    let expected = (voxels * bytes_per_voxel) as u64;
    if found != expected {
        return Err(bad_data(format!(
            "expected {expected} bytes ({nx} x {ny} x {nz} voxels of {}), found {found}: the header's dims or dtype do not match the data",
            h.dtype
        )));
    }
    // Allocated once the data are known to hold it.
    let origin = DVec3::from_array(h.origin_m);
    let mut volume = BinaryVolume::new(h.dims, h.voxel_size_m, origin).map_err(bad)?;
    // Slice by slice, so a u16 volume never sits in memory as grey values.
    let mut reader = BufReader::new(file);
    let mut buf = vec![0u8; volume.slice_len() * bytes_per_voxel];
    let mut grey16 = vec![
        0u16;
        if bytes_per_voxel == 2 {
            volume.slice_len()
        } else {
            0
        }
    ];
    for k in 0..nz {
        reader
            .read_exact(&mut buf)
            .map_err(|e| bad_data(format!("slice {k}: {e}")))?;
        let out = volume.slice_mut(k);
        let result = if bytes_per_voxel == 1 {
            binarizer.apply(&buf, out)
        } else {
            for (g, b) in grey16.iter_mut().zip(buf.chunks_exact(2)) {
                *g = u16::from_le_bytes([b[0], b[1]]);
            }
            binarizer.apply(&grey16, out)
        };
        result.map_err(|e| bad_data(format!("slice {k}: {e} (header field `threshold`)")))?;
    }
    Ok(volume)
}
