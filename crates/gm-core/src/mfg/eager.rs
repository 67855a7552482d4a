//! The eager mode: every node of every state and every node's arcs
//! evaluated before the search, through the graph's own enumeration
//! ([`Graph`]), and frozen into a compressed adjacency list.
//!
//! Nodes are evaluated lattice point by lattice point, then the usable nodes
//! in identity order, then the hubs their lifts lead to, in batches: each
//! batch is prepared in parallel as a lazy expansion is, and its arcs are
//! taken with nothing settled. A displacement test serves both of its arcs
//! here (an expansion needs only one), so each is tested once. Since every
//! set is evaluated, the graph keeps its sets and holds in dense arrays
//! indexed by lattice point and rank ([`Graph`]'s `index_densely`).

use crate::error::{Error, Result, SceneError};
use crate::lattice::{self, SETS_PER_BATCH};
use crate::mfg::{Arc, Expand, Graph, Id, Successor};

/// Nodes and hubs whose arcs are evaluated together.
const NODES_PER_BATCH: usize = 4096;

/// The graph with every node and arc evaluated: handles are the usable nodes
/// in identity order, then the hubs.
pub struct EagerGraph<'g, 'a> {
    graph: &'g mut Graph<'a>,
    offsets: Vec<usize>,
    targets: Vec<Successor>,
}

impl<'g, 'a> EagerGraph<'g, 'a> {
    /// Evaluates every finger set at every lattice point of `graph`.
    /// Returns the usable nodes (d > d_min) as handles, in identity order.
    pub fn sample(graph: &mut Graph<'a>) -> Result<Vec<u32>> {
        graph.index_densely()?;
        let points = graph.points();
        let per_point = lattice::binomial(graph.cell_count(), graph.fingers()).max(1);
        let chunk = (SETS_PER_BATCH / per_point).max(1) as usize;
        let d_min = graph.settings().d_min;
        graph
            .progress()
            .start("nodes", per_point.saturating_mul(points.len() as u64));
        let mut usable = Vec::new();
        for part in points.chunks(chunk) {
            usable.extend(
                graph
                    .nodes_at(part)?
                    .into_iter()
                    .filter(|&(_, d)| d > d_min)
                    .map(|(id, _)| id),
            );
        }
        graph.progress().finish();
        graph.set_complete();
        Ok(usable.into_iter().map(|id| graph.handle(id)).collect())
    }

    /// Evaluates the arcs of every node [`Self::sample`] found usable and of
    /// every hub they lead to; checks the bytes held against
    /// `planner.max_memory` after each batch.
    pub fn build(graph: &'g mut Graph<'a>, nodes: usize) -> Result<Self> {
        graph.test_both_ways();
        let never = |_: u32| false;
        let mut offsets = vec![0];
        let mut targets: Vec<Successor> = Vec::new();
        graph.progress().start("arcs", nodes as u64);
        let mut done = 0;
        while done < graph.len() {
            let end = graph.len().min(done + NODES_PER_BATCH);
            let ids: Vec<Id> = (done..end).map(|h| graph.id(h as u32)).collect();
            let lists = graph.prepare(&ids, &never)?;
            for (id, list) in ids.iter().zip(lists) {
                targets.extend(graph.arcs_of(id, list, &never));
                offsets.push(targets.len());
            }
            let held = graph.heap_bytes()
                + (offsets.capacity() * std::mem::size_of::<usize>()
                    + targets.capacity() * std::mem::size_of::<Successor>())
                    as u64;
            let limit = graph.settings().max_memory;
            if held > limit {
                return Err(Error::from(SceneError::new(
                    "planner.max_memory",
                    format!(
                        "the eager graph holds {} after the arcs of {end} nodes and hubs, over the budget of {}; coarsen the lattice, raise the budget, or plan lazily",
                        lattice::bytes(held),
                        lattice::bytes(limit)
                    ),
                )));
            }
            graph
                .progress()
                .advance(ids.len().min(nodes.saturating_sub(done)) as u64);
            done = end;
        }
        graph.progress().finish();
        Ok(Self {
            graph,
            offsets,
            targets,
        })
    }

    /// Every arc, by tail in handle order.
    pub fn arcs(&self) -> impl Iterator<Item = Arc> + '_ {
        self.offsets
            .windows(2)
            .enumerate()
            .flat_map(move |(from, w)| {
                self.targets[w[0]..w[1]].iter().map(move |s| Arc {
                    from: from as u32,
                    to: s.to,
                    cost: s.cost,
                    kind: s.kind,
                })
            })
    }

    /// Bytes of the adjacency list.
    pub fn heap_bytes(&self) -> u64 {
        (self.offsets.capacity() * std::mem::size_of::<usize>()
            + self.targets.capacity() * std::mem::size_of::<Successor>()) as u64
    }
}

impl Expand for EagerGraph<'_, '_> {
    fn len(&self) -> usize {
        self.graph.len()
    }

    fn id(&self, n: u32) -> Id {
        self.graph.id(n)
    }

    fn is_goal(&self, n: u32) -> bool {
        self.graph.is_goal(n)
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
