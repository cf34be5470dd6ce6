//! `shellcrush plot`: (re)draws the figures of a run directory.

use super::common::draw_plots;
use std::path::PathBuf;

/// `shellcrush plot` arguments.
#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// Run directory.
    dir: PathBuf,
}

/// Draws every figure the run directory's outputs allow into DIR/plots.
pub fn run(args: PlotArgs) -> Result<(), String> {
    draw_plots(&args.dir)
}
