//! The lazy graph finds the eager graph's plan, bit for bit: the same steps,
//! cost, status and reason (and the same reached set where there is no path),
//! on every example, on the paper's failing cases, and on random small scenes.

#[path = "common/examples.rs"]
mod examples;
#[path = "common/export.rs"]
mod export;

use gm_core::plan::Plan;
use gm_core::{GraphMode, Planner, Scene};
use proptest::prelude::*;

fn example(name: &str, overrides: &[(&str, String)]) -> Scene {
    let overrides: Vec<(&str, &str)> = overrides.iter().map(|(k, v)| (*k, v.as_str())).collect();
    examples::example(name, &overrides)
}

fn plan(scene: &Scene, mode: GraphMode, threads: usize) -> Plan {
    Planner::new(scene)
        .graph(mode)
        .threads(threads)
        .plan()
        .unwrap()
}

/// What both modes must agree on: everything but the statistics.
fn outcome(plan: &Plan) -> serde_json::Value {
    let mut v = serde_json::to_value(plan).unwrap();
    v["stats"] = serde_json::Value::Null;
    v
}

fn same_in_both_modes(scene: &Scene) -> (Plan, Plan) {
    let eager = plan(scene, GraphMode::Eager, 2);
    let lazy = plan(scene, GraphMode::Lazy, 2);
    assert_eq!(outcome(&eager), outcome(&lazy));
    // Bit for bit, not only as JSON prints it.
    assert_eq!(
        eager.summary.cost.map(f64::to_bits),
        lazy.summary.cost.map(f64::to_bits)
    );
    assert_eq!(eager.stats.graph, Some(GraphMode::Eager));
    assert_eq!(lazy.stats.graph, Some(GraphMode::Lazy));
    // One thread gives the same plan, and every regrasp of it exports.
    assert_eq!(outcome(&plan(scene, GraphMode::Lazy, 1)), outcome(&lazy));
    export::check_export(scene, &lazy, 3);
    (eager, lazy)
}

#[test]
fn every_example_has_the_same_plan_in_both_modes() {
    for name in ["tumbling", "slide-tumble-slide", "tumbling-three-fingers"] {
        let (eager, lazy) = same_in_both_modes(&example(name, &[]));
        assert_eq!(eager.status, gm_core::PlanStatus::Found, "{name}");
        assert!(lazy.stats.lp_solves < eager.stats.lp_solves, "{name}");
        assert!(lazy.stats.nodes_evaluated < eager.stats.nodes_evaluated);
        assert_eq!(lazy.stats.nodes_expanded, eager.stats.nodes_expanded);
    }
}

#[test]
fn generated_state_examples_have_the_same_plan_in_both_modes() {
    for name in [
        "generated-tumbling",
        "corner",
        "book",
        "hexagon",
        "l-bracket",
        "t-shape",
        "u-channel",
    ] {
        let (eager, lazy) = same_in_both_modes(&example(name, &[]));
        assert_eq!(eager.status, gm_core::PlanStatus::Found, "{name}");
        assert!(lazy.stats.lp_solves < eager.stats.lp_solves, "{name}");
        assert_eq!(eager.contact_states, lazy.contact_states, "{name}");
    }
}

#[test]
fn fingers_that_slide_and_roll_give_the_same_plan_in_both_modes() {
    let motion = ("fingers.motion", "[\"slide\", \"roll\"]".to_string());
    let mu = ("friction.environment", "0.2".to_string());
    for (name, spacing) in [
        ("tumbling", "0.2"),
        ("tumbling", "0.25"),
        ("slide-tumble-slide", "0.2"),
        ("tumbling-three-fingers", "1.0"),
    ] {
        let at = ("fingers.spacing", spacing.to_string());
        let scene = example(name, &[motion.clone(), mu.clone(), at]);
        let (eager, _) = same_in_both_modes(&scene);
        if name == "tumbling" && spacing == "0.2" {
            assert_eq!(eager.status, gm_core::PlanStatus::Found);
            assert!(eager.summary.finger_slides + eager.summary.finger_rolls > 0);
        }
    }
}

#[test]
fn the_papers_slippery_cases_agree_found_or_not() {
    let mu = ("friction.environment", "0.2".to_string());
    let coarse = ("fingers.spacing", "0.25".to_string());
    same_in_both_modes(&example("tumbling", std::slice::from_ref(&mu)));
    let (eager, _) = same_in_both_modes(&example("tumbling", &[mu.clone(), coarse.clone()]));
    assert_eq!(eager.status, gm_core::PlanStatus::NoPath);
    assert!(eager.reached.is_some());
    same_in_both_modes(&example("slide-tumble-slide", &[mu, coarse]));
}

#[test]
fn invalid_endpoints_and_states_without_nodes_give_the_same_reason() {
    // μ_env = 0: no state has a node with d > 0 at the start pose.
    let (eager, _) = same_in_both_modes(&example(
        "tumbling",
        &[("friction.environment", "0".into())],
    ));
    assert_eq!(eager.status, gm_core::PlanStatus::InvalidStart);
    let off = ("goal.pose", "[0.5, 7.0, 0.0]".to_string());
    let (eager, _) = same_in_both_modes(&example("tumbling", &[off]));
    assert_eq!(eager.status, gm_core::PlanStatus::InvalidGoal);
    // The weighted sum of eq. 12 instead of the lexicographic pair.
    same_in_both_modes(&example(
        "slide-tumble-slide",
        &[("planner.regrasp_cost", "1e3".into())],
    ));
}

#[test]
fn the_lazy_plan_does_not_depend_on_the_threads() {
    // 3 and 4 threads: more polling workers than this machine's cores, each
    // running its own polling task, and the search still ends.
    let scene = example("slide-tumble-slide", &[]);
    let value = |threads: usize| {
        let mut v = serde_json::to_value(plan(&scene, GraphMode::Lazy, threads)).unwrap();
        v["stats"]["seconds"] = serde_json::Value::Null;
        v["stats"]["threads"] = serde_json::Value::Null;
        v
    };
    let one = value(1);
    for threads in [2, 3, 4] {
        assert_eq!(one, value(threads), "{threads} threads");
    }
}

#[test]
fn a_bad_graph_mode_names_the_field() {
    let e = GraphMode::parse("greedy", "graph").unwrap_err().to_string();
    assert!(
        e.contains("graph") && e.contains("greedy") && e.contains("lazy"),
        "{e}"
    );
    assert_eq!(
        GraphMode::parse("eager", "graph").unwrap(),
        GraphMode::Eager
    );
    assert_eq!(GraphMode::default(), GraphMode::Lazy);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Random small scenes: 1 to 3 fingers, random frictions and gaps, on a
    /// coarse lattice; both modes plan the same, found or not.
    #[test]
    fn random_small_scenes_have_the_same_plan_in_both_modes(
        fingers in 1usize..=3,
        mu_env in 0.0f64..0.9,
        mu_fingers in 0.0f64..0.9,
        max_gap in 1.0f64..4.0,
        composite in any::<bool>(),
        weighted in any::<bool>(),
        motion in 0usize..4,
    ) {
        let spacing = if fingers == 3 { "1.0" } else { "0.5" };
        let mut overrides = vec![
            ("fingers.count", fingers.to_string()),
            ("fingers.spacing", spacing.to_string()),
            ("fingers.max_gap", format!("{max_gap:.3}")),
            ("friction.environment", format!("{mu_env:.3}")),
            ("friction.fingers", format!("{mu_fingers:.3}")),
        ];
        if weighted {
            overrides.push(("planner.regrasp_cost", "100".to_string()));
        }
        let motions = ["[]", "[\"slide\"]", "[\"roll\"]", "[\"slide\", \"roll\"]"];
        overrides.push(("fingers.motion", motions[motion].to_string()));
        let name = if composite { "slide-tumble-slide" } else { "tumbling" };
        overrides.push(("state.pivot.theta.step", "-10.0".to_string()));
        let scene = example(name, &overrides);
        let eager = plan(&scene, GraphMode::Eager, 2);
        let lazy = plan(&scene, GraphMode::Lazy, 2);
        prop_assert_eq!(outcome(&eager), outcome(&lazy));
    }
}
