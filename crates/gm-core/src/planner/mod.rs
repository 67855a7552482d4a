//! The whole pipeline in one call: [`plan`], and the [`Planner`] facade.
//!
//! - [`pipeline`]: one attempt, in either graph mode: the lattice points'
//!   geometry, the graph ([`crate::mfg`]), the start and goal nodes, the
//!   search ([`crate::search`]) and the report.
//! - [`widening`]: for generated states, the attempts over the k shortest
//!   paths of the contact-state graph, k doubling until a plan is found.
//! - [`budget`]: what a scene may take, from its lattice alone, checked
//!   before anything is allocated.
//! - [`diagnose`]: why there is no plan: the start or goal, how far the
//!   start got, what kept the nodes from being stable.
//! - [`report`]: a found path as the plan's steps.

mod budget;
mod diagnose;
mod pipeline;
mod report;
mod widening;

pub use crate::mfg::GraphMode;
pub use budget::{Budget, budget, budget_for, bytes};
pub use diagnose::untouched_reason;
pub use pipeline::graph_settings;

use crate::error::{Error, Result};
use crate::plan::Plan;
use crate::progress::{Progress, Silent};
use crate::scene::Scene;
use crate::stability::Solver;

/// How to run the planner.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanSettings {
    /// Worker threads; `None` uses rayon's default (one per core).
    pub threads: Option<usize>,
    /// The LP solver.
    pub solver: Solver,
    /// How the graph is evaluated; the plan does not depend on it.
    pub graph: GraphMode,
    /// Search without the A* bound (Dijkstra's method), for comparison: the
    /// same least cost, with more nodes expanded.
    pub uninformed: bool,
}

/// Plans the scene's manipulation from its start to its goal pose.
///
/// Bad input (a lattice over the node budget, a thread pool that cannot start)
/// is an error; every planning outcome, found or not, is a [`Plan`].
pub fn plan(scene: &Scene, settings: &PlanSettings, progress: &dyn Progress) -> Result<Plan> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = settings.threads {
        if n == 0 {
            return Err(Error::argument("threads", "must be at least 1"));
        }
        builder = builder.num_threads(n);
    }
    let pool = builder
        .build()
        .map_err(|e| Error::argument("threads", e.to_string()))?;
    pool.install(|| widening::plan_in_pool(scene, settings, progress, pool.current_num_threads()))
        .map_err(|e| match (e, scene.file()) {
            // A budget met while planning is the scene's: name its file.
            (Error::Scene(e), Some(file)) if e.file.is_none() => Error::Scene(e.in_file(file)),
            (e, _) => e,
        })
}

/// The planner for the common case: a scene and its settings.
///
/// ```no_run
/// # fn main() -> gm_core::Result<()> {
/// let scene = gm_core::Scene::from_toml_file("examples/tumbling.toml")?;
/// let plan = gm_core::Planner::new(&scene).threads(2).plan()?;
/// println!("{:?}: {} regrasps", plan.status, plan.summary.regrasps);
/// # Ok(())
/// # }
/// ```
pub struct Planner<'a> {
    scene: &'a Scene,
    settings: PlanSettings,
    progress: &'a dyn Progress,
}

impl<'a> Planner<'a> {
    /// A planner for `scene` with default settings.
    pub fn new(scene: &'a Scene) -> Self {
        Self {
            scene,
            settings: PlanSettings::default(),
            progress: &Silent,
        }
    }

    /// Uses `n` worker threads.
    pub fn threads(mut self, n: usize) -> Self {
        self.settings.threads = Some(n);
        self
    }

    /// Uses `solver` for the stability LPs.
    pub fn solver(mut self, solver: Solver) -> Self {
        self.settings.solver = solver;
        self
    }

    /// Evaluates the graph in `mode`; the plan does not depend on it.
    pub fn graph(mut self, mode: GraphMode) -> Self {
        self.settings.graph = mode;
        self
    }

    /// Searches without the A* bound (see [`PlanSettings::uninformed`]).
    pub fn uninformed(mut self, yes: bool) -> Self {
        self.settings.uninformed = yes;
        self
    }

    /// Reports progress to `progress`, which may also cancel.
    pub fn progress(mut self, progress: &'a dyn Progress) -> Self {
        self.progress = progress;
        self
    }

    /// Plans.
    pub fn plan(&self) -> Result<Plan> {
        plan(self.scene, &self.settings, self.progress)
    }
}
