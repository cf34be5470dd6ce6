//! Both definitions of a broken tube through a whole run, read from its last checkpoint: every
//! interface keeps the time it broke, so the state a run ends in holds its whole breakage history, and
//! a finished run gets the second definition without being run again.

use super::cell::{CellSetup, build_cell};
use super::checkpoint::{checkpoint_in, read_checkpoint};
use crate::analysis::packing::{TubeBreaks, tube_breaks};
use crate::analysis::prediction::{
    fit_breakage_slope, fit_breakage_slope_through_origin, virgin_loading,
};
use crate::analysis::void_ratio::modified_void_ratio_extremes;
use crate::io::Sample;
use crate::protocols::RunError;
use std::path::Path;

/// When each tube of a run broke by either definition, and the tube-scale void ratio E0 that e* uses.
#[derive(Clone, Debug)]
pub struct RunBreakage {
    /// Per tube, in sample order.
    pub tubes: Vec<TubeBreaks>,
    /// E0 = V_v^i / V_s^i of the model tube.
    pub tube_void_ratio: f64,
}

/// The breakage history of the oedometer run in `dir`, started from `sample`, at its checkpoint.
pub fn run_breakage(dir: &Path, sample: &Sample) -> Result<RunBreakage, RunError> {
    let path = checkpoint_in(dir).ok_or_else(|| {
        RunError::input(
            dir.join(super::CHECKPOINT_FILE),
            "no checkpoint: the breakage history is read from a run's checkpoint",
        )
    })?;
    let cp = read_checkpoint(&path)?;
    let CellSetup {
        mut engine, layout, ..
    } = build_cell(&cp.config, sample)?;
    let bad = |e: String| RunError::input(&path, e);
    cp.check(&cp.config, sample, &dir.join("oedometer.csv"), engine.dt())
        .map_err(bad)?;
    engine.restore(&cp.state).map_err(|e| bad(e.to_string()))?;
    Ok(RunBreakage {
        tubes: tube_breaks(engine.interfaces(), &layout),
        tube_void_ratio: layout.tube_void_ratio(),
    })
}

/// The paper's breakage markers of one definition of b along a run's rows.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct BreakageMarkers {
    /// Least-squares line of b against strain over phase II (0.05 <= b <= 0.8, virgin loading):
    /// (slope, intercept).
    pub slope: Option<(f64, f64)>,
    /// The same points fitted through the origin (the model's form).
    pub slope_through_origin: Option<f64>,
    /// First strain of the virgin loading with b >= 0.05 (phase II begins).
    pub phase_two_from: Option<f64>,
    /// First strain of the virgin loading with b >= 0.8 (phase III, the paper's section 6.1).
    pub phase_three_from: Option<f64>,
    /// The minimum of e* before its largest rise, (strain, e*).
    pub min_modified_void_ratio: (f64, f64),
    /// The top of that rise, (strain, e*).
    pub max_modified_void_ratio: (f64, f64),
}

/// The markers of rows (strain, b, e*) in file order, as the run's summary computes them: the virgin
/// loading (an unload and the reload back to its strain left out), the seat's negative strains left out.
pub fn breakage_markers(rows: &[(f64, f64, f64)]) -> BreakageMarkers {
    let strains: Vec<f64> = rows.iter().map(|r| r.0).collect();
    let bs: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let virgin: Vec<usize> = virgin_loading(&strains)
        .into_iter()
        .filter(|&k| strains[k] >= 0.0)
        .collect();
    let first_at = |level: f64| {
        virgin
            .iter()
            .find(|&&k| bs[k] >= level)
            .map(|&k| strains[k])
    };
    let curve: Vec<(f64, f64)> = virgin.iter().map(|&k| (strains[k], rows[k].2)).collect();
    let (min_modified_void_ratio, max_modified_void_ratio) = modified_void_ratio_extremes(&curve);
    BreakageMarkers {
        slope: fit_breakage_slope(&strains, &bs, 0.05, 0.8),
        slope_through_origin: fit_breakage_slope_through_origin(&strains, &bs, 0.05, 0.8),
        phase_two_from: first_at(0.05),
        phase_three_from: first_at(0.8),
        min_modified_void_ratio,
        max_modified_void_ratio,
    }
}
