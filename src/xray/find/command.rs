//! `shellcrush find-shells IMAGE CONFIG.toml --out DIR`: detections, the |cos alpha| pdf, the number
//! density, and with `--truth` the comparison with a rendered image's truth.

use super::compare::{Comparison, Match, compare, read_truth};
use super::{Detection, FindConfig, find_shells};
use crate::analysis::orientation::abs_cos_pdf;
use crate::math::DVec3;
use crate::plot::{Figure, Series, Style};
use crate::xray::{TiffReadOptions, read_volume};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Bins of the |cos alpha| pdf.
pub const PDF_BINS: usize = 10;

/// Arguments of `shellcrush find-shells`.
#[derive(Clone, Debug, clap::Args)]
pub struct FindShellsArgs {
    /// Binary image: NAME.tif/.tiff (multi-page TIFF) or NAME.json (header, data in NAME.raw).
    pub image: PathBuf,
    /// Search config (see configs/find-shells.toml); lengths in m.
    pub config: PathBuf,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Grey value at and above which a TIFF voxel is solid (needed unless the stack is binary).
    #[arg(long, value_parser = crate::config::flags::non_negative)]
    pub threshold: Option<f64>,
    /// Voxel side of a TIFF stack, m (overrides the one the stack names).
    #[arg(long, value_parser = crate::config::flags::positive)]
    pub voxel_size: Option<f64>,
    /// Truth CSV of a rendered image (written by voxelize): adds the comparison to the summary.
    #[arg(long)]
    pub truth: Option<PathBuf>,
}

/// Writes a detections CSV (detections.csv, rejected.csv): shell, centre (m), unit axis, error E and
/// N_ZOI.
pub fn write_detections(path: &Path, detections: &[Detection]) -> Result<(), String> {
    let mut text = String::from("shell,x_m,y_m,z_m,axis_x,axis_y,axis_z,error,n_zoi\n");
    for (k, d) in detections.iter().enumerate() {
        let (c, a) = (d.centre, d.axis);
        let _ = writeln!(
            text,
            "{k},{},{},{},{},{},{},{},{}",
            c.x, c.y, c.z, a.x, a.y, a.z, d.error, d.n_zoi
        );
    }
    crate::io::write_text_atomic(path, &text).map_err(|e| e.to_string())
}

/// Writes matches.csv: one row per truth shell with its detection and errors.
fn write_matches(path: &Path, matches: &[Match]) -> Result<(), String> {
    let mut text =
        String::from("tube,cut,kept,countable,detection,axis_error_deg,position_error_voxels\n");
    for m in matches {
        let _ = writeln!(
            text,
            "{},{},{},{},{},{},{}",
            m.truth.tube,
            m.truth.cut as u8,
            m.truth.kept as u8,
            m.countable as u8,
            m.detection.map_or(String::new(), |d| d.to_string()),
            m.axis_error_deg,
            m.position_error_voxels
        );
    }
    crate::io::write_text_atomic(path, &text).map_err(|e| e.to_string())
}

/// Writes OUT/orientation_pdf.csv and OUT/plots/orientation_pdf.{png,svg}: the pdf of |cos alpha| of
/// the `detected` shells' axes, and the truth's where it was given.
fn write_orientation_pdf(
    out: &Path,
    pdf: &[(f64, f64)],
    truth_pdf: Option<&[(f64, f64)]>,
    detected: usize,
) -> Result<(), String> {
    let mut text = String::from("abs_cos_alpha,pdf_detected");
    text.push_str(if truth_pdf.is_some() {
        ",pdf_truth\n"
    } else {
        "\n"
    });
    for (k, (x, p)) in pdf.iter().enumerate() {
        let _ = write!(text, "{x},{p}");
        if let Some(t) = truth_pdf {
            let _ = write!(text, ",{}", t[k].1);
        }
        text.push('\n');
    }
    crate::io::write_text_atomic(&out.join("orientation_pdf.csv"), &text)
        .map_err(|e| e.to_string())?;
    let plots = out.join("plots");
    crate::io::ensure_dir(&plots).map_err(|e| e.to_string())?;
    let mut series = vec![Series {
        label: "detected".into(),
        points: pdf.to_vec(),
        style: Style::Line,
    }];
    if let Some(t) = truth_pdf {
        series.push(Series {
            label: "truth (shells not cut by the boundary)".into(),
            points: t.to_vec(),
            style: Style::Dashed,
        });
    }
    Figure {
        title: format!("shell orientation: pdf of |cos alpha| ({detected} shells)"),
        x_label: "|cos alpha| (0 horizontal, 1 vertical)".into(),
        y_label: "pdf".into(),
        series,
        ..Figure::default()
    }
    .save(&plots.join("orientation_pdf"))?;
    Ok(())
}

/// Runs `shellcrush find-shells`.
pub fn find_shells_main(args: &FindShellsArgs) -> Result<(), String> {
    let cfg: FindConfig = crate::config::load(Some(&args.config)).map_err(|e| e.to_string())?;
    cfg.validate()
        .map_err(|e| format!("{}: {e}", args.config.display()))?;
    let truth = args.truth.as_deref().map(read_truth).transpose()?;
    let started = Instant::now();
    let volume = read_volume(
        &args.image,
        &TiffReadOptions {
            threshold: args.threshold,
            voxel_size: args.voxel_size,
        },
    )?;
    let read_s = started.elapsed().as_secs_f64();
    let result =
        find_shells(&volume, &cfg).map_err(|e| format!("{}: {e}", args.image.display()))?;
    crate::io::ensure_dir(&args.out).map_err(|e| e.to_string())?;
    write_detections(&args.out.join("detections.csv"), &result.detections)?;
    write_detections(&args.out.join("rejected.csv"), &result.rejected)?;

    let axes: Vec<DVec3> = result.detections.iter().map(|d| d.axis).collect();
    let pdf = abs_cos_pdf(&axes, DVec3::Z, PDF_BINS);
    let comparison: Option<(Vec<Match>, Comparison)> = truth.as_ref().map(|t| {
        compare(
            &result.detections,
            t,
            &result.zone,
            volume.voxel_size,
            cfg.shell.inner_radius(),
            PDF_BINS,
        )
    });
    let truth_pdf = comparison.as_ref().map(|(m, _)| {
        let axes: Vec<DVec3> = m
            .iter()
            .filter(|m| m.countable)
            .map(|m| m.truth.axis)
            .collect();
        abs_cos_pdf(&axes, DVec3::Z, PDF_BINS)
    });
    write_orientation_pdf(
        &args.out,
        &pdf,
        truth_pdf.as_deref(),
        result.detections.len(),
    )?;
    if let Some((m, _)) = &comparison {
        write_matches(&args.out.join("matches.csv"), m)?;
    }

    let in_zone = result
        .detections
        .iter()
        .filter(|d| result.zone.contains(d.centre))
        .count();
    let density = in_zone as f64 / result.zone.volume();
    let summary = serde_json::json!({
        "image": args.image.display().to_string(),
        "dims": volume.dims,
        "voxel_size_m": volume.voxel_size,
        "solid_fraction": volume.solid_fraction(),
        "zone_lower_m": result.zone.lower.to_array(),
        "zone_upper_m": result.zone.upper.to_array(),
        "zone_volume_m3": result.zone.volume(),
        "detected": result.detections.len(),
        "detected_in_zone": in_zone,
        "number_density_per_m3": density,
        "coarse_factor": result.coarse_factor,
        "ring_radii_m": cfg.ring_radii(),
        "search_points": 2 * cfg.search.points_around * cfg.search.points_along,
        "counts": result.counts,
        "timings": {
            "read_s": read_s,
            "stages": result.timings,
            "total_s": started.elapsed().as_secs_f64(),
            "threads": rayon::current_num_threads(),
        },
        "comparison": comparison.as_ref().map(|(_, c)| c),
        "config": cfg,
    });
    crate::io::write_json_atomic(&args.out.join("summary.json"), &summary)
        .map_err(|e| e.to_string())?;
    let mut line = format!(
        "find-shells: {} shells ({} in the zone, {density:.0} per m^3) in {:.1} s",
        result.detections.len(),
        in_zone,
        started.elapsed().as_secs_f64()
    );
    if let Some((_, c)) = &comparison {
        let _ = write!(
            line,
            "; against the truth: {}/{} detected ({:.1} %), {} false positives, median axis error {:.2} deg, median position error {:.2} voxels",
            c.detected_countable,
            c.countable,
            100.0 * c.detection_rate,
            c.false_positives,
            c.median_axis_error_deg,
            c.median_position_error_voxels
        );
    }
    println!("{line}; wrote {}", args.out.display());
    Ok(())
}
