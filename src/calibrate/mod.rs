//! Calibration from single-shell tests (placeholder).

use clap::Args;
use std::path::PathBuf;

/// `shellcrush calibrate` arguments.
#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// Calibration config.
    pub config: PathBuf,
}

/// Runs `shellcrush calibrate`.
pub fn main(_args: &CalibrateArgs) -> Result<(), String> {
    Err("calibrate: not built yet".into())
}
