//! The oedometer's config (`[oedometer]` and the laws), its defaults (the paper's) and its validation.

use crate::analysis::inertial_number::InertialNumber;
use crate::config::{
    ContactsConfig, EngineConfig, LinkConfig, Model, PACKING_CUNDALL_DAMPING, in_range,
    non_negative, plate_velocity, positive, positive_in_range, ranges,
};
use crate::io::Sample;
use crate::scene::StrengthScatter;
use serde::{Deserialize, Serialize};

/// The first part of a seat: the plate moves at `velocity` until the top stress, low-pass filtered
/// over `servo_filter_time`, first reaches `until_stress`; the rest of the seat is at the plate speed.
/// The deposit's top is a heap the plate must cross before it bears on the whole packing; this crosses
/// it at a speed that only light loads allow, so `until_stress` must stay well below the seat's stress.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Approach {
    /// Plate speed of the approach, m/s (not below `plate_velocity`).
    pub velocity: f64,
    /// Filtered top stress that ends the approach, Pa (below the seat's `stress`).
    pub until_stress: f64,
}

/// One phase of the loading programme.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(tag = "action", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Phase {
    /// Seat the plate (only as the first phase): move it down from the top of the deposit until the
    /// top stress reaches `stress` (Pa). The initial height H0 and void ratio e0 are taken there, so
    /// strain 0 is a packing the plate touches all over rather than the deposit's highest point. Its
    /// rows are written when it ends, with their (negative) strains from that H0.
    Seat {
        /// Seating stress, Pa.
        stress: f64,
        /// A faster first part of the seat, through the deposit's loose heaped top (none: the whole seat
        /// at the plate speed).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        approach: Option<Approach>,
    },
    /// Move the plate down until a strain or a stress (the first reached).
    Load {
        /// Natural strain ln(H0/H) to reach.
        until_strain: Option<f64>,
        /// Top stress to reach, Pa.
        until_stress: Option<f64>,
    },
    /// Move the plate up until the top stress falls to a value, a fraction of the stress at the start of
    /// the phase, or a strain.
    Unload {
        /// Stress to fall to, Pa.
        until_stress: Option<f64>,
        /// Fraction of the phase's initial stress to fall to.
        until_stress_fraction: Option<f64>,
        /// Strain to fall to.
        until_strain: Option<f64>,
    },
    /// Hold the top stress at `stress` (Pa) for `duration` (s) with the servo.
    Hold {
        /// Target top stress, Pa.
        stress: f64,
        /// Duration, s.
        duration: f64,
    },
}

/// Plate velocity control.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RateControl {
    /// Constant `plate_velocity`.
    Constant,
    /// Keep the inertial number at `inertial_target`.
    Inertial,
}

/// The test (`[oedometer]`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct OedometerParams {
    /// Plate speed of `constant` control, and the start of `inertial` control, m/s (the paper's 0.05).
    pub plate_velocity: f64,
    /// `constant` or `inertial`.
    pub control: RateControl,
    /// Inertial number kept by `inertial` control.
    pub inertial_target: f64,
    /// Which inertial number `inertial_target` is: `dimensionless` (strain rate x d x sqrt(rho / sigma)) or
    /// `paper` (strain rate x sqrt(m / sigma) in SI units, the paper's; 1e-3 of it is about 1.2e-2 of the
    /// dimensionless one, too fast for a quasi-static response: docs/rate-sensitivity-200). The CSV has both.
    pub inertial_number: InertialNumber,
    /// Lower bound of the plate speed, m/s.
    pub min_plate_velocity: f64,
    /// Upper bound of the plate speed, m/s.
    pub max_plate_velocity: f64,
    /// Servo gain of `hold` phases, (m/s)/Pa.
    pub servo_gain: f64,
    /// Time constant of the low-pass filter on the stress the servo reads, s.
    pub servo_filter_time: f64,
    /// The loading programme.
    pub phases: Vec<Phase>,
    /// A phase aiming at a stress fails if the strain passes this first.
    pub max_strain: f64,
    /// Write a row every this many steps.
    pub output_every: u64,
    /// Write a checkpoint every this many steps (0: only at the end).
    pub checkpoint_every: u64,
    /// Top stresses at which the grading and orientation distributions are written, Pa.
    pub stress_levels: Vec<f64>,
    /// Write a ParaView snapshot (DIR/oedometer.pvd, DIR/vtk) every this many steps (0: none).
    pub vtk_every: u64,
}

impl Default for OedometerParams {
    fn default() -> Self {
        Self {
            plate_velocity: 0.05,
            control: RateControl::Constant,
            inertial_target: 1e-3,
            inertial_number: InertialNumber::Dimensionless,
            min_plate_velocity: 1e-3,
            max_plate_velocity: 0.5,
            servo_gain: 5e-7,
            servo_filter_time: 1e-4,
            // The main job's programme: a light seating load, then the paper's loading to strain 0.7
            // with one unload-reload cycle. The paper does not give the strains of its cycles; the
            // one at 0.3 is the 200-tube benchmark's. The seat of 10 kPa is about 14 times the
            // 2,000-tube sample's own weight per area (725 Pa) and a sixth of the stress of the first
            // break in the 200-tube runs (64 to 91 kPa): it closes the deposit's heaped top and
            // breaks nothing. The 2,000-tube deposit's top is a dome about 30 mm high; at 0.05 m/s
            // the plate bore less than 500 Pa over its first 8 mm (406,209 steps), so the seat
            // crosses the dome at 0.25 m/s (the 200-tube benchmark's top speed) until 1 kPa, and
            // bears the rest of its load at the paper's speed.
            phases: vec![
                Phase::Seat {
                    stress: 1e4,
                    approach: Some(Approach {
                        velocity: 0.25,
                        until_stress: 1e3,
                    }),
                },
                Phase::Load {
                    until_strain: Some(0.3),
                    until_stress: None,
                },
                Phase::Unload {
                    until_stress: None,
                    until_stress_fraction: Some(0.3),
                    until_strain: None,
                },
                Phase::Load {
                    until_strain: Some(0.7),
                    until_stress: None,
                },
            ],
            max_strain: 0.9,
            output_every: 1000,
            // About 10 minutes of the 2,000-tube run on 2 cores: a killed run loses little.
            checkpoint_every: 50_000,
            stress_levels: vec![0.14e6, 0.42e6, 2.8e6, 6.8e6],
            vtk_every: 0,
        }
    }
}

/// An oedometer run (`shellcrush oedometer`). Defaults are the paper's final parameters (Table 2).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct OedometerConfig {
    /// Links: k_I = k_II = 5.5e6 N/m, f_I* Weibull (m = 7.2, x0 = 190 N, one draw per tube),
    /// f_II* = f_I*/0.34, q = 2.
    pub links: LinkConfig,
    /// Contacts: kn = kt = 5.5e6 N/m, mu_shell = 0.30, mu_wall = 0.15, normal damping 95 % of critical.
    pub contact: ContactsConfig,
    /// Engine: gravity -9.81 m/s^2 along z, Cundall damping 0.3 (the paper's section 2).
    pub engine: EngineConfig,
    /// The test.
    pub oedometer: OedometerParams,
}

impl Default for OedometerConfig {
    fn default() -> Self {
        Self {
            links: LinkConfig {
                strength_normal: 190.0,
                weibull_modulus: Some(7.2),
                strength_ratio: Some(0.34),
                strength_scatter: Some(StrengthScatter::Cluster),
                seed: Some(1),
                ..LinkConfig::default()
            },
            contact: ContactsConfig::packing(0.30, 0.15),
            engine: EngineConfig {
                gravity: [0.0, 0.0, -9.81],
                cundall_damping: PACKING_CUNDALL_DAMPING,
                ..EngineConfig::default()
            },
            oedometer: OedometerParams::default(),
        }
    }
}

impl OedometerConfig {
    /// The model part of the config for `sample`'s tube (everything but `[oedometer]`).
    pub fn model<'a>(&'a self, sample: &'a Sample) -> Model<'a> {
        Model::new(&sample.tube, &self.links, &self.contact, &self.engine)
    }

    /// Checks every value before any work: the laws and strengths (for the sample's tube, or without a
    /// sample for the deposit's default one) and the programme; with the sample's e0, also that every
    /// strain is one the sample allows.
    pub fn validate(&self, e0: Option<f64>) -> Result<(), String> {
        if e0.is_none() {
            let tube = crate::protocols::deposit::oedometer_shell();
            Model::new(&tube, &self.links, &self.contact, &self.engine).validate()?;
        }
        let o = &self.oedometer;
        plate_velocity("oedometer.plate_velocity", o.plate_velocity)?;
        positive_in_range(
            "oedometer.inertial_target",
            o.inertial_target,
            ranges::INERTIAL_NUMBER,
            "",
        )?;
        plate_velocity("oedometer.min_plate_velocity", o.min_plate_velocity)?;
        plate_velocity("oedometer.max_plate_velocity", o.max_plate_velocity)?;
        if o.min_plate_velocity > o.max_plate_velocity {
            return Err("oedometer.min_plate_velocity must not exceed max_plate_velocity".into());
        }
        positive("oedometer.servo_gain", o.servo_gain, "(m/s)/Pa")?;
        positive("oedometer.servo_filter_time", o.servo_filter_time, "s")?;
        if o.output_every == 0 {
            return Err("oedometer.output_every must be >= 1".into());
        }
        if o.phases.is_empty() {
            return Err("oedometer.phases is empty: give at least one phase".into());
        }
        let first_test_phase = usize::from(matches!(o.phases[0], Phase::Seat { .. }));
        if let Some(Phase::Unload { .. }) = o.phases.get(first_test_phase) {
            return Err(format!(
                "oedometer.phases[{first_test_phase}] is an unload: nothing is loaded yet; start with a load"
            ));
        }
        let limit = e0.map_or(f64::INFINITY, |e0| (1.0 + e0).ln());
        let within = |name: String, s: f64| -> Result<(), String> {
            if !(s.is_finite() && s > 0.0) {
                return Err(format!("{name} = {s} must be a positive strain"));
            }
            if s >= limit {
                return Err(format!(
                    "{name} = {s} is beyond what the sample allows: strain ln(1 + e0) = {limit:.3} leaves no void (e0 = {:.3})",
                    e0.unwrap_or(f64::NAN)
                ));
            }
            Ok(())
        };
        within("oedometer.max_strain".into(), o.max_strain)?;
        for &s in &o.stress_levels {
            positive_in_range("oedometer.stress_levels", s, ranges::STRESS, "Pa")?;
        }
        // Each level writes files named by its stress: a repeated level would overwrite the first's.
        if let Some(w) = o.stress_levels.windows(2).find(|w| !(w[1] > w[0])) {
            return Err(format!(
                "oedometer.stress_levels: {} Pa after {} Pa: give the levels once each, in increasing order",
                crate::math::shown(w[1]),
                crate::math::shown(w[0])
            ));
        }
        for (k, p) in o.phases.iter().enumerate() {
            p.validate(k, o, &within)?;
        }
        Ok(())
    }
}

impl Phase {
    /// Checks phase `k` of `o`'s programme; `within` checks a strain against the sample's limit.
    fn validate(
        &self,
        k: usize,
        o: &OedometerParams,
        within: &dyn Fn(String, f64) -> Result<(), String>,
    ) -> Result<(), String> {
        let name = |key: &str| format!("oedometer.phases[{k}].{key}");
        match self {
            Phase::Load {
                until_strain,
                until_stress,
            } => {
                if until_strain.is_none() && until_stress.is_none() {
                    return Err(format!(
                        "oedometer.phases[{k}]: a load needs until_strain or until_stress"
                    ));
                }
                if let Some(s) = until_strain {
                    within(name("until_strain"), *s)?;
                }
                if let Some(s) = until_stress {
                    positive_in_range(&name("until_stress"), *s, ranges::STRESS, "Pa")?;
                }
            }
            Phase::Unload {
                until_stress,
                until_stress_fraction,
                until_strain,
            } => {
                let given = [
                    until_stress.is_some(),
                    until_stress_fraction.is_some(),
                    until_strain.is_some(),
                ];
                if given.iter().filter(|&&g| g).count() != 1 {
                    return Err(format!(
                        "oedometer.phases[{k}]: an unload needs exactly one of until_stress, until_stress_fraction, until_strain"
                    ));
                }
                if let Some(s) = until_stress {
                    in_range(&name("until_stress"), *s, ranges::STRESS, "Pa")?;
                }
                if let Some(f) = until_stress_fraction
                    && !(0.0..1.0).contains(f)
                {
                    return Err(format!(
                        "{} = {} must be in [0, 1)",
                        name("until_stress_fraction"),
                        crate::config::shown(*f)
                    ));
                }
                if let Some(s) = until_strain {
                    non_negative(&name("until_strain"), *s, "-")?;
                }
            }
            Phase::Hold { stress, duration } => {
                positive_in_range(&name("stress"), *stress, ranges::STRESS, "Pa")?;
                positive(&name("duration"), *duration, "s")?;
            }
            Phase::Seat { stress, approach } => {
                if k > 0 {
                    return Err(format!(
                        "oedometer.phases[{k}] is a seat: only the first phase can seat the plate; move it first or drop it"
                    ));
                }
                positive_in_range(&name("stress"), *stress, ranges::STRESS, "Pa")?;
                if let Some(a) = approach {
                    positive(&name("approach.velocity"), a.velocity, "m/s")?;
                    positive_in_range(
                        &name("approach.until_stress"),
                        a.until_stress,
                        ranges::STRESS,
                        "Pa",
                    )?;
                    if a.velocity > o.max_plate_velocity {
                        return Err(format!(
                            "{} = {} m/s is above oedometer.max_plate_velocity = {} m/s, the bound of every plate speed; lower it or raise max_plate_velocity",
                            name("approach.velocity"),
                            crate::config::shown(a.velocity),
                            o.max_plate_velocity
                        ));
                    }
                    if a.velocity < o.plate_velocity {
                        return Err(format!(
                            "{} = {} m/s is slower than oedometer.plate_velocity = {} m/s: an approach is the faster part of the seat; raise it or drop the approach",
                            name("approach.velocity"),
                            crate::config::shown(a.velocity),
                            o.plate_velocity
                        ));
                    }
                    if a.until_stress >= *stress {
                        return Err(format!(
                            "{} = {:e} Pa is not below the seat's stress {stress:e} Pa: the approach must end before the seat does",
                            name("approach.until_stress"),
                            a.until_stress
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}
