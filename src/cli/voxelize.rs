//! `shellcrush voxelize`: a sample rendered into a 3D binary image with optional imperfections, and
//! the truth CSV of its shells.

use crate::io::Sample;
use crate::math::DVec3;
use crate::xray::command::{default_truth_path, write_truth};
use crate::xray::{
    Imperfections, VolumeFormat, VoxelizeArgs, VoxelizeOptions, voxelize, write_volume,
};

/// Renders the sample into OUT, writes the truth CSV and prints what was written.
pub fn run(args: VoxelizeArgs) -> Result<(), String> {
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
    if args.dent_radius.is_some() && args.dents == 0 {
        return Err(
            "--dent-radius is given without --dents: no dent would be made (give --dents N)".into(),
        );
    }
    let truth_path = args
        .truth
        .clone()
        .unwrap_or_else(|| default_truth_path(&args.out));
    // Both files are checked before the image is made, so that a refusal leaves neither.
    for (flag, path) in [("--out", &args.out), ("--truth", &truth_path)] {
        if path.is_dir() {
            return Err(format!(
                "{flag} {} is a directory: give a file name",
                path.display()
            ));
        }
    }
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
