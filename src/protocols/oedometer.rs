//! Oedometric compression of a sample: the cell's analytic cylindrical wall (friction `contact.wall.mu`),
//! a fixed bottom plate and a top plate driven down at a controlled velocity, in phases (load, unload,
//! hold at a stress by a servo), with the paper's state variables written at every output step and the
//! grading and orientation distributions at given stress levels. Checkpoints allow an exact resume.
//!
//! Rate control (`oedometer.control`): `constant` moves the plate at `plate_velocity` (the paper's way:
//! 0.05 m/s in its driving-system file, with its inertial number I = strain rate x sqrt(m/sigma) below
//! 1e-3). `inertial` sets the plate speed at every output step to what keeps I at
//! `inertial_target` for the current top stress (smoothed), within [min, max]_plate_velocity; which I is
//! `inertial_number` (the paper's, or the dimensionless strain rate x d x sqrt(rho/sigma)). The allowed
//! speed grows like sqrt(sigma), so a run spends its steps where the stress is low and races where it is
//! high, which saves most of the steps of a constant-rate run at the same quasi-static bound.
//!
//! Servo (`hold` phases): the plate velocity is v_z = -servo_gain (sigma_target - sigma_top), clamped to
//! the velocity bounds; the gain is in (m/s)/Pa. A packing of oedometric modulus E and height H follows
//! with time constant H / (E gain): the default 5e-7 (m/s)/Pa gives ~10 ms for E = 10 MPa, H = 0.07 m,
//! thousands of steps, hence stable.

use super::packing::scene_from_state;
use super::single_shell::RunError;
use crate::analysis::inertial_number::{InertialNumber, TubeScale};
use crate::analysis::orientation::abs_cos_pdf;
use crate::analysis::packing::{TubeLayout, fragment_sizes, intact_tube_axes, measure};
use crate::analysis::prediction::fit_breakage_slope;
use crate::analysis::sieving::{EXPERIMENTAL_SIEVES, grading};
use crate::analysis::void_ratio::modified_void_ratio_extremes;
use crate::config::{
    ContactsConfig, EngineConfig, LinkConfig, Model, PACKING_CUNDALL_DAMPING, non_negative,
    positive,
};
use crate::engine::Engine;
use crate::engine::state::EngineState;
use crate::engine::walls::{AxisDrive, Wall};
use crate::io::sample::CellGeometry;
use crate::io::vtk::VtkSeries;
use crate::io::{CsvSeries, Sample, StatusLine, ensure_dir, write_json_atomic};
use crate::math::DVec3;
use crate::scene::StrengthScatter;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Columns of oedometer.csv.
pub const COLUMNS: [&str; 16] = [
    "time_s",
    "strain_axial",
    "stress_top_pa",
    "stress_bottom_pa",
    "breakage_ratio",
    "void_ratio",
    "modified_void_ratio",
    "broken_interfaces",
    "bonded_fraction",
    "coordination",
    "inertial_number",
    "inertial_number_paper",
    "kinetic_energy_j",
    "plate_velocity_m_s",
    "phase",
    "step",
];

/// One phase of the loading programme.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "action", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Phase {
    /// Move the plate down until a strain or a stress (the first reached).
    Load {
        /// Natural strain ln(H0/H) to reach.
        until_strain: Option<f64>,
        /// Top stress to reach, Pa.
        until_stress: Option<f64>,
    },
    /// Move the plate up until the top stress falls to a value, a fraction of the stress at the start of
    /// the phase, or a strain.
    Unload {
        /// Stress to fall to, Pa.
        until_stress: Option<f64>,
        /// Fraction of the phase's initial stress to fall to.
        until_stress_fraction: Option<f64>,
        /// Strain to fall to.
        until_strain: Option<f64>,
    },
    /// Hold the top stress at `stress` (Pa) for `duration` (s) with the servo.
    Hold {
        /// Target top stress, Pa.
        stress: f64,
        /// Duration, s.
        duration: f64,
    },
}

/// Plate velocity control.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RateControl {
    /// Constant `plate_velocity`.
    Constant,
    /// Keep the inertial number at `inertial_target`.
    Inertial,
}

/// The test (`[oedometer]`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct OedometerParams {
    /// Plate speed of `constant` control, and the start of `inertial` control, m/s (the paper's 0.05).
    pub plate_velocity: f64,
    /// `constant` or `inertial`.
    pub control: RateControl,
    /// Inertial number kept by `inertial` control.
    pub inertial_target: f64,
    /// Which inertial number `inertial_target` is: `dimensionless` (strain rate x d x sqrt(rho / sigma)) or
    /// `paper` (strain rate x sqrt(m / sigma) in SI units, the paper's; 1e-3 of it is about 1.2e-2 of the
    /// dimensionless one, too fast for a quasi-static response: docs/rate-sensitivity-200). The CSV has both.
    pub inertial_number: InertialNumber,
    /// Lower bound of the plate speed, m/s.
    pub min_plate_velocity: f64,
    /// Upper bound of the plate speed, m/s.
    pub max_plate_velocity: f64,
    /// Servo gain of `hold` phases, (m/s)/Pa.
    pub servo_gain: f64,
    /// Time constant of the low-pass filter on the stress the servo reads, s.
    pub servo_filter_time: f64,
    /// The loading programme.
    pub phases: Vec<Phase>,
    /// A phase aiming at a stress fails if the strain passes this first.
    pub max_strain: f64,
    /// Write a row every this many steps.
    pub output_every: u64,
    /// Write a checkpoint every this many steps (0: only at the end).
    pub checkpoint_every: u64,
    /// Top stresses at which the grading and orientation distributions are written, Pa.
    pub stress_levels: Vec<f64>,
    /// Write a ParaView snapshot (DIR/oedometer.pvd, DIR/vtk) every this many steps (0: none).
    pub vtk_every: u64,
}

impl Default for OedometerParams {
    fn default() -> Self {
        Self {
            plate_velocity: 0.05,
            control: RateControl::Constant,
            inertial_target: 1e-3,
            inertial_number: InertialNumber::Dimensionless,
            min_plate_velocity: 1e-3,
            max_plate_velocity: 0.5,
            servo_gain: 5e-7,
            servo_filter_time: 1e-4,
            phases: vec![Phase::Load {
                until_strain: Some(0.7),
                until_stress: None,
            }],
            max_strain: 0.9,
            output_every: 1000,
            checkpoint_every: 500_000,
            stress_levels: vec![0.14e6, 0.42e6, 2.8e6, 6.8e6],
            vtk_every: 0,
        }
    }
}

/// An oedometer run (`shellcrush oedometer`). Defaults are the paper's final parameters (Table 3).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct OedometerConfig {
    /// Links: k_I = k_II = 5.5e6 N/m, f_I* Weibull (m = 7.2, x0 = 190 N, one draw per tube),
    /// f_II* = f_I*/0.34, q = 2.
    pub links: LinkConfig,
    /// Contacts: kn = kt = 5.5e6 N/m, mu_shell = 0.30, mu_wall = 0.15, normal damping 95 % of critical.
    pub contact: ContactsConfig,
    /// Engine: gravity -9.81 m/s^2 along z, Cundall damping 0.3 (the paper's section 2).
    pub engine: EngineConfig,
    /// The test.
    pub oedometer: OedometerParams,
}

impl Default for OedometerConfig {
    fn default() -> Self {
        Self {
            links: LinkConfig {
                strength_normal: 190.0,
                weibull_modulus: Some(7.2),
                strength_ratio: Some(0.34),
                strength_scatter: Some(StrengthScatter::Cluster),
                seed: Some(1),
                ..LinkConfig::default()
            },
            contact: ContactsConfig::packing(0.30, 0.15),
            engine: EngineConfig {
                gravity: [0.0, 0.0, -9.81],
                cundall_damping: PACKING_CUNDALL_DAMPING,
                ..EngineConfig::default()
            },
            oedometer: OedometerParams::default(),
        }
    }
}

/// Protocol state carried by checkpoints.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
struct Progress {
    phase: usize,
    phase_start_stress: f64,
    phase_start_time: f64,
    speed: f64,
    smoothed_stress: f64,
    servo_stress: f64,
    levels_done: Vec<bool>,
    csv_bytes: u64,
    max_stress: f64,
    unload_records: Vec<UnloadRecord>,
    /// Whether the outputs of the checkpoint's step (row, distributions, snapshot) are written: true for
    /// a checkpoint taken after them, false for the final one, taken when the last phase ended before
    /// them (a run extended by appended phases writes them then, as the longer run does).
    observed: bool,
}

/// Whether a run of `cfg` may continue one written with `old`: the same config, or the same with phases
/// appended to `[oedometer] phases` (to take a finished run further without redoing it).
fn extends(cfg: &OedometerConfig, old: &OedometerConfig) -> bool {
    let n = old.oedometer.phases.len();
    if cfg.oedometer.phases.len() < n || cfg.oedometer.phases[..n] != old.oedometer.phases[..] {
        return false;
    }
    let mut prefix = cfg.clone();
    prefix.oedometer.phases.truncate(n);
    prefix == *old
}

/// Checkpoint file: config, protocol state and engine state.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
struct Checkpoint {
    format: String,
    version: u32,
    config: OedometerConfig,
    n_tubes: usize,
    /// [`Sample::fingerprint`] of the sample the run started from.
    sample_fingerprint: String,
    progress: Progress,
    state: EngineState,
}

impl Checkpoint {
    /// Checks the checkpoint against the run that resumes it (its config, sample and CSV); the error
    /// names the first bad record.
    fn check(&self, cfg: &OedometerConfig, sample: &Sample, csv: &Path) -> Result<(), String> {
        if !extends(cfg, &self.config) {
            return Err("the config differs from the one the checkpoint was written with; resume with the same config (or the same with phases appended)".into());
        }
        if self.n_tubes != sample.n_tubes {
            return Err(format!(
                "written for {} tubes, the sample has {}",
                self.n_tubes, sample.n_tubes
            ));
        }
        if self.sample_fingerprint != sample.fingerprint() {
            return Err("written for another sample (its fingerprint differs): resume with the --sample the run started from".into());
        }
        let p = &self.progress;
        let o = &self.config.oedometer;
        if p.phase > o.phases.len() {
            return Err(format!(
                "progress.phase = {} is beyond the {} phases of its programme",
                p.phase,
                o.phases.len()
            ));
        }
        if p.levels_done.len() != o.stress_levels.len() {
            return Err(format!(
                "progress.levels_done has {} entries for {} stress_levels",
                p.levels_done.len(),
                o.stress_levels.len()
            ));
        }
        let csv_len = std::fs::metadata(csv)
            .map_err(|e| format!("cannot read {}: {e}", csv.display()))?
            .len();
        if p.csv_bytes > csv_len {
            return Err(format!(
                "progress.csv_bytes = {} but {} holds {csv_len} bytes: the CSV was cut or replaced",
                p.csv_bytes,
                csv.display()
            ));
        }
        let numbers = [
            p.phase_start_stress,
            p.phase_start_time,
            p.speed,
            p.smoothed_stress,
            p.servo_stress,
            p.max_stress,
        ];
        if numbers.iter().any(|x| !x.is_finite()) || !(p.speed > 0.0) {
            return Err(
                "progress: a stress, time or speed is not finite (or the speed not > 0)".into(),
            );
        }
        self.state.check().map_err(|e| format!("state: {e}"))
    }
}

const CHECKPOINT_FORMAT: &str = "shellcrush-oedometer-checkpoint";
/// Version 2: the engine state carries its neighbour list, the progress `observed`.
const CHECKPOINT_VERSION: u32 = 2;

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
    /// Virgin tangent modulus just before the reversal (over the last 0.01 of strain), Pa; None when
    /// the loading before it was shorter than that.
    pub virgin_modulus_pa: Option<f64>,
}

/// What an oedometer run produced (summary.json).
#[derive(Clone, Debug, Serialize)]
pub struct OedometerSummary {
    /// The resolved config (with the Weibull seed and scatter of the strengths).
    pub config: OedometerConfig,
    /// Tubes.
    pub n_tubes: usize,
    /// Initial height, m.
    pub initial_height_m: f64,
    /// Initial void ratio e0 and E0 of the model.
    pub initial_void_ratio: f64,
    /// E0 = V_v^i / V_s^i.
    pub tube_void_ratio: f64,
    /// Final strain.
    pub final_strain: f64,
    /// Largest top stress, Pa.
    pub max_stress_pa: f64,
    /// Final breakage ratio.
    pub final_breakage_ratio: f64,
    /// Slope and intercept of b vs strain in phase II (0.05 <= b <= 0.8), if enough points.
    pub breakage_slope: Option<(f64, f64)>,
    /// Strain at the minimum of e* (the end of rearrangement) and that minimum.
    pub min_modified_void_ratio: (f64, f64),
    /// Strain at the maximum of e* after its minimum (the paper's maximum of e*) and that maximum; null
    /// while e* has not risen after its minimum.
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
    /// Wall time of this invocation, s.
    pub wall_time_s: f64,
    /// Milliseconds per engine stage.
    pub stage_ms: std::collections::BTreeMap<String, f64>,
    /// Full neighbour-list rebuilds.
    pub neighbour_rebuilds: u64,
    /// Refreshes of the neighbour lists of the bodies that moved (the others' lists kept).
    #[serde(default)]
    pub neighbour_refreshes: u64,
    /// Whether the run stopped early on request (`--stop-after-steps`).
    pub interrupted: bool,
}

/// Options of one invocation.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Continue from DIR/checkpoint.json.
    pub resume: bool,
    /// Stop (after writing a checkpoint) once this many steps have been taken in total, as if killed.
    pub stop_after_steps: Option<u64>,
    /// Show a progress bar.
    pub progress: bool,
}

fn level_name(stress: f64) -> String {
    format!("{}MPa", stress / 1e6)
}

impl OedometerConfig {
    fn model<'a>(&'a self, sample: &'a Sample) -> Model<'a> {
        Model {
            tube: &sample.tube,
            links: &self.links,
            contact: &self.contact,
            engine: &self.engine,
        }
    }

    /// Checks every value before any work: the laws and strengths (for the sample's tube, or without a
    /// sample for the deposit's default one) and the programme; with the sample's e0, also that every
    /// strain is one the sample allows.
    pub fn validate(&self, e0: Option<f64>) -> Result<(), String> {
        if e0.is_none() {
            let tube = crate::protocols::deposit::oedometer_shell();
            Model {
                tube: &tube,
                links: &self.links,
                contact: &self.contact,
                engine: &self.engine,
            }
            .validate()?;
        }
        let o = &self.oedometer;
        positive("oedometer.plate_velocity", o.plate_velocity, "m/s")?;
        positive("oedometer.inertial_target", o.inertial_target, "-")?;
        positive("oedometer.min_plate_velocity", o.min_plate_velocity, "m/s")?;
        positive("oedometer.max_plate_velocity", o.max_plate_velocity, "m/s")?;
        if o.min_plate_velocity > o.max_plate_velocity {
            return Err("oedometer.min_plate_velocity must not exceed max_plate_velocity".into());
        }
        positive("oedometer.servo_gain", o.servo_gain, "(m/s)/Pa")?;
        positive("oedometer.servo_filter_time", o.servo_filter_time, "s")?;
        if o.output_every == 0 {
            return Err("oedometer.output_every must be >= 1".into());
        }
        if o.phases.is_empty() {
            return Err("oedometer.phases is empty: give at least one phase".into());
        }
        if let Phase::Unload { .. } = o.phases[0] {
            return Err(
                "oedometer.phases[0] is an unload: nothing is loaded yet; start with a load".into(),
            );
        }
        let limit = e0.map_or(f64::INFINITY, |e0| (1.0 + e0).ln());
        let within = |name: String, s: f64| -> Result<(), String> {
            if !(s.is_finite() && s > 0.0) {
                return Err(format!("{name} = {s} must be a positive strain"));
            }
            if s >= limit {
                return Err(format!(
                    "{name} = {s} is beyond what the sample allows: strain ln(1 + e0) = {limit:.3} leaves no void (e0 = {:.3})",
                    e0.unwrap_or(f64::NAN)
                ));
            }
            Ok(())
        };
        within("oedometer.max_strain".into(), o.max_strain)?;
        for &s in &o.stress_levels {
            positive("oedometer.stress_levels", s, "Pa")?;
        }
        for (k, p) in o.phases.iter().enumerate() {
            let name = |key: &str| format!("oedometer.phases[{k}].{key}");
            match p {
                Phase::Load {
                    until_strain,
                    until_stress,
                } => {
                    if until_strain.is_none() && until_stress.is_none() {
                        return Err(format!(
                            "oedometer.phases[{k}]: a load needs until_strain or until_stress"
                        ));
                    }
                    if let Some(s) = until_strain {
                        within(name("until_strain"), *s)?;
                    }
                    if let Some(s) = until_stress {
                        positive(&name("until_stress"), *s, "Pa")?;
                    }
                }
                Phase::Unload {
                    until_stress,
                    until_stress_fraction,
                    until_strain,
                } => {
                    let given = [
                        until_stress.is_some(),
                        until_stress_fraction.is_some(),
                        until_strain.is_some(),
                    ];
                    if given.iter().filter(|&&g| g).count() != 1 {
                        return Err(format!(
                            "oedometer.phases[{k}]: an unload needs exactly one of until_stress, until_stress_fraction, until_strain"
                        ));
                    }
                    if let Some(s) = until_stress {
                        non_negative(&name("until_stress"), *s, "Pa")?;
                    }
                    if let Some(f) = until_stress_fraction
                        && !(0.0..1.0).contains(f)
                    {
                        return Err(format!(
                            "{} = {f} must be in [0, 1)",
                            name("until_stress_fraction")
                        ));
                    }
                    if let Some(s) = until_strain {
                        non_negative(&name("until_strain"), *s, "-")?;
                    }
                }
                Phase::Hold { stress, duration } => {
                    positive(&name("stress"), *stress, "Pa")?;
                    positive(&name("duration"), *duration, "s")?;
                }
            }
        }
        Ok(())
    }
}

/// Index of the bottom plate among the engine's walls in [`build_cell`].
pub const BOTTOM: usize = 0;
/// Index of the cylindrical cell wall.
pub const CELL_WALL: usize = 1;
/// Index of the top plate.
pub const TOP: usize = 2;

/// A sample in the oedometer cell, ready to be compressed.
pub struct CellSetup {
    /// The engine: the sample's tubes with the config's laws and the sample's state at t = 0, walls
    /// [`BOTTOM`], [`CELL_WALL`] and [`TOP`] (at rest, at the top of the sample).
    pub engine: Engine,
    /// Body-to-tube map and volumes.
    pub layout: TubeLayout,
    /// Cross-section of the cell, m^2.
    pub area: f64,
    /// Initial height H0, m.
    pub h0: f64,
    /// Initial void ratio e0.
    pub e0: f64,
    /// Mass, diameter and density of one tube, for the inertial number.
    pub tube_scale: TubeScale,
}

/// Puts `sample` in the oedometer cell with the laws of `cfg` and checks the test against it.
pub fn build_cell(cfg: &OedometerConfig, sample: &Sample) -> Result<CellSetup, RunError> {
    let model = cfg.model(sample);
    let params = model.engine_params().map_err(RunError::Config)?;
    let mut strengths = model.strength_model().map_err(RunError::Config)?;
    let cell = sample.cell().map_err(RunError::Config)?;
    let packing = scene_from_state(&sample.tube, sample.n_tubes, &sample.state, &mut strengths)?;
    let layout: TubeLayout = packing.layout;
    let mut scene = packing.scene;
    sample.apply_sector_mass(&mut scene);
    let tube_scale = TubeScale {
        mass: scene.bodies[..layout.sectors_per_tube()]
            .iter()
            .map(|b| b.mass)
            .sum(),
        diameter: sample.tube.outer_diameter,
        density: sample.tube.density,
    };
    let area = std::f64::consts::PI * cell.radius.powi(2);
    let h0 = cell.top - cell.bottom;
    let solid = layout.solid_per_tube * layout.n_tubes as f64;
    let e0 = cell.volume_to(cell.top) / solid - 1.0;
    cfg.validate(Some(e0)).map_err(RunError::Config)?;
    scene
        .walls
        .push(Wall::plane("bottom", DVec3::Z * cell.bottom, DVec3::Z));
    scene.walls.push(Wall::cylinder_inside(
        "cell",
        DVec3::ZERO,
        DVec3::Z,
        cell.radius,
    ));
    scene
        .walls
        .push(Wall::plane("top", DVec3::Z * cell.top, -DVec3::Z));
    let mut engine = Engine::new(scene, params)?;
    // The sample's own state (contact and link springs, velocities, resultants): the packing starts in
    // the equilibrium the deposit left it in. The test's clock and step count start at zero.
    let start = EngineState {
        time: 0.0,
        steps: 0,
        ..sample.state.clone()
    };
    engine.restore(&start)?;
    Ok(CellSetup {
        engine,
        layout,
        area,
        h0,
        e0,
        tube_scale,
    })
}

/// Runs an oedometer test on `sample`, writing into `out`.
pub fn run(
    cfg: &OedometerConfig,
    sample: &Sample,
    out: &Path,
    opts: &RunOptions,
) -> Result<OedometerSummary, RunError> {
    let CellSetup {
        mut engine,
        layout,
        area,
        h0,
        e0,
        tube_scale,
    } = build_cell(cfg, sample)?;
    let cell = sample.cell().map_err(RunError::Config)?;
    let o = &cfg.oedometer;
    ensure_dir(out)?;
    let checkpoint_path = out.join("checkpoint.json");
    let csv_path = out.join("oedometer.csv");
    let (mut progress, mut csv) = if opts.resume {
        let cp = read_checkpoint(&checkpoint_path)?;
        let bad = |e: String| RunError::Config(format!("{}: {e}", checkpoint_path.display()));
        cp.check(cfg, sample, &csv_path).map_err(bad)?;
        // A finished run (phase past the last one) resumes to nothing: its summary and figures are
        // written again from the final checkpoint, so that a run killed between that checkpoint and
        // its summary is completed. Appended phases continue it.
        if cp.progress.phase < o.phases.len()
            && cp.progress.phase == cp.config.oedometer.phases.len()
            && matches!(o.phases[cp.progress.phase], Phase::Unload { .. })
        {
            return Err(RunError::Config(format!(
                "oedometer.phases[{}]: a finished run cannot be extended by an unload (its reversal was not recorded); append a load or hold phase first",
                cp.progress.phase
            )));
        }
        engine.restore(&cp.state).map_err(|e| bad(e.to_string()))?;
        let csv = CsvSeries::resume(&csv_path, cp.progress.csv_bytes, &COLUMNS)?;
        (cp.progress, csv)
    } else {
        let progress = Progress {
            phase: 0,
            phase_start_stress: 0.0,
            phase_start_time: 0.0,
            speed: o
                .plate_velocity
                .clamp(o.min_plate_velocity, o.max_plate_velocity),
            smoothed_stress: 0.0,
            servo_stress: 0.0,
            levels_done: vec![false; o.stress_levels.len()],
            csv_bytes: 0,
            max_stress: 0.0,
            unload_records: Vec::new(),
            observed: false,
        };
        write_strengths(&engine, &layout, out)?;
        (progress, CsvSeries::create(&csv_path, &COLUMNS)?)
    };
    let started = Instant::now();
    let first_step = engine.counters().steps;
    let mut status = StatusLine::new(
        opts.progress,
        Some(1000),
        "oedometer [{bar:40}] {msg} eta {eta}",
        "oedometer: ",
    );
    let target_strain = o
        .phases
        .iter()
        .filter_map(|p| match p {
            Phase::Load { until_strain, .. } => *until_strain,
            _ => None,
        })
        .fold(0.0, f64::max)
        .max(1e-9);
    // (strain, stress, b, e*) of the rows written, for the virgin modulus before an unload.
    let mut history: Vec<(f64, f64, f64, f64)> = if opts.resume {
        read_series(&csv_path)?
    } else {
        Vec::new()
    };
    // A resumed run has already written the outputs of its first step, unless its checkpoint says not.
    let resumed_at = (opts.resume && progress.observed).then(|| engine.counters().steps);
    let mut vtk = if o.vtk_every > 0 {
        let mut v = VtkSeries::new(out, "oedometer", opts.resume)?;
        // Snapshots written after the checkpoint are written again by the resumed run.
        v.truncate_after(engine.time());
        Some(v)
    } else {
        None
    };
    let mut interrupted = false;
    let fingerprint = sample.fingerprint();
    // A checkpoint is an observation: the engine goes on as if none had been written.
    let checkpoint = |engine: &Engine,
                      progress: &mut Progress,
                      csv: &CsvSeries,
                      observed: bool|
     -> Result<(), RunError> {
        progress.csv_bytes = csv.bytes()?;
        progress.observed = observed;
        let cp = Checkpoint {
            format: CHECKPOINT_FORMAT.into(),
            version: CHECKPOINT_VERSION,
            config: cfg.clone(),
            n_tubes: sample.n_tubes,
            sample_fingerprint: fingerprint.clone(),
            progress: progress.clone(),
            state: engine.state(),
        };
        write_json_atomic(&checkpoint_path, &cp)?;
        Ok(())
    };
    while progress.phase < o.phases.len() {
        let height = engine.walls()[TOP].position.z - cell.bottom;
        let strain = (h0 / height).ln();
        let stress_top = engine.walls()[TOP].force.z / area;
        let stress_bottom = -engine.walls()[BOTTOM].force.z / area;
        progress.max_stress = progress.max_stress.max(stress_top);
        let step = engine.counters().steps;
        // Phase logic: decide the plate velocity, or move to the next phase.
        let phase = &o.phases[progress.phase];
        let done = match phase {
            Phase::Load {
                until_strain,
                until_stress,
            } => {
                if until_stress.is_some_and(|s| stress_top >= s)
                    || until_strain.is_some_and(|s| strain >= s)
                {
                    true
                } else if strain >= o.max_strain {
                    return Err(RunError::Config(format!(
                        "oedometer.phases[{}].until_stress = {:e} Pa was not reached by oedometer.max_strain = {} (top stress {stress_top:.3e} Pa); outputs so far are in {}",
                        progress.phase,
                        until_stress.unwrap_or(f64::NAN),
                        o.max_strain,
                        out.display()
                    )));
                } else {
                    false
                }
            }
            Phase::Unload {
                until_stress,
                until_stress_fraction,
                until_strain,
            } => {
                let floor =
                    until_stress.or(until_stress_fraction.map(|f| f * progress.phase_start_stress));
                if floor.is_some_and(|s| stress_top <= s)
                    || until_strain.is_some_and(|s| strain <= s)
                {
                    if let Some(r) = progress.unload_records.last_mut() {
                        r.strain_end = Some(strain);
                        r.stress_end = Some(stress_top);
                    }
                    true
                } else if strain <= 0.0 {
                    return Err(RunError::Config(format!(
                        "oedometer.phases[{}]: the plate left the sample before the unload target was reached",
                        progress.phase
                    )));
                } else {
                    false
                }
            }
            Phase::Hold { duration, .. } => engine.time() - progress.phase_start_time >= *duration,
        };
        if done {
            progress.phase += 1;
            // Set even after the last phase: a run extended by appended phases starts from here.
            progress.phase_start_stress = stress_top;
            progress.phase_start_time = engine.time();
            progress.servo_stress = stress_top;
            if progress.phase == o.phases.len() {
                break;
            }
            if let Phase::Unload { .. } = o.phases[progress.phase] {
                let virgin = history
                    .iter()
                    .rev()
                    .find(|h| h.0 <= strain - 0.01)
                    .map(|h| (stress_top - h.1) / (strain - h.0));
                progress.unload_records.push(UnloadRecord {
                    strain_start: strain,
                    stress_start: stress_top,
                    strain_end: None,
                    stress_end: None,
                    virgin_modulus_pa: virgin,
                });
            }
            continue;
        }
        let vz = match &o.phases[progress.phase] {
            Phase::Load { .. } => -progress.speed,
            Phase::Unload { .. } => progress.speed,
            Phase::Hold { stress, .. } => {
                // The plate force answers its own velocity at once through the contacts' viscous
                // term; reading it raw makes a stiff servo flip sign every step. A low-pass filter
                // keeps the loop stable.
                let a = (engine.dt() / o.servo_filter_time).min(1.0);
                progress.servo_stress += a * (stress_top - progress.servo_stress);
                (-o.servo_gain * (stress - progress.servo_stress))
                    .clamp(-o.max_plate_velocity, o.max_plate_velocity)
            }
        };
        engine.wall_mut(TOP).drive = [
            AxisDrive::Velocity(0.0),
            AxisDrive::Velocity(0.0),
            AxisDrive::Velocity(vz),
        ];
        if resumed_at == Some(step) {
            engine.step();
            continue;
        }
        if step % o.output_every == 0 {
            check_stable(&engine, &cell, sample.tube.outer_diameter).map_err(|e| {
                RunError::Runtime(format!(
                    "step {step}: {e}: the run is unstable (is engine.dt too large?); its rows so far and its last checkpoint are kept in {}",
                    out.display()
                ))
            })?;
            let state = measure(
                &engine,
                &layout,
                cell.volume_to(engine.walls()[TOP].position.z),
            );
            let sigma = stress_top.max(0.0);
            let strain_rate = vz / height;
            let inertial = InertialNumber::Dimensionless.value(strain_rate, sigma, &tube_scale);
            let inertial_paper = InertialNumber::Paper.value(strain_rate, sigma, &tube_scale);
            progress.smoothed_stress = if step == 0 {
                sigma
            } else {
                0.8 * progress.smoothed_stress + 0.2 * sigma
            };
            csv.row(&[
                engine.time(),
                strain,
                stress_top,
                stress_bottom,
                state.breakage_ratio,
                state.void_ratio,
                state.modified_void_ratio,
                state.broken_interfaces as f64,
                state.bonded_fraction,
                state.coordination,
                inertial,
                inertial_paper,
                engine.kinetic_energy(),
                vz,
                progress.phase as f64,
                step as f64,
            ])?;
            history.push((
                strain,
                stress_top,
                state.breakage_ratio,
                state.modified_void_ratio,
            ));
            if o.control == RateControl::Inertial {
                // Speed that gives I = target at the smoothed stress; at most 5 % change per output step.
                let want = o.inertial_number.plate_speed(
                    o.inertial_target,
                    progress.smoothed_stress,
                    height,
                    &tube_scale,
                );
                let limited = want.clamp(progress.speed * 0.95, progress.speed * 1.05);
                progress.speed = limited.clamp(o.min_plate_velocity, o.max_plate_velocity);
            }
            for (k, &level) in o.stress_levels.iter().enumerate() {
                if !progress.levels_done[k] && stress_top >= level {
                    progress.levels_done[k] = true;
                    write_distributions(&engine, &layout, out, level)?;
                }
            }
            let line = format!(
                "strain {strain:.4}/{target_strain}, stress {:.3e} Pa, b {:.3}, step {step}, {:.0} steps/s",
                stress_top,
                state.breakage_ratio,
                (step - first_step) as f64 / started.elapsed().as_secs_f64().max(1e-9)
            );
            status.update(
                line,
                Some(((strain / target_strain).clamp(0.0, 1.0) * 1000.0) as u64),
            );
        }
        if let Some(v) = &mut vtk
            && step % o.vtk_every == 0
        {
            v.snapshot(&engine)?;
        }
        let regular = o.checkpoint_every > 0 && step > 0 && step % o.checkpoint_every == 0;
        if regular {
            checkpoint(&engine, &mut progress, &csv, true)?;
        }
        if opts.stop_after_steps.is_some_and(|n| step >= n) {
            if !regular {
                checkpoint(&engine, &mut progress, &csv, true)?;
            }
            interrupted = true;
            break;
        }
        engine.step();
    }
    status.finish();
    if !interrupted {
        checkpoint(&engine, &mut progress, &csv, false)?;
    }
    let rows = read_series(&csv_path)?;
    let strains: Vec<f64> = rows.iter().map(|r| r.0).collect();
    let bs: Vec<f64> = rows.iter().map(|r| r.2).collect();
    let curve: Vec<(f64, f64)> = rows.iter().map(|r| (r.0, r.3)).collect();
    let (min_estar, max_estar) = modified_void_ratio_extremes(&curve);
    let final_height = engine.walls()[TOP].position.z - cell.bottom;
    let final_state = measure(
        &engine,
        &layout,
        cell.volume_to(engine.walls()[TOP].position.z),
    );
    let summary = OedometerSummary {
        config: cfg.clone(),
        n_tubes: sample.n_tubes,
        initial_height_m: h0,
        initial_void_ratio: e0,
        tube_void_ratio: layout.tube_void_ratio(),
        final_strain: (h0 / final_height).ln(),
        max_stress_pa: progress.max_stress,
        final_breakage_ratio: final_state.breakage_ratio,
        breakage_slope: fit_breakage_slope(&strains, &bs, 0.05, 0.8),
        min_modified_void_ratio: min_estar,
        max_modified_void_ratio: max_estar,
        unloads: progress.unload_records.clone(),
        stress_levels_reached: o
            .stress_levels
            .iter()
            .zip(&progress.levels_done)
            .filter(|x| *x.1)
            .map(|x| *x.0)
            .collect(),
        stress_levels_not_reached: o
            .stress_levels
            .iter()
            .zip(&progress.levels_done)
            .filter(|x| !*x.1)
            .map(|x| *x.0)
            .collect(),
        dt_s: engine.dt(),
        steps: engine.counters().steps,
        time_s: engine.time(),
        wall_time_s: started.elapsed().as_secs_f64(),
        stage_ms: engine.counters().stage_ms(),
        neighbour_rebuilds: engine.counters().rebuilds,
        neighbour_refreshes: engine.counters().partial_rebuilds,
        interrupted,
    };
    write_json_atomic(&out.join("summary.json"), &summary)?;
    Ok(summary)
}

/// The guard of every output row: the state is finite and every sector within a tube's size of the
/// cell (walls and plates), which a blow-up breaks first.
fn check_stable(engine: &Engine, cell: &CellGeometry, margin: f64) -> Result<(), String> {
    let ke = engine.kinetic_energy();
    if !ke.is_finite() {
        return Err(format!("kinetic energy {ke} J"));
    }
    let top = engine.walls()[TOP].position.z;
    let b = engine.bodies();
    let outside = |p: DVec3| {
        !(p.is_finite()
            && p.truncate().length() < cell.radius + margin
            && p.z > cell.bottom - margin
            && p.z < top + margin)
    };
    match (0..b.len()).find(|&i| outside(b.position[i])) {
        Some(i) => Err(format!(
            "sector {i} at {:?} m is outside the cell",
            b.position[i].to_array()
        )),
        None => Ok(()),
    }
}

fn read_checkpoint(path: &Path) -> Result<Checkpoint, RunError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| RunError::Config(format!("cannot read checkpoint {}: {e}", path.display())))?;
    let cp: Checkpoint = serde_json::from_str(&text)
        .map_err(|e| RunError::Config(format!("checkpoint {}: {e}", path.display())))?;
    if cp.format != CHECKPOINT_FORMAT || cp.version != CHECKPOINT_VERSION {
        return Err(RunError::Config(format!(
            "checkpoint {}: format {} version {} is not this program's ({CHECKPOINT_FORMAT} {CHECKPOINT_VERSION})",
            path.display(),
            cp.format,
            cp.version
        )));
    }
    Ok(cp)
}

/// (strain, stress_top, b, e*) of every row of an oedometer.csv.
pub fn read_series(path: &Path) -> Result<Vec<(f64, f64, f64, f64)>, RunError> {
    let bad = |e: String| RunError::Config(format!("{}: {e}", path.display()));
    let mut reader = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let headers = reader.headers().map_err(|e| bad(e.to_string()))?.clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| bad(format!("no column {name}")))
    };
    let (cs, cst, cb, ce) = (
        col("strain_axial")?,
        col("stress_top_pa")?,
        col("breakage_ratio")?,
        col("modified_void_ratio")?,
    );
    let mut rows = Vec::new();
    for (k, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let num = |c: usize| -> Result<f64, RunError> {
            rec.get(c)
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| bad(format!("row {}: column {c} is not a number", k + 2)))
        };
        rows.push((num(cs)?, num(cst)?, num(cb)?, num(ce)?));
    }
    Ok(rows)
}

/// link_strengths.csv: the thresholds drawn for every link (tube, interface, f_I*, f_II*).
fn write_strengths(engine: &Engine, layout: &TubeLayout, out: &Path) -> Result<(), RunError> {
    let mut csv = CsvSeries::create(
        &out.join("link_strengths.csv"),
        &[
            "tube",
            "interface",
            "strength_normal_n",
            "strength_tangential_n",
        ],
    )?;
    let n = layout.sectors_per_tube() as u32;
    for l in engine.links() {
        csv.row(&[
            (l.a / n) as f64,
            l.interface as f64,
            l.strength.normal,
            l.strength.tangential,
        ])?;
    }
    Ok(())
}

fn write_distributions(
    engine: &Engine,
    layout: &TubeLayout,
    out: &Path,
    level: f64,
) -> Result<(), RunError> {
    let name = level_name(level);
    let gsd = grading(&fragment_sizes(engine, layout), &EXPERIMENTAL_SIEVES);
    let mut csv = CsvSeries::create(
        &out.join(format!("gsd_{name}.csv")),
        &[
            "sieve_m",
            "passing_min",
            "passing_max",
            "experimental_sieve",
        ],
    )?;
    for p in gsd {
        csv.row(&[
            p.sieve_m,
            p.passing_min,
            p.passing_max,
            p.experimental as u8 as f64,
        ])?;
    }
    let axes = intact_tube_axes(engine, layout);
    let mut csv = CsvSeries::create(
        &out.join(format!("orientation_{name}.csv")),
        &["abs_cos_alpha", "density", "intact_tubes"],
    )?;
    for (c, p) in abs_cos_pdf(&axes, DVec3::Z, 10) {
        csv.row(&[c, p, axes.len() as f64])?;
    }
    Ok(())
}
