//! Rigid walls: planes and cylindrical cavities, with imposed velocity or imposed force per axis.

use crate::math::DVec3;

/// The widest cell a deposit or a sample takes, m (the paper's is 0.35 m): a wider one, or one
/// standing farther than that from the origin, is almost surely given in other units.
pub const MAX_CELL_DIAMETER: f64 = 10.0;

/// What is imposed on one translational axis of a wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxisDrive {
    /// Imposed velocity, m/s (0 holds the wall fixed).
    Velocity(f64),
    /// Imposed external force, N; the wall moves under it and the contact forces with its `mass`.
    Force(f64),
}

/// Geometry of a wall relative to its moving reference point `Wall::position`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallShape {
    /// A plane through the reference point; the free side is where `(p - position) . normal >= 0`.
    Plane {
        /// Unit normal pointing into the domain.
        normal: DVec3,
    },
    /// The inside of a cylinder whose axis passes through the reference point: a cell or a cage.
    CylinderInside {
        /// Unit axis direction.
        axis: DVec3,
        /// Inner radius, m.
        radius: f64,
    },
}

/// A rigid wall with a drive per axis and the force it receives.
#[derive(Clone, Debug)]
pub struct Wall {
    /// Label used in error messages and outputs.
    pub name: String,
    /// Plane or cylinder.
    pub shape: WallShape,
    /// Reference point (on the plane, or on the cylinder axis); its motion is the wall's motion, m.
    pub position: DVec3,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Drive of the x, y and z axes.
    pub drive: [AxisDrive; 3],
    /// Mass used by force-driven axes, kg.
    pub mass: f64,
    /// Sum of the contact forces the wall received in the last step, N.
    pub force: DVec3,
}

impl Wall {
    /// A fixed infinite plane through `position` with unit `normal` pointing into the domain.
    pub fn plane(name: &str, position: DVec3, normal: DVec3) -> Self {
        Self::fixed(
            name,
            position,
            WallShape::Plane {
                normal: normal.normalize(),
            },
        )
    }

    /// The floor and side of a cylindrical cell about the z axis: the plane "bottom" at height
    /// `bottom` facing up, then the inside of the cylinder "cell" of `radius`. The deposit's settling
    /// and the oedometer both use them, so that a settled sample sits in the cell it is compressed in.
    pub fn cell_floor_and_side(radius: f64, bottom: f64) -> [Self; 2] {
        [
            Self::plane("bottom", DVec3::Z * bottom, DVec3::Z),
            Self::cylinder_inside("cell", DVec3::ZERO, DVec3::Z, radius),
        ]
    }

    /// A fixed cylindrical cavity of `radius` around the axis through `position` along `axis`.
    pub fn cylinder_inside(name: &str, position: DVec3, axis: DVec3, radius: f64) -> Self {
        Self::fixed(
            name,
            position,
            WallShape::CylinderInside {
                axis: axis.normalize(),
                radius,
            },
        )
    }

    fn fixed(name: &str, position: DVec3, shape: WallShape) -> Self {
        Self {
            name: name.to_string(),
            shape,
            position,
            velocity: DVec3::ZERO,
            drive: [AxisDrive::Velocity(0.0); 3],
            mass: 1.0,
            force: DVec3::ZERO,
        }
    }

    /// Imposes a constant velocity on all three axes.
    pub fn with_velocity(mut self, v: DVec3) -> Self {
        self.drive = [
            AxisDrive::Velocity(v.x),
            AxisDrive::Velocity(v.y),
            AxisDrive::Velocity(v.z),
        ];
        self.velocity = v;
        self
    }

    /// Signed distance of `p` from the wall surface (positive on the free side), m, and the unit normal
    /// there, pointing into the domain.
    #[inline]
    pub fn distance_and_normal(&self, p: DVec3) -> (f64, DVec3) {
        let d = p - self.position;
        match self.shape {
            WallShape::Plane { normal } => (d.dot(normal), normal),
            WallShape::CylinderInside { axis, radius } => {
                let radial = d - axis * d.dot(axis);
                let rho = radial.length();
                let n = if rho > 0.0 {
                    -radial / rho
                } else {
                    DVec3::ZERO
                };
                (radius - rho, n)
            }
        }
    }

    /// Signed distance of `p` from the wall surface, m (positive on the free side).
    #[inline]
    pub fn signed_distance(&self, p: DVec3) -> f64 {
        self.distance_and_normal(p).0
    }

    /// For a plane, the compressive force it receives along its normal, N: -force . normal, positive when
    /// the bodies push on it. None for a cylinder (use `force`).
    pub fn normal_load(&self) -> Option<f64> {
        match self.shape {
            WallShape::Plane { normal } => Some(-self.force.dot(normal)),
            WallShape::CylinderInside { .. } => None,
        }
    }

    /// First half of a velocity-Verlet step: half kick of force-driven axes, imposed velocities, drift.
    pub(crate) fn kick_drift(&mut self, dt: f64) {
        self.half_kick(dt);
        self.position += self.velocity * dt;
    }

    /// Half kick: force-driven axes accelerate under contact plus imposed force; velocity axes are set.
    pub(crate) fn half_kick(&mut self, dt: f64) {
        for k in 0..3 {
            match self.drive[k] {
                AxisDrive::Velocity(v) => self.velocity[k] = v,
                AxisDrive::Force(f) => {
                    self.velocity[k] += 0.5 * dt * (self.force[k] + f) / self.mass
                }
            }
        }
    }
}
