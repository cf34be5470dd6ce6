//! The deepest overlap between the sectors of different tubes: how import-shells measures detected
//! shells, and how a sample is refused whose tubes cross each other.

use super::SpheroPolyhedron;
use crate::math::{DQuat, DVec3};
use parry3d_f64::math::Pose;
use parry3d_f64::shape::SharedShape;

/// The deepest overlap between sectors of two different tubes: (depth m, tube a, tube b), depth <= 0
/// when none touch. `sectors` are (position, orientation) of the body frames, `per_tube` consecutive
/// sectors a tube; `shape` is the sector in its body frame, in mm, `reach` its bounding radius (m).
pub fn deepest_overlap(
    shape: &SharedShape,
    reach: f64,
    sectors: &[(DVec3, DQuat)],
    per_tube: usize,
) -> (f64, usize, usize) {
    const MM: f64 = 1e-3;
    // Sectors sorted along x; pairs within 2 reach along x are candidates.
    let mut order: Vec<usize> = (0..sectors.len()).collect();
    order.sort_by(|&a, &b| sectors[a].0.x.total_cmp(&sectors[b].0.x));
    let poses: Vec<Pose> = sectors
        .iter()
        .map(|&(x, q)| Pose::from_parts(x / MM, q))
        .collect();
    let mut best = (f64::NEG_INFINITY, 0, 0);
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if sectors[j].0.x - sectors[i].0.x > 2.0 * reach {
                break;
            }
            let (ti, tj) = (i / per_tube, j / per_tube);
            if ti == tj || (sectors[j].0 - sectors[i].0).length() > 2.0 * reach {
                continue;
            }
            let pred = (-best.0).max(0.0) / MM;
            if let Ok(Some(c)) = parry3d_f64::query::contact(
                &poses[i],
                shape.as_ref(),
                &poses[j],
                shape.as_ref(),
                pred,
            ) {
                let depth = -c.dist * MM;
                if depth > best.0 {
                    best = (depth, ti.min(tj), ti.max(tj));
                }
            }
        }
    }
    if best.0 == f64::NEG_INFINITY {
        best.0 = 0.0;
    }
    best
}

/// The sector `shape` (in its body frame, m) as [`deepest_overlap`] takes it: the parry shape in mm
/// and its bounding radius, m; None for a degenerate hull.
pub fn overlap_hull(shape: &SpheroPolyhedron) -> Option<(SharedShape, f64)> {
    let reach = shape
        .vertices
        .iter()
        .map(|v| v.length())
        .fold(0.0, f64::max)
        + shape.radius;
    Some((shape.to_parry(1e-3)?, reach))
}

/// Requires the sectors of different tubes at `sectors` (body frames, `per_tube` sectors of each tube
/// one after the other), of shape `shape` in their body frame, to overlap by less than the shape's
/// sphere radius: a contact overlaps by far less, deeper is two tubes in each other's place. The error
/// names the two tubes.
pub fn check_tubes_apart(
    shape: &SpheroPolyhedron,
    per_tube: usize,
    sectors: &[(DVec3, DQuat)],
) -> Result<(), String> {
    let (hull, reach) = overlap_hull(shape).ok_or("tube: degenerate sector hull")?;
    let (depth, a, b) = deepest_overlap(&hull, reach, sectors, per_tube);
    if depth > shape.radius {
        return Err(format!(
            "tubes {a} and {b} overlap by {:.3} mm, more than the sectors' sphere radius {} mm (a contact overlaps by far less): they cross each other, or its [tube] is not the one they were placed with; make the sample again (`import-shells` places detected shells and resolves small overlaps)",
            depth * 1e3,
            shape.radius * 1e3
        ));
    }
    Ok(())
}

/// How far apart two glued sectors may stand, in sphere radii. A holding link is stretched by its
/// force over its stiffness, micrometres for a calibrated shell (15 um at the paper's yield, 85 N
/// over 5.5e6 N/m) and far less in a deposit's sample; a tenth of the sphere radius (50 um for the
/// paper's tubes) is beyond any link that holds. A sample whose [tube] differs from the one its
/// sectors were placed with opens its interfaces by more (a wall 1.5 times thicker: 0.3 mm).
const GLUED_GAP_FRACTION: f64 = 0.1;

/// Requires the sectors of each tube to fit the tube geometry they are read with: no two sectors of
/// one tube overlapping each other by more than the sphere radius (a wider or thicker `[tube]` than
/// the one they were placed with), and the two sectors of every holding interface (`holds`, in the
/// scene's interface order: per axial slice, each circumferential interface then the axial one above
/// it) no further apart than the sphere radius (a narrower one: their links would start torn). The
/// error names the tube and its two sectors; `geometry` describes the `[tube]` for the message.
pub fn check_tubes_whole(
    shape: &SpheroPolyhedron,
    (n_circ, n_axial): (usize, usize),
    sectors: &[(DVec3, DQuat)],
    holds: &[bool],
    geometry: &str,
) -> Result<(), String> {
    const MM: f64 = 1e-3;
    let per_tube = n_circ * n_axial;
    if per_tube == 0 {
        return Ok(());
    }
    let (hull, reach) = overlap_hull(shape).ok_or("tube: degenerate sector hull")?;
    let pose = |i: usize| Pose::from_parts(sectors[i].0 / MM, sectors[i].1);
    let r = shape.radius;
    let unfit = |t: usize, i: usize, j: usize, what: String| {
        format!(
            "tube {t}: its sectors {} and {} {what}: the sample's [tube] ({geometry}) is not the one its sectors were placed with; correct its tube geometry or make the sample again",
            i % per_tube,
            j % per_tube
        )
    };
    let interfaces_per_tube = n_circ * n_axial + n_circ * (n_axial - 1);
    for (t, tube) in sectors.chunks(per_tube).enumerate() {
        let first = t * per_tube;
        for a in 0..tube.len() {
            for b in a + 1..tube.len() {
                let (i, j) = (first + a, first + b);
                if (sectors[j].0 - sectors[i].0).length() > 2.0 * reach {
                    continue;
                }
                if let Ok(Some(c)) = parry3d_f64::query::contact(
                    &pose(i),
                    hull.as_ref(),
                    &pose(j),
                    hull.as_ref(),
                    0.0,
                ) {
                    let depth = -c.dist * MM;
                    if depth > r {
                        return Err(unfit(
                            t,
                            i,
                            j,
                            format!(
                                "overlap each other by {:.3} mm, more than the sphere radius {} mm",
                                depth / MM,
                                r / MM
                            ),
                        ));
                    }
                }
            }
        }
        // The scene's interfaces of this tube, in order, with the sectors they glue.
        let index = |circ: usize, axial: usize| first + axial * n_circ + circ;
        let mut k = t * interfaces_per_tube;
        for axial in 0..n_axial {
            for circ in 0..n_circ {
                let mut pairs = vec![(index(circ, axial), index((circ + 1) % n_circ, axial))];
                if axial + 1 < n_axial {
                    pairs.push((index(circ, axial), index(circ, axial + 1)));
                }
                for (i, j) in pairs {
                    if holds.get(k).copied().unwrap_or(false)
                        && let Ok(d) = parry3d_f64::query::distance(
                            &pose(i),
                            hull.as_ref(),
                            &pose(j),
                            hull.as_ref(),
                        )
                        && d.distance * MM > GLUED_GAP_FRACTION * r
                    {
                        return Err(unfit(
                            t,
                            i,
                            j,
                            format!(
                                "are glued but {:.3} mm apart, more than a tenth of the sphere radius ({} mm)",
                                d.distance,
                                GLUED_GAP_FRACTION * r / MM
                            ),
                        ));
                    }
                    k += 1;
                }
            }
        }
    }
    Ok(())
}
