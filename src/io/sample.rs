//! Sample files: a deposited packing of tubes, ready for `oedometer`.
//!
//! Format (JSON, `format = "shellcrush-sample"`, `version = 1`): the tube geometry, the cell, the number
//! of tubes and the full engine state ([`EngineState`]: every sector's position, orientation, velocity,
//! angular momentum and last resultant; every link's tangential force; every feature pair with its
//! tangential history). Tube t owns sectors t*n..(t+1)*n (n = N_circ N_axial, axial-major); the links are
//! implied by the tube geometry. Numbers are written with shortest round-trip formatting and read back
//! exactly, so a sample written and read is bit-identical. Lengths m, velocities m/s, forces N.

use super::{OutputError, write_json_atomic};
use crate::engine::EngineState;
use crate::geometry::TubeGeometry;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Format tag of sample files.
pub const SAMPLE_FORMAT: &str = "shellcrush-sample";
/// Current sample format version.
pub const SAMPLE_VERSION: u32 = 1;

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
    /// The cell.
    pub cell: CellGeometry,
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
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read sample {}: {e}", path.display()))?;
        let bad = |msg: String| format!("sample {}: {msg}", path.display());
        let header: Header = serde_json::from_str(&text).map_err(|e| {
            bad(format!("not a complete sample file ({e}); it may be truncated: write it again with `shellcrush deposit`"))
        })?;
        if header.format.as_deref() != Some(SAMPLE_FORMAT) {
            return Err(bad(format!(
                "format is {:?}, expected \"{SAMPLE_FORMAT}\"",
                header.format
            )));
        }
        if header.version != Some(SAMPLE_VERSION) {
            return Err(bad(format!(
                "version {:?} is not supported by this program (version {SAMPLE_VERSION}); make the sample again with this version",
                header.version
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
        let n = self.tube.n_circ * self.tube.n_axial;
        let expected = self.n_tubes * n;
        if self.state.bodies.len() != expected {
            return Err(format!(
                "{} sectors for {} tubes of {n} sectors (expected {expected})",
                self.state.bodies.len(),
                self.n_tubes
            ));
        }
        let finite = self.state.bodies.iter().all(|b| {
            b.position.is_finite()
                && b.orientation.is_finite()
                && b.velocity.is_finite()
                && b.angular_momentum.is_finite()
        });
        if !finite {
            return Err("a sector has a non-finite position, orientation or velocity".into());
        }
        let c = &self.cell;
        if !(c.radius > 0.0 && c.top > c.bottom) {
            return Err(format!(
                "cell radius {} m, bottom {} m, top {} m: need radius > 0 and top > bottom",
                c.radius, c.bottom, c.top
            ));
        }
        Ok(())
    }
}
