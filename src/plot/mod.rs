//! Figures of a run, drawn from its output files (PNG and SVG, with plotters): `shellcrush plot DIR`
//! draws every figure the files of DIR allow into DIR/plots, and the runs call it when they finish.
//!
//! | file of the run | figures |
//! |---|---|
//! | `urc.csv`, `shear.csv` | `urc_force_displacement`, `shear_force_displacement` |
//! | `oedometer.csv` (+ `prediction.csv`) | `oedometer_stress_strain` (log stress, as the paper), `oedometer_stress_strain_linear`, `oedometer_breakage`, `oedometer_void_ratios` (e and e* with the analytic model) |
//! | `gsd_<stress>MPa.csv` | `grading_<stress>MPa`: the band between passing and retained, experimental sieves marked |
//! | `orientation_<stress>MPa.csv` | `orientation_<stress>MPa`: pdf of \|cos alpha\| with the uniform (random) reference |
//! | `link_strengths.csv` | `link_strengths_weibull`, `link_strengths_weibull_linearised`: the drawn f_I* (one sample per distinct draw) over their linearised Weibull fit |
//! | `compare/compare.csv` | `compare_force_displacement` |

pub mod figure;

pub use figure::{Figure, Legend, Series, Style};

use crate::io::{GradingRow, Table, read_rows};
use std::path::{Path, PathBuf};

fn line(label: &str, points: Vec<(f64, f64)>) -> Series {
    Series {
        label: label.into(),
        points,
        style: Style::Line,
    }
}

fn dashed(label: &str, points: Vec<(f64, f64)>) -> Series {
    Series {
        label: label.into(),
        points,
        style: Style::Dashed,
    }
}

fn load_test(table: &Table, test: &str) -> Result<Figure, String> {
    let (driven, fixed) = match test {
        "urc" => ("top plate", "bottom plate"),
        _ => ("moving half", "fixed half"),
    };
    Ok(Figure {
        title: format!("{}: force-displacement", test.to_uppercase()),
        x_label: "displacement (mm)".into(),
        y_label: "force (N)".into(),
        series: vec![
            line(
                driven,
                table.points("displacement_m", "force_top_n", 1e3, 1.0)?,
            ),
            dashed(
                fixed,
                table.points("displacement_m", "force_bottom_n", 1e3, 1.0)?,
            ),
        ],
        ..Figure::default()
    })
}

/// The figures of an oedometer run (its oedometer.csv and, when present, prediction.csv).
fn oedometer_figures(dir: &Path, notes: &mut Vec<String>) -> Result<Vec<(String, Figure)>, String> {
    let t = Table::read(&dir.join("oedometer.csv"))?;
    let prediction_path = dir.join("prediction.csv");
    if !prediction_path.exists()
        && let Err(e) = crate::protocols::predict::run(Some(dir), None, None, None, 0.0, None)
    {
        notes.push(format!(
            "no analytic prediction in the void-ratio figure: {e}"
        ));
    }
    let prediction = prediction_path
        .exists()
        .then(|| Table::read(&prediction_path))
        .transpose()?;
    let stress = |log: bool| -> Result<Figure, String> {
        Ok(Figure {
            title: "oedometer: axial stress".into(),
            x_label: "natural axial strain ln(H0/H)".into(),
            y_label: "axial stress (MPa)".into(),
            log_y: log,
            series: vec![
                line(
                    "top plate",
                    t.points("strain_axial", "stress_top_pa", 1.0, 1e-6)?,
                ),
                dashed(
                    "bottom plate",
                    t.points("strain_axial", "stress_bottom_pa", 1.0, 1e-6)?,
                ),
            ],
            ..Figure::default()
        })
    };
    let mut b = vec![line(
        "simulated",
        t.points("strain_axial", "breakage_ratio", 1.0, 1.0)?,
    )];
    let mut voids = vec![
        line(
            "e (simulated)",
            t.points("strain_axial", "void_ratio", 1.0, 1.0)?,
        ),
        line(
            "e* (simulated)",
            t.points("strain_axial", "modified_void_ratio", 1.0, 1.0)?,
        ),
    ];
    if let Some(p) = &prediction {
        b.push(dashed(
            "analytic model",
            p.points("strain_axial", "breakage_ratio", 1.0, 1.0)?,
        ));
        voids.push(dashed(
            "e (model)",
            p.points("strain_axial", "void_ratio", 1.0, 1.0)?,
        ));
        voids.push(dashed(
            "e* (model)",
            p.points("strain_axial", "modified_void_ratio", 1.0, 1.0)?,
        ));
        // A run's prediction also holds the paper's b = 2 strain (older ones do not).
        if let Ok(paper) = p.points("strain_axial", "breakage_ratio_paper", 1.0, 1.0) {
            b.push(dashed("model, the paper's b = 2 strain", paper));
            voids.push(dashed(
                "e* (model, b = 2 strain)",
                p.points("strain_axial", "modified_void_ratio_paper", 1.0, 1.0)?,
            ));
        }
    }
    Ok(vec![
        ("oedometer_stress_strain".into(), stress(true)?),
        ("oedometer_stress_strain_linear".into(), stress(false)?),
        (
            "oedometer_breakage".into(),
            Figure {
                title: "oedometer: breakage ratio".into(),
                x_label: "natural axial strain ln(H0/H)".into(),
                y_label: "breakage ratio b".into(),
                series: b,
                ..Figure::default()
            },
        ),
        (
            "oedometer_void_ratios".into(),
            Figure {
                title: "oedometer: void ratio e and modified void ratio e*".into(),
                x_label: "natural axial strain ln(H0/H)".into(),
                y_label: "void ratio".into(),
                series: voids,
                ..Figure::default()
            },
        ),
    ])
}

fn grading(rows: &[GradingRow], stress: &str) -> Figure {
    let upper: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.sieve_m * 1e3, 100.0 * r.passing_max))
        .collect();
    let lower: Vec<f64> = rows.iter().map(|r| 100.0 * r.passing_min).collect();
    let experimental: Vec<f64> = rows
        .iter()
        .filter(|r| r.experimental_sieve != 0.0)
        .map(|r| r.sieve_m * 1e3)
        .collect();
    Figure {
        title: format!("grading at {stress}"),
        x_label: "sieve opening (mm)".into(),
        y_label: "passing (% of mass)".into(),
        log_x: true,
        series: vec![Series {
            label: "between passing and retained".into(),
            points: upper,
            style: Style::Band(lower),
        }],
        markers: Some(("experimental sieves".into(), experimental)),
        ..Figure::default()
    }
}

fn orientation(t: &Table, stress: &str) -> Result<Figure, String> {
    let x = t.column("abs_cos_alpha")?;
    let d = t.column("density")?;
    let half = if x.len() > 1 {
        (x[1] - x[0]) / 2.0
    } else {
        0.5
    };
    let steps: Vec<(f64, f64)> = x
        .iter()
        .zip(&d)
        .flat_map(|(&c, &p)| [(c - half, p), (c + half, p)])
        .collect();
    Ok(Figure {
        title: format!("tube orientation at {stress}"),
        x_label: "|cos alpha| (alpha: tube axis vs vertical)".into(),
        y_label: "probability density".into(),
        series: vec![
            line("intact tubes", steps),
            dashed(
                "uniform on the sphere (random)",
                vec![(0.0, 1.0), (1.0, 1.0)],
            ),
        ],
        ..Figure::default()
    })
}

/// The Weibull figures of a set of strengths (N): the empirical failure probability (Hazen's estimator)
/// over each fitted law of `fits` (legend, law), and the linearised points over each fitted line. None
/// with fewer than two positive samples.
pub fn weibull_figures(
    samples: &[f64],
    what: &str,
    fits: &[(String, crate::analysis::weibull::WeibullLaw)],
) -> Option<[Figure; 2]> {
    use crate::analysis::weibull::linearised_points;
    let points = linearised_points(samples);
    if points.len() < 2 {
        return None;
    }
    let measured: Vec<(f64, f64)> = points
        .iter()
        .map(|&(lx, y)| (lx.exp(), 1.0 - (-y.exp()).exp()))
        .collect();
    let (lo, hi) = (measured[0].0, measured[measured.len() - 1].0);
    let ends = [points[0].0, points[points.len() - 1].0];
    let dots = |label: &str, p: Vec<(f64, f64)>| Series {
        label: label.into(),
        points: p,
        style: Style::Points,
    };
    let mut cdf = vec![dots("samples (Hazen: Ps = 1 - (i - 1/2)/n)", measured)];
    let mut lin = vec![dots("samples", points)];
    for (label, law) in fits {
        let curve = (0..=100)
            .map(|k| lo * 0.9 + (hi * 1.1 - lo * 0.9) * k as f64 / 100.0)
            .map(|x| (x, law.cdf(x)))
            .collect();
        cdf.push(line(label, curve));
        let l = ends
            .iter()
            .map(|&lx| (lx, law.modulus * (lx - law.scale.ln())))
            .collect();
        lin.push(line(label, l));
    }
    Some([
        Figure {
            title: format!("Weibull distribution of {what}"),
            x_label: format!("{what} (N)"),
            y_label: "failure probability".into(),
            series: cdf,
            legend: Legend::LowerRight,
            ..Figure::default()
        },
        Figure {
            title: format!("Weibull plot of {what}"),
            x_label: format!("ln({what} / 1 N)"),
            y_label: "ln(ln(1/Ps))".into(),
            series: lin,
            legend: Legend::LowerRight,
            ..Figure::default()
        },
    ])
}

/// Our force-displacement curve over the native one (compare.csv of `shellcrush compare`).
pub fn compare_figure(t: &Table) -> Result<Figure, String> {
    Ok(Figure {
        title: "force-displacement: shellcrush vs Rockable".into(),
        x_label: "displacement (mm)".into(),
        y_label: "force (N)".into(),
        series: vec![
            line(
                "Rockable",
                t.points("displacement_m", "force_theirs_n", 1e3, 1.0)?,
            ),
            line(
                "shellcrush",
                t.points("displacement_m", "force_ours_n", 1e3, 1.0)?,
            ),
        ],
        ..Figure::default()
    })
}

/// Draws every figure the outputs of `dir` allow into `dir/plots`. Returns the files written and notes
/// on what could not be drawn.
pub fn plot_run(dir: &Path) -> Result<(Vec<PathBuf>, Vec<String>), String> {
    let mut figures: Vec<(String, Figure)> = Vec::new();
    let mut notes = Vec::new();
    for test in ["urc", "shear"] {
        let p = dir.join(format!("{test}.csv"));
        if p.exists() {
            figures.push((
                format!("{test}_force_displacement"),
                load_test(&Table::read(&p)?, test)?,
            ));
        }
    }
    if dir.join("oedometer.csv").exists() {
        figures.extend(oedometer_figures(dir, &mut notes)?);
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .flatten()
        .map(|e| e.path())
        .collect();
    entries.sort();
    for p in entries {
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        if let Some(stress) = name
            .strip_prefix("gsd_")
            .and_then(|s| s.strip_suffix(".csv"))
        {
            let rows = read_rows::<GradingRow>(&p).map_err(|e| format!("{}: {e}", p.display()))?;
            figures.push((format!("grading_{stress}"), grading(&rows, stress)));
        } else if let Some(stress) = name
            .strip_prefix("orientation_")
            .and_then(|s| s.strip_suffix(".csv"))
        {
            figures.push((
                format!("orientation_{stress}"),
                orientation(&Table::read(&p)?, stress)?,
            ));
        }
    }
    let strengths = dir.join("link_strengths.csv");
    if strengths.exists() {
        // One sample per distinct draw: with a scatter per tube or interface, links share theirs.
        let mut x = Table::read(&strengths)?.column("strength_normal_n")?;
        x.sort_by(f64::total_cmp);
        x.dedup();
        let fit = crate::analysis::weibull::fit_linearised(&x).map(|f| {
            let label = format!(
                "fit: m = {:.2}, x0 = {:.1} N (R2 {:.3})",
                f.modulus, f.scale, f.r_squared
            );
            vec![(label, f.into())]
        });
        match fit.and_then(|fits| weibull_figures(&x, "f_I*", &fits)) {
            Some([cdf, lin]) if x.len() > 2 => {
                figures.push(("link_strengths_weibull".into(), cdf));
                figures.push(("link_strengths_weibull_linearised".into(), lin));
            }
            _ => notes.push(format!(
                "{}: the links share one strength: no Weibull figure",
                strengths.display()
            )),
        }
    }
    let compare = dir.join("compare").join("compare.csv");
    if compare.exists() {
        let t = Table::read(&compare)?;
        // An oedometer comparison (strain columns) draws its own figures in compare/.
        if t.column("displacement_m").is_ok() {
            figures.push(("compare_force_displacement".into(), compare_figure(&t)?));
        } else {
            notes.push(format!(
                "{}: an oedometer comparison; its figures are compare/compare.png and compare_broken.png",
                compare.display()
            ));
        }
    }
    if figures.is_empty() {
        return Err(format!(
            "{}: no output to plot (urc.csv, shear.csv, oedometer.csv, gsd_*.csv, orientation_*.csv, compare/compare.csv)",
            dir.display()
        ));
    }
    let out = dir.join("plots");
    crate::io::ensure_dir(&out).map_err(|e| e.to_string())?;
    let mut written = Vec::new();
    for (name, fig) in figures {
        written.extend(fig.save(&out.join(name))?);
    }
    Ok((written, notes))
}
