//! Rockable configuration files (`input.txt`, `conf<N>`): a `Rockable dd-mm-yyyy` header, then keyword
//! records (options, per-group law tables) and the blocks `Particles N`, `Interactions N`,
//! `Interfaces N`, one record per line.
//!
//! Records of the blocks, as the native code writes them:
//! - particle: `name group cluster homothety pos(3) vel(3) acc(3) Q(w x y z) vrot(3) arot(3)`;
//! - interaction: `i j type isub jsub n(3) dn pos(3) vel(3) fn ft(3) mom(3) damp` (type 0 vertex-vertex,
//!   1 vertex-edge, 2 vertex-face, 3 edge-edge; n points from j to i);
//! - interface (a glued pair of a cluster): `i j nlinks dn0 (type isub jsub) x nlinks`.
//!
//! Unknown keywords, short or long records, counts that do not match the records and non-finite numbers
//! are errors naming the file and line.

use super::RockableError;
use super::tokens::{Token, Tokens};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Options: keyword and number of values. `true` marks numeric values.
const OPTIONS: &[(&str, usize, bool)] = &[
    ("t", 1, true),
    ("tmax", 1, true),
    ("dt", 1, true),
    ("interVerlet", 1, true),
    ("interConf", 1, true),
    ("DVerlet", 1, true),
    ("dVerlet", 1, true),
    ("dynamicUpdateNL", 1, true),
    ("dispUpdateNL", 1, true),
    ("angleUpdateNL", 1, true),
    ("numericalDampingCoeff", 1, true),
    ("VelocityBarrier", 1, true),
    ("AngularVelocityBarrier", 1, true),
    ("VelocityBarrierExponent", 1, true),
    ("AngularVelocityBarrierExponent", 1, true),
    ("ParamsInInterfaces", 1, true),
    ("iconf", 1, true),
    ("nDriven", 1, true),
    ("precision", 1, true),
    ("boxForLinkCellsOpt", 1, true),
    ("stickVerticesInClusters", 1, true),
    ("gravity", 3, true),
    ("cellMinSizes", 3, true),
    ("forceLaw", 1, false),
    ("AddOrRemoveInteractions", 1, false),
    ("Integrator", 1, false),
    ("UpdateNL", 1, false),
    ("parallel_mode", 1, false),
    ("ContactPartnership", 1, false),
    ("shapeFile", 1, false),
];

/// Law tables given per pair of groups (`key g1 g2 value`).
pub const LAW_KEYS: &[&str] = &[
    "knContact",
    "en2Contact",
    "ktContact",
    "muContact",
    "krContact",
    "murContact",
    "knInnerBond",
    "ktInnerBond",
    "krInnerBond",
    "en2InnerBond",
    "fn0InnerBond",
    "ft0InnerBond",
    "mom0InnerBond",
    "powInnerBond",
    "knOuterBond",
    "ktOuterBond",
    "krOuterBond",
    "en2OuterBond",
    "fn0OuterBond",
    "ft0OuterBond",
    "mom0OuterBond",
    "powOuterBond",
];

const PARTICLE_VALUES: usize = 23;
/// The comment line the native code writes above the particle records.
const PARTICLE_HEADER: &str = "#name group cluster homothety pos.x pos.y pos.z vel.x vel.y vel.z acc.x acc.y acc.z Q.w Q.x Q.y Q.z vrot.x vrot.y vrot.z arot.x arot.y arot.z";
const INTERACTION_VALUES: usize = 23;

/// One particle record.
#[derive(Clone, Debug, PartialEq)]
pub struct Particle {
    /// Shape name.
    pub shape: String,
    /// Group (selects the law tables).
    pub group: u32,
    /// Cluster id: particles of one cluster with the same id are glued by inner bonds.
    pub cluster: u32,
    /// Scale factor of the shape.
    pub homothety: f64,
    /// Position of the shape's origin (its centre of mass), m.
    pub position: [f64; 3],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Acceleration, m/s^2.
    pub acceleration: [f64; 3],
    /// Orientation, shape frame to world (w, x, y, z).
    pub orientation: [f64; 4],
    /// Angular velocity, world frame, rad/s.
    pub angular_velocity: [f64; 3],
    /// Angular acceleration, rad/s^2.
    pub angular_acceleration: [f64; 3],
    /// Line in the file.
    pub line: usize,
}

/// One interaction record (a bond or a contact).
#[derive(Clone, Debug, PartialEq)]
pub struct Interaction {
    /// First particle.
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// 0 vertex-vertex, 1 vertex-edge, 2 vertex-face, 3 edge-edge.
    pub kind: u32,
    /// Sub-element of i.
    pub isub: usize,
    /// Sub-element of j.
    pub jsub: usize,
    /// Unit normal, from j to i.
    pub normal: [f64; 3],
    /// Normal distance, m (negative in overlap).
    pub dn: f64,
    /// Contact point, m.
    pub position: [f64; 3],
    /// Relative velocity, m/s.
    pub velocity: [f64; 3],
    /// Normal force, N (positive in compression).
    pub normal_force: f64,
    /// Tangential force, N.
    pub tangential_force: [f64; 3],
    /// Moment, N m.
    pub moment: [f64; 3],
    /// Normal viscous coefficient, N s/m.
    pub damping: f64,
    /// Line in the file.
    pub line: usize,
}

/// One glued interface: the vertex pairs bonding particles i and j.
#[derive(Clone, Debug, PartialEq)]
pub struct Interface {
    /// First particle.
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// Reference distance of the bonds, m.
    pub dn0: f64,
    /// Bonds: (type, isub, jsub).
    pub links: Vec<(u32, usize, usize)>,
    /// Line in the file.
    pub line: usize,
}

/// A configuration file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RockableConf {
    /// Date of the header (dd-mm-yyyy).
    pub date: String,
    /// Options in file order: keyword, values, line.
    pub options: Vec<(String, Vec<String>, usize)>,
    /// Density per group, kg/m^3.
    pub densities: BTreeMap<u32, f64>,
    /// Law tables: (keyword, g1, g2) with g1 <= g2.
    pub laws: BTreeMap<(String, u32, u32), f64>,
    /// Particles (the first `nDriven` are driven bodies).
    pub particles: Vec<Particle>,
    /// Interactions.
    pub interactions: Vec<Interaction>,
    /// Glued interfaces.
    pub interfaces: Vec<Interface>,
    /// Comment lines (from `#`), in file order.
    pub comments: Vec<String>,
}

impl RockableConf {
    /// The values of an option.
    pub fn option(&self, key: &str) -> Option<&[String]> {
        self.options
            .iter()
            .rev()
            .find(|(k, _, _)| k == key)
            .map(|(_, v, _)| v.as_slice())
    }

    /// A numeric option (validated on reading).
    pub fn number(&self, key: &str) -> Option<f64> {
        self.option(key).and_then(|v| v[0].parse().ok())
    }

    /// Sets an option, replacing an earlier value.
    pub fn set_option(&mut self, key: &str, values: &[String]) {
        self.options.retain(|(k, _, _)| k != key);
        self.options.push((key.to_string(), values.to_vec(), 0));
    }

    /// A law table entry for a pair of groups, in either order.
    pub fn law(&self, key: &str, g1: u32, g2: u32) -> Option<f64> {
        self.laws
            .get(&(key.to_string(), g1.min(g2), g1.max(g2)))
            .copied()
    }

    /// Number of driven bodies (`nDriven`, default 0).
    pub fn n_driven(&self) -> usize {
        self.number("nDriven").map_or(0, |v| v as usize)
    }
}

/// Reads a configuration file.
pub fn read_conf(path: &Path) -> Result<RockableConf, RockableError> {
    parse_conf(&mut Tokens::read(path)?)
}

fn is_keyword(text: &str) -> bool {
    OPTIONS.iter().any(|(k, _, _)| *k == text)
        || LAW_KEYS.contains(&text)
        || matches!(
            text,
            "density" | "Particles" | "Interactions" | "Interfaces"
        )
}

/// Parses a configuration file from its tokens.
pub fn parse_conf(t: &mut Tokens) -> Result<RockableConf, RockableError> {
    let mut conf = RockableConf {
        comments: t.comments().iter().map(|c| c.text.clone()).collect(),
        ..RockableConf::default()
    };
    let head = t.expect("the header 'Rockable dd-mm-yyyy'")?;
    if head.text != "Rockable" {
        return Err(t.error_at(
            head.line,
            format!(
                "not a Rockable configuration: the first word is '{}', expected 'Rockable dd-mm-yyyy'",
                head.text
            ),
        ));
    }
    let date = t.expect("the header date")?;
    let ok_date = date.text.len() == 10
        && date.text.char_indices().all(|(k, c)| {
            if k == 2 || k == 5 {
                c == '-'
            } else {
                c.is_ascii_digit()
            }
        });
    if !ok_date {
        return Err(t.error_at(
            date.line,
            format!("header date '{}' is not dd-mm-yyyy", date.text),
        ));
    }
    conf.date = date.text;
    while let Some(key) = t.next_token() {
        let line = key.line;
        let k = key.text.as_str();
        if let Some(&(_, n, numeric)) = OPTIONS.iter().find(|(name, _, _)| *name == k) {
            let mut values = Vec::with_capacity(n);
            for _ in 0..n {
                if numeric {
                    let tok = t.peek().cloned();
                    t.number(k)?;
                    values.push(tok.expect("a number was read").text);
                } else {
                    values.push(t.expect(k)?.text);
                }
            }
            conf.options.push((k.to_string(), values, line));
        } else if k == "density" {
            let g = t.count("the group of density")? as u32;
            conf.densities.insert(g, t.number("density")?);
        } else if LAW_KEYS.contains(&k) {
            let g1 = t.count(&format!("the first group of {k}"))? as u32;
            let g2 = t.count(&format!("the second group of {k}"))? as u32;
            let v = t.number(k)?;
            conf.laws.insert((k.to_string(), g1.min(g2), g1.max(g2)), v);
        } else if k == "Particles" {
            let n = t.count("the number of particles")?;
            conf.particles = block(t, n, line, "Particles", parse_particle)?;
        } else if k == "Interactions" {
            let n = t.count("the number of interactions")?;
            conf.interactions = block(t, n, line, "Interactions", parse_interaction)?;
        } else if k == "Interfaces" {
            if conf.number("ParamsInInterfaces").is_some_and(|v| v != 0.0) {
                return Err(t.error_at(
                    line,
                    "ParamsInInterfaces 1 (bond parameters per interface) is not read: only ParamsInInterfaces 0, the laws of the group tables",
                ));
            }
            let n = t.count("the number of interfaces")?;
            conf.interfaces = block(t, n, line, "Interfaces", parse_interface)?;
        } else if k.parse::<f64>().is_ok() {
            return Err(t.error_at(
                line,
                format!("a record where a keyword is expected: the block before it has more records than it announces ('{k}')"),
            ));
        } else {
            return Err(t.error_at(line, format!("unknown keyword '{k}'")));
        }
    }
    check_indices(t, &conf)?;
    Ok(conf)
}

/// Reads `n` one-line records after the block keyword at `line`.
fn block<T>(
    t: &mut Tokens,
    n: usize,
    line: usize,
    name: &str,
    parse: fn(&Tokens, &[Token]) -> Result<T, RockableError>,
) -> Result<Vec<T>, RockableError> {
    // Each record takes at least one token: no more than the file's rest can follow.
    let mut out = Vec::with_capacity(n.min(t.remaining()));
    for k in 0..n {
        let short = |t: &Tokens, at: usize| {
            t.error_at(
                at,
                format!("{name} {n} announced at line {line}, but only {k} records follow"),
            )
        };
        match t.peek() {
            None => return Err(short(t, t.line())),
            Some(tok) if is_keyword(&tok.text) => return Err(short(t, tok.line)),
            Some(_) => {}
        }
        let rec = t.line_tokens();
        out.push(parse(t, &rec)?);
    }
    Ok(out)
}

fn values(t: &Tokens, rec: &[Token], from: usize, what: &str) -> Result<Vec<f64>, RockableError> {
    let what = format!("a {what} value");
    rec[from..].iter().map(|tok| t.finite(tok, &what)).collect()
}

fn index(t: &Tokens, tok: &Token, what: &str) -> Result<usize, RockableError> {
    tok.text.parse::<usize>().map_err(|_| {
        t.error_at(
            tok.line,
            format!(
                "{what} must be a non-negative integer, found '{}'",
                tok.text
            ),
        )
    })
}

fn arity(t: &Tokens, rec: &[Token], n: usize, what: &str) -> Result<(), RockableError> {
    if rec.len() != n {
        return Err(t.error_at(
            rec[0].line,
            format!("{what} record has {} values, expected {n}", rec.len()),
        ));
    }
    Ok(())
}

fn parse_particle(t: &Tokens, rec: &[Token]) -> Result<Particle, RockableError> {
    arity(t, rec, PARTICLE_VALUES, "particle")?;
    let group = index(t, &rec[1], "particle group")? as u32;
    let cluster = index(t, &rec[2], "particle cluster")? as u32;
    let v = values(t, rec, 3, "particle")?;
    let a3 = |k: usize| [v[k], v[k + 1], v[k + 2]];
    Ok(Particle {
        shape: rec[0].text.clone(),
        group,
        cluster,
        homothety: v[0],
        position: a3(1),
        velocity: a3(4),
        acceleration: a3(7),
        orientation: [v[10], v[11], v[12], v[13]],
        angular_velocity: a3(14),
        angular_acceleration: a3(17),
        line: rec[0].line,
    })
}

fn parse_interaction(t: &Tokens, rec: &[Token]) -> Result<Interaction, RockableError> {
    arity(t, rec, INTERACTION_VALUES, "interaction")?;
    let i = index(t, &rec[0], "interaction i")?;
    let j = index(t, &rec[1], "interaction j")?;
    let kind = index(t, &rec[2], "interaction type")? as u32;
    if kind > 3 {
        return Err(t.error_at(
            rec[2].line,
            format!("interaction type {kind} is not 0, 1, 2 or 3"),
        ));
    }
    let isub = index(t, &rec[3], "interaction isub")?;
    let jsub = index(t, &rec[4], "interaction jsub")?;
    let v = values(t, rec, 5, "interaction")?;
    let a3 = |k: usize| [v[k], v[k + 1], v[k + 2]];
    Ok(Interaction {
        i,
        j,
        kind,
        isub,
        jsub,
        normal: a3(0),
        dn: v[3],
        position: a3(4),
        velocity: a3(7),
        normal_force: v[10],
        tangential_force: a3(11),
        moment: a3(14),
        damping: v[17],
        line: rec[0].line,
    })
}

fn parse_interface(t: &Tokens, rec: &[Token]) -> Result<Interface, RockableError> {
    if rec.len() < 4 {
        return Err(t.error_at(
            rec[0].line,
            format!(
                "interface record has {} values, expected i j nlinks dn0 and 3 per link",
                rec.len()
            ),
        ));
    }
    let i = index(t, &rec[0], "interface i")?;
    let j = index(t, &rec[1], "interface j")?;
    let n = index(t, &rec[2], "interface link count")?;
    arity(t, rec, 4 + 3 * n, &format!("interface with {n} links"))?;
    let dn0 = values(t, &rec[..4], 3, "interface dn0")?[0];
    let mut links = Vec::with_capacity(n);
    for k in 0..n {
        let f = |m: usize, what: &str| index(t, &rec[4 + 3 * k + m], what);
        links.push((
            f(0, "link type")? as u32,
            f(1, "link isub")?,
            f(2, "link jsub")?,
        ));
    }
    Ok(Interface {
        i,
        j,
        dn0,
        links,
        line: rec[0].line,
    })
}

fn check_indices(t: &Tokens, conf: &RockableConf) -> Result<(), RockableError> {
    let n = conf.particles.len();
    let bad = |line: usize, i: usize, j: usize| {
        t.error_at(
            line,
            format!(
                "refers to particle {} but the file has {n} particles (0..{n})",
                i.max(j)
            ),
        )
    };
    for r in &conf.interactions {
        if r.i >= n || r.j >= n {
            return Err(bad(r.line, r.i, r.j));
        }
    }
    for r in &conf.interfaces {
        if r.i >= n || r.j >= n {
            return Err(bad(r.line, r.i, r.j));
        }
    }
    if conf.n_driven() > n {
        return Err(t.error_at(
            t.line(),
            format!("nDriven = {} exceeds the {n} particles", conf.n_driven()),
        ));
    }
    Ok(())
}

fn v3(v: &[f64; 3]) -> String {
    format!("{:e} {:e} {:e}", v[0], v[1], v[2])
}

/// The text of a configuration (numbers in shortest round-trip form, so reading it back is exact).
pub fn format_conf(c: &RockableConf) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "Rockable {}", c.date);
    // The particle header below is written anew; other comments are kept.
    for line in c.comments.iter().filter(|l| *l != PARTICLE_HEADER) {
        let _ = writeln!(o, "{line}");
    }
    for (k, v, _) in &c.options {
        let _ = writeln!(o, "{k} {}", v.join(" "));
    }
    for (g, d) in &c.densities {
        let _ = writeln!(o, "density {g} {d:e}");
    }
    for ((k, g1, g2), v) in &c.laws {
        let _ = writeln!(o, "{k} {g1} {g2} {v:e}");
    }
    let _ = writeln!(o, "Particles {}", c.particles.len());
    let _ = writeln!(o, "{PARTICLE_HEADER}");
    for p in &c.particles {
        let q = p.orientation;
        let _ = writeln!(
            o,
            "{} {} {} {:e} {} {} {} {:e} {:e} {:e} {:e} {} {}",
            p.shape,
            p.group,
            p.cluster,
            p.homothety,
            v3(&p.position),
            v3(&p.velocity),
            v3(&p.acceleration),
            q[0],
            q[1],
            q[2],
            q[3],
            v3(&p.angular_velocity),
            v3(&p.angular_acceleration)
        );
    }
    let _ = writeln!(o, "Interactions {}", c.interactions.len());
    for r in &c.interactions {
        let _ = writeln!(
            o,
            "{} {} {} {} {} {} {:e} {} {} {:e} {} {} {:e}",
            r.i,
            r.j,
            r.kind,
            r.isub,
            r.jsub,
            v3(&r.normal),
            r.dn,
            v3(&r.position),
            v3(&r.velocity),
            r.normal_force,
            v3(&r.tangential_force),
            v3(&r.moment),
            r.damping
        );
    }
    let _ = writeln!(o, "Interfaces {}", c.interfaces.len());
    for r in &c.interfaces {
        let links: Vec<String> = r
            .links
            .iter()
            .map(|(k, a, b)| format!("{k} {a} {b}"))
            .collect();
        let _ = writeln!(
            o,
            "{} {} {} {:e} {}",
            r.i,
            r.j,
            r.links.len(),
            r.dn0,
            links.join(" ")
        );
    }
    o
}
