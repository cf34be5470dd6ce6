//! Calibration of the link parameters on single-shell tests, the paper's section 3 automated:
//! 1. Weibull fits of the measured URC peak forces F_I (regression and maximum likelihood);
//! 2. f_II* = F_II / (cracks x 4 links x N_axial) from the measured shear failure force;
//! 3. k_I: Brent's method over simulated URCs until the shell stiffness (peak force over displacement at
//!    peak) equals the measured one;
//! 4. alpha = F_I / f_I* from the URC at that k_I, and the f_I* law = the F_I law scaled by 1/alpha;
//! 5. checks: a URC at the mean f_I* must peak at the mean F_I, a shear test must fail near F_II.
//!
//! Outputs in DIR: parameters.toml (a `[links]` section any config can `include`), report.md with the
//! figures in DIR/plots, calibration.json with every number, and each simulation's own directory.

pub mod config;
pub mod measurements;
pub mod report;
pub mod shell_tests;
pub mod strength_fits;
pub mod synthetic;

use crate::config::{ConfigError, read_table, resolve_over};
use crate::model::link_law::scaled_link_stiffness;
use crate::scene::LINKS_PER_INTERFACE;
use clap::Args;
use config::{CalibrationConfig, WeibullMethod};
use measurements::UrcMeasurements;
use serde::Serialize;
use shell_tests::{ShearCheck, StiffnessSearch, TrialLinks, UrcTrial};
use std::path::{Path, PathBuf};
use strength_fits::StrengthFits;

/// `shellcrush calibrate` arguments.
#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// Calibration config (`[measurements]`, `[calibrate]`, the cluster design and test settings).
    pub config: PathBuf,
    /// Output directory.
    #[arg(long, default_value = "out/calibrate")]
    pub out: PathBuf,
}

/// The calibrated parameters at the tube's partition.
#[derive(Clone, Debug, Serialize)]
pub struct Calibrated {
    /// k_I, N/m.
    pub k_normal: f64,
    /// k_II, N/m.
    pub k_tangential: f64,
    /// alpha = F_I / f_I*.
    pub alpha: f64,
    /// Weibull law of f_I* (the chosen fit of F_I, scale divided by alpha).
    pub strength_normal_modulus: f64,
    /// Its scale x0, N.
    pub strength_normal_scale: f64,
    /// Its mean, N.
    pub strength_normal_mean: f64,
    /// f_II*, N.
    pub strength_tangential: f64,
    /// Which fit was used.
    pub weibull_fit: WeibullMethod,
}

/// Everything a calibration found, as written to calibration.json.
#[derive(Clone, Debug, Serialize)]
pub struct Calibration {
    /// The resolved config.
    pub config: CalibrationConfig,
    /// Where the measurements came from.
    pub measurements_file: PathBuf,
    /// Weibull statistics of the measured F_I.
    pub peak_force: StrengthFits,
    /// Mean measured displacement at peak, m.
    pub mean_displacement_m: Option<f64>,
    /// Target shell stiffness, N/m, and how it was obtained.
    pub target_stiffness: (f64, String),
    /// The k_I search.
    pub stiffness_search: StiffnessSearch,
    /// The result.
    pub calibrated: Calibrated,
    /// URC with the calibrated k_I and the mean f_I*.
    pub verification: UrcTrial,
    /// Shear test with the calibrated links.
    pub shear: ShearCheck,
}

/// Reads a calibration config (with includes); the measurement file is resolved against its directory.
pub fn load(path: &Path) -> Result<CalibrationConfig, String> {
    let table = read_table(path).map_err(|ConfigError(e)| e)?;
    let mut cfg: CalibrationConfig = resolve_over(
        CalibrationConfig::defaults_table()?,
        table,
        &path.display().to_string(),
    )
    .map_err(|ConfigError(e)| e)?;
    if cfg.measurements.urc_csv.is_relative() {
        let dir = path.parent().unwrap_or(Path::new(""));
        cfg.measurements.urc_csv = dir.join(&cfg.measurements.urc_csv);
    }
    cfg.validate()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(cfg)
}

/// Runs the whole calibration on `meas` (read from `cfg.measurements.urc_csv`) into `out`.
pub fn calibrate(
    cfg: &CalibrationConfig,
    meas: &UrcMeasurements,
    out: &Path,
) -> Result<Calibration, String> {
    let c = &cfg.calibrate;
    let fits = strength_fits::fit_strengths(
        &meas.peak_force_n,
        c.confidence,
        c.bootstrap_replicates,
        c.seed,
    )
    .map_err(|e| format!("{} (peak_force_n): {e}", cfg.measurements.urc_csv.display()))?;
    let target = match (c.target_stiffness, meas.mean_displacement()) {
        (Some(k), _) => (k, "calibrate.target_stiffness".to_string()),
        (None, Some(d)) => (
            meas.mean_force() / d,
            "mean peak force / mean displacement at peak of the measurements".to_string(),
        ),
        (None, None) => {
            return Err(format!(
                "{}: no column displacement_at_peak_m, so the shell stiffness is unknown: add it or set calibrate.target_stiffness (N/m)",
                cfg.measurements.urc_csv.display()
            ));
        }
    };
    let tube = &cfg.tube;
    let links_per_crack = LINKS_PER_INTERFACE * tube.n_axial;
    let strength_tangential = cfg.measurements.shear_failure_force
        / (cfg.measurements.shear_cracks * links_per_crack) as f64;
    crate::config::positive_in_range(
        "links.strength_normal",
        cfg.links.strength_normal,
        crate::config::ranges::STRENGTH,
        "N",
    )?;
    let start = TrialLinks {
        k_normal: scaled_link_stiffness(
            cfg.links.k_normal,
            cfg.links.reference_n_circ,
            tube.n_circ,
        ),
        strength_normal: crate::model::link_law::scaled_tensile_strength(
            cfg.links.strength_normal,
            cfg.links.reference_n_axial,
            tube.n_axial,
        ),
        strength_tangential,
    };
    crate::config::in_range(
        "links.k_normal",
        cfg.links.k_normal,
        crate::config::ranges::STIFFNESS,
        "N/m",
    )?;
    crate::io::ensure_dir(out).map_err(|e| e.to_string())?;
    let search =
        shell_tests::find_link_stiffness(cfg, start, target.0, &out.join("stiffness-search"))?;
    let best = search.best().clone();
    let alpha = best.alpha;
    let law = match c.weibull_fit {
        WeibullMethod::MaximumLikelihood => fits.maximum_likelihood.law,
        WeibullMethod::Regression => fits.regression.law,
    };
    let f_law = crate::analysis::weibull::WeibullLaw {
        modulus: law.modulus,
        scale: law.scale / alpha,
    };
    let k = best.links.k_normal;
    let mean_links = TrialLinks {
        k_normal: k,
        strength_normal: meas.mean_force() / alpha,
        strength_tangential,
    };
    let verification = shell_tests::run_urc(cfg, mean_links, &out.join("urc-verification"))?;
    let shear = shell_tests::check_shear(cfg, mean_links, &out.join("shear-check"))?;
    let calibrated = Calibrated {
        k_normal: k,
        k_tangential: k * c.tangential_stiffness_ratio,
        alpha,
        strength_normal_modulus: f_law.modulus,
        strength_normal_scale: f_law.scale,
        strength_normal_mean: f_law.mean(),
        strength_tangential,
        weibull_fit: c.weibull_fit,
    };
    Ok(Calibration {
        config: cfg.clone(),
        measurements_file: cfg.measurements.urc_csv.clone(),
        peak_force: fits,
        mean_displacement_m: meas.mean_displacement(),
        target_stiffness: target,
        stiffness_search: search,
        calibrated,
        verification,
        shear,
    })
}
