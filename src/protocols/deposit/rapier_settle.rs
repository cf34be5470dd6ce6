//! Gravity deposit of rigid tubes in a cylindrical cell, settled with Rapier.
//!
//! Each tube is one Rapier rigid body whose collider is the compound of its sectors (round convex
//! polyhedra), so the packing is made of the exact DEM shapes while breakage is switched off. The
//! result is only a starting packing: the DEM engine relaxes it afterwards against the analytic walls,
//! so what matters here is that no tube ends outside the true cell and that the run is deterministic.
//!
//! Rapier runs in an internal length unit (`RapierSettleParams::length_unit`, 1 mm by default): parry's
//! and Rapier's tolerances are tuned for objects of unit size, and a 17 mm tube is 17 units in mm but
//! 0.017 units in metres. Every length (positions, shapes, velocities, gravity) is divided by the unit
//! on the way in and multiplied back on the way out; masses stay in kg, inertias scale by 1/unit^2.

use crate::geometry::{SpheroPolyhedron, TubeGeometry};
use crate::io::Cadence;
use crate::math::{DMat3, DQuat, DVec3};
use rapier3d_f64::dynamics::{
    CoefficientCombineRule, IntegrationParameters, MassProperties, RigidBodyBuilder,
    RigidBodyHandle, SpringCoefficients,
};
use rapier3d_f64::geometry::{ColliderBuilder, SharedShape};
use rapier3d_f64::math::Pose;
use rapier3d_f64::pipeline::PhysicsWorld;
use std::f64::consts::PI;

/// Pose and velocity of one rigid tube; the tube frame is TubeGeometry's (axis z, centre at the origin).
///
/// `position` is the tube-frame origin in the world (m), `orientation` rotates tube-frame vectors into
/// the world, `velocity` is the velocity of the tube-frame origin (m/s) and `angular_velocity` is in
/// rad/s, world axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TubePose {
    /// World position of the tube-frame origin (m).
    pub position: DVec3,
    /// Rotation from the tube frame to the world.
    pub orientation: DQuat,
    /// Velocity of the tube-frame origin (m/s).
    pub velocity: DVec3,
    /// Angular velocity, world axes (rad/s).
    pub angular_velocity: DVec3,
}

/// A rigid tube: sector shapes in the tube frame plus mass properties of the whole tube.
#[derive(Clone, Debug)]
pub struct RigidTubeModel {
    /// Sector shapes in the tube frame (m), in `TubeGeometry::placements` order.
    pub sectors: Vec<SpheroPolyhedron>,
    /// Mass of the whole tube (kg).
    pub mass: f64,
    /// Centre of mass in the tube frame (m).
    pub center_of_mass: DVec3,
    /// Inertia tensor about the centre of mass, tube-frame axes (kg m^2).
    pub inertia: DMat3,
}

impl RigidTubeModel {
    /// Builds the rigid tube of `geom` with its first sector interface at `first_interface_angle` (rad).
    ///
    /// Mass is the sum of the sector masses, the centre of mass their mass-weighted mean, and the
    /// inertia the sum of each sector's principal inertia rotated into the tube frame and shifted to the
    /// tube's centre of mass (parallel axis theorem).
    pub fn new(geom: &TubeGeometry, first_interface_angle: f64) -> Result<Self, String> {
        geom.validate("geometry.")?;
        if !first_interface_angle.is_finite() {
            return Err(format!(
                "first_interface_angle = {first_interface_angle} must be finite"
            ));
        }
        let body = geom.sector_body().map_err(|e| format!("geometry: {e}"))?;
        let placements = geom.placements(&body, first_interface_angle);
        let m = body.mass.mass;
        let mass = m * placements.len() as f64;
        let center_of_mass =
            placements.iter().map(|p| p.position).sum::<DVec3>() / placements.len() as f64;
        let principal = DMat3::from_diagonal(body.mass.principal_inertia);
        let mut inertia = DMat3::ZERO;
        let mut sectors = Vec::with_capacity(placements.len());
        for p in &placements {
            let rot = DMat3::from_quat(p.orientation);
            // `transformed` maps v -> rot (v - origin); origin = -rot^T pos gives rot v + pos.
            sectors.push(body.shape.transformed(-(rot.transpose() * p.position), rot));
            let d = p.position - center_of_mass;
            inertia += rot * principal * rot.transpose()
                + (DMat3::from_diagonal(DVec3::splat(d.length_squared())) - outer(d, d)) * m;
        }
        Ok(Self {
            sectors,
            mass,
            center_of_mass,
            inertia,
        })
    }

    /// Radius of the smallest sphere about the centre of mass that holds the tube (m).
    fn bounding_radius_about_com(&self) -> f64 {
        self.sectors
            .iter()
            .flat_map(|s| {
                s.vertices
                    .iter()
                    .map(move |v| (*v - self.center_of_mass).length() + s.radius)
            })
            .fold(0.0, f64::max)
    }
}

/// Outer product a b^T.
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// The cell: inside of a vertical cylinder of `radius` about the z axis through the origin, a flat bottom at z = bottom, optional lid at z = lid.
#[derive(Clone, Copy, Debug)]
pub struct Cell {
    /// Inner radius of the cylinder (m).
    pub radius: f64,
    /// Height of the floor (m).
    pub bottom: f64,
    /// Height of the lid, if any (m); without one the wall is built high enough for the initial tubes.
    pub lid: Option<f64>,
}

/// Solver settings.
#[derive(Clone, Debug)]
pub struct RapierSettleParams {
    /// Tube-tube Coulomb friction coefficient.
    pub friction: f64,
    /// Tube-wall friction coefficient (floor, cylinder, lid); deposits use 0.
    pub wall_friction: f64,
    /// Restitution coefficient of every contact.
    pub restitution: f64,
    /// Rapier time step (s); rigid bodies allow steps far above the DEM's, e.g. 1/2000 s.
    pub dt: f64,
    /// Gravity (m/s^2).
    pub gravity: DVec3,
    /// Simulated time (s) after which the settle gives up and reports `settled = false`.
    pub max_time: f64,
    /// Rest speed (m/s): settled when every tube's speed, |v| + |omega| * bounding radius, stays below it.
    pub rest_speed: f64,
    /// Time (s) the rest condition must hold continuously.
    pub rest_time: f64,
    /// Internal length unit (m) Rapier works in; 1e-3 makes tube-sized objects a few to tens of units.
    pub length_unit: f64,
    /// Linear and angular damping rate of every tube, 1/s (0 for a deposit; without gravity nothing
    /// else takes away the speed that resolving an overlap gives).
    pub damping: f64,
}

impl Default for RapierSettleParams {
    /// Frictional tubes (0.3), frictionless walls, no bounce, dt = 0.5 ms, g = 9.81 m/s^2 down z,
    /// at most 10 s, at rest when below 1 mm/s for 0.1 s, Rapier in millimetres.
    fn default() -> Self {
        Self {
            friction: 0.3,
            wall_friction: 0.0,
            restitution: 0.0,
            dt: 1.0 / 2000.0,
            gravity: DVec3::new(0.0, 0.0, -9.81),
            max_time: 10.0,
            rest_speed: 1.0e-3,
            rest_time: 0.1,
            length_unit: 1.0e-3,
            damping: 0.0,
        }
    }
}

/// What the settle produced.
#[derive(Clone, Debug)]
pub struct SettleReport {
    /// Final pose and velocity of every tube, in the order of the initial poses.
    pub poses: Vec<TubePose>,
    /// Simulated time (s).
    pub time: f64,
    /// Number of Rapier steps taken.
    pub steps: usize,
    /// Largest tube speed (|v| + |omega| * bounding radius, m/s) at the last step.
    pub max_speed: f64,
    /// Whether the rest condition held for `rest_time` before `max_time`.
    pub settled: bool,
}

/// Flat segments of the cylinder wall; the polygon's faces sit at most R (1 - cos(pi/N)) inside the
/// true circle (1.2e-5 m for R = 40 mm), well below the tubes' sphere radius.
const WALL_SEGMENTS: usize = 128;

/// How often the Rapier stage reports its time and kinetic energy, Rapier steps.
const PROGRESS_EVERY: Cadence = Cadence::every(100);

/// Runs the rigid deposit. `progress(time_s, kinetic_energy_j)` is called every ~100 steps;
/// `keep_going()` after every step, and when it returns false the fall is abandoned: `Ok(None)`
/// (Rapier's state is not kept, so an abandoned fall can only be made again from the start).
pub fn settle(
    model: &RigidTubeModel,
    cell: &Cell,
    initial: &[TubePose],
    params: &RapierSettleParams,
    progress: &mut dyn FnMut(f64, f64),
    keep_going: &dyn Fn() -> bool,
) -> Result<Option<SettleReport>, String> {
    validate(model, cell, initial, params)?;
    let unit = params.length_unit;
    let s = 1.0 / unit;
    let bounding = model.bounding_radius_about_com();

    let (mut world, handles) = build_world(model, cell, initial, params)?;

    let rest_steps = (params.rest_time / params.dt).ceil() as usize;
    let max_steps = (params.max_time / params.dt).ceil() as usize;
    let (mut steps, mut calm_steps, mut max_speed) = (0usize, 0usize, f64::INFINITY);
    while steps < max_steps && calm_steps < rest_steps.max(1) {
        world.step();
        steps += 1;
        if !world.quarantine().is_empty() {
            return Err(format!(
                "the Rapier state became non-finite at step {steps} (t = {} s): reduce dt",
                steps as f64 * params.dt
            ));
        }
        max_speed = handles
            .iter()
            .map(|&h| {
                let rb = &world.bodies[h];
                (rb.linvel().length() + rb.angvel().length() * bounding * s) * unit
            })
            .fold(0.0, f64::max);
        calm_steps = if max_speed < params.rest_speed {
            calm_steps + 1
        } else {
            0
        };
        if PROGRESS_EVERY.due(steps as u64) {
            let energy: f64 = handles
                .iter()
                .map(|&h| world.bodies[h].kinetic_energy())
                .sum();
            progress(steps as f64 * params.dt, energy * unit * unit);
        }
        if !keep_going() {
            return Ok(None);
        }
    }

    let poses = handles
        .iter()
        .map(|&h| {
            let rb = &world.bodies[h];
            let origin = rb.translation();
            TubePose {
                position: origin * unit,
                orientation: *rb.rotation(),
                velocity: rb.velocity_at_point(origin) * unit,
                angular_velocity: rb.angvel(),
            }
        })
        .collect();
    Ok(Some(SettleReport {
        poses,
        time: steps as f64 * params.dt,
        steps,
        max_speed,
        settled: calm_steps >= rest_steps.max(1),
    }))
}

/// The Rapier world of the deposit: the cell's walls, then one rigid body per tube (in the order of
/// `initial`) with the compound collider of its sectors, in the internal length unit.
fn build_world(
    model: &RigidTubeModel,
    cell: &Cell,
    initial: &[TubePose],
    params: &RapierSettleParams,
) -> Result<(PhysicsWorld, Vec<RigidBodyHandle>), String> {
    let unit = params.length_unit;
    let s = 1.0 / unit;
    let bounding = model.bounding_radius_about_com();
    let mut world = PhysicsWorld::new();
    world.gravity = params.gravity * s;
    world.integration_parameters = integration_parameters(params.dt);

    // Tube-wall friction must be exactly `wall_friction`, whatever `friction` is: the walls use a
    // combine rule that outranks the tubes' Average and picks the wall's own value.
    let wall_rule = if params.wall_friction <= params.friction {
        CoefficientCombineRule::Min
    } else {
        CoefficientCombineRule::Max
    };
    let wall = |builder: ColliderBuilder| {
        builder
            .friction(params.wall_friction)
            .friction_combine_rule(wall_rule)
            .restitution(params.restitution)
    };
    // Resting contacts keep a small overlap (soft constraints): the walls stand one slop inside the
    // true cell so that the overlap never carries a tube outside it.
    let clearance = world.integration_parameters.allowed_linear_error();
    for collider in cell_walls(cell, initial, bounding, unit, clearance) {
        world.insert_collider(wall(collider), None);
    }

    // One compound shape shared by every tube (Arc inside SharedShape).
    let parts = model
        .sectors
        .iter()
        .enumerate()
        .map(|(k, sector)| {
            sector
                .to_parry(unit)
                .map(|shape| (Pose::IDENTITY, shape))
                .ok_or_else(|| format!("model.sectors[{k}]: degenerate convex hull"))
        })
        .collect::<Result<Vec<_>, String>>()?;
    let tube_shape = SharedShape::compound(parts);
    let com = model.center_of_mass * s;
    // Colliders carry no mass (parry would ignore the rounding): the body gets the tube's own.
    let mass_props = MassProperties::with_inertia_matrix(com, model.mass, model.inertia * (s * s));
    let handles: Vec<RigidBodyHandle> = initial
        .iter()
        .map(|pose| {
            let q = pose.orientation.normalize();
            // Rapier's linear velocity is the centre of mass's.
            let v_com = pose.velocity + pose.angular_velocity.cross(q * model.center_of_mass);
            let body = RigidBodyBuilder::dynamic()
                .pose(Pose::from_parts(pose.position * s, q))
                .linvel(v_com * s)
                .angvel(pose.angular_velocity)
                .additional_mass_properties(mass_props)
                // Our rest criterion decides when the deposit is done, not Rapier's sleeping.
                .can_sleep(false)
                .linear_damping(params.damping)
                .angular_damping(params.damping)
                // Speculative contacts out to the distance travelled in one step, capped at the
                // tube's size: a falling tube never steps through a neighbour or the floor.
                .soft_ccd_prediction(bounding * s);
            let collider = ColliderBuilder::new(tube_shape.clone())
                .density(0.0)
                .friction(params.friction)
                .friction_combine_rule(CoefficientCombineRule::Average)
                .restitution(params.restitution);
            world.insert(body, collider).0
        })
        .collect();
    Ok((world, handles))
}

/// Rapier's settings for the internal unit and the step.
///
/// `length_unit` stays 1: the internal unit already makes the tubes unit-sized, so the normalised
/// tolerances (slop 0.005, prediction 0.02 internal units, i.e. 5 and 20 um in mm) are small against
/// the 0.5 mm sphere radius. The contact softness is rapier's default per step, not per second: its
/// 30 Hz (60 Hz against fixed bodies) is tuned for 60 Hz steps, and kept at 30 Hz with dt = 0.5 ms the
/// resting overlaps (about g / omega^2 per tube of load) reach 0.5 mm. Scaling the natural frequency
/// with 1/dt keeps rapier's tuned erp and cfm and brings them below 1 um.
fn integration_parameters(dt: f64) -> IntegrationParameters {
    let defaults = IntegrationParameters::default();
    let per_step = |spring: SpringCoefficients<f64>| {
        SpringCoefficients::new(
            spring.natural_frequency * defaults.dt / dt,
            spring.damping_ratio,
        )
    };
    IntegrationParameters {
        dt,
        length_unit: 1.0,
        contact_softness: per_step(defaults.contact_softness),
        static_contact_softness: per_step(defaults.static_contact_softness),
        ..defaults
    }
}

/// Fixed colliders of the cell, in internal units: a floor and optional lid (half-spaces) and a
/// polygon of thick cuboids inscribed in the cylinder, all moved `clearance` (internal units) inwards.
fn cell_walls(
    cell: &Cell,
    initial: &[TubePose],
    bounding: f64,
    unit: f64,
    clearance: f64,
) -> Vec<ColliderBuilder> {
    let s = 1.0 / unit;
    let (radius, bottom) = (cell.radius * s - clearance, cell.bottom * s + clearance);
    // The wall must stand above every initial tube when there is no lid.
    let top = match cell.lid {
        Some(lid) => lid * s - clearance,
        None => {
            initial
                .iter()
                .map(|p| p.position.z * s)
                .fold(bottom, f64::max)
                + 4.0 * bounding * s
        }
    };
    let mut walls = vec![
        ColliderBuilder::new(SharedShape::halfspace(DVec3::Z))
            .translation(DVec3::new(0.0, 0.0, bottom)),
    ];
    if let Some(lid) = cell.lid {
        walls.push(
            ColliderBuilder::new(SharedShape::halfspace(-DVec3::Z)).translation(DVec3::new(
                0.0,
                0.0,
                lid * s - clearance,
            )),
        );
    }
    // Segment k's inner face is the chord between polygon vertices at angles (k -+ 1/2) 2 pi / N on the
    // circle of `radius`: the polygon is inscribed, so a tube resting on it is inside the cylinder.
    let half_angle = PI / WALL_SEGMENTS as f64;
    let apothem = radius * half_angle.cos();
    let half_thick = bounding * s;
    // Lengthening each cuboid past the chord's ends closes the wedge between neighbours; the extra
    // part lies outside the neighbour's face plane, so it never reaches into the polygon.
    let half_chord = radius * half_angle.sin() + 2.0 * half_thick * half_angle.tan();
    let (z_mid, half_height) = ((bottom + top) / 2.0, (top - bottom) / 2.0 + half_thick);
    for k in 0..WALL_SEGMENTS {
        let theta = 2.0 * half_angle * k as f64;
        let rot = DQuat::from_rotation_z(theta);
        let centre = rot * DVec3::new(apothem + half_thick, 0.0, z_mid);
        walls.push(
            ColliderBuilder::cuboid(half_thick, half_chord, half_height)
                .position(Pose::from_parts(centre, rot)),
        );
    }
    walls
}

/// Checks the parameters, the cell and the initial poses; the error names the offending field.
fn validate(
    model: &RigidTubeModel,
    cell: &Cell,
    initial: &[TubePose],
    params: &RapierSettleParams,
) -> Result<(), String> {
    for (name, v) in [
        ("dt", params.dt),
        ("max_time", params.max_time),
        ("rest_speed", params.rest_speed),
        ("length_unit", params.length_unit),
        ("cell.radius", cell.radius),
        ("model.mass", model.mass),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!(
                "{name} = {} must be a positive number",
                crate::config::shown(v)
            ));
        }
    }
    for (name, v) in [
        ("friction", params.friction),
        ("wall_friction", params.wall_friction),
        ("rest_time", params.rest_time),
        ("damping", params.damping),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(format!(
                "{name} = {} must be a non-negative number",
                crate::config::shown(v)
            ));
        }
    }
    if !(0.0..=1.0).contains(&params.restitution) {
        return Err(format!(
            "restitution = {} must be in [0, 1]",
            crate::config::shown(params.restitution)
        ));
    }
    if !params.gravity.is_finite() {
        return Err(format!("gravity = {:?} must be finite", params.gravity));
    }
    if !cell.bottom.is_finite() {
        return Err(format!("cell.bottom = {} must be finite", cell.bottom));
    }
    if let Some(lid) = cell.lid
        && !(lid.is_finite() && lid > cell.bottom)
    {
        return Err(format!(
            "cell.lid = {lid} must be above cell.bottom = {}",
            cell.bottom
        ));
    }
    if model.sectors.is_empty() {
        return Err("model.sectors is empty".into());
    }
    if initial.is_empty() {
        return Err("initial holds no tube".into());
    }
    for (i, pose) in initial.iter().enumerate() {
        let finite = pose.position.is_finite()
            && pose.velocity.is_finite()
            && pose.angular_velocity.is_finite()
            && pose.orientation.is_finite();
        if !finite || (pose.orientation.length() - 1.0).abs() > 1e-9 {
            return Err(format!(
                "initial[{i}]: pose must be finite with a unit quaternion, got {pose:?}"
            ));
        }
        for sector in &model.sectors {
            for v in &sector.vertices {
                let p = pose.position + pose.orientation * *v;
                let r = sector.radius;
                let outside = p.truncate().length() + r > cell.radius
                    || p.z - r < cell.bottom
                    || cell.lid.is_some_and(|lid| p.z + r > lid);
                if outside {
                    return Err(format!(
                        "initial[{i}]: tube reaches outside the cell (sector point at {p:?} m, sphere radius {r} m)"
                    ));
                }
            }
        }
    }
    Ok(())
}
