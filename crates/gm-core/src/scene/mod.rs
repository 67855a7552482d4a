//! Scenes: the file format, its parsing and its validation into a [`Scene`].
//!
//! - [`spec`]: the serde types, one to one with the TOML file.
//! - [`parse`]: TOML text into a spec, with located errors, key suggestions
//!   and `--set` overrides.
//! - [`validate`]: a spec into the checked model, each check naming the field
//!   it rejects.
//!
//! Entry points: [`Scene::from_toml_file`], [`Scene::from_toml_str`] and
//! [`Scene::from_spec`]. A [`Scene`] is read-only once built: its
//! [`World`], contact states, start, goal and planner settings all come from
//! the one spec that [`Scene::spec`] returns and [`Scene::to_toml_string`]
//! writes back.

use std::path::Path;

use crate::contact::ContactState;
use crate::error::{Error, Result, SceneError};
use crate::input::{self, MAX_INPUT_BYTES, ReadFailure};
use crate::math::{Pose, Real};
use crate::states::{ContactGraph, Generation};
use crate::world::World;

pub mod parse;
pub mod spec;
pub mod validate;

pub use spec::{
    ContactSpec, CoordinateSpec, DEFAULT_MAX_CANDIDATES, DEFAULT_MAX_MEMORY, ElementSpec,
    FORMAT_VERSION, FingersSpec, FrictionSpec, HalfPlaneSpec, LimitsSpec, ObjectSpec, PlannerSpec,
    PoseSpec, RangeSpec, RegionSpec, SceneSpec, StateSpec, Uncertain, WorkspaceSpec,
};

/// Planner settings, checked; read through [`Scene::planner`].
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerSettings {
    /// d_min (section 5.3).
    pub d_min: Real,
    /// X_regr (eq. 12); `None` compares paths as (regrasps, Σ c_disp).
    pub regrasp_cost: Option<Real>,
    /// Interior sample points per displacement arc.
    pub arc_samples: usize,
    /// Node budget: the eager lattice's candidates, or the finger sets the
    /// lazy search evaluates in one attempt.
    pub max_candidates: u64,
    /// Memory budget in bytes.
    pub max_memory: u64,
    /// Lattice steps and k for generated states.
    pub generation: Generation,
    /// The search's order.
    pub search: SearchMode,
    /// Seconds the search may take.
    pub time_limit: Option<Real>,
}

/// `planner.search`: how close to the least cost a plan must be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SearchMode {
    /// The least-cost plan on the lattice (eq. 11-12), exactly.
    Optimal,
    /// A plan whose cost is at most `w` times the least.
    Bounded {
        /// The suboptimality factor, at least 1.
        w: Real,
    },
}

/// A validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    file: Option<String>,
    spec: SceneSpec,
    world: World,
    planner: PlannerSettings,
    states: Vec<ContactState>,
    contact_graph: Option<ContactGraph>,
    start: Pose,
    goal: Pose,
    start_fingers: Option<Vec<u16>>,
    goal_fingers: Option<Vec<u16>>,
    /// The cell centres' arc lengths of `start_fingers` and `goal_fingers`.
    finger_positions: [Option<Vec<Real>>; 2],
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<Self> {
        Self::from_toml_file_with(path, &[])
    }

    /// Reads a scene file, sets `key = value` overrides (dotted keys such as
    /// `friction.environment`, array elements as `state.1.slide`; values in
    /// TOML syntax), and validates the result.
    pub fn from_toml_file_with(
        path: impl AsRef<Path>,
        overrides: &[(String, String)],
    ) -> Result<Self> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = input::read_text(path, MAX_INPUT_BYTES).map_err(|e| match e {
            ReadFailure::Io(source) => Error::Io {
                path: name.clone(),
                source,
            },
            ReadFailure::Refused(reason) => {
                SceneError::new("", reason).in_file(name.clone()).into()
            }
        })?;
        Self::from_toml_str_with(&text, Some(name), overrides)
    }

    /// Validates a scene given as TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        Self::from_toml_str_with(text, None, &[])
    }

    /// Validates a scene given as TOML text with overrides (see
    /// [`Scene::from_toml_file_with`]); errors name `file` when given.
    pub fn from_toml_str_with(
        text: &str,
        file: Option<String>,
        overrides: &[(String, String)],
    ) -> Result<Self> {
        let attribute = |e: SceneError| match &file {
            Some(f) => e.in_file(f.clone()),
            None => e,
        };
        input::check_text_len(text, MAX_INPUT_BYTES)
            .map_err(|reason| attribute(SceneError::new("", format!("the text {reason}"))))?;
        let spec = parse::parse_spec(text, overrides).map_err(attribute)?;
        let mut scene = Self::from_spec(spec).map_err(|e| match e {
            Error::Scene(s) => Error::Scene(attribute(s)),
            other => other,
        })?;
        scene.file = file;
        Ok(scene)
    }

    /// Validates a scene specification.
    pub fn from_spec(spec: SceneSpec) -> Result<Self> {
        validate::scene(spec)
    }

    /// This scene with `key = value` overrides set (the syntax of
    /// [`Scene::from_toml_file_with`]), validated again. Errors name the key.
    pub fn with_overrides(&self, overrides: &[(String, String)]) -> Result<Self> {
        let mut scene = Self::from_toml_str_with(&self.to_toml_string(), None, overrides)?;
        scene.file = self.file.clone();
        Ok(scene)
    }

    /// Writes the scene back as TOML text.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&self.spec).expect("a scene spec always serialises")
    }

    /// The file it was read from, if any (for messages).
    pub fn file(&self) -> Option<&str> {
        self.file.as_deref()
    }

    /// The specification it was built from.
    pub fn spec(&self) -> &SceneSpec {
        &self.spec
    }

    /// The object, environment, friction, limits and fingers.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Planner settings.
    pub fn planner(&self) -> &PlannerSettings {
        &self.planner
    }

    /// Contact states, in file order.
    pub fn states(&self) -> &[ContactState] {
        &self.states
    }

    /// The contact-state graph, when the states were generated.
    pub fn contact_graph(&self) -> Option<&ContactGraph> {
        self.contact_graph.as_ref()
    }

    /// The same scene restricted to the states `keep` (ascending indices),
    /// for elaborating part of a generated contact-state graph.
    pub fn with_states(&self, keep: &[usize]) -> Scene {
        Scene {
            states: keep.iter().map(|&s| self.states[s].clone()).collect(),
            ..self.clone()
        }
    }

    /// Start pose of the object.
    pub fn start(&self) -> &Pose {
        &self.start
    }

    /// Goal pose of the object.
    pub fn goal(&self) -> &Pose {
        &self.goal
    }

    /// The finger cells (increasing) the plan must start with
    /// (`start.fingers`), if given.
    pub fn start_fingers(&self) -> Option<&[u16]> {
        self.start_fingers.as_deref()
    }

    /// The finger cells (increasing) the plan must end with
    /// (`goal.fingers`), if given.
    pub fn goal_fingers(&self) -> Option<&[u16]> {
        self.goal_fingers.as_deref()
    }

    /// The arc lengths of the cells of [`Scene::start_fingers`] (index 0) or
    /// [`Scene::goal_fingers`] (index 1), increasing.
    pub fn finger_positions(&self, end: usize) -> Option<&[Real]> {
        self.finger_positions[end].as_deref()
    }

    /// Finds a state by name.
    pub fn state_index(&self, name: &str) -> Result<usize> {
        self.states
            .iter()
            .position(|s| s.name() == name)
            .ok_or_else(|| {
                let names: Vec<_> = self.states.iter().map(|s| s.name()).collect();
                Error::argument(
                    "state",
                    format!("no state named `{name}` (states: {})", names.join(", ")),
                )
            })
    }

    /// A length scale for geometric tolerances.
    pub fn length_scale(&self) -> Real {
        self.world.length_scale()
    }
}
