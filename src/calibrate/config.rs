//! The calibration config: what was measured, the cluster design, and how to search.

use crate::config::{ContactsConfig, EngineConfig, LinkConfig};
use crate::geometry::TubeGeometry;
use crate::protocols::shear::ShearParams;
use crate::protocols::urc::UrcParams;
use crate::scene::StrengthScatter;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// `[measurements]`: the single-shell experiments.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeasurementsConfig {
    /// CSV of URC results, one row per shell (`peak_force_n`, optionally `displacement_at_peak_m`),
    /// relative to the config file.
    pub urc_csv: PathBuf,
    /// Measured in-plane shear failure force F_II, N (paper: 2,000 N).
    pub shear_failure_force: f64,
    /// Cracks the shear failure opens (the in-plane shear test: 2 axial cracks).
    #[serde(default = "two")]
    pub shear_cracks: usize,
}

fn two() -> usize {
    2
}

/// Which Weibull fit of the measured strengths goes into the parameter file.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum WeibullMethod {
    /// Maximum likelihood (efficient, unbiased for large samples).
    MaximumLikelihood,
    /// The paper's least-squares line in ln(ln(1/Ps)) vs ln x (its Figure 6).
    Regression,
}

/// `[calibrate]`: how the calibration is done.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CalibrateParams {
    /// Fit written to the parameter file: "maximum-likelihood" or "regression" (both are reported).
    pub weibull_fit: WeibullMethod,
    /// Level of the confidence intervals.
    pub confidence: f64,
    /// Replicates of the parametric bootstraps (regression intervals, goodness-of-fit p-values).
    pub bootstrap_replicates: usize,
    /// Seed of the bootstraps.
    pub seed: u64,
    /// Shell stiffness to reproduce, N/m; default: mean peak force over mean displacement at peak of the
    /// measurements (the paper adjusts the average response).
    pub target_stiffness: Option<f64>,
    /// Relative tolerance on the simulated shell stiffness.
    pub stiffness_tolerance: f64,
    /// Most URC simulations the stiffness search may run.
    pub max_urc_runs: usize,
    /// k_II / k_I written to the parameter file (the paper: 1).
    pub tangential_stiffness_ratio: f64,
    /// How the oedometer draws f_I* from the calibrated law; only "cluster" (one draw per shell) is
    /// consistent with a law fitted to whole-shell strengths, and only it is accepted.
    pub strength_scatter: StrengthScatter,
}

impl Default for CalibrateParams {
    fn default() -> Self {
        Self {
            weibull_fit: WeibullMethod::MaximumLikelihood,
            confidence: 0.95,
            bootstrap_replicates: 2000,
            seed: 1,
            target_stiffness: None,
            stiffness_tolerance: 0.005,
            max_urc_runs: 12,
            tangential_stiffness_ratio: 1.0,
            strength_scatter: StrengthScatter::Cluster,
        }
    }
}

/// `shellcrush calibrate` config. `[links]` holds the starting point: `k_normal` (at
/// `reference_n_circ`) starts the stiffness search, `strength_normal` is the f_I* of the simulations
/// that measure alpha, `q` is kept; the strengths and stiffnesses found replace the rest.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CalibrationConfig {
    /// The experiments.
    pub measurements: MeasurementsConfig,
    /// The search.
    #[serde(default)]
    pub calibrate: CalibrateParams,
    /// The cluster design (geometry, N_circ, N_axial, r) the parameters are calibrated for.
    #[serde(default)]
    pub tube: TubeGeometry,
    /// Starting link parameters.
    #[serde(default)]
    pub links: LinkConfig,
    /// Contacts (sector-sector and sector-plate).
    #[serde(default)]
    pub contact: ContactsConfig,
    /// Engine settings of the simulations.
    #[serde(default)]
    pub engine: EngineConfig,
    /// The simulated URC (`stop_fragments` 2 ends it at primary breakage, all the calibration needs).
    #[serde(default = "calibration_urc")]
    pub urc: UrcParams,
    /// The simulated shear test that checks f_II*.
    #[serde(default)]
    pub shear: ShearParams,
}

fn calibration_urc() -> UrcParams {
    UrcParams {
        stop_fragments: 2,
        ..UrcParams::default()
    }
}

impl CalibrationConfig {
    /// What every key but `[measurements]` (which has no default) stands for when a file omits it.
    pub fn defaults_table() -> Result<toml::Table, String> {
        let mut t = toml::Table::new();
        let mut put =
            |name: &str, v: Result<toml::Value, toml::ser::Error>| -> Result<(), String> {
                t.insert(
                    name.into(),
                    v.map_err(|e| format!("calibration defaults as TOML: {e}"))?,
                );
                Ok(())
            };
        put(
            "calibrate",
            toml::Value::try_from(CalibrateParams::default()),
        )?;
        put("tube", toml::Value::try_from(TubeGeometry::default()))?;
        put("links", toml::Value::try_from(LinkConfig::default()))?;
        put("contact", toml::Value::try_from(ContactsConfig::default()))?;
        put("engine", toml::Value::try_from(EngineConfig::default()))?;
        put("urc", toml::Value::try_from(calibration_urc()))?;
        put("shear", toml::Value::try_from(ShearParams::default()))?;
        Ok(t)
    }

    /// Checks what serde cannot: positive numbers, a usable tolerance and budget.
    pub fn validate(&self) -> Result<(), String> {
        use crate::config::{positive, positive_in_range, ranges};
        let m = &self.measurements;
        positive_in_range(
            "measurements.shear_failure_force",
            m.shear_failure_force,
            ranges::STRENGTH,
            "N",
        )?;
        if m.shear_cracks == 0 {
            return Err("measurements.shear_cracks must be >= 1".into());
        }
        let c = &self.calibrate;
        if !(c.confidence > 0.0 && c.confidence < 1.0) {
            return Err(format!(
                "calibrate.confidence = {} must be in (0, 1), e.g. 0.95",
                crate::config::shown(c.confidence)
            ));
        }
        if c.bootstrap_replicates < 100 {
            return Err(format!(
                "calibrate.bootstrap_replicates = {} is too few for 2.5 % quantiles: use >= 100 (default 2000)",
                c.bootstrap_replicates
            ));
        }
        if let Some(k) = c.target_stiffness {
            positive_in_range("calibrate.target_stiffness", k, ranges::STIFFNESS, "N/m")?;
        }
        if !(c.stiffness_tolerance > 0.0 && c.stiffness_tolerance < 0.5) {
            return Err(format!(
                "calibrate.stiffness_tolerance = {} must be in (0, 0.5) (relative)",
                crate::config::shown(c.stiffness_tolerance)
            ));
        }
        if c.max_urc_runs < 3 {
            return Err("calibrate.max_urc_runs must be >= 3".into());
        }
        positive(
            "calibrate.tangential_stiffness_ratio",
            c.tangential_stiffness_ratio,
            "k_II/k_I",
        )?;
        if c.strength_scatter != StrengthScatter::Cluster {
            return Err(
                "calibrate.strength_scatter must be \"cluster\": the law fitted to whole-shell strengths holds for one draw per shell; with a draw per interface or link the weakest of them would set each shell's strength, below and narrower than measured".into(),
            );
        }
        if self.urc.stop_fragments == 0 {
            return Err("urc.stop_fragments = 0 runs every URC to max_displacement; the calibration needs only primary breakage: use 2".into());
        }
        // The model and the two tests the calibration simulates, checked as `urc` and `shear` check
        // theirs, before any work.
        let urc = crate::protocols::urc::UrcConfig {
            tube: self.tube.clone(),
            links: self.links.clone(),
            contact: self.contact.clone(),
            engine: self.engine.clone(),
            urc: self.urc.clone(),
        };
        urc.validate()?;
        let shear = crate::protocols::shear::ShearConfig {
            tube: self.tube.clone(),
            links: self.links.clone(),
            contact: self.contact.clone(),
            engine: self.engine.clone(),
            shear: self.shear.clone(),
        };
        shear.validate()
    }
}
