//! The tests of a node's arcs, shared by both ways of evaluating the graph:
//! a displacement between lattice neighbours, a finger's slide or roll, a
//! regrasp group's hold and the free space its lifted finger travels in.

use crate::contact::finger::{FingerMotion, FingerPathPoint, finger_path, slide_sigma};
use crate::contact::{self, Axis, ContactState, FingerPoint, PlacedFinger, SweepShapes, travel};
use crate::lattice::PoseSample;
use crate::math::{Pose, Real, Vector};
use crate::mfg::GraphSettings;
use crate::stability::{Contact, CountingSolver, Mode};
use crate::world::World;

/// The outcome of testing one displacement arc.
#[derive(Clone, Debug, PartialEq)]
pub struct ArcTest {
    /// c_disp from the first node to the second, if feasible.
    pub forward: Option<Real>,
    /// c_disp from the second node to the first, if feasible.
    pub backward: Option<Real>,
    /// Whether any environment contact slides along the arc.
    pub sliding: bool,
    /// LPs solved.
    pub lp_solves: u64,
}

/// One sample point of an arc.
struct ArcPoint {
    pose: Pose,
    /// dx/ds of the object frame's origin along the arc.
    velocity: Vector,
    fingers: Vec<PlacedFinger>,
    /// Environment contacts under the forward motion.
    contacts: Vec<Contact>,
}

/// The two ends of a displacement arc: their lattice points, the fingers'
/// cells (one labelling, the same at both ends) and each end's static finger
/// force magnitudes in that labelling.
#[derive(Clone, Copy, Debug)]
pub struct ArcEnds<'a> {
    /// The first end's lattice point.
    pub a: &'a PoseSample,
    /// The second end's, one step forward along the arc's axis.
    pub b: &'a PoseSample,
    /// The finger cells.
    pub cells: &'a [u16],
    /// |f_j| at the first end.
    pub forces_a: &'a [Real],
    /// |f_j| at the second end.
    pub forces_b: &'a [Real],
}

/// [`test_arc`] on the ends' data rather than node indices, for a graph that
/// evaluates its nodes only when it needs them. With `only = Some(forward)`
/// just that direction is tested where a contact slides (the other is left
/// `None`); where nothing slides, one test serves both.
#[allow(clippy::too_many_arguments)]
pub fn test_arc_between(
    world: &World,
    shapes: &SweepShapes,
    state: &ContactState,
    settings: &GraphSettings,
    cells: &[FingerPoint],
    ends: &ArcEnds,
    axis: Axis,
    only: Option<bool>,
    solver: &CountingSolver,
) -> ArcTest {
    let object = &world.object;
    let d_min = settings.d_min;
    let fail = |lp_solves| ArcTest {
        forward: None,
        backward: None,
        sliding: false,
        lp_solves,
    };
    let pa: &PoseSample = ends.a;
    let pb: &PoseSample = ends.b;
    // The arc's length along its axis, signed (b lies one step forward).
    let step = pb.coords.get(axis) - pa.coords.get(axis);
    let m = settings.arc_samples;
    let finger_cells = ends.cells;
    // Fingers enter LPs and sums in increasing cell order, as in node
    // sampling, so that relabelled grasps get bit-identical results.
    let mut order: Vec<usize> = (0..finger_cells.len()).collect();
    order.sort_unstable_by_key(|&j| finger_cells[j]);

    let mut points = Vec::with_capacity(m + 2);
    for k in 0..m + 2 {
        let t = k as Real / (m + 1) as Real;
        let coords = pa.coords.lerp(&pb.coords, t);
        let Some(pose) = state.pose(object, &coords) else {
            return fail(0);
        };
        let twist = state.twist(object, &coords, &pose, axis).scaled(step);
        let Ok(contacts) = state.environment_contacts(world, &pose, Some(&twist)) else {
            return fail(0);
        };
        let fingers: Vec<PlacedFinger> = finger_cells
            .iter()
            .map(|&c| cells[c as usize].placed(&pose, world.fingers.radius))
            .collect();
        if k > 0 && k < m + 1 && contact::check_geometry(world, &pose, &fingers).is_err() {
            return fail(0);
        }
        points.push(ArcPoint {
            pose,
            velocity: twist.linear,
            fingers,
            contacts,
        });
    }
    // Between the points too: a swept check of the object and its disks.
    let placed: Vec<FingerPoint> = finger_cells.iter().map(|&c| cells[c as usize]).collect();
    let (first, last) = (&points[0], &points[m + 1]);
    let swept = contact::check_sweep_between(
        world,
        shapes,
        state,
        &pa.coords,
        &pb.coords,
        [(first.pose, first.velocity), (last.pose, last.velocity)],
        &placed,
    );
    if swept.is_err() {
        return fail(0);
    }
    let sliding = points
        .iter()
        .any(|p| p.contacts.iter().any(|c| c.mode != Mode::Stick));
    let mut lp_solves = 0;
    let mut run = |flip: bool| -> Option<Real> {
        let mut magnitudes = Vec::with_capacity(points.len());
        for (k, p) in points.iter().enumerate() {
            let stick = p.contacts.iter().all(|c| c.mode == Mode::Stick);
            let end = if k == 0 {
                Some(ends.forces_a)
            } else if k == m + 1 {
                Some(ends.forces_b)
            } else {
                None
            };
            if let (Some(forces), true) = (end, stick) {
                // The same LP as the node's own: reuse it.
                magnitudes.push(forces.to_vec());
                continue;
            }
            let mut contacts: Vec<Contact> = Vec::with_capacity(p.contacts.len() + order.len());
            contacts.extend(p.contacts.iter().map(|c| match (c.mode, flip) {
                (Mode::Slide { sigma }, true) => Contact {
                    mode: Mode::Slide { sigma: -sigma },
                    ..*c
                },
                _ => *c,
            }));
            let env = contacts.len();
            contacts.extend(order.iter().map(|&j| p.fingers[j].contact(&world.fingers)));
            lp_solves += 1;
            let margin = solver.margin_under(&contacts, env, &p.pose, &world.uncertainty, true);
            if margin.value() <= d_min {
                return None;
            }
            let mut by_label = vec![0.0; order.len()];
            for (&j, f) in order.iter().zip(&margin.forces[env..]) {
                by_label[j] = f.length();
            }
            magnitudes.push(by_label);
        }
        let mut cost = 0.0;
        for k in 0..points.len() - 1 {
            for &j in &order {
                let dp = (points[k + 1].fingers[j].point - points[k].fingers[j].point).length();
                cost += 0.5 * (magnitudes[k][j] + magnitudes[k + 1][j]) * dp;
            }
        }
        Some(cost)
    };
    let (forward, backward) = match (sliding, only) {
        (false, _) => {
            let both = run(false);
            (both, both)
        }
        (true, None) => (run(false), run(true)),
        (true, Some(true)) => (run(false), None),
        (true, Some(false)) => (None, run(true)),
    };
    ArcTest {
        forward,
        backward,
        sliding,
        lp_solves,
    }
}

/// The outcome of testing one finger motion arc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerMoveTest {
    /// The cheaper feasible motion and its cost (eq. 11 on the moving
    /// finger), if any is.
    pub motion: Option<(FingerMotion, Real)>,
    /// LPs solved.
    pub lp_solves: u64,
}

/// The finger labelled `k` placed at each point of `path` (object frame) at
/// the object's `pose`, or `None` where the geometry fails at one of them:
/// the disk against the environment and `max_gap`, and against the other
/// fingers `others` (label, placed). The points [`test_finger_move`]
/// checks, and [`crate::certify`] with it.
pub fn place_finger_path(
    world: &World,
    pose: &Pose,
    k: usize,
    path: &[FingerPathPoint],
    others: &[(usize, PlacedFinger)],
) -> Option<Vec<PlacedFinger>> {
    let rotation = pose.rotation();
    let mut placed = Vec::with_capacity(path.len());
    for p in path {
        let point = pose.transform_point(p.point);
        let outward = rotation.apply(p.outward);
        let f = PlacedFinger {
            point,
            center: point + outward * world.fingers.radius,
            inward: -outward,
        };
        if contact::check_finger(world, pose, k, &f).is_err()
            || others
                .iter()
                .any(|(l, g)| contact::check_finger_pair(world, (*l, g), (k, &f)).is_err())
        {
            return None;
        }
        placed.push(f);
    }
    Some(placed)
}

/// Tests the arc on which the finger at cell `set[k]` of the finger set
/// `set` (increasing cells) at lattice point `sample` moves to the adjacent
/// cell `to`, the object and the other fingers still: shared by both graph
/// modes. Each motion the scene allows is tried (a slide only along one
/// edge, a roll over a vertex too): the geometry (the moving disk against
/// the environment and the other disks, `max_gap`) and d > d_min must hold
/// at both ends and at the path's interior points ([`finger_path`]), the
/// moving finger sliding on its cone's edge against the slip or sticking as
/// it rolls, every other contact sticking. The cost is ∫ |f| |dp| of the
/// moving finger along its contact point's path (eq. 11), by the
/// trapezoidal rule; the cheaper feasible motion is kept, a roll on a tie.
/// The reverse arc is a test of its own.
#[allow(clippy::too_many_arguments)]
pub fn test_finger_move(
    world: &World,
    settings: &GraphSettings,
    cells: &[FingerPoint],
    sample: &PoseSample,
    set: &[u16],
    k: usize,
    to: u16,
    solver: &CountingSolver,
) -> FingerMoveTest {
    let fingers = &world.fingers;
    let none = FingerMoveTest {
        motion: None,
        lp_solves: 0,
    };
    let Ok(pose) = &sample.pose else {
        return none;
    };
    let from = set[k];
    let Some(path) = finger_path(
        &world.object,
        cells,
        from,
        to,
        fingers.radius,
        settings.arc_samples,
    ) else {
        return none;
    };
    let same_edge = cells[from as usize].edge == cells[to as usize].edge;
    let mut motions = Vec::new();
    if fingers.roll {
        motions.push(FingerMotion::Roll);
    }
    if fingers.slide && same_edge {
        motions.push(FingerMotion::Slide);
    }
    if motions.is_empty() {
        return none;
    }
    let others: Vec<(usize, PlacedFinger)> = set
        .iter()
        .enumerate()
        .filter(|&(l, _)| l != k)
        .map(|(l, &c)| {
            let placed = sample.fingers[c as usize].expect("node fingers are placed");
            (l, placed)
        })
        .collect();
    let Some(placed) = place_finger_path(world, pose, k, &path, &others) else {
        return none;
    };
    let sigma = slide_sigma(
        placed[0].inward,
        placed[0].point,
        placed[placed.len() - 1].point,
    );
    let env = sample.contacts.len();
    let mut lp_solves = 0;
    let mut best: Option<(FingerMotion, Real)> = None;
    'motion: for motion in motions {
        let mut magnitudes = Vec::with_capacity(placed.len());
        for f in &placed {
            let mut contacts = sample.contacts.clone();
            for (l, &c) in set.iter().enumerate() {
                if l == k {
                    let mut contact = f.contact(fingers);
                    if motion == FingerMotion::Slide {
                        contact.mode = Mode::Slide { sigma };
                    }
                    contacts.push(contact);
                } else {
                    let g = sample.fingers[c as usize].expect("node fingers are placed");
                    contacts.push(g.contact(fingers));
                }
            }
            lp_solves += 1;
            let margin = solver.margin_under(&contacts, env, pose, &world.uncertainty, true);
            if margin.value() <= settings.d_min {
                continue 'motion;
            }
            magnitudes.push(margin.forces[env + k].length());
        }
        let mut cost = 0.0;
        for w in 0..placed.len() - 1 {
            let dp = (placed[w + 1].point - placed[w].point).length();
            cost += 0.5 * (magnitudes[w] + magnitudes[w + 1]) * dp;
        }
        if best.is_none_or(|(_, c)| cost < c) {
            best = Some((motion, cost));
        }
    }
    FingerMoveTest {
        motion: best,
        lp_solves,
    }
}

/// The margin d of the hold that remains at lattice point `sample` with the
/// fingers at `others` (in increasing cell order) alone: a regrasp group's
/// hold, solved once per group.
pub fn hold_margin(
    world: &World,
    sample: &PoseSample,
    others: &[u16],
    solver: &CountingSolver,
) -> Real {
    let pose = sample.pose.as_ref().expect("nodes have valid poses");
    let mut contacts = sample.contacts.clone();
    for &c in others {
        let f = sample.fingers[c as usize]
            .as_ref()
            .expect("nodes have valid fingers");
        contacts.push(f.contact(&world.fingers));
    }
    let env = sample.contacts.len();
    solver
        .margin_under(&contacts, env, pose, &world.uncertainty, false)
        .value()
}

/// The free space about the object at lattice point `sample`, before any
/// finger is placed: one per lattice point.
pub fn pose_travel(
    world: &World,
    curves: &travel::TravelCurves,
    sample: &PoseSample,
) -> travel::Travel {
    let pose = sample.pose.as_ref().expect("nodes have valid poses");
    travel::Travel::at_pose(curves, world, pose)
}

/// The free space of a regrasp group's finger at lattice point `sample`
/// (its [`pose_travel`] `at_point`) with the other fingers at `others`
/// (their cells): one per hold, whichever finger moves.
pub fn hold_travel(
    world: &World,
    curves: &travel::TravelCurves,
    at_point: &travel::Travel,
    sample: &PoseSample,
    others: &[u16],
) -> travel::Travel {
    let pose = sample.pose.as_ref().expect("nodes have valid poses");
    let placed: Vec<PlacedFinger> = others
        .iter()
        .map(|&c| sample.fingers[c as usize].expect("nodes have valid fingers"))
        .collect();
    at_point.with_fingers(curves, world, pose, &placed)
}
