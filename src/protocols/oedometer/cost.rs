//! What an oedometer run has cost, summed over the invocations it took. Each checkpoint is followed by
//! `cost.json`, the cost up to its step, so that a run split by `--stop-after-*`, a signal or a kill
//! reports the same work as the run done in one go (the same neighbour rebuilds and refreshes, since a
//! resumed engine keeps its lists) and the wall time of the parts that made its result.
//!
//! The cost is a file beside the checkpoint rather than a record in it: wall times differ from run to
//! run, and the checkpoint's bytes must not (a split run writes the uninterrupted run's checkpoint).

use crate::engine::counters::Counters;
use crate::io::write_json_atomic;
use crate::protocols::RunError;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// The cost file of a run directory, written after each checkpoint.
pub const COST_FILE: &str = "cost.json";

/// The wall time and engine work of the steps a run has taken, over its invocations. A part killed after
/// its last checkpoint is counted up to that checkpoint: its later steps were lost, and taken again by the
/// next part.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct RunCost {
    /// The step the counts start at: 0, or the step of the checkpoint a run resumed from when that
    /// checkpoint was written before checkpoints carried the cost (its earlier parts are not known).
    #[serde(rename = "cost_from_step")]
    pub from_step: u64,
    /// Invocations that took steps counted here (one for a run done in one go).
    pub invocations: u32,
    /// Wall time of those invocations up to their last checkpoint (or the end), s.
    pub wall_time_s: f64,
    /// Milliseconds per engine stage.
    pub stage_ms: BTreeMap<String, f64>,
    /// Full neighbour-list rebuilds.
    pub neighbour_rebuilds: u64,
    /// Refreshes of the neighbour lists of the bodies that moved (the others' lists kept).
    #[serde(default)]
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
    /// (the resume of a finished run, which writes its summary again) adds its time but not itself.
    pub fn plus(&self, counters: &Counters, steps: u64, wall_time_s: f64) -> Self {
        let mut stage_ms = self.stage_ms.clone();
        for (stage, ms) in counters.stage_ms() {
            *stage_ms.entry(stage).or_default() += ms;
        }
        RunCost {
            from_step: self.from_step,
            invocations: self.invocations + u32::from(steps > 0),
            wall_time_s: self.wall_time_s + wall_time_s,
            stage_ms,
            neighbour_rebuilds: self.neighbour_rebuilds + counters.rebuilds,
            neighbour_refreshes: self.neighbour_refreshes + counters.partial_rebuilds,
        }
    }
}

/// `cost.json` as written: the step of the checkpoint it goes with, and the cost up to that step.
#[derive(Serialize, Deserialize)]
struct CostFile {
    step: u64,
    #[serde(flatten)]
    cost: RunCost,
}

/// Writes the cost of the run in `dir` up to the checkpoint just written at `step`.
pub fn write_cost(dir: &Path, step: u64, cost: &RunCost) -> Result<(), RunError> {
    let file = CostFile {
        step,
        cost: cost.clone(),
    };
    Ok(write_json_atomic(&dir.join(COST_FILE), &file)?)
}

/// The cost of the parts of the run in `dir` before the checkpoint at `step` it resumes from. Without a
/// `cost.json` of that step (a checkpoint of an earlier version, or a kill between the checkpoint and
/// its cost), the count starts at `step` and summary.json's `cost_from_step` says so.
pub fn read_cost(dir: &Path, step: u64) -> Result<RunCost, RunError> {
    let path = dir.join(COST_FILE);
    if !path.exists() {
        return Ok(RunCost::starting_at(step));
    }
    let text = std::fs::read_to_string(&path)
        .map_err(|e| RunError::input(&path, format!("cannot read it: {e}")))?;
    let file: CostFile = serde_json::from_str(&text).map_err(|e| {
        RunError::input(
            &path,
            format!("{e}: delete it to count the run's cost from its checkpoint on"),
        )
    })?;
    Ok(if file.step == step {
        file.cost
    } else {
        RunCost::starting_at(step)
    })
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
        // A resume of the finished run takes no step: its time counts, it is not a part.
        let again = split.plus(&part(0, 0, 0), 0, 0.5);
        assert_eq!((again.invocations, again.wall_time_s), (2, 2.5));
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
        let _ = std::fs::remove_file(dir.join(COST_FILE));
        // No file (a checkpoint of an earlier version): counted from the checkpoint's step.
        assert_eq!(read_cost(&dir, 500).unwrap(), RunCost::starting_at(500));
        let cost = RunCost {
            invocations: 2,
            wall_time_s: 3.5,
            neighbour_rebuilds: 4,
            ..RunCost::default()
        };
        write_cost(&dir, 500, &cost).unwrap();
        assert_eq!(read_cost(&dir, 500).unwrap(), cost);
        // The file of another checkpoint (killed between a checkpoint and its cost): from the step.
        assert_eq!(read_cost(&dir, 600).unwrap(), RunCost::starting_at(600));
        std::fs::write(dir.join(COST_FILE), "{ not json").unwrap();
        let e = read_cost(&dir, 500).unwrap_err().to_string();
        assert!(e.contains(COST_FILE) && e.contains("delete it"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
