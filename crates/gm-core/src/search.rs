//! Start, goal and the least-cost search (section 7.1).
//!
//! Entry points: [`endpoint_nodes`] finds the eager graph's nodes at the
//! start or goal pose; [`search`] runs Dijkstra's method from the start nodes
//! to the first goal node over either graph: the eager one ([`EagerGraph`],
//! every node and arc evaluated first) or the lazy one
//! ([`crate::lazy::LazyGraph`], evaluated as the search reaches it). Both
//! give the same plan.
//!
//! Path costs are [`PathCost`]s: with X_regr given, the paper's weighted sum
//! X_regr · regrasps + Σ c_disp (eq. 11-12) alone; without it, the pair
//! (regrasps, Σ c_disp) compared lexicographically, so that no number of
//! regrasps is ever traded for load.

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;

use crate::error::Result;
use crate::graph::{Arc, ArcKind, Hub};
use crate::lattice::Sampling;
use crate::lazy::{Expand, Id, Successor};
use crate::math::Real;

/// The usable nodes (d > `d_min`) at the lattice points `points` (as
/// [`crate::graph::PoseIndex::at`] gives them for a pose), with any fingers, ascending.
pub fn endpoint_nodes(sampling: &Sampling, points: &[(u16, u32)], d_min: Real) -> Vec<u32> {
    let nodes = &sampling.nodes;
    let mut out: Vec<u32> = points
        .iter()
        .flat_map(|&(s, p)| {
            let range = nodes.state_start[s as usize]..nodes.state_start[s as usize + 1];
            range.filter(move |&i| nodes.pose[i] == p && nodes.d[i] > d_min)
        })
        .map(|i| i as u32)
        .collect();
    out.sort_unstable();
    out
}

/// The cost of a path: the regrasp-hub arcs it takes (two per regrasp),
/// counted only when paths compare lexicographically, then the sum of its arc
/// costs. Ordered lexicographically (the derived order of its fields).
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
pub struct PathCost {
    /// Regrasp-hub arcs, or 0 under the weighted sum.
    pub hub_arcs: u64,
    /// Σ arc costs: Σ c_disp, plus X_regr / 2 per hub arc under the weighted sum.
    pub sum: Real,
}

impl std::ops::Add for PathCost {
    type Output = PathCost;

    fn add(self, other: PathCost) -> PathCost {
        PathCost {
            hub_arcs: self.hub_arcs + other.hub_arcs,
            sum: self.sum + other.sum,
        }
    }
}

impl PathCost {
    /// The lesser of the two.
    fn min_with(self, other: PathCost) -> PathCost {
        if other.key() < self.key() {
            other
        } else {
            self
        }
    }

    /// A total order for the search's queue: path costs are finite and not
    /// negative, where it agrees with the derived order.
    pub(crate) fn key(&self) -> (u64, OrdReal) {
        (self.hub_arcs, OrdReal(self.sum))
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct OrdReal(Real);

impl Eq for OrdReal {}

impl PartialOrd for OrdReal {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for OrdReal {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0)
    }
}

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

/// Which nodes the search expands first.
///
/// **Why the bounded order keeps its factor.** Write w ⊙ (r, s) = (r, w s)
/// for the lexicographic pair (regrasp-hub arcs first) and w ⊙ c = w c for a
/// weighted cost: it distributes over sums, keeps order, and a ≤ w ⊙ a for
/// a ≥ 0. The bounded order expands by f' = g + w ⊙ h, h consistent, and
/// never expands a node twice (weighted A* without re-expansions; Likhachev,
/// Gordon and Thrun 2003). Claim: every expanded node u has
/// g(u) ≤ w ⊙ g*(u). By induction over expansions: on a least-cost path to u
/// let s be the first node not expanded yet (the start, or a node whose
/// expanded predecessor p relaxed it): g(s) ≤ g(p) + c(p, s) ≤ w ⊙ g*(p) +
/// w ⊙ c(p, s) = w ⊙ g*(s), and s is on the frontier. As u is taken first,
/// g(u) + w ⊙ h(u) ≤ g(s) + w ⊙ h(s) ≤ w ⊙ (g*(s) + h(s)) ≤ w ⊙ (g*(u) +
/// h(u)) by consistency along the path, so g(u) ≤ w ⊙ g*(u). For the goal:
/// the plan has the least number of regrasps under the lexicographic cost,
/// and at most w times the least Σ c_disp (or weighted cost). The same s
/// gives the lower bound reported with the plan: C* ≥ g*(s) + h(s) ≥
/// g(s) ⊘ w + h(s), the least of which over the frontier is taken (and at
/// least cost ⊘ w).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Order {
    /// A* on the consistent bound: the least-cost path, exactly.
    Exact,
    /// Weighted A* without re-expansions: a path within `w` of the least.
    Bounded {
        /// The suboptimality factor w ≥ 1.
        w: Real,
    },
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

/// The eager graph as the search expands it: every node and arc evaluated
/// before the search, held as a compressed adjacency list. Handles are graph
/// node indices (nodes `0..V`, hubs from `V` on).
pub struct EagerGraph<'a> {
    sampling: &'a Sampling,
    hubs: &'a [Hub],
    cell_count: usize,
    offsets: Vec<usize>,
    targets: Vec<Successor>,
    goal: Vec<bool>,
}

impl<'a> EagerGraph<'a> {
    /// The graph of `arcs` over the nodes of `sampling` and `hubs`, with
    /// `goals` its goal nodes.
    pub fn new(
        sampling: &'a Sampling,
        hubs: &'a [Hub],
        cell_count: usize,
        mut arcs: Vec<Arc>,
        goals: &[u32],
    ) -> Self {
        let v = sampling.nodes.len() + hubs.len();
        arcs.sort_unstable_by_key(|a| (a.from, a.to));
        arcs.dedup_by(|a, b| a.from == b.from && a.to == b.to);
        let mut offsets = vec![0usize; v + 1];
        for a in &arcs {
            offsets[a.from as usize + 1] += 1;
        }
        for k in 0..v {
            offsets[k + 1] += offsets[k];
        }
        let targets = arcs
            .iter()
            .map(|a| Successor {
                to: a.to,
                cost: a.cost,
                kind: a.kind,
            })
            .collect();
        let mut goal = vec![false; v];
        for &g in goals {
            goal[g as usize] = true;
        }
        Self {
            sampling,
            hubs,
            cell_count,
            offsets,
            targets,
            goal,
        }
    }

    /// Bytes of the adjacency list.
    pub fn heap_bytes(&self) -> u64 {
        (self.offsets.capacity() * std::mem::size_of::<usize>()
            + self.targets.capacity() * std::mem::size_of::<Successor>()) as u64
    }
}

impl Expand for EagerGraph<'_> {
    fn len(&self) -> usize {
        self.goal.len()
    }

    fn id(&self, n: u32) -> Id {
        let nodes = &self.sampling.nodes;
        let n = n as usize;
        if n < nodes.len() {
            Id::node(
                nodes.state[n],
                nodes.pose[n],
                nodes.cells_of(n),
                self.cell_count,
            )
        } else {
            let h = &self.hubs[n - nodes.len()];
            Id {
                state: h.state,
                point: h.pose,
                hub: 1,
                cells: h.others,
                part: h.part,
            }
        }
    }

    fn is_goal(&self, n: u32) -> bool {
        self.goal[n as usize]
    }

    fn expand(
        &mut self,
        batch: &[u32],
        settled: &dyn Fn(u32) -> bool,
    ) -> Result<Vec<Vec<Successor>>> {
        Ok(batch
            .iter()
            .map(|&u| {
                self.targets[self.offsets[u as usize]..self.offsets[u as usize + 1]]
                    .iter()
                    .filter(|s| !settled(s.to))
                    .copied()
                    .collect()
            })
            .collect())
    }
}
