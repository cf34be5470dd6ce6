//! `shellcrush predict`: the paper's analytic model e*(strain), alone or next to an oedometer run.

use crate::config::flags;
use std::path::PathBuf;

/// `shellcrush predict` arguments.
#[derive(clap::Args, Debug)]
pub struct PredictArgs {
    /// Oedometer output directory: e0 and E0 from its summary.json, the strains of its oedometer.csv,
    /// the slope of b fitted in phase II unless --slope is given; writes prediction.csv there.
    #[arg(long)]
    run: Option<PathBuf>,
    /// Initial void ratio e0 (without --run).
    #[arg(long, value_parser = flags::positive)]
    e0: Option<f64>,
    /// Tube-scale void ratio E0 (without --run; default: the paper's 17 mm shell, nominal).
    #[arg(long, value_parser = flags::positive)]
    tube_void_ratio: Option<f64>,
    /// Slope of b vs strain (default: fitted with --run, else the paper's 2).
    #[arg(long, value_parser = flags::positive)]
    slope: Option<f64>,
    /// Largest strain (without --run).
    #[arg(long, default_value_t = 0.7, value_parser = flags::positive)]
    max_strain: f64,
    /// Output CSV (without --run; default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Writes the prediction (see [`crate::protocols::predict::run`]).
pub fn run(args: PredictArgs) -> Result<(), String> {
    crate::protocols::predict::run(
        args.run.as_deref(),
        args.e0,
        args.tube_void_ratio,
        args.slope,
        args.max_strain,
        args.out.as_deref(),
    )
}
