//! The least-cost search (section 7.1).
//!
//! Entry point: [`search`] runs A* on a consistent bound ([`bound`]), or
//! Dijkstra's method without one, from the start nodes to the first goal
//! node over either graph mode ([`crate::mfg::Expand`]): the eager one
//! ([`crate::mfg::EagerGraph`], every node and arc evaluated first) or the
//! lazy one ([`crate::mfg::Graph`], evaluated as the search reaches it).
//! Both give the same plan.
//!
//! Path costs are [`PathCost`]s ([`objective`]): with X_regr given, the
//! paper's weighted sum X_regr · regrasps + Σ c_disp (eq. 11-12) alone;
//! without it, the pair (regrasps, Σ c_disp) compared lexicographically, so
//! that no number of regrasps is ever traded for load.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

pub mod bound;
pub mod objective;
pub mod turns;

use crate::error::Result;
use crate::math::Real;
use crate::mfg::{Arc, ArcKind, Expand, Id, Successor};

pub use bound::GoalBound;
use objective::OrdReal;
pub use objective::{Order, PathCost};

/// The outcome of [`search`].
#[derive(Clone, Debug, PartialEq)]
pub enum SearchOutcome {
    /// The least-cost path (within the bound of [`Order::Bounded`]).
    Found {
        /// Its cost.
        cost: PathCost,
        /// A proven lower bound on the least cost: `cost` itself in the
        /// exact order.
        lower_bound: PathCost,
        /// The identities of its nodes (hubs included), from a start node to
        /// a goal node.
        path: Vec<Id>,
        /// The arc into each node of `path` after the first (their ends are
        /// the graph's handles).
        arcs: Vec<Arc>,
    },
    /// The goal is unreachable; these nodes are reachable from the start.
    NoPath {
        /// Identities of the reached nodes and hubs, ascending.
        reached: Vec<Id>,
    },
    /// The time limit passed first.
    TimedOut {
        /// A proven lower bound on the least cost of any plan: the least
        /// g + h of the frontier.
        lower_bound: PathCost,
        /// Identities of the nodes and hubs settled so far, ascending.
        reached: Vec<Id>,
    },
}

/// What the search did.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SearchCounts {
    /// Nodes and hubs settled and expanded.
    pub expanded: u64,
    /// Batches of equal-cost nodes expanded together.
    pub batches: u64,
    /// Bytes of the search's own state at its end: an entry per node and
    /// hub, and the queue.
    pub bytes: u64,
}

/// How [`search`] runs.
pub struct SearchOptions<'a> {
    /// Regrasps counted first (see [`PathCost`]).
    pub lexicographic: bool,
    /// A consistent lower bound on the cost to the goal (see
    /// [`crate::bound`]); `None` is Dijkstra's method.
    pub bound: Option<&'a dyn Fn(&Id) -> PathCost>,
    /// Which nodes come first.
    pub order: Order,
    /// How many frontier nodes to prepare together (see
    /// [`Expand::prefetch`]): a fixed number, so that what is evaluated does
    /// not depend on the number of threads.
    pub lookahead: usize,
    /// Stop with [`SearchOutcome::TimedOut`] after this instant.
    pub deadline: Option<std::time::Instant>,
}

impl Default for SearchOptions<'_> {
    fn default() -> Self {
        Self {
            lexicographic: false,
            bound: None,
            order: Order::Exact,
            lookahead: LOOKAHEAD,
            deadline: None,
        }
    }
}

/// Frontier nodes prepared together: enough work for a few cores per
/// parallel step, few enough that little is wasted where the search ends.
pub const LOOKAHEAD: usize = 64;

#[derive(Clone, Copy)]
struct Entry {
    cost: PathCost,
    bound: PathCost,
    pred: u32,
    arc_cost: Real,
    kind: ArcKind,
    seen: bool,
    settled: bool,
    prepared: bool,
}

const NONE: u32 = u32::MAX;

type Key = (u64, OrdReal);

/// The least-cost search over `graph` from the nodes `starts` (each at cost
/// 0) to the first goal node settled (see [`SearchOptions`]).
///
/// Both graph modes run this search, so they find the same path. In the
/// exact order every frontier node whose g + h ties with the least is
/// settled at once, as one batch in the order of their [`Id`]s, and expanded
/// together; the arcs are relaxed in that order, and a node's predecessor
/// changes only for a strictly smaller cost. Ties are therefore broken by
/// the nodes' identity, never by how a mode numbers them, and a path's cost
/// is summed along the path in path order. Without a goal, every node
/// reachable from the start is settled, and those are reported.
pub fn search(
    graph: &mut dyn Expand,
    starts: &[u32],
    options: &SearchOptions,
) -> Result<(SearchOutcome, SearchCounts)> {
    let blank = Entry {
        cost: PathCost::default(),
        bound: PathCost::default(),
        pred: NONE,
        arc_cost: 0.0,
        kind: ArcKind::Endpoint,
        seen: false,
        settled: false,
        prepared: false,
    };
    let bound_of = |id: &Id| options.bound.map_or(PathCost::default(), |b| b(id));
    let w = match options.order {
        Order::Exact => 1.0,
        Order::Bounded { w } => w,
    };
    // f' = g + w ⊙ h, the queue's order.
    let priority = |g: PathCost, h: PathCost| PathCost {
        hub_arcs: g.hub_arcs + h.hub_arcs,
        sum: if w == 1.0 {
            g.sum + h.sum
        } else {
            g.sum + w * h.sum
        },
    };
    let mut entries: Vec<Entry> = vec![blank; graph.len()];
    let mut heap: Queue = BinaryHeap::new();
    let mut counts = SearchCounts::default();
    for &s in starts {
        let e = &mut entries[s as usize];
        if !e.seen {
            e.seen = true;
            e.bound = bound_of(&graph.id(s));
            heap.push(Reverse((priority(e.cost, e.bound).key(), graph.id(s), s)));
        }
    }
    let mut batch = Vec::new();
    let mut settled_all = Vec::new();
    let mut upcoming = Vec::new();
    loop {
        if let Some(deadline) = options.deadline
            && std::time::Instant::now() >= deadline
        {
            let lower_bound = frontier_bound(&entries, &heap, w);
            counts.bytes = search_bytes(&entries, &heap, &settled_all);
            let mut reached: Vec<Id> = settled_all.iter().map(|&n| graph.id(n)).collect();
            reached.sort_unstable();
            return Ok((
                SearchOutcome::TimedOut {
                    lower_bound: lower_bound.unwrap_or_default(),
                    reached,
                },
                counts,
            ));
        }
        // Every frontier node tied at the least f' is settled at once. A node
        // is queued again only at a strictly smaller cost, so it appears at
        // most once among the entries of one key.
        batch.clear();
        let live = |entries: &[Entry], n: u32, f: Key| {
            let e = &entries[n as usize];
            !e.settled && priority(e.cost, e.bound).key() == f
        };
        while let Some(Reverse((key, _, first))) = heap.pop() {
            if !live(&entries, first, key) {
                continue;
            }
            batch.push(first);
            while let Some(&Reverse((k, _, n))) = heap.peek() {
                if k != key {
                    break;
                }
                heap.pop();
                if live(&entries, n, k) {
                    batch.push(n);
                }
            }
            break;
        }
        if batch.is_empty() {
            break;
        }
        for &n in &batch {
            entries[n as usize].settled = true;
        }
        settled_all.extend_from_slice(&batch);
        counts.expanded += batch.len() as u64;
        counts.batches += 1;
        if let Some(&goal) = batch.iter().find(|&&n| graph.is_goal(n)) {
            let mut path = vec![goal];
            while entries[*path.last().expect("not empty") as usize].pred != NONE {
                path.push(entries[*path.last().expect("not empty") as usize].pred);
            }
            path.reverse();
            let arcs = path
                .windows(2)
                .map(|w| {
                    let e = &entries[w[1] as usize];
                    Arc {
                        from: w[0],
                        to: w[1],
                        cost: e.arc_cost,
                        kind: e.kind,
                    }
                })
                .collect();
            let cost = entries[goal as usize].cost;
            let lower_bound = if w == 1.0 {
                cost
            } else {
                let own = PathCost {
                    hub_arcs: cost.hub_arcs,
                    sum: cost.sum / w,
                };
                match frontier_bound(&entries, &heap, w) {
                    Some(f) if f > own => f.min_with(cost),
                    _ => own,
                }
            };
            let path = path.iter().map(|&n| graph.id(n)).collect();
            counts.bytes = search_bytes(&entries, &heap, &settled_all);
            return Ok((
                SearchOutcome::Found {
                    cost,
                    lower_bound,
                    path,
                    arcs,
                },
                counts,
            ));
        }
        if options.lookahead > 1 && batch.iter().any(|&n| !entries[n as usize].prepared) {
            // The frontier nodes next in line, prepared with the batch.
            upcoming.clear();
            upcoming.extend(batch.iter().copied());
            let mut taken = Vec::with_capacity(options.lookahead);
            while taken.len() < options.lookahead {
                let Some(e) = heap.pop() else { break };
                let Reverse((f, _, n)) = e;
                let entry = &entries[n as usize];
                if live(&entries, n, f) && !entry.prepared && !upcoming.contains(&n) {
                    upcoming.push(n);
                }
                taken.push(e);
            }
            heap.extend(taken);
            for &n in &upcoming {
                entries[n as usize].prepared = true;
            }
            let entries = &entries;
            graph.prefetch(&upcoming, &|n: u32| {
                entries.get(n as usize).is_some_and(|e| e.settled)
            })?;
        }
        let successors = {
            let entries = &entries;
            graph.expand(&batch, &|n: u32| {
                entries.get(n as usize).is_some_and(|e| e.settled)
            })?
        };
        entries.resize(graph.len(), blank);
        for (&u, succ) in batch.iter().zip(successors) {
            let base = entries[u as usize].cost;
            for Successor { to, cost, kind } in succ {
                let e = &mut entries[to as usize];
                if e.settled {
                    continue;
                }
                let step = PathCost {
                    hub_arcs: u64::from(options.lexicographic && kind == ArcKind::Regrasp),
                    sum: cost,
                };
                let new = base + step;
                if !e.seen || new < e.cost {
                    let bound = if e.seen {
                        e.bound
                    } else {
                        bound_of(&graph.id(to))
                    };
                    *e = Entry {
                        cost: new,
                        bound,
                        pred: u,
                        arc_cost: cost,
                        kind,
                        seen: true,
                        settled: false,
                        prepared: false,
                    };
                    heap.push(Reverse((priority(new, bound).key(), graph.id(to), to)));
                }
            }
        }
    }
    counts.bytes = search_bytes(&entries, &heap, &settled_all);
    let mut reached: Vec<Id> = settled_all.iter().map(|&n| graph.id(n)).collect();
    reached.sort_unstable();
    Ok((SearchOutcome::NoPath { reached }, counts))
}

/// The least g ⊘ w + h over the live frontier: a lower bound on the least
/// cost (see [`Order`]).
fn frontier_bound(entries: &[Entry], heap: &Queue, w: Real) -> Option<PathCost> {
    heap.iter()
        .filter_map(|Reverse((_, _, n))| {
            let e = &entries[*n as usize];
            (!e.settled).then_some(PathCost {
                hub_arcs: e.cost.hub_arcs + e.bound.hub_arcs,
                sum: e.cost.sum / w + e.bound.sum,
            })
        })
        .min_by(|a, b| a.key().cmp(&b.key()))
}

type Queue = BinaryHeap<Reverse<(Key, Id, u32)>>;

fn search_bytes(entries: &Vec<Entry>, heap: &Queue, settled: &Vec<u32>) -> u64 {
    use std::mem::size_of;
    (entries.capacity() * size_of::<Entry>()
        + heap.capacity() * size_of::<Reverse<(Key, Id, u32)>>()
        + settled.capacity() * size_of::<u32>()) as u64
}
