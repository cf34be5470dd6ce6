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
