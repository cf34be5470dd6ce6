//! A convex polyhedral core dilated by a sphere: the shape of every sector and of test solids.

use crate::math::{DMat3, DVec3};

/// One planar face of the core: its vertex loop (counter-clockwise seen from outside) and outward normal.
#[derive(Clone, Debug)]
pub struct Face {
    /// Vertex indices, counter-clockwise about `normal`.
    pub vertices: Vec<usize>,
    /// Outward unit normal in the shape's frame.
    pub normal: DVec3,
}

/// Sphero-polyhedron: the Minkowski sum of a convex polyhedron (the core) and a sphere of `radius`.
///
/// Coordinates are in the frame the shape was built in (metres); `MassProperties` gives the centre of
/// mass and principal frame, and [`SpheroPolyhedron::transformed`] re-expresses the shape in it.
#[derive(Clone, Debug)]
pub struct SpheroPolyhedron {
    /// Core vertices.
    pub vertices: Vec<DVec3>,
    /// Core edges as vertex index pairs.
    pub edges: Vec<[usize; 2]>,
    /// Core faces.
    pub faces: Vec<Face>,
    /// Dilation (sphere) radius r, in metres.
    pub radius: f64,
}

/// Why a set of vertices does not make a valid hexahedral core.
#[derive(Debug, thiserror::Error)]
pub enum ShapeError {
    /// A face's four vertices are not coplanar.
    #[error("face {face} of the core is not planar (out-of-plane distance {distance:e} m)")]
    NonPlanarFace { face: usize, distance: f64 },
    /// The core is not convex (a vertex lies outside a face plane).
    #[error("the core is not convex: vertex {vertex} lies {distance:e} m outside face {face}")]
    NotConvex {
        vertex: usize,
        face: usize,
        distance: f64,
    },
    /// The sphere radius is not positive.
    #[error("sphere radius must be > 0, got {0}")]
    BadRadius(f64),
}

/// Edges of the standard hexahedron numbering: bottom loop 0-1-2-3, top loop 4-5-6-7, vertex k above k-4.
const HEX_EDGES: [[usize; 2]; 12] = [
    [0, 1],
    [1, 2],
    [2, 3],
    [3, 0],
    [4, 5],
    [5, 6],
    [6, 7],
    [7, 4],
    [0, 4],
    [1, 5],
    [2, 6],
    [3, 7],
];
/// Faces of the standard hexahedron numbering (orientation fixed afterwards from the centroid).
const HEX_FACES: [[usize; 4]; 6] = [
    [0, 1, 2, 3],
    [4, 5, 6, 7],
    [0, 1, 5, 4],
    [1, 2, 6, 5],
    [2, 3, 7, 6],
    [3, 0, 4, 7],
];

impl SpheroPolyhedron {
    /// Builds a dilated hexahedron from 8 vertices numbered as bottom loop 0-1-2-3 and top loop 4-7
    /// (vertex k+4 above vertex k). Checks planarity of faces and convexity.
    pub fn hexahedron(vertices: [DVec3; 8], radius: f64) -> Result<Self, ShapeError> {
        if !(radius > 0.0) {
            return Err(ShapeError::BadRadius(radius));
        }
        let centroid = vertices.iter().copied().sum::<DVec3>() / 8.0;
        let size = vertices
            .iter()
            .map(|v| (*v - centroid).length())
            .fold(0.0, f64::max);
        let tol = 1e-9 * size.max(1e-300);
        let mut faces = Vec::with_capacity(6);
        for (fi, f) in HEX_FACES.iter().enumerate() {
            let [a, b, c, d] = f.map(|i| vertices[i]);
            let mut n = (c - a).cross(d - b).normalize();
            let mut loop_ = f.to_vec();
            if n.dot(a - centroid) < 0.0 {
                n = -n;
                loop_.reverse();
            }
            for &v in f {
                let dist = (vertices[v] - a).dot(n).abs();
                if dist > tol {
                    return Err(ShapeError::NonPlanarFace {
                        face: fi,
                        distance: dist,
                    });
                }
            }
            for (vi, v) in vertices.iter().enumerate() {
                let dist = (*v - a).dot(n);
                if dist > tol {
                    return Err(ShapeError::NotConvex {
                        vertex: vi,
                        face: fi,
                        distance: dist,
                    });
                }
            }
            faces.push(Face {
                vertices: loop_,
                normal: n,
            });
        }
        Ok(Self {
            vertices: vertices.to_vec(),
            edges: HEX_EDGES.to_vec(),
            faces,
            radius,
        })
    }

    /// Dilated axis-aligned box with half-extents `half` and sphere radius `radius`, centred at the origin.
    pub fn sphero_box(half: DVec3, radius: f64) -> Result<Self, ShapeError> {
        let (a, b, c) = (half.x, half.y, half.z);
        Self::hexahedron(
            [
                DVec3::new(-a, -b, -c),
                DVec3::new(a, -b, -c),
                DVec3::new(a, b, -c),
                DVec3::new(-a, b, -c),
                DVec3::new(-a, -b, c),
                DVec3::new(a, -b, c),
                DVec3::new(a, b, c),
                DVec3::new(-a, b, c),
            ],
            radius,
        )
    }

    /// The same shape with every point mapped by `p -> rotation * (p - origin)`.
    pub fn transformed(&self, origin: DVec3, rotation: DMat3) -> Self {
        Self {
            vertices: self
                .vertices
                .iter()
                .map(|v| rotation * (*v - origin))
                .collect(),
            edges: self.edges.clone(),
            faces: self
                .faces
                .iter()
                .map(|f| Face {
                    vertices: f.vertices.clone(),
                    normal: rotation * f.normal,
                })
                .collect(),
            radius: self.radius,
        }
    }

    /// Volume of the core polyhedron (divergence theorem over triangle fans).
    pub fn core_volume(&self) -> f64 {
        let o = self.vertices[0];
        let mut v = 0.0;
        for f in &self.faces {
            let p0 = self.vertices[f.vertices[0]] - o;
            for k in 1..f.vertices.len() - 1 {
                let p1 = self.vertices[f.vertices[k]] - o;
                let p2 = self.vertices[f.vertices[k + 1]] - o;
                v += p0.dot(p1.cross(p2));
            }
        }
        v / 6.0
    }

    /// Area of face `f`.
    pub fn face_area(&self, f: &Face) -> f64 {
        let p0 = self.vertices[f.vertices[0]];
        let mut s = DVec3::ZERO;
        for k in 1..f.vertices.len() - 1 {
            s += (self.vertices[f.vertices[k]] - p0).cross(self.vertices[f.vertices[k + 1]] - p0);
        }
        0.5 * s.dot(f.normal)
    }

    /// Exterior angle at each edge (pi minus the dihedral angle), from the normals of its two faces.
    fn edge_exterior_angles(&self) -> Vec<f64> {
        self.edges
            .iter()
            .map(|&[a, b]| {
                let owners: Vec<&Face> = self
                    .faces
                    .iter()
                    .filter(|f| f.vertices.contains(&a) && f.vertices.contains(&b))
                    .collect();
                assert_eq!(
                    owners.len(),
                    2,
                    "edge {a}-{b} must border exactly two faces"
                );
                owners[0]
                    .normal
                    .dot(owners[1].normal)
                    .clamp(-1.0, 1.0)
                    .acos()
            })
            .collect()
    }

    /// Exact volume of the dilated solid by the Steiner formula:
    /// V = V_core + A r + r^2 sum_e L_e psi_e / 2 + 4/3 pi r^3, psi_e the exterior angle at edge e.
    pub fn volume(&self) -> f64 {
        let r = self.radius;
        let area: f64 = self.faces.iter().map(|f| self.face_area(f)).sum();
        let edge_term: f64 = self
            .edges
            .iter()
            .zip(self.edge_exterior_angles())
            .map(|(&[a, b], psi)| (self.vertices[b] - self.vertices[a]).length() * psi / 2.0)
            .sum();
        self.core_volume()
            + area * r
            + edge_term * r * r
            + 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
    }

    /// Distance from `p` to the core (0 inside) and the closest core point.
    pub fn core_distance(&self, p: DVec3) -> (f64, DVec3) {
        let outside = self
            .faces
            .iter()
            .any(|f| (p - self.vertices[f.vertices[0]]).dot(f.normal) > 0.0);
        if !outside {
            return (0.0, p);
        }
        let mut best = (f64::INFINITY, p);
        for f in &self.faces {
            let (d, q) = super::features::point_polygon(p, &self.vertices, &f.vertices, f.normal);
            if d < best.0 {
                best = (d, q);
            }
        }
        best
    }

    /// Radius of the smallest origin-centred sphere that holds the dilated shape.
    pub fn bounding_radius(&self) -> f64 {
        self.vertices.iter().map(|v| v.length()).fold(0.0, f64::max) + self.radius
    }

    /// The shape as a parry round convex polyhedron, with lengths divided by `length_unit` (metres per
    /// internal unit): parry's tolerances are tuned for unit-sized objects, so pass e.g. 1e-3 to build it
    /// in millimetres. Meant for Rapier compound colliders (the rigid-tube deposit); the DEM loop uses its
    /// own feature kernels. Parry's mass properties of the result are those of the core alone (the
    /// rounding is ignored), so give colliders the sector's own [`MassProperties`](super::MassProperties).
    pub fn to_parry(&self, length_unit: f64) -> Option<parry3d_f64::shape::SharedShape> {
        let pts: Vec<_> = self.vertices.iter().map(|v| *v / length_unit).collect();
        parry3d_f64::shape::SharedShape::round_convex_hull(&pts, self.radius / length_unit)
    }
}
