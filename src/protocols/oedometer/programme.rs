//! The loading programme as a state machine: from what the plate observes at the start of a step
//! (height, top stress, time), the phase either goes on with a plate velocity or ends. A pure function
//! of the observation and the control state, so that each rule is tested alone.

use super::config::{OedometerParams, Phase};
use serde::{Deserialize, Serialize};

/// The control state of the programme (carried by checkpoints, flattened into their `progress`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Control {
    /// Index of the current phase (the number of phases once the programme is over).
    pub phase: usize,
    /// Top stress when the current phase began, Pa.
    pub phase_start_stress: f64,
    /// Time when the current phase began, s.
    pub phase_start_time: f64,
    /// Plate speed of load and unload phases, m/s.
    pub speed: f64,
    /// Top stress smoothed over the output rows, Pa (what `inertial` control reads).
    pub smoothed_stress: f64,
    /// Top stress low-pass filtered for the servo of `hold` phases and a seat's approach, Pa.
    pub servo_stress: f64,
    /// Whether the seat's approach has ended (absent from checkpoints written before approaches).
    #[serde(default)]
    pub approach_over: bool,
    /// The step whose stress `servo_stress` last took in: a run resumed from a checkpoint without the
    /// progress' `drive` (written by 5f0bc4a) decides that step again, and must not filter it twice.
    #[serde(default)]
    pub filtered_step: Option<u64>,
}

impl Control {
    /// The state at the start of a programme: first phase, plate speed within its bounds.
    pub fn start(params: &OedometerParams) -> Self {
        Control {
            phase: 0,
            phase_start_stress: 0.0,
            phase_start_time: 0.0,
            speed: params
                .plate_velocity
                .clamp(params.min_plate_velocity, params.max_plate_velocity),
            smoothed_stress: 0.0,
            servo_stress: 0.0,
            approach_over: false,
            filtered_step: None,
        }
    }
}

/// What the programme reads at the start of a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// Plate gap H, m.
    pub height: f64,
    /// Top stress, Pa (positive in compression).
    pub stress_top: f64,
    /// Simulated time, s.
    pub time: f64,
    /// Engine step.
    pub step: u64,
    /// Time step, s.
    pub dt: f64,
}

/// What the programme decides for a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Decision {
    /// Drive the top plate at this vertical velocity (m/s, negative down) for the step.
    Drive(f64),
    /// The current phase ended at this observation (the control state has moved to the next phase):
    /// ask again for the same step.
    Ended(Ended),
}

/// A phase that ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ended {
    /// A seat: the plate gap there is H0.
    Seat {
        /// The seated height, m.
        height: f64,
    },
    /// A load.
    Load,
    /// A hold.
    Hold,
    /// An unload.
    Unload,
}

/// Advances the programme by one observation. `h0` is the initial height (None while seating) and
/// `deposit_height` the height strains count from until then. The error is the one-line reason why the
/// phase cannot end (a target not reached by `max_strain`, the plate leaving the sample, a seat's
/// approach that ended past the seat's stress).
pub fn decide(
    control: &mut Control,
    params: &OedometerParams,
    h0: Option<f64>,
    deposit_height: f64,
    obs: &Observation,
) -> Result<Decision, String> {
    let strain = (h0.unwrap_or(deposit_height) / obs.height).ln();
    let stress_top = obs.stress_top;
    let phase = &params.phases[control.phase];
    let ended = match phase {
        Phase::Seat { stress, approach } => {
            // Never during the approach: H0 is where the plate bears the seat's stress at its own speed.
            let approached = approach.is_none() || control.approach_over;
            if approached && stress_top >= *stress {
                Some(Ended::Seat { height: obs.height })
            } else if strain >= params.max_strain {
                return Err(format!(
                    "oedometer.phases[0]: the seating stress {stress:e} Pa was not reached by oedometer.max_strain = {} from the deposit's height (top stress {stress_top:.3e} Pa)",
                    params.max_strain
                ));
            } else {
                None
            }
        }
        Phase::Load {
            until_strain,
            until_stress,
        } => {
            if until_stress.is_some_and(|s| stress_top >= s)
                || until_strain.is_some_and(|s| strain >= s)
            {
                Some(Ended::Load)
            } else if strain >= params.max_strain {
                return Err(format!(
                    "oedometer.phases[{}].until_stress = {:e} Pa was not reached by oedometer.max_strain = {} (top stress {stress_top:.3e} Pa)",
                    control.phase,
                    until_stress.unwrap_or(f64::NAN),
                    params.max_strain
                ));
            } else {
                None
            }
        }
        Phase::Unload {
            until_stress,
            until_stress_fraction,
            until_strain,
        } => {
            let floor =
                until_stress.or(until_stress_fraction.map(|f| f * control.phase_start_stress));
            if floor.is_some_and(|s| stress_top <= s) || until_strain.is_some_and(|s| strain <= s) {
                Some(Ended::Unload)
            } else if strain <= 0.0 {
                return Err(format!(
                    "oedometer.phases[{}]: the plate left the sample before the unload target was reached",
                    control.phase
                ));
            } else {
                None
            }
        }
        Phase::Hold { duration, .. } => {
            (obs.time - control.phase_start_time >= *duration).then_some(Ended::Hold)
        }
    };
    if let Some(ended) = ended {
        control.phase += 1;
        // Set even after the last phase: a run extended by appended phases starts from here.
        control.phase_start_stress = stress_top;
        control.phase_start_time = obs.time;
        control.servo_stress = stress_top;
        return Ok(Decision::Ended(ended));
    }
    let vz = match phase {
        Phase::Seat {
            stress,
            approach: Some(approach),
        } if !control.approach_over => {
            // Filtered, so that one tube struck at the approach speed does not end it.
            filter_stress(control, params, obs);
            control.approach_over = control.servo_stress >= approach.until_stress;
            if !control.approach_over {
                -approach.velocity
            } else if stress_top >= *stress {
                // H0 would be where the fast plate overshot, not where the seat's stress is borne.
                return Err(format!(
                    "oedometer.phases[0].approach: the top stress was {stress_top:.3e} Pa, beyond the seat's {stress:e} Pa, when the approach ended; lower approach.velocity or approach.until_stress"
                ));
            } else {
                -control.speed
            }
        }
        Phase::Seat { .. } | Phase::Load { .. } => -control.speed,
        Phase::Unload { .. } => control.speed,
        Phase::Hold { stress, .. } => {
            // The plate force answers its own velocity at once through the contacts' viscous term;
            // reading it raw makes a stiff servo flip sign every step. A low-pass filter keeps the
            // loop stable.
            filter_stress(control, params, obs);
            (-params.servo_gain * (stress - control.servo_stress))
                .clamp(-params.max_plate_velocity, params.max_plate_velocity)
        }
    };
    Ok(Decision::Drive(vz))
}

/// One step of the low-pass filter of the top stress (time constant `servo_filter_time`), once per
/// engine step.
fn filter_stress(control: &mut Control, params: &OedometerParams, obs: &Observation) {
    if control.filtered_step == Some(obs.step) {
        return;
    }
    control.filtered_step = Some(obs.step);
    let a = (obs.dt / params.servo_filter_time).min(1.0);
    control.servo_stress += a * (obs.stress_top - control.servo_stress);
}

#[cfg(test)]
mod tests {
    use super::super::config::Approach;
    use super::*;

    fn params(phases: Vec<Phase>) -> OedometerParams {
        OedometerParams {
            phases,
            ..OedometerParams::default()
        }
    }

    fn at(height: f64, stress_top: f64, time: f64) -> Observation {
        Observation {
            height,
            stress_top,
            time,
            step: (time / 1e-6).round() as u64,
            dt: 1e-6,
        }
    }

    #[test]
    fn a_load_drives_down_until_its_strain_then_an_unload_up_to_its_fraction() {
        let p = params(vec![
            Phase::Load {
                until_strain: Some(0.1),
                until_stress: None,
            },
            Phase::Unload {
                until_stress: None,
                until_stress_fraction: Some(0.5),
                until_strain: None,
            },
        ]);
        let mut c = Control::start(&p);
        let h0 = Some(1.0);
        // Strain ln(1/0.95) = 0.051 < 0.1: down at the plate speed.
        assert_eq!(
            decide(&mut c, &p, h0, 1.0, &at(0.95, 1e5, 0.0)),
            Ok(Decision::Drive(-0.05))
        );
        // ln(1/0.9) = 0.105: the load ends, the unload starts from this stress.
        assert_eq!(
            decide(&mut c, &p, h0, 1.0, &at(0.9, 2e5, 0.1)),
            Ok(Decision::Ended(Ended::Load))
        );
        assert_eq!((c.phase, c.phase_start_stress), (1, 2e5));
        assert_eq!(
            decide(&mut c, &p, h0, 1.0, &at(0.9, 1.5e5, 0.1)),
            Ok(Decision::Drive(0.05))
        );
        // Half the reversal stress: the unload ends; the programme is over.
        assert_eq!(
            decide(&mut c, &p, h0, 1.0, &at(0.901, 1e5, 0.2)),
            Ok(Decision::Ended(Ended::Unload))
        );
        assert_eq!(c.phase, 2);
    }

    #[test]
    fn a_seat_ends_at_its_stress_and_reports_the_height() {
        let p = params(vec![
            Phase::Seat {
                stress: 1e4,
                approach: None,
            },
            Phase::Load {
                until_strain: Some(0.1),
                until_stress: None,
            },
        ]);
        let mut c = Control::start(&p);
        assert_eq!(
            decide(&mut c, &p, None, 0.15, &at(0.149, 9e3, 0.0)),
            Ok(Decision::Drive(-0.05))
        );
        assert_eq!(
            decide(&mut c, &p, None, 0.15, &at(0.148, 1.1e4, 0.0)),
            Ok(Decision::Ended(Ended::Seat { height: 0.148 }))
        );
        // Never reached before max_strain (0.9) from the deposit's height: a one-line error.
        let mut c = Control::start(&p);
        let e = decide(&mut c, &p, None, 0.15, &at(0.06, 10.0, 0.0)).unwrap_err();
        assert!(
            e.contains("oedometer.phases[0]") && e.contains("seating stress"),
            "{e}"
        );
    }

    #[test]
    fn a_seat_approaches_fast_until_its_filtered_stress_then_seats_at_the_plate_speed() {
        let p = params(vec![Phase::Seat {
            stress: 1e4,
            approach: Some(Approach {
                velocity: 0.5,
                until_stress: 1e3,
            }),
        }]);
        let mut c = Control::start(&p);
        let mut step = 0;
        let mut drive = |c: &mut Control, stress: f64| {
            step += 1;
            decide(c, &p, None, 0.15, &at(0.149, stress, step as f64 * 1e-6))
        };
        assert_eq!(drive(&mut c, 0.0), Ok(Decision::Drive(-0.5)));
        // Beyond the seat's stress during the approach (a stroke on one tube): not the end of the seat.
        assert_eq!(drive(&mut c, 2e4), Ok(Decision::Drive(-0.5)));
        c.servo_stress = 0.0;
        // dt / servo_filter_time = 1e-6 / 1e-4: one step at 5 kPa moves the filtered stress 50 Pa only.
        assert_eq!(drive(&mut c, 5e3), Ok(Decision::Drive(-0.5)));
        assert!((c.servo_stress - 50.0).abs() < 1e-9, "{}", c.servo_stress);
        // That step decided again, as a resumed run does with its first step: filtered once.
        let again = decide(&mut c, &p, None, 0.15, &at(0.149, 5e3, 3e-6));
        assert_eq!(again, Ok(Decision::Drive(-0.5)));
        assert!((c.servo_stress - 50.0).abs() < 1e-9, "{}", c.servo_stress);
        // Held at 5 kPa, the deficit 4,950 Pa shrinks by 1 % a step and is below 4,000 Pa at the
        // 22nd: from then on the plate speed, even where the stress falls back.
        let steps = (0..40)
            .take_while(|_| drive(&mut c, 5e3) == Ok(Decision::Drive(-0.5)))
            .count();
        assert_eq!(steps, 21, "filtered stress {}", c.servo_stress);
        assert!(c.approach_over && c.servo_stress >= 1e3);
        assert_eq!(drive(&mut c, 0.0), Ok(Decision::Drive(-0.05)));
        assert_eq!(
            drive(&mut c, 1.1e4),
            Ok(Decision::Ended(Ended::Seat { height: 0.149 }))
        );
        // An approach that ends with the plate already beyond the seat's stress: a one-line error.
        let mut c = Control::start(&p);
        c.servo_stress = 999.0;
        let e = decide(&mut c, &p, None, 0.15, &at(0.149, 2e4, 0.0)).unwrap_err();
        assert!(
            e.contains("phases[0].approach") && e.contains("beyond the seat"),
            "{e}"
        );
    }

    #[test]
    fn a_stress_target_beyond_max_strain_and_an_unload_past_the_top_fail() {
        let p = params(vec![Phase::Load {
            until_strain: None,
            until_stress: Some(1e6),
        }]);
        let mut c = Control::start(&p);
        let e = decide(&mut c, &p, Some(1.0), 1.0, &at(0.4, 1e5, 0.0)).unwrap_err();
        assert!(
            e.contains("until_stress") && e.contains("max_strain"),
            "{e}"
        );
        let p = params(vec![Phase::Unload {
            until_stress: Some(0.0),
            until_stress_fraction: None,
            until_strain: None,
        }]);
        let mut c = Control::start(&p);
        let e = decide(&mut c, &p, Some(1.0), 1.0, &at(1.01, 10.0, 0.0)).unwrap_err();
        assert!(e.contains("left the sample"), "{e}");
    }

    #[test]
    fn a_hold_servo_pushes_towards_its_stress_within_the_speed_bound_and_ends_on_time() {
        let p = params(vec![Phase::Hold {
            stress: 1e5,
            duration: 0.01,
        }]);
        let mut c = Control::start(&p);
        // Below the target: down. Filter a = dt / 1e-4 = 0.01: the filtered stress moves 1 % of the way.
        let Ok(Decision::Drive(v)) = decide(&mut c, &p, Some(1.0), 1.0, &at(0.9, 0.0, 0.0)) else {
            panic!()
        };
        assert_eq!(v, -p.servo_gain * 1e5);
        // Far above it: up, clamped at max_plate_velocity.
        c.servo_stress = 1e9;
        let Ok(Decision::Drive(v)) = decide(&mut c, &p, Some(1.0), 1.0, &at(0.9, 1e9, 0.005))
        else {
            panic!()
        };
        assert_eq!(v, p.max_plate_velocity);
        assert_eq!(
            decide(&mut c, &p, Some(1.0), 1.0, &at(0.9, 1e5, 0.0101)),
            Ok(Decision::Ended(Ended::Hold))
        );
    }
}
