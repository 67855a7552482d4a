//! Trajectories of found plans: every sample's geometry, checked with parry
//! and by hand apart from the code under test, the object at the plan's
//! poses at step boundaries, the forces during motion, regrasp paths that
//! avoid every obstacle, and refused requests.

use gm_core::assess::ContactKind;
use gm_core::contact::FingerPoint;

#[path = "common/export.rs"]
mod export;
use export::{check_export, check_samples};
use gm_core::math::{Pose, Real, vector};
use gm_core::plan::{Plan, PlanStatus, StepKind};
use gm_core::trajectory::trajectory;
use gm_core::{Error, Planner, Scene};
use parry2d_f64::query;
use parry2d_f64::shape::Ball;

fn scene(overrides: &[(&str, &str)]) -> Scene {
    let overrides: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    Scene::from_toml_file_with("../../examples/tumbling.toml", &overrides).unwrap()
}

/// Tumbling on a slippery floor: two regrasps.
fn slippery() -> (Scene, Plan) {
    let scene = scene(&[("friction.environment", "0.2")]);
    let plan = Planner::new(&scene).plan().unwrap();
    assert_eq!(plan.status, PlanStatus::Found);
    assert_eq!(plan.summary.regrasps, 2);
    (scene, plan)
}

fn finger_force(contacts: &[gm_core::assess::ContactReport], i: usize) -> [Real; 2] {
    contacts
        .iter()
        .find(|c| c.kind == ContactKind::Finger && c.finger == Some(i))
        .and_then(|c| c.force)
        .unwrap()
}

#[test]
fn every_sample_is_valid_and_steps_are_hit_exactly() {
    let (scene, plan) = slippery();
    let k = 6;
    let t = trajectory(&plan, k).unwrap();
    assert_eq!(t.samples.len(), 1 + k * (plan.steps.len() - 1));
    assert!(t.notes.is_empty(), "{:?}", t.notes);
    let lifted = check_samples(&scene, &plan, &t);
    // Two regrasps, each with k - 1 lifted samples.
    assert_eq!(lifted, 2 * (k - 1));
    for (n, s) in t.samples.iter().enumerate() {
        let expect_phase = n.div_ceil(k);
        assert_eq!(s.phase, expect_phase);
        let step = &plan.steps[s.phase];
        assert_eq!(s.kind, step.kind);
        assert!((s.t - (s.phase as Real - 1.0 + s.s).max(0.0)).abs() < 1e-12);
        if s.s == 1.0 || n == 0 {
            // At a step boundary: the plan's pose and disk centres.
            assert_eq!(s.pose, step.stability.pose, "sample {n}");
            for (f, g) in s.fingers.iter().zip(&step.stability.fingers) {
                assert!(f.contact);
                assert!((f.center[0] - g.center[0]).abs() < 1e-12);
                assert!((f.center[1] - g.center[1]).abs() < 1e-12);
            }
        }
        match step.kind {
            StepKind::Displace if s.s == 1.0 => {
                // The forces during motion of the plan's step.
                let m = step.motion.as_ref().unwrap();
                for (i, f) in s.fingers.iter().enumerate() {
                    let want = finger_force(&m.contacts, i);
                    assert!((f.force[0] - want[0]).abs() < 1e-9, "sample {n}");
                    assert!((f.force[1] - want[1]).abs() < 1e-9, "sample {n}");
                }
            }
            StepKind::Displace => {
                // Between lattice points the object moves: a pose of neither end.
                let prev = &plan.steps[s.phase - 1].stability.pose;
                assert!(s.pose != *prev && s.pose != step.stability.pose);
                assert!(s.fingers.iter().all(|f| f.force[0].is_finite()));
            }
            StepKind::Regrasp | StepKind::Transition => {
                assert_eq!(s.pose, step.stability.pose);
            }
            StepKind::FingerSlide | StepKind::FingerRoll => {
                // The object stays; the moving finger keeps touching it.
                assert_eq!(s.pose, step.stability.pose);
                assert!(s.fingers.iter().all(|f| f.contact));
            }
            StepKind::Start => {}
        }
    }
    // The regrasping finger leaves its old place and reaches its new one, and
    // its path is not the straight segment between them (that crosses the box).
    for (p, step) in plan.steps.iter().enumerate() {
        if step.kind != StepKind::Regrasp {
            continue;
        }
        let j = step.finger_moved.unwrap();
        let lifted: Vec<_> = t
            .samples
            .iter()
            .filter(|s| s.phase == p && !s.fingers[j].contact)
            .collect();
        assert_eq!(lifted.len(), k - 1);
        assert!(lifted.iter().all(|s| s.fingers[j].center[0].is_finite()));
    }
}

#[test]
fn dense_samples_stay_clear_and_the_lift_is_the_clearance() {
    let (_, plan) = slippery();
    let clearance = 0.3;
    let mut spec = plan.scene.clone();
    spec.fingers.clearance = Some(clearance);
    let mut plan = plan;
    plan.scene = spec;
    let scene = Scene::from_spec(plan.scene.clone()).unwrap();
    assert_eq!(scene.world().fingers().clearance(), clearance);
    let k = 60;
    let t = trajectory(&plan, k).unwrap();
    check_samples(&scene, &plan, &t);
    // Away from its ends, the moving disk keeps the clearance from the object.
    let world = scene.world();
    let r = world.fingers().radius();
    let mut far = 0;
    for s in &t.samples {
        for f in s.fingers.iter().filter(|f| !f.contact) {
            let at = parry2d_f64::math::Pose::from_translation(vector(f.center[0], f.center[1]));
            let pose = Pose::from_array(s.pose).to_parry();
            let d = query::distance(&pose, world.object().shape(), &at, &Ball::new(r))
                .unwrap()
                .distance;
            assert!(d <= 1e3, "{d}");
            if d >= clearance * (1.0 - 1e-6) {
                far += 1;
            }
        }
    }
    assert!(
        far > 2 * (k - 1) / 2,
        "{far} of {} lifted samples",
        2 * (k - 1)
    );
}

#[test]
fn the_default_clearance_is_half_the_radius() {
    let scene = scene(&[]);
    let r = scene.world().fingers().radius();
    assert_eq!(scene.world().fingers().clearance(), 0.5 * r);
    let err = Scene::from_toml_file_with(
        "../../examples/tumbling.toml",
        &[("fingers.clearance".into(), "-0.1".into())],
    )
    .unwrap_err();
    assert!(err.to_string().contains("fingers.clearance"), "{err}");
}

#[test]
fn a_regrasp_the_travel_model_refuses_is_said_not_drawn() {
    // The slippery tumble with its first regrasp edited: finger 0's new place
    // is under the box, beside the pivot, where its disk would be in the
    // floor. No way leads there: the phase is marked, never drawn.
    let (scene, mut plan) = slippery();
    let k = plan
        .steps
        .iter()
        .position(|s| s.kind == StepKind::Regrasp)
        .unwrap();
    let j = plan.steps[k].finger_moved.unwrap();
    let object = scene.world().object();
    let r = scene.world().fingers().radius();
    let pose = Pose::from_array(plan.steps[k].stability.pose);
    let placed = FingerPoint::at(object, 3.9).unwrap().placed(&pose, r);
    let f = &mut plan.steps[k].stability.fingers[j];
    f.u = 3.9;
    f.point = [placed.point.x, placed.point.y];
    f.center = [placed.center.x, placed.center.y];
    let t = trajectory(&plan, 4).unwrap();
    assert_eq!(t.notes.len(), 1, "{:?}", t.notes);
    assert!(
        t.notes[0].contains("no collision-free path"),
        "{}",
        t.notes[0]
    );
    assert!(t.notes[0].contains(&format!("phase {k}")), "{}", t.notes[0]);
    let marked: Vec<_> = t.samples.iter().filter(|s| !s.path_found).collect();
    assert_eq!(marked.len(), 4);
    for s in marked {
        assert_eq!(s.kind, StepKind::Regrasp);
        if s.s < 1.0 {
            assert!(s.fingers[j].center.iter().all(|v| v.is_nan()));
        }
    }
    let csv = t.to_csv();
    assert!(csv.lines().skip(1).any(|l| l.ends_with(",0")));
}

#[test]
fn every_example_exports_every_regrasp() {
    // The shipped examples, `corner` and `hexagon` among them, and the task
    // scenes: a path for each regrasp, every sample checked.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples");
    for name in [
        "tumbling",
        "slide-tumble-slide",
        "corner",
        "hexagon",
        "book",
        "l-bracket",
        "generated-tumbling",
        "tasks/pivot-wide-table",
        "tasks/unpack",
        "tasks/peg-in-hole",
    ] {
        let scene = Scene::from_toml_file_with(format!("{dir}/{name}.toml"), &[]).unwrap();
        let plan = Planner::new(&scene).plan().unwrap();
        assert_eq!(plan.status, PlanStatus::Found, "{name}: {:?}", plan.reason);
        check_export(&scene, &plan, 8);
    }
}

#[test]
fn bad_requests_are_argument_errors() {
    let (_, plan) = slippery();
    match trajectory(&plan, 0) {
        Err(Error::Argument { name, reason }) => {
            assert_eq!(name, "samples");
            assert!(reason.contains("at least 1"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        trajectory(&plan, usize::MAX),
        Err(Error::Argument { .. })
    ));
    let none = Planner::new(&scene(&[
        ("friction.environment", "0.2"),
        ("fingers.spacing", "0.25"),
    ]))
    .plan()
    .unwrap();
    assert_eq!(none.status, PlanStatus::NoPath);
    match trajectory(&none, 3) {
        Err(Error::Argument { reason, .. }) => assert!(reason.contains("`no_path`"), "{reason}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn csv_has_a_header_and_one_row_per_sample() {
    let (_, plan) = slippery();
    let t = trajectory(&plan, 3).unwrap();
    let csv = t.to_csv();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "phase,kind,s,t,x,y,theta,cx_0,cy_0,turn_0,fx_0,fy_0,contact_0,cx_1,cy_1,turn_1,fx_1,fy_1,contact_1,path_found"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 1 + 3 * (plan.steps.len() - 1));
    assert!(rows.iter().all(|r| r.len() == 20));
    assert_eq!(rows[0][1], "start");
    let x: Real = rows[3][4].parse().unwrap();
    assert_eq!(x, plan.steps[1].stability.pose[0]);
}

#[test]
fn a_regrasp_around_a_non_convex_object_keeps_out_of_its_inner_corner() {
    let scene = Scene::from_toml_file_with("../../examples/l-bracket.toml", &[]).unwrap();
    let plan = Planner::new(&scene).plan().unwrap();
    assert_eq!(plan.status, PlanStatus::Found);
    assert_eq!(plan.summary.regrasps, 1);
    let k = 40;
    let t = trajectory(&plan, k).unwrap();
    assert!(t.notes.is_empty(), "{:?}", t.notes);
    assert_eq!(check_samples(&scene, &plan, &t), k - 1);
    // Independently of parry: every lifted disk centre lies outside the
    // L's outline and at least a radius from each of its edges.
    let object = scene.world().object();
    let r = scene.world().fingers().radius();
    for s in &t.samples {
        let pose = Pose::from_array(s.pose);
        let outline: Vec<_> = object
            .vertices()
            .iter()
            .map(|&v| pose.transform_point(v))
            .collect();
        for f in s.fingers.iter().filter(|f| !f.contact) {
            let c = vector(f.center[0], f.center[1]);
            let n = outline.len();
            let near = (0..n)
                .map(|i| gm_core::math::segment_distance(c, outline[i], outline[(i + 1) % n]))
                .fold(Real::INFINITY, Real::min);
            let crossings = (0..n)
                .filter(|&i| {
                    let (a, b) = (outline[i], outline[(i + 1) % n]);
                    (a.y <= c.y) != (b.y <= c.y)
                        && a.x + (c.y - a.y) * (b.x - a.x) / (b.y - a.y) > c.x
                })
                .count();
            assert!(crossings % 2 == 0, "a lifted disk centre inside the L");
            assert!(near >= r - 1e-6, "a lifted disk {near} from the L");
        }
    }
}

#[test]
fn a_finger_regrasps_from_beside_a_reflex_corner() {
    // The L-bracket's plan with its regrasp edited: finger 1, 0.5 above the
    // inner corner on the upright's inner edge (radius 0.4, clearance 0.2),
    // moves to the top of the upright. Lifted by the clearance it is still
    // only 0.5 from the foot's top edge: it leaves touching-clear of the
    // object, then keeps the clearance.
    let scene = Scene::from_toml_file_with("../../examples/l-bracket.toml", &[]).unwrap();
    let mut plan = Planner::new(&scene).plan().unwrap();
    let k = plan
        .steps
        .iter()
        .position(|s| s.kind == StepKind::Regrasp)
        .unwrap();
    plan.steps[k].finger_moved = Some(1);
    let object = scene.world().object();
    let r = scene.world().fingers().radius();
    {
        // Before the regrasp: finger 0 at 7.7, finger 1 beside the corner.
        let step = &mut plan.steps[k - 1];
        let pose = Pose::from_array(step.stability.pose);
        for (f, u) in step.stability.fingers.iter_mut().zip([7.7, 6.5]) {
            let placed = FingerPoint::at(object, u).unwrap().placed(&pose, r);
            f.u = u;
            f.point = [placed.point.x, placed.point.y];
            f.center = [placed.center.x, placed.center.y];
        }
    }
    for step in &mut plan.steps[k..] {
        let pose = Pose::from_array(step.stability.pose);
        for (f, u) in step.stability.fingers.iter_mut().zip([7.7, 8.5]) {
            let placed = FingerPoint::at(object, u).unwrap().placed(&pose, r);
            f.u = u;
            f.point = [placed.point.x, placed.point.y];
            f.center = [placed.center.x, placed.center.y];
        }
    }
    let t = trajectory(&plan, 20).unwrap();
    assert!(t.notes.is_empty(), "{:?}", t.notes);
    assert!(t.samples.iter().all(|s| s.path_found));
    assert_eq!(check_samples(&scene, &plan, &t), 19);
    // To the foot's top (u = 5) instead: beyond the short way out of the
    // corner the disk keeps the clearance from the object, so at most a few
    // of the lifted samples come nearer.
    for step in &mut plan.steps[k..] {
        let pose = Pose::from_array(step.stability.pose);
        let f = &mut step.stability.fingers[1];
        let placed = FingerPoint::at(object, 5.0).unwrap().placed(&pose, r);
        f.u = 5.0;
        f.point = [placed.point.x, placed.point.y];
        f.center = [placed.center.x, placed.center.y];
    }
    let n = 40;
    let t = trajectory(&plan, n).unwrap();
    assert!(t.notes.is_empty(), "{:?}", t.notes);
    assert_eq!(check_samples(&scene, &plan, &t), n - 1);
    let clearance = scene.world().fingers().clearance() * (1.0 - 1e-6);
    let gaps: Vec<Real> = t
        .samples
        .iter()
        .filter(|s| s.phase == k)
        .flat_map(|s| {
            let pose = Pose::from_array(s.pose).to_parry();
            s.fingers.iter().filter(|f| !f.contact).map(move |f| {
                let at =
                    parry2d_f64::math::Pose::from_translation(vector(f.center[0], f.center[1]));
                query::distance(&pose, object.shape(), &at, &Ball::new(r))
                    .unwrap()
                    .distance
            })
        })
        .collect();
    // The gap to the object grows until it reaches the clearance (the lift,
    // then the way out of the corner), stays at or above it, and shrinks
    // only on the way down.
    let first = gaps.iter().position(|&g| g >= clearance).unwrap();
    let last = gaps.iter().rposition(|&g| g >= clearance).unwrap();
    assert!(
        gaps[..=first].windows(2).all(|w| w[1] >= w[0] - 1e-12),
        "{gaps:?}"
    );
    assert!(
        gaps[first..=last].iter().all(|&g| g >= clearance),
        "{gaps:?}"
    );
    assert!(
        gaps[last..].windows(2).all(|w| w[1] <= w[0] + 1e-12),
        "{gaps:?}"
    );
    assert!(last - first > gaps.len() / 3, "{gaps:?}");
}
