//! `shellcrush batch`: a parameter sweep, one process per run, or a Slurm job array for it.

use crate::batch::BatchArgs;

/// Runs the sweep (or writes its job array) and prints where its summary is; the driver stays in
/// [`crate::batch::main`], as it steers the sweep's plan, runner and state, private to that module.
pub fn run(args: BatchArgs) -> Result<(), String> {
    crate::batch::main(&args)
}
