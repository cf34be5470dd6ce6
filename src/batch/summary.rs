//! OUT/summary.csv (one row per run: its id, parameters, status and key results) and the overlay
//! figures of the finished runs' curves (OUT/overlay.png and .svg, and for oedometer sweeps
//! OUT/overlay_breakage and OUT/overlay_modified_void_ratio; a one-at-a-time sweep also draws them for
//! each parameter, the base run and the runs moving it: OUT/overlay_<key>), drawn with
//! [`crate::plot::Figure`].
//!
//! Stress plateau (`stress_plateau_pa`): the median top-plate stress over the rows of the virgin loading
//! branch (strain at its running maximum, so unload-reload loops are left out) whose breakage ratio lies
//! in phase II, B_MIN <= b <= B_MAX: the rows the slope of b is fitted on (oedometer summary.json). An
//! empty cell when no row is in phase II (a run too short to break 5 % of the links).

use super::plan::{Plan, RunPlan};
use super::stage::Protocol;
use super::state::{RunState, Status};
use super::sweep::Combine;
use crate::io::Table;
use crate::plot::{Figure, Series, Style};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Phase II of the breakage ratio, as the fit of its slope in the oedometer's summary.
const B_MIN: f64 = 0.05;
/// Upper end of phase II.
const B_MAX: f64 = 0.8;

/// Result columns of an oedometer run (after the run id, the parameters and the status).
const OEDOMETER_COLUMNS: [&str; 8] = [
    "initial_void_ratio",
    "stress_plateau_pa",
    "strain_at_max_modified_void_ratio",
    "max_modified_void_ratio",
    "breakage_slope",
    "final_breakage_ratio",
    "final_strain",
    "max_stress_pa",
];
/// Result columns of a urc or shear run.
const TEST_COLUMNS: [&str; 4] = [
    "peak_force_n",
    "displacement_at_peak_m",
    "stiffness_n_per_m",
    "alpha",
];
/// Columns of every kind, last.
const COMMON_COLUMNS: [&str; 3] = ["steps", "wall_time_s", "attempts"];

/// What summary.csv takes from an oedometer's summary.json (null, as NaN is written, reads as None).
#[derive(Deserialize)]
struct OedometerResults {
    initial_void_ratio: Option<f64>,
    final_strain: Option<f64>,
    max_stress_pa: Option<f64>,
    final_breakage_ratio: Option<f64>,
    breakage_slope: Option<(f64, f64)>,
    max_modified_void_ratio: (Option<f64>, Option<f64>),
    steps: u64,
}

/// What summary.csv takes from a urc or shear summary.json.
#[derive(Deserialize)]
struct TestResults {
    peak_force_n: Option<f64>,
    displacement_at_peak_m: Option<f64>,
    stiffness_n_per_m: Option<f64>,
    alpha: Option<f64>,
    steps: u64,
}

/// One overlay figure: a curve of every finished run, from its `file`.
struct Overlay {
    stem: &'static str,
    title: &'static str,
    x_label: &'static str,
    y_label: &'static str,
    log_y: bool,
    file: &'static str,
    x: &'static str,
    y: &'static str,
    x_scale: f64,
    y_scale: f64,
}

const STRAIN: &str = "natural axial strain ln(H0/H)";

const OEDOMETER_OVERLAYS: [Overlay; 3] = [
    Overlay {
        stem: "overlay",
        title: "oedometer: axial stress (top plate)",
        x_label: STRAIN,
        y_label: "axial stress (MPa)",
        log_y: true,
        file: "oedometer.csv",
        x: "strain_axial",
        y: "stress_top_pa",
        x_scale: 1.0,
        y_scale: 1e-6,
    },
    Overlay {
        stem: "overlay_breakage",
        title: "oedometer: breakage ratio",
        x_label: STRAIN,
        y_label: "breakage ratio b",
        log_y: false,
        file: "oedometer.csv",
        x: "strain_axial",
        y: "breakage_ratio",
        x_scale: 1.0,
        y_scale: 1.0,
    },
    Overlay {
        stem: "overlay_modified_void_ratio",
        title: "oedometer: modified void ratio",
        x_label: STRAIN,
        y_label: "modified void ratio e*",
        log_y: false,
        file: "oedometer.csv",
        x: "strain_axial",
        y: "modified_void_ratio",
        x_scale: 1.0,
        y_scale: 1.0,
    },
];

const fn force_overlay(title: &'static str, file: &'static str) -> Overlay {
    Overlay {
        stem: "overlay",
        title,
        x_label: "displacement (mm)",
        y_label: "force (N)",
        log_y: false,
        file,
        x: "displacement_m",
        y: "force_top_n",
        x_scale: 1e3,
        y_scale: 1.0,
    }
}

const URC_OVERLAYS: [Overlay; 1] = [force_overlay("URC: force on the top plate", "urc.csv")];
const SHEAR_OVERLAYS: [Overlay; 1] = [force_overlay(
    "shear: force on the moving half",
    "shear.csv",
)];

fn overlays(p: Protocol) -> &'static [Overlay] {
    match p {
        Protocol::Oedometer => &OEDOMETER_OVERLAYS,
        Protocol::Urc => &URC_OVERLAYS,
        Protocol::Shear => &SHEAR_OVERLAYS,
        Protocol::Deposit => &[],
    }
}

fn result_columns(p: Protocol) -> &'static [&'static str] {
    match p {
        Protocol::Oedometer => &OEDOMETER_COLUMNS,
        Protocol::Urc | Protocol::Shear => &TEST_COLUMNS,
        Protocol::Deposit => &[],
    }
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The result columns and the step count of a finished run.
fn results(p: Protocol, dir: &Path) -> Result<(Vec<Option<f64>>, u64), String> {
    let summary = dir.join("summary.json");
    match p {
        Protocol::Oedometer => {
            let r: OedometerResults = read_json(&summary)?;
            let plateau = stress_plateau(&Table::read(&dir.join("oedometer.csv"))?)?;
            Ok((
                vec![
                    r.initial_void_ratio,
                    plateau,
                    r.max_modified_void_ratio.0,
                    r.max_modified_void_ratio.1,
                    r.breakage_slope.map(|s| s.0),
                    r.final_breakage_ratio,
                    r.final_strain,
                    r.max_stress_pa,
                ],
                r.steps,
            ))
        }
        Protocol::Urc | Protocol::Shear => {
            let r: TestResults = read_json(&summary)?;
            Ok((
                vec![
                    r.peak_force_n,
                    r.displacement_at_peak_m,
                    r.stiffness_n_per_m,
                    r.alpha,
                ],
                r.steps,
            ))
        }
        Protocol::Deposit => Ok((Vec::new(), 0)),
    }
}

/// The stress plateau of an oedometer.csv (see the module's doc), Pa.
fn stress_plateau(t: &Table) -> Result<Option<f64>, String> {
    let strain = t.column("strain_axial")?;
    let stress = t.column("stress_top_pa")?;
    let b = t.column("breakage_ratio")?;
    let mut reached = f64::NEG_INFINITY;
    let mut s: Vec<f64> = Vec::new();
    for k in 0..strain.len() {
        if strain[k] < reached {
            continue;
        }
        reached = strain[k];
        if (B_MIN..=B_MAX).contains(&b[k]) {
            s.push(stress[k]);
        }
    }
    if s.is_empty() {
        return Ok(None);
    }
    s.sort_by(f64::total_cmp);
    let n = s.len();
    Ok(Some(if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }))
}

fn status_text(s: Status) -> &'static str {
    match s {
        Status::Pending => "pending",
        Status::Running => "running",
        Status::Done => "done",
        Status::Failed => "failed",
    }
}

/// Writes OUT/summary.csv and the overlays; returns the files written.
pub fn write(plan: &Plan, states: &[RunState]) -> Result<Vec<PathBuf>, String> {
    let protocol = plan.kind.measured();
    let path = plan.out.join("summary.csv");
    let fail = |e: csv::Error| format!("cannot write {}: {e}", path.display());
    let mut w = csv::Writer::from_path(&path).map_err(fail)?;
    let mut header = vec!["run".to_string()];
    header.extend(plan.keys.iter().cloned());
    header.push("status".into());
    header.extend(
        result_columns(protocol)
            .iter()
            .chain(&COMMON_COLUMNS)
            .map(|c| c.to_string()),
    );
    w.write_record(&header).map_err(fail)?;
    let cell = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for (run, state) in plan.runs.iter().zip(states) {
        let mut row = vec![run.id.clone()];
        row.extend(
            run.parameters
                .iter()
                .map(|(_, v)| super::parameter::value_text(v)),
        );
        row.push(status_text(state.status).into());
        if state.status == Status::Done {
            let (values, steps) = results(protocol, &run.measured().dir)?;
            row.extend(values.into_iter().map(cell));
            row.push(steps.to_string());
        } else {
            row.extend(std::iter::repeat_n(
                String::new(),
                result_columns(protocol).len() + 1,
            ));
        }
        row.push(format!("{:.3}", state.wall_time_s));
        row.push(state.attempts.len().to_string());
        w.write_record(&row).map_err(fail)?;
    }
    w.flush()
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    let mut written = vec![path.clone()];
    let done: Vec<&RunPlan> = plan
        .runs
        .iter()
        .zip(states)
        .filter(|(_, s)| s.status == Status::Done)
        .map(|(r, _)| r)
        .collect();
    if done.is_empty() {
        return Ok(written);
    }
    written.extend(save_overlays(protocol, &done, &plan.out, None)?);
    if plan.combine == Combine::OneAtATime {
        // A figure per parameter: the base run and the runs that move that parameter alone.
        for (i, key) in plan.keys.iter().enumerate() {
            let group: Vec<&RunPlan> = done
                .iter()
                .copied()
                .filter(|r| r.moved.is_none_or(|m| m == i))
                .collect();
            if group.len() > 1 {
                written.extend(save_overlays(protocol, &group, &plan.out, Some(key))?);
            }
        }
    }
    Ok(written)
}

/// Draws the overlays of `protocol` for `runs` into OUT/{stem}.png and .svg, or, for the study of
/// one parameter `key`, into OUT/{stem}_{key with '.' as '_'} with the key in the title.
fn save_overlays(
    protocol: Protocol,
    runs: &[&RunPlan],
    out: &Path,
    key: Option<&str>,
) -> Result<Vec<PathBuf>, String> {
    let suffix = key.map_or(String::new(), |k| format!("_{}", k.replace('.', "_")));
    let mut written = Vec::new();
    for o in overlays(protocol) {
        let series = runs
            .iter()
            .map(|r| {
                let t = Table::read(&r.measured().dir.join(o.file))?;
                Ok(Series {
                    label: r.id.clone(),
                    points: t.points(o.x, o.y, o.x_scale, o.y_scale)?,
                    style: Style::Line,
                })
            })
            .collect::<Result<Vec<_>, String>>()?;
        let fig = Figure {
            title: key.map_or(o.title.into(), |k| format!("{}: {k}", o.title)),
            x_label: o.x_label.into(),
            y_label: o.y_label.into(),
            log_y: o.log_y,
            series,
            ..Figure::default()
        };
        written.extend(fig.save(&out.join(format!("{}{suffix}", o.stem)))?);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plateau_is_the_median_of_phase_two_on_the_virgin_branch() {
        let dir = std::env::temp_dir().join(format!("shellcrush-plateau-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("oedometer.csv");
        // Rows: strain, stress, b. The unload-reload rows (strain below 0.3) and the rows outside
        // 0.05 <= b <= 0.8 are left out: the median of 10, 20, 40 and 50 is 30.
        let rows = [
            (0.1, 1.0, 0.01),
            (0.2, 10.0, 0.1),
            (0.3, 20.0, 0.2),
            (0.25, 999.0, 0.3),
            (0.28, 999.0, 0.3),
            (0.35, 40.0, 0.4),
            (0.4, 50.0, 0.8),
            (0.5, 70.0, 0.9),
        ];
        let mut text = String::from("strain_axial,stress_top_pa,breakage_ratio\n");
        for (e, s, b) in rows {
            text.push_str(&format!("{e},{s},{b}\n"));
        }
        std::fs::write(&path, text).unwrap();
        let t = Table::read(&path).unwrap();
        assert_eq!(stress_plateau(&t).unwrap(), Some(30.0));
        std::fs::write(
            &path,
            "strain_axial,stress_top_pa,breakage_ratio\n0.1,1,0\n",
        )
        .unwrap();
        assert_eq!(stress_plateau(&Table::read(&path).unwrap()).unwrap(), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
