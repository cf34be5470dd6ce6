//! Synthetic URC results drawn from published statistics, for when the raw measurements are not public
//! (the paper gives only F_I = 122.5 +- 19.4 N and displacement 0.183 +- 0.035 mm over 51 shells).

use crate::analysis::weibull::WeibullLaw;
use clap::Args;
use rand::SeedableRng;
use rand_distr::{Distribution, LogNormal};
use std::fmt::Write;
use std::path::PathBuf;

/// `shellcrush synthetic-shells` arguments (defaults: the paper's statistics).
#[derive(Args, Debug)]
pub struct SyntheticArgs {
    /// Number of shells.
    #[arg(long, default_value_t = 51)]
    pub count: usize,
    /// Mean peak force, N.
    #[arg(long, default_value_t = 122.5)]
    pub mean_force: f64,
    /// Standard deviation of the peak force, N.
    #[arg(long, default_value_t = 19.4)]
    pub sd_force: f64,
    /// Mean displacement at peak, m.
    #[arg(long, default_value_t = 1.83e-4)]
    pub mean_displacement: f64,
    /// Standard deviation of the displacement at peak, m.
    #[arg(long, default_value_t = 0.35e-4)]
    pub sd_displacement: f64,
    /// Seed of the draw.
    #[arg(long, default_value_t = 2019)]
    pub seed: u64,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
}

/// Memory one shell takes while the CSV is made, bytes: its force and its row of text.
const BYTES_PER_SHELL: u64 = 128;

/// The CSV text: a commented header saying what the data are and how to redraw them, then one row per
/// shell. Forces follow the Weibull law of the given mean and standard deviation; displacements an
/// independent log-normal law of theirs (positive, with the given moments).
pub fn synthetic_csv(a: &SyntheticArgs) -> Result<String, String> {
    if a.count < 1 {
        return Err("--count must be >= 1".into());
    }
    crate::memory::fits("--count", a.count as u64, BYTES_PER_SHELL, "shells")?;
    for (name, v, unit) in [
        ("--mean-force", a.mean_force, "N"),
        ("--sd-force", a.sd_force, "N"),
        ("--mean-displacement", a.mean_displacement, "m"),
        ("--sd-displacement", a.sd_displacement, "m"),
    ] {
        crate::config::positive(name, v, unit)?;
    }
    let law = WeibullLaw::from_mean_and_std_dev(a.mean_force, a.sd_force)
        .map_err(|e| format!("--mean-force and --sd-force: {e}"))?;
    let s2 = (1.0 + (a.sd_displacement / a.mean_displacement).powi(2)).ln();
    let disp = LogNormal::new(a.mean_displacement.ln() - s2 / 2.0, s2.sqrt())
        .map_err(|e| e.to_string())?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(a.seed);
    let forces = law.sample(a.count, &mut rng);
    let mut t = String::new();
    let w = &mut t;
    let _ = writeln!(
        w,
        "# SYNTHETIC DATA, NOT MEASUREMENTS: the raw URC results of the paper's 51 shells are not public."
    );
    let _ = writeln!(
        w,
        "# Peak forces drawn from the Weibull law of mean {} N and standard deviation {} N (the paper's: 122.5, 19.4)",
        a.mean_force, a.sd_force
    );
    let _ = writeln!(
        w,
        "# (m = {:.4}, x0 = {:.4} N); displacements at peak from an independent log-normal law of mean {:e} m",
        law.modulus, law.scale, a.mean_displacement
    );
    let _ = writeln!(
        w,
        "# and standard deviation {:e} m. Seed {}. Redraw: shellcrush synthetic-shells --count {} --mean-force {} --sd-force {} --mean-displacement {:e} --sd-displacement {:e} --seed {} --out FILE",
        a.sd_displacement,
        a.seed,
        a.count,
        a.mean_force,
        a.sd_force,
        a.mean_displacement,
        a.sd_displacement,
        a.seed
    );
    let _ = writeln!(w, "shell,peak_force_n,displacement_at_peak_m");
    for (i, f) in forces.iter().enumerate() {
        let _ = writeln!(w, "{},{:.2},{:.4e}", i + 1, f, disp.sample(&mut rng));
    }
    Ok(t)
}
