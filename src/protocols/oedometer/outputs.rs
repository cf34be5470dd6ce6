//! The files an oedometer run writes besides its checkpoint and summary: oedometer.csv (its reader;
//! the row type is [`OedometerRow`]), link_strengths.csv, and the grading and orientation files at the
//! stress levels.

use crate::analysis::orientation::abs_cos_pdf;
use crate::analysis::packing::{TubeLayout, fragment_sizes, intact_tube_axes};
use crate::analysis::sieving::{EXPERIMENTAL_SIEVES, grading};
use crate::engine::Engine;
use crate::io::{CsvSeries, OedometerRow, read_rows};
use crate::math::DVec3;
use crate::protocols::RunError;
use std::path::Path;

fn level_name(stress: f64) -> String {
    format!("{}MPa", stress / 1e6)
}

/// Every row of an oedometer.csv.
pub fn read_series(path: &Path) -> Result<Vec<OedometerRow>, RunError> {
    read_rows(path).map_err(|e| RunError::input(path, e))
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
