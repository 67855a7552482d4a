//! What planning a scene may take, from its lattice alone: sizes and bytes
//! checked against `planner.max_candidates` and `planner.max_memory` before
//! anything is allocated.

use super::GraphMode;
use crate::error::{Error, Result, SceneError};
use crate::lattice::{self, LatticeSize};
use crate::mfg;
use crate::scene::Scene;

/// What planning a scene may take, from its lattice alone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// The lattice's sizes.
    pub size: LatticeSize,
    /// An upper bound on the bytes held while sampling the nodes.
    pub sampling_bytes: u64,
    /// An upper bound on the bytes the graph and the search add per valid node.
    pub graph_bytes_per_node: u64,
}

impl Budget {
    /// An upper bound on the peak bytes of planning in the eager mode if
    /// every finger set were a usable node; `None` when it overflows.
    pub fn worst_case_bytes(&self) -> Option<u64> {
        self.size
            .max_sets?
            .checked_mul(self.graph_bytes_per_node)?
            .checked_add(self.sampling_bytes)
    }
}

/// Sizes the scene's lattice arithmetically and checks it against the node
/// budget (`planner.max_candidates`) and the memory budget
/// (`planner.max_memory`) before anything is allocated. The graph's share is
/// checked again by [`plan`] once the valid nodes are known.
pub fn budget(scene: &Scene) -> Result<Budget> {
    budget_for(scene, GraphMode::Eager)
}

/// [`budget`] for planning in `mode`. The eager graph evaluates every
/// candidate, so the lattice's candidates and the bytes of sampling them are
/// checked. The lazy graph samples only the lattice points' geometry up
/// front, so only those bytes are checked here; the finger sets it
/// evaluates and the bytes it holds are counted against both budgets as it
/// goes, from the start's and goal's (counted exactly once their lattice
/// points are known, before any is evaluated) to the search's: past either,
/// the attempt stops with an `over_budget` plan that gives the figure.
pub fn budget_for(scene: &Scene, mode: GraphMode) -> Result<Budget> {
    let world = scene.world();
    let planner = scene.planner();
    let size = LatticeSize::of(world, scene.states());
    let over = |field: &str, reason: String| -> Error {
        let e = SceneError::new(field, reason);
        match scene.file() {
            Some(f) => e.in_file(f),
            None => e,
        }
        .into()
    };
    // Every candidate in the eager mode. The lazy mode counts the finger
    // sets it evaluates (its lattice may count more than 2^64 candidates).
    match (mode, size.candidates) {
        (GraphMode::Eager, Some(c)) if c <= planner.max_candidates => {}
        (GraphMode::Eager, c) => {
            return Err(over(
                "planner.max_candidates",
                format!(
                    "the lattice has {} candidates, more than the budget of {}; coarsen the lattice or raise the budget",
                    lattice::count(c),
                    planner.max_candidates
                ),
            ));
        }
        (GraphMode::Lazy, _) => {}
    }
    // Node arrays index lattice points as u32 and finger cells as u16.
    if size.largest_state > u64::from(u32::MAX) {
        return Err(over(
            "state",
            format!(
                "a state has {} lattice points, more than the {} the planner can index",
                size.largest_state,
                u32::MAX
            ),
        ));
    }
    let (needed, what) = match mode {
        GraphMode::Eager => (size.sampling_bytes(), "sampling the"),
        GraphMode::Lazy => (size.lazy_bytes(), "the lattice points' geometry of the"),
    };
    let Some(sampling_bytes) = needed.filter(|&b| b <= planner.max_memory) else {
        return Err(over(
            "planner.max_memory",
            format!(
                "{what} {} candidates could take up to {}, over the budget of {}; coarsen the lattice or raise the budget",
                lattice::count(size.candidates),
                lattice::bytes_or_more(needed),
                bytes(planner.max_memory)
            ),
        ));
    };
    Ok(Budget {
        size,
        sampling_bytes,
        graph_bytes_per_node: mfg::memory::bytes_per_node(
            world.fingers().count(),
            mfg::pose_index::transition_partners(world, scene.states()),
            world.fingers().slides() || world.fingers().rolls(),
            size.cells,
        ),
    })
}

pub use crate::lattice::bytes;

/// Whether an error's `field` names one of the two budgets. Past one, a
/// search that measures it ends its attempt with an `over_budget` plan, and
/// so does a widening attempt that it refuses before it runs.
pub(super) fn is_budget(field: &str) -> bool {
    matches!(field, "planner.max_memory" | "planner.max_candidates")
}

/// Bytes held by every lattice point's sample.
pub(super) fn poses_bytes(poses: &[Vec<lattice::PoseSample>]) -> u64 {
    use std::mem::size_of;
    poses
        .iter()
        .flatten()
        .map(|p| {
            (size_of::<lattice::PoseSample>()
                + p.fingers.capacity() * size_of::<Option<crate::contact::PlacedFinger>>()
                + p.contacts.capacity() * size_of::<crate::stability::Contact>()) as u64
        })
        .sum()
}
