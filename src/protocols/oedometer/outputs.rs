//! The files an oedometer run writes besides its checkpoint and summary: oedometer.csv (its reader;
//! the row type is [`OedometerRow`]), link_strengths.csv ([`LinkStrengthRow`]), and the grading and
//! orientation files at the stress levels ([`GradingRow`], [`OrientationRow`]).

use crate::analysis::orientation::abs_cos_pdf;
use crate::analysis::packing::{TubeLayout, fragment_sizes, intact_tube_axes};
use crate::analysis::sieving::{EXPERIMENTAL_SIEVES, grading};
use crate::engine::Engine;
use crate::io::{
    CsvSeries, GradingRow, LinkStrengthRow, OedometerRow, OrientationRow, Row, read_rows,
};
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
    let mut csv = CsvSeries::create(&out.join("link_strengths.csv"), LinkStrengthRow::COLUMNS)?;
    let n = layout.sectors_per_tube() as u32;
    for l in engine.links() {
        let row = LinkStrengthRow {
            tube: (l.a / n) as f64,
            interface: l.interface as f64,
            strength_normal_n: l.strength.normal,
            strength_tangential_n: l.strength.tangential,
        };
        csv.row(&row.values())?;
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
    let mut csv = CsvSeries::create(&out.join(format!("gsd_{name}.csv")), GradingRow::COLUMNS)?;
    for p in gsd {
        let row = GradingRow {
            sieve_m: p.sieve_m,
            passing_min: p.passing_min,
            passing_max: p.passing_max,
            experimental_sieve: p.experimental as u8 as f64,
        };
        csv.row(&row.values())?;
    }
    let axes = intact_tube_axes(engine, layout);
    let mut csv = CsvSeries::create(
        &out.join(format!("orientation_{name}.csv")),
        OrientationRow::COLUMNS,
    )?;
    for (abs_cos_alpha, density) in abs_cos_pdf(&axes, DVec3::Z, 10) {
        let row = OrientationRow {
            abs_cos_alpha,
            density,
            intact_tubes: axes.len() as f64,
        };
        csv.row(&row.values())?;
    }
    Ok(())
}
