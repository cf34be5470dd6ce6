//! `shellcrush import-shells`: a DEM sample from detected shells (the CSV of `find-shells`, or the truth
//! CSV of `voxelize`), small overlaps resolved, ready for `oedometer`.
//!
//! Each detection gives a centre and an axis. The tube is built with its frame's z axis along the axis
//! and its frame origin at the centre (the mean of its sectors' centres of mass, as in the truth CSV);
//! the spin about the axis, which an image does not give, is drawn from `import.seed` (or read from an
//! optional `spin_deg` column). The cell is a vertical cylinder: by default the smallest one (about the
//! smallest circle holding every tube's horizontal projection) plus `cell.gap`, with its floor
//! `cell.gap` below the lowest tube. The sample is translated horizontally so that the cell axis is
//! x = y = 0 (the sample format's); `tubes.csv` and the summary give positions back in the detections'
//! frame. Overlaps (the deepest penetration of two sectors of different tubes) are resolved by the
//! deposit's settling ([`settle_poses`]): rigid tubes in Rapier, then the DEM engine with unbreakable
//! links, without gravity by default (see [`ImportParams::gravity`]).

use crate::config::{
    ContactsConfig, EngineConfig, LinkConfig, Model, in_range, non_negative, positive,
    positive_in_range, shown,
};
use crate::engine::EngineParams;
use crate::geometry::overlap::{deepest_overlap, overlap_hull};
use crate::geometry::{SectorPlacement, TubeGeometry};
use crate::io::{Sample, ensure_dir, write_json_atomic};
use crate::math::{DQuat, DVec3, median};
use crate::protocols::RunOptions;
use crate::protocols::deposit::rapier_settle::Cell;
use crate::protocols::deposit::{
    DepositEngine, DepositParams, DepositSummary, MAX_CELL_DIAMETER, SettleInput, oedometer_shell,
    settle_poses,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `shellcrush import-shells`.
#[derive(Clone, Debug, clap::Args)]
pub struct ImportShellsArgs {
    /// Detections CSV (`find-shells`: shell,x_m,y_m,z_m,axis_x,axis_y,axis_z,error,n_zoi; or the truth
    /// CSV of `voxelize`, with a `tube` column).
    pub detections: PathBuf,
    /// Output directory: sample.json, summary.json, tubes.csv.
    #[arg(long)]
    pub out: PathBuf,
    /// TOML config (`[tube]`, `[cell]`, `[import]`, `[settle]`, `[links]`, `[contact]`, `[engine]`);
    /// built-in defaults when omitted.
    #[arg(long)]
    pub config: Option<PathBuf>,
}

/// The cell of an imported sample (`[cell]`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ImportCellConfig {
    /// Inner diameter, m (default: the smallest that holds every tube with `gap`); a diameter that cuts
    /// a tube by more than `import.max_overlap` is an error.
    pub diameter: Option<f64>,
    /// Cell axis [x, y] in the detections' frame, m (default: the centre of the smallest circle holding
    /// the tubes' horizontal projections).
    pub centre: Option<[f64; 2]>,
    /// Height of the floor in the detections' frame, m (default: `gap` below the lowest tube); a floor
    /// above a tube's lowest point by more than `import.max_overlap` is an error.
    pub bottom: Option<f64>,
    /// Clearance between the tubes and the default wall and floor, m.
    pub gap: f64,
}

impl Default for ImportCellConfig {
    fn default() -> Self {
        Self {
            diameter: None,
            centre: None,
            bottom: None,
            gap: 1e-3,
        }
    }
}

/// Import settings (`[import]`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ImportParams {
    /// Seed of the spins about the axes (an image does not show them), drawn uniform in [0, 2 pi) in
    /// row order.
    pub seed: u64,
    /// Largest overlap accepted in the sample, m: the import fails when the settling leaves more.
    pub max_overlap: f64,
    /// Largest overlap before settling that a detection error can explain, as a fraction of the wall
    /// thickness: a deeper one means a duplicate or wrong detection, and is refused naming both shells.
    pub gross_overlap_fraction: f64,
    /// Settle under `engine.gravity` (true) or without gravity (false, the default). Without gravity the
    /// tubes move only as much as the overlaps require, so the sample keeps the imaged structure;
    /// under gravity the gaps that detection errors also leave close, but tubes near the edge of
    /// stability roll or slide far from where they were imaged. The oedometer's top plate closes the gaps
    /// in its first micrometres and its gravity is a small load beside its stresses.
    pub gravity: bool,
}

impl Default for ImportParams {
    fn default() -> Self {
        Self {
            seed: 1,
            max_overlap: 1e-5,
            gross_overlap_fraction: 0.5,
            gravity: false,
        }
    }
}

/// An `import-shells` config.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ImportConfig {
    /// The shell design (default: the paper's oedometer shell, 17 x 17 mm).
    pub tube: TubeGeometry,
    /// The cell.
    pub cell: ImportCellConfig,
    /// Spins, overlap tolerances, gravity.
    pub import: ImportParams,
    /// Settling: the deposit's `[deposit]` section (engine, criterion, Rapier settings; default the
    /// deposit's with `rapier_damping` = 20 /s). When no overlap exceeds `import.max_overlap` there is
    /// nothing for Rapier to resolve and only the DEM relaxation runs.
    pub settle: DepositParams,
    /// Link stiffnesses (links cannot break while settling).
    pub links: LinkConfig,
    /// Contact laws (default: the deposit's).
    pub contact: ContactsConfig,
    /// Engine settings (default: the deposit's; gravity is used only with `import.gravity = true`).
    pub engine: EngineConfig,
}

impl Default for ImportConfig {
    fn default() -> Self {
        let d = crate::protocols::deposit::DepositConfig::default();
        Self {
            tube: oedometer_shell(),
            cell: ImportCellConfig::default(),
            import: ImportParams::default(),
            settle: DepositParams {
                rapier_damping: 20.0,
                ..d.deposit
            },
            links: d.links,
            contact: d.contact,
            engine: d.engine,
        }
    }
}

impl ImportConfig {
    /// Checks every value; one line naming the key. Returns the engine parameters of the settling.
    pub fn validate(&self) -> Result<crate::engine::EngineParams, String> {
        let mut params = Model::new(&self.tube, &self.links, &self.contact, &self.engine)
            .engine_params_for_tube_bodies()?;
        // A cell is at most MAX_CELL_DIAMETER across, and stands within that of the origin.
        let within = (-MAX_CELL_DIAMETER, MAX_CELL_DIAMETER);
        if let Some(d) = self.cell.diameter {
            positive_in_range("cell.diameter", d, (0.0, MAX_CELL_DIAMETER), "m")?;
        }
        if let Some(c) = self.cell.centre {
            in_range("cell.centre[0]", c[0], within, "m")?;
            in_range("cell.centre[1]", c[1], within, "m")?;
        }
        if let Some(b) = self.cell.bottom {
            in_range("cell.bottom", b, within, "m")?;
        }
        non_negative("cell.gap", self.cell.gap, "m")?;
        in_range(
            "cell.gap",
            self.cell.gap,
            (0.0, MAX_CELL_DIAMETER / 2.0),
            "m",
        )?;
        positive("import.max_overlap", self.import.max_overlap, "m")?;
        positive(
            "import.gross_overlap_fraction",
            self.import.gross_overlap_fraction,
            "-",
        )?;
        self.settle.validate("settle")?;
        if !self.import.gravity {
            params.gravity = DVec3::ZERO;
        } else if !(params.gravity.length() > 0.0) {
            return Err("engine.gravity must not be zero with import.gravity = true".into());
        }
        Ok(params)
    }
}

/// One detected shell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detection {
    /// Its id (`shell` or `tube` column).
    pub id: i64,
    /// Centre, m (detections' frame).
    pub centre: DVec3,
    /// Unit axis.
    pub axis: DVec3,
    /// Spin about the axis, rad, when the file gives it (`spin_deg`, see [`tube_orientation`]).
    pub spin: Option<f64>,
    /// Its line in the file, from 1 (named in errors).
    pub line: usize,
}

/// The tube-frame rotation of a tube of axis `axis` (unit) and spin `spin` (rad): the shortest rotation
/// from z to the axis after a rotation by `spin` about z.
pub fn tube_orientation(axis: DVec3, spin: f64) -> DQuat {
    (DQuat::from_rotation_arc(DVec3::Z, axis) * DQuat::from_rotation_z(spin)).normalize()
}

/// The spin (rad, in [0, 2 pi)) of a tube-frame rotation `q` in the convention of [`tube_orientation`].
pub fn tube_spin(q: DQuat) -> f64 {
    let axis = q * DVec3::Z;
    let rest = DQuat::from_rotation_arc(DVec3::Z, axis).inverse() * q;
    let x = rest * DVec3::X;
    x.y.atan2(x.x).rem_euclid(std::f64::consts::TAU)
}

/// Reads a detections CSV; errors are one line naming the file, line and column.
pub fn read_detections(path: &Path) -> Result<Vec<Detection>, String> {
    let read = crate::io::read_input_text(path)
        .map_err(|e| format!("cannot read detections {}: {e}", path.display()))?;
    // A spreadsheet's byte-order mark is no part of the first column's name.
    let text = read.strip_prefix('\u{feff}').unwrap_or(&read);
    let file = path.display();
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(format!(
            "{file}: no header and no rows: expected the header shell,x_m,y_m,z_m,axis_x,axis_y,axis_z,error,n_zoi and one row per shell"
        ));
    };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |name: &str| names.iter().position(|n| *n == name);
    let column = |name: &str| {
        find(name).ok_or_else(|| {
            format!(
                "{file}:{header_line}: missing column '{name}' (the header has: {})",
                names.join(", ")
            )
        })
    };
    let id_col = find("shell").or_else(|| find("tube")).ok_or_else(|| {
        format!(
            "{file}:{header_line}: missing column 'shell' (or 'tube') (the header has: {})",
            names.join(", ")
        )
    })?;
    let value_cols = ["x_m", "y_m", "z_m", "axis_x", "axis_y", "axis_z"]
        .iter()
        .map(|n| column(n).map(|c| (*n, c)))
        .collect::<Result<Vec<_>, _>>()?;
    let optional: Vec<(&str, usize)> = ["error", "n_zoi", "spin_deg"]
        .iter()
        .filter_map(|n| find(n).map(|c| (*n, c)))
        .collect();
    let mut out = Vec::new();
    let mut first_line_of = std::collections::HashMap::new();
    for (line, row) in lines {
        let cells: Vec<&str> = row.split(',').map(str::trim).collect();
        // A longer row is as misaligned as a shorter one (a stray comma, a shifted column).
        if cells.len() > names.len() {
            return Err(format!(
                "{file}:{line}: the row has {} values, the header {}: one value per column",
                cells.len(),
                names.len()
            ));
        }
        let cell = |name: &str, c: usize| {
            cells.get(c).copied().ok_or_else(|| {
                format!(
                    "{file}:{line}: column '{name}' missing: the row has {} values, the header {}",
                    cells.len(),
                    names.len()
                )
            })
        };
        let number = |name: &str, c: usize| -> Result<f64, String> {
            let s = cell(name, c)?;
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!(
                    "{file}:{line}: column '{name}': '{s}' is not a finite number"
                )),
            }
        };
        let id_name = names[id_col];
        let s = cell(id_name, id_col)?;
        let id: i64 = s.parse().ok().filter(|id| *id >= 0).ok_or_else(|| {
            format!("{file}:{line}: column '{id_name}': '{s}' is not an id (an integer >= 0)")
        })?;
        if let Some(first) = first_line_of.insert(id, line) {
            return Err(format!(
                "{file}:{line}: column '{id_name}': shell {id} is given twice (lines {first} and {line})"
            ));
        }
        let v: Vec<f64> = value_cols
            .iter()
            .map(|&(n, c)| number(n, c))
            .collect::<Result<_, _>>()?;
        if let Some((&(name, _), x)) = value_cols[..3]
            .iter()
            .zip(&v)
            .find(|(_, x)| x.abs() > MAX_CELL_DIAMETER)
        {
            return Err(format!(
                "{file}:{line}: column '{name}': {} m is more than {MAX_CELL_DIAMETER} m from the origin: lengths are in metres",
                shown(*x)
            ));
        }
        let mut spin = None;
        for &(n, c) in &optional {
            let x = number(n, c)?;
            match n {
                "error" if !(0.0..=1.0).contains(&x) => {
                    return Err(format!(
                        "{file}:{line}: column 'error': {} must be in [0, 1]",
                        shown(x)
                    ));
                }
                "n_zoi" if x.fract() != 0.0 || x < 0.0 => {
                    return Err(format!(
                        "{file}:{line}: column 'n_zoi': {} is not a count (an integer >= 0)",
                        shown(x)
                    ));
                }
                "spin_deg" => spin = Some(x.to_radians()),
                _ => {}
            }
        }
        let axis = DVec3::new(v[3], v[4], v[5]);
        let len = axis.length();
        if !(len > 1e-9) {
            return Err(format!(
                "{file}:{line}: columns axis_x, axis_y, axis_z: the axis of shell {id} is zero"
            ));
        }
        out.push(Detection {
            id,
            centre: DVec3::new(v[0], v[1], v[2]),
            axis: axis / len,
            spin,
            line,
        });
    }
    if out.is_empty() {
        return Err(format!(
            "{file}: no rows after the header: expected one row per shell"
        ));
    }
    Ok(out)
}

/// Smallest circle holding `points` (Welzl's algorithm, points shuffled by a fixed seed): (centre, radius).
fn enclosing_circle(points: &[[f64; 2]]) -> ([f64; 2], f64) {
    let mut p = points.to_vec();
    let mut rng = StdRng::seed_from_u64(0x0063_6972_636c_6531);
    for i in (1..p.len()).rev() {
        p.swap(i, rng.random_range(0..=i));
    }
    let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
    let inside = |c: ([f64; 2], f64), q: [f64; 2]| d(c.0, q) <= c.1 * (1.0 + 1e-12) + 1e-15;
    let two = |a: [f64; 2], b: [f64; 2]| {
        let c = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
        (c, d(a, c))
    };
    let three = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        let (bx, by, cx, cy) = (b[0] - a[0], b[1] - a[1], c[0] - a[0], c[1] - a[1]);
        let den = 2.0 * (bx * cy - by * cx);
        if den.abs() < 1e-300 {
            // Collinear: the circle on the farthest pair.
            let cands = [two(a, b), two(a, c), two(b, c)];
            return cands
                .into_iter()
                .fold(cands[0], |m, x| if x.1 > m.1 { x } else { m });
        }
        let (b2, c2) = (bx * bx + by * by, cx * cx + cy * cy);
        let ux = (cy * b2 - by * c2) / den;
        let uy = (bx * c2 - cx * b2) / den;
        let centre = [a[0] + ux, a[1] + uy];
        (centre, ux.hypot(uy))
    };
    let mut c = (p[0], 0.0);
    for i in 1..p.len() {
        if inside(c, p[i]) {
            continue;
        }
        c = (p[i], 0.0);
        for j in 0..i {
            if inside(c, p[j]) {
                continue;
            }
            c = two(p[i], p[j]);
            for k in 0..j {
                if !inside(c, p[k]) {
                    c = three(p[i], p[j], p[k]);
                }
            }
        }
    }
    c
}

/// How one tube moved while settling (a row of tubes.csv).
#[derive(Clone, Debug, Serialize)]
pub struct TubeMotion {
    /// Shell id of the detection.
    pub shell: i64,
    /// Final centre in the detections' frame, m.
    pub centre: DVec3,
    /// Final unit axis.
    pub axis: DVec3,
    /// Distance the centre moved, m.
    pub displacement_m: f64,
    /// Angle of the tube's rotation (about any axis), degrees.
    pub rotation_deg: f64,
}

/// What `import-shells` produced (summary.json).
#[derive(Clone, Debug, Serialize)]
pub struct ImportSummary {
    /// The detections file.
    pub detections: PathBuf,
    /// Number of tubes.
    pub n_tubes: usize,
    /// Horizontal translation applied to the detections (minus the cell axis), m: sample = detection + this.
    pub translation_m: [f64; 2],
    /// Cell inner radius, m.
    pub cell_radius_m: f64,
    /// Floor height in the sample's frame (= detections' frame), m.
    pub cell_bottom_m: f64,
    /// Whether the tubes settled under gravity.
    pub gravity: bool,
    /// Deepest overlap between two tubes as detected, m (0 when none touch)...
    pub max_overlap_before_m: f64,
    /// ...and the shell ids of those two tubes (absent when none touch).
    pub max_overlap_before_shells: Option<[i64; 2]>,
    /// Deepest overlap in the sample, m.
    pub max_overlap_after_m: f64,
    /// Largest and median displacement of a tube centre, m.
    pub max_displacement_m: f64,
    /// Median displacement, m.
    pub median_displacement_m: f64,
    /// Largest and median rotation of a tube, degrees.
    pub max_rotation_deg: f64,
    /// Median rotation, degrees.
    pub median_rotation_deg: f64,
    /// Number density, tubes per m^3 of the cell up to the packing's top.
    pub number_density_per_m3: f64,
    /// The settling and the packing's statistics (as a deposit's summary).
    pub settle: DepositSummary,
}

/// Imports `detections` with `cfg`: writes sample.json, summary.json and tubes.csv into `out` when given.
pub fn import_shells(
    cfg: &ImportConfig,
    detections: &[Detection],
    source: &Path,
    out: Option<&Path>,
    progress: bool,
) -> Result<(Sample, ImportSummary, Vec<TubeMotion>), String> {
    let started = Instant::now();
    let params = cfg.validate()?;
    let body = cfg.tube.sector_body().map_err(|e| format!("tube: {e}"))?;
    let placements = cfg.tube.placements(&body, 0.0);
    let per_tube = placements.len();
    let poses = detected_poses(detections, cfg.import.seed);
    let sectors = sector_poses(&poses, &placements);
    let n = detections.len();
    let (centre, radius, bottom) = fit_cell(
        cfg,
        (detections, source),
        &sectors,
        per_tube,
        &body.shape.vertices,
    )?;
    let shift = DVec3::new(-centre[0], -centre[1], 0.0);
    let (shape, reach) = overlap_hull(&body.shape).ok_or("tube: degenerate sector hull")?;
    let (before, a, b) = deepest_overlap(&shape, reach, &sectors, per_tube);
    refuse_gross_overlap(cfg, detections, source, (before, a, b))?;
    let settle = settle_params(cfg, before);
    let cell = Cell {
        radius,
        bottom,
        lid: None,
    };
    let settled = settle_poses(
        &settle_input(cfg, params, &settle, &poses, shift, cell, source),
        out,
        &RunOptions {
            progress,
            ..RunOptions::default()
        },
        started,
    )
    .map_err(|e| e.to_string())?
    .finished("a settling");
    let sample = settled.sample;
    let after_sectors: Vec<(DVec3, DQuat)> = sample
        .state
        .bodies
        .iter()
        .map(|b| (b.position - shift, b.orientation))
        .collect();
    let (after, _, _) = deepest_overlap(&shape, reach, &after_sectors, per_tube);
    let axis_in_body = body.body_to_reference.inverse() * DVec3::Z;
    let motions = tube_motions(detections, &sectors, &after_sectors, per_tube, axis_in_body);
    let disp: Vec<f64> = motions.iter().map(|m| m.displacement_m).collect();
    let rot: Vec<f64> = motions.iter().map(|m| m.rotation_deg).collect();
    let summary = ImportSummary {
        detections: source.to_path_buf(),
        n_tubes: n,
        translation_m: [shift.x, shift.y],
        cell_radius_m: radius,
        cell_bottom_m: bottom,
        gravity: cfg.import.gravity,
        max_overlap_before_m: before.max(0.0),
        max_overlap_before_shells: (before > 0.0).then(|| [detections[a].id, detections[b].id]),
        max_overlap_after_m: after.max(0.0),
        max_displacement_m: disp.iter().copied().fold(0.0, f64::max),
        median_displacement_m: median(&disp),
        max_rotation_deg: rot.iter().copied().fold(0.0, f64::max),
        median_rotation_deg: median(&rot),
        number_density_per_m3: settled.summary.number_density_per_m3,
        settle: settled.summary,
    };
    if after > cfg.import.max_overlap {
        return Err(format!(
            "{}: an overlap of {:.3e} m is left after settling, more than import.max_overlap = {:.3e} m: raise settle.max_time or lower settle.kinetic_energy_ratio",
            source.display(),
            after,
            cfg.import.max_overlap
        ));
    }
    sample.check()?;
    if let Some(dir) = out {
        write_import(dir, &sample, &summary, &motions)?;
    }
    Ok((sample, summary, motions))
}

/// Every detected tube's pose (rotation, centre): its axis, and its spin about it, the file's or drawn
/// from `seed` in row order (a drawn spin is drawn for every row, so that a file's spins do not shift
/// the others').
fn detected_poses(detections: &[Detection], seed: u64) -> Vec<(DQuat, DVec3)> {
    let mut rng = StdRng::seed_from_u64(seed);
    detections
        .iter()
        .map(|d| {
            let drawn: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            (tube_orientation(d.axis, d.spin.unwrap_or(drawn)), d.centre)
        })
        .collect()
}

/// The world poses (centre of mass, orientation) of every tube's sectors, tube by tube, for tubes at
/// `poses` with their sectors at `placements` in the tube frame.
fn sector_poses(poses: &[(DQuat, DVec3)], placements: &[SectorPlacement]) -> Vec<(DVec3, DQuat)> {
    poses
        .iter()
        .flat_map(|&(q, x)| {
            placements
                .iter()
                .map(move |p| (x + q * p.position, (q * p.orientation).normalize()))
        })
        .collect()
}

/// Refuses detections whose deepest overlap `(depth, tube, tube)` is beyond what a detection error
/// explains (import.gross_overlap_fraction of the wall thickness).
fn refuse_gross_overlap(
    cfg: &ImportConfig,
    detections: &[Detection],
    source: &Path,
    (before, a, b): (f64, usize, usize),
) -> Result<(), String> {
    let gross = cfg.import.gross_overlap_fraction * cfg.tube.wall_thickness;
    if before > gross {
        return Err(format!(
            "{}: shells {} and {} overlap by {:.3} mm, more than import.gross_overlap_fraction x wall thickness = {:.3} mm: a duplicate or wrong detection, not a detection error (remove one of them)",
            source.display(),
            detections[a].id,
            detections[b].id,
            before * 1e3,
            gross * 1e3
        ));
    }
    Ok(())
}

/// The config's settling, with the DEM engine alone when the deepest overlap `before` is within
/// import.max_overlap: there is nothing for Rapier to resolve.
fn settle_params(cfg: &ImportConfig, before: f64) -> DepositParams {
    let mut settle = cfg.settle.clone();
    if before <= cfg.import.max_overlap {
        settle.engine = DepositEngine::Dem;
    }
    settle
}

/// The settling of the detected tubes at `poses`, shifted by `shift` into the sample's frame (cell
/// axis at x = y = 0), at rest in `cell`.
fn settle_input<'a>(
    cfg: &'a ImportConfig,
    params: EngineParams,
    settle: &'a DepositParams,
    poses: &[(DQuat, DVec3)],
    shift: DVec3,
    cell: Cell,
    source: &Path,
) -> SettleInput<'a> {
    SettleInput {
        tube: &cfg.tube,
        params,
        contact: &cfg.contact,
        settle,
        cell,
        wall_tolerance: cfg.import.max_overlap,
        poses: poses.iter().map(|&(q, x)| (q, x + shift)).collect(),
        velocities: vec![DVec3::ZERO; poses.len()],
        section: "settle",
        provenance: serde_json::json!({
            "command": "import-shells",
            "detections": source,
            "config": cfg,
            "translation_m": [shift.x, shift.y],
            "program_version": env!("CARGO_PKG_VERSION"),
        }),
    }
}

/// Writes sample.json, summary.json and tubes.csv into `dir`.
fn write_import(
    dir: &Path,
    sample: &Sample,
    summary: &ImportSummary,
    motions: &[TubeMotion],
) -> Result<(), String> {
    ensure_dir(dir).map_err(|e| e.to_string())?;
    sample
        .write(&dir.join("sample.json"))
        .map_err(|e| e.to_string())?;
    write_json_atomic(&dir.join("summary.json"), summary).map_err(|e| e.to_string())?;
    write_motions(&dir.join("tubes.csv"), motions)
}

/// The cell around the detected tubes at `sectors` (per tube, its `per_tube` sectors' poses;
/// `sector_vertices`: a sector's core vertices): its axis (x, y), radius and floor, each the config's if given (refused if it
/// cuts a tube by more than import.max_overlap), else fitted around the tubes with cell.gap to spare.
fn fit_cell(
    cfg: &ImportConfig,
    (detections, source): (&[Detection], &Path),
    sectors: &[(DVec3, DQuat)],
    per_tube: usize,
    sector_vertices: &[DVec3],
) -> Result<([f64; 2], f64, f64), String> {
    let n = detections.len();
    let r = cfg.tube.sphere_radius;
    // Every tube's world vertices, for the cell.
    let vertices = |t: usize| {
        sectors[t * per_tube..(t + 1) * per_tube]
            .iter()
            .flat_map(|&(x, q)| sector_vertices.iter().map(move |v| x + q * *v))
    };
    let centre = cfg.cell.centre.unwrap_or_else(|| {
        let pts: Vec<[f64; 2]> = (0..n).flat_map(vertices).map(|p| [p.x, p.y]).collect();
        enclosing_circle(&pts).0
    });
    let reach_xy = |t: usize| {
        vertices(t)
            .map(|p| (p.x - centre[0]).hypot(p.y - centre[1]) + r)
            .fold(0.0, f64::max)
    };
    let lowest = |t: usize| vertices(t).map(|p| p.z - r).fold(f64::INFINITY, f64::min);
    let gap = cfg.cell.gap;
    let radius = match cfg.cell.diameter {
        None => (0..n).map(reach_xy).fold(0.0, f64::max) + gap,
        Some(d) => {
            for (t, det) in detections.iter().enumerate() {
                let reach = reach_xy(t);
                if reach > d / 2.0 + cfg.import.max_overlap {
                    return Err(format!(
                        "cell.diameter = {d} m cuts shell {} of {}:{}: it reaches {reach:.4} m from the cell axis ({:.4}, {:.4}) m; widen cell.diameter or leave it out (the cell is then fitted)",
                        det.id,
                        source.display(),
                        det.line,
                        centre[0],
                        centre[1]
                    ));
                }
            }
            d / 2.0
        }
    };
    let bottom = match cfg.cell.bottom {
        None => (0..n).map(lowest).fold(f64::INFINITY, f64::min) - gap,
        Some(b) => {
            for (t, det) in detections.iter().enumerate() {
                let low = lowest(t);
                if low < b - cfg.import.max_overlap {
                    return Err(format!(
                        "cell.bottom = {b} m cuts shell {} of {}:{}: its lowest point is at {low:.4} m; lower cell.bottom or leave it out (the floor is then fitted)",
                        det.id,
                        source.display(),
                        det.line
                    ));
                }
            }
            b
        }
    };
    Ok((centre, radius, bottom))
}

/// How far each tube moved and turned from its detected pose (`before`: its `per_tube` sectors' poses)
/// to the settled one (`after`); `axis_in_body`: the tube axis in a sector's body frame.
fn tube_motions(
    detections: &[Detection],
    before: &[(DVec3, DQuat)],
    after: &[(DVec3, DQuat)],
    per_tube: usize,
    axis_in_body: DVec3,
) -> Vec<TubeMotion> {
    detections
        .iter()
        .enumerate()
        .map(|(t, d)| {
            let s = &after[t * per_tube..(t + 1) * per_tube];
            let c = s.iter().map(|b| b.0).sum::<DVec3>() / per_tube as f64;
            let axis = s
                .iter()
                .map(|b| b.1 * axis_in_body)
                .sum::<DVec3>()
                .normalize();
            let turn = s[0].1 * before[t * per_tube].1.inverse();
            TubeMotion {
                shell: d.id,
                centre: c,
                axis,
                displacement_m: (c - d.centre).length(),
                rotation_deg: (2.0 * turn.w.abs().min(1.0).acos()).to_degrees(),
            }
        })
        .collect()
}

/// Writes tubes.csv: per tube its shell id, final centre (detections' frame) and axis (the detections
/// header, so the file imports again), displacement (m) and rotation (degrees).
fn write_motions(path: &Path, motions: &[TubeMotion]) -> Result<(), String> {
    let mut s =
        String::from("shell,x_m,y_m,z_m,axis_x,axis_y,axis_z,displacement_m,rotation_deg\n");
    for m in motions {
        let (c, a) = (m.centre, m.axis);
        s += &format!(
            "{},{},{},{},{},{},{},{},{}\n",
            m.shell, c.x, c.y, c.z, a.x, a.y, a.z, m.displacement_m, m.rotation_deg
        );
    }
    std::fs::write(path, s).map_err(|e| format!("cannot write {}: {e}", path.display()))
}
