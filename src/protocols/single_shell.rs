//! Shared runner of the single-shell tests (URC and in-plane shear): one tube between walls, one side
//! driven at constant velocity, a load-displacement series, the primary-breakage peak and the fragments.

use crate::config::Model;
use crate::engine::EngineParams;
use crate::engine::{Engine, EngineState};
use crate::io::{
    Cadence, CsvSeries, Periodic, Recorder, Row, SingleShellRow, Snapshots, StatusLine, ensure_dir,
    write_json_atomic,
};
use crate::math::{DQuat, DVec3};
use crate::model::walls::Wall;
use crate::protocols::RunError;
use crate::scene::{InterfaceKind, Scene};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// How a test measures its load: the displacement of the driven side and the forces on both sides.
pub trait LoadFrame {
    /// Imposed displacement since the start, m.
    fn displacement(&self, engine: &Engine) -> f64;
    /// Force on the driven side and on the fixed side, N, positive when the shell resists the loading.
    fn forces(&self, engine: &Engine) -> (f64, f64);
}

/// Stopping and output settings of a single-shell test (the keys of `[shear]`; `[urc]` names the
/// velocity `plate_velocity`). A key a section lacks is the shear test's default, the one section
/// read as this type.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct TestControl {
    /// Driving velocity, m/s.
    pub velocity: f64,
    /// Stop at this imposed displacement, m.
    pub max_displacement: f64,
    /// Stop once the shell is in this many fragments (0: never).
    pub stop_fragments: usize,
    /// After primary breakage, stop when the force stays below this fraction of the peak...
    pub collapse_force_fraction: f64,
    /// ...over this much further displacement, m.
    pub collapse_window: f64,
    /// Write a series row every this many steps (rows are also written when an interface breaks).
    pub output_every: usize,
    /// Write a ParaView snapshot (DIR/{name}.pvd, DIR/vtk) every this many steps (0: none).
    pub vtk_every: u64,
}

/// The shear test's settings: `[shear]` is the one section read as this type (URC maps its own).
impl Default for TestControl {
    fn default() -> Self {
        Self {
            velocity: 0.01,
            max_displacement: 1.0e-3,
            stop_fragments: 2,
            collapse_force_fraction: 0.01,
            collapse_window: 1e-4,
            output_every: 100,
            vtk_every: 0,
        }
    }
}

/// One interface that broke during the test.
#[derive(Clone, Debug, Serialize)]
pub struct BrokenInterface {
    /// Time of breakage, s.
    pub time_s: f64,
    /// Imposed displacement at breakage, m.
    pub displacement_m: f64,
    /// "circumferential" (axial crack, in a radial plane) or "axial" (between axial slices).
    pub kind: &'static str,
    /// Angular position of a circumferential interface in the test frame, degrees (see docs/outputs.md).
    pub angle_deg: Option<f64>,
    /// Height of an axial interface along the tube axis, m.
    pub z_m: Option<f64>,
}

/// Result of a single-shell test, as written to summary.json.
#[derive(Clone, Debug, Serialize)]
pub struct TestSummary {
    /// Which test.
    pub test: String,
    /// Largest force before the first interface breaks (primary breakage), N.
    pub peak_force_n: f64,
    /// Displacement at that force, m.
    pub displacement_at_peak_m: f64,
    /// Secant stiffness to 30 % of the peak, N/m.
    pub stiffness_n_per_m: f64,
    /// Peak force over the nominal link strength of the test's mode (f_I* for URC, f_II* for shear).
    pub alpha: f64,
    /// Nominal link strength used for alpha, N.
    pub reference_strength_n: f64,
    /// Interfaces broken, in order.
    pub broken_interfaces: Vec<BrokenInterface>,
    /// Fragments at the end.
    pub fragments: usize,
    /// Why the run stopped.
    pub stop_reason: String,
    /// Final imposed displacement, m.
    pub final_displacement_m: f64,
    /// Link stiffnesses after scaling to N_circ, N/m.
    pub link_k_normal_n_per_m: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Critical time step estimate, s.
    pub critical_dt_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Full neighbour-list rebuilds.
    pub neighbour_rebuilds: u64,
    /// Refreshes of the neighbour lists of the bodies that moved (the others' lists kept).
    #[serde(default)]
    pub neighbour_refreshes: u64,
    /// Wall-clock milliseconds per stage of the step (rebuild, links, contacts, walls, scatter, integration).
    pub stage_ms: std::collections::BTreeMap<String, f64>,
    /// Wall-clock time of the loop, s.
    pub wall_time_s: f64,
    /// Wall-clock time per step, microseconds.
    pub time_per_step_us: f64,
}

impl TestSummary {
    /// Angular positions of the broken circumferential interfaces, ascending, degrees.
    pub fn broken_angles_deg(&self) -> Vec<f64> {
        let mut a: Vec<f64> = self
            .broken_interfaces
            .iter()
            .filter_map(|b| b.angle_deg)
            .collect();
        a.sort_by(f64::total_cmp);
        a
    }
}

/// A scene with one tube, axis along z and centred at the origin, with its first interface at
/// `first_interface_angle` (rad, from +x towards +y). Also returns the tube's extent (min, max corner).
pub fn single_tube_scene(
    model: &Model,
    first_interface_angle: f64,
) -> Result<(Scene, DVec3, DVec3), RunError> {
    let mut strengths = model.strength_model().map_err(RunError::Config)?;
    let sector = model.tube.sector_body()?;
    let mut scene = Scene::default();
    let shape = scene.add_shape(sector.shape.clone());
    scene.add_tube(
        model.tube,
        &sector,
        shape,
        DQuat::IDENTITY,
        DVec3::ZERO,
        first_interface_angle,
        &mut strengths,
    )?;
    let r = model.tube.sphere_radius;
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for i in 0..scene.bodies.len() {
        for v in 0..scene.shapes[scene.bodies[i].shape as usize].vertices.len() {
            let p = scene.vertex(i, v);
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    Ok((scene, lo - DVec3::splat(r), hi + DVec3::splat(r)))
}

/// How often the status line of a single-shell test is refreshed, steps.
const STATUS_EVERY: Cadence = Cadence::every(1000);

/// Runs a single-shell test to its stop criterion, with `walls` and bodies driven as `grips` (index,
/// velocity), writing `DIR/{name}.csv` and `DIR/summary.json`
/// when `out` is given.
#[allow(clippy::too_many_arguments)]
pub fn run_test(
    name: &str,
    params: EngineParams,
    scene: Scene,
    walls: Vec<Wall>,
    grips: &[(usize, DVec3)],
    initial: Option<&EngineState>,
    frame: &dyn LoadFrame,
    control: &TestControl,
    reference_strength: f64,
    out: Option<&Path>,
    progress: bool,
) -> Result<TestSummary, RunError> {
    control.validate(name)?;
    let link_k = params.link_law.k_normal;
    let kinds: Vec<InterfaceKind> = scene.interfaces.iter().map(|i| i.kind).collect();
    let mut engine = test_engine(params, scene, walls, grips, initial)?;
    let mut series = open_load_series(out, name, control.output_every as u64)?;
    let total_steps = (control.max_displacement / (control.velocity * engine.dt())).ceil() as u64;
    let mut status = StatusLine::new(
        progress,
        Some(total_steps),
        &format!("{name} [{{bar:40}}] {{percent}}% {{msg}} eta {{eta}}"),
        &format!("{name}: "),
    );

    let mut history: Vec<(f64, f64)> = Vec::new();
    let (mut peak, mut d_peak) = (0.0f64, 0.0f64);
    let mut broken: Vec<BrokenInterface> = Vec::new();
    let mut low_since: Option<f64> = None;
    let started = Instant::now();
    write_load_row(&mut series, &engine, frame, 0.0, 0)?;
    let mut snapshots = Snapshots::open(out, name, control.vtk_every, None)?;
    snapshots.write(&engine)?;
    // Fragments change only when an interface breaks: count them then, not every step.
    let mut fragments = engine.fragments();
    let stop_reason = loop {
        engine.step();
        let d = frame.displacement(&engine);
        let (f_drive, _) = frame.forces(&engine);
        if broken.is_empty() {
            history.push((d, f_drive));
            if f_drive > peak {
                peak = f_drive;
                d_peak = d;
            }
        }
        broken.extend(
            engine
                .broken_last_step()
                .iter()
                .map(|&i| BrokenInterface::of(kinds[i as usize], engine.time(), d)),
        );
        let step = engine.counters().steps;
        if !engine.broken_last_step().is_empty() {
            fragments = engine.fragments();
        }
        if series.cadence().due(step) || !engine.broken_last_step().is_empty() {
            write_load_row(&mut series, &engine, frame, d, broken.len())?;
        }
        snapshots.observe(&engine)?;
        if STATUS_EVERY.due(step) {
            status.update(
                format!("displacement {d:.4e} m, {} broken", broken.len()),
                Some(step),
            );
        }
        let collapse = (!broken.is_empty()).then_some((f_drive, peak));
        if let Some(reason) = control.stop_reason(d, fragments, collapse, &mut low_since) {
            break reason;
        }
    };
    status.finish();
    let wall_time = started.elapsed().as_secs_f64();
    let d_final = frame.displacement(&engine);
    if !series.wrote_at(engine.counters().steps) {
        write_load_row(&mut series, &engine, frame, d_final, broken.len())?;
    }
    let summary = TestSummary {
        test: name.to_string(),
        peak_force_n: peak,
        displacement_at_peak_m: d_peak,
        stiffness_n_per_m: secant_stiffness(&history, 0.3 * peak),
        alpha: peak / reference_strength,
        reference_strength_n: reference_strength,
        broken_interfaces: broken,
        fragments,
        stop_reason,
        final_displacement_m: d_final,
        link_k_normal_n_per_m: link_k,
        dt_s: engine.dt(),
        critical_dt_s: engine.critical_dt(),
        steps: engine.counters().steps,
        neighbour_rebuilds: engine.counters().rebuilds,
        neighbour_refreshes: engine.counters().partial_rebuilds,
        stage_ms: engine.counters().stage_ms(),
        wall_time_s: wall_time,
        time_per_step_us: wall_time * 1e6 / engine.counters().steps.max(1) as f64,
    };
    if let Some(dir) = out {
        write_json_atomic(&dir.join("summary.json"), &summary)?;
    }
    Ok(summary)
}

/// The load series of a test (DIR/{name}.csv): a row every `output_every` steps, at every break and
/// at the end; nothing without an output directory.
type LoadSeries = Periodic<CsvSeries>;

/// The load series `name` in `out`, a row every `every` steps.
fn open_load_series(out: Option<&Path>, name: &str, every: u64) -> Result<LoadSeries, RunError> {
    let csv = match out {
        Some(dir) => {
            ensure_dir(dir)?;
            let path = dir.join(format!("{name}.csv"));
            Some(CsvSeries::create(&path, SingleShellRow::COLUMNS)?)
        }
        None => None,
    };
    Ok(Periodic::new(csv, Cadence::every(every)))
}

/// Writes the row of the engine's step at displacement `d` with `broken` interfaces broken.
fn write_load_row(
    series: &mut LoadSeries,
    e: &Engine,
    frame: &dyn LoadFrame,
    d: f64,
    broken: usize,
) -> Result<(), RunError> {
    series.write_with(e.counters().steps, |csv| {
        let (ft, fb) = frame.forces(e);
        let row = SingleShellRow {
            time_s: e.time(),
            displacement_m: d,
            force_top_n: ft,
            force_bottom_n: fb,
            broken_interfaces: broken as f64,
            kinetic_energy_j: e.kinetic_energy(),
        };
        csv.row(&row.values())
    })?;
    Ok(())
}

/// The engine of a single-shell test: the scene between `walls`, from `initial` if given, with the
/// grips' bodies driven at their velocities.
fn test_engine(
    params: EngineParams,
    mut scene: Scene,
    walls: Vec<Wall>,
    grips: &[(usize, DVec3)],
    initial: Option<&EngineState>,
) -> Result<Engine, RunError> {
    scene.walls = walls;
    let mut engine = Engine::new(scene, params)?;
    if let Some(s) = initial {
        // The state of a sample (`urc --sample`) against the scene of its own tubes.
        engine
            .restore(s)
            .map_err(|e| RunError::Sample(e.to_string()))?;
    }
    for &(i, v) in grips {
        engine.drive_body(i, v);
    }
    Ok(engine)
}

impl BrokenInterface {
    /// The record of an interface of `kind` broken at `time` (s) and displacement `d` (m).
    fn of(kind: InterfaceKind, time: f64, d: f64) -> Self {
        let (kind, angle_deg, z_m) = match kind {
            InterfaceKind::Circumferential { angle, .. } => {
                ("circumferential", Some(angle.to_degrees()), None)
            }
            InterfaceKind::Axial { z, .. } => ("axial", None, Some(z)),
        };
        BrokenInterface {
            time_s: time,
            displacement_m: d,
            kind,
            angle_deg,
            z_m,
        }
    }
}

impl TestControl {
    /// Why the test stops at displacement `d` with `fragments`, if it does: the largest displacement,
    /// the fragment count, or (after primary breakage, `collapse` = (force, peak)) the force staying
    /// below `collapse_force_fraction` of the peak over `collapse_window`, tracked in `low_since`.
    fn stop_reason(
        &self,
        d: f64,
        fragments: usize,
        collapse: Option<(f64, f64)>,
        low_since: &mut Option<f64>,
    ) -> Option<String> {
        if d >= self.max_displacement {
            return Some("max_displacement".to_string());
        }
        if self.stop_fragments > 0 && fragments >= self.stop_fragments {
            return Some(format!("fragments >= {}", self.stop_fragments));
        }
        if let Some((force, peak)) = collapse {
            if force < self.collapse_force_fraction * peak {
                let since = *low_since.get_or_insert(d);
                if d - since >= self.collapse_window {
                    return Some("collapsed (force ~ 0)".to_string());
                }
            } else {
                *low_since = None;
            }
        }
        None
    }

    /// Checks the stopping and output settings of section `[section]`.
    pub fn validate(&self, section: &str) -> Result<(), RunError> {
        let name = |k: &str| format!("{section}.{k}");
        let velocity_key = if section == "urc" {
            "plate_velocity"
        } else {
            "velocity"
        };
        crate::config::plate_velocity(&name(velocity_key), self.velocity)
            .map_err(RunError::Config)?;
        use crate::config::{positive_in_range, ranges};
        positive_in_range(
            &name("max_displacement"),
            self.max_displacement,
            ranges::PLATE_TRAVEL,
            "m",
        )
        .map_err(RunError::Config)?;
        positive_in_range(
            &name("collapse_window"),
            self.collapse_window,
            ranges::PLATE_TRAVEL,
            "m",
        )
        .map_err(RunError::Config)?;
        let f = self.collapse_force_fraction;
        if !(f.is_finite() && (0.0..1.0).contains(&f)) {
            return Err(RunError::Config(format!(
                "{} = {} must be in [0, 1)",
                name("collapse_force_fraction"),
                crate::config::shown(f)
            )));
        }
        if self.stop_fragments == 1 {
            return Err(RunError::Config(format!(
                "{} = 1 would stop at once (an intact shell is one fragment): use 0 (never) or >= 2",
                name("stop_fragments")
            )));
        }
        if self.output_every == 0 {
            return Err(RunError::Config(format!(
                "{} must be >= 1 (steps)",
                name("output_every")
            )));
        }
        Ok(())
    }
}

/// Checks a single-shell test's config before any work: the model's laws and strengths, and the
/// stopping and output settings of its `section`.
pub fn validate_test(model: &Model, control: &TestControl, section: &str) -> Result<(), String> {
    model.validate()?;
    control.validate(section).map_err(|e| e.to_string())
}

/// Requires an even number of sectors, so that two interfaces (or two sector centres) face each other
/// across the tube, as the test's loading needs.
pub fn require_even_sectors(n_circ: usize, why: &str) -> Result<(), RunError> {
    if n_circ % 2 == 1 {
        return Err(RunError::Config(format!(
            "tube.n_circ = {n_circ} is odd: {why} (use an even n_circ)"
        )));
    }
    Ok(())
}

/// Secant stiffness F/d at the first point where the force reaches `level` (linear interpolation).
pub fn secant_stiffness(history: &[(f64, f64)], level: f64) -> f64 {
    let mut prev = (0.0, 0.0);
    for &(d, f) in history {
        if f >= level {
            let d_at = if f > prev.1 {
                prev.0 + (d - prev.0) * (level - prev.1) / (f - prev.1)
            } else {
                d
            };
            return level / d_at;
        }
        prev = (d, f);
    }
    f64::NAN
}
