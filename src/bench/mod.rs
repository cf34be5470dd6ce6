//! `shellcrush bench`: the project's own performance benchmark.
//!
//! Each scene ([`SceneKind`] x [`Bonds`]) is prepared once (deposit cached, pre-load run), then for each
//! thread count a fresh engine is built in the same state, warmed up, and timed over several repeats of
//! a fixed number of steps; the median repeat is reported in one line, in the style of LAMMPS'
//! performance line. The step is the oedometer's (or the URC's): the top plate keeps moving down.

pub mod projection;
pub mod scenes;
pub mod state;

pub use scenes::{Bonds, PreparedScene, SceneKind};
pub use state::{StateBenchOptions, run_states};

use crate::engine::Engine;
use crate::engine::counters::Counters;
use crate::protocols::RunError;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// What to run.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Scenes.
    pub scenes: Vec<SceneKind>,
    /// Link states.
    pub bonds: Vec<Bonds>,
    /// Thread counts.
    pub threads: Vec<usize>,
    /// Steps per timed repeat (None: the scene's default).
    pub steps: Option<u64>,
    /// Timed repeats; the median is reported.
    pub repeats: usize,
    /// Untimed steps before the first repeat.
    pub warmup: u64,
    /// Where deposits are cached.
    pub cache: PathBuf,
}

/// One measurement: a scene, a link state, a thread count.
#[derive(Clone, Debug, Serialize)]
pub struct BenchRecord {
    /// Scene name, or the run directory of a real state.
    pub scene: String,
    /// Links intact or broken (a scene's; a real state has its own mix).
    pub bonds: Option<Bonds>,
    /// The run state resumed, for a record of `bench --state`.
    pub state: Option<state::StateOf>,
    /// Worker threads.
    pub threads: usize,
    /// Rigid bodies (sectors).
    pub bodies: usize,
    /// Links of holding interfaces.
    pub links: usize,
    /// Sub-contacts carrying a force at the end of the median repeat.
    pub active_sub_contacts: usize,
    /// Neighbour-list entries: feature pairs in the sub-contact list (sector-sector and wall).
    pub neighbour_entries: usize,
    /// Body pairs in the neighbour list.
    pub neighbour_body_pairs: usize,
    /// Steps per repeat.
    pub steps: u64,
    /// Repeats timed.
    pub repeats: usize,
    /// Time step, s.
    pub dt_s: f64,
    /// Wall time of the median repeat, s.
    pub wall_s: f64,
    /// Median time per step, ms.
    pub ms_per_step: f64,
    /// Fastest and slowest repeat, ms per step.
    pub ms_per_step_range: (f64, f64),
    /// Steps per second.
    pub steps_per_s: f64,
    /// Simulated seconds per wall-clock second (dt times steps per second): what a run's length
    /// depends on, as much through dt as through the cost of a step.
    pub simulated_s_per_wall_s: f64,
    /// Bodies times steps per second.
    pub body_steps_per_s: f64,
    /// Neighbour-list entries times steps per second.
    pub entry_steps_per_s: f64,
    /// Active sub-contacts times steps per second.
    pub sub_contact_steps_per_s: f64,
    /// Share of the median repeat's time spent in neighbour-list rebuilds.
    pub rebuild_share: f64,
    /// Full rebuilds in the median repeat.
    pub rebuilds: u64,
    /// Refreshes of the lists of the bodies that moved, in the median repeat.
    pub partial_rebuilds: u64,
    /// Refreshes of the wall contacts after a wall moved, in the median repeat.
    pub wall_refreshes: u64,
    /// Milliseconds per step and stage in the median repeat.
    pub stage_ms_per_step: std::collections::BTreeMap<String, f64>,
    /// Heap bytes of the engine (state and lists).
    pub engine_bytes: usize,
    /// Engine bytes per body.
    pub bytes_per_body: f64,
    /// Speed-up over the 1-thread record of the same scene, when there is one.
    pub speedup: Option<f64>,
    /// Parallel efficiency, speed-up over threads.
    pub parallel_efficiency: Option<f64>,
    /// Parallel efficiency per stage: its 1-thread time over this record's, over threads.
    pub stage_parallel_efficiency: Option<std::collections::BTreeMap<String, f64>>,
}

/// The machine the benchmark ran on.
#[derive(Clone, Debug, Serialize)]
pub struct Machine {
    /// CPU model (from /proc/cpuinfo, when readable).
    pub cpu: String,
    /// Logical cores available to the process.
    pub cores: usize,
    /// Peak resident memory of the process at the end, bytes (from /proc/self/status, when readable).
    pub peak_rss_bytes: Option<u64>,
}

impl Machine {
    /// Describes this machine.
    pub fn here() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|t| {
                t.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split(':').nth(1))
                    .map(|s| s.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        Self {
            cpu,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            peak_rss_bytes: crate::io::run_record::peak_rss_bytes(),
        }
    }
}

/// The whole report (`--json`).
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Where it ran.
    pub machine: Machine,
    /// One record per scene (or run state), link state and thread count.
    pub records: Vec<BenchRecord>,
    /// The projected wall time of a whole run (`--project`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub projection: Option<projection::Projection>,
}

/// Times one prepared scene on `threads` threads.
pub fn measure(
    scene: &PreparedScene,
    threads: usize,
    opts: &BenchOptions,
) -> Result<BenchRecord, RunError> {
    pool_of(threads)?.install(|| {
        let mut engine = scene.engine()?;
        for _ in 0..opts.warmup {
            engine.step();
        }
        let steps = opts.steps.unwrap_or(scene.kind.default_steps()).max(1);
        let repeats: Vec<Repeat> = (0..opts.repeats.max(1))
            .map(|_| Repeat::time(&mut engine, steps))
            .collect();
        let mut r = BenchRecord::of(&engine, threads, steps, repeats);
        r.scene = scene.kind.name().to_string();
        r.bonds = Some(scene.bonds);
        Ok(r)
    })
}

/// A pool of `threads` worker threads.
fn pool_of(threads: usize) -> Result<rayon::ThreadPool, RunError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| RunError::Config(format!("cannot start {threads} threads: {e}")))
}

#[derive(Clone)]
struct Repeat {
    wall_s: f64,
    rebuild_s: f64,
    rebuilds: u64,
    partial_rebuilds: u64,
    wall_refreshes: u64,
    stage_ms: std::collections::BTreeMap<String, f64>,
}

impl Repeat {
    fn time(engine: &mut Engine, steps: u64) -> Self {
        let before = engine.counters().clone();
        let t0 = Instant::now();
        for _ in 0..steps {
            engine.step();
        }
        Self::of(
            &engine.counters().since(&before),
            t0.elapsed().as_secs_f64(),
        )
    }

    /// The repeat whose engine counted `counters` in `wall_s` seconds.
    fn of(counters: &Counters, wall_s: f64) -> Self {
        Self {
            wall_s,
            rebuild_s: counters.rebuild.as_secs_f64(),
            rebuilds: counters.rebuilds,
            partial_rebuilds: counters.partial_rebuilds,
            wall_refreshes: counters.wall_refreshes,
            stage_ms: counters.stage_ms(),
        }
    }
}

impl BenchRecord {
    /// The record of `repeats` (at least one) of `steps` steps each on `threads` threads, whose engine
    /// is now `engine`; the median repeat is reported. Scene and link state are left blank.
    fn of(engine: &Engine, threads: usize, steps: u64, mut repeats: Vec<Repeat>) -> Self {
        repeats.sort_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
        let median = repeats[repeats.len() / 2].clone();
        let per_step = |s: f64| s / steps as f64;
        let entries = engine.listed_contacts() + engine.wall_contacts().len();
        let active = engine.contacts().iter().filter(|c| c.overlap > 0.0).count()
            + engine
                .wall_contacts()
                .iter()
                .filter(|c| c.overlap > 0.0)
                .count();
        let bodies = engine.bodies().len();
        let rate = steps as f64 / median.wall_s;
        let bytes = engine.memory_bytes();
        BenchRecord {
            scene: String::new(),
            bonds: None,
            state: None,
            threads,
            bodies,
            links: engine.links().len(),
            active_sub_contacts: active,
            neighbour_entries: entries,
            neighbour_body_pairs: engine.neighbour_pairs(),
            steps,
            repeats: repeats.len(),
            dt_s: engine.dt(),
            wall_s: median.wall_s,
            ms_per_step: per_step(median.wall_s) * 1e3,
            ms_per_step_range: (
                per_step(repeats[0].wall_s) * 1e3,
                per_step(repeats[repeats.len() - 1].wall_s) * 1e3,
            ),
            steps_per_s: rate,
            simulated_s_per_wall_s: rate * engine.dt(),
            body_steps_per_s: rate * bodies as f64,
            entry_steps_per_s: rate * entries as f64,
            sub_contact_steps_per_s: rate * active as f64,
            rebuild_share: median.rebuild_s / median.wall_s,
            rebuilds: median.rebuilds,
            partial_rebuilds: median.partial_rebuilds,
            wall_refreshes: median.wall_refreshes,
            stage_ms_per_step: median
                .stage_ms
                .iter()
                .map(|(k, v)| (k.clone(), v / steps as f64))
                .collect(),
            engine_bytes: bytes,
            bytes_per_body: bytes as f64 / bodies as f64,
            speedup: None,
            parallel_efficiency: None,
            stage_parallel_efficiency: None,
        }
    }

    /// Fills the speed-up and the parallel efficiencies (whole step and per stage) against `one_thread`,
    /// the 1-thread record of the same scene or state.
    fn compare_with(&mut self, one_thread: &BenchRecord) {
        let threads = self.threads as f64;
        self.speedup = Some(one_thread.ms_per_step / self.ms_per_step);
        self.parallel_efficiency = Some(one_thread.ms_per_step / self.ms_per_step / threads);
        self.stage_parallel_efficiency = Some(
            self.stage_ms_per_step
                .iter()
                .filter(|(_, ms)| **ms > 0.0)
                .filter_map(|(k, ms)| {
                    let t1 = one_thread.stage_ms_per_step.get(k)?;
                    Some((k.clone(), t1 / ms / threads))
                })
                .collect(),
        );
    }

    /// The performance line.
    pub fn line(&self) -> String {
        let mut s = format!(
            "{}{} | threads {} | bodies {} | links {} | active sub-contacts {} | neighbour entries {} ({} body pairs) | {} x {} steps, dt {:.3e} s | median {:.3} s | {:.3} ms/step [{:.3}-{:.3}] | {:.1} steps/s | {:.3e} simulated s/wall s | {:.3e} body-steps/s | {:.3e} sub-contact-steps/s | {:.3e} entry-steps/s | rebuild {:.1} % ({} rebuilds, {} refreshes, {} wall refreshes) | {:.0} B/body",
            self.scene,
            match self.bonds {
                Some(Bonds::Intact) => " intact",
                Some(Bonds::Broken) => " broken",
                None => "",
            },
            self.threads,
            self.bodies,
            self.links,
            self.active_sub_contacts,
            self.neighbour_entries,
            self.neighbour_body_pairs,
            self.repeats,
            self.steps,
            self.dt_s,
            self.wall_s,
            self.ms_per_step,
            self.ms_per_step_range.0,
            self.ms_per_step_range.1,
            self.steps_per_s,
            self.simulated_s_per_wall_s,
            self.body_steps_per_s,
            self.sub_contact_steps_per_s,
            self.entry_steps_per_s,
            self.rebuild_share * 100.0,
            self.rebuilds,
            self.partial_rebuilds,
            self.wall_refreshes,
            self.bytes_per_body,
        );
        if let (Some(x), Some(e)) = (self.speedup, self.parallel_efficiency) {
            s += &format!(" | {x:.2}x vs 1 thread ({:.0} % efficiency)", e * 100.0);
        }
        s
    }

    /// Stage breakdown, ms per step (with each stage's parallel efficiency when known).
    pub fn stages(&self) -> String {
        let parts: Vec<String> = self
            .stage_ms_per_step
            .iter()
            .map(|(k, v)| {
                match self
                    .stage_parallel_efficiency
                    .as_ref()
                    .and_then(|e| e.get(k))
                {
                    Some(e) => format!("{k} {v:.3} ({:.0} %)", e * 100.0),
                    None => format!("{k} {v:.3}"),
                }
            })
            .collect();
        format!("    ms/step by stage: {}", parts.join(", "))
    }

    /// Prints the record's lines.
    fn print(&self) {
        println!("{}", self.line());
        println!("{}", self.stages());
    }
}

/// Runs every scene and thread count, printing each line as it comes; returns the report.
pub fn run(opts: &BenchOptions) -> Result<BenchReport, RunError> {
    let machine = Machine::here();
    println!(
        "bench: {} ({} cores); median of {} repeats after {} warm-up steps; times are wall-clock",
        machine.cpu, machine.cores, opts.repeats, opts.warmup
    );
    let mut records = Vec::new();
    let most = opts.threads.iter().copied().max().unwrap_or(1);
    for &kind in &opts.scenes {
        for &bonds in &opts.bonds {
            let prepare_pool = pool_of(most)?;
            let t0 = Instant::now();
            let scene =
                prepare_pool.install(|| PreparedScene::prepare(kind, bonds, &opts.cache))?;
            eprintln!(
                "bench: {} {:?} prepared in {:.1} s",
                kind.name(),
                bonds,
                t0.elapsed().as_secs_f64()
            );
            records.extend(over_threads(&opts.threads, |threads| {
                measure(&scene, threads, opts)
            })?);
        }
    }
    Ok(BenchReport {
        machine: Machine::here(),
        records,
        projection: None,
    })
}

/// The records of `measure` on each of `threads`, printed as they come, each compared with the
/// 1-thread record when one came before it.
fn over_threads(
    threads: &[usize],
    mut measure: impl FnMut(usize) -> Result<BenchRecord, RunError>,
) -> Result<Vec<BenchRecord>, RunError> {
    let mut records: Vec<BenchRecord> = Vec::new();
    for &n in threads {
        let mut r = measure(n)?;
        if let Some(t1) = records.iter().find(|r| r.threads == 1) {
            if n != 1 {
                r.compare_with(t1);
            }
        }
        r.print();
        records.push(r);
    }
    Ok(records)
}
