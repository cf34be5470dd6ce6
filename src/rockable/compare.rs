//! Comparison of a single-shell run of ours (urc.csv or shear.csv and summary.json) with a native run
//! (the TrackBody file of its driven body and its configuration snapshots).
//!
//! The native side: `drivingSystem.txt` names the driven body and axis, `dataExtractors.txt` its
//! TrackBody file (columns: time, position, velocity, orientation, angular velocity, force, moment).
//! The displacement is the body's travel along the driving direction; the force is the component
//! along that axis that resists the motion. Breakage is read from the `conf*` snapshots: the number of
//! glued interfaces in each one. The two curves are drawn on the common abscissa (compare.png, .svg).

use super::RockableError;
use super::conf_file::read_conf;
use super::driving::read_driving;
use super::tokens::Tokens;
use crate::io::Table;
use crate::io::{OutputError, SingleShellRow, ensure_dir, read_rows, write_json_atomic};
use crate::plot::compare_figure;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Points of the common abscissa used for the curve distances.
pub const COMMON_POINTS: usize = 400;

/// A force falling below this fraction of its running maximum marks primary breakage.
pub const PRIMARY_DROP: f64 = 0.8;

/// A native record this much below the one before it marks the first break (a break releases the load
/// within a record; the elastic branch before it rises smoothly).
pub const BREAK_DROP: f64 = 0.05;

/// Drops are looked for once the force has passed this fraction of its largest value (the first
/// records, at a few newtons, are noise).
const BREAK_SEARCH_FROM: f64 = 0.1;

/// A force-displacement curve.
#[derive(Clone, Debug, Default)]
pub struct Curve {
    /// Displacement, m (increasing along the test).
    pub displacement: Vec<f64>,
    /// Force, N.
    pub force: Vec<f64>,
}

impl Curve {
    /// Largest force and its displacement.
    pub fn peak(&self) -> (f64, f64) {
        self.force
            .iter()
            .zip(&self.displacement)
            .fold(
                (f64::NEG_INFINITY, 0.0),
                |a, (&f, &d)| if f > a.0 { (f, d) } else { a },
            )
    }

    /// The peak of primary breakage, as our summary.json defines it: the largest force (and its
    /// displacement) before the first interface breaks, seen in the curve as the first record falling
    /// more than `drop` below the one before it, once the force has passed a tenth of its largest value.
    /// Fragments rattling against a plate afterwards may push the force higher; they do not count.
    pub fn peak_before_break(&self, drop: f64) -> (f64, f64) {
        let (largest, _) = self.peak();
        let mut best = (f64::NEG_INFINITY, 0.0);
        for k in 0..self.force.len() {
            let f = self.force[k];
            if k > 0 && best.0 > BREAK_SEARCH_FROM * largest && f < (1.0 - drop) * self.force[k - 1]
            {
                break;
            }
            if f > best.0 {
                best = (f, self.displacement[k]);
            }
        }
        best
    }

    /// Force at displacement `d`, linear between samples (the series is first made monotonic in d by
    /// keeping the first sample at each new largest displacement).
    pub fn at(&self, d: f64) -> f64 {
        let k = self.displacement.partition_point(|&x| x < d);
        if k == 0 {
            return self.force[0];
        }
        if k >= self.displacement.len() {
            return *self.force.last().expect("non-empty");
        }
        let (d0, d1) = (self.displacement[k - 1], self.displacement[k]);
        let (f0, f1) = (self.force[k - 1], self.force[k]);
        if d1 == d0 {
            f1
        } else {
            f0 + (f1 - f0) * (d - d0) / (d1 - d0)
        }
    }

    /// Displacement of primary breakage seen in the curve: the last sample before the force first falls
    /// below `drop` times its running maximum, once that maximum has passed half the peak.
    pub fn first_drop(&self, drop: f64) -> Option<f64> {
        let (peak, _) = self.peak();
        let mut max = f64::NEG_INFINITY;
        for k in 0..self.force.len() {
            let f = self.force[k];
            if max > 0.5 * peak && f < drop * max {
                return Some(self.displacement[k.saturating_sub(1)]);
            }
            max = max.max(f);
        }
        None
    }

    fn monotonic(mut self) -> Self {
        let mut keep_d = Vec::with_capacity(self.displacement.len());
        let mut keep_f = Vec::with_capacity(self.force.len());
        for (&d, &f) in self.displacement.iter().zip(&self.force) {
            if keep_d.last().is_none_or(|&l| d > l) {
                keep_d.push(d);
                keep_f.push(f);
            }
        }
        self.displacement = keep_d;
        self.force = keep_f;
        self
    }
}

/// A breakage record.
#[derive(Clone, Debug, Serialize)]
pub struct BreakageRecord {
    /// Time, s (for the native run: the snapshot by which it had happened).
    pub time_s: f64,
    /// Displacement, m.
    pub displacement_m: f64,
    /// Broken interfaces so far.
    pub broken_interfaces: usize,
}

/// Max and RMS difference of two curves on a common abscissa.
#[derive(Clone, Debug, Serialize)]
pub struct CurveDistance {
    /// Abscissa range, m.
    pub from_m: f64,
    /// See `from_m`.
    pub to_m: f64,
    /// Largest |ours - theirs|, N.
    pub max_n: f64,
    /// RMS of ours - theirs, N.
    pub rms_n: f64,
    /// `max_n` over the native peak.
    pub max_relative: f64,
    /// `rms_n` over the native peak.
    pub rms_relative: f64,
}

/// The comparison, as written to compare.json.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// Our run directory.
    pub ours: String,
    /// The native run directory.
    pub theirs: String,
    /// The native TrackBody file used.
    pub theirs_track: String,
    /// Peak force, N, and its displacement, m: ours, from summary.json (the largest force before the
    /// first interface breaks).
    pub peak_force_ours_n: f64,
    /// See `peak_force_ours_n`.
    pub displacement_at_peak_ours_m: f64,
    /// Native peak force, N: the largest before the first break (the first record falling more than
    /// [`BREAK_DROP`] below the one before it), as our summary.json defines it.
    pub peak_force_theirs_n: f64,
    /// Native displacement at the peak, m.
    pub displacement_at_peak_theirs_m: f64,
    /// (ours - theirs) / theirs.
    pub peak_force_relative_difference: f64,
    /// (ours - theirs) / theirs.
    pub displacement_at_peak_relative_difference: f64,
    /// Primary breakage seen in our curve (force falling below 80 % of its running maximum), m.
    pub primary_breakage_ours_m: Option<f64>,
    /// The same in the native curve, m.
    pub primary_breakage_theirs_m: Option<f64>,
    /// Up to the smaller of the two peak displacements (the elastic branch).
    pub distance_to_peak: CurveDistance,
    /// Over the displacement both runs reached.
    pub distance_whole: CurveDistance,
    /// Our breakage events.
    pub breakage_ours: Vec<BreakageRecord>,
    /// Native breakage, by snapshot.
    pub breakage_theirs: Vec<BreakageRecord>,
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: {e}", path.display())
}

/// Our curve, breakage and primary peak (force, displacement): the series of `urc.csv` or `shear.csv`,
/// the events and the peak of summary.json (the largest force before the first break).
pub fn read_ours(dir: &Path) -> Result<(Curve, Vec<BreakageRecord>, (f64, f64)), String> {
    let series = ["urc.csv", "shear.csv"]
        .iter()
        .map(|n| dir.join(n))
        .find(|p| p.exists())
        .ok_or_else(|| {
            format!(
                "{}: no urc.csv or shear.csv (run `shellcrush urc` or `shear` with --out there)",
                dir.display()
            )
        })?;
    let rows: Vec<SingleShellRow> = read_rows(&series).map_err(|e| io_err(&series, e))?;
    let c = Curve {
        displacement: rows.iter().map(|r| r.displacement_m).collect(),
        force: rows.iter().map(|r| r.force_top_n).collect(),
    };
    if c.force.is_empty() {
        return Err(io_err(&series, "no rows"));
    }
    let summary = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary).map_err(|e| io_err(&summary, e))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| io_err(&summary, e))?;
    let events = v["broken_interfaces"]
        .as_array()
        .ok_or_else(|| io_err(&summary, "no broken_interfaces list"))?
        .iter()
        .enumerate()
        .map(|(k, e)| BreakageRecord {
            time_s: e["time_s"].as_f64().unwrap_or(f64::NAN),
            displacement_m: e["displacement_m"].as_f64().unwrap_or(f64::NAN),
            broken_interfaces: k + 1,
        })
        .collect();
    let peak = match (
        v["peak_force_n"].as_f64(),
        v["displacement_at_peak_m"].as_f64(),
    ) {
        (Some(f), Some(d)) => (f, d),
        _ => {
            return Err(io_err(
                &summary,
                "no peak_force_n and displacement_at_peak_m",
            ));
        }
    };
    Ok((c, events, peak))
}

/// The native driven body, axis and velocity sign from drivingSystem.txt.
fn driven_axis(dir: &Path) -> Result<(usize, usize, f64), RockableError> {
    let (controls, t) = read_driving(&dir.join("drivingSystem.txt"))?;
    controls
        .iter()
        .find(|c| c.velocity != 0.0)
        .map(|c| (c.body, c.axis, c.velocity.signum()))
        .ok_or_else(|| {
            t.error_at(
                t.line(),
                "no control with a non-zero velocity: which body is driven?",
            )
        })
}

/// The TrackBody file of `body` from dataExtractors.txt.
fn track_file(dir: &Path, body: usize) -> Result<PathBuf, RockableError> {
    let path = dir.join("dataExtractors.txt");
    let mut t = Tokens::read(&path)?;
    while let Some(k) = t.next_token() {
        if k.text == "TrackBody" {
            let b = t.count("the tracked body")?;
            let file = t.expect("the TrackBody file")?;
            let _every = t.count("the TrackBody interval")?;
            if b == body {
                return Ok(dir.join(file.text));
            }
        }
    }
    Err(t.error_at(t.line(), format!("no TrackBody of the driven body {body}")))
}

/// The native curve (travel and resisting force of the driven body), its TrackBody file and the time
/// span of its records, s.
pub fn read_theirs(dir: &Path) -> Result<(Curve, PathBuf, (f64, f64)), RockableError> {
    let (body, axis, sign) = driven_axis(dir)?;
    let path = track_file(dir, body)?;
    let text = crate::io::read_input_text(&path).map_err(|e| RockableError {
        path: path.clone(),
        line: None,
        message: format!("cannot read: {e}"),
    })?;
    let mut c = Curve::default();
    let mut start = None;
    let mut span: Option<(f64, f64)> = None;
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| RockableError {
                path: path.clone(),
                line: Some(k + 1),
                message: "a value is not a number".into(),
            })?;
        if v.len() < 17 || v.iter().any(|x| !x.is_finite()) {
            return Err(RockableError {
                path: path.clone(),
                line: Some(k + 1),
                message: format!(
                    "{} values, expected the 20 finite TrackBody columns",
                    v.len()
                ),
            });
        }
        span = Some((span.map_or(v[0], |s| s.0), v[0]));
        let pos = v[1 + axis];
        let x0 = *start.get_or_insert(pos);
        c.displacement.push((pos - x0) * sign);
        c.force.push(-v[14 + axis] * sign);
    }
    if c.force.is_empty() {
        return Err(RockableError {
            path,
            line: None,
            message: "no records".into(),
        });
    }
    Ok((c, path, span.expect("records were read")))
}

/// Native breakage from the configuration snapshots (`conf*` files) of `dir`.
pub fn read_theirs_breakage(
    dir: &Path,
    theirs: &Curve,
    t0: f64,
    speed: f64,
) -> Result<Vec<BreakageRecord>, RockableError> {
    let mut snaps = Vec::new();
    let entries = std::fs::read_dir(dir).map_err(|e| RockableError {
        path: dir.to_path_buf(),
        line: None,
        message: e.to_string(),
    })?;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        // The native snapshot names: conf<N>, conf<N>_initial, conf_final.
        let tail = name.strip_prefix("conf").unwrap_or("x");
        let digits = tail.trim_end_matches("_initial");
        let snapshot =
            tail == "_final" || (!digits.is_empty() && digits.chars().all(|c| c.is_ascii_digit()));
        if snapshot {
            let c = read_conf(&e.path())?;
            snaps.push((c.number("t").unwrap_or(0.0), c.interfaces.len()));
        }
    }
    snaps.sort_by(|a, b| a.0.total_cmp(&b.0));
    let Some(&(_, first)) = snaps.first() else {
        return Ok(Vec::new());
    };
    let _ = theirs;
    Ok(snaps
        .iter()
        .filter(|(_, n)| *n < first)
        .map(|&(t, n)| BreakageRecord {
            time_s: t,
            displacement_m: (t - t0) * speed,
            broken_interfaces: first - n,
        })
        .collect())
}

fn distance(ours: &Curve, theirs: &Curve, from: f64, to: f64, peak: f64) -> CurveDistance {
    let (mut max, mut sum) = (0.0f64, 0.0f64);
    for k in 0..COMMON_POINTS {
        let d = from + (to - from) * k as f64 / (COMMON_POINTS - 1) as f64;
        let e = ours.at(d) - theirs.at(d);
        max = max.max(e.abs());
        sum += e * e;
    }
    let rms = (sum / COMMON_POINTS as f64).sqrt();
    CurveDistance {
        from_m: from,
        to_m: to,
        max_n: max,
        rms_n: rms,
        max_relative: max / peak,
        rms_relative: rms / peak,
    }
}

/// Compares the runs and writes compare.json, compare.csv, compare.png and compare.svg into `out`.
pub fn compare(ours_dir: &Path, theirs_dir: &Path, out: &Path) -> Result<Comparison, String> {
    let (ours, breakage_ours, (f_o, d_o)) = read_ours(ours_dir)?;
    let ours = ours.monotonic();
    let (theirs, track, (t0, t_end)) = read_theirs(theirs_dir).map_err(|e| e.to_string())?;
    let theirs = theirs.monotonic();
    let d_end = *theirs.displacement.last().expect("non-empty");
    let speed = if t_end > t0 {
        d_end / (t_end - t0)
    } else {
        0.0
    };
    let breakage_theirs =
        read_theirs_breakage(theirs_dir, &theirs, t0, speed).map_err(|e| e.to_string())?;
    let (f_t, d_t) = theirs.peak_before_break(BREAK_DROP);
    let reach = ours.displacement.last().expect("non-empty").min(d_end);
    let c = Comparison {
        ours: ours_dir.display().to_string(),
        theirs: theirs_dir.display().to_string(),
        theirs_track: track.display().to_string(),
        peak_force_ours_n: f_o,
        displacement_at_peak_ours_m: d_o,
        peak_force_theirs_n: f_t,
        displacement_at_peak_theirs_m: d_t,
        peak_force_relative_difference: (f_o - f_t) / f_t,
        displacement_at_peak_relative_difference: (d_o - d_t) / d_t,
        primary_breakage_ours_m: ours.first_drop(PRIMARY_DROP),
        primary_breakage_theirs_m: theirs.first_drop(PRIMARY_DROP),
        distance_to_peak: distance(&ours, &theirs, 0.0, d_o.min(d_t), f_t),
        distance_whole: distance(&ours, &theirs, 0.0, reach, f_t),
        breakage_ours,
        breakage_theirs,
    };
    ensure_dir(out).map_err(|e| e.to_string())?;
    write_json_atomic(&out.join("compare.json"), &c).map_err(|e| e.to_string())?;
    write_common_csv(&out.join("compare.csv"), &ours, &theirs, reach).map_err(|e| e.to_string())?;
    compare_figure(&Table::read(&out.join("compare.csv"))?)?.save(&out.join("compare"))?;
    Ok(c)
}

fn write_common_csv(
    path: &Path,
    ours: &Curve,
    theirs: &Curve,
    reach: f64,
) -> Result<(), OutputError> {
    let mut s =
        crate::io::CsvSeries::create(path, &["displacement_m", "force_ours_n", "force_theirs_n"])?;
    for k in 0..COMMON_POINTS {
        let d = reach * k as f64 / (COMMON_POINTS - 1) as f64;
        s.row(&[d, ours.at(d), theirs.at(d)])?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A URC curve: elastic rise to 94.9 N, the break, then a fragment hitting the plate at 279 N.
    #[test]
    fn the_peak_is_the_one_before_the_first_break_not_a_later_rebound() {
        let force = [
            0.0, 1.0, 0.5, 20.0, 50.0, 80.0, 94.9, 12.0, 3.0, 279.0, 40.0,
        ];
        let c = Curve {
            displacement: (0..force.len()).map(|k| k as f64).collect(),
            force: force.to_vec(),
        };
        assert_eq!(c.peak(), (279.0, 9.0));
        // The dip at 1 N -> 0.5 N is below a tenth of the largest force: noise, not a break.
        assert_eq!(c.peak_before_break(BREAK_DROP), (94.9, 6.0));
        let rising = Curve {
            displacement: vec![0.0, 1.0, 2.0],
            force: vec![1.0, 2.0, 3.0],
        };
        assert_eq!(rising.peak_before_break(BREAK_DROP), (3.0, 2.0));
    }
}
