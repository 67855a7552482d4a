//! Contact states generated from the geometry: the environment's boundary,
//! the states and their ranges, aligned lattices, and the scene errors of
//! generation; and hand-written states on parallel lines.

use gm_core::Scene;
use gm_core::math::Real;
use gm_core::states::boundary::boundary;

#[path = "common/examples.rs"]
mod examples;
#[path = "common/scene.rs"]
mod scene_toml;

use examples::example_spec as example;
use scene_toml::SceneToml;

fn scene(text: &str) -> gm_core::error::Result<Scene> {
    Scene::from_toml_str(text)
}

/// A 2 x 2 box on a floor, lying at [0, 1, 0], standing at [2, 1, -90].
fn box_scene() -> SceneToml {
    SceneToml::box_on_floor()
        .start([0.0, 1.0, 0.0])
        .goal([2.0, 1.0, -90.0])
}

#[test]
fn a_step_on_a_floor_splits_the_floor_and_hides_its_own_bottom() {
    let scene = Scene::from_spec(example("step")).unwrap();
    let b = boundary(scene.world(), scene.length_scale());
    let names: Vec<&str> = b.pieces.iter().map(|p| p.name.as_str()).collect();
    // The floor under the step is covered, so is the step's bottom edge.
    assert_eq!(
        names,
        ["floor/1", "floor/2", "step.e1", "step.e2", "step.e3"]
    );
    let floor1 = &b.pieces[0].edge;
    let floor2 = &b.pieces[1].edge;
    assert_eq!((floor1.lo, floor1.hi), (Real::NEG_INFINITY, 3.0));
    assert_eq!((floor2.lo, floor2.hi), (9.0, Real::INFINITY));
    // The step's top corners only: the bottom ones stand on the floor.
    let corners: Vec<&str> = b.corners.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(corners, ["step.v2", "step.v3"]);
}

#[test]
fn a_floor_and_a_wall_meet_in_a_corner_that_is_no_pivot() {
    let scene = Scene::from_spec(example("corner")).unwrap();
    let b = boundary(scene.world(), scene.length_scale());
    assert!(b.corners.is_empty(), "{:?}", b.corners);
    let floor = &b.pieces[0].edge;
    let wall = &b.pieces[1].edge;
    assert_eq!((floor.lo, floor.hi), (Real::NEG_INFINITY, 5.0));
    // The wall's line runs upwards from the floor.
    assert_eq!((wall.lo, wall.hi), (0.0, Real::INFINITY));
}

#[test]
fn the_states_of_a_box_on_a_floor_are_its_faces_and_vertices() {
    let text = box_scene().workspace([-4.0, -1.0], [4.0, 4.0]).toml();
    let scene = scene(&text).unwrap();
    let mut names: Vec<&str> = scene.states().iter().map(|s| s.name()).collect();
    names.sort_unstable();
    assert_eq!(
        names,
        [
            "e0@floor", "e1@floor", "e2@floor", "e3@floor", "v0@floor", "v1@floor", "v2@floor",
            "v3@floor"
        ]
    );
    let world = scene.world();
    let o = world.object();
    for st in scene.states() {
        // Each range's ends are valid configurations with every contact
        // on its line, and the θ span of a vertex is its exterior angle.
        let (lo, hi) = st.coordinate(gm_core::contact::Axis::Theta).span().unwrap();
        if st.name().starts_with('v') {
            assert!((hi - lo - 90.0).abs() < 1e-9, "{}: {lo}..{hi}", st.name());
        } else {
            assert_eq!(lo, hi);
        }
        let points = st.lattice().points();
        assert!(!points.is_empty());
        let valid = points
            .iter()
            .filter(|q| {
                let pose = st.pose(o, q).unwrap();
                st.environment_contacts(world, &pose, None).is_ok()
                    && gm_core::contact::check_object(world, &pose).is_ok()
            })
            .count();
        assert!(valid > 0, "{}", st.name());
    }
    // The start is a lattice point of its states: the lying face and the two
    // bottom vertices' flush rows.
    let graph = scene.contact_graph().unwrap();
    let start: Vec<&str> = graph
        .start
        .iter()
        .map(|&s| scene.states()[s].name())
        .collect();
    assert_eq!(start, ["v0@floor", "v1@floor", "e0@floor"]);
    // Faces meet their vertices: lying joins v0 and v1, standing v1 and v2.
    let names = |s: usize| scene.states()[s].name();
    let edges: Vec<(&str, &str)> = graph
        .edges
        .iter()
        .map(|e| (names(e.a), names(e.b)))
        .collect();
    for pair in [
        ("v0@floor", "e0@floor"),
        ("v1@floor", "e0@floor"),
        ("v1@floor", "e1@floor"),
    ] {
        assert!(edges.contains(&pair), "{pair:?} not in {edges:?}");
    }
    assert!(!edges.contains(&("v0@floor", "e1@floor")));
    // The k shortest paths start in a start state and end in a goal state.
    let paths = graph.paths(4);
    assert!(!paths.is_empty());
    for p in &paths {
        assert!(graph.start.contains(&p.states[0]));
        assert!(graph.goal.contains(p.states.last().unwrap()));
    }
    assert!(paths.windows(2).all(|w| w[0].cost <= w[1].cost));
}

#[test]
fn a_face_state_and_its_pivot_share_lattice_points_exactly_where_the_face_lies_flush() {
    let scene = Scene::from_spec(example("generated-tumbling")).unwrap();
    let world = scene.world();
    let o = world.object();
    let face = &scene.states()[scene.state_index("e0@floor").unwrap()];
    let pivot = &scene.states()[scene.state_index("v1@floor").unwrap()];
    let tol = 1e-6 * scene.length_scale();
    let mut shared = 0;
    for q in face.lattice().points() {
        let pose = face.pose(o, q).unwrap();
        if gm_core::contact::check_object(world, &pose).is_err() {
            continue;
        }
        if let Some(c) = pivot.coords_at(world, &pose, tol) {
            // Where the face's pose is a pivot configuration, it is a lattice
            // point of the pivot too: no arithmetic left to the user.
            assert!(pivot.lattice_point(&c).is_some(), "{c:?}");
            assert_eq!(c.theta, 0.0);
            shared += 1;
        }
    }
    assert!(shared >= 3, "{shared}");
}

#[test]
fn an_unbounded_state_needs_a_workspace_and_the_workspace_must_hold_start_and_goal() {
    let e = scene(&box_scene().toml()).unwrap_err().to_string();
    assert!(e.contains("workspace") && e.contains("without end"), "{e}");
    let e = scene(&box_scene().workspace([-4.0, -1.0], [1.5, 4.0]).toml())
        .unwrap_err()
        .to_string();
    assert!(e.contains("workspace") && e.contains("goal pose"), "{e}");
    let e = scene(&box_scene().workspace([4.0, -1.0], [1.5, 4.0]).toml())
        .unwrap_err()
        .to_string();
    assert!(e.contains("workspace.max"), "{e}");
    // A lattice too fine is refused before it is built.
    let text = box_scene()
        .planner("slide_step", "1e-5")
        .workspace([-400.0, -1.0], [400.0, 4.0])
        .toml();
    let e = scene(&text).unwrap_err().to_string();
    assert!(
        e.contains("planner.slide_step") && e.contains("lattice"),
        "{e}"
    );
    for (key, value) in [
        ("theta_step", "0.0"),
        ("theta_step", "120.0"),
        ("slide_step", "-1.0"),
        ("contact_paths", "0"),
    ] {
        let text = box_scene()
            .planner(key, value)
            .workspace([-4.0, -1.0], [4.0, 4.0])
            .toml();
        let e = scene(&text).unwrap_err().to_string();
        assert!(
            e.contains(&format!("planner.{key}")),
            "{key} = {value}: {e}"
        );
    }
}

#[test]
fn a_hand_written_state_on_two_parallel_edges_fixes_theta_and_slides() {
    // Vertex 0 on the floor, vertex 1 on a ledge 1 higher: the box tilts by
    // asin(1/2) = 30° (or 150°) and may slide along both.
    let text = SceneToml::box_on_floor()
        .polygon("ledge", &[[0.0, -1.0], [6.0, -1.0], [6.0, 1.0], [0.0, 1.0]])
        .state(
            r#"name = "tilted"
contacts = [{ vertex = 0, on = "floor" }, { vertex = 1, on = "ledge.2" }]
theta = 30.0
slide = { from = -1.5, to = -1.0, step = 0.25 }
"#,
        )
        .at([-0.6339745962155614, 1.3660254037844386, 30.0])
        .toml();
    // Without theta the message gives both solutions; with slide missing, it
    // asks for the slide.
    let without = text.replace("theta = 30.0\n", "");
    let e = scene(&without).unwrap_err().to_string();
    assert!(
        e.contains("state[0].theta") && e.contains("30.000000°") && e.contains("150.000000°"),
        "{e}"
    );
    let e = scene(&text.replace("theta = 30.0", "theta = 31.0"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("neither"), "{e}");
    let e = scene(&text.replace("slide = { from = -1.5, to = -1.0, step = 0.25 }\n", ""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("state[0].slide"), "{e}");
    let s = scene(&text).unwrap();
    let st = &s.states()[0];
    assert_eq!(st.lattice_size(), 3);
    let world = s.world();
    for q in st.lattice().points() {
        let pose = st.pose(world.object(), q).unwrap();
        assert_eq!(pose.theta_deg, 30.0);
        let p0 = pose.transform_point(world.object().vertex(0));
        let p1 = pose.transform_point(world.object().vertex(1));
        assert!(
            p0.y.abs() < 1e-12 && (p1.y - 1.0).abs() < 1e-12,
            "{p0:?} {p1:?}"
        );
        assert!((p0.x - q.slide.unwrap()).abs() < 1e-12);
        st.environment_contacts(world, &pose, None).unwrap();
    }
}
