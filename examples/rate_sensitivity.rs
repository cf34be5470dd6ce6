//! Oedometer runs set side by side: the loading rate's (or any parameter's) effect on the response.
//! Overlays of stress, breakage ratio, modified void ratio and plate speed against strain, and a
//! markdown table of what the virgin loading branch of each run gives: stress at strains 0.3, 0.5 and
//! 0.7 (means over the 0.02 of strain before each), slope of b in phase II (0.05 <= b <= 0.8), e* at the
//! same strains and its extremes, mean kinetic energy while loading to 0.3, simulated time, steps.
//!
//!     cargo run --release --example rate_sensitivity -- OUT LABEL=RUN_DIR [LABEL=RUN_DIR ...]
//!
//! Each RUN_DIR holds an oedometer.csv (a run's, or its every-Nth-row copy named
//! oedometer-every-10th-row.csv). Writes OUT/table.md and OUT/*.png, *.svg.

use shellcrush::analysis::prediction::{fit_breakage_slope, virgin_loading};
use shellcrush::io::Table;
use shellcrush::plot::figure::{Figure, Legend, Series, Style};
use std::fmt::Write;
use std::path::{Path, PathBuf};

const STRAINS: [f64; 3] = [0.3, 0.5, 0.7];
/// Strain window of the means at STRAINS.
const WINDOW: f64 = 0.02;

/// The rows of a run's virgin loading branch: each row whose strain is a new maximum.
struct Branch {
    strain: Vec<f64>,
    stress: Vec<f64>,
    breakage: Vec<f64>,
    modified_void_ratio: Vec<f64>,
    kinetic_energy: Vec<f64>,
}

impl Branch {
    fn of(t: &Table) -> Result<Self, String> {
        let (strain, stress) = (t.column("strain_axial")?, t.column("stress_top_pa")?);
        let (breakage, e_star) = (
            t.column("breakage_ratio")?,
            t.column("modified_void_ratio")?,
        );
        let kinetic = t.column("kinetic_energy_j")?;
        let rows = virgin_loading(&strain);
        let pick = |c: &[f64]| -> Vec<f64> { rows.iter().map(|&k| c[k]).collect() };
        let b = Branch {
            strain: pick(&strain),
            stress: pick(&stress),
            breakage: pick(&breakage),
            modified_void_ratio: pick(&e_star),
            kinetic_energy: pick(&kinetic),
        };
        Ok(b)
    }

    /// Mean of `y` over the rows with strain in [x - WINDOW, x] (single rows scatter with the breakage
    /// events); None if the branch does not reach x - WINDOW / 2.
    fn at(&self, y: &[f64], x: f64) -> Option<f64> {
        let last = *self.strain.last()?;
        if last < x - 0.5 * WINDOW {
            return None;
        }
        let picked: Vec<f64> = (0..self.strain.len())
            .filter(|&k| self.strain[k] >= x - WINDOW && self.strain[k] <= x)
            .map(|k| y[k])
            .collect();
        (!picked.is_empty()).then(|| picked.iter().sum::<f64>() / picked.len() as f64)
    }
}

fn cell(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |v| format!("{v:.digits$}"))
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((out, runs)) = args.split_first() else {
        return Err("usage: rate_sensitivity OUT LABEL=RUN_DIR [LABEL=RUN_DIR ...]".into());
    };
    let out = PathBuf::from(out);
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut tables = Vec::new();
    for r in runs {
        let (label, dir) = r
            .split_once('=')
            .ok_or_else(|| format!("{r}: give LABEL=RUN_DIR"))?;
        let dir = Path::new(dir);
        let csv = ["oedometer.csv", "oedometer-every-10th-row.csv"]
            .iter()
            .map(|f| dir.join(f))
            .find(|p| p.exists())
            .ok_or_else(|| format!("{}: no oedometer.csv", dir.display()))?;
        tables.push((label.to_string(), Table::read(&csv)?));
    }
    let mut md = String::new();
    let head = STRAINS
        .iter()
        .map(|s| format!("stress at {s} (MPa)"))
        .collect::<Vec<_>>()
        .join(" | ");
    let _ = writeln!(
        md,
        "| run | {head} | slope of b (0.05 <= b <= 0.8) | intercept | e* min (strain) | e* max (strain) | e* at 0.3 / 0.5 / 0.7 | mean kinetic energy to strain 0.3 (J) | simulated s | steps |"
    );
    let _ = writeln!(md, "|---|{}", "---|".repeat(STRAINS.len() + 8));
    for (label, t) in &tables {
        let b = Branch::of(t)?;
        let stresses = STRAINS
            .iter()
            .map(|&s| cell(b.at(&b.stress, s).map(|v| v * 1e-6), 3))
            .collect::<Vec<_>>()
            .join(" | ");
        let fit = fit_breakage_slope(&b.strain, &b.breakage, 0.05, 0.8);
        let extreme = |better: fn(f64, f64) -> bool| {
            let mut k = 0;
            for j in 0..b.strain.len() {
                if better(b.modified_void_ratio[j], b.modified_void_ratio[k]) {
                    k = j;
                }
            }
            format!("{:.3} ({:.3})", b.modified_void_ratio[k], b.strain[k])
        };
        let e_at = STRAINS
            .iter()
            .map(|&s| cell(b.at(&b.modified_void_ratio, s), 3))
            .collect::<Vec<_>>()
            .join(" / ");
        let (time, steps) = (t.column("time_s")?, t.column("step")?);
        // Up to the first strain of the table, which every run reaches.
        let early: Vec<f64> = (0..b.strain.len())
            .filter(|&k| b.strain[k] <= STRAINS[0])
            .map(|k| b.kinetic_energy[k])
            .collect();
        let ke_mean = early.iter().sum::<f64>() / early.len().max(1) as f64;
        let _ = writeln!(
            md,
            "| {label} | {stresses} | {} | {} | {} | {} | {e_at} | {ke_mean:.2e} | {:.3} | {:.0} |",
            cell(fit.map(|f| f.0), 3),
            cell(fit.map(|f| f.1), 3),
            extreme(|a, b| a < b),
            extreme(|a, b| a > b),
            time.last().copied().unwrap_or(0.0),
            steps.last().copied().unwrap_or(0.0),
        );
    }
    std::fs::write(out.join("table.md"), &md).map_err(|e| e.to_string())?;
    print!("{md}");
    let overlay = |stem: &str, title: &str, y: &str, y_label: &str, scale: f64, log_y: bool| {
        let mut series = Vec::new();
        for (label, t) in &tables {
            let mut points = t.points("strain_axial", y, 1.0, scale)?;
            if log_y {
                points.retain(|p| p.1 > 0.0);
            }
            points.iter_mut().for_each(|p| p.1 = p.1.abs());
            series.push(Series {
                label: label.clone(),
                points,
                style: Style::Line,
            });
        }
        let legend = if log_y {
            Legend::LowerRight
        } else {
            Legend::UpperRight
        };
        Figure {
            title: title.into(),
            x_label: "axial strain ln(H0/H)".into(),
            y_label: y_label.into(),
            log_y,
            series,
            legend,
            ..Figure::default()
        }
        .save(&out.join(stem))
        .map(|_| ())
    };
    overlay(
        "stress",
        "axial stress (top plate)",
        "stress_top_pa",
        "stress (MPa)",
        1e-6,
        true,
    )?;
    overlay(
        "breakage",
        "breakage ratio",
        "breakage_ratio",
        "b",
        1.0,
        false,
    )?;
    overlay(
        "modified_void_ratio",
        "modified void ratio",
        "modified_void_ratio",
        "e*",
        1.0,
        false,
    )?;
    overlay(
        "plate_speed",
        "plate speed",
        "plate_velocity_m_s",
        "|v| (m/s)",
        1.0,
        true,
    )?;
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("rate_sensitivity: {e}");
        std::process::exit(1);
    }
}
