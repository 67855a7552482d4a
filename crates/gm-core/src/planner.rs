//! The whole pipeline in one call: [`plan`], and the [`Planner`] facade.
//!
//! [`plan`] runs, in order: [`lattice::sample_nodes`], [`graph::build_graph`],
//! [`search::endpoint_nodes`] for start and goal, [`search::search`], and the
//! report of each step. With [`GraphMode::Lazy`] it samples only the lattice
//! points' geometry up front and lets [`search::search`] evaluate the nodes
//! and arcs of a [`LazyGraph`] as it reaches them.

use std::collections::BTreeMap;
use std::time::Instant;

use crate::assess::assess;
use crate::bound::GoalBound;
use crate::contact::{Axis, Coordinate, Coords, FingerPoint};
use crate::error::{Error, Result, SceneError};
use crate::graph::{self, Arc, ArcKind};
use crate::lattice::{self, LatticeSize, Sampling};
use crate::lazy::Expand;
use crate::lazy::{self, Id, LazyGraph};
use crate::math::{Pose, Real};
use crate::plan::{
    ArcStats, ContactAttempt, ContactStates, Memory, Motion, Optimality, Plan, PlanStatus,
    REACHED_SAMPLES, Reached, ReachedPose, ReachedState, StateStats, Stats, Step, StepKind,
    Summary, TransitionStats,
};
use crate::progress::{Progress, Silent};
use crate::scene::Scene;
use crate::scene::SearchMode;
use crate::search::{
    self, EagerGraph, Order, PathCost, SearchCounts, SearchOptions, SearchOutcome,
};
use crate::stability::{CountingSolver, Solver};
use crate::states::MAX_CONTACT_PATHS;

/// How to run the planner.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanSettings {
    /// Worker threads; `None` uses rayon's default (one per core).
    pub threads: Option<usize>,
    /// The LP solver.
    pub solver: Solver,
    /// How the graph is evaluated; the plan does not depend on it.
    pub graph: GraphMode,
    /// Search without the A* bound (Dijkstra's method), for comparison: the
    /// same least cost, with more nodes expanded.
    pub uninformed: bool,
}

/// Plans the scene's manipulation from its start to its goal pose.
///
/// Bad input (a lattice over the node budget, a thread pool that cannot start)
/// is an error; every planning outcome, found or not, is a [`Plan`].
pub fn plan(scene: &Scene, settings: &PlanSettings, progress: &dyn Progress) -> Result<Plan> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = settings.threads {
        if n == 0 {
            return Err(Error::argument("threads", "must be at least 1"));
        }
        builder = builder.num_threads(n);
    }
    let pool = builder
        .build()
        .map_err(|e| Error::argument("threads", e.to_string()))?;
    pool.install(|| plan_in_pool(scene, settings, progress, pool.current_num_threads()))
}

fn plan_in_pool(
    scene: &Scene,
    settings: &PlanSettings,
    progress: &dyn Progress,
    threads: usize,
) -> Result<Plan> {
    let deadline = scene
        .planner()
        .time_limit
        .map(|t| Instant::now() + std::time::Duration::from_secs_f64(t));
    let Some(graph) = scene.contact_graph() else {
        return plan_states(scene, settings, progress, threads, deadline);
    };
    // Generated states: elaborate the states on the k shortest paths of the
    // contact-state graph, doubling k (and at last taking every state) until
    // a plan is found.
    let total = Instant::now();
    for (list, pose, which, status) in [
        (
            &graph.start,
            scene.start(),
            "start",
            PlanStatus::InvalidStart,
        ),
        (&graph.goal, scene.goal(), "goal", PlanStatus::InvalidGoal),
    ] {
        if list.is_empty() {
            let mut plan = no_plan(scene, status, untouched_reason(scene, pose, which));
            plan.contact_states = Some(ContactStates::new(scene, &[], &[], 0, Vec::new()));
            return Ok(plan);
        }
    }
    let all = scene.states().len();
    let mut k = scene.planner().generation.contact_paths;
    let mut attempts = Vec::new();
    let mut last_count = None;
    let mut last_keep: Option<Vec<usize>> = None;
    // After a first attempt on the paths alone, every state that holds the
    // start or the goal takes part: the paths may pass through only some of
    // them, and the start may be stable only in another.
    let mut ends = false;
    loop {
        // Tied paths come along only where the lattice, the start's and the
        // goal's states included, stays in budget.
        let mut ties = true;
        let (mut keep, mut paths, exhausted) = loop {
            let (mut keep, paths, exhausted) = graph.elaborated_with(k, ties);
            if ends {
                keep.extend(graph.start.iter().chain(&graph.goal));
                keep.sort_unstable();
                keep.dedup();
            }
            // The eager bound, in both modes, so that both elaborate the
            // same states.
            if ties && budget(&scene.with_states(&keep)).is_err() {
                ties = false;
                continue;
            }
            break (keep, paths, exhausted);
        };
        if exhausted && ends && last_count == Some(keep.len()) {
            // No path of the state graph is left untried: take every state.
            keep = (0..all).collect();
            paths = graph.paths(k);
        }
        if ends && k >= MAX_CONTACT_PATHS && keep.len() < all {
            // Paths past the bound would mostly revisit the states already
            // taken (loopless paths grow exponentially, states do not):
            // take every state instead of enumerating more.
            keep = (0..all).collect();
        }
        if last_keep.as_ref() == Some(&keep) {
            // The wider k brought no new state: the same lattice would give
            // the same plan again.
            k = k.saturating_mul(2).min(MAX_CONTACT_PATHS);
            continue;
        }
        let sub = scene.with_states(&keep);
        let mut plan = if keep.is_empty() {
            no_plan(
                scene,
                PlanStatus::NoPath,
                "no path of the contact-state graph joins a state of the start pose to one of the goal pose".into(),
            )
        } else {
            plan_states(&sub, settings, progress, threads, deadline)?
        };
        attempts.push(ContactAttempt {
            k,
            states: keep.len(),
            status: plan.status,
        });
        let done =
            matches!(plan.status, PlanStatus::Found | PlanStatus::TimedOut) || keep.len() == all;
        if done {
            if !matches!(plan.status, PlanStatus::Found | PlanStatus::TimedOut) {
                let tried: Vec<String> = attempts
                    .iter()
                    .map(|a| format!("k = {}: {} states", a.k, a.states))
                    .collect();
                plan.reason = Some(format!(
                    "{} (contact-state graph: elaborated up to all {all} states; {})",
                    plan.reason.unwrap_or_default(),
                    tried.join(", ")
                ));
            }
            plan.contact_states = Some(ContactStates::new(scene, &keep, &paths, k, attempts));
            plan.stats
                .seconds
                .insert("total".to_string(), total.elapsed().as_secs_f64());
            return Ok(plan);
        }
        if ends
            || graph
                .start
                .iter()
                .chain(&graph.goal)
                .all(|s| keep.contains(s))
        {
            k = k.saturating_mul(2).min(MAX_CONTACT_PATHS);
        }
        ends = true;
        last_count = Some(keep.len());
        last_keep = Some(keep);
    }
}

/// Why a pose belongs to no generated state: it penetrates an element, or
/// it touches nothing, with the nearest object feature, element and distance.
pub fn untouched_reason(scene: &Scene, pose: &Pose, which: &str) -> String {
    let world = scene.world();
    let object = world.object();
    let pos = pose.to_parry();
    let [x, y, t] = pose.to_array();
    let mut nearest: Option<(Real, String)> = None;
    for e in world.environment() {
        let Some(c) = crate::contact::geometry::object_contact(world, e, &pos, Real::MAX) else {
            continue;
        };
        if c.dist < -1e-6 * object.size() {
            return format!(
                "the {which} pose [{x}, {y}, {t}] penetrates `{}` by {:.6}",
                e.name(),
                -c.dist
            );
        }
        // The object feature nearest the closest point: a vertex, else an edge.
        let p = c.point2;
        let (v, dv) = (0..object.edge_count())
            .map(|i| (i, (pose.transform_point(object.vertex(i)) - p).length()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("vertices");
        let feature = if dv <= 1e-6 * object.size() {
            format!("object vertex {v}")
        } else {
            let j = (0..object.edge_count())
                .min_by(|&a, &b| {
                    let d = |j: usize| {
                        let a0 = pose.transform_point(object.vertex(j));
                        let a1 = pose.transform_point(object.vertex(j + 1));
                        crate::math::segment_distance(p, a0, a1)
                    };
                    d(a).total_cmp(&d(b))
                })
                .expect("edges");
            format!("object edge {j}")
        };
        if nearest.as_ref().is_none_or(|(d, _)| c.dist < *d) {
            nearest = Some((c.dist, format!("{feature} and `{}`", e.name())));
        }
    }
    match nearest {
        Some((d, what)) if d > 1e-6 * object.size() => format!(
            "the {which} pose [{x}, {y}, {t}] touches nothing: the nearest contact is {what}, {d:.6} apart"
        ),
        _ => format!(
            "the {which} pose [{x}, {y}, {t}] is no configuration of any generated contact state"
        ),
    }
}

fn plan_states(
    scene: &Scene,
    settings: &PlanSettings,
    progress: &dyn Progress,
    threads: usize,
    deadline: Option<Instant>,
) -> Result<Plan> {
    let total = Instant::now();
    let budget = budget_for(scene, settings.graph)?;
    let cells = lattice::finger_cells(scene.world().object(), scene.world().fingers().spacing())?;
    let solver = &CountingSolver::new(settings.solver);
    let mut plan = match settings.graph {
        GraphMode::Eager => plan_eager(
            scene,
            &budget,
            &cells,
            solver,
            progress,
            deadline,
            settings.uninformed,
        )?,
        GraphMode::Lazy => plan_lazy(
            scene,
            &cells,
            solver,
            progress,
            deadline,
            settings.uninformed,
        )?,
    };
    plan.stats.search = match scene.planner().search {
        SearchMode::Optimal => "optimal",
        SearchMode::Bounded { .. } => "bounded",
    }
    .to_string();
    if crate::certify::has_box(scene) && plan.status == PlanStatus::Found {
        let nominal = scene.spec().friction.environment.nominal();
        let mut cert = crate::certify::certify_with_range(scene, &plan, nominal, &settings.solver);
        for (step, r) in plan.steps.iter_mut().zip(std::mem::take(&mut cert.steps)) {
            step.robust = Some(r);
        }
        plan.summary.certificate = Some(cert);
    }
    plan.stats.candidates = budget.size.candidates.expect("checked by the budget");
    plan.stats.fallbacks = solver.fallbacks();
    plan.stats.threads = threads;
    plan.stats.solver = *solver.solver();
    plan.stats
        .seconds
        .insert("total".to_string(), total.elapsed().as_secs_f64());
    Ok(plan)
}

/// How the manipulation-feasibility graph is evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GraphMode {
    /// Every node and arc of every state before the search.
    Eager,
    /// Each node when the search first needs it, its arcs when it is expanded
    /// (the default: faster on every shipped example).
    #[default]
    Lazy,
}

impl GraphMode {
    /// The mode's name, as `--graph` and `graph=` take it.
    pub fn as_str(&self) -> &'static str {
        match self {
            GraphMode::Eager => "eager",
            GraphMode::Lazy => "lazy",
        }
    }

    /// The mode named `name`, or an argument error naming `field`.
    pub fn parse(name: &str, field: &str) -> Result<Self> {
        match name {
            "eager" => Ok(GraphMode::Eager),
            "lazy" => Ok(GraphMode::Lazy),
            other => Err(Error::argument(
                field,
                format!(
                    "'{}' is not a graph mode: use \"lazy\" or \"eager\"",
                    other.escape_debug()
                ),
            )),
        }
    }
}

/// The outcome of the search as a plan: the report of a found path, or why
/// no path was found.
#[allow(clippy::too_many_arguments)]
fn outcome_plan(
    scene: &Scene,
    cells: &[FingerPoint],
    poses: &[Vec<lattice::PoseSample>],
    outcome: SearchOutcome,
    goals: usize,
    empty_state: &dyn Fn(usize) -> Option<lattice::Outcomes>,
    solver: &Solver,
) -> Plan {
    let lexicographic = scene.planner().regrasp_cost.is_none();
    let regrasps = |bound: &PathCost| lexicographic.then(|| bound.hub_arcs.div_ceil(2));
    match outcome {
        SearchOutcome::Found {
            cost,
            lower_bound,
            path,
            arcs: path_arcs,
        } => {
            let mut plan = report(scene, cells, &path, &path_arcs, cost.sum, solver);
            let gap = if cost.sum > 0.0 {
                ((cost.sum - lower_bound.sum) / cost.sum).max(0.0)
            } else {
                0.0
            };
            plan.stats.optimality = Some(Optimality {
                lower_bound: lower_bound.sum,
                regrasps: regrasps(&lower_bound),
                gap: Some(gap),
            });
            plan
        }
        SearchOutcome::TimedOut {
            lower_bound,
            reached,
        } => {
            let reached: Vec<Id> = reached.into_iter().filter(|id| id.hub == 0).collect();
            let limit = scene.planner().time_limit.unwrap_or_default();
            let regrasps_note = regrasps(&lower_bound)
                .map(|r| format!("at least {r} regrasps, then "))
                .unwrap_or_default();
            let mut plan = Plan {
                reached: reached_poses(scene, poses, &reached),
                ..no_plan(
                    scene,
                    PlanStatus::TimedOut,
                    format!(
                        "planner.time_limit = {limit} s passed after {} nodes settled; any plan costs {regrasps_note}at least {:.6}",
                        reached.len(),
                        lower_bound.sum
                    ),
                )
            };
            plan.stats.optimality = Some(Optimality {
                lower_bound: lower_bound.sum,
                regrasps: regrasps(&lower_bound),
                gap: None,
            });
            plan
        }
        SearchOutcome::NoPath { reached } => {
            let reached: Vec<Id> = reached.into_iter().filter(|id| id.hub == 0).collect();
            Plan {
                reached: reached_poses(scene, poses, &reached),
                ..no_plan(scene, PlanStatus::NoPath, {
                    let reason = no_path_reason(scene, &reached, goals, empty_state);
                    match travel_note(scene, cells, poses, &reached) {
                        Some(note) => format!("{reason}; {note}"),
                        None => reason,
                    }
                })
            }
        }
    }
}

/// The search of one attempt over either graph: the A* bound towards the
/// goal's usable finger sets `goal_sets`, the scene's order, the deadline.
#[allow(clippy::too_many_arguments)]
fn run_search(
    scene: &Scene,
    graph: &mut dyn Expand,
    starts: &[u32],
    poses: &[Vec<lattice::PoseSample>],
    cells: &[FingerPoint],
    goal_sets: &[Vec<u16>],
    deadline: Option<Instant>,
    uninformed: bool,
) -> Result<(SearchOutcome, SearchCounts)> {
    let planner = scene.planner();
    let bound = GoalBound::new(
        scene.world(),
        poses,
        cells,
        scene.goal(),
        goal_sets,
        planner.d_min,
        planner.regrasp_cost,
    );
    let at = |id: &Id| bound.at(id);
    let options = SearchOptions {
        lexicographic: planner.regrasp_cost.is_none(),
        bound: (!uninformed).then_some(&at as &dyn Fn(&Id) -> PathCost),
        order: match planner.search {
            SearchMode::Optimal => Order::Exact,
            SearchMode::Bounded { w } => Order::Bounded { w },
        },
        deadline,
        ..SearchOptions::default()
    };
    search::search(graph, starts, &options)
}

fn plan_eager(
    scene: &Scene,
    budget: &Budget,
    cells: &[FingerPoint],
    solver: &CountingSolver,
    progress: &dyn Progress,
    deadline: Option<Instant>,
    uninformed: bool,
) -> Result<Plan> {
    let mut seconds = BTreeMap::new();
    let world = scene.world();
    let states = scene.states();
    let planner = scene.planner();

    let t = Instant::now();
    let sampling = lattice::sample_nodes(world, states, cells, solver, progress)?;
    seconds.insert("nodes".to_string(), t.elapsed().as_secs_f64());

    // Now that the valid nodes are known, the graph's share of the budget:
    // the per-node bound, with each node's own transition partners (those
    // at its lattice point) in place of the most any point has.
    let sampled = sampled_bytes(&sampling);
    let graph_bound = {
        let f = world.fingers();
        let moves = f.slides() || f.rolls();
        let base = graph::bytes_per_node(f.count(), 1, moves);
        let per_partner = graph::bytes_per_node(f.count(), 2, moves) - base;
        let partners = graph::transition_partner_counts(world, states);
        let nodes = &sampling.nodes;
        let total: u64 = (0..nodes.len())
            .map(|i| u64::from(partners[nodes.state[i] as usize][nodes.pose[i] as usize]))
            .sum();
        (nodes.len() as u64)
            .saturating_mul(base)
            .saturating_add(total.saturating_mul(per_partner))
            .min((nodes.len() as u64).saturating_mul(budget.graph_bytes_per_node))
    };
    let estimate = sampled.saturating_add(graph_bound);
    if estimate > planner.max_memory {
        return Err(SceneError::new(
            "planner.max_memory",
            format!(
                "the {} valid nodes take {} and their graph could take up to {} more, over the budget of {}; coarsen the lattice or raise the budget",
                sampling.nodes.len(),
                bytes(sampled),
                bytes(graph_bound),
                bytes(planner.max_memory)
            ),
        )
        .into());
    }

    let t = Instant::now();
    let arcs = graph::build_graph(world, states, planner, cells, &sampling, solver, progress)?;
    seconds.insert("arcs".to_string(), t.elapsed().as_secs_f64());

    let nodes = &sampling.nodes;
    let d_min = planner.d_min;
    // Nodes are finger sets; the statistics count every labelling, as the
    // paper's graph of labelled fingers has them.
    let labellings: u64 = (1..=world.fingers().count() as u64).product();
    let mut stats = Stats {
        valid_nodes: nodes.len() as u64 * labellings,
        usable_nodes: nodes.d.iter().filter(|&&d| d > d_min).count() as u64 * labellings,
        states: states
            .iter()
            .zip(&sampling.counts)
            .enumerate()
            .map(|(i, (s, c))| StateStats {
                name: s.name().to_string(),
                candidates: c.candidates,
                valid_nodes: c.valid,
                travel_refused: arcs.travel_refused.get(&(i as u16)).copied().unwrap_or(0),
            })
            .collect(),
        arcs: arcs.counts,
        transitions: transition_stats(scene, &arcs.transitions),
        lp_solves: sampling.counts.iter().map(|c| c.geometry_ok).sum::<u64>() + arcs.lp_solves,
        graph: GraphMode::Eager.as_str().to_string(),
        nodes_evaluated: sampling.counts.iter().map(|c| c.outcomes.sets).sum(),
        ..empty_stats()
    };

    let t = Instant::now();
    let index = graph::PoseIndex::new(&sampling.poses, scene.length_scale());
    let starts = search::endpoint_nodes(&sampling, &index.at(scene.start()), d_min);
    let goals = search::endpoint_nodes(&sampling, &index.at(scene.goal()), d_min);
    let at = |s: usize, p: usize| {
        let range = nodes.state_start[s]..nodes.state_start[s + 1];
        let here: Vec<usize> = range.filter(|&i| nodes.pose[i] as usize == p).collect();
        let usable = here.iter().filter(|&&i| nodes.d[i] > d_min).count();
        (here.len(), usable)
    };
    let mut search_bytes = 0;
    let mut plan = if starts.is_empty() {
        no_plan(
            scene,
            PlanStatus::InvalidStart,
            endpoint_reason(
                scene,
                cells,
                &sampling.poses,
                &at,
                solver,
                scene.start(),
                "start",
            ),
        )
    } else if goals.is_empty() {
        no_plan(
            scene,
            PlanStatus::InvalidGoal,
            endpoint_reason(
                scene,
                cells,
                &sampling.poses,
                &at,
                solver,
                scene.goal(),
                "goal",
            ),
        )
    } else {
        let goal_sets: Vec<Vec<u16>> = goals
            .iter()
            .map(|&g| nodes.cells_of(g as usize).to_vec())
            .collect();
        let mut eager = EagerGraph::new(&sampling, &arcs.hubs, cells.len(), arcs.arcs, &goals);
        let (outcome, counts) = run_search(
            scene,
            &mut eager,
            &starts,
            &sampling.poses,
            cells,
            &goal_sets,
            deadline,
            uninformed,
        )?;
        stats.nodes_expanded = counts.expanded;
        search_bytes = counts.bytes + eager.heap_bytes();
        seconds.insert("search".to_string(), t.elapsed().as_secs_f64());
        let t = Instant::now();
        let empty_state = |s: usize| {
            let c = &sampling.counts[s];
            (c.valid == 0).then(|| c.outcomes.clone())
        };
        let plan = outcome_plan(
            scene,
            cells,
            &sampling.poses,
            outcome,
            goals.len(),
            &empty_state,
            solver.solver(),
        );
        seconds.insert("report".to_string(), t.elapsed().as_secs_f64());
        plan
    };
    seconds
        .entry("search".to_string())
        .or_insert_with(|| t.elapsed().as_secs_f64());
    let evaluated = stats.nodes_evaluated;
    stats.memory = Memory {
        estimate,
        ..memory(&sampling, arcs.hubs.capacity(), search_bytes, evaluated)
    };
    stats.seconds = seconds;
    stats.optimality = plan.stats.optimality.take();
    plan.stats = stats;
    Ok(plan)
}

fn plan_lazy(
    scene: &Scene,
    cells: &[FingerPoint],
    solver: &CountingSolver,
    progress: &dyn Progress,
    deadline: Option<Instant>,
    uninformed: bool,
) -> Result<Plan> {
    use rayon::prelude::*;
    let mut seconds = BTreeMap::new();
    let world = scene.world();
    let states = scene.states();
    let planner = scene.planner();
    let d_min = planner.d_min;

    // The geometry of every lattice point is cheap: sampled up front.
    let t = Instant::now();
    let mut poses = Vec::with_capacity(states.len());
    for state in states {
        let mut points = Vec::new();
        lattice::reserve(&mut points, state.lattice_size() as u64, "lattice points")?;
        points.par_extend(
            (0..state.lattice_size())
                .into_par_iter()
                .map(|i| lattice::sample_pose(world, state, i, cells)),
        );
        poses.push(points);
    }
    let index = graph::PoseIndex::new(&poses, scene.length_scale());
    seconds.insert("poses".to_string(), t.elapsed().as_secs_f64());

    let t = Instant::now();
    let size = LatticeSize::of(world, states);
    progress.start("search", size.max_sets.unwrap_or(u64::MAX));
    let mut lazy = LazyGraph::new(
        world, states, planner, cells, &poses, &index, solver, progress,
    );
    let start_points = index.at(scene.start());
    let start_nodes = lazy.nodes_at(&start_points)?;
    let starts: Vec<u32> = start_nodes
        .iter()
        .filter(|(_, d)| *d > d_min)
        .map(|(id, _)| *id)
        .collect::<Vec<Id>>()
        .into_iter()
        .map(|id| lazy.handle(id))
        .collect();
    let counts_of = |nodes: &[(Id, Real)]| {
        let mut at: BTreeMap<(usize, usize), (usize, usize)> = BTreeMap::new();
        for (id, d) in nodes {
            let e = at
                .entry((id.state as usize, id.point as usize))
                .or_default();
            e.0 += 1;
            e.1 += usize::from(*d > d_min);
        }
        at
    };
    let mut nodes_expanded = 0;
    let mut search_bytes = 0;
    let mut plan = if starts.is_empty() {
        let at = counts_of(&start_nodes);
        let at = |s: usize, p: usize| at.get(&(s, p)).copied().unwrap_or_default();
        no_plan(
            scene,
            PlanStatus::InvalidStart,
            endpoint_reason(scene, cells, &poses, &at, solver, scene.start(), "start"),
        )
    } else {
        let goal_points = index.at(scene.goal());
        let goal_nodes = lazy.nodes_at(&goal_points)?;
        let goals = goal_nodes.iter().filter(|(_, d)| *d > d_min).count();
        if goals == 0 {
            let at = counts_of(&goal_nodes);
            let at = |s: usize, p: usize| at.get(&(s, p)).copied().unwrap_or_default();
            no_plan(
                scene,
                PlanStatus::InvalidGoal,
                endpoint_reason(scene, cells, &poses, &at, solver, scene.goal(), "goal"),
            )
        } else {
            lazy.set_goal(&goal_points);
            let goal_sets: Vec<Vec<u16>> = goal_nodes
                .iter()
                .filter(|(_, d)| *d > d_min)
                .map(|(id, _)| id.cells(world.fingers().count(), cells.len()))
                .collect();
            let result = run_search(
                scene, &mut lazy, &starts, &poses, cells, &goal_sets, deadline, uninformed,
            );
            progress.finish();
            let (outcome, counts) = result?;
            nodes_expanded = counts.expanded;
            search_bytes = counts.bytes;
            seconds.insert("search".to_string(), t.elapsed().as_secs_f64());
            let t = Instant::now();
            // A state the search never entered may have no node at all: its
            // lattice is evaluated in full, as eager does, for the reason.
            let valid = lazy.counts.valid.clone();
            let empty_state = |s: usize| -> Option<lattice::Outcomes> {
                if valid[s] > 0 {
                    return None;
                }
                let per_point: Vec<lattice::Outcomes> = poses[s]
                    .par_iter()
                    .map(|sample| lattice::pose_outcomes(world, sample, cells, solver))
                    .collect();
                let mut all = lattice::Outcomes::default();
                for o in &per_point {
                    all.add(o);
                }
                (all.stable == 0).then_some(all)
            };
            let plan = outcome_plan(
                scene,
                cells,
                &poses,
                outcome,
                goals,
                &empty_state,
                solver.solver(),
            );
            seconds.insert("report".to_string(), t.elapsed().as_secs_f64());
            plan
        }
    };
    progress.finish();
    seconds
        .entry("search".to_string())
        .or_insert_with(|| t.elapsed().as_secs_f64());
    let c = &lazy.counts;
    let placements = (cells.len() as u64).saturating_pow(world.fingers().count() as u32);
    let nodes = lazy.heap_bytes() + poses_bytes(&poses);
    let evaluated = c.sets.max(1) as Real;
    let valid_nodes: u64 = c.valid.iter().sum();
    let optimality = plan.stats.optimality.take();
    plan.stats = Stats {
        optimality,
        valid_nodes,
        usable_nodes: c.usable,
        states: states
            .iter()
            .zip(&c.valid)
            .enumerate()
            .map(|(i, (s, &v))| StateStats {
                name: s.name().to_string(),
                candidates: (s.lattice_size() as u64).saturating_mul(placements),
                valid_nodes: v,
                travel_refused: c.travel_refused.get(&(i as u16)).copied().unwrap_or(0),
            })
            .collect(),
        arcs: c.arcs,
        transitions: transition_stats(scene, &c.transitions),
        lp_solves: c.node_lps + c.arc_lps + c.hold_lps,
        graph: GraphMode::Lazy.as_str().to_string(),
        nodes_evaluated: c.sets,
        nodes_expanded,
        memory: Memory {
            nodes,
            arcs: 0,
            graph: search_bytes,
            bytes_per_valid_node: (nodes + search_bytes) as Real / valid_nodes.max(1) as Real,
            bytes_per_evaluated_node: (nodes + search_bytes) as Real / evaluated,
            estimate: 0,
        },
        seconds,
        ..empty_stats()
    };
    Ok(plan)
}

fn transition_stats(scene: &Scene, pairs: &BTreeMap<(u16, u16), u64>) -> Vec<TransitionStats> {
    let states = scene.states();
    pairs
        .iter()
        .map(|(&(from, to), &count)| TransitionStats {
            from: states[from as usize].name().to_string(),
            to: states[to as usize].name().to_string(),
            count,
        })
        .collect()
}

/// What planning a scene may take, from its lattice alone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// The lattice's sizes.
    pub size: LatticeSize,
    /// An upper bound on the bytes held while sampling the nodes.
    pub sampling_bytes: u64,
    /// An upper bound on the bytes the graph and the search add per valid node.
    pub graph_bytes_per_node: u64,
}

impl Budget {
    /// An upper bound on the peak bytes of planning if every candidate with
    /// distinct finger cells were a valid node; `None` when it overflows.
    pub fn worst_case_bytes(&self) -> Option<u64> {
        self.size
            .max_nodes?
            .checked_mul(self.graph_bytes_per_node)?
            .checked_add(self.sampling_bytes)
    }
}

/// Sizes the scene's lattice arithmetically and checks it against the node
/// budget (`planner.max_candidates`) and the memory budget
/// (`planner.max_memory`) before anything is allocated. The graph's share is
/// checked again by [`plan`] once the valid nodes are known.
pub fn budget(scene: &Scene) -> Result<Budget> {
    budget_for(scene, GraphMode::Eager)
}

/// [`budget`] for planning in `mode`. The lazy graph samples only the
/// lattice points' geometry up front, so only that (an exact figure) is
/// checked before planning; its search then measures what it holds and stops
/// at `planner.max_memory` with the figure.
pub fn budget_for(scene: &Scene, mode: GraphMode) -> Result<Budget> {
    let world = scene.world();
    let planner = scene.planner();
    let size = LatticeSize::of(world, scene.states());
    let over = |field: &str, reason: String| -> Error {
        let e = SceneError::new(field, reason);
        match scene.file() {
            Some(f) => e.in_file(f),
            None => e,
        }
        .into()
    };
    let candidates = match size.candidates {
        Some(c) if c <= planner.max_candidates => c,
        c => {
            return Err(over(
                "planner.max_candidates",
                format!(
                    "the lattice has {} candidates, more than the budget of {}; coarsen the lattice or raise the budget",
                    c.map_or("more than 2^64".to_string(), |c| c.to_string()),
                    planner.max_candidates
                ),
            ));
        }
    };
    // Node arrays index lattice points as u32 and finger cells as u16.
    if size.largest_state > u64::from(u32::MAX) {
        return Err(over(
            "state",
            format!(
                "a state has {} lattice points, more than the {} the planner can index",
                size.largest_state,
                u32::MAX
            ),
        ));
    }
    let (needed, what) = match mode {
        GraphMode::Eager => (size.sampling_bytes(), "sampling the"),
        GraphMode::Lazy => (
            size.lazy_bytes(),
            "the lattice points' geometry and the finger sets at the start and goal of the",
        ),
    };
    let Some(sampling_bytes) = needed.filter(|&b| b <= planner.max_memory) else {
        return Err(over(
            "planner.max_memory",
            format!(
                "{what} {candidates} candidates could take up to {}, over the budget of {}; coarsen the lattice or raise the budget",
                needed.map_or("more than 2^64 bytes".to_string(), bytes),
                bytes(planner.max_memory)
            ),
        ));
    };
    Ok(Budget {
        size,
        sampling_bytes,
        graph_bytes_per_node: graph::bytes_per_node(
            world.fingers().count(),
            graph::transition_partners(world, scene.states()) + 1,
            world.fingers().slides() || world.fingers().rolls(),
        ),
    })
}

pub use crate::lattice::bytes;

/// Bytes the sampling holds after it is done: the nodes and every lattice
/// point's sample (from their capacities).
fn sampled_bytes(sampling: &Sampling) -> u64 {
    sampling.nodes.heap_bytes() + poses_bytes(&sampling.poses)
}

/// Bytes held by every lattice point's sample.
fn poses_bytes(poses: &[Vec<lattice::PoseSample>]) -> u64 {
    use std::mem::size_of;
    poses
        .iter()
        .flatten()
        .map(|p| {
            (size_of::<lattice::PoseSample>()
                + p.fingers.capacity() * size_of::<Option<crate::contact::PlacedFinger>>()
                + p.contacts.capacity() * size_of::<crate::stability::Contact>()) as u64
        })
        .sum()
}

/// What the nodes, the regrasp hubs, and the search's adjacency list and
/// state hold.
fn memory(sampling: &Sampling, hubs: usize, graph: u64, evaluated: u64) -> Memory {
    let nodes = sampling.nodes.heap_bytes();
    let arc_list = (hubs * std::mem::size_of::<graph::Hub>()) as u64;
    let valid = sampling.nodes.len().max(1) as Real;
    let total = (nodes + arc_list + graph) as Real;
    Memory {
        nodes,
        arcs: arc_list,
        graph,
        bytes_per_valid_node: total / valid,
        bytes_per_evaluated_node: total / evaluated.max(1) as Real,
        estimate: 0,
    }
}

fn empty_stats() -> Stats {
    Stats {
        candidates: 0,
        valid_nodes: 0,
        usable_nodes: 0,
        states: Vec::new(),
        arcs: ArcStats::default(),
        transitions: Vec::new(),
        lp_solves: 0,
        graph: String::new(),
        nodes_evaluated: 0,
        nodes_expanded: 0,
        search: String::new(),
        optimality: None,
        memory: Memory::default(),
        fallbacks: 0,
        threads: 0,
        solver: Solver::default(),
        seconds: BTreeMap::new(),
    }
}

fn no_plan(scene: &Scene, status: PlanStatus, reason: String) -> Plan {
    Plan {
        scene: scene.spec().clone(),
        status,
        reason: Some(reason),
        summary: Summary {
            regrasps: 0,
            finger_slides: 0,
            finger_rolls: 0,
            steps: 0,
            cost: None,
            certificate: None,
        },
        stats: empty_stats(),
        steps: Vec::new(),
        reached: None,
        contact_states: None,
    }
}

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
fn report(
    scene: &Scene,
    cells: &[FingerPoint],
    path: &[Id],
    arcs: &[Arc],
    cost: Real,
    solver: &Solver,
) -> Plan {
    let n = scene.world().fingers().count();
    let labelled = lazy::label_path(path, n, cells.len());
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
            sigma: graph::slide_sigma(b.inward, a.point, b.point),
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

/// Why no node has `pose`: which states have it on their lattice and how many
/// nodes there are, or the nearest lattice pose.
/// `at(s, p)` gives the number of valid nodes at lattice point `p` of state
/// `s`, and of those with d > d_min, wherever the lattice point has the pose.
fn endpoint_reason(
    scene: &Scene,
    cells: &[FingerPoint],
    poses: &[Vec<lattice::PoseSample>],
    at: &dyn Fn(usize, usize) -> (usize, usize),
    solver: &CountingSolver,
    pose: &Pose,
    which: &str,
) -> String {
    let scale = scene.length_scale();
    let mut on_lattice = Vec::new();
    let mut nearest: Option<(Real, [Real; 3], &str)> = None;
    for (s, st) in scene.states().iter().enumerate() {
        for (p, sample) in poses[s].iter().enumerate() {
            let Some(lp) = st.pose(scene.world().object(), &sample.coords) else {
                continue;
            };
            if graph::same_pose(&lp, pose, scale) {
                let (here, usable) = at(s, p);
                let why = match &sample.pose {
                    Err(fault) => format!(
                        "the object cannot be there: {}",
                        fault.describe(scene.world())
                    ),
                    Ok(_) if here == 0 => {
                        let outcomes = lattice::pose_outcomes(scene.world(), sample, cells, solver);
                        format!(
                            "0 valid nodes (d > 0): {}",
                            why_unstable(scene, s, &outcomes)
                        )
                    }
                    Ok(_) => format!(
                        "{here} valid nodes (d > 0), {usable} with d > d_min = {}",
                        scene.planner().d_min
                    ),
                };
                on_lattice.push(format!("state `{}`: {why}", st.name()));
            }
            let dist = (lp.position - pose.position).length()
                + scale
                    * ((lp.theta_deg - pose.theta_deg + 180.0).rem_euclid(360.0) - 180.0)
                        .abs()
                        .to_radians();
            if nearest.is_none_or(|(d, _, _)| dist < d) {
                nearest = Some((dist, lp.to_array(), st.name()));
            }
        }
    }
    let tried: Vec<&str> = scene.states().iter().map(|s| s.name()).collect();
    let [x, y, t] = pose.to_array();
    if on_lattice.is_empty() {
        let near = nearest.map_or(String::new(), |(_, p, s)| {
            format!(
                "; the nearest lattice pose is [{}, {}, {}] in state `{s}`",
                p[0], p[1], p[2]
            )
        });
        format!(
            "no lattice point of any state (tried {}) has the {which} pose [{x}, {y}, {t}]{near}",
            tried.join(", ")
        )
    } else {
        format!(
            "no node with d > d_min has the {which} pose [{x}, {y}, {t}]: {}",
            on_lattice.join("; ")
        )
    }
}

/// How far the start got: reached nodes per state, with the span of each
/// sampled coordinate among them.
/// `empty_state(s)` gives what became of every finger set of state `s` when
/// it has no valid node, else `None`.
/// Where finger travel keeps reached nodes from regrasping to some cells:
/// a sentence for the `no_path` reason, from the geometry of the reached
/// nodes alone (so the same in both graph modes), or `None`.
fn travel_note(
    scene: &Scene,
    cells: &[FingerPoint],
    poses: &[Vec<lattice::PoseSample>],
    reached: &[Id],
) -> Option<String> {
    let world = scene.world();
    let n = world.fingers().count();
    if n < 2 {
        return None;
    }
    let curves = crate::contact::travel::TravelCurves::of_world(world, cells);
    let mut at_points: BTreeMap<(u16, u32), crate::contact::travel::Travel> = BTreeMap::new();
    let mut per_state: BTreeMap<u16, u64> = BTreeMap::new();
    for id in reached.iter().filter(|id| id.hub == 0) {
        let sample = &poses[id.state as usize][id.point as usize];
        if sample.pose.is_err() {
            continue;
        }
        let labelled = Id::decode(id.cells, n, cells.len());
        let at_point = at_points
            .entry((id.state, id.point))
            .or_insert_with(|| graph::pose_travel(world, &curves, sample));
        let kept = (0..n).any(|j| {
            let mut others = labelled.clone();
            others.remove(j);
            others.sort_unstable();
            let space = graph::hold_travel(world, &curves, at_point, sample, &others);
            let labels = space.labels();
            let own = labels[labelled[j] as usize];
            labels
                .iter()
                .any(|&l| l != own && l != crate::contact::travel::UNREACHABLE)
        });
        if kept {
            *per_state.entry(id.state).or_insert(0) += 1;
        }
    }
    if per_state.is_empty() {
        return None;
    }
    let total: u64 = per_state.values().sum();
    let states: Vec<String> = per_state
        .iter()
        .map(|(s, k)| format!("{k} in `{}`", scene.states()[*s as usize].name()))
        .collect();
    Some(format!(
        "finger travel keeps {total} of the reached nodes from regrasping to some finger cells ({}): the lifted finger cannot travel there around the object, the environment and the other fingers",
        states.join(", ")
    ))
}

fn no_path_reason(
    scene: &Scene,
    reached: &[Id],
    goals: usize,
    empty_state: &dyn Fn(usize) -> Option<lattice::Outcomes>,
) -> String {
    let mut parts = Vec::new();
    let mut total = 0;
    for (s, st) in scene.states().iter().enumerate() {
        let here: Vec<usize> = reached
            .iter()
            .filter(|id| id.state as usize == s)
            .map(|id| id.point as usize)
            .collect();
        if here.is_empty() {
            continue;
        }
        total += here.len();
        let spans: Vec<String> = st
            .axes()
            .into_iter()
            .map(|axis| {
                let values = here.iter().map(|&p| st.lattice_coords(p).get(axis));
                let (lo, hi) = values.fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
                format!("{} {lo} to {hi}", axis.name())
            })
            .collect();
        parts.push(format!(
            "{}: {} nodes{}",
            st.name(),
            here.len(),
            if spans.is_empty() {
                String::new()
            } else {
                format!(", {}", spans.join(", "))
            }
        ));
    }
    let mut reason = format!(
        "the start reaches {total} nodes ({}) but none of the {goals} goal nodes",
        if parts.is_empty() {
            "none".to_string()
        } else {
            parts.join("; ")
        }
    );
    for (s, st) in scene.states().iter().enumerate() {
        if let Some(outcomes) = empty_state(s) {
            reason.push_str(&format!(
                "; state `{}` has no node with d > 0: {}",
                st.name(),
                why_unstable(scene, s, &outcomes)
            ));
        }
    }
    reason
}

/// The poses the start reached, per state, and the one nearest the goal.
fn reached_poses(
    scene: &Scene,
    poses: &[Vec<lattice::PoseSample>],
    reached: &[Id],
) -> Option<Reached> {
    let scale = scene.length_scale();
    let goal = scene.goal();
    let mut states = Vec::new();
    let mut furthest: Option<(Real, ReachedPose)> = None;
    for (s, st) in scene.states().iter().enumerate() {
        let mut lattice: Vec<usize> = reached
            .iter()
            .filter(|id| id.state as usize == s)
            .map(|id| id.point as usize)
            .collect();
        let count = lattice.len() as u64;
        if lattice.is_empty() {
            continue;
        }
        lattice.sort_unstable();
        lattice.dedup();
        let poses: Vec<[Real; 3]> = lattice
            .iter()
            .filter_map(|&p| poses[s][p].pose.as_ref().ok())
            .map(|p| p.to_array())
            .collect();
        for pose in &poses {
            let p = Pose::from_array(*pose);
            let dist = (p.position - goal.position).length()
                + scale
                    * ((p.theta_deg - goal.theta_deg + 180.0).rem_euclid(360.0) - 180.0)
                        .abs()
                        .to_radians();
            if furthest.as_ref().is_none_or(|(d, _)| dist < *d) {
                furthest = Some((
                    dist,
                    ReachedPose {
                        state: st.name().to_string(),
                        pose: *pose,
                    },
                ));
            }
        }
        let k = poses.len();
        let picks = REACHED_SAMPLES.min(k);
        let sample: Vec<[Real; 3]> = (0..picks)
            .map(|i| {
                let at = if picks == 1 {
                    0
                } else {
                    i * (k - 1) / (picks - 1)
                };
                poses[at]
            })
            .collect();
        states.push(ReachedState {
            name: st.name().to_string(),
            nodes: count,
            pose_count: k as u64,
            poses: sample,
        });
    }
    furthest.map(|(_, furthest)| Reached { states, furthest })
}

/// Why no finger set of `outcomes` (lattice points of state `s`) is stable,
/// in mechanical terms: the geometric fault that rejects them, or what keeps
/// the margin d from exceeding 0.
fn why_unstable(scene: &Scene, s: usize, o: &lattice::Outcomes) -> String {
    let world = scene.world();
    let state = &scene.states()[s];
    let fingers = world.fingers();
    if o.sets == 0 {
        return "there are no finger sets to try".to_string();
    }
    let solved = o.sets - o.geometry_faults();
    if solved == 0 {
        let mut faults = vec![
            (
                o.object_fault,
                match &o.first_object_fault {
                    Some(f) => format!("the object cannot be there ({})", f.describe(world)),
                    None => "the object cannot be there".to_string(),
                },
            ),
            (
                o.finger_penetrates,
                "a finger disk penetrates the environment".to_string(),
            ),
            (o.fingers_overlap, "two finger disks overlap".to_string()),
            (
                o.fingers_too_far,
                format!(
                    "two fingers are more than max_gap = {} apart ({})",
                    fingers.max_gap(),
                    fingers.gap().as_str()
                ),
            ),
        ];
        faults.retain(|(n, _)| *n > 0);
        faults.sort_by_key(|f| std::cmp::Reverse(f.0));
        let list: Vec<String> = faults
            .iter()
            .map(|(n, what)| format!("{what}: {n}"))
            .collect();
        return format!(
            "all {} finger sets fail the geometry before any LP, most often because {} ({})",
            o.sets,
            faults[0].1,
            list.join(", ")
        );
    }
    let mut why = Vec::new();
    let env_points = state.contact_elements().len();
    if world.mu_environment() == 0.0 && env_points > 0 {
        why.push(
            "μ_env = 0: a sticking environment contact's cone margins (μ f_n ∓ f_t)/√(1+μ²) sum to 0, so one of them is at most 0 and d cannot exceed 0"
                .to_string(),
        );
    }
    if fingers.mu() == 0.0 {
        why.push(
            "μ_fingers = 0: a finger contact's cone margins (μ f_n ∓ f_t)/√(1+μ²) sum to 0, so one of them is at most 0 and d cannot exceed 0"
                .to_string(),
        );
    }
    let capacity =
        env_points as Real * world.fmax_environment() + fingers.count() as Real * fingers.fmax();
    if capacity < world.object().weight() {
        why.push(format!(
            "the normal force limits sum to {capacity}, less than the weight {}",
            world.object().weight()
        ));
    }
    let best = o.best_d.map_or("no LP had a margin".to_string(), |d| {
        format!("the largest margin found is d = {d:.4}")
    });
    let lp = format!(
        "of {} finger sets, {} fail the geometry, {} cannot balance gravity (no equilibrium), {} balance it only with d ≤ 0{}; {best}",
        o.sets,
        o.geometry_faults(),
        o.no_equilibrium,
        o.unstable,
        if o.solver_failed > 0 {
            format!(", {} LPs failed", o.solver_failed)
        } else {
            String::new()
        }
    );
    if why.is_empty() {
        if o.no_equilibrium == solved {
            why.push(
                "no contact forces within the friction cones and force limits balance gravity at any configuration with valid geometry".to_string(),
            );
        } else {
            why.push(
                "wherever balance is possible, some contact is at its friction cone's edge, at zero normal force or at its force limit"
                    .to_string(),
            );
        }
    }
    format!("{} ({lp})", why.join("; "))
}

/// The planner for the common case: a scene and its settings.
///
/// ```no_run
/// # fn main() -> gm_core::Result<()> {
/// let scene = gm_core::Scene::from_toml_file("examples/tumbling.toml")?;
/// let plan = gm_core::Planner::new(&scene).threads(2).plan()?;
/// println!("{:?}: {} regrasps", plan.status, plan.summary.regrasps);
/// # Ok(())
/// # }
/// ```
pub struct Planner<'a> {
    scene: &'a Scene,
    settings: PlanSettings,
    progress: &'a dyn Progress,
}

impl<'a> Planner<'a> {
    /// A planner for `scene` with default settings.
    pub fn new(scene: &'a Scene) -> Self {
        Self {
            scene,
            settings: PlanSettings::default(),
            progress: &Silent,
        }
    }

    /// Uses `n` worker threads.
    pub fn threads(mut self, n: usize) -> Self {
        self.settings.threads = Some(n);
        self
    }

    /// Uses `solver` for the stability LPs.
    pub fn solver(mut self, solver: Solver) -> Self {
        self.settings.solver = solver;
        self
    }

    /// Evaluates the graph in `mode`; the plan does not depend on it.
    pub fn graph(mut self, mode: GraphMode) -> Self {
        self.settings.graph = mode;
        self
    }

    /// Searches without the A* bound (see [`PlanSettings::uninformed`]).
    pub fn uninformed(mut self, yes: bool) -> Self {
        self.settings.uninformed = yes;
        self
    }

    /// Reports progress to `progress`, which may also cancel.
    pub fn progress(mut self, progress: &'a dyn Progress) -> Self {
        self.progress = progress;
        self
    }

    /// Plans.
    pub fn plan(&self) -> Result<Plan> {
        plan(self.scene, &self.settings, self.progress)
    }
}
