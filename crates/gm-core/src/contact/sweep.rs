//! The continuous check of a displacement arc: the object and its finger
//! disks, moving together along a state's coordinate segment, penetrate
//! nothing (beyond [`GEOMETRY_TOLERANCE`]) anywhere between its ends, not
//! only at sample points.
//!
//! Entry point: [`check_sweep`], called by the arc test both graph modes
//! share, over a world's [`SweepShapes`] computed once.
//!
//! **Why it is sound.** Let s in [0, 1] run along the segment and x(s) be
//! the object frame's origin, θ(s) affine in s (turning by ω radians over
//! the segment). [`ContactState::segment_bounds`] bounds A ≥ sup |x''|
//! and V ≥ sup |x'|. A body point p (object frame) is at x(s) + R(θ(s)) p,
//! so its acceleration is at most A + ω² |p|; its velocity at an end is
//! exact (the state's twist). Every test below proves a function g(s) ≥
//! -tol on an interval [s_a, s_b] of length H from an end value g(s_a), the
//! end derivative g'(s_a) and a bound K ≥ |g''| by Taylor's theorem:
//! g(s_a + τ) ≥ g(s_a) + g'(s_a) τ - K τ² / 2, a concave bound whose least
//! value on [0, H] is at τ = 0 or τ = H (likewise from s_b, or from both
//! ends on the two halves). An interval where no test proves it is halved,
//! up to [`MAX_DEPTH`] times; past that the arc is refused.
//!
//! - *An object piece P (convex) against an environment piece Q (convex,
//!   or a half-plane).* P and Q overlap by at most tol if some line of an
//!   edge of Q (Q on its inner side) has every vertex of P at height ≥ -tol
//!   above it, or some line of an edge of P has every vertex of Q at height ≥
//!   -tol outside it (separating axes). Heights of P's vertices above a
//!   fixed line: K = A + ω² |p|. Heights of Q's vertex q outside P's edge
//!   line, in the object frame l(s) = R(θ)ᵀ (q - x): |l''| ≤ ω² |q - x| +
//!   2 |ω| V + A, with |q - x| ≤ |q - x(s_a)| + V H.
//! - *The state's own contacts* are left out of these heights: an object
//!   vertex of a vertex or face contact on its environment edge's line, an
//!   environment corner of a corner contact on its object edge's line. Along
//!   a turn they solve the pose's own equations exactly at every s; along a
//!   slide (θ fixed) their heights are affine in s and zero at both ends.
//! - *A finger disk (centre c, radius r) against a half-plane*: the centre's
//!   height less r, as above. *Against a convex polygon*: the signed
//!   distance from c to the polygon less r is 1-Lipschitz in c, and c moves
//!   by at most |c'(s_a)| τ + (A + ω² |c|) τ² / 2.
//! - *The workspace*: every object vertex's height inside each of its four
//!   sides.
//!
//! Finger pairs are fixed on the object and do not change along an arc.

use crate::contact::geometry::{FingerPoint, GEOMETRY_TOLERANCE, GeometryFault};
use crate::contact::state::{ContactState, Coords, StateContact};
use crate::math::{Pose, Real, Rotation, Vector, cross, segment_distance, vector};
use crate::world::{ElementShape, World};

/// The most times an interval of an arc is halved before the arc is refused.
pub const MAX_DEPTH: u32 = 12;

/// One end of an interval: where the object is and how fast it moves.
#[derive(Clone, Copy)]
struct End {
    s: Real,
    pose: Pose,
    /// The pose's rotation, computed once: every body point asks for it.
    rotation: Rotation,
    /// dx/ds of the object frame's origin.
    velocity: Vector,
}

/// A convex environment piece: a half-plane (one line) or a polygon.
enum Piece {
    Line { normal: Vector, offset: Real },
    Polygon(Vec<Vector>),
}

/// The object's pieces and the environment's, as the sweep tests them:
/// the same for every arc of a world, so computed once ([`Self::of_world`]).
pub struct SweepShapes {
    /// Object pieces: vertices (object frame) with their object vertex index.
    pieces: Vec<Vec<(Vector, Option<usize>)>>,
    /// The environment's convex pieces, then the workspace's four sides.
    env: Vec<Piece>,
    tol: Real,
}

impl SweepShapes {
    /// The shapes of `world`.
    pub fn of_world(world: &World) -> Self {
        let object = &world.object;
        let tol = GEOMETRY_TOLERANCE * object.size;
        let near = |p: Vector, q: Vector| (p - q).length() <= tol;
        let pieces = object
            .pieces
            .iter()
            .map(|piece| {
                piece
                    .points()
                    .iter()
                    .map(|&p| {
                        (
                            p,
                            (0..object.edge_count()).find(|&i| near(object.vertex(i), p)),
                        )
                    })
                    .collect()
            })
            .collect();
        let mut env = Vec::with_capacity(world.environment.len() + 4);
        for e in &world.environment {
            match &e.shape {
                ElementShape::HalfPlane { point, normal, .. } => env.push(Piece::Line {
                    normal: *normal,
                    offset: normal.dot(*point),
                }),
                ElementShape::Polygon { pieces, .. } => {
                    env.extend(pieces.iter().map(|p| Piece::Polygon(p.clone())));
                }
            }
        }
        if let Some(w) = &world.workspace {
            for (normal, at) in [
                (vector(1.0, 0.0), w.min),
                (vector(0.0, 1.0), w.min),
                (vector(-1.0, 0.0), w.max),
                (vector(0.0, -1.0), w.max),
            ] {
                // The inside of the box is the free side of each wall.
                env.push(Piece::Line {
                    normal,
                    offset: normal.dot(at),
                });
            }
        }
        Self { pieces, env, tol }
    }
}

/// What stays fixed over one arc.
struct Sweep<'a> {
    world: &'a World,
    state: &'a ContactState,
    a: Coords,
    b: Coords,
    /// ω: radians per unit s.
    omega: Real,
    speed: Real,
    accel: Real,
    tol: Real,
    /// Object pieces: vertices (object frame) with their object vertex index.
    pieces: &'a [Vec<(Vector, Option<usize>)>],
    /// Finger disk centres, object frame.
    disks: Vec<Vector>,
    radius: Real,
    env: &'a [Piece],
}

/// Checks that the object with fingers at `fingers` (their cells) moves from
/// coordinates `a` to `b` of `state` (one coordinate changing) without
/// penetrating the environment or leaving the workspace by more than the
/// geometric tolerance at any point between (see the module docs). The ends
/// themselves are the nodes' and are checked where nodes are. `shapes` are
/// `world`'s ([`SweepShapes::of_world`]).
pub fn check_sweep(
    world: &World,
    shapes: &SweepShapes,
    state: &ContactState,
    a: &Coords,
    b: &Coords,
    fingers: &[FingerPoint],
) -> Result<(), GeometryFault> {
    let sweep = Sweep::new(world, shapes, state, a, b, fingers)?;
    let ends = [sweep.end(0.0)?, sweep.end(1.0)?];
    sweep.run(ends)
}

/// [`check_sweep`] where the poses of `a` and `b` and the velocities dx/ds
/// of the object frame's origin there (the state's twist along the segment)
/// are known already, as the arc test knows them at its first and last
/// points.
#[allow(clippy::too_many_arguments)]
pub(crate) fn check_sweep_between(
    world: &World,
    shapes: &SweepShapes,
    state: &ContactState,
    a: &Coords,
    b: &Coords,
    ends: [(Pose, Vector); 2],
    fingers: &[FingerPoint],
) -> Result<(), GeometryFault> {
    let sweep = Sweep::new(world, shapes, state, a, b, fingers)?;
    let [(pa, va), (pb, vb)] = ends;
    sweep.run([End::new(0.0, pa, va), End::new(1.0, pb, vb)])
}

impl End {
    fn new(s: Real, pose: Pose, velocity: Vector) -> Self {
        Self {
            s,
            rotation: pose.rotation(),
            pose,
            velocity,
        }
    }
}

impl<'a> Sweep<'a> {
    /// What stays fixed over the arc from `a` to `b`.
    fn new(
        world: &'a World,
        shapes: &'a SweepShapes,
        state: &'a ContactState,
        a: &Coords,
        b: &Coords,
        fingers: &[FingerPoint],
    ) -> Result<Self, GeometryFault> {
        let (speed, accel) = state
            .segment_bounds(&world.object, a, b)
            .ok_or(GeometryFault::Undetermined)?;
        let r = world.fingers.radius;
        Ok(Sweep {
            world,
            state,
            a: *a,
            b: *b,
            omega: (b.theta - a.theta).to_radians(),
            speed,
            accel,
            tol: shapes.tol,
            pieces: &shapes.pieces,
            disks: fingers.iter().map(|f| f.point + f.normal * r).collect(),
            radius: r,
            env: &shapes.env,
        })
    }

    /// Proves every pair (body part, environment piece) between `ends`.
    fn run(&self, ends: [End; 2]) -> Result<(), GeometryFault> {
        let parts = self.pieces.len() + self.disks.len();
        let mut pending = Vec::with_capacity(parts * self.env.len());
        pending.extend((0..parts).flat_map(|part| (0..self.env.len()).map(move |e| (part, e))));
        self.interval(ends[0], ends[1], &mut pending, 0)
    }
}

impl Sweep<'_> {
    fn end(&self, s: Real) -> Result<End, GeometryFault> {
        let q = self.a.lerp(&self.b, s);
        let pose = self
            .state
            .pose(&self.world.object, &q)
            .ok_or(GeometryFault::Undetermined)?;
        let (axis, step) = if self.a.theta != self.b.theta {
            (crate::contact::Axis::Theta, self.b.theta - self.a.theta)
        } else {
            let d = self.b.slide.unwrap_or(0.0) - self.a.slide.unwrap_or(0.0);
            (crate::contact::Axis::Slide, d)
        };
        let twist = self
            .state
            .twist(&self.world.object, &q, &pose, axis)
            .scaled(step);
        Ok(End::new(s, pose, twist.linear))
    }

    /// Proves every pair in `pending` (body part, environment piece) on the
    /// interval, halving it for those no test proves.
    fn interval(
        &self,
        a: End,
        b: End,
        pending: &mut Vec<(usize, usize)>,
        depth: u32,
    ) -> Result<(), GeometryFault> {
        pending.retain(|&(part, e)| !self.proved(part, e, &a, &b));
        let Some(&(part, e)) = pending.first() else {
            return Ok(());
        };
        if depth >= MAX_DEPTH {
            return Err(self.fault(part, e));
        }
        let m = self.end(0.5 * (a.s + b.s))?;
        let mut right = pending.clone();
        self.interval(a, m, pending, depth + 1)?;
        self.interval(m, b, &mut right, depth + 1)
    }

    fn fault(&self, part: usize, e: usize) -> GeometryFault {
        let element = self.element_of(e);
        if part < self.pieces.len() {
            match element {
                Some(element) => GeometryFault::ObjectPenetrates {
                    element,
                    depth: Real::NAN,
                },
                None => GeometryFault::OutsideWorkspace { vertex: 0 },
            }
        } else {
            GeometryFault::FingerPenetrates {
                finger: part - self.pieces.len(),
                element: element.unwrap_or(0),
            }
        }
    }

    /// The element of environment piece `e`, or `None` for a workspace wall.
    fn element_of(&self, e: usize) -> Option<usize> {
        let mut k = 0;
        for (i, el) in self.world.environment.iter().enumerate() {
            k += match &el.shape {
                ElementShape::HalfPlane { .. } => 1,
                ElementShape::Polygon { pieces, .. } => pieces.len(),
            };
            if e < k {
                return Some(i);
            }
        }
        None
    }

    /// Whether g ≥ -tol on the interval, from g and g' at both ends and K ≥
    /// |g''| (see the module docs).
    fn bounded(&self, ga: (Real, Real), gb: (Real, Real), k: Real, h: Real) -> bool {
        let tol = self.tol;
        let from = |g: Real, dg: Real, span: Real| {
            g >= -tol && g + dg * span - 0.5 * k * span * span >= -tol
        };
        from(ga.0, ga.1, h)
            || from(gb.0, -gb.1, h)
            || (from(ga.0, ga.1, 0.5 * h) && from(gb.0, -gb.1, 0.5 * h))
    }

    /// A body point's world position and velocity (per unit s) at `end`.
    fn motion(&self, p: Vector, end: &End) -> (Vector, Vector) {
        let r = end.rotation;
        let arm = r.apply(p);
        (
            end.pose.position + arm,
            end.velocity + vector(-arm.y, arm.x) * self.omega,
        )
    }

    fn proved(&self, part: usize, e: usize, a: &End, b: &End) -> bool {
        let h = b.s - a.s;
        let w = self.omega;
        if let Some(piece) = self.pieces.get(part) {
            let fixed_lines = |normal: Vector, offset: Real| {
                piece.iter().all(|&(p, index)| {
                    if index.is_some_and(|i| self.own_vertex(i, normal, offset)) {
                        return true;
                    }
                    let k = self.accel + w * w * p.length();
                    let height = |end: &End| {
                        let (x, v) = self.motion(p, end);
                        (normal.dot(x) - offset, normal.dot(v))
                    };
                    self.bounded(height(a), height(b), k, h)
                })
            };
            return match &self.env[e] {
                Piece::Line { normal, offset } => fixed_lines(*normal, *offset),
                Piece::Polygon(q) => {
                    let n = q.len();
                    (0..n).any(|i| {
                        let (p0, p1) = (q[i], q[(i + 1) % n]);
                        let normal = outward(p0, p1);
                        fixed_lines(normal, normal.dot(p0))
                    }) || (0..piece.len()).any(|i| self.object_line_separates(piece, i, q, a, b))
                }
            };
        }
        if self.element_of(e).is_none() {
            // Only the object's vertices must stay in the workspace.
            return true;
        }
        let c = self.disks[part - self.pieces.len()];
        let r = self.radius;
        let k = self.accel + w * w * c.length();
        match &self.env[e] {
            Piece::Line { normal, offset } => {
                let height = |end: &End| {
                    let (x, v) = self.motion(c, end);
                    (normal.dot(x) - offset - r, normal.dot(v))
                };
                self.bounded(height(a), height(b), k, h)
            }
            Piece::Polygon(q) => {
                // Signed distance of the centre less r, 1-Lipschitz in the
                // centre: its change is bounded by the centre's travel.
                let n = q.len();
                let gap = |end: &End| {
                    let (x, v) = self.motion(c, end);
                    let d = (0..n)
                        .map(|i| segment_distance(x, q[i], q[(i + 1) % n]))
                        .fold(Real::INFINITY, Real::min);
                    let inside = (0..n).all(|i| cross(q[(i + 1) % n] - q[i], x - q[i]) > 0.0);
                    ((if inside { -d } else { d }) - r, v.length())
                };
                let (ga, gb) = (gap(a), gap(b));
                // g(τ) ≥ g(0) - |c'| τ - K τ² / 2: the Taylor test with g' = -|c'|.
                self.bounded((ga.0, -ga.1), (gb.0, gb.1), k, h)
            }
        }
    }

    /// Whether the line of edge `i` of object piece `piece` has every
    /// vertex of environment polygon `q` outside it over the interval.
    fn object_line_separates(
        &self,
        piece: &[(Vector, Option<usize>)],
        i: usize,
        q: &[Vector],
        a: &End,
        b: &End,
    ) -> bool {
        let n = piece.len();
        let ((p0, i0), (p1, i1)) = (piece[i], piece[(i + 1) % n]);
        let normal = outward(p0, p1);
        let offset = normal.dot(p0);
        let edge = match (i0, i1) {
            (Some(j), Some(k)) if (j + 1) % self.world.object.edge_count() == k => Some(j),
            _ => None,
        };
        let (h, w) = (b.s - a.s, self.omega);
        q.iter().all(|&corner| {
            if edge.is_some_and(|j| self.own_corner(corner, j)) {
                return true;
            }
            let height = |end: &End| {
                let r = end.rotation;
                let rel = corner - end.pose.position;
                let l = r.apply_inverse(rel);
                // l' = -ω Rᵀ J (q - x) - Rᵀ x'.
                let turned = vector(-rel.y, rel.x) * w;
                let dl = r.apply_inverse(turned * -1.0 - end.velocity);
                (normal.dot(l) - offset, normal.dot(dl))
            };
            let far = (corner - a.pose.position).length() + self.speed * h;
            let k = w * w * far + 2.0 * w.abs() * self.speed + self.accel;
            self.bounded(height(a), height(b), k, h)
        })
    }

    /// Whether object vertex `i` on the line `normal · x = offset` is one of
    /// the state's own contacts.
    fn own_vertex(&self, i: usize, normal: Vector, offset: Real) -> bool {
        let n = self.world.object.edge_count();
        self.state.contacts().iter().any(|c| {
            let (on, holds) = match c {
                StateContact::Vertex { vertex, on } => (on, *vertex == i),
                StateContact::Edge { edge, on } => (on, *edge == i || (*edge + 1) % n == i),
                StateContact::EnvVertex { .. } => return false,
            };
            holds
                && on.normal.dot(normal) > 1.0 - 1e-12
                && (on.normal.dot(on.origin) - offset).abs() <= self.tol
        })
    }

    /// Whether environment corner `corner` on object edge `edge` is one of
    /// the state's own contacts.
    fn own_corner(&self, corner: Vector, edge: usize) -> bool {
        self.state.contacts().iter().any(|c| {
            matches!(c, StateContact::EnvVertex { corner: k, edge: j, .. }
                if *j == edge && (*k - corner).length() <= self.tol)
        })
    }
}

/// The outward unit normal of the counter-clockwise edge from `p0` to `p1`.
fn outward(p0: Vector, p1: Vector) -> Vector {
    let d = (p1 - p0).normalize();
    vector(d.y, -d.x)
}
