//! A found path as the plan's steps: each node's coordinates and fingers,
//! each arc's kind and cost, and the stability of every step under its own
//! motion. Costs come from the arcs: nothing is tested again.

use std::collections::BTreeMap;

use super::pipeline::empty_stats;
use crate::assess::assess;
use crate::contact::{Axis, Coordinate, Coords, FingerPoint, finger};
use crate::math::Real;
use crate::mfg::{self, Arc, ArcKind, Id};
use crate::plan::{Motion, Plan, PlanStatus, Step, StepKind, Summary};
use crate::scene::Scene;
use crate::stability::Solver;

/// The coordinates of lattice point `pose` of state `s`, as reported.
fn coords_map(scene: &Scene, s: usize, pose: usize) -> BTreeMap<String, Real> {
    let st = &scene.states()[s];
    let q = st.lattice_coords(pose);
    let mut m = BTreeMap::new();
    for axis in [Axis::Theta, Axis::Slide] {
        let c = st.coordinate(axis);
        if c.is_sampled() || matches!(c, Coordinate::Fixed(_)) {
            m.insert(axis.name().to_string(), q.get(axis));
        }
    }
    m
}

/// Turns a path of graph nodes, with the arc into each, into steps. Costs
/// come from the arcs: nothing is tested again.
pub(super) fn report(
    scene: &Scene,
    cells: &[FingerPoint],
    path: &[Id],
    arcs: &[Arc],
    cost: Real,
    solver: &Solver,
) -> Plan {
    let n = scene.world().fingers().count();
    let labelled = mfg::label_path(path, n, cells.len());
    let mut steps: Vec<Step> = Vec::new();
    // A regrasp enters a hub and leaves it: its two halves make one step.
    let mut pending: Option<(usize, Real)> = None;
    let into = std::iter::once(None).chain(arcs.iter().map(Some));
    let before = std::iter::once(None).chain(path.iter().zip(&labelled).map(Some));
    for (((id, (fingers, lifted)), arc), prev) in path.iter().zip(&labelled).zip(into).zip(before) {
        if let Some(finger) = *lifted {
            let arc = arc.expect("a path starts at a node, not a hub");
            pending = Some((finger, arc.cost));
            continue;
        }
        let s = id.state as usize;
        let point = id.point as usize;
        let (kind, finger_moved, step_cost) = match (arc, pending.take()) {
            (None, _) => (StepKind::Start, None, 0.0),
            (Some(a), Some((finger, half))) => (StepKind::Regrasp, Some(finger), half + a.cost),
            (Some(a), None) => match a.kind {
                ArcKind::Displace { .. } => (StepKind::Displace, None, a.cost),
                ArcKind::Transition => (StepKind::Transition, None, 0.0),
                ArcKind::FingerSlide | ArcKind::FingerRoll => {
                    let before = &prev.expect("a finger move has a tail").1.0;
                    let f = (0..n).find(|&f| before[f] != fingers[f]);
                    let kind = if a.kind == ArcKind::FingerSlide {
                        StepKind::FingerSlide
                    } else {
                        StepKind::FingerRoll
                    };
                    (kind, f, a.cost)
                }
                ArcKind::Regrasp | ArcKind::Endpoint => {
                    unreachable!(
                        "regrasp arcs pass through hubs; endpoint arcs are not on the path"
                    )
                }
            },
        };
        let state = &scene.states()[s];
        let coords = state.lattice_coords(point);
        let us: Vec<Real> = fingers.iter().map(|&c| cells[c as usize].u).collect();
        let stability = assess(scene, s, &coords, &us, None, solver);
        let motion = arc.and_then(|a| match a.kind {
            ArcKind::Displace { axis, .. } => {
                // The signed change of the coordinate along the arc.
                let from =
                    state.lattice_coords(prev.expect("a displacement has a tail").0.point as usize);
                let delta = coords.get(axis) - from.get(axis);
                Some(motion(scene, s, &coords, &us, axis, delta, solver))
            }
            ArcKind::FingerSlide | ArcKind::FingerRoll => {
                let f = finger_moved.expect("a finger move moves a finger");
                let before = &prev.expect("a finger move has a tail").1.0;
                Some(finger_motion(
                    scene,
                    s,
                    &coords,
                    &us,
                    f,
                    (a.kind == ArcKind::FingerSlide).then_some(before[f]),
                    cells,
                    solver,
                ))
            }
            _ => None,
        });
        steps.push(Step {
            kind,
            state: state.name().to_string(),
            coords: coords_map(scene, s, point),
            finger_moved,
            cost: step_cost,
            stability,
            motion,
            robust: None,
        });
    }
    let count = |kind| steps.iter().filter(|s| s.kind == kind).count();
    let regrasps = count(StepKind::Regrasp);
    let finger_slides = count(StepKind::FingerSlide);
    let finger_rolls = count(StepKind::FingerRoll);
    Plan {
        scene: scene.spec().clone(),
        status: PlanStatus::Found,
        reason: None,
        summary: Summary {
            regrasps,
            finger_slides,
            finger_rolls,
            steps: steps.len().saturating_sub(1),
            cost: Some(cost),
            certificate: None,
        },
        stats: empty_stats(),
        steps,
        reached: None,
        contact_states: None,
    }
}

/// The stability at `coords` of state `s` with fingers at `us` while the
/// object moves one lattice step along `axis`, forwards or backwards: the
/// arc's own motion, as its check solved it.
fn motion(
    scene: &Scene,
    s: usize,
    coords: &Coords,
    us: &[Real],
    axis: Axis,
    delta: Real,
    solver: &Solver,
) -> Motion {
    let state = &scene.states()[s];
    let object = scene.world().object();
    let pose = state
        .pose(object, coords)
        .expect("plan steps have valid poses");
    let twist = state.twist(object, coords, &pose, axis).scaled(delta);
    let a = assess(scene, s, coords, us, Some(&twist), solver);
    Motion {
        velocity: [twist.linear.x, twist.linear.y, twist.angular.to_degrees()],
        status: a.status,
        d: a.d,
        contacts: a.contacts,
    }
}

/// The stability at the end of a finger motion step, as its arc's check
/// solved it: the object still, finger `f` at its new place sliding on the
/// cone's edge against its slip from cell `slid_from` when that is given
/// (a slide), else sticking (a roll), every other contact sticking.
#[allow(clippy::too_many_arguments)]
fn finger_motion(
    scene: &Scene,
    s: usize,
    coords: &Coords,
    us: &[Real],
    f: usize,
    slid_from: Option<u16>,
    cells: &[FingerPoint],
    solver: &Solver,
) -> Motion {
    use crate::stability::Mode;
    let mut modes = vec![Mode::Stick; us.len()];
    if let Some(from) = slid_from {
        let state = &scene.states()[s];
        let world = scene.world();
        let pose = state
            .pose(world.object(), coords)
            .expect("plan steps have valid poses");
        let radius = world.fingers().radius();
        let a = cells[from as usize].placed(&pose, radius);
        let b = crate::contact::FingerPoint::at(world.object(), us[f])
            .expect("plan fingers sit on cells")
            .placed(&pose, radius);
        modes[f] = Mode::Slide {
            sigma: finger::slide_sigma(b.inward, a.point, b.point),
        };
    }
    let a = crate::assess::assess_modes(scene, s, coords, us, None, &modes, solver);
    Motion {
        velocity: [0.0; 3],
        status: a.status,
        d: a.d,
        contacts: a.contacts,
    }
}
