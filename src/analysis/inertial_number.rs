//! The inertial number of an oedometric compression: how fast the sample is strained against the time its
//! grains take to rearrange under the stress. Below ~1e-3 a packing is taken as quasi-static.

use serde::{Deserialize, Serialize};

/// Which inertial number is meant (`oedometer.inertial_number`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InertialNumber {
    /// The paper's (section 4): I = strain rate x sqrt(m / sigma), m the mass of one tube, evaluated in SI
    /// units (1/s, kg, Pa) as the paper does. It is not dimensionless: it equals the dimensionless number
    /// times sqrt(m / (rho d^2)), a length^(1/2) in metres (0.080 for the paper's 17 mm shell). The paper's
    /// 0.05 m/s runs keep it below 1e-3 above a stress of about 0.5 kPa; the dimensionless number of the
    /// same runs is about 12 times larger.
    Paper,
    /// I = strain rate x d x sqrt(rho / sigma) (GDR MiDi, 2004), d the tube's outer diameter and rho its
    /// solid density.
    Dimensionless,
}

/// The tube quantities an inertial number is made of, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TubeScale {
    /// Mass of one tube, kg.
    pub mass: f64,
    /// Outer diameter, m.
    pub diameter: f64,
    /// Solid density, kg/m^3.
    pub density: f64,
}

impl InertialNumber {
    /// The inertial number at `strain_rate` (1/s, its magnitude is used) under `stress` (Pa); infinite at
    /// zero stress.
    pub fn value(self, strain_rate: f64, stress: f64, tube: &TubeScale) -> f64 {
        match self {
            InertialNumber::Paper => strain_rate.abs() * (tube.mass / stress).sqrt(),
            InertialNumber::Dimensionless => {
                strain_rate.abs() * tube.diameter * (tube.density / stress).sqrt()
            }
        }
    }

    /// The plate speed (m/s) that strains a sample of height `height` (m) at the rate giving the
    /// inertial number `target` under `stress` (Pa).
    pub fn plate_speed(self, target: f64, stress: f64, height: f64, tube: &TubeScale) -> f64 {
        match self {
            InertialNumber::Paper => target * height * (stress / tube.mass).sqrt(),
            InertialNumber::Dimensionless => {
                target * height * (stress / tube.density).sqrt() / tube.diameter
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TUBE: TubeScale = TubeScale {
        mass: 4.0e-3,
        diameter: 0.02,
        density: 2500.0,
    };

    #[test]
    fn paper_number_is_strain_rate_times_root_of_mass_over_stress() {
        // 0.5 /s x sqrt(4e-3 kg / 1e4 Pa) = 0.5 x 6.3246e-4.
        let i = InertialNumber::Paper.value(-0.5, 1e4, &TUBE);
        assert!((i - 3.16228e-4).abs() < 1e-9, "{i}");
    }

    #[test]
    fn dimensionless_number_is_strain_rate_times_diameter_times_root_of_density_over_stress() {
        // 0.5 /s x 0.02 m x sqrt(2500 / 1e4) = 0.5 x 0.02 x 0.5 = 5e-3.
        let i = InertialNumber::Dimensionless.value(0.5, 1e4, &TUBE);
        assert!((i - 5e-3).abs() < 1e-15, "{i}");
    }

    #[test]
    fn the_plate_speed_for_a_target_gives_that_target_back() {
        for kind in [InertialNumber::Paper, InertialNumber::Dimensionless] {
            for stress in [1e2, 3.7e5, 6.8e6] {
                let speed = kind.plate_speed(1e-3, stress, 0.07, &TUBE);
                let back = kind.value(-speed / 0.07, stress, &TUBE);
                assert!((back - 1e-3).abs() < 1e-15, "{kind:?} {stress}: {back}");
            }
        }
    }

    #[test]
    fn the_dimensionless_plate_speed_by_hand() {
        // 1e-3 x 0.07 m x sqrt(1e4 Pa / 2500 kg/m^3) / 0.02 m = 1e-3 x 0.07 x 2 / 0.02 = 7e-3 m/s.
        let v = InertialNumber::Dimensionless.plate_speed(1e-3, 1e4, 0.07, &TUBE);
        assert!((v - 7e-3).abs() < 1e-15, "{v}");
    }

    #[test]
    fn the_two_numbers_differ_by_root_of_mass_over_density_diameter_squared() {
        let ratio = InertialNumber::Paper.value(1.0, 5e4, &TUBE)
            / InertialNumber::Dimensionless.value(1.0, 5e4, &TUBE);
        let expected = (TUBE.mass / (TUBE.density * TUBE.diameter * TUBE.diameter)).sqrt();
        assert!((ratio - expected).abs() < 1e-12, "{ratio} vs {expected}");
    }
}
