//! The result of planning: status, steps and statistics, as `gm plan` writes them.
//!
//! Entry points: [`Plan`], its [`Plan::to_json`] and [`Plan::from_json`].

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::assess::Assessment;
use crate::error::{Error, Result};
use crate::math::Real;
use crate::scene::SceneSpec;
use crate::stability::Solver;

/// The outcome of planning. Only [`PlanStatus::Found`] carries steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// A plan was found.
    Found,
    /// No usable node has the start pose.
    InvalidStart,
    /// No usable node has the goal pose.
    InvalidGoal,
    /// Start and goal nodes exist but the graph does not join them.
    NoPath,
}

impl PlanStatus {
    /// The name used in files and messages.
    pub fn as_str(&self) -> &'static str {
        match self {
            PlanStatus::Found => "found",
            PlanStatus::InvalidStart => "invalid_start",
            PlanStatus::InvalidGoal => "invalid_goal",
            PlanStatus::NoPath => "no_path",
        }
    }
}

/// A plan, or the reason there is none.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Found, invalid start or goal, or no path.
    pub status: PlanStatus,
    /// Why there is no plan; `None` when found.
    pub reason: Option<String>,
    /// Regrasps, steps and cost.
    pub summary: Summary,
    /// What the planner built and how long it took.
    pub stats: Stats,
    /// The steps, starting at the start configuration; empty unless found.
    pub steps: Vec<Step>,
    /// The scene planned, so that a plan file is self-contained (for rendering
    /// and replay).
    pub scene: SceneSpec,
}

/// A plan's headline figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of regrasp steps.
    pub regrasps: usize,
    /// Number of moves after the start (displacements, regrasps, transitions).
    pub steps: usize,
    /// Total cost, always finite: X_regr per regrasp plus Σ c_disp (eq. 11-12)
    /// when the scene gives X_regr; without it, paths compare as the pair
    /// (`regrasps`, Σ c_disp) and this is Σ c_disp alone. `None` without a plan.
    pub cost: Option<Real>,
}

/// Statistics of one planning run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Candidates (lattice points × finger placements) of all states.
    pub candidates: u64,
    /// Valid nodes (geometry valid, d > 0) of all states.
    pub valid_nodes: u64,
    /// Valid nodes with d > d_min, the only ones arcs may touch.
    pub usable_nodes: u64,
    /// Per state.
    pub states: Vec<StateStats>,
    /// Arcs by kind.
    pub arcs: ArcStats,
    /// Stability LPs solved.
    pub lp_solves: u64,
    /// Memory held by the graph's data structures.
    pub memory: Memory,
    /// LPs where the dense solver reported trouble and clarabel answered.
    #[serde(default)]
    pub fallbacks: u64,
    /// Worker threads used.
    pub threads: usize,
    /// The LP solver.
    pub solver: Solver,
    /// Wall-clock seconds per phase (`nodes`, `arcs`, `search`, `report`, `total`).
    pub seconds: BTreeMap<String, Real>,
}

/// Bytes held by the planner's data structures (from their sizes and
/// capacities, so independent of the allocator).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Memory {
    /// The valid nodes: state, lattice point, finger cells, d, finger forces, lookup key.
    pub nodes: u64,
    /// The arc list built before the search.
    pub arcs: u64,
    /// The compressed graph the search runs on (rows, columns, costs).
    pub graph: u64,
    /// (nodes + arcs + graph) / valid nodes.
    pub bytes_per_valid_node: Real,
}

/// Statistics of one state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StateStats {
    /// State name.
    pub name: String,
    /// Candidates.
    pub candidates: u64,
    /// Valid nodes (d > 0).
    pub valid_nodes: u64,
}

/// Arc counts by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ArcStats {
    /// Directed displacement arcs.
    pub displace: u64,
    /// Directed arcs to and from regrasp hubs (two per member of a group).
    pub regrasp: u64,
    /// Directed transition arcs.
    pub transition: u64,
    /// Regrasp groups.
    pub regrasp_groups: u64,
}

/// What a step does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepKind {
    /// The start configuration.
    Start,
    /// The object moves one lattice step with the fingers fixed on it.
    Displace,
    /// One finger moves while the object and the other fingers stay.
    Regrasp,
    /// The contact state changes at an unchanged configuration.
    Transition,
}

/// One step of a plan: the configuration reached and its static forces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// What the step does.
    pub kind: StepKind,
    /// The contact state after the step.
    pub state: String,
    /// The state's coordinates (θ in degrees).
    pub coords: BTreeMap<String, Real>,
    /// The finger a regrasp moves.
    pub finger_moved: Option<usize>,
    /// c_disp of a displacement (eq. 11), X_regr of a regrasp (0 when the scene
    /// gives none), 0 otherwise.
    pub cost: Real,
    /// The configuration's static stability, as `gm stability --json` reports it.
    #[serde(flatten)]
    pub stability: Assessment,
}

impl Plan {
    /// The plan as JSON text, the format of `gm plan --out`.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("plans serialise")
    }

    /// Reads a plan written by [`Plan::to_json`].
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| Error::PlanFile {
            path: "plan".into(),
            reason: e.to_string(),
        })
    }

    /// Reads a plan file.
    pub fn from_json_file(path: &str) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.into(),
            source,
        })?;
        serde_json::from_str(&text).map_err(|e| Error::PlanFile {
            path: path.into(),
            reason: e.to_string(),
        })
    }
}
