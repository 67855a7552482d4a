//! Planning of graspless manipulation by multiple robot fingers, after Maeda,
//! Kijimoto, Aiyama and Arai (ICRA 2001).
//!
//! A planar polygonal object rests on a polygonal environment under gravity with
//! Coulomb friction, and N disk fingers push it. The pipeline, each module
//! depending only on those above it:
//!
//! 1. [`stability`]: the LP of eq. 1-10 on a list of contacts, its margin d
//!    and the contact forces. It depends on [`math`] alone.
//! 2. [`world`]: the object, the environment, friction, limits and fingers.
//! 3. [`contact`]: contact states, the object's pose in each, and the
//!    geometry of a configuration.
//! 4. [`states`]: the paper's step 1 for scenes without hand-written states:
//!    contact states generated from the geometry with aligned lattices, the
//!    contact-state graph and its k shortest paths.
//! 5. [`scene`]: the scene file, its parsing and its validation into a world,
//!    contact states, start, goal and planner settings.
//! 6. [`assess`]: one configuration checked and reported in full.
//! 7. [`lattice`]: each state's lattice points and finger cells, and the
//!    test of one finger set there (section 5.2).
//! 8. [`mfg`]: the manipulation-feasibility graph: displacement, regrasp and
//!    finger motion arcs, and transitions between states (sections 5.3 and
//!    6), enumerated once and evaluated on demand (lazy) or in full (eager).
//! 9. [`search`]: A* on a proved lower bound, or Dijkstra's method (section
//!    7.1), over either mode.
//! 10. [`plan`]: the result, its steps and statistics.
//! 11. [`certify`]: whether a plan's steps hold over a box of friction,
//!     weight and centre of mass ([`stability::robust`]).
//!
//! [`planner::plan`] runs the whole pipeline; [`Planner`] is its facade, and
//! [`progress`] reports on it.
//!
//! Output, after the pipeline: [`render`] draws a plan (a [`Plan`] or a plan
//! file) as an SVG filmstrip or an animated HTML page, from figure data
//! ([`render::Figure`]) that it also exports for other plotting tools;
//! [`trajectory`] samples a plan in time for a robot: the object's pose,
//! each finger's disk centre and force, and collision-free regrasp paths;
//! [`report`] holds what `gm check`, `gm states` and `gm plan` print, as
//! data and as their text.
//!
//! [`math`] fixes the scalar, vector and pose types; [`polygon`] checks
//! simple polygons and splits them into convex pieces; [`error`] the errors.

pub mod assess;
pub mod certify;
pub mod contact;
pub mod error;
pub mod input;
pub mod lattice;
pub mod math;
pub mod mfg;
pub mod plan;
pub mod planner;
pub mod polygon;
pub mod progress;
pub mod render;
pub mod report;
pub mod scene;
pub mod search;
pub mod stability;
pub mod states;
pub mod trajectory;
pub mod world;

pub use error::{Error, Result, SceneError};
pub use plan::{Plan, PlanStatus};
pub use planner::{GraphMode, PlanSettings, Planner};
pub use scene::Scene;
pub use world::World;
