//! The physical world of a scene: the object, the environment, friction,
//! force limits and the fingers. Everything the contacts, the lattice and the
//! graph need to know about the bodies, and nothing about the file they came
//! from or the contact states chosen in it.
//!
//! A [`World`] is built only by validation ([`crate::scene`]), so its
//! invariants hold: a simple counter-clockwise object with positive
//! weight, at least one environment element with unique names, finite
//! non-negative friction and positive force limits.

use crate::math::{Real, Vector, right_of};
use crate::stability::robust::Uncertainty;
use crate::stability::{Contact, Mode};

/// A polygonal object: any simple polygon, convex or not.
#[derive(Clone, Debug)]
pub struct Object {
    pub(crate) vertices: Vec<Vector>,
    pub(crate) centroid: Vector,
    /// The nominal centre of mass, object frame (the centroid unless given).
    pub(crate) center_of_mass: Vector,
    pub(crate) weight: Real,
    pub(crate) arc_lengths: Vec<Real>,
    /// Convex pieces whose union is the polygon ([`crate::polygon::convex_pieces`]).
    pub(crate) pieces: Vec<parry2d_f64::shape::ConvexPolygon>,
    /// The whole polygon for parry: its one piece, or a `Compound` of them.
    pub(crate) shape: parry2d_f64::shape::SharedShape,
    pub(crate) reflex: Vec<bool>,
    pub(crate) size: Real,
}

impl Object {
    /// Vertices, counter-clockwise, object frame.
    pub fn vertices(&self) -> &[Vector] {
        &self.vertices
    }

    /// Area centroid, object frame.
    pub fn centroid(&self) -> Vector {
        self.centroid
    }

    /// The nominal centre of mass, object frame; gravity acts here.
    pub fn center_of_mass(&self) -> Vector {
        self.center_of_mass
    }

    /// Weight M·g (nominal: an interval's midpoint).
    pub fn weight(&self) -> Real {
        self.weight
    }

    /// Arc length from vertex 0 to each vertex, counter-clockwise; one entry
    /// per vertex plus the perimeter at the end.
    pub fn arc_lengths(&self) -> &[Real] {
        &self.arc_lengths
    }

    /// parry shape of the polygon, object frame: a convex polygon, or a
    /// `Compound` of the convex pieces.
    pub fn shape(&self) -> &dyn parry2d_f64::shape::Shape {
        self.shape.as_ref()
    }

    /// The convex pieces whose union is the polygon, object frame.
    pub fn pieces(&self) -> &[parry2d_f64::shape::ConvexPolygon] {
        &self.pieces
    }

    /// Whether the polygon is convex (no reflex vertex).
    pub fn is_convex(&self) -> bool {
        !self.reflex.iter().any(|&r| r)
    }

    /// Whether vertex `i` (modulo the vertex count) is reflex: its interior
    /// angle exceeds 180°, so it can rest on no environment edge.
    pub fn is_reflex(&self, i: usize) -> bool {
        self.reflex[i % self.reflex.len()]
    }

    /// A length scale (the largest vertex distance from the centroid) for tolerances.
    pub fn size(&self) -> Real {
        self.size
    }

    /// Vertex `i` (taken modulo the vertex count), object frame.
    pub fn vertex(&self, i: usize) -> Vector {
        self.vertices[i % self.vertices.len()]
    }

    /// The vertex that edges `a` and `b` share, if they are neighbours.
    pub fn shared_vertex(&self, a: usize, b: usize) -> Option<usize> {
        let n = self.edge_count();
        if (a + 1) % n == b {
            Some(b)
        } else if (b + 1) % n == a {
            Some(a)
        } else {
            None
        }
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

    /// Finger cells on edge `j` at `spacing`: `round(length / spacing)`, at
    /// least one; `None` when that is not an exact integer (over 2^53).
    pub fn edge_cell_count(&self, j: usize, spacing: Real) -> Option<u64> {
        let n = (self.edge_length(j) / spacing).round().max(1.0);
        (n.is_finite() && n <= 9_007_199_254_740_992.0).then_some(n as u64)
    }

    /// Finger cells along the whole boundary at `spacing`, counted without
    /// placing them; `None` when the count overflows.
    pub fn finger_cell_count(&self, spacing: Real) -> Option<u64> {
        (0..self.edge_count()).try_fold(0u64, |total, j| {
            total.checked_add(self.edge_cell_count(j, spacing)?)
        })
    }
}

/// The most finger cells a scene may have: node arrays index them as `u16`.
pub const MAX_FINGER_CELLS: u64 = 1 << 16;

/// An environment element.
#[derive(Clone, Debug)]
pub struct Element {
    pub(crate) name: String,
    pub(crate) shape: ElementShape,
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
    /// A solid simple polygon, convex or not.
    Polygon {
        /// Vertices, counter-clockwise.
        vertices: Vec<Vector>,
        /// Convex counter-clockwise pieces whose union is the polygon
        /// ([`crate::polygon::convex_pieces`]); the polygon itself when convex.
        pieces: Vec<Vec<Vector>>,
        /// parry shape: a convex polygon, or a `Compound` of the pieces.
        shape: parry2d_f64::shape::SharedShape,
    },
}

impl Element {
    /// Its name in the scene file.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its geometry.
    pub fn shape(&self) -> &ElementShape {
        &self.shape
    }

    /// The parry shape and its pose, for geometric queries.
    pub fn collider(&self) -> (&dyn parry2d_f64::shape::Shape, parry2d_f64::math::Pose) {
        match &self.shape {
            ElementShape::HalfPlane { point, shape, .. } => {
                (shape, parry2d_f64::math::Pose::from_translation(*point))
            }
            ElementShape::Polygon { shape, .. } => {
                (shape.as_ref(), parry2d_f64::math::Pose::identity())
            }
        }
    }
}

/// Which distance between two fingers `max_gap` bounds (the paper says only
/// that "the distance between the fingers must be smaller than 2").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FingerGap {
    /// From disk surface to disk surface: the centres' distance less 2r.
    #[default]
    Surface,
    /// Between the fingers' contact points on the object boundary.
    ContactPoints,
}

impl FingerGap {
    /// The name used in scene files.
    pub fn as_str(&self) -> &'static str {
        match self {
            FingerGap::Surface => "surface",
            FingerGap::ContactPoints => "contact_points",
        }
    }
}

/// `fingers.clearance` when the scene omits it, as a multiple of the radius.
pub const DEFAULT_CLEARANCE: Real = 0.5;

/// The fingers: N identical disks, and their lattice along the boundary.
#[derive(Clone, Debug)]
pub struct Fingers {
    pub(crate) count: usize,
    pub(crate) radius: Real,
    pub(crate) max_gap: Real,
    pub(crate) gap: FingerGap,
    pub(crate) spacing: Real,
    pub(crate) clearance: Real,
    pub(crate) mu: Real,
    pub(crate) fmax: Real,
    pub(crate) slide: bool,
    pub(crate) roll: bool,
    /// The object edges fingers may touch (`fingers.edges`), increasing;
    /// `None`: every edge.
    pub(crate) edges: Option<Vec<usize>>,
}

impl Fingers {
    /// Whether a finger may slide over the object to an adjacent cell of
    /// the same edge (`fingers.motion` lists `"slide"`).
    pub fn slides(&self) -> bool {
        self.slide
    }

    /// Whether a finger may roll to an adjacent cell, over a vertex too
    /// (`fingers.motion` lists `"roll"`).
    pub fn rolls(&self) -> bool {
        self.roll
    }

    /// Whether fingers move along the object at all.
    pub fn moves(&self) -> bool {
        self.slide || self.roll
    }

    /// Number of fingers N.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Disk radius.
    pub fn radius(&self) -> Real {
        self.radius
    }

    /// Largest distance between two fingers, measured as [`Fingers::gap`] says.
    pub fn max_gap(&self) -> Real {
        self.max_gap
    }

    /// Which distance `max_gap` bounds.
    pub fn gap(&self) -> FingerGap {
        self.gap
    }

    /// Lattice spacing along the boundary.
    pub fn spacing(&self) -> Real {
        self.spacing
    }

    /// The object edges fingers may touch, increasing (`fingers.edges`);
    /// `None` when every edge may be touched.
    pub fn edges(&self) -> Option<&[usize]> {
        self.edges.as_deref()
    }

    /// Whether a finger may touch object edge `j`.
    pub fn touches_edge(&self, j: usize) -> bool {
        self.edges
            .as_ref()
            .is_none_or(|e| e.binary_search(&j).is_ok())
    }

    /// Finger cells on the edges fingers may touch, counted without placing
    /// them; `None` when the count overflows.
    pub fn cell_count(&self, object: &Object) -> Option<u64> {
        (0..object.edge_count())
            .filter(|&j| self.touches_edge(j))
            .try_fold(0u64, |total, j| {
                total.checked_add(object.edge_cell_count(j, self.spacing)?)
            })
    }

    /// How far a regrasping finger lifts off the boundary
    /// (`fingers.clearance`, by default [`DEFAULT_CLEARANCE`] × radius).
    pub fn clearance(&self) -> Real {
        self.clearance
    }

    /// μ between object and fingers (nominal: an interval's midpoint).
    pub fn mu(&self) -> Real {
        self.mu
    }

    /// f_max of a finger contact.
    pub fn fmax(&self) -> Real {
        self.fmax
    }

    /// The LP contact of a finger touching the object at `point` with the
    /// object's inward unit normal `inward` (fingers stick on the object).
    pub fn contact(&self, point: Vector, inward: Vector) -> Contact {
        Contact {
            point,
            normal: inward,
            mu: self.mu,
            fmax: self.fmax,
            mode: Mode::Stick,
        }
    }
}

/// The object, the environment, friction, limits and fingers.
#[derive(Clone, Debug)]
pub struct World {
    /// The box of friction, weight and centre of mass every margin is taken
    /// over ([`crate::stability::robust`]).
    pub(crate) uncertainty: Uncertainty,
    pub(crate) object: Object,
    pub(crate) environment: Vec<Element>,
    pub(crate) mu_environment: Real,
    pub(crate) fmax_environment: Real,
    pub(crate) fingers: Fingers,
    pub(crate) workspace: Option<Workspace>,
}

/// The box the object stays inside (`[workspace]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Workspace {
    /// Lower corner.
    pub min: Vector,
    /// Upper corner.
    pub max: Vector,
}

impl Workspace {
    /// Whether `p` lies inside, within `tol`.
    pub fn contains(&self, p: Vector, tol: Real) -> bool {
        p.x >= self.min.x - tol
            && p.y >= self.min.y - tol
            && p.x <= self.max.x + tol
            && p.y <= self.max.y + tol
    }

    /// The parameters `s` at which `origin + s t` lies inside, if any.
    pub fn clip_line(&self, origin: Vector, t: Vector) -> Option<(Real, Real)> {
        let (mut lo, mut hi) = (Real::NEG_INFINITY, Real::INFINITY);
        for (o, d, a, b) in [
            (origin.x, t.x, self.min.x, self.max.x),
            (origin.y, t.y, self.min.y, self.max.y),
        ] {
            if d.abs() < 1e-15 {
                if o < a || o > b {
                    return None;
                }
            } else {
                let (s0, s1) = ((a - o) / d, (b - o) / d);
                lo = lo.max(s0.min(s1));
                hi = hi.min(s0.max(s1));
            }
        }
        (lo <= hi).then_some((lo, hi))
    }
}

impl World {
    /// The workspace box, if the scene gives one.
    pub fn workspace(&self) -> Option<&Workspace> {
        self.workspace.as_ref()
    }

    /// The object.
    pub fn object(&self) -> &Object {
        &self.object
    }

    /// Environment elements, in file order.
    pub fn environment(&self) -> &[Element] {
        &self.environment
    }

    /// The environment element named `name`.
    pub fn element_index(&self, name: &str) -> Option<usize> {
        self.environment.iter().position(|e| e.name == name)
    }

    /// The box of friction, weight and centre of mass that margins are taken
    /// over; a single point unless the scene gives intervals or a region.
    pub fn uncertainty(&self) -> &Uncertainty {
        &self.uncertainty
    }

    /// The world with margins taken over the box `u` instead.
    pub fn with_uncertainty(&self, u: Uncertainty) -> World {
        World {
            uncertainty: u,
            ..self.clone()
        }
    }

    /// μ between object and environment (nominal: an interval's midpoint).
    pub fn mu_environment(&self) -> Real {
        self.mu_environment
    }

    /// f_max of an environment contact.
    pub fn fmax_environment(&self) -> Real {
        self.fmax_environment
    }

    /// The fingers.
    pub fn fingers(&self) -> &Fingers {
        &self.fingers
    }

    /// A length scale for geometric tolerances: the object's size.
    pub fn length_scale(&self) -> Real {
        self.object.size
    }

    /// The LP contact of the object touching the environment at `point` with
    /// inward unit normal `normal`, sticking or sliding.
    pub fn environment_contact(&self, point: Vector, normal: Vector, mode: Mode) -> Contact {
        Contact {
            point,
            normal,
            mu: self.mu_environment,
            fmax: self.fmax_environment,
            mode,
        }
    }
}
