//! The informed search: the A* bound of `gm_core::search::bound` is consistent on
//! every arc of the eager graph (checked arc by arc, not trusted), A* finds
//! Dijkstra's least cost bit for bit, the bounded search stays within its
//! factor, and the time limit stops with a bound that holds.

use gm_core::lattice;
use gm_core::mfg::{ArcKind, EagerGraph, Expand, Graph, PoseIndex};
use gm_core::plan::Plan;
use gm_core::search::{GoalBound, PathCost};
use gm_core::stability::{CountingSolver, Solver};
use gm_core::{GraphMode, PlanStatus, Planner, Scene};
use proptest::prelude::*;

#[path = "common/examples.rs"]
mod examples;

use examples::{example, example_text, graph_settings};

fn plan(scene: &Scene, mode: GraphMode, uninformed: bool) -> Plan {
    Planner::new(scene)
        .graph(mode)
        .uninformed(uninformed)
        .threads(2)
        .plan()
        .unwrap()
}

/// h(u) ≤ c(u, v) + h(v) on every arc of the eager graph, h = 0 at every
/// goal node, in the search's own cost arithmetic; returns the arcs checked.
fn check_consistency(scene: &Scene) -> usize {
    let world = scene.world();
    let planner = scene.planner();
    let cells = lattice::finger_cells(world.object(), world.fingers()).unwrap();
    let solver = CountingSolver::new(Solver::Dense);
    let silent = gm_core::progress::Silent;
    let poses = lattice::sample_poses(world, scene.states(), &cells).unwrap();
    let index = PoseIndex::new(&poses, scene.length_scale());
    let settings = graph_settings(scene);
    let mut graph = Graph::new(
        world,
        scene.states(),
        settings,
        &cells,
        &poses,
        &index,
        &solver,
        &silent,
    );
    let usable = EagerGraph::sample(&mut graph).unwrap();
    let goal_points = index.at(scene.goal());
    let goal_nodes: Vec<_> = graph
        .nodes_at(&goal_points)
        .unwrap()
        .into_iter()
        .filter(|&(_, d)| d > planner.d_min)
        .map(|(id, _)| id)
        .collect();
    assert!(!goal_nodes.is_empty());
    let n = world.fingers().count();
    let goal_sets: Vec<Vec<u16>> = goal_nodes
        .iter()
        .map(|id| id.cells(n, cells.len()))
        .collect();
    let goals: Vec<u32> = goal_nodes.iter().map(|&id| graph.handle(id)).collect();
    graph.set_goal(&goal_points, None);
    let bound = GoalBound::new(
        world,
        &poses,
        &cells,
        scene.goal(),
        &goal_sets,
        planner.d_min,
        planner.regrasp_cost,
    );
    let lexicographic = planner.regrasp_cost.is_none();
    let eager = EagerGraph::build(&mut graph, usable.len()).unwrap();
    let arcs: Vec<_> = eager.arcs().collect();
    for &g in &goals {
        assert!(eager.is_goal(g));
    }
    let h = |n: u32| bound.at(&eager.id(n));
    for &g in &goals {
        assert_eq!(h(g), PathCost::default(), "goal node {:?}", eager.id(g));
    }
    let mut positive = 0;
    for a in &arcs {
        let step = PathCost {
            hub_arcs: u64::from(lexicographic && a.kind == ArcKind::Regrasp),
            sum: a.cost,
        };
        let (hu, hv) = (h(a.from), h(a.to));
        positive += usize::from(hu > PathCost::default());
        // Up to the rounding of the sums at the cost's magnitude (X_regr
        // and small loads added in different orders).
        let slack = PathCost {
            hub_arcs: 0,
            sum: 1e-12 * (step.sum + hv.sum),
        };
        assert!(
            hu <= step + hv + slack,
            "{:?} -> {:?} ({:?}, cost {}): h {hu:?} > {step:?} + {hv:?}",
            eager.id(a.from),
            eager.id(a.to),
            a.kind,
            a.cost
        );
    }
    // The bound is not trivially zero.
    assert!(positive > arcs.len() / 10, "{positive} of {}", arcs.len());
    arcs.len()
}

#[test]
fn the_bound_is_consistent_on_every_arc() {
    let cases: Vec<(&str, Vec<(&str, &str)>)> = vec![
        ("tumbling", vec![]),
        ("tumbling", vec![("friction.environment", "0.2")]),
        ("slide-tumble-slide", vec![]),
        ("tumbling-three-fingers", vec![]),
        (
            "tumbling",
            vec![
                ("friction.environment", "0.2"),
                ("fingers.motion", "[\"slide\", \"roll\"]"),
            ],
        ),
        // The cone factor of the force floor at μ above 1, over an
        // interval of finger friction, and with sliding fingers at low μ.
        ("tumbling", vec![("friction.fingers", "1.5")]),
        ("tumbling", vec![("friction.fingers", "[0.4, 0.7]")]),
        (
            "tumbling",
            vec![
                ("friction.fingers", "0.3"),
                ("fingers.motion", "[\"slide\"]"),
            ],
        ),
    ];
    for (name, overrides) in cases {
        for weighted in [true, false] {
            let scene = if weighted {
                example(name, &overrides)
            } else {
                lexicographic(name, &overrides)
            };
            let checked = check_consistency(&scene);
            assert!(checked > 1000, "{name}: {checked} arcs");
        }
    }
}

/// `name` with its `planner.regrasp_cost` removed (the lexicographic cost).
fn lexicographic(name: &str, overrides: &[(&str, &str)]) -> Scene {
    let text: String = example_text(name)
        .lines()
        .filter(|l| !l.trim_start().starts_with("regrasp_cost"))
        .map(|l| format!("{l}\n"))
        .collect();
    let overrides: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let scene = Scene::from_toml_str_with(&text, None, &overrides).unwrap();
    assert!(scene.planner().regrasp_cost.is_none());
    scene
}

#[test]
fn a_star_finds_dijkstras_least_cost_and_expands_fewer_nodes() {
    for (name, overrides) in [
        ("tumbling", vec![]),
        ("tumbling", vec![("friction.environment", "0.2")]),
        ("slide-tumble-slide", vec![]),
        ("generated-tumbling", vec![]),
        ("corner", vec![]),
    ] {
        let scene = example(name, &overrides);
        let informed = plan(&scene, GraphMode::Lazy, false);
        let dijkstra = plan(&scene, GraphMode::Lazy, true);
        assert_eq!(informed.status, dijkstra.status, "{name}");
        assert_eq!(
            informed.summary.cost.map(f64::to_bits),
            dijkstra.summary.cost.map(f64::to_bits),
            "{name}"
        );
        assert_eq!(informed.summary.regrasps, dijkstra.summary.regrasps);
        // Never more; fewer where the goal pose is far in the lattice (the
        // composite scene's hand-written states leave the bound nothing to
        // prune before its last regrasp).
        assert!(
            informed.stats.nodes_expanded <= dijkstra.stats.nodes_expanded,
            "{name}: {} vs {}",
            informed.stats.nodes_expanded,
            dijkstra.stats.nodes_expanded
        );
        if name != "slide-tumble-slide" {
            assert!(
                informed.stats.nodes_expanded < dijkstra.stats.nodes_expanded,
                "{name}"
            );
        }
        let o = informed.stats.optimality.as_ref().unwrap();
        assert_eq!(o.gap, Some(0.0));
        assert_eq!(informed.stats.search, "optimal");
    }
}

/// The states a plan's widening elaborated (generated states), by name.
fn elaborated(plan: &Plan) -> Option<Vec<String>> {
    let cs = plan.contact_states.as_ref()?;
    Some(
        cs.states
            .iter()
            .filter(|s| s.elaborated)
            .map(|s| s.name.clone())
            .collect(),
    )
}

#[test]
fn the_bounded_search_is_within_its_factor() {
    for (name, w) in [
        ("slide-tumble-slide", "1.5"),
        ("generated-tumbling", "1.5"),
        ("corner", "2"),
        ("book", "1.5"),
    ] {
        let exact = plan(&example(name, &[]), GraphMode::Lazy, false);
        let scene = example(
            name,
            &[
                ("planner.search", "\"bounded\""),
                ("planner.suboptimality", w),
            ],
        );
        let bounded = plan(&scene, GraphMode::Lazy, false);
        let eager = plan(&scene, GraphMode::Eager, false);
        assert_eq!(bounded.steps, eager.steps, "{name}: both modes");
        assert_eq!(bounded.status, PlanStatus::Found);
        let (c, c_star) = (bounded.summary.cost.unwrap(), exact.summary.cost.unwrap());
        let w: f64 = w.parse().unwrap();
        // Generated states: the bounded search skips the optimal search's
        // first attempt (the paths' states alone) and so elaborates every
        // state the optimal plan had, and maybe more, where its least cost
        // can only be lower (`planner::widening`).
        let same_states = match (elaborated(&exact), elaborated(&bounded)) {
            (Some(e), Some(b)) => {
                assert!(e.iter().all(|s| b.contains(s)), "{name}: {e:?} ⊄ {b:?}");
                let (ea, ba) = (
                    &exact.contact_states.as_ref().unwrap().attempts,
                    &bounded.contact_states.as_ref().unwrap().attempts,
                );
                // Where the optimal search's second attempt kept k, it only
                // added the start's and goal's states: the bounded search's
                // first attempt.
                if ea.len() > 1 && ea[1].k == ea[0].k {
                    assert_eq!(ba[..], ea[1..], "{name}");
                } else {
                    assert!(ba[0].states >= ea[0].states, "{name}: {ea:?} then {ba:?}");
                }
                e == b
            }
            _ => true,
        };
        if same_states {
            assert!(c >= c_star * (1.0 - 1e-12), "{name}: {c} < {c_star}");
        }
        assert!(
            c <= w * c_star * (1.0 + 1e-12),
            "{name}: {c} > {w} × {c_star}"
        );
        let o = bounded.stats.optimality.as_ref().unwrap();
        assert!(o.lower_bound <= c_star * (1.0 + 1e-12), "{name}: {o:?}");
        assert!(c <= w * o.lower_bound * (1.0 + 1e-12), "{name}: {o:?}");
        assert_eq!(bounded.stats.search, "bounded");
    }
}

#[test]
fn a_time_limit_stops_with_a_bound_that_holds() {
    let exact = plan(&example("step", &[]), GraphMode::Lazy, false);
    let scene = example("step", &[("planner.time_limit", "0.01")]);
    let stopped = plan(&scene, GraphMode::Lazy, false);
    assert_eq!(stopped.status, PlanStatus::TimedOut);
    assert!(stopped.steps.is_empty());
    let o = stopped.stats.optimality.as_ref().unwrap();
    assert!(o.lower_bound <= exact.summary.cost.unwrap(), "{o:?}");
    assert_eq!(o.gap, None);
    let reason = stopped.reason.unwrap();
    assert!(reason.contains("planner.time_limit"), "{reason}");
}

#[test]
fn a_search_past_the_memory_budget_stops_with_a_plan_that_says_where() {
    // step needs about 25 MiB; at 20 MB its search stops part way.
    let scene = example("step", &[("planner.max_memory", "20000000")]);
    {
        let p = plan(&scene, GraphMode::Lazy, false);
        assert_eq!(p.status, PlanStatus::OverBudget);
        assert!(p.steps.is_empty());
        let reason = p.reason.clone().unwrap();
        assert!(
            reason.contains("in the attempt k = 8 over 8 of 44 states"),
            "{reason}"
        );
        assert!(
            reason.contains("planner.max_memory: the search holds"),
            "{reason}"
        );
        assert!(reason.contains("over the budget of 19.1 MiB"), "{reason}");
        assert!(p.stats.nodes_expanded > 0 && p.stats.lp_solves > 0);
        let attempts = &p.contact_states.as_ref().unwrap().attempts;
        assert_eq!(attempts.last().unwrap().status, PlanStatus::OverBudget);
        // The plan file is one: it reads back and passes the checks.
        let back = Plan::from_json(&p.to_json()).unwrap();
        assert_eq!(back.status, PlanStatus::OverBudget);
    }
    // Up front, a lattice whose geometry alone is over the budget is still
    // refused as bad input, naming the file and the key.
    let e = Planner::new(&example("step", &[("planner.max_memory", "1000")]))
        .plan()
        .unwrap_err()
        .to_string();
    assert!(e.contains("step.toml: planner.max_memory"), "{e}");
}

#[test]
fn bad_search_settings_name_the_key() {
    for (key, value, says) in [
        ("planner.search", "\"greedy\"", "planner.search"),
        ("planner.suboptimality", "1.5", "planner.suboptimality"),
        ("planner.time_limit", "-1", "planner.time_limit"),
        ("planner.time_limit", "0", "planner.time_limit"),
    ] {
        let path = format!(
            "{}/../../examples/tumbling.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let e = Scene::from_toml_file_with(path, &[(key.to_string(), value.to_string())])
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{key} = {value}: {e}");
    }
    for w in ["0.5", "nan", "inf"] {
        let path = format!(
            "{}/../../examples/tumbling.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        let e = Scene::from_toml_file_with(
            path,
            &[
                ("planner.search".to_string(), "\"bounded\"".to_string()),
                ("planner.suboptimality".to_string(), w.to_string()),
            ],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("planner.suboptimality"), "{w}: {e}");
    }
}

#[test]
fn finger_identities_follow_the_plan() {
    // A regrasp moves one finger; every other finger keeps its place.
    let scene = example("tumbling", &[("friction.environment", "0.2")]);
    let p = plan(&scene, GraphMode::Lazy, false);
    assert_eq!(p.status, PlanStatus::Found);
    assert_eq!(p.summary.regrasps, 2);
    for w in p.steps.windows(2) {
        let (a, b) = (&w[0].stability.fingers, &w[1].stability.fingers);
        let moved: Vec<usize> = (0..a.len()).filter(|&j| a[j].u != b[j].u).collect();
        match w[1].finger_moved {
            Some(j) => assert_eq!(moved, vec![j]),
            None => assert!(moved.is_empty()),
        }
    }
    // Labels start in increasing arc length.
    let first = &p.steps[0].stability.fingers;
    assert!(first.windows(2).all(|f| f[0].u < f[1].u));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// Random small scenes: A* and Dijkstra's method give the same cost bit
    /// for bit and the same status, and the bounded search stays within w.
    #[test]
    fn random_small_scenes_have_dijkstras_least_cost(
        fingers in 1usize..=3,
        mu_env in 0.1f64..0.9,
        mu_fingers in 0.1f64..0.9,
        max_gap in 1.0f64..4.0,
        composite in any::<bool>(),
        weighted in any::<bool>(),
        motion in 0usize..4,
        w in 1.0f64..3.0,
    ) {
        let spacing = if fingers == 3 { "1.0" } else { "0.5" };
        let gap = format!("{max_gap:.3}");
        let (me, mf) = (format!("{mu_env:.3}"), format!("{mu_fingers:.3}"));
        let motions = ["[]", "[\"slide\"]", "[\"roll\"]", "[\"slide\", \"roll\"]"];
        let count = fingers.to_string();
        let mut overrides = vec![
            ("fingers.count", count.as_str()),
            ("fingers.spacing", spacing),
            ("fingers.max_gap", gap.as_str()),
            ("friction.environment", me.as_str()),
            ("friction.fingers", mf.as_str()),
            ("fingers.motion", motions[motion]),
            ("state.pivot.theta.step", "-10.0"),
        ];
        let name = if composite { "slide-tumble-slide" } else { "tumbling" };
        let scene = if weighted {
            overrides.push(("planner.regrasp_cost", "100"));
            example(name, &overrides)
        } else {
            lexicographic(name, &overrides)
        };
        let informed = plan(&scene, GraphMode::Lazy, false);
        let dijkstra = plan(&scene, GraphMode::Lazy, true);
        prop_assert_eq!(informed.status, dijkstra.status);
        prop_assert_eq!(
            informed.summary.cost.map(f64::to_bits),
            dijkstra.summary.cost.map(f64::to_bits)
        );
        // Not compared: the nodes expanded. In exact arithmetic A* settles
        // a subset of Dijkstra's nodes, but where two paths to a node tie
        // their float sums may differ in the last bit, and a node on the
        // boundary f = C* can then be settled by one search and not the
        // other (a random case found A* one batch above Dijkstra).
        if let Some(c_star) = dijkstra.summary.cost {
            let ws = format!("{w:.3}");
            let mut o = overrides.clone();
            o.push(("planner.search", "\"bounded\""));
            o.push(("planner.suboptimality", ws.as_str()));
            let scene = if weighted { example(name, &o) } else { lexicographic(name, &o) };
            let bounded = plan(&scene, GraphMode::Lazy, false);
            let w: f64 = ws.parse().unwrap();
            prop_assert_eq!(bounded.status, PlanStatus::Found);
            prop_assert_eq!(bounded.summary.regrasps <= dijkstra.summary.regrasps || weighted, true);
            if !weighted {
                prop_assert_eq!(bounded.summary.regrasps, dijkstra.summary.regrasps);
            }
            let c = bounded.summary.cost.unwrap();
            prop_assert!(c <= w * c_star * (1.0 + 1e-12) + 1e-12, "{} > {} × {}", c, w, c_star);
            prop_assert!(c >= c_star * (1.0 - 1e-12) - 1e-12, "{} < {}", c, c_star);
        }
    }
}
