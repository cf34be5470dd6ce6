//! Rockable shape libraries (`.shp`): blocks `<` ... `>` of keyword lines, one block per shape.
//!
//! Keys read: `name`, `radius`, `isSurface`, `preCompDone y|n`, `nv` + vertices, `ne` + edges, `nf` + faces
//! (count then vertex indices), `obb.extent|e1|e2|e3|center`, `volume`, `I/m`, `position`, `orientation`,
//! `MCnstep`, `OBBtreeLevel`, `fibObbOption`. Vertices are in the shape's frame: its origin is the centre of mass and its axes are
//! principal (the native code trusts this when `preCompDone y`); `I/m` holds the principal moments over
//! the mass, m^2. Any other key is an error naming the line.

use super::RockableError;
use super::tokens::Tokens;
use std::fmt::Write as _;
use std::path::Path;

/// The oriented bounding box of a shape, as the native code stores it.
#[derive(Clone, Debug, PartialEq)]
pub struct Obb {
    /// Half-extents along e1, e2, e3, m.
    pub extent: [f64; 3],
    /// Axes.
    pub axes: [[f64; 3]; 3],
    /// Centre, m.
    pub center: [f64; 3],
}

/// One shape of a library.
#[derive(Clone, Debug, PartialEq)]
pub struct RockableShape {
    /// Name the particles refer to.
    pub name: String,
    /// Sphere (Minkowski) radius, m.
    pub radius: f64,
    /// A surface (plate, mould), not a solid.
    pub is_surface: bool,
    /// Mass properties and OBB are given (`preCompDone y`).
    pub precomputed: bool,
    /// Core vertices, m.
    pub vertices: Vec<[f64; 3]>,
    /// Edges as vertex pairs.
    pub edges: Vec<[usize; 2]>,
    /// Faces as vertex loops.
    pub faces: Vec<Vec<usize>>,
    /// Bounding box, when given.
    pub obb: Option<Obb>,
    /// Volume, m^3, when given.
    pub volume: Option<f64>,
    /// Principal moments of inertia over the mass, m^2, when given.
    pub inertia_per_mass: Option<[f64; 3]>,
    /// Where the shape's frame sat in the frame it was built in (informative), m.
    pub position: Option<[f64; 3]>,
    /// Orientation of the shape's frame in the frame it was built in (w, x, y, z; informative).
    pub orientation: Option<[f64; 4]>,
    /// Monte-Carlo steps used for the mass properties (informative).
    pub mc_steps: Option<u64>,
    /// `OBBtreeLevel` and `fibObbOption`, which the native code writes in every shape it saves
    /// (informative, kept to be written back).
    pub obb_options: Vec<(String, u64)>,
}

impl RockableShape {
    fn empty(name: String) -> Self {
        Self {
            name,
            radius: f64::NAN,
            is_surface: false,
            precomputed: false,
            vertices: Vec::new(),
            edges: Vec::new(),
            faces: Vec::new(),
            obb: None,
            volume: None,
            inertia_per_mass: None,
            position: None,
            orientation: None,
            mc_steps: None,
            obb_options: Vec::new(),
        }
    }
}

/// Reads a shape library.
pub fn read_shapes(path: &Path) -> Result<Vec<RockableShape>, RockableError> {
    parse_shapes(&mut Tokens::read(path)?)
}

/// Parses a shape library from its tokens.
pub fn parse_shapes(t: &mut Tokens) -> Result<Vec<RockableShape>, RockableError> {
    let mut shapes = Vec::new();
    while let Some(open) = t.next_token() {
        if open.text != "<" {
            return Err(t.error_at(
                open.line,
                format!("expected '<' opening a shape block, found '{}'", open.text),
            ));
        }
        let shape = parse_block(t, open.line)?;
        if shapes.iter().any(|s: &RockableShape| s.name == shape.name) {
            return Err(t.error_at(
                open.line,
                format!("shape '{}' is defined twice", shape.name),
            ));
        }
        shapes.push(shape);
    }
    if shapes.is_empty() {
        return Err(t.error_at(t.line(), "no shape block in the file"));
    }
    Ok(shapes)
}

fn parse_block(t: &mut Tokens, open_line: usize) -> Result<RockableShape, RockableError> {
    let mut s = RockableShape::empty(String::new());
    let mut obb = ObbKeys::default();
    loop {
        let Some(key) = t.next_token() else {
            return Err(t.error_at(
                open_line,
                format!(
                    "the shape block '{}' opened here is not closed by '>' (truncated file?)",
                    s.name
                ),
            ));
        };
        let line = key.line;
        match key.text.as_str() {
            ">" => break,
            "name" => s.name = t.expect("the shape name")?.text,
            "radius" => s.radius = t.number("radius")?,
            "isSurface" => s.is_surface = true,
            "preCompDone" => {
                let v = t.expect("y or n after preCompDone")?;
                s.precomputed = match v.text.as_str() {
                    "y" => true,
                    "n" => false,
                    other => {
                        return Err(t.error_at(
                            v.line,
                            format!("preCompDone must be y or n, found '{other}'"),
                        ));
                    }
                }
            }
            "nv" => {
                let n = t.count("the vertex count nv")?;
                s.vertices = (0..n)
                    .map(|_| t.vec3(&format!("a vertex coordinate (nv = {n})")))
                    .collect::<Result<_, _>>()?;
            }
            "ne" => {
                let n = t.count("the edge count ne")?;
                s.edges = (0..n)
                    .map(|_| {
                        Ok([
                            t.count(&format!("an edge vertex (ne = {n})"))?,
                            t.count(&format!("an edge vertex (ne = {n})"))?,
                        ])
                    })
                    .collect::<Result<_, RockableError>>()?;
            }
            "nf" => {
                let n = t.count("the face count nf")?;
                s.faces = (0..n)
                    .map(|_| {
                        let k = t.count(&format!("a face's vertex count (nf = {n})"))?;
                        (0..k)
                            .map(|_| t.count(&format!("a face vertex (nf = {n})")))
                            .collect()
                    })
                    .collect::<Result<_, RockableError>>()?;
            }
            "obb.extent" => obb.extent = Some(t.vec3("obb.extent")?),
            "obb.e1" => obb.e1 = Some(t.vec3("obb.e1")?),
            "obb.e2" => obb.e2 = Some(t.vec3("obb.e2")?),
            "obb.e3" => obb.e3 = Some(t.vec3("obb.e3")?),
            "obb.center" => obb.center = Some(t.vec3("obb.center")?),
            "volume" => s.volume = Some(t.number("volume")?),
            "I/m" => s.inertia_per_mass = Some(t.vec3("I/m")?),
            "position" => s.position = Some(t.vec3("position")?),
            "orientation" => {
                let [w, x, y] = t.vec3("orientation")?;
                s.orientation = Some([w, x, y, t.number("orientation")?]);
            }
            "MCnstep" => s.mc_steps = Some(t.count("MCnstep")? as u64),
            "OBBtreeLevel" | "fibObbOption" => {
                let v = t.count(&key.text)? as u64;
                s.obb_options.push((key.text.clone(), v));
            }
            other => {
                return Err(t.error_at(
                    line,
                    format!("unknown key '{other}' in shape block '{}'", s.name),
                ));
            }
        }
    }
    checked_block(t, open_line, s, obb)
}

/// The `obb.*` keys of a shape block, each given or not.
#[derive(Default)]
struct ObbKeys {
    extent: Option<[f64; 3]>,
    e1: Option<[f64; 3]>,
    e2: Option<[f64; 3]>,
    e3: Option<[f64; 3]>,
    center: Option<[f64; 3]>,
}

/// Shape `s` as its block (opened at `open_line`) gave it, checked whole: a name, a radius, vertices
/// that every edge and face refers to, a complete OBB or none, and the mass data preCompDone promises.
fn checked_block(
    t: &Tokens,
    open_line: usize,
    mut s: RockableShape,
    obb: ObbKeys,
) -> Result<RockableShape, RockableError> {
    let err = |m: String| t.error_at(open_line, format!("shape '{}': {m}", s.name));
    if s.name.is_empty() {
        return Err(err("the block has no name".into()));
    }
    if !(s.radius > 0.0) {
        return Err(err("radius is missing or not positive".into()));
    }
    if s.vertices.is_empty() {
        return Err(err("no vertices (nv)".into()));
    }
    let nv = s.vertices.len();
    if s.edges
        .iter()
        .flatten()
        .chain(s.faces.iter().flatten())
        .any(|&i| i >= nv)
    {
        return Err(err(format!(
            "an edge or face refers to a vertex beyond the {nv} vertices"
        )));
    }
    s.obb = match (obb.extent, obb.e1, obb.e2, obb.e3, obb.center) {
        (Some(extent), Some(a), Some(b), Some(c), Some(center)) => Some(Obb {
            extent,
            axes: [a, b, c],
            center,
        }),
        (None, None, None, None, None) => None,
        _ => {
            return Err(err(
                "the OBB is incomplete: give obb.extent, obb.e1, obb.e2, obb.e3 and obb.center"
                    .into(),
            ));
        }
    };
    if s.precomputed && (s.volume.is_none() || s.inertia_per_mass.is_none()) {
        return Err(err("preCompDone y but volume or I/m is missing".into()));
    }
    if let Some(v) = s.volume.filter(|v| !(*v > 0.0)) {
        return Err(err(format!("volume = {v} must be positive")));
    }
    Ok(s)
}

/// Writes a shape library (numbers in shortest round-trip form, so reading it back is exact).
pub fn write_shapes(path: &Path, shapes: &[RockableShape]) -> Result<(), RockableError> {
    std::fs::write(path, format_shapes(shapes)).map_err(|e| RockableError {
        path: path.to_path_buf(),
        line: None,
        message: format!("cannot write: {e}"),
    })
}

fn v3(v: &[f64; 3]) -> String {
    format!("{:e} {:e} {:e}", v[0], v[1], v[2])
}

/// The text of a shape library.
pub fn format_shapes(shapes: &[RockableShape]) -> String {
    let mut o = String::new();
    for s in shapes {
        let _ = writeln!(o, "<\nname {}\nradius {:e}", s.name, s.radius);
        if s.is_surface {
            o.push_str("isSurface\n");
        }
        let _ = writeln!(o, "preCompDone {}", if s.precomputed { "y" } else { "n" });
        let _ = writeln!(o, "nv {}", s.vertices.len());
        for v in &s.vertices {
            let _ = writeln!(o, "{}", v3(v));
        }
        let _ = writeln!(o, "ne {}", s.edges.len());
        for e in &s.edges {
            let _ = writeln!(o, "{} {}", e[0], e[1]);
        }
        let _ = writeln!(o, "nf {}", s.faces.len());
        for f in &s.faces {
            let idx: Vec<String> = f.iter().map(|i| i.to_string()).collect();
            let _ = writeln!(o, "{} {}", f.len(), idx.join(" "));
        }
        if let Some(b) = &s.obb {
            let _ = writeln!(o, "obb.extent {}", v3(&b.extent));
            for (k, a) in b.axes.iter().enumerate() {
                let _ = writeln!(o, "obb.e{} {}", k + 1, v3(a));
            }
            let _ = writeln!(o, "obb.center {}", v3(&b.center));
        }
        if let Some(v) = s.volume {
            let _ = writeln!(o, "volume {v:e}");
        }
        if let Some(i) = &s.inertia_per_mass {
            let _ = writeln!(o, "I/m {}", v3(i));
        }
        if let Some(p) = &s.position {
            let _ = writeln!(o, "position {}", v3(p));
        }
        if let Some(q) = &s.orientation {
            let _ = writeln!(o, "orientation {:e} {:e} {:e} {:e}", q[0], q[1], q[2], q[3]);
        }
        if let Some(n) = s.mc_steps {
            let _ = writeln!(o, "MCnstep {n}");
        }
        for (k, v) in &s.obb_options {
            let _ = writeln!(o, "{k} {v}");
        }
        o.push_str(">\n");
    }
    o
}
