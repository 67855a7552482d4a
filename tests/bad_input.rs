//! Every kind of bad scene gets an error naming the field and the reason
//! (the table "Bad input" in the README, row for row).

use gm_core::{Error, Planner, Scene};

const TUMBLING: &str = include_str!("../examples/tumbling.toml");
const THREE: &str = include_str!("../examples/slide-tumble-slide.toml");

/// Replaces `from` by `to` in `base` (which must contain it) and parses.
fn edit(base: &str, from: &str, to: &str) -> Result<Scene, Error> {
    assert!(base.contains(from), "the example lacks {from:?}");
    Scene::from_toml_str(&base.replacen(from, to, 1))
}

fn expect(result: Result<Scene, Error>, field: &str, reason: &str) {
    match result {
        Ok(_) => panic!("accepted; expected an error at {field}: {reason}"),
        Err(Error::Scene(e)) => {
            assert_eq!(e.field, field, "{e}");
            assert!(e.reason.contains(reason), "`{}` lacks `{reason}`", e.reason);
        }
        Err(other) => panic!("{other}"),
    }
}

#[test]
fn malformed_toml_gives_line_and_column() {
    let r = edit(TUMBLING, "[friction]", "[friction");
    let Err(Error::Scene(e)) = r else { panic!() };
    assert_eq!(e.location, Some((12, 10)), "{e}");
    assert!(e.to_string().starts_with("scene:12:10: friction"), "{e}");
}

#[test]
fn unknown_keys_are_rejected_with_the_nearest_valid_one() {
    expect(
        edit(TUMBLING, "environment = 0.5", "enviroment = 0.5"),
        "friction",
        "did you mean `environment`?",
    );
    expect(
        edit(
            TUMBLING,
            "arc_samples = 3",
            "arc_samples = 3\nverbose = true",
        ),
        "planner",
        "unknown key `verbose`",
    );
}

#[test]
fn missing_fields_are_named() {
    expect(
        edit(TUMBLING, "weight = 1.0\n", ""),
        "object.weight",
        "missing field `weight`",
    );
    expect(
        edit(TUMBLING, "step = -3.0 ", ""),
        "state[0].theta.step",
        "missing field `step`",
    );
}

#[test]
fn wrong_types_are_named() {
    expect(
        edit(TUMBLING, "count = 2", "count = \"two\""),
        "fingers.count",
        "invalid type",
    );
    expect(
        edit(TUMBLING, "slide = 2.0 ", "slide = \"x\" "),
        "state[0].slide",
        "a number or a range",
    );
}

#[test]
fn non_finite_numbers_are_rejected() {
    expect(
        edit(TUMBLING, "weight = 1.0", "weight = nan"),
        "object.weight",
        "finite",
    );
    expect(
        edit(TUMBLING, "fingers = 0.5", "fingers = inf"),
        "friction.fingers",
        "finite",
    );
    expect(
        edit(
            TUMBLING,
            "pose = [0.0, 1.0, 0.0]",
            "pose = [0.0, -inf, 0.0]",
        ),
        "start.pose",
        "finite",
    );
    expect(
        edit(TUMBLING, "slide = 2.0 ", "slide = nan "),
        "state[0].slide",
        "finite",
    );
}

#[test]
fn bad_polygons_are_rejected() {
    let v = "vertices = [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]]";
    let case = |to: &str| edit(TUMBLING, v, to);
    expect(
        case("vertices = [[-2.0, 1.0], [2.0, 1.0], [2.0, -1.0], [-2.0, -1.0]]"),
        "object.vertices",
        "clockwise",
    );
    // A pentagram: every turn is convex but it winds twice.
    let star = "vertices = [[0.0, 1.0], [-0.588, -0.809], [0.951, 0.309], [-0.951, 0.309], [0.588, -0.809]]";
    expect(case(star), "object.vertices", "self-intersecting");
    expect(
        case("vertices = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]"),
        "object.vertices",
        "degenerate",
    );
    expect(
        case("vertices = [[0.0, 0.0], [1.0, 0.0]]"),
        "object.vertices",
        "at least 3",
    );
    expect(
        case("vertices = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]"),
        "object.vertices",
        "coincide",
    );
    // A non-convex object is a scene (its reflex vertex 3 is no support).
    let notched = "vertices = [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [0.0, 0.0], [-2.0, 1.0]]";
    case(notched).unwrap();
    // A bow tie: edges 0 and 2 cross.
    expect(
        case("vertices = [[-2.0, -1.0], [2.0, 1.0], [2.0, -1.0], [-2.0, 1.0]]"),
        "object.vertices",
        "self-intersecting: edges 0 and 2 meet",
    );
    // A vertex on a non-adjacent edge: the outline touches itself.
    expect(
        case("vertices = [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [0.0, -1.0], [-2.0, 1.0]]"),
        "object.vertices",
        "self-intersecting",
    );
    // A spike that doubles back on itself.
    expect(
        case("vertices = [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [2.0, 0.0], [-2.0, 1.0]]"),
        "object.vertices",
        "self-intersecting",
    );
    expect(
        case("vertices = [[-2.0, -1.0], [0.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]]"),
        "object.vertices",
        "vertex 1 lies on the line",
    );
    let step = "[[environment]]\nname = \"step\"\npolygon = [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]]\n\n[friction]";
    expect(
        edit(TUMBLING, "[friction]", step),
        "environment[1].polygon",
        "clockwise",
    );
    // Environment polygons get the same checks: a self-intersecting one.
    let bow = "[[environment]]\nname = \"step\"\npolygon = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]\n\n[friction]";
    expect(
        edit(TUMBLING, "[friction]", bow),
        "environment[1].polygon",
        "self-intersecting",
    );
    let flat = "[[environment]]\nname = \"step\"\npolygon = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]\n\n[friction]";
    expect(
        edit(TUMBLING, "[friction]", flat),
        "environment[1].polygon",
        "degenerate",
    );
}

#[test]
fn contacts_must_name_what_exists() {
    expect(
        edit(TUMBLING, "vertex = 1,", "vertex = 4,"),
        "state[0].contacts[0].vertex",
        "has 4 vertices (0 to 3); 4",
    );
    expect(
        edit(TUMBLING, "on = \"floor\" }", "on = \"flor\" }"),
        "state[0].contacts[0].on",
        "no environment element named `flor`",
    );
    expect(
        edit(TUMBLING, "on = \"floor\" }", "on = \"floor.2\" }"),
        "state[0].contacts[0].on",
        "half-plane",
    );
    expect(
        edit(THREE, "{ edge = 0,", "{ edge = 7,"),
        "state[0].contacts[0].edge",
        "7 does not exist",
    );
    expect(
        edit(
            TUMBLING,
            "{ vertex = 1, on = \"floor\" }",
            "{ vertex = 1, edge = 2, on = \"floor\" }",
        ),
        "state[0].contacts[0]",
        "a contact is",
    );
    expect(
        edit(
            TUMBLING,
            "{ vertex = 1, on = \"floor\" }",
            "{ env_vertex = \"floor.0\", on_edge = 1 }",
        ),
        "state[0].contacts[0].env_vertex",
        "half-plane: it has no corners",
    );
}

#[test]
fn negative_friction_and_limits_are_rejected() {
    expect(
        edit(TUMBLING, "environment = 0.5", "environment = -0.1"),
        "friction.environment",
        "negative",
    );
    expect(
        edit(
            TUMBLING,
            "finger_normal_force = 10.0",
            "finger_normal_force = 0.0",
        ),
        "limits.finger_normal_force",
        "positive",
    );
    expect(
        edit(TUMBLING, "d_min = 0.05", "d_min = -1"),
        "planner.d_min",
        "negative",
    );
    expect(
        edit(TUMBLING, "radius = 1.0", "radius = -1.0"),
        "fingers.radius",
        "positive",
    );
}

#[test]
fn bad_ranges_are_rejected() {
    expect(
        edit(TUMBLING, "step = -3.0", "step = 0.0"),
        "state[0].theta.step",
        "must not be zero",
    );
    expect(
        edit(TUMBLING, "step = -3.0", "step = 3.0"),
        "state[0].theta.step",
        "flip its sign",
    );
    expect(
        edit(TUMBLING, "step = -3.0", "step = -7.0"),
        "state[0].theta",
        "does not reach its end",
    );
}

#[test]
fn coordinates_must_match_the_degrees_of_freedom() {
    expect(
        edit(TUMBLING, "slide = 2.0 ", ""),
        "state[0].slide",
        "give `slide`",
    );
    expect(
        edit(
            THREE,
            "slide = { from = -6.0",
            "theta = 0.0\nslide = { from = -6.0",
        ),
        "state[0].theta",
        "omit `theta`",
    );
    expect(
        edit(
            TUMBLING,
            "theta = { from = 0.0, to = -90.0, step = -3.0 }  # degrees\n",
            "",
        ),
        "state[0].theta",
        "give `theta`",
    );
    expect(
        edit(
            TUMBLING,
            "contacts = [{ vertex = 1, on = \"floor\" }]",
            "contacts = [{ vertex = 1, on = \"floor\" }, { vertex = 0, on = \"floor\" }]",
        ),
        "state[0].contacts",
        "are the face of object edge 0",
    );
    expect(
        edit(
            THREE,
            "contacts = [{ edge = 0, on = \"floor\" }]",
            "contacts = [{ edge = 0, on = \"floor\" }, { edge = 2, on = \"floor\" }]",
        ),
        "state[0].contacts[1]",
        "needs θ = 180",
    );
}

#[test]
fn fingers_too_large_for_the_object_are_rejected() {
    let big = TUMBLING.replace("count = 2", "count = 8");
    expect(
        edit(&big, "radius = 1.0", "radius = 2.0"),
        "fingers.radius",
        "cannot fit around the object",
    );
    expect(
        edit(TUMBLING, "spacing = 0.2 ", "spacing = 13.0 "),
        "fingers.spacing",
        "longer than the object's perimeter",
    );
    expect(
        edit(TUMBLING, "count = 2", "count = 0"),
        "fingers.count",
        "between 1 and 8",
    );
}

#[test]
fn an_unknown_finger_gap_reading_is_rejected() {
    expect(
        edit(
            TUMBLING,
            "spacing = 0.2 ",
            "spacing = 0.2\ngap = \"centres\" ",
        ),
        "fingers.gap",
        "`centres` is not a distance between fingers: use \"surface\"",
    );
    for ok in ["surface", "contact_points"] {
        let scene = edit(
            TUMBLING,
            "spacing = 0.2 ",
            &format!("spacing = 0.2\ngap = \"{ok}\" "),
        )
        .unwrap();
        assert_eq!(scene.world().fingers().gap().as_str(), ok);
    }
}

/// The tumbling scene with a block whose corner 3 is at (5, 1), and a second
/// state where that corner touches the object's bottom edge (length 4) at
/// `slide` from vertex 0.
fn corner_scene(slide: &str) -> Result<Scene, Error> {
    let post = "[[environment]]\nname = \"post\"\npolygon = [[5.0, 0.0], [6.0, 0.0], [6.0, 1.0], [5.0, 1.0]]\n\n[friction]";
    let with_post = TUMBLING.replacen("[friction]", post, 1);
    let state = format!(
        "[[state]]\nname = \"corner\"\ncontacts = [{{ env_vertex = \"post.3\", on_edge = 0 }}]\ntheta = 0.0\nslide = {slide}\n\n[start]"
    );
    edit(&with_post, "[start]", &state)
}

#[test]
fn a_corner_contact_beyond_its_edge_is_rejected() {
    assert!(corner_scene("2.0").is_ok());
    assert!(corner_scene("{ from = 0.0, to = 4.0, step = 0.5 }").is_ok());
    expect(
        corner_scene("5.0"),
        "state[1].slide",
        "must lie in [0, 4] (the edge's length); the slide runs from 5 to 5",
    );
    expect(
        corner_scene("{ from = 0.5, to = 4.5, step = 0.5 }"),
        "state[1].slide",
        "the slide runs from 0.5 to 4.5",
    );
    expect(
        corner_scene("{ from = 2.0, to = -1.0, step = -1.0 }"),
        "state[1].slide",
        "the slide runs from -1 to 2",
    );
}

#[test]
fn duplicate_names_and_versions_are_rejected() {
    expect(
        edit(THREE, "name = \"standing\"", "name = \"lying\""),
        "state[2].name",
        "duplicate state name",
    );
    expect(
        edit(TUMBLING, "version = 1", "version = 2"),
        "version",
        "not supported",
    );
}

#[test]
fn a_lattice_over_the_node_budget_is_refused_before_sampling() {
    let scene = edit(
        TUMBLING,
        "arc_samples = 3",
        "arc_samples = 3\nmax_candidates = 1000",
    )
    .unwrap();
    // The eager graph evaluates every candidate: the lattice's count decides.
    match Planner::new(&scene).graph(gm_core::GraphMode::Eager).plan() {
        Err(Error::Scene(e)) => {
            assert_eq!(e.field, "planner.max_candidates");
            assert!(
                e.reason
                    .contains("111600 candidates, more than the budget of 1000"),
                "{e}"
            );
        }
        other => panic!("{other:?}"),
    }
    // The lazy one counts what it evaluates, first the finger sets at the
    // start's and goal's lattice points, C(60, 2) = 1770 at each: over the
    // budget, it stops before evaluating any, with a plan that says so.
    let plan = Planner::new(&scene).plan().unwrap();
    assert_eq!(plan.status, gm_core::PlanStatus::OverBudget);
    let reason = plan.reason.unwrap();
    assert!(
        reason.contains(
            "planner.max_candidates: the finger sets at the start's and goal's 2 lattice points number 3540, more than the budget of 1000"
        ),
        "{reason}"
    );
    assert_eq!(plan.stats.nodes_evaluated, 0);
}

#[test]
fn the_lazy_search_measures_the_finger_sets_it_evaluates() {
    // The plan evaluates 4994 finger sets of 111,600 candidates.
    let with = |budget: u64| {
        let scene = edit(
            TUMBLING,
            "arc_samples = 3",
            &format!("arc_samples = 3\nmax_candidates = {budget}"),
        )
        .unwrap();
        Planner::new(&scene).threads(2).plan().unwrap()
    };
    let full = with(111_600);
    assert_eq!(full.status, gm_core::PlanStatus::Found);
    let evaluated = full.stats.nodes_evaluated;
    assert!(evaluated < 10_000, "{evaluated}");
    // At exactly what it evaluates, the same plan.
    let same = with(evaluated);
    assert_eq!(same.status, gm_core::PlanStatus::Found);
    assert_eq!(same.summary.cost, full.summary.cost);
    // Under it, the search stops with a plan that gives the figure.
    let stopped = with(evaluated - 1);
    assert_eq!(stopped.status, gm_core::PlanStatus::OverBudget);
    let reason = stopped.reason.unwrap();
    assert!(
        reason.contains("planner.max_candidates: the search evaluated")
            && reason.contains(&format!("more than the budget of {}", evaluated - 1)),
        "{reason}"
    );
    assert!(stopped.steps.is_empty());
}

#[test]
fn errors_name_the_file() {
    let dir = std::env::temp_dir().join(format!("gm-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, TUMBLING.replace("weight = 1.0", "weight = -1.0")).unwrap();
    let e = Scene::from_toml_file(&path).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!(
            "{}: object.weight: must be positive",
            path.display()
        )),
        "{e}"
    );
    let e = Scene::from_toml_file(dir.join("missing.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("missing.toml") && e.contains("No such file"),
        "{e}"
    );
}

// ---- Bounded memory and input size ----

#[test]
fn a_tiny_finger_spacing_is_refused_before_any_cell_is_placed() {
    // 12 / 1e-9 = 1.2e10 cells would be hundreds of gigabytes of finger
    // points; the count is arithmetic, so the refusal allocates nothing.
    for spacing in ["1e-9", "1e-7"] {
        expect(
            edit(TUMBLING, "spacing = 0.2", &format!("spacing = {spacing}")),
            "fingers.spacing",
            "more than the 65536 the planner can index",
        );
    }
    // The lattice itself refuses a spacing that slipped past validation:
    // `lattice::tests::a_spacing_past_validation_is_refused`.
}

#[test]
fn a_lattice_over_the_memory_budget_is_refused_up_front() {
    // 12000 cells, 31 lattice points, 2 fingers: 4.46e9 candidates. With the
    // node budget raised out of the way, the memory estimate refuses it.
    let scene = edit(
        TUMBLING,
        "arc_samples = 3",
        "arc_samples = 3\nmax_candidates = 1000000000000",
    )
    .unwrap()
    .to_toml_string()
    .replace("spacing = 0.2", "spacing = 0.001");
    let scene = Scene::from_toml_str(&scene).unwrap();
    let size = gm_core::lattice::LatticeSize::of(scene.world(), scene.states());
    assert_eq!(size.cells, 12000);
    assert_eq!(size.candidates, Some(31 * 12000 * 12000));
    // Distinct cells only: 12000 · 11999 placements, half of them as sets.
    assert_eq!(size.max_nodes, Some(31 * 12000 * 11999));
    assert_eq!(size.max_sets, Some(31 * 12000 * 11999 / 2));
    match Planner::new(&scene).graph(gm_core::GraphMode::Eager).plan() {
        Err(Error::Scene(e)) => {
            assert_eq!(e.field, "planner.max_memory", "{e}");
            assert!(e.reason.contains("over the budget of 4.0 GiB"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // The lazy graph holds the lattice points' geometry (15 MiB), then
    // counts the finger sets at the start's and goal's lattice points,
    // C(12000, 2) at each, and stops before evaluating any.
    let plan = Planner::new(&scene).plan().unwrap();
    assert_eq!(plan.status, gm_core::PlanStatus::OverBudget);
    let reason = plan.reason.unwrap();
    assert!(
        reason.contains("planner.max_memory: the lattice points' geometry and the finger sets at the start's and goal's 2 lattice points could take up to")
            && reason.contains("over the budget of 4.0 GiB"),
        "{reason}"
    );
    assert_eq!(plan.stats.nodes_evaluated, 0);
    // A budget below what the shipped scene needs refuses it too.
    let small = edit(
        TUMBLING,
        "arc_samples = 3",
        "arc_samples = 3\nmax_memory = 1000000",
    )
    .unwrap();
    match gm_core::planner::budget(&small) {
        Err(Error::Scene(e)) => assert_eq!(e.field, "planner.max_memory", "{e}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_memory_estimate_bounds_what_the_planner_holds() {
    for text in [TUMBLING, THREE] {
        let scene = Scene::from_toml_str(text).unwrap();
        let budget = gm_core::planner::budget(&scene).unwrap();
        // The estimate bounds the eager graph, which holds every node.
        let plan = Planner::new(&scene)
            .threads(2)
            .graph(gm_core::GraphMode::Eager)
            .plan()
            .unwrap();
        let m = &plan.stats.memory;
        // The data structures, measured from their capacities, stay under
        // the bound checked before the graph was built ...
        assert!(m.nodes + m.arcs + m.graph <= m.estimate, "{m:?}");
        // ... which is at most the bound from the lattice alone.
        assert!(
            m.estimate <= budget.worst_case_bytes().unwrap(),
            "{m:?} {budget:?}"
        );
        // The sampling bound covers the nodes as if every candidate were valid.
        let size = budget.size;
        assert!(size.max_nodes.unwrap() <= size.candidates.unwrap());
        assert!(m.nodes <= budget.sampling_bytes);
        assert!(plan.stats.valid_nodes <= size.max_nodes.unwrap());
    }
}

fn temp_path(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("gm-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs `f` on another thread and fails the test if it has not returned in a
/// minute: a guard against blocking forever, not a measure of speed.
fn without_blocking<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(std::time::Duration::from_secs(60))
        .expect("reading the input blocked")
}

fn refused_file(r: Result<Scene, Error>, reason: &str) {
    match r {
        Err(Error::Scene(e)) => {
            assert!(e.file.is_some(), "{e}");
            assert!(e.reason.contains(reason), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[cfg(unix)]
#[test]
fn a_fifo_without_a_writer_is_refused_at_once() {
    let fifo = temp_path("scene.fifo");
    let _ = std::fs::remove_file(&fifo);
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let path = fifo.clone();
    let r = without_blocking(move || Scene::from_toml_file(&path));
    refused_file(r, "is a FIFO (named pipe), not a regular file");
    let path = fifo.display().to_string();
    let r = without_blocking(move || gm_core::Plan::from_json_file(&path));
    assert!(
        matches!(r, Err(Error::PlanFile { ref reason, .. }) if reason.contains("FIFO")),
        "{r:?}"
    );
    std::fs::remove_file(&fifo).unwrap();
}

#[cfg(unix)]
#[test]
fn devices_and_directories_are_refused() {
    let r = without_blocking(|| Scene::from_toml_file("/dev/zero"));
    refused_file(r, "is a character device, not a regular file");
    let r = without_blocking(|| gm_core::Plan::from_json_file("/dev/zero"));
    assert!(
        matches!(r, Err(Error::PlanFile { ref reason, .. }) if reason.contains("character device")),
        "{r:?}"
    );
    refused_file(
        Scene::from_toml_file(std::env::temp_dir()),
        "is a directory",
    );
}

#[test]
fn a_file_over_the_size_limit_is_refused_unread() {
    // A sparse file: its length is over the limit, its blocks are not written.
    let path = temp_path("huge.toml");
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(gm_core::input::MAX_INPUT_BYTES + 1).unwrap();
    drop(f);
    refused_file(
        Scene::from_toml_file(&path),
        "over the input limit of 67108864 bytes",
    );
    let r = gm_core::Plan::from_json_file(&path);
    assert!(
        matches!(r, Err(Error::PlanFile { ref reason, .. }) if reason.contains("input limit")),
        "{r:?}"
    );
    std::fs::remove_file(&path).unwrap();
    // Text given directly is held to the same limit.
    let big = " ".repeat(gm_core::input::MAX_INPUT_BYTES as usize + 1);
    match Scene::from_toml_str(&big) {
        Err(Error::Scene(e)) => assert!(e.reason.contains("input limit"), "{e}"),
        other => panic!("{other:?}"),
    }
    assert!(gm_core::Plan::from_json(&big).is_err());
}

// ---- Strict parsing ----

#[test]
fn fixed_length_arrays_are_not_cut_short() {
    let vertices = "vertices = [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]]";
    expect(
        edit(
            TUMBLING,
            vertices,
            "vertices = [[-2, -1, 5], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]]",
        ),
        "object.vertices",
        "invalid length 3, expected an array of exactly 2 numbers",
    );
    expect(
        edit(
            TUMBLING,
            vertices,
            "vertices = [[-2.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]]",
        ),
        "object.vertices",
        "invalid length 1",
    );
    expect(
        edit(TUMBLING, "pose = [0.0, 1.0, 0.0]", "pose = [0, 1, 0, 99]"),
        "start.pose",
        "invalid length 4, expected an array of exactly 3 numbers",
    );
    expect(
        edit(TUMBLING, "point = [0.0, 0.0]", "point = [0.0, 0.0, 1.0]"),
        // The inline table's key is named without its parent key.
        "environment[0].point",
        "invalid length 3",
    );
    let step = "half_plane = { point = [0.0, 0.0], normal = [0.0, 1.0] }";
    expect(
        edit(
            TUMBLING,
            step,
            "polygon = [[0, 0], [2, 0, 0], [2, 1], [0, 1]]",
        ),
        "environment[0].polygon",
        "invalid length 3",
    );
}

#[test]
fn a_duplicated_contact_is_named() {
    expect(
        edit(
            TUMBLING,
            "contacts = [{ vertex = 1, on = \"floor\" }]",
            "contacts = [{ vertex = 1, on = \"floor\" }, { vertex = 1, on = \"floor\" }]",
        ),
        "state[0].contacts[1]",
        "duplicated contact: the same as contacts[0]",
    );
}

#[test]
fn control_characters_in_names_are_refused_and_escaped_where_printed() {
    expect(
        edit(TUMBLING, "name = \"pivot\"", "name = \"piv\\u001b[2Jot\""),
        "state[0].name",
        "names must not contain control characters (`\\u{1b}` at character 3)",
    );
    expect(
        edit(TUMBLING, "name = \"floor\"", "name = \"flo\\nor\""),
        "environment[0].name",
        "control characters",
    );
    // Names the user types are escaped in messages.
    let scene = Scene::from_toml_str(TUMBLING).unwrap();
    let e = scene.state_index("a\u{7}\nb").unwrap_err().to_string();
    assert!(!e.chars().any(char::is_control), "{e:?}");
    assert!(e.contains("a\\u{7}\\nb"), "{e}");
}

#[test]
fn a_nul_byte_or_control_character_is_named_with_its_key() {
    // A NUL after a number used to read "invalid float, expected nothing".
    let r = edit(TUMBLING, "weight = 1.0", "weight = 1.0\0");
    let Err(Error::Scene(e)) = &r else {
        panic!("{r:?}")
    };
    assert_eq!(e.location, Some((6, 13)), "{e}");
    expect(r, "object.weight", "a NUL byte (U+0000)");
    // Inside a string, a comment or a table name, and other control characters.
    expect(
        edit(TUMBLING, "name = \"floor\"", "name = \"flo\0or\""),
        "environment[0].name",
        "a NUL byte",
    );
    expect(
        edit(TUMBLING, "# counter-clockwise", "# counter\0clockwise"),
        "object.vertices",
        "a NUL byte",
    );
    expect(
        edit(TUMBLING, "d_min = 0.05", "d_min = 0.05\u{1}"),
        "planner.d_min",
        "a control character (U+0001)",
    );
    // Tabs and CRLF line ends stay valid.
    let crlf = TUMBLING
        .replace('\n', "\r\n")
        .replacen("d_min =", "d_min =\t", 1);
    Scene::from_toml_str(&crlf).unwrap();
    // The file is named, and an override value is checked too.
    let path = temp_path("nul.toml");
    std::fs::write(&path, TUMBLING.replace("count = 2", "count = 2\0")).unwrap();
    let e = Scene::from_toml_file(&path).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}:", path.display())) && e.contains(": fingers.count: a NUL byte"),
        "{e}"
    );
    let scene = Scene::from_toml_str(TUMBLING).unwrap();
    let r = scene.with_overrides(&[("object.weight".to_string(), "1\0".to_string())]);
    expect(r, "object.weight", "a NUL byte");
}

#[test]
fn an_override_error_names_its_key() {
    let over = |k: &str, v: &str| vec![(k.to_string(), v.to_string())];
    let r = Scene::from_toml_str_with(TUMBLING, None, &over("fingers.count", "\"two\""));
    let Err(Error::Scene(e)) = r else {
        panic!("{r:?}")
    };
    assert_eq!(e.field, "fingers.count", "{e}");
    assert!(e.reason.contains("--set fingers.count=\"two\""), "{e}");
    let r = Scene::from_toml_str_with(TUMBLING, None, &over("state.0.slide", "true"));
    let Err(Error::Scene(e)) = r else {
        panic!("{r:?}")
    };
    assert_eq!(e.field, "state[0].slide", "{e}");
    assert!(e.reason.contains("--set state.0.slide=true"), "{e}");
    let r = Scene::from_toml_str_with(TUMBLING, None, &over("friction.enviroment", "0.2"));
    let Err(Error::Scene(e)) = r else {
        panic!("{r:?}")
    };
    assert_eq!(e.field, "friction", "{e}");
    assert!(e.reason.contains("did you mean `environment`?"), "{e}");
    assert!(e.reason.contains("--set friction.enviroment=0.2"), "{e}");
    assert_eq!(e.location, None);
}

#[test]
fn a_coordinate_given_twice_is_refused() {
    use gm_core::assess::{Query, QueryArgument, assess_query};
    let scene = Scene::from_toml_str(TUMBLING).unwrap();
    let query = Query {
        state: "pivot".into(),
        coords: vec![("theta".into(), -30.0), ("theta".into(), -60.0)],
        fingers: vec![10.5, 9.0],
        velocity: None,
    };
    let e = assess_query(&scene, &query, &Default::default()).unwrap_err();
    assert_eq!(e.argument, QueryArgument::Coords);
    assert!(e.reason.contains("`theta` is given twice"), "{}", e.reason);
}

// ---- Plan files ----

fn saved_plan() -> serde_json::Value {
    let scene = Scene::from_toml_str(TUMBLING).unwrap();
    let plan = Planner::new(&scene).threads(1).plan().unwrap();
    serde_json::from_str(&plan.to_json()).unwrap()
}

fn refused_plan(plan: &serde_json::Value, reason: &str) {
    match gm_core::Plan::from_json(&plan.to_string()) {
        Err(Error::PlanFile { reason: r, .. }) => {
            assert!(r.contains(reason), "`{r}` lacks `{reason}`")
        }
        other => panic!("{:?}", other.map(|p| p.status)),
    }
}

#[test]
fn a_plan_file_is_checked_before_it_is_drawn() {
    let good = saved_plan();
    assert!(gm_core::Plan::from_json(&good.to_string()).is_ok());

    let mut p = good.clone();
    p["scene"]["object"]["weight"] = serde_json::json!(-1.0);
    refused_plan(&p, "scene.object.weight: must be positive");

    let mut p = good.clone();
    p["steps"][3]["fingers"].as_array_mut().unwrap().pop();
    refused_plan(&p, "steps[3].fingers: 1 fingers, but the scene has 2");

    let mut p = good.clone();
    p["steps"][2]["finger_moved"] = serde_json::json!(5);
    refused_plan(&p, "steps[2].finger_moved: finger 5 does not exist");

    let mut p = good.clone();
    p["steps"][1]["state"] = serde_json::json!("lying");
    refused_plan(&p, "steps[1].state: the scene has no state named `lying`");

    let mut p = good.clone();
    p["steps"][1]["pose"][0] = serde_json::json!(1e300);
    refused_plan(&p, "steps[1].pose: 1e300 is larger than 1e15");

    let mut p = good.clone();
    p["steps"][0]["contacts"][0]["force"] = serde_json::json!([0.0, 1e200]);
    refused_plan(&p, "steps[0].contacts[0].force");

    // JSON has no NaN; a file that writes one is refused by the reader.
    let text = good.to_string().replacen("\"cost\":0.0", "\"cost\":NaN", 1);
    assert!(text.contains("NaN"));
    assert!(matches!(
        gm_core::Plan::from_json(&text),
        Err(Error::PlanFile { .. })
    ));
}

#[test]
fn a_regrasp_cost_whose_sums_lose_c_disp_is_refused() {
    for x in ["1.7e308", "1e300", "1e10"] {
        expect(
            edit(
                TUMBLING,
                "regrasp_cost = 1e7",
                &format!("regrasp_cost = {x}"),
            ),
            "planner.regrasp_cost",
            "omit planner.regrasp_cost to compare paths by (regrasps, Σ c_disp) exactly",
        );
    }
    // The bound is 1e9 × weight × object size (√5 for the 4 × 2 box).
    assert!(edit(TUMBLING, "regrasp_cost = 1e7", "regrasp_cost = 2.2e9").is_ok());
    assert!(edit(TUMBLING, "regrasp_cost = 1e7", "").is_ok());
    expect(
        edit(TUMBLING, "regrasp_cost = 1e7", "regrasp_cost = 0.0"),
        "planner.regrasp_cost",
        "must be positive",
    );
}

#[test]
fn very_large_limits_and_friction_are_not_errors() {
    for (from, to) in [
        (
            "environment_normal_force = 10.0",
            "environment_normal_force = 1e300",
        ),
        ("finger_normal_force = 10.0", "finger_normal_force = 1e300"),
        ("environment = 0.5", "environment = 1e200"),
    ] {
        let scene = edit(TUMBLING, from, to).unwrap();
        let plan = Planner::new(&scene).plan().unwrap();
        assert_eq!(
            plan.status,
            gm_core::plan::PlanStatus::Found,
            "{to}: {:?}",
            plan.reason
        );
    }
}

#[test]
fn trajectory_requests_are_checked() {
    use gm_core::plan::PlanStatus;
    use gm_core::trajectory::trajectory;
    expect(
        edit(TUMBLING, "spacing = ", "clearance = -0.1\nspacing = "),
        "fingers.clearance",
        "must not be negative",
    );
    let scene = Scene::from_toml_str(TUMBLING).unwrap();
    let plan = Planner::new(&scene).plan().unwrap();
    assert_eq!(plan.status, PlanStatus::Found);
    let Err(Error::Argument { name, reason }) = trajectory(&plan, 0) else {
        panic!("--samples 0 accepted")
    };
    assert_eq!(
        (name.as_str(), reason.as_str()),
        ("samples", "must be at least 1 (samples per step)")
    );
    let none = Planner::new(
        &scene
            .with_overrides(&[
                ("friction.environment".into(), "0.2".into()),
                ("fingers.spacing".into(), "0.25".into()),
            ])
            .unwrap(),
    )
    .plan()
    .unwrap();
    let Err(Error::Argument { reason, .. }) = trajectory(&none, 5) else {
        panic!("a no_path plan has a trajectory")
    };
    assert_eq!(
        reason,
        "the plan's status is `no_path`: only a found plan has a trajectory"
    );
}

#[test]
fn finger_motions_must_be_slide_or_roll_each_once() {
    expect(
        edit(
            TUMBLING,
            "spacing = 0.2",
            "spacing = 0.2\nmotion = [\"slide\", \"spin\"]",
        ),
        "fingers.motion[1]",
        "`spin` is not a finger motion",
    );
    expect(
        edit(
            TUMBLING,
            "spacing = 0.2",
            "spacing = 0.2\nmotion = [\"roll\", \"roll\"]",
        ),
        "fingers.motion[1]",
        "listed twice",
    );
    assert!(edit(TUMBLING, "spacing = 0.2", "spacing = 0.2\nmotion = []").is_ok());
}

// ---- Bounds on work and names ----

#[test]
fn contact_paths_are_bounded_and_the_widening_stops() {
    use gm_core::states::MAX_CONTACT_PATHS;
    let generated = include_str!("../examples/generated-tumbling.toml");
    for k in ["0", "257", "1000000000", "9223372036854775807"] {
        expect(
            edit(
                generated,
                "contact_paths = 1",
                &format!("contact_paths = {k}"),
            ),
            "planner.contact_paths",
            "must lie in 1 to 256",
        );
    }
    assert!(edit(generated, "contact_paths = 1", "contact_paths = 256").is_ok());
    // One finger cannot hold the book: no plan, and the widening stops at
    // the bound with every state, instead of doubling k without end.
    let book = Scene::from_toml_str(include_str!("../examples/book.toml"))
        .unwrap()
        .with_overrides(&[("fingers.count".into(), "1".into())])
        .unwrap();
    let plan = Planner::new(&book).plan().unwrap();
    assert_ne!(plan.status, gm_core::plan::PlanStatus::Found);
    let cs = plan.contact_states.unwrap();
    let last = cs.attempts.last().unwrap();
    assert!(last.k <= MAX_CONTACT_PATHS, "{:?}", cs.attempts);
    assert_eq!(last.states, book.states().len(), "{:?}", cs.attempts);
    // No attempt plans the same set of states twice.
    for w in cs.attempts.windows(2) {
        assert!(w[0].states < w[1].states, "{:?}", cs.attempts);
    }
    // A wider attempt over a budget is refused before it runs, with a plan
    // that names the attempt and the figure, after the attempts before it:
    // the eager graph's last attempt (every state) holds 151,536 candidates.
    let tight = book
        .with_overrides(&[("planner.max_candidates".into(), "100000".into())])
        .unwrap();
    let plan = Planner::new(&tight)
        .graph(gm_core::GraphMode::Eager)
        .plan()
        .unwrap();
    assert_eq!(plan.status, gm_core::plan::PlanStatus::OverBudget);
    let reason = plan.reason.unwrap();
    assert!(
        reason.contains(&format!(
            "over {0} of {0} states: refused before it ran: planner.max_candidates: the lattice has 151536 candidates",
            book.states().len()
        )),
        "{reason}"
    );
    let attempts = plan.contact_states.unwrap().attempts;
    assert!(attempts.len() > 2, "{attempts:?}");
    let (last, before) = attempts.split_last().unwrap();
    assert_eq!(last.status, gm_core::plan::PlanStatus::OverBudget);
    assert!(
        before
            .iter()
            .all(|a| a.status != gm_core::plan::PlanStatus::Found)
    );
    // A first attempt over it is the scene's refusal, as before.
    let first = book
        .with_overrides(&[("planner.max_candidates".into(), "1000".into())])
        .unwrap();
    assert!(matches!(
        Planner::new(&first).graph(gm_core::GraphMode::Eager).plan(),
        Err(Error::Scene(e)) if e.field == "planner.max_candidates"
    ));
}

/// A star with `spikes` spikes (2 × spikes vertices) resting on the floor.
fn star(spikes: usize) -> String {
    let pts: Vec<String> = (0..2 * spikes)
        .map(|i| {
            let r = if i % 2 == 0 { 1.0 } else { 0.7 };
            let a = std::f64::consts::PI * i as f64 / spikes as f64;
            format!("[{:.9}, {:.9}]", r * a.cos(), r * a.sin() + 1.0)
        })
        .collect();
    let generated = include_str!("../examples/generated-tumbling.toml");
    generated
        .replacen(
            "vertices = [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]]",
            &format!("vertices = [{}]", pts.join(", ")),
            1,
        )
        .replacen("pose = [0.0, 1.0, 0.0]", "pose = [0.0, 0.0, 0.0]", 1)
        .replacen("pose = [3.0, 2.0, -90.0]", "pose = [1.0, 0.0, 0.0]", 1)
}

#[test]
fn generation_is_refused_up_front_past_its_cost_bound() {
    let r = Scene::from_toml_str(&star(100));
    expect(
        r,
        "object.vertices",
        "200 object vertices against 1 environment edges (200 pairs) is over the bound of 128",
    );
    // A polygon of more than 1000 vertices is refused whatever its states.
    let r = Scene::from_toml_str(&star(501));
    expect(
        r,
        "object.vertices",
        "1002 vertices are more than the 1000 a polygon may have",
    );
}

#[test]
fn element_names_hold_no_state_name_syntax_and_are_short() {
    for bad in ["floor+v2@wall", "a@b", "step.1", "x/1"] {
        expect(
            edit(TUMBLING, "name = \"floor\"", &format!("name = \"{bad}\"")),
            "environment[0].name",
            "element names may not contain `+`, `@`, `.` or `/`",
        );
    }
    let long = "f".repeat(65);
    expect(
        edit(TUMBLING, "name = \"floor\"", &format!("name = \"{long}\"")),
        "environment[0].name",
        "names may have at most 64 characters, not 65",
    );
    expect(
        edit(TUMBLING, "name = \"pivot\"", &format!("name = \"{long}\"")),
        "state[0].name",
        "at most 64 characters",
    );
    let ok = "f".repeat(64);
    let scene = TUMBLING
        .replacen("name = \"floor\"", &format!("name = \"{ok}\""), 1)
        .replace("on = \"floor\"", &format!("on = \"{ok}\""));
    assert!(Scene::from_toml_str(&scene).is_ok());
}

#[test]
fn one_override_sets_one_key() {
    let over = |k: &str, v: &str| {
        Scene::from_toml_str_with(TUMBLING, None, &[(k.to_string(), v.to_string())])
    };
    for (value, reason) in [
        ("0.2\nfingers.count=1", "holds a line break"),
        ("0.2\nfriction.fingers=0.1", "holds a line break"),
        ("0.2\r", "holds a line break"),
        ("0.2 # a comment", "is not one TOML value"),
        ("0.2 fingers.count=1", "is not one TOML value"),
        ("0.2, 0.3", "is not one TOML value"),
    ] {
        expect(
            over("friction.environment", value),
            "friction.environment",
            reason,
        );
    }
    expect(
        over("friction. environment", "0.2"),
        "friction. environment",
        "is not a key part",
    );
    // A table set to a plain value names the keys to set instead.
    expect(
        over("start", "[0, 1, 0]"),
        "start",
        "`start` is a table (with `pose`), not a value: set one of its keys, e.g. `--set start.pose=[0, 1, 0]`",
    );
    let scene = over("friction.environment", " 0.25 ".trim()).unwrap();
    assert_eq!(
        scene.spec().friction.environment,
        gm_core::scene::Uncertain::Value(0.25)
    );
    assert_eq!(scene.spec().fingers.count, 2);
    let scene = over("start.pose", "[0.0, 1.0, 0.0]").unwrap();
    assert_eq!(scene.start().to_array(), [0.0, 1.0, 0.0]);
}

#[test]
fn a_trajectory_past_its_cell_bound_is_refused_before_allocating() {
    use gm_core::trajectory::{MAX_CELLS, csv_columns, trajectory};
    let scene = Scene::from_toml_str(TUMBLING).unwrap();
    let plan = Planner::new(&scene).threads(1).plan().unwrap();
    let phases = plan.steps.len() - 1;
    // Within the sample bound (10,000,000) but 20 columns each: refused.
    let samples = 9_000_000 / phases;
    let Err(Error::Argument { name, reason }) = trajectory(&plan, samples) else {
        panic!("accepted")
    };
    assert_eq!(name, "samples");
    assert!(reason.contains("cells a trajectory may hold"), "{reason}");
    let most = (MAX_CELLS / csv_columns(2) - 1) / phases;
    assert!(
        reason.contains(&format!("use at most {most} per step")),
        "{reason}"
    );
    let t = trajectory(&plan, most).unwrap();
    assert!(t.samples.len() * csv_columns(2) <= MAX_CELLS);
    // The streamed CSV is the text one.
    let t = trajectory(&plan, 3).unwrap();
    let mut out = Vec::new();
    t.write_csv(&mut out).unwrap();
    assert_eq!(String::from_utf8(out).unwrap(), t.to_csv());
}

#[test]
fn a_plan_that_contradicts_its_scene_is_refused_naming_the_step() {
    let good = saved_plan();
    let lie = |f: &dyn Fn(&mut serde_json::Value), reason: &str| {
        let mut p = good.clone();
        f(&mut p);
        refused_plan(&p, reason);
    };
    // The pose pushed 0.5 into the floor.
    lie(
        &|p| {
            let y = p["steps"][5]["pose"][1].as_f64().unwrap();
            p["steps"][5]["pose"][1] = serde_json::json!(y - 0.5);
        },
        "steps[5].pose: ",
    );
    // Coordinates that contradict the pose, off the lattice or out of range.
    lie(
        &|p| p["steps"][5]["coords"]["theta"] = serde_json::json!(-16.0),
        "steps[5].coords: ",
    );
    lie(
        &|p| p["steps"][5]["coords"]["slide"] = serde_json::json!(1e15),
        "is not a lattice point of state `pivot`",
    );
    // Consistent coordinates and pose, but a jump past lattice points.
    lie(
        &|p| {
            let later = p["steps"][9].clone();
            for key in ["coords", "pose", "centroid", "contacts", "fingers", "d"] {
                p["steps"][5][key] = later[key].clone();
            }
        },
        "steps[5]: `theta` jumps from -12 to -27",
    );
    // A finger moved along the boundary, or far off it.
    lie(
        &|p| {
            let u = p["steps"][5]["fingers"][0]["u"].as_f64().unwrap();
            p["steps"][5]["fingers"][0]["u"] = serde_json::json!(u + 0.37);
        },
        "steps[5].fingers[0]: ",
    );
    lie(
        &|p| p["steps"][5]["fingers"][0]["u"] = serde_json::json!(1e15),
        "steps[5]",
    );
    // The step moved to another state of the scene.
    lie(
        &|p| {
            let mut other = p["scene"]["state"][0].clone();
            other["name"] = serde_json::json!("pivot2");
            other["slide"] = serde_json::json!(2.5);
            p["scene"]["state"].as_array_mut().unwrap().push(other);
            p["steps"][5]["state"] = serde_json::json!("pivot2");
        },
        "steps[5].coords: ",
    );
    // A ceiling the plan crosses; friction set to zero.
    lie(
        &|p| {
            p["scene"]["environment"]
                .as_array_mut()
                .unwrap()
                .push(serde_json::json!({"name": "ceiling", "half_plane": {"point": [0.0, 2.5], "normal": [0.0, -1.0]}}))
        },
        "steps[0]: the scene does not hold this configuration: finger 0 penetrates `ceiling`",
    );
    lie(
        &|p| p["scene"]["friction"]["environment"] = serde_json::json!(0.0),
        "steps[0]: the scene does not hold this configuration",
    );
    // d or a cost past the limit, or d changed within it.
    lie(
        &|p| p["steps"][5]["d"] = serde_json::json!(1e16),
        "steps[5].d: 1e16 is larger than 1e15",
    );
    lie(
        &|p| p["steps"][5]["d"] = serde_json::json!(3.0),
        "steps[5].d: 3, but the stability LP gives",
    );
    lie(
        &|p| p["steps"][5]["cost"] = serde_json::json!(1e300),
        "steps[5].cost: 1e300 is larger than 1e15",
    );
    lie(
        &|p| {
            let c = p["steps"][5]["cost"].as_f64().unwrap();
            p["steps"][5]["cost"] = serde_json::json!(c + 1.0);
        },
        "summary.cost: ",
    );
    // A force that is not the force rule's.
    lie(
        &|p| p["steps"][5]["contacts"][1]["force"][1] = serde_json::json!(0.123),
        "steps[5].contacts[1]: not the contact the scene gives",
    );
    // Steps emptied, or a plan relabelled.
    lie(
        &|p| p["steps"] = serde_json::json!([]),
        "status: a found plan needs steps",
    );
    lie(
        &|p| p["status"] = serde_json::json!("no_path"),
        "steps: a plan with status `no_path` has no steps",
    );
}

#[test]
fn coordinates_f64_cannot_resolve_and_tiny_fingers_are_refused() {
    // A ground polygon 1e11 wide under a 4 × 2 box.
    let ground = "half_plane = { point = [0.0, 0.0], normal = [0.0, 1.0] }";
    expect(
        edit(
            TUMBLING,
            ground,
            "polygon = [[-1e11, -1.0], [1e11, -1.0], [1e11, 0.0], [-1e11, 0.0]]",
        ),
        "environment[0].polygon[0]",
        "f64 cannot resolve the object's geometry there",
    );
    expect(
        edit(TUMBLING, "point = [0.0, 0.0]", "point = [0.0, -1e10]"),
        "environment[0].half_plane.point",
        "is more than 1e6 × the object's size",
    );
    // Within the bound it plans as the half-plane does.
    let wide = Scene::from_toml_str(
        &TUMBLING
            .replacen(
                ground,
                "polygon = [[-1e5, -1.0], [1e5, -1.0], [1e5, 0.0], [-1e5, 0.0]]",
                1,
            )
            .replace("on = \"floor\"", "on = \"floor.2\"")
            // The slide runs along edge 2 from its first vertex, [1e5, 0].
            .replacen("slide = 2.0 ", "slide = -99998.0 ", 1),
    )
    .unwrap();
    let plan = Planner::new(&wide).threads(1).plan().unwrap();
    let reference = Planner::new(&Scene::from_toml_str(TUMBLING).unwrap())
        .threads(1)
        .plan()
        .unwrap();
    assert_eq!(plan.status, reference.status);
    assert_eq!(plan.summary.steps, reference.summary.steps);
    let (a, b) = (plan.summary.cost.unwrap(), reference.summary.cost.unwrap());
    assert!((a - b).abs() <= 1e-6 * b, "{a} vs {b}");
    // An object outline offset by 1e12 from its frame's origin.
    expect(
        edit(
            TUMBLING,
            "vertices = [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]]",
            "vertices = [[1e12, 0.0], [1.000000000004e12, 0.0], [1.000000000004e12, 2.0], [1e12, 2.0]]",
        ),
        "object.vertices[0]",
        "put the object frame's origin inside the object",
    );
    for r in ["1e-300", "1e-5"] {
        expect(
            edit(TUMBLING, "radius = 1.0", &format!("radius = {r}")),
            "fingers.radius",
            "point fingers are not supported",
        );
    }
    assert!(edit(TUMBLING, "radius = 1.0", "radius = 0.01").is_ok());
}

#[test]
fn a_huge_velocity_is_refused_and_arc_samples_has_a_default() {
    use gm_core::assess::{Query, QueryArgument, assess_query};
    let scene = Scene::from_toml_str(TUMBLING).unwrap();
    let query = Query {
        state: "pivot".into(),
        coords: vec![("theta".into(), -30.0)],
        fingers: vec![10.5, 9.0],
        velocity: Some(vec![1e155, 0.0, 0.0]),
    };
    let e = assess_query(&scene, &query, &Default::default()).unwrap_err();
    assert_eq!(e.argument, QueryArgument::Velocity);
    assert!(
        e.reason.contains("1e155 is larger than 1e15"),
        "{}",
        e.reason
    );
    let scene = edit(TUMBLING, "arc_samples = 3\n", "").unwrap();
    assert_eq!(scene.planner().arc_samples, 3);
}

#[test]
fn a_plan_file_with_a_bom_is_read_and_a_scene_given_as_a_plan_is_named() {
    let good = saved_plan().to_string();
    assert!(gm_core::Plan::from_json(&format!("\u{feff}{good}")).is_ok());
    match gm_core::Plan::from_json(TUMBLING) {
        Err(Error::PlanFile { reason, .. }) => {
            assert!(reason.contains("it looks like a TOML scene"), "{reason}")
        }
        other => panic!("{:?}", other.map(|p| p.status)),
    }
}

#[test]
fn a_theta_step_too_coarse_for_its_arc_checks_is_refused() {
    let generated = include_str!("../examples/generated-tumbling.toml");
    expect(
        edit(generated, "theta_step = 3.0", "theta_step = 90.0"),
        "planner.theta_step",
        "checks displacement arcs only every 22.5°, more than the 5° a check may skip; use a step of at most 20° or planner.arc_samples = 17 or more",
    );
    let fine = generated
        .replacen("theta_step = 3.0", "theta_step = 90.0", 1)
        .replacen("arc_samples = 3", "arc_samples = 17", 1);
    assert!(Scene::from_toml_str(&fine).is_ok());
    expect(
        edit(TUMBLING, "step = -3.0 ", "step = -30.0 "),
        "state[0].theta.step",
        "only every 7.5°",
    );
    assert!(edit(TUMBLING, "step = -3.0 ", "step = -18.0 ").is_ok());
}
