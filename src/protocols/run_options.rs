//! What one invocation of a long run is asked besides its config: to resume, when to stop, whether to
//! show progress. Shared by the oedometer test and the deposit, the two runs that checkpoint.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Options of one invocation.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Continue from the run directory's checkpoint.
    pub resume: bool,
    /// Stop (after writing a checkpoint) once this many steps have been taken in total, as if killed.
    pub stop_after_steps: Option<u64>,
    /// Stop (after writing a checkpoint) after the first step once the wall clock has passed this
    /// instant (the CLI's `--stop-after-minutes` counts from the start of the invocation, deposit
    /// and sample reading included); where it stops changes no output, since a resume continues
    /// exactly.
    pub stop_at: Option<Instant>,
    /// Stop (after writing a checkpoint) after the first step once this flag is raised (by SIGINT or
    /// SIGTERM, see [`crate::interrupt`]).
    pub stop_flag: Option<&'static AtomicBool>,
    /// Show a progress bar.
    pub progress: bool,
}

impl RunOptions {
    /// Whether a run that has taken `steps` steps in total is to stop now.
    pub fn stop_now(&self, steps: u64) -> bool {
        self.stop_after_steps.is_some_and(|n| steps >= n)
            || self.stop_at.is_some_and(|t| Instant::now() >= t)
            || self.stop_flag.is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// Whether any stop is asked for (a run that cannot checkpoint refuses them).
    pub fn may_stop(&self) -> bool {
        self.stop_after_steps.is_some() || self.stop_at.is_some() || self.stop_flag.is_some()
    }
}

/// How a run that may stop ended: it ran to its end, or it stopped as its [`RunOptions`] asked after
/// writing a checkpoint.
///
/// The deposit returns it: a stopped deposit has no sample to give. The oedometer test does not: a
/// stopped test still has a summary of the run so far (summary.json and the plots are written at
/// every stop), so it returns that summary with `interrupted` set.
#[derive(Clone, Debug)]
pub enum RunEnd<T> {
    /// Ran to its end with this result.
    Finished(T),
    /// Stopped, its checkpoint written, after this many steps in total (the resumed run's first step
    /// is the next one).
    Stopped {
        /// Steps taken in total, over every invocation.
        steps: u64,
    },
}

impl<T> RunEnd<T> {
    /// The result of a run asked for no stop, which runs to its end.
    pub fn finished(self, what: &str) -> T {
        match self {
            Self::Finished(t) => t,
            Self::Stopped { steps } => {
                panic!("{what} asked for no stop stopped at step {steps}")
            }
        }
    }
}
