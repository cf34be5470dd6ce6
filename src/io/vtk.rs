//! ParaView output: per snapshot the sectors (`.vtu`), the links and contacts (`.vtp`) and the walls
//! (`.vtp`), written with the `vtkio` crate (XML, base64 binary), and a `.pvd` collection that lists
//! every snapshot so that ParaView opens the whole series at once.
//!
//! - Sectors are drawn as their core polyhedra (the sphere-dilated shape has curved faces; the core is
//!   exact and light): one polygon cell per face, with cell data `sector`, `cluster`, `fragment`,
//!   `cluster_intact` (1 while none of the tube's interfaces broke) and `velocity` (m/s).
//! - Interactions are lines: a link joins its two vertices, a sector-sector contact the two centres of
//!   mass, a wall contact the sector's centre and the contact point. Cell data: `kind` (0 link,
//!   1 contact, 2 wall contact), `normal_force` (N, positive in compression), `tangential_force` (N,
//!   magnitude), `yield_value` (phi of a link; 0 for contacts).
//! - Walls: a plane is a square around the sectors, a cylinder a 72-sided tube over their height.
//!
//! The collection (`NAME.pvd`) is rewritten atomically after each snapshot, so a killed run leaves a
//! valid series of what it wrote.

use super::OutputError;
use crate::engine::Engine;
use crate::math::DVec3;
use crate::model::walls::WallShape;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataSet, PolyDataPiece,
    UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};

/// Facets of a cylindrical wall's surface.
pub const CYLINDER_FACETS: usize = 72;

/// Writes snapshots of one run and keeps its collection.
pub struct VtkSeries {
    dir: PathBuf,
    name: String,
    /// (time, file relative to the collection's folder, part) of every dataset written.
    entries: Vec<(f64, String, usize)>,
    snapshots: usize,
}

fn err(path: &Path, e: impl std::fmt::Display) -> OutputError {
    OutputError::new(path, std::io::Error::other(e.to_string()))
}

fn export(vtk: Vtk, path: &Path) -> Result<(), OutputError> {
    vtk.export(path).map_err(|e| err(path, format!("{e:?}")))
}

fn flat(points: &[DVec3]) -> Vec<f64> {
    points.iter().flat_map(|p| p.to_array()).collect()
}

fn vtk(data: DataSet) -> Vtk {
    Vtk {
        version: Version::new(),
        title: String::new(),
        byte_order: ByteOrder::LittleEndian,
        data,
        file_path: None,
    }
}

impl VtkSeries {
    /// A series `NAME.pvd` in `dir` (the snapshot files go to `dir/vtk`). With `resume`, the snapshots
    /// already listed in an existing collection are kept and the series goes on after them.
    pub fn new(dir: &Path, name: &str, resume: bool) -> Result<Self, OutputError> {
        super::ensure_dir(&dir.join("vtk"))?;
        let mut s = Self {
            dir: dir.to_path_buf(),
            name: name.to_string(),
            entries: Vec::new(),
            snapshots: 0,
        };
        let pvd = s.collection_path();
        if resume && pvd.exists() {
            let text = std::fs::read_to_string(&pvd).map_err(|e| err(&pvd, e))?;
            s.entries = parse_collection(&text);
            s.snapshots = s.entries.iter().filter(|e| e.2 == 0).count();
        }
        Ok(s)
    }

    /// The collection file.
    pub fn collection_path(&self) -> PathBuf {
        self.dir.join(format!("{}.pvd", self.name))
    }

    /// Forgets the snapshots after time `t` (a resumed run writes them again).
    pub fn truncate_after(&mut self, t: f64) {
        self.entries.retain(|e| e.0 <= t);
        self.snapshots = self.entries.iter().filter(|e| e.2 == 0).count();
    }

    /// Writes the engine's current state as the next snapshot and rewrites the collection.
    pub fn snapshot(&mut self, engine: &Engine) -> Result<(), OutputError> {
        let k = self.snapshots;
        let t = engine.time();
        let files = [
            (
                format!("vtk/{}_sectors_{k:05}.vtu", self.name),
                sectors(engine),
            ),
            (
                format!("vtk/{}_interactions_{k:05}.vtp", self.name),
                interactions(engine),
            ),
            (format!("vtk/{}_walls_{k:05}.vtp", self.name), walls(engine)),
        ];
        for (part, (file, data)) in files.into_iter().enumerate() {
            export(vtk(data), &self.dir.join(&file))?;
            self.entries.push((t, file, part));
        }
        self.snapshots += 1;
        self.write_collection()
    }

    fn write_collection(&self) -> Result<(), OutputError> {
        let mut x = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (t, file, part) in &self.entries {
            let _ = writeln!(
                x,
                "    <DataSet timestep=\"{t:e}\" group=\"\" part=\"{part}\" file=\"{file}\"/>"
            );
        }
        x.push_str("  </Collection>\n</VTKFile>\n");
        let path = self.collection_path();
        let tmp = path.with_extension("pvd.tmp");
        std::fs::write(&tmp, x).map_err(|e| err(&tmp, e))?;
        std::fs::rename(&tmp, &path).map_err(|e| err(&path, e))
    }
}

/// The datasets of a collection this module wrote.
fn parse_collection(text: &str) -> Vec<(f64, String, usize)> {
    let attr = |line: &str, key: &str| -> Option<String> {
        let start = line.find(&format!("{key}=\""))? + key.len() + 2;
        let end = line[start..].find('"')? + start;
        Some(line[start..end].to_string())
    };
    text.lines()
        .filter(|l| l.trim_start().starts_with("<DataSet"))
        .filter_map(|l| {
            Some((
                attr(l, "timestep")?.parse().ok()?,
                attr(l, "file")?,
                attr(l, "part")?.parse().ok()?,
            ))
        })
        .collect()
}

/// Sectors as their core polyhedra, one polygon per face.
fn sectors(e: &Engine) -> DataSet {
    let b = e.bodies();
    let fragments = e.fragment_labels();
    let mut broken_cluster =
        vec![false; b.cluster.iter().map(|&c| c as usize + 1).max().unwrap_or(0)];
    for f in e.interfaces().iter().filter(|f| !f.holds()) {
        broken_cluster[b.cluster[f.a as usize] as usize] = true;
    }
    let (mut points, mut connectivity, mut offsets, mut types) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut sector, mut cluster, mut fragment, mut intact, mut velocity) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for i in 0..b.len() {
        let shape = &e.shapes()[b.shape[i] as usize];
        let first = points.len() as u64;
        points.extend(
            shape
                .vertices
                .iter()
                .map(|&v| b.position[i] + b.orientation[i] * v),
        );
        for f in &shape.faces {
            connectivity.extend(f.vertices.iter().map(|&v| first + v as u64));
            offsets.push(connectivity.len() as u64);
            types.push(if f.vertices.len() == 4 {
                CellType::Quad
            } else {
                CellType::Polygon
            });
            sector.push(i as i32);
            cluster.push(b.cluster[i] as i32);
            fragment.push(fragments[i] as i32);
            intact.push(i32::from(!broken_cluster[b.cluster[i] as usize]));
            velocity.extend(b.velocity[i].to_array());
        }
    }
    DataSet::inline(UnstructuredGridPiece {
        points: flat(&points).into(),
        cells: Cells {
            cell_verts: VertexNumbers::XML {
                connectivity,
                offsets,
            },
            types,
        },
        data: Attributes {
            point: Vec::new(),
            cell: vec![
                Attribute::scalars("sector", 1).with_data(sector),
                Attribute::scalars("cluster", 1).with_data(cluster),
                Attribute::scalars("fragment", 1).with_data(fragment),
                Attribute::scalars("cluster_intact", 1).with_data(intact),
                Attribute::vectors("velocity").with_data(velocity),
            ],
        },
    })
}

/// Links, contacts and wall contacts as lines.
fn interactions(e: &Engine) -> DataSet {
    let b = e.bodies();
    let vertex = |i: u32, v: u16| {
        let i = i as usize;
        b.position[i] + b.orientation[i] * e.shapes()[b.shape[i] as usize].vertices[v as usize]
    };
    let (mut points, mut kind, mut normal, mut tangential, mut phi) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for l in e.links() {
        points.extend([vertex(l.a, l.va), vertex(l.b, l.vb)]);
        kind.push(0i32);
        // f_I = -k_I d_I of the paper: positive in compression, like the contacts' normal force.
        normal.push(l.normal_force);
        tangential.push(l.tangential.length());
        phi.push(l.yield_value);
    }
    // Contacts: the normal part of the force, the tangential spring, no yield function.
    let mut contact = |ends: [DVec3; 2], k: i32, force: DVec3, t: DVec3| {
        points.extend(ends);
        kind.push(k);
        let t = t.length();
        normal.push((force.length_squared() - t * t).max(0.0).sqrt());
        tangential.push(t);
        phi.push(0.0);
    };
    for c in e.contacts().iter().filter(|c| c.overlap > 0.0) {
        let ends = [b.position[c.a as usize], b.position[c.b as usize]];
        contact(ends, 1, c.force, c.tangential);
    }
    for c in e.wall_contacts().iter().filter(|c| c.overlap > 0.0) {
        contact(
            [b.position[c.body as usize], c.point],
            2,
            c.force,
            c.tangential,
        );
    }
    let n = kind.len() as u64;
    DataSet::inline(PolyDataPiece {
        points: flat(&points).into(),
        verts: None,
        lines: Some(VertexNumbers::XML {
            connectivity: (0..2 * n).collect(),
            offsets: (1..=n).map(|k| 2 * k).collect(),
        }),
        polys: None,
        strips: None,
        data: Attributes {
            point: Vec::new(),
            cell: vec![
                Attribute::scalars("kind", 1).with_data(kind),
                Attribute::scalars("normal_force", 1).with_data(normal),
                Attribute::scalars("tangential_force", 1).with_data(tangential),
                Attribute::scalars("yield_value", 1).with_data(phi),
            ],
        },
    })
}

/// Walls as polygons around the sectors.
fn walls(e: &Engine) -> DataSet {
    let b = e.bodies();
    let n = b.len().max(1) as f64;
    let centre = b.position.iter().copied().sum::<DVec3>() / n;
    let reach = b
        .position
        .iter()
        .map(|p| (*p - centre).length())
        .fold(0.0, f64::max)
        * 1.2
        + 1e-3;
    let (mut points, mut connectivity, mut offsets, mut wall) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut polygon = |corners: &[DVec3], w: usize, points: &mut Vec<DVec3>| {
        let first = points.len() as u64;
        points.extend_from_slice(corners);
        connectivity.extend((0..corners.len() as u64).map(|k| first + k));
        offsets.push(connectivity.len() as u64);
        wall.push(w as i32);
    };
    for (w, wl) in e.walls().iter().enumerate() {
        match wl.shape {
            WallShape::Plane { normal } => {
                let c = centre - normal * (centre - wl.position).dot(normal);
                let u = normal.any_orthonormal_vector();
                let v = normal.cross(u);
                let corners = [
                    c + (u + v) * reach,
                    c + (v - u) * reach,
                    c - (u + v) * reach,
                    c + (u - v) * reach,
                ];
                polygon(&corners, w, &mut points);
            }
            WallShape::CylinderInside { axis, radius } => {
                let along = |p: DVec3| (p - wl.position).dot(axis);
                let lo = b
                    .position
                    .iter()
                    .map(|&p| along(p))
                    .fold(f64::INFINITY, f64::min)
                    - radius * 0.1;
                let hi = b
                    .position
                    .iter()
                    .map(|&p| along(p))
                    .fold(f64::NEG_INFINITY, f64::max)
                    + radius * 0.1;
                let (lo, hi) = if lo.is_finite() {
                    (lo, hi)
                } else {
                    (0.0, radius)
                };
                let u = axis.any_orthonormal_vector();
                let v = axis.cross(u);
                let at = |k: usize, h: f64| {
                    let a = 2.0 * std::f64::consts::PI * k as f64 / CYLINDER_FACETS as f64;
                    wl.position + axis * h + (u * a.cos() + v * a.sin()) * radius
                };
                for k in 0..CYLINDER_FACETS {
                    polygon(
                        &[at(k, lo), at(k + 1, lo), at(k + 1, hi), at(k, hi)],
                        w,
                        &mut points,
                    );
                }
            }
        }
    }
    DataSet::inline(PolyDataPiece {
        points: flat(&points).into(),
        verts: None,
        lines: None,
        polys: Some(VertexNumbers::XML {
            connectivity,
            offsets,
        }),
        strips: None,
        data: Attributes {
            point: Vec::new(),
            cell: vec![Attribute::scalars("wall", 1).with_data(wall)],
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collections_are_read_back() {
        let text = "<DataSet timestep=\"1e-3\" group=\"\" part=\"0\" file=\"vtk/a_00000.vtu\"/>\n<DataSet timestep=\"1e-3\" group=\"\" part=\"1\" file=\"vtk/b.vtp\"/>";
        let e = parse_collection(text);
        assert_eq!(
            e,
            vec![
                (1e-3, "vtk/a_00000.vtu".into(), 0),
                (1e-3, "vtk/b.vtp".into(), 1)
            ]
        );
    }
}
