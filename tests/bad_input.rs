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
    expect(
        case("vertices = [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [0.0, 0.0], [-2.0, 1.0]]"),
        "object.vertices",
        "not convex at vertex 3",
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
}

#[test]
fn contacts_must_name_what_exists() {
    expect(
        edit(TUMBLING, "vertex = 1,", "vertex = 4,"),
        "state[0].contacts[0].vertex",
        "has 4 vertexs (0 to 3); 4",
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
        "state[0].slide",
        "omit `slide`",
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
        edit(TUMBLING, "spacing = 0.25", "spacing = 13.0"),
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
    match Planner::new(&scene).plan() {
        Err(Error::Scene(e)) => {
            assert_eq!(e.field, "planner.max_candidates");
            assert!(
                e.reason
                    .contains("71424 candidates, more than the budget of 1000"),
                "{e}"
            );
        }
        other => panic!("{other:?}"),
    }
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
