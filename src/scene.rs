//! A scene: bodies, their shapes, glued interfaces and walls, before the engine takes them over.
//!
//! Protocols build a scene from a config; the engine is created from it. Tubes are added with
//! [`Scene::add_tube`], which places the sectors and glues every pair of adjacent sectors by the four
//! vertex pairs of their common face.

use crate::geometry::tube::SectorBody;
use crate::geometry::{SpheroPolyhedron, TubeGeometry};
use crate::math::{DQuat, DVec3};
use crate::model::link_law::LinkStrength;
use crate::model::walls::Wall;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Weibull};
use serde::{Deserialize, Serialize};

/// One rigid body of the scene.
#[derive(Clone, Debug)]
pub struct SceneBody {
    /// Index into `Scene::shapes`.
    pub shape: u32,
    /// Mass, kg.
    pub mass: f64,
    /// Principal moments of inertia, kg m^2.
    pub inertia: DVec3,
    /// Centre of mass, m.
    pub position: DVec3,
    /// Body-to-world rotation.
    pub orientation: DQuat,
    /// Velocity, m/s.
    pub velocity: DVec3,
    /// Angular velocity (world), rad/s.
    pub angular_velocity: DVec3,
    /// Cluster (tube) index.
    pub cluster: u32,
}

/// Where an interface lies in its tube.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InterfaceKind {
    /// Between circumferential neighbours: a radial plane at `angle` (rad, tube frame) in axial slice `axial`.
    Circumferential {
        /// Angle of the radial plane, rad.
        angle: f64,
        /// Axial slice index.
        axial: usize,
    },
    /// Between axial neighbours of column `circ`, at height `z` (tube frame, m).
    Axial {
        /// Circumferential index.
        circ: usize,
        /// Height of the common end plane, m.
        z: f64,
    },
}

/// One link of an interface.
#[derive(Clone, Copy, Debug)]
pub struct SceneLink {
    /// Vertex of body a.
    pub va: u16,
    /// Vertex of body b.
    pub vb: u16,
    /// Initial touching distance of the two sphere centres, m.
    pub rest_length: f64,
    /// Thresholds.
    pub strength: LinkStrength,
}

/// A glued interface between two bodies.
#[derive(Clone, Debug)]
pub struct SceneInterface {
    /// First body.
    pub a: u32,
    /// Second body.
    pub b: u32,
    /// Its links (4 for the paper's sectors).
    pub links: Vec<SceneLink>,
    /// Where it lies.
    pub kind: InterfaceKind,
}

/// Bodies, shapes, interfaces and walls.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Shapes in their body frames.
    pub shapes: Vec<SpheroPolyhedron>,
    /// Bodies.
    pub bodies: Vec<SceneBody>,
    /// Glued interfaces.
    pub interfaces: Vec<SceneInterface>,
    /// Walls.
    pub walls: Vec<Wall>,
}

/// Which links share one Weibull draw of f_I*.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StrengthScatter {
    /// Every link draws its own threshold.
    Link,
    /// The four links of an interface share one draw (the interface breaks as a whole).
    Interface,
    /// All links of a tube share one draw: tubes differ, as the measured shells do.
    Cluster,
}

/// How f_II* follows from f_I*.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TangentialStrength {
    /// The same f_II* for every link, N.
    Fixed(f64),
    /// f_II* = f_I* / ratio (the paper's Table 2: ratio f_I*/f_II* = 0.34).
    Ratio(f64),
}

/// How link strengths are drawn.
#[derive(Clone, Debug)]
pub enum StrengthModel {
    /// Every link gets the same thresholds.
    Uniform(LinkStrength),
    /// f_I* is drawn from a Weibull law of scale `scale` and shape `modulus` (survival
    /// P_s = exp(-(x/x0)^m), the paper's Figure 9), once per link, interface or tube (`scatter`).
    Weibull {
        /// Scale x0 of f_I*, N.
        scale: f64,
        /// Weibull modulus m.
        modulus: f64,
        /// f_II* of a link, fixed or from its f_I*.
        tangential: TangentialStrength,
        /// Which links share a draw.
        scatter: StrengthScatter,
        /// The draw shared by the current interface or tube.
        shared: Option<LinkStrength>,
        /// Random generator, seeded by the config.
        rng: Box<StdRng>,
    },
}

impl StrengthModel {
    /// A Weibull model with an explicit seed.
    pub fn weibull(
        scale: f64,
        modulus: f64,
        tangential: TangentialStrength,
        scatter: StrengthScatter,
        seed: u64,
    ) -> Self {
        StrengthModel::Weibull {
            scale,
            modulus,
            tangential,
            scatter,
            shared: None,
            rng: Box::new(StdRng::seed_from_u64(seed)),
        }
    }

    /// Starts a new tube: a per-tube draw is renewed.
    pub fn begin_tube(&mut self) {
        if let StrengthModel::Weibull { shared, .. } = self {
            *shared = None;
        }
    }

    /// Starts a new interface: a per-interface draw is renewed.
    pub fn begin_interface(&mut self) {
        if let StrengthModel::Weibull {
            shared, scatter, ..
        } = self
            && *scatter == StrengthScatter::Interface
        {
            *shared = None;
        }
    }

    /// Thresholds of the next link.
    pub fn draw(&mut self) -> LinkStrength {
        match self {
            StrengthModel::Uniform(s) => *s,
            StrengthModel::Weibull {
                scale,
                modulus,
                tangential,
                scatter,
                shared,
                rng,
            } => {
                if let Some(s) = shared {
                    return *s;
                }
                let w = Weibull::new(*scale, *modulus).expect("validated Weibull parameters");
                let normal = w.sample(rng.as_mut());
                let s = LinkStrength {
                    normal,
                    tangential: match *tangential {
                        TangentialStrength::Fixed(t) => t,
                        TangentialStrength::Ratio(r) => normal / r,
                    },
                };
                if *scatter != StrengthScatter::Link {
                    *shared = Some(s);
                }
                s
            }
        }
    }
}

/// Links per interface: the paper glues adjacent sectors by the 4 vertex pairs of their common face.
pub const LINKS_PER_INTERFACE: usize = 4;

/// Error building a tube whose sectors do not touch as they should.
#[derive(Debug, thiserror::Error)]
#[error(
    "sectors {a} and {b} of a tube share {found} touching vertex pairs, expected {LINKS_PER_INTERFACE}"
)]
pub struct GlueError {
    a: usize,
    b: usize,
    found: usize,
}

impl Scene {
    /// Adds a shape, returning its index.
    pub fn add_shape(&mut self, shape: SpheroPolyhedron) -> u32 {
        self.shapes.push(shape);
        (self.shapes.len() - 1) as u32
    }

    /// Adds one tube: its sectors (shape `shape`, mass properties of `sector`), placed by `rotation` and
    /// `translation` from the tube frame, interfaces at `first_interface_angle + k 2pi/N_circ`, every
    /// adjacent pair glued. Returns the range of the new bodies.
    #[allow(clippy::too_many_arguments)]
    pub fn add_tube(
        &mut self,
        geom: &TubeGeometry,
        sector: &SectorBody,
        shape: u32,
        rotation: DQuat,
        translation: DVec3,
        first_interface_angle: f64,
        strengths: &mut StrengthModel,
    ) -> Result<std::ops::Range<usize>, GlueError> {
        let cluster = self.bodies.last().map_or(0, |b| b.cluster + 1);
        strengths.begin_tube();
        let first = self.bodies.len();
        for p in geom.placements(sector, first_interface_angle) {
            self.bodies.push(SceneBody {
                shape,
                mass: sector.mass.mass,
                inertia: sector.mass.principal_inertia,
                position: rotation * p.position + translation,
                orientation: (rotation * p.orientation).normalize(),
                velocity: DVec3::ZERO,
                angular_velocity: DVec3::ZERO,
                cluster,
            });
        }
        let index = |circ: usize, axial: usize| first + axial * geom.n_circ + circ;
        let dphi = geom.sector_angle();
        for axial in 0..geom.n_axial {
            for circ in 0..geom.n_circ {
                let next = (circ + 1) % geom.n_circ;
                let angle = first_interface_angle + (circ + 1) as f64 * dphi;
                let kind = InterfaceKind::Circumferential {
                    angle: angle.rem_euclid(2.0 * std::f64::consts::PI),
                    axial,
                };
                self.glue(
                    index(circ, axial),
                    index(next, axial),
                    geom.sphere_radius,
                    kind,
                    strengths,
                )?;
                if axial + 1 < geom.n_axial {
                    let z = -geom.length / 2.0 + (axial + 1) as f64 * geom.sector_length();
                    let kind = InterfaceKind::Axial { circ, z };
                    self.glue(
                        index(circ, axial),
                        index(circ, axial + 1),
                        geom.sphere_radius,
                        kind,
                        strengths,
                    )?;
                }
            }
        }
        Ok(first..self.bodies.len())
    }

    /// World position of vertex v of body i.
    pub fn vertex(&self, i: usize, v: usize) -> DVec3 {
        let b = &self.bodies[i];
        b.position + b.orientation * self.shapes[b.shape as usize].vertices[v]
    }

    /// Glues bodies a and b by every vertex pair whose spheres touch (centre distance 2r within 1e-6 r).
    fn glue(
        &mut self,
        a: usize,
        b: usize,
        r: f64,
        kind: InterfaceKind,
        strengths: &mut StrengthModel,
    ) -> Result<(), GlueError> {
        let na = self.shapes[self.bodies[a].shape as usize].vertices.len();
        let nb = self.shapes[self.bodies[b].shape as usize].vertices.len();
        strengths.begin_interface();
        let mut links = Vec::new();
        for va in 0..na {
            for vb in 0..nb {
                let d = (self.vertex(b, vb) - self.vertex(a, va)).length();
                if (d - 2.0 * r).abs() < 1e-6 * r {
                    links.push(SceneLink {
                        va: va as u16,
                        vb: vb as u16,
                        rest_length: d,
                        strength: strengths.draw(),
                    });
                }
            }
        }
        if links.len() != LINKS_PER_INTERFACE {
            return Err(GlueError {
                a,
                b,
                found: links.len(),
            });
        }
        self.interfaces.push(SceneInterface {
            a: a as u32,
            b: b as u32,
            links,
            kind,
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weibull_strengths_are_reproducible_and_follow_the_law() {
        let draw = |seed| {
            let t = TangentialStrength::Fixed(250.0);
            let mut m = StrengthModel::weibull(85.0, 5.0, t, StrengthScatter::Link, seed);
            (0..20_000).map(|_| m.draw()).collect::<Vec<_>>()
        };
        let (a, b, c) = (draw(3), draw(3), draw(4));
        assert!(
            a.iter().zip(&b).all(|(x, y)| x == y),
            "same seed, same strengths"
        );
        assert!(a.iter().zip(&c).any(|(x, y)| x != y));
        assert!(a.iter().all(|s| s.tangential == 250.0));
        // Median of a Weibull law: x0 (ln 2)^(1/m) = 85 * 0.92932 = 78.99 N.
        let mut v: Vec<f64> = a.iter().map(|s| s.normal).collect();
        v.sort_by(f64::total_cmp);
        let median = v[v.len() / 2];
        assert!(
            (median / (85.0 * 2f64.ln().powf(0.2)) - 1.0).abs() < 0.01,
            "median {median}"
        );
    }
}
