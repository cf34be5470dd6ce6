//! X-ray images of shell packings (the paper's section 4): 3D binary volumes, their files, rendering
//! a sample into one with known truth (`shellcrush voxelize`), and finding the shells in one
//! (`shellcrush find-shells`, [`find`]).
//!
//! Files: a multi-page TIFF stack (`.tif`/`.tiff`, [`tiff_stack`]) or a JSON header with raw data
//! (`.json` + `.raw`, [`raw`]); [`read_volume`] and [`write_volume`] choose by the extension.

pub mod binarize;
pub mod command;
pub mod find;
pub mod import;
pub mod raw;
pub mod tiff_stack;
pub mod volume;
pub mod voxelize;

pub use binarize::Binarizer;
pub use command::VoxelizeArgs;
pub use find::{FindShellsArgs, find_shells_main};
pub use import::ImportShellsArgs;
pub use raw::{RawHeader, read_raw, write_raw};
pub use tiff_stack::{TiffBits, TiffReadOptions, read_tiff, write_tiff};
pub use volume::BinaryVolume;
pub use voxelize::{Imperfections, TubeTruth, VoxelizeOptions, voxelize};

use std::path::Path;

/// The two volume file kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VolumeFormat {
    /// Multi-page TIFF.
    Tiff,
    /// JSON header + raw data.
    Raw,
}

impl VolumeFormat {
    /// The kind named by `path`'s extension; the error lists the accepted ones.
    pub fn of(path: &Path) -> Result<Self, String> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("tif" | "tiff") => Ok(Self::Tiff),
            Some("json") => Ok(Self::Raw),
            _ => Err(format!(
                "{}: unknown volume file type: name it .tif/.tiff (TIFF stack) or .json (header + .raw data)",
                path.display()
            )),
        }
    }
}

/// Reads a volume, TIFF or raw by the extension (`opts` applies to TIFF stacks; a raw header carries its
/// own voxel size and threshold).
pub fn read_volume(path: &Path, opts: &TiffReadOptions) -> Result<BinaryVolume, String> {
    match VolumeFormat::of(path)? {
        VolumeFormat::Tiff => read_tiff(path, opts),
        VolumeFormat::Raw => read_raw(path),
    }
}

/// Writes a volume, TIFF (at `bits`) or raw by the extension.
pub fn write_volume(volume: &BinaryVolume, path: &Path, bits: TiffBits) -> Result<(), String> {
    match VolumeFormat::of(path)? {
        VolumeFormat::Tiff => write_tiff(volume, path, bits),
        VolumeFormat::Raw => write_raw(volume, path),
    }
}
