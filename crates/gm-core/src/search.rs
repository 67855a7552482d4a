//! Start, goal and the least-cost search (section 7.1).
//!
//! Entry points: [`endpoint_nodes`] finds the nodes at a pose; [`search`] joins
//! a virtual start to every start node and every goal node to a virtual goal,
//! and runs Dijkstra's method over the graph.
//!
//! Path costs are [`PathCost`]s: with X_regr given, the paper's weighted sum
//! X_regr · regrasps + Σ c_disp (eq. 11-12) alone; without it, the pair
//! (regrasps, Σ c_disp) compared lexicographically, so that no number of
//! regrasps is ever traded for load.

use petgraph::csr::Csr;
use petgraph::visit::{Bfs, EdgeRef};

use crate::graph::{Arc, ArcKind, same_pose};
use crate::lattice::Sampling;
use crate::math::{Pose, Real};

/// The usable nodes (d > `d_min`) whose pose is `pose`, in any state, with
/// any fingers; poses match within 1e-6 of `scale` (see [`same_pose`]).
pub fn endpoint_nodes(sampling: &Sampling, pose: &Pose, scale: Real, d_min: Real) -> Vec<u32> {
    let nodes = &sampling.nodes;
    (0..nodes.len())
        .filter(|&i| nodes.d[i] > d_min)
        .filter(|&i| {
            let p = &sampling.poses[nodes.state[i] as usize][nodes.pose[i] as usize];
            p.pose.as_ref().is_ok_and(|p| same_pose(p, pose, scale))
        })
        .map(|i| i as u32)
        .collect()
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

/// The outcome of [`search`].
#[derive(Clone, Debug, PartialEq)]
pub enum SearchOutcome {
    /// The least-cost path, virtual start and goal removed.
    Found {
        /// Its cost.
        cost: PathCost,
        /// Graph nodes from a start node to a goal node.
        path: Vec<u32>,
        /// The arc into each node of `path` after the first.
        arcs: Vec<Arc>,
    },
    /// The goal is unreachable; these graph nodes are reachable from the start.
    NoPath {
        /// Reached graph nodes (virtual start excluded), ascending.
        reached: Vec<u32>,
    },
}

/// Dijkstra's method from a virtual start joined to `starts` to a virtual
/// goal joined from `goals`, over `graph_nodes` nodes and `arcs`; with
/// `lexicographic`, regrasps are counted first (see [`PathCost`]).
///
/// petgraph's A* with a zero heuristic is Dijkstra's method and, unlike
/// `petgraph::algo::dijkstra`, returns the path. Ties are broken by the order
/// of the arcs, which is fixed, so the path is deterministic.
pub fn search(
    graph_nodes: usize,
    mut arcs: Vec<Arc>,
    starts: &[u32],
    goals: &[u32],
    lexicographic: bool,
) -> SearchOutcome {
    let start = graph_nodes as u32;
    let goal = start + 1;
    let endpoint = |from, to| Arc {
        from,
        to,
        cost: 0.0,
        kind: ArcKind::Endpoint,
    };
    arcs.extend(starts.iter().map(|&s| endpoint(start, s)));
    arcs.extend(goals.iter().map(|&g| endpoint(g, goal)));
    arcs.sort_unstable_by_key(|a| (a.from, a.to));
    arcs.dedup_by(|a, b| a.from == b.from && a.to == b.to);
    let edges: Vec<(u32, u32, (Real, ArcKind))> = arcs
        .iter()
        .map(|a| (a.from, a.to, (a.cost, a.kind)))
        .collect();
    drop(arcs);
    let graph: Csr<(), (Real, ArcKind), petgraph::Directed, u32> =
        Csr::from_sorted_edges(&edges).expect("arcs are sorted by (from, to)");
    drop(edges);
    if (goal as usize) < graph.node_count()
        && let Some((cost, path)) = petgraph::algo::astar(
            &graph,
            start,
            |n| n == goal,
            |e| {
                let (sum, kind) = *e.weight();
                PathCost {
                    hub_arcs: u64::from(lexicographic && kind == ArcKind::Regrasp),
                    sum,
                }
            },
            |_| PathCost::default(),
        )
    {
        let path = path[1..path.len() - 1].to_vec();
        // Each pair of nodes has one arc (duplicates were removed above).
        let arcs = path
            .windows(2)
            .map(|w| {
                let (cost, kind) = graph
                    .edges(w[0])
                    .find(|e| e.target() == w[1])
                    .map(|e| *e.weight())
                    .expect("the path follows arcs");
                Arc {
                    from: w[0],
                    to: w[1],
                    cost,
                    kind,
                }
            })
            .collect();
        return SearchOutcome::Found { cost, path, arcs };
    }
    let mut reached = Vec::new();
    let mut bfs = Bfs::new(&graph, start);
    while let Some(n) = bfs.next(&graph) {
        if n != start {
            reached.push(n);
        }
    }
    reached.sort_unstable();
    SearchOutcome::NoPath { reached }
}
