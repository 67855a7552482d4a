//! Contact states: which object features touch which environment features,
//! the object's coordinates in each state, and the geometry of a configuration.
//!
//! Entry points: [`ContactState::pose`] maps a state's coordinates (θ, slide) to
//! the object's pose, [`ContactState::twist`] gives the pose's rate of change
//! along one coordinate, [`ContactState::environment_contacts`] lists the contact
//! points at a pose, and [`check_geometry`] tests a whole configuration.
//!
//! Every contact constrains the object's position linearly once θ is known, so
//! a state's pose is the solution of a 2×2 linear system: one row per contact
//! (the object point stays on its environment line) plus one for `slide` when
//! it is given.

use std::fmt;

use parry2d_f64::query;
use parry2d_f64::shape::Ball;

use crate::error::SceneError;
use crate::math::{Pose, Real, Rotation, Twist, Vector, right_of, vector};
use crate::scene::{CoordinateSpec, Object, Scene, StateSpec};
use crate::stability::{Contact, ContactKind, Mode};

/// Geometric tolerance relative to the object's size: touching within this is
/// contact, deeper is penetration.
pub const GEOMETRY_TOLERANCE: Real = 1e-6;

/// An environment edge: a half-plane's boundary line or one edge of a polygon.
#[derive(Clone, Copy, Debug)]
pub struct EnvEdge {
    /// Index of the environment element.
    pub element: usize,
    /// Where `slide` is measured from: the half-plane's point, or the polygon
    /// edge's first vertex.
    pub origin: Vector,
    /// Unit outward normal of the environment (pointing into free space).
    pub normal: Vector,
    /// Length of a polygon edge; `None` for a half-plane's infinite line.
    pub length: Option<Real>,
}

impl EnvEdge {
    /// The direction `slide` is measured along: t = (n_y, -n_x). For a polygon
    /// edge from vertex k to k+1 this points from k+1 towards k, so the edge's
    /// points have slide in [-length, 0].
    pub fn tangent(&self) -> Vector {
        right_of(self.normal)
    }

    /// Whether a point at slide `s` lies on the edge, within `tol`.
    fn covers(&self, s: Real, tol: Real) -> bool {
        self.length.is_none_or(|l| s <= tol && s >= -l - tol)
    }
}

/// One contact of a state.
#[derive(Clone, Copy, Debug)]
pub enum StateContact {
    /// Object vertex `vertex` on an environment edge.
    Vertex {
        /// Object vertex index.
        vertex: usize,
        /// The environment edge.
        on: EnvEdge,
    },
    /// Object edge `edge` (vertex j to j+1) lying on an environment edge: a
    /// face contact, represented by the two end points of the overlap.
    Edge {
        /// Object edge index.
        edge: usize,
        /// The environment edge.
        on: EnvEdge,
    },
    /// An environment corner touching object edge `edge`.
    EnvVertex {
        /// Index of the environment element owning the corner.
        element: usize,
        /// The corner, world frame.
        corner: Vector,
        /// Object edge index.
        edge: usize,
    },
}

/// A coordinate of a state's object configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Coordinate {
    /// Sampled on a lattice.
    Range(Range),
    /// Held at one value.
    Fixed(Real),
    /// Fixed by the contacts (θ of a face contact); holds that value.
    Determined(Real),
    /// Not given: the contacts determine it through the others (never θ).
    Unused,
}

impl Coordinate {
    /// The number of lattice values (1 unless a range).
    pub fn count(&self) -> usize {
        match self {
            Coordinate::Range(r) => r.count,
            _ => 1,
        }
    }

    /// The k-th lattice value, or the fixed value.
    pub fn value(&self, k: usize) -> Option<Real> {
        match self {
            Coordinate::Range(r) => Some(r.value(k)),
            Coordinate::Fixed(v) | Coordinate::Determined(v) => Some(*v),
            Coordinate::Unused => None,
        }
    }
}

/// Lattice values `from + k*step`, k = 0 .. count-1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// First value.
    pub from: Real,
    /// Signed step.
    pub step: Real,
    /// Number of values.
    pub count: usize,
}

impl Range {
    /// The k-th value, computed from `from` and `step` alone so that states
    /// sharing a configuration give bit-identical values.
    pub fn value(&self, k: usize) -> Real {
        self.from + k as Real * self.step
    }
}

/// A coordinate axis of a state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Axis {
    /// The object's orientation θ, degrees.
    Theta,
    /// The first contact's position along its environment edge.
    Slide,
}

impl Axis {
    /// The axis' name in files and reports.
    pub fn name(&self) -> &'static str {
        match self {
            Axis::Theta => "theta",
            Axis::Slide => "slide",
        }
    }
}

/// Values of a state's given coordinates (θ in degrees). `theta` always holds
/// a value once resolved; `slide` is `None` where the state does not use it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coords {
    /// θ, degrees.
    pub theta: Real,
    /// slide, length units.
    pub slide: Option<Real>,
}

impl Coords {
    /// The value along `axis`.
    pub fn get(&self, axis: Axis) -> Real {
        match axis {
            Axis::Theta => self.theta,
            Axis::Slide => self.slide.unwrap_or(0.0),
        }
    }

    /// Linear interpolation `self + s (other - self)`.
    pub fn lerp(&self, other: &Coords, s: Real) -> Coords {
        Coords {
            theta: self.theta + s * (other.theta - self.theta),
            slide: self.slide.zip(other.slide).map(|(a, b)| a + s * (b - a)),
        }
    }
}

/// A contact state: its contacts and the lattice of its object coordinates.
#[derive(Clone, Debug)]
pub struct ContactState {
    /// Name in the scene file.
    pub name: String,
    /// The state's contacts, in file order.
    pub contacts: Vec<StateContact>,
    /// θ, degrees.
    pub theta: Coordinate,
    /// slide.
    pub slide: Coordinate,
}

impl ContactState {
    /// Builds state `index` of a scene whose object and environment are already checked.
    pub fn from_spec(scene: &Scene, index: usize, spec: &StateSpec) -> Result<Self, SceneError> {
        let field = format!("state[{index}]");
        if spec.contacts.is_empty() {
            return Err(SceneError::new(
                format!("{field}.contacts"),
                "a state needs at least one contact",
            ));
        }
        let n = scene.object.edge_count();
        let mut contacts = Vec::new();
        for (c, cs) in spec.contacts.iter().enumerate() {
            let f = format!("{field}.contacts[{c}]");
            let index_in = |what: &str, i: usize| {
                if i < n {
                    Ok(i)
                } else {
                    Err(SceneError::new(
                        format!("{f}.{what}"),
                        format!(
                            "the object has {n} {what}s (0 to {}); {i} does not exist",
                            n - 1
                        ),
                    ))
                }
            };
            let contact = match (cs.vertex, cs.edge, &cs.on, &cs.env_vertex, cs.on_edge) {
                (Some(v), None, Some(on), None, None) => StateContact::Vertex {
                    vertex: index_in("vertex", v)?,
                    on: scene.env_edge(&format!("{f}.on"), on)?,
                },
                (None, Some(e), Some(on), None, None) => StateContact::Edge {
                    edge: index_in("edge", e)?,
                    on: scene.env_edge(&format!("{f}.on"), on)?,
                },
                (None, None, None, Some(ev), Some(e)) => {
                    let (element, corner) = scene.env_vertex(&format!("{f}.env_vertex"), ev)?;
                    StateContact::EnvVertex {
                        element,
                        corner,
                        edge: index_in("on_edge", e)?,
                    }
                }
                _ => {
                    return Err(SceneError::new(
                        f,
                        "a contact is `{ vertex = i, on = ENV }`, `{ edge = j, on = ENV }` or `{ env_vertex = \"name.k\", on_edge = j }`",
                    ));
                }
            };
            contacts.push(contact);
        }

        // θ: fixed by the first face contact, or given.
        let mut face_theta = None;
        for (c, contact) in contacts.iter().enumerate() {
            if let StateContact::Edge { edge, on } = contact {
                let t = face_angle(&scene.object, *edge, on);
                match face_theta {
                    None => face_theta = Some(t),
                    Some(t0) if angle_close(t0, t) => {}
                    Some(t0) => {
                        return Err(SceneError::new(
                            format!("{field}.contacts[{c}]"),
                            format!(
                                "this face contact needs θ = {t:.6}°, but an earlier one fixes θ = {t0:.6}°"
                            ),
                        ));
                    }
                }
            }
        }
        let theta = match (face_theta, &spec.theta) {
            (Some(_), Some(_)) => {
                return Err(SceneError::new(
                    format!("{field}.theta"),
                    "a face contact (`edge = ...`) already fixes θ: omit `theta`",
                ));
            }
            (Some(t), None) => Coordinate::Determined(t),
            (None, None) => {
                return Err(SceneError::new(
                    format!("{field}.theta"),
                    "no face contact fixes the orientation: give `theta` as a range or a value (degrees)",
                ));
            }
            (None, Some(t)) => coordinate(&format!("{field}.theta"), t)?,
        };
        let slide = match &spec.slide {
            Some(s) => coordinate(&format!("{field}.slide"), s)?,
            None => Coordinate::Unused,
        };

        // Position: one row per contact plus one for slide must make two.
        let rows = contacts.len() + usize::from(slide != Coordinate::Unused);
        if rows < 2 {
            return Err(SceneError::new(
                format!("{field}.slide"),
                "the contacts leave the object's position free along their edge: give `slide` as a range or a value",
            ));
        }
        if rows > 2 {
            return Err(if slide != Coordinate::Unused {
                SceneError::new(
                    format!("{field}.slide"),
                    "the contacts already fix the object's position: omit `slide`",
                )
            } else {
                SceneError::new(
                    format!("{field}.contacts"),
                    format!(
                        "{} contacts over-constrain the object's position (at most two point constraints, or one face and one point)",
                        contacts.len()
                    ),
                )
            });
        }
        let state = ContactState {
            name: spec.name.clone(),
            contacts,
            theta,
            slide,
        };
        let q = state.lattice_coords(0);
        if state.pose(&scene.object, &q).is_none() {
            return Err(SceneError::new(
                format!("{field}.contacts"),
                "the contacts and `slide` do not determine the object's position (their lines are parallel)",
            ));
        }
        Ok(state)
    }

    /// The coordinates sampled on a lattice, in lattice order (θ outer).
    pub fn axes(&self) -> Vec<Axis> {
        let mut axes = Vec::new();
        if let Coordinate::Range(_) = self.theta {
            axes.push(Axis::Theta);
        }
        if let Coordinate::Range(_) = self.slide {
            axes.push(Axis::Slide);
        }
        axes
    }

    /// The coordinate along `axis`.
    pub fn coordinate(&self, axis: Axis) -> &Coordinate {
        match axis {
            Axis::Theta => &self.theta,
            Axis::Slide => &self.slide,
        }
    }

    /// Degrees of freedom of the object in this state (coordinates given as a
    /// range or a value).
    pub fn degrees_of_freedom(&self) -> usize {
        [self.theta, self.slide]
            .iter()
            .filter(|c| matches!(c, Coordinate::Range(_) | Coordinate::Fixed(_)))
            .count()
    }

    /// Number of object lattice points.
    pub fn lattice_size(&self) -> usize {
        self.theta.count() * self.slide.count()
    }

    /// Lattice index of `(k_theta, k_slide)`.
    pub fn lattice_index(&self, k_theta: usize, k_slide: usize) -> usize {
        k_theta * self.slide.count() + k_slide
    }

    /// `(k_theta, k_slide)` of a lattice index.
    pub fn lattice_position(&self, index: usize) -> (usize, usize) {
        (index / self.slide.count(), index % self.slide.count())
    }

    /// The lattice neighbour of `index` one step along `axis`, forwards or backwards.
    pub fn neighbour(&self, index: usize, axis: Axis, forward: bool) -> Option<usize> {
        let (kt, ks) = self.lattice_position(index);
        let (k, count) = match axis {
            Axis::Theta => (kt, self.theta.count()),
            Axis::Slide => (ks, self.slide.count()),
        };
        let k = if forward {
            (k + 1 < count).then_some(k + 1)?
        } else {
            k.checked_sub(1)?
        };
        Some(match axis {
            Axis::Theta => self.lattice_index(k, ks),
            Axis::Slide => self.lattice_index(kt, k),
        })
    }

    /// The coordinates of lattice point `index`.
    pub fn lattice_coords(&self, index: usize) -> Coords {
        let (kt, ks) = self.lattice_position(index);
        Coords {
            theta: self.theta.value(kt).expect("θ always has a value"),
            slide: self.slide.value(ks),
        }
    }

    /// Coordinates from user-given values, checking that exactly the state's
    /// given coordinates are present. Fixed coordinates may be omitted.
    pub fn coords_from(&self, theta: Option<Real>, slide: Option<Real>) -> Result<Coords, String> {
        let pick = |name: &str, c: &Coordinate, v: Option<Real>| -> Result<Option<Real>, String> {
            match (c, v) {
                (Coordinate::Range(_), Some(v)) => Ok(Some(v)),
                (Coordinate::Range(_), None) => {
                    Err(format!("state `{}` needs `{name}`", self.name))
                }
                (Coordinate::Fixed(f), None) => Ok(Some(*f)),
                (Coordinate::Fixed(f), Some(v)) if v == *f => Ok(Some(v)),
                (Coordinate::Fixed(f), Some(v)) => Err(format!(
                    "state `{}` holds `{name}` at {f}; {v} is not in the state",
                    self.name
                )),
                (Coordinate::Determined(f), None) => Ok(Some(*f)),
                (Coordinate::Determined(f), Some(_)) => Err(format!(
                    "in state `{}` the contacts fix `{name}` at {f}: omit it",
                    self.name
                )),
                (Coordinate::Unused, None) => Ok(None),
                (Coordinate::Unused, Some(_)) => {
                    Err(format!("state `{}` has no `{name}` coordinate", self.name))
                }
            }
        };
        let theta = pick("theta", &self.theta, theta)?.expect("θ always has a value");
        let slide = pick("slide", &self.slide, slide)?;
        Ok(Coords { theta, slide })
    }

    /// The rows `a · x = b` that fix the object frame's origin x at orientation θ,
    /// with their derivatives: for each row `(a, b, a', b')` where ' is d/dθ
    /// (per radian) and `b_s` the derivative of b with respect to slide.
    fn rows(&self, object: &Object, q: &Coords, r: &Rotation) -> Vec<Row> {
        let mut rows: Vec<Row> = self
            .contacts
            .iter()
            .map(|c| match c {
                StateContact::Vertex { vertex: i, on } | StateContact::Edge { edge: i, on } => {
                    // n · (R p + x - a) = 0
                    let p = object.vertex(*i);
                    Row {
                        a: on.normal,
                        b: on.normal.dot(on.origin) - on.normal.dot(r.apply(p)),
                        da: vector(0.0, 0.0),
                        db: -on.normal.dot(r.derivative(p)),
                        db_slide: 0.0,
                    }
                }
                StateContact::EnvVertex { corner, edge, .. } => {
                    // (R m) · (c - R v_j - x) = 0, m the edge's outward normal.
                    let m = object.edge_normal(*edge);
                    let rm = r.apply(m);
                    Row {
                        a: rm,
                        b: rm.dot(*corner) - m.dot(object.vertex(*edge)),
                        da: r.derivative(m),
                        db: r.derivative(m).dot(*corner),
                        db_slide: 0.0,
                    }
                }
            })
            .collect();
        if let Some(s) = q.slide {
            rows.push(match &self.contacts[0] {
                StateContact::Vertex { vertex: i, on } | StateContact::Edge { edge: i, on } => {
                    // t · (R p + x - a) = s
                    let t = on.tangent();
                    let p = object.vertex(*i);
                    Row {
                        a: t,
                        b: s + t.dot(on.origin) - t.dot(r.apply(p)),
                        da: vector(0.0, 0.0),
                        db: -t.dot(r.derivative(p)),
                        db_slide: 1.0,
                    }
                }
                StateContact::EnvVertex { corner, edge, .. } => {
                    // s = l · (Rᵀ (c - x) - v_j): the corner's distance along edge j from vertex j.
                    let l = object.edge_direction(*edge);
                    let rl = r.apply(l);
                    Row {
                        a: rl,
                        b: rl.dot(*corner) - l.dot(object.vertex(*edge)) - s,
                        da: r.derivative(l),
                        db: r.derivative(l).dot(*corner),
                        db_slide: -1.0,
                    }
                }
            });
        }
        rows
    }

    /// The object's pose at coordinates `q`, or `None` where the contacts do
    /// not determine it.
    pub fn pose(&self, object: &Object, q: &Coords) -> Option<Pose> {
        let r = Rotation::from_degrees(q.theta);
        let rows = self.rows(object, q, &r);
        let x = solve2(rows[0].a, rows[1].a, rows[0].b, rows[1].b)?;
        Some(Pose {
            position: x,
            theta_deg: q.theta,
        })
    }

    /// The rate of change of the pose along `axis` at `pose` (per degree for θ,
    /// per length unit for slide).
    pub fn twist(&self, object: &Object, q: &Coords, pose: &Pose, axis: Axis) -> Twist {
        let r = Rotation::from_degrees(q.theta);
        let rows = self.rows(object, q, &r);
        let x = pose.position;
        // Differentiate a · x = b: a · ẋ = ḃ - ȧ · x.
        let rhs = |row: &Row| match axis {
            Axis::Theta => row.db - row.da.dot(x),
            Axis::Slide => row.db_slide,
        };
        let v =
            solve2(rows[0].a, rows[1].a, rhs(&rows[0]), rhs(&rows[1])).unwrap_or(vector(0.0, 0.0));
        match axis {
            Axis::Theta => Twist {
                linear: v,
                angular: 1.0,
            }
            .scaled(1f64.to_radians()),
            Axis::Slide => Twist {
                linear: v,
                angular: 0.0,
            },
        }
    }

    /// The environment contact points at `pose`, with their contact normals
    /// (the object's inward normal) and, under the object velocity `twist`,
    /// whether each slides. Fails when a contact falls off its environment edge.
    pub fn environment_contacts(
        &self,
        scene: &Scene,
        pose: &Pose,
        twist: Option<&Twist>,
    ) -> Result<Vec<Contact>, GeometryFault> {
        let object = &scene.object;
        let tol = GEOMETRY_TOLERANCE * object.size;
        let r = pose.rotation();
        let mut out = Vec::with_capacity(self.contacts.len() + 1);
        for (c, contact) in self.contacts.iter().enumerate() {
            match contact {
                StateContact::Vertex { vertex, on } => {
                    let p = pose.transform_point(object.vertex(*vertex));
                    if !on.covers(on.tangent().dot(p - on.origin), tol) {
                        return Err(GeometryFault::OffEdge { contact: c });
                    }
                    out.push(environment_contact(
                        scene, on.element, p, on.normal, pose, twist,
                    ));
                }
                StateContact::Edge { edge, on } => {
                    let t = on.tangent();
                    let a = t.dot(pose.transform_point(object.vertex(*edge)) - on.origin);
                    let b = t.dot(pose.transform_point(object.vertex(*edge + 1)) - on.origin);
                    let (mut lo, mut hi) = (a.min(b), a.max(b));
                    if let Some(l) = on.length {
                        lo = lo.max(-l);
                        hi = hi.min(0.0);
                    }
                    if hi - lo <= tol {
                        return Err(GeometryFault::OffEdge { contact: c });
                    }
                    for s in [lo, hi] {
                        let p = on.origin + t * s;
                        out.push(environment_contact(
                            scene, on.element, p, on.normal, pose, twist,
                        ));
                    }
                }
                StateContact::EnvVertex {
                    element,
                    corner,
                    edge,
                } => {
                    let v = pose.transform_point(object.vertex(*edge));
                    let s = r.apply(object.edge_direction(*edge)).dot(*corner - v);
                    if s < -tol || s > object.edge_length(*edge) + tol {
                        return Err(GeometryFault::OffEdge { contact: c });
                    }
                    let inward = -r.apply(object.edge_normal(*edge));
                    out.push(environment_contact(
                        scene, *element, *corner, inward, pose, twist,
                    ));
                }
            }
        }
        Ok(out)
    }
}

/// One linear row of the position system (see [`ContactState::pose`]).
struct Row {
    a: Vector,
    b: Real,
    da: Vector,
    db: Real,
    db_slide: Real,
}

/// Solves `[a0; a1] x = [b0; b1]`, or `None` when the rows are parallel.
fn solve2(a0: Vector, a1: Vector, b0: Real, b1: Real) -> Option<Vector> {
    let det = a0.x * a1.y - a0.y * a1.x;
    if det.abs() <= 1e-9 * a0.length() * a1.length() {
        return None;
    }
    Some(vector(
        (b0 * a1.y - b1 * a0.y) / det,
        (a0.x * b1 - a1.x * b0) / det,
    ))
}

/// θ (degrees) at which object edge `edge` lies flat on `on`: R n_edge = -n_env.
fn face_angle(object: &Object, edge: usize, on: &EnvEdge) -> Real {
    let m = object.edge_normal(edge);
    let want = -on.normal;
    let t = (want.y.atan2(want.x) - m.y.atan2(m.x)).to_degrees();
    // Snap to the nearest multiple of 1e-9° so exact angles stay exact.
    let t = (t + 180.0).rem_euclid(360.0) - 180.0;
    let snapped = (t * 1e9).round() / 1e9;
    if snapped == -180.0 { 180.0 } else { snapped }
}

fn angle_close(a: Real, b: Real) -> bool {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d) < 1e-7
}

fn coordinate(field: &str, spec: &CoordinateSpec) -> Result<Coordinate, SceneError> {
    match spec {
        CoordinateSpec::Fixed(v) if v.is_finite() => Ok(Coordinate::Fixed(*v)),
        CoordinateSpec::Fixed(v) => Err(SceneError::new(
            field,
            format!("must be a finite number, not {v}"),
        )),
        CoordinateSpec::Range(r) => {
            for (name, v) in [("from", r.from), ("to", r.to), ("step", r.step)] {
                if !v.is_finite() {
                    return Err(SceneError::new(
                        format!("{field}.{name}"),
                        format!("must be a finite number, not {v}"),
                    ));
                }
            }
            if r.step == 0.0 {
                return Err(SceneError::new(format!("{field}.step"), "must not be zero"));
            }
            let k = (r.to - r.from) / r.step;
            if k < -1e-9 {
                return Err(SceneError::new(
                    format!("{field}.step"),
                    format!(
                        "step {} points away from `to` = {} (from {}): flip its sign",
                        r.step, r.to, r.from
                    ),
                ));
            }
            let n = k.round();
            if (n - k).abs() > 1e-6 {
                return Err(SceneError::new(
                    field,
                    format!(
                        "the range does not reach its end: {} + k*{} never equals {} (k = {k:.4}); adjust `to` or `step`",
                        r.from, r.step, r.to
                    ),
                ));
            }
            if n >= 1e7 {
                return Err(SceneError::new(
                    field,
                    format!("{n} lattice values is too many"),
                ));
            }
            Ok(Coordinate::Range(Range {
                from: r.from,
                step: r.step,
                count: n as usize + 1,
            }))
        }
    }
}

fn environment_contact(
    scene: &Scene,
    element: usize,
    point: Vector,
    normal: Vector,
    pose: &Pose,
    twist: Option<&Twist>,
) -> Contact {
    // Friction opposes the object's velocity relative to the environment at
    // the contact point: σ = -sign(v · t) in the contact's local frame.
    let mode = match twist {
        Some(tw) => {
            let v = tw.velocity_at(pose.position, point);
            let vt = right_of(normal).dot(v);
            let scale = tw.linear.length() + tw.angular.abs() * scene.object.size;
            if vt.abs() > 1e-9 * scale {
                Mode::Slide {
                    sigma: -vt.signum(),
                }
            } else {
                Mode::Stick
            }
        }
        None => Mode::Stick,
    };
    Contact {
        kind: ContactKind::Environment { element },
        point,
        normal,
        mu: scene.mu_environment,
        fmax: scene.fmax_environment,
        mode,
    }
}

/// A finger's place on the object boundary, object frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerPoint {
    /// Arc length from vertex 0, counter-clockwise, in [0, perimeter).
    pub u: Real,
    /// The edge it is on.
    pub edge: usize,
    /// The boundary point, object frame.
    pub point: Vector,
    /// The edge's outward unit normal, object frame.
    pub normal: Vector,
}

impl FingerPoint {
    /// The finger at arc length `u` (taken modulo the perimeter), or `None` when
    /// `u` is within `tol` of a vertex, where the normal is undefined.
    pub fn at(object: &Object, u: Real) -> Option<FingerPoint> {
        let u = u.rem_euclid(object.perimeter());
        let tol = GEOMETRY_TOLERANCE * object.size;
        let edge = object
            .arc_lengths
            .partition_point(|&s| s <= u)
            .saturating_sub(1)
            .min(object.edge_count() - 1);
        let along = u - object.arc_lengths[edge];
        if along <= tol || object.edge_length(edge) - along <= tol {
            return None;
        }
        let point = object.vertex(edge) + object.edge_direction(edge) * along;
        Some(FingerPoint {
            u,
            edge,
            point,
            normal: object.edge_normal(edge),
        })
    }

    /// The boundary point and the disk centre in the world at `pose`.
    pub fn placed(&self, pose: &Pose, radius: Real) -> PlacedFinger {
        let r = pose.rotation();
        let point = pose.transform_point(self.point);
        let outward = r.apply(self.normal);
        PlacedFinger {
            point,
            center: point + outward * radius,
            inward: -outward,
        }
    }
}

/// A finger in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacedFinger {
    /// Contact point on the object boundary.
    pub point: Vector,
    /// Centre of the finger disk (one radius along the outward normal).
    pub center: Vector,
    /// The object's inward unit normal at the contact.
    pub inward: Vector,
}

impl PlacedFinger {
    /// The finger's contact for the stability LP (fingers never slide on the object).
    pub fn contact(&self, index: usize, scene: &Scene) -> Contact {
        Contact {
            kind: ContactKind::Finger { index },
            point: self.point,
            normal: self.inward,
            mu: scene.fingers.mu,
            fmax: scene.fingers.fmax,
            mode: Mode::Stick,
        }
    }
}

/// Why a configuration's geometry is invalid.
#[derive(Clone, Debug, PartialEq)]
pub enum GeometryFault {
    /// The contacts do not determine the pose.
    Undetermined,
    /// Contact `contact` of the state falls off the end of its environment edge.
    OffEdge {
        /// Index in the state's contacts.
        contact: usize,
    },
    /// The object penetrates an environment element.
    ObjectPenetrates {
        /// Element index.
        element: usize,
        /// Depth.
        depth: Real,
    },
    /// A finger sits on a vertex.
    FingerOnVertex {
        /// Finger index.
        finger: usize,
    },
    /// A finger disk penetrates an environment element.
    FingerPenetrates {
        /// Finger index.
        finger: usize,
        /// Element index.
        element: usize,
    },
    /// Two finger disks overlap.
    FingersOverlap {
        /// First finger.
        a: usize,
        /// Second finger.
        b: usize,
    },
    /// Two finger disks are further apart than `max_gap`.
    FingersTooFar {
        /// First finger.
        a: usize,
        /// Second finger.
        b: usize,
    },
}

impl GeometryFault {
    /// A sentence for reports, with element names from `scene`.
    pub fn describe(&self, scene: &Scene) -> String {
        let name = |e: &usize| scene.environment[*e].name.as_str();
        match self {
            GeometryFault::Undetermined => {
                "the contacts do not determine the object's position".into()
            }
            GeometryFault::OffEdge { contact } => {
                format!("contact {contact} falls off the end of its environment edge")
            }
            GeometryFault::ObjectPenetrates { element, depth } => {
                format!("the object penetrates `{}` by {depth:.3e}", name(element))
            }
            GeometryFault::FingerOnVertex { finger } => {
                format!("finger {finger} sits on a vertex, where the normal is undefined")
            }
            GeometryFault::FingerPenetrates { finger, element } => {
                format!("finger {finger} penetrates `{}`", name(element))
            }
            GeometryFault::FingersOverlap { a, b } => format!("fingers {a} and {b} overlap"),
            GeometryFault::FingersTooFar { a, b } => {
                format!(
                    "fingers {a} and {b} are more than max_gap = {} apart",
                    scene.fingers.max_gap
                )
            }
        }
    }
}

impl fmt::Display for GeometryFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{self:?}")
    }
}

/// Whether the object at `pose` penetrates the environment (parry
/// `query::contact`, whose negative distance is the penetration depth).
///
/// The environment shape always comes first: parry 0.31 returns a wrong depth
/// for `contact(shape, half-space)` (it applies the pose the wrong way round),
/// while `contact(half-space, shape)` is right; `tests::halfspace_order` pins it.
pub fn check_object(scene: &Scene, pose: &Pose) -> Result<(), GeometryFault> {
    let tol = GEOMETRY_TOLERANCE * scene.object.size;
    let pos = pose.to_parry();
    for (element, e) in scene.environment.iter().enumerate() {
        let (shape, epos) = e.collider();
        if let Ok(Some(c)) = query::contact(&epos, shape, &pos, &scene.object.shape, 0.0)
            && c.dist < -tol
        {
            return Err(GeometryFault::ObjectPenetrates {
                element,
                depth: -c.dist,
            });
        }
    }
    Ok(())
}

/// Whether finger `index`'s disk penetrates the environment. The disk cannot
/// penetrate the object: it touches a convex polygon from outside its edge.
pub fn check_finger(
    scene: &Scene,
    index: usize,
    finger: &PlacedFinger,
) -> Result<(), GeometryFault> {
    let tol = GEOMETRY_TOLERANCE * scene.object.size;
    let ball = Ball::new(scene.fingers.radius);
    let pos = parry2d_f64::math::Pose::from_translation(finger.center);
    for (element, e) in scene.environment.iter().enumerate() {
        let (shape, epos) = e.collider();
        if let Ok(Some(c)) = query::contact(&epos, shape, &pos, &ball, 0.0)
            && c.dist < -tol
        {
            return Err(GeometryFault::FingerPenetrates {
                finger: index,
                element,
            });
        }
    }
    Ok(())
}

/// Whether two finger disks neither overlap nor stand more than `max_gap` apart.
pub fn check_finger_pair(
    scene: &Scene,
    a: (usize, &PlacedFinger),
    b: (usize, &PlacedFinger),
) -> Result<(), GeometryFault> {
    let tol = GEOMETRY_TOLERANCE * scene.object.size;
    let ball = Ball::new(scene.fingers.radius);
    let pa = parry2d_f64::math::Pose::from_translation(a.1.center);
    let pb = parry2d_f64::math::Pose::from_translation(b.1.center);
    match query::contact(&pa, &ball, &pb, &ball, scene.fingers.max_gap + tol) {
        Ok(Some(c)) if c.dist < -tol => Err(GeometryFault::FingersOverlap { a: a.0, b: b.0 }),
        Ok(Some(_)) => Ok(()),
        _ => Err(GeometryFault::FingersTooFar { a: a.0, b: b.0 }),
    }
}

/// Checks a whole configuration: the object against the environment, each
/// finger against the environment, and every pair of fingers.
pub fn check_geometry(
    scene: &Scene,
    pose: &Pose,
    fingers: &[PlacedFinger],
) -> Result<(), GeometryFault> {
    check_object(scene, pose)?;
    for (i, f) in fingers.iter().enumerate() {
        check_finger(scene, i, f)?;
    }
    for i in 0..fingers.len() {
        for j in i + 1..fingers.len() {
            check_finger_pair(scene, (i, &fingers[i]), (j, &fingers[j]))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halfspace_order() {
        // A 4 x 2 box resting on the floor touches it; 0.5 lower it penetrates by 0.5.
        let poly = parry2d_f64::shape::ConvexPolygon::from_convex_polyline_unmodified(vec![
            vector(-2.0, -1.0),
            vector(2.0, -1.0),
            vector(2.0, 1.0),
            vector(-2.0, 1.0),
        ])
        .unwrap();
        let floor = parry2d_f64::shape::HalfSpace::new(vector(0.0, 1.0));
        let id = parry2d_f64::math::Pose::identity();
        for (y, depth) in [(1.0, 0.0), (0.5, 0.5)] {
            let at = parry2d_f64::math::Pose::translation(0.0, y);
            let right = query::contact(&id, &floor, &at, &poly, 0.0)
                .unwrap()
                .unwrap();
            assert!((right.dist + depth).abs() < 1e-12, "{right:?}");
            // The other order is wrong in parry 0.31 (depth 2 for a resting box); if
            // this starts to fail, parry is fixed and the order no longer matters.
            let wrong = query::contact(&at, &poly, &id, &floor, 0.0)
                .unwrap()
                .unwrap();
            assert!((wrong.dist + depth).abs() > 0.4, "{wrong:?}");
        }
    }
}
