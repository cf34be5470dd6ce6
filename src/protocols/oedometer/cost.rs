//! What an oedometer run has cost, summed over the invocations it took, so that a run split by
//! `--stop-after-*`, a signal or a kill reports the same work as the run done in one go (the same
//! neighbour rebuilds and refreshes, since a resumed engine keeps its lists) and the wall time of the
//! parts that made its result.
//!
//! The cost is kept in `cost.json` beside the checkpoint rather than in it: wall times differ from run
//! to run, and the checkpoint's bytes must not (a split run writes the uninterrupted run's checkpoint).
//! The file is written just before each checkpoint and holds the cost up to that checkpoint's step and
//! up to the previous one's: a kill between the two writes leaves the previous checkpoint, whose entry
//! is still there.

use crate::engine::counters::Counters;
use crate::io::write_json_atomic;
use crate::protocols::RunError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The cost file of a run directory.
pub const COST_FILE: &str = "cost.json";

/// The wall time and engine work of the steps a run has taken, over its invocations. A part killed after
/// its last checkpoint is counted up to that checkpoint: its later steps were lost, and taken again by the
/// next part.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(default)]
pub struct RunCost {
    /// The step the counts start at: 0, or the step of the checkpoint a run resumed from when no cost
    /// of that step was on record (a checkpoint written before `cost.json` existed, or a `cost.json`
    /// removed): its earlier parts are not known.
    #[serde(rename = "cost_from_step")]
    pub from_step: u64,
    /// Invocations that took steps counted here (one for a run done in one go).
    pub invocations: u32,
    /// Wall time of those invocations from the start of their steps (after reading the sample or the
    /// checkpoint and building the engine) to their last checkpoint or their end, s.
    pub wall_time_s: f64,
    /// Milliseconds per engine stage.
    pub stage_ms: BTreeMap<String, f64>,
    /// Full neighbour-list rebuilds.
    pub neighbour_rebuilds: u64,
    /// Refreshes of the neighbour lists of the bodies that moved (the others' lists kept).
    pub neighbour_refreshes: u64,
}

impl RunCost {
    /// Nothing counted yet, from `step` on.
    pub fn starting_at(step: u64) -> Self {
        RunCost {
            from_step: step,
            ..RunCost::default()
        }
    }

    /// This cost with one invocation's added: what its engine's `counters` counted during it (see
    /// [`Counters::since`]), the `steps` it took and its `wall_time_s`. An invocation that took no step
    /// (the resume of a finished run, which writes its summary again) changes nothing.
    pub fn plus(&self, counters: &Counters, steps: u64, wall_time_s: f64) -> Self {
        if steps == 0 {
            return self.clone();
        }
        let mut stage_ms = self.stage_ms.clone();
        for (stage, ms) in counters.stage_ms() {
            *stage_ms.entry(stage).or_default() += ms;
        }
        RunCost {
            from_step: self.from_step,
            invocations: self.invocations + 1,
            wall_time_s: self.wall_time_s + wall_time_s,
            stage_ms,
            neighbour_rebuilds: self.neighbour_rebuilds + counters.rebuilds,
            neighbour_refreshes: self.neighbour_refreshes + counters.partial_rebuilds,
        }
    }
}

/// The cost up to the checkpoint of one step.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
struct CostAt {
    step: u64,
    #[serde(flatten)]
    cost: RunCost,
}

/// `cost.json`: the cost up to the checkpoint on disk, or about to be, and up to the one before it.
#[derive(Serialize, Deserialize)]
struct CostFile {
    checkpoints: Vec<CostAt>,
}

/// The cost file of one run directory, kept in step with its checkpoints.
pub struct CostRecord {
    path: PathBuf,
    /// The entry of the checkpoint on disk.
    last: Option<CostAt>,
}

impl CostRecord {
    /// The record of a run that starts in `dir`: a cost file an earlier run left there is removed, so
    /// that it cannot be taken for this run's.
    pub fn create(dir: &Path) -> Result<Self, RunError> {
        let path = dir.join(COST_FILE);
        if path.exists() {
            std::fs::remove_file(&path).map_err(|e| {
                RunError::input(&path, format!("cannot remove the earlier run's cost: {e}"))
            })?;
        }
        Ok(CostRecord { path, last: None })
    }

    /// The record of a run in `dir` resumed from its checkpoint at `step`, and the cost of its parts
    /// before that step. Without an entry of that step (a checkpoint written before `cost.json`
    /// existed, or the file removed) the count starts at `step`, and summary.json's `cost_from_step`
    /// says so.
    pub fn resume(dir: &Path, step: u64) -> Result<(Self, RunCost), RunError> {
        let path = dir.join(COST_FILE);
        let found = if path.exists() {
            let text = std::fs::read_to_string(&path)
                .map_err(|e| RunError::input(&path, format!("cannot read it: {e}")))?;
            let file: CostFile = serde_json::from_str(&text).map_err(|e| {
                RunError::input(
                    &path,
                    format!("{e}: delete it to count the run's cost from its checkpoint on"),
                )
            })?;
            file.checkpoints.into_iter().rev().find(|c| c.step == step)
        } else {
            None
        };
        let before = found
            .as_ref()
            .map_or_else(|| RunCost::starting_at(step), |c| c.cost.clone());
        Ok((CostRecord { path, last: found }, before))
    }

    /// The cost recorded for the last checkpoint written (or resumed from), if any.
    pub fn last(&self) -> Option<&RunCost> {
        self.last.as_ref().map(|c| &c.cost)
    }

    /// Records `cost` for the checkpoint of `step` about to be written, keeping the entry of the
    /// checkpoint still on disk.
    pub fn before_checkpoint(&mut self, step: u64, cost: RunCost) -> Result<(), RunError> {
        let now = CostAt { step, cost };
        let file = CostFile {
            checkpoints: self.last.iter().cloned().chain([now.clone()]).collect(),
        };
        write_json_atomic(&self.path, &file)?;
        self.last = Some(now);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn parts_add_up_to_the_whole() {
        let part = |rebuilds, refreshes, links_ms| Counters {
            rebuilds,
            partial_rebuilds: refreshes,
            links: Duration::from_millis(links_ms),
            ..Counters::default()
        };
        let whole = RunCost::starting_at(0).plus(&part(3, 10, 500), 1000, 2.0);
        let split = RunCost::starting_at(0)
            .plus(&part(1, 4, 200), 400, 0.75)
            .plus(&part(2, 6, 300), 600, 1.25);
        assert_eq!(split.neighbour_rebuilds, whole.neighbour_rebuilds);
        assert_eq!(split.neighbour_refreshes, whole.neighbour_refreshes);
        assert_eq!(split.wall_time_s, whole.wall_time_s);
        assert_eq!(split.stage_ms["links"], 500.0);
        assert_eq!((whole.invocations, split.invocations), (1, 2));
        // A resume of the finished run takes no step: it changes nothing.
        assert_eq!(split.plus(&part(0, 0, 0), 0, 0.5), split);
        assert_eq!(
            RunCost::starting_at(77)
                .plus(&part(0, 0, 0), 5, 0.1)
                .from_step,
            77
        );
    }

    #[test]
    fn the_cost_file_counts_for_its_own_checkpoint_only() {
        let dir = std::env::temp_dir().join(format!("shellcrush-cost-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cost = |wall_time_s| RunCost {
            invocations: 1,
            wall_time_s,
            neighbour_rebuilds: 4,
            ..RunCost::default()
        };
        let mut record = CostRecord::create(&dir).unwrap();
        // No file (a checkpoint of an earlier version): counted from the checkpoint's step.
        assert_eq!(
            CostRecord::resume(&dir, 500).unwrap().1,
            RunCost::starting_at(500)
        );
        record.before_checkpoint(500, cost(1.0)).unwrap();
        record.before_checkpoint(900, cost(2.0)).unwrap();
        // Killed after the cost of 900 was written but before its checkpoint: the one of 500 is kept.
        assert_eq!(CostRecord::resume(&dir, 500).unwrap().1, cost(1.0));
        assert_eq!(CostRecord::resume(&dir, 900).unwrap().1, cost(2.0));
        // Only the last two are kept; a step on record nowhere counts from itself.
        record.before_checkpoint(1300, cost(3.0)).unwrap();
        assert_eq!(
            CostRecord::resume(&dir, 500).unwrap().1,
            RunCost::starting_at(500)
        );
        let (mut resumed, before) = CostRecord::resume(&dir, 900).unwrap();
        assert_eq!(before, cost(2.0));
        resumed.before_checkpoint(1100, cost(2.5)).unwrap();
        assert_eq!(CostRecord::resume(&dir, 900).unwrap().1, cost(2.0));
        assert_eq!(CostRecord::resume(&dir, 1100).unwrap().1, cost(2.5));
        // A new run in the directory does not inherit the file.
        CostRecord::create(&dir).unwrap();
        assert_eq!(
            CostRecord::resume(&dir, 1100).unwrap().1,
            RunCost::starting_at(1100)
        );
        std::fs::write(dir.join(COST_FILE), "{ not json").unwrap();
        let e = CostRecord::resume(&dir, 500).err().unwrap().to_string();
        assert!(e.contains(COST_FILE) && e.contains("delete it"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
