//! End-to-end planning of the shipped examples and of small scenes whose
//! outcome is known by hand, checking every invariant of a plan.

#[path = "common/examples.rs"]
mod examples;
#[path = "common/export.rs"]
mod export;
#[path = "common/scene.rs"]
mod scene_toml;

use gm_core::assess::{ContactMode, assess};
use gm_core::math::{Real, vector};
use gm_core::plan::{Plan, PlanStatus, StepKind};
use gm_core::scene::SceneSpec;
use gm_core::stability::{Solver, StabilityStatus};
use gm_core::{Planner, Scene};

use examples::example_spec as example;
use scene_toml::SceneToml;

fn plan(spec: SceneSpec, threads: usize) -> (Scene, Plan) {
    let scene = Scene::from_spec(spec).unwrap();
    let plan = Planner::new(&scene).threads(threads).plan().unwrap();
    (scene, plan)
}

/// The index of `step`'s state and its coordinates there.
fn step_coords(scene: &Scene, step: &gm_core::plan::Step) -> (usize, gm_core::contact::Coords) {
    let si = scene.state_index(&step.state).unwrap();
    let coords = scene.states()[si]
        .coords_from(
            step.coords.get("theta").copied(),
            step.coords.get("slide").copied(),
        )
        .unwrap();
    (si, coords)
}

fn close(a: &[Real], b: &[Real]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
}

/// The net force and moment about `centroid` of the reported contact forces.
fn net_wrench(contacts: &[gm_core::assess::ContactReport], centroid: [Real; 2]) -> [Real; 3] {
    contacts.iter().fold([0.0; 3], |[fx, fy, moment], c| {
        let f = c.force.unwrap();
        [
            fx + f[0],
            fy + f[1],
            moment + (c.point[0] - centroid[0]) * f[1] - (c.point[1] - centroid[1]) * f[0],
        ]
    })
}

/// A contact's force along its inward normal and its tangent, and the force
/// rule's slack at its limits.
fn normal_tangential(c: &gm_core::assess::ContactReport) -> (Real, Real, Real) {
    let (f, n) = (c.force.unwrap(), c.normal);
    (
        f[0] * n[0] + f[1] * n[1],
        f[0] * n[1] - f[1] * n[0],
        1e-6 * c.fmax + 1e-8,
    )
}

/// A displacement's forces during motion: balance, limits, cones; a sliding
/// contact on the cone edge with friction against the slip, a sticking one
/// not slipping, and no environment contact moving along its normal. Other
/// steps carry none.
fn check_motion(scene: &Scene, k: usize, step: &gm_core::plan::Step) {
    if matches!(step.kind, StepKind::FingerSlide | StepKind::FingerRoll) {
        return check_finger_move_motion(scene, k, step);
    }
    let Some(m) = &step.motion else {
        assert_ne!(step.kind, StepKind::Displace, "step {k}: no motion");
        return;
    };
    assert_eq!(
        step.kind,
        StepKind::Displace,
        "step {k}: motion on a non-displacement"
    );
    assert_eq!(m.status, StabilityStatus::Stable, "step {k}");
    let d = m.d.unwrap();
    assert!(d > scene.planner().d_min, "step {k}: d {d} during motion");
    let s = &step.stability;
    let (origin, omega) = ([s.pose[0], s.pose[1]], m.velocity[2].to_radians());
    let size = scene.world().object().size();
    let speed = m.velocity[0].hypot(m.velocity[1]) + omega.abs() * size;
    for c in &m.contacts {
        let (normal, tangential, slack) = normal_tangential(c);
        let n = c.normal;
        assert!(normal >= d - slack && normal <= c.fmax - d + slack);
        // The object point's velocity at the contact: v + ω × r.
        let r = [c.point[0] - origin[0], c.point[1] - origin[1]];
        let v = [m.velocity[0] - omega * r[1], m.velocity[1] + omega * r[0]];
        let slip = v[0] * n[1] - v[1] * n[0];
        match c.mode {
            ContactMode::Slide => {
                assert!(
                    (tangential.abs() - c.mu * normal).abs() <= slack,
                    "step {k}: a sliding contact off its cone edge"
                );
                assert!(tangential * slip < 0.0, "step {k}: friction along the slip");
            }
            ContactMode::Stick => {
                assert!(tangential.abs() <= c.mu * normal + slack, "step {k}");
                if c.kind == gm_core::assess::ContactKind::Environment {
                    assert!(
                        slip.abs() <= 1e-9 * speed,
                        "step {k}: a sticking contact slips"
                    );
                }
            }
        }
        if c.kind == gm_core::assess::ContactKind::Environment {
            let approach = v[0] * n[0] + v[1] * n[1];
            assert!(
                approach.abs() <= 1e-9 * speed,
                "step {k}: contact breaks or penetrates"
            );
        }
    }
    let weight = scene.world().object().weight();
    let [fx, fy, moment] = net_wrench(&m.contacts, s.centroid);
    assert!(
        fx.abs() < 1e-8 && (fy - weight).abs() < 1e-8 && moment.abs() < 1e-8,
        "step {k}: forces during motion do not balance gravity"
    );
}

/// A finger motion's forces during the motion at its end: stable above
/// d_min, balanced, every contact within its limits, the moving finger on
/// its cone's edge when it slides and inside it when it rolls, every other
/// contact sticking.
fn check_finger_move_motion(scene: &Scene, k: usize, step: &gm_core::plan::Step) {
    let m = step
        .motion
        .as_ref()
        .expect("a finger motion has its forces");
    assert_eq!(m.status, StabilityStatus::Stable, "step {k}");
    assert_eq!(m.velocity, [0.0; 3], "step {k}: the object stays");
    let d = m.d.unwrap();
    assert!(d > scene.planner().d_min, "step {k}: d {d} during motion");
    let j = step.finger_moved.unwrap();
    for c in &m.contacts {
        let (normal, tangential, slack) = normal_tangential(c);
        assert!(
            normal >= d - slack && normal <= c.fmax - d + slack,
            "step {k}"
        );
        let moving = c.finger == Some(j);
        if moving && step.kind == StepKind::FingerSlide {
            assert_eq!(c.mode, ContactMode::Slide, "step {k}");
            assert!(
                (tangential.abs() - c.mu * normal).abs() <= slack,
                "step {k}: a sliding finger off its cone edge"
            );
        } else {
            assert_eq!(c.mode, ContactMode::Stick, "step {k}");
            assert!(tangential.abs() <= c.mu * normal + slack, "step {k}");
        }
    }
    let weight = scene.world().object().weight();
    let [fx, fy, moment] = net_wrench(&m.contacts, step.stability.centroid);
    assert!(
        fx.abs() < 1e-8 && (fy - weight).abs() < 1e-8 && moment.abs() < 1e-8,
        "step {k}: forces during the finger's motion do not balance gravity"
    );
}

/// The invariants of a finger slide or roll from `prev` to `step`: the
/// object and the other fingers still, one finger to an adjacent cell (along
/// one edge for a slide, or over one vertex for a roll), friction dragging
/// the object along the sliding finger's slip, and d > d_min at both ends
/// under the step's modes.
fn check_finger_move(
    scene: &Scene,
    k: usize,
    prev: &gm_core::plan::Step,
    step: &gm_core::plan::Step,
) {
    use gm_core::stability::Mode;
    assert_eq!(step.state, prev.state, "step {k}");
    assert!(
        close(&step.stability.pose, &prev.stability.pose),
        "step {k}: the object moved"
    );
    let j = step.finger_moved.unwrap();
    let (a, b): (Vec<Real>, Vec<Real>) = (
        prev.stability.fingers.iter().map(|f| f.u).collect(),
        step.stability.fingers.iter().map(|f| f.u).collect(),
    );
    for f in 0..a.len() {
        assert_eq!(a[f] == b[f], f != j, "step {k}: finger {f}");
    }
    let world = scene.world();
    let cells = gm_core::lattice::finger_cells(world.object(), world.fingers()).unwrap();
    let cell = |u: Real| cells.iter().position(|c| (c.u - u).abs() < 1e-9).unwrap();
    let (from, to) = (cell(a[j]), cell(b[j]));
    let c = cells.len();
    assert!(
        (from + 1) % c == to || (to + 1) % c == from,
        "step {k}: finger {j} moves from cell {from} to {to}, not an adjacent one"
    );
    let over_vertex = cells[from].edge != cells[to].edge;
    assert!(
        !over_vertex || step.kind == StepKind::FingerRoll,
        "step {k}: a finger slides over a vertex"
    );
    assert!(
        step.cost > 0.0,
        "step {k}: the finger's contact point moves"
    );
    // d > d_min at the tail under the step's modes (the head's is the
    // step's motion, checked by check_finger_move_motion).
    let (si, coords) = step_coords(scene, step);
    let mut modes = vec![Mode::Stick; a.len()];
    if step.kind == StepKind::FingerSlide {
        let (p, q) = (
            prev.stability.fingers[j].point,
            step.stability.fingers[j].point,
        );
        let contact = step
            .stability
            .contacts
            .iter()
            .find(|c| c.finger == Some(j))
            .unwrap();
        let sigma = gm_core::contact::finger::slide_sigma(
            vector(contact.normal[0], contact.normal[1]),
            vector(p[0], p[1]),
            vector(q[0], q[1]),
        );
        modes[j] = Mode::Slide { sigma };
        // Friction drags the object along the finger's slip.
        let m = step.motion.as_ref().unwrap();
        let f = m.contacts.iter().find(|c| c.finger == Some(j)).unwrap();
        let force = f.force.unwrap();
        let slip = [q[0] - p[0], q[1] - p[1]];
        assert!(
            force[0] * slip[0] + force[1] * slip[1] > 0.0,
            "step {k}: friction against the finger's slip"
        );
    }
    let tail =
        gm_core::assess::assess_modes(scene, si, &coords, &a, None, &modes, &Solver::default());
    assert!(
        tail.d.unwrap() > scene.planner().d_min,
        "step {k}: d {:?} at the tail under the step's modes",
        tail.d
    );
}

/// Whether `p` lies inside the closed polygon `poly` (even-odd crossings).
fn inside_polygon(p: [Real; 2], poly: &[[Real; 2]]) -> bool {
    let mut inside = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        if (a[1] <= p[1]) != (b[1] <= p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if x > p[0] {
                inside = !inside;
            }
        }
    }
    inside
}

/// Distance from `p` to the segment `a b`.
fn to_segment(p: [Real; 2], a: [Real; 2], b: [Real; 2]) -> Real {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

/// Signed depth of `p` in `poly`: its distance to the outline, positive inside.
fn depth_in(p: [Real; 2], poly: &[[Real; 2]]) -> Real {
    let d = (0..poly.len())
        .map(|i| to_segment(p, poly[i], poly[(i + 1) % poly.len()]))
        .fold(Real::INFINITY, Real::min);
    if inside_polygon(p, poly) { d } else { -d }
}

/// The geometry of every step, checked without parry: the object's outline
/// at its pose against each environment element (no vertex of either inside
/// the other, no two edges crossing), and each finger disk clear of the
/// environment and of the object itself (a non-convex object's reflex
/// corners included).
fn check_clear(scene: &Scene, plan: &Plan) {
    use gm_core::world::ElementShape;
    let world = scene.world();
    let object = world.object();
    let tol = 1e-6 * object.size();
    let r = world.fingers().radius();
    for (k, step) in plan.steps.iter().enumerate() {
        let [x, y, t] = step.stability.pose;
        let (sin, cos) = t.to_radians().sin_cos();
        let outline: Vec<[Real; 2]> = object
            .vertices()
            .iter()
            .map(|v| [x + cos * v.x - sin * v.y, y + sin * v.x + cos * v.y])
            .collect();
        let centres: Vec<[Real; 2]> = step.stability.fingers.iter().map(|f| f.center).collect();
        for (i, c) in centres.iter().enumerate() {
            let d = depth_in(*c, &outline);
            assert!(
                d <= -(r - tol),
                "step {k}: finger {i}'s disk in the object by {}",
                d + r
            );
        }
        for e in world.environment() {
            match e.shape() {
                ElementShape::HalfPlane { point, normal, .. } => {
                    let h =
                        |p: [Real; 2]| (p[0] - point.x) * normal.x + (p[1] - point.y) * normal.y;
                    for p in &outline {
                        assert!(h(*p) >= -tol, "step {k}: the object in `{}`", e.name());
                    }
                    for (i, c) in centres.iter().enumerate() {
                        assert!(h(*c) >= r - tol, "step {k}: finger {i} in `{}`", e.name());
                    }
                }
                ElementShape::Polygon { vertices, .. } => {
                    let env: Vec<[Real; 2]> = vertices.iter().map(|v| [v.x, v.y]).collect();
                    for p in &outline {
                        assert!(
                            depth_in(*p, &env) <= tol,
                            "step {k}: object vertex in `{}`",
                            e.name()
                        );
                    }
                    for p in &env {
                        assert!(
                            depth_in(*p, &outline) <= tol,
                            "step {k}: `{}` in the object",
                            e.name()
                        );
                    }
                    let side = |a: [Real; 2], b: [Real; 2], p: [Real; 2]| {
                        ((b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]))
                            / (b[0] - a[0]).hypot(b[1] - a[1])
                    };
                    for i in 0..outline.len() {
                        let (a, b) = (outline[i], outline[(i + 1) % outline.len()]);
                        for j in 0..env.len() {
                            let (c, d) = (env[j], env[(j + 1) % env.len()]);
                            let crossing = side(a, b, c) * side(a, b, d) < 0.0
                                && side(a, b, c).abs().min(side(a, b, d).abs()) > tol
                                && side(c, d, a) * side(c, d, b) < 0.0
                                && side(c, d, a).abs().min(side(c, d, b).abs()) > tol;
                            assert!(
                                !crossing,
                                "step {k}: object edge {i} crosses `{}` edge {j}",
                                e.name()
                            );
                        }
                    }
                    for (i, c) in centres.iter().enumerate() {
                        let d = depth_in(*c, &env);
                        assert!(d <= -(r - tol), "step {k}: finger {i} in `{}`", e.name());
                    }
                }
            }
        }
    }
}

/// Every invariant a found plan must satisfy.
fn check_plan(scene: &Scene, plan: &Plan) {
    assert_eq!(plan.status, PlanStatus::Found, "{:?}", plan.reason);
    check_clear(scene, plan);
    export::check_export(scene, plan, 4);
    let steps = &plan.steps;
    assert_eq!(steps[0].kind, StepKind::Start);
    assert!(
        close(&steps[0].stability.pose, &scene.start().to_array()),
        "start pose"
    );
    assert!(
        close(
            &steps.last().unwrap().stability.pose,
            &scene.goal().to_array()
        ),
        "goal pose"
    );
    let d_min = scene.planner().d_min;
    let mut cost = 0.0;
    for (k, step) in steps.iter().enumerate() {
        let s = &step.stability;
        // Every node is stable above d_min, and its forces balance gravity and
        // lie in their cones and limits (to the force rule's δ).
        assert_eq!(s.status, StabilityStatus::Stable, "step {k}");
        let d = s.d.unwrap();
        assert!(d > d_min, "step {k}: d {d} ≤ d_min");
        for c in &s.contacts {
            let (normal, tangential, slack) = normal_tangential(c);
            assert!(
                normal >= d - slack && normal <= c.fmax - d + slack,
                "step {k}: normal force {normal}"
            );
            assert_eq!(c.mode, ContactMode::Stick, "static forces stick");
            assert!(
                tangential.abs() <= c.mu * normal + slack,
                "step {k}: outside its cone"
            );
        }
        let [fx, fy, moment] = net_wrench(&s.contacts, s.centroid);
        assert!(
            fx.abs() < 1e-8
                && (fy - scene.world().object().weight()).abs() < 1e-8
                && moment.abs() < 1e-8,
            "step {k}"
        );
        check_motion(scene, k, step);
        if k == 0 {
            continue;
        }
        let prev = &steps[k - 1];
        let us =
            |st: &gm_core::plan::Step| st.stability.fingers.iter().map(|f| f.u).collect::<Vec<_>>();
        cost += step.cost;
        match step.kind {
            StepKind::Start => panic!("a second start"),
            StepKind::Displace => {
                // One lattice step along one coordinate, fingers fixed on the object.
                assert_eq!(step.state, prev.state);
                assert_eq!(
                    us(step),
                    us(prev),
                    "step {k}: fingers moved during a displacement"
                );
                let st = &scene.states()[scene.state_index(&step.state).unwrap()];
                let moved: Vec<_> = step
                    .coords
                    .iter()
                    .filter(|(a, v)| (prev.coords[*a] - **v).abs() > 1e-12)
                    .collect();
                assert_eq!(
                    moved.len(),
                    1,
                    "step {k}: {:?} -> {:?}",
                    prev.coords,
                    step.coords
                );
                let (axis, _) = moved[0];
                let axis = if axis == "theta" {
                    gm_core::contact::Axis::Theta
                } else {
                    gm_core::contact::Axis::Slide
                };
                // The lattice point of each step, found by its coordinates.
                let point = |s: &gm_core::plan::Step| {
                    let q = gm_core::contact::Coords {
                        theta: s.coords.get("theta").copied().unwrap_or_else(|| {
                            st.coordinate(gm_core::contact::Axis::Theta)
                                .span()
                                .unwrap()
                                .0
                        }),
                        slide: s.coords.get("slide").copied().or_else(|| {
                            st.coordinate(gm_core::contact::Axis::Slide)
                                .span()
                                .map(|x| x.0)
                        }),
                    };
                    st.lattice_point(&q)
                        .expect("a step's coordinates are a lattice point")
                };
                let (a, b) = (point(prev), point(step));
                assert!(
                    st.neighbour(a, axis, true) == Some(b)
                        || st.neighbour(a, axis, false) == Some(b),
                    "step {k}: not one lattice step"
                );
                assert!(
                    step.cost > 0.0,
                    "step {k}: a displacement moves the fingers"
                );
            }
            StepKind::Regrasp => {
                // One finger moves; the object and the other fingers stay, and
                // the others hold the object above d_min without it.
                assert!(
                    close(&step.stability.pose, &prev.stability.pose),
                    "step {k}: the object moved"
                );
                let j = step.finger_moved.unwrap();
                let (a, b) = (us(prev), us(step));
                for f in 0..a.len() {
                    assert_eq!(a[f] == b[f], f != j, "step {k}: finger {f}");
                }
                let mut others = a.clone();
                others.remove(j);
                let (si, coords) = step_coords(scene, step);
                let hold = assess(scene, si, &coords, &others, None, &Solver::default());
                assert!(
                    hold.d.unwrap() > d_min,
                    "step {k}: the remaining fingers do not hold the object"
                );
                assert_eq!(step.cost, scene.planner().regrasp_cost.unwrap_or(0.0));
            }
            StepKind::FingerSlide | StepKind::FingerRoll => check_finger_move(scene, k, prev, step),
            StepKind::Transition => {
                assert_ne!(step.state, prev.state);
                assert!(close(&step.stability.pose, &prev.stability.pose));
                assert_eq!(us(step), us(prev));
                assert_eq!(step.cost, 0.0);
            }
        }
    }
    let count = |kind| steps.iter().filter(|s| s.kind == kind).count();
    assert_eq!(plan.summary.regrasps, count(StepKind::Regrasp));
    assert_eq!(plan.summary.finger_slides, count(StepKind::FingerSlide));
    assert_eq!(plan.summary.finger_rolls, count(StepKind::FingerRoll));
    assert_eq!(plan.summary.steps, steps.len() - 1);
    let total = plan.summary.cost.unwrap();
    assert!(
        (total - cost).abs() < 1e-6 * total.max(1.0),
        "summary cost {total} vs steps {cost}"
    );
}

/// The plan's JSON without its timings and thread count.
fn comparable(plan: &Plan) -> serde_json::Value {
    let mut v = serde_json::to_value(plan).unwrap();
    v["stats"]["seconds"] = serde_json::Value::Null;
    v["stats"]["threads"] = serde_json::Value::Null;
    v
}

#[test]
fn tumbling_is_planned_and_sound() {
    let (scene, plan) = plan(example("tumbling"), 2);
    check_plan(&scene, &plan);
    assert!(plan.steps.iter().all(|s| s.state == "pivot"));
}

#[test]
fn slide_tumble_slide_slides_then_tumbles_then_slides() {
    let (scene, plan) = plan(example("slide-tumble-slide"), 2);
    check_plan(&scene, &plan);
    let mut visited: Vec<&str> = plan.steps.iter().map(|s| s.state.as_str()).collect();
    visited.dedup();
    assert_eq!(visited, ["lying", "pivot", "standing"]);
    // Sliding the box needs more push than holding it: the finger forces of
    // a sliding step differ from its static ones, and the floor contacts slide.
    let sliding: Vec<_> = plan
        .steps
        .iter()
        .filter_map(|s| s.motion.as_ref().map(|m| (s, m)))
        .filter(|(_, m)| m.contacts.iter().any(|c| c.mode == ContactMode::Slide))
        .collect();
    assert!(!sliding.is_empty(), "no step slides");
    for (s, m) in sliding {
        let push = |cs: &[gm_core::assess::ContactReport]| -> Real {
            cs.iter()
                .filter(|c| c.kind == gm_core::assess::ContactKind::Finger)
                .map(|c| c.force.unwrap()[0].hypot(c.force.unwrap()[1]))
                .sum()
        };
        assert!(
            (push(&m.contacts) - push(&s.stability.contacts)).abs() > 1e-3,
            "a sliding step's fingers push as if it stood still"
        );
    }
}

#[test]
fn one_and_two_threads_and_repeated_runs_give_the_same_plan() {
    let spec = example("slide-tumble-slide");
    let (_, one) = plan(spec.clone(), 1);
    let (_, two) = plan(spec.clone(), 2);
    let (_, again) = plan(spec, 2);
    assert_eq!(comparable(&one), comparable(&two));
    assert_eq!(comparable(&two), comparable(&again));
}

#[test]
fn a_goal_off_the_lattice_is_an_invalid_goal_naming_the_nearest_pose() {
    let mut spec = example("tumbling");
    spec.goal.pose = [3.0, 2.0, -91.0];
    let (_, plan) = plan(spec, 2);
    assert_eq!(plan.status, PlanStatus::InvalidGoal);
    let reason = plan.reason.unwrap();
    assert!(
        reason.contains("nearest lattice pose is [3")
            && reason.contains("-90")
            && reason.contains("pivot"),
        "{reason}"
    );
}

#[test]
fn a_start_off_the_lattice_is_an_invalid_start() {
    let mut spec = example("slide-tumble-slide");
    spec.start.pose = [-4.25, 1.0, 0.0];
    let (_, plan) = plan(spec, 2);
    assert_eq!(plan.status, PlanStatus::InvalidStart);
    assert!(
        plan.reason
            .unwrap()
            .contains("tried lying, pivot, standing")
    );
}

#[test]
fn without_the_pivot_state_lying_and_standing_are_not_connected() {
    // Both states have valid start and goal nodes, but no configuration is
    // shared, so no path exists.
    let mut spec = example("slide-tumble-slide");
    spec.state.retain(|s| s.name != "pivot");
    let (_, plan) = plan(spec, 2);
    assert_eq!(plan.status, PlanStatus::NoPath, "{:?}", plan.reason);
    let reason = plan.reason.unwrap();
    assert!(
        reason.contains("lying:") && !reason.contains("standing:"),
        "{reason}"
    );
}

#[test]
fn a_state_that_needs_no_regrasp_plans_none() {
    // Sliding the lying box from slide -6 to -2 with one grasp: a displacement
    // per lattice step and no regrasp.
    let mut spec = example("slide-tumble-slide");
    spec.state.retain(|s| s.name == "lying");
    spec.goal.pose = [0.0, 1.0, 0.0];
    let (scene, plan) = plan(spec, 2);
    check_plan(&scene, &plan);
    assert_eq!(plan.summary.regrasps, 0);
    assert_eq!(plan.summary.steps, 8);
}

#[test]
fn plan_files_round_trip() {
    let (_, plan) = plan(example("tumbling"), 2);
    let back = Plan::from_json(&plan.to_json()).unwrap();
    assert_eq!(back, plan);
}

#[test]
fn slippery_tumbling_needs_regrasps_where_grippy_tumbling_needs_none() {
    // Section 7.2: at μ_env = 0.2 the plan is "more careful", with more
    // regrasps than at 0.5. The shipped lattice (fingers every 0.2, 60 cells)
    // shows it: none at 0.5, two at 0.2.
    let at = |mu: Real| {
        let mut spec = example("tumbling");
        spec.friction.environment = mu.into();
        plan(spec, 2)
    };
    let (scene, grippy) = at(0.5);
    check_plan(&scene, &grippy);
    assert_eq!(scene.world().mu_environment(), 0.5, "the shipped friction");
    let (scene, slippery) = at(0.2);
    check_plan(&scene, &slippery);
    assert_eq!(grippy.summary.regrasps, 0);
    assert_eq!(slippery.summary.regrasps, 2);
    assert_eq!(slippery.stats.candidates, 111_600);
}

#[test]
fn the_shipped_composite_manipulation_is_the_papers_at_mu_0_2() {
    let spec = example("slide-tumble-slide");
    assert_eq!(spec.friction.environment, 0.2.into());
    let (scene, plan) = plan(spec, 2);
    check_plan(&scene, &plan);
    let mut visited: Vec<&str> = plan.steps.iter().map(|s| s.state.as_str()).collect();
    visited.dedup();
    assert_eq!(visited, ["lying", "pivot", "standing"]);
    assert_eq!(plan.summary.regrasps, 2);
    assert_eq!(plan.stats.candidates, 190_800);
    // The regrasps happen during the tumble, where the pivot carries the box.
    assert!(
        plan.steps
            .iter()
            .filter(|s| s.kind == StepKind::Regrasp)
            .all(|s| s.state == "pivot")
    );
}

#[test]
fn on_the_coarser_finger_lattice_both_slippery_results_fail_with_a_reason() {
    for name in ["tumbling", "slide-tumble-slide"] {
        let mut spec = example(name);
        spec.fingers.spacing = 0.25;
        spec.friction.environment = 0.2.into();
        let (scene, plan) = plan(spec, 2);
        assert_eq!(plan.status, PlanStatus::NoPath, "{name}");
        let reason = plan.reason.as_deref().unwrap();
        assert!(
            reason.contains("pivot:") && reason.contains("theta -39 to 0"),
            "{reason}"
        );
        // The reached poses are kept for drawing: each one a pose of a node the
        // start reached, the furthest the one nearest the goal.
        let reached = plan
            .reached
            .as_ref()
            .expect("no_path keeps what was reached");
        let pivot = reached.states.iter().find(|s| s.name == "pivot").unwrap();
        assert_eq!(pivot.pose_count, 14, "θ = 0, -3, ..., -39");
        assert_eq!(pivot.poses.len(), 12);
        assert_eq!(pivot.poses.first().unwrap()[2], 0.0);
        assert_eq!(pivot.poses.last().unwrap()[2], -39.0);
        assert_eq!(reached.furthest.state, "pivot");
        assert_eq!(reached.furthest.pose[2], -39.0);
        let st = &scene.states()[scene.state_index("pivot").unwrap()];
        let q = st.coords_from(Some(-39.0), None).unwrap();
        let expect = st.pose(scene.world().object(), &q).unwrap().to_array();
        assert!(close(&reached.furthest.pose, &expect));
        let back = Plan::from_json(&plan.to_json()).unwrap();
        assert_eq!(back.reached, plan.reached);
    }
}

#[test]
fn plans_without_a_reached_field_still_load() {
    let (_, plan) = plan(example("tumbling"), 2);
    let mut v = serde_json::to_value(&plan).unwrap();
    assert!(v.get("reached").is_none(), "found plans carry none");
    v["stats"].as_object_mut().unwrap().remove("transitions");
    let back: Plan = serde_json::from_value(v).unwrap();
    assert!(back.stats.transitions.is_empty() && back.reached.is_none());
}

#[test]
fn measuring_the_gap_between_contact_points_is_stricter_than_between_disk_surfaces() {
    // Disks of radius 1 with contact points p and outward normals n have
    // centres c = p + n, so |c_a - c_b| <= |p_a - p_b| + |n_a - n_b| <= 2 + 2:
    // contact points at most 2 apart are disks at most 2 apart surface to
    // surface, while two disks side by side on an edge, 1 apart surface to
    // surface, have contact points 3 apart. The contact-point reading admits
    // a strict subset of the finger sets.
    // With the disks that close together the regrasp cannot keep the
    // default clearance (half the radius) from the other disk; touching
    // (clearance 0) it can.
    let mut spec = example("tumbling");
    let (_, surface) = plan(spec.clone(), 2);
    spec.fingers.gap = "contact_points".to_string();
    spec.fingers.clearance = Some(0.0);
    let (scene, points) = plan(spec, 2);
    check_plan(&scene, &points);
    assert!(points.stats.valid_nodes < surface.stats.valid_nodes);
    for step in &points.steps {
        let f = &step.stability.fingers;
        let dist = ((f[0].point[0] - f[1].point[0]).powi(2)
            + (f[0].point[1] - f[1].point[1]).powi(2))
        .sqrt();
        assert!(dist <= 2.0 + 1e-6, "contact points {dist} apart");
    }
}

#[test]
fn a_plan_whose_only_regrasp_no_finger_can_travel_has_no_path_and_says_why() {
    // Tumbling with the contact points at most 2 apart: its one regrasp takes
    // a finger past the other, which it cannot do at the default clearance
    // (0.5) from that disk, so no plan exists, and the reason says that
    // travel refused regrasps (per state). The clearance-0 plan above holds.
    let mut spec = example("tumbling");
    spec.fingers.gap = "contact_points".to_string();
    let (_, none) = plan(spec, 2);
    assert_eq!(none.status, PlanStatus::NoPath);
    let reason = none.reason.as_deref().unwrap();
    assert!(reason.contains("finger travel keeps"), "{reason}");
    assert!(reason.contains("in `pivot`"), "{reason}");
    let pivot = none
        .stats
        .states
        .iter()
        .find(|s| s.name == "pivot")
        .unwrap();
    assert!(pivot.travel_refused > 0);
    assert_eq!(none.stats.arcs.travel_refused, pivot.travel_refused);
}

#[test]
fn no_displacement_of_any_example_moves_a_contact_off_or_into_its_edge() {
    // Every displacement arc moves the object along one lattice axis with the
    // state's own kinematics, so the check that refuses impossible velocity
    // queries must pass at every lattice point and every arc sample of every
    // example; a state whose twist broke a contact would lose its arcs.
    use gm_core::contact::GeometryFault;
    for name in ["tumbling", "slide-tumble-slide", "tumbling-three-fingers"] {
        let scene = Scene::from_spec(example(name)).unwrap();
        let world = scene.world();
        let samples = scene.planner().arc_samples;
        let mut checked = 0;
        for st in scene.states() {
            for axis in st.axes() {
                for p in 0..st.lattice_size() {
                    let Some(q) = st.neighbour(p, axis, true) else {
                        continue;
                    };
                    let (a, b) = (st.lattice_coords(p), st.lattice_coords(q));
                    for k in 0..samples + 2 {
                        let c = a.lerp(&b, k as Real / (samples + 1) as Real);
                        let pose = st.pose(world.object(), &c).unwrap();
                        let step = b.get(axis) - a.get(axis);
                        let twist = st.twist(world.object(), &c, &pose, axis).scaled(step);
                        match st.environment_contacts(world, &pose, Some(&twist)) {
                            Err(f @ GeometryFault::ContactMoves { .. }) => {
                                panic!("{name}, {}: {}", st.name(), f.describe(world))
                            }
                            _ => checked += 1,
                        }
                        // Independently, by finite differences of the pose
                        // alone: the object point at each contact, carried a
                        // fraction h of the step on, leaves its edge only to
                        // second order in h.
                        let h = 1e-6;
                        let next = st.pose(world.object(), &c.lerp(&b, h)).unwrap();
                        let Ok(now) = st.environment_contacts(world, &pose, None) else {
                            continue;
                        };
                        for x in &now {
                            let (t0, t1) =
                                (pose.theta_deg.to_radians(), next.theta_deg.to_radians());
                            let d = x.point - pose.position;
                            let body = vector(
                                t0.cos() * d.x + t0.sin() * d.y,
                                -t0.sin() * d.x + t0.cos() * d.y,
                            );
                            let moved = next.position
                                + vector(
                                    t1.cos() * body.x - t1.sin() * body.y,
                                    t1.sin() * body.x + t1.cos() * body.y,
                                );
                            let rate = x.normal.dot(moved - x.point) / h;
                            assert!(
                                rate.abs() < 1e-4,
                                "{name}, {}: normal rate {rate}",
                                st.name()
                            );
                        }
                    }
                }
            }
        }
        assert!(checked > 0, "{name}");
    }
}

// Generated contact states.

fn generated(name: &str) -> Scene {
    Scene::from_spec(example(name)).unwrap()
}

#[test]
fn generated_tumbling_plans_and_is_sound_and_needs_regrasps_only_on_the_slippery_floor() {
    let grippy = generated("generated-tumbling");
    let plan_grippy = Planner::new(&grippy).plan().unwrap();
    assert_eq!(
        plan_grippy.status,
        PlanStatus::Found,
        "{:?}",
        plan_grippy.reason
    );
    check_plan(&grippy, &plan_grippy);
    let slippery = grippy
        .with_overrides(&[("friction.environment".into(), "0.2".into())])
        .unwrap();
    let plan_slippery = Planner::new(&slippery).plan().unwrap();
    assert_eq!(
        plan_slippery.status,
        PlanStatus::Found,
        "{:?}",
        plan_slippery.reason
    );
    check_plan(&slippery, &plan_slippery);
    assert_eq!(plan_grippy.summary.regrasps, 0);
    assert!(plan_slippery.summary.regrasps > plan_grippy.summary.regrasps);
    // The plan reports the contact-state graph it elaborated.
    let cs = plan_grippy.contact_states.as_ref().unwrap();
    assert!(!cs.paths.is_empty());
    assert!(
        cs.states
            .iter()
            .any(|s| s.name == "v1@floor" && s.elaborated)
    );
    assert_eq!(cs.attempts.last().unwrap().status, PlanStatus::Found);
}

#[test]
fn a_box_pushed_into_a_corner_is_tipped_against_the_wall_soundly() {
    let scene = generated("corner");
    let plan = Planner::new(&scene).plan().unwrap();
    assert_eq!(plan.status, PlanStatus::Found, "{:?}", plan.reason);
    check_plan(&scene, &plan);
    // It starts lying and ends standing on its end in the corner.
    let last = plan.steps.last().unwrap();
    let [x, y, t] = last.stability.pose;
    assert!((x - 4.0).abs() < 1e-9 && (y - 2.0).abs() < 1e-9 && (t + 90.0).abs() < 1e-9);
}

#[test]
fn generated_states_hold_the_hand_written_pivot_configurations() {
    // The paper's tumbling scene as written by hand, and the same geometry
    // with its states generated: every lattice pose of the hand-written
    // pivot is a configuration of the generated vertex state, and a lattice
    // point of it.
    let hand = Scene::from_spec(example("tumbling")).unwrap();
    let mut spec = example("tumbling");
    spec.state.clear();
    spec.workspace = Some(gm_core::scene::WorkspaceSpec {
        min: [-3.0, -0.5],
        max: [5.0, 5.0],
    });
    spec.planner.slide_step = Some(0.5);
    let gen_scene = Scene::from_spec(spec).unwrap();
    let pivot = &hand.states()[hand.state_index("pivot").unwrap()];
    let v1 = &gen_scene.states()[gen_scene.state_index("v1@floor").unwrap()];
    let world = gen_scene.world();
    let tol = 1e-6 * gen_scene.length_scale();
    let object = world.object();
    for q in pivot.lattice().points() {
        let pose = pivot.pose(object, q).unwrap();
        let c = v1
            .coords_at(world, &pose, tol)
            .unwrap_or_else(|| panic!("{pose:?} is no configuration of v1@floor"));
        assert!(
            v1.lattice().points().iter().any(|p| {
                let at = v1.pose(object, p).unwrap();
                (at.position - pose.position).length() < tol
                    && (at.theta_deg - pose.theta_deg).abs() < 1e-9
            }),
            "{pose:?} (coordinates {c:?}) is not on v1@floor's lattice"
        );
    }
    // And the faces are the lying and standing states.
    for name in ["e0@floor", "e1@floor", "v1@floor"] {
        assert!(gen_scene.state_index(name).is_ok(), "{name} missing");
    }
}

#[test]
fn a_start_touching_nothing_or_penetrating_is_an_invalid_start_naming_the_contact() {
    let scene = generated("generated-tumbling");
    let air = scene
        .with_overrides(&[("start.pose".into(), "[0.0, 1.5, 0.0]".into())])
        .unwrap();
    let plan = Planner::new(&air).plan().unwrap();
    assert_eq!(plan.status, PlanStatus::InvalidStart);
    let reason = plan.reason.unwrap();
    assert!(reason.contains("touches nothing"), "{reason}");
    assert!(
        reason.contains("`floor`") && reason.contains("0.500000"),
        "{reason}"
    );
    let sunk = scene
        .with_overrides(&[("goal.pose".into(), "[3.0, 1.75, -90.0]".into())])
        .unwrap();
    let plan = Planner::new(&sunk).plan().unwrap();
    assert_eq!(plan.status, PlanStatus::InvalidGoal);
    let reason = plan.reason.unwrap();
    assert!(
        reason.contains("penetrates `floor` by 0.250000"),
        "{reason}"
    );
}

#[test]
fn a_goal_typed_with_six_decimals_matches_its_lattice_pose() {
    // The pivot at -45°: its pose has irrational coordinates.
    let scene = Scene::from_spec(example("tumbling")).unwrap();
    let pivot = &scene.states()[scene.state_index("pivot").unwrap()];
    let q = gm_core::contact::Coords {
        theta: -45.0,
        slide: Some(2.0),
    };
    let pose = pivot.pose(scene.world().object(), &q).unwrap();
    let typed = format!("[{:.6}, {:.6}, -45.0]", pose.position.x, pose.position.y);
    assert_ne!(
        format!("{:.6}", pose.position.x).parse::<Real>().unwrap(),
        pose.position.x
    );
    let moved = scene
        .with_overrides(&[("goal.pose".into(), typed.clone())])
        .unwrap();
    let plan = Planner::new(&moved).plan().unwrap();
    assert_eq!(plan.status, PlanStatus::Found, "{typed}: {:?}", plan.reason);
}

fn with_motion(mut spec: SceneSpec, motion: &[&str]) -> SceneSpec {
    spec.fingers.motion = motion.iter().map(|m| m.to_string()).collect();
    spec
}

#[test]
fn fingers_that_slide_and_roll_tumble_the_slippery_box_without_a_regrasp() {
    let mut spec = example("tumbling");
    spec.friction.environment = 0.2.into();
    let (_, fixed) = plan(spec.clone(), 2);
    assert_eq!(fixed.summary.regrasps, 2);
    let (scene, moving) = plan(with_motion(spec, &["slide", "roll"]), 2);
    check_plan(&scene, &moving);
    assert_eq!(moving.summary.regrasps, 0);
    assert!(moving.summary.finger_slides > 0 && moving.summary.finger_rolls > 0);
    assert!(moving.summary.cost.unwrap() < fixed.summary.cost.unwrap());
}

#[test]
fn every_finger_motion_of_the_examples_passes_the_invariants() {
    for (name, mu, spacing, motion) in [
        ("tumbling", 0.5, 0.2, &["slide", "roll"][..]),
        ("tumbling", 0.2, 0.125, &["slide", "roll"][..]),
        ("tumbling", 0.2, 0.2, &["roll"][..]),
        ("tumbling", 0.2, 0.2, &["slide"][..]),
        ("slide-tumble-slide", 0.2, 0.2, &["slide", "roll"][..]),
        ("slide-tumble-slide", 0.2, 0.25, &["slide", "roll"][..]),
    ] {
        let mut spec = with_motion(example(name), motion);
        spec.friction.environment = mu.into();
        spec.fingers.spacing = spacing;
        let (scene, p) = plan(spec, 2);
        if p.status == PlanStatus::Found {
            check_plan(&scene, &p);
        }
        if !motion.contains(&"slide") {
            assert_eq!(p.summary.finger_slides, 0, "{name}");
        }
        if !motion.contains(&"roll") {
            assert_eq!(p.summary.finger_rolls, 0, "{name}");
        }
    }
}

#[test]
fn without_finger_motion_the_plans_are_unchanged() {
    for name in ["tumbling", "slide-tumble-slide"] {
        let (_, a) = plan(example(name), 2);
        let (_, b) = plan(with_motion(example(name), &[]), 2);
        assert_eq!(comparable(&a), comparable(&b));
        assert!(
            a.steps
                .iter()
                .all(|s| !matches!(s.kind, StepKind::FingerSlide | StepKind::FingerRoll))
        );
        assert_eq!(a.stats.arcs.finger_slide + a.stats.arcs.finger_roll, 0);
    }
}

/// A 4 x 2 box of weight 1 lying on the floor (μ_env = 1, f_max = 10), one
/// finger (μ = 0.5, f_max = 10) at the middle of its top edge sliding to the
/// right. By hand: the finger's force on the object is (N/2, -N), dragging
/// it along the slip; balance gives the floor normals n1 = N/4 + 1/2 (left)
/// and n2 = 3N/4 + 1/2 (right), friction best all on the right corner
/// (|t2| = N/2), so both corners' cone margins are (N/4 + 1/2)/√2; that
/// grows with N while the finger's limit margin 10 - N shrinks, and d is
/// largest where they meet: N = (10√2 - 1/2)/(1/4 + √2), d = 10 - N.
#[test]
fn a_sliding_finger_lies_on_the_cone_edge_against_its_slip_with_the_margin_by_hand() {
    use gm_core::stability::Mode;
    let text = SceneToml::box_on_floor()
        .vertices(&[[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]])
        .friction(1.0, 0.5)
        .fingers(1, 0.5, 2.0, 0.5)
        .motion(&["slide"])
        .state(
            r#"name = "lying"
contacts = [{ edge = 0, on = "floor" }]
slide = { from = -2.0, to = 2.0, step = 1.0 }
"#,
        )
        .start([0.0, 1.0, 0.0])
        .goal([1.0, 1.0, 0.0])
        .toml();
    let scene = Scene::from_toml_str(&text).unwrap();
    let coords = scene.states()[0].coords_from(None, Some(-2.0)).unwrap();
    // u = 8 is the top edge's middle, (0, 2) in the world; the finger moves
    // towards +x, against the edge's direction, so σ = -1.
    let sigma = gm_core::contact::finger::slide_sigma(
        vector(0.0, -1.0),
        vector(-0.1, 2.0),
        vector(0.1, 2.0),
    );
    assert_eq!(sigma, -1.0);
    let a = gm_core::assess::assess_modes(
        &scene,
        0,
        &coords,
        &[8.0],
        None,
        &[Mode::Slide { sigma }],
        &Solver::default(),
    );
    let root2: Real = std::f64::consts::SQRT_2;
    let n = (10.0 * root2 - 0.5) / (0.25 + root2);
    let d = a.d.unwrap();
    assert!(
        (d - (10.0 - n)).abs() < 1e-6,
        "d = {d}, by hand {}",
        10.0 - n
    );
    let finger = a.contacts.iter().find(|c| c.finger == Some(0)).unwrap();
    assert_eq!(finger.mode, ContactMode::Slide);
    let f = finger.force.unwrap();
    assert!(
        (f[0] - n / 2.0).abs() < 1e-4 && (f[1] + n).abs() < 1e-4,
        "{f:?}"
    );
}

#[test]
fn non_convex_examples_plan_soundly() {
    // An L-bracket tipped onto its other leg, a T-shape pushed and turned,
    // a U-channel slid off a step that is one non-convex polygon.
    for (name, regrasps) in [("l-bracket", 1), ("t-shape", 0), ("u-channel", 0)] {
        let scene = generated(name);
        let plan = Planner::new(&scene).plan().unwrap();
        assert_eq!(plan.status, PlanStatus::Found, "{name}: {:?}", plan.reason);
        check_plan(&scene, &plan);
        assert_eq!(plan.summary.regrasps, regrasps, "{name}");
        let states: Vec<&str> = plan.steps.iter().map(|s| s.state.as_str()).collect();
        assert!(
            !states.iter().any(|s| s.contains("ground.v3")),
            "{name}: a state on the reflex foot of the riser: {states:?}"
        );
    }
}

#[test]
fn the_l_bracket_with_sliding_and_rolling_fingers_keeps_every_disk_out_of_it() {
    let scene = Scene::from_spec(with_motion(example("l-bracket"), &["slide", "roll"])).unwrap();
    let plan = Planner::new(&scene).plan().unwrap();
    assert_eq!(plan.status, PlanStatus::Found, "{:?}", plan.reason);
    check_plan(&scene, &plan);
}

#[test]
fn the_geometry_check_catches_a_disk_in_the_object_and_an_object_in_the_ground() {
    let scene = generated("u-channel");
    let plan = Planner::new(&scene).plan().unwrap();
    check_clear(&scene, &plan);
    // A disk moved into the channel's wall, just below its top.
    let mut bad = plan.clone();
    let [x, y, _] = bad.steps[0].stability.pose;
    bad.steps[0].stability.fingers[0].center = [x + 0.8, y + 1.0];
    let caught =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check_clear(&scene, &bad)));
    assert!(caught.is_err());
    // The object sunk 0.1 into the upper floor.
    let mut bad = plan.clone();
    bad.steps[0].stability.pose[1] -= 0.1;
    let caught =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check_clear(&scene, &bad)));
    assert!(caught.is_err());
}

#[test]
fn paths_tied_with_the_kth_are_elaborated_within_the_budget_only() {
    // The composite scene: the 4 shortest contact-state paths hold 4 states
    // (3,852,000 candidates); a fifth path, as cheap as the fourth, adds
    // `v2@floor` (5,709,600 in all).
    let scene = generated("generated-slide-tumble-slide");
    let plan = Planner::new(&scene).plan().unwrap();
    let cs = plan.contact_states.as_ref().unwrap();
    assert_eq!(cs.paths.len(), 5);
    assert_eq!(cs.states.iter().filter(|s| s.elaborated).count(), 5);
    assert_eq!(plan.stats.candidates, 5_709_600);
    // Under a budget of 4 million candidates the tied path is left out.
    let tight = scene
        .with_overrides(&[("planner.max_candidates".into(), "4000000".into())])
        .unwrap();
    let lean = Planner::new(&tight).plan().unwrap();
    assert_eq!(lean.status, PlanStatus::Found, "{:?}", lean.reason);
    assert_eq!(lean.stats.candidates, 3_852_000);
    assert_eq!(lean.summary.regrasps, plan.summary.regrasps);
}
