//! Rigid walls: planes with imposed velocity or imposed force per axis.

use crate::math::DVec3;

/// What is imposed on one translational axis of a wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxisDrive {
    /// Imposed velocity, m/s (0 holds the wall fixed).
    Velocity(f64),
    /// Imposed external force, N; the wall moves under it and the contact forces with its `mass`.
    Force(f64),
}

/// Restricts a wall to a band: it acts only on vertices whose coordinate along `axis`, measured from
/// the wall's current position, lies in [min, max]. Used for the two halves of a shear box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallBand {
    /// Unit direction in the wall plane.
    pub axis: DVec3,
    /// Lower bound, m.
    pub min: f64,
    /// Upper bound, m.
    pub max: f64,
}

/// A rigid plane. The half-space `(p - position) . normal >= 0` is the free side.
#[derive(Clone, Debug)]
pub struct Wall {
    /// Name used in outputs.
    pub name: String,
    /// Unit normal pointing into the domain.
    pub normal: DVec3,
    /// A point of the plane (its motion is the wall's motion), m.
    pub position: DVec3,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Drive of the x, y and z axes.
    pub drive: [AxisDrive; 3],
    /// Mass used by force-driven axes, kg.
    pub mass: f64,
    /// Optional band limiting where the wall acts.
    pub band: Option<WallBand>,
    /// Sum of the contact forces the wall received in the last step, N.
    pub force: DVec3,
}

impl Wall {
    /// A fixed infinite plane.
    pub fn fixed(name: &str, position: DVec3, normal: DVec3) -> Self {
        Self {
            name: name.to_string(),
            normal: normal.normalize(),
            position,
            velocity: DVec3::ZERO,
            drive: [AxisDrive::Velocity(0.0); 3],
            mass: 1.0,
            band: None,
            force: DVec3::ZERO,
        }
    }

    /// Imposes a constant velocity on all three axes.
    pub fn with_velocity(mut self, v: DVec3) -> Self {
        self.drive = [AxisDrive::Velocity(v.x), AxisDrive::Velocity(v.y), AxisDrive::Velocity(v.z)];
        self.velocity = v;
        self
    }

    /// Restricts the wall to a band.
    pub fn with_band(mut self, band: WallBand) -> Self {
        self.band = Some(band);
        self
    }

    /// Signed distance of `p` from the plane, m (positive on the free side).
    #[inline]
    pub fn signed_distance(&self, p: DVec3) -> f64 {
        (p - self.position).dot(self.normal)
    }

    /// Whether `p` lies in the wall's band, widened by `margin` on both sides.
    #[inline]
    pub fn in_band(&self, p: DVec3, margin: f64) -> bool {
        match self.band {
            None => true,
            Some(b) => {
                let s = (p - self.position).dot(b.axis);
                s >= b.min - margin && s <= b.max + margin
            }
        }
    }

    /// The compressive force the wall receives along its normal, N: -force . normal, positive when the
    /// bodies push on it.
    pub fn normal_load(&self) -> f64 {
        -self.force.dot(self.normal)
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
                AxisDrive::Force(f) => self.velocity[k] += 0.5 * dt * (self.force[k] + f) / self.mass,
            }
        }
    }
}
