//! Batch runs of parameter sweeps (placeholder until the batch module lands).

use clap::Args;
use std::path::PathBuf;

/// `shellcrush batch` arguments.
#[derive(Args, Debug)]
pub struct BatchArgs {
    /// Sweep file.
    pub sweep: PathBuf,
}

/// Runs `shellcrush batch`.
pub fn main(_args: &BatchArgs) -> Result<(), String> {
    Err("batch: not built yet".into())
}
