//! Checkpoints of a settling (a deposit; the settling of imported shells keeps none): what its DEM
//! relaxation needs to go on exactly where it stopped. Written atomically as compressed CBOR into the
//! output directory, removed once sample.json is written.
//!
//! The Rapier fall has no checkpoint of its own (Rapier's solver state is not ours to restore bit for
//! bit): a stop during it abandons it, to be made again. A checkpoint is written as soon as it ends,
//! before the first DEM step.

use super::RapierSummary;
use crate::engine::state::EngineState;
use crate::io::{read_compressed_or_json, write_compressed_atomic};
use crate::math::{DQuat, DVec3};
use crate::protocols::difference::first_difference;
use crate::protocols::{RunError, check_resumed_clock};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The checkpoint file of a settling's output directory.
/// (Not the oedometer's `checkpoint.cbor.zst`: a resume pointed at the other kind of directory then
/// finds no checkpoint instead of a record it cannot read.)
pub const SETTLE_CHECKPOINT_FILE: &str = "settle-checkpoint.cbor.zst";

const FORMAT: &str = "shellcrush-settle-checkpoint";
const VERSION: u32 = 1;

/// A settling's state at the end of a criterion check of its DEM relaxation.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SettleCheckpoint {
    format: String,
    version: u32,
    /// The sample's provenance (command and config): a resume must have the same.
    pub provenance: serde_json::Value,
    /// The tubes' poses the DEM stage started from (Rapier's, or the input's), from which the scene is
    /// built again before the state is restored onto it.
    pub poses: Vec<(DQuat, DVec3)>,
    /// The tubes' velocities at the DEM stage's start, m/s.
    pub velocities: Vec<DVec3>,
    /// How the Rapier fall went, if there was one.
    pub rapier: Option<RapierSummary>,
    /// Wall time of the invocations before, s.
    pub wall_time_s: f64,
    /// The DEM engine's state.
    pub state: EngineState,
}

impl SettleCheckpoint {
    /// A checkpoint of these records.
    pub fn new(
        provenance: serde_json::Value,
        poses: Vec<(DQuat, DVec3)>,
        velocities: Vec<DVec3>,
        rapier: Option<RapierSummary>,
        wall_time_s: f64,
        state: EngineState,
    ) -> Self {
        Self {
            format: FORMAT.into(),
            version: VERSION,
            provenance,
            poses,
            velocities,
            rapier,
            wall_time_s,
            state,
        }
    }

    /// Writes it into `dir` atomically.
    pub fn write(&self, dir: &Path) -> Result<(), RunError> {
        Ok(write_compressed_atomic(
            &dir.join(SETTLE_CHECKPOINT_FILE),
            self,
        )?)
    }

    /// Reads the checkpoint in `dir` and checks it against the settling that resumes it, whose
    /// provenance is `provenance`, of `n_tubes` tubes; the error names the file and the first bad
    /// record.
    pub fn read(
        dir: &Path,
        provenance: &serde_json::Value,
        n_tubes: usize,
    ) -> Result<Self, RunError> {
        let path = dir.join(SETTLE_CHECKPOINT_FILE);
        if !path.exists() {
            let why = if dir.join("sample.json").exists() {
                "the settling there is finished (sample.json is written): nothing to resume"
            } else {
                "no checkpoint: run without --resume to start the settling"
            };
            return Err(RunError::input(&path, why));
        }
        let cp: Self = read_compressed_or_json(&path)
            .map_err(|e| RunError::input(&path, format!("settling checkpoint: {e}")))?;
        if cp.format != FORMAT || cp.version != VERSION {
            return Err(RunError::input(
                &path,
                format!(
                    "checkpoint format {} version {} is not a settling checkpoint of this program ({FORMAT} {VERSION})",
                    cp.format, cp.version
                ),
            ));
        }
        if let Some((key, what)) = first_difference(provenance, &cp.provenance) {
            let fix = if key == "program_version" {
                "finish it with the build that wrote it, or run without --resume"
            } else {
                "resume with the checkpoint's config, or run without --resume"
            };
            return Err(RunError::input(
                &path,
                format!("written by another settling ({key}: {what}): {fix}"),
            ));
        }
        if cp.poses.len() != n_tubes || cp.velocities.len() != n_tubes {
            return Err(RunError::input(
                &path,
                format!(
                    "{} poses and {} velocities for {n_tubes} tubes",
                    cp.poses.len(),
                    cp.velocities.len()
                ),
            ));
        }
        cp.check_records().map_err(|e| {
            RunError::input(
                &path,
                format!("{e}: the checkpoint was edited or is corrupt; run without --resume"),
            )
        })?;
        Ok(cp)
    }

    /// Checks the poses, velocities, wall time and engine state are numbers a settling writes.
    fn check_records(&self) -> Result<(), String> {
        if let Some(k) = self
            .poses
            .iter()
            .position(|(q, x)| !(x.is_finite() && q.is_finite() && q.is_normalized()))
        {
            return Err(format!(
                "poses[{k}] is not a finite position and unit quaternion"
            ));
        }
        if let Some(k) = self.velocities.iter().position(|v| !v.is_finite()) {
            return Err(format!("velocities[{k}] is not finite"));
        }
        if !(self.wall_time_s.is_finite() && self.wall_time_s >= 0.0) {
            return Err(format!(
                "wall_time_s = {} is not a time >= 0",
                crate::config::shown(self.wall_time_s)
            ));
        }
        self.state.check().map_err(|e| format!("state: {e}"))
    }

    /// Checks the engine's step count against its time (`dt` the step), and its time against the settling's `max_time` (plus the check block after it); the
    /// error names the checkpoint in `dir`.
    pub fn check_steps(
        &self,
        dir: &Path,
        dt: f64,
        max_time: f64,
        check_every: f64,
    ) -> Result<(), RunError> {
        let time = self.state.time;
        let why = match check_resumed_clock(&self.state, dt) {
            Err(why) => why,
            Ok(()) if time > max_time + check_every + dt => {
                format!("state.time = {time:e} s is beyond the settling's max_time = {max_time} s")
            }
            Ok(()) => return Ok(()),
        };
        Err(RunError::input(
            dir.join(SETTLE_CHECKPOINT_FILE),
            format!(
                "{why}: the checkpoint was edited or is another settling's; run without --resume"
            ),
        ))
    }

    /// Removes the checkpoint in `dir`, once the settling's sample is written.
    pub fn remove(dir: &Path) -> Result<(), RunError> {
        remove_if_there(&dir.join(SETTLE_CHECKPOINT_FILE), "the sample is written")
    }

    /// Removes what an earlier settling left in `dir` (its checkpoint, sample.json and summary.json)
    /// as a new one starts there.
    pub fn remove_earlier(dir: &Path) -> Result<(), RunError> {
        for name in [SETTLE_CHECKPOINT_FILE, "sample.json", "summary.json"] {
            remove_if_there(&dir.join(name), "it is an earlier settling's")?;
        }
        Ok(())
    }
}

fn remove_if_there(path: &Path, why: &str) -> Result<(), RunError> {
    match std::fs::remove_file(path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(RunError::Runtime(format!(
            "cannot remove {} ({e}; {why}): remove it by hand",
            path.display()
        ))),
    }
}
