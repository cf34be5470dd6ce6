//! Frictional sub-contacts between sphero-polyhedral bodies: detection of feature pairs and forces.
//!
//! A body pair in the neighbour list holds a persistent list of feature pairs (vertex-vertex,
//! vertex-edge, vertex-face, edge-edge) whose core features are within r_a + r_b + skin (distances between
//! the features themselves, clamped to them) and which could touch before the next refresh. Every step
//! only these pairs are re-evaluated, and only those whose motion budget (see [`SubContact::gap`]) the
//! motion of their bodies may have used up; a pair is active when its closest points lie inside both
//! features, as in Rockable.
//!
//! The budget of a pair is the gap between its dilated features or, when larger, the motion needed to
//! make it active: at a broken interface most feature pairs lie within a fraction of the skin of
//! touching (the faces coincide), but their closest points lie beyond an edge's end or beside a face
//! (a vertex over the neighbouring face, edges whose common perpendicular misses them), and would
//! otherwise be evaluated every step to find them inactive. Pairs whose budget is a skin or more are
//! not kept at all.
//!
//! Known limitation, shared with Rockable: the sum over feature pairs counts a flat face-to-face contact
//! several times (a vertex near a face corner acts through vertex-face, vertex-edge and vertex-vertex
//! pairs at once). Two coincident faces, as left by a broken interface, are 2.75 to 3.5 times stiffer in
//! normal compression than four links, and which boundary pairs are active there depends on round-off.

use super::kinematics::Kinematics;
use crate::geometry::SpheroPolyhedron;
use crate::geometry::features::{
    before_start, line_line, point_polygon, point_segment, projects_inside,
    segment_segment_distance,
};
use crate::math::{DVec3, Vec3};
use crate::model::contact_law::ContactLaw;

/// Which features of the two bodies meet. The first feature (of body `a`) is always a vertex, except for
/// edge-edge.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[repr(u8)]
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
///
/// Laid out so that everything an open pair's evaluation reads (bodies, features, gap, overlap and
/// tangential history) sits in the first 64-byte cache line, and the force and point, written only while
/// touching, in the second: most listed pairs are open, so the loop over them streams half the memory.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[repr(C)]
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
    /// Motion budget of the pair when the list was built, m: the pair cannot touch while the motion
    /// bounds of its bodies since then sum to less (0 or below: always evaluate). The gap between the
    /// dilated features less a round-off margin, or, if larger, the motion that its vertex needs to
    /// reach the region where the pair is active (see `detect_pair_since`).
    #[serde(default)]
    pub gap: f64,
    /// Overlap of the last evaluation, m, while touching; 0 (or below) when open.
    pub overlap: f64,
    /// Tangential force on b carried between steps (history), N.
    pub tangential: DVec3,
    /// Viscous coefficient c = 2 zeta sqrt(kn m_eff), N s/m.
    pub viscosity: f64,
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
            gap: 0.0,
        }
    }

    /// Identity of the feature pair.
    pub fn key(&self) -> SubContactKey {
        (self.a, self.b, self.kind, self.fa, self.fb)
    }

    /// The two features.
    #[inline]
    pub fn pair(&self) -> FeaturePair {
        FeaturePair {
            a: self.a,
            b: self.b,
            fa: self.fa,
            fb: self.fb,
            kind: self.kind,
        }
    }

    /// Closest core points of the two features (see [`FeaturePair::geometry`]).
    #[inline]
    pub fn geometry(&self, k: &Kinematics) -> Option<(f64, DVec3, DVec3)> {
        self.pair().geometry(k)
    }

    /// Evaluates the contact law for a touching step (overlap > 0, unit normal `n` from a to b, closest
    /// point `pa` on a's core, r_a `ra`) and stores force, point and updated history.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn touch(
        &mut self,
        overlap: f64,
        n: DVec3,
        pa: DVec3,
        ra: f64,
        k: &Kinematics,
        law: &ContactLaw,
        dt: f64,
    ) {
        self.overlap = overlap;
        self.point = pa + n * (ra - 0.5 * overlap);
        let vrel = k.point_velocity(self.b, self.point) - k.point_velocity(self.a, self.point);
        let vn = vrel.dot(n);
        let fn_ = law.normal_force(overlap, -vn, self.viscosity);
        self.tangential = law.tangential_force(self.tangential, n, vrel - n * vn, dt, fn_);
        self.force = n * fn_ + self.tangential;
    }

    /// No contact: no force, and the tangential history is forgotten.
    #[inline]
    fn open(&mut self) {
        self.overlap = self.overlap.min(0.0);
        self.force = DVec3::ZERO;
        self.tangential = DVec3::ZERO;
    }
}

/// The two features of a sub-contact.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct FeaturePair {
    /// Body owning the first feature.
    pub a: u32,
    /// Body owning the second feature.
    pub b: u32,
    /// Feature index on a.
    pub fa: u16,
    /// Feature index on b.
    pub fb: u16,
    /// Feature kinds.
    pub kind: FeatureKind,
}

impl FeaturePair {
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
}

/// What the force loop reads of a sub-contact every step, kept in its own compact array beside the
/// records: the features, the gap at the build (as f32, rounded down) and whether the record is open
/// (no force, no history). With every interface broken ~40 feature pairs are listed per body and most
/// are open; the loop then streams 24 bytes per pair instead of the 112-byte record, which it touches
/// only while the pair touches or when it opens.
#[derive(Clone, Copy, Debug)]
#[repr(C)]
pub struct HotPair {
    /// The features.
    pub pair: FeaturePair,
    /// Whether the record is open: force, tangential history and positive overlap all zero.
    pub open: bool,
    /// [`SubContact::gap`], rounded down to f32 (still a lower bound).
    pub gap: f32,
}

/// What the reduction reads of a touching sub-contact, in one cache line: its force, written as the
/// force on the pair's higher-index body (the other receives the opposite, whichever body owns the
/// first feature, so that a body's blocks need no per-record test), its point and its normal.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct TouchRecord {
    /// Force on the higher-index body of the pair, N.
    pub force_on_high: DVec3,
    /// Contact point, m.
    pub point: DVec3,
    /// Unit contact normal from a to b, which the damping-implicit kick reads (in single precision: it
    /// only conditions the update).
    pub normal: Vec3,
}

impl HotPair {
    /// The hot part of a record.
    pub fn of(c: &SubContact) -> Self {
        let gap = c.gap as f32;
        Self {
            pair: c.pair(),
            open: c.overlap <= 0.0 && c.tangential == DVec3::ZERO,
            gap: if f64::from(gap) > c.gap {
                gap.next_down()
            } else {
                gap
            },
        }
    }

    /// Evaluates the pair for this step, writing its record `c` only if it touches or opens; returns
    /// whether it touches, and then writes what the reduction reads of it into `touch`. Unless the
    /// motion of its bodies since the list was built (bounds in `motion`) may have closed the gap
    /// measured then, the pair is open without evaluation.
    #[inline]
    pub fn update(
        &mut self,
        c: &mut SubContact,
        touch: &mut TouchRecord,
        k: &Kinematics,
        law: &ContactLaw,
        dt: f64,
        motion: &[f64],
    ) -> bool {
        let p = self.pair;
        if motion[p.a as usize] + motion[p.b as usize] < f64::from(self.gap) {
            self.close(c);
            return false;
        }
        let Some((dist, n, pa)) = p.geometry(k) else {
            self.close(c);
            return false;
        };
        let ra = k.shape_of(p.a).radius;
        let overlap = ra + k.shape_of(p.b).radius - dist;
        if overlap <= 0.0 {
            self.close(c);
            return false;
        }
        c.touch(overlap, n, pa, ra, k, law, dt);
        *touch = TouchRecord {
            force_on_high: if c.b > c.a { c.force } else { -c.force },
            point: c.point,
            normal: n.as_vec3(),
        };
        self.open = false;
        true
    }

    #[inline]
    fn close(&mut self, c: &mut SubContact) {
        if !self.open {
            c.open();
            self.open = true;
        }
    }
}

/// Appends to `out` every feature pair of bodies a and b (a < b) whose core features (as point sets) are
/// closer than r_a + r_b + skin. A feature moves by at most the motion bound of its body, and an active
/// pair's distance is its features' distance, so no pair can become active before the list is rebuilt.
///
/// Most feature pairs of two neighbours are far apart; they are skipped by conservative tests that never
/// drop a pair within the cutoff: a feature closer than the cutoff to the other core lies within the
/// cutoff of that core's box in its body frame, and a vertex closer than the cutoff to a face lies
/// closer than the cutoff to its plane. The pairs found and their order are those of the plain loops.
pub fn detect_pair(
    k: &Kinematics,
    a: u32,
    b: u32,
    skin: f64,
    viscosity: f64,
    out: &mut Vec<SubContact>,
) {
    detect_pair_since(k, a, b, skin, 0.0, viscosity, out);
}

/// [`detect_pair`] for a pair listed after the list was built (an interface that broke), when its
/// bodies' motion bounds since the build sum to `moved`: the cutoff grows by `moved` and the gaps shrink
/// by it, so that the pair is listed and skipped as if it had been detected at the build.
pub fn detect_pair_since(
    k: &Kinematics,
    a: u32,
    b: u32,
    skin: f64,
    moved: f64,
    viscosity: f64,
    out: &mut Vec<SubContact>,
) {
    let (sa, sb) = (k.shape_of(a), k.shape_of(b));
    let contact = sa.radius + sb.radius;
    let cutoff = contact + skin + moved;
    let detection = PairDetection {
        k,
        contact,
        cutoff,
        moved,
        round_off: 1e-9 * cutoff,
        viscosity,
    };
    let reach = |s: &SpheroPolyhedron| s.bounding_radius() - s.radius;
    let (reach_a, reach_b) = (reach(sa), reach(sb));
    let (Some(fa), Some(fb)) = (
        FeatureMasks::near(k, a, b, cutoff),
        FeatureMasks::near(k, b, a, cutoff),
    ) else {
        return;
    };
    detection.vertex_vertex(a, b, &fa, &fb, out);
    // Vertex-edge and vertex-face, with the vertex on either body.
    detection.vertex_edge_and_face(a, b, &fa, &fb, reach_b, out);
    detection.vertex_edge_and_face(b, a, &fb, &fa, reach_a, out);
    detection.edge_edge(a, b, &fa, &fb, (reach_a, reach_b), out);
}

/// One body pair's detection in [`detect_pair_since`]: its cutoff, and how a pair found within it gets
/// its gap. Each method appends the pairs of one feature kind, in the order of the plain loops.
struct PairDetection<'k> {
    k: &'k Kinematics<'k>,
    /// r_a + r_b, m.
    contact: f64,
    /// Feature distance below which a pair is listed, m.
    cutoff: f64,
    /// Motion bounds of the two bodies since the list was built, summed, m.
    moved: f64,
    /// Margin for the round-off between the distances here and in the force evaluation, m.
    round_off: f64,
    viscosity: f64,
}

impl PairDetection<'_> {
    /// The record of a pair found at feature distance `d` whose activation needs the motion `budget`.
    ///
    /// A pair at feature distance d can touch only once its features have moved by d - r_a - r_b; the
    /// margin covers the round-off between this distance and the one the force evaluation computes.
    /// A pair whose closest points lie outside its features (a vertex beside an edge's end or beside a
    /// face, edges whose common perpendicular misses one of them) cannot touch before it is active,
    /// which needs the motion `budget` (see [`frame_factor`]); the larger of the two is the pair's gap.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn found(
        &self,
        x: u32,
        y: u32,
        kind: FeatureKind,
        fx: u16,
        fy: u16,
        d: f64,
        budget: f64,
    ) -> SubContact {
        let touch = d - self.contact - self.moved - self.round_off;
        let gap = if budget > 0.0 {
            touch.max(budget - self.moved - self.round_off)
        } else {
            touch
        };
        SubContact {
            gap,
            ..SubContact::new(x, y, kind, fx, fy, self.viscosity)
        }
    }

    /// Vertex-vertex pairs of a and b.
    #[inline]
    fn vertex_vertex(
        &self,
        a: u32,
        b: u32,
        fa: &FeatureMasks,
        fb: &FeatureMasks,
        out: &mut Vec<SubContact>,
    ) {
        let k = self.k;
        for va in fa.vertices() {
            let pa = k.vertex(a, va);
            for vb in fb.vertices() {
                let d = (k.vertex(b, vb) - pa).length();
                if d < self.cutoff {
                    out.push(self.found(a, b, FeatureKind::VertexVertex, va, vb, d, 0.0));
                }
            }
        }
    }

    /// Vertex-edge and vertex-face pairs of a vertex of `x` and a feature of `y` (whose core reaches
    /// `reach_y`): per vertex, its edges, then its faces.
    #[inline]
    fn vertex_edge_and_face(
        &self,
        x: u32,
        y: u32,
        mx: &FeatureMasks,
        my: &FeatureMasks,
        reach_y: f64,
        out: &mut Vec<SubContact>,
    ) {
        let k = self.k;
        let sy = k.shape_of(y);
        let factor = frame_factor(reach_y, 0.0, self.cutoff);
        let start = k.vertex_start[y as usize] as usize;
        let verts = &k.world_vertices[start..start + sy.vertices.len()];
        for vx in mx.vertices() {
            let p = k.vertex(x, vx);
            for (ei, &[e0, e1]) in sy.edges.iter().enumerate() {
                if my.edges & (1 << ei) == 0 {
                    continue;
                }
                let (t, q) = point_segment(p, verts[e0], verts[e1]);
                let d = (p - q).length();
                if d < self.cutoff {
                    // Active while 0 < t < 1: the slab between the planes normal to the edge at its ends.
                    let outside = (verts[e1] - verts[e0]).length() * (-t).max(t - 1.0).max(0.0);
                    let budget = outside / factor;
                    out.push(self.found(x, y, FeatureKind::VertexEdge, vx, ei as u16, d, budget));
                }
            }
            for (fi, face) in sy.faces.iter().enumerate() {
                if my.faces & (1 << fi) == 0 {
                    continue;
                }
                let n = k.orientation[y as usize] * face.normal;
                let h = (p - verts[face.vertices[0]]).dot(n);
                if h.abs() >= self.cutoff * (1.0 + 1e-9) {
                    continue;
                }
                let (d, _) = point_polygon(p, verts, &face.vertices, n);
                if d < self.cutoff {
                    // Active above the face and over it: the half prism on the face. Below the plane
                    // its nearest point is on the face; above it, beside the face in the plane.
                    let outside = if h < 0.0 {
                        d
                    } else {
                        point_polygon(p - n * h, verts, &face.vertices, n).0
                    };
                    let budget = outside / factor;
                    out.push(self.found(x, y, FeatureKind::VertexFace, vx, fi as u16, d, budget));
                }
            }
        }
    }

    /// Edge-edge pairs of a and b, whose cores reach `reach_a` and `reach_b`.
    #[inline]
    fn edge_edge(
        &self,
        a: u32,
        b: u32,
        fa: &FeatureMasks,
        fb: &FeatureMasks,
        (reach_a, reach_b): (f64, f64),
        out: &mut Vec<SubContact>,
    ) {
        let k = self.k;
        let cutoff = self.cutoff;
        let (sa, sb) = (k.shape_of(a), k.shape_of(b));
        for (ea, &[a0, a1]) in sa.edges.iter().enumerate() {
            if fa.edges & (1 << ea) == 0 {
                continue;
            }
            let (pa0, pa1) = (k.vertex(a, a0 as u16), k.vertex(a, a1 as u16));
            for (eb, &[b0, b1]) in sb.edges.iter().enumerate() {
                if fb.edges & (1 << eb) == 0 {
                    continue;
                }
                let (pb0, pb1) = (k.vertex(b, b0 as u16), k.vertex(b, b1 as u16));
                let d = segment_segment_distance(pa0, pa1, pb0, pb1);
                if d < cutoff {
                    // The motion of a relative to b that could bring the closest point on a's line
                    // inside a's edge, and of b relative to a for b's.
                    let (ua, ub) = (pa1 - pa0, pb1 - pb0);
                    let on_a =
                        before_start(pa0 - pb0, ua, ub).max(before_start(pa1 - pb0, -ua, ub));
                    let on_b =
                        before_start(pb0 - pa0, ub, ua).max(before_start(pb1 - pa0, -ub, ua));
                    let budget = (on_a / frame_factor(reach_b, ua.length(), cutoff))
                        .max(on_b / frame_factor(reach_a, ub.length(), cutoff));
                    out.push(self.found(
                        a,
                        b,
                        FeatureKind::EdgeEdge,
                        ea as u16,
                        eb as u16,
                        d,
                        budget,
                    ));
                }
            }
        }
    }
}

/// How much faster than the motion bounds a feature of one body moves relative to the frame of the
/// other body, `y`, whose core reaches `reach` from its centre: the motion needed to activate a pair is
/// its features' relative displacement in that frame (where an edge or face of `y` is fixed) divided
/// by this factor.
///
/// A core point moves by at most its body's bound, and the material point of `y` at distance rho from
/// its centre by at most |dx| + rho theta <= (rho / R)(|dx| + R theta) for rho >= R, R = `reach`. The
/// feature of the other body lies within the cutoff of `y`'s core at the listing, plus its own
/// `extent` (an edge's length; 0 for a vertex), and moves by less than a cutoff before the next
/// refresh, so rho < R + extent + 2 cutoff: the relative displacement is below f = 1 + (extent +
/// 2 cutoff) / R times the sum of the two bounds.
#[inline]
fn frame_factor(reach: f64, extent: f64, cutoff: f64) -> f64 {
    1.0 + (extent + 2.0 * cutoff) / reach
}

/// Largest number of vertices, edges or faces a shape may have (the feature masks are 64-bit).
pub const MAX_FEATURES: usize = 64;

/// Which features of one body come within the cutoff of the other body's core box (in the other body's
/// frame, where that box is tight): bit i set for feature i.
struct FeatureMasks {
    vertices: u64,
    edges: u64,
    faces: u64,
}

impl FeatureMasks {
    /// Masks of the features of `x` near the core box of `y`; None when the whole core of `x` is
    /// farther than `cutoff` from it.
    #[inline]
    fn near(k: &Kinematics, x: u32, y: u32, cutoff: f64) -> Option<Self> {
        // A relative margin far above round-off in the change of frame: the masks stay conservative.
        let cutoff = cutoff * (1.0 + 1e-9);
        let (sx, sy) = (k.shape_of(x), k.shape_of(y));
        let (lo, hi) = sy.vertices.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), v| (lo.min(*v), hi.max(*v)),
        );
        let (lo, hi) = (lo - DVec3::splat(cutoff), hi + DVec3::splat(cutoff));
        let to_y = k.orientation[y as usize].inverse();
        let origin = k.position[y as usize];
        let mut local = [DVec3::ZERO; MAX_FEATURES];
        let mut vertices = 0u64;
        let (mut all_lo, mut all_hi) =
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for (v, slot) in local.iter_mut().enumerate().take(sx.vertices.len()) {
            let p = to_y * (k.vertex(x, v as u16) - origin);
            *slot = p;
            all_lo = all_lo.min(p);
            all_hi = all_hi.max(p);
            // Within the cutoff of the box: inside the box grown by the cutoff, and within the cutoff
            // of it in Euclidean distance.
            let outside = (lo + DVec3::splat(cutoff) - p)
                .max(p - hi + DVec3::splat(cutoff))
                .max(DVec3::ZERO);
            if outside.length() < cutoff {
                vertices |= 1 << v;
            }
        }
        let overlaps = |l: DVec3, h: DVec3| l.cmple(hi).all() && h.cmpge(lo).all();
        if !overlaps(all_lo, all_hi) {
            return None;
        }
        let mut edges = 0u64;
        for (e, &[i, j]) in sx.edges.iter().enumerate() {
            if overlaps(local[i].min(local[j]), local[i].max(local[j])) {
                edges |= 1 << e;
            }
        }
        let mut faces = 0u64;
        for (f, face) in sx.faces.iter().enumerate() {
            let (l, h) = face.vertices.iter().fold(
                (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |(l, h), &v| (l.min(local[v]), h.max(local[v])),
            );
            if overlaps(l, h) {
                faces |= 1 << f;
            }
        }
        Some(Self {
            vertices,
            edges,
            faces,
        })
    }

    /// Indices of the vertices set, in increasing order.
    fn vertices(&self) -> impl Iterator<Item = u16> + '_ {
        (0..MAX_FEATURES as u16).filter(move |&v| self.vertices & (1 << v) != 0)
    }
}
