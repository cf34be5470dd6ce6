//! Checkpoints: the config, the protocol state and the engine state, written atomically as compressed
//! CBOR (`checkpoint.cbor.zst`), read back and checked against the run that resumes them.
//!
//! Earlier versions wrote the same record as pretty JSON (`checkpoint.json`, 114 MB for the
//! 2,000-tube main job); a run with only that file still resumes, and its next checkpoint replaces it.

use super::config::OedometerConfig;
use super::programme::Control;
use super::summary::UnloadRecord;
use crate::engine::state::EngineState;
use crate::io::{OedometerRow, Row, Sample};
use crate::io::{read_compressed_or_json, write_compressed_atomic};
use crate::protocols::difference::first_difference;
use crate::protocols::{RunError, check_resumed_clock};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Protocol state carried by checkpoints: the programme's control state and what the outputs have
/// reached. Its serde layout (CBOR, or the JSON of earlier versions) is the flat one of version 2,
/// the control's fields first.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub(super) struct Progress {
    #[serde(flatten)]
    pub control: Control,
    /// Which `stress_levels` have had their distributions written.
    pub levels_done: Vec<bool>,
    /// Length of oedometer.csv when the checkpoint was taken.
    pub csv_bytes: u64,
    /// Largest top stress so far, Pa.
    pub max_stress: f64,
    pub unload_records: Vec<UnloadRecord>,
    /// Whether the outputs of the checkpoint's step (row, distributions, snapshot) are written: true for
    /// a checkpoint taken after them, false for the final one, taken when the last phase ended before
    /// them (a run extended by appended phases writes them then, as the longer run does).
    pub observed: bool,
    /// The plate velocity the step of an observed checkpoint was driven at, m/s: the resumed run drives
    /// that step with it rather than deciding it again from a control state that has moved on (absent
    /// from checkpoints written before it, whose resumed step is decided again).
    #[serde(default)]
    pub drive: Option<f64>,
    /// The initial height H0, m: the deposit's height, or the seated height once a `seat` phase has
    /// ended (None while it lasts).
    #[serde(default)]
    pub initial_height: Option<f64>,
    /// Rows of a `seat` phase while it lasts, with the plate gap H in place of the strain, as the bits
    /// of their numbers (so that the JSON form holds them too: JSON has no infinity, and the inertial
    /// number at zero stress is one).
    #[serde(default)]
    pub seat_rows: Vec<Vec<u64>>,
}

/// Whether a run of `cfg` may continue one written with `old`: the same config, or the same with phases
/// appended to `[oedometer] phases` (to take a finished run further without redoing it).
fn extends(cfg: &OedometerConfig, old: &OedometerConfig) -> bool {
    let n = old.oedometer.phases.len();
    if cfg.oedometer.phases.len() < n || cfg.oedometer.phases[..n] != old.oedometer.phases[..] {
        return false;
    }
    let mut prefix = cfg.clone();
    prefix.oedometer.phases.truncate(n);
    prefix == *old
}

/// The first key at which the resolved config `now` differs from `then` (the checkpoint's), with what
/// differs there, to name it in the refusal.
fn config_difference(now: &OedometerConfig, then: &OedometerConfig) -> Option<(String, String)> {
    let now = serde_json::to_value(now).ok()?;
    let then = serde_json::to_value(then).ok()?;
    first_difference(&now, &then)
}

/// Checkpoint file: config, protocol state and engine state.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct Checkpoint {
    format: String,
    version: u32,
    pub config: OedometerConfig,
    n_tubes: usize,
    /// [`Sample::fingerprint`] of the sample the run started from.
    sample_fingerprint: String,
    pub progress: Progress,
    pub state: EngineState,
}

impl Checkpoint {
    /// Checks the checkpoint against the run that resumes it (its config, sample, CSV and step `dt`);
    /// the error names the first bad record.
    pub fn check(
        &self,
        cfg: &OedometerConfig,
        sample: &Sample,
        csv: &Path,
        dt: f64,
    ) -> Result<(), String> {
        if !extends(cfg, &self.config) {
            let at = config_difference(cfg, &self.config)
                .map_or(String::new(), |(key, why)| format!(" at {key} ({why})"));
            return Err(format!(
                "the config differs from the one the checkpoint was written with{at}; resume with the same config (or the same with phases appended)"
            ));
        }
        if self.n_tubes != sample.n_tubes {
            return Err(format!(
                "written for {} tubes, the sample has {}",
                self.n_tubes, sample.n_tubes
            ));
        }
        if self.sample_fingerprint != sample.fingerprint() {
            return Err("written for another sample (its fingerprint differs): resume with the --sample the run started from".into());
        }
        let p = &self.progress;
        let o = &self.config.oedometer;
        if p.control.phase > o.phases.len() {
            return Err(format!(
                "progress.phase = {} is beyond the {} phases of its programme",
                p.control.phase,
                o.phases.len()
            ));
        }
        if p.levels_done.len() != o.stress_levels.len() {
            return Err(format!(
                "progress.levels_done has {} entries for {} stress_levels",
                p.levels_done.len(),
                o.stress_levels.len()
            ));
        }
        let csv_len = std::fs::metadata(csv)
            .map_err(|e| format!("cannot read {}: {e}", csv.display()))?
            .len();
        if p.csv_bytes > csv_len {
            return Err(format!(
                "progress.csv_bytes = {} but {} holds {csv_len} bytes: the CSV was cut or replaced",
                p.csv_bytes,
                csv.display()
            ));
        }
        let c = &p.control;
        let numbers = [
            c.phase_start_stress,
            c.phase_start_time,
            c.speed,
            c.smoothed_stress,
            c.servo_stress,
            p.max_stress,
        ];
        if numbers.iter().any(|x| !x.is_finite())
            || !(c.speed > 0.0)
            || p.drive.is_some_and(|v| !v.is_finite())
        {
            return Err(
                "progress: a stress, time, speed or drive is not finite (or the speed not > 0)"
                    .into(),
            );
        }
        // A run begun before later columns were appended has fewer in its file, and in the seat
        // rows it buffered then (those buffered since have all of them; the file takes its own).
        let width = csv_width(csv).unwrap_or(OedometerRow::COLUMNS.len());
        if let Some(k) = p
            .seat_rows
            .iter()
            .position(|r| r.len() < width || r.len() > OedometerRow::COLUMNS.len())
        {
            return Err(format!(
                "progress.seat_rows[{k}] has {} numbers for the {width} columns of oedometer.csv",
                p.seat_rows[k].len(),
            ));
        }
        self.state.check().map_err(|e| format!("state: {e}"))?;
        check_resumed_clock(&self.state, dt).map_err(|e| {
            format!("{e}: the checkpoint was edited or is another run's; run without --resume")
        })?;
        self.check_steps(csv)
    }

    /// Checks that the engine's step follows the last row written (in oedometer.csv up to
    /// `csv_bytes`, or buffered while seating) by at most `output_every` steps.
    fn check_steps(&self, csv: &Path) -> Result<(), String> {
        let seat_row = self.progress.seat_rows.last().map(|bits| {
            let values: Vec<f64> = bits.iter().map(|&b| f64::from_bits(b)).collect();
            OedometerRow::from_values(&values)
        });
        let last = match seat_row {
            Some(row) => Some(row),
            None => last_row(csv, self.progress.csv_bytes)?,
        };
        let (steps, every) = (self.state.steps, self.config.oedometer.output_every);
        let (row_step, row_time) = last.map_or((0.0, 0.0), |r| (r.step, r.time_s));
        if !(row_step <= steps as f64 && steps as f64 <= row_step + every as f64) {
            return Err(format!(
                "state.steps = {steps} but the last row of {} is at step {row_step} (a checkpoint follows it by at most output_every = {every} steps): the checkpoint was edited or is another run's; run without --resume",
                csv.display()
            ));
        }
        if !(row_time <= self.state.time) {
            return Err(format!(
                "state.time = {} s is before the last row of {} ({row_time} s): the checkpoint was edited or is another run's; run without --resume",
                self.state.time,
                csv.display()
            ));
        }
        Ok(())
    }
}

/// The last row in the first `bytes` bytes of the oedometer.csv at `path`, if it has one.
/// The number of columns in the header of the CSV at `path`, if it can be read.
fn csv_width(path: &Path) -> Option<usize> {
    let file = std::fs::File::open(path).ok()?;
    let mut header = String::new();
    std::io::BufRead::read_line(&mut std::io::BufReader::new(file), &mut header).ok()?;
    Some(header.trim_end().split(',').count())
}

fn last_row(path: &Path, bytes: u64) -> Result<Option<OedometerRow>, String> {
    let text = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let head = usize::try_from(bytes).map_or(&text[..], |n| &text[..n.min(text.len())]);
    let head = String::from_utf8_lossy(head);
    let Some(line) = head.lines().skip(1).last() else {
        return Ok(None);
    };
    let values: Result<Vec<f64>, _> = line.split(',').map(str::parse).collect();
    match values {
        // A file begun before later columns were appended has fewer.
        Ok(v)
            if v.len() == head.lines().next().map_or(0, |h| h.split(',').count())
                && v.len() <= OedometerRow::COLUMNS.len() =>
        {
            Ok(Some(OedometerRow::from_values(&v)))
        }
        _ => Err(format!(
            "the row of {} before progress.csv_bytes = {bytes} is not a whole row: the CSV or the checkpoint was edited; run without --resume",
            path.display()
        )),
    }
}

const CHECKPOINT_FORMAT: &str = "shellcrush-oedometer-checkpoint";
/// Version 2: the engine state carries its neighbour list, the progress `observed`.
const CHECKPOINT_VERSION: u32 = 2;

/// The checkpoint file of a run directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.cbor.zst";
/// The checkpoint file earlier versions wrote (the same record as JSON).
const JSON_CHECKPOINT_FILE: &str = "checkpoint.json";

/// The checkpoint a run in `dir` resumes from, if it has one: [`CHECKPOINT_FILE`], else the JSON
/// checkpoint of an earlier version.
pub fn checkpoint_in(dir: &Path) -> Option<PathBuf> {
    [CHECKPOINT_FILE, JSON_CHECKPOINT_FILE]
        .iter()
        .map(|name| dir.join(name))
        .find(|p| p.exists())
}

/// Reads and checks the format of a checkpoint file (compressed, or the JSON of earlier versions).
pub(super) fn read_checkpoint(path: &Path) -> Result<Checkpoint, RunError> {
    let cp: Checkpoint = read_compressed_or_json(path)
        .map_err(|e| RunError::input(path, format!("checkpoint: {e}")))?;
    if cp.format != CHECKPOINT_FORMAT || cp.version != CHECKPOINT_VERSION {
        return Err(RunError::input(
            path,
            format!(
                "checkpoint format {} version {} is not this program's ({CHECKPOINT_FORMAT} {CHECKPOINT_VERSION})",
                cp.format, cp.version
            ),
        ));
    }
    Ok(cp)
}

/// Writes the checkpoint of the run in `dir` atomically: a checkpoint is an observation, the engine
/// goes on as if none had been written. A JSON checkpoint of an earlier version is removed once the
/// new one is whole, so that the directory holds one checkpoint.
pub(super) fn write_checkpoint(
    dir: &Path,
    cfg: &OedometerConfig,
    sample: &Sample,
    fingerprint: &str,
    progress: &Progress,
    state: EngineState,
) -> Result<(), RunError> {
    let cp = Checkpoint {
        format: CHECKPOINT_FORMAT.into(),
        version: CHECKPOINT_VERSION,
        config: cfg.clone(),
        n_tubes: sample.n_tubes,
        sample_fingerprint: fingerprint.to_string(),
        progress: progress.clone(),
        state,
    };
    write_compressed_atomic(&dir.join(CHECKPOINT_FILE), &cp)?;
    let old = dir.join(JSON_CHECKPOINT_FILE);
    if old.exists() {
        std::fs::remove_file(&old).map_err(|e| {
            RunError::Runtime(format!(
                "cannot remove the old checkpoint {} ({e}); the new one is written: remove the old one by hand",
                old.display()
            ))
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocols::oedometer::config::Phase;

    #[test]
    fn a_refused_config_names_the_first_key_that_differs() {
        let then = OedometerConfig::default();
        let mut now = then.clone();
        assert_eq!(config_difference(&now, &then), None);
        now.contact.sector.mu = 0.5;
        let (key, why) = config_difference(&now, &then).unwrap();
        assert_eq!(key, "contact.sector.mu");
        assert!(
            why.contains("0.5 here") && why.contains("0.3 in the checkpoint"),
            "{why}"
        );
        let mut now = then.clone();
        now.oedometer.phases[0] = Phase::Seat {
            stress: 1e4,
            approach: None,
        };
        let (key, why) = config_difference(&now, &then).unwrap();
        assert_eq!(key, "oedometer.phases[0].approach");
        assert!(why.contains("set in the checkpoint"), "{why}");
        let mut now = then.clone();
        now.oedometer.phases.pop();
        let (key, why) = config_difference(&now, &then).unwrap();
        assert_eq!(key, "oedometer.phases");
        assert!(why.contains("3 entries here, 4"), "{why}");
    }
}
