//! Comparison of an oedometer run of ours (`oedometer.csv` and `summary.json`) with a native Rockable
//! run of the same sample: its initial configuration (`input.txt` and the shape library it names), the
//! TrackBody records of both plates (`dataExtractors.txt` names the files) and its configuration
//! snapshots (`conf*`).
//!
//! # Definitions, the same on both sides
//! - **H**, m: the distance between the plates' faces. Ours: the top plane minus the bottom plane, as
//!   `oedometer.csv` writes its strain. Native: a plate is a flat face dilated by its shape's sphere
//!   radius r, so its face is the plane of its vertices moved by r along the normal pointing into the
//!   sample (the bottom plate's position + r, the top plate's position - r, for the plates
//!   `export-rockable` writes). The offset from the particle's position to its face is taken from
//!   `input.txt` and added to the positions of the TrackBody records (the plates do not turn); in a
//!   snapshot the faces are computed from the plate particles of the snapshot itself.
//! - **H0**, m: H at the start of the test. Ours: `summary.json` `initial_height_m` (the sample's
//!   height, where our top plate starts). Native: the plates of `input.txt`, the configuration the
//!   native run starts from (the first TrackBody record comes some hundred steps later; taking H0 from
//!   it would shift the native strain by the plate's travel in between).
//! - **strain**: the natural strain ln(H0/H), positive in compression, on both sides.
//! - **stress**, Pa: the z-force on a plate over pi R^2, positive in compression: the top plate's
//!   force z (the sample pushes it up), minus the bottom plate's. R, m: ours is the cell radius behind
//!   `oedometer.csv`; the native one is the mould's: the distance from its axis (the centroid of its
//!   vertices) to its vertical faces (the apothem of the polygon) minus its sphere radius, as
//!   `export-rockable` writes it (apothem = R + r).
//! - **broken interfaces**: ours from `oedometer.csv`; native: the interfaces glued in `input.txt`
//!   minus the records of a snapshot's `Interfaces` block (the interfaces still glued).
//! - **b, e, e\***: ours from `oedometer.csv`. Native: each snapshot is imported as a sample
//!   ([`super::import::import`], the driven particles left out: the polygonal mould is not importable,
//!   and the walls play no part in these measures), our engine is built from it and restored to it,
//!   and [`crate::analysis::packing::measure`] evaluates b, e and e\* with V_tot = pi R^2 H of the
//!   snapshot's own plates: literally the code behind `oedometer.csv`. A snapshot whose tubes the
//!   import cannot recognise (fragments moved far apart) is measured from its `Interfaces` block
//!   instead: fragments are the connected particle groups of a cluster joined by glued interfaces, and
//!   [`crate::analysis::void_ratio`] gives b, e and e\* with our tube's volumes; a note says so. Where
//!   the import works both are computed and their largest difference is reported
//!   ([`OedometerComparison::snapshot_measure_max_difference`]).
//!
//! # Common strains
//! The rows of compare.json and compare.csv are the native snapshots, at their own strains (from
//! their plates). Ours is read there by linear interpolation in strain between the rows of
//! `oedometer.csv` (stresses, e, e\*); counts (broken interfaces, b) are those of the last row at or
//! before that strain. The native stresses come from the plate records, linear in strain. Each curve is
//! first reduced to its loading envelope (the first sample at each new largest strain), so that an
//! unload does not fold it. Values outside a side's strain range are null (NaN in compare.csv).
//!
//! The stress distance is the RMS of log10(stress_ours / stress_theirs) (top plates) on
//! [`COMMON_POINTS`] strains evenly spread over the range both curves cover, at the points where both
//! stresses exceed [`STRESS_FLOOR_PA`]; once from the start to the first break (the smaller of the two
//! sides' first-break strains) and once over the whole common range.
//!
//! Native events (first break, [`BROKEN_FRACTION`] of the interfaces broken) are seen at the
//! snapshots only: the strain of the first snapshot that shows them, and that of the snapshot before
//! (the event happened in between). Ours are at the resolution of `oedometer.csv`'s rows.

use super::RockableError;
use super::conf_file::{Particle, RockableConf, format_conf, read_conf};
use super::import::{ImportOptions, import};
use super::shape_file::{RockableShape, read_shapes};
use super::tokens::Tokens;
use crate::analysis::packing::{PackingState, TubeLayout, measure};
use crate::analysis::void_ratio::{breakage_ratio, enclosed_void, modified_void_ratio, void_ratio};
use crate::engine::Engine;
use crate::io::Table;
use crate::io::{CsvSeries, ensure_dir, write_json_atomic};
use crate::math::{DQuat, DVec3};
use crate::plot::{Figure, Legend, Series, Style};
use crate::protocols::packing::sample_scene;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

pub use super::compare::COMMON_POINTS;

/// Stresses below this, Pa, are left out of the log-stress distance and of the stress figure.
pub const STRESS_FLOOR_PA: f64 = 1e3;

/// Fraction of the sample's interfaces whose breaking is reported (the `strain_at_10_percent_*`
/// fields).
pub const BROKEN_FRACTION: f64 = 0.1;

/// Strains at which both top-plate stresses are reported ([`OedometerComparison::stress_at`]), when
/// both runs reach them.
pub const REPORT_STRAINS: [f64; 8] = [0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5];

/// The columns of compare.csv, one row per native snapshot (NaN where a side has no value).
pub const CSV_COLUMNS: [&str; 14] = [
    "strain_axial",
    "time_theirs_s",
    "stress_top_ours_pa",
    "stress_top_theirs_pa",
    "stress_bottom_ours_pa",
    "stress_bottom_theirs_pa",
    "broken_interfaces_ours",
    "broken_interfaces_theirs",
    "breakage_ratio_ours",
    "breakage_ratio_theirs",
    "void_ratio_ours",
    "void_ratio_theirs",
    "modified_void_ratio_ours",
    "modified_void_ratio_theirs",
];

/// Both sides at one native snapshot (one row of compare.json and compare.csv).
#[derive(Clone, Debug, Serialize)]
pub struct OedometerRow {
    /// The snapshot file.
    pub snapshot: String,
    /// Native time of the snapshot (its `t`), s.
    pub time_theirs_s: f64,
    /// Natural strain ln(H0/H) of the snapshot, from its plates: where both sides are read.
    pub strain: f64,
    /// Our top-plate stress, Pa (null outside our strain range).
    pub stress_top_ours_pa: Option<f64>,
    /// Native top-plate stress, Pa, from the plate record (null outside the records' strain range).
    pub stress_top_theirs_pa: Option<f64>,
    /// Our bottom-plate stress, Pa.
    pub stress_bottom_ours_pa: Option<f64>,
    /// Native bottom-plate stress, Pa.
    pub stress_bottom_theirs_pa: Option<f64>,
    /// Our broken interfaces (the last row at or before the strain).
    pub broken_interfaces_ours: Option<usize>,
    /// Native broken interfaces: glued in input.txt minus glued in the snapshot.
    pub broken_interfaces_theirs: usize,
    /// Our breakage ratio b (primarily broken tubes / tubes; the last row at or before the strain).
    pub breakage_ratio_ours: Option<f64>,
    /// Native b.
    pub breakage_ratio_theirs: f64,
    /// Our void ratio e.
    pub void_ratio_ours: Option<f64>,
    /// Native e.
    pub void_ratio_theirs: f64,
    /// Our modified void ratio e*.
    pub modified_void_ratio_ours: Option<f64>,
    /// Native e*.
    pub modified_void_ratio_theirs: f64,
    /// How the native b, e, e* were measured: `import` (the snapshot imported and measured by our
    /// code) or `interfaces` (from its Interfaces block, the import having failed: see the notes).
    pub theirs_measured_by: String,
}

/// Both top-plate stresses at one strain of [`REPORT_STRAINS`].
#[derive(Clone, Debug, Serialize)]
pub struct StressAt {
    /// Natural strain.
    pub strain: f64,
    /// Ours, Pa.
    pub stress_top_ours_pa: f64,
    /// Native, Pa.
    pub stress_top_theirs_pa: f64,
    /// (ours - theirs) / theirs.
    pub relative_difference: f64,
}

/// The comparison, as written to compare.json.
#[derive(Clone, Debug, Serialize)]
pub struct OedometerComparison {
    /// Our run directory.
    pub ours: String,
    /// The native run directory.
    pub theirs: String,
    /// The native TrackBody file of the top plate.
    pub theirs_plate_top: String,
    /// The native TrackBody file of the bottom plate.
    pub theirs_plate_bottom: String,
    /// Tubes of the sample (both sides).
    pub n_tubes: usize,
    /// Interfaces of the sample's tubes (glued or not).
    pub interfaces: usize,
    /// Native cell radius (mould apothem minus its sphere radius), m.
    pub cell_radius_theirs_m: f64,
    /// Our initial height H0 (summary.json), m.
    pub initial_height_ours_m: f64,
    /// Native initial height H0 (the plates' faces in input.txt), m.
    pub initial_height_theirs_m: f64,
    /// Start of the strain range both stress curves cover.
    pub strain_from: f64,
    /// End of that range.
    pub strain_to: f64,
    /// Top-plate stresses at the strains of [`REPORT_STRAINS`] within the common range.
    pub stress_at: Vec<StressAt>,
    /// RMS of log10(stress_ours / stress_theirs), top plates, over the common range where both exceed
    /// [`STRESS_FLOOR_PA`] (null if no such point).
    pub stress_log10_rms: Option<f64>,
    /// Points of the [`COMMON_POINTS`] grid that entered `stress_log10_rms`.
    pub stress_log10_rms_points: usize,
    /// The same RMS from the start of the common range to the first break (the smaller of
    /// `first_break_strain_ours` and `first_break_strain_theirs`; null if either side has no break).
    pub stress_log10_rms_to_first_break: Option<f64>,
    /// Strain of our first broken interface (the first row of oedometer.csv with one; null if none).
    pub first_break_strain_ours: Option<f64>,
    /// Ours at the native resolution: the strain of the first native snapshot at which our run (read
    /// as in the rows) has a broken interface (null if none): the like-for-like counterpart of
    /// `first_break_strain_theirs`.
    pub first_break_strain_ours_at_snapshots: Option<f64>,
    /// Strain of the first native snapshot with a broken interface (null if none).
    pub first_break_strain_theirs: Option<f64>,
    /// Strain of the snapshot before it (the first break happened in between; null if it is the first).
    pub first_break_strain_theirs_after: Option<f64>,
    /// [`BROKEN_FRACTION`] of `interfaces`, rounded up: the count the next fields look for.
    pub broken_interfaces_threshold: usize,
    /// Strain at which our broken interfaces first reach the threshold (null if never).
    pub strain_at_10_percent_broken_ours: Option<f64>,
    /// Ours at the native resolution: the first native snapshot's strain at which our run has reached
    /// the threshold (null if none).
    pub strain_at_10_percent_broken_ours_at_snapshots: Option<f64>,
    /// Strain of the first native snapshot at the threshold (null if none).
    pub strain_at_10_percent_broken_theirs: Option<f64>,
    /// Strain of the snapshot before it (null if it is the first).
    pub strain_at_10_percent_broken_theirs_after: Option<f64>,
    /// Largest difference of the native b, e and e* between the import-and-measure route and the
    /// count from the Interfaces blocks, over the snapshots both could measure (a check that the two
    /// agree; null if the import failed on every snapshot).
    pub snapshot_measure_max_difference: Option<f64>,
    /// One row per native snapshot, in time order.
    pub rows: Vec<OedometerRow>,
    /// What could not be done as described (snapshots measured from their Interfaces blocks).
    pub notes: Vec<String>,
}

/// Whether `dir` holds an oedometer run of ours (oedometer.csv + summary.json).
pub fn is_oedometer_run(dir: &Path) -> bool {
    dir.join("oedometer.csv").is_file() && dir.join("summary.json").is_file()
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> String {
    format!("{}: {e}", path.display())
}

fn rock(e: RockableError) -> String {
    e.to_string()
}

/// A curve in strain: samples of several quantities at increasing strains.
#[derive(Clone, Debug, Default)]
struct StrainSeries {
    strain: Vec<f64>,
    columns: Vec<Vec<f64>>,
}

impl StrainSeries {
    /// The loading envelope of samples (strain, values): the first sample at each new largest strain.
    fn envelope(strain: &[f64], columns: Vec<Vec<f64>>) -> Self {
        let mut keep = Vec::with_capacity(strain.len());
        for (k, &s) in strain.iter().enumerate() {
            if keep.last().is_none_or(|&l: &usize| s > strain[l]) {
                keep.push(k);
            }
        }
        Self {
            strain: keep.iter().map(|&k| strain[k]).collect(),
            columns: columns
                .iter()
                .map(|c| keep.iter().map(|&k| c[k]).collect())
                .collect(),
        }
    }

    fn range(&self) -> (f64, f64) {
        (self.strain[0], *self.strain.last().expect("non-empty"))
    }

    /// Index k of the segment [k, k+1] holding `x` (k = last when x is the last strain); None outside.
    fn locate(&self, x: f64) -> Option<usize> {
        let (lo, hi) = self.range();
        let tol = 1e-12 * (1.0 + hi.abs());
        if !(x >= lo - tol && x <= hi + tol) {
            return None;
        }
        let k = self.strain.partition_point(|&s| s <= x);
        Some(k.saturating_sub(1))
    }

    /// Column `c` at strain `x`, linear between samples.
    fn at(&self, c: usize, x: f64) -> Option<f64> {
        let k = self.locate(x)?;
        let y = &self.columns[c];
        if k + 1 >= self.strain.len() {
            return Some(y[k]);
        }
        let (x0, x1) = (self.strain[k], self.strain[k + 1]);
        let t = ((x - x0) / (x1 - x0)).clamp(0.0, 1.0);
        Some(y[k] + (y[k + 1] - y[k]) * t)
    }

    /// Column `c` of the last sample at or before strain `x`.
    fn step_at(&self, c: usize, x: f64) -> Option<f64> {
        self.locate(x).map(|k| self.columns[c][k])
    }
}

const TOP: usize = 0;
const BOTTOM: usize = 1;
const B: usize = 2;
const E: usize = 3;
const E_STAR: usize = 4;
const BROKEN: usize = 5;

/// Our run: oedometer.csv (raw and as an envelope) and summary.json.
struct Ours {
    h0: f64,
    n_tubes: usize,
    /// Raw rows: strain, broken interfaces, bonded fraction.
    strain: Vec<f64>,
    broken: Vec<f64>,
    bonded: Vec<f64>,
    /// Envelope: columns TOP, BOTTOM, B, E, E_STAR, BROKEN.
    curve: StrainSeries,
}

fn read_ours(dir: &Path) -> Result<Ours, String> {
    let path = dir.join("oedometer.csv");
    if !path.is_file() {
        return Err(format!(
            "{}: no oedometer.csv (run `shellcrush oedometer` with --out there)",
            dir.display()
        ));
    }
    let t = Table::read(&path)?;
    let strain = t.column("strain_axial")?;
    let stress_top = t.column("stress_top_pa")?;
    let stress_bottom = t.column("stress_bottom_pa")?;
    let b = t.column("breakage_ratio")?;
    let e = t.column("void_ratio")?;
    let es = t.column("modified_void_ratio")?;
    let broken = t.column("broken_interfaces")?;
    let bonded = t.column("bonded_fraction")?;
    if strain.is_empty() {
        return Err(io_err(&path, "no rows"));
    }
    for (name, col) in [
        ("strain_axial", &strain),
        ("stress_top_pa", &stress_top),
        ("stress_bottom_pa", &stress_bottom),
        ("breakage_ratio", &b),
        ("void_ratio", &e),
        ("modified_void_ratio", &es),
        ("broken_interfaces", &broken),
        ("bonded_fraction", &bonded),
    ] {
        if let Some(k) = col.iter().position(|v| !v.is_finite()) {
            return Err(io_err(
                &path,
                format!("row {}: {name} is not a finite number", k + 2),
            ));
        }
    }
    let summary = dir.join("summary.json");
    let text = std::fs::read_to_string(&summary).map_err(|e| io_err(&summary, e))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| io_err(&summary, e))?;
    let h0 = v["initial_height_m"]
        .as_f64()
        .filter(|h| h.is_finite() && *h > 0.0)
        .ok_or_else(|| {
            io_err(
                &summary,
                "no positive initial_height_m: not the summary of an oedometer run",
            )
        })?;
    let n_tubes = v["n_tubes"]
        .as_u64()
        .filter(|n| *n > 0)
        .ok_or_else(|| io_err(&summary, "no positive n_tubes"))? as usize;
    let curve = StrainSeries::envelope(
        &strain,
        vec![stress_top, stress_bottom, b, e, es, broken.clone()],
    );
    Ok(Ours {
        h0,
        n_tubes,
        strain,
        broken,
        bonded,
        curve,
    })
}

fn quat(p: &Particle) -> DQuat {
    let o = p.orientation;
    DQuat::from_xyzw(o[1], o[2], o[3], o[0])
}

fn shape_of<'s>(
    shapes: &'s [RockableShape],
    p: &Particle,
    conf: &Path,
    shapes_path: &Path,
) -> Result<&'s RockableShape, String> {
    shapes.iter().find(|s| s.name == p.shape).ok_or_else(|| {
        format!(
            "{}:{}: shape '{}' is not in {}",
            conf.display(),
            p.line,
            p.shape,
            shapes_path.display()
        )
    })
}

/// The world vertices of face `f` of particle `p` and its unit normal (sign as the loop turns).
fn face_world(p: &Particle, s: &RockableShape, f: &[usize]) -> (Vec<DVec3>, DVec3) {
    let q = quat(p);
    let pos = DVec3::from_array(p.position);
    let w: Vec<DVec3> = f
        .iter()
        .map(|&i| pos + q * DVec3::from_array(s.vertices[i]))
        .collect();
    let mut n = DVec3::ZERO;
    for i in 0..w.len() {
        n += w[i].cross(w[(i + 1) % w.len()]);
    }
    (w, n.normalize_or_zero())
}

/// Height z of a flat plate's face (its vertices' plane dilated by the shape radius towards `inside`)
/// and the sign of its inward normal along z; an error unless the face is horizontal.
fn plate_face(
    p: &Particle,
    s: &RockableShape,
    inside: DVec3,
    conf: &Path,
) -> Result<(f64, f64), String> {
    let f = &s.faces[0];
    let bad = || {
        format!(
            "{}:{}: plate '{}' is not a horizontal flat face: the oedometer compared is along z",
            conf.display(),
            p.line,
            p.shape
        )
    };
    if f.len() < 3 || f.iter().any(|&i| i >= s.vertices.len()) {
        return Err(bad());
    }
    let (w, mut n) = face_world(p, s, f);
    if n.dot(inside - w[0]) < 0.0 {
        n = -n;
    }
    if !(n.z.abs() > 1.0 - 1e-9) {
        return Err(bad());
    }
    let z = w.iter().map(|v| v.z).sum::<f64>() / w.len() as f64 + n.z * s.radius;
    Ok((z, n.z.signum()))
}

/// Centroid of the free particles (the sample), to orient the plates' normals.
fn sample_centre(conf: &RockableConf, n_driven: usize) -> DVec3 {
    let free = &conf.particles[n_driven..];
    free.iter()
        .map(|p| DVec3::from_array(p.position))
        .sum::<DVec3>()
        / free.len().max(1) as f64
}

/// The plates' faces (bottom, top), m, in a configuration whose driven particles `bottom` and `top`
/// are the plates.
fn plate_faces(
    conf: &RockableConf,
    plates: [usize; 2],
    shapes: &[RockableShape],
    path: &Path,
    shapes_path: &Path,
) -> Result<(f64, f64), String> {
    let inside = sample_centre(conf, conf.n_driven());
    let mut z = [0.0; 2];
    for (k, &i) in plates.iter().enumerate() {
        let p = &conf.particles[i];
        z[k] = plate_face(p, shape_of(shapes, p, path, shapes_path)?, inside, path)?.0;
    }
    Ok((z[0], z[1]))
}

/// The TrackBody files of dataExtractors.txt, by body.
fn track_files(dir: &Path) -> Result<Vec<(usize, PathBuf)>, String> {
    let path = dir.join("dataExtractors.txt");
    let mut t = Tokens::read(&path).map_err(rock)?;
    let mut out = Vec::new();
    while let Some(k) = t.next_token() {
        if k.text == "TrackBody" {
            let b = t.count("the tracked body").map_err(rock)?;
            let file = t.expect("the TrackBody file").map_err(rock)?;
            let _every = t.count("the TrackBody interval").map_err(rock)?;
            out.push((b, dir.join(file.text)));
        }
    }
    Ok(out)
}

/// A TrackBody file: (time s, z m, force z N) per record.
fn read_track(path: &Path) -> Result<Vec<(f64, f64, f64)>, String> {
    let text =
        crate::io::read_input_text(path).map_err(|e| io_err(path, format!("cannot read: {e}")))?;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let at = |m: String| format!("{}:{}: {m}", path.display(), k + 1);
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|x| x.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| at("a value is not a number".into()))?;
        if v.len() < 17 || v.iter().any(|x| !x.is_finite()) {
            return Err(at(format!(
                "{} values, expected the 20 finite TrackBody columns",
                v.len()
            )));
        }
        if let Some(&(t0, _, _)) = out.last()
            && v[0] < t0
        {
            return Err(at(format!("time {} goes back (previous {t0})", v[0])));
        }
        out.push((v[0], v[3], v[16]));
    }
    if out.is_empty() {
        return Err(io_err(path, "no records"));
    }
    Ok(out)
}

/// Linear interpolation of `(t, y)` samples at `t`, clamped to the ends.
fn in_time(samples: &[(f64, f64)], t: f64) -> f64 {
    let k = samples.partition_point(|s| s.0 <= t);
    if k == 0 {
        return samples[0].1;
    }
    if k >= samples.len() {
        return samples[samples.len() - 1].1;
    }
    let ((t0, y0), (t1, y1)) = (samples[k - 1], samples[k]);
    if t1 > t0 {
        y0 + (y1 - y0) * (t - t0) / (t1 - t0)
    } else {
        y1
    }
}

/// b, e, e* of a native configuration, and how they were measured.
struct Measured {
    b: f64,
    e: f64,
    e_star: f64,
    by_import: bool,
    /// |difference| between the two routes, when both ran.
    difference: Option<f64>,
}

/// The sample the snapshot at `path` (already read as `conf`) is, through [`import`]: the driven
/// particles are left out (the mould is not importable; walls play no part in b, e, e*), the conf is
/// written to a scratch file and imported with the shapes of `shapes_path`. Returns the state measured
/// by our code in a container of `total_volume` m^3, and the layout.
fn measure_by_import(
    conf: &RockableConf,
    path: &Path,
    shapes_path: &Path,
    total_volume: f64,
) -> Result<(PackingState, TubeLayout, usize), String> {
    static SCRATCH: AtomicUsize = AtomicUsize::new(0);
    let fail = |m: String| format!("{}: as a shellcrush sample: {m}", path.display());
    let n = conf.n_driven();
    let mut c = conf.clone();
    c.particles.drain(..n);
    c.interactions.clear();
    for f in &mut c.interfaces {
        match (f.i.checked_sub(n), f.j.checked_sub(n)) {
            (Some(i), Some(j)) => (f.i, f.j) = (i, j),
            _ => {
                return Err(format!(
                    "{}:{}: interface {} {} involves a driven particle",
                    path.display(),
                    f.line,
                    f.i,
                    f.j
                ));
            }
        }
    }
    c.set_option("nDriven", &["0".to_string()]);
    let dir = std::env::temp_dir().join(format!(
        "shellcrush-compare-oedometer-{}-{}",
        std::process::id(),
        SCRATCH.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
    let scratch = dir.join("conf");
    let result = std::fs::write(&scratch, format_conf(&c))
        .map_err(|e| io_err(&scratch, e))
        .and_then(|_| {
            import(
                &scratch,
                &ImportOptions {
                    shapes: Some(shapes_path.to_path_buf()),
                    driving: None,
                },
            )
            // The scratch file's lines are not the snapshot's: name the snapshot, without a line.
            .map_err(|e| fail(e.message))
        });
    let _ = std::fs::remove_dir_all(&dir);
    let imported = result?;
    let model = imported.config.model();
    let params = model.engine_params().map_err(fail)?;
    let mut strengths = model.strength_model().map_err(fail)?;
    let packing =
        sample_scene(&imported.sample, &mut strengths).map_err(|e| fail(e.to_string()))?;
    let mut engine = Engine::new(packing.scene, params).map_err(|e| fail(e.to_string()))?;
    engine
        .restore(&imported.sample.state)
        .map_err(|e| fail(e.to_string()))?;
    let state = measure(&engine, &packing.layout, total_volume);
    Ok((state, packing.layout, engine.interfaces().len()))
}

/// b, e, e* from the Interfaces block: fragments are the connected particle groups of a cluster joined
/// by glued interfaces; our tube's volumes from `layout`.
fn measure_by_interfaces(
    conf: &RockableConf,
    path: &Path,
    layout: &TubeLayout,
    total_volume: f64,
) -> Result<(f64, f64, f64), String> {
    let n = conf.n_driven();
    let np = conf.particles.len();
    let mut parent: Vec<usize> = (0..np).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for f in &conf.interfaces {
        if f.i >= np || f.j >= np {
            return Err(format!(
                "{}:{}: interface {} {} names a particle beyond the {np} particles",
                path.display(),
                f.line,
                f.i,
                f.j
            ));
        }
        let (a, b) = (root(&mut parent, f.i), root(&mut parent, f.j));
        parent[a.max(b)] = a.min(b);
    }
    let mut clusters: Vec<(u32, Vec<usize>)> = Vec::new();
    for k in n..np {
        let c = conf.particles[k].cluster;
        match clusters.iter_mut().find(|(id, _)| *id == c) {
            Some((_, v)) => v.push(root(&mut parent, k)),
            None => clusters.push((c, vec![root(&mut parent, k)])),
        }
    }
    if clusters.len() != layout.n_tubes {
        return Err(format!(
            "{}: {} clusters, input.txt has {} tubes",
            path.display(),
            clusters.len(),
            layout.n_tubes
        ));
    }
    let broken = clusters
        .iter()
        .filter(|(_, roots)| roots.iter().any(|&r| r != roots[0]))
        .count();
    let b = breakage_ratio(broken, layout.n_tubes);
    let solid = layout.solid_per_tube * layout.n_tubes as f64;
    let vstar = enclosed_void(b, layout.n_tubes, layout.void_per_tube);
    Ok((
        b,
        void_ratio(total_volume, solid),
        modified_void_ratio(total_volume, solid, vstar),
    ))
}

/// One native snapshot.
struct Snapshot {
    path: PathBuf,
    time: f64,
    strain: f64,
    broken: usize,
    measured: Measured,
}

/// The native run.
struct Theirs {
    h0: f64,
    radius: f64,
    n_tubes: usize,
    interfaces: usize,
    top_file: PathBuf,
    bottom_file: PathBuf,
    /// Plate records as an envelope in strain: columns TOP, BOTTOM (stresses, Pa).
    curve: StrainSeries,
    snapshots: Vec<Snapshot>,
    notes: Vec<String>,
}

/// The native run in `dir`: its input.txt and shapes, plate records and snapshots.
fn read_theirs(dir: &Path) -> Result<Theirs, String> {
    let input = dir.join("input.txt");
    let conf = read_conf(&input).map_err(rock)?;
    let shapes_path = match conf.option("shapeFile") {
        Some(v) => dir.join(&v[0]),
        None => return Err(io_err(&input, "no shapeFile keyword")),
    };
    let shapes = read_shapes(&shapes_path).map_err(rock)?;
    let native = NativeInput {
        path: &input,
        conf: &conf,
        shapes_path: &shapes_path,
        shapes: &shapes,
    };
    let cell = native.cell()?;
    let area = cell.area();
    let (top_file, bottom_file, curve) = plate_curve(dir, &conf, &cell, area)?;

    // The initial configuration as a sample: the tubes' layout and interfaces.
    let (state0, layout, interfaces) =
        measure_by_import(&conf, &input, &shapes_path, area * cell.h0)?;
    // Glued at the start (the Interfaces records, or what stickVerticesInClusters glues).
    let glued0 = interfaces - state0.broken_interfaces;
    let mut snapshots = Vec::new();
    let mut notes = Vec::new();
    for path in snapshot_paths(dir)? {
        let snapshot = native.snapshot(path, &cell, &layout, glued0, &mut notes)?;
        snapshots.push(snapshot);
    }
    snapshots.sort_by(|a, b| a.time.total_cmp(&b.time));
    if snapshots.is_empty() {
        return Err(format!(
            "{}: no configuration snapshot (conf0, conf1, ...)",
            dir.display()
        ));
    }
    Ok(Theirs {
        h0: cell.h0,
        radius: cell.radius,
        n_tubes: layout.n_tubes,
        interfaces,
        top_file,
        bottom_file,
        curve,
        snapshots,
        notes,
    })
}

/// The native run's input.txt and its shape library.
struct NativeInput<'a> {
    path: &'a Path,
    conf: &'a RockableConf,
    shapes_path: &'a Path,
    shapes: &'a [RockableShape],
}

/// The native cell: its driven particles (bottom plate, mould, top plate) and where they stand.
struct NativeCell {
    /// The bottom and top plates' particles and the heights of their faces, m.
    bottom: (usize, f64),
    top: (usize, f64),
    /// The faces' distance in input.txt, m.
    h0: f64,
    /// The mould's apothem minus its radius, m.
    radius: f64,
}

impl NativeCell {
    /// The cell's cross-section, m^2.
    fn area(&self) -> f64 {
        std::f64::consts::PI * self.radius * self.radius
    }
}

impl NativeInput<'_> {
    /// The driven particles as two horizontal flat plates and the mould.
    fn cell(&self) -> Result<NativeCell, String> {
        let (conf, input) = (self.conf, self.path);
        let n_driven = conf.n_driven();
        if n_driven > conf.particles.len() || n_driven == conf.particles.len() {
            return Err(io_err(
                input,
                format!(
                    "nDriven {n_driven} leaves no free particle of the {}",
                    conf.particles.len()
                ),
            ));
        }
        let inside = sample_centre(conf, n_driven);
        let mut bottom: Option<(usize, f64)> = None;
        let mut top: Option<(usize, f64)> = None;
        let mut mould: Option<usize> = None;
        for k in 0..n_driven {
            let p = &conf.particles[k];
            let s = shape_of(self.shapes, p, input, self.shapes_path)?;
            let twice = |what: &str| {
                format!(
                    "{}:{}: a second {what} among the driven particles (particle {k}): expected a bottom plate, a mould and a top plate",
                    input.display(),
                    p.line
                )
            };
            if s.faces.len() == 1 {
                let (z, up) = plate_face(p, s, inside, input)?;
                let slot = if up > 0.0 { &mut bottom } else { &mut top };
                if slot.is_some() {
                    return Err(twice(if up > 0.0 {
                        "bottom plate"
                    } else {
                        "top plate"
                    }));
                }
                *slot = Some((k, z));
            } else {
                if mould.is_some() {
                    return Err(twice("mould"));
                }
                mould = Some(k);
            }
        }
        let missing = |what: &str| {
            io_err(
                input,
                format!(
                    "no {what} among the {n_driven} driven particles: expected a bottom plate, a mould and a top plate"
                ),
            )
        };
        let bottom = bottom.ok_or_else(|| missing("bottom plate"))?;
        let top = top.ok_or_else(|| missing("top plate"))?;
        let mould = mould.ok_or_else(|| missing("mould (a driven particle of several faces)"))?;
        let h0 = top.1 - bottom.1;
        if !(h0 > 0.0) {
            return Err(io_err(input, format!("the plates' faces are {h0} m apart")));
        }
        Ok(NativeCell {
            bottom,
            top,
            h0,
            radius: self.mould_radius(mould)?,
        })
    }

    /// The cell radius: the mould's apothem (axis at the centroid of its vertices) minus its radius.
    fn mould_radius(&self, mould: usize) -> Result<f64, String> {
        let p = &self.conf.particles[mould];
        let s = shape_of(self.shapes, p, self.path, self.shapes_path)?;
        let q = quat(p);
        let pos = DVec3::from_array(p.position);
        let centre = s
            .vertices
            .iter()
            .map(|&v| pos + q * DVec3::from_array(v))
            .sum::<DVec3>()
            / s.vertices.len().max(1) as f64;
        let mut sum = 0.0;
        let mut count = 0usize;
        for f in &s.faces {
            if f.len() < 3 || f.iter().any(|&i| i >= s.vertices.len()) {
                continue;
            }
            let (w, n) = face_world(p, s, f);
            if n.z.abs() < 1e-9 && n != DVec3::ZERO {
                let d = w[0] - centre;
                sum += (n.x * d.x + n.y * d.y).abs();
                count += 1;
            }
        }
        if count == 0 {
            return Err(format!(
                "{}:{}: the mould '{}' has no vertical face: cannot tell the cell radius",
                self.path.display(),
                p.line,
                p.shape
            ));
        }
        Ok(sum / count as f64 - s.radius)
    }

    /// One snapshot of the run: its strain, broken interfaces (of the `glued0` glued at the start) and
    /// b, e, e* (by import where it imports, else from its Interfaces block, with a note).
    fn snapshot(
        &self,
        path: PathBuf,
        cell: &NativeCell,
        layout: &TubeLayout,
        glued0: usize,
        notes: &mut Vec<String>,
    ) -> Result<Snapshot, String> {
        let conf = self.conf;
        let n_driven = conf.n_driven();
        let c = read_conf(&path).map_err(rock)?;
        let same = c.particles.len() == conf.particles.len()
            && c.n_driven() == n_driven
            && c.particles[..n_driven]
                .iter()
                .zip(&conf.particles[..n_driven])
                .all(|(a, b)| a.shape == b.shape);
        if !same {
            return Err(io_err(
                &path,
                format!(
                    "{} particles ({} driven), input.txt has {} ({n_driven} driven): not a snapshot of this run",
                    c.particles.len(),
                    c.n_driven(),
                    conf.particles.len()
                ),
            ));
        }
        let time = c.number("t").ok_or_else(|| io_err(&path, "no time t"))?;
        let plates = [cell.bottom.0, cell.top.0];
        let (zb, zt) = plate_faces(&c, plates, self.shapes, &path, self.shapes_path)?;
        let h = zt - zb;
        if !(h > 0.0) {
            return Err(io_err(&path, format!("the plates' faces are {h} m apart")));
        }
        let broken = glued0.checked_sub(c.interfaces.len()).ok_or_else(|| {
            io_err(
                &path,
                format!(
                    "{} glued interfaces, more than the {glued0} of input.txt",
                    c.interfaces.len()
                ),
            )
        })?;
        let volume = cell.area() * h;
        let (b, e, e_star) = measure_by_interfaces(&c, &path, layout, volume)?;
        let measured = match measure_by_import(&c, &path, self.shapes_path, volume) {
            Ok((s, _, _)) => Measured {
                b: s.breakage_ratio,
                e: s.void_ratio,
                e_star: s.modified_void_ratio,
                by_import: true,
                difference: Some(
                    (s.breakage_ratio - b)
                        .abs()
                        .max((s.void_ratio - e).abs())
                        .max((s.modified_void_ratio - e_star).abs()),
                ),
            },
            Err(m) => {
                notes.push(format!(
                    "{m}; its b, e, e* are counted from its Interfaces block instead"
                ));
                Measured {
                    b,
                    e,
                    e_star,
                    by_import: false,
                    difference: None,
                }
            }
        };
        Ok(Snapshot {
            path,
            time,
            strain: (cell.h0 / h).ln(),
            broken,
            measured,
        })
    }
}

/// The plates' TrackBody files (top, bottom) and their records as stresses on the cell's `area`
/// against the natural strain.
fn plate_curve(
    dir: &Path,
    conf: &RockableConf,
    cell: &NativeCell,
    area: f64,
) -> Result<(PathBuf, PathBuf, StrainSeries), String> {
    let ((top, z_top), (bottom, z_bottom)) = (cell.top, cell.bottom);
    let files = track_files(dir)?;
    let file_of = |body: usize, what: &str| {
        files
            .iter()
            .find(|(b, _)| *b == body)
            .map(|(_, f)| f.clone())
            .ok_or_else(|| {
                io_err(
                    &dir.join("dataExtractors.txt"),
                    format!("no TrackBody of the {what} (particle {body})"),
                )
            })
    };
    let top_file = file_of(top, "top plate")?;
    let bottom_file = file_of(bottom, "bottom plate")?;
    let top_rec = read_track(&top_file)?;
    let bottom_rec = read_track(&bottom_file)?;
    let offset_top = z_top - conf.particles[top].position[2];
    let offset_bottom = z_bottom - conf.particles[bottom].position[2];
    let bz: Vec<(f64, f64)> = bottom_rec.iter().map(|r| (r.0, r.1)).collect();
    let bf: Vec<(f64, f64)> = bottom_rec.iter().map(|r| (r.0, r.2)).collect();
    let mut strain = Vec::with_capacity(top_rec.len());
    let mut stress_top = Vec::with_capacity(top_rec.len());
    let mut stress_bottom = Vec::with_capacity(top_rec.len());
    for (k, &(t, z, fz)) in top_rec.iter().enumerate() {
        let h = (z + offset_top) - (in_time(&bz, t) + offset_bottom);
        if !(h > 0.0) {
            return Err(format!(
                "{}:{}: the plates' faces are {h} m apart",
                top_file.display(),
                k + 1
            ));
        }
        strain.push((cell.h0 / h).ln());
        stress_top.push(fz / area);
        stress_bottom.push(-in_time(&bf, t) / area);
    }
    let curve = StrainSeries::envelope(&strain, vec![stress_top, stress_bottom]);
    Ok((top_file, bottom_file, curve))
}

/// The native snapshots in `dir` (conf<N>, conf<N>_initial, conf_final), by name.
fn snapshot_paths(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut paths = Vec::new();
    for e in std::fs::read_dir(dir)
        .map_err(|e| io_err(dir, e))?
        .flatten()
    {
        let name = e.file_name().to_string_lossy().to_string();
        let tail = name.strip_prefix("conf").unwrap_or("x");
        let digits = tail.trim_end_matches("_initial");
        if tail == "_final" || (!digits.is_empty() && digits.chars().all(|c| c.is_ascii_digit())) {
            paths.push(e.path());
        }
    }
    paths.sort();
    Ok(paths)
}

/// RMS of log10(ours / theirs) of the top stresses on the grid over [from, to], where both exceed the
/// floor; and the number of points used.
fn log_rms(ours: &StrainSeries, theirs: &StrainSeries, from: f64, to: f64) -> (Option<f64>, usize) {
    let (mut sum, mut count) = (0.0, 0usize);
    for k in 0..COMMON_POINTS {
        let x = from + (to - from) * k as f64 / (COMMON_POINTS - 1) as f64;
        if let (Some(o), Some(t)) = (ours.at(TOP, x), theirs.at(TOP, x))
            && o > STRESS_FLOOR_PA
            && t > STRESS_FLOOR_PA
        {
            sum += (o / t).log10().powi(2);
            count += 1;
        }
    }
    ((count > 0).then(|| (sum / count as f64).sqrt()), count)
}

/// The first native snapshot with at least `n` broken interfaces: its strain and the previous one's.
fn snapshot_event(s: &[Snapshot], n: usize) -> (Option<f64>, Option<f64>) {
    match s.iter().position(|x| x.broken >= n) {
        Some(k) => (Some(s[k].strain), k.checked_sub(1).map(|j| s[j].strain)),
        None => (None, None),
    }
}

/// Compares our oedometer run in `ours` with the native run in `theirs`; writes out/compare.json,
/// out/compare.csv, out/compare.png and out/compare.svg; returns what it wrote to compare.json.
///
/// compare.png/.svg: the top-plate stress against the natural strain, both runs, log stress axis
/// (stresses below [`STRESS_FLOOR_PA`] drawn at it). A second figure, compare_broken.png/.svg, draws the broken
/// interfaces against the strain (ours up to the last native snapshot's strain).
pub fn compare_oedometer(
    ours: &Path,
    theirs: &Path,
    out: &Path,
) -> Result<OedometerComparison, String> {
    let o = read_ours(ours)?;
    let t = read_theirs(theirs)?;
    if o.n_tubes != t.n_tubes {
        return Err(format!(
            "{}: {} tubes, the native run {} has {}: not the same sample",
            ours.join("summary.json").display(),
            o.n_tubes,
            theirs.display(),
            t.n_tubes
        ));
    }
    // Our interfaces, from a row with some broken: broken / (1 - bonded fraction).
    if let Some(k) = o.broken.iter().position(|&b| b > 0.0) {
        let n = (o.broken[k] / (1.0 - o.bonded[k])).round();
        if n != t.interfaces as f64 {
            return Err(format!(
                "{}: row {}: {} broken interfaces with bonded_fraction {} make {n} interfaces, the native sample has {}: not the same sample",
                ours.join("oedometer.csv").display(),
                k + 2,
                o.broken[k],
                o.bonded[k],
                t.interfaces
            ));
        }
    }
    let (o_lo, o_hi) = o.curve.range();
    let (t_lo, t_hi) = t.curve.range();
    let (from, to) = (o_lo.max(t_lo), o_hi.min(t_hi));
    if !(to > from) {
        return Err(format!(
            "no common strain range: {} reaches strains {o_lo} to {o_hi}, the native plate records {t_lo} to {t_hi}",
            ours.join("oedometer.csv").display()
        ));
    }
    let threshold = (BROKEN_FRACTION * t.interfaces as f64).ceil() as usize;
    let ours_event = |n: f64| o.broken.iter().position(|&b| b >= n).map(|k| o.strain[k]);
    let ours_at_snapshots = |n: f64| {
        t.snapshots
            .iter()
            .find(|s| o.curve.step_at(BROKEN, s.strain).is_some_and(|b| b >= n))
            .map(|s| s.strain)
    };
    let first_ours = ours_event(1.0);
    let (first_theirs, first_theirs_after) = snapshot_event(&t.snapshots, 1);
    let (tenth_theirs, tenth_theirs_after) = snapshot_event(&t.snapshots, threshold);
    let (rms, rms_points) = log_rms(&o.curve, &t.curve, from, to);
    let rms_to_break = match (first_ours, first_theirs) {
        (Some(a), Some(b)) if a.min(b) > from => {
            log_rms(&o.curve, &t.curve, from, a.min(b).min(to)).0
        }
        _ => None,
    };
    let stress_at = REPORT_STRAINS
        .iter()
        .filter(|&&s| s >= from && s <= to)
        .filter_map(|&s| {
            let (a, b) = (o.curve.at(TOP, s)?, t.curve.at(TOP, s)?);
            Some(StressAt {
                strain: s,
                stress_top_ours_pa: a,
                stress_top_theirs_pa: b,
                relative_difference: (a - b) / b,
            })
        })
        .collect();
    let rows = rows(&o, &t);
    let c = OedometerComparison {
        ours: ours.display().to_string(),
        theirs: theirs.display().to_string(),
        theirs_plate_top: t.top_file.display().to_string(),
        theirs_plate_bottom: t.bottom_file.display().to_string(),
        n_tubes: t.n_tubes,
        interfaces: t.interfaces,
        cell_radius_theirs_m: t.radius,
        initial_height_ours_m: o.h0,
        initial_height_theirs_m: t.h0,
        strain_from: from,
        strain_to: to,
        stress_at,
        stress_log10_rms: rms,
        stress_log10_rms_points: rms_points,
        stress_log10_rms_to_first_break: rms_to_break,
        first_break_strain_ours: first_ours,
        first_break_strain_ours_at_snapshots: ours_at_snapshots(1.0),
        first_break_strain_theirs: first_theirs,
        first_break_strain_theirs_after: first_theirs_after,
        broken_interfaces_threshold: threshold,
        strain_at_10_percent_broken_ours: ours_event(threshold as f64),
        strain_at_10_percent_broken_ours_at_snapshots: ours_at_snapshots(threshold as f64),
        strain_at_10_percent_broken_theirs: tenth_theirs,
        strain_at_10_percent_broken_theirs_after: tenth_theirs_after,
        snapshot_measure_max_difference: t
            .snapshots
            .iter()
            .filter_map(|s| s.measured.difference)
            .reduce(f64::max),
        rows,
        notes: t.notes.clone(),
    };
    ensure_dir(out).map_err(|e| e.to_string())?;
    write_json_atomic(&out.join("compare.json"), &c).map_err(|e| e.to_string())?;
    write_csv(&out.join("compare.csv"), &c.rows).map_err(|e| e.to_string())?;
    let [stress, broken] = figures(&o, &t);
    stress.save(&out.join("compare"))?;
    broken.save(&out.join("compare_broken"))?;
    Ok(c)
}

/// A row per native snapshot: both runs at its strain.
fn rows(o: &Ours, t: &Theirs) -> Vec<OedometerRow> {
    t.snapshots
        .iter()
        .map(|s| {
            let x = s.strain;
            OedometerRow {
                snapshot: s.path.display().to_string(),
                time_theirs_s: s.time,
                strain: x,
                stress_top_ours_pa: o.curve.at(TOP, x),
                stress_top_theirs_pa: t.curve.at(TOP, x),
                stress_bottom_ours_pa: o.curve.at(BOTTOM, x),
                stress_bottom_theirs_pa: t.curve.at(BOTTOM, x),
                broken_interfaces_ours: o.curve.step_at(BROKEN, x).map(|v| v.round() as usize),
                broken_interfaces_theirs: s.broken,
                breakage_ratio_ours: o.curve.step_at(B, x),
                breakage_ratio_theirs: s.measured.b,
                void_ratio_ours: o.curve.at(E, x),
                void_ratio_theirs: s.measured.e,
                modified_void_ratio_ours: o.curve.at(E_STAR, x),
                modified_void_ratio_theirs: s.measured.e_star,
                theirs_measured_by: if s.measured.by_import {
                    "import"
                } else {
                    "interfaces"
                }
                .into(),
            }
        })
        .collect()
}

fn write_csv(path: &Path, rows: &[OedometerRow]) -> Result<(), crate::io::OutputError> {
    let mut s = CsvSeries::create(path, &CSV_COLUMNS)?;
    let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
    for r in rows {
        s.row(&[
            r.strain,
            r.time_theirs_s,
            v(r.stress_top_ours_pa),
            v(r.stress_top_theirs_pa),
            v(r.stress_bottom_ours_pa),
            v(r.stress_bottom_theirs_pa),
            v(r.broken_interfaces_ours.map(|b| b as f64)),
            r.broken_interfaces_theirs as f64,
            v(r.breakage_ratio_ours),
            r.breakage_ratio_theirs,
            v(r.void_ratio_ours),
            r.void_ratio_theirs,
            v(r.modified_void_ratio_ours),
            r.modified_void_ratio_theirs,
        ])?;
    }
    Ok(())
}

/// The stress figure (log stress against strain) and the broken-interfaces figure.
fn figures(o: &Ours, t: &Theirs) -> [Figure; 2] {
    // Below the floor (a loose packing, or one that has just collapsed) the stress is drawn on it.
    let stress = |s: &StrainSeries| -> Vec<(f64, f64)> {
        s.strain
            .iter()
            .zip(&s.columns[TOP])
            .map(|(&x, &p)| (x, p.max(STRESS_FLOOR_PA) * 1e-6))
            .collect()
    };
    let series = |label: &str, points, style| Series {
        label: label.into(),
        points,
        style,
    };
    let last = t.snapshots.last().map_or(f64::INFINITY, |s| s.strain);
    let ours_broken: Vec<(f64, f64)> = o
        .strain
        .iter()
        .zip(&o.broken)
        .take_while(|(x, _)| **x <= last)
        .map(|(&x, &b)| (x, b))
        .collect();
    let theirs_broken = t
        .snapshots
        .iter()
        .map(|s| (s.strain, s.broken as f64))
        .collect();
    [
        Figure {
            title: "oedometer: shellcrush vs Rockable".into(),
            x_label: "natural axial strain ln(H0/H)".into(),
            y_label: "axial stress, top plate (MPa; below 1 kPa drawn at 1 kPa)".into(),
            log_y: true,
            series: vec![
                series("Rockable", stress(&t.curve), Style::Line),
                series("shellcrush", stress(&o.curve), Style::Line),
            ],
            legend: Legend::LowerRight,
            ..Figure::default()
        },
        Figure {
            title: "oedometer: broken interfaces, shellcrush vs Rockable".into(),
            x_label: "natural axial strain ln(H0/H)".into(),
            y_label: "broken interfaces".into(),
            series: vec![
                series("Rockable (snapshots)", theirs_broken, Style::Points),
                series("shellcrush", ours_broken, Style::Line),
            ],
            legend: Legend::LowerRight,
            ..Figure::default()
        },
    ]
}
