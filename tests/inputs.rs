//! The scene keys that say where fingers may be and how θ is carried:
//! `fingers.edges`, `start.fingers`, `goal.fingers`, and plans that start
//! and end at the poses as written.

#[path = "common/export.rs"]
mod export;
#[path = "common/scene.rs"]
mod scene;

use scene::SceneToml;

use gm_core::contact::FingerPoint;
use gm_core::plan::{Plan, PlanStatus, StepKind};
use gm_core::planner::GraphMode;
use gm_core::{Error, Planner, Scene};

const TUMBLING: &str = include_str!("../examples/tumbling.toml");

/// The tumbling box (edges 0 bottom, 1 right, 2 top, 3 left; u in [0, 4),
/// [4, 6), [6, 10), [10, 12)) with `keys` added to its tables.
fn tumbling(fingers: &str, start: &str, goal: &str) -> Result<Scene, Error> {
    scene_with(TUMBLING, fingers, start, goal)
}

/// `base` (the tumbling scene's text) with `keys` added to its tables.
fn scene_with(base: &str, fingers: &str, start: &str, goal: &str) -> Result<Scene, Error> {
    let text = base
        .replacen("[fingers]", &format!("[fingers]\n{fingers}"), 1)
        .replacen(
            "pose = [0.0, 1.0, 0.0]",
            &format!("pose = [0.0, 1.0, 0.0]\n{start}"),
            1,
        )
        .replacen(
            "pose = [3.0, 2.0, -90.0]",
            &format!("pose = [3.0, 2.0, -90.0]\n{goal}"),
            1,
        );
    Scene::from_toml_str_with(&text, Some("tumbling.toml".into()), &[])
}

fn plan(scene: &Scene, mode: GraphMode) -> Plan {
    Planner::new(scene).graph(mode).plan().unwrap()
}

fn us(plan: &Plan, step: usize) -> Vec<f64> {
    plan.steps[step]
        .stability
        .fingers
        .iter()
        .map(|f| f.u)
        .collect()
}

fn edge_of(scene: &Scene, u: f64) -> usize {
    FingerPoint::at(scene.world().object(), u).unwrap().edge
}

#[test]
fn fingers_touch_only_the_listed_edges() {
    let free = tumbling("", "", "").unwrap();
    let free_plan = plan(&free, GraphMode::Lazy);
    // The free plan holds the box on the left edge (3): leaving it out
    // changes the plan, and a restriction can never make it cheaper.
    assert!(
        free_plan.steps.iter().any(|s| s
            .stability
            .fingers
            .iter()
            .any(|f| edge_of(&free, f.u) == 3))
    );
    let top = tumbling("edges = [2, 0]", "", "").unwrap();
    assert_eq!(top.world().fingers().edges(), Some(&[0, 2][..]));
    let lazy = plan(&top, GraphMode::Lazy);
    let eager = plan(&top, GraphMode::Eager);
    assert_eq!(lazy.status, PlanStatus::Found, "{:?}", lazy.reason);
    assert_eq!(lazy.summary.cost, eager.summary.cost);
    assert!(lazy.summary.cost.unwrap() >= free_plan.summary.cost.unwrap());
    for s in &lazy.steps {
        for f in &s.stability.fingers {
            assert!([0, 2].contains(&edge_of(&top, f.u)), "u = {}", f.u);
        }
    }
    export::check_export(&top, &lazy, 3);
    // The plan file checker refuses a finger moved onto a left-out edge.
    let mut bad = lazy.clone();
    bad.scene.fingers.edges = Some(vec![0]);
    let err = bad.check().unwrap_err();
    assert!(err.contains("fingers.edges leaves out"), "{err}");
}

#[test]
fn rolling_fingers_never_roll_onto_a_left_out_edge() {
    // Fingers that roll may pass over a vertex from edge 2 to edge 3 when
    // both are listed; with only edge 2 they stay on it.
    let scene = tumbling("edges = [2]\nmotion = [\"roll\", \"slide\"]", "", "").unwrap();
    let p = plan(&scene, GraphMode::Lazy);
    assert_eq!(p.status, PlanStatus::Found, "{:?}", p.reason);
    assert_eq!(p.summary.cost, plan(&scene, GraphMode::Eager).summary.cost);
    for s in &p.steps {
        for f in &s.stability.fingers {
            assert_eq!(edge_of(&scene, f.u), 2, "{:?} u = {}", s.kind, f.u);
        }
    }
}

#[test]
fn cells_next_in_a_lattice_with_gaps_are_not_neighbours() {
    // With edges 0 and 2 the lattice runs from edge 0's last cell straight
    // to edge 2's first, and wraps from edge 2's last to edge 0's first:
    // neither is a path on the boundary. Within an edge, and over a vertex
    // between two listed edges, paths remain.
    for (edges, path, gone) in [("[0, 2]", (0, 1), (19, 20)), ("[1, 2]", (9, 10), (29, 0))] {
        let scene = tumbling(&format!("edges = {edges}"), "", "").unwrap();
        let world = scene.world();
        let cells = gm_core::lattice::finger_cells(world.object(), world.fingers()).unwrap();
        let c = cells.len() as u16;
        let path_of = |a: u16, b: u16| {
            gm_core::contact::finger::finger_path(world.object(), &cells, a, b, 1.0, 3)
        };
        assert!(path_of(path.0, path.1).is_some(), "{edges}: {path:?}");
        assert!(path_of(path.1, path.0).is_some());
        let (a, b) = gone;
        assert!(path_of(a % c, b % c).is_none(), "{edges}: {gone:?}");
        assert!(path_of(b % c, a % c).is_none());
    }
}

#[test]
fn a_plan_starts_and_ends_with_the_fingers_given() {
    // 7.25 and 10.35 snap to the cells centred at 7.3 and 10.3 (spacing
    // 0.2); the order given does not matter.
    let scene = tumbling("", "fingers = [10.35, 7.25]", "fingers = [10.3, 7.9]").unwrap();
    assert_eq!(scene.start_fingers().map(|c| c.len()), Some(2));
    let lazy = plan(&scene, GraphMode::Lazy);
    assert_eq!(lazy.status, PlanStatus::Found, "{:?}", lazy.reason);
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
    assert!(close(&us(&lazy, 0), &[7.3, 10.3]), "{:?}", us(&lazy, 0));
    let last = lazy.steps.len() - 1;
    let mut end = us(&lazy, last);
    end.sort_by(f64::total_cmp);
    assert!(close(&end, &[7.9, 10.3]), "{end:?}");
    // The free plan keeps the fingers at 7.3 and 10.3 throughout: the
    // goal's fingers cost one regrasp more, and the same cost otherwise.
    let free = plan(&tumbling("", "", "").unwrap(), GraphMode::Lazy);
    assert!(close(&us(&free, free.steps.len() - 1), &[7.3, 10.3]));
    assert_eq!(lazy.summary.regrasps, free.summary.regrasps + 1);
    let eager = plan(&scene, GraphMode::Eager);
    assert_eq!(lazy.summary.cost, eager.summary.cost);
    export::check_export(&scene, &lazy, 3);
    // A plan file whose scene asks for other fingers is refused.
    assert!(lazy.check().is_ok());
    let mut bad = lazy.clone();
    bad.scene.goal.fingers = Some(vec![7.3, 10.3]);
    let err = bad.check().unwrap_err();
    assert!(
        err.contains(
            ".fingers: at u = [7.9, 10.3], but the scene's goal.fingers puts them at [7.3, 10.3]"
        ),
        "{err}"
    );
}

#[test]
fn a_placement_that_does_not_hold_is_no_path_naming_the_key() {
    // 9.5 and 11.3: the left disk at y = -0.3 reaches into the floor.
    for mode in [GraphMode::Lazy, GraphMode::Eager] {
        let scene = tumbling("", "fingers = [9.5, 11.3]", "").unwrap();
        let p = plan(&scene, mode);
        assert_eq!(p.status, PlanStatus::NoPath);
        let reason = p.reason.unwrap();
        assert!(
            reason.contains("start.fingers = [9.500000, 11.300000]"),
            "{reason}"
        );
        assert!(reason.contains("finger 1 penetrates `floor`"), "{reason}");
        // At the goal: 7.3 on the top edge, 11.5 on the left, too far apart.
        let scene = tumbling("", "", "fingers = [7.3, 11.5]").unwrap();
        let p = plan(&scene, mode);
        assert_eq!(p.status, PlanStatus::NoPath);
        let reason = p.reason.unwrap();
        assert!(
            reason.contains("goal.fingers = [7.300000, 11.500000]"),
            "{reason}"
        );
        assert!(reason.contains("more than max_gap = 2"), "{reason}");
    }
}

#[test]
fn bad_finger_keys_are_errors_naming_file_and_key() {
    let cases: [(&str, &str, &str, &str, &str); 10] = [
        ("edges = []", "", "", "fingers.edges", "lists no edge"),
        ("edges = [0, 4]", "", "", "fingers.edges[1]", "no edge 4"),
        ("edges = [2, 2]", "", "", "fingers.edges[1]", "listed twice"),
        (
            "edges = [1]\ncount = 2\nspacing = 2.0",
            "",
            "",
            "fingers.edges",
            "fewer than the 2 fingers",
        ),
        (
            "",
            "fingers = [7.0]",
            "",
            "start.fingers",
            "1 finger positions, but fingers.count is 2",
        ),
        ("", "fingers = [7.0, nan]", "", "start.fingers[1]", "finite"),
        (
            "",
            "",
            "fingers = [4.0, 7.0]",
            "goal.fingers[0]",
            "on a vertex",
        ),
        (
            "edges = [2]",
            "fingers = [7.0, 11.0]",
            "",
            "start.fingers[1]",
            "edge 3, which fingers.edges = [2] leaves out",
        ),
        (
            "",
            "fingers = [7.01, 7.09]",
            "",
            "start.fingers[1]",
            "same finger cell",
        ),
        (
            "",
            "fingers = [7.0, 1e300]",
            "",
            "start.fingers[1]",
            "1e6 perimeters",
        ),
    ];
    for (fingers, start, goal, field, reason) in cases {
        let text = TUMBLING.replacen("count = 2\n", "", usize::from(fingers.contains("count")));
        let text = text.replacen(
            "spacing = 0.2",
            "",
            usize::from(fingers.contains("spacing")),
        );
        match scene_with(&text, fingers, start, goal) {
            Ok(_) => panic!("accepted {fingers:?} {start:?} {goal:?}"),
            Err(Error::Scene(e)) => {
                assert_eq!(e.field, field, "{e}");
                assert!(e.reason.contains(reason), "`{e}` lacks `{reason}`");
                assert!(e.to_string().starts_with("tumbling.toml: "), "{e}");
            }
            Err(other) => panic!("{other}"),
        }
    }
}

#[test]
fn theta_is_carried_from_the_start_as_written() {
    // Start written as 360, goal as 270: the lattice holds 0 to -90.
    let text = TUMBLING
        .replacen("pose = [0.0, 1.0, 0.0]", "pose = [0.0, 1.0, 360.0]", 1)
        .replacen("pose = [3.0, 2.0, -90.0]", "pose = [3.0, 2.0, 270.0]", 1);
    let scene = Scene::from_toml_str(&text).unwrap();
    let p = plan(&scene, GraphMode::Lazy);
    assert_eq!(p.status, PlanStatus::Found);
    let thetas: Vec<f64> = p.steps.iter().map(|s| s.stability.pose[2]).collect();
    assert_eq!(thetas[0], 360.0);
    assert_eq!(*thetas.last().unwrap(), 270.0);
    assert!(thetas.windows(2).all(|w| (w[1] - w[0]).abs() <= 3.0 + 1e-9));
    // Coordinates keep the lattice's values.
    assert_eq!(p.steps.last().unwrap().coords["theta"], -90.0);
    // The checker accepts the carried θ, `gm export` carries it too...
    let back = Plan::from_json(&p.to_json()).unwrap();
    assert_eq!(back.steps.len(), p.steps.len());
    let t = gm_core::trajectory::trajectory(&p, 4).unwrap();
    assert!(
        t.samples
            .windows(2)
            .all(|w| (w[1].pose[2] - w[0].pose[2]).abs() <= 3.0 + 1e-9)
    );
    assert_eq!(t.samples.last().unwrap().pose[2], 270.0);
    export::check_export(&scene, &p, 4);
    // ...and refuses a step whose θ jumps by a whole turn.
    let mut bad = p.clone();
    let k = bad.steps.len() / 2;
    for s in &mut bad.steps[k..] {
        s.stability.pose[2] += 360.0;
    }
    let err = bad.check().unwrap_err();
    assert!(err.contains(&format!("steps[{k}].pose")), "{err}");
    assert!(err.contains("does not carry on"), "{err}");
}

/// A 2 x 2 box alone on a wide table, coarse enough to turn in place
/// several times within a test, with the goal at `goal`.
fn box_turned(goal: [f64; 3]) -> Scene {
    let text = SceneToml::box_on_floor()
        .workspace([-4.5, -0.5], [4.5, 4.0])
        .fingers(2, 0.3, 2.0, 0.5)
        .planner("theta_step", "15.0")
        .planner("slide_step", "1.0")
        .start([0.0, 1.0, 0.0])
        .goal(goal)
        .toml();
    Scene::from_toml_str(&text).unwrap()
}

fn thetas(p: &Plan) -> Vec<f64> {
    p.steps.iter().map(|s| s.stability.pose[2]).collect()
}

#[test]
fn a_plan_ends_at_the_goal_theta_as_written_counting_whole_turns() {
    // One orientation, written four ways: each plan turns the object as
    // written, never the other way round.
    for (goal, lo, hi) in [
        ([2.0, 1.0, -90.0], -90.0, 0.0),
        ([2.0, 1.0, 270.0], 0.0, 270.0),
        ([0.0, 1.0, 180.0], 0.0, 180.0),
        ([0.0, 1.0, -180.0], -180.0, 0.0),
    ] {
        let scene = box_turned(goal);
        let lazy = plan(&scene, GraphMode::Lazy);
        assert_eq!(
            lazy.status,
            PlanStatus::Found,
            "{goal:?}: {:?}",
            lazy.reason
        );
        let t = thetas(&lazy);
        assert_eq!(t[0], 0.0);
        assert_eq!(*t.last().unwrap(), goal[2], "{goal:?}");
        assert!(t.iter().all(|&x| (lo..=hi).contains(&x)), "{goal:?}: {t:?}");
        assert!(t.windows(2).all(|w| (w[1] - w[0]).abs() <= 15.0 + 1e-9));
        lazy.check().unwrap();
        export::check_export(&scene, &lazy, 2);
        // Both modes and both thread counts give this plan.
        let eager = plan(&scene, GraphMode::Eager);
        assert_eq!(eager.summary.cost, lazy.summary.cost, "{goal:?}");
        assert_eq!(thetas(&eager), t, "{goal:?}");
        let one = Planner::new(&scene).threads(1).plan().unwrap();
        assert_eq!(one.summary.cost, lazy.summary.cost, "{goal:?}");
        assert_eq!(thetas(&one), t, "{goal:?}");
    }
    // 270 counter-clockwise costs more than 90 clockwise: three tumbles and
    // the slides back, against one tumble.
    let cw = plan(&box_turned([2.0, 1.0, -90.0]), GraphMode::Lazy);
    let ccw = plan(&box_turned([2.0, 1.0, 270.0]), GraphMode::Lazy);
    assert!(ccw.summary.cost.unwrap() > cw.summary.cost.unwrap());
}

#[test]
fn a_goal_turn_that_no_plan_makes_is_no_path_naming_the_turn_that_is_reached() {
    // The tumbling box stands against a wall: it turns clockwise only.
    for mode in [GraphMode::Lazy, GraphMode::Eager] {
        let text = TUMBLING.replacen("pose = [3.0, 2.0, -90.0]", "pose = [3.0, 2.0, 270.0]", 1);
        let p = plan(&Scene::from_toml_str(&text).unwrap(), mode);
        assert_eq!(p.status, PlanStatus::NoPath);
        let reason = p.reason.unwrap();
        assert!(reason.contains("goal θ = 270 as written"), "{reason}");
        assert!(reason.contains("reached at θ = -90"), "{reason}");
    }
    // More whole turns than the search looks for: refused by its budget,
    // at once, naming it.
    let p = plan(
        &box_turned([2.0, 1.0, 270.0 + 5.0 * 360.0]),
        GraphMode::Lazy,
    );
    assert_eq!(p.status, PlanStatus::NoPath);
    let reason = p.reason.unwrap();
    assert!(reason.contains("asks for 6 whole turns more"), "{reason}");
    assert!(reason.contains("at most 4 more"), "{reason}");
    assert!(reason.contains("reached at θ = -90"), "{reason}");
}

#[test]
fn a_displacement_step_in_a_plan_file_keeps_its_kind() {
    // Unchanged by carrying θ: a displacement is still one lattice step.
    let scene = tumbling("", "", "").unwrap();
    let p = plan(&scene, GraphMode::Lazy);
    assert!(p.steps[1..].iter().all(|s| s.kind == StepKind::Displace));
    assert!(p.check().is_ok());
}

/// The tumbling box with a pebble (a square of half-size `half`) where the
/// box's top-left vertex passes at θ = `at` degrees, `out` further from the
/// pivot (vertex 1 at (2, 0)).
fn with_pebble(at: f64, out: f64, half: f64) -> Scene {
    let (s, c) = at.to_radians().sin_cos();
    let (x, y) = (-4.0, 2.0);
    let k = 1.0 + out / 20f64.sqrt();
    let (px, py) = (2.0 + k * (c * x - s * y), k * (s * x + c * y));
    let pebble = format!(
        "[[environment]]\nname = \"pebble\"\npolygon = [[{}, {}], [{}, {}], [{}, {}], [{}, {}]]\n\n[friction]",
        px - half,
        py - half,
        px + half,
        py - half,
        px + half,
        py + half,
        px - half,
        py + half
    );
    Scene::from_toml_str(&TUMBLING.replacen("[friction]", &pebble, 1)).unwrap()
}

#[test]
fn a_collision_between_the_arc_samples_is_found() {
    // θ steps of -3° with 3 interior samples check -0.75°, -1.5°, -2.25°:
    // the pebble at -1.125° lies between them, clear of the box at every
    // sample, and the box's corner sweeps through it.
    let scene = with_pebble(-1.125, 0.0, 0.004);
    let world = scene.world();
    let state = &scene.states()[0];
    let q = |theta: f64| gm_core::contact::Coords {
        theta,
        slide: Some(2.0),
    };
    for k in 0..=4 {
        let pose = state.pose(world.object(), &q(-0.75 * k as f64)).unwrap();
        assert!(
            gm_core::contact::check_object(world, &pose).is_ok(),
            "sample {k}"
        );
    }
    let shapes = gm_core::contact::SweepShapes::of_world(world);
    let sweep = gm_core::contact::check_sweep(world, &shapes, state, &q(0.0), &q(-3.0), &[]);
    assert!(sweep.is_err());
    // Every plan turns the box through that arc: none is left.
    let p = plan(&scene, GraphMode::Lazy);
    assert_eq!(p.status, PlanStatus::NoPath, "{:?}", p.summary);
    assert_eq!(plan(&scene, GraphMode::Eager).status, PlanStatus::NoPath);
    // 0.01 further out than the corner's circle the box misses it.
    let clear = with_pebble(-1.125, 0.01, 0.004);
    let world = clear.world();
    let state = &clear.states()[0];
    let shapes = gm_core::contact::SweepShapes::of_world(world);
    let sweep = gm_core::contact::check_sweep(world, &shapes, state, &q(0.0), &q(-3.0), &[]);
    assert!(sweep.is_ok());
    // Out of the finger disks' reach too (6.3 from the pivot), the plan is
    // the plain tumbling plan.
    let far = with_pebble(-1.125, 2.5, 0.004);
    let free = plan(&tumbling("", "", "").unwrap(), GraphMode::Lazy);
    assert_eq!(plan(&far, GraphMode::Lazy).summary.cost, free.summary.cost);
}

#[test]
fn the_sweep_bounds_hold_along_every_arc_of_the_examples() {
    // sup |x'| and sup |x''| of the object's origin along each lattice arc,
    // against finite differences of the poses themselves (an independent
    // reading of the same motion), on states with one and two contacts and
    // with corner contacts.
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/");
    let mut arcs = 0;
    for name in [
        "tumbling",
        "step",
        "l-bracket",
        "tasks/box-into-corner",
        "tasks/crate-onto-step",
    ] {
        let scene = Scene::from_toml_file(format!("{dir}{name}.toml")).unwrap();
        let object = scene.world().object();
        for state in scene.states() {
            let points = state.lattice().points();
            for a in points {
                for b in points {
                    let turn = b.theta - a.theta;
                    let slid = b.slide.zip(a.slide).map_or(0.0, |(x, y)| x - y);
                    let one_step = (turn > 0.0 && turn <= 5.0 && slid == 0.0)
                        || (turn == 0.0 && slid > 0.0 && slid <= 0.5);
                    if !one_step {
                        continue;
                    }
                    let (speed, accel) = state.segment_bounds(object, a, b).unwrap();
                    arcs += 1;
                    let x = |s: f64| state.pose(object, &a.lerp(b, s)).unwrap().position;
                    let n = 32;
                    let dt = 1.0 / n as f64;
                    for k in 1..n {
                        let s = k as f64 * dt;
                        let v = (x(s + dt) - x(s - dt)).length() / (2.0 * dt);
                        let acc = (x(s + dt) - x(s) * 2.0 + x(s - dt)).length() / (dt * dt);
                        assert!(
                            v <= speed * (1.0 + 1e-6) + 1e-9,
                            "{name} {}: {v} > {speed}",
                            state.name()
                        );
                        assert!(
                            acc <= accel * (1.0 + 1e-3) + 1e-6,
                            "{name} {}: {acc} > {accel}",
                            state.name()
                        );
                    }
                }
            }
        }
    }
    assert!(arcs > 100, "{arcs}");
}
