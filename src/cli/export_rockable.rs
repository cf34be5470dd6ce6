//! `shellcrush export-rockable`: a sample written as a Rockable case (a URC, or with --oedometer the
//! oedometer test).

use super::common::{recorded, run_error_on};
use crate::config::{flags, load};
use crate::io::Sample;
use crate::io::run_record::RunClock;
use crate::protocols::{oedometer, urc};
use crate::rockable;
use std::path::PathBuf;

/// `shellcrush export-rockable` arguments.
#[derive(clap::Args, Debug)]
pub struct ExportRockableArgs {
    /// Sample file.
    sample: PathBuf,
    /// Model config ([links], [contact], [engine], [urc]); with --oedometer an oedometer config;
    /// laid over the built-in defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Export the oedometer test of the config (its defaults, Table 2, with the file laid over them):
    /// the top plate driven at the programme's velocity to its final strain, both plates tracked.
    #[arg(long)]
    oedometer: bool,
    /// With --oedometer: a native snapshot (conf file) every this much strain.
    #[arg(long, default_value_t = 0.01, requires = "oedometer", value_parser = flags::positive)]
    snapshot_strain: f64,
    /// End time of the native run, s (default: the URC's travel for a URC sample, else 0.05 s; with
    /// --oedometer the programme's final strain sets it).
    #[arg(long, conflicts_with = "oedometer", value_parser = flags::positive)]
    tmax: Option<f64>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

/// Writes the case into OUT, records it in OUT/run.json and prints what was written.
pub fn run(args: ExportRockableArgs, clock: &RunClock) -> Result<(), String> {
    let ExportRockableArgs {
        sample,
        config,
        oedometer,
        snapshot_strain,
        tmax,
        out,
    } = args;
    let sample_file = sample;
    let sample = Sample::read(&sample_file)?;
    let r = if oedometer {
        let cfg: oedometer::OedometerConfig = load(config.as_deref()).map_err(|e| e.to_string())?;
        let r = rockable::export::export_oedometer(&sample, &cfg, snapshot_strain, &out)
            .map_err(|e| run_error_on(&config, &sample_file, e));
        let status = r.as_ref().map(|_| None).map_err(String::clone);
        recorded(clock, &out, "export-rockable", &cfg, status)?;
        r
    } else {
        let cfg: urc::UrcConfig = load(config.as_deref()).map_err(|e| e.to_string())?;
        let r = rockable::export::export(&sample, &cfg, tmax, &out)
            .map_err(|e| run_error_on(&config, &sample_file, e));
        let status = r.as_ref().map(|_| None).map_err(String::clone);
        recorded(clock, &out, "export-rockable", &cfg, status)?;
        r
    };
    let r = r?;
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    println!(
        "export-rockable: {} particles ({} driven), {} interfaces, dt {:e} s, tmax {:e} s -> {}",
        r.particles,
        r.driven,
        r.interfaces,
        r.dt_s,
        r.tmax_s,
        out.display()
    );
    Ok(())
}
