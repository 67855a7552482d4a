//! One attempt of the pipeline, in either graph mode: the lattice points'
//! geometry, the graph ([`Graph`]; every node and arc first in the eager
//! mode, [`EagerGraph`]), the start and goal nodes, the search and the
//! report of the path found, or why none was.

use std::collections::BTreeMap;
use std::time::Instant;

use rayon::prelude::*;

use super::budget::{budget_for, is_budget, poses_bytes};
use super::diagnose::{endpoint_reason, no_path_reason, reached_poses, travel_note};
use super::report::report;
use super::{GraphMode, PlanSettings};
use crate::contact::FingerPoint;
use crate::error::{Result, SceneError};
use crate::lattice::{self, LatticeSize, PoseSample};
use crate::math::{self, Real};
use crate::mfg::{self, Counts, EagerGraph, Expand, Graph, GraphSettings, Id, PoseIndex};
use crate::plan::{
    ArcStats, Memory, Optimality, Plan, PlanStatus, StateStats, Stats, Summary, TransitionStats,
};
use crate::progress::Progress;
use crate::scene::{PlannerSettings, Scene, SearchMode};
use crate::search::turns::Turns;
use crate::search::{self, GoalBound, Order, PathCost, SearchCounts, SearchOptions, SearchOutcome};
use crate::stability::{CountingSolver, Solver};

/// Plans `scene` over its own states (no widening), and adds what the plan
/// reports whichever the mode: the search mode, the certificate over the
/// scene's box, the solver's figures and the total time. Without
/// `diagnose`, a search that finds no path says so without the reasons
/// (for an attempt that a wider one follows).
pub(super) fn plan_states(
    scene: &Scene,
    settings: &PlanSettings,
    progress: &dyn Progress,
    threads: usize,
    deadline: Option<Instant>,
    diagnose: bool,
) -> Result<Plan> {
    let total = Instant::now();
    let budget = budget_for(scene, settings.graph)?;
    let cells = lattice::finger_cells(scene.world().object(), scene.world().fingers())?;
    let solver = &CountingSolver::new(settings.solver);
    let mut plan = attempt(
        scene, settings, &cells, solver, progress, deadline, diagnose,
    )?;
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
    // Checked by the eager budget; a lazy lattice may count more than 2^64.
    plan.stats.candidates = budget.size.candidates.unwrap_or(u64::MAX);
    plan.stats.fallbacks = solver.fallbacks();
    plan.stats.threads = threads;
    plan.stats.solver = *solver.solver();
    plan.stats
        .seconds
        .insert("total".to_string(), total.elapsed().as_secs_f64());
    Ok(plan)
}

/// What the graph needs of the planner's settings: the one translation,
/// for tests and benchmarks that build the graph themselves too.
pub fn graph_settings(p: &PlannerSettings) -> GraphSettings {
    GraphSettings {
        d_min: p.d_min,
        regrasp_cost: p.regrasp_cost,
        arc_samples: p.arc_samples,
        max_memory: p.max_memory,
        max_sets: p.max_candidates,
    }
}

/// Per lattice point (state, point) of `nodes`: the valid nodes there and
/// those with d > d_min.
fn counts_at(nodes: &[(Id, Real)], d_min: Real) -> BTreeMap<(usize, usize), (usize, usize)> {
    let mut at: BTreeMap<(usize, usize), (usize, usize)> = BTreeMap::new();
    for (id, d) in nodes {
        let e = at
            .entry((id.state as usize, id.point as usize))
            .or_default();
        e.0 += 1;
        e.1 += usize::from(*d > d_min);
    }
    at
}

/// The pipeline of one attempt in the scene's graph mode. The two modes
/// share every step but the order of evaluation: the eager mode evaluates
/// every finger set and then every usable node's arcs before the search,
/// and checks the graph's share of `planner.max_memory` in between.
fn attempt(
    scene: &Scene,
    settings: &PlanSettings,
    cells: &[FingerPoint],
    solver: &CountingSolver,
    progress: &dyn Progress,
    deadline: Option<Instant>,
    diagnose: bool,
) -> Result<Plan> {
    let mut seconds = BTreeMap::new();
    let (world, states) = (scene.world(), scene.states());
    let eager = settings.graph == GraphMode::Eager;

    let t = Instant::now();
    let poses = lattice::sample_poses(world, states, cells)?;
    let index = PoseIndex::new(&poses, scene.length_scale());
    seconds.insert("poses".to_string(), t.elapsed().as_secs_f64());

    let mut graph = Graph::new(
        world,
        states,
        graph_settings(scene.planner()),
        cells,
        &poses,
        &index,
        solver,
        progress,
    );
    let mut used = Used::default();
    let mut usable = 0;
    if eager {
        let t = Instant::now();
        let nodes = EagerGraph::sample(&mut graph)?;
        seconds.insert("nodes".to_string(), t.elapsed().as_secs_f64());
        usable = nodes.len();
        used.estimate = eager_estimate(scene, &graph, &index, &poses, &nodes)?;
    } else {
        let size = LatticeSize::of(world, states);
        progress.start("search", size.max_sets.unwrap_or(u64::MAX));
    }

    let mut t = Instant::now();
    let mut plan = match endpoints(scene, &mut graph, &index, &poses, cells, solver)? {
        Err(plan) => plan,
        Ok((starts, goal_sets)) => {
            let result = {
                let mut frozen;
                let searched: &mut dyn Expand = if eager {
                    frozen = EagerGraph::build(&mut graph, usable)?;
                    seconds.insert("arcs".to_string(), t.elapsed().as_secs_f64());
                    t = Instant::now();
                    used.arcs = frozen.heap_bytes();
                    &mut frozen
                } else {
                    &mut graph
                };
                let mut search = || {
                    run_search(
                        scene,
                        searched,
                        &starts,
                        &poses,
                        cells,
                        &goal_sets,
                        deadline,
                        settings.uninformed,
                    )
                };
                // The eager graph's search has no parallel steps.
                if eager {
                    search()
                } else {
                    with_polling_workers(search)
                }
            };
            progress.finish();
            let (outcome, turned);
            (outcome, used.search, turned) = match result {
                // The search measures what it holds: past the budget it
                // stops, and the plan says so with the figure.
                Err(crate::Error::Scene(e)) if is_budget(&e.field) => {
                    seconds.insert("search".to_string(), t.elapsed().as_secs_f64());
                    let reason = format!("{}: {}", e.field, e.reason);
                    used.nodes = graph.heap_bytes() + poses_bytes(&poses);
                    used.search.expanded = graph.counts.expanded;
                    return Ok(over_budget(
                        scene, settings, &graph, cells, &used, reason, seconds,
                    ));
                }
                other => other?,
            };
            seconds.insert("search".to_string(), t.elapsed().as_secs_f64());
            let t = Instant::now();
            let valid = &graph.counts.valid;
            let mut plan = outcome_plan(
                scene,
                &graph,
                cells,
                &poses,
                outcome,
                goal_sets.len(),
                &|s| empty_state(scene, &poses[s], cells, solver, valid[s]),
                solver.solver(),
                diagnose && turned.is_none(),
            );
            if let (Some(turned), true) = (turned, diagnose) {
                plan.reason = Some(turns_reason(scene, &turned));
            }
            seconds.insert("report".to_string(), t.elapsed().as_secs_f64());
            plan
        }
    };
    progress.finish();
    seconds
        .entry("search".to_string())
        .or_insert_with(|| t.elapsed().as_secs_f64());
    used.nodes = graph.heap_bytes() + poses_bytes(&poses);
    let optimality = plan.stats.optimality.take();
    plan.stats = Stats {
        optimality,
        seconds,
        ..graph_stats(scene, settings.graph, &graph.counts, cells.len(), &used)
    };
    Ok(plan)
}

/// Why no plan ends at the goal as written when one ends there up to whole
/// turns.
fn turns_reason(scene: &Scene, turned: &Turned) -> String {
    let (start, goal) = (scene.start().theta_deg, scene.goal().theta_deg);
    let Turned { end, cost, extra } = *turned;
    // Lattice θ come from geometry: to a millionth of a degree.
    let end = (end * 1e6).round() / 1e6;
    let why = if extra > search::turns::MAX_EXTRA_TURNS {
        format!(
            "the goal θ = {goal} as written asks for {extra} whole turns more than the least plan to its orientation makes, and the planner searches at most {} more",
            search::turns::MAX_EXTRA_TURNS
        )
    } else {
        format!(
            "no plan turns the object from θ = {start} to the goal θ = {goal} as written (the search keeps θ within one whole turn beyond them)"
        )
    };
    format!(
        "{why}; the goal orientation is reached at θ = {end} (cost {cost:.6}): write goal.pose θ = {end} to take that plan"
    )
}

/// The plan of an attempt whose search stopped at `planner.max_memory` or
/// `planner.max_candidates` (`reason`), with the statistics of what it
/// evaluated.
fn over_budget(
    scene: &Scene,
    settings: &PlanSettings,
    graph: &Graph,
    cells: &[FingerPoint],
    used: &Used,
    reason: String,
    seconds: BTreeMap<String, f64>,
) -> Plan {
    let mut plan = no_plan(scene, PlanStatus::OverBudget, reason);
    plan.stats = Stats {
        seconds,
        ..graph_stats(scene, settings.graph, &graph.counts, cells.len(), used)
    };
    plan
}

/// What an attempt held and did beside the graph's counts.
#[derive(Default)]
struct Used {
    /// Bytes of the lattice points' samples and the evaluated sets.
    nodes: u64,
    /// Bytes of the eager graph's adjacency list.
    arcs: u64,
    /// The eager mode's estimate before its arcs (0 when lazy).
    estimate: u64,
    /// The search's counts.
    search: SearchCounts,
}

/// The start's usable nodes as handles and the goal's usable finger sets.
type Ends = (Vec<u32>, Vec<Vec<u16>>);

/// The start's usable nodes as handles and the goal's usable finger sets,
/// or the plan that says why the start or the goal has none. Marks the
/// goal's lattice points in `graph`.
fn endpoints(
    scene: &Scene,
    graph: &mut Graph,
    index: &PoseIndex,
    poses: &[Vec<PoseSample>],
    cells: &[FingerPoint],
    solver: &CountingSolver,
) -> Result<std::result::Result<Ends, Plan>> {
    let d_min = scene.planner().d_min;
    let n = scene.world().fingers().count();
    // The lazy graph evaluates every finger set at these points first: the
    // first figures the budgets bound (the eager graph's, which hold them,
    // passed before sampling).
    let points = index.at(scene.start()).len() + index.at(scene.goal()).len();
    let size = LatticeSize::of(scene.world(), scene.states());
    let planner = scene.planner();
    let sets = size.sets_at(points as u64);
    let held = sets
        .and_then(|s| size.set_bytes(s))
        .and_then(|b| b.checked_add(poses_bytes(poses)));
    let over = if sets.is_none_or(|s| s > planner.max_candidates) {
        Some(format!(
            "planner.max_candidates: the finger sets at the start's and goal's {points} lattice points number {}, more than the budget of {}; coarsen the finger cells or raise the budget",
            lattice::count(sets),
            planner.max_candidates
        ))
    } else if held.is_none_or(|b| b > planner.max_memory) {
        Some(format!(
            "planner.max_memory: the lattice points' geometry and the finger sets at the start's and goal's {points} lattice points could take up to {}, over the budget of {}; coarsen the lattice or raise the budget",
            lattice::bytes_or_more(held),
            lattice::bytes(planner.max_memory)
        ))
    } else {
        None
    };
    if let Some(reason) = over {
        return Ok(Err(no_plan(scene, PlanStatus::OverBudget, reason)));
    }
    let mut usable = Vec::new();
    for (which, pose, fingers, status) in [
        (
            "start",
            scene.start(),
            scene.start_fingers(),
            PlanStatus::InvalidStart,
        ),
        (
            "goal",
            scene.goal(),
            scene.goal_fingers(),
            PlanStatus::InvalidGoal,
        ),
    ] {
        let points = index.at(pose);
        let nodes = graph.nodes_at(&points)?;
        let ids: Vec<Id> = nodes
            .iter()
            .filter(|(_, d)| *d > d_min)
            .map(|(id, _)| *id)
            .collect();
        if ids.is_empty() {
            let at = counts_at(&nodes, d_min);
            let at = |s: usize, p: usize| at.get(&(s, p)).copied().unwrap_or_default();
            let reason = endpoint_reason(scene, cells, poses, &at, solver, pose, which);
            return Ok(Err(no_plan(scene, status, reason)));
        }
        // `start.fingers`, `goal.fingers`: only the nodes with those cells.
        let held: Vec<Id> = ids
            .into_iter()
            .filter(|id| fingers.is_none_or(|f| id.cells(n, cells.len()) == f))
            .collect();
        if held.is_empty() {
            let field = format!("{which}.fingers");
            let reason = lattice::placement_reason(
                scene.world(),
                scene.states(),
                poses,
                &points,
                cells,
                fingers.unwrap_or_default(),
                &field,
                d_min,
                solver,
            );
            return Ok(Err(no_plan(scene, PlanStatus::NoPath, reason)));
        }
        usable.push(held);
    }
    graph.set_goal(&index.at(scene.goal()), scene.goal_fingers());
    let starts = usable[0].iter().map(|&id| graph.handle(id)).collect();
    let goal_sets = usable[1]
        .iter()
        .map(|id| id.cells(n, graph.cell_count()))
        .collect();
    Ok(Ok((starts, goal_sets)))
}

/// What became of every finger set of a state the search never entered
/// where it has no valid node (`valid` of them were found): its lattice
/// (`poses`) evaluated in full, for the reason; `None` where it has one.
fn empty_state(
    scene: &Scene,
    poses: &[PoseSample],
    cells: &[FingerPoint],
    solver: &CountingSolver,
    valid: u64,
) -> Option<lattice::Outcomes> {
    if valid > 0 {
        return None;
    }
    // Lattice points in chunks of 4, 8, 16, ..., so that the search for a
    // stable set stops early (most states have one), uses every thread on a
    // state that has none, and evaluates the same points whatever the
    // number of threads.
    let mut all = lattice::Outcomes::default();
    let (mut from, mut size) = (0, 4);
    while from < poses.len() {
        let chunk = &poses[from..(from + size).min(poses.len())];
        from += chunk.len();
        size *= 2;
        let per_point: Vec<lattice::Outcomes> = chunk
            .par_iter()
            .map(|sample| lattice::pose_outcomes(scene.world(), sample, cells, solver))
            .collect();
        for o in &per_point {
            all.add(o);
        }
        if all.stable > 0 {
            return None;
        }
    }
    Some(all)
}

/// The plan's statistics from what the graph evaluated (`c`), as the
/// paper's graph of labelled fingers counts nodes, and what it held.
fn graph_stats(scene: &Scene, mode: GraphMode, c: &Counts, cells: usize, used: &Used) -> Stats {
    let placements = (cells as u64).saturating_pow(scene.world().fingers().count() as u32);
    let held = used.nodes + used.arcs + used.search.bytes;
    let valid_nodes: u64 = c.valid.iter().sum();
    Stats {
        valid_nodes,
        usable_nodes: c.usable,
        states: scene
            .states()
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
        graph: Some(mode),
        nodes_evaluated: c.sets,
        nodes_expanded: used.search.expanded,
        memory: Memory {
            nodes: used.nodes,
            arcs: used.arcs,
            graph: used.search.bytes,
            bytes_per_valid_node: held as Real / valid_nodes.max(1) as Real,
            bytes_per_evaluated_node: held as Real / c.sets.max(1) as Real,
            estimate: used.estimate,
        },
        ..empty_stats()
    }
}

/// The eager graph's bytes once its nodes are sampled, and what its arcs
/// and search could add ([`mfg::memory::bytes_per_node`] with each usable
/// node's own transition partners), checked against `planner.max_memory`
/// before any arc is evaluated.
fn eager_estimate(
    scene: &Scene,
    graph: &Graph,
    index: &PoseIndex,
    poses: &[Vec<PoseSample>],
    usable: &[u32],
) -> Result<u64> {
    let f = scene.world().fingers();
    let moves = f.slides() || f.rolls();
    let cells = graph.cell_count() as u64;
    let sampled = graph.heap_bytes() + poses_bytes(poses);
    let arcs = usable
        .iter()
        .map(|&h| {
            let id = graph.id(h);
            let partners = index.partners(id.state, id.point).count();
            mfg::memory::bytes_per_node(f.count(), partners, moves, cells)
        })
        .fold(0u64, u64::saturating_add);
    let estimate = sampled.saturating_add(arcs);
    let limit = scene.planner().max_memory;
    if estimate > limit {
        return Err(SceneError::new(
            "planner.max_memory",
            format!(
                "the {} usable nodes take {} and their graph could take up to {} more, over the budget of {}; coarsen the lattice, raise the budget, or plan lazily",
                usable.len(),
                lattice::bytes(sampled),
                lattice::bytes(arcs),
                lattice::bytes(limit)
            ),
        )
        .into());
    }
    Ok(estimate)
}

/// The outcome of the search as a plan: the report of a found path, or why
/// no path was found.
#[allow(clippy::too_many_arguments)]
fn outcome_plan(
    scene: &Scene,
    graph: &Graph,
    cells: &[FingerPoint],
    poses: &[Vec<lattice::PoseSample>],
    outcome: SearchOutcome,
    goals: usize,
    empty_state: &dyn Fn(usize) -> Option<lattice::Outcomes>,
    solver: &Solver,
    diagnose: bool,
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
            crate::plan::carry_theta(&mut plan.steps, scene.start().theta_deg);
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
                .map(|r| {
                    format!(
                        "at least {r} regrasp{}, then ",
                        if r == 1 { "" } else { "s" }
                    )
                })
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
        SearchOutcome::NoPath { .. } if !diagnose => no_plan(
            scene,
            PlanStatus::NoPath,
            "no path in this attempt's states".into(),
        ),
        SearchOutcome::NoPath { reached } => {
            let reached: Vec<Id> = reached.into_iter().filter(|id| id.hub == 0).collect();
            Plan {
                reached: reached_poses(scene, poses, &reached),
                ..no_plan(scene, PlanStatus::NoPath, {
                    let reason = no_path_reason(scene, &reached, goals, empty_state);
                    match travel_note(scene, cells, poses, &reached, graph) {
                        Some(note) => format!("{reason}; {note}"),
                        None => reason,
                    }
                })
            }
        }
    }
}

/// Runs `f` on this thread while the pool's other workers poll for work
/// instead of parking.
///
/// The lazy search alternates serial bookkeeping with parallel steps of a
/// fraction of a millisecond each (a few thousand per second). Between
/// them rayon parks its idle workers, and waking a parked worker takes tens
/// of microseconds, more on a virtual machine whose idle processor halts:
/// on `step` that kept 2 threads at 1.2x one. Rayon has no setting for how
/// long idle workers spin, so here each other worker runs a task that takes
/// whatever work is queued ([`rayon::yield_now`]) and otherwise yields its
/// processor to any other thread that wants it ([`std::thread::yield_now`]),
/// until `f` returns or unwinds. The tasks are a broadcast
/// ([`rayon::Scope::spawn_broadcast`]): each worker runs its own and no
/// other, so with any number of threads every other worker polls, once
/// (spawned tasks could be stolen and nested, one worker running two). What
/// is evaluated does not change, only when; the cost is that those workers
/// keep otherwise idle processors busy for the whole search.
///
/// Never nest it, nor call it from two threads of one pool at once: a
/// thread running one call's `f` could take the other call's polling task
/// while it waits in a join, and poll until that call ends, which may wait
/// on it. The attempts of a plan run one after another, each `plan` builds
/// its own pool, and the search does not call it again. The thread running
/// `f` may take its own polling task the same way; that task returns at
/// once.
fn with_polling_workers<R>(f: impl FnOnce() -> R) -> R {
    use std::sync::atomic::{AtomicBool, Ordering};
    let workers = rayon::current_num_threads();
    let Some(this) = rayon::current_thread_index().filter(|_| workers >= 2) else {
        return f();
    };
    /// Ends the polling when `f` returns, and when it panics.
    struct Stop<'a>(&'a AtomicBool);
    impl Drop for Stop<'_> {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Release);
        }
    }
    let stop = AtomicBool::new(false);
    rayon::in_place_scope(|scope| {
        scope.spawn_broadcast(|_, worker| {
            // This thread runs `f`: its own task has nothing to do.
            if worker.index() == this {
                return;
            }
            while !stop.load(Ordering::Acquire) {
                if rayon::yield_now() != Some(rayon::Yield::Executed) {
                    // Not a pure spin: where other threads wait for the
                    // processor, they get it.
                    std::thread::yield_now();
                }
            }
        });
        let _stop = Stop(&stop);
        f()
    })
}

/// Where no plan ends at the goal θ as written: the end θ and the cost of
/// the least plan to the goal orientation up to whole turns, and how many
/// whole turns it falls short by.
#[derive(Clone, Copy)]
struct Turned {
    end: Real,
    cost: Real,
    /// Whole turns between `end` and the goal as written.
    extra: i64,
}

/// The search of one attempt over either graph: the A* bound towards the
/// goal's usable finger sets `goal_sets`, the scene's order, the deadline.
/// A path that reaches the goal orientation only up to whole turns is
/// searched again with the turns counted ([`search::turns`]); where that
/// finds none, the last element holds the first path's end θ and cost.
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
) -> Result<(SearchOutcome, SearchCounts, Option<Turned>)> {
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
    let (outcome, counts) = search::search(graph, starts, &options)?;
    let (start, goal) = (scene.start().theta_deg, scene.goal().theta_deg);
    let theta = |id: &Id| poses[id.state as usize][id.point as usize].coords.theta;
    let SearchOutcome::Found {
        path,
        cost,
        lower_bound: first_bound,
        ..
    } = &outcome
    else {
        return Ok((outcome, counts, None));
    };
    let end = search::turns::end_theta(path, &theta, start).expect("a path has a node");
    let last = theta(path.last().expect("a path has a node"));
    let extra = (math::whole_turns(goal, last) - math::whole_turns(end, last)).abs();
    if extra == 0 {
        return Ok((outcome, counts, None));
    }
    let first_bound = *first_bound;
    let first = Turned {
        end,
        cost: cost.sum,
        extra,
    };
    if extra > search::turns::MAX_EXTRA_TURNS {
        let reached = path.clone();
        return Ok((SearchOutcome::NoPath { reached }, counts, Some(first)));
    }
    let (mut lifted, lifted_starts) = Turns::new(graph, &theta, starts, start, goal);
    let (outcome, more) = search::search(&mut lifted, &lifted_starts, &options)?;
    let counts = SearchCounts {
        expanded: counts.expanded + more.expanded,
        batches: counts.batches + more.batches,
        bytes: counts.bytes.max(more.bytes),
    };
    let plain = |ids: Vec<Id>| -> Vec<Id> {
        let mut ids: Vec<Id> = ids.into_iter().map(|id| Id { turns: 0, ..id }).collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    };
    Ok(match outcome {
        SearchOutcome::Found {
            cost,
            lower_bound,
            path,
            arcs,
        } => {
            let path = path.into_iter().map(|id| Id { turns: 0, ..id }).collect();
            let arcs = arcs
                .into_iter()
                .map(|a| mfg::Arc {
                    from: lifted.inner_handle(a.from),
                    to: lifted.inner_handle(a.to),
                    ..a
                })
                .collect();
            let found = SearchOutcome::Found {
                cost,
                lower_bound,
                path,
                arcs,
            };
            (found, counts, None)
        }
        SearchOutcome::NoPath { reached } => (
            SearchOutcome::NoPath {
                reached: plain(reached),
            },
            counts,
            Some(first),
        ),
        SearchOutcome::TimedOut {
            lower_bound,
            reached,
        } => (
            SearchOutcome::TimedOut {
                // The first search's bound holds too: turns only restrict.
                lower_bound: lower_bound.max_with(first_bound),
                reached: plain(reached),
            },
            counts,
            None,
        ),
    })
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

pub(super) fn empty_stats() -> Stats {
    Stats {
        candidates: 0,
        valid_nodes: 0,
        usable_nodes: 0,
        states: Vec::new(),
        arcs: ArcStats::default(),
        transitions: Vec::new(),
        lp_solves: 0,
        graph: None,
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

pub(super) fn no_plan(scene: &Scene, status: PlanStatus, reason: String) -> Plan {
    Plan {
        scene: scene.spec().clone(),
        status,
        reason: Some(reason),
        summary: Summary::default(),
        stats: empty_stats(),
        steps: Vec::new(),
        reached: None,
        contact_states: None,
    }
}
