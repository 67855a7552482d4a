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
use std::collections::{BTreeSet, BinaryHeap};
use std::ops::Bound;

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

#[derive(Clone, Copy, Debug, Default, PartialEq)]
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
    /// Nodes expanded again after a cheaper path to them was found (the
    /// bounded order only).
    pub reopened: u64,
    /// Bytes of the search's own state at its end: an entry per node and
    /// hub, and the queue.
    pub bytes: u64,
}

/// Which nodes the search expands first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Order {
    /// A* on the consistent bound: the least-cost path, exactly.
    Exact,
    /// Focal search: among the frontier nodes whose g + h is within `w` times
    /// the least g + h (regrasps equal, under the lexicographic cost), the one
    /// nearest the goal by the bound is expanded first; a node reached again
    /// more cheaply is expanded again. The path found costs at most `w` times
    /// the least (Pearl and Kim 1982): when a goal node leaves the focal list
    /// its cost is at most w · f_min, and f_min never exceeds the least cost,
    /// since some node of a least-cost path is always on the frontier with
    /// its least g.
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
        Order::Exact => None,
        Order::Bounded { w } => Some(w),
    };
    let mut entries: Vec<Entry> = vec![blank; graph.len()];
    let mut frontier = Frontier::new(w);
    let mut counts = SearchCounts::default();
    for &s in starts {
        let e = &mut entries[s as usize];
        if !e.seen {
            e.seen = true;
            e.bound = bound_of(&graph.id(s));
            frontier.push(e.bound, e.bound.key(), graph.id(s), s);
        }
    }
    let mut batch = Vec::new();
    let mut settled_all = Vec::new();
    let mut upcoming = Vec::new();
    loop {
        if let Some(deadline) = options.deadline
            && std::time::Instant::now() >= deadline
        {
            let lower_bound = frontier.least().unwrap_or_default();
            counts.bytes = search_bytes(&entries, &frontier, &settled_all);
            let mut reached: Vec<Id> = settled_all.iter().map(|&n| graph.id(n)).collect();
            reached.sort_unstable();
            reached.dedup();
            return Ok((
                SearchOutcome::TimedOut {
                    lower_bound,
                    reached,
                },
                counts,
            ));
        }
        batch.clear();
        let live = |n: u32, f: Key| {
            let e = &entries[n as usize];
            !e.settled && (e.cost + e.bound).key() == f
        };
        if !frontier.pop_batch(&mut batch, live) {
            break;
        }
        for &n in &batch {
            entries[n as usize].settled = true;
        }
        let lower_bound = frontier.least().map_or(
            entries[batch[0] as usize].cost + entries[batch[0] as usize].bound,
            |l| {
                let f = entries[batch[0] as usize].cost + entries[batch[0] as usize].bound;
                if l.key() < f.key() { l } else { f }
            },
        );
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
            let lower_bound = if w.is_some() { lower_bound } else { cost };
            let path = path.iter().map(|&n| graph.id(n)).collect();
            counts.bytes = search_bytes(&entries, &frontier, &settled_all);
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
        // In the bounded order a node reached again more cheaply is expanded
        // again, so arcs into settled nodes are kept.
        let reopen = w.is_some();
        if options.lookahead > 1 && batch.iter().any(|&n| !entries[n as usize].prepared) {
            upcoming.clear();
            upcoming.extend(batch.iter().copied());
            frontier.peek_next(options.lookahead, &mut upcoming, |n, f| {
                let e = &entries[n as usize];
                !e.settled && !e.prepared && (e.cost + e.bound).key() == f
            });
            for &n in &upcoming {
                entries[n as usize].prepared = true;
            }
            let entries = &entries;
            graph.prefetch(&upcoming, &|n: u32| {
                !reopen && entries.get(n as usize).is_some_and(|e| e.settled)
            })?;
        }
        let successors = {
            let entries = &entries;
            graph.expand(&batch, &|n: u32| {
                !reopen && entries.get(n as usize).is_some_and(|e| e.settled)
            })?
        };
        entries.resize(graph.len(), blank);
        for (&u, succ) in batch.iter().zip(successors) {
            let base = entries[u as usize].cost;
            for Successor { to, cost, kind } in succ {
                let e = &mut entries[to as usize];
                if e.settled && !reopen {
                    continue;
                }
                let step = PathCost {
                    hub_arcs: u64::from(options.lexicographic && kind == ArcKind::Regrasp),
                    sum: cost,
                };
                let new = base + step;
                if !e.seen || new < e.cost {
                    if e.settled {
                        counts.reopened += 1;
                    }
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
                    frontier.push(bound, (new + bound).key(), graph.id(to), to);
                }
            }
        }
    }
    counts.bytes = search_bytes(&entries, &frontier, &settled_all);
    let mut reached: Vec<Id> = settled_all.iter().map(|&n| graph.id(n)).collect();
    reached.sort_unstable();
    reached.dedup();
    Ok((SearchOutcome::NoPath { reached }, counts))
}

type QueueEntry = Reverse<(Key, Id, u32)>;

/// An entry of the bounded order's open set: (g + h, identity, handle, h).
type OpenEntry = (Key, Id, u32, Key);

/// The frontier: a queue by g + h; in the bounded order also the focal list
/// of the nodes within w of the least, by h.
struct Frontier {
    open: BinaryHeap<QueueEntry>,
    /// The bounded order's w, its open set ordered by g + h (to move nodes
    /// into the focal list as the least grows) and the focal list by
    /// (h, g + h, identity).
    focal: Option<Focal>,
}

struct Focal {
    w: Real,
    open: BTreeSet<OpenEntry>,
    list: BinaryHeap<Reverse<(Key, Key, Id, u32)>>,
    /// The least g + h when nodes last moved into the list.
    threshold: Option<Key>,
}

impl Focal {
    fn within(&self, f: Key, least: Key) -> bool {
        f.0 == least.0 && f.1.0 <= self.w * least.1.0
    }
}

impl Frontier {
    fn new(w: Option<Real>) -> Self {
        Self {
            open: BinaryHeap::new(),
            focal: w.map(|w| Focal {
                w,
                open: BTreeSet::new(),
                list: BinaryHeap::new(),
                threshold: None,
            }),
        }
    }

    fn push(&mut self, h: PathCost, f: Key, id: Id, n: u32) {
        match &mut self.focal {
            None => self.open.push(Reverse((f, id, n))),
            Some(focal) => {
                focal.open.insert((f, id, n, h.key()));
                if let Some(t) = focal.threshold
                    && focal.within(f, t)
                {
                    focal.list.push(Reverse((h.key(), f, id, n)));
                }
            }
        }
    }

    /// The least g + h on the frontier (stale entries included, which only
    /// lowers it: still a lower bound).
    fn least(&self) -> Option<PathCost> {
        let key = match &self.focal {
            None => self.open.peek().map(|Reverse((f, _, _))| *f),
            Some(focal) => focal.open.first().map(|e| e.0),
        }?;
        Some(PathCost {
            hub_arcs: key.0,
            sum: key.1.0,
        })
    }

    /// Takes the next batch into `batch`: in the exact order every live
    /// entry tied at the least g + h, in identity order; in the bounded order
    /// the focal node nearest the goal. `live(n, f)` says whether an entry is
    /// current. False when the frontier is empty.
    fn pop_batch(&mut self, batch: &mut Vec<u32>, live: impl Fn(u32, Key) -> bool) -> bool {
        let Some(focal) = &mut self.focal else {
            while let Some(Reverse((key, _, first))) = self.open.pop() {
                if !live(first, key) {
                    continue;
                }
                // A node is queued again only at a strictly smaller cost, so
                // it appears at most once among the entries of one key.
                batch.push(first);
                while let Some(&Reverse((k, _, n))) = self.open.peek() {
                    if k != key {
                        break;
                    }
                    self.open.pop();
                    if live(n, k) {
                        batch.push(n);
                    }
                }
                return true;
            }
            return false;
        };
        loop {
            while let Some(&(f, _, n, _)) = focal.open.first() {
                if live(n, f) {
                    break;
                }
                focal.open.pop_first();
            }
            let Some(&(least, _, _, _)) = focal.open.first() else {
                return false;
            };
            if focal.threshold.is_none_or(|t| least > t) {
                // The least grew: the nodes now within w of it join the list
                // (those within w of the last threshold are in it already).
                let from = match focal.threshold {
                    Some(t) if t.0 == least.0 => {
                        let top = Id {
                            state: u16::MAX,
                            point: u32::MAX,
                            hub: u8::MAX,
                            cells: u64::MAX,
                        };
                        let edge = (t.0, OrdReal(focal.w * t.1.0));
                        Bound::Excluded((edge, top, u32::MAX, (u64::MAX, OrdReal(Real::INFINITY))))
                    }
                    _ => Bound::Unbounded,
                };
                let joining: Vec<OpenEntry> = focal
                    .open
                    .range((from, Bound::Unbounded))
                    .take_while(|e| focal.within(e.0, least))
                    .copied()
                    .collect();
                for (f, id, n, h) in joining {
                    focal.list.push(Reverse((h, f, id, n)));
                }
                focal.threshold = Some(least);
            }
            while let Some(Reverse((h, f, id, n))) = focal.list.pop() {
                if focal.open.remove(&(f, id, n, h)) && live(n, f) {
                    batch.push(n);
                    return true;
                }
            }
            // Every entry within w is stale: the least itself is live.
            let (f, _, n, _) = focal.open.pop_first().expect("checked above");
            if live(n, f) {
                batch.push(n);
                return true;
            }
        }
    }

    /// Appends to `out` up to `count` more live frontier entries that would
    /// come next, leaving the frontier as it was.
    fn peek_next(&mut self, count: usize, out: &mut Vec<u32>, live: impl Fn(u32, Key) -> bool) {
        match &mut self.focal {
            None => {
                let mut taken = Vec::with_capacity(count);
                while taken.len() < count {
                    let Some(e) = self.open.pop() else { break };
                    let Reverse((f, _, n)) = e;
                    if live(n, f) && !out.contains(&n) {
                        out.push(n);
                    }
                    taken.push(e);
                }
                self.open.extend(taken);
            }
            Some(focal) => {
                let mut taken = Vec::with_capacity(count);
                while taken.len() < count {
                    let Some(e) = focal.list.pop() else { break };
                    let Reverse((_, f, _, n)) = e;
                    if live(n, f) && !out.contains(&n) {
                        out.push(n);
                    }
                    taken.push(e);
                }
                focal.list.extend(taken);
            }
        }
    }

    fn bytes(&self) -> usize {
        use std::mem::size_of;
        // A B-tree holds its entries in nodes of about 2/3 occupancy.
        self.open.capacity() * size_of::<QueueEntry>()
            + self.focal.as_ref().map_or(0, |f| {
                f.open.len() * size_of::<OpenEntry>() * 3 / 2
                    + f.list.capacity() * size_of::<Reverse<(Key, Key, Id, u32)>>()
            })
    }
}

fn search_bytes(entries: &Vec<Entry>, frontier: &Frontier, settled: &Vec<u32>) -> u64 {
    use std::mem::size_of;
    (entries.capacity() * size_of::<Entry>()
        + frontier.bytes()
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
