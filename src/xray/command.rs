//! `shellcrush voxelize`: a sample rendered into a binary volume, and its truth CSV.

use super::{
    Imperfections, TiffBits, TubeTruth, VolumeFormat, VoxelizeOptions, voxelize, write_volume,
};
use crate::io::Sample;
use crate::math::DVec3;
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

/// Runs `shellcrush voxelize`.
pub fn voxelize_main(args: &VoxelizeArgs) -> Result<(), String> {
    VolumeFormat::of(&args.out).map_err(|e| format!("--out {e}"))?;
    let bounds = match args.bounds.as_deref() {
        None => None,
        Some(&[x0, y0, z0, x1, y1, z1]) => Some((DVec3::new(x0, y0, z0), DVec3::new(x1, y1, z1))),
        Some(b) => {
            return Err(format!(
                "--box has {} values: give 6, xmin,ymin,zmin,xmax,ymax,zmax in m",
                b.len()
            ));
        }
    };
    let sample = Sample::read(&args.sample)?;
    let opts = VoxelizeOptions {
        voxel: args.voxel,
        bounds,
        margin_voxels: args.margin,
        remove_cut: args.remove_cut,
        imperfections: Imperfections {
            noise: args.noise,
            blur_sigma: args.blur,
            dents: args.dents,
            dent_radius: args.dent_radius.unwrap_or(sample.tube.wall_thickness / 2.0),
            thickness_sd: args.thickness_variation,
        },
        seed: args.seed,
    };
    let (volume, truth) = voxelize(&sample, &opts)?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        crate::io::ensure_dir(dir).map_err(|e| e.to_string())?;
    }
    write_volume(&volume, &args.out, args.bits)?;
    let truth_path = args
        .truth
        .clone()
        .unwrap_or_else(|| default_truth_path(&args.out));
    write_truth(&truth_path, &truth)?;
    let [nx, ny, nz] = volume.dims;
    let kept = truth.iter().filter(|t| t.kept).count();
    println!(
        "voxelize: {nx} x {ny} x {nz} voxels of {} m, solid fraction {:.4}, {kept} of {} shells kept; wrote {} and {}",
        volume.voxel_size,
        volume.solid_fraction(),
        truth.len(),
        args.out.display(),
        truth_path.display()
    );
    Ok(())
}
