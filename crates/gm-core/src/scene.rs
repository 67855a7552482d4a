//! Scene files: the TOML format, and its validation into a [`Scene`].
//!
//! Entry points: [`Scene::from_toml_file`], [`Scene::from_toml_str`] and
//! [`Scene::from_spec`]. [`SceneSpec`] mirrors the file one to one (it is what
//! Python's `Scene.to_dict()` returns); [`Scene`] is the checked, derived form
//! the planner works on. Every check names the field it rejects.

use std::collections::BTreeSet;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::contact::{ContactState, EnvEdge};
use crate::error::{Error, Result, SceneError};
use crate::math::{Pose, Real, Vector, cross, right_of, vector};

/// The scene file format this version reads.
pub const FORMAT_VERSION: u32 = 1;

/// Default of [`PlannerSpec::max_candidates`].
pub const DEFAULT_MAX_CANDIDATES: u64 = 20_000_000;

// ---------------------------------------------------------------------------
// The file, as written.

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
    /// The contact states, each with its lattice.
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
    /// Vertices of a convex polygon, counter-clockwise, in the object's frame.
    pub vertices: Vec<[Real; 2]>,
    /// Weight M·g (force units); gravity acts along -y of the world at the
    /// polygon's area centroid.
    pub weight: Real,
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
    /// A solid convex polygon, counter-clockwise vertices in the world frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polygon: Option<Vec<[Real; 2]>>,
}

/// A half-plane: the solid lies behind `point` against `normal`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalfPlaneSpec {
    /// A point on the boundary line, world frame.
    pub point: [Real; 2],
    /// Outward normal (pointing out of the solid, into free space); need not be unit.
    pub normal: [Real; 2],
}

/// `[friction]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// Object-environment coefficient μ.
    pub environment: Real,
    /// Object-finger coefficient μ.
    pub fingers: Real,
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
    /// Largest surface-to-surface distance between any two finger disks.
    pub max_gap: Real,
    /// Lattice spacing of finger positions along the object boundary.
    pub spacing: Real,
}

/// `[planner]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerSpec {
    /// d_min: the least stability margin along arcs (section 5.3).
    pub d_min: Real,
    /// X_regr: the cost of one regrasp (eq. 12).
    pub regrasp_cost: Real,
    /// Interior sample points checked on each displacement arc.
    pub arc_samples: usize,
    /// Node budget: scenes with more candidates than this are refused before
    /// any allocation.
    #[serde(default = "default_max_candidates")]
    pub max_candidates: u64,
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
    pub pose: [Real; 3],
}

// ---------------------------------------------------------------------------
// The checked scene.

/// A convex polygonal object.
#[derive(Clone, Debug)]
pub struct Object {
    /// Vertices, counter-clockwise, object frame.
    pub vertices: Vec<Vector>,
    /// Area centroid, object frame; gravity acts here.
    pub centroid: Vector,
    /// Weight M·g.
    pub weight: Real,
    /// Arc length from vertex 0 to each vertex, counter-clockwise; one entry
    /// per vertex plus the perimeter at the end.
    pub arc_lengths: Vec<Real>,
    /// parry shape of the polygon, object frame.
    pub shape: parry2d_f64::shape::ConvexPolygon,
    /// A length scale (the largest vertex distance from the centroid) for tolerances.
    pub size: Real,
}

impl Object {
    /// Vertex `i`, object frame.
    pub fn vertex(&self, i: usize) -> Vector {
        self.vertices[i % self.vertices.len()]
    }

    /// Number of edges (= vertices).
    pub fn edge_count(&self) -> usize {
        self.vertices.len()
    }

    /// Perimeter length.
    pub fn perimeter(&self) -> Real {
        *self.arc_lengths.last().expect("at least three vertices")
    }

    /// Unit direction of edge `j` (vertex j to j+1), object frame.
    pub fn edge_direction(&self, j: usize) -> Vector {
        (self.vertex(j + 1) - self.vertex(j)).normalize()
    }

    /// Outward unit normal of edge `j`, object frame.
    pub fn edge_normal(&self, j: usize) -> Vector {
        right_of(self.edge_direction(j))
    }

    /// Length of edge `j`.
    pub fn edge_length(&self, j: usize) -> Real {
        self.arc_lengths[j + 1] - self.arc_lengths[j]
    }
}

/// An environment element.
#[derive(Clone, Debug)]
pub struct Element {
    /// Its name in the scene file.
    pub name: String,
    /// Its geometry.
    pub shape: ElementShape,
}

/// The geometry of an environment element, world frame.
#[derive(Clone, Debug)]
pub enum ElementShape {
    /// A solid half-plane.
    HalfPlane {
        /// A point on its boundary.
        point: Vector,
        /// Unit outward normal.
        normal: Vector,
        /// parry shape (its boundary passes through the origin; posed at `point`).
        shape: parry2d_f64::shape::HalfSpace,
    },
    /// A solid convex polygon.
    Polygon {
        /// Vertices, counter-clockwise.
        vertices: Vec<Vector>,
        /// parry shape.
        shape: parry2d_f64::shape::ConvexPolygon,
    },
}

impl Element {
    /// The parry shape and its pose, for geometric queries.
    pub fn collider(&self) -> (&dyn parry2d_f64::shape::Shape, parry2d_f64::math::Pose) {
        match &self.shape {
            ElementShape::HalfPlane { point, shape, .. } => {
                (shape, parry2d_f64::math::Pose::from_translation(*point))
            }
            ElementShape::Polygon { shape, .. } => (shape, parry2d_f64::math::Pose::identity()),
        }
    }
}

/// Finger settings, checked.
#[derive(Clone, Debug)]
pub struct FingerSettings {
    /// Number of fingers N.
    pub count: usize,
    /// Disk radius.
    pub radius: Real,
    /// Largest surface-to-surface distance between two finger disks.
    pub max_gap: Real,
    /// Lattice spacing along the boundary.
    pub spacing: Real,
    /// μ between object and fingers.
    pub mu: Real,
    /// f_max of a finger contact.
    pub fmax: Real,
}

/// Planner settings, checked.
#[derive(Clone, Debug)]
pub struct PlannerSettings {
    /// d_min (section 5.3).
    pub d_min: Real,
    /// X_regr (eq. 12).
    pub regrasp_cost: Real,
    /// Interior sample points per displacement arc.
    pub arc_samples: usize,
    /// Node budget (candidates).
    pub max_candidates: u64,
}

/// A validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The file it was read from, if any (for messages).
    pub file: Option<String>,
    /// The specification it was built from.
    pub spec: SceneSpec,
    /// The object.
    pub object: Object,
    /// Environment elements, in file order.
    pub environment: Vec<Element>,
    /// μ between object and environment.
    pub mu_environment: Real,
    /// f_max of an environment contact.
    pub fmax_environment: Real,
    /// Finger settings.
    pub fingers: FingerSettings,
    /// Planner settings.
    pub planner: PlannerSettings,
    /// Contact states, in file order.
    pub states: Vec<ContactState>,
    /// Start pose of the object.
    pub start: Pose,
    /// Goal pose of the object.
    pub goal: Pose,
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
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: name.clone(),
            source,
        })?;
        Self::parse_with(&text, Some(name), overrides)
    }

    /// Validates a scene given as TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        Self::parse(text, None)
    }

    fn parse(text: &str, file: Option<String>) -> Result<Self> {
        Self::parse_with(text, file, &[])
    }

    fn parse_with(
        text: &str,
        file: Option<String>,
        overrides: &[(String, String)],
    ) -> Result<Self> {
        let attribute = |e: SceneError| match &file {
            Some(f) => e.in_file(f.clone()),
            None => e,
        };
        let spec: SceneSpec = if overrides.is_empty() {
            toml::from_str(text).map_err(|e| attribute(toml_error(text, &e)))?
        } else {
            let mut table: toml::Table =
                toml::from_str(text).map_err(|e| attribute(toml_error(text, &e)))?;
            for (key, value) in overrides {
                apply_override(&mut table, key, value)?;
            }
            toml::Value::Table(table)
                .try_into()
                .map_err(|e: toml::de::Error| {
                    attribute(SceneError::new(
                        "",
                        format!("{} (after --set overrides)", e.message().trim()),
                    ))
                })?
        };
        let mut scene = Self::from_spec(spec).map_err(|e| match e {
            Error::Scene(s) => Error::Scene(attribute(s)),
            other => other,
        })?;
        scene.file = file;
        Ok(scene)
    }

    /// Validates a scene specification.
    pub fn from_spec(spec: SceneSpec) -> Result<Self> {
        if spec.version != FORMAT_VERSION {
            return Err(SceneError::new(
                "version",
                format!(
                    "format version {} is not supported (this is version {FORMAT_VERSION})",
                    spec.version
                ),
            )
            .into());
        }
        let object = build_object(&spec.object)?;
        let environment = build_environment(&spec.environment)?;
        let f = &spec.friction;
        non_negative("friction.environment", f.environment)?;
        non_negative("friction.fingers", f.fingers)?;
        positive(
            "limits.environment_normal_force",
            spec.limits.environment_normal_force,
        )?;
        positive(
            "limits.finger_normal_force",
            spec.limits.finger_normal_force,
        )?;
        let fingers = build_fingers(&spec, &object)?;
        let p = &spec.planner;
        non_negative("planner.d_min", p.d_min)?;
        positive("planner.regrasp_cost", p.regrasp_cost)?;
        if p.arc_samples > 1000 {
            return Err(SceneError::new(
                "planner.arc_samples",
                "at most 1000 sample points per arc",
            )
            .into());
        }
        let planner = PlannerSettings {
            d_min: p.d_min,
            regrasp_cost: p.regrasp_cost,
            arc_samples: p.arc_samples,
            max_candidates: p.max_candidates,
        };
        let start = build_pose("start.pose", &spec.start)?;
        let goal = build_pose("goal.pose", &spec.goal)?;
        let mut scene = Scene {
            file: None,
            object,
            environment,
            mu_environment: f.environment,
            fmax_environment: spec.limits.environment_normal_force,
            fingers,
            planner,
            states: Vec::new(),
            start,
            goal,
            spec: spec.clone(),
        };
        if spec.state.is_empty() {
            return Err(SceneError::new("state", "the scene needs at least one [[state]]").into());
        }
        let mut names = BTreeSet::new();
        for (i, s) in spec.state.iter().enumerate() {
            if !names.insert(s.name.as_str()) {
                return Err(SceneError::new(
                    format!("state[{i}].name"),
                    format!("duplicate state name `{}`", s.name),
                )
                .into());
            }
            let state = ContactState::from_spec(&scene, i, s)?;
            scene.states.push(state);
        }
        Ok(scene)
    }

    /// Writes the scene back as TOML text.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(&self.spec).expect("a scene spec always serialises")
    }

    /// Finds a state by name.
    pub fn state_index(&self, name: &str) -> Result<usize> {
        self.states
            .iter()
            .position(|s| s.name == name)
            .ok_or_else(|| {
                let names: Vec<_> = self.states.iter().map(|s| s.name.as_str()).collect();
                Error::argument(
                    "state",
                    format!("no state named `{name}` (states: {})", names.join(", ")),
                )
            })
    }

    /// Resolves an environment edge reference: `"name"` for a half-plane, or
    /// `"name.k"` for edge k of a polygon.
    pub fn env_edge(&self, field: &str, reference: &str) -> Result<EnvEdge, SceneError> {
        let (name, index) = split_reference(reference);
        let Some(element) = self.environment.iter().position(|e| e.name == name) else {
            return Err(SceneError::new(
                field,
                format!(
                    "no environment element named `{name}`{}",
                    self.element_names()
                ),
            ));
        };
        match (&self.environment[element].shape, index) {
            (ElementShape::HalfPlane { point, normal, .. }, None) => Ok(EnvEdge {
                element,
                origin: *point,
                normal: *normal,
                length: None,
            }),
            (ElementShape::HalfPlane { .. }, Some(_)) => Err(SceneError::new(
                field,
                format!("`{name}` is a half-plane: name it without an edge index"),
            )),
            (ElementShape::Polygon { .. }, None) => Err(SceneError::new(
                field,
                format!("`{name}` is a polygon: name one of its edges as `{name}.k`"),
            )),
            (ElementShape::Polygon { vertices, .. }, Some(k)) => {
                let k = parse_index(field, name, k, vertices.len(), "edge")?;
                let a = vertices[k];
                let b = vertices[(k + 1) % vertices.len()];
                let normal = right_of((b - a).normalize());
                Ok(EnvEdge {
                    element,
                    origin: a,
                    normal,
                    length: Some((b - a).length()),
                })
            }
        }
    }

    /// Resolves an environment corner reference `"name.k"`.
    pub fn env_vertex(&self, field: &str, reference: &str) -> Result<(usize, Vector), SceneError> {
        let (name, index) = split_reference(reference);
        let Some(element) = self.environment.iter().position(|e| e.name == name) else {
            return Err(SceneError::new(
                field,
                format!(
                    "no environment element named `{name}`{}",
                    self.element_names()
                ),
            ));
        };
        match (&self.environment[element].shape, index) {
            (ElementShape::Polygon { vertices, .. }, Some(k)) => {
                let k = parse_index(field, name, k, vertices.len(), "vertex")?;
                Ok((element, vertices[k]))
            }
            (ElementShape::Polygon { .. }, None) => Err(SceneError::new(
                field,
                format!("name a corner of `{name}` as `{name}.k`"),
            )),
            (ElementShape::HalfPlane { .. }, _) => Err(SceneError::new(
                field,
                format!("`{name}` is a half-plane: it has no corners"),
            )),
        }
    }

    fn element_names(&self) -> String {
        let names: Vec<_> = self
            .environment
            .iter()
            .map(|e| format!("`{}`", e.name))
            .collect();
        format!(" (elements: {})", names.join(", "))
    }

    /// A length scale for geometric tolerances.
    pub fn length_scale(&self) -> Real {
        self.object.size
    }
}

/// Sets `key` (dotted path; numeric segments index arrays) to the TOML `value`.
fn apply_override(table: &mut toml::Table, key: &str, value: &str) -> Result<(), SceneError> {
    let parsed: toml::Table = toml::from_str(&format!("v = {value}")).map_err(|e| {
        SceneError::new(
            key,
            format!("`{value}` is not a TOML value: {}", e.message().trim()),
        )
    })?;
    let parts: Vec<&str> = key.split('.').collect();
    let mut root = toml::Value::Table(std::mem::take(table));
    let done = set_path(&mut root, &parts, parsed["v"].clone());
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    if done {
        Ok(())
    } else {
        Err(SceneError::new(
            key,
            "no such place in the scene to override",
        ))
    }
}

/// Sets the value at `path` below `node`; a missing last key of a table is added.
fn set_path(node: &mut toml::Value, path: &[&str], value: toml::Value) -> bool {
    let Some((head, rest)) = path.split_first() else {
        *node = value;
        return true;
    };
    match node {
        toml::Value::Table(t) if rest.is_empty() => {
            t.insert(head.to_string(), value);
            true
        }
        toml::Value::Table(t) => t.get_mut(*head).is_some_and(|n| set_path(n, rest, value)),
        toml::Value::Array(a) => head
            .parse::<usize>()
            .ok()
            .and_then(|i| a.get_mut(i))
            .is_some_and(|n| set_path(n, rest, value)),
        _ => false,
    }
}

fn split_reference(reference: &str) -> (&str, Option<&str>) {
    match reference.rsplit_once('.') {
        Some((name, k)) => (name, Some(k)),
        None => (reference, None),
    }
}

fn parse_index(
    field: &str,
    name: &str,
    k: &str,
    len: usize,
    what: &str,
) -> Result<usize, SceneError> {
    match k.parse::<usize>() {
        Ok(k) if k < len => Ok(k),
        Ok(k) => Err(SceneError::new(
            field,
            format!(
                "`{name}` has {len} {what}s (0 to {}); {k} does not exist",
                len - 1
            ),
        )),
        Err(_) => Err(SceneError::new(
            field,
            format!("`{k}` is not a {what} index of `{name}`"),
        )),
    }
}

/// Turns a TOML error into a [`SceneError`] with line, column and the table it is in.
fn toml_error(text: &str, e: &toml::de::Error) -> SceneError {
    let mut err = SceneError::new("", suggest_key(e.message().trim()));
    if let Some(span) = e.span() {
        let before = &text[..span.start.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        err.location = Some((line, col));
        // Name the enclosing table, e.g. `[fingers]` or the third `[[state]]`.
        let mut table = String::new();
        let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
        let start = span.start.min(text.len());
        let line_end = text[start..].find('\n').map_or(text.len(), |k| start + k);
        for l in text[..line_end].lines() {
            let l = l.trim();
            if let Some(name) = l.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
                let n = counts.entry(name.trim().to_string()).or_default();
                table = format!("{}[{}]", name.trim(), *n);
                *n += 1;
            } else if let Some(name) = l.strip_prefix('[').and_then(|r| r.split(']').next()) {
                table = name.trim().to_string();
            }
        }
        err.field = table;
    }
    // Name the key on the line the error points at (when it points at a
    // value), and for "missing field `x`" the field itself.
    let mut path: Vec<String> = vec![err.field.clone()];
    if let Some(span) = e.span() {
        let start = span.start.min(text.len());
        let line = text[..start].rsplit('\n').next().unwrap_or("");
        if let Some((key, _)) = line.rsplit_once('=') {
            let key = key.trim().rsplit([',', '{']).next().unwrap_or("").trim();
            if !key.is_empty() && !key.starts_with('[') {
                path.push(key.to_string());
            }
        }
    }
    if let Some(name) = e
        .message()
        .strip_prefix("missing field `")
        .and_then(|r| r.split('`').next())
    {
        path.push(name.to_string());
    }
    path.retain(|p| !p.is_empty());
    err.field = path.join(".");
    err
}

/// Adds the nearest valid key to serde's "unknown field `x`, expected one of
/// `a`, `b`" message.
fn suggest_key(message: &str) -> String {
    let Some(rest) = message.strip_prefix("unknown field `") else {
        return message.to_string();
    };
    let Some((key, expected)) = rest.split_once('`') else {
        return message.to_string();
    };
    let candidates: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
    let nearest = candidates.iter().min_by_key(|c| edit_distance(key, c));
    match nearest {
        Some(n) if edit_distance(key, n) <= key.len().max(2) / 2 + 1 => {
            format!(
                "unknown key `{key}` (did you mean `{n}`?); valid keys: {}",
                candidates.join(", ")
            )
        }
        _ => format!("unknown key `{key}`; valid keys: {}", candidates.join(", ")),
    }
}

/// Levenshtein distance, for key suggestions.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (prev + usize::from(ca != cb))
                .min(row[j] + 1)
                .min(row[j + 1] + 1);
            prev = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

fn finite(field: &str, v: Real) -> Result<Real, SceneError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SceneError::new(
            field,
            format!("must be a finite number, not {v}"),
        ))
    }
}

fn positive(field: &str, v: Real) -> Result<Real, SceneError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(SceneError::new(field, format!("must be positive, not {v}")))
    }
}

fn non_negative(field: &str, v: Real) -> Result<Real, SceneError> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(SceneError::new(
            field,
            format!("must not be negative, not {v}"),
        ))
    }
}

fn points(field: &str, raw: &[[Real; 2]]) -> Result<Vec<Vector>, SceneError> {
    raw.iter()
        .enumerate()
        .map(|(i, p)| {
            finite(&format!("{field}[{i}]"), p[0])?;
            finite(&format!("{field}[{i}]"), p[1])?;
            Ok(vector(p[0], p[1]))
        })
        .collect()
}

/// Checks that `v` is a simple, strictly convex, counter-clockwise polygon.
fn check_convex_polygon(field: &str, v: &[Vector]) -> Result<(), SceneError> {
    let n = v.len();
    if n < 3 {
        return Err(SceneError::new(
            field,
            format!("a polygon needs at least 3 vertices, got {n}"),
        ));
    }
    let scale = v
        .iter()
        .map(|p| p.length())
        .fold(0.0, Real::max)
        .max(1e-300);
    for i in 0..n {
        if (v[(i + 1) % n] - v[i]).length() <= 1e-12 * scale {
            return Err(SceneError::new(
                field,
                format!(
                    "vertices {i} and {} coincide (zero-length edge)",
                    (i + 1) % n
                ),
            ));
        }
    }
    let area: Real = (0..n).map(|i| cross(v[i], v[(i + 1) % n])).sum::<Real>() / 2.0;
    if area.abs() <= 1e-12 * scale * scale {
        return Err(SceneError::new(
            field,
            "the polygon is degenerate (zero area)",
        ));
    }
    // Signed turning at each vertex and the total winding tell clockwise,
    // non-convex and self-intersecting polygons apart.
    let mut turning = 0.0;
    let mut reflex = None;
    let mut collinear = None;
    for i in 0..n {
        let a = v[(i + 1) % n] - v[i];
        let b = v[(i + 2) % n] - v[(i + 1) % n];
        let c = cross(a.normalize(), b.normalize());
        if c.abs() <= 1e-12 {
            collinear.get_or_insert((i + 1) % n);
        } else if (c < 0.0) == (area > 0.0) {
            reflex.get_or_insert((i + 1) % n);
        }
        turning += c.atan2(a.normalize().dot(b.normalize()));
    }
    let winding = (turning / std::f64::consts::TAU).round();
    if winding.abs() != 1.0
        || reflex.is_some() && (turning.abs() - std::f64::consts::TAU).abs() > 1e-6
    {
        return Err(SceneError::new(field, "the polygon is self-intersecting"));
    }
    if area < 0.0 {
        return Err(SceneError::new(
            field,
            "vertices are clockwise; list them counter-clockwise",
        ));
    }
    if let Some(i) = reflex {
        return Err(SceneError::new(
            field,
            format!(
                "the polygon is not convex at vertex {i}; only convex polygons are supported (split an environment polygon into convex elements)"
            ),
        ));
    }
    if let Some(i) = collinear {
        return Err(SceneError::new(
            field,
            format!("vertex {i} lies on the line of its neighbours; remove it"),
        ));
    }
    Ok(())
}

fn build_object(spec: &ObjectSpec) -> Result<Object, SceneError> {
    let vertices = points("object.vertices", &spec.vertices)?;
    check_convex_polygon("object.vertices", &vertices)?;
    positive("object.weight", spec.weight)?;
    let n = vertices.len();
    let (mut area, mut c) = (0.0, vector(0.0, 0.0));
    for i in 0..n {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        let w = cross(a, b);
        area += w / 2.0;
        c += (a + b) * (w / 6.0);
    }
    let centroid = c / area;
    let mut arc_lengths = vec![0.0];
    for i in 0..n {
        let l = (vertices[(i + 1) % n] - vertices[i]).length();
        arc_lengths.push(arc_lengths[i] + l);
    }
    let shape =
        parry2d_f64::shape::ConvexPolygon::from_convex_polyline_unmodified(vertices.clone())
            .ok_or_else(|| SceneError::new("object.vertices", "parry rejected the polygon"))?;
    let size = vertices
        .iter()
        .map(|v| (*v - centroid).length())
        .fold(0.0, Real::max);
    Ok(Object {
        vertices,
        centroid,
        weight: spec.weight,
        arc_lengths,
        shape,
        size,
    })
}

fn build_environment(spec: &[ElementSpec]) -> Result<Vec<Element>, SceneError> {
    if spec.is_empty() {
        return Err(SceneError::new(
            "environment",
            "the scene needs at least one [[environment]] element",
        ));
    }
    let mut names = BTreeSet::new();
    spec.iter()
        .enumerate()
        .map(|(i, e)| {
            let field = format!("environment[{i}]");
            if e.name.is_empty() || e.name.contains('.') {
                return Err(SceneError::new(
                    format!("{field}.name"),
                    "names must be non-empty and contain no `.`",
                ));
            }
            if !names.insert(e.name.as_str()) {
                return Err(SceneError::new(
                    format!("{field}.name"),
                    format!("duplicate element name `{}`", e.name),
                ));
            }
            let shape = match (&e.half_plane, &e.polygon) {
                (Some(h), None) => {
                    let point = points(&format!("{field}.half_plane.point"), &[h.point])?[0];
                    let n = points(&format!("{field}.half_plane.normal"), &[h.normal])?[0];
                    if n.length() <= 1e-300 {
                        return Err(SceneError::new(
                            format!("{field}.half_plane.normal"),
                            "the normal must not be zero",
                        ));
                    }
                    let normal = n.normalize();
                    ElementShape::HalfPlane {
                        point,
                        normal,
                        shape: parry2d_f64::shape::HalfSpace::new(normal),
                    }
                }
                (None, Some(p)) => {
                    let f = format!("{field}.polygon");
                    let vertices = points(&f, p)?;
                    check_convex_polygon(&f, &vertices)?;
                    let shape = parry2d_f64::shape::ConvexPolygon::from_convex_polyline_unmodified(
                        vertices.clone(),
                    )
                    .ok_or_else(|| SceneError::new(&f, "parry rejected the polygon"))?;
                    ElementShape::Polygon { vertices, shape }
                }
                _ => {
                    return Err(SceneError::new(
                        field,
                        "give exactly one of `half_plane` or `polygon`",
                    ));
                }
            };
            Ok(Element {
                name: e.name.clone(),
                shape,
            })
        })
        .collect()
}

fn build_fingers(spec: &SceneSpec, object: &Object) -> Result<FingerSettings, SceneError> {
    let f = &spec.fingers;
    if f.count == 0 || f.count > 8 {
        return Err(SceneError::new(
            "fingers.count",
            format!("between 1 and 8 fingers are supported, not {}", f.count),
        ));
    }
    positive("fingers.radius", f.radius)?;
    non_negative("fingers.max_gap", f.max_gap)?;
    positive("fingers.spacing", f.spacing)?;
    // Disk centres lie on the boundary offset by one radius, a curve of length
    // P + 2πr; N disks that may not overlap need N·2r of it.
    let room = object.perimeter() + std::f64::consts::TAU * f.radius;
    if f.count as Real * 2.0 * f.radius > room {
        return Err(SceneError::new(
            "fingers.radius",
            format!(
                "{} fingers of radius {} cannot fit around the object without overlapping (they need {:.4} of the {:.4} available)",
                f.count,
                f.radius,
                f.count as Real * 2.0 * f.radius,
                room
            ),
        ));
    }
    if f.spacing > object.perimeter() {
        return Err(SceneError::new(
            "fingers.spacing",
            format!(
                "{} is longer than the object's perimeter {}",
                f.spacing,
                object.perimeter()
            ),
        ));
    }
    Ok(FingerSettings {
        count: f.count,
        radius: f.radius,
        max_gap: f.max_gap,
        spacing: f.spacing,
        mu: spec.friction.fingers,
        fmax: spec.limits.finger_normal_force,
    })
}

fn build_pose(field: &str, spec: &PoseSpec) -> Result<Pose, SceneError> {
    for v in spec.pose {
        finite(field, v)?;
    }
    Ok(Pose::from_array(spec.pose))
}
