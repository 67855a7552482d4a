//! The manipulation-feasibility graph (sections 5.3 and 6): nodes are finger
//! sets at the lattice points of each state; displacement arcs join lattice
//! neighbours with the fingers fixed on the object, finger motions move one
//! finger to an adjacent cell, regrasps go through hubs, and transitions join
//! states at a shared pose.
//!
//! One graph, evaluated two ways. [`Graph`] enumerates a node's arcs in one
//! place ([`graph`]: `neighbours`), tests them with the functions of
//! [`checker`], and keeps what it evaluated. The lazy mode hands it to the
//! search as it is ([`Expand`]): a node is evaluated when the search first
//! needs it, its arcs when it is expanded. The eager mode ([`eager`])
//! evaluates every node and every node's arcs through the same enumeration
//! before the search, and freezes them into an adjacency list. The two modes
//! differ only in the order of evaluation, so they give the same plan.
//!
//! Costs follow section 7.1: an arc whose end has d ≤ d_min is left out
//! (infinite cost); a displacement arc costs c_disp = Σ_j |f_j| |Δp_j| (eq. 11)
//! and a regrasp X_regr (eq. 12).
//!
//! **Displacement cost.** c_disp integrates |f_j| |dp_j| along the arc by the
//! trapezoidal rule over its sample points: f_j is finger j's force by the force
//! rule (see [`crate::stability`]) at each sample point under the arc's own
//! motion (sliding contacts included), and Δp_j the world distance finger j's
//! contact point moves between consecutive samples.
//!
//! **Regrasps through hubs.** Every node of a regrasp group (same state, pose and
//! other fingers; finger j anywhere) may reach every other one at cost X_regr.
//! Instead of a clique, each member has an arc to the group's hub and back, each
//! costing X_regr / 2: memory grows linearly with the nodes, and a regrasp path
//! costs exactly X_regr. A group's hub is split by the parts of the free space
//! its lifted finger can travel in ([`crate::contact::travel`]).
//!
//! - [`id`]: a node's identity (state, lattice point, finger set), by which
//!   the search orders ties in either mode, and the fingers' labels along a
//!   found path.
//! - [`pose_index`]: lattice points of different states with one pose.
//! - `sets`: what was evaluated per finger set, in a map (lazy) or in
//!   dense arrays by the sets' ranks (eager).
//! - [`checker`]: the tests of displacement, finger-motion and regrasp arcs.
//! - [`graph`]: the enumeration of a node's arcs and their evaluation.
//! - [`eager`]: every node and arc evaluated up front.
//! - [`memory`]: what the eager graph may hold, for the budget.

pub mod checker;
pub mod eager;
pub mod graph;
pub mod id;
pub mod memory;
pub mod pose_index;
mod sets;

use serde::{Deserialize, Serialize};

use crate::contact::Axis;
use crate::contact::finger::FingerMotion;
use crate::error::{Error, Result};
use crate::math::Real;

pub use eager::EagerGraph;
pub use graph::{Counts, Graph};
pub use id::{Id, cells_code, label_path};
pub use pose_index::{POSE_TOLERANCE, PoseIndex, same_pose};

/// What an arc does, kept with it so that a path is reported without testing
/// its arcs again.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArcKind {
    /// The object moves one lattice step along `axis` with the fingers fixed
    /// on it: towards the next lattice value when `forward`, else the previous.
    Displace {
        /// The coordinate that changes.
        axis: Axis,
        /// Whether the coordinate's lattice index grows.
        forward: bool,
        /// Whether an environment contact slides on the way.
        sliding: bool,
    },
    /// Into or out of a regrasp hub (X_regr / 2 each way).
    Regrasp,
    /// A change of contact state at an unchanged configuration.
    Transition,
    /// One finger slides over the object to an adjacent cell of its edge
    /// while the object and the other fingers stay.
    FingerSlide,
    /// One finger rolls without slipping to an adjacent cell (over a vertex
    /// where the cells lie on two edges) while the object and the other
    /// fingers stay.
    FingerRoll,
    /// From the search's virtual start, or into its virtual goal.
    Endpoint,
}

impl From<FingerMotion> for ArcKind {
    fn from(motion: FingerMotion) -> Self {
        match motion {
            FingerMotion::Roll => ArcKind::FingerRoll,
            FingerMotion::Slide => ArcKind::FingerSlide,
        }
    }
}

/// How the manipulation-feasibility graph is evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GraphMode {
    /// Every node and arc of every state before the search.
    Eager,
    /// Each node when the search first needs it, its arcs when it is expanded
    /// (the default: faster on every shipped example).
    #[default]
    Lazy,
}

impl GraphMode {
    /// The mode's name, as `--graph` and `graph=` take it.
    pub fn as_str(&self) -> &'static str {
        match self {
            GraphMode::Eager => "eager",
            GraphMode::Lazy => "lazy",
        }
    }

    /// The mode named `name`, or an argument error naming `field`.
    pub fn parse(name: &str, field: &str) -> Result<Self> {
        match name {
            "eager" => Ok(GraphMode::Eager),
            "lazy" => Ok(GraphMode::Lazy),
            other => Err(Error::argument(
                field,
                format!(
                    "'{}' is not a graph mode: use \"lazy\" or \"eager\"",
                    other.escape_debug()
                ),
            )),
        }
    }
}

/// Serde for a plan's optional graph mode: the mode's name, or an empty
/// string where no graph was evaluated.
pub mod mode_name {
    use serde::{Deserialize, Deserializer, Serializer};

    use super::GraphMode;

    /// Writes the mode's name, or `""`.
    pub fn serialize<S: Serializer>(mode: &Option<GraphMode>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(mode.map_or("", |m| m.as_str()))
    }

    /// Reads a mode's name, or `""` as none.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<GraphMode>, D::Error> {
        let name = String::deserialize(d)?;
        match name.as_str() {
            "" => Ok(None),
            other => GraphMode::parse(other, "stats.graph")
                .map(Some)
                .map_err(serde::de::Error::custom),
        }
    }
}

/// What the graph's evaluation needs of the planner's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraphSettings {
    /// Nodes and arc points need d above this.
    pub d_min: Real,
    /// X_regr, or `None` when regrasps are counted first.
    pub regrasp_cost: Option<Real>,
    /// Interior points checked on each displacement and finger-motion arc.
    pub arc_samples: usize,
    /// The bytes the graph may hold.
    pub max_memory: u64,
    /// The finger sets the graph may evaluate (`planner.max_candidates`).
    pub max_sets: u64,
}

/// Arc counts by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct ArcStats {
    /// Directed displacement arcs.
    pub displace: u64,
    /// Directed arcs to and from regrasp hubs (two per member of a group).
    pub regrasp: u64,
    /// Directed transition arcs.
    pub transition: u64,
    /// Regrasp groups.
    pub regrasp_groups: u64,
    /// Directed arcs on which a finger slides over the object.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub finger_slide: u64,
    /// Directed arcs on which a finger rolls along the object.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub finger_roll: u64,
    /// Regrasps refused for finger travel, all states together (per state in
    /// [`StateStats::travel_refused`]).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub travel_refused: u64,
    /// Regrasp groups whose free space needed the exact path search.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub travel_searches: u64,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// A directed arc between two handles of a graph, as a found path takes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arc {
    /// Tail node.
    pub from: u32,
    /// Head node.
    pub to: u32,
    /// Its cost (eq. 11-12).
    pub cost: Real,
    /// What it does.
    pub kind: ArcKind,
}

/// One arc out of a node, as the search relaxes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Successor {
    /// The head's handle.
    pub to: u32,
    /// Its cost (eq. 11-12).
    pub cost: Real,
    /// What it does.
    pub kind: ArcKind,
}

/// A graph as the search explores it: nodes are dense handles `0..len()`,
/// handed out as the graph discovers them.
pub trait Expand {
    /// Handles so far.
    fn len(&self) -> usize;
    /// Whether there are none yet.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The identity of node `n`.
    fn id(&self, n: u32) -> Id;
    /// Whether `n` is a goal node.
    fn is_goal(&self, n: u32) -> bool;
    /// Evaluates ahead what expanding `upcoming` will need, where the graph
    /// evaluates lazily: a hint that changes when work is done, never what
    /// [`Expand::expand`] returns.
    fn prefetch(&mut self, upcoming: &[u32], settled: &dyn Fn(u32) -> bool) -> Result<()> {
        let _ = (upcoming, settled);
        Ok(())
    }
    /// The arcs out of each node of `batch` into nodes not `settled`, one
    /// list per node of the batch.
    fn expand(
        &mut self,
        batch: &[u32],
        settled: &dyn Fn(u32) -> bool,
    ) -> Result<Vec<Vec<Successor>>>;
}
