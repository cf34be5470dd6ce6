//! Periodic outputs. A [`Cadence`] says when an output is due, a [`Recorder`] what it writes of the
//! engine (YADE's PeriodicEngine, a LAMMPS dump). Every protocol takes its periodic decisions (series
//! rows, ParaView snapshots, status lines, checkpoints) through a cadence, and writes its ParaView
//! series through the one recorder, [`Snapshots`].

use super::OutputError;
use super::vtk::VtkSeries;
use crate::engine::Engine;
use std::path::Path;

/// When a periodic output is due: at every step that is a multiple of its interval (step 0
/// included), or never (interval 0, the configs' "0: none").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cadence {
    every: u64,
}

impl Cadence {
    /// Due every `steps` steps; `steps = 0`: never.
    pub const fn every(steps: u64) -> Self {
        Self { every: steps }
    }

    /// Whether the output is due at `step`.
    pub fn due(self, step: u64) -> bool {
        self.every > 0 && step.is_multiple_of(self.every)
    }

    /// Whether the output is ever due.
    pub fn is_never(self) -> bool {
        self.every == 0
    }
}

/// A periodic output of the engine's state: what it writes, and when.
pub trait Recorder {
    /// When it writes.
    fn cadence(&self) -> Cadence;

    /// Writes what it records of `engine` now.
    fn write(&mut self, engine: &Engine) -> Result<(), OutputError>;

    /// Writes if the engine's step is due by the cadence; whether it wrote.
    fn observe(&mut self, engine: &Engine) -> Result<bool, OutputError> {
        let due = self.cadence().due(engine.counters().steps);
        if due {
            self.write(engine)?;
        }
        Ok(due)
    }
}

/// The ParaView series of a run (DIR/NAME.pvd and DIR/vtk), or nothing when the run has no output
/// directory or its `vtk_every` is 0.
pub struct Snapshots {
    series: Option<VtkSeries>,
    cadence: Cadence,
    /// The step of the last snapshot written.
    last_step: Option<u64>,
}

impl Snapshots {
    /// The series `name` in `dir`, a snapshot every `every` steps. With `resume_at = Some(t)`, the
    /// snapshots of an existing collection up to time t are kept (a resumed run writes the later
    /// ones again) and the series goes on after them.
    pub fn open(
        dir: Option<&Path>,
        name: &str,
        every: u64,
        resume_at: Option<f64>,
    ) -> Result<Self, OutputError> {
        let cadence = Cadence::every(every);
        let series = match dir {
            Some(dir) if !cadence.is_never() => {
                let mut s = VtkSeries::new(dir, name, resume_at.is_some())?;
                if let Some(t) = resume_at {
                    s.truncate_after(t);
                }
                Some(s)
            }
            _ => None,
        };
        Ok(Self {
            series,
            cadence,
            last_step: None,
        })
    }

    /// Writes the final state, unless the snapshot of this step is already written.
    pub fn write_final(&mut self, engine: &Engine) -> Result<(), OutputError> {
        if self.last_step != Some(engine.counters().steps) {
            self.write(engine)?;
        }
        Ok(())
    }
}

impl Recorder for Snapshots {
    fn cadence(&self) -> Cadence {
        self.cadence
    }

    fn write(&mut self, engine: &Engine) -> Result<(), OutputError> {
        if let Some(s) = &mut self.series {
            s.snapshot(engine)?;
            self.last_step = Some(engine.counters().steps);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cadence_is_due_at_multiples_of_its_interval_and_zero_is_never() {
        let c = Cadence::every(3);
        let due: Vec<u64> = (0..10).filter(|&s| c.due(s)).collect();
        assert_eq!(due, [0, 3, 6, 9]);
        let never = Cadence::every(0);
        assert!((0..10).all(|s| !never.due(s)));
        assert!(never.is_never() && !c.is_never());
    }
}
