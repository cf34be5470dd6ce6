//! The arguments of `shellcrush voxelize` (a sample rendered into a binary volume) and the truth CSV
//! it writes; the command runs in `cli::voxelize`.

use super::{TiffBits, TubeTruth};
use std::path::{Path, PathBuf};

/// Arguments of `shellcrush voxelize`.
#[derive(Clone, Debug, clap::Args)]
pub struct VoxelizeArgs {
    /// Sample file (written by `deposit` or `import-rockable`).
    pub sample: PathBuf,
    /// Voxel side, m.
    #[arg(long)]
    pub voxel: f64,
    /// Output image: NAME.tif/.tiff (multi-page TIFF) or NAME.json (header, with the data in NAME.raw).
    #[arg(long)]
    pub out: PathBuf,
    /// Truth CSV (default: NAME_truth.csv next to the image).
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// Volume box xmin,ymin,zmin,xmax,ymax,zmax, m (default: the sample's bounding box plus --margin).
    #[arg(long = "box", value_delimiter = ',', allow_hyphen_values = true)]
    pub bounds: Option<Vec<f64>>,
    /// Void voxels around the sample's bounding box (without --box).
    #[arg(long, default_value_t = 2)]
    pub margin: usize,
    /// Leave out the shells cut by the box boundary (they stay in the truth CSV with kept = 0).
    #[arg(long)]
    pub remove_cut: bool,
    /// Salt-and-pepper noise: probability that a voxel is flipped.
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// Gaussian blur sigma, voxels, followed by a threshold at 0.5 (0: none).
    #[arg(long, default_value_t = 0.0)]
    pub blur: f64,
    /// Number of dents (void balls on the shells' outer surfaces).
    #[arg(long, default_value_t = 0)]
    pub dents: usize,
    /// Dent radius, m (default: half the wall thickness).
    #[arg(long)]
    pub dent_radius: Option<f64>,
    /// Relative standard deviation of each shell's sphere radius (wall-thickness variation).
    #[arg(long, default_value_t = 0.0)]
    pub thickness_variation: f64,
    /// Seed of the imperfections.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Bits per grey value of a TIFF output.
    #[arg(long, value_enum, default_value = "8")]
    pub bits: TiffBits,
}

/// The truth CSV next to image `out`: NAME_truth.csv.
pub fn default_truth_path(out: &Path) -> PathBuf {
    let stem = out.file_stem().unwrap_or_default().to_string_lossy();
    out.with_file_name(format!("{stem}_truth.csv"))
}

/// Writes the truth CSV: one row per tube of the sample, with its centre (m), unit axis, sphere radius
/// factor, and whether the box cuts it and whether it is in the image (0/1).
pub fn write_truth(path: &Path, truth: &[TubeTruth]) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| format!("cannot write truth CSV {}: {e}", path.display());
    let mut w = csv::Writer::from_path(path).map_err(|e| err(&e))?;
    w.write_record([
        "tube",
        "x_m",
        "y_m",
        "z_m",
        "axis_x",
        "axis_y",
        "axis_z",
        "radius_factor",
        "cut",
        "kept",
    ])
    .map_err(|e| err(&e))?;
    for t in truth {
        let (c, a) = (t.centre, t.axis);
        w.write_record([
            t.tube.to_string(),
            c.x.to_string(),
            c.y.to_string(),
            c.z.to_string(),
            a.x.to_string(),
            a.y.to_string(),
            a.z.to_string(),
            t.radius_factor.to_string(),
            (t.cut as u8).to_string(),
            (t.kept as u8).to_string(),
        ])
        .map_err(|e| err(&e))?;
    }
    w.flush().map_err(|e| err(&e))
}
