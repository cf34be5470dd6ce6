//! Command-line interface.

use crate::config::load;
use crate::protocols::single_shell::TestSummary;
use crate::protocols::{shear, urc};
use clap::{Parser, Subcommand};
use std::io::IsTerminal;
use std::path::PathBuf;

/// shellcrush: DEM of brittle hollow tubes crushed in an oedometer.
#[derive(Parser, Debug)]
#[command(version, about)]
pub struct Cli {
    /// Worker threads (0: all cores).
    #[arg(long, global = true, default_value_t = 0)]
    pub threads: usize,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Uniaxial radial compression of one shell between two plates (mode-I calibration).
    Urc {
        /// TOML config; built-in defaults (the paper's reference case) when omitted.
        config: Option<PathBuf>,
        /// Output directory for urc.csv and summary.json.
        #[arg(long, default_value = "out/urc")]
        out: PathBuf,
    },
    /// In-plane shear of one shell in a two-part box (mode-II calibration).
    Shear {
        /// TOML config; built-in defaults when omitted.
        config: Option<PathBuf>,
        /// Output directory for shear.csv and summary.json.
        #[arg(long, default_value = "out/shear")]
        out: PathBuf,
    },
}

/// Runs the CLI; returns the one-line error to print on failure.
pub fn run() -> Result<(), String> {
    let cli = Cli::parse();
    if cli.threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(cli.threads)
            .build_global()
            .map_err(|e| e.to_string())?;
    }
    let progress = std::io::stderr().is_terminal();
    match cli.command {
        Command::Urc { config, out } => {
            let cfg: urc::UrcConfig = load(config.as_deref()).map_err(|e| e.to_string())?;
            let s = urc::run(&cfg, Some(&out), progress).map_err(|e| e.to_string())?;
            print_summary(&s, &out, "f_I*");
        }
        Command::Shear { config, out } => {
            let cfg: shear::ShearConfig = load(config.as_deref()).map_err(|e| e.to_string())?;
            let s = shear::run(&cfg, Some(&out), progress).map_err(|e| e.to_string())?;
            print_summary(&s, &out, "f_II*");
        }
    }
    Ok(())
}

fn print_summary(s: &TestSummary, out: &std::path::Path, strength: &str) {
    println!(
        "{}: peak force {:.2} N at {:.4} mm (alpha = peak/{strength} = {:.3})",
        s.test,
        s.peak_force_n,
        s.displacement_at_peak_m * 1e3,
        s.alpha
    );
    println!(
        "  secant stiffness to 30 % of peak: {:.4e} N/m",
        s.stiffness_n_per_m
    );
    let angles: Vec<String> = s
        .broken_interfaces
        .iter()
        .map(|b| match (b.angle_deg, b.z_m) {
            (Some(a), _) => format!("{a:.0} deg @ {:.4} mm", b.displacement_m * 1e3),
            (None, Some(z)) => format!("z = {:.2} mm @ {:.4} mm", z * 1e3, b.displacement_m * 1e3),
            _ => "?".into(),
        })
        .collect();
    println!(
        "  broken interfaces: {} [{}]",
        s.broken_interfaces.len(),
        angles.join(", ")
    );
    println!(
        "  fragments: {}, stopped: {} at {:.4} mm",
        s.fragments,
        s.stop_reason,
        s.final_displacement_m * 1e3
    );
    println!(
        "  dt {:.3e} s (critical {:.3e} s), {} steps, {:.2} s wall, {:.2} us/step",
        s.dt_s, s.critical_dt_s, s.steps, s.wall_time_s, s.time_per_step_us
    );
    let stages: Vec<String> = s
        .stage_ms
        .iter()
        .map(|(k, v)| format!("{k} {v:.1}"))
        .collect();
    println!(
        "  {} neighbour rebuilds; ms per stage: {}",
        s.neighbour_rebuilds,
        stages.join(", ")
    );
    println!("  outputs: {}", out.display());
}
