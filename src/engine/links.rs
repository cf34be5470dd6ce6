//! Cohesive links between vertex spheres of glued sectors, grouped into breakable interfaces.

use super::kinematics::Kinematics;
use crate::math::DVec3;
use crate::model::link_law::{LinkLaw, LinkStrength};

/// A glued face pair between two sectors of one cluster: its links break together, irreversibly.
#[derive(Clone, Debug)]
pub struct Interface {
    /// First body.
    pub a: u32,
    /// Second body.
    pub b: u32,
    /// Simulated time at which the interface broke, s (None while it holds).
    pub broken_at: Option<f64>,
}

impl Interface {
    /// Whether the interface still holds.
    pub fn holds(&self) -> bool {
        self.broken_at.is_none()
    }
}

/// One link between vertex `va` of body `a` and vertex `vb` of body `b`.
///
/// The layout is fixed so that the fields the per-body reduction reads (`force` and `point`, with the
/// other results of the last evaluation) fill the first 64-byte cache line and the inputs of the link
/// law the second: the reduction then streams one line per link instead of two or three.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct Link {
    /// Total force on b of the last evaluation, N.
    pub force: DVec3,
    /// Point of application (between the two sphere surfaces), m.
    pub point: DVec3,
    /// Normal force f_I of the last evaluation, N (negative in tension).
    pub normal_force: f64,
    /// Yield function of the last evaluation (>= 0: the interface breaks at the end of the step).
    pub yield_value: f64,
    /// First body.
    pub a: u32,
    /// Second body.
    pub b: u32,
    /// Vertex of a.
    pub va: u16,
    /// Vertex of b.
    pub vb: u16,
    /// Interface the link belongs to.
    pub interface: u32,
    /// Reference (initial touching) distance between the two vertex-sphere centres, m.
    pub rest_length: f64,
    /// Thresholds f_I*, f_II*.
    pub strength: LinkStrength,
    /// Tangential force f_II on b, carried between steps, N.
    pub tangential: DVec3,
}

// The split of the two cache lines described on [`Link`].
const _: () = assert!(
    std::mem::offset_of!(Link, a) == 64 && std::mem::size_of::<Link>() == 128,
    "Link: the results of an evaluation must fill its first cache line"
);

impl Link {
    /// A link at rest.
    pub fn new(
        a: u32,
        b: u32,
        va: u16,
        vb: u16,
        interface: u32,
        rest_length: f64,
        strength: LinkStrength,
    ) -> Self {
        Self {
            a,
            b,
            va,
            vb,
            interface,
            rest_length,
            strength,
            tangential: DVec3::ZERO,
            normal_force: 0.0,
            force: DVec3::ZERO,
            point: DVec3::ZERO,
            yield_value: -1.0,
        }
    }

    /// Evaluates the link law for this step: f_I along the current branch between the sphere centres,
    /// f_II from the tangential relative motion at the touching point, and the yield function.
    #[inline]
    pub fn update(&mut self, k: &Kinematics, law: &LinkLaw, dt: f64) {
        let pa = k.vertex(self.a, self.va);
        let pb = k.vertex(self.b, self.vb);
        let branch = pb - pa;
        let dist = branch.length();
        let n = branch / dist;
        let ra = k.shape_of(self.a).radius;
        let rb = k.shape_of(self.b).radius;
        self.point = pa + n * (ra + 0.5 * (dist - ra - rb));
        let vrel = k.point_velocity(self.b, self.point) - k.point_velocity(self.a, self.point);
        let vt = vrel - n * vrel.dot(n);
        self.normal_force = law.normal_force(dist - self.rest_length);
        self.tangential = law.tangential_force(self.tangential, n, vt, dt);
        self.force = n * self.normal_force + self.tangential;
        self.yield_value =
            law.yield_value(self.normal_force, self.tangential.length(), self.strength);
    }
}
