//! The contact-state graph (the paper's step 1): contact states generated
//! from the geometry, their lattices aligned by construction, and the k
//! shortest paths from the start's states to the goal's.
//!
//! Entry point: [`generate`].
//!
//! **Primitives.** Against the boundary of the environment's union
//! ([`boundary`]): a convex object vertex on an exposed edge piece
//! (`v1@floor`), an object edge lying on a piece (a face, `e0@floor`), and a
//! convex corner of the environment on an object edge (`e0@step.v1`: object
//! edge 0 on vertex 1 of polygon `step`). Reflex vertices, of the object or of
//! the environment, are no supports: they meet the other body only at the end
//! of one of its edges, which the faces and the convex primitives cover.
//! Pieces are named `floor` (a half-plane) or `step.e2` (edge 2 of polygon
//! `step`), with `/1`, `/2` where other elements split them.
//!
//! **States.** One point primitive: θ and slide free (2 DOF). Two point
//! primitives: θ free (1 DOF), or, when their lines are parallel, θ fixed and
//! the position free along them. A face: the slide free (1 DOF). A face and a
//! point, or two faces: fully constrained (0 DOF). Names join the primitives
//! with `+`: `v1@floor+v2@wall`. States whose configurations coincide are
//! kept once: a vertex pair on one piece is its face, and 0-DOF states at one
//! pose become one state with every contact that touches there.
//!
//! **Coordinates.** θ (degrees) is the object's orientation. The slide is the
//! first contact's place along its edge: an object vertex's (or a face's first
//! vertex's) along the piece's line, measured from the element's point (a
//! half-plane) or first vertex (a polygon edge); an environment corner's along
//! the object edge, from the edge's first vertex. Ranges come from the
//! geometry: every contact on its edges, no penetration, the object inside the
//! workspace; their ends are found by bisection to 1e-12 of the range.
//!
//! **Lattices.** Values on the grid of `theta_step` and `slide_step`
//! multiples, plus each range's ends, plus the configurations where a state
//! meets another: every lattice point of one state that is a configuration of
//! another is a lattice point of both (three rounds, so that chains of faces
//! and pivots line up). Into a 2-DOF state such a point enters as a whole
//! column (its slide at every θ), so the object can turn about it, except
//! points from a two-contact state, which enter alone and are joined to their
//! row's grid neighbours by short slide arcs. The start and goal poses are
//! columns of every state that has them.
//!
//! **Rough costs.** Without the fingers, as in the paper, an edge between two
//! states costs one object size (for the change of contact) plus the object's
//! motion between the two states' mean configurations: the distance between
//! their centroids plus size × the angle between them (radians). The start and
//! goal join their states at the same rate. The k shortest loopless paths
//! (Yen's algorithm, `pathfinding::directed::yen`) choose what is elaborated.

pub mod boundary;

use std::collections::BTreeMap;

use crate::contact::state::{StateLattice, face_angle};
use crate::contact::{
    ContactState, Coordinate, Coords, StateContact, check_object, check_object_within,
};
use crate::math::{Pose, Real, Vector, cross};
use crate::world::World;

pub use boundary::{Boundary, Corner, Piece};

/// The settings of generation (`planner.theta_step`, `slide_step`,
/// `contact_paths`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Generation {
    /// Degrees between θ grid values.
    pub theta_step: Real,
    /// Length between slide grid values.
    pub slide_step: Real,
    /// k of the k shortest paths.
    pub contact_paths: usize,
}

/// The most contact-state paths [`ContactGraph::elaborated`] takes, ties
/// with the k-th included.
pub const MAX_TIED_PATHS: usize = 256;

/// The largest `planner.contact_paths`, and the k at which the planner's
/// widening stops enumerating paths and takes every state: Yen's algorithm
/// costs about k shortest-path searches, and a state graph has far more
/// loopless paths than states.
pub const MAX_CONTACT_PATHS: usize = 256;

/// The most object vertices × environment edges (a half-plane counts as one
/// edge) a scene whose states are generated may have: generation pairs every
/// contact primitive with every other and bisects each pair's ranges against
/// the whole object, so its cost grows with about the cube of this product.
/// At the bound a dev build takes about ten seconds.
pub const MAX_GENERATION_PRODUCT: usize = 128;

/// A contact primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Primitive {
    /// An object edge lying on a piece.
    Face {
        /// Object edge.
        edge: usize,
        /// Piece index in [`Boundary::pieces`].
        piece: usize,
    },
    /// An object vertex on a piece.
    Vertex {
        /// Object vertex.
        vertex: usize,
        /// Piece index.
        piece: usize,
    },
    /// An environment corner on an object edge.
    Corner {
        /// Corner index in [`Boundary::corners`].
        corner: usize,
        /// Object edge.
        edge: usize,
    },
}

/// A point incidence: object vertex on a piece's line, or corner on an
/// object edge's line. A face stands for its two vertices.
type Incidence = (u8, usize, usize);

impl Primitive {
    fn incidences(&self, n: usize) -> Vec<Incidence> {
        match *self {
            Primitive::Face { edge, piece } => vec![(0, edge, piece), (0, (edge + 1) % n, piece)],
            Primitive::Vertex { vertex, piece } => vec![(0, vertex, piece)],
            Primitive::Corner { corner, edge } => vec![(1, corner, edge)],
        }
    }

    fn name(&self, b: &Boundary) -> String {
        match *self {
            Primitive::Face { edge, piece } => format!("e{edge}@{}", b.pieces[piece].name),
            Primitive::Vertex { vertex, piece } => format!("v{vertex}@{}", b.pieces[piece].name),
            Primitive::Corner { corner, edge } => format!("e{edge}@{}", b.corners[corner].name),
        }
    }

    fn contact(&self, b: &Boundary) -> StateContact {
        match *self {
            Primitive::Face { edge, piece } => StateContact::Edge {
                edge,
                on: b.pieces[piece].edge,
            },
            Primitive::Vertex { vertex, piece } => StateContact::Vertex {
                vertex,
                on: b.pieces[piece].edge,
            },
            Primitive::Corner { corner, edge } => {
                let c = &b.corners[corner];
                StateContact::EnvVertex {
                    element: c.element,
                    corner: c.point,
                    edge,
                }
            }
        }
    }

    fn is_point(&self) -> bool {
        !matches!(self, Primitive::Face { .. })
    }
}

/// One generated state: its primitives and its place in the graph.
#[derive(Clone, Debug)]
pub struct StateInfo {
    /// The primitives, in name order.
    pub primitives: Vec<Primitive>,
    /// Degrees of freedom: 0, 1 or 2.
    pub dof: usize,
    /// Mean centroid and θ (degrees) over its valid lattice points.
    pub mean: [Real; 3],
}

/// An edge of the contact-state graph.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateEdge {
    /// One state.
    pub a: usize,
    /// The other.
    pub b: usize,
    /// The mean centroid configuration `[x, y, θ]` of the lattice points the
    /// two share: where the object passes from one to the other.
    pub meeting: [Real; 3],
    /// The edge's rough cost on its own: one object size for the change of
    /// contact plus the rough distance from `a`'s mean configuration to the
    /// meeting one and on to `b`'s. (Paths are costed through consecutive
    /// meeting configurations instead: see [`ContactGraph::paths`].)
    pub cost: Real,
    /// Lattice points the two share.
    pub shared: usize,
}

/// A path of the contact-state graph from a start state to a goal state.
#[derive(Clone, Debug, PartialEq)]
pub struct StatePath {
    /// States in order.
    pub states: Vec<usize>,
    /// Its rough cost, the start and goal links included.
    pub cost: Real,
}

/// The contact-state graph of a scene.
#[derive(Clone, Debug)]
pub struct ContactGraph {
    /// The environment's boundary.
    pub boundary: Boundary,
    /// Per state (in the order of the states returned with it).
    pub info: Vec<StateInfo>,
    /// Edges, `a < b`, in order.
    pub edges: Vec<StateEdge>,
    /// States that hold the start pose.
    pub start: Vec<usize>,
    /// States that hold the goal pose.
    pub goal: Vec<usize>,
    /// The start's and goal's centroid configurations `[x, y, θ]`.
    start_pose: [Real; 3],
    goal_pose: [Real; 3],
    /// The object's size, the weight of an angle and of a change of contact.
    size: Real,
}

/// Why generation failed: a message for a scene error and the key it names.
#[derive(Clone, Debug, PartialEq)]
pub struct GenerationError {
    /// The scene key.
    pub field: String,
    /// Why.
    pub reason: String,
}

/// The most generated states a scene may have.
pub const MAX_STATES: usize = 4096;

/// A state under construction: its contacts and coordinates, and its
/// lattice as rows of values.
struct Draft {
    primitives: Vec<Primitive>,
    state: ContactState,
    /// `(θ, slides)` rows, θ ascending; slides ascending (empty: no slide).
    rows: Vec<(Real, Vec<Real>)>,
    /// Slide values entered as columns (2-DOF states).
    columns: Vec<Real>,
}

impl Draft {
    fn dof(&self) -> usize {
        self.state.degrees_of_freedom()
    }

    fn has_slide(&self) -> bool {
        self.state.slide != Coordinate::Unused
    }

    fn lattice(&self) -> StateLattice {
        let slide = self.has_slide();
        let mut l = StateLattice::from_rows(
            self.rows
                .iter()
                .map(|(t, s)| (*t, slide.then(|| s.clone()))),
        );
        if self.dof() == 2 {
            // The rows where an object edge lies flush belong to its face.
            let (lo, hi) = self.state.theta.span().expect("θ has a value");
            for (r, (t, _)) in self.rows.iter().enumerate() {
                if *t == lo || *t == hi {
                    l.hold_slide(r);
                }
            }
        }
        l
    }
}

/// The most lattice points a generated state may have before any is
/// placed: generation refuses finer steps with a scene error, as planning
/// refuses eager lattices over `planner.max_candidates`.
pub const MAX_STATE_POINTS: usize = 1 << 22;

/// Roughly how many grid values `[lo, hi]` holds at `step`, counted without
/// placing them.
fn values_in(lo: Real, hi: Real, step: Real) -> usize {
    let n = ((hi - lo) / step).abs() + 3.0;
    if n.is_finite() && n < 1e15 {
        n as usize
    } else {
        usize::MAX
    }
}

/// A state's name from its primitives.
fn state_name(ps: &[Primitive], b: &Boundary) -> String {
    ps.iter().map(|p| p.name(b)).collect::<Vec<_>>().join("+")
}

/// The lattice values of a one-coordinate domain: the grid multiples of
/// `step` from its first interval's start to its last's end, with every
/// interval's ends; `None` for an empty domain. `axis` names the step a
/// refusal points to.
fn line_values(
    dom: &[(Real, Real)],
    step: Real,
    eps: Real,
    axis: &str,
) -> Result<Option<(Real, Real, Vec<Real>)>, GenerationError> {
    let (Some(first), Some(last)) = (dom.first(), dom.last()) else {
        return Ok(None);
    };
    if values_in(first.0, last.1, step) > MAX_STATE_POINTS {
        return Err(GenerationError {
            field: format!("planner.{axis}_step"),
            reason: format!(
                "a state would have more than {MAX_STATE_POINTS} lattice values along its {axis}; coarsen `{axis}_step`"
            ),
        });
    }
    let mut values = grid(first.0, last.1, step, eps);
    for (a, b) in dom {
        insert_value(&mut values, *a, eps);
        insert_value(&mut values, *b, eps);
    }
    Ok(Some((first.0, last.1, values)))
}

/// Inserts `v` into the ascending `values` unless one lies within `eps`.
fn insert_value(values: &mut Vec<Real>, v: Real, eps: Real) -> bool {
    let k = values.partition_point(|&x| x < v);
    let near = |i: usize| values.get(i).is_some_and(|&x| (x - v).abs() <= eps);
    if near(k) || (k > 0 && near(k - 1)) {
        return false;
    }
    values.insert(k, v);
    true
}

/// Grid multiples of `step` in `[lo, hi]`, with both ends.
fn grid(lo: Real, hi: Real, step: Real, eps: Real) -> Vec<Real> {
    let mut v = vec![lo];
    if hi > lo {
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        for k in first..=last {
            insert_value(&mut v, k as Real * step, eps);
        }
        insert_value(&mut v, hi, eps);
    }
    v
}

/// Whether the object at coordinates `q` of `state` is a valid configuration
/// of it: pose determined, contacts touching and on their edges, no
/// penetration, inside the workspace.
fn valid(world: &World, state: &ContactState, q: &Coords) -> bool {
    let Some(pose) = state.pose(world.object(), q) else {
        return false;
    };
    state.environment_contacts(world, &pose, None).is_ok() && check_object(world, &pose).is_ok()
}

/// [`valid`] within 1e-12 of the object's size instead of the geometric
/// tolerance: range ends found with it lie on the exact boundary, so that
/// they coincide with the configurations other states compute there.
fn valid_strict(world: &World, state: &ContactState, q: &Coords) -> bool {
    let Some(pose) = state.pose(world.object(), q) else {
        return false;
    };
    let tol = 1e-12 * world.object().size();
    state
        .environment_contacts_within(world, &pose, None, tol)
        .is_ok()
        && check_object_within(world, &pose, tol).is_ok()
}

/// The maximal intervals of `[lo, hi]` where `ok` holds, from samples at
/// most `step` apart, their ends refined by bisection.
fn domain(lo: Real, hi: Real, step: Real, ok: impl Fn(Real) -> bool) -> Vec<(Real, Real)> {
    if hi < lo {
        return Vec::new();
    }
    if hi == lo {
        return if ok(lo) { vec![(lo, lo)] } else { Vec::new() };
    }
    let n = (((hi - lo) / step).ceil() as usize).clamp(16, 200_000);
    let at = |k: usize| {
        if k == n {
            hi
        } else {
            lo + (hi - lo) * k as Real / n as Real
        }
    };
    let refine = |mut good: Real, mut bad: Real| {
        for _ in 0..200 {
            let mid = 0.5 * (good + bad);
            if mid == good || mid == bad || (good - bad).abs() <= 1e-12 * (hi - lo) {
                break;
            }
            if ok(mid) {
                good = mid;
            } else {
                bad = mid;
            }
        }
        good
    };
    let flags: Vec<bool> = (0..=n).map(|k| ok(at(k))).collect();
    let mut out = Vec::new();
    let mut k = 0;
    while k <= n {
        if !flags[k] {
            k += 1;
            continue;
        }
        let start = if k == 0 { lo } else { refine(at(k), at(k - 1)) };
        let mut e = k;
        while e < n && flags[e + 1] {
            e += 1;
        }
        let end = if e == n { hi } else { refine(at(e), at(e + 1)) };
        out.push((start, end));
        k = e + 1;
    }
    out
}

/// Normalises an angle interval so that its middle lies in (-180, 180].
fn normalise(lo: Real, hi: Real) -> (Real, Real) {
    let mid = 0.5 * (lo + hi);
    let shift = 360.0 * ((mid + 180.0) / 360.0).floor();
    let shift = if mid - shift <= -180.0 {
        shift - 360.0
    } else {
        shift
    };
    (lo - shift, hi - shift)
}

/// Intersection of two angle intervals (each under 360° wide).
fn intersect(a: (Real, Real), b: (Real, Real)) -> Option<(Real, Real)> {
    [-360.0, 0.0, 360.0]
        .iter()
        .filter_map(|m| {
            let (lo, hi) = (a.0.max(b.0 + m), a.1.min(b.1 + m));
            (lo <= hi).then_some((lo, hi))
        })
        .max_by(|x, y| (x.1 - x.0).total_cmp(&(y.1 - y.0)))
}

/// Angle of a vector, degrees.
fn angle(v: Vector) -> Real {
    v.y.atan2(v.x).to_degrees()
}

/// The θ interval where a point primitive is locally possible: from the one
/// flush position to the other.
fn local_theta(world: &World, b: &Boundary, p: &Primitive) -> (Real, Real) {
    let o = world.object();
    let n = o.edge_count();
    match *p {
        Primitive::Vertex { vertex, piece } => {
            let on = &b.pieces[piece].edge;
            let start = face_angle(o, vertex, on);
            let (din, dout) = (
                o.edge_direction((vertex + n - 1) % n),
                o.edge_direction(vertex),
            );
            let ext = cross(din, dout).atan2(din.dot(dout)).to_degrees();
            normalise(start, start + ext)
        }
        Primitive::Corner { corner, edge } => {
            let c = &b.corners[corner];
            let start = angle(-c.normals[0]) - angle(o.edge_normal(edge));
            let ext = cross(c.normals[0], c.normals[1])
                .atan2(c.normals[0].dot(c.normals[1]))
                .to_degrees();
            normalise(start, start + ext)
        }
        Primitive::Face { edge, piece } => {
            let t = face_angle(o, edge, &b.pieces[piece].edge);
            (t, t)
        }
    }
}

/// The slide span of a primitive's own edge: a piece's exposed part (within
/// the workspace) or the object edge's length.
fn own_slide(
    world: &World,
    b: &Boundary,
    p: &Primitive,
    name: &str,
) -> Result<(Real, Real), GenerationError> {
    let o = world.object();
    match *p {
        Primitive::Corner { edge, .. } => Ok((0.0, o.edge_length(edge))),
        Primitive::Vertex { piece, .. } | Primitive::Face { piece, .. } => {
            let e = &b.pieces[piece].edge;
            let (mut lo, mut hi) = (e.lo, e.hi);
            if let Primitive::Face { edge, .. } = *p {
                // The face's first vertex, while the face overlaps the piece.
                lo -= o.edge_length(edge);
            }
            if let Some(w) = world.workspace() {
                match w.clip_line(e.origin, e.tangent()) {
                    Some((a, bb)) => {
                        lo = lo.max(a);
                        hi = hi.min(bb);
                    }
                    None => return Ok((1.0, 0.0)),
                }
            }
            if !lo.is_finite() || !hi.is_finite() {
                return Err(GenerationError {
                    field: "workspace".into(),
                    reason: format!(
                        "state `{name}` slides along `{}` without end: give [workspace] with `min` and `max`",
                        b.pieces[piece].name
                    ),
                });
            }
            Ok((lo, hi))
        }
    }
}

/// θ values at which two point primitives on parallel lines are both
/// possible, or `None` when their lines are not parallel.
fn parallel_thetas(world: &World, b: &Boundary, p: &Primitive, q: &Primitive) -> Option<Vec<Real>> {
    crate::contact::state::parallel_thetas(world.object(), &p.contact(b), &q.contact(b))
}

/// A state whose contacts fix θ at `t` and leave its slide free within
/// `span`: a face, or two points on parallel lines. Its lattice is the
/// slides where the configuration is valid (see [`line_values`]); `None`
/// when there are none.
fn slide_line(
    world: &World,
    g: &Generation,
    name: String,
    primitives: Vec<Primitive>,
    contacts: Vec<StateContact>,
    t: Real,
    (slo, shi): (Real, Real),
) -> Result<Option<Draft>, GenerationError> {
    let eps_s = 1e-9 * world.object().size();
    let probe = ContactState::new(
        name.clone(),
        contacts.clone(),
        Coordinate::Determined(t),
        Coordinate::Fixed(0.0),
    );
    let ok = |s: Real| {
        valid_strict(
            world,
            &probe,
            &Coords {
                theta: t,
                slide: Some(s),
            },
        )
    };
    let dom = domain(slo, shi, g.slide_step / 8.0, ok);
    let Some((lo, hi, slides)) = line_values(&dom, g.slide_step, eps_s, "slide")? else {
        return Ok(None);
    };
    let state = ContactState::with_lattice(
        name,
        contacts,
        Coordinate::Determined(t),
        Coordinate::Sampled {
            from: lo,
            to: hi,
            step: g.slide_step,
        },
        StateLattice::default(),
    );
    Ok(Some(Draft {
        primitives,
        state,
        rows: vec![(t, slides)],
        columns: Vec::new(),
    }))
}

/// Three or more object vertices flush on one piece's line at one θ: the
/// two feet of an upside-down U, the teeth of a comb. One state holds them
/// all (θ fixed, sliding along the line): its faces (two neighbouring
/// vertices) and its lone vertices.
struct Support {
    piece: usize,
    theta: Real,
    /// The piece's tangent.
    tangent: Vector,
    /// The flush vertices, ascending.
    flush: Vec<usize>,
    /// Its faces and lone vertices.
    primitives: Vec<Primitive>,
}

impl Support {
    /// Whether the parallel vertex pair `p`, `q` at `t` is redundant: both
    /// flush here, and wherever both rest on the piece every primitive of
    /// this state does too (its lone vertices lie between them along the
    /// line, and each of its faces has a vertex between them), so its
    /// configurations are this state's, with fewer contacts.
    fn covers(&self, world: &World, p: &Primitive, q: &Primitive, t: Real) -> bool {
        let (
            Primitive::Vertex {
                vertex: a,
                piece: pa,
            },
            Primitive::Vertex {
                vertex: c,
                piece: pc,
            },
        ) = (*p, *q)
        else {
            return false;
        };
        if pa != self.piece
            || pc != self.piece
            || !crate::contact::state::angle_close(self.theta, t)
            || !self.flush.contains(&a)
            || !self.flush.contains(&c)
        {
            return false;
        }
        let o = world.object();
        let r = crate::math::Rotation::from_degrees(t);
        let x = |i: usize| self.tangent.dot(r.apply(o.vertex(i)));
        let (lo, hi) = (x(a).min(x(c)), x(a).max(x(c)));
        let tol = 1e-9 * o.size();
        let within = |i: usize| x(i) >= lo - tol && x(i) <= hi + tol;
        self.primitives.iter().all(|prim| match *prim {
            Primitive::Vertex { vertex, .. } => within(vertex),
            Primitive::Face { edge, .. } => within(edge) || within(edge + 1),
            Primitive::Corner { .. } => false,
        })
    }
}

/// The [`Support`] states of every piece, with their drafts: at each θ where
/// an object edge lies flush on the piece's line, or two vertices touch it
/// together, the vertices that touch it, when there are three or more and
/// some slide is valid.
fn supports(
    world: &World,
    b: &Boundary,
    g: &Generation,
) -> Result<(Vec<Support>, Vec<Draft>), GenerationError> {
    let o = world.object();
    let n = o.edge_count();
    let tol = 1e-9 * o.size();
    let (mut out, mut drafts) = (Vec::new(), Vec::new());
    for piece in 0..b.pieces.len() {
        let line = &b.pieces[piece].edge;
        let mut thetas: Vec<Real> = (0..n).map(|j| face_angle(o, j, line)).collect();
        for a in (0..n).filter(|&a| !o.is_reflex(a)) {
            for c in (a + 1..n).filter(|&c| !o.is_reflex(c)) {
                let (p, q) = (
                    Primitive::Vertex { vertex: a, piece },
                    Primitive::Vertex { vertex: c, piece },
                );
                let Some((tlo, thi)) =
                    intersect(local_theta(world, b, &p), local_theta(world, b, &q))
                else {
                    continue;
                };
                for t0 in parallel_thetas(world, b, &p, &q).unwrap_or_default() {
                    thetas.push(t0 + 360.0 * ((0.5 * (tlo + thi) - t0) / 360.0).round());
                }
            }
        }
        let mut seen: Vec<Real> = Vec::new();
        for t in thetas {
            if seen
                .iter()
                .any(|s| crate::contact::state::angle_close(*s, t))
            {
                continue;
            }
            seen.push(t);
            let r = crate::math::Rotation::from_degrees(t);
            let h: Vec<Real> = (0..n)
                .map(|i| line.normal.dot(r.apply(o.vertex(i))))
                .collect();
            let low = h.iter().copied().fold(Real::INFINITY, Real::min);
            let flush: Vec<usize> = (0..n).filter(|&i| h[i] - low <= tol).collect();
            if flush.len() < 3 || flush.iter().any(|&i| o.is_reflex(i)) {
                continue;
            }
            let on = |i: usize| flush.contains(&(i % n));
            let mut prims: Vec<Primitive> = Vec::new();
            for &i in &flush {
                if on(i + 1) {
                    prims.push(Primitive::Face { edge: i, piece });
                } else if !on(i + n - 1) {
                    prims.push(Primitive::Vertex { vertex: i, piece });
                }
            }
            prims.sort();
            let name = prims
                .iter()
                .map(|p| p.name(b))
                .collect::<Vec<_>>()
                .join("+");
            let contacts: Vec<StateContact> = prims.iter().map(|p| p.contact(b)).collect();
            let span = own_slide(world, b, &prims[0], &name)?;
            let Some(draft) = slide_line(world, g, name, prims.clone(), contacts, t, span)? else {
                continue;
            };
            drafts.push(draft);
            out.push(Support {
                piece,
                theta: t,
                tangent: line.tangent(),
                flush,
                primitives: prims,
            });
        }
    }
    Ok((out, drafts))
}

/// Builds the drafts of every state the primitives allow.
fn drafts(world: &World, b: &Boundary, g: &Generation) -> Result<Vec<Draft>, GenerationError> {
    let o = world.object();
    let n = o.edge_count();
    let size = o.size();
    let eps_t = 1e-9;
    let eps_s = 1e-9 * size;
    let mut points = Vec::new();
    let mut faces = Vec::new();
    for piece in 0..b.pieces.len() {
        for j in 0..n {
            faces.push(Primitive::Face { edge: j, piece });
            // A reflex vertex is no support: on an edge, the object beside
            // it would be inside the environment.
            if !o.is_reflex(j) {
                points.push(Primitive::Vertex { vertex: j, piece });
            }
        }
    }
    for corner in 0..b.corners.len() {
        for edge in 0..n {
            points.push(Primitive::Corner { corner, edge });
        }
    }
    let name_of = |ps: &[Primitive]| ps.iter().map(|p| p.name(b)).collect::<Vec<_>>().join("+");
    let mut out: Vec<Draft> = Vec::new();
    let push = |out: &mut Vec<Draft>, d: Draft| -> Result<(), GenerationError> {
        if out.len() >= MAX_STATES {
            return Err(GenerationError {
                field: "environment".into(),
                reason: format!(
                    "the geometry gives more than {MAX_STATES} contact states; write the states by hand"
                ),
            });
        }
        out.push(d);
        Ok(())
    };

    // One point primitive: θ and slide.
    for p in &points {
        let name = name_of(&[*p]);
        let (tlo, thi) = local_theta(world, b, p);
        let (slo, shi) = own_slide(world, b, p, &name)?;
        if shi < slo {
            continue;
        }
        let state = ContactState::with_lattice(
            name,
            vec![p.contact(b)],
            Coordinate::Sampled {
                from: tlo,
                to: thi,
                step: g.theta_step,
            },
            Coordinate::Sampled {
                from: slo,
                to: shi,
                step: g.slide_step,
            },
            StateLattice::default(),
        );
        let rows = values_in(tlo, thi, g.theta_step);
        let cols = values_in(slo, shi, g.slide_step);
        if rows.saturating_mul(cols) > MAX_STATE_POINTS {
            return Err(GenerationError {
                field: if cols > rows {
                    "planner.slide_step"
                } else {
                    "planner.theta_step"
                }
                .into(),
                reason: format!(
                    "state `{}` would have about {rows} x {cols} lattice points, more than {MAX_STATE_POINTS}; coarsen the steps or narrow the workspace",
                    state_name(&[*p], b)
                ),
            });
        }
        let thetas = grid(tlo, thi, g.theta_step, eps_t);
        let columns = grid(slo, shi, g.slide_step, eps_s);
        let mut d = Draft {
            primitives: vec![*p],
            state,
            rows: thetas.into_iter().map(|t| (t, Vec::new())).collect(),
            columns,
        };
        fill_rows(world, &mut d);
        if d.rows.iter().any(|(_, s)| !s.is_empty()) {
            push(&mut out, d)?;
        }
    }

    // A face: slide.
    for p in &faces {
        let name = name_of(&[*p]);
        let Primitive::Face { edge, piece } = *p else {
            unreachable!()
        };
        let t = face_angle(o, edge, &b.pieces[piece].edge);
        let (slo, shi) = own_slide(world, b, p, &name)?;
        let Some(d) = slide_line(world, g, name, vec![*p], vec![p.contact(b)], t, (slo, shi))?
        else {
            continue;
        };
        push(&mut out, d)?;
    }

    // States of one configuration, merged by pose below.
    let mut fixed: Vec<(Pose, Draft)> = Vec::new();
    let single = |state: ContactState, prims: Vec<Primitive>, t: Real| -> Option<(Pose, Draft)> {
        let q = Coords {
            theta: t,
            slide: None,
        };
        let pose = state.pose(o, &q)?;
        Some((
            pose,
            Draft {
                primitives: prims,
                state,
                rows: vec![(t, Vec::new())],
                columns: Vec::new(),
            },
        ))
    };

    // Three or more object points flush on one piece's line.
    let (supports, support_drafts) = supports(world, b, g)?;
    for d in support_drafts {
        push(&mut out, d)?;
    }

    // Two point primitives.
    for (x, p) in points.iter().enumerate() {
        for q in &points[x + 1..] {
            if same_face(p, q, n)
                || vertex_at_corner(b, p, q, n)
                || pinned_at_corner(b, p, q, n)
                || corner_on_vertex(world, p, q)
            {
                continue;
            }
            let (lp, lq) = (local_theta(world, b, p), local_theta(world, b, q));
            let Some((tlo, thi)) = intersect(lp, lq) else {
                continue;
            };
            let name = name_of(&[*p, *q]);
            let contacts = vec![p.contact(b), q.contact(b)];
            if let Some(thetas) = parallel_thetas(world, b, p, q) {
                // θ fixed by the two lines; the position free along them.
                let (slo, shi) = own_slide(world, b, p, &name)?;
                let mut k = 0;
                for t0 in thetas {
                    let t = t0 + 360.0 * ((0.5 * (tlo + thi) - t0) / 360.0).round();
                    if t < tlo - eps_t
                        || t > thi + eps_t
                        || supports.iter().any(|s| s.covers(world, p, q, t))
                    {
                        continue;
                    }
                    let Some(mut d) = slide_line(
                        world,
                        g,
                        name.clone(),
                        vec![*p, *q],
                        contacts.clone(),
                        t,
                        (slo, shi),
                    )?
                    else {
                        continue;
                    };
                    k += 1;
                    if k > 1 {
                        d.state.name = format!("{name}#{k}");
                    }
                    push(&mut out, d)?;
                }
                continue;
            }
            let probe = ContactState::new(
                name.clone(),
                contacts.clone(),
                Coordinate::Fixed(0.0),
                Coordinate::Unused,
            );
            let ok = |t: Real| {
                valid_strict(
                    world,
                    &probe,
                    &Coords {
                        theta: t,
                        slide: None,
                    },
                )
            };
            let dom = domain(tlo, thi, g.theta_step / 8.0, ok);
            let (Some(first), Some(last)) = (dom.first(), dom.last()) else {
                continue;
            };
            if last.1 - first.0 <= eps_t {
                // One configuration only: a 0-DOF state, merged by pose.
                let t = first.0;
                let state = ContactState::new(
                    name.clone(),
                    contacts.clone(),
                    Coordinate::Determined(t),
                    Coordinate::Unused,
                );
                if valid(
                    world,
                    &state,
                    &Coords {
                        theta: t,
                        slide: None,
                    },
                ) {
                    fixed.extend(single(state, vec![*p, *q], t));
                }
                continue;
            }
            let Some((lo, hi, thetas)) = line_values(&dom, g.theta_step, eps_t, "theta")? else {
                continue;
            };
            let state = ContactState::with_lattice(
                name,
                contacts,
                Coordinate::Sampled {
                    from: lo,
                    to: hi,
                    step: g.theta_step,
                },
                Coordinate::Unused,
                StateLattice::default(),
            );
            push(
                &mut out,
                Draft {
                    primitives: vec![*p, *q],
                    state,
                    rows: thetas.into_iter().map(|t| (t, Vec::new())).collect(),
                    columns: Vec::new(),
                },
            )?;
        }
    }

    // A face and a point, or two faces: one configuration.
    for (x, f) in faces.iter().enumerate() {
        let Primitive::Face { edge, piece } = *f else {
            unreachable!()
        };
        let t = face_angle(o, edge, &b.pieces[piece].edge);
        let others = faces[x + 1..].iter().chain(points.iter());
        for q in others {
            if face_covers(f, q, n) || pinned_at_corner(b, f, q, n) {
                continue;
            }
            let mut prims = vec![*f, *q];
            prims.sort();
            let contacts: Vec<StateContact> = prims.iter().map(|p| p.contact(b)).collect();
            let state = ContactState::new(
                name_of(&prims),
                contacts,
                Coordinate::Determined(t),
                Coordinate::Unused,
            );
            let q0 = Coords {
                theta: t,
                slide: None,
            };
            if let Primitive::Face {
                edge: e2,
                piece: p2,
            } = *q
            {
                let t2 = face_angle(o, e2, &b.pieces[p2].edge);
                let d = (t2 - t + 180.0).rem_euclid(360.0) - 180.0;
                if d.abs() > 1e-7 {
                    continue;
                }
            }
            if !valid(world, &state, &q0) {
                continue;
            }
            let pose = state.pose(o, &q0).expect("valid");
            let d = Draft {
                primitives: prims,
                state,
                rows: vec![(t, Vec::new())],
                columns: Vec::new(),
            };
            fixed.push((pose, d));
        }
    }
    // One state per pose: the one with the most contacts for the LP.
    let tol = 1e-6 * size;
    let mut kept: Vec<(Pose, Draft)> = Vec::new();
    for (pose, d) in fixed {
        let weight = lp_contacts(&d);
        match kept
            .iter_mut()
            .find(|(p, _)| same_pose(p, &pose, size, tol))
        {
            Some((_, k)) if lp_contacts(k) >= weight => {}
            Some(slot) => *slot = (pose, d),
            None => kept.push((pose, d)),
        }
    }
    for (_, d) in kept {
        push(&mut out, d)?;
    }
    Ok(out)
}

fn lp_contacts(d: &Draft) -> usize {
    d.state.contact_elements().len()
}

/// Whether two poses are one within `tol` (angles weighed by `size`).
pub fn same_pose(a: &Pose, b: &Pose, size: Real, tol: Real) -> bool {
    let dt = (a.theta_deg - b.theta_deg + 180.0).rem_euclid(360.0) - 180.0;
    (a.position - b.position).length() <= tol && dt.to_radians().abs() * size <= tol
}

/// A vertex pair on one piece that is the face between them.
fn same_face(p: &Primitive, q: &Primitive, n: usize) -> bool {
    match (*p, *q) {
        (
            Primitive::Vertex {
                vertex: a,
                piece: e1,
            },
            Primitive::Vertex {
                vertex: c,
                piece: e2,
            },
        ) => e1 == e2 && ((a + 1) % n == c || (c + 1) % n == a),
        _ => false,
    }
}

/// An object vertex on a piece that ends at a corner, with that corner on an
/// edge at the vertex: the vertex sits on the corner, a contact without a
/// normal; the states on either side hold it.
fn vertex_at_corner(b: &Boundary, p: &Primitive, q: &Primitive, n: usize) -> bool {
    let (v, piece, corner, edge) = match (*p, *q) {
        (Primitive::Vertex { vertex, piece }, Primitive::Corner { corner, edge })
        | (Primitive::Corner { corner, edge }, Primitive::Vertex { vertex, piece }) => {
            (vertex, piece, corner, edge)
        }
        _ => return false,
    };
    let at_vertex = v == edge || v == (edge + 1) % n;
    let c = b.corners[corner].point;
    let scale = 1e-9 * (1.0 + c.length());
    let ends = b.pieces[piece].ends();
    at_vertex && ends.iter().flatten().any(|e| (*e - c).length() <= scale)
}

/// Whether two primitives put one environment corner on two object edges
/// that meet at a convex object vertex: the corner then sits on the vertex,
/// a contact without a normal. (Where the edges meet at a reflex vertex, the
/// corner sits in a notch and touches both: two real contacts.)
fn corner_on_vertex(world: &World, p: &Primitive, q: &Primitive) -> bool {
    let o = world.object();
    match (*p, *q) {
        (
            Primitive::Corner {
                corner: c1,
                edge: e1,
            },
            Primitive::Corner {
                corner: c2,
                edge: e2,
            },
        ) if c1 == c2 => o.shared_vertex(e1, e2).is_some_and(|v| !o.is_reflex(v)),
        _ => false,
    }
}

/// Whether two primitives put one object vertex on two lines that meet at a
/// convex corner of the environment: the vertex then sits on the corner,
/// where no contact normal is defined, in every configuration of the pair.
/// (At a concave corner, as a floor meets a wall, both contacts are real.)
fn pinned_at_corner(b: &Boundary, p: &Primitive, q: &Primitive, n: usize) -> bool {
    let (ip, iq) = (p.incidences(n), q.incidences(n));
    for &(kp, vp, ep) in &ip {
        for &(kq, vq, eq) in &iq {
            if kp != 0 || kq != 0 || vp != vq || ep == eq {
                continue;
            }
            let (a, c) = (&b.pieces[ep].edge, &b.pieces[eq].edge);
            let det = cross(a.normal, c.normal);
            if det.abs() <= 1e-12 {
                continue;
            }
            // n_a · x = n_a · o_a and n_c · x = n_c · o_c.
            let (ba, bc) = (a.normal.dot(a.origin), c.normal.dot(c.origin));
            let x = Vector::new(
                (ba * c.normal.y - bc * a.normal.y) / det,
                (a.normal.x * bc - c.normal.x * ba) / det,
            );
            let near = 1e-9 * (1.0 + x.length());
            if b.corners.iter().any(|k| (k.point - x).length() <= near) {
                return true;
            }
        }
    }
    false
}

/// Whether point or face `q` is part of face `f` (its own vertices on its
/// piece, or the same piece).
fn face_covers(f: &Primitive, q: &Primitive, n: usize) -> bool {
    let Primitive::Face { edge, piece } = *f else {
        return false;
    };
    match *q {
        Primitive::Vertex { vertex, piece: p2 } => {
            p2 == piece && (vertex == edge || vertex == (edge + 1) % n)
        }
        Primitive::Face { piece: p2, .. } => p2 == piece,
        Primitive::Corner { .. } => false,
    }
}

/// Fills a 2-DOF draft's rows: each row holds its columns from the first
/// valid one to the last (invalid ones between them stay: they separate what
/// is not connected), plus the points entered into it alone.
fn fill_rows(world: &World, d: &mut Draft) {
    for (t, slides) in &mut d.rows {
        let mut extra: Vec<Real> = slides
            .iter()
            .copied()
            .filter(|s| d.columns.binary_search_by(|c| c.total_cmp(s)).is_err())
            .collect();
        let ok: Vec<bool> = d
            .columns
            .iter()
            .map(|&s| {
                valid(
                    world,
                    &d.state,
                    &Coords {
                        theta: *t,
                        slide: Some(s),
                    },
                )
            })
            .collect();
        let first = ok.iter().position(|&x| x);
        let last = ok.iter().rposition(|&x| x);
        let mut row = match (first, last) {
            (Some(a), Some(b)) => d.columns[a..=b].to_vec(),
            _ => Vec::new(),
        };
        for s in extra.drain(..) {
            let k = row.partition_point(|&x| x < s);
            row.insert(k, s);
        }
        *slides = row;
    }
}

/// Enters the configuration `q` (coordinates of `d`) into `d`'s lattice: as
/// a column of a 2-DOF state when `column`, else as a point alone.
fn enter(world: &World, d: &mut Draft, q: &Coords, column: bool) -> bool {
    let size = world.object().size();
    let (eps_t, eps_s) = (1e-9, 1e-9 * size);
    let mut created = false;
    let row = match d
        .rows
        .iter()
        .position(|(t, _)| (t - q.theta).abs() <= eps_t)
    {
        Some(r) => r,
        None if d.state.theta.is_sampled() => {
            created = true;
            let k = d.rows.partition_point(|(t, _)| *t < q.theta);
            d.rows.insert(k, (q.theta, Vec::new()));
            if d.dof() == 2 {
                // A new row of a 2-DOF state takes every column.
                let mut one = Draft {
                    primitives: Vec::new(),
                    state: d.state.clone(),
                    rows: vec![(q.theta, Vec::new())],
                    columns: d.columns.clone(),
                };
                fill_rows(world, &mut one);
                d.rows[k].1 = one.rows.remove(0).1;
            }
            k
        }
        None => return false,
    };
    let Some(s) = q.slide else {
        return created;
    };
    if !d.state.slide.is_sampled() {
        return false;
    }
    if d.dof() == 2 && column {
        if !insert_value(&mut d.columns, s, eps_s) {
            return insert_value(&mut d.rows[row].1, s, eps_s);
        }
        for (t, slides) in &mut d.rows {
            let here = Coords {
                theta: *t,
                slide: Some(s),
            };
            if (*t - q.theta).abs() <= eps_t || valid(world, &d.state, &here) {
                insert_value(slides, s, eps_s);
            }
        }
        true
    } else {
        insert_value(&mut d.rows[row].1, s, eps_s)
    }
}

/// Generates the contact states of `world` and their graph, with `start` and
/// `goal` entered into the states that hold them. The states come back in a
/// deterministic order: 2-DOF, then faces, then pairs, then 0-DOF.
pub fn generate(
    world: &World,
    g: &Generation,
    start: &Pose,
    goal: &Pose,
) -> Result<(Vec<ContactState>, ContactGraph), GenerationError> {
    let o = world.object();
    let size = o.size();
    let tol = 1e-6 * size;
    let b = boundary::boundary(world, size);
    let mut drafts = drafts(world, &b, g)?;
    // θ spans, to skip pairs that cannot share a configuration.
    let spans: Vec<(Real, Real)> = drafts
        .iter()
        .map(|d| d.state.theta.span().expect("θ has a value"))
        .collect();
    let angle_tol = (tol / size).to_degrees();
    let within = |t: Real, (lo, hi): (Real, Real)| {
        let mid = 0.5 * (lo + hi);
        let t = t + 360.0 * ((mid - t) / 360.0).round();
        t >= lo - angle_tol && t <= hi + angle_tol
    };
    // Per pair of states: shared lattice points and the sum of their
    // centroid configurations.
    let mut shared: BTreeMap<(usize, usize), (usize, [Real; 3])> = BTreeMap::new();
    let centroid_pose = |p: &Pose| {
        let c = p.transform_point(o.centroid());
        [c.x, c.y, p.theta_deg]
    };
    // Three rounds of meeting points: what one round enters may meet a third
    // state in the next.
    let mut fresh: Vec<Vec<Coords>> = drafts
        .iter()
        .map(|d| d.lattice().points().to_vec())
        .collect();
    for _round in 0..3 {
        let mut next: Vec<Vec<Coords>> = vec![Vec::new(); drafts.len()];
        for from in 0..drafts.len() {
            let poses: Vec<Pose> = fresh[from]
                .iter()
                .filter_map(|q| drafts[from].state.pose(o, q))
                .collect();
            for to in 0..drafts.len() {
                if to == from {
                    continue;
                }
                // Points of a two-contact state enter a 2-DOF state alone.
                let column = !(drafts[from].primitives.len() == 2
                    && drafts[from].primitives.iter().all(Primitive::is_point)
                    && drafts[from].dof() == 1
                    && drafts[from].state.theta.is_sampled());
                for pose in &poses {
                    if !within(pose.theta_deg, spans[to]) {
                        continue;
                    }
                    let Some(q) = drafts[to].state.coords_at(world, pose, tol) else {
                        continue;
                    };
                    let key = (from.min(to), from.max(to));
                    let entry = shared.entry(key).or_insert((0, [0.0; 3]));
                    let c = centroid_pose(pose);
                    // θ summed near the first one, so that means do not wrap.
                    let t = if entry.0 == 0 {
                        c[2]
                    } else {
                        let first = entry.1[2] / entry.0 as Real;
                        c[2] + 360.0 * ((first - c[2]) / 360.0).round()
                    };
                    entry.0 += 1;
                    entry.1[0] += c[0];
                    entry.1[1] += c[1];
                    entry.1[2] += t;
                    if enter(world, &mut drafts[to], &q, column) {
                        next[to].push(q);
                    }
                }
            }
        }
        if next.iter().all(Vec::is_empty) {
            break;
        }
        fresh = next;
    }
    // The start and goal: columns of every state that holds them.
    let mut start_states = Vec::new();
    let mut goal_states = Vec::new();
    for (s, d) in drafts.iter_mut().enumerate() {
        for (pose, list) in [(start, &mut start_states), (goal, &mut goal_states)] {
            if let Some(q) = d.state.coords_at(world, pose, tol) {
                enter(world, d, &q, true);
                list.push(s);
            }
        }
    }
    let states: Vec<ContactState> = drafts
        .iter()
        .map(|d| {
            let mut st = d.state.clone();
            st.lattice = d.lattice();
            st
        })
        .collect();
    let info: Vec<StateInfo> = drafts
        .iter()
        .zip(&states)
        .map(|(d, st)| StateInfo {
            primitives: d.primitives.clone(),
            dof: d.dof(),
            mean: mean_configuration(world, st),
        })
        .collect();
    let edges = shared
        .iter()
        .map(|(&(a, c), &(count, sum))| {
            let meeting = sum.map(|x| x / count as Real);
            StateEdge {
                a,
                b: c,
                meeting,
                cost: size
                    + metric(info[a].mean, meeting, size)
                    + metric(meeting, info[c].mean, size),
                shared: count,
            }
        })
        .collect();
    let graph = ContactGraph {
        start_pose: centroid_pose(start),
        goal_pose: centroid_pose(goal),
        size,
        boundary: b,
        info,
        edges,
        start: start_states,
        goal: goal_states,
    };
    Ok((states, graph))
}

/// Mean centroid position and θ over a state's valid lattice points (all
/// points when none is valid).
fn mean_configuration(world: &World, st: &ContactState) -> [Real; 3] {
    let o = world.object();
    let mut sum = [0.0; 3];
    let mut count = 0.0;
    for q in st.lattice().points() {
        if !valid(world, st, q) {
            continue;
        }
        let p = st.pose(o, q).expect("valid");
        let c = p.transform_point(o.centroid());
        sum[0] += c.x;
        sum[1] += c.y;
        sum[2] += p.theta_deg;
        count += 1.0;
    }
    if count == 0.0 {
        return [0.0; 3];
    }
    sum.map(|x| x / count)
}

/// The rough distance between two centroid configurations: the centroid's
/// displacement plus `size` × the turn (radians).
fn metric(a: [Real; 3], c: [Real; 3], size: Real) -> Real {
    let dt = (a[2] - c[2] + 180.0).rem_euclid(360.0) - 180.0;
    ((a[0] - c[0]).powi(2) + (a[1] - c[1]).powi(2)).sqrt() + size * dt.to_radians().abs()
}

/// A pose to picture a state by: its valid lattice point nearest its mean
/// configuration `mean` ([`StateInfo::mean`]: the centroid's distance plus
/// the object's size × the angle between them), the middle lattice point
/// when none is valid; `None` for an empty lattice.
pub fn typical_pose(world: &World, state: &ContactState, mean: [Real; 3]) -> Option<Pose> {
    let o = world.object();
    let size = o.size();
    let distance = |p: &Pose| {
        let c = p.transform_point(o.centroid());
        let dt = (p.theta_deg - mean[2] + 180.0).rem_euclid(360.0) - 180.0;
        ((c.x - mean[0]).powi(2) + (c.y - mean[1]).powi(2)).sqrt() + size * dt.to_radians().abs()
    };
    let points = state.lattice().points();
    let best = points
        .iter()
        .filter(|q| valid(world, state, q))
        .filter_map(|q| state.pose(o, q))
        .min_by(|a, b| distance(a).total_cmp(&distance(b)));
    best.or_else(|| state.pose(o, points.get(points.len() / 2)?))
}

impl ContactGraph {
    /// The `k` shortest paths from a start state to a goal state by rough
    /// cost, cheapest first (Yen's algorithm; ties in the deterministic order
    /// `pathfinding` gives).
    ///
    /// A path runs from the start pose through the meeting configurations of
    /// the edges it takes to the goal pose: its cost is the rough distance
    /// (see [`metric`]) from each to the next, plus one object size per
    /// change of state. The search therefore runs over directed edges: from
    /// edge A→B to edge B→C. A state that holds both start and goal is a path
    /// of its own, costing the distance between them.
    pub fn paths(&self, k: usize) -> Vec<StatePath> {
        #[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
        enum Node {
            Source,
            /// Directed edge: (edge index, reversed).
            Pass(usize, bool),
            /// A state holding both start and goal, taken alone.
            Alone(usize),
            Sink,
        }
        let ends = |e: usize, rev: bool| {
            let x = &self.edges[e];
            if rev { (x.b, x.a) } else { (x.a, x.b) }
        };
        let unit = 1e-9 * self.size;
        let fixed = |c: Real| (c / unit).round() as u64;
        let size = self.size;
        let holds = |list: &[usize], s: usize| list.binary_search(&s).is_ok();
        let successors = |node: &Node| -> Vec<(Node, u64)> {
            match *node {
                Node::Source => {
                    let mut out = Vec::new();
                    for (e, x) in self.edges.iter().enumerate() {
                        for rev in [false, true] {
                            let (from, _) = ends(e, rev);
                            if holds(&self.start, from) {
                                let c = metric(self.start_pose, x.meeting, size) + size;
                                out.push((Node::Pass(e, rev), fixed(c)));
                            }
                        }
                    }
                    for &s in &self.start {
                        if holds(&self.goal, s) {
                            let c = metric(self.start_pose, self.goal_pose, size);
                            out.push((Node::Alone(s), fixed(c)));
                        }
                    }
                    out
                }
                Node::Alone(_) => vec![(Node::Sink, 0)],
                Node::Pass(e, rev) => {
                    let (from, to) = ends(e, rev);
                    let here = self.edges[e].meeting;
                    let mut out = Vec::new();
                    for (f, x) in self.edges.iter().enumerate() {
                        for r2 in [false, true] {
                            let (a, c) = ends(f, r2);
                            if a == to && c != from {
                                let cost = metric(here, x.meeting, size) + size;
                                out.push((Node::Pass(f, r2), fixed(cost)));
                            }
                        }
                    }
                    if holds(&self.goal, to) {
                        out.push((Node::Sink, fixed(metric(here, self.goal_pose, size))));
                    }
                    out
                }
                Node::Sink => Vec::new(),
            }
        };
        pathfinding::directed::yen::yen(&Node::Source, successors, |n| *n == Node::Sink, k)
            .into_iter()
            .map(|(path, cost)| {
                let mut states = Vec::new();
                for node in &path {
                    match *node {
                        Node::Alone(s) => states.push(s),
                        Node::Pass(e, rev) => {
                            let (a, c) = ends(e, rev);
                            if states.is_empty() {
                                states.push(a);
                            }
                            states.push(c);
                        }
                        _ => {}
                    }
                }
                StatePath {
                    states,
                    cost: cost as Real * unit,
                }
            })
            .collect()
    }
    /// The states on the first `k` paths and on every further path as cheap
    /// as the k-th (up to [`MAX_TIED_PATHS`] paths in all), ascending, the
    /// paths, and whether they are all the paths there are. Ties are common:
    /// an upside-down U rests in its two-foot state, in each foot's and on
    /// each of its corners at the start and the goal, and every one-state
    /// path then costs the same; which of them the k come from would
    /// otherwise be an accident of order.
    pub fn elaborated(&self, k: usize) -> (Vec<usize>, Vec<StatePath>, bool) {
        self.elaborated_with(k, true)
    }

    /// [`ContactGraph::elaborated`], with the paths tied with the k-th only
    /// when `ties` (the planner leaves them out where they would take the
    /// lattice over its budget).
    pub fn elaborated_with(&self, k: usize, ties: bool) -> (Vec<usize>, Vec<StatePath>, bool) {
        let mut paths = self.paths(k);
        let mut exhausted = paths.len() < k;
        if let (true, false, Some(last)) = (ties, exhausted, paths.last().map(|p| p.cost)) {
            // Costs are sums of per-segment rounded units: equal within a few.
            let tied = |c: Real| c <= last + 16e-9 * self.size;
            let mut m = k;
            while !exhausted && m < MAX_TIED_PATHS && paths.last().is_some_and(|p| tied(p.cost)) {
                m = (2 * m).min(MAX_TIED_PATHS);
                paths = self.paths(m);
                exhausted = paths.len() < m;
            }
            if let Some(cut) = paths.iter().position(|p| !tied(p.cost)) {
                paths.truncate(cut.max(k));
                exhausted = false;
            }
        }
        let mut states: Vec<usize> = paths.iter().flat_map(|p| p.states.clone()).collect();
        states.sort_unstable();
        states.dedup();
        (states, paths, exhausted)
    }
}
