//! `shellcrush predict`: the paper's analytic e*(strain), written as CSV, next to a simulated run or alone.

use super::oedometer::read_series;
use crate::analysis::prediction::{BreakageLine, fit_breakage_slope, predict};
use crate::io::{PredictionRow, RunPredictionRow, csv_text};
use crate::protocols::deposit::oedometer_shell;
use std::io::Write;
use std::path::Path;

/// Writes the prediction. With `run`: e0 and E0 from its summary.json (the model basis of its e*), strains
/// from its oedometer.csv (the test's, from strain 0); output `run/prediction.csv` with two models side
/// by side: the run's own phase-II line of b (slope and onset fitted, or `slope` through the origin if
/// given) and the paper's b = 2 strain (Eq. 18), rows [`RunPredictionRow`]. Without: `e0` is required,
/// the paper's line is used unless `slope` is given, and the rows are [`PredictionRow`]s.
pub fn run(
    run: Option<&Path>,
    e0: Option<f64>,
    tube_void_ratio: Option<f64>,
    slope: Option<f64>,
    max_strain: f64,
    out: Option<&Path>,
) -> Result<(), String> {
    if let Some(dir) = run {
        if e0.is_some() || tube_void_ratio.is_some() || out.is_some() {
            return Err("predict: --run takes e0, E0 and the output place from the run; drop --e0, --tube-void-ratio and --out".into());
        }
        let summary_path = dir.join("summary.json");
        let text = std::fs::read_to_string(&summary_path)
            .map_err(|e| format!("cannot read {}: {e}", summary_path.display()))?;
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", summary_path.display()))?;
        let get = |k: &str| {
            v[k].as_f64().ok_or_else(|| {
                format!(
                    "{}: no number {k}; is this an oedometer run?",
                    summary_path.display()
                )
            })
        };
        let (e0, big_e0) = (get("initial_void_ratio")?, get("tube_void_ratio")?);
        let rows: Vec<_> = read_series(&dir.join("oedometer.csv"))
            .map_err(|e| e.to_string())?
            .into_iter()
            .filter(|r| r.strain_axial >= 0.0)
            .collect();
        let strains: Vec<f64> = rows.iter().map(|r| r.strain_axial).collect();
        let bs: Vec<f64> = rows.iter().map(|r| r.breakage_ratio).collect();
        let fitted = fit_breakage_slope(&strains, &bs, 0.05, 0.8);
        let line = match (slope, fitted) {
            (Some(slope), _) => BreakageLine { slope, onset: 0.0 },
            (None, Some((slope, intercept))) => BreakageLine {
                slope,
                onset: -intercept / slope,
            },
            (None, None) => {
                return Err(format!(
                    "predict: {} has too few points with 0.05 <= b <= 0.8 to fit the slope; give --slope",
                    dir.display()
                ));
            }
        };
        let path = dir.join("prediction.csv");
        let prediction: Vec<RunPredictionRow> = rows
            .iter()
            .map(|r| {
                let p = predict(r.strain_axial, e0, line, big_e0);
                let paper = predict(r.strain_axial, e0, BreakageLine::PAPER, big_e0);
                RunPredictionRow {
                    strain_axial: p.strain_axial,
                    breakage_ratio: p.breakage_ratio,
                    void_ratio: p.void_ratio,
                    modified_void_ratio: p.modified_void_ratio,
                    breakage_ratio_paper: paper.breakage_ratio,
                    modified_void_ratio_paper: paper.modified_void_ratio,
                    simulated_modified_void_ratio: r.modified_void_ratio,
                }
            })
            .collect();
        let text = csv_text(&prediction);
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        println!(
            "prediction: e0 = {e0:.4}, E0 = {big_e0:.4}, b = {:.3} (strain {:+.4}){}, and the paper's b = 2 strain -> {}",
            line.slope,
            -line.onset,
            if slope.is_none() {
                " (phase II fit of the run)"
            } else {
                ""
            },
            path.display()
        );
        return Ok(());
    }
    let e0 = e0.ok_or("predict: give --run DIR or --e0 (initial void ratio)")?;
    let big_e0 = tube_void_ratio.unwrap_or_else(|| oedometer_shell().cluster_void_ratio());
    let line = slope.map_or(BreakageLine::PAPER, |slope| BreakageLine {
        slope,
        onset: 0.0,
    });
    if !(e0 > 0.0 && big_e0 > 0.0 && line.slope > 0.0 && max_strain > 0.0) {
        return Err(
            "predict: --e0, --tube-void-ratio, --slope and --max-strain must be positive".into(),
        );
    }
    // At b = 0, e* = (e0 - E0) / (1 + E0): the tubes' hollows are part of the sample's voids, E0 < e0.
    if big_e0 >= e0 {
        return Err(format!(
            "predict: --tube-void-ratio {} must be below --e0 {}: a packing's voids include its tubes' hollows",
            crate::config::shown(big_e0),
            crate::config::shown(e0)
        ));
    }
    // e = (1 + e0) exp(-strain) - 1 reaches 0 at strain ln(1 + e0): no void is left beyond.
    let no_void = e0.ln_1p();
    if max_strain >= no_void {
        return Err(format!(
            "predict: --max-strain {} is at or beyond ln(1 + e0) = {no_void:.4}, where no void is left: give less",
            crate::config::shown(max_strain)
        ));
    }
    let n = 140;
    let prediction: Vec<PredictionRow> = (0..=n)
        .map(|k| {
            let p = predict(max_strain * k as f64 / n as f64, e0, line, big_e0);
            PredictionRow {
                strain_axial: p.strain_axial,
                breakage_ratio: p.breakage_ratio,
                void_ratio: p.void_ratio,
                modified_void_ratio: p.modified_void_ratio,
            }
        })
        .collect();
    let text = csv_text(&prediction);
    match out {
        Some(path) => {
            std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
        None => std::io::stdout()
            .write_all(text.as_bytes())
            .map_err(|e| e.to_string()),
    }
}
