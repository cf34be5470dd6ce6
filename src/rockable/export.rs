//! A shellcrush sample as a native configuration and shape library that Rockable reads and runs.
//!
//! Written into DIR: `input.txt` (the configuration), `shapes.shp` (the sector, one plate per flat
//! wall, and for a sample with a cell a polygonal mould) and `drivingSystem.txt` (moving walls), with:
//! - the sector in this program's body frame (principal axes, origin at the centre of mass), so that a
//!   particle's position and orientation are the body's own, bit for bit;
//! - `# shellcrush-tube {json}`, the exact tube, and `# shellcrush-wall {json}` for each wall of the
//!   sample, which [`super::import`] reads back (numbers of the native records are written in shortest
//!   round-trip form, so an exported sample without a cell reads back as the same sample; a cell's
//!   mould is not imported);
//! - the links of holding interfaces as `Interfaces` and relaxed vertex-vertex `Interactions` (broken
//!   interfaces are left out);
//! - the model's laws as the `StickedLinks` tables, with `mom0InnerBond 1e20` (unset it would be 0, the
//!   native yield NaN and its bonds unbreakable) and `en2InnerBond 1` (our links are undamped; the native
//!   bond's tangential viscosity would accumulate into its spring);
//! - `ParamsInInterfaces 0`: one f_I* for all bonds. Weibull-scattered strengths cannot be carried this
//!   way; the export then writes the nominal strength and says so.
//!
//! Each flat wall becomes a square plate of the sector's sphere radius whose dilated face lies on the
//! wall plane; a cell becomes a 72-sided polygonal mould whose faces touch the cylinder at their centres
//! (the corners stand 0.1 % of the radius further out) between a bottom and a top plate.

use super::conf_file::{Interaction, Interface, Particle, RockableConf, format_conf};
use super::import::{TUBE_COMMENT, WALL_COMMENT};
use super::shape_file::{Obb, RockableShape, format_shapes};
use crate::config::{ContactConfig, DtSetting, Model};
use crate::engine::Engine;
use crate::engine::bodies::BodyStore;
use crate::geometry::TubeGeometry;
use crate::io::run_record::civil_from_days;
use crate::io::sample::SampleWall;
use crate::io::{OutputError, Sample, ensure_dir};
use crate::math::{DQuat, DVec3};
use crate::model::link_law::{LinkLaw, LinkStrength};
use crate::protocols::RunError;
use crate::protocols::oedometer::{OedometerConfig, Phase, RateControl};
use crate::protocols::packing::sample_scene;
use crate::protocols::urc::UrcConfig;
use crate::scene::{Scene, StrengthModel};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// Sides of the polygonal mould that stands for a cylindrical cell.
pub const MOULD_SIDES: usize = 72;

/// What was written.
#[derive(Clone, Debug, Serialize)]
pub struct ExportReport {
    /// Particles: driven bodies first.
    pub particles: usize,
    /// Driven bodies (plates, mould).
    pub driven: usize,
    /// Holding interfaces written.
    pub interfaces: usize,
    /// Time step written, s.
    pub dt_s: f64,
    /// End time written, s.
    pub tmax_s: f64,
    /// What the native files cannot carry.
    pub warnings: Vec<String>,
}

fn a3(v: DVec3) -> [f64; 3] {
    v.to_array()
}

fn e2_of(c: &ContactConfig) -> f64 {
    match (c.restitution_squared, c.damping_ratio) {
        (Some(e2), _) => e2,
        (None, Some(z)) if z >= 1.0 => 0.0,
        (None, Some(z)) => (-2.0 * std::f64::consts::PI * z / (1.0 - z * z).sqrt()).exp(),
        (None, None) => 0.1,
    }
}

fn obb_of(vertices: &[[f64; 3]], r: f64) -> Obb {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for v in vertices {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    Obb {
        extent: std::array::from_fn(|k| (hi[k] - lo[k]) / 2.0 + r),
        axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        center: std::array::from_fn(|k| (hi[k] + lo[k]) / 2.0),
    }
}

/// A surface shape (plate or mould): no mass is needed for driven bodies; nominal values are written.
fn surface(name: String, r: f64, vertices: Vec<[f64; 3]>, faces: Vec<Vec<usize>>) -> RockableShape {
    let mut edges = Vec::new();
    for f in &faces {
        for k in 0..f.len() {
            let e = [
                f[k].min(f[(k + 1) % f.len()]),
                f[k].max(f[(k + 1) % f.len()]),
            ];
            if !edges.contains(&e) {
                edges.push(e);
            }
        }
    }
    RockableShape {
        obb: Some(obb_of(&vertices, r)),
        name,
        radius: r,
        is_surface: true,
        precomputed: true,
        vertices,
        edges,
        faces,
        volume: Some(1e-6),
        inertia_per_mass: Some([1e-4; 3]),
        position: None,
        orientation: None,
        mc_steps: None,
        obb_options: Vec::new(),
    }
}

fn particle(
    shape: &str,
    group: u32,
    cluster: u32,
    p: DVec3,
    q: DQuat,
    v: DVec3,
    w: DVec3,
) -> Particle {
    Particle {
        shape: shape.into(),
        group,
        cluster,
        homothety: 1.0,
        position: a3(p),
        velocity: a3(v),
        acceleration: [0.0; 3],
        orientation: [q.w, q.x, q.y, q.z],
        angular_velocity: a3(w),
        angular_acceleration: [0.0; 3],
        line: 0,
    }
}

/// Writes the native files of `sample` with the laws of `cfg` (its `[tube]` is the sample's) into `out`.
/// `tmax`: end time; default the URC's travel when `cfg.urc` applies, else 0.05 s after the sample's time.
/// The walls move as the sample's walls do (`drivingSystem.txt` from their velocities).
pub fn export(
    sample: &Sample,
    cfg: &UrcConfig,
    tmax: Option<f64>,
    out: &Path,
) -> Result<ExportReport, RunError> {
    let cfg = UrcConfig {
        tube: sample.tube.clone(),
        ..cfg.clone()
    };
    let d = sample.tube.outer_diameter;
    let urc = &cfg.urc;
    write_case(sample, &cfg.model(), out, |case| {
        let urc_like = sample.walls.len() == 2 && case.cell.is_none();
        let tmax = tmax.unwrap_or(if urc_like {
            case.t + urc.max_displacement / urc.plate_velocity
        } else {
            case.t + 0.05
        });
        if !(tmax > case.t) {
            return Err(RunError::Config(format!(
                "--tmax {tmax} s is not after the sample's time {} s: give a later end time",
                case.t
            )));
        }
        Ok(Drive {
            tmax,
            inter_verlet: (tmax - case.t) / 100.0,
            inter_conf: (tmax - case.t) / 250.0,
            disp_update_nl: 0.005 * d,
            angle_update_nl: 1.0,
            driving: None,
            extractors: None,
        })
    })
}

/// Index of the top plate among the native particles of a sample with a cell (bottom, mould, top).
pub const NATIVE_TOP_PLATE: usize = 2;
/// Index of the bottom plate.
pub const NATIVE_BOTTOM_PLATE: usize = 0;

/// Writes `sample` as the native run of the oedometer test `cfg` (its resolved config: the oedometer's
/// defaults with a file laid over them): its laws, dt, gravity and Cundall damping; the top plate driven
/// down at `oedometer.plate_velocity` until the programme's final strain; both plates tracked every
/// `oedometer.output_every` steps (`dataExtractors.txt`); a snapshot every `snapshot_strain` of strain;
/// the neighbour list rebuilt on displacement (`dispUpdateNL` 1e-4 m, `angleUpdateNL` 360: with the
/// default 1 degree the native code rebuilds every few tens of steps on a packing). What the native
/// driving system cannot express (inertial control, unloads, holds, stress targets, Weibull strengths) is
/// refused, naming the key.
pub fn export_oedometer(
    sample: &Sample,
    cfg: &OedometerConfig,
    snapshot_strain: f64,
    out: &Path,
) -> Result<ExportReport, RunError> {
    let refuse = |m: String| Err(RunError::Config(m));
    let o = &cfg.oedometer;
    let Some(cell) = sample.cell else {
        return Err(RunError::Sample(
            "the sample has no cell: an oedometer export needs a sample made by `deposit`".into(),
        ));
    };
    if o.control != RateControl::Constant {
        return refuse("oedometer.control = \"inertial\": the native driving system moves the plate at one constant velocity; use control = \"constant\"".into());
    }
    if cfg.links.weibull_modulus.is_some() {
        return refuse(format!(
            "links.weibull_modulus = {}: the native file carries one f_I* for all bonds; set weibull_modulus = \"none\" to export the nominal strength",
            cfg.links.weibull_modulus.unwrap_or(f64::NAN)
        ));
    }
    if !(snapshot_strain.is_finite() && snapshot_strain > 0.0) {
        return refuse(format!(
            "--snapshot-strain {snapshot_strain} must be a positive strain"
        ));
    }
    let mut final_strain: f64 = 0.0;
    for (k, p) in o.phases.iter().enumerate() {
        match p {
            Phase::Load {
                until_strain: Some(s),
                until_stress: None,
            } => final_strain = final_strain.max(*s),
            Phase::Load { .. } => {
                return refuse(format!(
                    "oedometer.phases[{k}].until_stress: the native run stops at a time, not at a stress; give until_strain only"
                ));
            }
            Phase::Unload { .. } | Phase::Hold { .. } | Phase::Seat { .. } => {
                return refuse(format!(
                    "oedometer.phases[{k}]: the native driving system drives one constant-velocity load; seats, unloads and holds cannot be exported"
                ));
            }
        }
    }
    cfg.validate(None).map_err(RunError::Config)?;
    let model = cfg.model(sample);
    let v = o.plate_velocity;
    let h0 = cell.top - cell.bottom;
    write_case(sample, &model, out, |case| {
        // The plate moves at v: H = H0 - v (t - t0), strain ln(H0/H).
        let travel = |strain: f64| h0 * (1.0 - (-strain).exp());
        let steps = o.output_every;
        Ok(Drive {
            tmax: case.t + travel(final_strain) / v,
            inter_verlet: 5e-4,
            inter_conf: travel(snapshot_strain) / v,
            disp_update_nl: 1e-4,
            angle_update_nl: 360.0,
            driving: Some(format!("Control _z_Vel_ {NATIVE_TOP_PLATE} {}\n", -v)),
            extractors: Some(format!(
                "TrackBody {NATIVE_TOP_PLATE} plate_top.txt {steps}\nTrackBody {NATIVE_BOTTOM_PLATE} plate_bottom.txt {steps}\n"
            )),
        })
    })
}

/// How the native run is driven, observed and how often it rebuilds its lists.
struct Drive {
    tmax: f64,
    inter_verlet: f64,
    inter_conf: f64,
    disp_update_nl: f64,
    angle_update_nl: f64,
    /// drivingSystem.txt; None: the sample walls' own velocities.
    driving: Option<String>,
    /// dataExtractors.txt; None: not written.
    extractors: Option<String>,
}

/// What the driving depends on.
struct Case {
    /// The sample's time, s.
    t: f64,
    cell: Option<crate::io::CellGeometry>,
}

/// Writes the native files of `sample` with the laws of `model` into `out`, driven as `drive` says.
/// Weibull strengths are written as their nominal value with a warning (the oedometer export refuses
/// them before).
fn write_case(
    sample: &Sample,
    model: &Model,
    out: &Path,
    drive: impl FnOnce(&Case) -> Result<Drive, RunError>,
) -> Result<ExportReport, RunError> {
    let params = model.engine_params().map_err(RunError::Config)?;
    let strength = model.nominal_strength().map_err(RunError::Config)?;
    let mut strengths = model.strength_model().map_err(RunError::Config)?;
    let mut warnings = Vec::new();
    if !matches!(strengths, StrengthModel::Uniform(_)) {
        warnings.push(format!(
            "link strengths are Weibull-distributed here; the native file gets the nominal f_I* = {} N for every bond (ParamsInInterfaces 0)",
            strength.normal
        ));
    }
    if sample.n_tubes == 0 {
        return Err(RunError::Sample(
            "the sample has no tubes: nothing to export".into(),
        ));
    }
    let packing = sample_scene(sample, &mut strengths)?;
    let scene = packing.scene.clone();
    let link_law = params.link_law;
    let mut engine = Engine::new(packing.scene, params)?;
    // The sample's state against the scene of its own tubes: a fault of the sample.
    engine
        .restore(&sample.state)
        .map_err(|e| RunError::Sample(e.to_string()))?;
    let geom = &sample.tube;

    let (wall_shapes, mut particles) = driven_bodies(sample, &scene);
    let shapes: Vec<RockableShape> = std::iter::once(sector_shape(&scene, geom))
        .chain(wall_shapes)
        .collect();
    let driven = particles.len();
    let bodies = engine.bodies();
    for (i, b) in scene.bodies.iter().enumerate() {
        particles.push(particle(
            "ShellSector",
            0,
            b.cluster,
            bodies.position[i],
            bodies.orientation[i],
            bodies.velocity[i],
            bodies.angular_velocity[i],
        ));
    }
    let (interactions, interfaces) = holding_bonds(sample, &scene, bodies, driven);

    let t = sample.state.time;
    let dt = match model.engine.dt {
        DtSetting::Fixed(dt) => dt,
        DtSetting::Auto => engine.dt(),
    };
    let plan = drive(&Case {
        t,
        cell: sample.cell,
    })?;
    let tmax = plan.tmax;
    let mut conf = RockableConf {
        date: today(),
        comments: std::iter::once(format!(
            "{TUBE_COMMENT}{}",
            serde_json::to_string(geom).expect("a tube serialises")
        ))
        .chain(sample.walls.iter().map(|w| {
            format!(
                "{WALL_COMMENT}{}",
                serde_json::to_string(w).expect("a wall serialises")
            )
        }))
        .collect(),
        ..RockableConf::default()
    };
    conf.options = options(model, &plan, t, dt, geom.outer_diameter, driven);
    conf.densities.insert(0, geom.density);
    conf.densities.insert(1, geom.density);
    conf.laws = laws(model, &link_law, &strength);
    conf.particles = particles;
    conf.interactions = interactions;
    conf.interfaces = interfaces;

    let driving = plan
        .driving
        .unwrap_or_else(|| wall_controls(&conf.particles[..driven]));
    ensure_dir(out)?;
    let write = |name: &str, text: &str| -> Result<(), RunError> {
        let path = out.join(name);
        std::fs::write(&path, text)
            .map_err(|source| RunError::Output(OutputError::new(&path, source)))
    };
    write("input.txt", &format_conf(&conf))?;
    write("shapes.shp", &format_shapes(&shapes))?;
    write("drivingSystem.txt", &driving)?;
    if let Some(extractors) = &plan.extractors {
        write("dataExtractors.txt", extractors)?;
    }
    Ok(ExportReport {
        particles: conf.particles.len(),
        driven,
        interfaces: conf.interfaces.len(),
        dt_s: dt,
        tmax_s: tmax,
        warnings,
    })
}

/// The sector shape, in this program's body frame, with the mass of the scene's first body.
fn sector_shape(scene: &Scene, geom: &TubeGeometry) -> RockableShape {
    let sector = &scene.shapes[0];
    let r = geom.sphere_radius;
    let vertices: Vec<[f64; 3]> = sector.vertices.iter().map(|&v| a3(v)).collect();
    let b0 = &scene.bodies[0];
    RockableShape {
        name: "ShellSector".into(),
        radius: r,
        is_surface: false,
        precomputed: true,
        obb: Some(obb_of(&vertices, r)),
        vertices,
        edges: sector.edges.clone(),
        faces: sector.faces.iter().map(|f| f.vertices.clone()).collect(),
        volume: Some(b0.mass / geom.density),
        inertia_per_mass: Some(a3(b0.inertia / b0.mass)),
        position: None,
        orientation: None,
        mc_steps: None,
        obb_options: Vec::new(),
    }
}

/// The driven bodies and their shapes: a plate for each wall of the sample, then, for a cell, the
/// bottom plate, the mould and the top plate, as in the native oedometer.
fn driven_bodies(sample: &Sample, scene: &Scene) -> (Vec<RockableShape>, Vec<Particle>) {
    let r = sample.tube.sphere_radius;
    let d = sample.tube.outer_diameter;
    let centre = scene.bodies.iter().map(|b| b.position).sum::<DVec3>() / scene.bodies.len() as f64;
    let reach = scene
        .bodies
        .iter()
        .map(|b| (b.position - centre).length())
        .fold(0.0, f64::max)
        + 2.0 * d;
    let mut bodies: Vec<(RockableShape, Particle)> = sample
        .walls
        .iter()
        .map(|w| plate(w, reach, r, centre))
        .collect();
    if let Some(c) = sample.cell {
        let half = c.radius + 2.0 * r;
        let at = |name: &str, z: f64, normal: DVec3| SampleWall {
            name: name.into(),
            point: DVec3::Z * z,
            normal,
            velocity: DVec3::ZERO,
        };
        bodies.push(plate(&at("bottom", c.bottom, DVec3::Z), half, r, centre));
        let still = DVec3::ZERO;
        let mould_body = particle("Mould", 1, 1, still, DQuat::IDENTITY, still, still);
        bodies.push((mould(&c, r, d), mould_body));
        bodies.push(plate(&at("top", c.top, -DVec3::Z), half, r, centre));
    }
    bodies.into_iter().unzip()
}

/// A square plate of half-width `half` for wall `w`, its face dilated by `r` on the wall plane, centred
/// under `centre`, moving as the wall does.
fn plate(w: &SampleWall, half: f64, r: f64, centre: DVec3) -> (RockableShape, Particle) {
    let name: String = w
        .name
        .chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect();
    let vertices = vec![
        [half, 0.0, half],
        [half, 0.0, -half],
        [-half, 0.0, -half],
        [-half, 0.0, half],
    ];
    let shape = surface(name.clone(), r, vertices, vec![vec![0, 1, 2, 3]]);
    let q = DQuat::from_rotation_arc(DVec3::Y, w.normal);
    let centre_in_plane = centre - w.normal * (centre - w.point).dot(w.normal);
    let body = particle(
        &name,
        1,
        1,
        centre_in_plane - w.normal * r,
        q,
        w.velocity,
        DVec3::ZERO,
    );
    (shape, body)
}

/// The polygonal mould of cell `c`: MOULD_SIDES faces touching the cylinder (dilated by `r`) at their
/// centres, from the bottom plate to a tube diameter `d` above the cell's top.
fn mould(c: &crate::io::CellGeometry, r: f64, d: f64) -> RockableShape {
    let apothem = c.radius + r;
    let rc = apothem / (std::f64::consts::PI / MOULD_SIDES as f64).cos();
    let ring = |z: f64| -> Vec<[f64; 3]> {
        (0..MOULD_SIDES)
            .map(|i| {
                let a = 2.0 * std::f64::consts::PI * (i as f64 + 0.5) / MOULD_SIDES as f64;
                [rc * a.cos(), rc * a.sin(), z]
            })
            .collect()
    };
    let mut vertices = ring(c.bottom - r);
    vertices.extend(ring(c.top + d));
    let n = MOULD_SIDES;
    let faces = (0..n)
        .map(|i| vec![i, (i + 1) % n, n + (i + 1) % n, n + i])
        .collect();
    surface("Mould".into(), r, vertices, faces)
}

/// The bonds of the holding interfaces, i < j as the native code lists them, as relaxed vertex-vertex
/// interactions and their interfaces; sector particles start at index `first_sector`.
fn holding_bonds(
    sample: &Sample,
    scene: &Scene,
    bodies: &BodyStore,
    first_sector: usize,
) -> (Vec<Interaction>, Vec<Interface>) {
    let r = sample.tube.sphere_radius;
    let sector = &scene.shapes[0];
    let mut interactions = Vec::new();
    let mut interfaces = Vec::new();
    let vertex =
        |i: usize, v: u16| bodies.position[i] + bodies.orientation[i] * sector.vertices[v as usize];
    for (k, s) in scene.interfaces.iter().enumerate() {
        if sample.state.broken_at[k].is_some() {
            continue;
        }
        let (a, b) = (s.a as usize, s.b as usize);
        let swap = a > b;
        let (i, j) = if swap { (b, a) } else { (a, b) };
        let n = (bodies.position[i] - bodies.position[j]).normalize();
        let mut links = Vec::new();
        for l in &s.links {
            let (vi, vj) = if swap { (l.vb, l.va) } else { (l.va, l.vb) };
            links.push((0, vi as usize, vj as usize));
            interactions.push(Interaction {
                i: first_sector + i,
                j: first_sector + j,
                kind: 0,
                isub: vi as usize,
                jsub: vj as usize,
                normal: a3(n),
                // The gap between the two vertex spheres and the midpoint, as the native code writes
                // them (it recomputes both on loading).
                dn: (vertex(i, vi) - vertex(j, vj)).length() - 2.0 * r,
                position: a3((vertex(i, vi) + vertex(j, vj)) / 2.0),
                velocity: [0.0; 3],
                normal_force: 0.0,
                tangential_force: [0.0; 3],
                moment: [0.0; 3],
                damping: 0.0,
                line: 0,
            });
        }
        interfaces.push(Interface {
            i: first_sector + i,
            j: first_sector + j,
            dn0: 0.0,
            links,
            line: 0,
        });
    }
    (interactions, interfaces)
}

/// The configuration's options: time, step, list updates, damping, gravity, law and files.
fn options(
    model: &Model,
    plan: &Drive,
    t: f64,
    dt: f64,
    d: f64,
    driven: usize,
) -> Vec<(String, Vec<String>, usize)> {
    // Display is the shortest round-trip form and writes integral values without exponent, as the
    // native code's integer options (nDriven, iconf, ParamsInInterfaces...) need.
    let num = |x: f64| vec![format!("{x}")];
    let options: Vec<(&str, Vec<String>)> = vec![
        ("t", num(t)),
        ("tmax", num(plan.tmax)),
        ("dt", num(dt)),
        ("interVerlet", num(plan.inter_verlet)),
        ("interConf", num(plan.inter_conf)),
        ("DVerlet", num(0.2 * d)),
        ("dVerlet", num(0.05 * d)),
        ("dynamicUpdateNL", num(1.0)),
        ("dispUpdateNL", num(plan.disp_update_nl)),
        ("angleUpdateNL", num(plan.angle_update_nl)),
        ("numericalDampingCoeff", num(model.engine.cundall_damping)),
        (
            "gravity",
            model
                .engine
                .gravity
                .iter()
                .map(|g| format!("{g}"))
                .collect(),
        ),
        ("forceLaw", vec!["StickedLinks".into()]),
        ("ParamsInInterfaces", num(0.0)),
        ("iconf", num(0.0)),
        ("nDriven", vec![driven.to_string()]),
        ("shapeFile", vec!["shapes.shp".into()]),
        ("precision", vec!["16".into()]),
    ];
    options.into_iter().map(|(k, v)| (k.into(), v, 0)).collect()
}

/// The `StickedLinks` tables: contacts of the sectors (group 0) with sectors and with walls (group 1),
/// and the bonds.
fn laws(
    model: &Model,
    link_law: &LinkLaw,
    strength: &LinkStrength,
) -> BTreeMap<(String, u32, u32), f64> {
    let mut laws = BTreeMap::new();
    let mut law = |k: &str, g1: u32, g2: u32, v: f64| {
        laws.insert((k.into(), g1, g2), v);
    };
    for (g2, c) in [(0, &model.contact.sector), (1, &model.contact.wall)] {
        law("knContact", 0, g2, c.kn);
        law("ktContact", 0, g2, c.kt);
        law("muContact", 0, g2, c.mu);
        law("en2Contact", 0, g2, e2_of(c));
        law("krContact", 0, g2, 0.0);
        law("murContact", 0, g2, 0.0);
    }
    law("knInnerBond", 0, 0, link_law.k_normal);
    law("ktInnerBond", 0, 0, link_law.k_tangential);
    law("krInnerBond", 0, 0, 0.0);
    law("fn0InnerBond", 0, 0, strength.normal);
    law("ft0InnerBond", 0, 0, strength.tangential);
    law("mom0InnerBond", 0, 0, 1e20);
    law("powInnerBond", 0, 0, link_law.q);
    law("en2InnerBond", 0, 0, 1.0);
    laws
}

/// drivingSystem.txt for driven particles moving at their own velocities: a control per moving axis.
fn wall_controls(driven: &[Particle]) -> String {
    let mut driving = String::new();
    for (k, p) in driven.iter().enumerate() {
        for (axis, v) in ["_x_Vel_", "_y_Vel_", "_z_Vel_"].iter().zip(p.velocity) {
            if v != 0.0 {
                driving.push_str(&format!("Control {axis} {k} {v:e}\n"));
            }
        }
    }
    driving
}

/// Today's date as dd-mm-yyyy (UTC), the native header's form.
fn today() -> String {
    let days = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() / 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    format!("{d:02}-{m:02}-{y:04}")
}
