//! The simulated single-shell tests of a calibration: URCs inside the stiffness search, the URC that
//! measures alpha, and the shear test that checks f_II*.

use super::config::CalibrationConfig;
use crate::analysis::roots::{RootError, brent};
use crate::config::LinkConfig;
use crate::protocols::shear::{self, ShearConfig};
use crate::protocols::single_shell::TestSummary;
use crate::protocols::urc::{self, UrcConfig};
use serde::Serialize;
use std::path::Path;

/// Link parameters at the tube's own partition (reference N_circ and N_axial = the tube's).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TrialLinks {
    /// k_I, N/m.
    pub k_normal: f64,
    /// f_I* (the same for every link), N.
    pub strength_normal: f64,
    /// f_II*, N.
    pub strength_tangential: f64,
}

impl TrialLinks {
    /// The `[links]` section of these parameters for `cfg`'s tube.
    pub fn config(&self, cfg: &CalibrationConfig) -> LinkConfig {
        LinkConfig {
            k_normal: self.k_normal,
            k_tangential: self.k_normal * cfg.calibrate.tangential_stiffness_ratio,
            strength_normal: self.strength_normal,
            strength_tangential: Some(self.strength_tangential),
            strength_ratio: None,
            q: cfg.links.q,
            reference_n_circ: cfg.tube.n_circ,
            reference_n_axial: cfg.tube.n_axial,
            weibull_modulus: None,
            seed: None,
            strength_scatter: None,
        }
    }
}

/// One simulated URC, as the report lists it.
#[derive(Clone, Debug, Serialize)]
pub struct UrcTrial {
    /// Links of the run.
    pub links: TrialLinks,
    /// Peak force over displacement at peak, N/m (the measured stiffness's definition).
    pub stiffness_n_per_m: f64,
    /// Peak force, N.
    pub peak_force_n: f64,
    /// Displacement at the peak, m.
    pub displacement_at_peak_m: f64,
    /// Peak over f_I*.
    pub alpha: f64,
    /// Steps taken.
    pub steps: u64,
    /// Wall-clock time of the run, s.
    pub wall_time_s: f64,
    /// Where its urc.csv is.
    pub dir: std::path::PathBuf,
}

/// Runs a URC of `cfg`'s tube with `links`, writing into `dir`.
pub fn run_urc(cfg: &CalibrationConfig, links: TrialLinks, dir: &Path) -> Result<UrcTrial, String> {
    let urc_cfg = UrcConfig {
        tube: cfg.tube.clone(),
        links: links.config(cfg),
        contact: cfg.contact.clone(),
        engine: cfg.engine.clone(),
        urc: cfg.urc.clone(),
    };
    let s = urc::run(&urc_cfg, None, Some(dir), false).map_err(|e| e.to_string())?;
    trial(links, &s, dir)
}

fn trial(links: TrialLinks, s: &TestSummary, dir: &Path) -> Result<UrcTrial, String> {
    if s.broken_interfaces.is_empty() {
        return Err(format!(
            "the URC of {} broke no interface before it stopped ({}): raise urc.max_displacement",
            dir.display(),
            s.stop_reason
        ));
    }
    Ok(UrcTrial {
        links,
        stiffness_n_per_m: s.peak_force_n / s.displacement_at_peak_m,
        peak_force_n: s.peak_force_n,
        displacement_at_peak_m: s.displacement_at_peak_m,
        alpha: s.alpha,
        steps: s.steps,
        wall_time_s: s.wall_time_s,
        dir: dir.to_path_buf(),
    })
}

/// The stiffness search: every URC it ran, in order, and the one it converged on.
#[derive(Clone, Debug, Serialize)]
pub struct StiffnessSearch {
    /// Shell stiffness aimed at, N/m.
    pub target_n_per_m: f64,
    /// Relative tolerance.
    pub tolerance: f64,
    /// Runs in order (bracketing, then Brent).
    pub runs: Vec<UrcTrial>,
    /// Index in `runs` of the solution.
    pub solution: usize,
}

impl StiffnessSearch {
    /// The converged run.
    pub fn best(&self) -> &UrcTrial {
        &self.runs[self.solution]
    }
}

/// Finds k_I such that the simulated shell stiffness equals `target` within `tolerance`: Brent's method
/// on ln(K_sim / K_target) as a function of ln k_I, bracketed first by secant steps from the starting
/// k_I (K is close to proportional to k_I, so one or two steps bracket it); a target the stiffness
/// cannot reach (K levelling off as k_I grows) is an error saying so. Strengths stay at
/// `links`' (the stiffness does not depend on them while the links are linear).
pub fn find_link_stiffness(
    cfg: &CalibrationConfig,
    start: TrialLinks,
    target: f64,
    out: &Path,
) -> Result<StiffnessSearch, String> {
    let tol = cfg.calibrate.stiffness_tolerance;
    let budget = cfg.calibrate.max_urc_runs;
    // Runs with the ln k_I each was asked for: Brent re-evaluates its bracket ends, each one a whole
    // simulation, and ln(exp(x)) need not give x back.
    let mut runs: Vec<(f64, UrcTrial)> = Vec::new();
    let eval = |lnk: f64, runs: &mut Vec<(f64, UrcTrial)>| -> Result<f64, String> {
        if let Some((_, r)) = runs.iter().find(|(x, _)| *x == lnk) {
            return Ok((r.stiffness_n_per_m / target).ln());
        }
        if runs.len() >= budget {
            return Err(format!(
                "the stiffness search used its calibrate.max_urc_runs = {budget} URC runs without converging; raise it or loosen calibrate.stiffness_tolerance"
            ));
        }
        let links = TrialLinks {
            k_normal: lnk.exp(),
            ..start
        };
        let dir = out.join(format!("run-{:02}", runs.len()));
        let r = run_urc(cfg, links, &dir)?;
        let v = (r.stiffness_n_per_m / target).ln();
        runs.push((lnk, r));
        Ok(v)
    };
    let f_tol = (1.0 + tol).ln();
    let (mut a, mut fa) = (start.k_normal.ln(), eval(start.k_normal.ln(), &mut runs)?);
    if fa.abs() > f_tol {
        // Secant steps in (ln k, ln K), 20 % past the estimated root so that it gets bracketed; the
        // first assumes K proportional to k_I. Links in series with the plate contacts make K grow
        // less than k_I, and not at all once the contacts dominate: then the target is out of reach.
        let mut slope = 1.0;
        let mut b = a - 1.2 * fa / slope;
        let mut fb = eval(b, &mut runs)?;
        while fb.abs() > f_tol && fb.signum() == fa.signum() {
            slope = (fb - fa) / (b - a);
            if !(slope > 0.2) {
                return Err(format!(
                    "the simulated shell stiffness hardly follows k_I (d ln K / d ln k_I = {slope:.3} between k_I = {:.3e} and {:.3e} N/m, K = {:.3e} N/m): the target {target:.3e} N/m is out of reach of this cluster and its contacts",
                    a.exp(),
                    b.exp(),
                    (fb.exp()) * target
                ));
            }
            (a, fa) = (b, fb);
            b = a - 1.2 * fa / slope;
            fb = eval(b, &mut runs)?;
        }
        if fb.abs() > f_tol {
            // The root itself is read back from `runs` below (the closest run).
            brent(
                |x: f64| -> Result<f64, BrentError> { eval(x, &mut runs).map_err(BrentError::Run) },
                a,
                b,
                1e-9,
                f_tol,
                budget + 2,
            )
            .map_err(|e| e.to_string())?;
        }
    }
    let runs: Vec<UrcTrial> = runs.into_iter().map(|(_, r)| r).collect();
    let solution = (0..runs.len())
        .min_by(|&i, &j| {
            let d = |k: usize| (runs[k].stiffness_n_per_m / target).ln().abs();
            d(i).total_cmp(&d(j))
        })
        .expect("at least one run");
    let s = StiffnessSearch {
        target_n_per_m: target,
        tolerance: tol,
        runs,
        solution,
    };
    let err = s.best().stiffness_n_per_m / target - 1.0;
    if err.abs() > tol {
        return Err(format!(
            "the stiffness search ended {:.2} % from the target (tolerance {:.2} %)",
            100.0 * err,
            100.0 * tol
        ));
    }
    Ok(s)
}

/// A failed simulation or a failed root search.
#[derive(Debug, thiserror::Error)]
enum BrentError {
    #[error("{0}")]
    Run(String),
    #[error("{0}")]
    Root(#[from] RootError),
}

/// The shear test with the calibrated links, checking that it fails at the measured force.
#[derive(Clone, Debug, Serialize)]
pub struct ShearCheck {
    /// Links of the run (f_I* at the mean calibrated value).
    pub links: TrialLinks,
    /// Simulated failure force, N.
    pub peak_force_n: f64,
    /// Measured failure force, N.
    pub measured_force_n: f64,
    /// Simulated over measured.
    pub ratio: f64,
    /// Angular positions of the interfaces broken at the end, degrees (0 and 180: the shear plane).
    pub broken_at_deg: Vec<f64>,
    /// Steps taken.
    pub steps: u64,
    /// Where its shear.csv is.
    pub dir: std::path::PathBuf,
}

/// Runs the in-plane shear test of `cfg`'s tube with `links`.
pub fn check_shear(
    cfg: &CalibrationConfig,
    links: TrialLinks,
    dir: &Path,
) -> Result<ShearCheck, String> {
    let shear_cfg = ShearConfig {
        tube: cfg.tube.clone(),
        links: links.config(cfg),
        contact: cfg.contact.clone(),
        engine: cfg.engine.clone(),
        shear: cfg.shear.clone(),
    };
    let s = shear::run(&shear_cfg, Some(dir), false).map_err(|e| e.to_string())?;
    let measured = cfg.measurements.shear_failure_force;
    Ok(ShearCheck {
        links,
        peak_force_n: s.peak_force_n,
        measured_force_n: measured,
        ratio: s.peak_force_n / measured,
        broken_at_deg: s.broken_angles_deg(),
        steps: s.steps,
        dir: dir.to_path_buf(),
    })
}
