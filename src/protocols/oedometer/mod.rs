//! Oedometric compression of a sample: the cell's analytic cylindrical wall (friction `contact.wall.mu`),
//! a fixed bottom plate and a top plate driven down at a controlled velocity, in phases (seat, load,
//! unload, hold at a stress by a servo), with the paper's state variables written at every output step and
//! the grading and orientation distributions at given stress levels. Checkpoints allow an exact resume.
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
//!
//! The parts: [`config`] (the keys, defaults and validation), [`cell`] (the sample in the cell),
//! [`programme`] (phase -> plate velocity, a pure function of what the plate observes), [`outputs`] (the
//! CSV files), [`checkpoint`] and [`summary`]. [`run`] is the loop that drives them.

pub mod breakage;
mod cell;
mod checkpoint;
mod config;
mod cost;
mod outputs;
pub mod programme;
mod summary;

pub use cell::{BOTTOM, CellSetup, TOP, build_cell};
pub use config::{Approach, OedometerConfig, OedometerParams, Phase, RateControl};
use cost::CostRecord;
pub use cost::RunCost;
pub use outputs::read_series;
pub use summary::{OedometerSummary, UnloadRecord, VIRGIN_MODULUS_SPAN};

use crate::analysis::inertial_number::{InertialNumber, TubeScale};
use crate::analysis::packing::{TubeLayout, measure};
use crate::analysis::prediction::virgin_loading;
use crate::analysis::prediction::{fit_breakage_slope, fit_breakage_slope_through_origin};
use crate::analysis::void_ratio::modified_void_ratio_extremes;
use crate::engine::Engine;
use crate::engine::counters::Counters;
use crate::io::sample::CellGeometry;
use crate::io::{Cadence, Recorder, Snapshots};
use crate::io::{CsvSeries, OedometerRow, Row, Sample, StatusLine, ensure_dir, write_json_atomic};
use crate::math::DVec3;
use crate::model::walls::AxisDrive;
use crate::protocols::RunError;
pub use crate::protocols::RunOptions;
pub use checkpoint::{CHECKPOINT_FILE, checkpoint_in};
use checkpoint::{Progress, read_checkpoint, write_checkpoint};
use programme::{Control, Decision, Ended, Observation};
use std::path::Path;
use std::time::Instant;

/// Runs an oedometer test on `sample`, writing into `out`.
pub fn run(
    cfg: &OedometerConfig,
    sample: &Sample,
    out: &Path,
    opts: &RunOptions,
) -> Result<OedometerSummary, RunError> {
    let mut test = Test::open(cfg, sample, out, opts)?;
    let interrupted = test.drive(opts)?;
    test.finish(interrupted)
}

/// What [`resume_steps`] measured: the engine's counters over the steps it took and their wall time.
pub struct ResumedSteps {
    /// The step the run resumed from.
    pub from_step: u64,
    /// The engine's counters over the steps taken (timings, rebuilds, refreshes).
    pub counters: Counters,
    /// Wall time of those steps, protocol included (rows, plate control), s.
    pub wall_time_s: f64,
    /// The engine after those steps, for its list sizes and memory.
    pub engine: Engine,
}

/// The config a run directory's checkpoint was written with (what a resume of it must be given).
pub fn checkpoint_config(dir: &Path) -> Result<OedometerConfig, RunError> {
    let path = checkpoint_in(dir).ok_or_else(|| {
        RunError::input(
            dir.join(CHECKPOINT_FILE),
            "no checkpoint: this is not a run directory that can be resumed",
        )
    })?;
    Ok(read_checkpoint(&path)?.config)
}

/// Resumes the run in `dir` from its checkpoint, as `--resume` does, and takes at most `steps` steps
/// of its programme without writing a checkpoint or a summary: the bench's view of a real run state.
/// `dir` is written into (its CSV is cut back to the checkpoint and grows by the rows of those steps),
/// so give it a scratch copy of the run directory.
pub fn resume_steps(
    cfg: &OedometerConfig,
    sample: &Sample,
    dir: &Path,
    steps: u64,
) -> Result<ResumedSteps, RunError> {
    let opts = RunOptions {
        resume: true,
        ..RunOptions::default()
    };
    let mut test = Test::open(cfg, sample, dir, &opts)?;
    test.keeps_checkpoints = false;
    let from_step = test.engine.counters().steps;
    let before = test.engine.counters().clone();
    let opts = RunOptions {
        stop_after_steps: Some(from_step + steps),
        ..opts
    };
    let t0 = Instant::now();
    test.drive(&opts)?;
    let wall_time_s = t0.elapsed().as_secs_f64();
    Ok(ResumedSteps {
        from_step,
        counters: test.engine.counters().since(&before),
        wall_time_s,
        engine: test.engine,
    })
}

/// An oedometer test in progress: the engine in its cell, the protocol state and the open outputs.
struct Test<'a> {
    cfg: &'a OedometerConfig,
    sample: &'a Sample,
    out: &'a Path,
    engine: Engine,
    layout: TubeLayout,
    cell: CellGeometry,
    area: f64,
    /// The deposit's height (H0 without a seat), m.
    deposit_height: f64,
    /// The void ratio at the deposit's height.
    deposit_void_ratio: f64,
    tube_scale: TubeScale,
    progress: Progress,
    csv: CsvSeries,
    /// When a row of oedometer.csv is due (`output_every`).
    rows: Cadence,
    /// When a regular checkpoint is due (`checkpoint_every`).
    checkpoints: Cadence,
    /// The rows written, for the virgin modulus before an unload.
    history: Vec<OedometerRow>,
    snapshots: Snapshots,
    status: StatusLine,
    fingerprint: String,
    resumed_at: Option<u64>,
    /// The run's cost.json.
    cost_record: CostRecord,
    /// Whether checkpoints are written (a bench's resumed steps write none).
    keeps_checkpoints: bool,
    /// What the invocations before this one cost (up to the checkpoint it resumed from).
    cost_before: RunCost,
    /// The engine's counters when this invocation's steps start: none for a new run (the first build of
    /// its lists is the run's), the building of the engine for a resumed one (whose restored lists make
    /// that build void).
    counters_at_start: Counters,
    /// The speed over the last minute or so for the status line: steps/s and the start of the next
    /// measurement (time, step).
    recent_rate: RecentRate,
    started: Instant,
    target_strain: f64,
}

/// The progress, CSV and rows of a test resumed from its checkpoint in `out`, with `engine` put back in
/// the checkpoint's state. Refused when the checkpoint is not of this config and sample, or when the
/// config extends a finished run by an unload.
fn resumed_progress(
    cfg: &OedometerConfig,
    sample: &Sample,
    out: &Path,
    csv_path: &Path,
    engine: &mut Engine,
) -> Result<(Progress, CsvSeries, Vec<OedometerRow>), RunError> {
    let o = &cfg.oedometer;
    let checkpoint_path = checkpoint_in(out).ok_or_else(|| {
        RunError::input(
            out.join(CHECKPOINT_FILE),
            "no checkpoint to resume from: run without --resume to start the test",
        )
    })?;
    let cp = read_checkpoint(&checkpoint_path)?;
    let bad = |e: String| RunError::input(&checkpoint_path, e);
    cp.check(cfg, sample, csv_path, engine.dt()).map_err(bad)?;
    // A finished run (phase past the last one) resumes to nothing: its summary and figures are
    // written again from the final checkpoint, so that a run killed between that checkpoint
    // and its summary is completed. Appended phases continue it.
    let phase = cp.progress.control.phase;
    if phase < o.phases.len()
        && phase == cp.config.oedometer.phases.len()
        && matches!(o.phases[phase], Phase::Unload { .. })
    {
        return Err(RunError::Config(format!(
            "oedometer.phases[{phase}]: a finished run cannot be extended by an unload (its reversal was not recorded); append a load or hold phase first"
        )));
    }
    engine.restore(&cp.state).map_err(|e| bad(e.to_string()))?;
    let csv = CsvSeries::resume(csv_path, cp.progress.csv_bytes, OedometerRow::COLUMNS)?;
    Ok((cp.progress, csv, read_series(csv_path)?))
}

impl<'a> Test<'a> {
    /// The test of `cfg` on `sample` in `out`: from its checkpoint with `opts.resume`, else from the
    /// sample at time 0.
    fn open(
        cfg: &'a OedometerConfig,
        sample: &'a Sample,
        out: &'a Path,
        opts: &RunOptions,
    ) -> Result<Self, RunError> {
        let CellSetup {
            mut engine,
            layout,
            area,
            h0,
            e0,
            tube_scale,
        } = build_cell(cfg, sample)?;
        let cell = sample.cell().map_err(RunError::Sample)?;
        let o = &cfg.oedometer;
        ensure_dir(out)?;
        let csv_path = out.join("oedometer.csv");
        let (mut progress, csv, history) = if opts.resume {
            resumed_progress(cfg, sample, out, &csv_path, &mut engine)?
        } else {
            let progress = Progress {
                control: Control::start(o),
                levels_done: vec![false; o.stress_levels.len()],
                csv_bytes: 0,
                max_stress: 0.0,
                unload_records: Vec::new(),
                observed: false,
                drive: None,
                initial_height: (!matches!(o.phases[0], Phase::Seat { .. })).then_some(h0),
                seat_rows: Vec::new(),
            };
            outputs::write_strengths(&engine, &layout, out)?;
            (
                progress,
                CsvSeries::create(&csv_path, OedometerRow::COLUMNS)?,
                Vec::new(),
            )
        };
        let resumed_at = (opts.resume && progress.observed).then(|| engine.counters().steps);
        if let (Some(step), None) = (resumed_at, progress.drive) {
            // A checkpoint without `drive` (written before it existed): its step is decided again, and
            // the stress filters have taken that step in already.
            progress.control.filtered_step = Some(step);
        }
        // Snapshots written after the checkpoint are written again by the resumed run.
        let snapshots = Snapshots::open(
            Some(out),
            "oedometer",
            o.vtk_every,
            opts.resume.then(|| engine.time()),
        )?;
        let target_strain = o
            .phases
            .iter()
            .filter_map(|p| match p {
                Phase::Load { until_strain, .. } => *until_strain,
                _ => None,
            })
            .fold(0.0, f64::max)
            .max(1e-9);
        let (cost_record, cost_before) = if opts.resume {
            CostRecord::resume(out, engine.counters().steps)?
        } else {
            (CostRecord::create(out)?, RunCost::starting_at(0))
        };
        let counters_at_start = if opts.resume {
            engine.counters().clone()
        } else {
            Counters::default()
        };
        Ok(Test {
            cfg,
            sample,
            out,
            recent_rate: RecentRate::new(engine.counters().steps),
            engine,
            layout,
            cell,
            area,
            deposit_height: h0,
            deposit_void_ratio: e0,
            tube_scale,
            progress,
            csv,
            rows: Cadence::every(o.output_every),
            checkpoints: Cadence::every(o.checkpoint_every),
            history,
            snapshots,
            status: StatusLine::new(
                opts.progress,
                Some(1000),
                "oedometer [{bar:40}] {msg} eta {eta}",
                "oedometer: ",
            ),
            fingerprint: sample.fingerprint(),
            resumed_at,
            cost_record,
            keeps_checkpoints: true,
            cost_before,
            counters_at_start,
            started: Instant::now(),
            target_strain,
        })
    }

    /// Runs the programme from the current step until its last phase ends or `opts` asks for a stop
    /// (true: stopped, after the checkpoint of that step).
    fn drive(&mut self, opts: &RunOptions) -> Result<bool, RunError> {
        let phases = self.cfg.oedometer.phases.len();
        let mut interrupted = false;
        while self.progress.control.phase < phases {
            let obs = self.observe();
            let step = self.engine.counters().steps;
            // A resumed run's first step is the checkpoint's: its outputs are written, and it is driven as
            // the run that wrote it drove it (the control state has moved on since that decision: the rate
            // control's speed, the stress filters).
            let resumed_step = self.resumed_at == Some(step);
            let vz = match self.progress.drive.filter(|_| resumed_step) {
                Some(vz) => vz,
                None => {
                    let decision = programme::decide(
                        &mut self.progress.control,
                        &self.cfg.oedometer,
                        self.progress.initial_height,
                        self.deposit_height,
                        &obs,
                    )
                    .map_err(|e| {
                        RunError::Runtime(format!(
                            "{e}; outputs so far are in {}",
                            self.out.display()
                        ))
                    })?;
                    match decision {
                        Decision::Ended(ended) => {
                            self.phase_ended(ended, &obs)?;
                            continue;
                        }
                        Decision::Drive(vz) => vz,
                    }
                }
            };
            self.engine.wall_mut(TOP).drive = [
                AxisDrive::Velocity(0.0),
                AxisDrive::Velocity(0.0),
                AxisDrive::Velocity(vz),
            ];
            if !resumed_step {
                if self.rows.due(step) {
                    self.record_row(&obs, vz)?;
                }
                self.snapshot()?;
                if self.checkpoint_or_stop(opts, vz)? {
                    interrupted = true;
                    break;
                }
            }
            self.engine.step();
        }
        Ok(interrupted)
    }

    /// What the plate observes at the start of the step; the largest stress is kept.
    fn observe(&mut self) -> Observation {
        let stress_top = self.engine.walls()[TOP].force.z / self.area;
        self.progress.max_stress = self.progress.max_stress.max(stress_top);
        Observation {
            height: self.engine.walls()[TOP].position.z - self.cell.bottom,
            stress_top,
            time: self.engine.time(),
            step: self.engine.counters().steps,
            dt: self.engine.dt(),
        }
    }

    /// Strain ln(H0/H) at `height` (from the deposit's height while the plate is seated).
    fn strain(&self, height: f64) -> f64 {
        (self.progress.initial_height.unwrap_or(self.deposit_height) / height).ln()
    }

    /// The bookkeeping of a phase that ended: a seat's H0 and its rows, an unload's end, the record of
    /// an unload that starts.
    fn phase_ended(&mut self, ended: Ended, obs: &Observation) -> Result<(), RunError> {
        match ended {
            Ended::Seat { height } => {
                self.progress.initial_height = Some(height);
                for bits in std::mem::take(&mut self.progress.seat_rows) {
                    let values: Vec<f64> = bits.into_iter().map(f64::from_bits).collect();
                    let mut row = OedometerRow::from_values(&values);
                    row.strain_axial = (height / row.strain_axial).ln();
                    self.csv.row(&row.values())?;
                    self.history.push(row);
                }
            }
            Ended::Unload => {
                let strain = self.strain(obs.height);
                if let Some(r) = self.progress.unload_records.last_mut() {
                    r.strain_end = Some(strain);
                    r.stress_end = Some(obs.stress_top);
                }
            }
            Ended::Load | Ended::Hold => {}
        }
        let next = self.cfg.oedometer.phases.get(self.progress.control.phase);
        if let Some(Phase::Unload { .. }) = next {
            let strain = self.strain(obs.height);
            self.progress.unload_records.push(UnloadRecord::at_reversal(
                strain,
                obs.stress_top,
                &self.history,
            ));
        }
        Ok(())
    }

    /// The row of this step (buffered while seating), the plate speed of `inertial` control, the
    /// distributions at the stress levels reached, and the status line.
    fn record_row(&mut self, obs: &Observation, vz: f64) -> Result<(), RunError> {
        let o = &self.cfg.oedometer;
        let step = self.engine.counters().steps;
        check_stable(&self.engine, &self.cell, self.sample.tube.outer_diameter).map_err(|e| {
            if step == 0 {
                // Nothing has moved yet: the state is the sample's own.
                RunError::Sample(format!(
                    "{e} in its own state, before any step: a run cannot start from it (make it again with `deposit`)"
                ))
            } else {
                RunError::Runtime(format!(
                    "step {step}: {e}: the run is unstable (is engine.dt too large?); its rows so far and its last checkpoint are kept in {}",
                    self.out.display()
                ))
            }
        })?;
        let volume = self.cell.volume_to(self.engine.walls()[TOP].position.z);
        let state = measure(&self.engine, &self.layout, volume);
        let (height, stress_top) = (obs.height, obs.stress_top);
        let strain = self.strain(height);
        let sigma = stress_top.max(0.0);
        let strain_rate = vz / height;
        let control = &mut self.progress.control;
        control.smoothed_stress = if step == 0 {
            sigma
        } else {
            0.8 * control.smoothed_stress + 0.2 * sigma
        };
        let row = OedometerRow {
            time_s: self.engine.time(),
            strain_axial: strain,
            stress_top_pa: stress_top,
            stress_bottom_pa: -self.engine.walls()[BOTTOM].force.z / self.area,
            breakage_ratio: state.breakage_ratio,
            breakage_ratio_opened: state.breakage_ratio_opened,
            void_ratio: state.void_ratio,
            modified_void_ratio: state.modified_void_ratio,
            modified_void_ratio_opened: state.modified_void_ratio_opened,
            broken_interfaces: state.broken_interfaces as f64,
            bonded_fraction: state.bonded_fraction,
            coordination: state.coordination,
            inertial_number: InertialNumber::Dimensionless.value(
                strain_rate,
                sigma,
                &self.tube_scale,
            ),
            inertial_number_paper: InertialNumber::Paper.value(
                strain_rate,
                sigma,
                &self.tube_scale,
            ),
            kinetic_energy_j: self.engine.kinetic_energy(),
            plate_velocity_m_s: vz,
            phase: control.phase as f64,
            step: step as f64,
        };
        if o.control == RateControl::Inertial {
            // Speed that gives I = target at the smoothed stress; at most 5 % change per output step.
            let want = o.inertial_number.plate_speed(
                o.inertial_target,
                control.smoothed_stress,
                height,
                &self.tube_scale,
            );
            let limited = want.clamp(control.speed * 0.95, control.speed * 1.05);
            control.speed = limited.clamp(o.min_plate_velocity, o.max_plate_velocity);
        }
        let seating = self.progress.initial_height.is_none();
        if seating {
            // The strain is known once H0 is: the row keeps the plate gap in its place.
            let row = OedometerRow {
                strain_axial: height,
                ..row
            };
            let bits = row.values().into_iter().map(f64::to_bits).collect();
            self.progress.seat_rows.push(bits);
        } else {
            self.csv.row(&row.values())?;
            self.history.push(row);
            for (k, &level) in o.stress_levels.iter().enumerate() {
                if !self.progress.levels_done[k] && stress_top >= level {
                    self.progress.levels_done[k] = true;
                    outputs::write_distributions(&self.engine, &self.layout, self.out, level)?;
                }
            }
        }
        let mean_rate = (step - self.counters_at_start.steps) as f64
            / self.started.elapsed().as_secs_f64().max(1e-9);
        let line = format!(
            "{}strain {strain:.4}/{}, stress {stress_top:.3e} Pa, b {:.3}, step {step}, {:.0} steps/s now, {:.0} on average",
            if seating { "seating, " } else { "" },
            self.target_strain,
            state.breakage_ratio,
            self.recent_rate.at(step).unwrap_or(mean_rate),
            mean_rate,
        );
        let fraction = (strain / self.target_strain).clamp(0.0, 1.0);
        self.status.update(line, Some((fraction * 1000.0) as u64));
        Ok(())
    }

    /// The ParaView snapshot of this step, if one is due.
    fn snapshot(&mut self) -> Result<(), RunError> {
        self.snapshots.observe(&self.engine)?;
        Ok(())
    }

    /// Writes the checkpoint of this step: `drive`, the plate velocity of a step whose outputs are
    /// written, or None for the final checkpoint (taken when the last phase ended, before them).
    fn checkpoint(&mut self, drive: Option<f64>) -> Result<(), RunError> {
        self.progress.csv_bytes = self.csv.bytes()?;
        self.progress.observed = drive.is_some();
        self.progress.drive = drive;
        let step = self.engine.counters().steps;
        self.cost_record.before_checkpoint(step, self.cost())?;
        write_checkpoint(
            self.out,
            self.cfg,
            self.sample,
            &self.fingerprint,
            &self.progress,
            self.engine.state(),
        )
    }

    /// What the run has cost so far: the parts before this invocation and this one.
    fn cost(&self) -> RunCost {
        let counters = self.engine.counters().since(&self.counters_at_start);
        self.cost_before.plus(
            &counters,
            counters.steps,
            self.started.elapsed().as_secs_f64(),
        )
    }

    /// The regular checkpoint, and the stop asked for by `--stop-after-steps`, `--stop-after-minutes`
    /// or a signal (true: stop here).
    fn checkpoint_or_stop(&mut self, opts: &RunOptions, vz: f64) -> Result<bool, RunError> {
        let step = self.engine.counters().steps;
        if !self.keeps_checkpoints {
            return Ok(opts.stop_now(step));
        }
        // Step 0 has nothing to keep: the run starts from its sample.
        let regular = step > 0 && self.checkpoints.due(step);
        if regular {
            self.checkpoint(Some(vz))?;
        }
        let stop = opts.stop_now(step);
        if stop && !regular {
            self.checkpoint(Some(vz))?;
        }
        Ok(stop)
    }

    /// The final checkpoint (unless stopped, which wrote its own) and summary.json.
    fn finish(mut self, interrupted: bool) -> Result<OedometerSummary, RunError> {
        self.status.finish();
        if !interrupted {
            self.checkpoint(None)?;
        }
        let rows = read_series(&self.out.join("oedometer.csv"))?;
        let strains: Vec<f64> = rows.iter().map(|r| r.strain_axial).collect();
        let bs: Vec<f64> = rows.iter().map(|r| r.breakage_ratio).collect();
        // The virgin loading curve of the test (the seat's rows have negative strains): an unload and
        // the reload back to its strain are left out, where e* moves by the elastic rebound only.
        let curve: Vec<(f64, f64)> = virgin_loading(&strains)
            .into_iter()
            .filter(|&k| strains[k] >= 0.0)
            .map(|k| (strains[k], rows[k].modified_void_ratio))
            .collect();
        let (min_estar, max_estar) = modified_void_ratio_extremes(&curve);
        let top = self.engine.walls()[TOP].position.z;
        let final_state = measure(&self.engine, &self.layout, self.cell.volume_to(top));
        let initial_height = self.progress.initial_height.unwrap_or(self.deposit_height);
        let solid = self.layout.solid_per_tube * self.layout.n_tubes as f64;
        let o = &self.cfg.oedometer;
        let levels = |reached: bool| -> Vec<f64> {
            o.stress_levels
                .iter()
                .zip(&self.progress.levels_done)
                .filter(|x| *x.1 == reached)
                .map(|x| *x.0)
                .collect()
        };
        // The cost of the checkpoint just written (every run ends with one), so that a part's summary
        // and the next part's start from the same count.
        let cost = self
            .cost_record
            .last()
            .cloned()
            .expect("every run ends with a checkpoint, and cost.json is written before it");
        let counters = self.engine.counters();
        let summary = OedometerSummary {
            config: self.cfg.clone(),
            n_tubes: self.sample.n_tubes,
            initial_height_m: initial_height,
            initial_void_ratio: self.cell.volume_to(self.cell.bottom + initial_height) / solid
                - 1.0,
            number_density_per_m3: self.sample.n_tubes as f64 / (self.area * initial_height),
            deposit_height_m: self.deposit_height,
            deposit_void_ratio: self.deposit_void_ratio,
            tube_void_ratio: self.layout.tube_void_ratio(),
            tube_void_ratio_nominal: self.layout.geom.cluster_void_ratio(),
            final_strain: (initial_height / (top - self.cell.bottom)).ln(),
            max_stress_pa: self.progress.max_stress,
            final_breakage_ratio: final_state.breakage_ratio,
            breakage_slope: fit_breakage_slope(&strains, &bs, 0.05, 0.8),
            breakage_slope_through_origin: fit_breakage_slope_through_origin(
                &strains, &bs, 0.05, 0.8,
            ),
            min_modified_void_ratio: min_estar,
            max_modified_void_ratio: max_estar,
            unloads: self.progress.unload_records.clone(),
            stress_levels_reached: levels(true),
            stress_levels_not_reached: levels(false),
            dt_s: self.engine.dt(),
            steps: counters.steps,
            time_s: self.engine.time(),
            total_wall_time_s: deposit_wall_time(self.out).unwrap_or(0.0) + cost.wall_time_s,
            cost,
            interrupted,
        };
        write_json_atomic(&self.out.join("summary.json"), &summary)?;
        Ok(summary)
    }
}

/// The wall time of the deposit made in RUN/deposit, as its summary.json records it, s (None without
/// one: a run given its `--sample`).
pub fn deposit_wall_time(run: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(run.join("deposit").join("summary.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("wall_time_s")?.as_f64()
}

/// The speed of the last minute or so, measured between status lines at least a minute apart: the mean
/// since the start of a long invocation hides a slowdown (or a recovery after a build beside it).
struct RecentRate {
    mark: (Instant, u64),
    rate: Option<f64>,
}

impl RecentRate {
    fn new(step: u64) -> Self {
        RecentRate {
            mark: (Instant::now(), step),
            rate: None,
        }
    }

    /// Steps per second over the last completed minute at `step` (None during the first one).
    fn at(&mut self, step: u64) -> Option<f64> {
        let elapsed = self.mark.0.elapsed().as_secs_f64();
        if elapsed >= 60.0 {
            self.rate = Some((step - self.mark.1) as f64 / elapsed);
            self.mark = (Instant::now(), step);
        }
        self.rate
    }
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
