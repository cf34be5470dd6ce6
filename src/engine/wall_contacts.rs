//! Sub-contacts between body vertices and walls.

use super::kinematics::Kinematics;
use crate::math::DVec3;
use crate::model::contact_law::ContactLaw;
use crate::model::walls::Wall;

/// One vertex sphere of a body near one wall.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WallContact {
    /// Wall index.
    pub wall: u32,
    /// Body index.
    pub body: u32,
    /// Vertex of the body.
    pub vertex: u16,
    /// Viscous coefficient c = 2 zeta sqrt(kn m_body), N s/m (the wall is rigid, of infinite mass).
    pub viscosity: f64,
    /// Tangential force on the body carried between steps, N.
    pub tangential: DVec3,
    /// Overlap of the last evaluation, m.
    pub overlap: f64,
    /// Force on the body of the last evaluation, N (the wall receives the opposite).
    pub force: DVec3,
    /// Contact point, m.
    pub point: DVec3,
}

/// Sort key carrying the tangential history across rebuilds.
pub type WallContactKey = (u32, u32, u16);

impl WallContact {
    /// A wall contact without history.
    pub fn new(wall: u32, body: u32, vertex: u16, viscosity: f64) -> Self {
        Self {
            wall,
            body,
            vertex,
            viscosity,
            tangential: DVec3::ZERO,
            overlap: 0.0,
            force: DVec3::ZERO,
            point: DVec3::ZERO,
        }
    }

    /// Identity of the contact.
    pub fn key(&self) -> WallContactKey {
        (self.wall, self.body, self.vertex)
    }

    /// Evaluates the contact law against `wall` for this step.
    #[inline]
    pub fn update(&mut self, k: &Kinematics, wall: &Wall, law: &ContactLaw, dt: f64) {
        let r = k.shape_of(self.body).radius;
        let p = k.vertex(self.body, self.vertex);
        let (gap, n) = wall.distance_and_normal(p);
        self.overlap = r - gap;
        if self.overlap <= 0.0 {
            self.force = DVec3::ZERO;
            self.tangential = DVec3::ZERO;
            return;
        }
        self.point = p - n * (r - 0.5 * self.overlap);
        let vrel = k.point_velocity(self.body, self.point) - wall.velocity;
        let vn = vrel.dot(n);
        let fn_ = law.normal_force(self.overlap, -vn, self.viscosity);
        self.tangential = law.tangential_force(self.tangential, n, vrel - n * vn, dt, fn_);
        self.force = n * fn_ + self.tangential;
    }
}
