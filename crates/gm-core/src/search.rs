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
    /// A total order for the search's queue: path costs are finite and not
    /// negative, where it agrees with the derived order.
    fn key(&self) -> (u64, OrdReal) {
        (self.hub_arcs, OrdReal(self.sum))
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct OrdReal(Real);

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
    /// The least-cost path.
    Found {
        /// Its cost.
        cost: PathCost,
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

#[derive(Clone, Copy)]
struct Entry {
    cost: PathCost,
    pred: u32,
    arc_cost: Real,
    kind: ArcKind,
    seen: bool,
    settled: bool,
}

const NONE: u32 = u32::MAX;

/// Dijkstra's method over `graph` from the nodes `starts` (each at cost 0)
/// to the first goal node settled; with `lexicographic`, regrasps are
/// counted first (see [`PathCost`]).
///
/// Both graph modes run this search, so they find the same path. Every
/// frontier node whose cost ties with the least is settled at once, as one
/// batch in the order of their [`Id`]s, and expanded together; the arcs are
/// relaxed in that order, and a node's predecessor changes only for a
/// strictly smaller cost. Ties are therefore broken by the nodes' identity,
/// never by how a mode numbers them, and a path's cost is summed along the
/// path in path order. Without a goal, every node reachable from the start
/// is settled, and those are reported.
pub fn search(
    graph: &mut dyn Expand,
    starts: &[u32],
    lexicographic: bool,
) -> Result<(SearchOutcome, SearchCounts)> {
    let blank = Entry {
        cost: PathCost::default(),
        pred: NONE,
        arc_cost: 0.0,
        kind: ArcKind::Endpoint,
        seen: false,
        settled: false,
    };
    let mut entries: Vec<Entry> = vec![blank; graph.len()];
    let mut heap: Queue = BinaryHeap::new();
    let mut counts = SearchCounts::default();
    for &s in starts {
        let e = &mut entries[s as usize];
        if !e.seen {
            e.seen = true;
            heap.push(Reverse((e.cost.key(), graph.id(s), s)));
        }
    }
    let mut batch = Vec::new();
    let mut settled_all = Vec::new();
    while let Some(Reverse((key, _, first))) = heap.pop() {
        if entries[first as usize].settled {
            continue;
        }
        batch.clear();
        batch.push(first);
        entries[first as usize].settled = true;
        while let Some(Reverse((k, _, n))) = heap.peek().copied() {
            if k != key {
                break;
            }
            heap.pop();
            if !entries[n as usize].settled {
                entries[n as usize].settled = true;
                batch.push(n);
            }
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
            let path = path.iter().map(|&n| graph.id(n)).collect();
            counts.bytes = search_bytes(&entries, &heap, &settled_all);
            return Ok((SearchOutcome::Found { cost, path, arcs }, counts));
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
                    hub_arcs: u64::from(lexicographic && kind == ArcKind::Regrasp),
                    sum: cost,
                };
                let new = base + step;
                if !e.seen || new < e.cost {
                    *e = Entry {
                        cost: new,
                        pred: u,
                        arc_cost: cost,
                        kind,
                        seen: true,
                        settled: false,
                    };
                    heap.push(Reverse((new.key(), graph.id(to), to)));
                }
            }
        }
    }
    counts.bytes = search_bytes(&entries, &heap, &settled_all);
    let mut reached: Vec<Id> = settled_all.iter().map(|&n| graph.id(n)).collect();
    reached.sort_unstable();
    Ok((SearchOutcome::NoPath { reached }, counts))
}

type Queue = BinaryHeap<Reverse<((u64, OrdReal), Id, u32)>>;

fn search_bytes(entries: &Vec<Entry>, heap: &Queue, settled: &Vec<u32>) -> u64 {
    use std::mem::size_of;
    (entries.capacity() * size_of::<Entry>()
        + heap.capacity() * size_of::<Reverse<((u64, OrdReal), Id, u32)>>()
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
                hub: h.finger + 1,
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
