//! `shellcrush urc`: uniaxial radial compression of one shell between two plates (mode-I calibration).

use super::common::{
    draw_plots_recorded, in_config, print_summary, recorded, run_error, run_error_on,
};
use crate::config::load;
use crate::io::Sample;
use crate::io::check_run_dir;
use crate::io::run_record::RunClock;
use crate::protocols::urc;
use std::path::PathBuf;

/// `shellcrush urc` arguments.
#[derive(clap::Args, Debug)]
pub struct UrcArgs {
    /// TOML config; built-in defaults (the paper's reference case) when omitted.
    config: Option<PathBuf>,
    /// Run on this sample (an imported native URC case with its two plates) instead of a fresh tube.
    #[arg(long)]
    sample: Option<PathBuf>,
    /// Output directory for urc.csv and summary.json.
    #[arg(long, default_value = "out/urc")]
    out: PathBuf,
}

/// Runs the URC into OUT, records it in OUT/run.json, prints its summary and draws its figures.
pub fn run(args: UrcArgs, progress: bool, clock: &RunClock) -> Result<(), String> {
    let UrcArgs {
        config,
        sample,
        out,
    } = args;
    let cfg: urc::UrcConfig = load(config.as_deref()).map_err(|e| e.to_string())?;
    cfg.validate().map_err(|e| in_config(&config, e))?;
    let sample_file = sample;
    let sample = sample_file.as_deref().map(Sample::read).transpose()?;
    if sample.is_none() {
        // The shell is made from [tube]: a fixed dt above its sectors' critical step is refused
        // before the output directory is made (a sample's own sectors are checked by the engine).
        cfg.model()
            .engine_params_for_tube_bodies()
            .map_err(|e| in_config(&config, e))?;
    }
    check_run_dir(&out, "urc")?;
    let s = urc::run(&cfg, sample.as_ref(), Some(&out), progress).map_err(|e| match &sample_file {
        Some(p) => run_error_on(&config, p, e),
        None => run_error(&config, e),
    });
    let steps = s.as_ref().map(|s| Some(s.steps)).map_err(String::clone);
    recorded(clock, &out, "urc", &cfg, steps)?;
    let s = s?;
    print_summary(&s, &out, "f_I*");
    draw_plots_recorded(clock, &out, "urc", &cfg, s.steps)
}
