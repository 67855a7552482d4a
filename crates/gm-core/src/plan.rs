//! The result of planning: status, steps and statistics, as `gm plan` writes them.
//!
//! Entry points: [`Plan`], its [`Plan::to_json`] and [`Plan::from_json`].

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::assess::{Assessment, ContactReport};
use crate::contact::Axis;
use crate::error::{Error, Result};
use crate::input::{self, MAX_INPUT_BYTES, ReadFailure};
use crate::math::Real;
use crate::scene::{Scene, SceneSpec};
use crate::stability::robust::{Bound, Corner};
use crate::stability::{Solver, StabilityStatus};
use crate::states::StatePath;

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
    /// `planner.time_limit` passed before the search ended.
    TimedOut,
    /// The search reached `planner.max_memory` before it ended (the
    /// reason names the attempt and the figure).
    OverBudget,
}

impl PlanStatus {
    /// The name used in files and messages.
    pub fn as_str(&self) -> &'static str {
        match self {
            PlanStatus::Found => "found",
            PlanStatus::InvalidStart => "invalid_start",
            PlanStatus::InvalidGoal => "invalid_goal",
            PlanStatus::NoPath => "no_path",
            PlanStatus::TimedOut => "timed_out",
            PlanStatus::OverBudget => "over_budget",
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
    /// For [`PlanStatus::NoPath`]: the poses the start reached, for drawing
    /// the failure; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reached: Option<Reached>,
    /// The contact-state graph and what of it was elaborated, when the
    /// scene's states were generated; absent for hand-written states.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_states: Option<ContactStates>,
    /// The scene planned, so that a plan file is self-contained (for rendering
    /// and replay).
    pub scene: SceneSpec,
}

/// The contact-state graph (the paper's step 1) as reported.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactStates {
    /// Every generated state.
    pub states: Vec<ContactStateReport>,
    /// Edges between states that share configurations, with rough costs.
    pub edges: Vec<ContactEdgeReport>,
    /// States holding the start pose.
    pub start: Vec<String>,
    /// States holding the goal pose.
    pub goal: Vec<String>,
    /// The k of the last elaboration.
    pub k: usize,
    /// The k shortest paths of the last elaboration, cheapest first.
    pub paths: Vec<ContactPathReport>,
    /// How many states were elaborated, per attempt (k doubling until a plan
    /// is found or every state is elaborated).
    pub attempts: Vec<ContactAttempt>,
}

impl ContactStates {
    /// The report of a scene's contact-state graph: every state, with those
    /// in `elaborated` (ascending indices into [`Scene::states`]) marked, the
    /// edges, the start's and goal's states, and the `k` shortest `paths`.
    ///
    /// # Panics
    ///
    /// When the scene's states were written by hand (it has no graph).
    pub fn new(
        scene: &Scene,
        elaborated: &[usize],
        paths: &[StatePath],
        k: usize,
        attempts: Vec<ContactAttempt>,
    ) -> Self {
        let graph = scene.contact_graph().expect("generated states");
        let states = scene.states();
        let name = |s: usize| states[s].name().to_string();
        ContactStates {
            states: states
                .iter()
                .enumerate()
                .map(|(s, st)| ContactStateReport {
                    name: st.name().to_string(),
                    contacts: (0..st.contacts().len())
                        .map(|c| st.contact_label(scene.world(), c))
                        .collect(),
                    dof: graph.info[s].dof,
                    coordinates: [Axis::Theta, Axis::Slide]
                        .into_iter()
                        .filter_map(|a| {
                            st.coordinate(a)
                                .span()
                                .map(|(lo, hi)| (a.name().to_string(), [lo, hi]))
                        })
                        .collect(),
                    lattice_points: st.lattice_size(),
                    elaborated: elaborated.binary_search(&s).is_ok(),
                })
                .collect(),
            edges: graph
                .edges
                .iter()
                .map(|e| ContactEdgeReport {
                    a: name(e.a),
                    b: name(e.b),
                    cost: e.cost,
                    shared: e.shared,
                })
                .collect(),
            start: graph.start.iter().map(|&s| name(s)).collect(),
            goal: graph.goal.iter().map(|&s| name(s)).collect(),
            k,
            paths: paths
                .iter()
                .map(|p| ContactPathReport {
                    states: p.states.iter().map(|&s| name(s)).collect(),
                    cost: p.cost,
                })
                .collect(),
            attempts,
        }
    }

    /// The contact-state graph of a scene before planning, as `gm states`
    /// reports it: the states on the `planner.contact_paths` shortest paths
    /// marked as the planner's first attempt elaborates them, and no
    /// attempts. `None` when the states were written by hand.
    pub fn of(scene: &Scene) -> Option<Self> {
        let graph = scene.contact_graph()?;
        let k = scene.planner().generation.contact_paths;
        let (elaborated, paths, _) = graph.elaborated(k);
        Some(Self::new(scene, &elaborated, &paths, k, Vec::new()))
    }

    /// The index of the state named `name` in [`ContactStates::states`].
    pub fn state(&self, name: &str) -> Option<usize> {
        self.states.iter().position(|s| s.name == name)
    }
}

/// One generated state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactStateReport {
    /// Its name.
    pub name: String,
    /// Its contacts in words.
    pub contacts: Vec<String>,
    /// Degrees of freedom.
    pub dof: usize,
    /// `[least, greatest]` of each coordinate (`theta`, `slide`); a fixed
    /// coordinate has both equal.
    pub coordinates: BTreeMap<String, [Real; 2]>,
    /// Object lattice points.
    pub lattice_points: usize,
    /// Whether the last attempt elaborated it.
    pub elaborated: bool,
}

/// An edge of the contact-state graph.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactEdgeReport {
    /// One state.
    pub a: String,
    /// The other.
    pub b: String,
    /// Rough cost.
    pub cost: Real,
    /// Lattice points shared.
    pub shared: usize,
}

/// A path of the contact-state graph.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactPathReport {
    /// States in order.
    pub states: Vec<String>,
    /// Rough cost.
    pub cost: Real,
}

/// One elaboration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactAttempt {
    /// k.
    pub k: usize,
    /// States elaborated.
    pub states: usize,
    /// The outcome.
    pub status: PlanStatus,
}

/// Where the start got when no path joins it to the goal.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reached {
    /// Each state the start reached, in scene order.
    pub states: Vec<ReachedState>,
    /// The reached pose nearest the goal (position plus object size × angle).
    pub furthest: ReachedPose,
}

/// The poses the start reached in one state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReachedState {
    /// State name.
    pub name: String,
    /// Nodes reached (finger placements counted).
    pub nodes: u64,
    /// Distinct object poses reached, `[x, y, theta]`.
    pub pose_count: u64,
    /// Up to [`REACHED_SAMPLES`] of them, spread evenly in lattice order
    /// and including both ends.
    pub poses: Vec<[Real; 3]>,
}

/// How many reached poses a plan keeps per state.
pub const REACHED_SAMPLES: usize = 12;

/// One pose of one state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReachedPose {
    /// State name.
    pub state: String,
    /// `[x, y, theta]`.
    pub pose: [Real; 3],
}

/// A plan's headline figures.
#[non_exhaustive]
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Number of regrasp steps.
    pub regrasps: usize,
    /// Number of steps on which a finger slides over the object.
    #[serde(default)]
    pub finger_slides: usize,
    /// Number of steps on which a finger rolls along the object.
    #[serde(default)]
    pub finger_rolls: usize,
    /// Number of moves after the start (displacements, regrasps, transitions).
    pub steps: usize,
    /// Total cost, always finite: X_regr per regrasp plus Σ c_disp (eq. 11-12)
    /// when the scene gives X_regr; without it, paths compare as the pair
    /// (`regrasps`, Σ c_disp) and this is Σ c_disp alone. `None` without a plan.
    pub cost: Option<Real>,
    /// Where the scene gives intervals or a centre-of-mass region: whether
    /// the plan holds over that box, its worst d and where, and the largest
    /// interval of μ_env around the nominal over which it holds
    /// ([`crate::certify`]); the steps' own parts are each step's `robust`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate: Option<Certificate>,
}

/// Statistics of one planning run.
#[non_exhaustive]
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
    /// Directed transition arcs per pair of states that have any.
    #[serde(default)]
    pub transitions: Vec<TransitionStats>,
    /// Stability LPs solved.
    pub lp_solves: u64,
    /// How the graph was evaluated: `eager` (every node and arc before the
    /// search) or `lazy` (as the search reaches them); none where no graph
    /// was evaluated (an empty name in the file).
    #[serde(default, with = "crate::mfg::mode_name")]
    pub graph: Option<GraphMode>,
    /// Candidates evaluated (geometry, then an LP where it holds), each
    /// finger set once for all its labellings: every finger set when eager.
    #[serde(default)]
    pub nodes_evaluated: u64,
    /// Nodes and regrasp hubs the search settled and expanded.
    #[serde(default)]
    pub nodes_expanded: u64,
    /// The search's order: `optimal` or `bounded`.
    #[serde(default)]
    pub search: String,
    /// How close the plan's cost is proved to the least (a found or timed
    /// out plan).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimality: Option<Optimality>,
    /// Memory held by the graph's data structures.
    pub memory: Memory,
    /// LPs where the dense solver reported trouble and clarabel answered.
    #[serde(default)]
    pub fallbacks: u64,
    /// Worker threads used.
    pub threads: usize,
    /// The LP solver.
    pub solver: Solver,
    /// Wall-clock seconds per phase: eager `nodes`, `arcs`, `search`,
    /// `report`, `total`; lazy `poses`, `search` (the nodes and arcs it
    /// evaluates included), `report`, `total`.
    pub seconds: BTreeMap<String, Real>,
}

/// What the search proved about the least cost.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Optimality {
    /// A lower bound on the least cost (in `summary.cost`'s terms: with
    /// `planner.regrasp_cost`, X_regr per regrasp plus Σ c_disp; without it,
    /// Σ c_disp of plans with `regrasps` regrasps).
    pub lower_bound: Real,
    /// Without `planner.regrasp_cost`: a lower bound on the regrasps of any
    /// plan (a found plan's own count where the bound holds with it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regrasps: Option<u64>,
    /// (cost − lower_bound) / cost, 0 where the plan is proved the least;
    /// `null` without a plan.
    pub gap: Option<Real>,
}

/// Bytes held by the planner's data structures when planning ends (from
/// their sizes and capacities, so independent of the allocator). Their
/// whole is `nodes + arcs + graph`; the figures per node divide that whole
/// by the counts of [`Stats`], so each times its count gives the whole.
#[non_exhaustive]
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Memory {
    /// Every lattice point's sample and the finger sets: with the eager
    /// graph the valid nodes (state, lattice point, finger cells, d, finger
    /// forces, lookup key); with the lazy one every set evaluated, with its
    /// arc tests, holds, travel spaces and identities.
    pub nodes: u64,
    /// The regrasp hubs built before the search (eager; 0 when lazy).
    pub arcs: u64,
    /// The search: with the eager graph the compressed graph it runs on
    /// (rows, columns, costs) and its state; with the lazy one its state
    /// (entries, queue, settled nodes).
    pub graph: u64,
    /// (nodes + arcs + graph) / `valid_nodes` (every labelling counted).
    pub bytes_per_valid_node: Real,
    /// (nodes + arcs + graph) / evaluated finger sets (`nodes_evaluated`).
    #[serde(default)]
    pub bytes_per_evaluated_node: Real,
    /// The bound checked against `planner.max_memory` once the valid nodes
    /// were known: what sampling holds plus the most the graph and the search
    /// could add.
    #[serde(default)]
    pub estimate: u64,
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
    /// Regrasps refused because the finger cannot travel between its cells
    /// (see "Finger travel" in the README): for each regrasp hub built
    /// (eager) or expanded (lazy), the usable members of its group outside
    /// its part of the free space.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub travel_refused: u64,
}

/// Directed transition arcs from one state to another.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionStats {
    /// The state the transitions leave.
    pub from: String,
    /// The state they enter.
    pub to: String,
    /// How many.
    pub count: u64,
}

pub use crate::mfg::ArcStats;
use crate::mfg::GraphMode;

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
    /// One finger slides over the object to an adjacent cell while the
    /// object and the other fingers stay.
    FingerSlide,
    /// One finger rolls without slipping to an adjacent cell, or over a
    /// vertex, while the object and the other fingers stay.
    FingerRoll,
}

impl StepKind {
    /// The name used in files, messages and Python (as serde writes it).
    pub fn as_str(&self) -> &'static str {
        match self {
            StepKind::Start => "start",
            StepKind::Displace => "displace",
            StepKind::Regrasp => "regrasp",
            StepKind::Transition => "transition",
            StepKind::FingerSlide => "finger_slide",
            StepKind::FingerRoll => "finger_roll",
        }
    }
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
    /// For a displacement: the margin and forces at the step's configuration
    /// while the object moves as the step moves it (environment contacts
    /// slide where the motion makes them slide). `None` for the start,
    /// regrasps and transitions.
    #[serde(default)]
    pub motion: Option<Motion>,
    /// The worst margin over the scene's box of friction, weight and centre
    /// of mass ([`crate::certify`]); only where the scene gives one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<Robust>,
}

/// The worst margin of one step over the box: what a plan step reports as
/// `robust`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Robust {
    /// The least d over the box and over every configuration the step is
    /// checked at; `None` where balance is impossible somewhere in the box.
    pub d_worst: Option<Real>,
    /// The parameter values where it lies.
    pub at: Corner,
    /// `exact`, `lower` (a proved lower bound) or `refused` (not certified).
    pub bound: Bound,
    /// Whether d > d_min holds over the whole box (and was not refused).
    pub holds: bool,
}

/// The stability of a configuration under the motion that reaches it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    /// The object's velocity `[dx, dy, dtheta]` per lattice step of the
    /// displacement (dtheta in degrees), at the step's configuration.
    pub velocity: [Real; 3],
    /// Stable unless the arc's check failed, which a plan never holds.
    pub status: StabilityStatus,
    /// The margin d under the motion (> d_min on every plan step).
    pub d: Option<Real>,
    /// Every contact with its mode under the motion and its force by the force
    /// rule; environment contacts first, then fingers, as in the static report.
    pub contacts: Vec<ContactReport>,
}

impl Plan {
    /// The plan as JSON text, the format of `gm plan --out`.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("plans serialise")
    }

    /// Reads a plan written by [`Plan::to_json`], and checks it (see
    /// [`Plan::check`]).
    pub fn from_json(text: &str) -> Result<Self> {
        Self::parse(text, "plan")
    }

    /// Reads a plan file (a regular file of at most [`MAX_INPUT_BYTES`]) and
    /// checks it.
    pub fn from_json_file(path: impl AsRef<Path>) -> Result<Self> {
        let file = path.as_ref();
        let path = file.display().to_string();
        let path = path.as_str();
        let text = input::read_text(file, MAX_INPUT_BYTES).map_err(|e| match e {
            ReadFailure::Io(source) => Error::Io {
                path: path.into(),
                source,
            },
            ReadFailure::Refused(reason) => Error::PlanFile {
                path: path.into(),
                reason,
            },
        })?;
        Self::parse(&text, path)
    }

    fn parse(text: &str, path: &str) -> Result<Self> {
        let fail = |reason: String| Error::PlanFile {
            path: path.into(),
            reason,
        };
        input::check_text_len(text, MAX_INPUT_BYTES).map_err(|r| fail(format!("the text {r}")))?;
        // A byte-order mark, as scene files may have one.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let plan: Plan = serde_json::from_str(text).map_err(|e| {
            let first = text.trim_start().chars().next();
            if first.is_some_and(|c| c != '{') {
                fail(format!(
                    "not a plan file: a plan is the JSON object `gm plan --out` writes, and this text starts with `{}`{}",
                    first.map_or(String::new(), |c| c.escape_debug().to_string()),
                    if text.contains("[object]") || text.contains("version =") {
                        " (it looks like a TOML scene: plan it with `gm plan SCENE --out PLAN`)"
                    } else {
                        ""
                    }
                ))
            } else {
                fail(e.to_string())
            }
        })?;
        plan.check().map_err(fail)?;
        Ok(plan)
    }

    /// Checks what a drawing relies on: the embedded scene is valid, every
    /// step names one of its states and elements and has one entry per
    /// finger, and every number is finite (and drawn ones at most
    /// [`MAX_PLAN_COORDINATE`] in size).
    pub fn check(&self) -> Result<(), String> {
        let scene = Scene::from_spec(self.scene.clone()).map_err(|e| match e {
            Error::Scene(s) if s.field.is_empty() => format!("scene: {}", s.reason),
            Error::Scene(s) => format!("scene.{}: {}", s.field, s.reason),
            other => format!("scene: {other}"),
        })?;
        let n = scene.world().fingers().count();
        let finite = |field: &str, values: &[Real], bound: Real| match values
            .iter()
            .find(|v| !v.is_finite() || v.abs() > bound)
        {
            Some(v) if v.is_finite() => Err(format!(
                "{field}: {v:e} is larger than {bound:e} in magnitude"
            )),
            Some(v) => Err(format!("{field}: must be a finite number, not {v}")),
            None => Ok(()),
        };
        let big = MAX_PLAN_COORDINATE;
        finite(
            "summary.cost",
            &self.summary.cost.into_iter().collect::<Vec<_>>(),
            big,
        )?;
        for (i, step) in self.steps.iter().enumerate() {
            let at = format!("steps[{i}]");
            scene.state_index(&step.state).map_err(|_| {
                format!("{at}.state: the scene has no state named `{}`", step.state)
            })?;
            let a = &step.stability;
            if a.fingers.len() != n {
                return Err(format!(
                    "{at}.fingers: {} fingers, but the scene has {n}",
                    a.fingers.len()
                ));
            }
            if let Some(j) = step.finger_moved.filter(|&j| j >= n) {
                return Err(format!(
                    "{at}.finger_moved: finger {j} does not exist (the scene has {n})"
                ));
            }
            finite(&format!("{at}.cost"), &[step.cost], big)?;
            finite(
                &format!("{at}.d"),
                &a.d.into_iter().collect::<Vec<_>>(),
                big,
            )?;
            for (k, v) in &step.coords {
                finite(&format!("{at}.coords.{k}"), &[*v], MAX_PLAN_COORDINATE)?;
            }
            finite(&format!("{at}.pose"), &a.pose, MAX_PLAN_COORDINATE)?;
            finite(&format!("{at}.centroid"), &a.centroid, MAX_PLAN_COORDINATE)?;
            for (k, f) in a.fingers.iter().enumerate() {
                let field = format!("{at}.fingers[{k}]");
                finite(&field, &[f.u], MAX_PLAN_COORDINATE)?;
                finite(&field, &f.point, MAX_PLAN_COORDINATE)?;
                finite(&field, &f.center, MAX_PLAN_COORDINATE)?;
            }
            let motion = step.motion.iter().flat_map(|m| {
                m.contacts
                    .iter()
                    .enumerate()
                    .map(|(k, c)| (format!("{at}.motion.contacts[{k}]"), c))
            });
            let contacts = a
                .contacts
                .iter()
                .enumerate()
                .map(|(k, c)| (format!("{at}.contacts[{k}]"), c))
                .chain(motion);
            for (field, c) in contacts {
                if let Some(j) = c.finger.filter(|&j| j >= n) {
                    return Err(format!(
                        "{field}.finger: finger {j} does not exist (the scene has {n})"
                    ));
                }
                if let Some(e) = &c.element
                    && !scene.spec().environment.iter().any(|x| &x.name == e)
                {
                    return Err(format!(
                        "{field}.element: the scene has no element named `{e}`"
                    ));
                }
                finite(&field, &c.point, MAX_PLAN_COORDINATE)?;
                finite(&field, &c.normal, MAX_PLAN_COORDINATE)?;
                finite(&field, &[c.mu, c.fmax], big)?;
                if let Some(force) = &c.force {
                    finite(&format!("{field}.force"), force, MAX_PLAN_COORDINATE)?;
                }
            }
            if let Some(m) = &step.motion {
                finite(
                    &format!("{at}.motion.velocity"),
                    &m.velocity,
                    MAX_PLAN_COORDINATE,
                )?;
                finite(
                    &format!("{at}.motion.d"),
                    &m.d.into_iter().collect::<Vec<_>>(),
                    big,
                )?;
            }
        }
        self.check_steps(&scene)
    }

    /// Checks that the steps are what the embedded scene gives: the status
    /// agrees with the steps; each step's coordinates are a lattice point of
    /// its state; its pose, centroid, fingers and contacts are those of a
    /// fresh [`assess`](crate::assess::assess) there (with the plan's
    /// solver), which must find the configuration stable with the same d;
    /// consecutive steps change what their kind changes and no more; costs
    /// are non-negative and add up to the summary's.
    fn check_steps(&self, scene: &Scene) -> Result<(), String> {
        use crate::assess::{Query, assess_query};
        let found = self.status == PlanStatus::Found;
        if found == self.steps.is_empty() {
            return Err(if found {
                "status: a found plan needs steps, and this one has none".to_string()
            } else {
                format!(
                    "steps: a plan with status `{}` has no steps, and this one has {}",
                    self.status.as_str(),
                    self.steps.len()
                )
            });
        }
        if !found {
            return Ok(());
        }
        let object = scene.world().object();
        let (size, weight) = (object.size(), object.weight());
        let near =
            |a: Real, b: Real, scale: Real, rel: Real| (a - b).abs() <= rel * (scale + b.abs());
        let near_all = |a: &[Real], b: &[Real], scale: Real, rel: Real| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| near(*x, *y, scale, rel))
        };
        let solver = self.stats.solver;
        let mut total = 0.0;
        for (i, step) in self.steps.iter().enumerate() {
            let at = format!("steps[{i}]");
            let first = i == 0;
            if first != (step.kind == StepKind::Start) {
                return Err(format!(
                    "{at}.kind: `{}`, but the first step and only it is `start`",
                    step.kind.as_str()
                ));
            }
            if step.cost < 0.0 {
                return Err(format!(
                    "{at}.cost: must not be negative, not {}",
                    step.cost
                ));
            }
            total += step.cost;
            let s = scene
                .state_index(&step.state)
                .map_err(|e| format!("{at}.state: {e}"))?;
            let st = &scene.states()[s];
            let query = Query {
                state: step.state.clone(),
                coords: step.coords.iter().map(|(k, v)| (k.clone(), *v)).collect(),
                fingers: step.stability.fingers.iter().map(|f| f.u).collect(),
                velocity: None,
            };
            let coords = st
                .coords_from(
                    step.coords.get("theta").copied(),
                    step.coords.get("slide").copied(),
                )
                .map_err(|e| format!("{at}.coords: {e}"))?;
            if st.lattice_point(&coords).is_none() {
                return Err(format!(
                    "{at}.coords: {:?} is not a lattice point of state `{}`",
                    step.coords,
                    st.name()
                ));
            }
            let fresh = assess_query(scene, &query, &solver).map_err(|e| format!("{at}.{e}"))?;
            let a = &step.stability;
            if fresh.status != StabilityStatus::Stable {
                return Err(format!(
                    "{at}: the scene does not hold this configuration: {}",
                    fresh.reason.clone().unwrap_or_else(|| format!(
                        "the stability LP finds it {} (d = {})",
                        fresh.status.as_str(),
                        fresh.d.map_or("none".to_string(), |d| d.to_string())
                    ))
                ));
            }
            if a.status != fresh.status {
                return Err(format!(
                    "{at}.status: `{}`, but the configuration is `{}`",
                    a.status.as_str(),
                    fresh.status.as_str()
                ));
            }
            let [x, y, t] = a.pose;
            let [fx, fy, ft] = fresh.pose;
            // θ is carried continuously along the plan ([`carry_theta`]):
            // the lattice θ up to whole turns, and the first step the start
            // as written.
            let whole = 360.0 * ((t - ft) / 360.0).round();
            let turned = if first {
                whole != 0.0 && !near(t, scene.start().theta_deg, 1.0, 1e-9)
            } else {
                let t0 = self.steps[i - 1].stability.pose[2];
                (t - t0).abs() >= 180.0
            };
            if turned {
                return Err(format!(
                    "{at}.pose: θ = {t} does not carry on from the previous step (or, first, from the start as written): θ turns by less than 180° per step"
                ));
            }
            if !(near(x, fx, size, 1e-9)
                && near(y, fy, size, 1e-9)
                && near(t - whole, ft, 1.0, 1e-9))
            {
                return Err(format!(
                    "{at}.pose: [{x}, {y}, {t}], but state `{}` at {:?} has the pose [{fx}, {fy}, {ft}]",
                    st.name(),
                    step.coords
                ));
            }
            if !near_all(&a.centroid, &fresh.centroid, size, 1e-9) {
                return Err(format!(
                    "{at}.centroid: not the centroid at the step's pose"
                ));
            }
            for (k, f) in a.fingers.iter().enumerate() {
                let edge = crate::contact::FingerPoint::at(object, f.u).map(|p| p.edge);
                if let Some(edge) = edge.filter(|&e| !scene.world().fingers().touches_edge(e)) {
                    return Err(format!(
                        "{at}.fingers[{k}]: u = {} is on object edge {edge}, which the scene's fingers.edges leaves out",
                        f.u
                    ));
                }
            }
            for (k, (f, g)) in a.fingers.iter().zip(&fresh.fingers).enumerate() {
                if !(near(f.u, g.u, size, 1e-12)
                    && near_all(&f.point, &g.point, size, 1e-9)
                    && near_all(&f.center, &g.center, size, 1e-9))
                {
                    return Err(format!(
                        "{at}.fingers[{k}]: u = {}, point {:?} and centre {:?} are not a finger on the object's boundary at the step's pose (u = {} there puts the contact at {:?} and the centre at {:?})",
                        f.u, f.point, f.center, g.u, g.point, g.center
                    ));
                }
            }
            let (d, fd) = (a.d.unwrap_or(Real::NAN), fresh.d.unwrap_or(Real::NAN));
            if !near(d, fd, weight, 1e-6) {
                return Err(format!(
                    "{at}.d: {d}, but the stability LP gives {fd} at this configuration"
                ));
            }
            if a.contacts.len() != fresh.contacts.len() {
                return Err(format!(
                    "{at}.contacts: {} contacts, but the configuration has {}",
                    a.contacts.len(),
                    fresh.contacts.len()
                ));
            }
            for (k, (c, g)) in a.contacts.iter().zip(&fresh.contacts).enumerate() {
                let force = |c: &crate::assess::ContactReport| c.force.unwrap_or([Real::NAN; 2]);
                if c.kind != g.kind
                    || c.element != g.element
                    || c.finger != g.finger
                    || !near_all(&c.point, &g.point, size, 1e-9)
                    || !near_all(&c.normal, &g.normal, 1.0, 1e-9)
                    || c.mu != g.mu
                    || c.fmax != g.fmax
                    || !near_all(&force(c), &force(g), weight, 1e-6)
                {
                    return Err(format!(
                        "{at}.contacts[{k}]: not the contact the scene gives at this configuration"
                    ));
                }
            }
            if first {
                continue;
            }
            let prev = &self.steps[i - 1];
            let us = |st: &Step| st.stability.fingers.iter().map(|f| f.u).collect::<Vec<_>>();
            let (u0, u1) = (us(prev), us(step));
            let moved: Vec<usize> = (0..u1.len()).filter(|&j| u0[j] != u1[j]).collect();
            let (p0, p1) = (prev.stability.pose, a.pose);
            let turn = (p1[2] - p0[2] + 180.0).rem_euclid(360.0) - 180.0;
            let same_pose = near_all(&p0[..2], &p1[..2], size, 1e-9) && turn.abs() <= 1e-9;
            let fault = match step.kind {
                StepKind::Start => None,
                StepKind::Displace => {
                    let changed: Vec<&String> = step
                        .coords
                        .iter()
                        .filter(|(k, v)| prev.coords.get(*k) != Some(*v))
                        .map(|(k, _)| k)
                        .collect();
                    if prev.state != step.state {
                        Some("a displacement stays in its state".to_string())
                    } else if !moved.is_empty() {
                        Some(format!("finger {} moved during a displacement", moved[0]))
                    } else if changed.len() != 1 {
                        Some("a displacement changes exactly one coordinate".to_string())
                    } else if !neighbours(st, &prev.coords, &step.coords, changed[0]) {
                        Some(format!(
                            "`{}` jumps from {} to {}, past lattice points between",
                            changed[0], prev.coords[changed[0]], step.coords[changed[0]]
                        ))
                    } else {
                        None
                    }
                }
                StepKind::Transition => {
                    (!same_pose || !moved.is_empty() || prev.state == step.state).then(|| {
                        "a transition changes the state, not the pose or the fingers".to_string()
                    })
                }
                StepKind::Regrasp | StepKind::FingerSlide | StepKind::FingerRoll => {
                    if !same_pose || prev.state != step.state {
                        Some("a finger move leaves the object where it is".to_string())
                    } else if moved.len() != 1 || step.finger_moved != Some(moved[0]) {
                        Some("a finger move moves `finger_moved` and no other finger".to_string())
                    } else {
                        None
                    }
                }
            };
            if let Some(fault) = fault {
                return Err(format!("{at}: {fault} (`{}` step)", step.kind.as_str()));
            }
        }
        // `start.fingers` and `goal.fingers`: the first and last steps' cells.
        for (end, (i, key)) in [(0, "start"), (self.steps.len() - 1, "goal")]
            .into_iter()
            .enumerate()
        {
            if let Some(want) = scene.finger_positions(end) {
                let mut have: Vec<Real> = self.steps[i]
                    .stability
                    .fingers
                    .iter()
                    .map(|f| f.u)
                    .collect();
                have.sort_by(Real::total_cmp);
                if !near_all(&have, want, size, 1e-12) {
                    return Err(format!(
                        "steps[{i}].fingers: at u = {have:?}, but the scene's {key}.fingers puts them at {want:?}"
                    ));
                }
            }
        }
        if let Some(cost) = self.summary.cost
            && !near(cost, total, 0.0, 1e-9)
        {
            return Err(format!(
                "summary.cost: {cost}, but the steps' costs add up to {total}"
            ));
        }
        let regrasps = self
            .steps
            .iter()
            .filter(|s| s.kind == StepKind::Regrasp)
            .count();
        if self.summary.steps + 1 != self.steps.len() || self.summary.regrasps != regrasps {
            return Err(format!(
                "summary: {} steps and {} regrasps, but the plan has {} and {regrasps}",
                self.summary.steps,
                self.summary.regrasps,
                self.steps.len() - 1
            ));
        }
        Ok(())
    }
}

/// Whether `b` is a lattice neighbour of `a` in `state` along `axis`: no
/// lattice point lies strictly between them on that axis with the other
/// coordinate equal.
fn neighbours(
    state: &crate::contact::ContactState,
    a: &BTreeMap<String, Real>,
    b: &BTreeMap<String, Real>,
    axis: &str,
) -> bool {
    let (lo, hi) = (a[axis].min(b[axis]), a[axis].max(b[axis]));
    let other = if axis == "theta" {
        Axis::Slide
    } else {
        Axis::Theta
    };
    let keep = b.get(other.name()).copied();
    let along = if axis == "theta" {
        Axis::Theta
    } else {
        Axis::Slide
    };
    !state.lattice().points().iter().any(|q| {
        let v = q.get(along);
        let same = match other {
            Axis::Theta => keep.is_none_or(|t| q.theta == t),
            Axis::Slide => q.slide == keep,
        };
        same && v > lo && v < hi
    })
}

pub use crate::math::turn_between;

/// Carries θ continuously along a plan's steps: the first step's θ is the
/// start orientation as written (`start`, degrees; the step's lattice θ is
/// the same orientation), and each step's θ is the previous step's plus
/// the turn between their lattice orientations, in (-180°, 180°] (one
/// lattice step of a displacement, none for a transition or finger move;
/// [`crate::math::carry_turn`]). Coordinates (`coords`) keep the state's
/// lattice values.
pub fn carry_theta(steps: &mut [Step], start: Real) {
    let Some(first) = steps.first() else {
        return;
    };
    let mut lattice = first.stability.pose[2];
    let mut carried = lattice + 360.0 * ((start - lattice) / 360.0).round();
    for step in steps.iter_mut() {
        let here = step.stability.pose[2];
        carried = crate::math::carry_turn(carried, lattice, here);
        lattice = here;
        step.stability.pose[2] = carried;
    }
}

/// The largest coordinate, force, margin or cost a plan file may hold:
/// drawing it must not overflow, and sums of costs stay exact enough.
pub const MAX_PLAN_COORDINATE: Real = 1e15;

/// A plan's certificate over a box.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Certificate {
    /// Whether every step holds over the whole box.
    pub holds: bool,
    /// d_min of the scene.
    pub d_min: Real,
    /// The least d over all steps and the box.
    pub d_worst: Option<Real>,
    /// The step where it lies.
    pub worst_step: Option<usize>,
    /// The box: μ_env, μ_fingers and the weight as `[lo, hi]`, and the
    /// centre-of-mass corners (object frame).
    pub mu_environment: [Real; 2],
    /// μ_fingers, `[lo, hi]`.
    pub mu_fingers: [Real; 2],
    /// The weight, `[lo, hi]`.
    pub weight: [Real; 2],
    /// The centres of mass whose corners decide (object frame).
    pub center_of_mass: Vec<[Real; 2]>,
    /// Each step's worst margin, in plan order (empty inside a plan's
    /// summary, whose steps carry their own: [`crate::certify::plan_certificate`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub steps: Vec<Robust>,
    /// The largest interval `[lo, hi]` of μ_env around its nominal value
    /// over which the whole plan holds (the other parameters as in the box),
    /// to [`RANGE_TOLERANCE`]; `None` when it fails at the nominal itself.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_environment_range: Option<[Real; 2]>,
    /// Whether that range's high end is only the search's cap
    /// ([`RANGE_CAP`]): the plan may hold further.
    #[serde(default)]
    pub range_capped: bool,
}

/// Bisection stops when the bracket is this narrow (absolute, in μ).
pub const RANGE_TOLERANCE: Real = 1e-3;

/// The high end of μ_env searched: the larger of this and twice the nominal.
pub const RANGE_CAP: Real = 2.0;

impl Certificate {
    /// One line: holds or not, the worst d and where, the μ_env range.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{} over μ_env [{}, {}], μ_fingers [{}, {}], weight [{}, {}], {} centre{} of mass",
            if self.holds { "holds" } else { "fails" },
            self.mu_environment[0],
            self.mu_environment[1],
            self.mu_fingers[0],
            self.mu_fingers[1],
            self.weight[0],
            self.weight[1],
            self.center_of_mass.len(),
            if self.center_of_mass.len() == 1 {
                ""
            } else {
                "s"
            },
        );
        if let (Some(i), Some(step)) = (
            self.worst_step,
            self.worst_step.and_then(|i| self.steps.get(i)),
        ) {
            let at = &step.at;
            let mut place = Vec::new();
            if let Some(m) = at.mu_environment {
                place.push(format!("μ_env {m:.4}"));
            }
            if let Some(m) = at.mu_fingers {
                place.push(format!("μ_fingers {m:.4}"));
            }
            place.push(format!("weight {}", at.weight));
            place.push(format!(
                "centre of mass [{:.4}, {:.4}]",
                at.center_of_mass[0], at.center_of_mass[1]
            ));
            let d = self
                .d_worst
                .map_or("no equilibrium".to_string(), |d| format!("{d:.6}"));
            s += &format!(
                "; worst d {d} (d_min {}) at step {i} ({}), {}",
                self.d_min,
                place.join(", "),
                step.bound.as_str()
            );
        }
        match self.mu_environment_range {
            Some([lo, hi]) => {
                s += &format!(
                    "; the plan holds for μ_env in [{lo:.3}, {hi:.3}{}]",
                    if self.range_capped { "+" } else { "" }
                );
                if lo > 0.0 {
                    s += &format!(" and fails below {lo:.3}");
                }
            }
            None => s += "; the plan fails at the nominal μ_env",
        }
        s
    }
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_serde_names() {
        for s in [
            PlanStatus::Found,
            PlanStatus::InvalidStart,
            PlanStatus::InvalidGoal,
            PlanStatus::NoPath,
            PlanStatus::TimedOut,
            PlanStatus::OverBudget,
        ] {
            assert_eq!(serde_json::to_value(s).unwrap(), s.as_str());
        }
        for k in [
            StepKind::Start,
            StepKind::Displace,
            StepKind::Regrasp,
            StepKind::Transition,
            StepKind::FingerSlide,
            StepKind::FingerRoll,
        ] {
            assert_eq!(serde_json::to_value(k).unwrap(), k.as_str());
        }
    }
}
