//! The state of the runs: OUT/runs/<id>/state.json per run (written only by the process running it, so
//! that Slurm tasks never race) and OUT/batch.json gathering them with the sweep (written by the batch
//! call that runs the whole sweep, and by `--summarize`). Both are written atomically.

use super::plan::{Plan, RunPlan};
use super::sweep::{Combine, Kind};
use crate::io::write_json_atomic;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Where a run stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Never started.
    Pending,
    /// A stage is running (see the last attempt's pid).
    Running,
    /// Every stage exited with status 0.
    Done,
    /// The last attempt crashed, failed or was killed; the next batch call takes it up again.
    Failed,
}

/// One start of a stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Attempt {
    /// The stage's command.
    pub stage: String,
    /// Whether it continued from the stage's checkpoint (`--resume`).
    pub resumed: bool,
    /// Process id of the child.
    pub pid: u32,
    /// Start, ISO 8601 UTC.
    pub started: String,
    /// Wall-clock time, s (None while it runs).
    pub wall_time_s: Option<f64>,
    /// How it ended: "exit code 0", "exit code 1: <its error>", "killed by signal 9 (SIGKILL)", ... (None
    /// while it runs).
    pub exit: Option<String>,
}

/// The state of one run (OUT/runs/<id>/state.json).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// The run's id.
    pub id: String,
    /// Its parameters.
    pub parameters: BTreeMap<String, toml::Value>,
    /// The sample it runs on (oedometer and urc sweeps).
    pub sample: Option<PathBuf>,
    /// Where it stands.
    pub status: Status,
    /// Stages finished (exit status 0), in order.
    pub stages_done: usize,
    /// Every start of a stage, in order.
    pub attempts: Vec<Attempt>,
    /// Wall-clock time of all attempts, s.
    pub wall_time_s: f64,
}

/// OUT/batch.json.
#[derive(Debug, Serialize)]
pub struct BatchState<'a> {
    /// The sweep file.
    pub sweep: &'a Path,
    /// What each run does.
    pub command: Kind,
    /// How the values were combined.
    pub combine: Combine,
    /// The swept keys.
    pub keys: &'a [String],
    /// Every run.
    pub runs: &'a [RunState],
}

/// Text of an attempt lost with the batch process that ran it.
const LOST: &str = "lost: the batch process stopped while it ran";

impl RunState {
    fn path(run: &RunPlan) -> PathBuf {
        run.dir.join("state.json")
    }

    /// The run's recorded state, or a pending one when it has none; a state recorded on another sample
    /// is an error (its results would be mixed with the new ones).
    pub fn load(run: &RunPlan, plan: &Plan) -> Result<RunState, String> {
        let path = Self::path(run);
        let state = if path.exists() {
            let text = std::fs::read_to_string(&path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            serde_json::from_str::<RunState>(&text)
                .map_err(|e| format!("{}: {e}: remove it to start the run again", path.display()))?
        } else {
            RunState {
                id: run.id.clone(),
                parameters: run.parameters.iter().cloned().collect(),
                sample: plan.sample.clone(),
                status: Status::Pending,
                stages_done: 0,
                attempts: Vec::new(),
                wall_time_s: 0.0,
            }
        };
        if state.sample != plan.sample {
            return Err(format!(
                "{}: run {}: its results were made on sample {}, the sweep now names {}: use another --out, or remove {}",
                plan.origin,
                run.id,
                shown(state.sample.as_deref()),
                shown(plan.sample.as_deref()),
                run.dir.display()
            ));
        }
        Ok(state)
    }

    /// Before running it again: a run recorded as running whose process is gone lost its attempt with
    /// the batch that started it; one whose process still runs is an error (two batches on one run).
    pub fn recover(&mut self, run: &RunPlan) -> Result<(), String> {
        if self.status != Status::Running {
            return Ok(());
        }
        let stage_dir = &run.stages[self.stages_done.min(run.stages.len() - 1)].dir;
        if let Some(a) = self.attempts.last_mut() {
            if running(a.pid, stage_dir) {
                return Err(format!(
                    "run {} is still running (pid {}, {}): wait for it to end or kill it",
                    run.id,
                    a.pid,
                    run.dir.display()
                ));
            }
            a.exit = Some(LOST.into());
        }
        self.status = Status::Failed;
        self.save(run)
    }

    /// Writes OUT/runs/<id>/state.json.
    pub fn save(&self, run: &RunPlan) -> Result<(), String> {
        write_json_atomic(&Self::path(run), self).map_err(|e| e.to_string())
    }

    /// How the last attempt ended, for messages.
    pub fn last_exit(&self) -> &str {
        match self.attempts.last() {
            None => "never started",
            // `--summarize` beside the batch running it, or the batch was killed before it recorded
            // the end (the next batch call finds out which).
            Some(a) => a
                .exit
                .as_deref()
                .unwrap_or("started, no end recorded: still running, or its batch was killed"),
        }
    }
}

fn shown(p: Option<&Path>) -> String {
    p.map_or("(none)".into(), |p| p.display().to_string())
}

/// Whether process `pid` is a shellcrush child writing into `dir` (its command line names it), so that
/// a recycled pid is not taken for the run.
#[cfg(target_os = "linux")]
fn running(pid: u32, dir: &Path) -> bool {
    std::fs::read(format!("/proc/{pid}/cmdline")).is_ok_and(|c| {
        c.split(|&b| b == 0)
            .any(|arg| arg == dir.as_os_str().as_encoded_bytes())
    })
}

/// Elsewhere there is no cheap way to tell: a run recorded as running is taken as lost.
#[cfg(not(target_os = "linux"))]
fn running(_pid: u32, _dir: &Path) -> bool {
    false
}

impl BatchState<'_> {
    /// Writes OUT/batch.json.
    pub fn write(plan: &Plan, runs: &[RunState]) -> Result<(), String> {
        let s = BatchState {
            sweep: &plan.sweep,
            command: plan.kind,
            combine: plan.combine,
            keys: &plan.keys,
            runs,
        };
        crate::io::ensure_dir(&plan.out).map_err(|e| e.to_string())?;
        write_json_atomic(&plan.out.join("batch.json"), &s).map_err(|e| e.to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn last_exit_tells_a_run_never_started_from_one_without_a_recorded_end() {
        let mut state = RunState {
            id: "r000-base".into(),
            parameters: BTreeMap::new(),
            sample: None,
            status: Status::Pending,
            stages_done: 0,
            attempts: Vec::new(),
            wall_time_s: 0.0,
        };
        assert_eq!(state.last_exit(), "never started");
        state.status = Status::Running;
        state.attempts.push(Attempt {
            stage: "oedometer".into(),
            resumed: false,
            pid: 1,
            started: "2026-12-23T20:00:00Z".into(),
            wall_time_s: None,
            exit: None,
        });
        assert!(state.last_exit().starts_with("started, no end recorded"));
        state.attempts[0].exit = Some("exit code 1: boom".into());
        assert_eq!(state.last_exit(), "exit code 1: boom");
    }
}
