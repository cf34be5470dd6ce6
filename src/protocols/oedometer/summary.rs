//! What an oedometer run produced: summary.json and its unload records.

use super::config::OedometerConfig;
use super::cost::RunCost;
use crate::io::OedometerRow;
use serde::{Deserialize, Serialize};

/// Strain span before an unload over which the virgin tangent modulus is fitted (0.25 to 0.30 for an
/// unload at 0.30).
pub const VIRGIN_MODULUS_SPAN: f64 = 0.05;

/// An unload phase: stress and strain at its start and end, and its secant modulus.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct UnloadRecord {
    /// Strain at the reversal.
    pub strain_start: f64,
    /// Stress at the reversal, Pa.
    pub stress_start: f64,
    /// Strain at the end of the unload (None while it lasts).
    pub strain_end: Option<f64>,
    /// Stress at the end, Pa.
    pub stress_end: Option<f64>,
    /// Virgin tangent modulus d stress / d strain just before the reversal, Pa: the least-squares slope of
    /// the rows of the last [`VIRGIN_MODULUS_SPAN`] of strain; None when the loading before it was
    /// shorter than that.
    pub virgin_modulus_pa: Option<f64>,
}

impl UnloadRecord {
    /// The record of an unload starting at (`strain`, `stress`), with the virgin tangent modulus of the
    /// rows written before it: a least-squares slope over the last
    /// [`VIRGIN_MODULUS_SPAN`] of loading. The stress of a row is noisy (contacts open and close under
    /// the plate); a two-row secant over 0.01 of strain was noise.
    pub fn at_reversal(strain: f64, stress: f64, history: &[OedometerRow]) -> Self {
        let loaded: Vec<(f64, f64)> = history
            .iter()
            .rev()
            .take_while(|h| h.strain_axial >= strain - VIRGIN_MODULUS_SPAN)
            .map(|h| (h.strain_axial, h.stress_top_pa))
            .collect();
        let spans = loaded
            .last()
            .is_some_and(|h| h.0 <= strain - 0.9 * VIRGIN_MODULUS_SPAN);
        UnloadRecord {
            strain_start: strain,
            stress_start: stress,
            strain_end: None,
            stress_end: None,
            virgin_modulus_pa: spans
                .then(|| crate::analysis::fit::line(&loaded).map(|f| f.0))
                .flatten(),
        }
    }
}

/// What an oedometer run produced (summary.json).
#[derive(Clone, Debug, Serialize)]
pub struct OedometerSummary {
    /// The resolved config (with the Weibull seed and scatter of the strengths).
    pub config: OedometerConfig,
    /// Tubes.
    pub n_tubes: usize,
    /// Initial height H0, m: where the `seat` phase ended, else the deposit's height.
    pub initial_height_m: f64,
    /// Initial void ratio e0 (at H0), the model's input.
    pub initial_void_ratio: f64,
    /// Tubes per unit volume at H0, n = N / (A H0), per m^3 (the paper's 140,388 for its loose sample).
    pub number_density_per_m3: f64,
    /// Height of the deposit (its highest sector point), m: H0 without a `seat` phase.
    pub deposit_height_m: f64,
    /// Void ratio with the plate at the deposit's height.
    pub deposit_void_ratio: f64,
    /// E0 = V_v^i / V_s^i of the model shell, the basis of the simulated e* and of the model: the void
    /// inside its rounded sectors over the sum of their volumes.
    pub tube_void_ratio: f64,
    /// E0 of the nominal annulus, R_in^2 / (R_out^2 - R_in^2): the paper's basis (its 1.062 for the
    /// 17 mm shell).
    pub tube_void_ratio_nominal: f64,
    /// Final strain.
    pub final_strain: f64,
    /// Largest top stress, Pa.
    pub max_stress_pa: f64,
    /// Final breakage ratio.
    pub final_breakage_ratio: f64,
    /// Slope and intercept of b vs strain in phase II (0.05 <= b <= 0.8), if enough points: the
    /// paper's "approximately constant slope" (2.093), and the onset -intercept/slope.
    pub breakage_slope: Option<(f64, f64)>,
    /// The same points fitted through the origin, b = slope strain: the form of the paper's Eq. 18.
    pub breakage_slope_through_origin: Option<f64>,
    /// Strain at the minimum of e* (the end of rearrangement: where its largest rise on the virgin
    /// loading curve starts, see
    /// [`crate::analysis::void_ratio::modified_void_ratio_extremes`]) and that minimum.
    pub min_modified_void_ratio: (f64, f64),
    /// Strain at the maximum of e* (the paper's maximum of e*: the top of that rise) and that maximum;
    /// null while e* has only fallen.
    pub max_modified_void_ratio: (f64, f64),
    /// Unload phases with their moduli (unload secant vs virgin tangent).
    pub unloads: Vec<UnloadRecord>,
    /// Stress levels reached (grading and orientation files written), Pa.
    pub stress_levels_reached: Vec<f64>,
    /// Stress levels never reached, Pa.
    pub stress_levels_not_reached: Vec<f64>,
    /// Step, s; steps; simulated time, s.
    pub dt_s: f64,
    /// Steps taken in total.
    pub steps: u64,
    /// Simulated time, s.
    pub time_s: f64,
    /// The run's wall time and engine work over its invocations from `cost_from_step` on (`wall_time_s`,
    /// `stage_ms`, `neighbour_rebuilds`, `neighbour_refreshes`, `invocations`, `cost_from_step`): from
    /// step 0, the same counts for a run split anywhere as for the run done in one go.
    #[serde(flatten)]
    pub cost: RunCost,
    /// The whole run's wall time, s: its deposit's, when the deposit was made in OUT/deposit (as its
    /// summary.json records it), plus `wall_time_s`, every invocation of the compression from
    /// `cost_from_step` on.
    pub total_wall_time_s: f64,
    /// Whether the run stopped early on request (`--stop-after-steps`, `--stop-after-minutes`, SIGINT
    /// or SIGTERM), its checkpoint written: the summary is then that of the run so far.
    pub interrupted: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_virgin_modulus_is_the_least_squares_tangent_of_the_last_span() {
        // Rows every 0.001 of strain on stress = 1e6 strain + 1e3 (-1)^k (noise of +-1 kPa): the
        // fitted slope stays near 1 MPa, where a two-row secant would swing by 2e5 Pa.
        let history: Vec<OedometerRow> = (0..=300)
            .map(|k| {
                let x = k as f64 * 0.001;
                let noise = if k % 2 == 0 { 1e3 } else { -1e3 };
                OedometerRow {
                    strain_axial: x,
                    stress_top_pa: 1e6 * x + noise,
                    ..OedometerRow::default()
                }
            })
            .collect();
        let r = UnloadRecord::at_reversal(0.3, 3e5, &history);
        let m = r.virgin_modulus_pa.unwrap();
        assert!((m / 1e6 - 1.0).abs() < 0.01, "{m}");
        // Less than the span loaded: none.
        let short = UnloadRecord::at_reversal(0.03, 3e4, &history[..31]);
        assert_eq!(short.virgin_modulus_pa, None);
    }
}
