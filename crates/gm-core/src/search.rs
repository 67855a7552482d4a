//! Start, goal and the least-cost search (section 7.1).
//!
//! Entry points: [`endpoint_nodes`] finds the nodes at a pose; [`search`] joins
//! a virtual start to every start node and every goal node to a virtual goal,
//! and runs Dijkstra's method over the graph.

use petgraph::csr::Csr;
use petgraph::visit::Bfs;

use crate::graph::{Arc, pose_key};
use crate::lattice::Sampling;
use crate::math::{Pose, Real};
use crate::scene::Scene;

/// The usable nodes (d > d_min) whose pose is `pose`, in any state, with any fingers.
pub fn endpoint_nodes(scene: &Scene, sampling: &Sampling, pose: &Pose) -> Vec<u32> {
    let nodes = &sampling.nodes;
    let key = pose_key(pose, scene.length_scale());
    (0..nodes.len())
        .filter(|&i| nodes.d[i] > scene.planner.d_min)
        .filter(|&i| {
            let p = &sampling.poses[nodes.state[i] as usize][nodes.pose[i] as usize];
            p.pose
                .as_ref()
                .is_ok_and(|p| pose_key(p, scene.length_scale()) == key)
        })
        .map(|i| i as u32)
        .collect()
}

/// The outcome of [`search`].
#[derive(Clone, Debug, PartialEq)]
pub enum SearchOutcome {
    /// The least-cost path, virtual start and goal removed.
    Found {
        /// Its cost.
        cost: Real,
        /// Graph nodes from a start node to a goal node.
        path: Vec<u32>,
    },
    /// The goal is unreachable; these graph nodes are reachable from the start.
    NoPath {
        /// Reached graph nodes (virtual start excluded), ascending.
        reached: Vec<u32>,
    },
}

/// Dijkstra's method from a virtual start joined to `starts` to a virtual
/// goal joined from `goals`, over `graph_nodes` nodes and `arcs`.
///
/// petgraph's A* with a zero heuristic is Dijkstra's method and, unlike
/// `petgraph::algo::dijkstra`, returns the path. Ties are broken by the order
/// of the arcs, which is fixed, so the path is deterministic.
pub fn search(
    graph_nodes: usize,
    mut arcs: Vec<Arc>,
    starts: &[u32],
    goals: &[u32],
) -> SearchOutcome {
    let start = graph_nodes as u32;
    let goal = start + 1;
    arcs.extend(starts.iter().map(|&s| (start, s, 0.0)));
    arcs.extend(goals.iter().map(|&g| (g, goal, 0.0)));
    arcs.sort_unstable_by_key(|a| (a.0, a.1));
    arcs.dedup_by(|a, b| a.0 == b.0 && a.1 == b.1);
    let graph: Csr<(), Real, petgraph::Directed, u32> =
        Csr::from_sorted_edges(&arcs).expect("arcs are sorted by (from, to)");
    drop(arcs);
    if (goal as usize) < graph.node_count()
        && let Some((cost, path)) =
            petgraph::algo::astar(&graph, start, |n| n == goal, |e| *e.weight(), |_| 0.0)
    {
        return SearchOutcome::Found {
            cost,
            path: path[1..path.len() - 1].to_vec(),
        };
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
