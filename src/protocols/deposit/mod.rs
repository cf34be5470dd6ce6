//! Sample preparation: tubes on a cylindrical grid fall under gravity into a cylindrical cell with
//! unbreakable links, then settle to static equilibrium under the DEM engine that will compress them.
//!
//! Two engines (`deposit.engine`): `rapier` settles rigid tubes (one body, compound collider) with
//! Rapier's solver at a large step, then relaxes the result with the DEM engine; `dem` runs the whole
//! fall in the DEM engine (the paper's way). Both end with the same criterion, checked every
//! `check_every` seconds of simulated time: kinetic energy ratio KE / (N m_tube g D) below
//! `kinetic_energy_ratio` and unbalanced force ratio (see [`Engine::unbalanced_force_ratio`]) below
//! `unbalanced_force_ratio`.

pub mod checkpoint;
pub mod placement;
pub mod rapier_settle;

use self::checkpoint::SettleCheckpoint;
use self::placement::{OrientationMode, cylindrical_grid, draw_orientation};
use self::rapier_settle::{Cell, RapierSettleParams, RigidTubeModel, TubePose};
use super::packing::{PackingScene, tube_scene};
use super::{RunEnd, RunError, RunOptions};
use crate::analysis::orientation::{OrientationStats, abs_cos_pdf, orientation_stats};
use crate::analysis::packing::{PackingState, TubeLayout, intact_tube_axes, measure};
use crate::config::{
    ContactsConfig, EngineConfig, LinkConfig, Model, PACKING_CUNDALL_DAMPING, in_range,
    non_negative, positive, positive_in_range,
};
use crate::engine::{Engine, EngineParams};
use crate::geometry::TubeGeometry;
use crate::io::{
    CellGeometry, Recorder, Sample, Snapshots, StatusLine, ensure_dir, write_json_atomic,
};
use crate::math::{DQuat, DVec3};
use crate::model::link_law::LinkStrength;
use crate::model::walls::Wall;
use crate::scene::StrengthModel;
use rand::SeedableRng;
use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::atomic::Ordering;
use std::time::Instant;

/// The shell of the paper's own oedometer run (its native shape file, data/rockable/paper-oedometer-shapes.shp:
/// 17 mm x 17 mm, wall 2.4 mm, r 0.5 mm).
pub fn oedometer_shell() -> TubeGeometry {
    TubeGeometry {
        outer_diameter: 0.017,
        length: 0.017,
        wall_thickness: 0.0024,
        ..TubeGeometry::default()
    }
}

/// The cell (`[cell]`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CellConfig {
    /// Inner diameter D_cell, m (the paper's 35 cm).
    pub diameter: f64,
    /// Whether a flat lid closes the cell just above the grid (the paper's deposit has one).
    pub lid: bool,
    /// Clearance between grid spheres and between them and the walls, m.
    pub gap: f64,
}

impl Default for CellConfig {
    fn default() -> Self {
        Self {
            diameter: 0.35,
            lid: true,
            gap: 1e-3,
        }
    }
}

/// The initial grid (`[packing]`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PackingConfig {
    /// Number of tubes.
    pub tubes: usize,
    /// Axis orientation mode: random, vertical, horizontal, mostly-vertical, mostly-horizontal.
    pub orientation: OrientationMode,
    /// Angular tolerance of the vertical and horizontal modes, degrees.
    pub tolerance_deg: f64,
    /// Fraction of tubes drawn vertical (horizontal) in the mostly-* modes.
    pub fraction: f64,
    /// Seed of the orientations and of the shaking.
    pub seed: u64,
    /// Shaking: every tube starts with a velocity of this magnitude in a random direction (the paper's
    /// off-grid motion, which avoids local cavities), m/s. 0: none.
    pub shaking_speed: f64,
}

impl Default for PackingConfig {
    fn default() -> Self {
        Self {
            tubes: 2000,
            orientation: OrientationMode::Random,
            tolerance_deg: 5.0,
            fraction: 0.8,
            seed: 1,
            shaking_speed: 0.0,
        }
    }
}

pub use crate::model::walls::MAX_CELL_DIAMETER;

/// The longest settling a deposit or an import is given (DEM or Rapier), s of simulated time: the
/// paper's 2,000 tubes come to rest in about one second.
pub const MAX_SETTLE_TIME: f64 = 1e3;
/// The largest Rapier step, s: a tube falls through its own wall (2.4 mm) in one step beyond a few ms.
pub const MAX_RAPIER_DT: f64 = 0.01;
/// The strongest Rapier damping rate, 1/s: beyond, the tubes hang in the air instead of falling.
pub const MAX_RAPIER_DAMPING: f64 = 1e4;

/// Which engine makes the fall.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DepositEngine {
    /// Rigid tubes in Rapier, then DEM relaxation.
    Rapier,
    /// The DEM engine throughout.
    Dem,
}

/// Settling (`[deposit]`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct DepositParams {
    /// `rapier` or `dem`.
    pub engine: DepositEngine,
    /// Give up after this much simulated time in the DEM engine, s.
    pub max_time: f64,
    /// Equilibrium: KE / (N m_tube g D_out) below this.
    pub kinetic_energy_ratio: f64,
    /// Equilibrium: unbalanced force ratio below this.
    pub unbalanced_force_ratio: f64,
    /// Check the criterion every this much simulated time, s.
    pub check_every: f64,
    /// Rapier step, s.
    pub rapier_dt: f64,
    /// Rapier: give up after this much simulated time, s.
    pub rapier_max_time: f64,
    /// Rapier: settled when every tube is slower than this, m/s...
    pub rapier_rest_speed: f64,
    /// ...for this long, s.
    pub rapier_rest_time: f64,
    /// Rapier: linear and angular damping rate of the tubes, 1/s (0: none, the deposit's default).
    pub rapier_damping: f64,
    /// ParaView snapshot (DIR/deposit.pvd, DIR/vtk) every this many steps of the DEM stage, and of the
    /// final state (0: none). The Rapier stage is not drawn: its bodies live in Rapier.
    pub vtk_every: u64,
}

impl DepositParams {
    /// Checks every value; the error names the key under `section` (`deposit`, or `settle` for an
    /// import).
    pub fn validate(&self, section: &str) -> Result<(), String> {
        let key = |name: &str| format!("{section}.{name}");
        positive_in_range(&key("max_time"), self.max_time, (0.0, MAX_SETTLE_TIME), "s")?;
        positive(&key("kinetic_energy_ratio"), self.kinetic_energy_ratio, "-")?;
        positive(
            &key("unbalanced_force_ratio"),
            self.unbalanced_force_ratio,
            "-",
        )?;
        positive_in_range(
            &key("check_every"),
            self.check_every,
            (0.0, self.max_time),
            "s",
        )?;
        positive_in_range(&key("rapier_dt"), self.rapier_dt, (0.0, MAX_RAPIER_DT), "s")?;
        positive_in_range(
            &key("rapier_max_time"),
            self.rapier_max_time,
            (0.0, MAX_SETTLE_TIME),
            "s",
        )?;
        positive(&key("rapier_rest_speed"), self.rapier_rest_speed, "m/s")?;
        non_negative(&key("rapier_rest_time"), self.rapier_rest_time, "s")?;
        non_negative(&key("rapier_damping"), self.rapier_damping, "1/s")?;
        in_range(
            &key("rapier_damping"),
            self.rapier_damping,
            (0.0, MAX_RAPIER_DAMPING),
            "1/s",
        )
    }
}

impl Default for DepositParams {
    fn default() -> Self {
        Self {
            engine: DepositEngine::Rapier,
            max_time: 5.0,
            kinetic_energy_ratio: 1e-6,
            unbalanced_force_ratio: 0.01,
            check_every: 2e-3,
            rapier_dt: 5e-4,
            rapier_max_time: 10.0,
            rapier_rest_speed: 2e-3,
            rapier_rest_time: 0.05,
            rapier_damping: 0.0,
            vtk_every: 0,
        }
    }
}

/// A deposit run (`shellcrush deposit`). `contact.sector.mu` is the deposit friction mu_shell (the paper
/// tunes density with it: 0.08 for its dense sample), `contact.wall.mu` the wall friction (0).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct DepositConfig {
    /// Tube geometry (default: the paper's oedometer shell, 17 x 17 mm).
    pub tube: TubeGeometry,
    /// The cell.
    pub cell: CellConfig,
    /// The initial grid.
    pub packing: PackingConfig,
    /// Settling.
    pub deposit: DepositParams,
    /// Link stiffnesses (links cannot break during a deposit; strengths are ignored).
    pub links: LinkConfig,
    /// Contact laws (default: the paper's, normal damping 95 % of critical); `mu` are the deposit frictions.
    pub contact: ContactsConfig,
    /// Engine settings (default: gravity -9.81 m/s^2 along z, Cundall damping 0.3 as in the paper).
    pub engine: EngineConfig,
}

impl Default for DepositConfig {
    fn default() -> Self {
        Self {
            tube: oedometer_shell(),
            cell: CellConfig::default(),
            packing: PackingConfig::default(),
            deposit: DepositParams::default(),
            links: LinkConfig::default(),
            contact: ContactsConfig::packing(0.08, 0.0),
            engine: EngineConfig {
                gravity: [0.0, 0.0, -9.81],
                cundall_damping: PACKING_CUNDALL_DAMPING,
                ..EngineConfig::default()
            },
        }
    }
}

impl DepositConfig {
    fn model(&self) -> Model<'_> {
        Model::new(&self.tube, &self.links, &self.contact, &self.engine)
    }

    /// Checks every value; one line naming the key.
    pub fn validate(&self) -> Result<EngineParams, String> {
        let params = self.model().engine_params_for_tube_bodies()?;
        positive("cell.diameter", self.cell.diameter, "m")?;
        if self.cell.diameter > MAX_CELL_DIAMETER {
            return Err(format!(
                "cell.diameter = {} m is beyond {MAX_CELL_DIAMETER} m: lengths are in metres (the paper's cell is 0.35)",
                crate::config::shown(self.cell.diameter)
            ));
        }
        non_negative("cell.gap", self.cell.gap, "m")?;
        if self.cell.gap >= self.cell.diameter / 2.0 {
            return Err(format!(
                "cell.gap = {} m leaves no room in a cell of diameter {} m: the gap is between the grid's spheres and the wall",
                crate::config::shown(self.cell.gap),
                crate::config::shown(self.cell.diameter)
            ));
        }
        if self.packing.tubes == 0 {
            return Err("packing.tubes must be >= 1".into());
        }
        let sectors_per_tube = self.tube.n_circ.saturating_mul(self.tube.n_axial) as u64;
        crate::memory::fits(
            "packing.tubes",
            self.packing.tubes as u64,
            sectors_per_tube.saturating_mul(crate::memory::BYTES_PER_SECTOR),
            "tubes",
        )?;
        let p = &self.packing;
        if !(p.tolerance_deg >= 0.0 && p.tolerance_deg <= 90.0) {
            return Err(format!(
                "packing.tolerance_deg = {} must be in [0, 90]",
                crate::config::shown(p.tolerance_deg)
            ));
        }
        if !(0.0..=1.0).contains(&p.fraction) {
            return Err(format!(
                "packing.fraction = {} must be in [0, 1]",
                crate::config::shown(p.fraction)
            ));
        }
        non_negative("packing.shaking_speed", p.shaking_speed, "m/s")?;
        in_range(
            "packing.shaking_speed",
            p.shaking_speed,
            (0.0, crate::config::MAX_PLATE_VELOCITY),
            "m/s",
        )?;
        self.deposit.validate("deposit")?;
        if !(params.gravity.length() > 0.0) {
            return Err("engine.gravity must not be zero for a deposit".into());
        }
        // The cell stands on its floor at z = 0, open (or lidded) at the top.
        if !(params.gravity.z < 0.0 && params.gravity.x == 0.0 && params.gravity.y == 0.0) {
            return Err(format!(
                "engine.gravity = {:?} m/s^2 must point down, along -z, for a deposit (the cell's floor is at z = 0): e.g. [0.0, 0.0, -9.81]",
                params.gravity.to_array()
            ));
        }
        // The grid of the first poses fits the cell (it costs microseconds; a cell too small is
        // refused before the output directory is made).
        initial_poses(self).map_err(|e| e.to_string())?;
        Ok(params)
    }
}

/// How the Rapier settle went.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct RapierSummary {
    /// Simulated time, s.
    pub time_s: f64,
    /// Rapier steps.
    pub steps: usize,
    /// Whether every tube came to rest (else the DEM relaxation went on from where it stopped).
    pub settled: bool,
}

/// What a deposit produced (summary.json).
#[derive(Clone, Debug, Serialize)]
pub struct DepositSummary {
    /// Engine of the fall.
    pub engine: DepositEngine,
    /// Number of tubes.
    pub n_tubes: usize,
    /// Cell inner radius, m.
    pub cell_radius_m: f64,
    /// Height of the packing (highest sector point above the bottom), m.
    pub height_m: f64,
    /// Number density n, tubes per m^3 of the cylinder up to the packing height.
    pub number_density_per_m3: f64,
    /// Void ratio e, modified void ratio e*, coordination.
    pub packing: PackingState,
    /// Tube-scale void ratio E0 of the model.
    pub tube_void_ratio: f64,
    /// Orientation statistics of the tube axes.
    pub orientation: OrientationStats,
    /// Density of |cos alpha| in 10 bins: (bin centre, density).
    pub abs_cos_pdf: Vec<(f64, f64)>,
    /// The Rapier settle, when that engine was used.
    pub rapier: Option<RapierSummary>,
    /// DEM: simulated time, s.
    pub dem_time_s: f64,
    /// DEM steps.
    pub dem_steps: u64,
    /// DEM step, s.
    pub dt_s: f64,
    /// Criterion values at the end.
    pub kinetic_energy_ratio: f64,
    /// Unbalanced force ratio at the end.
    pub unbalanced_force_ratio: f64,
    /// Wall-clock time, s.
    pub wall_time_s: f64,
}

/// Grid nodes and orientations of the initial state, and the bounding radius of a tube.
pub fn initial_poses(cfg: &DepositConfig) -> Result<(Vec<(DQuat, DVec3)>, f64), RunError> {
    let sector = cfg.tube.sector_body()?;
    let reach = cfg
        .tube
        .placements(&sector, 0.0)
        .iter()
        .flat_map(|p| {
            sector
                .shape
                .vertices
                .iter()
                .map(move |v| (p.position + p.orientation * *v).length())
        })
        .fold(0.0, f64::max)
        + cfg.tube.sphere_radius;
    let radius = cfg.cell.diameter / 2.0;
    let gap = cfg.cell.gap;
    let nodes = cylindrical_grid(cfg.packing.tubes, radius, 0.0, reach, 2.0 * reach + gap, gap)
        .ok_or_else(|| {
            RunError::Config(format!(
                "cell.diameter = {} m is too small for a tube of bounding diameter {:.4} m plus 2 x cell.gap",
                cfg.cell.diameter,
                2.0 * reach
            ))
        })?;
    let mut rng = StdRng::seed_from_u64(cfg.packing.seed);
    let p = &cfg.packing;
    let poses = nodes
        .into_iter()
        .map(|n| {
            let q = draw_orientation(
                p.orientation,
                p.tolerance_deg.to_radians(),
                p.fraction,
                &mut rng,
            );
            (q, n)
        })
        .collect();
    Ok((poses, reach))
}

/// Runs a deposit to its end; writes sample.json and summary.json into `out` when given.
pub fn run(
    cfg: &DepositConfig,
    out: Option<&Path>,
    progress: bool,
) -> Result<(Sample, DepositSummary), RunError> {
    let opts = RunOptions {
        progress,
        ..RunOptions::default()
    };
    Ok(run_with(cfg, out, &opts)?.finished("a deposit"))
}

/// Runs a deposit, or resumes it from the checkpoint in `out` with `opts.resume`; writes sample.json
/// and summary.json into `out` when given, or stops as `opts` asks after writing a checkpoint into
/// `out` (see [`settle_poses`]).
pub fn run_with(
    cfg: &DepositConfig,
    out: Option<&Path>,
    opts: &RunOptions,
) -> Result<RunEnd<(Sample, DepositSummary)>, RunError> {
    let params = cfg.validate().map_err(RunError::Config)?;
    let started = Instant::now();
    let (poses, reach) = initial_poses(cfg)?;
    let top_node = poses.iter().map(|p| p.1.z).fold(0.0, f64::max);
    let lid = cfg.cell.lid.then_some(top_node + reach + cfg.cell.gap);
    let mut rng = StdRng::seed_from_u64(cfg.packing.seed ^ 0x0053_4841_4b45);
    let velocities: Vec<DVec3> = (0..poses.len())
        .map(|_| {
            let z: f64 = rand::Rng::random_range(&mut rng, -1.0..=1.0);
            let a: f64 = rand::Rng::random_range(&mut rng, 0.0..std::f64::consts::TAU);
            let s = (1.0 - z * z).sqrt();
            DVec3::new(s * a.cos(), s * a.sin(), z) * cfg.packing.shaking_speed
        })
        .collect();
    let settled = settle_poses(
        &SettleInput {
            tube: &cfg.tube,
            params,
            contact: &cfg.contact,
            settle: &cfg.deposit,
            cell: Cell {
                radius: cfg.cell.diameter / 2.0,
                bottom: 0.0,
                lid,
            },
            wall_tolerance: 0.0,
            poses,
            velocities,
            section: "deposit",
            provenance: serde_json::json!({ "command": "deposit", "config": cfg, "program_version": env!("CARGO_PKG_VERSION") }),
        },
        out,
        opts,
        started,
    )?;
    let settled = match settled {
        RunEnd::Finished(settled) => settled,
        RunEnd::Stopped { steps } => return Ok(RunEnd::Stopped { steps }),
    };
    if let Some(dir) = out {
        ensure_dir(dir)?;
        settled.sample.write(&dir.join("sample.json"))?;
        write_json_atomic(&dir.join("summary.json"), &settled.summary)?;
        SettleCheckpoint::remove(dir)?;
    }
    Ok(RunEnd::Finished((settled.sample, settled.summary)))
}

/// Tubes at given poses to settle in a cell: the part of a deposit after the placement, shared by
/// `deposit` (grid poses, shaking velocities) and `import-shells` (detected poses, at rest).
pub struct SettleInput<'a> {
    /// Tube geometry.
    pub tube: &'a TubeGeometry,
    /// Engine parameters of the DEM stage; their gravity is also Rapier's (zero: no gravity, and the
    /// criterion's scales use 9.81 m/s^2, see [`settle_poses`]).
    pub params: EngineParams,
    /// Contact laws (Rapier takes the frictions).
    pub contact: &'a ContactsConfig,
    /// Settling settings: engine, criterion, Rapier settings, ParaView snapshots.
    pub settle: &'a DepositParams,
    /// The cell: radius, bottom and optional lid; every tube must start inside it, within `wall_tolerance`.
    pub cell: Cell,
    /// How far a tube may start beyond the cell's walls, m (0 for a deposit; an imported packing's tubes
    /// may rest on its walls with the small overlaps of a static packing). Rapier's cell is widened by it,
    /// the DEM engine's walls are the true ones.
    pub wall_tolerance: f64,
    /// (rotation, translation) of every tube from its own frame (TubeGeometry's: axis z, centre at the origin).
    pub poses: Vec<(DQuat, DVec3)>,
    /// Initial velocity of every tube, m/s.
    pub velocities: Vec<DVec3>,
    /// Config section of `settle` (named in errors) and name of the ParaView series (`DIR/NAME.pvd`).
    pub section: &'a str,
    /// The sample's provenance.
    pub provenance: serde_json::Value,
}

/// What [`settle_poses`] produced.
pub struct Settled {
    /// The sample in static equilibrium (cell top at the packing's top).
    pub sample: Sample,
    /// Packing statistics and how the settling went.
    pub summary: DepositSummary,
}

/// Settles tubes from given poses: Rapier (with `settle.engine = rapier`), then the DEM engine with
/// unbreakable links until the equilibrium criterion holds. With zero gravity the kinetic energy scale
/// uses g = 9.81 m/s^2 and the unbalanced force ratio is taken over the weight of a sector at that g
/// (the interaction forces that normally scale it vanish when the tubes come apart).
///
/// When `opts` may stop it (or resumes it), it keeps a checkpoint in `out` (see [`checkpoint`]):
/// written when the Rapier fall ends, every [`CHECKPOINT_INTERVAL`] of wall time at a criterion
/// check, and when `opts` asks it to stop, which it does after the current DEM step and returns
/// [`RunEnd::Stopped`]; a stop asked during the Rapier fall abandons the fall, writing nothing (see
/// [`rapier_fall`]), and returns [`RunEnd::Stopped`] at step 0. A new settling that keeps checkpoints removes the
/// sample.json and summary.json of an earlier one in `out` when it writes its first checkpoint. With
/// `opts.resume` it goes on from the checkpoint exactly: the resumed run takes its criterion checks at
/// the same steps. The caller removes the checkpoint once the sample is written.
pub fn settle_poses(
    input: &SettleInput,
    out: Option<&Path>,
    opts: &RunOptions,
    started: Instant,
) -> Result<RunEnd<Settled>, RunError> {
    let SettleInput {
        tube,
        params,
        settle: d,
        ..
    } = input;
    let gravity = params.gravity.length();
    let g_scale = if gravity > 0.0 { gravity } else { 9.81 };
    let (checkpoint_dir, resumed) = resume_point(input, out, opts)?;
    let mut status = StatusLine::new(opts.progress, None, "{spinner} {msg}", "");
    let (poses, initial_velocity, rapier, wall_before) = match &resumed {
        Some(cp) => (
            cp.poses.clone(),
            cp.velocities.clone(),
            cp.rapier,
            cp.wall_time_s,
        ),
        None if d.engine == DepositEngine::Rapier => {
            let Some((poses, velocities, rapier)) = rapier_fall(input, opts, &mut status)? else {
                return Ok(RunEnd::Stopped { steps: 0 });
            };
            (poses, velocities, rapier, 0.0)
        }
        None => (input.poses.clone(), input.velocities.clone(), None, 0.0),
    };
    let (mut engine, layout) = dem_engine(input, &poses, &initial_velocity)?;
    if let (Some(cp), Some(dir)) = (&resumed, checkpoint_dir) {
        cp.check_steps(dir, engine.dt(), d.max_time, d.check_every)?;
        engine.restore(&cp.state)?;
    }
    let n = layout.sectors_per_tube();
    let tube_mass = engine.bodies().mass[..n].iter().sum::<f64>();
    let energy_scale = layout.n_tubes as f64 * tube_mass * g_scale * tube.outer_diameter;
    let sector_weight = tube_mass / n as f64 * g_scale;
    // Snapshots written after the checkpoint are written again by the resumed run.
    let mut snapshots = Snapshots::open(
        out,
        input.section,
        d.vtk_every,
        resumed.as_ref().map(|_| engine.time()),
    )?;
    let mut checkpoints = Checkpoints {
        dir: checkpoint_dir,
        provenance: &input.provenance,
        poses: &poses,
        velocities: &initial_velocity,
        rapier,
        wall_before,
        started,
        last: Instant::now(),
    };
    if resumed.is_none() {
        snapshots.write(&engine)?;
        // The Rapier fall is done: a resume does not make it again.
        checkpoints.write(&engine)?;
        let steps = engine.counters().steps;
        if opts.stop_now(steps) {
            status.finish();
            return Ok(RunEnd::Stopped { steps });
        }
    }
    let Some(criterion) = relax(
        &mut engine,
        input,
        &mut snapshots,
        &mut status,
        (energy_scale, sector_weight),
        opts,
        &mut checkpoints,
    )?
    else {
        status.finish();
        return Ok(RunEnd::Stopped {
            steps: engine.counters().steps,
        });
    };
    status.finish();
    snapshots.write_final(&engine)?;
    let wall_time_s = wall_before + started.elapsed().as_secs_f64();
    Ok(RunEnd::Finished(settled(
        &engine,
        &layout,
        input,
        rapier,
        criterion,
        wall_time_s,
    )))
}

/// Where a settling keeps its checkpoint (only one that may stop or resume keeps one), and the
/// checkpoint it resumes from. A new settling removes what an earlier one left there.
fn resume_point<'o>(
    input: &SettleInput,
    out: Option<&'o Path>,
    opts: &RunOptions,
) -> Result<(Option<&'o Path>, Option<SettleCheckpoint>), RunError> {
    let checkpoint_dir = match out {
        _ if !(opts.resume || opts.may_stop()) => None,
        Some(dir) => Some(dir),
        None => {
            return Err(RunError::Config(format!(
                "{}: resuming or stopping a settling needs an output directory for its checkpoint",
                input.section
            )));
        }
    };
    let resumed = match checkpoint_dir.filter(|_| opts.resume) {
        Some(dir) => Some(SettleCheckpoint::read(
            dir,
            &input.provenance,
            input.poses.len(),
        )?),
        None => None,
    };
    if let Some(dir) = checkpoint_dir {
        // Made now, so that a settling stopped during its fall still has its run record there.
        ensure_dir(dir)?;
        if !opts.resume {
            // What an earlier settling left here is not this one's: a resume must not take its
            // sample for this settling's, finished, nor go on from its checkpoint.
            SettleCheckpoint::remove_earlier(dir)?;
        }
    }
    Ok((checkpoint_dir, resumed))
}

/// The DEM engine of the settling: the tubes at `poses` moving at `velocities`, links unbreakable,
/// in the cell's walls (bottom, side, optional lid).
fn dem_engine(
    input: &SettleInput,
    poses: &[(DQuat, DVec3)],
    velocities: &[DVec3],
) -> Result<(Engine, TubeLayout), RunError> {
    let cell = &input.cell;
    // Links hold during the deposit.
    let mut unbreakable = StrengthModel::Uniform(LinkStrength {
        normal: f64::INFINITY,
        tangential: f64::INFINITY,
    });
    let PackingScene { mut scene, layout } = tube_scene(input.tube, poses, &mut unbreakable)?;
    let n = layout.sectors_per_tube();
    for (i, b) in scene.bodies.iter_mut().enumerate() {
        b.velocity = velocities[i / n];
    }
    scene
        .walls
        .extend(Wall::cell_floor_and_side(cell.radius, cell.bottom));
    if let Some(z) = cell.lid {
        scene
            .walls
            .push(Wall::plane("lid", DVec3::Z * z, -DVec3::Z));
    }
    Ok((Engine::new(scene, input.params.clone())?, layout))
}

/// The settled sample (its cell's top at the packing's highest sector point) and its summary;
/// `(ke_ratio, ufr)` are the criterion's last values.
fn settled(
    engine: &Engine,
    layout: &TubeLayout,
    input: &SettleInput,
    rapier: Option<RapierSummary>,
    (ke_ratio, ufr): (f64, f64),
    wall_time_s: f64,
) -> Settled {
    let tube = input.tube;
    let (radius, bottom) = (input.cell.radius, input.cell.bottom);
    let b = engine.bodies();
    let r = tube.sphere_radius;
    let mut top = bottom;
    for i in 0..b.len() {
        for v in &engine.shapes()[b.shape[i] as usize].vertices {
            top = top.max((b.position[i] + b.orientation[i] * *v).z + r);
        }
    }
    let cell = CellGeometry {
        radius,
        bottom,
        top,
    };
    let state = engine.state().without_walls();
    let sample = Sample {
        format: crate::io::sample::SAMPLE_FORMAT.into(),
        version: crate::io::sample::SAMPLE_VERSION,
        tube: tube.clone(),
        cell: Some(cell),
        walls: Vec::new(),
        sector_mass: None,
        n_tubes: layout.n_tubes,
        provenance: input.provenance.clone(),
        state,
    };
    let axes = intact_tube_axes(engine, layout);
    let volume = cell.volume_to(top);
    let summary = DepositSummary {
        engine: input.settle.engine,
        n_tubes: layout.n_tubes,
        cell_radius_m: radius,
        height_m: top - bottom,
        number_density_per_m3: layout.n_tubes as f64 / volume,
        packing: measure(engine, layout, volume),
        tube_void_ratio: layout.tube_void_ratio(),
        orientation: orientation_stats(&axes, DVec3::Z),
        abs_cos_pdf: abs_cos_pdf(&axes, DVec3::Z, 10),
        rapier,
        dem_time_s: engine.time(),
        dem_steps: engine.counters().steps,
        dt_s: engine.dt(),
        kinetic_energy_ratio: ke_ratio,
        unbalanced_force_ratio: ufr,
        wall_time_s,
    };
    Settled { sample, summary }
}

/// Regular checkpoints of a settling: at most this much wall time of relaxation is lost to a kill.
/// (Wall time, not steps: a checkpoint changes no output, and a 2,000-tube check block takes about
/// half a minute.)
pub const CHECKPOINT_INTERVAL: std::time::Duration = std::time::Duration::from_secs(600);

/// Writes a settling's checkpoints (nothing without an output directory).
struct Checkpoints<'a> {
    dir: Option<&'a Path>,
    provenance: &'a serde_json::Value,
    poses: &'a [(DQuat, DVec3)],
    velocities: &'a [DVec3],
    rapier: Option<RapierSummary>,
    /// Wall time of the invocations before this one, s.
    wall_before: f64,
    /// When this invocation started.
    started: Instant,
    /// When the last checkpoint was written.
    last: Instant,
}

impl Checkpoints<'_> {
    fn write(&mut self, engine: &Engine) -> Result<(), RunError> {
        if let Some(dir) = self.dir {
            ensure_dir(dir)?;
            SettleCheckpoint::new(
                self.provenance.clone(),
                self.poses.to_vec(),
                self.velocities.to_vec(),
                self.rapier,
                self.wall_before + self.started.elapsed().as_secs_f64(),
                engine.state(),
            )
            .write(dir)?;
        }
        self.last = Instant::now();
        Ok(())
    }

    fn due(&self) -> bool {
        self.dir.is_some() && self.last.elapsed() >= CHECKPOINT_INTERVAL
    }
}

/// A fall's poses, velocities (zero) and summary.
type Fallen = (Vec<(DQuat, DVec3)>, Vec<DVec3>, Option<RapierSummary>);

/// The Rapier fall of the rigid tubes from their grid poses (the cell widened by the wall tolerance):
/// the poses it ends in, zero velocities, and its summary. None when `opts` asked for a stop by the
/// clock or a signal during the fall (its step count asks for none: it counts DEM steps), which is
/// then abandoned: it keeps no checkpoint, and the next run makes it again from the start.
fn rapier_fall(
    input: &SettleInput,
    opts: &RunOptions,
    status: &mut StatusLine,
) -> Result<Option<Fallen>, RunError> {
    let (d, cell) = (input.settle, input.cell);
    let model = RigidTubeModel::new(input.tube, 0.0).map_err(RunError::Config)?;
    let initial: Vec<TubePose> = input
        .poses
        .iter()
        .zip(&input.velocities)
        .map(|(&(q, x), &v)| TubePose {
            position: x,
            orientation: q,
            velocity: v,
            angular_velocity: DVec3::ZERO,
        })
        .collect();
    let rp = RapierSettleParams {
        friction: input.contact.sector.mu,
        wall_friction: input.contact.wall.mu,
        dt: d.rapier_dt,
        gravity: input.params.gravity,
        max_time: d.rapier_max_time,
        rest_speed: d.rapier_rest_speed,
        rest_time: d.rapier_rest_time,
        damping: d.rapier_damping,
        ..RapierSettleParams::default()
    };
    let tol = input.wall_tolerance;
    let widened = Cell {
        radius: cell.radius + tol,
        bottom: cell.bottom - tol,
        lid: cell.lid.map(|z| z + tol),
    };
    let keep_going = || {
        !(opts.stop_at.is_some_and(|t| Instant::now() >= t)
            || opts.stop_flag.is_some_and(|f| f.load(Ordering::Relaxed)))
    };
    let report = rapier_settle::settle(
        &model,
        &widened,
        &initial,
        &rp,
        &mut |t, ke| {
            status.update(
                format!("rapier settle: t = {t:.3} s, kinetic energy {ke:.3e} J"),
                None,
            );
        },
        &keep_going,
    )
    .map_err(RunError::Config)?;
    let Some(report) = report else {
        status.finish();
        return Ok(None);
    };
    let poses: Vec<(DQuat, DVec3)> = report
        .poses
        .iter()
        .map(|p| (p.orientation, p.position))
        .collect();
    let velocities = vec![DVec3::ZERO; poses.len()];
    let summary = RapierSummary {
        time_s: report.time,
        steps: report.steps,
        settled: report.settled,
    };
    Ok(Some((poses, velocities, Some(summary))))
}

/// The DEM relaxation: steps in blocks of `check_every` until the kinetic energy (over
/// `energy_scale`) and the unbalanced force ratio (without gravity: the mean unbalanced force over
/// `sector_weight`) are below their bounds; (KE ratio, unbalanced force ratio) at the end. None:
/// stopped after a step as `opts` asked, after writing a checkpoint.
fn relax(
    engine: &mut Engine,
    input: &SettleInput,
    snapshots: &mut Snapshots,
    status: &mut StatusLine,
    (energy_scale, sector_weight): (f64, f64),
    opts: &RunOptions,
    checkpoints: &mut Checkpoints,
) -> Result<Option<(f64, f64)>, RunError> {
    let d = input.settle;
    let gravity = input.params.gravity.length();
    let check_steps = ((d.check_every / engine.dt()).ceil() as u64).max(1);
    loop {
        // A run resumed from a stop between two checks finishes that block: the checks stay at the
        // steps of the run done in one go.
        let to_check = check_steps - engine.counters().steps % check_steps;
        for _ in 0..to_check {
            engine.step();
            snapshots.observe(engine)?;
            if opts.stop_now(engine.counters().steps) {
                checkpoints.write(engine)?;
                return Ok(None);
            }
        }
        let ke = engine.kinetic_energy() / energy_scale;
        let ufr = if gravity > 0.0 {
            engine.unbalanced_force_ratio()
        } else {
            engine.mean_unbalanced_force() / sector_weight
        };
        status.update(
            format!(
                "DEM settle: t = {:.4} s, KE ratio {ke:.2e}, unbalanced force ratio {ufr:.2e}",
                engine.time()
            ),
            None,
        );
        if ke < d.kinetic_energy_ratio && ufr < d.unbalanced_force_ratio {
            return Ok(Some((ke, ufr)));
        }
        if engine.time() >= d.max_time {
            status.finish();
            return Err(RunError::Runtime(format!(
                "the packing did not reach equilibrium within {}.max_time = {} s (KE ratio {ke:.2e}, unbalanced force ratio {ufr:.2e}): raise {0}.max_time or engine.cundall_damping",
                input.section, d.max_time
            )));
        }
        if checkpoints.due() {
            checkpoints.write(engine)?;
        }
    }
}
