//! Periodic outputs. A [`Cadence`] says when an output is due, a [`Recorder`] what it writes of the
//! engine (YADE's PeriodicEngine, a LAMMPS dump). Every protocol takes its periodic decisions (series
//! rows, ParaView snapshots, status lines, checkpoints) through a cadence, and writes its ParaView
//! series through the one recorder, [`Snapshots`]; [`Periodic`] keeps the bookkeeping every periodic
//! output shares (the single-shell load series is one too).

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

/// A periodic output's bookkeeping, shared by every kind of output: its writer (`None` when the run
/// has no output directory or never writes it), its cadence, and the step it last wrote, so that the
/// final write is not a second copy of a row or snapshot already written at that step.
pub struct Periodic<W> {
    writer: Option<W>,
    cadence: Cadence,
    /// The step of the last write.
    last_step: Option<u64>,
}

impl<W> Periodic<W> {
    /// An output that writes through `writer` (none: nothing is written) on `cadence`.
    pub fn new(writer: Option<W>, cadence: Cadence) -> Self {
        Self {
            writer,
            cadence,
            last_step: None,
        }
    }

    /// When it writes.
    pub fn cadence(&self) -> Cadence {
        self.cadence
    }

    /// Whether its last write was at `step`.
    pub fn wrote_at(&self, step: u64) -> bool {
        self.last_step == Some(step)
    }

    /// Writes with `write` (nothing without a writer) and records `step` as the last write.
    pub fn write_with<E>(
        &mut self,
        step: u64,
        write: impl FnOnce(&mut W) -> Result<(), E>,
    ) -> Result<(), E> {
        if let Some(w) = &mut self.writer {
            write(w)?;
        }
        self.last_step = Some(step);
        Ok(())
    }
}

/// The ParaView series of a run (DIR/NAME.pvd and DIR/vtk), or nothing when the run has no output
/// directory or its `vtk_every` is 0.
pub type Snapshots = Periodic<VtkSeries>;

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
        Ok(Self::new(series, cadence))
    }

    /// Writes the final state, unless the snapshot of this step is already written.
    pub fn write_final(&mut self, engine: &Engine) -> Result<(), OutputError> {
        if !self.wrote_at(engine.counters().steps) {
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
        self.write_with(engine.counters().steps, |s| s.snapshot(engine))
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

    #[test]
    fn a_periodic_output_remembers_its_last_write_with_or_without_a_writer() {
        let mut rows: Periodic<Vec<u64>> = Periodic::new(Some(Vec::new()), Cadence::every(2));
        assert!(!rows.wrote_at(0));
        for step in [0, 2, 3] {
            rows.write_with(step, |w| {
                w.push(step);
                Ok::<(), ()>(())
            })
            .unwrap();
        }
        assert!(rows.wrote_at(3) && !rows.wrote_at(2));
        assert_eq!(rows.writer.as_deref(), Some(&[0, 2, 3][..]));
        // A failed write is not recorded as written.
        assert_eq!(rows.write_with(4, |_| Err("full")), Err("full"));
        assert!(rows.wrote_at(3));
        let mut none: Periodic<Vec<u64>> = Periodic::new(None, Cadence::every(0));
        none.write_with(5, |w| {
            w.push(5);
            Ok::<(), ()>(())
        })
        .unwrap();
        assert!(none.wrote_at(5) && none.cadence().is_never());
    }
}
