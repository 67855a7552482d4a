//! Planning of graspless manipulation by multiple robot fingers, after Maeda,
//! Kijimoto, Aiyama and Arai (ICRA 2001).
//!
//! A planar convex object rests on a polygonal environment under gravity with
//! Coulomb friction, and N disk fingers push it. The pipeline:
//!
//! 1. [`scene`]: read and validate a scene file.
//! 2. [`contact`]: each contact state's coordinates, the object's pose in it,
//!    its contact points, and the geometry of a configuration.
//! 3. [`stability`]: the LP of eq. 1-10, its margin d and the contact forces.
//! 4. [`lattice`]: sample each state's lattice into valid nodes (section 5.2).
//! 5. [`graph`]: displacement and regrasp arcs, and transitions between states
//!    (sections 5.3 and 6).
//! 6. [`search`]: virtual start and goal, and Dijkstra's method (section 7.1).
//! 7. [`plan`]: the result, its steps and statistics.
//!
//! [`planner::plan`] runs the whole pipeline; [`Planner`] is its facade.
//!
//! Output, after the pipeline: [`render`] draws a plan (a [`Plan`] or a plan
//! file) as an SVG filmstrip or an animated HTML page, from figure data
//! ([`render::Figure`]) that it also exports for other plotting tools.
//!
//! [`math`] fixes the scalar, vector and pose types; [`error`] the errors;
//! [`dense`] is the fast exact solver behind [`stability`].

pub mod contact;
pub mod dense;
pub mod error;
pub mod graph;
pub mod lattice;
pub mod math;
pub mod plan;
pub mod planner;
pub mod render;
pub mod scene;
pub mod search;
pub mod stability;

pub use error::{Error, Result, SceneError};
pub use plan::{Plan, PlanStatus};
pub use planner::{PlanSettings, Planner};
pub use scene::Scene;
