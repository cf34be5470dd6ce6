//! Multi-page TIFF stacks: one page per z slice (page 0 at the lowest z), 8- or 16-bit grey.
//!
//! Written stacks hold 0 for void and the largest value (255 or 65535) for solid, and name the voxel size
//! and origin in the first page's ImageDescription as `shellcrush-volume voxel_size_m=V origin_m=X,Y,Z`.
//! Stacks from elsewhere are read too: every page must have the same size and be 8- or 16-bit grey; their
//! voxel size must then be given, and a threshold unless the stack is binary (0 and one other value).

use super::{Binarizer, BinaryVolume};
use crate::math::DVec3;
use std::fs::File;
use std::io::{BufReader, BufWriter, Seek, SeekFrom};
use std::path::Path;
use tiff::ColorType;
use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::encoder::{TiffEncoder, colortype};
use tiff::tags::Tag;

/// Start of the ImageDescription that carries the voxel size and origin.
const DESCRIPTION_TAG: &str = "shellcrush-volume";

/// Bits per grey value of a written stack.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TiffBits {
    /// 8-bit grey, solid = 255.
    #[value(name = "8")]
    Eight,
    /// 16-bit grey, solid = 65535.
    #[value(name = "16")]
    Sixteen,
}

/// How to read a stack: threshold (grey value, solid at and above it) and voxel size (m), which overrides
/// the one the stack names.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TiffReadOptions {
    /// Grey value at and above which a voxel is solid; None for a binary stack.
    pub threshold: Option<f64>,
    /// Voxel side, m; None to take it from the stack's description.
    pub voxel_size: Option<f64>,
}

/// Writes `volume` as a multi-page TIFF at `path`.
pub fn write_tiff(volume: &BinaryVolume, path: &Path, bits: TiffBits) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("cannot write TIFF {}: {e}", path.display());
    let file = File::create(path).map_err(|e| err(&e))?;
    let mut enc = TiffEncoder::new(BufWriter::new(file)).map_err(|e| err(&e))?;
    let [nx, ny, nz] = volume.dims;
    let (w, h) = (
        u32::try_from(nx).map_err(|e| err(&e))?,
        u32::try_from(ny).map_err(|e| err(&e))?,
    );
    let o = volume.origin;
    let description = format!(
        "{DESCRIPTION_TAG} voxel_size_m={:e} origin_m={:e},{:e},{:e}",
        volume.voxel_size, o.x, o.y, o.z
    );
    for k in 0..nz {
        let slice = volume.slice(k);
        match bits {
            TiffBits::Eight => {
                let mut img = enc
                    .new_image::<colortype::Gray8>(w, h)
                    .map_err(|e| err(&e))?;
                if k == 0 {
                    img.encoder()
                        .write_tag(Tag::ImageDescription, description.as_str())
                        .map_err(|e| err(&e))?;
                }
                let page: Vec<u8> = slice.iter().map(|&v| v * u8::MAX).collect();
                img.write_data(&page).map_err(|e| err(&e))?;
            }
            TiffBits::Sixteen => {
                let mut img = enc
                    .new_image::<colortype::Gray16>(w, h)
                    .map_err(|e| err(&e))?;
                if k == 0 {
                    img.encoder()
                        .write_tag(Tag::ImageDescription, description.as_str())
                        .map_err(|e| err(&e))?;
                }
                let page: Vec<u16> = slice.iter().map(|&v| v as u16 * u16::MAX).collect();
                img.write_data(&page).map_err(|e| err(&e))?;
            }
        }
    }
    Ok(())
}

/// Voxel size and origin from a description written by [`write_tiff`]; None for any other text.
fn parse_description(text: &str) -> Option<(f64, DVec3)> {
    let mut words = text.split_whitespace();
    if words.next() != Some(DESCRIPTION_TAG) {
        return None;
    }
    let (mut size, mut origin) = (None, DVec3::ZERO);
    for w in words {
        if let Some(v) = w.strip_prefix("voxel_size_m=") {
            size = v.parse().ok();
        } else if let Some(v) = w.strip_prefix("origin_m=") {
            let c: Vec<f64> = v.split(',').filter_map(|x| x.parse().ok()).collect();
            origin = DVec3::from_slice(c.get(0..3)?);
        }
    }
    Some((size?, origin))
}

/// Reads a multi-page TIFF stack as a binary volume; errors are one line naming the file, the page and
/// the fix.
pub fn read_tiff(path: &Path, opts: &TiffReadOptions) -> Result<BinaryVolume, String> {
    let bad = |msg: String| format!("TIFF {}: {msg}", path.display());
    let file = crate::io::open_input(path)
        .map_err(|e| format!("cannot read TIFF {}: {e}", path.display()))?;
    let mut reader = BufReader::new(file);
    let truncated = |k: usize, e: tiff::TiffError| {
        bad(format!(
            "page {k}: {e}; the file may be truncated or not a TIFF"
        ))
    };
    // First pass over the page directories only: the page count and size, so the volume is allocated
    // once instead of grown page by page.
    let mut dec = Decoder::new(&mut reader).map_err(|e| truncated(0, e))?;
    let dims_of = |dec: &mut Decoder<_>, k: usize| -> Result<(u32, u32, u8), String> {
        let (w, h) = dec.dimensions().map_err(|e| truncated(k, e))?;
        match dec.colortype().map_err(|e| truncated(k, e))? {
            ColorType::Gray(b @ (8 | 16)) => Ok((w, h, b)),
            other => Err(bad(format!(
                "page {k} is {other:?}: only 8- and 16-bit grey pages are read; convert the stack"
            ))),
        }
    };
    let first = dims_of(&mut dec, 0)?;
    let description = match dec.find_tag(Tag::ImageDescription) {
        Ok(Some(v)) => v.into_string().ok(),
        _ => None,
    };
    let mut nz = 1;
    while dec.more_images() {
        dec.next_image().map_err(|e| truncated(nz, e))?;
        let d = dims_of(&mut dec, nz)?;
        if d != first {
            return Err(bad(format!(
                "page {nz} is {} x {} at {} bits, page 0 is {} x {} at {} bits: every page must be alike",
                d.0, d.1, d.2, first.0, first.1, first.2
            )));
        }
        nz += 1;
    }
    drop(dec);
    let (voxel_size, origin) = match (
        opts.voxel_size,
        description.as_deref().and_then(parse_description),
    ) {
        (Some(v), found) => (v, found.map_or(DVec3::ZERO, |f| f.1)),
        (None, Some(found)) => found,
        (None, None) => {
            return Err(bad(
                "the stack does not name its voxel size: give it (--voxel-size, m)".into(),
            ));
        }
    };
    let source = if opts.voxel_size.is_some() {
        "--voxel-size"
    } else {
        "the stack's voxel_size_m"
    };
    crate::config::voxel_size(source, voxel_size).map_err(bad)?;
    let dims = [first.0 as usize, first.1 as usize, nz];
    let mut volume = BinaryVolume::new(dims, voxel_size, origin).map_err(bad)?;
    let mut binarizer =
        Binarizer::new(opts.threshold, u32::from(first.2), "--threshold").map_err(bad)?;
    reader
        .seek(SeekFrom::Start(0))
        .map_err(|e| bad(e.to_string()))?;
    // A page of a large stack exceeds the default 256 MiB buffer limit; one page is all we decode.
    let mut limits = Limits::default();
    limits.decoding_buffer_size = limits.decoding_buffer_size.max(volume.slice_len() * 2);
    let mut dec = Decoder::new(&mut reader)
        .map_err(|e| truncated(0, e))?
        .with_limits(limits);
    for k in 0..nz {
        if k > 0 {
            dec.next_image().map_err(|e| truncated(k, e))?;
        }
        let page = dec.read_image().map_err(|e| truncated(k, e))?;
        let out = volume.slice_mut(k);
        let applied = match &page {
            DecodingResult::U8(v) => binarizer.apply(v, out),
            DecodingResult::U16(v) => binarizer.apply(v, out),
            _ => unreachable!("pages were checked to be 8- or 16-bit grey"),
        };
        applied.map_err(|e| bad(format!("page {k}: {e} (--threshold)")))?;
    }
    Ok(volume)
}
