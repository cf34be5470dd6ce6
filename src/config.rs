//! Run configurations: TOML files, SI units, every key documented, unknown keys rejected, defaults equal
//! to the paper's values. See docs/config.md for the full key list.

use crate::engine::params::DEFAULT_DT_SAFETY;
use crate::engine::{EngineParams, TimeStep};
use crate::geometry::TubeGeometry;
use crate::math::DVec3;
use crate::model::contact_law::{ContactLaw, NormalDamping};
use crate::model::link_law::{
    LinkLaw, LinkStrength, scaled_link_stiffness, scaled_tensile_strength,
};
use crate::scene::{StrengthModel, StrengthScatter, TangentialStrength};

/// f_II* when neither `strength_tangential` nor `strength_ratio` is given: the paper's URC calibration, N.
pub const DEFAULT_STRENGTH_TANGENTIAL: f64 = 250.0;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::path::Path;

/// Cohesive links (`[links]`). Stiffnesses hold for `reference_n_circ` sectors and the tensile strength
/// for `reference_n_axial` slices; the paper's scaling rules adapt them to the tube's partition.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct LinkConfig {
    /// k_I at the reference partition, N/m.
    pub k_normal: f64,
    /// k_II at the reference partition, N/m.
    pub k_tangential: f64,
    /// f_I* at the reference partition, N (the Weibull scale x0 when `weibull_modulus` is set).
    pub strength_normal: f64,
    /// f_II*, N (default 250 N, the paper's URC calibration); exclusive with `strength_ratio`.
    pub strength_tangential: Option<f64>,
    /// Ratio f_I*/f_II*: each link's f_II* follows its own f_I* (Table 2: 0.34); exclusive with
    /// `strength_tangential`.
    pub strength_ratio: Option<f64>,
    /// Exponent q of the yield function.
    pub q: f64,
    /// N_circ for which the stiffnesses are given.
    pub reference_n_circ: usize,
    /// N_axial for which `strength_normal` is given.
    pub reference_n_axial: usize,
    /// Weibull modulus m of f_I*; absent or "none": every link has the same strength.
    #[serde(deserialize_with = "number_or_none")]
    pub weibull_modulus: Option<f64>,
    /// Seed of the Weibull draw (default 1); only with `weibull_modulus`.
    pub seed: Option<u64>,
    /// Which links share one Weibull draw: "link", "interface" or "cluster" (only with `weibull_modulus`).
    pub strength_scatter: Option<StrengthScatter>,
}

impl Default for LinkConfig {
    fn default() -> Self {
        Self {
            k_normal: 5.5e6,
            k_tangential: 5.5e6,
            strength_normal: 85.0,
            strength_tangential: None,
            strength_ratio: None,
            q: 2.0,
            reference_n_circ: 12,
            reference_n_axial: 1,
            weibull_modulus: None,
            seed: None,
            strength_scatter: None,
        }
    }
}

/// One contact law (`[contact.sector]`, `[contact.wall]`). Give at most one of `restitution_squared`
/// and `damping_ratio`; with neither, e_n^2 = 0.1. A section needs only the keys it changes: the others
/// are the command's defaults (see [`resolve`]).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ContactConfig {
    /// Normal stiffness, N/m.
    pub kn: f64,
    /// Tangential stiffness, N/m.
    pub kt: f64,
    /// Friction coefficient.
    pub mu: f64,
    /// Square of the normal restitution coefficient, in (0, 1].
    pub restitution_squared: Option<f64>,
    /// Fraction of critical damping, in [0, 1].
    pub damping_ratio: Option<f64>,
}

impl Default for ContactConfig {
    /// The paper's URC contact between sectors: kn = kt = 5.5e6 N/m, mu = 0.3, e_n^2 = 0.1 (the law
    /// of neither damping key). Neither is set here: a struct default fills the keys a table lacks, and
    /// a set one would meet the other's value in every table that gives it.
    fn default() -> Self {
        Self {
            kn: 5.5e6,
            kt: 5.5e6,
            mu: 0.3,
            restitution_squared: None,
            damping_ratio: None,
        }
    }
}

/// `[contact]`: sector-sector and sector-wall laws.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ContactsConfig {
    /// Between unglued sectors.
    pub sector: ContactConfig,
    /// Between sectors and walls.
    pub wall: ContactConfig,
}

impl Default for ContactsConfig {
    fn default() -> Self {
        Self {
            sector: ContactConfig::default(),
            wall: ContactConfig {
                mu: 0.24,
                ..ContactConfig::default()
            },
        }
    }
}

impl ContactsConfig {
    /// The contacts of the paper's packing simulations (its section 2): kn = kt = 5.5e6 N/m, viscous normal
    /// damping at 95 % of critical, with the given friction coefficients (sector-sector, sector-wall).
    pub fn packing(sector_mu: f64, wall_mu: f64) -> Self {
        let law = |mu| ContactConfig {
            kn: 5.5e6,
            kt: 5.5e6,
            mu,
            restitution_squared: None,
            damping_ratio: Some(PACKING_DAMPING_RATIO),
        };
        Self {
            sector: law(sector_mu),
            wall: law(wall_mu),
        }
    }
}

/// Normal damping of the paper's packing simulations, fraction of critical.
pub const PACKING_DAMPING_RATIO: f64 = 0.95;
/// Cundall non-local damping of the paper's packing simulations ("30 % as prescribed by its designers",
/// to tame the surges of kinetic energy released by link failures).
pub const PACKING_CUNDALL_DAMPING: f64 = 0.3;

/// Time step setting: `dt = "auto"` or a number of seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DtSetting {
    /// A fraction `dt_safety` of the critical step.
    Auto,
    /// Explicit step, s.
    Fixed(f64),
}

impl Serialize for DtSetting {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            DtSetting::Auto => s.serialize_str("auto"),
            DtSetting::Fixed(v) => s.serialize_f64(*v),
        }
    }
}

impl<'de> Deserialize<'de> for DtSetting {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Text(String),
            Number(f64),
        }
        match Raw::deserialize(d)? {
            Raw::Text(t) if t == "auto" => Ok(DtSetting::Auto),
            Raw::Text(t) => Err(serde::de::Error::custom(format!(
                "dt = \"{t}\": expected \"auto\" or seconds"
            ))),
            Raw::Number(v) => Ok(DtSetting::Fixed(v)),
        }
    }
}

/// `[engine]`: numerical settings.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct EngineConfig {
    /// "auto" or seconds.
    pub dt: DtSetting,
    /// Fraction of the critical step used by "auto" (default 0.35); only with dt = "auto".
    pub dt_safety: Option<f64>,
    /// Verlet skin, m.
    pub skin: f64,
    /// Cundall non-local damping coefficient (paper: 0.3 in oedometer runs; 0 for calibration tests).
    pub cundall_damping: f64,
    /// Gravity vector, m/s^2.
    pub gravity: [f64; 3],
}

impl Default for EngineConfig {
    fn default() -> Self {
        Self {
            dt: DtSetting::Auto,
            dt_safety: None,
            skin: 5e-5,
            cundall_damping: 0.0,
            gravity: [0.0; 3],
        }
    }
}

/// The engine parameters of the built-in defaults: the paper's URC reference case (Table 2
/// stiffnesses at 12 sectors, e_n^2 = 0.1, no gravity, no Cundall damping), from the config sections'
/// own defaults, the one place they are written.
pub fn default_engine_params() -> EngineParams {
    let (tube, links, contact, engine) = Default::default();
    Model::new(&tube, &links, &contact, &engine)
        .engine_params()
        .expect("the built-in defaults are valid")
}

/// The model shared by every protocol: tube, links, contacts and engine settings.
pub struct Model<'a> {
    /// `[tube]`.
    pub tube: &'a TubeGeometry,
    /// `[links]`.
    pub links: &'a LinkConfig,
    /// `[contact]`.
    pub contact: &'a ContactsConfig,
    /// `[engine]`.
    pub engine: &'a EngineConfig,
}

fn check(ok: bool, msg: impl FnOnce() -> String) -> Result<(), String> {
    if ok { Ok(()) } else { Err(msg()) }
}

/// Requires a finite number > 0.
pub fn positive(name: &str, v: f64, unit: &str) -> Result<(), String> {
    check(v.is_finite() && v > 0.0, || {
        format!("{name} = {} must be a positive number ({unit})", shown(v))
    })
}

/// Requires a finite number >= 0.
pub fn non_negative(name: &str, v: f64, unit: &str) -> Result<(), String> {
    check(v.is_finite() && v >= 0.0, || {
        format!("{name} = {} must be >= 0 ({unit})", shown(v))
    })
}

/// Plausible ranges of the physical keys (docs/config.md, "Plausible ranges"), as (lowest, highest):
/// generous enough for any shell a user could test, so that a value outside one is a unit error or a
/// typo, and would give a run nobody can read physically.
pub mod ranges {
    /// Stiffnesses (`[links] k_normal`, `k_tangential`, `[contact.*] kn`, `kt`), N/m.
    pub const STIFFNESS: (f64, f64) = (1.0, 1e12);
    /// Link strengths (`[links] strength_normal`, `strength_tangential`) and measured forces, N.
    pub const STRENGTH: (f64, f64) = (1e-6, 1e9);
    /// `[links] strength_ratio`, f_I*/f_II*.
    pub const STRENGTH_RATIO: (f64, f64) = (1e-3, 1e3);
    /// `[links] q`, the exponent of the yield function.
    pub const YIELD_EXPONENT: (f64, f64) = (0.1, 100.0);
    /// `[links] weibull_modulus`.
    pub const WEIBULL_MODULUS: (f64, f64) = (0.1, 1e3);
    /// Friction coefficients (`[contact.*] mu`).
    pub const FRICTION: (f64, f64) = (0.0, 10.0);
    /// Stresses of a test (the oedometer's seat, load, unload and hold stresses, `stress_levels`), Pa.
    pub const STRESS: (f64, f64) = (0.0, 1e10);
    /// An explicit time step (`[engine] dt`), s; a step above the critical one is refused separately.
    pub const TIME_STEP: (f64, f64) = (1e-12, 1.0);
    /// The Verlet skin (`[engine] skin`), m.
    pub const SKIN: (f64, f64) = (1e-9, 0.1);
    /// Each component of `[engine] gravity`, m/s^2 (in absolute value: 10,000 g).
    pub const GRAVITY: f64 = 1e5;
    /// A plate's travel in a single-shell test (`max_displacement`, `collapse_window`), m: at most
    /// the largest tube.
    pub const PLATE_TRAVEL: (f64, f64) = (0.0, crate::geometry::tube::MAX_LENGTH);
    /// The side of an image's voxel (`voxelize --voxel`, `find-shells --voxel-size`, a raw header's
    /// `voxel_size_m`), m: from electron-microscope to coarse-scan voxels.
    pub const VOXEL_SIZE: (f64, f64) = (1e-8, 0.1);
    /// The inertial number a rate-controlled test keeps (`[oedometer] inertial_target`).
    pub const INERTIAL_NUMBER: (f64, f64) = (1e-9, 1.0);
}

/// Requires a finite number within `range` (both ends included); the message names the key, the
/// value, the range and the unit.
pub fn in_range(name: &str, v: f64, range: (f64, f64), unit: &str) -> Result<(), String> {
    let (lo, hi) = range;
    check(v.is_finite() && v >= lo && v <= hi, || {
        let (v, lo, hi) = (shown(v), shown(lo), shown(hi));
        if unit.is_empty() {
            format!("{name} = {v} is outside the plausible range [{lo}, {hi}] (docs/config.md)")
        } else {
            format!(
                "{name} = {v} {unit} is outside the plausible range [{lo}, {hi}] {unit} (docs/config.md): values are in {unit}"
            )
        }
    })
}

pub use crate::math::shown;

/// Requires a voxel side (flag or field `name`) within [`ranges::VOXEL_SIZE`].
pub fn voxel_size(name: &str, v: f64) -> Result<(), String> {
    let (lo, hi) = ranges::VOXEL_SIZE;
    check(v.is_finite() && v >= lo && v <= hi, || {
        format!(
            "{name} {} m is outside [{}, {}] m: voxel sides are in metres (0.1 mm is 1e-4)",
            shown(v),
            shown(lo),
            shown(hi)
        )
    })
}

/// Requires a finite number > 0 and at most the top of `range`.
pub fn positive_in_range(name: &str, v: f64, range: (f64, f64), unit: &str) -> Result<(), String> {
    positive(name, v, unit)?;
    in_range(name, v, range, unit)
}

/// The fastest plate a test takes, m/s: faster is an impact, not a quasi-static test (the paper's
/// plates move at 0.01 to 0.5 m/s).
pub const MAX_PLATE_VELOCITY: f64 = 10.0;

/// Requires a plate velocity in (0, [`MAX_PLATE_VELOCITY`]] m/s.
pub fn plate_velocity(name: &str, v: f64) -> Result<(), String> {
    positive(name, v, "m/s")?;
    check(v <= MAX_PLATE_VELOCITY, || {
        format!(
            "{name} = {} m/s is beyond {MAX_PLATE_VELOCITY} m/s, an impact rather than a quasi-static test: velocities are in m/s",
            shown(v)
        )
    })
}

/// Value parsers of numeric command-line flags: the checks of config keys, the flag named by clap's
/// error (`invalid value 'nan' for '--tmax <TMAX>': must be a finite number > 0`).
pub mod flags {
    fn number(s: &str) -> Result<f64, String> {
        s.trim()
            .parse()
            .map_err(|_| format!("'{s}' is not a number"))
    }

    /// A finite number > 0.
    pub fn positive(s: &str) -> Result<f64, String> {
        let v = number(s)?;
        super::check(v.is_finite() && v > 0.0, || {
            "must be a finite number > 0".into()
        })?;
        Ok(v)
    }

    /// A finite number >= 0.
    pub fn non_negative(s: &str) -> Result<f64, String> {
        let v = number(s)?;
        super::check(v.is_finite() && v >= 0.0, || {
            "must be a finite number >= 0".into()
        })?;
        Ok(v)
    }

    /// A whole number >= 1.
    pub fn count<T: std::str::FromStr + PartialOrd + From<u8>>(s: &str) -> Result<T, String> {
        match s.trim().parse::<T>() {
            Ok(n) if n >= T::from(1) => Ok(n),
            _ => Err("must be a whole number >= 1".into()),
        }
    }
}

impl ContactConfig {
    fn law(&self, name: &str) -> Result<ContactLaw, String> {
        in_range(&format!("{name}.kn"), self.kn, ranges::STIFFNESS, "N/m")?;
        in_range(&format!("{name}.kt"), self.kt, ranges::STIFFNESS, "N/m")?;
        in_range(&format!("{name}.mu"), self.mu, ranges::FRICTION, "")?;
        let damping = match (self.restitution_squared, self.damping_ratio) {
            (Some(_), Some(_)) => {
                return Err(format!(
                    "{name}: give restitution_squared or damping_ratio, not both"
                ));
            }
            (Some(e2), None) => {
                check(e2 > 0.0 && e2 <= 1.0, || {
                    format!(
                        "{name}.restitution_squared = {} must be in (0, 1]",
                        shown(e2)
                    )
                })?;
                NormalDamping::RestitutionSquared(e2)
            }
            (None, Some(z)) => {
                check((0.0..=1.0).contains(&z), || {
                    format!("{name}.damping_ratio = {} must be in [0, 1]", shown(z))
                })?;
                NormalDamping::CriticalFraction(z)
            }
            (None, None) => NormalDamping::RestitutionSquared(0.1),
        };
        Ok(ContactLaw {
            kn: self.kn,
            kt: self.kt,
            mu: self.mu,
            damping,
        })
    }
}

impl<'a> Model<'a> {
    /// The model of a config's `[tube]`, `[links]`, `[contact]` and `[engine]` sections.
    pub fn new(
        tube: &'a TubeGeometry,
        links: &'a LinkConfig,
        contact: &'a ContactsConfig,
        engine: &'a EngineConfig,
    ) -> Self {
        Self {
            tube,
            links,
            contact,
            engine,
        }
    }

    /// Validates everything and builds the engine parameters, with the link stiffnesses scaled to the
    /// tube's N_circ.
    pub fn engine_params(&self) -> Result<EngineParams, String> {
        self.tube.validate("tube.")?;
        let l = self.links;
        in_range("links.k_normal", l.k_normal, ranges::STIFFNESS, "N/m")?;
        in_range(
            "links.k_tangential",
            l.k_tangential,
            ranges::STIFFNESS,
            "N/m",
        )?;
        in_range("links.q", l.q, ranges::YIELD_EXPONENT, "")?;
        check(l.reference_n_circ > 0, || {
            "links.reference_n_circ must be >= 1".into()
        })?;
        let e = self.engine;
        let time_step = match (e.dt, e.dt_safety) {
            (DtSetting::Auto, safety) => TimeStep::Auto {
                safety: safety.unwrap_or(DEFAULT_DT_SAFETY),
            },
            (DtSetting::Fixed(_), Some(_)) => {
                return Err(
                    "engine.dt_safety applies only to dt = \"auto\": remove it or dt".into(),
                );
            }
            (DtSetting::Fixed(dt), None) => TimeStep::Fixed(dt),
        };
        check(
            e.gravity
                .iter()
                .all(|g| g.is_finite() && g.abs() <= ranges::GRAVITY),
            || {
                format!(
                    "engine.gravity = {:?} m/s^2 is outside the plausible range: each component within [-{g:e}, {g:e}] m/s^2 (docs/config.md)",
                    e.gravity,
                    g = ranges::GRAVITY
                )
            },
        )?;
        positive_in_range("engine.skin", e.skin, ranges::SKIN, "m")?;
        check((0.0..1.0).contains(&e.cundall_damping), || {
            format!(
                "engine.cundall_damping = {} must be in [0, 1) (the paper's 0.3)",
                e.cundall_damping
            )
        })?;
        if let TimeStep::Auto { safety } = time_step {
            check(safety > 0.0 && safety <= 1.0, || {
                format!("engine.dt_safety = {safety} must be in (0, 1]")
            })?;
        }
        if let TimeStep::Fixed(dt) = time_step {
            positive_in_range("engine.dt", dt, ranges::TIME_STEP, "s")?;
        }
        let n = self.tube.n_circ;
        Ok(EngineParams {
            time_step,
            skin: e.skin,
            cundall_damping: e.cundall_damping,
            gravity: DVec3::from_array(e.gravity),
            sector_contact: self.contact.sector.law("contact.sector")?,
            wall_contact: self.contact.wall.law("contact.wall")?,
            link_law: LinkLaw {
                k_normal: scaled_link_stiffness(l.k_normal, l.reference_n_circ, n),
                k_tangential: scaled_link_stiffness(l.k_tangential, l.reference_n_circ, n),
                q: l.q,
            },
        })
    }

    /// The engine parameters, with a fixed `engine.dt` checked against the critical step of the
    /// tube's sectors: for a run whose bodies are all made from `[tube]` (a deposit, an import, an
    /// oedometer on the built-in deposit), refused before any work, not minutes later when its engine
    /// is built after a fall.
    pub fn engine_params_for_tube_bodies(&self) -> Result<EngineParams, String> {
        let params = self.engine_params()?;
        let sector = self.tube.sector_body().map_err(|e| format!("tube: {e}"))?;
        let critical = crate::engine::timestep::critical_time_step(
            &sector.shape,
            sector.mass.mass,
            sector.mass.principal_inertia,
            params.max_vertex_stiffness(),
        );
        crate::engine::core::chosen_time_step(&params, critical, sector.mass.mass)
            .map_err(|e| e.to_string())?;
        Ok(params)
    }

    /// Checks every value of the model (laws and strengths) before any work.
    pub fn validate(&self) -> Result<(), String> {
        self.engine_params()?;
        self.strength_model().map(|_| ())
    }

    /// The nominal link strength after the axial scaling rule (f_I* / N_axial relative to the reference).
    pub fn nominal_strength(&self) -> Result<LinkStrength, String> {
        let l = self.links;
        positive_in_range(
            "links.strength_normal",
            l.strength_normal,
            ranges::STRENGTH,
            "N",
        )?;
        check(l.reference_n_axial > 0, || {
            "links.reference_n_axial must be >= 1".into()
        })?;
        let normal =
            scaled_tensile_strength(l.strength_normal, l.reference_n_axial, self.tube.n_axial);
        let tangential = match self.tangential_strength()? {
            TangentialStrength::Fixed(t) => t,
            TangentialStrength::Ratio(r) => normal / r,
        };
        Ok(LinkStrength { normal, tangential })
    }

    fn tangential_strength(&self) -> Result<TangentialStrength, String> {
        match (self.links.strength_tangential, self.links.strength_ratio) {
            (Some(_), Some(_)) => {
                Err("links: give strength_tangential or strength_ratio, not both".into())
            }
            (None, Some(r)) => {
                positive_in_range("links.strength_ratio", r, ranges::STRENGTH_RATIO, "")?;
                Ok(TangentialStrength::Ratio(r))
            }
            (t, None) => {
                let t = t.unwrap_or(DEFAULT_STRENGTH_TANGENTIAL);
                positive_in_range("links.strength_tangential", t, ranges::STRENGTH, "N")?;
                Ok(TangentialStrength::Fixed(t))
            }
        }
    }

    pub fn strength_model(&self) -> Result<StrengthModel, String> {
        let s = self.nominal_strength()?;
        let l = self.links;
        match (l.weibull_modulus, l.seed, l.strength_scatter) {
            (None, None, None) => Ok(StrengthModel::Uniform(s)),
            (None, _, _) => Err(
                "links.seed and links.strength_scatter apply only with links.weibull_modulus: remove them or set it"
                    .into(),
            ),
            (Some(m), seed, scatter) => {
                positive_in_range("links.weibull_modulus", m, ranges::WEIBULL_MODULUS, "")?;
                Ok(StrengthModel::weibull(
                    s.normal,
                    m,
                    self.tangential_strength()?,
                    scatter.unwrap_or(StrengthScatter::Link),
                    seed.unwrap_or(1),
                ))
            }
        }
    }
}

#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ConfigError(pub String);

/// Key of a config that names other TOML files to read first: `include = "params.toml"` or a list,
/// relative to the including file. The including file's own keys override the included ones, table by
/// table (so a calibrated `[links]` can be included and one key of it changed). Includes nest.
pub const INCLUDE_KEY: &str = "include";

/// The largest config file read, bytes: a config is a few kilobytes, and a larger file (a device, a
/// sample given for a config) would be read whole into memory first.
pub const MAX_CONFIG_BYTES: u64 = 4 << 20;

/// The text of config file `path`, refused unless it is a regular file of at most
/// [`MAX_CONFIG_BYTES`] (a FIFO would block, /dev/zero would fill the memory).
pub fn read_config_text(path: &Path) -> Result<String, ConfigError> {
    let cannot = |e: &dyn std::fmt::Display| {
        ConfigError(format!("cannot read config {}: {e}", path.display()))
    };
    let meta = std::fs::metadata(path).map_err(|e| cannot(&e))?;
    if !meta.is_file() {
        return Err(ConfigError(format!(
            "config {} is not a regular file: give a TOML file",
            path.display()
        )));
    }
    if meta.len() > MAX_CONFIG_BYTES {
        return Err(ConfigError(format!(
            "config {} has {} bytes, more than the {MAX_CONFIG_BYTES} a config can have: is it a TOML config?",
            path.display(),
            meta.len()
        )));
    }
    std::fs::read_to_string(path).map_err(|e| cannot(&e))
}

/// Deepest chain of nested includes (a longer one is almost surely a cycle).
const MAX_INCLUDE_DEPTH: usize = 8;

/// Reads a TOML file as a table with its `include`s resolved and merged (see [`INCLUDE_KEY`]).
pub fn read_table(path: &Path) -> Result<toml::Table, ConfigError> {
    read_table_at(path, &mut Vec::new())
}

fn read_table_at(
    path: &Path,
    chain: &mut Vec<std::path::PathBuf>,
) -> Result<toml::Table, ConfigError> {
    let text = read_config_text(path)?;
    let mut table: toml::Table = toml::from_str(&text).map_err(|e| located(path, &text, &e))?;
    let Some(include) = table.remove(INCLUDE_KEY) else {
        return Ok(table);
    };
    let names: Vec<String> = match include {
        toml::Value::String(s) => vec![s],
        toml::Value::Array(a) => a
            .into_iter()
            .map(|v| match v {
                toml::Value::String(s) => Ok(s),
                other => Err(other),
            })
            .collect::<Result<_, _>>()
            .map_err(|v| {
                ConfigError(format!(
                    "{}: include = [...] must list file names, found {v}",
                    path.display()
                ))
            })?,
        other => {
            return Err(ConfigError(format!(
                "{}: include = {other} must be a file name or a list of them",
                path.display()
            )));
        }
    };
    let canonical = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    if chain.contains(&canonical) || chain.len() >= MAX_INCLUDE_DEPTH {
        return Err(ConfigError(format!(
            "{}: include cycle (or more than {MAX_INCLUDE_DEPTH} nested includes)",
            path.display()
        )));
    }
    chain.push(canonical);
    let dir = path.parent().unwrap_or(Path::new(""));
    let mut merged = toml::Table::new();
    for name in names {
        let included = read_table_at(&dir.join(&name), chain).map_err(|ConfigError(e)| {
            ConfigError(format!("{}: include = \"{name}\": {e}", path.display()))
        })?;
        merge_tables(&mut merged, included);
    }
    chain.pop();
    merge_tables(&mut merged, table);
    Ok(merged)
}

/// Merges `over` into `base`: tables merge key by key, any other value replaces the base's.
pub fn merge_tables(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_tables(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Builds a config from a table (unknown keys are errors); `origin` names the source in messages.
pub fn from_table<T: DeserializeOwned>(table: toml::Table, origin: &str) -> Result<T, ConfigError> {
    T::deserialize(toml::Value::Table(table))
        .map_err(|e| ConfigError(format!("{origin}: {}", keyed_message(&e))))
}

/// The dotted key an error of deserializing a `toml::Value` arose in (`calibrate.weibull_fit`), which
/// toml records but prints only in its multi-line display (as its last line, "in `a.b`").
fn error_key(e: &toml::de::Error) -> Option<String> {
    let shown = e.to_string();
    let last = shown.lines().rev().find(|l| !l.trim().is_empty())?;
    let key = last.strip_prefix("in `")?.strip_suffix('`')?;
    (!key.is_empty()).then(|| key.to_string())
}

/// The error's message on one line, led by the key it arose in when toml knows it: serde's messages
/// for an enum (`unknown variant `moments`, expected ...`) or a type name no key.
fn keyed_message(e: &toml::de::Error) -> String {
    let msg = e.message().replace('\n', " ");
    match error_key(e) {
        Some(key) => format!("{key}: {msg}"),
        None => msg,
    }
}

/// An error of parsing `text` (the file at `path`) into a config, with its line; `table`, the same
/// text as a table, is deserialized again to find the key toml does not print for a located error.
fn located_in<T: DeserializeOwned>(
    path: &Path,
    text: &str,
    table: &toml::Table,
    e: &toml::de::Error,
) -> ConfigError {
    let key = T::deserialize(toml::Value::Table(table.clone()))
        .err()
        .filter(|again| again.message() == e.message())
        .and_then(|again| error_key(&again));
    let ConfigError(msg) = located(path, text, e);
    match key {
        Some(key) => {
            let (place, what) = msg.split_at(msg.find(": ").unwrap_or(0));
            ConfigError(format!("{place}: {key}{what}"))
        }
        None => ConfigError(msg),
    }
}

fn located(path: &Path, text: &str, e: &toml::de::Error) -> ConfigError {
    let line = e.span().map(|s| text[..s.start].matches('\n').count() + 1);
    let msg = e.message().replace('\n', " ");
    match line {
        Some(l) => ConfigError(format!("{}:{l}: {msg}", path.display())),
        None => ConfigError(format!("{}: {msg}", path.display())),
    }
}

/// Keys that exclude each other within one table: a config giving one of them replaces the other's
/// default (the oedometer's default `strength_ratio` gives way to a file's `strength_tangential`, a
/// default `damping_ratio` to a file's `restitution_squared`). Given together in one file, or between a
/// file and its includes, they are still refused.
const EXCLUSIVE_KEYS: [(&str, &str); 2] = [
    ("strength_tangential", "strength_ratio"),
    ("restitution_squared", "damping_ratio"),
];

/// `weibull_modulus = "none"`: equal strengths, over a default Weibull law (its `seed` and
/// `strength_scatter` go with it).
const NO_WEIBULL: &str = "none";

/// Lays `over` (a config file) on `defaults` key by key at every depth: tables merge, any other value
/// (numbers, strings, arrays such as the oedometer's phases) replaces the default's, and a key replaces
/// the default of its exclusive partner (see [`EXCLUSIVE_KEYS`]).
pub fn lay_over_defaults(defaults: &mut toml::Table, over: toml::Table) {
    for (a, b) in EXCLUSIVE_KEYS {
        for (given, partner) in [(a, b), (b, a)] {
            if over.contains_key(given) && !over.contains_key(partner) {
                defaults.remove(partner);
            }
        }
    }
    if over.get("weibull_modulus").and_then(|v| v.as_str()) == Some(NO_WEIBULL) {
        for key in ["seed", "strength_scatter"] {
            if !over.contains_key(key) {
                defaults.remove(key);
            }
        }
    }
    for (k, v) in over {
        match (defaults.get_mut(&k), v) {
            (Some(toml::Value::Table(d)), toml::Value::Table(o)) => lay_over_defaults(d, o),
            (_, v) => {
                defaults.insert(k, v);
            }
        }
    }
}

/// `T`'s defaults as a TOML table (what every key missing from a config stands for).
pub fn defaults_table<T: Serialize + Default>() -> Result<toml::Table, ConfigError> {
    toml::Table::try_from(T::default())
        .map_err(|e| ConfigError(format!("the built-in defaults as TOML: {e}")))
}

/// The config a table describes: `defaults` with the table's keys laid over them (see
/// [`lay_over_defaults`]); unknown keys are errors; `origin` names the source in messages.
pub fn resolve_over<T: DeserializeOwned>(
    mut defaults: toml::Table,
    table: toml::Table,
    origin: &str,
) -> Result<T, ConfigError> {
    lay_over_defaults(&mut defaults, table);
    from_table(defaults, origin)
}

/// [`resolve_over`] `T`'s own defaults: how every command reads its config.
pub fn resolve<T: Serialize + DeserializeOwned + Default>(
    table: toml::Table,
    origin: &str,
) -> Result<T, ConfigError> {
    resolve_over(defaults_table::<T>()?, table, origin)
}

/// Reads a TOML config laid over `T`'s defaults (see [`resolve`]), or the defaults when `path` is None.
/// Unknown keys are errors; a file without `include` is first parsed alone so that its errors point at
/// their line; with includes, errors name the file.
pub fn load<T: Serialize + DeserializeOwned + Default>(
    path: Option<&Path>,
) -> Result<T, ConfigError> {
    let Some(path) = path else {
        return Ok(T::default());
    };
    let text = read_config_text(path)?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| located(path, &text, &e))?;
    if table.contains_key(INCLUDE_KEY) {
        let origin = format!("{} (with its includes)", path.display());
        return resolve(read_table(path)?, &origin);
    }
    toml::from_str::<T>(&text).map_err(|e| located_in::<T>(path, &text, &table, &e))?;
    resolve(table, &path.display().to_string())
}

/// Reads `weibull_modulus`: a number, or "none" for equal strengths.
fn number_or_none<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Raw {
        Number(f64),
        Text(String),
    }
    match Option::<Raw>::deserialize(d)? {
        None => Ok(None),
        Some(Raw::Number(m)) => Ok(Some(m)),
        Some(Raw::Text(t)) if t == NO_WEIBULL => Ok(None),
        Some(Raw::Text(t)) => Err(serde::de::Error::custom(format!(
            "weibull_modulus = \"{t}\": expected a number or \"{NO_WEIBULL}\""
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> std::path::PathBuf {
        let d =
            std::env::temp_dir().join(format!("shellcrush-include-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[derive(Debug, Default, Serialize, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields, default)]
    struct Two {
        links: LinkConfig,
        engine: EngineConfig,
    }

    #[test]
    fn includes_merge_table_by_table_and_the_includer_wins() {
        let d = dir("merge");
        std::fs::create_dir_all(d.join("cal")).unwrap();
        std::fs::write(
            d.join("cal/params.toml"),
            "[links]\nk_normal = 1.2e7\nq = 3.0\n",
        )
        .unwrap();
        std::fs::write(d.join("engine.toml"), "[engine]\nskin = 1e-4\n").unwrap();
        std::fs::write(
            d.join("run.toml"),
            "include = [\"cal/params.toml\", \"engine.toml\"]\n[links]\nq = 2.5\n",
        )
        .unwrap();
        let t: Two = load(Some(&d.join("run.toml"))).unwrap();
        assert_eq!(t.links.k_normal, 1.2e7, "from the included file");
        assert_eq!(t.links.q, 2.5, "the including file wins");
        assert_eq!(t.engine.skin, 1e-4);
        assert_eq!(t.links.k_tangential, LinkConfig::default().k_tangential);
    }

    #[test]
    fn include_errors_name_the_file() {
        let d = dir("errors");
        std::fs::write(d.join("a.toml"), "include = \"b.toml\"\n").unwrap();
        std::fs::write(d.join("b.toml"), "include = \"a.toml\"\n").unwrap();
        let e = load::<Two>(Some(&d.join("a.toml"))).unwrap_err().0;
        assert!(e.contains("include cycle"), "{e}");
        std::fs::write(d.join("c.toml"), "include = \"missing.toml\"\n").unwrap();
        let e = load::<Two>(Some(&d.join("c.toml"))).unwrap_err().0;
        assert!(e.contains("missing.toml"), "{e}");
        std::fs::write(d.join("d.toml"), "include = 3\n").unwrap();
        let e = load::<Two>(Some(&d.join("d.toml"))).unwrap_err().0;
        assert!(e.contains("must be a file name"), "{e}");
        std::fs::write(d.join("p.toml"), "[links]\nk_nromal = 1.0\n").unwrap();
        std::fs::write(d.join("e.toml"), "include = \"p.toml\"\n").unwrap();
        let e = load::<Two>(Some(&d.join("e.toml"))).unwrap_err().0;
        assert!(e.contains("k_nromal") && e.contains("e.toml"), "{e}");
    }
}
