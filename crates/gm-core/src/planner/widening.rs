//! For generated states: the attempts over the k shortest paths of the
//! contact-state graph (the paper's step 1), k doubling, and at last every
//! state, until a plan is found; an attempt whose states were all tried
//! already is skipped.
//!
//! **The bounded search starts one attempt later.** The optimal search's
//! first attempt takes the paths' states alone (S₁); where S₁ lacks a state
//! of the start or the goal, its second adds every such state to the same
//! paths (S₂ ⊇ S₁: whether tied paths come along is decided alike in both,
//! on the states with the start's and goal's), and from there the attempts
//! go on in one sequence. The bounded search's first attempt is S₂ (S₁
//! itself where S₁ holds every start and goal state), and it runs the same
//! sequence from there. Its plan is within w of the optimal search's: where
//! the optimal search finds its plan in S₁, the bounded search's first
//! attempt holds that plan's states too, so its least cost is no greater
//! (a state's lattice and the transitions between two states do not depend
//! on the other states taken), and the bounded plan costs at most w times
//! it; where it finds its plan later, both searches find it in the same
//! states. A first attempt that holds no plan must exhaust what its start
//! reaches to prove it; where S₁ holds none (the start is stable only in a
//! state off the paths, say) the bounded search spends nothing on that
//! proof. The price: S₂ is larger than S₁, so where S₁ holds a plan the
//! bounded search may take longer, or meet the memory budget or the time
//! limit where the optimal search would not.

use std::time::Instant;

use super::PlanSettings;
use super::budget::{budget, budget_for, is_budget};
use super::diagnose::untouched_reason;
use super::pipeline::{no_plan, plan_states};
use crate::error::{Error, Result};
use crate::plan::{ContactAttempt, ContactStates, Plan, PlanStatus};
use crate::progress::Progress;
use crate::scene::{Scene, SearchMode};
use crate::states::MAX_CONTACT_PATHS;

/// Plans `scene` on the current thread pool: over its own states, or by
/// widening where they are generated.
pub(super) fn plan_in_pool(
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
        return plan_states(scene, settings, progress, threads, deadline, true);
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
    // Seconds spent in the attempts before the current one.
    let mut earlier = 0.0;
    // After a first attempt on the paths alone (the optimal search only; see
    // the module docs), every state that holds the start or the goal takes
    // part: the paths may pass through only some of them, and the start may
    // be stable only in another.
    let mut ends = matches!(scene.planner().search, SearchMode::Bounded { .. });
    loop {
        // Tied paths come along only where the lattice, the start's and the
        // goal's states included, stays in budget: in every attempt, the
        // first on the paths alone too, so that the optimal search's first
        // two attempts and the bounded search's first decide it alike.
        let mut ties = true;
        let (mut keep, mut paths, exhausted) = loop {
            let (mut keep, paths, exhausted) = graph.elaborated_with(k, ties);
            let mut with_ends = keep.clone();
            with_ends.extend(graph.start.iter().chain(&graph.goal));
            with_ends.sort_unstable();
            with_ends.dedup();
            // The eager bound, in both modes, so that both elaborate the
            // same states.
            if ties && budget(&scene.with_states(&with_ends)).is_err() {
                ties = false;
                continue;
            }
            if ends {
                keep = with_ends;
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
        let this = Instant::now();
        let mut plan = if keep.is_empty() {
            no_plan(
                scene,
                PlanStatus::NoPath,
                "no path of the contact-state graph joins a state of the start pose to one of the goal pose".into(),
            )
        } else {
            // A wider attempt follows one that finds no path, unless this
            // one takes every state: only the last is diagnosed.
            match budget_for(&sub, settings.graph) {
                // A wider attempt over a budget is refused before it runs,
                // with a plan that says which and why; the first attempt's
                // refusal is the scene's.
                Err(Error::Scene(e)) if !attempts.is_empty() && is_budget(&e.field) => no_plan(
                    scene,
                    PlanStatus::OverBudget,
                    format!("refused before it ran: {}: {}", e.field, e.reason),
                ),
                _ => plan_states(
                    &sub,
                    settings,
                    progress,
                    threads,
                    deadline,
                    keep.len() == all,
                )?,
            }
        };
        attempts.push(ContactAttempt {
            k,
            states: keep.len(),
            status: plan.status,
        });
        // A search stopped by the time limit or the memory budget ends the
        // widening: a wider attempt would need more of either.
        let stopped = matches!(plan.status, PlanStatus::TimedOut | PlanStatus::OverBudget);
        let done = plan.status == PlanStatus::Found || stopped || keep.len() == all;
        if done {
            if plan.status == PlanStatus::OverBudget {
                plan.reason = Some(format!(
                    "in the attempt k = {k} over {} of {all} states: {}",
                    keep.len(),
                    plan.reason.unwrap_or_default()
                ));
            } else if !(plan.status == PlanStatus::Found || stopped) {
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
            let several = attempts.len() > 1;
            plan.contact_states = Some(ContactStates::new(scene, &keep, &paths, k, attempts));
            plan.stats
                .seconds
                .insert("total".to_string(), total.elapsed().as_secs_f64());
            if several {
                plan.stats
                    .seconds
                    .insert("earlier_attempts".to_string(), earlier);
            }
            return Ok(plan);
        }
        earlier += this.elapsed().as_secs_f64();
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
