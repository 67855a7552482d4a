//! `gm plan`: a plan's outcome, its statistics and its contact-state graph.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::lattice::bytes;
use crate::math::Real;
use crate::plan::{ContactAttempt, Plan, PlanStatus, Stats, Summary};

/// The contact-state paths the text lists before it says how many more.
const SHOWN_PATHS: usize = 12;

/// What `gm plan` reports about a plan.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct PlanReport {
    /// The outcome.
    pub status: PlanStatus,
    /// Why there is no plan; `None` when found.
    pub reason: Option<String>,
    /// Regrasps, finger moves, steps and cost of a found plan.
    pub summary: Option<Summary>,
    /// The plan's statistics.
    pub stats: Stats,
    /// With generated states: the graph's elaboration.
    pub contact_states: Option<ContactStatesSummary>,
    /// The process's peak resident memory (bytes), where the caller measured
    /// it ([`process_peak_bytes`]).
    pub process_peak_bytes: Option<u64>,
    /// Files written along the way (`--out`, `--svg`), printed last.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wrote: Vec<String>,
}

/// How much of a plan's contact-state graph was elaborated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactStatesSummary {
    /// States elaborated in the last attempt.
    pub elaborated: usize,
    /// States generated.
    pub states: usize,
    /// The k of the last attempt.
    pub k: usize,
    /// Its paths, each as its states.
    pub paths: Vec<Vec<String>>,
    /// Every attempt.
    pub attempts: Vec<ContactAttempt>,
}

impl PlanReport {
    /// The report of `plan`, with the process's peak memory if known.
    pub fn of(plan: &Plan, process_peak_bytes: Option<u64>) -> Self {
        PlanReport {
            status: plan.status,
            reason: plan.reason.clone(),
            summary: (plan.status == PlanStatus::Found).then(|| plan.summary.clone()),
            stats: plan.stats.clone(),
            contact_states: plan.contact_states.as_ref().map(|cs| ContactStatesSummary {
                elaborated: cs.states.iter().filter(|s| s.elaborated).count(),
                states: cs.states.len(),
                k: cs.k,
                paths: cs.paths.iter().map(|p| p.states.clone()).collect(),
                attempts: cs.attempts.clone(),
            }),
            process_peak_bytes,
            wrote: Vec::new(),
        }
    }
}

/// The process's peak resident memory in bytes, where the system reports it
/// (`VmHWM` on Linux); `None` elsewhere.
pub fn process_peak_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// `n` bytes in MiB, one decimal.
fn mib(n: u64) -> String {
    format!("{:.1} MiB", n as f64 / (1u64 << 20) as f64)
}

impl fmt::Display for PlanReport {
    /// The text of `gm plan`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let st = &self.stats;
        writeln!(f, "status: {}", self.status.as_str())?;
        if let Some(reason) = &self.reason {
            writeln!(f, "reason: {reason}")?;
        }
        if let Some(s) = &self.summary {
            let moves = if s.finger_slides + s.finger_rolls > 0 {
                format!(
                    ", {} finger slides, {} finger rolls",
                    s.finger_slides, s.finger_rolls
                )
            } else {
                String::new()
            };
            writeln!(
                f,
                "plan: {} regrasps{moves}, {} steps, cost {:.6}",
                s.regrasps,
                s.steps,
                s.cost.unwrap_or(Real::NAN)
            )?;
            if let Some(cert) = &s.certificate {
                writeln!(f, "certificate: {}", cert.summary())?;
            }
        }
        write_graph(f, st)?;
        writeln!(
            f,
            "LP solves: {} ({} solver, {} fallbacks, {} threads)",
            st.lp_solves,
            st.solver.as_str(),
            st.fallbacks,
            st.threads
        )?;
        let optimality = match &st.optimality {
            Some(o) => match o.gap {
                Some(0.0) => "; proved least cost".to_string(),
                Some(gap) => format!(
                    "; cost within {:.3} % of the least (lower bound {:.6})",
                    100.0 * gap,
                    o.lower_bound
                ),
                None => format!("; lower bound on any plan's cost {:.6}", o.lower_bound),
            },
            None => String::new(),
        };
        writeln!(
            f,
            "search: {} ({} graph), {} nodes evaluated, {} expanded{optimality}",
            st.search,
            st.graph.map_or("", |g| g.as_str()),
            st.nodes_evaluated,
            st.nodes_expanded
        )?;
        let secs: Vec<String> = st
            .seconds
            .iter()
            .map(|(k, v)| format!("{k} {v:.3}"))
            .collect();
        writeln!(f, "seconds: {}", secs.join(", "))?;
        let m = &st.memory;
        let estimate = if m.estimate > 0 {
            format!("; estimated at most {}", bytes(m.estimate))
        } else {
            String::new()
        };
        writeln!(
            f,
            "memory: {} in nodes and arcs ({:.0} bytes per valid node, {:.0} per evaluated node{estimate}){}",
            mib(m.nodes + m.arcs + m.graph),
            m.bytes_per_valid_node,
            m.bytes_per_evaluated_node,
            self.process_peak_bytes
                .map_or(String::new(), |b| format!("; process peak {}", mib(b)))
        )?;
        if let Some(cs) = &self.contact_states {
            // The cheapest paths; past a screenful, how many more there were
            // (the plan file lists them all).
            let mut paths: Vec<String> = cs
                .paths
                .iter()
                .take(SHOWN_PATHS)
                .map(|p| p.join(" > "))
                .collect();
            if cs.paths.len() > SHOWN_PATHS {
                paths.push(format!(
                    "{} more in the plan file's contact_states.paths",
                    cs.paths.len() - SHOWN_PATHS
                ));
            }
            let attempts: Vec<String> = cs
                .attempts
                .iter()
                .map(|a| format!("k = {}: {} states, {}", a.k, a.states, a.status.as_str()))
                .collect();
            writeln!(
                f,
                "contact states: {} of {} elaborated (k = {}; paths: {}); attempts: {}",
                cs.elaborated,
                cs.states,
                cs.k,
                if paths.is_empty() {
                    "none".to_string()
                } else {
                    paths.join(" | ")
                },
                attempts.join(", ")
            )?;
            if let Some(hint) = self.skip_hint() {
                writeln!(f, "{hint}")?;
            }
        }
        for path in &self.wrote {
            writeln!(f, "wrote {path}")?;
        }
        Ok(())
    }
}

/// The least seconds of a first attempt without a plan for which `gm plan`
/// points to the bounded search.
const SKIP_HINT_SECONDS: Real = 0.5;

impl PlanReport {
    /// Where the optimal search spent long on a first widening attempt over
    /// the paths' states alone that held no plan: a line saying that the
    /// bounded search does not make it (see `planner::widening`).
    fn skip_hint(&self) -> Option<String> {
        let cs = self.contact_states.as_ref()?;
        let earlier = *self.stats.seconds.get("earlier_attempts")?;
        let (first, second) = (cs.attempts.first()?, cs.attempts.get(1)?);
        // The second attempt kept k: the first lacked a start or goal state.
        let skippable = self.stats.search == "optimal"
            && first.k == second.k
            && first.status != PlanStatus::Found;
        (skippable && earlier >= SKIP_HINT_SECONDS).then(|| {
            format!(
                "note: {earlier:.1} s went to attempts that held no plan, the first over the paths' {} states alone; planner.search = \"bounded\" starts with the start's and goal's states and does not make it (its plan is within planner.suboptimality of the optimal search's)",
                first.states
            )
        })
    }
}

/// The graph's lines of `gm plan`: valid nodes per state and in all, arcs by
/// kind, finger travel and transitions.
fn write_graph(f: &mut fmt::Formatter<'_>, st: &Stats) -> fmt::Result {
    for s in &st.states {
        writeln!(
            f,
            "state {}: {} valid nodes of {} candidates",
            s.name, s.valid_nodes, s.candidates
        )?;
    }
    // A lazy lattice's count saturates at 2^64 - 1.
    let candidates = crate::lattice::count((st.candidates != u64::MAX).then_some(st.candidates));
    writeln!(
        f,
        "nodes: {} valid of {candidates} candidates ({} with d > d_min)",
        st.valid_nodes, st.usable_nodes
    )?;
    let finger_arcs = if st.arcs.finger_slide + st.arcs.finger_roll > 0 {
        format!(
            ", {} finger slide, {} finger roll",
            st.arcs.finger_slide, st.arcs.finger_roll
        )
    } else {
        String::new()
    };
    writeln!(
        f,
        "arcs: {} displace, {} regrasp ({} groups), {} transition{finger_arcs}",
        st.arcs.displace, st.arcs.regrasp, st.arcs.regrasp_groups, st.arcs.transition
    )?;
    if st.arcs.travel_refused + st.arcs.travel_searches > 0 {
        let per_state: Vec<String> = st
            .states
            .iter()
            .filter(|s| s.travel_refused > 0)
            .map(|s| format!("{} {}", s.name, s.travel_refused))
            .collect();
        writeln!(
            f,
            "finger travel: {} regrasps refused ({}), {} lattice points needed the exact search",
            st.arcs.travel_refused,
            if per_state.is_empty() {
                "none".to_string()
            } else {
                per_state.join(", ")
            },
            st.arcs.travel_searches
        )?;
    }
    if !st.transitions.is_empty() {
        let pairs: Vec<String> = st
            .transitions
            .iter()
            .map(|t| format!("{} -> {} {}", t.from, t.to, t.count))
            .collect();
        writeln!(f, "transitions: {}", pairs.join(", "))?;
    }
    Ok(())
}
