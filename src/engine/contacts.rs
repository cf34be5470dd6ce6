//! Frictional sub-contacts between sphero-polyhedral bodies: detection of feature pairs and forces.
//!
//! A body pair in the neighbour list holds a persistent list of feature pairs (vertex-vertex,
//! vertex-edge, vertex-face, edge-edge) whose core features are within r_a + r_b + skin (distances between
//! the features themselves, clamped to them). Every step only these pairs are re-evaluated; a pair is
//! active when its closest points lie inside both features, as in Rockable.
//!
//! Known limitation, shared with Rockable: the sum over feature pairs counts a flat face-to-face contact
//! several times (a vertex near a face corner acts through vertex-face, vertex-edge and vertex-vertex
//! pairs at once). Two coincident faces, as left by a broken interface, are 2.75 to 3.5 times stiffer in
//! normal compression than four links, and which boundary pairs are active there depends on round-off.

use super::contact_law::ContactLaw;
use super::features::{
    line_line, point_polygon, point_segment, projects_inside, segment_segment_distance,
};
use super::kinematics::Kinematics;
use crate::math::DVec3;

/// Which features of the two bodies meet. The first feature (of body `a`) is always a vertex, except for
/// edge-edge.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum FeatureKind {
    /// Vertex of a, vertex of b.
    VertexVertex,
    /// Vertex of a, edge of b.
    VertexEdge,
    /// Vertex of a, face of b.
    VertexFace,
    /// Edge of a, edge of b.
    EdgeEdge,
}

/// One persistent feature pair between two bodies.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SubContact {
    /// Body owning the first feature.
    pub a: u32,
    /// Body owning the second feature.
    pub b: u32,
    /// Feature kinds.
    pub kind: FeatureKind,
    /// Feature index on a (vertex, or edge for edge-edge).
    pub fa: u16,
    /// Feature index on b.
    pub fb: u16,
    /// Viscous coefficient c = 2 zeta sqrt(kn m_eff), N s/m.
    pub viscosity: f64,
    /// Tangential force on b carried between steps (history), N.
    pub tangential: DVec3,
    /// Overlap of the last evaluation, m (<= 0: no contact).
    pub overlap: f64,
    /// Force on b of the last evaluation, N (a receives the opposite).
    pub force: DVec3,
    /// Contact point of the last evaluation, m.
    pub point: DVec3,
}

/// Sort key of a sub-contact; used to carry the tangential history across neighbour-list rebuilds.
pub type SubContactKey = (u32, u32, FeatureKind, u16, u16);

impl SubContact {
    /// Creates a sub-contact with no history.
    pub fn new(a: u32, b: u32, kind: FeatureKind, fa: u16, fb: u16, viscosity: f64) -> Self {
        Self {
            a,
            b,
            kind,
            fa,
            fb,
            viscosity,
            tangential: DVec3::ZERO,
            overlap: 0.0,
            force: DVec3::ZERO,
            point: DVec3::ZERO,
        }
    }

    /// Identity of the feature pair.
    pub fn key(&self) -> SubContactKey {
        (self.a, self.b, self.kind, self.fa, self.fb)
    }

    /// Closest core points of the two features: (distance, unit normal from a to b, point on a's core).
    /// None when the closest points leave the feature interiors (the pair is then inactive).
    #[inline]
    pub fn geometry(&self, k: &Kinematics) -> Option<(f64, DVec3, DVec3)> {
        let sb = k.shape_of(self.b);
        let (pa, pb) = match self.kind {
            FeatureKind::VertexVertex => (k.vertex(self.a, self.fa), k.vertex(self.b, self.fb)),
            FeatureKind::VertexEdge => {
                let p = k.vertex(self.a, self.fa);
                let [e0, e1] = sb.edges[self.fb as usize];
                let (t, q) =
                    point_segment(p, k.vertex(self.b, e0 as u16), k.vertex(self.b, e1 as u16));
                if t <= 0.0 || t >= 1.0 {
                    return None;
                }
                (p, q)
            }
            FeatureKind::VertexFace => {
                let p = k.vertex(self.a, self.fa);
                let face = &sb.faces[self.fb as usize];
                let n = k.orientation[self.b as usize] * face.normal;
                let start = k.vertex_start[self.b as usize] as usize;
                let verts = &k.world_vertices[start..start + sb.vertices.len()];
                let h = (p - verts[face.vertices[0]]).dot(n);
                if h <= 0.0 || !projects_inside(p, verts, &face.vertices, n) {
                    return None;
                }
                (p, p - n * h)
            }
            FeatureKind::EdgeEdge => {
                let sa = k.shape_of(self.a);
                let [a0, a1] = sa.edges[self.fa as usize];
                let [b0, b1] = sb.edges[self.fb as usize];
                let (a0, a1) = (k.vertex(self.a, a0 as u16), k.vertex(self.a, a1 as u16));
                let (b0, b1) = (k.vertex(self.b, b0 as u16), k.vertex(self.b, b1 as u16));
                let (s, t) = line_line(a0, a1, b0, b1)?;
                if s <= 0.0 || s >= 1.0 || t <= 0.0 || t >= 1.0 {
                    return None;
                }
                (a0 + (a1 - a0) * s, b0 + (b1 - b0) * t)
            }
        };
        let d = pb - pa;
        let dist = d.length();
        if dist == 0.0 {
            return None;
        }
        Some((dist, d / dist, pa))
    }

    /// Evaluates the contact law for this step and stores force, point and updated history.
    #[inline]
    pub fn update(&mut self, k: &Kinematics, law: &ContactLaw, dt: f64) {
        let ra = k.shape_of(self.a).radius;
        let rb = k.shape_of(self.b).radius;
        let Some((dist, n, pa)) = self.geometry(k) else {
            self.open();
            return;
        };
        self.overlap = ra + rb - dist;
        if self.overlap <= 0.0 {
            self.open();
            return;
        }
        self.point = pa + n * (ra - 0.5 * self.overlap);
        let vrel = k.point_velocity(self.b, self.point) - k.point_velocity(self.a, self.point);
        let vn = vrel.dot(n);
        let fn_ = law.normal_force(self.overlap, -vn, self.viscosity);
        self.tangential = law.tangential_force(self.tangential, n, vrel - n * vn, dt, fn_);
        self.force = n * fn_ + self.tangential;
    }

    /// No contact this step: no force, and the tangential history is forgotten.
    #[inline]
    fn open(&mut self) {
        self.overlap = self.overlap.min(0.0);
        self.force = DVec3::ZERO;
        self.tangential = DVec3::ZERO;
    }
}

/// Appends to `out` every feature pair of bodies a and b (a < b) whose core features (as point sets) are
/// closer than r_a + r_b + skin. A feature moves by at most the motion bound of its body, and an active
/// pair's distance is its features' distance, so no pair can become active before the list is rebuilt.
pub fn detect_pair(
    k: &Kinematics,
    a: u32,
    b: u32,
    skin: f64,
    viscosity: f64,
    out: &mut Vec<SubContact>,
) {
    let (sa, sb) = (k.shape_of(a), k.shape_of(b));
    let cutoff = sa.radius + sb.radius + skin;
    // Boxes of the two cores, grown by the cutoff: most neighbour pairs (long sectors have large bounding
    // spheres) are rejected here before the feature loops.
    let core_box = |body: u32, n: usize| {
        (0..n as u16).fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), v| {
                let p = k.vertex(body, v);
                (lo.min(p), hi.max(p))
            },
        )
    };
    let (lo_a, hi_a) = core_box(a, sa.vertices.len());
    let (lo_b, hi_b) = core_box(b, sb.vertices.len());
    if (lo_a - hi_b).max_element() > cutoff || (lo_b - hi_a).max_element() > cutoff {
        return;
    }
    // Vertex-vertex.
    for va in 0..sa.vertices.len() as u16 {
        let pa = k.vertex(a, va);
        for vb in 0..sb.vertices.len() as u16 {
            if (k.vertex(b, vb) - pa).length() < cutoff {
                out.push(SubContact::new(
                    a,
                    b,
                    FeatureKind::VertexVertex,
                    va,
                    vb,
                    viscosity,
                ));
            }
        }
    }
    // Vertex-edge and vertex-face, with the vertex on either body.
    for (x, y) in [(a, b), (b, a)] {
        let (sx, sy) = (k.shape_of(x), k.shape_of(y));
        let start = k.vertex_start[y as usize] as usize;
        let verts = &k.world_vertices[start..start + sy.vertices.len()];
        for vx in 0..sx.vertices.len() as u16 {
            let p = k.vertex(x, vx);
            for (ei, &[e0, e1]) in sy.edges.iter().enumerate() {
                let (_, q) = point_segment(p, verts[e0], verts[e1]);
                if (p - q).length() < cutoff {
                    out.push(SubContact::new(
                        x,
                        y,
                        FeatureKind::VertexEdge,
                        vx,
                        ei as u16,
                        viscosity,
                    ));
                }
            }
            for (fi, face) in sy.faces.iter().enumerate() {
                let n = k.orientation[y as usize] * face.normal;
                let (d, _) = point_polygon(p, verts, &face.vertices, n);
                if d < cutoff {
                    out.push(SubContact::new(
                        x,
                        y,
                        FeatureKind::VertexFace,
                        vx,
                        fi as u16,
                        viscosity,
                    ));
                }
            }
        }
    }
    // Edge-edge.
    for (ea, &[a0, a1]) in sa.edges.iter().enumerate() {
        let (pa0, pa1) = (k.vertex(a, a0 as u16), k.vertex(a, a1 as u16));
        for (eb, &[b0, b1]) in sb.edges.iter().enumerate() {
            let (pb0, pb1) = (k.vertex(b, b0 as u16), k.vertex(b, b1 as u16));
            if segment_segment_distance(pa0, pa1, pb0, pb1) < cutoff {
                out.push(SubContact::new(
                    a,
                    b,
                    FeatureKind::EdgeEdge,
                    ea as u16,
                    eb as u16,
                    viscosity,
                ));
            }
        }
    }
}
