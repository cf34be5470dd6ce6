//! The `find-shells` config: the shell looked for, the search tube, the acceptance threshold, the zone
//! of interest and the seed search. Lengths in m; every key is optional except the shell's dimensions,
//! which have the paper's oedometer shell as default.

use crate::config::{non_negative, positive};
use crate::geometry::tube::shell_length;
use serde::{Deserialize, Serialize};

/// The most search points around a ring or ring stations along the axis (the paper's 18 and 30): the
/// search tube's points are made for every candidate, so a count far above is a typo, not precision.
pub const MAX_SEARCH_POINTS: usize = 1000;
/// The most directions sampled around a candidate centre (default 400).
pub const MAX_SPHERE_POINTS: usize = 100_000;
/// The most passes of the wall fit (default 4; it converges in a few).
pub const MAX_FIT_PASSES: usize = 100;

/// Requires a count of the config at most `max` (docs/config.md, `find-shells`).
fn count_at_most(name: &str, v: usize, max: usize) -> Result<(), String> {
    if v <= max {
        Ok(())
    } else {
        Err(format!(
            "{name} = {v} is beyond {max}: a count that large makes every candidate's search allocate and take far longer without finding more"
        ))
    }
}

/// The shell looked for (`[shell]`), m.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ShellShape {
    /// Outer diameter, m.
    pub outer_diameter: f64,
    /// Wall thickness, m.
    pub wall_thickness: f64,
    /// Length along the axis, m.
    pub length: f64,
}

impl Default for ShellShape {
    /// The paper's oedometer shell: 17 mm x 17 mm, wall 2.4 mm.
    fn default() -> Self {
        Self {
            outer_diameter: 0.017,
            wall_thickness: 0.0024,
            length: 0.017,
        }
    }
}

impl ShellShape {
    /// Inner radius, m.
    pub fn inner_radius(&self) -> f64 {
        self.outer_diameter / 2.0 - self.wall_thickness
    }

    /// Outer radius, m.
    pub fn outer_radius(&self) -> f64 {
        self.outer_diameter / 2.0
    }
}

/// The search tube (`[search]`): the paper's perfect tube of search points, rings at two radii inside the
/// wall repeated along the axis, and the acceptance threshold of its error.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SearchTubeConfig {
    /// Radii of the rings, m; both strictly inside the wall. None: the middle third of the wall, R_in +
    /// t/3 and R_out - t/3 (the paper's 70 and 80 voxels at 0.1 mm are 7.0 and 8.0 mm).
    pub ring_radii: Option<[f64; 2]>,
    /// Points around each ring (paper: 18).
    pub points_around: usize,
    /// Ring stations along the axis (paper: 30).
    pub points_along: usize,
    /// Axial length covered by the stations, m; at most the shell length. None: 0.7 length (the
    /// paper's 120 of about 170 voxels).
    pub length: Option<f64>,
    /// Largest accepted error E = 1 - (points in solid)/(points in the zone of interest) (paper: 0.02).
    pub max_error: f64,
    /// Smallest fraction of the search points that must lie in the zone of interest for a shell to be
    /// judged (a shell mostly outside the zone is not counted).
    pub min_zone_fraction: f64,
}

impl Default for SearchTubeConfig {
    fn default() -> Self {
        Self {
            ring_radii: None,
            points_around: 18,
            points_along: 30,
            length: None,
            max_error: 0.02,
            min_zone_fraction: 0.5,
        }
    }
}

/// The zone of interest (`[zone]`): a box, m, within which search points count and shells are counted
/// for the number density. None: the whole image.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ZoneConfig {
    /// Lower corner, m.
    pub lower: Option<[f64; 3]>,
    /// Upper corner, m.
    pub upper: Option<[f64; 3]>,
    /// Distance by which the image box is shrunk on every side when no corners are given, m.
    pub margin: f64,
}

/// The global search for candidate shells (`[seeds]`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SeedConfig {
    /// Cell of the coarse grid on which the distance transform is taken, m. None: a third of the wall
    /// thickness (never below one voxel).
    pub coarse_cell: Option<f64>,
    /// Directions sampled on the sphere around a candidate centre to estimate its axis.
    pub sphere_points: usize,
    /// Smallest agreement of those samples with a tube's pattern for a candidate to be refined.
    pub min_sphere_score: f64,
    /// Passes of the wall fit (inner-wall circles, axis line, end faces).
    pub fit_passes: usize,
}

impl Default for SeedConfig {
    fn default() -> Self {
        Self {
            coarse_cell: None,
            sphere_points: 400,
            min_sphere_score: 0.75,
            fit_passes: 4,
        }
    }
}

/// The whole `find-shells` config.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FindConfig {
    /// The shell looked for.
    pub shell: ShellShape,
    /// The search tube and its acceptance threshold.
    pub search: SearchTubeConfig,
    /// The zone of interest.
    pub zone: ZoneConfig,
    /// The candidate search.
    pub seeds: SeedConfig,
}

impl FindConfig {
    /// The ring radii, m (given or default).
    pub fn ring_radii(&self) -> [f64; 2] {
        let s = &self.shell;
        self.search.ring_radii.unwrap_or([
            s.inner_radius() + s.wall_thickness / 3.0,
            s.outer_radius() - s.wall_thickness / 3.0,
        ])
    }

    /// The axial length of the search tube, m (given or default).
    pub fn search_length(&self) -> f64 {
        self.search.length.unwrap_or(0.7 * self.shell.length)
    }

    /// Checks every value; the error names the key and the fix.
    pub fn validate(&self) -> Result<(), String> {
        let s = &self.shell;
        positive("shell.outer_diameter", s.outer_diameter, "m")?;
        positive("shell.wall_thickness", s.wall_thickness, "m")?;
        positive("shell.length", s.length, "m")?;
        shell_length("shell.outer_diameter", s.outer_diameter)?;
        shell_length("shell.wall_thickness", s.wall_thickness)?;
        shell_length("shell.length", s.length)?;
        if s.wall_thickness >= s.outer_radius() {
            return Err(format!(
                "shell.wall_thickness = {} m must be below the outer radius {} m",
                s.wall_thickness,
                s.outer_radius()
            ));
        }
        let q = &self.search;
        for r in self.ring_radii() {
            if !(r > s.inner_radius() && r < s.outer_radius()) {
                return Err(format!(
                    "search.ring_radii: {r} m is not inside the wall ({} to {} m): put both rings between the inner and outer radius",
                    s.inner_radius(),
                    s.outer_radius()
                ));
            }
        }
        if q.points_around < 3 || q.points_along < 1 {
            return Err(format!(
                "search.points_around = {} and search.points_along = {}: give at least 3 around and 1 along",
                q.points_around, q.points_along
            ));
        }
        count_at_most("search.points_around", q.points_around, MAX_SEARCH_POINTS)?;
        count_at_most("search.points_along", q.points_along, MAX_SEARCH_POINTS)?;
        let len = self.search_length();
        if !(len.is_finite() && len >= 0.0 && len <= s.length) {
            return Err(format!(
                "search.length = {len} m must be between 0 and the shell length {} m",
                s.length
            ));
        }
        if !(0.0..1.0).contains(&q.max_error) {
            return Err(format!(
                "search.max_error = {} must be in [0, 1) (paper: 0.02)",
                q.max_error
            ));
        }
        if !(q.min_zone_fraction > 0.0 && q.min_zone_fraction <= 1.0) {
            return Err(format!(
                "search.min_zone_fraction = {} must be in (0, 1]",
                q.min_zone_fraction
            ));
        }
        let z = &self.zone;
        non_negative("zone.margin", z.margin, "m")?;
        match (z.lower, z.upper) {
            (Some(lo), Some(hi)) => {
                if !(0..3).all(|k| lo[k].is_finite() && hi[k].is_finite() && hi[k] > lo[k]) {
                    return Err(format!(
                        "zone.lower = {lo:?}, zone.upper = {hi:?}: the upper corner must be above the lower one on every axis"
                    ));
                }
            }
            (None, None) => {}
            _ => return Err("zone: give both lower and upper, or neither".into()),
        }
        let d = &self.seeds;
        if let Some(c) = d.coarse_cell {
            positive("seeds.coarse_cell", c, "m")?;
        }
        if d.sphere_points < 50 {
            return Err(format!(
                "seeds.sphere_points = {} is too few to estimate an axis: give at least 50",
                d.sphere_points
            ));
        }
        count_at_most("seeds.sphere_points", d.sphere_points, MAX_SPHERE_POINTS)?;
        if !(0.0..=1.0).contains(&d.min_sphere_score) {
            return Err(format!(
                "seeds.min_sphere_score = {} must be in [0, 1]",
                d.min_sphere_score
            ));
        }
        if d.fit_passes < 1 {
            return Err("seeds.fit_passes = 0: give at least 1".into());
        }
        count_at_most("seeds.fit_passes", d.fit_passes, MAX_FIT_PASSES)?;
        Ok(())
    }
}
