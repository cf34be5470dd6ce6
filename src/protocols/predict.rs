//! `shellcrush predict`: the paper's analytic e*(strain), written as CSV, next to a simulated run or alone.

use super::oedometer::read_series;
use crate::analysis::prediction::{fit_breakage_slope, predict};
use crate::protocols::deposit::oedometer_shell;
use std::io::Write;
use std::path::Path;

/// The paper's slope of b vs strain (Eq. 23).
pub const PAPER_SLOPE: f64 = 2.0;

/// Writes the prediction. With `run`: e0 and E0 from its summary.json, strains from its oedometer.csv,
/// the slope fitted on its phase II unless given; output `run/prediction.csv`. Without: `e0` is required.
pub fn run(
    run: Option<&Path>,
    e0: Option<f64>,
    tube_void_ratio: Option<f64>,
    slope: Option<f64>,
    max_strain: f64,
    out: Option<&Path>,
) -> Result<(), String> {
    let header = "strain_axial,breakage_ratio,void_ratio,modified_void_ratio";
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
        let rows = read_series(&dir.join("oedometer.csv")).map_err(|e| e.to_string())?;
        let strains: Vec<f64> = rows.iter().map(|r| r.0).collect();
        let bs: Vec<f64> = rows.iter().map(|r| r.2).collect();
        let fitted = fit_breakage_slope(&strains, &bs, 0.05, 0.8).map(|f| f.0);
        let slope = match (slope, fitted) {
            (Some(s), _) => s,
            (None, Some(f)) => f,
            (None, None) => {
                return Err(format!(
                    "predict: {} has too few points with 0.05 <= b <= 0.8 to fit the slope; give --slope",
                    dir.display()
                ));
            }
        };
        let path = dir.join("prediction.csv");
        let mut text = format!("{header},simulated_modified_void_ratio\n");
        for r in &rows {
            let p = predict(r.0, e0, slope, big_e0);
            text += &format!(
                "{:e},{:e},{:e},{:e},{:e}\n",
                p.strain_axial, p.breakage_ratio, p.void_ratio, p.modified_void_ratio, r.3
            );
        }
        std::fs::write(&path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        println!(
            "prediction: e0 = {e0:.4}, E0 = {big_e0:.4}, slope of b = {slope:.3}{} -> {}",
            if fitted.is_some() {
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
    let slope = slope.unwrap_or(PAPER_SLOPE);
    if !(e0 > 0.0 && big_e0 > 0.0 && slope > 0.0 && max_strain > 0.0) {
        return Err(
            "predict: --e0, --tube-void-ratio, --slope and --max-strain must be positive".into(),
        );
    }
    let mut text = format!("{header}\n");
    let n = 140;
    for k in 0..=n {
        let p = predict(max_strain * k as f64 / n as f64, e0, slope, big_e0);
        text += &format!(
            "{:e},{:e},{:e},{:e}\n",
            p.strain_axial, p.breakage_ratio, p.void_ratio, p.modified_void_ratio
        );
    }
    match out {
        Some(path) => {
            std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
        None => std::io::stdout()
            .write_all(text.as_bytes())
            .map_err(|e| e.to_string()),
    }
}
