//! `shellcrush shear`: in-plane shear of one shell in a two-part box (mode-II calibration).

use super::common::{draw_plots_recorded, in_config, print_summary, recorded, run_error};
use crate::config::load;
use crate::io::check_run_dir;
use crate::io::run_record::RunClock;
use crate::protocols::shear;
use std::path::PathBuf;

/// `shellcrush shear` arguments.
#[derive(clap::Args, Debug)]
pub struct ShearArgs {
    /// TOML config; built-in defaults when omitted.
    config: Option<PathBuf>,
    /// Output directory for shear.csv and summary.json.
    #[arg(long, default_value = "out/shear")]
    out: PathBuf,
}

/// Runs the shear test into OUT, records it in OUT/run.json, prints its summary and draws its figures.
pub fn run(args: ShearArgs, progress: bool, clock: &RunClock) -> Result<(), String> {
    let ShearArgs { config, out } = args;
    let cfg: shear::ShearConfig = load(config.as_deref()).map_err(|e| e.to_string())?;
    cfg.validate().map_err(|e| in_config(&config, e))?;
    // The shell is made from [tube]: a fixed dt above its sectors' critical step is refused before
    // the output directory is made.
    cfg.model()
        .engine_params_for_tube_bodies()
        .map_err(|e| in_config(&config, e))?;
    check_run_dir(&out, "shear")?;
    let s = shear::run(&cfg, Some(&out), progress).map_err(|e| run_error(&config, e));
    let steps = s.as_ref().map(|s| Some(s.steps)).map_err(String::clone);
    recorded(clock, &out, "shear", &cfg, steps)?;
    let s = s?;
    print_summary(&s, &out, "f_II*");
    draw_plots_recorded(clock, &out, "shear", &cfg, s.steps)
}
