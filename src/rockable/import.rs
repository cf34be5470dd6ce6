//! A native configuration as a shellcrush sample (and the model config its laws map to).
//!
//! The free particles must be the sectors of tubes as [`TubeGeometry`] builds them: one hexahedral
//! shape, N_circ x N_axial particles per cluster. The tube's dimensions are inferred from the shape's
//! vertices (rounded to 12 significant digits, far below any length that matters), or read exactly from
//! the `# shellcrush-tube` comment that [`super::export`] writes. The shape is then matched, vertex by
//! vertex, to the sector this program builds, and each cluster's particles to the places of one tube's
//! sectors, so that the links of the sample are exactly the file's bonds.

use super::RockableError;
use super::conf_file::{
    Interaction, Interface as ConfInterface, Particle, RockableConf, read_conf,
};
use super::driving::read_driving;
use super::shape_file::{RockableShape, read_shapes};
use crate::config::{ContactConfig, ContactsConfig, DtSetting, EngineConfig, LinkConfig};
use crate::engine::{Engine, EngineParams, EngineState};
use crate::geometry::TubeGeometry;
use crate::geometry::tube::SectorBody;
use crate::io::Sample;
use crate::io::sample::{SAMPLE_FORMAT, SAMPLE_VERSION, SampleWall, SectorMass};
use crate::math::{DMat3, DQuat, DVec3};
use crate::protocols::packing::tube_scene;
use crate::protocols::urc::{UrcConfig, UrcParams};
use crate::scene::{Scene, SceneInterface};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Comment prefix carrying the exact tube geometry (JSON) in exported configurations.
pub const TUBE_COMMENT: &str = "# shellcrush-tube ";

/// Comment prefix carrying one exact wall (JSON) in exported configurations, one per plate, in order.
pub const WALL_COMMENT: &str = "# shellcrush-wall ";

/// Where the side files are, when not next to the configuration.
#[derive(Clone, Debug, Default)]
pub struct ImportOptions {
    /// Shape library (default: the conf's `shapeFile`, relative to the conf's folder).
    pub shapes: Option<PathBuf>,
    /// Driving system (default: `drivingSystem.txt` next to the conf, if present).
    pub driving: Option<PathBuf>,
}

/// What the import found, for the record (written beside the sample).
#[derive(Clone, Debug, Serialize)]
pub struct ImportReport {
    /// The configuration read.
    pub conf: String,
    /// The shape library read.
    pub shapes: String,
    /// The driving system read, if any.
    pub driving: Option<String>,
    /// Time of the configuration, s.
    pub time_s: f64,
    /// Particles in the file.
    pub particles: usize,
    /// Driven particles, imported as walls.
    pub walls: usize,
    /// Tubes (clusters).
    pub tubes: usize,
    /// Sectors per tube.
    pub sectors_per_tube: usize,
    /// Interfaces holding (from the `Interfaces` records and `stickVerticesInClusters`).
    pub interfaces_holding: usize,
    /// Bonds of the holding interfaces.
    pub bonds: usize,
    /// Interfaces of the tubes absent from the file: broken.
    pub interfaces_broken: usize,
    /// Interaction records that are contacts (not bonds).
    pub contacts_in_file: usize,
    /// Largest gap between the two vertex spheres of a bond, m (0 for a freshly glued cluster).
    pub max_bond_gap_m: f64,
    /// Largest distance between a file vertex and the matching vertex of this program's sector, m.
    pub max_vertex_mismatch_m: f64,
    /// Sector volume from the shape file and from this program's geometry, m^3.
    pub volume_file_m3: Option<f64>,
    /// See `volume_file_m3`.
    pub volume_ours_m3: f64,
    /// Principal I/m (body axes) from the shape file and ours, m^2.
    pub inertia_per_mass_file_m2: Option<[f64; 3]>,
    /// See `inertia_per_mass_file_m2`.
    pub inertia_per_mass_ours_m2: [f64; 3],
    /// For each sample body, the particle index in the file.
    pub particle_of_body: Vec<usize>,
    /// For each tube of the sample, the file's cluster id.
    pub cluster_of_tube: Vec<u32>,
    /// What the mapping could not carry over.
    pub warnings: Vec<String>,
}

/// A sample, the model config its laws map to, and the report.
pub struct Imported {
    /// The sample.
    pub sample: Sample,
    /// `[tube]`, `[links]`, `[contact]`, `[engine]`, and `[urc]` when the case is a URC (two plates
    /// normal to y, the top one driven down along its normal).
    pub config: UrcConfig,
    /// Whether `config.urc` describes the case.
    pub is_urc: bool,
    /// The record.
    pub report: ImportReport,
}

impl Imported {
    /// The model config as TOML (without `[urc]` unless the case is a URC).
    pub fn config_toml(&self) -> String {
        let mut v = toml::Value::try_from(&self.config).expect("configs serialise");
        if !self.is_urc
            && let Some(t) = v.as_table_mut()
        {
            t.remove("urc");
        }
        toml::to_string(&v).expect("configs serialise")
    }
}

fn v3(a: [f64; 3]) -> DVec3 {
    DVec3::from_array(a)
}

/// A particle's orientation (the file writes w first).
fn orientation(p: &Particle) -> DQuat {
    DQuat::from_xyzw(
        p.orientation[1],
        p.orientation[2],
        p.orientation[3],
        p.orientation[0],
    )
}

/// Imports `conf_path`.
pub fn import(conf_path: &Path, opts: &ImportOptions) -> Result<Imported, RockableError> {
    let files = Files::read(conf_path, opts)?;
    let sectors = Sectors::of(&files)?;
    let tube = Tube::of(&files, &sectors)?;
    let bodies = Bodies::place(&files, &sectors, &tube)?;
    let conf = &files.conf;
    let mut warnings = Vec::new();
    let walls = driven_walls(
        conf,
        conf_path,
        opts,
        &|p| files.shape_of(p),
        &sectors.free,
        &mut warnings,
    )?;
    let (config, is_urc) =
        model_config(conf, &tube.geom, sectors.group, &walls.walls, &mut warnings)
            .map_err(|m| files.err(None, m))?;
    let model = config.model();
    let params = model.engine_params().map_err(|m| files.err(None, m))?;
    let mut strengths = model.strength_model().map_err(|m| files.err(None, m))?;
    let mut scene = tube_scene(
        &tube.geom,
        &vec![(DQuat::IDENTITY, DVec3::ZERO); sectors.clusters.len()],
        &mut strengths,
    )
    .map_err(|e| files.err(None, e.to_string()))?
    .scene;
    bodies.set_motion(conf, &mut scene);
    let sector_mass = match (sectors.shape.volume, sectors.shape.inertia_per_mass) {
        (Some(volume), Some(i)) => {
            let axis = tube.frame.axis;
            Some(SectorMass {
                volume,
                inertia_per_mass: DVec3::new(i[axis[0]], i[axis[1]], i[axis[2]]),
            })
        }
        _ => None,
    };
    let holding = Holding::of(&files, &sectors, &tube, &bodies, &scene, &mut warnings)?;
    let contacts_in_file = contacts_in_file(conf, &mut warnings);

    let time = conf.number("t").unwrap_or(0.0);
    if let Some(m) = &sector_mass {
        m.apply(sectors.density, &mut scene);
    }
    scene.walls = walls.walls.iter().map(SampleWall::wall).collect();
    let state =
        initial_state(scene, params, &holding.holds, time).map_err(|m| files.err(None, m))?;

    let m = &tube.sector.mass;
    let holds = &holding.holds;
    let report = ImportReport {
        conf: conf_path.display().to_string(),
        shapes: files.shapes_path.display().to_string(),
        driving: walls.driving.map(|p| p.display().to_string()),
        time_s: time,
        particles: conf.particles.len(),
        walls: conf.n_driven(),
        tubes: sectors.clusters.len(),
        sectors_per_tube: sectors.per,
        interfaces_holding: holds.iter().filter(|h| **h).count(),
        bonds: holding.bonds,
        interfaces_broken: holds.iter().filter(|h| !**h).count(),
        contacts_in_file,
        max_bond_gap_m: holding.max_gap,
        max_vertex_mismatch_m: tube.frame.mismatch,
        volume_file_m3: sectors.shape.volume,
        volume_ours_m3: m.volume,
        inertia_per_mass_file_m2: sector_mass.map(|s| s.inertia_per_mass.to_array()),
        inertia_per_mass_ours_m2: (m.principal_inertia / m.mass).to_array(),
        particle_of_body: bodies.particle_of_body,
        cluster_of_tube: sectors.clusters.iter().map(|(id, _)| *id).collect(),
        warnings,
    };
    let sample = Sample {
        format: SAMPLE_FORMAT.into(),
        version: SAMPLE_VERSION,
        tube: tube.geom,
        cell: None,
        walls: walls.walls,
        sector_mass,
        n_tubes: sectors.clusters.len(),
        provenance: serde_json::json!({
            "command": "import-rockable",
            "program_version": env!("CARGO_PKG_VERSION"),
            "native_date": conf.date,
            "report": &report,
        }),
        state,
    };
    sample
        .check()
        .map_err(|m| files.err(None, format!("the imported sample is inconsistent: {m}")))?;
    Ok(Imported {
        sample,
        config,
        is_urc,
        report,
    })
}

/// The configuration and its shape library, which the import's messages name.
struct Files {
    conf_path: PathBuf,
    conf: RockableConf,
    shapes_path: PathBuf,
    shapes: Vec<RockableShape>,
}

impl Files {
    /// Reads the configuration and its shape library; refuses a force law other than this program's.
    fn read(conf_path: &Path, opts: &ImportOptions) -> Result<Files, RockableError> {
        let conf = read_conf(conf_path)?;
        let err = |m: String| RockableError {
            path: conf_path.to_path_buf(),
            line: None,
            message: m,
        };
        let dir = conf_path.parent().unwrap_or(Path::new("."));
        let shapes_path = match &opts.shapes {
            Some(p) => p.clone(),
            None => match conf.option("shapeFile") {
                Some(v) => dir.join(&v[0]),
                None => return Err(err("no shapeFile keyword: give --shapes FILE".into())),
            },
        };
        let shapes = read_shapes(&shapes_path)?;
        match conf.option("forceLaw").map(|v| v[0].as_str()) {
            Some("StickedLinks") => {}
            other => {
                return Err(err(format!(
                    "forceLaw is {other:?}: only StickedLinks (glued sectors, frictional contacts) maps to this program's laws"
                )));
            }
        }
        Ok(Files {
            conf_path: conf_path.to_path_buf(),
            conf,
            shapes_path,
            shapes,
        })
    }

    /// An error in the configuration, at `line` if known.
    fn err(&self, line: Option<usize>, message: String) -> RockableError {
        RockableError {
            path: self.conf_path.clone(),
            line,
            message,
        }
    }

    /// An error about the sector shape `name`, in the shape library.
    fn shape_err(&self, name: &str, m: String) -> RockableError {
        RockableError {
            path: self.shapes_path.clone(),
            line: None,
            message: format!("shape '{name}': {m}"),
        }
    }

    /// The shape of particle `p`, unscaled.
    fn shape_of(&self, p: &Particle) -> Result<&RockableShape, RockableError> {
        if p.homothety != 1.0 {
            return Err(self.err(
                Some(p.line),
                format!(
                    "homothety {} : scaled shapes are not imported (use 1)",
                    p.homothety
                ),
            ));
        }
        self.shapes
            .iter()
            .find(|s| s.name == p.shape)
            .ok_or_else(|| {
                self.err(
                    Some(p.line),
                    format!(
                        "shape '{}' is not in {}",
                        p.shape,
                        self.shapes_path.display()
                    ),
                )
            })
    }
}

/// The free particles: the sectors of alike tubes, of one shape and group.
struct Sectors<'f> {
    /// Their indices in the file (after the driven ones).
    free: Vec<usize>,
    shape: &'f RockableShape,
    group: u32,
    density: f64,
    /// Cluster id and its particles, in order of first appearance.
    clusters: Vec<(u32, Vec<usize>)>,
    /// Particles per cluster.
    per: usize,
}

impl<'f> Sectors<'f> {
    fn of(files: &'f Files) -> Result<Sectors<'f>, RockableError> {
        let conf = &files.conf;
        let free: Vec<usize> = (conf.n_driven()..conf.particles.len()).collect();
        let Some(&first) = free.first() else {
            return Err(files.err(
                None,
                "no free particles (all are driven): nothing to import".into(),
            ));
        };
        let shape = files.shape_of(&conf.particles[first])?;
        let group = conf.particles[first].group;
        for &k in &free {
            let p = &conf.particles[k];
            let s = files.shape_of(p)?;
            if s.name != shape.name || p.group != group {
                return Err(files.err(
                    Some(p.line),
                    format!(
                        "free particles must share one shape and group (here '{}' group {}, first '{}' group {group})",
                        s.name, p.group, shape.name
                    ),
                ));
            }
        }
        let mut clusters: Vec<(u32, Vec<usize>)> = Vec::new();
        for &k in &free {
            let c = conf.particles[k].cluster;
            match clusters.iter_mut().find(|(id, _)| *id == c) {
                Some((_, v)) => v.push(k),
                None => clusters.push((c, vec![k])),
            }
        }
        let per = clusters[0].1.len();
        if let Some((id, v)) = clusters.iter().find(|(_, v)| v.len() != per) {
            return Err(files.err(
                Some(conf.particles[v[0]].line),
                format!(
                    "cluster {id} has {} particles, cluster {} has {per}: tubes must be alike",
                    v.len(),
                    clusters[0].0
                ),
            ));
        }
        let density = *conf.densities.get(&group).ok_or_else(|| {
            files.err(
                None,
                format!("no 'density {group} ...' for the sectors' group {group}"),
            )
        })?;
        Ok(Sectors {
            free,
            shape,
            group,
            density,
            clusters,
            per,
        })
    }
}

/// The tube the sectors make, and how the file's sector shape sits on this program's sector.
struct Tube {
    geom: TubeGeometry,
    sector: SectorBody,
    /// Our sector's vertices, body frame.
    ours: Vec<DVec3>,
    /// The file's sector vertices, shape frame.
    theirs: Vec<DVec3>,
    frame: FrameMatch,
}

impl Tube {
    /// The exact tube of a `# shellcrush-tube` comment, or the one inferred from the shape.
    fn of(files: &Files, sectors: &Sectors) -> Result<Tube, RockableError> {
        let (per, density, group) = (sectors.per, sectors.density, sectors.group);
        let shape_err = |m: String| files.shape_err(&sectors.shape.name, m);
        let geom = match exact_geometry(&files.conf) {
            Some(g) => g.map_err(|m| files.err(None, m))?,
            None => infer_geometry(sectors.shape, per, density).map_err(shape_err)?,
        };
        if geom.n_circ * geom.n_axial != per {
            return Err(files.err(
                None,
                format!(
                    "clusters of {per} particles, but the tube has {} x {} sectors",
                    geom.n_circ, geom.n_axial
                ),
            ));
        }
        if geom.density != density {
            return Err(files.err(
                None,
                format!(
                    "density {group} = {density} differs from the tube's {} in the shellcrush-tube comment",
                    geom.density
                ),
            ));
        }
        let sector = geom.sector_body().map_err(|e| shape_err(e.to_string()))?;
        let ours: Vec<DVec3> = sector.shape.vertices.clone();
        let theirs: Vec<DVec3> = sectors.shape.vertices.iter().map(|&v| v3(v)).collect();
        let frame = match_frame(&ours, &theirs).ok_or_else(|| {
            shape_err(format!(
                "its vertices are not those of the sector this program builds for the inferred tube {geom:?}"
            ))
        })?;
        Ok(Tube {
            geom,
            sector,
            ours,
            theirs,
            frame,
        })
    }

    /// The pose of a free particle in this program's body frame.
    fn pose(&self, p: &Particle) -> (DVec3, DQuat) {
        let q = orientation(p);
        (
            v3(p.position) + q * self.frame.offset,
            q * self.frame.rotation,
        )
    }
}

/// The sample's bodies, tube by tube, sectors in placement order.
struct Bodies {
    /// For each body, the particle index in the file.
    particle_of_body: Vec<usize>,
    /// For each body, its position and orientation.
    poses: Vec<(DVec3, DQuat)>,
}

impl Bodies {
    /// Gives each cluster's particles their places in one tube.
    fn place(files: &Files, sectors: &Sectors, tube: &Tube) -> Result<Bodies, RockableError> {
        let conf = &files.conf;
        let geom = &tube.geom;
        let placements = geom.placements(&tube.sector, 0.0);
        let mut particle_of_body = Vec::with_capacity(sectors.free.len());
        let mut poses: Vec<(DVec3, DQuat)> = Vec::with_capacity(sectors.free.len());
        for (id, members) in &sectors.clusters {
            let slots = assign_tube(conf, members, &placements, &|p| tube.pose(p)).ok_or_else(|| {
                files.err(
                    Some(conf.particles[members[0]].line),
                    format!(
                        "cluster {id}: its particles are not the {} x {} sectors of one tube of {geom:?} (fragments moved too far apart to tell their places?)",
                        geom.n_circ, geom.n_axial
                    ),
                )
            })?;
            for k in slots {
                particle_of_body.push(k);
                poses.push(tube.pose(&conf.particles[k]));
            }
        }
        Ok(Bodies {
            particle_of_body,
            poses,
        })
    }

    fn body_of_particle(&self, k: usize) -> Option<usize> {
        self.particle_of_body.iter().position(|&p| p == k)
    }

    /// Puts the scene's bodies where the file's particles are, moving as they move.
    fn set_motion(&self, conf: &RockableConf, scene: &mut Scene) {
        for (b, (pose, &k)) in scene
            .bodies
            .iter_mut()
            .zip(self.poses.iter().zip(&self.particle_of_body))
        {
            let p = &conf.particles[k];
            b.position = pose.0;
            b.orientation = pose.1;
            b.velocity = v3(p.velocity);
            b.angular_velocity = v3(p.angular_velocity);
        }
    }

    /// Where vertex `v` of body `body` is.
    fn world_vertex(&self, tube: &Tube, body: usize, v: usize) -> DVec3 {
        let (position, rotation) = self.poses[body];
        position + rotation * tube.ours[v]
    }
}

/// The interfaces of the tubes that hold: glued at loading or listed in the file, bond for bond.
struct Holding {
    /// One per interface of the scene.
    holds: Vec<bool>,
    /// Bonds of the holding interfaces.
    bonds: usize,
    /// Largest gap between the two vertex spheres of a listed bond, m.
    max_gap: f64,
}

impl Holding {
    fn of(
        files: &Files,
        sectors: &Sectors,
        tube: &Tube,
        bodies: &Bodies,
        scene: &Scene,
        warnings: &mut Vec<String>,
    ) -> Result<Holding, RockableError> {
        let conf = &files.conf;
        // `stickVerticesInClusters eps` is a set-up command: the native code glues, at loading, every pair
        // of vertices of a cluster closer than eps (sphere surfaces). Applied here the same way, to the
        // tube's links; the `Interfaces` records, if any, come on top.
        let stick = conf.number("stickVerticesInClusters");
        let mut holds: Vec<bool> = match stick {
            Some(eps) => scene
                .interfaces
                .iter()
                .map(|f| {
                    f.links.iter().all(|l| {
                        let gap = (bodies.world_vertex(tube, f.a as usize, l.va as usize)
                            - bodies.world_vertex(tube, f.b as usize, l.vb as usize))
                        .length()
                            - 2.0 * sectors.shape.radius;
                        gap <= eps
                    })
                })
                .collect(),
            None => vec![false; scene.interfaces.len()],
        };
        let stuck = holds.iter().filter(|h| **h).count();
        if stick.is_some() {
            warnings.push(format!(
                "stickVerticesInClusters: {stuck} of {} interfaces glued at loading, as the native code does",
                holds.len()
            ));
        }
        let mut max_gap = 0.0f64;
        for f in &conf.interfaces {
            let at = |m: String| files.err(Some(f.line), m);
            let (Some(bi), Some(bj)) = (bodies.body_of_particle(f.i), bodies.body_of_particle(f.j))
            else {
                return Err(at(format!(
                    "interface {} {} involves a driven particle",
                    f.i, f.j
                )));
            };
            let Some(k) = scene.interfaces.iter().position(|s| {
                (s.a as usize, s.b as usize) == (bi, bj) || (s.a as usize, s.b as usize) == (bj, bi)
            }) else {
                return Err(at(format!(
                    "particles {} and {} are not adjacent sectors of one tube",
                    f.i, f.j
                )));
            };
            if holds[k] && stick.is_none() {
                return Err(at(format!("interface {} {} is listed twice", f.i, f.j)));
            }
            let gap = listed_bonds_gap(
                f,
                (bi, bj),
                &scene.interfaces[k],
                tube,
                bodies,
                conf,
                sectors,
            )
            .map_err(at)?;
            max_gap = max_gap.max(gap);
            holds[k] = true;
        }
        let bonds: usize = scene
            .interfaces
            .iter()
            .zip(&holds)
            .filter(|(_, h)| **h)
            .map(|(f, _)| f.links.len())
            .sum();
        Ok(Holding {
            holds,
            bonds,
            max_gap,
        })
    }
}

/// Checks that the bonds of the file's interface `f`, between bodies `bi` and `bj`, are the links of
/// the tube's interface `s`, vertex pair for vertex pair; returns their largest sphere gap, m.
fn listed_bonds_gap(
    f: &ConfInterface,
    (bi, bj): (usize, usize),
    s: &SceneInterface,
    tube: &Tube,
    bodies: &Bodies,
    conf: &RockableConf,
    sectors: &Sectors,
) -> Result<f64, String> {
    let tol = 1e-7 * tube.geom.outer_diameter;
    let their_world = |k: usize, v: usize| -> Option<DVec3> {
        let p = &conf.particles[k];
        tube.theirs
            .get(v)
            .map(|&x| v3(p.position) + orientation(p) * x)
    };
    let our_vertex_at = |body: usize, w: DVec3| {
        (0..tube.ours.len()).find(|&v| (bodies.world_vertex(tube, body, v) - w).length() < tol)
    };
    let mut max_gap = 0.0f64;
    let mut found: Vec<(u16, u16)> = Vec::with_capacity(f.links.len());
    for &(kind, isub, jsub) in &f.links {
        if kind != 0 {
            return Err(format!(
                "bond type {kind}: only vertex-vertex bonds (type 0) are imported"
            ));
        }
        let (Some(wi), Some(wj)) = (their_world(f.i, isub), their_world(f.j, jsub)) else {
            return Err(format!(
                "bond vertex {isub} or {jsub} is beyond the shape's {} vertices",
                tube.theirs.len()
            ));
        };
        // dn0 = 0: the two vertex spheres touch, their centres 2r apart.
        max_gap = max_gap.max(((wi - wj).length() - 2.0 * sectors.shape.radius).abs());
        let (Some(vi), Some(vj)) = (our_vertex_at(bi, wi), our_vertex_at(bj, wj)) else {
            return Err("a bond vertex has no counterpart in the sector".into());
        };
        found.push(if s.a as usize == bi {
            (vi as u16, vj as u16)
        } else {
            (vj as u16, vi as u16)
        });
    }
    let mut expected: Vec<(u16, u16)> = s.links.iter().map(|l| (l.va, l.vb)).collect();
    found.sort_unstable();
    expected.sort_unstable();
    if found != expected {
        return Err(format!(
            "the bonds of interface {} {} are vertex pairs {found:?} of this program's sectors; the tube glues {expected:?}",
            f.i, f.j
        ));
    }
    Ok(max_gap)
}

/// The interaction records that are contacts, not bonds; warns if any record carries a force (they
/// start relaxed here).
fn contacts_in_file(conf: &RockableConf, warnings: &mut Vec<String>) -> usize {
    let is_bond = |r: &Interaction| {
        r.kind == 0
            && conf.interfaces.iter().any(|f| {
                (f.i, f.j) == (r.i, r.j)
                    && f.links.iter().any(|&(_, a, b)| (a, b) == (r.isub, r.jsub))
            })
    };
    let forces: Vec<f64> = conf
        .interactions
        .iter()
        .map(|r| r.normal_force.abs().max(v3(r.tangential_force).length()))
        .filter(|f| *f > 0.0)
        .collect();
    if !forces.is_empty() {
        warnings.push(format!(
            "{} interaction records carry forces (up to {:.3e} N): bond and contact springs start relaxed here",
            forces.len(),
            forces.iter().fold(0.0f64, |a, &b| a.max(b))
        ));
    }
    conf.interactions.iter().filter(|r| !is_bond(r)).count()
}

/// The engine state of the scene at the file's time: the interfaces that do not hold broken then, no
/// links of theirs, no contacts.
fn initial_state(
    scene: Scene,
    params: EngineParams,
    holds: &[bool],
    time: f64,
) -> Result<EngineState, String> {
    let engine = Engine::new(scene, params).map_err(|e| e.to_string())?;
    let mut state = engine.state();
    state.time = time;
    state.steps = 0;
    for (b, h) in state.broken_at.iter_mut().zip(holds) {
        *b = if *h { None } else { Some(time) };
    }
    state.links = engine
        .links()
        .iter()
        .zip(&state.links)
        .filter(|(l, _)| holds[l.interface as usize])
        .map(|(_, s)| *s)
        .collect();
    state = state.without_walls();
    state.contacts.clear();
    Ok(state)
}

/// The exact tube of a `# shellcrush-tube` comment, if the file has one.
fn exact_geometry(conf: &RockableConf) -> Option<Result<TubeGeometry, String>> {
    let c = conf
        .comments
        .iter()
        .find_map(|c| c.strip_prefix(TUBE_COMMENT))?;
    Some(
        serde_json::from_str::<TubeGeometry>(c)
            .map_err(|e| format!("the shellcrush-tube comment is not a tube: {e}"))
            .and_then(|g| g.validate("shellcrush-tube ").map(|_| g)),
    )
}

fn round12(x: f64) -> f64 {
    format!("{x:.11e}")
        .parse()
        .expect("a formatted number parses")
}

/// The tube whose sectors have this shape: side faces make the sector angle, end faces are trapezoids
/// (inner and outer chords), inner and outer faces are rectangles.
pub fn infer_geometry(
    s: &RockableShape,
    n_sectors: usize,
    density: f64,
) -> Result<TubeGeometry, String> {
    if s.vertices.len() != 8 || s.faces.len() != 6 || s.faces.iter().any(|f| f.len() != 4) {
        return Err(format!(
            "{} vertices and {} faces: a tube sector has 8 vertices and 6 four-sided faces",
            s.vertices.len(),
            s.faces.len()
        ));
    }
    let v: Vec<DVec3> = s.vertices.iter().map(|&x| v3(x)).collect();
    let centroid = v.iter().copied().sum::<DVec3>() / 8.0;
    let normal = |f: &[usize]| {
        let mut n = DVec3::ZERO;
        for k in 0..f.len() {
            let (a, b) = (v[f[k]], v[f[(k + 1) % f.len()]]);
            n += a.cross(b);
        }
        let n = n.normalize();
        if n.dot(v[f[0]] - centroid) < 0.0 {
            -n
        } else {
            n
        }
    };
    let center = |f: &[usize]| f.iter().map(|&i| v[i]).sum::<DVec3>() / f.len() as f64;
    let rectangle = |f: &[usize]| {
        let e = |k: usize| (v[f[(k + 1) % 4]] - v[f[k]]).length();
        (e(0) - e(2)).abs() < 1e-9 * e(0) && (e(1) - e(3)).abs() < 1e-9 * e(1)
    };
    let area = |f: &[usize]| ((v[f[2]] - v[f[0]]).cross(v[f[3]] - v[f[1]])).length() / 2.0;
    let mut pairs = Vec::new();
    for a in 0..6 {
        for b in a + 1..6 {
            if s.faces[a].iter().all(|x| !s.faces[b].contains(x)) {
                pairs.push((a, b));
            }
        }
    }
    if pairs.len() != 3 {
        return Err("the faces do not form three opposite pairs".into());
    }
    let parallel =
        |(a, b): (usize, usize)| normal(&s.faces[a]).dot(normal(&s.faces[b])) < -1.0 + 1e-9;
    let side = pairs
        .iter()
        .copied()
        .filter(|&p| !parallel(p))
        .collect::<Vec<_>>();
    let ends = pairs
        .iter()
        .copied()
        .filter(|&(a, b)| parallel((a, b)) && !rectangle(&s.faces[a]) && !rectangle(&s.faces[b]))
        .collect::<Vec<_>>();
    let walls = pairs
        .iter()
        .copied()
        .filter(|&(a, b)| parallel((a, b)) && rectangle(&s.faces[a]) && rectangle(&s.faces[b]))
        .collect::<Vec<_>>();
    let ([side], [ends], [walls]) = (side.as_slice(), ends.as_slice(), walls.as_slice()) else {
        return Err(
            "the faces are not two radial sides, two trapezoidal ends and two rectangular walls"
                .into(),
        );
    };
    let theta = (-normal(&s.faces[side.0]).dot(normal(&s.faces[side.1])))
        .clamp(-1.0, 1.0)
        .acos();
    let n = 2.0 * std::f64::consts::PI / theta;
    let n_circ = n.round() as usize;
    if (n - n_circ as f64).abs() > 1e-6 * n || n_circ < 3 {
        return Err(format!(
            "its side faces make {:.6} deg: not 360/N for a whole N",
            theta.to_degrees()
        ));
    }
    let (inner, outer) = if area(&s.faces[walls.0]) < area(&s.faces[walls.1]) {
        (&s.faces[walls.0], &s.faces[walls.1])
    } else {
        (&s.faces[walls.1], &s.faces[walls.0])
    };
    let end = &s.faces[ends.0];
    let hz = (center(&s.faces[ends.0]) - center(&s.faces[ends.1]))
        .dot(normal(end))
        .abs()
        / 2.0;
    let chord = |wall: &[usize]| {
        let on: Vec<usize> = end.iter().copied().filter(|i| wall.contains(i)).collect();
        (v[on[0]] - v[on[1]]).length()
    };
    let r = s.radius;
    let (sh, ch) = (theta / 2.0).sin_cos();
    let rho = |w: f64| (((w / 2.0 + r * ch) / sh).powi(2) + r * r).sqrt();
    let (r_in, r_out) = (rho(chord(inner)) - r, rho(chord(outer)) + r);
    if !n_sectors.is_multiple_of(n_circ) {
        return Err(format!(
            "{n_sectors} sectors per cluster is not a multiple of N_circ = {n_circ}"
        ));
    }
    let n_axial = n_sectors / n_circ;
    let g = TubeGeometry {
        outer_diameter: round12(2.0 * r_out),
        length: round12(n_axial as f64 * (2.0 * hz + 2.0 * r)),
        wall_thickness: round12(r_out - r_in),
        n_circ,
        n_axial,
        sphere_radius: r,
        density,
    };
    g.validate("inferred tube ")?;
    Ok(g)
}

/// How the file's shape frame sits relative to this program's sector body frame:
/// file vertex = rotation * our vertex + offset.
#[derive(Clone, Copy, Debug)]
pub struct FrameMatch {
    /// Rotation from our body frame to the file's shape frame (a signed axis permutation).
    pub rotation: DQuat,
    /// Our centre of mass in the file's shape frame, m.
    pub offset: DVec3,
    /// File axis carrying our body axis k.
    pub axis: [usize; 3],
    /// Largest vertex distance after the match, m.
    pub mismatch: f64,
}

/// Finds the signed axis permutation and offset that carry `ours` onto `theirs` (as sets of points).
pub fn match_frame(ours: &[DVec3], theirs: &[DVec3]) -> Option<FrameMatch> {
    if ours.len() != theirs.len() {
        return None;
    }
    let size = theirs.iter().map(|v| v.length()).fold(0.0, f64::max);
    let tol = 1e-7 * size;
    let mut best: Option<FrameMatch> = None;
    for perm in [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ] {
        for signs in 0..8u32 {
            let sign = |k: usize| if signs >> k & 1 == 1 { -1.0 } else { 1.0 };
            // Column k: where our axis k goes.
            let col = |k: usize| {
                let mut c = [0.0; 3];
                c[perm[k]] = sign(k);
                DVec3::from_array(c)
            };
            let m = DMat3::from_cols(col(0), col(1), col(2));
            if m.determinant() < 0.0 {
                continue;
            }
            let mapped: Vec<DVec3> = ours.iter().map(|&v| m * v).collect();
            let n = ours.len() as f64;
            let offset = theirs.iter().copied().sum::<DVec3>() / n
                - mapped.iter().copied().sum::<DVec3>() / n;
            let mut used = vec![false; theirs.len()];
            let mut worst = 0.0f64;
            let ok = mapped.iter().all(|&u| {
                let (j, d) = theirs
                    .iter()
                    .enumerate()
                    .map(|(j, &t)| (j, (t - (u + offset)).length()))
                    .fold(
                        (usize::MAX, f64::INFINITY),
                        |a, b| if b.1 < a.1 { b } else { a },
                    );
                worst = worst.max(d);
                let fresh = j != usize::MAX && !used[j];
                if fresh {
                    used[j] = true;
                }
                fresh && d < tol
            });
            if ok && best.is_none_or(|b| worst < b.mismatch) {
                best = Some(FrameMatch {
                    rotation: if m == DMat3::IDENTITY {
                        DQuat::IDENTITY
                    } else {
                        DQuat::from_mat3(&m)
                    },
                    offset,
                    axis: perm,
                    mismatch: worst,
                });
            }
        }
    }
    best
}

/// The particles of one cluster in placement order, or None if they are not a tube's sectors.
///
/// The tube's frame is anchored on one particle taken as circumferential sector 0 of an axial slice;
/// every other particle must then sit nearer to one free place than 0.3 times the spacing of the
/// places, turned by less than 20 degrees from it: a deposited or compressed tube, or one broken into
/// fragments that have not moved apart, is recognised. Of all anchors the one with the smallest
/// residual wins (the least deformed part of the tube sets the frame). The bonds are then checked
/// exactly, vertex by vertex, by the caller.
fn assign_tube(
    conf: &RockableConf,
    members: &[usize],
    placements: &[crate::geometry::tube::SectorPlacement],
    pose: &dyn Fn(&Particle) -> (DVec3, DQuat),
) -> Option<Vec<usize>> {
    let spacing = placements
        .iter()
        .enumerate()
        .flat_map(|(a, p)| {
            placements[a + 1..]
                .iter()
                .map(move |q| (p.position - q.position).length())
        })
        .fold(f64::INFINITY, f64::min);
    let reach = if spacing.is_finite() {
        0.3 * spacing
    } else {
        f64::INFINITY
    };
    let max_turn_cos = (10.0f64).to_radians().cos();
    let poses: Vec<(DVec3, DQuat)> = members.iter().map(|&k| pose(&conf.particles[k])).collect();
    let mut best: Option<(f64, Vec<usize>)> = None;
    for &(p0, q0) in &poses {
        'anchor: for anchor in placements.iter().filter(|p| p.circ == 0) {
            let rot = q0 * anchor.orientation.inverse();
            let origin = p0 - rot * anchor.position;
            let mut slots = vec![usize::MAX; placements.len()];
            let mut residual = 0.0;
            for (&k, &(p, q)) in members.iter().zip(&poses) {
                let local = rot.inverse() * (p - origin);
                let (slot, d) = placements
                    .iter()
                    .enumerate()
                    .map(|(s, pl)| (s, (pl.position - local).length()))
                    .fold(
                        (usize::MAX, f64::INFINITY),
                        |a, b| if b.1 < a.1 { b } else { a },
                    );
                // A sector far from every placement (a coordinate of 1e300, a NaN) leaves no slot.
                if slot == usize::MAX || !(d <= reach) {
                    continue 'anchor;
                }
                let turn = (rot * placements[slot].orientation).dot(q).abs();
                if turn < max_turn_cos || slots[slot] != usize::MAX {
                    continue 'anchor;
                }
                slots[slot] = k;
                residual += d * d;
            }
            if slots.contains(&usize::MAX) {
                continue;
            }
            if best.as_ref().is_none_or(|b| residual < b.0) {
                best = Some((residual, slots));
            }
        }
    }
    best.map(|b| b.1)
}

/// The driving system (`--driving`, else `drivingSystem.txt` next to the configuration if present) and
/// the velocity it gives each driven particle (None: not controlled, held still).
fn driven_velocities(
    conf: &RockableConf,
    conf_path: &Path,
    opts: &ImportOptions,
    warnings: &mut Vec<String>,
) -> Result<(Option<PathBuf>, Vec<Option<DVec3>>), RockableError> {
    let dir = conf_path.parent().unwrap_or(Path::new("."));
    let driving = match &opts.driving {
        Some(p) => Some(p.clone()),
        None => Some(dir.join("drivingSystem.txt")).filter(|p| p.exists()),
    };
    let n_driven = conf.n_driven();
    let mut velocity: Vec<Option<DVec3>> = vec![None; n_driven];
    if let Some(path) = &driving {
        let (controls, t) = read_driving(path)?;
        for c in controls {
            if c.body >= n_driven {
                return Err(t.error_at(
                    c.line,
                    format!(
                        "body {} is not one of the {n_driven} driven particles",
                        c.body
                    ),
                ));
            }
            velocity[c.body].get_or_insert(DVec3::ZERO)[c.axis] = c.velocity;
        }
    } else if n_driven > 0 {
        warnings.push(
            "no drivingSystem.txt next to the configuration: the driven bodies are held still, as the native code holds them".into(),
        );
    }
    Ok((driving, velocity))
}

/// Walls from the driven particles.
struct DrivenWalls {
    walls: Vec<SampleWall>,
    driving: Option<PathBuf>,
}

fn driven_walls<'s>(
    conf: &RockableConf,
    conf_path: &Path,
    opts: &ImportOptions,
    shape_of: &dyn Fn(&Particle) -> Result<&'s RockableShape, RockableError>,
    free: &[usize],
    warnings: &mut Vec<String>,
) -> Result<DrivenWalls, RockableError> {
    let (driving, velocity) = driven_velocities(conf, conf_path, opts, warnings)?;
    let n_driven = conf.n_driven();
    let centroid = free
        .iter()
        .map(|&k| v3(conf.particles[k].position))
        .sum::<DVec3>()
        / free.len() as f64;
    let exact: Vec<SampleWall> = conf
        .comments
        .iter()
        .filter_map(|c| c.strip_prefix(WALL_COMMENT))
        .map(serde_json::from_str)
        .collect::<Result<_, _>>()
        .map_err(|e| RockableError {
            path: conf_path.to_path_buf(),
            line: None,
            message: format!("a shellcrush-wall comment is not a wall: {e}"),
        })?;
    let unique = |name: &str| {
        conf.particles[..n_driven]
            .iter()
            .filter(|p| p.shape == name)
            .count()
            == 1
    };
    let mut walls = Vec::with_capacity(n_driven);
    for (k, vel) in velocity.iter().enumerate() {
        let p = &conf.particles[k];
        let s = shape_of(p)?;
        if s.faces.len() != 1 || s.faces[0].len() < 3 {
            return Err(RockableError {
                path: conf_path.to_path_buf(),
                line: Some(p.line),
                message: format!(
                    "driven particle {k} (shape '{}', {} faces): only flat plates (one face) are imported as walls",
                    s.name,
                    s.faces.len()
                ),
            });
        }
        let q = orientation(p);
        let f = &s.faces[0];
        let vert = |i: usize| v3(p.position) + q * v3(s.vertices[f[i]]);
        let mut n = DVec3::ZERO;
        for i in 0..f.len() {
            n += vert(i).cross(vert((i + 1) % f.len()));
        }
        let mut n = n.normalize();
        if n.dot(centroid - vert(0)) < 0.0 {
            n = -n;
        }
        let wall = SampleWall {
            name: if unique(&s.name) {
                s.name.clone()
            } else {
                format!("{}-{k}", s.name)
            },
            point: vert(0) + n * s.radius,
            normal: n,
            // As in the native code: controlled components move, everything else of a driven body is still.
            velocity: vel.unwrap_or(DVec3::ZERO),
        };
        // An exported wall comes back exactly (any point of the plane is as good; the comment's is the
        // sample's own), provided it is the same plane.
        let wall = match exact.get(k) {
            Some(e) if exact.len() == n_driven => {
                let same = e.normal.abs_diff_eq(wall.normal, 1e-12)
                    && (e.point - wall.point).dot(e.normal).abs()
                        < 1e-12 * (1.0 + e.point.length())
                    && e.velocity == wall.velocity;
                if !same {
                    return Err(RockableError {
                        path: conf_path.to_path_buf(),
                        line: Some(p.line),
                        message: format!(
                            "driven particle {k} is not the plane of its shellcrush-wall comment"
                        ),
                    });
                }
                e.clone()
            }
            _ => wall,
        };
        walls.push(wall);
    }
    Ok(DrivenWalls { walls, driving })
}

fn contact_law(
    conf: &RockableConf,
    g1: u32,
    g2: u32,
    warnings: &mut Vec<String>,
) -> Result<ContactConfig, String> {
    let get = |k: &str| {
        conf.law(k, g1, g2)
            .ok_or_else(|| format!("{k} {g1} {g2} is not given"))
    };
    let en2 = get("en2Contact")?;
    let (restitution_squared, damping_ratio) = if en2 <= 0.0 {
        (None, Some(1.0))
    } else {
        (Some(en2.min(1.0)), None)
    };
    for k in ["krContact", "murContact"] {
        if let Some(v) = conf.law(k, g1, g2).filter(|v| *v != 0.0) {
            warnings.push(format!(
                "{k} {g1} {g2} = {v}: rolling resistance is not modelled"
            ));
        }
    }
    Ok(ContactConfig {
        kn: get("knContact")?,
        kt: get("ktContact")?,
        mu: get("muContact")?,
        restitution_squared,
        damping_ratio,
    })
}

/// The laws of the file as a model config (and `[urc]` when the case is a URC).
fn model_config(
    conf: &RockableConf,
    geom: &TubeGeometry,
    g: u32,
    walls: &[SampleWall],
    warnings: &mut Vec<String>,
) -> Result<(UrcConfig, bool), String> {
    let bond = |k: &str| {
        conf.law(k, g, g)
            .ok_or_else(|| format!("{k} {g} {g} is not given"))
    };
    match conf.law("mom0InnerBond", g, g) {
        None | Some(0.0) => warnings.push(
            "mom0InnerBond is unset (0): the native yield function is NaN and its bonds never break; here they break by f_I and f_II".into(),
        ),
        Some(m) if m < 1e19 => warnings.push(format!("mom0InnerBond = {m} N m: the bending-moment term is not modelled")),
        Some(_) => {}
    }
    if let Some(e) = conf.law("en2InnerBond", g, g).filter(|e| *e < 1.0) {
        warnings.push(format!(
            "en2InnerBond = {e}: bond damping is not modelled (links are undamped)"
        ));
    }
    if let Some(k) = conf.law("krInnerBond", g, g).filter(|k| *k != 0.0) {
        warnings.push(format!(
            "krInnerBond = {k}: bond rolling stiffness is not modelled"
        ));
    }
    let links = LinkConfig {
        k_normal: bond("knInnerBond")?,
        k_tangential: bond("ktInnerBond")?,
        strength_normal: bond("fn0InnerBond")?,
        strength_tangential: Some(bond("ft0InnerBond")?),
        strength_ratio: None,
        q: bond("powInnerBond")?,
        reference_n_circ: geom.n_circ,
        reference_n_axial: geom.n_axial,
        ..LinkConfig::default()
    };
    let wall_group = conf
        .particles
        .iter()
        .take(conf.n_driven())
        .map(|p| p.group)
        .next();
    let contact = ContactsConfig {
        sector: contact_law(conf, g, g, warnings)?,
        wall: match wall_group {
            Some(w) => contact_law(conf, g, w, warnings)?,
            None => ContactsConfig::default().wall,
        },
    };
    let gravity = conf
        .option("gravity")
        .map(|v| {
            [
                v[0].parse().unwrap_or(0.0),
                v[1].parse().unwrap_or(0.0),
                v[2].parse().unwrap_or(0.0),
            ]
        })
        .unwrap_or([0.0; 3]);
    for k in ["VelocityBarrier", "AngularVelocityBarrier"] {
        if conf.number(k).is_some_and(|v| v != 0.0) {
            warnings.push(format!("{k} is set: velocity barriers are not modelled"));
        }
    }
    let engine = EngineConfig {
        dt: conf.number("dt").map_or(DtSetting::Auto, DtSetting::Fixed),
        cundall_damping: conf.number("numericalDampingCoeff").unwrap_or(0.0),
        gravity,
        ..EngineConfig::default()
    };
    // A URC: two plates normal to y, the second driven along its normal, the first fixed.
    let urc = match walls {
        [bottom, top]
            if bottom.normal.abs_diff_eq(DVec3::Y, 1e-12)
                && top.normal.abs_diff_eq(-DVec3::Y, 1e-12)
                && bottom.velocity == DVec3::ZERO
                && top.velocity.x == 0.0
                && top.velocity.z == 0.0
                && top.velocity.y < 0.0 =>
        {
            let v = -top.velocity.y;
            let span = conf.number("tmax").unwrap_or(0.0) - conf.number("t").unwrap_or(0.0);
            Some(UrcParams {
                plate_velocity: v,
                max_displacement: if span > 0.0 {
                    v * span
                } else {
                    UrcParams::default().max_displacement
                },
                stop_fragments: 0,
                collapse_force_fraction: 0.0,
                ..UrcParams::default()
            })
        }
        _ => None,
    };
    let is_urc = urc.is_some();
    Ok((
        UrcConfig {
            tube: geom.clone(),
            links,
            contact,
            engine,
            urc: urc.unwrap_or_default(),
        },
        is_urc,
    ))
}
