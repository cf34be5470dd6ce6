//! Sub-contact detection is conservative: between two rebuilds, no feature pair becomes active unless it
//! was listed.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use shellcrush::engine::bodies::BodyStore;
use shellcrush::engine::contacts::{FeatureKind, SubContact, detect_pair};
use shellcrush::engine::kinematics::Kinematics;
use shellcrush::geometry::{SpheroPolyhedron, TubeGeometry};
use shellcrush::math::{DQuat, DVec3};
use std::collections::{HashMap, HashSet};

fn world_vertices(b: &BodyStore, shape: &SpheroPolyhedron) -> Vec<DVec3> {
    (0..b.len())
        .flat_map(|i| {
            shape
                .vertices
                .iter()
                .map(move |v| b.position[i] + b.orientation[i] * *v)
        })
        .collect()
}

/// Every conceivable feature pair of bodies 0 and 1.
fn all_pairs(s: &SpheroPolyhedron) -> Vec<SubContact> {
    let (nv, ne, nf) = (
        s.vertices.len() as u16,
        s.edges.len() as u16,
        s.faces.len() as u16,
    );
    let mut out = Vec::new();
    for (x, y) in [(0u32, 1u32), (1, 0)] {
        for v in 0..nv {
            if x == 0 {
                out.extend(
                    (0..nv).map(|w| SubContact::new(x, y, FeatureKind::VertexVertex, v, w, 0.0)),
                );
            }
            out.extend((0..ne).map(|e| SubContact::new(x, y, FeatureKind::VertexEdge, v, e, 0.0)));
            out.extend((0..nf).map(|f| SubContact::new(x, y, FeatureKind::VertexFace, v, f, 0.0)));
        }
    }
    for e in 0..ne {
        out.extend((0..ne).map(|g| SubContact::new(0, 1, FeatureKind::EdgeEdge, e, g, 0.0)));
    }
    out
}

fn random_unit(rng: &mut StdRng, fallback: DVec3) -> DVec3 {
    DVec3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    )
    .normalize_or(fallback)
}

fn random_rotation(rng: &mut StdRng, max_angle: f64) -> DQuat {
    DQuat::from_axis_angle(random_unit(rng, DVec3::X), rng.random_range(0.0..max_angle))
}

/// Orientations of two sectors: near-aligned within `near` rad on even trials (as neighbouring sectors
/// and fragments), arbitrary on odd ones.
fn relative_rotations(rng: &mut StdRng, trial: usize, near: f64) -> (DQuat, DQuat) {
    let qa = random_rotation(rng, std::f64::consts::PI);
    let qb = if trial.is_multiple_of(2) {
        qa * random_rotation(rng, near)
    } else {
        random_rotation(rng, std::f64::consts::PI)
    };
    (qa, qb)
}

/// Sector 0 at the origin, sector 1 at `xb`, both at rest.
fn two_sectors(qa: DQuat, qb: DQuat, xb: DVec3) -> BodyStore {
    let mut b = BodyStore::default();
    b.push(
        DVec3::ZERO,
        qa,
        DVec3::ZERO,
        DVec3::ZERO,
        1.0,
        DVec3::ONE,
        0,
        0,
    );
    b.push(xb, qb, DVec3::ZERO, DVec3::ZERO, 1.0, DVec3::ONE, 0, 1);
    b
}

/// Between two rebuilds no feature pair touches unless it was listed, and none is skipped while it
/// might touch: every touching pair's listed gap (its motion budget, from the feature distance or from
/// how far its closest points lay outside the features) is below the motion the two bodies made.
/// Every third trial starts from two neighbouring sectors of a tube, as a broken interface leaves
/// them (coincident faces, where most pairs sit at the edge of being active), slightly displaced.
#[test]
fn no_feature_pair_touches_between_rebuilds_unless_listed_and_evaluated() {
    let tube = TubeGeometry::default();
    let sector = tube.sector_body().unwrap();
    let shape = sector.shape.clone();
    let neighbours = tube.placements(&sector, 0.0);
    let shapes = vec![shape.clone()];
    let starts = [0u32, 8];
    let skin = 5e-5;
    let reach = shape.bounding_radius() - shape.radius;
    let candidates = all_pairs(&shape);
    let mut rng = StdRng::seed_from_u64(11);
    let (mut checked, mut active_seen, mut interface_active, mut skippable) = (0, 0, 0, 0usize);
    for trial in 0..9_000 {
        let interface = trial % 3 == 2;
        let mut b = if interface {
            // Sectors 0 and 1 of a tube, b turned by up to 2e-3 rad and shifted by up to a skin.
            let (p0, p1) = (neighbours[0], neighbours[1]);
            let turn = random_rotation(&mut rng, 2e-3);
            let shift = random_unit(&mut rng, DVec3::X) * (skin * rng.random_range(0.0..1.0));
            let mut b = two_sectors(p0.orientation, turn * p1.orientation, DVec3::ZERO);
            b.position[0] = p0.position;
            b.position[1] = p1.position + shift;
            b
        } else {
            let (qa, qb) = relative_rotations(&mut rng, trial, 0.3);
            let dir = random_unit(&mut rng, DVec3::Y);
            let mut b = two_sectors(qa, qb, DVec3::ZERO);
            // Push b out along `dir` until the dilated surfaces are separated by a gap in [-0.3, 0.6]
            // skin. Surface gap: the closest points of two convex cores are those of some active pair.
            let target = rng.random_range(-0.3..0.6) * skin;
            let gap = |b: &BodyStore| {
                let wv = world_vertices(b, &shape);
                let k = Kinematics::of(b, &shapes, &starts, &wv);
                candidates
                    .iter()
                    .filter_map(|c| c.geometry(&k).map(|g| g.0))
                    .fold(f64::INFINITY, f64::min)
                    - 2.0 * shape.radius
            };
            let (mut lo, mut hi) = (0.0, 0.05);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                b.position[1] = dir * mid;
                if gap(&b) < target { lo = mid } else { hi = mid }
            }
            b.position[1] = dir * hi;
            b
        };
        let wv = world_vertices(&b, &shape);
        let mut listed = Vec::new();
        detect_pair(
            &Kinematics::of(&b, &shapes, &starts, &wv),
            0,
            1,
            skin,
            0.0,
            &mut listed,
        );
        let gaps: HashMap<_, f64> = listed.iter().map(|c| (c.key(), c.gap)).collect();
        // Move each body by less than half the skin (|dx| + R theta < skin/2): no rebuild would happen.
        let mut motion = 0.0;
        for i in 0..2 {
            let budget = 0.499 * skin * rng.random_range(0.0..1.0);
            motion += budget;
            let share = rng.random_range(0.0..1.0);
            let dx = random_unit(&mut rng, DVec3::X);
            b.position[i] += dx * (budget * share);
            let axis = random_unit(&mut rng, DVec3::Z);
            b.orientation[i] =
                DQuat::from_axis_angle(axis, budget * (1.0 - share) / reach) * b.orientation[i];
        }
        skippable += listed.iter().filter(|c| c.gap >= motion).count();
        let wv = world_vertices(&b, &shape);
        let k = Kinematics::of(&b, &shapes, &starts, &wv);
        for c in &candidates {
            if let Some((d, _, _)) = c.geometry(&k)
                && 2.0 * shape.radius - d > 0.0
            {
                active_seen += 1;
                interface_active += usize::from(interface);
                let what = || {
                    format!(
                        "trial {trial}: active {:?} {}-{} overlap {:e} m",
                        c.kind,
                        c.fa,
                        c.fb,
                        2.0 * shape.radius - d
                    )
                };
                let gap = gaps
                    .get(&c.key())
                    .unwrap_or_else(|| panic!("{} not listed", what()));
                assert!(
                    *gap < motion,
                    "{} listed with gap {gap:e} m, above the motion {motion:e} m",
                    what()
                );
            }
        }
        checked += 1;
    }
    assert_eq!(checked, 9_000);
    assert!(
        active_seen > 5_000 && interface_active > 2_000,
        "too few active pairs ({active_seen}, {interface_active} at interfaces) to mean anything"
    );
    // The budgets must also let pairs be skipped (else the gap check above is vacuous).
    assert!(skippable > 100_000, "only {skippable} pairs skippable");
}

/// The feature pairs within the cutoff by the plain loops over every feature pair, in the order the
/// detection lists them (vertex-vertex; vertex-edge and vertex-face with the vertex on a, then on b;
/// edge-edge).
fn plain_detection(k: &Kinematics, s: &SpheroPolyhedron, cutoff: f64) -> Vec<SubContact> {
    use shellcrush::geometry::features::{point_polygon, point_segment, segment_segment_distance};
    let v = |b: u32, i: usize| k.vertex(b, i as u16);
    let mut out = Vec::new();
    let mut keep = |c: SubContact, d: f64| {
        if d < cutoff {
            out.push(c);
        }
    };
    let nv = s.vertices.len();
    for va in 0..nv {
        for vb in 0..nv {
            let c = SubContact::new(0, 1, FeatureKind::VertexVertex, va as u16, vb as u16, 0.0);
            keep(c, (v(1, vb) - v(0, va)).length());
        }
    }
    for (x, y) in [(0u32, 1u32), (1, 0)] {
        let verts: Vec<DVec3> = (0..nv).map(|i| v(y, i)).collect();
        for vx in 0..nv {
            let p = v(x, vx);
            for (e, &[e0, e1]) in s.edges.iter().enumerate() {
                let (_, q) = point_segment(p, verts[e0], verts[e1]);
                let c = SubContact::new(x, y, FeatureKind::VertexEdge, vx as u16, e as u16, 0.0);
                keep(c, (p - q).length());
            }
            for (f, face) in s.faces.iter().enumerate() {
                let n = k.orientation[y as usize] * face.normal;
                let (d, _) = point_polygon(p, &verts, &face.vertices, n);
                keep(
                    SubContact::new(x, y, FeatureKind::VertexFace, vx as u16, f as u16, 0.0),
                    d,
                );
            }
        }
    }
    for (ea, &[a0, a1]) in s.edges.iter().enumerate() {
        for (eb, &[b0, b1]) in s.edges.iter().enumerate() {
            let d = segment_segment_distance(v(0, a0), v(0, a1), v(1, b0), v(1, b1));
            keep(
                SubContact::new(0, 1, FeatureKind::EdgeEdge, ea as u16, eb as u16, 0.0),
                d,
            );
        }
    }
    out
}

/// The detection's shortcuts (feature masks from the other core's box, plane distance of faces) skip
/// only pairs beyond the cutoff: it lists exactly the pairs of the plain loops, in the same order.
#[test]
fn detection_lists_exactly_the_pairs_of_the_plain_loops() {
    let tube = TubeGeometry::default();
    let shape = tube.sector_body().unwrap().shape;
    let shapes = vec![shape.clone()];
    let starts = [0u32, 8];
    let skin = 5e-5;
    let cutoff = 2.0 * shape.radius + skin;
    let mut rng = StdRng::seed_from_u64(5);
    let (mut nonempty, mut total) = (0usize, 0usize);
    for trial in 0..20_000 {
        let (qa, qb) = relative_rotations(&mut rng, trial, 0.2);
        // Centres up to a bounding diameter apart: from deep overlap to just out of reach.
        let offset = DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ) * (2.0 * shape.bounding_radius() * rng.random_range(0.0..1.0));
        let b = two_sectors(qa, qb, offset);
        let wv = world_vertices(&b, &shape);
        let k = Kinematics::of(&b, &shapes, &starts, &wv);
        let mut listed = Vec::new();
        detect_pair(&k, 0, 1, skin, 0.0, &mut listed);
        let expected = plain_detection(&k, &shape, cutoff);
        let keys = |v: &[SubContact]| v.iter().map(|c| c.key()).collect::<Vec<_>>();
        assert_eq!(keys(&listed), keys(&expected), "trial {trial}");
        nonempty += usize::from(!expected.is_empty());
        total += expected.len();
    }
    // The trials must exercise the detection: many poses with pairs, many without.
    assert!(
        nonempty > 3_000 && nonempty < 17_000,
        "{nonempty} trials with pairs"
    );
    assert!(total > 50_000, "{total} pairs in all");
}

/// The engine's lists between refreshes: in a packing of broken tubes (the 20-tube fixture with every
/// interface broken) where a few sectors are thrown at 2 m/s while the rest settle, the lists are
/// refreshed only for the bodies that moved, and after every step the feature pairs the engine found
/// touching are exactly those that touch by a brute-force search over every pair of sectors.
#[test]
fn refreshing_the_moved_bodies_keeps_every_touching_pair_listed() {
    use shellcrush::io::Sample;
    use shellcrush::model::walls::AxisDrive;
    use shellcrush::protocols::oedometer::{OedometerConfig, TOP, build_cell};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let sample = Sample::read(&root.join("data/rockable/oedometer-20/sample.json")).unwrap();
    let mut engine = build_cell(&OedometerConfig::default(), &sample)
        .unwrap()
        .engine;
    let mut state = engine.state();
    state.neighbours = None;
    for b in &mut state.broken_at {
        b.get_or_insert(state.time);
    }
    state.links.clear();
    let thrown = [3usize, 57, 120, 181, 230];
    for (k, &i) in thrown.iter().enumerate() {
        let angle = k as f64 * 1.3;
        state.bodies[i].velocity = DVec3::new(angle.cos(), angle.sin(), 0.3) * 2.0;
    }
    engine.restore(&state).unwrap();
    engine.wall_mut(TOP).drive = [AxisDrive::Velocity(0.0); 3];
    let shapes = engine.shapes().to_vec();
    let reach: Vec<f64> = shapes.iter().map(|s| s.bounding_radius()).collect();
    let mut checked = 0usize;
    for step in 0..1200 {
        engine.step();
        if step % 4 != 0 {
            continue;
        }
        let b = engine.bodies();
        let mut starts = Vec::with_capacity(b.len() + 1);
        let mut wv = Vec::new();
        for i in 0..b.len() {
            starts.push(wv.len() as u32);
            let s = &shapes[b.shape[i] as usize];
            wv.extend(
                s.vertices
                    .iter()
                    .map(|v| b.position[i] + b.orientation[i] * *v),
            );
        }
        let k = Kinematics::of(b, &shapes, &starts, &wv);
        let mut touching_brute = HashSet::new();
        for i in 0..b.len() as u32 {
            for j in i + 1..b.len() as u32 {
                let (si, sj) = (b.shape[i as usize] as usize, b.shape[j as usize] as usize);
                let d = (b.position[i as usize] - b.position[j as usize]).length();
                if d > reach[si] + reach[sj] {
                    continue;
                }
                let contact = shapes[si].radius + shapes[sj].radius;
                for mut c in all_pairs(&shapes[si]) {
                    (c.a, c.b) = if c.a == 0 { (i, j) } else { (j, i) };
                    if let Some((dist, _, _)) = c.geometry(&k)
                        && contact - dist > 0.0
                    {
                        touching_brute.insert(c.key());
                    }
                }
            }
        }
        let touching_engine: HashSet<_> = engine
            .contacts()
            .iter()
            .filter(|c| c.overlap > 0.0)
            .map(|c| c.key())
            .collect();
        let missed: Vec<_> = touching_brute
            .difference(&touching_engine)
            .take(5)
            .collect();
        let extra: Vec<_> = touching_engine
            .difference(&touching_brute)
            .take(5)
            .collect();
        assert!(
            missed.is_empty() && extra.is_empty(),
            "step {step}: touching by brute force but not in the engine {missed:?}; in the engine but not touching {extra:?} ({} refreshes, {} rebuilds)",
            engine.counters().partial_rebuilds,
            engine.counters().rebuilds
        );
        checked += touching_brute.len();
    }
    let c = engine.counters();
    assert!(checked > 10_000, "only {checked} touching pairs checked");
    assert!(c.partial_rebuilds >= 5, "{} refreshes", c.partial_rebuilds);
    assert!(
        c.refreshed_bodies < c.partial_rebuilds * engine.bodies().len() as u64 / 4,
        "refreshes took {} bodies in {} refreshes",
        c.refreshed_bodies,
        c.partial_rebuilds
    );
}
