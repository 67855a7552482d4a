//! End-to-end planning of the shipped examples and of small scenes whose
//! outcome is known by hand, checking every invariant of a plan.

use gm_core::assess::{ContactMode, assess};
use gm_core::math::Real;
use gm_core::plan::{Plan, PlanStatus, StepKind};
use gm_core::scene::SceneSpec;
use gm_core::stability::{Solver, StabilityStatus};
use gm_core::{Planner, Scene};

fn example(name: &str) -> SceneSpec {
    let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn plan(spec: SceneSpec, threads: usize) -> (Scene, Plan) {
    let scene = Scene::from_spec(spec).unwrap();
    let plan = Planner::new(&scene).threads(threads).plan().unwrap();
    (scene, plan)
}

fn close(a: &[Real], b: &[Real]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
}

/// Every invariant a found plan must satisfy.
fn check_plan(scene: &Scene, plan: &Plan) {
    assert_eq!(plan.status, PlanStatus::Found, "{:?}", plan.reason);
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
        let (mut fx, mut fy, mut moment) = (0.0, 0.0, 0.0);
        for c in &s.contacts {
            let f = c.force.unwrap();
            fx += f[0];
            fy += f[1];
            moment += (c.point[0] - s.centroid[0]) * f[1] - (c.point[1] - s.centroid[1]) * f[0];
            let n = c.normal;
            let normal = f[0] * n[0] + f[1] * n[1];
            let tangential = f[0] * n[1] - f[1] * n[0];
            let slack = 1e-6 * c.fmax + 1e-8;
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
        assert!(
            fx.abs() < 1e-8
                && (fy - scene.world().object().weight()).abs() < 1e-8
                && moment.abs() < 1e-8,
            "step {k}"
        );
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
                let (axis, v) = moved[0];
                let step_size = match st.coordinate(if axis == "theta" {
                    gm_core::contact::Axis::Theta
                } else {
                    gm_core::contact::Axis::Slide
                }) {
                    gm_core::contact::Coordinate::Range(r) => r.step.abs(),
                    other => panic!("{other:?} is not sampled"),
                };
                assert!(
                    ((v - prev.coords[axis]).abs() - step_size).abs() < 1e-9,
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
                let si = scene.state_index(&step.state).unwrap();
                let coords = scene.states()[si]
                    .coords_from(
                        step.coords.get("theta").copied(),
                        step.coords.get("slide").copied(),
                    )
                    .unwrap();
                let hold = assess(scene, si, &coords, &others, None, &Solver::default());
                assert!(
                    hold.d.unwrap() > d_min,
                    "step {k}: the remaining fingers do not hold the object"
                );
                assert_eq!(step.cost, scene.planner().regrasp_cost.unwrap_or(0.0));
            }
            StepKind::Transition => {
                assert_ne!(step.state, prev.state);
                assert!(close(&step.stability.pose, &prev.stability.pose));
                assert_eq!(us(step), us(prev));
                assert_eq!(step.cost, 0.0);
            }
        }
    }
    let regrasps = steps.iter().filter(|s| s.kind == StepKind::Regrasp).count();
    assert_eq!(plan.summary.regrasps, regrasps);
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
fn on_a_lattice_of_the_papers_size_slippery_tumbling_needs_regrasps() {
    // Section 7.2: at μ_env = 0.2 the plan is "more careful", with more
    // regrasps than at 0.5. With fingers every 0.125 (96 cells) it is so.
    let fine = |mu: Real| {
        let mut spec = example("tumbling");
        spec.fingers.spacing = 0.125;
        spec.friction.environment = mu;
        plan(spec, 2)
    };
    let (scene, grippy) = fine(0.5);
    check_plan(&scene, &grippy);
    let (scene, slippery) = fine(0.2);
    check_plan(&scene, &slippery);
    assert_eq!(grippy.summary.regrasps, 0);
    assert!(
        slippery.summary.regrasps > grippy.summary.regrasps,
        "{}",
        slippery.summary.regrasps
    );
}

#[test]
fn on_a_lattice_of_the_papers_size_slippery_composite_manipulation_slides_tumbles_and_slides() {
    let mut spec = example("slide-tumble-slide");
    spec.fingers.spacing = 0.125;
    spec.friction.environment = 0.2;
    let (scene, plan) = plan(spec, 2);
    check_plan(&scene, &plan);
    let mut visited: Vec<&str> = plan.steps.iter().map(|s| s.state.as_str()).collect();
    visited.dedup();
    assert_eq!(visited, ["lying", "pivot", "standing"]);
    assert!(plan.summary.regrasps >= 1);
}
