//! Contact states: which object features touch which environment features,
//! the object's coordinates in each state, and the geometry of a configuration.
//!
//! - [`state`]: a state's contacts and coordinates (θ, slide), the object's
//!   pose and velocity along each coordinate, and the LP contacts at a pose.
//! - [`geometry`]: fingers on the boundary and in the world, and the
//!   penetration, overlap and gap checks of a configuration.
//! - [`finger`]: a finger's cells along the boundary, its slides and rolls
//!   to an adjacent cell and the path its contact point takes.
//! - [`sweep`]: the continuous check of a displacement arc between its ends.
//! - [`travel`]: where a lifted finger can travel during a regrasp, for the
//!   planner's regrasp arcs and the exported paths alike.
//!
//! Every contact constrains the object's position linearly once θ is known, so
//! a state's pose is the solution of a 2×2 linear system: one row per contact
//! (the object point stays on its environment line) plus one for `slide` when
//! it is given.

pub mod finger;
pub mod geometry;
pub mod state;
pub mod sweep;
pub mod travel;

pub use geometry::{
    FingerPoint, GEOMETRY_TOLERANCE, GeometryFault, PlacedFinger, check_finger, check_finger_pair,
    check_geometry, check_object, check_object_within, neighbouring_cells,
};
pub use state::{Axis, ContactState, Coordinate, Coords, EnvEdge, Range, StateContact};
pub(crate) use sweep::check_sweep_between;
pub use sweep::{SweepShapes, check_sweep};
