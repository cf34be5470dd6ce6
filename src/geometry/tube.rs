//! The tube (shell) as a cluster of N_circ x N_axial sectors, and the sector core geometry.

use super::{MassProperties, ShapeError, SpheroPolyhedron};
use crate::math::{DMat3, DQuat, DVec3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The shortest tube dimension (diameter, length, wall) taken, m: below it a value is almost surely
/// given in other units.
pub const MIN_LENGTH: f64 = 1e-5;
/// The longest tube dimension taken, m: above it a value is almost surely given in millimetres.
pub const MAX_LENGTH: f64 = 1.0;
/// The lightest tube material taken, kg/m^3 (foams and aerogels are lighter than 10).
pub const MIN_DENSITY: f64 = 1.0;
/// The densest tube material taken, kg/m^3 (osmium is 22,600).
pub const MAX_DENSITY: f64 = 1e5;

/// Dimensions and partition of one tube. All lengths in metres, density in kg/m^3.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct TubeGeometry {
    /// Outer diameter D (m).
    pub outer_diameter: f64,
    /// Length H along the axis (m).
    pub length: f64,
    /// Wall thickness t (m).
    pub wall_thickness: f64,
    /// Number of sectors around the circumference, N_circ.
    pub n_circ: usize,
    /// Number of sectors along the axis, N_axial.
    pub n_axial: usize,
    /// Sphere (dilation) radius r of every sector (m). Must be below t/2.
    pub sphere_radius: f64,
    /// Density of the shell material (kg/m^3).
    pub density: f64,
}

impl Default for TubeGeometry {
    /// The paper's URC reference shell: D = H = 20 mm, t = 2.4 mm, 12 x 1 sectors, r = 0.5 mm, 2000 kg/m^3.
    fn default() -> Self {
        Self {
            outer_diameter: 0.020,
            length: 0.020,
            wall_thickness: 0.0024,
            n_circ: 12,
            n_axial: 1,
            sphere_radius: 0.0005,
            density: 2000.0,
        }
    }
}

/// Where one sector of a tube sits, in the tube's frame (axis z, centre at the origin).
#[derive(Clone, Copy, Debug)]
pub struct SectorPlacement {
    /// Index around the circumference, 0..n_circ.
    pub circ: usize,
    /// Index along the axis, 0..n_axial.
    pub axial: usize,
    /// Centre of mass of the sector.
    pub position: DVec3,
    /// Rotation from the sector's body (principal) frame to the tube frame.
    pub orientation: DQuat,
}

/// A sector in its body frame (origin at the centre of mass, axes principal) with its mass properties.
#[derive(Clone, Debug)]
pub struct SectorBody {
    /// Shape in the body frame.
    pub shape: SpheroPolyhedron,
    /// Mass properties (centre of mass is the origin of `shape`'s frame).
    pub mass: MassProperties,
    /// Rotation from the body frame to the frame of the reference sector (centred on angle 0, local x radial).
    pub body_to_reference: DQuat,
    /// Centre of mass in the reference sector's frame.
    pub com_in_reference: DVec3,
}

/// Requires a shell's dimension `v` (key `name`) within [[`MIN_LENGTH`], [`MAX_LENGTH`]] m: a value
/// outside is almost surely given in millimetres.
pub fn shell_length(name: &str, v: f64) -> Result<(), String> {
    if (MIN_LENGTH..=MAX_LENGTH).contains(&v) {
        return Ok(());
    }
    Err(format!(
        "{name} = {} m is outside [{MIN_LENGTH:e}, {MAX_LENGTH}] m: lengths are in metres (17 mm is 0.017)",
        crate::math::shown(v)
    ))
}

impl TubeGeometry {
    /// Inner radius R_in = D/2 - t.
    pub fn inner_radius(&self) -> f64 {
        self.outer_diameter / 2.0 - self.wall_thickness
    }

    /// Outer radius R_out = D/2.
    pub fn outer_radius(&self) -> f64 {
        self.outer_diameter / 2.0
    }

    /// Angular width of one sector, 2 pi / N_circ.
    pub fn sector_angle(&self) -> f64 {
        2.0 * PI / self.n_circ as f64
    }

    /// Length of one sector along the axis, H / N_axial.
    pub fn sector_length(&self) -> f64 {
        self.length / self.n_axial as f64
    }

    /// Checks the dimensions (lengths within [[`MIN_LENGTH`], [`MAX_LENGTH`]], the density within
    /// [[`MIN_DENSITY`], [`MAX_DENSITY`]], the sectors of one tube within memory); the error names the
    /// offending field and the fix.
    pub fn validate(&self, prefix: &str) -> Result<(), String> {
        let f = |name: &str| format!("{prefix}{name}");
        for (name, v) in [
            ("outer_diameter", self.outer_diameter),
            ("length", self.length),
            ("wall_thickness", self.wall_thickness),
            ("sphere_radius", self.sphere_radius),
            ("density", self.density),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "{} = {} must be a positive number",
                    f(name),
                    crate::math::shown(v)
                ));
            }
        }
        for (name, v) in [
            ("outer_diameter", self.outer_diameter),
            ("length", self.length),
            ("wall_thickness", self.wall_thickness),
        ] {
            shell_length(&f(name), v)?;
        }
        if !(MIN_DENSITY..=MAX_DENSITY).contains(&self.density) {
            return Err(format!(
                "{} = {} kg/m^3 is outside [{MIN_DENSITY}, {MAX_DENSITY}] kg/m^3: densities are in kg/m^3 (the shells' 2000)",
                f("density"),
                self.density
            ));
        }
        if self.n_circ < 3 {
            return Err(format!(
                "{} = {} must be at least 3",
                f("n_circ"),
                self.n_circ
            ));
        }
        if self.n_axial < 1 {
            return Err(format!(
                "{} = {} must be at least 1",
                f("n_axial"),
                self.n_axial
            ));
        }
        if self.wall_thickness >= self.outer_diameter / 2.0 {
            return Err(format!(
                "{} = {} m must be below the outer radius {} m",
                f("wall_thickness"),
                self.wall_thickness,
                self.outer_radius()
            ));
        }
        if self.sphere_radius >= self.wall_thickness / 2.0 {
            return Err(format!(
                "{} = {} m must be below wall_thickness/2 = {} m (the core would have no thickness)",
                f("sphere_radius"),
                self.sphere_radius,
                self.wall_thickness / 2.0
            ));
        }
        if 2.0 * self.sphere_radius >= self.sector_length() {
            return Err(format!(
                "{} = {} m must be below half the sector length, H/(2 N_axial) = {} m",
                f("sphere_radius"),
                self.sphere_radius,
                self.sector_length() / 2.0
            ));
        }
        let sectors = (self.n_circ as u64).saturating_mul(self.n_axial as u64);
        crate::memory::fits(
            &format!("{} x {}", f("n_circ"), f("n_axial")),
            sectors,
            crate::memory::BYTES_PER_SECTOR,
            "sectors of one tube",
        )?;
        // The inner vertices sit at distance r from both radial planes: the sector must be wide enough.
        let rho_in = self.inner_radius() + self.sphere_radius;
        if self.sphere_radius / rho_in >= (self.sector_angle() / 2.0).sin() {
            return Err(format!(
                "{} = {} m is too large for {} sectors: the inner vertices would cross the sector's mid-plane",
                f("sphere_radius"),
                self.sphere_radius,
                self.n_circ
            ));
        }
        Ok(())
    }

    /// Half-angle from the sector's mid-plane to a vertex at radius `rho`: the vertex lies at distance r
    /// from the radial plane bounding the sector, so adjacent sectors touch with zero gap.
    fn vertex_half_angle(&self, rho: f64) -> f64 {
        self.sector_angle() / 2.0 - (self.sphere_radius / rho).asin()
    }

    /// Core vertices of the reference sector: centred on angle 0 (local x radial) and on z = 0, numbered
    /// bottom loop (inner -y, outer -y, outer +y, inner +y) then the same loop on top.
    pub fn reference_core_vertices(&self) -> [DVec3; 8] {
        let r = self.sphere_radius;
        let (rho_in, rho_out) = (self.inner_radius() + r, self.outer_radius() - r);
        let (b_in, b_out) = (
            self.vertex_half_angle(rho_in),
            self.vertex_half_angle(rho_out),
        );
        let hz = self.sector_length() / 2.0 - r;
        let ring = |z: f64| {
            [
                DVec3::new(rho_in * b_in.cos(), -rho_in * b_in.sin(), z),
                DVec3::new(rho_out * b_out.cos(), -rho_out * b_out.sin(), z),
                DVec3::new(rho_out * b_out.cos(), rho_out * b_out.sin(), z),
                DVec3::new(rho_in * b_in.cos(), rho_in * b_in.sin(), z),
            ]
        };
        let (lo, hi) = (ring(-hz), ring(hz));
        [lo[0], lo[1], lo[2], lo[3], hi[0], hi[1], hi[2], hi[3]]
    }

    /// The reference sector as a sphero-polyhedron in its own frame.
    pub fn reference_sector(&self) -> Result<SpheroPolyhedron, ShapeError> {
        SpheroPolyhedron::hexahedron(self.reference_core_vertices(), self.sphere_radius)
    }

    /// The sector in its body frame, with its mass properties.
    pub fn sector_body(&self) -> Result<SectorBody, ShapeError> {
        let reference = self.reference_sector()?;
        let mass = MassProperties::of(&reference, self.density);
        let axes = mass.principal_axes;
        // Body coordinates b map to reference coordinates com + axes * b.
        let shape = reference.transformed(mass.center_of_mass, axes.transpose());
        let body_mass = MassProperties {
            center_of_mass: DVec3::ZERO,
            inertia: DMat3::from_diagonal(mass.principal_inertia),
            principal_axes: DMat3::IDENTITY,
            ..mass
        };
        Ok(SectorBody {
            shape,
            mass: body_mass,
            body_to_reference: DQuat::from_mat3(&axes),
            com_in_reference: mass.center_of_mass,
        })
    }

    /// Angle of the mid-plane of sector `circ` when the first interface sits at `first_interface_angle`.
    pub fn sector_mid_angle(&self, circ: usize, first_interface_angle: f64) -> f64 {
        first_interface_angle + (circ as f64 + 0.5) * self.sector_angle()
    }

    /// Placements of all sectors in the tube frame; the interfaces sit at `first_interface_angle + k 2pi/N`.
    /// Sectors are listed axial-major: index = axial * n_circ + circ.
    pub fn placements(
        &self,
        body: &SectorBody,
        first_interface_angle: f64,
    ) -> Vec<SectorPlacement> {
        let mut out = Vec::with_capacity(self.n_circ * self.n_axial);
        for axial in 0..self.n_axial {
            let z = -self.length / 2.0 + (axial as f64 + 0.5) * self.sector_length();
            for circ in 0..self.n_circ {
                let rot =
                    DQuat::from_rotation_z(self.sector_mid_angle(circ, first_interface_angle));
                out.push(SectorPlacement {
                    circ,
                    axial,
                    position: rot * body.com_in_reference + DVec3::new(0.0, 0.0, z),
                    orientation: (rot * body.body_to_reference).normalize(),
                });
            }
        }
        out
    }

    /// Volume enclosed by the tube, pi R_in^2 H (m^3).
    pub fn enclosed_void_volume(&self) -> f64 {
        PI * self.inner_radius().powi(2) * self.length
    }

    /// Void enclosed by the model shell (m^3): its cross-section inside the sectors' rounded inner faces
    /// (each core's inner edge set back by r, and the spheres of radius r around the inner vertices,
    /// where neighbours touch), times the length H. This is the void an intact model tube takes out of
    /// the packing's void, on the same basis as the sector volumes of V_s: for the 17 mm shell it is
    /// 0.8 % below pi R_in^2 H.
    pub fn model_enclosed_void_volume(&self) -> f64 {
        let r = self.sphere_radius;
        let half_angle = self.sector_angle() / 2.0;
        let rho_in = self.inner_radius() + r;
        let b_in = self.vertex_half_angle(rho_in);
        // The reference sector's inner vertex on the +y side, and its inner edge at x = x_v.
        let (x_v, y_v) = (rho_in * b_in.cos(), rho_in * b_in.sin());
        // Distance from the axis to the hole's boundary along the ray at angle phi from the sector's
        // mid-plane (0 <= phi <= half_angle): the nearer of the set-back edge and the vertex sphere.
        let boundary = |phi: f64| -> f64 {
            let (s, c) = phi.sin_cos();
            // Every point of the sphere lies at x >= x_v - r: where the ray meets the set-back edge,
            // that is the boundary; past the edge's end it meets the sphere (tangent at phi =
            // half_angle, where rounding may leave the discriminant a hair below zero).
            let t_edge = (x_v - r) / c;
            if t_edge * s <= y_v {
                return t_edge;
            }
            let along = c * x_v + s * y_v;
            along - (along * along - rho_in * rho_in + r * r).max(0.0).sqrt()
        };
        // Area in polar coordinates, integral of rho^2/2 over the half sector (composite Simpson).
        let n = 20_000;
        let h = half_angle / n as f64;
        let f = |k: usize| 0.5 * boundary(k as f64 * h).powi(2);
        let inner: f64 = (1..n)
            .map(|k| if k % 2 == 1 { 4.0 * f(k) } else { 2.0 * f(k) })
            .sum();
        let half_sector = h / 3.0 * (f(0) + inner + f(n));
        2.0 * self.n_circ as f64 * half_sector * self.length
    }

    /// Cluster-scale void ratio E0 of the model shell: [`Self::model_enclosed_void_volume`] over the
    /// sum of its sector volumes, the basis of the simulated e and e*.
    pub fn model_cluster_void_ratio(&self) -> Result<f64, ShapeError> {
        Ok(self.model_enclosed_void_volume() / self.model_solid_volume()?)
    }

    /// Solid volume of the real (undivided) tube wall, pi (R_out^2 - R_in^2) H (m^3).
    pub fn nominal_solid_volume(&self) -> f64 {
        PI * (self.outer_radius().powi(2) - self.inner_radius().powi(2)) * self.length
    }

    /// Solid volume of the model shell: the sum of its sphero-polyhedral sectors (m^3). It is a few
    /// percent below the nominal volume because the sectors' rounded edges leave gaps between them.
    pub fn model_solid_volume(&self) -> Result<f64, ShapeError> {
        Ok(self.reference_sector()?.volume() * (self.n_circ * self.n_axial) as f64)
    }

    /// Cluster-scale void ratio E0 = V_v / V_s of the paper, from the nominal tube volumes:
    /// R_in^2 / (R_out^2 - R_in^2). This reproduces the paper's E0 = 1.062, 0.498 and 0.234 for the
    /// 17 mm shell with walls of 2.4, 3.6 and 4.8 mm.
    pub fn cluster_void_ratio(&self) -> f64 {
        self.enclosed_void_volume() / self.nominal_solid_volume()
    }
}
