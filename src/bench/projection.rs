//! `shellcrush bench --project RUN_DIR`: the wall time a whole oedometer run would take, from the cost
//! per step measured at some of its states (`--state`) and the steps the run took in each phase (its
//! oedometer.csv), plus its deposit as recorded.
//!
//! The cost per step between two measured states is interpolated linearly in the step number, and
//! held at the nearest measured state before the first and after the last: a run's cost grows with its
//! breakage and density, which the step number orders.

use super::BenchRecord;
use crate::protocols::RunError;
use crate::protocols::oedometer::{deposit_wall_time, read_series};
use serde::Serialize;
use std::path::Path;

/// The projected wall time of one phase.
#[derive(Clone, Debug, Serialize)]
pub struct PhaseProjection {
    /// Phase index, as in oedometer.csv's `phase` column (0: the seat's rows).
    pub phase: u32,
    /// Steps the run took in it.
    pub steps: u64,
    /// Projected wall time, s.
    pub wall_s: f64,
}

/// The projected wall time of a run.
#[derive(Clone, Debug, Serialize)]
pub struct Projection {
    /// The run directory whose steps are projected.
    pub run_dir: String,
    /// Threads of the state records used.
    pub threads: usize,
    /// (step, ms per step) of the measured states, in step order.
    pub measured: Vec<(u64, f64)>,
    /// Per phase.
    pub phases: Vec<PhaseProjection>,
    /// The deposit's wall time as recorded in RUN_DIR/deposit/summary.json, s (None if absent).
    pub deposit_wall_s: Option<f64>,
    /// The whole run: phases plus deposit, s.
    pub total_wall_s: f64,
}

impl Projection {
    /// Projects the run in `run` from the state records of `records` on the largest thread count.
    pub fn of(run: &Path, records: &[BenchRecord]) -> Result<Self, RunError> {
        let threads = records.iter().map(|r| r.threads).max().unwrap_or(1);
        let mut measured: Vec<(u64, f64)> = records
            .iter()
            .filter(|r| r.threads == threads)
            .filter_map(|r| r.state.as_ref().map(|s| (s.step, r.ms_per_step)))
            .collect();
        measured.sort_by_key(|m| m.0);
        if measured.is_empty() {
            return Err(RunError::Config(
                "--project needs at least one --state to measure the cost per step".into(),
            ));
        }
        let csv = run.join("oedometer.csv");
        let rows = read_series(&csv)?;
        if rows.len() < 2 {
            return Err(RunError::input(
                &csv,
                "fewer than two rows: nothing to project",
            ));
        }
        let mut phases: Vec<PhaseProjection> = Vec::new();
        for w in rows.windows(2) {
            let (from, to) = (w[0].step as u64, w[1].step as u64);
            let steps = to.saturating_sub(from);
            let wall_s = steps as f64 * ms_per_step_at(&measured, (from + to) as f64 / 2.0) / 1e3;
            let phase = w[0].phase as u32;
            match phases.last_mut() {
                Some(p) if p.phase == phase => {
                    p.steps += steps;
                    p.wall_s += wall_s;
                }
                _ => phases.push(PhaseProjection {
                    phase,
                    steps,
                    wall_s,
                }),
            }
        }
        let deposit_wall_s = deposit_wall_time(run);
        let total_wall_s =
            phases.iter().map(|p| p.wall_s).sum::<f64>() + deposit_wall_s.unwrap_or(0.0);
        Ok(Self {
            run_dir: run.display().to_string(),
            threads,
            measured,
            phases,
            deposit_wall_s,
            total_wall_s,
        })
    }

    /// The printed projection.
    pub fn lines(&self) -> Vec<String> {
        let mut out = vec![format!(
            "projection of {} on {} threads from {} measured states:",
            self.run_dir,
            self.threads,
            self.measured.len()
        )];
        for p in &self.phases {
            out.push(format!(
                "    phase {}: {} steps, {:.2} h",
                p.phase,
                p.steps,
                p.wall_s / 3600.0
            ));
        }
        match self.deposit_wall_s {
            Some(s) => out.push(format!("    deposit (as recorded): {:.2} h", s / 3600.0)),
            None => out
                .push("    deposit: not recorded (deposit/summary.json has no wall_time_s)".into()),
        }
        out.push(format!(
            "    whole run: {:.2} h",
            self.total_wall_s / 3600.0
        ));
        out
    }
}

/// The cost per step at `step`: linear between the measured states, held beyond them.
fn ms_per_step_at(measured: &[(u64, f64)], step: f64) -> f64 {
    let first = measured[0];
    let last = measured[measured.len() - 1];
    if step <= first.0 as f64 {
        return first.1;
    }
    if step >= last.0 as f64 {
        return last.1;
    }
    let k = measured.partition_point(|m| (m.0 as f64) <= step);
    let (s0, c0) = measured[k - 1];
    let (s1, c1) = measured[k];
    c0 + (c1 - c0) * (step - s0 as f64) / (s1 - s0) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cost_is_linear_between_states_and_held_beyond() {
        let m = [(100, 10.0), (300, 30.0)];
        assert_eq!(ms_per_step_at(&m, 50.0), 10.0);
        assert_eq!(ms_per_step_at(&m, 200.0), 20.0);
        assert_eq!(ms_per_step_at(&m, 250.0), 25.0);
        assert_eq!(ms_per_step_at(&m, 400.0), 30.0);
        assert_eq!(ms_per_step_at(&[(5, 7.0)], 1e9), 7.0);
    }
}
