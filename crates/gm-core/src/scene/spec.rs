//! The scene file as written: serde types that mirror the TOML format one to
//! one. [`SceneSpec`] is also what Python's `Scene.to_dict()` returns and what
//! a plan file embeds. Nothing here is checked; [`super::validate`] does that.

use serde::{Deserialize, Serialize};

use crate::math::Real;

/// The scene file format this version reads.
pub const FORMAT_VERSION: u32 = 1;

/// Default of [`PlannerSpec::max_candidates`].
pub const DEFAULT_MAX_CANDIDATES: u64 = 20_000_000;

/// Default of [`PlannerSpec::max_memory`]: 4 GiB.
pub const DEFAULT_MAX_MEMORY: u64 = 4 << 30;

/// A scene file, field for field. Units: lengths in any consistent unit,
/// forces in the unit of `object.weight`, angles in degrees.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// File format version; 1 when omitted.
    #[serde(default = "default_version")]
    pub version: u32,
    /// The manipulated object.
    pub object: ObjectSpec,
    /// Fixed environment elements (floors, walls, steps).
    pub environment: Vec<ElementSpec>,
    /// Coulomb friction coefficients.
    pub friction: FrictionSpec,
    /// Upper limits of normal contact forces.
    pub limits: LimitsSpec,
    /// The robot fingers and their lattice along the object boundary.
    pub fingers: FingersSpec,
    /// Planner settings.
    pub planner: PlannerSpec,
    /// The box the object stays inside; needed where a half-plane leaves a
    /// generated state unbounded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub workspace: Option<WorkspaceSpec>,
    /// The contact states, each with its lattice. Omitted, the planner
    /// generates them from the geometry (see [`crate::states`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub state: Vec<StateSpec>,
    /// The start configuration of the object.
    pub start: PoseSpec,
    /// The goal configuration of the object.
    pub goal: PoseSpec,
}

fn default_version() -> u32 {
    FORMAT_VERSION
}

/// `[object]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Vertices of a simple polygon (convex or not), counter-clockwise, in the
    /// object's frame.
    #[serde(deserialize_with = "strict::points")]
    pub vertices: Vec<[Real; 2]>,
    /// Weight M·g (force units), or an interval `[lo, hi]` of weights the
    /// plan must hold for; gravity acts along -y of the world at the centre
    /// of mass.
    pub weight: Uncertain,
    /// The centre of mass `[x, y]`, object frame. Omitted, the polygon's
    /// area centroid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_of_mass: Option<[Real; 2]>,
    /// Where the centre of mass may lie: a convex polygon (counter-clockwise,
    /// object frame) or a radius around `center_of_mass`. Omitted, it lies
    /// exactly at `center_of_mass`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub center_of_mass_region: Option<RegionSpec>,
}

/// A number, or an interval `[lo, hi]` of the values it may take.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Uncertain {
    /// One value.
    Value(Real),
    /// Every value from `lo` to `hi`.
    Interval([Real; 2]),
}

impl Uncertain {
    /// `(lo, hi)`; both the value for a number.
    pub fn bounds(&self) -> (Real, Real) {
        match *self {
            Uncertain::Value(v) => (v, v),
            Uncertain::Interval([lo, hi]) => (lo, hi),
        }
    }

    /// The value, or the interval's midpoint: what a single-valued report
    /// (`gm stability`, the pictures) uses.
    pub fn nominal(&self) -> Real {
        let (lo, hi) = self.bounds();
        if lo == hi { lo } else { 0.5 * (lo + hi) }
    }
}

impl From<Real> for Uncertain {
    fn from(v: Real) -> Self {
        Uncertain::Value(v)
    }
}

impl std::ops::MulAssign<Real> for Uncertain {
    fn mul_assign(&mut self, s: Real) {
        match self {
            Uncertain::Value(v) => *v *= s,
            Uncertain::Interval([lo, hi]) => {
                *lo *= s;
                *hi *= s;
            }
        }
    }
}

impl std::fmt::Display for Uncertain {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            Uncertain::Value(v) => write!(f, "{v}"),
            Uncertain::Interval([lo, hi]) => write!(f, "[{lo}, {hi}]"),
        }
    }
}

// By hand, as for [`CoordinateSpec`]: an untagged enum's error would hide
// what is wrong.
impl<'de> Deserialize<'de> for Uncertain {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Uncertain;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or an interval `[lo, hi]`")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(Uncertain::Value(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(Uncertain::Value(v as Real))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(Uncertain::Value(v as Real))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                seq: A,
            ) -> Result<Self::Value, A::Error> {
                strict::Exact::<2>::deserialize(serde::de::value::SeqAccessDeserializer::new(seq))
                    .map(|e| Uncertain::Interval(e.0))
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

/// `object.center_of_mass_region`: a radius or a convex polygon.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum RegionSpec {
    /// A disk of this radius around `center_of_mass`.
    Radius(Real),
    /// A convex polygon, counter-clockwise, object frame.
    Polygon(Vec<[Real; 2]>),
}

impl<'de> Deserialize<'de> for RegionSpec {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = RegionSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a radius or a list of points `[[x, y], ...]`")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(RegionSpec::Radius(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(RegionSpec::Radius(v as Real))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(RegionSpec::Radius(v as Real))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                seq: A,
            ) -> Result<Self::Value, A::Error> {
                Vec::<strict::Exact<2>>::deserialize(serde::de::value::SeqAccessDeserializer::new(
                    seq,
                ))
                .map(|v| RegionSpec::Polygon(v.into_iter().map(|e| e.0).collect()))
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

/// One `[[environment]]` element: exactly one of `half_plane` or `polygon`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementSpec {
    /// Name used by contacts (`on = "floor"`, `"step.2"`).
    pub name: String,
    /// A solid half-plane (floor, wall).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub half_plane: Option<HalfPlaneSpec>,
    /// A solid simple polygon (convex or not), counter-clockwise vertices in
    /// the world frame.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "strict::some_points"
    )]
    pub polygon: Option<Vec<[Real; 2]>>,
}

/// A half-plane: the solid lies behind `point` against `normal`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalfPlaneSpec {
    /// A point on the boundary line, world frame.
    #[serde(deserialize_with = "strict::array")]
    pub point: [Real; 2],
    /// Outward normal (pointing out of the solid, into free space); need not be unit.
    #[serde(deserialize_with = "strict::array")]
    pub normal: [Real; 2],
}

/// `[workspace]`: an axis-aligned box, world frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceSpec {
    /// Lower corner `[x, y]`.
    #[serde(deserialize_with = "strict::array")]
    pub min: [Real; 2],
    /// Upper corner `[x, y]`.
    #[serde(deserialize_with = "strict::array")]
    pub max: [Real; 2],
}

/// `[friction]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// Object-environment coefficient μ, or an interval `[lo, hi]`.
    pub environment: Uncertain,
    /// Object-finger coefficient μ, or an interval `[lo, hi]`.
    pub fingers: Uncertain,
}

/// `[limits]`: f_max of eq. 3 and 6.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// Largest normal force at an environment contact.
    pub environment_normal_force: Real,
    /// Largest normal force at a finger contact.
    pub finger_normal_force: Real,
}

/// `[fingers]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingersSpec {
    /// Number of fingers N.
    pub count: usize,
    /// Radius of each finger disk.
    pub radius: Real,
    /// Largest distance between any two fingers, measured as `gap` says.
    pub max_gap: Real,
    /// Lattice spacing of finger positions along the object boundary.
    pub spacing: Real,
    /// Which distance `max_gap` bounds: `"surface"` (disk surface to disk
    /// surface, the default) or `"contact_points"` (between the fingers'
    /// contact points on the object).
    #[serde(default = "default_gap")]
    pub gap: String,
    /// How far a regrasping finger lifts off the boundary before it travels
    /// around the object (trajectories only; the planner ignores it).
    /// Omitted, half the radius.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance: Option<Real>,
    /// How a finger may move along the object without lifting: any of
    /// `"slide"` (it slips over the object) and `"roll"` (the disk rolls
    /// without slipping, over vertices too). Empty, the default, keeps the
    /// fingers fixed on the object: every change of place is a regrasp.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub motion: Vec<String>,
    /// The object edges fingers may touch (edge j runs from vertex j to
    /// j + 1), each once; omitted, every edge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edges: Option<Vec<usize>>,
}

fn default_gap() -> String {
    "surface".to_string()
}

/// `[planner]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerSpec {
    /// d_min: the least stability margin along arcs (section 5.3).
    pub d_min: Real,
    /// X_regr: the cost of one regrasp (eq. 12), for the paper's weighted sum
    /// X_regr · regrasps + Σ c_disp. Omitted, paths compare as the pair
    /// (regrasps, Σ c_disp), lexicographically.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regrasp_cost: Option<Real>,
    /// Interior sample points checked on each displacement arc (default
    /// [`DEFAULT_ARC_SAMPLES`]).
    #[serde(default = "default_arc_samples")]
    pub arc_samples: usize,
    /// Node budget: in the eager mode, lattices with more candidates than
    /// this are refused before any allocation; the lazy search stops (status
    /// `over_budget`) once it has evaluated more finger sets than this in one
    /// attempt.
    #[serde(default = "default_max_candidates")]
    pub max_candidates: u64,
    /// Memory budget in bytes: scenes whose planning could need more (by a
    /// conservative estimate from the lattice) are refused before any
    /// allocation.
    #[serde(default = "default_max_memory")]
    pub max_memory: u64,
    /// Degrees between lattice values of θ in generated states
    /// (default [`DEFAULT_THETA_STEP`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta_step: Option<Real>,
    /// Length between lattice values of a slide in generated states
    /// (default: a quarter of the object's shortest edge).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slide_step: Option<Real>,
    /// k: how many shortest paths of the contact-state graph are elaborated
    /// first (default [`DEFAULT_CONTACT_PATHS`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_paths: Option<usize>,
    /// `"optimal"` (the default: the least-cost plan on the lattice, exactly)
    /// or `"bounded"` (a plan proved within `suboptimality` times the least;
    /// with generated states it elaborates the start's and goal's states
    /// from its first attempt, see [`crate::planner`]'s widening).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<String>,
    /// w of the bounded search (default [`DEFAULT_SUBOPTIMALITY`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub suboptimality: Option<Real>,
    /// Seconds the search may take; past them planning stops with the status
    /// `timed_out` and a lower bound on the least cost.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit: Option<Real>,
}

/// Default of [`PlannerSpec::suboptimality`].
pub const DEFAULT_SUBOPTIMALITY: Real = 1.5;

/// Default of [`PlannerSpec::theta_step`], degrees.
pub const DEFAULT_THETA_STEP: Real = 3.0;

/// Default of [`PlannerSpec::contact_paths`].
pub const DEFAULT_CONTACT_PATHS: usize = 4;

fn default_max_memory() -> u64 {
    DEFAULT_MAX_MEMORY
}

/// Default of [`PlannerSpec::arc_samples`].
pub const DEFAULT_ARC_SAMPLES: usize = 3;

fn default_arc_samples() -> usize {
    DEFAULT_ARC_SAMPLES
}

fn default_max_candidates() -> u64 {
    DEFAULT_MAX_CANDIDATES
}

/// One `[[state]]`: a contact state and its lattice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateSpec {
    /// Unique name.
    pub name: String,
    /// Which object features touch which environment features.
    pub contacts: Vec<ContactSpec>,
    /// The object's orientation θ in degrees: a range or a fixed value; omitted
    /// when a face contact fixes it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub theta: Option<CoordinateSpec>,
    /// Where the first contact's object point sits along its environment edge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slide: Option<CoordinateSpec>,
}

/// A contact: `{ vertex, on }`, `{ edge, on }` or `{ env_vertex, on_edge }`.
#[derive(Clone, Debug, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Object vertex index.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertex: Option<usize>,
    /// Object edge index (vertex j to j+1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edge: Option<usize>,
    /// Environment edge: a half-plane's name, or `"name.k"` for edge k of a polygon.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on: Option<String>,
    /// Environment corner `"name.k"` (vertex k of polygon `name`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub env_vertex: Option<String>,
    /// The object edge the environment corner touches.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub on_edge: Option<usize>,
}

/// A coordinate: a fixed value or a lattice range.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
pub enum CoordinateSpec {
    /// A fixed value.
    Fixed(Real),
    /// Lattice values `from + k*step` for k = 0, 1, ... up to `to`.
    Range(RangeSpec),
}

// By hand rather than `#[serde(untagged)]`, whose error ("data did not match
// any variant") hides what is wrong inside a range.
impl<'de> Deserialize<'de> for CoordinateSpec {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = CoordinateSpec;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or a range `{ from, to, step }`")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(CoordinateSpec::Fixed(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(CoordinateSpec::Fixed(v as Real))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(CoordinateSpec::Fixed(v as Real))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<Self::Value, A::Error> {
                RangeSpec::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(CoordinateSpec::Range)
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}

/// `{ from, to, step }`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    /// First value.
    pub from: Real,
    /// Last value; `to - from` must be a whole number of steps.
    pub to: Real,
    /// Signed step, non-zero, pointing from `from` to `to`.
    pub step: Real,
}

/// `[start]` or `[goal]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// `[x, y, theta]`: the object frame's origin, world frame; θ in degrees.
    #[serde(deserialize_with = "strict::array")]
    pub pose: [Real; 3],
    /// Where the fingers must be at this pose: one arc length per finger
    /// (from vertex 0, counter-clockwise, modulo the perimeter), each
    /// snapped to the finger cell it lies in; omitted, anywhere.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fingers: Option<Vec<Real>>,
}

/// Fixed-length arrays read strictly: serde's own `[T; N]` stops after N
/// elements, and the TOML reader then drops the rest without a word.
mod strict {
    use serde::{Deserialize, Deserializer, de::Error as _};

    use crate::math::Real;

    /// Exactly `N` numbers.
    pub struct Exact<const N: usize>(pub [Real; N]);

    impl<'de, const N: usize> Deserialize<'de> for Exact<N> {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            let v = Vec::<Real>::deserialize(d)?;
            let len = v.len();
            <[Real; N]>::try_from(v).map(Exact).map_err(|_| {
                D::Error::invalid_length(len, &format!("an array of exactly {N} numbers").as_str())
            })
        }
    }

    pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[Real; N], D::Error> {
        Exact::<N>::deserialize(d).map(|e| e.0)
    }

    pub fn points<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[Real; 2]>, D::Error> {
        Ok(Vec::<Exact<2>>::deserialize(d)?
            .into_iter()
            .map(|e| e.0)
            .collect())
    }

    pub fn some_points<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<Vec<[Real; 2]>>, D::Error> {
        points(d).map(Some)
    }
}
