//! The files an oedometer run writes besides its checkpoint and summary: oedometer.csv (its columns
//! and reader), link_strengths.csv, and the grading and orientation files at the stress levels.

use crate::analysis::orientation::abs_cos_pdf;
use crate::analysis::packing::{TubeLayout, fragment_sizes, intact_tube_axes};
use crate::analysis::sieving::{EXPERIMENTAL_SIEVES, grading};
use crate::engine::Engine;
use crate::io::CsvSeries;
use crate::math::DVec3;
use crate::protocols::RunError;
use std::path::Path;

/// Columns of oedometer.csv.
pub const COLUMNS: [&str; 16] = [
    "time_s",
    "strain_axial",
    "stress_top_pa",
    "stress_bottom_pa",
    "breakage_ratio",
    "void_ratio",
    "modified_void_ratio",
    "broken_interfaces",
    "bonded_fraction",
    "coordination",
    "inertial_number",
    "inertial_number_paper",
    "kinetic_energy_j",
    "plate_velocity_m_s",
    "phase",
    "step",
];

fn level_name(stress: f64) -> String {
    format!("{}MPa", stress / 1e6)
}

/// (strain, stress_top, b, e*) of every row of an oedometer.csv.
pub fn read_series(path: &Path) -> Result<Vec<(f64, f64, f64, f64)>, RunError> {
    let bad = |e: String| RunError::input(path, e);
    let mut reader = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let headers = reader.headers().map_err(|e| bad(e.to_string()))?.clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| bad(format!("no column {name}")))
    };
    let (cs, cst, cb, ce) = (
        col("strain_axial")?,
        col("stress_top_pa")?,
        col("breakage_ratio")?,
        col("modified_void_ratio")?,
    );
    let mut rows = Vec::new();
    for (k, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let num = |c: usize| -> Result<f64, RunError> {
            rec.get(c)
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| bad(format!("row {}: column {c} is not a number", k + 2)))
        };
        rows.push((num(cs)?, num(cst)?, num(cb)?, num(ce)?));
    }
    Ok(rows)
}

/// link_strengths.csv: the thresholds drawn for every link (tube, interface, f_I*, f_II*).
pub(super) fn write_strengths(
    engine: &Engine,
    layout: &TubeLayout,
    out: &Path,
) -> Result<(), RunError> {
    let mut csv = CsvSeries::create(
        &out.join("link_strengths.csv"),
        &[
            "tube",
            "interface",
            "strength_normal_n",
            "strength_tangential_n",
        ],
    )?;
    let n = layout.sectors_per_tube() as u32;
    for l in engine.links() {
        csv.row(&[
            (l.a / n) as f64,
            l.interface as f64,
            l.strength.normal,
            l.strength.tangential,
        ])?;
    }
    Ok(())
}

/// gsd_<stress>MPa.csv and orientation_<stress>MPa.csv at a stress level reached.
pub(super) fn write_distributions(
    engine: &Engine,
    layout: &TubeLayout,
    out: &Path,
    level: f64,
) -> Result<(), RunError> {
    let name = level_name(level);
    let gsd = grading(&fragment_sizes(engine, layout), &EXPERIMENTAL_SIEVES);
    let mut csv = CsvSeries::create(
        &out.join(format!("gsd_{name}.csv")),
        &[
            "sieve_m",
            "passing_min",
            "passing_max",
            "experimental_sieve",
        ],
    )?;
    for p in gsd {
        csv.row(&[
            p.sieve_m,
            p.passing_min,
            p.passing_max,
            p.experimental as u8 as f64,
        ])?;
    }
    let axes = intact_tube_axes(engine, layout);
    let mut csv = CsvSeries::create(
        &out.join(format!("orientation_{name}.csv")),
        &["abs_cos_alpha", "density", "intact_tubes"],
    )?;
    for (c, p) in abs_cos_pdf(&axes, DVec3::Z, 10) {
        csv.row(&[c, p, axes.len() as f64])?;
    }
    Ok(())
}
