//! Sample files: a deposited packing of tubes, ready for `oedometer`.
//!
//! Format (JSON, `format = "shellcrush-sample"`, `version = 2`; version 1 files are read too): the tube
//! geometry, the cell (absent for a sample without one, such as an imported single-shell test), the walls
//! a sample brings along (imported driven bodies; none for a deposit), the sector mass properties when
//! they come from elsewhere (an imported shape file), the number of tubes and the full engine state ([`EngineState`]: every sector's position, orientation, velocity,
//! angular momentum and last resultant; every link's tangential force; every feature pair with its
//! tangential history). Tube t owns sectors t*n..(t+1)*n (n = N_circ N_axial, axial-major); the links are
//! implied by the tube geometry. Numbers are written with shortest round-trip formatting and read back
//! exactly, so a sample written and read is bit-identical. Lengths m, velocities m/s, forces N.

use super::{OutputError, write_json_atomic};
use crate::engine::EngineState;
use crate::geometry::overlap::{check_tubes_apart, check_tubes_whole};
use crate::geometry::{SpheroPolyhedron, TubeGeometry};
use crate::math::shown;
use crate::math::{DQuat, DVec3};
use crate::model::walls::{MAX_CELL_DIAMETER, Wall};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Format tag of sample files.
pub const SAMPLE_FORMAT: &str = "shellcrush-sample";
/// Current sample format version.
pub const SAMPLE_VERSION: u32 = 2;
/// Oldest version still read (version 1 had no `walls` nor `sector_mass` and always a cell).
pub const OLDEST_SAMPLE_VERSION: u32 = 1;

/// The cylindrical cell: the inside of a vertical cylinder about the z axis through the origin.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellGeometry {
    /// Inner radius, m.
    pub radius: f64,
    /// Height of the bottom plate, m.
    pub bottom: f64,
    /// Top of the packing (highest sector surface point), m: where the oedometer's top plate starts.
    pub top: f64,
}

impl CellGeometry {
    /// Volume between the bottom and a top plate at height `top`, m^3.
    pub fn volume_to(&self, top: f64) -> f64 {
        std::f64::consts::PI * self.radius.powi(2) * (top - self.bottom)
    }
}

/// A flat wall a sample brings along: an infinite plane, with the velocity it is driven at.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SampleWall {
    /// Label.
    pub name: String,
    /// A point of the plane, m.
    pub point: DVec3,
    /// Unit normal pointing to the sectors.
    pub normal: DVec3,
    /// Imposed velocity, m/s.
    pub velocity: DVec3,
}

impl SampleWall {
    /// The engine's wall.
    pub fn wall(&self) -> Wall {
        Wall::plane(&self.name, self.point, self.normal).with_velocity(self.velocity)
    }
}

/// Mass properties of every sector when they are not computed from the tube geometry (an imported
/// shape file brings its own, computed by the native code by Monte-Carlo integration).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectorMass {
    /// Volume, m^3 (mass = tube density x volume).
    pub volume: f64,
    /// Principal moments of inertia over the mass, about the body axes, m^2.
    pub inertia_per_mass: DVec3,
}

impl SectorMass {
    /// Gives every body of `scene` these mass properties at `density`, kg/m^3.
    pub fn apply(&self, density: f64, scene: &mut Scene) {
        let mass = density * self.volume;
        for b in &mut scene.bodies {
            b.mass = mass;
            b.inertia = self.inertia_per_mass * mass;
        }
    }
}

/// A packing of tubes in a cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sample {
    /// Always [`SAMPLE_FORMAT`].
    pub format: String,
    /// Format version, [`SAMPLE_VERSION`].
    pub version: u32,
    /// Geometry of every tube.
    pub tube: TubeGeometry,
    /// The cell; None for a sample that has none (an imported single-shell test).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell: Option<CellGeometry>,
    /// Walls that come with the sample (imported plates); empty for a deposit.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub walls: Vec<SampleWall>,
    /// Sector mass properties, when not those of the tube geometry.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sector_mass: Option<SectorMass>,
    /// Number of tubes.
    pub n_tubes: usize,
    /// How the sample was made (config and seeds), for the record.
    pub provenance: serde_json::Value,
    /// Engine state of the sectors, links and contacts (walls not included).
    pub state: EngineState,
}

#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<u32>,
}

impl Sample {
    /// Reads and checks a sample file; errors are one line naming the file.
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = crate::io::read_input_text(path)
            .map_err(|e| format!("cannot read sample {}: {e}", path.display()))?;
        let bad = |msg: String| format!("sample {}: {msg}", path.display());
        let header: Header = serde_json::from_str(&text).map_err(|e| {
            bad(if e.is_eof() {
                format!("not a complete sample file ({e}); it is truncated: write it again with `shellcrush deposit`")
            } else {
                format!("not a sample file ({e}): it is not the JSON a sample is (a NaN, a byte-order mark, a wrong type?)")
            })
        })?;
        if header.format.as_deref() != Some(SAMPLE_FORMAT) {
            return Err(bad(format!(
                "format is {:?}, expected \"{SAMPLE_FORMAT}\"",
                header.format
            )));
        }
        if !header
            .version
            .is_some_and(|v| (OLDEST_SAMPLE_VERSION..=SAMPLE_VERSION).contains(&v))
        {
            return Err(bad(format!(
                "version {} is not supported by this program (versions {OLDEST_SAMPLE_VERSION} to {SAMPLE_VERSION}); make the sample again with this version",
                header.version.map_or("(none)".into(), |v| v.to_string())
            )));
        }
        let sample: Sample = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        sample.check().map_err(bad)?;
        Ok(sample)
    }

    /// Writes the sample atomically.
    pub fn write(&self, path: &Path) -> Result<(), OutputError> {
        write_json_atomic(path, self)
    }

    /// Consistency of counts and values.
    pub fn check(&self) -> Result<(), String> {
        self.tube.validate("tube.")?;
        if self.n_tubes == 0 {
            return Err("n_tubes = 0: a sample holds at least one tube".into());
        }
        let n = self.tube.n_circ * self.tube.n_axial;
        let expected = self.n_tubes.checked_mul(n);
        if expected != Some(self.state.bodies.len()) {
            return Err(format!(
                "{} sectors for {} tubes of {n} sectors (expected {}): n_tubes and the bodies disagree",
                self.state.bodies.len(),
                self.n_tubes,
                expected.map_or("more than any memory holds".into(), |e| e.to_string())
            ));
        }
        self.state.check().map_err(|e| format!("state: {e}"))?;
        // The interfaces and links the tube geometry gives the scene the state is restored into.
        let (nc, na) = (self.tube.n_circ, self.tube.n_axial);
        let interfaces = self.n_tubes * (nc * na + nc * (na - 1));
        // A sample of poses alone (no interface or link state at all) is what `voxelize` reads.
        let poses_only = self.state.broken_at.is_empty() && self.state.links.is_empty();
        if !poses_only && self.state.broken_at.len() != interfaces {
            return Err(format!(
                "state.broken_at has {} entries, expected {interfaces}: one per interface, {} tubes of {} (n_circ {nc} x n_axial {na} circumferential, n_circ x (n_axial - 1) axial)",
                self.state.broken_at.len(),
                self.n_tubes,
                interfaces / self.n_tubes
            ));
        }
        let holding = self.state.broken_at.iter().filter(|b| b.is_none()).count();
        if !poses_only && self.state.links.len() != holding * crate::scene::LINKS_PER_INTERFACE {
            return Err(format!(
                "state.links has {} entries, expected {}: {} per interface that holds (state.broken_at null), {holding} of {interfaces}",
                self.state.links.len(),
                holding * crate::scene::LINKS_PER_INTERFACE,
                crate::scene::LINKS_PER_INTERFACE
            ));
        }
        // Sectors of their own mass properties (an imported native case) have their own body frames,
        // not the tube's: their shapes are the engine's to place.
        let shape = match self.sector_mass {
            None => Some(
                self.tube
                    .sector_body()
                    .map_err(|e| format!("tube: {e}"))?
                    .shape,
            ),
            Some(_) => None,
        };
        if let Some(c) = &self.cell {
            self.check_in_cell(c, shape.as_ref())?;
        }
        for w in &self.walls {
            if !(w.point.is_finite()
                && w.velocity.is_finite()
                && (w.normal.length() - 1.0).abs() < 1e-9)
            {
                return Err(format!(
                    "wall '{}': point and velocity must be finite and the normal a unit vector",
                    w.name
                ));
            }
        }
        if let Some(m) = &self.sector_mass
            && !(m.volume > 0.0 && m.inertia_per_mass.min_element() > 0.0)
        {
            return Err("sector_mass: volume and inertia_per_mass must be positive".into());
        }
        match shape {
            Some(shape) => {
                let sectors: Vec<(DVec3, DQuat)> = self
                    .state
                    .bodies
                    .iter()
                    .map(|b| (b.position, b.orientation))
                    .collect();
                let t = &self.tube;
                let geometry = format!(
                    "outer_diameter {} m, wall_thickness {} m, length {} m, n_circ {}, n_axial {}, sphere_radius {} m",
                    t.outer_diameter,
                    t.wall_thickness,
                    t.length,
                    t.n_circ,
                    t.n_axial,
                    t.sphere_radius
                );
                let holds: Vec<bool> = self.state.broken_at.iter().map(Option::is_none).collect();
                check_tubes_whole(&shape, (nc, na), &sectors, &holds, &geometry)?;
                check_tubes_apart(&shape, n, &sectors)
            }
            None => Ok(()),
        }
    }

    /// The cell is a cell, and every sector's centre lies inside it and its core within its sphere
    /// radius of the walls.
    fn check_in_cell(
        &self,
        c: &CellGeometry,
        shape: Option<&SpheroPolyhedron>,
    ) -> Result<(), String> {
        let within = |z: f64| z.is_finite() && z.abs() <= MAX_CELL_DIAMETER;
        if !(c.radius > 0.0
            && 2.0 * c.radius <= MAX_CELL_DIAMETER
            && within(c.bottom)
            && within(c.top)
            && c.top > c.bottom)
        {
            return Err(format!(
                "cell radius {} m, bottom {} m, top {} m: need radius > 0 and top > bottom, the cell at most {MAX_CELL_DIAMETER} m across and within that of the origin (lengths are in metres)",
                shown(c.radius),
                shown(c.bottom),
                shown(c.top)
            ));
        }
        // Centres lie inside the cell: a sector's core is within the walls, its surface at most
        // r beyond them (an overlap).
        let inside = |p: DVec3| p.truncate().length() < c.radius && p.z > c.bottom && p.z < c.top;
        if let Some(i) = self.state.bodies.iter().position(|b| !inside(b.position)) {
            let p = self.state.bodies[i].position;
            return Err(format!(
                "sector {i} at {:?} m lies outside the cell (radius {} m, z from {} to {} m)",
                p.to_array(),
                c.radius,
                c.bottom,
                c.top
            ));
        }
        // Their cores too, within the sphere radius a contact with a wall never reaches.
        let core_inside =
            |p: DVec3| p.truncate().length() <= c.radius && p.z >= c.bottom && p.z <= c.top;
        let vertices = shape.iter().flat_map(|s| &s.vertices);
        if let Some(i) = (0..self.state.bodies.len()).find(|&i| {
            let b = &self.state.bodies[i];
            vertices
                .clone()
                .any(|v| !core_inside(b.position + b.orientation * *v))
        }) {
            return Err(format!(
                "sector {i} reaches beyond the cell (radius {} m, z from {} to {} m) by more than its sphere radius: the sample's [tube] is not the one its sectors were placed with, or its cell is too small",
                c.radius, c.bottom, c.top
            ));
        }
        Ok(())
    }

    /// Requires the state of the interfaces and links that a run restores: a sample of poses alone
    /// (what `voxelize` reads, and what [`Self::check`] lets pass) cannot be compressed or crushed.
    pub fn require_interface_state(&self) -> Result<(), String> {
        if self.state.broken_at.is_empty() && self.state.links.is_empty() {
            return Err(
                "holds the sectors' poses alone, no interface or link state (what `voxelize` reads): a run needs a sample that `deposit` or `import-shells` wrote".into(),
            );
        }
        Ok(())
    }

    /// A digest of the sample (FNV-1a over its JSON form), recorded by checkpoints so that a run is
    /// resumed only on the sample it started from.
    pub fn fingerprint(&self) -> String {
        let bytes = serde_json::to_vec(self).unwrap_or_default();
        let hash = bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        });
        format!("{hash:016x}")
    }

    /// The cell, or an error saying the sample has none.
    pub fn cell(&self) -> Result<CellGeometry, String> {
        self.cell.ok_or_else(|| {
            "the sample has no cell (an imported single-shell test?): the oedometer needs a sample made by `deposit`".to_string()
        })
    }

    /// Gives the scene's sectors the sample's mass properties, when it has its own.
    pub fn apply_sector_mass(&self, scene: &mut Scene) {
        if let Some(m) = &self.sector_mass {
            m.apply(self.tube.density, scene);
        }
    }
}
