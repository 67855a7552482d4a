//! A contact state's coordinates and the object's pose in it.
//!
//! Entry points: [`ContactState::pose`] maps a state's coordinates (θ, slide) to
//! the object's pose, [`ContactState::twist`] gives the pose's rate of change
//! along one coordinate, [`ContactState::environment_contacts`] lists the contact
//! points at a pose.
//!
//! Every contact constrains the object's position linearly once θ is known, so
//! a state's pose is the solution of a 2×2 linear system: one row per contact
//! (the object point stays on its environment line) plus one for `slide` when
//! it is given.

use super::geometry::{GEOMETRY_TOLERANCE, GeometryFault};
use crate::math::{Pose, Real, Rotation, Twist, Vector, right_of, vector};
use crate::stability::{Contact, Mode};
use crate::world::{Object, World};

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
    /// The slides of the edge's points: `[-length, 0]` for a polygon edge,
    /// unbounded for a half-plane's line, and the exposed part of either when
    /// other elements cover the rest (generated states).
    pub lo: Real,
    /// See `lo`.
    pub hi: Real,
}

impl EnvEdge {
    /// The direction `slide` is measured along: t = (n_y, -n_x). For a polygon
    /// edge from vertex k to k+1 this points from k+1 towards k, so the edge's
    /// points have slide in [-length, 0].
    pub fn tangent(&self) -> Vector {
        right_of(self.normal)
    }

    /// Whether a point at slide `s` lies on the edge, within `tol`.
    pub(crate) fn covers(&self, s: Real, tol: Real) -> bool {
        s >= self.lo - tol && s <= self.hi + tol
    }

    /// The slide of world point `p` along the edge's line.
    pub fn slide_of(&self, p: Vector) -> Real {
        self.tangent().dot(p - self.origin)
    }

    /// The signed distance of world point `p` from the edge's line (positive
    /// on the free side).
    pub fn height_of(&self, p: Vector) -> Real {
        self.normal.dot(p - self.origin)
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
    /// Generated: sampled from `from` to `to` on the multiples of `step`,
    /// with both ends and the values where the state meets others.
    Sampled {
        /// Least value.
        from: Real,
        /// Greatest value.
        to: Real,
        /// Grid spacing.
        step: Real,
    },
    /// Not given: the contacts determine it through the others (never θ).
    Unused,
}

impl Coordinate {
    /// Whether the coordinate is sampled on a lattice.
    pub fn is_sampled(&self) -> bool {
        matches!(self, Coordinate::Range(_) | Coordinate::Sampled { .. })
    }

    /// The least and greatest lattice values, or the fixed value twice.
    pub fn span(&self) -> Option<(Real, Real)> {
        match self {
            Coordinate::Range(r) => {
                let (a, b) = (r.value(0), r.value(r.count - 1));
                Some((a.min(b), a.max(b)))
            }
            Coordinate::Sampled { from, to, .. } => Some((*from, *to)),
            Coordinate::Fixed(v) | Coordinate::Determined(v) => Some((*v, *v)),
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

/// The object lattice of a state: its points in rows of equal θ.
///
/// A hand-written state's lattice is the product of its ranges. A generated
/// state's rows share the grid values of its slide range, and each row may
/// hold more values where other states' configurations or the start and goal
/// meet it (see [`crate::states`]). Within a row the slides are monotone, and
/// the rows are monotone in θ.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StateLattice {
    points: Vec<Coords>,
    /// Row r is `points[rows[r] .. rows[r + 1]]`.
    rows: Vec<usize>,
    /// Rows without slide arcs (see [`StateLattice::hold_slide`]).
    held: Vec<usize>,
}

impl StateLattice {
    /// The product of `thetas` (outer) and `slides` (inner; `None`: no slide).
    pub fn product(thetas: &[Real], slides: Option<&[Real]>) -> Self {
        Self::from_rows(thetas.iter().map(|&t| (t, slides.map(|s| s.to_vec()))))
    }

    /// Rows of `(θ, slides)`; `None` slides for a state without a slide
    /// coordinate (one point per row).
    pub fn from_rows(rows: impl IntoIterator<Item = (Real, Option<Vec<Real>>)>) -> Self {
        let mut out = StateLattice {
            points: Vec::new(),
            rows: vec![0],
            held: Vec::new(),
        };
        for (theta, slides) in rows {
            match slides {
                Some(slides) => out.points.extend(slides.into_iter().map(|s| Coords {
                    theta,
                    slide: Some(s),
                })),
                None => out.points.push(Coords { theta, slide: None }),
            }
            out.rows.push(out.points.len());
        }
        out
    }

    /// Takes the slide arcs out of row `r`: its points join other rows and
    /// states, but the object does not slide along it. A generated 2-DOF
    /// state does so in its rows where an object edge lies flush, whose
    /// configurations belong to that face's state, which slides with both of
    /// the face's contacts.
    pub fn hold_slide(&mut self, r: usize) {
        if let Err(k) = self.held.binary_search(&r) {
            self.held.insert(k, r);
        }
    }

    /// Whether row `r` has no slide arcs.
    pub fn is_held(&self, r: usize) -> bool {
        self.held.binary_search(&r).is_ok()
    }

    /// The points, row by row.
    pub fn points(&self) -> &[Coords] {
        &self.points
    }

    /// Number of rows (θ values).
    pub fn row_count(&self) -> usize {
        self.rows.len() - 1
    }

    /// The points of row `r`.
    pub fn row(&self, r: usize) -> &[Coords] {
        &self.points[self.rows[r]..self.rows[r + 1]]
    }

    /// The row of point `index`.
    fn row_of(&self, index: usize) -> usize {
        self.rows.partition_point(|&start| start <= index) - 1
    }

    /// The point of row `r` whose slide is exactly `slide`.
    fn find_in_row(&self, r: usize, slide: Option<Real>) -> Option<usize> {
        let row = self.row(r);
        let k = match slide {
            None => (!row.is_empty()).then_some(0)?,
            Some(s) => {
                let first = row.first()?.slide?;
                let last = row.last()?.slide?;
                let k = if first <= last {
                    row.partition_point(|c| c.slide.is_some_and(|x| x < s))
                } else {
                    row.partition_point(|c| c.slide.is_some_and(|x| x > s))
                };
                (row.get(k)?.slide == Some(s)).then_some(k)?
            }
        };
        Some(self.rows[r] + k)
    }
}

/// A contact state: its contacts and the lattice of its object coordinates.
#[derive(Clone, Debug)]
pub struct ContactState {
    pub(crate) name: String,
    pub(crate) contacts: Vec<StateContact>,
    pub(crate) theta: Coordinate,
    pub(crate) slide: Coordinate,
    pub(crate) lattice: StateLattice,
}

impl ContactState {
    /// A state whose lattice is the product of its coordinates' values.
    pub fn new(
        name: String,
        contacts: Vec<StateContact>,
        theta: Coordinate,
        slide: Coordinate,
    ) -> Self {
        let values = |c: &Coordinate| -> Option<Vec<Real>> {
            match c {
                Coordinate::Range(r) => Some((0..r.count).map(|k| r.value(k)).collect()),
                Coordinate::Fixed(v) | Coordinate::Determined(v) => Some(vec![*v]),
                Coordinate::Sampled { .. } | Coordinate::Unused => None,
            }
        };
        let thetas = values(&theta).unwrap_or_default();
        let slides = values(&slide);
        let lattice = StateLattice::product(&thetas, slides.as_deref());
        Self::with_lattice(name, contacts, theta, slide, lattice)
    }

    /// A state with a lattice of its own (generated states).
    pub fn with_lattice(
        name: String,
        contacts: Vec<StateContact>,
        theta: Coordinate,
        slide: Coordinate,
        lattice: StateLattice,
    ) -> Self {
        Self {
            name,
            contacts,
            theta,
            slide,
            lattice,
        }
    }

    /// Name in the scene file, or the generated name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The state's contacts, in file order.
    pub fn contacts(&self) -> &[StateContact] {
        &self.contacts
    }

    /// The object lattice.
    pub fn lattice(&self) -> &StateLattice {
        &self.lattice
    }

    /// Contact `c` in words, e.g. "object vertex 1 on `floor`".
    pub fn contact_label(&self, world: &World, c: usize) -> String {
        let name = |e: usize| world.environment[e].name.as_str();
        match &self.contacts[c] {
            StateContact::Vertex { vertex, on } => {
                format!("object vertex {vertex} on `{}`", name(on.element))
            }
            StateContact::Edge { edge, on } => {
                format!("object edge {edge} on `{}`", name(on.element))
            }
            StateContact::EnvVertex { element, edge, .. } => {
                format!("a corner of `{}` on object edge {edge}", name(*element))
            }
        }
    }

    /// The environment element of each LP contact that
    /// [`ContactState::environment_contacts`] lists, in its order (a face
    /// contact gives two).
    pub fn contact_elements(&self) -> Vec<usize> {
        self.contacts
            .iter()
            .flat_map(|c| match c {
                StateContact::Vertex { on, .. } => vec![on.element],
                StateContact::Edge { on, .. } => vec![on.element, on.element],
                StateContact::EnvVertex { element, .. } => vec![*element],
            })
            .collect()
    }

    /// The coordinates sampled on a lattice, in lattice order (θ outer).
    pub fn axes(&self) -> Vec<Axis> {
        let mut axes = Vec::new();
        if self.theta.is_sampled() {
            axes.push(Axis::Theta);
        }
        if self.slide.is_sampled() {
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
            .filter(|c| c.is_sampled() || matches!(c, Coordinate::Fixed(_)))
            .count()
    }

    /// Number of object lattice points.
    pub fn lattice_size(&self) -> usize {
        self.lattice.points.len()
    }

    /// The lattice neighbour of `index` one step along `axis`, forwards or
    /// backwards: the next point of its row along slide, or the point of the
    /// next row with the same slide along θ.
    pub fn neighbour(&self, index: usize, axis: Axis, forward: bool) -> Option<usize> {
        let l = &self.lattice;
        let r = l.row_of(index);
        match axis {
            Axis::Slide => {
                if l.is_held(r) {
                    return None;
                }
                let k = if forward {
                    index + 1
                } else {
                    index.checked_sub(1)?
                };
                (k >= l.rows[r] && k < l.rows[r + 1]).then_some(k)
            }
            Axis::Theta => {
                let r2 = if forward { r + 1 } else { r.checked_sub(1)? };
                if r2 >= l.row_count() {
                    return None;
                }
                l.find_in_row(r2, l.points[index].slide)
            }
        }
    }

    /// The number of distinct lattice values along `axis`.
    pub fn lattice_values(&self, axis: Axis) -> usize {
        let mut v: Vec<Real> = self.lattice.points.iter().map(|c| c.get(axis)).collect();
        v.sort_by(Real::total_cmp);
        v.dedup();
        v.len()
    }

    /// The coordinates of lattice point `index`.
    pub fn lattice_coords(&self, index: usize) -> Coords {
        self.lattice.points[index]
    }

    /// The lattice point at `coords` exactly, if any.
    pub fn lattice_point(&self, coords: &Coords) -> Option<usize> {
        let l = &self.lattice;
        (0..l.row_count())
            .find(|&r| l.row(r).first().is_some_and(|c| c.theta == coords.theta))
            .and_then(|r| l.find_in_row(r, coords.slide))
    }

    /// Coordinates from user-given values, checking that exactly the state's
    /// given coordinates are present. Any value is accepted for a coordinate
    /// the state samples or holds fixed; fixed ones may be omitted (they take
    /// the state's value). A coordinate the contacts fix may not be given.
    pub fn coords_from(&self, theta: Option<Real>, slide: Option<Real>) -> Result<Coords, String> {
        let pick = |name: &str, c: &Coordinate, v: Option<Real>| -> Result<Option<Real>, String> {
            match (c, v) {
                (Coordinate::Range(_) | Coordinate::Sampled { .. }, Some(v)) => Ok(Some(v)),
                (Coordinate::Range(_) | Coordinate::Sampled { .. }, None) => {
                    Err(format!("state `{}` needs `{name}`", self.name))
                }
                (Coordinate::Fixed(f), None) => Ok(Some(*f)),
                // The planner holds it at one value; a query may try any other.
                (Coordinate::Fixed(_), Some(v)) => Ok(Some(v)),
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

    /// The coordinates of this state at which the object has `pose`, if the
    /// pose is one of its configurations: every contact touches and stays on
    /// its edges, the object penetrates nothing, and each coordinate lies in
    /// its span. Poses compare within `tol` (length; an angle counts as
    /// `size` × radians). Values the state holds fixed come back exactly.
    pub fn coords_at(&self, world: &World, pose: &Pose, tol: Real) -> Option<Coords> {
        let object = &world.object;
        let size = object.size;
        let angle_tol = (tol / size).to_degrees();
        let theta = match self.theta {
            Coordinate::Fixed(v) | Coordinate::Determined(v) => {
                let d = (pose.theta_deg - v + 180.0).rem_euclid(360.0) - 180.0;
                (d.abs() <= angle_tol).then_some(v)?
            }
            Coordinate::Range(_) | Coordinate::Sampled { .. } => {
                let (lo, hi) = self.theta.span().expect("sampled");
                let mid = 0.5 * (lo + hi);
                let t = pose.theta_deg + 360.0 * ((mid - pose.theta_deg) / 360.0).round();
                if t < lo - angle_tol || t > hi + angle_tol {
                    return None;
                }
                t.clamp(lo, hi)
            }
            Coordinate::Unused => return None,
        };
        let r = Rotation::from_degrees(theta);
        let slide = match self.slide {
            Coordinate::Unused => None,
            _ => {
                let s = match &self.contacts[0] {
                    StateContact::Vertex { vertex: i, on } | StateContact::Edge { edge: i, on } => {
                        on.slide_of(pose.position + r.apply(object.vertex(*i)))
                    }
                    StateContact::EnvVertex { corner, edge, .. } => {
                        let v = pose.position + r.apply(object.vertex(*edge));
                        r.apply(object.edge_direction(*edge)).dot(*corner - v)
                    }
                };
                let (lo, hi) = self.slide.span().expect("a given slide");
                if s < lo - tol || s > hi + tol {
                    return None;
                }
                Some(match self.slide {
                    Coordinate::Fixed(v) => v,
                    _ => s.clamp(lo, hi),
                })
            }
        };
        let q = Coords { theta, slide };
        let at = self.pose(object, &q)?;
        if (at.position - pose.position).length() > tol {
            return None;
        }
        self.environment_contacts(world, &at, None).ok()?;
        super::geometry::check_object(world, &at).ok()?;
        Some(q)
    }

    /// The rows `a · x = b` that fix the object frame's origin x at orientation θ,
    /// with their derivatives: for each row `(a, b, a', b')` where ' is d/dθ
    /// (per radian) and `b_s` the derivative of b with respect to slide.
    fn rows(&self, object: &Object, q: &Coords, r: &Rotation) -> Vec<Row> {
        // Room for the slide's row too: no second allocation.
        let mut rows: Vec<Row> = Vec::with_capacity(self.contacts.len() + 1);
        rows.extend(self.contacts.iter().map(|c| match c {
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
        }));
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

    /// The two rows that fix the position: the first contact's and the
    /// slide's when a slide is given (the others then hold by θ: two contacts
    /// on parallel lines), else the first two contacts'.
    fn pose_rows<'r>(&self, rows: &'r [Row], q: &Coords) -> (&'r Row, &'r Row) {
        if q.slide.is_some() {
            (&rows[0], rows.last().expect("a slide row"))
        } else {
            (&rows[0], &rows[1])
        }
    }

    /// The object's pose at coordinates `q`, or `None` where the contacts do
    /// not determine it.
    pub fn pose(&self, object: &Object, q: &Coords) -> Option<Pose> {
        let r = Rotation::from_degrees(q.theta);
        let rows = self.rows(object, q, &r);
        let (r0, r1) = self.pose_rows(&rows, q);
        let x = solve2(r0.a, r1.a, r0.b, r1.b)?;
        Some(Pose {
            position: x,
            theta_deg: q.theta,
        })
    }

    /// Bounds on the motion of the object frame's origin x(s) along the
    /// straight coordinate segment q(s) = a + s (b - a), s in [0, 1], where
    /// one coordinate changes: sup |dx/ds| and sup |d²x/ds²| (length units),
    /// or `None` where the contacts stop determining the pose on the way.
    ///
    /// A slide keeps θ: the rows' normals stay and their right-hand sides are
    /// affine in s, so x is affine (the bounds are |x(1) - x(0)| and 0). When
    /// θ changes, each row a(θ) · x = b(θ) has a normal that is fixed or
    /// turns with the object, and a b of the form c + p · (cos θ, sin θ). In
    /// the frame centred at the segment's middle pose, Cramer's rule gives
    /// x = N(ψ) / D(ψ), ψ = θ - θ_mid in radians, with N a trigonometric
    /// polynomial of degree at most 2 (a vector) and D of degree at most 1.
    /// Their coefficients come from five evaluations (an exact discrete
    /// Fourier transform for these degrees, checked at two more angles). With
    /// F_k the norm of a degree-k coefficient pair, |f^(j)| ≤ Σ k^j F_k, |N| ≤
    /// |N(0)| + h N₁ and |D| ≥ |D(0)| - h D₁ over |ψ| ≤ h (half the turn);
    /// the quotient rule bounds x' and x'' from these.
    pub fn segment_bounds(&self, object: &Object, a: &Coords, b: &Coords) -> Option<(Real, Real)> {
        if a.theta == b.theta {
            let (xa, xb) = (self.pose(object, a)?, self.pose(object, b)?);
            return Some(((xb.position - xa.position).length(), 0.0));
        }
        let turn = (b.theta - a.theta).to_radians();
        let h = 0.5 * turn.abs();
        let mid = a.lerp(b, 0.5);
        let centre = self.pose(object, &mid)?.position;
        let eval = |psi: Real| -> (Vector, Real) {
            let q = Coords {
                theta: mid.theta + psi.to_degrees(),
                ..mid
            };
            let r = Rotation::from_degrees(q.theta);
            let rows = self.rows(object, &q, &r);
            let (r0, r1) = self.pose_rows(&rows, &q);
            let (b0, b1) = (r0.b - r0.a.dot(centre), r1.b - r1.a.dot(centre));
            let d = r0.a.x * r1.a.y - r0.a.y * r1.a.x;
            (
                vector(b0 * r1.a.y - b1 * r0.a.y, r0.a.x * b1 - r1.a.x * b0),
                d,
            )
        };
        let tau = std::f64::consts::TAU;
        let at: Vec<(Vector, Real)> = (0..5).map(|j| eval(tau * j as Real / 5.0)).collect();
        // Coefficients: c0 + Σ_k (a_k cos kψ + b_k sin kψ), k = 1, 2.
        let fit = |f: &dyn Fn(usize) -> Vector| -> [Vector; 5] {
            let mut c = [vector(0.0, 0.0); 5];
            for j in 0..5 {
                let v = f(j);
                c[0] += v / 5.0;
                for k in 1..3 {
                    let phi = tau * (k * j) as Real / 5.0;
                    c[2 * k - 1] += v * (0.4 * phi.cos());
                    c[2 * k] += v * (0.4 * phi.sin());
                }
            }
            c
        };
        let n = fit(&|j| at[j].0);
        let d = fit(&|j| vector(at[j].1, 0.0));
        let value = |c: &[Vector; 5], psi: Real| {
            c[0] + c[1] * psi.cos()
                + c[2] * psi.sin()
                + c[3] * (2.0 * psi).cos()
                + c[4] * (2.0 * psi).sin()
        };
        let scale = at.iter().map(|(v, _)| v.length()).fold(0.0, Real::max)
            + at.iter().map(|(_, d)| d.abs()).fold(0.0, Real::max);
        for psi in [0.7, -h] {
            let (nv, dv) = eval(psi);
            let miss = (value(&n, psi) - nv).length() + (value(&d, psi).x - dv).abs();
            // NaN fails too.
            if miss.is_nan() || miss > 1e-9 * scale.max(Real::MIN_POSITIVE) {
                return None;
            }
        }
        let norm = |c: &[Vector; 5], k: usize| {
            (c[2 * k - 1].length_squared() + c[2 * k].length_squared()).sqrt()
        };
        let derivative = |c: &[Vector; 5], j: i32| norm(c, 1) + 2f64.powi(j) * norm(c, 2);
        let (n1, n2) = (derivative(&n, 1), derivative(&n, 2));
        let (d1, d2) = (derivative(&d, 1), derivative(&d, 2));
        let n0 = eval(0.0).0.length() + h * n1;
        let d_at = eval(0.0).1.abs();
        let (d_lo, d_hi) = (d_at - h * d1, d_at + h * d1);
        if d_lo.is_nan() || d_lo <= 1e-9 * d_at {
            return None;
        }
        let speed = (n1 * d_hi + n0 * d1) / (d_lo * d_lo);
        let accel = n2 / d_lo
            + (2.0 * n1 * d1 + n0 * d2) / (d_lo * d_lo)
            + 2.0 * n0 * d1 * d1 / (d_lo * d_lo * d_lo);
        Some((speed * turn.abs(), accel * turn * turn))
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
        let (r0, r1) = self.pose_rows(&rows, q);
        let v = solve2(r0.a, r1.a, rhs(r0), rhs(r1)).unwrap_or(vector(0.0, 0.0));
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
    /// whether each slides. Fails when a contact falls off its environment edge,
    /// or when `twist` moves a contact point into its environment edge or away
    /// from it ([`GeometryFault::ContactMoves`]): the state assumes that all of
    /// its contacts hold, so a motion must keep every contact point on its edge.
    pub fn environment_contacts(
        &self,
        world: &World,
        pose: &Pose,
        twist: Option<&Twist>,
    ) -> Result<Vec<Contact>, GeometryFault> {
        let tol = GEOMETRY_TOLERANCE * world.object.size;
        self.environment_contacts_within(world, pose, twist, tol)
    }

    /// [`ContactState::environment_contacts`] with contacts touching and on
    /// their edges within `tol` (length).
    pub fn environment_contacts_within(
        &self,
        world: &World,
        pose: &Pose,
        twist: Option<&Twist>,
        tol: Real,
    ) -> Result<Vec<Contact>, GeometryFault> {
        let object = &world.object;
        let r = pose.rotation();
        let mut out = Vec::with_capacity(self.contacts.len() + 1);
        for (c, contact) in self.contacts.iter().enumerate() {
            match contact {
                StateContact::Vertex { vertex, on } => {
                    let p = pose.transform_point(object.vertex(*vertex));
                    touching(c, on.height_of(p), tol)?;
                    if !on.covers(on.tangent().dot(p - on.origin), tol) {
                        return Err(GeometryFault::OffEdge { contact: c });
                    }
                    check_motion(world, c, p, on.normal, pose, twist)?;
                    out.push(environment_contact(world, p, on.normal, pose, twist));
                }
                StateContact::Edge { edge, on } => {
                    for v in [*edge, *edge + 1] {
                        touching(c, on.height_of(pose.transform_point(object.vertex(v))), tol)?;
                    }
                    let t = on.tangent();
                    let a = t.dot(pose.transform_point(object.vertex(*edge)) - on.origin);
                    let b = t.dot(pose.transform_point(object.vertex(*edge + 1)) - on.origin);
                    let lo = a.min(b).max(on.lo);
                    let hi = a.max(b).min(on.hi);
                    if hi - lo <= tol {
                        return Err(GeometryFault::OffEdge { contact: c });
                    }
                    for s in [lo, hi] {
                        let p = on.origin + t * s;
                        check_motion(world, c, p, on.normal, pose, twist)?;
                        out.push(environment_contact(world, p, on.normal, pose, twist));
                    }
                }
                StateContact::EnvVertex { corner, edge, .. } => {
                    let v = pose.transform_point(object.vertex(*edge));
                    touching(c, r.apply(object.edge_normal(*edge)).dot(*corner - v), tol)?;
                    let s = r.apply(object.edge_direction(*edge)).dot(*corner - v);
                    if s < -tol || s > object.edge_length(*edge) + tol {
                        return Err(GeometryFault::OffEdge { contact: c });
                    }
                    let inward = -r.apply(object.edge_normal(*edge));
                    check_motion(world, c, *corner, inward, pose, twist)?;
                    out.push(environment_contact(world, *corner, inward, pose, twist));
                }
            }
        }
        Ok(out)
    }
}

impl ContactState {
    /// Each contact's signed distance from its line at `pose` (for a face,
    /// the larger of its two vertices'), whether or not its point lies on
    /// the edge's extent: positive apart, negative penetrating.
    pub fn contact_gaps(&self, world: &World, pose: &Pose) -> Vec<Real> {
        let object = &world.object;
        let r = pose.rotation();
        let widest = |a: Real, b: Real| if a.abs() >= b.abs() { a } else { b };
        self.contacts
            .iter()
            .map(|contact| match contact {
                StateContact::Vertex { vertex, on } => {
                    on.height_of(pose.transform_point(object.vertex(*vertex)))
                }
                StateContact::Edge { edge, on } => widest(
                    on.height_of(pose.transform_point(object.vertex(*edge))),
                    on.height_of(pose.transform_point(object.vertex(*edge + 1))),
                ),
                StateContact::EnvVertex { corner, edge, .. } => {
                    let v = pose.transform_point(object.vertex(*edge));
                    r.apply(object.edge_normal(*edge)).dot(*corner - v)
                }
            })
            .collect()
    }
}

/// The orientations θ (degrees, in (-360, 360)) at which two point contacts
/// on parallel lines can both hold, or `None` when their lines are not
/// parallel: two object vertices on parallel environment edges, or two
/// environment corners on parallel object edges. The position is then free
/// along the lines.
pub fn parallel_thetas(object: &Object, a: &StateContact, b: &StateContact) -> Option<Vec<Real>> {
    use crate::math::cross;
    // (R u) · w = c, solved for θ.
    let (u, w, c) = match (a, b) {
        (
            StateContact::Vertex { vertex: i1, on: e1 },
            StateContact::Vertex { vertex: i2, on: e2 },
        ) => {
            if cross(e1.normal, e2.normal).abs() > 1e-9 {
                return None;
            }
            (
                object.vertex(*i2) - object.vertex(*i1),
                e2.normal,
                e2.normal.dot(e2.origin - e1.origin),
            )
        }
        (
            StateContact::EnvVertex {
                corner: c1,
                edge: j1,
                ..
            },
            StateContact::EnvVertex {
                corner: c2,
                edge: j2,
                ..
            },
        ) => {
            let (m1, m2) = (object.edge_normal(*j1), object.edge_normal(*j2));
            if cross(m1, m2).abs() > 1e-9 {
                return None;
            }
            (
                m2,
                *c1 - *c2,
                m2.dot(object.vertex(*j1) - object.vertex(*j2)),
            )
        }
        _ => return None,
    };
    let r = u.length() * w.length();
    if r <= 1e-12 * object.size * object.size {
        return Some(Vec::new());
    }
    let x = c / r;
    if x.abs() > 1.0 + 1e-12 {
        return Some(Vec::new());
    }
    let t = x.clamp(-1.0, 1.0).acos().to_degrees();
    let base = w.y.atan2(w.x).to_degrees() - u.y.atan2(u.x).to_degrees();
    let mut out = vec![base + t];
    if t > 1e-9 {
        out.push(base - t);
    }
    Some(out)
}

/// Whether a contact point `distance` off its line touches, within `tol`.
fn touching(contact: usize, distance: Real, tol: Real) -> Result<(), GeometryFault> {
    if distance.abs() > tol {
        return Err(GeometryFault::Apart { contact, distance });
    }
    Ok(())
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
pub(crate) fn face_angle(object: &Object, edge: usize, on: &EnvEdge) -> Real {
    let m = object.edge_normal(edge);
    let want = -on.normal;
    let t = (want.y.atan2(want.x) - m.y.atan2(m.x)).to_degrees();
    // Snap to the nearest multiple of 1e-9° so exact angles stay exact.
    let t = (t + 180.0).rem_euclid(360.0) - 180.0;
    let snapped = (t * 1e9).round() / 1e9;
    if snapped == -180.0 { 180.0 } else { snapped }
}

pub(crate) fn angle_close(a: Real, b: Real) -> bool {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d) < 1e-7
}

/// Relative tolerance on a contact point's normal velocity: below
/// `MOTION_TOLERANCE` × (|v| + |ω| size) it counts as zero.
pub const MOTION_TOLERANCE: Real = 1e-9;

/// Whether `twist` keeps the object point at `point` on its environment edge:
/// its velocity along the contact normal `normal` (the object's inward normal)
/// must vanish. Positive normal velocity separates the contact, negative
/// drives the object into the environment.
fn check_motion(
    world: &World,
    contact: usize,
    point: Vector,
    normal: Vector,
    pose: &Pose,
    twist: Option<&Twist>,
) -> Result<(), GeometryFault> {
    let Some(tw) = twist else {
        return Ok(());
    };
    let v = tw.velocity_at(pose.position, point);
    let vn = normal.dot(v);
    let scale = tw.linear.length() + tw.angular.abs() * world.object.size;
    if vn.abs() > MOTION_TOLERANCE * scale {
        return Err(GeometryFault::ContactMoves {
            contact,
            normal_velocity: vn,
        });
    }
    Ok(())
}

fn environment_contact(
    world: &World,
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
            let scale = tw.linear.length() + tw.angular.abs() * world.object.size;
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
    world.environment_contact(point, normal, mode)
}
