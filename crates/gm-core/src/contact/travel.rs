//! Finger travel during a regrasp: where the lifted finger can go while the
//! object and the other fingers stay, the one model that both the planner's
//! regrasp arcs and the exported regrasp paths use.
//!
//! Entry points: [`TravelCurves`], built once per scene and finger lattice,
//! and [`Travel`], one regrasp group's free space (a pose and the other
//! fingers' disks), which labels every finger cell with the part of that
//! space it reaches ([`Travel::labels`]) and draws the path between two cells
//! of one part ([`Travel::path`]).
//!
//! **The model.** The moving disk of radius r travels on two curves about the
//! object, both sampled at every finger cell and about every vertex: the
//! *touching* curve at distance r (the disk slides along the object, touching
//! it without force) and the *clear* curve at distance R = r + c, c =
//! `fingers.clearance`. About a convex vertex each curve is a polygon
//! circumscribing its arc; at a reflex vertex it is the meeting point of the
//! two edges' offsets. The graph of a group joins
//!
//! - consecutive points of the clear curve where the segment between them
//!   keeps R from the object and the environment and 2r + c from the centres
//!   of the other disks,
//! - consecutive points of the touching curve where the segment keeps r from
//!   the object and the environment and 2r from the other centres
//!   (touching-clear, never penetrating: `c = 0` is allowed),
//! - each point of the touching curve to the clear point above it (the lift)
//!   where that segment is touching-clear and the clear point is free,
//! - the two clear points on either side of another finger by a detour about
//!   its disk at 2r + c (×1.02), on the side away from the object, where the
//!   detour keeps its clearances.
//!
//! A finger reaches a cell exactly when the cell's touching point and its own
//! are joined in this graph: it leaves along the touching curve to where it
//! can lift (out of a wedge, a notch, a gap), goes round on the clear curve,
//! and comes down and slides in. Touching segments weigh 100 times their
//! length, so that [`Travel::path`] keeps the clearance wherever the graph
//! offers it. The graph about the object alone ([`Travel::at_pose`]) is
//! built once per lattice point; where two or more of its parts hold cells,
//! an exact search joins those it can: a visibility graph in the free space
//! at clearance c (the clear points of each part and the vertices of polygons
//! circumscribing the inflated object and environment polygons; straight
//! moves checked by parry's shape casts), inside the box of the environment
//! polygons and the object widened by the object's size plus four radii and
//! the clearance. Each group ([`Travel::with_fingers`]) keeps the nodes and
//! edges, the exact paths included, that keep their distances from its other
//! fingers, and adds the detours. The parts are
//! equivalence classes: a regrasp group splits into one hub per part.

use parry2d_f64::math::Pose as ParryPose;
use parry2d_f64::query::{self, ShapeCastOptions};
use parry2d_f64::shape::{Ball, Shape};

use crate::contact::geometry::{FingerPoint, GEOMETRY_TOLERANCE, PlacedFinger};
use crate::math::{Pose, Real, Vector, segment_distance, vector};
use crate::world::{ElementShape, Object, World};

/// The label of a cell that no finger can reach or leave (its disk would
/// penetrate the environment or another finger).
pub const UNREACHABLE: u16 = u16::MAX;

/// How much touching segments weigh against clear ones in [`Travel::path`].
const TOUCH_WEIGHT: Real = 100.0;

/// The widths tried for a detour about another finger, as multiples of
/// 2r + c (×[`PUSH`]).
const DETOURS: [Real; 3] = [1.0, 1.5, 2.0];

/// Circumscribing polygons lie this much (relative) outside their circles.
const PUSH: Real = 1.02;

/// The object-frame curves of finger travel, for one object, finger radius,
/// clearance and finger lattice.
#[derive(Clone, Debug)]
pub struct TravelCurves {
    radius: Real,
    clearance: Real,
    tol: Real,
    /// Per level (0 touching, 1 clear): each sample point in boundary order,
    /// `None` where it comes nearer the object than the level's distance.
    points: [Vec<Option<Vector>>; 2],
    /// Per level and sample: the next valid sample (cyclic), where the
    /// segment to it keeps the level's distance from the object.
    segments: [Vec<Option<usize>>; 2],
    /// Per sample: whether the lift from the touching to the clear point
    /// keeps the radius from the object.
    lifts: Vec<bool>,
    /// The sample of each finger cell.
    cell_sample: Vec<usize>,
}

/// How a sample point sits at distance d from the object: `base + dir * d`.
#[derive(Clone, Copy)]
struct Generator {
    base: Vector,
    dir: Vector,
    cell: Option<usize>,
    /// The edge whose offset line the point lies on at every distance.
    along: Option<usize>,
}

impl TravelCurves {
    /// The curves about `object` for fingers of `radius` lifting by
    /// `clearance`, sampled at `cells` (in boundary order, as
    /// [`crate::lattice::finger_cells`] gives them) and about every vertex.
    /// The touching curve does not run along an edge that `touches` rejects
    /// (`fingers.edges`): there a finger travels lifted or not at all.
    pub fn new(
        object: &Object,
        cells: &[FingerPoint],
        radius: Real,
        clearance: Real,
        touches: &dyn Fn(usize) -> bool,
    ) -> Self {
        let n = object.edge_count();
        let mut gens: Vec<Generator> = Vec::new();
        let mut next_cell = 0;
        for i in 0..n {
            while next_cell < cells.len() && cells[next_cell].edge == i {
                let c = &cells[next_cell];
                gens.push(Generator {
                    base: c.point,
                    dir: c.normal,
                    cell: Some(next_cell),
                    along: Some(i),
                });
                next_cell += 1;
            }
            let k = (i + 1) % n;
            let v = object.vertex(k);
            let (na, nb) = (object.edge_normal(i), object.edge_normal(k));
            if object.is_reflex(k) {
                gens.push(Generator {
                    base: v,
                    dir: (na + nb) / (1.0 + na.dot(nb)).max(1e-9),
                    cell: None,
                    along: None,
                });
            } else {
                let a0 = na.y.atan2(na.x);
                let turn = (nb.y.atan2(nb.x) - a0).rem_euclid(std::f64::consts::TAU);
                let pieces = (turn / 30f64.to_radians()).ceil().max(1.0) as usize;
                let half = turn / (2.0 * pieces as Real);
                gens.push(Generator {
                    base: v,
                    dir: na,
                    cell: None,
                    along: Some(i),
                });
                for p in 0..pieces {
                    let phi = a0 + half * (2 * p + 1) as Real;
                    gens.push(Generator {
                        base: v,
                        dir: vector(phi.cos(), phi.sin()) / half.cos(),
                        cell: None,
                        along: None,
                    });
                }
                gens.push(Generator {
                    base: v,
                    dir: nb,
                    cell: None,
                    along: Some(k),
                });
            }
        }
        let tol = GEOMETRY_TOLERANCE * object.size();
        let levels = [radius, radius + clearance];
        let convex = object.is_convex();
        let shape = object.shape();
        let id = ParryPose::identity();
        let points: [Vec<Option<Vector>>; 2] = levels.map(|d| {
            gens.iter()
                .map(|g| {
                    let p = g.base + g.dir * d;
                    (convex || shape.distance_to_point(&id, p, true) >= d - tol).then_some(p)
                })
                .collect()
        });
        let m = gens.len();
        // Each valid point joins the next valid one (past those nearer the
        // object, beside a reflex corner) where the segment keeps clear.
        let segments: [Vec<Option<usize>>; 2] = [0, 1].map(|l| {
            (0..m)
                .map(|k| {
                    let a = points[l][k]?;
                    let next = (1..m)
                        .map(|i| (k + i) % m)
                        .find(|&i| points[l][i].is_some())?;
                    let b = points[l][next]?;
                    let left_out = match (gens[k].along, gens[next].along) {
                        (Some(e), Some(f)) => e == f && !touches(e),
                        _ => false,
                    };
                    if l == 0 && left_out {
                        return None;
                    }
                    (convex || cast_clear(shape, &id, a, b, levels[l] - tol)).then_some(next)
                })
                .collect()
        });
        let lifts = (0..m)
            .map(|k| match (points[0][k], points[1][k]) {
                (Some(a), Some(b)) => convex || cast_clear(shape, &id, a, b, radius - tol),
                _ => false,
            })
            .collect();
        let mut cell_sample = vec![0; cells.len()];
        for (k, g) in gens.iter().enumerate() {
            if let Some(c) = g.cell {
                cell_sample[c] = k;
            }
        }
        Self {
            radius,
            clearance,
            tol,
            points,
            segments,
            lifts,
            cell_sample,
        }
    }

    /// The curves of a world's object and fingers on the lattice `cells`.
    pub fn of_world(world: &World, cells: &[FingerPoint]) -> Self {
        let f = world.fingers();
        Self::new(world.object(), cells, f.radius(), f.clearance(), &|e| {
            f.touches_edge(e)
        })
    }

    /// The number of sample points on each curve.
    pub fn samples(&self) -> usize {
        self.lifts.len()
    }
}

/// Whether a disk of `radius` moving from `a` to `b` touches nothing of
/// `shape` at `pose` (parry's shape cast).
fn cast_clear(shape: &dyn Shape, pose: &ParryPose, a: Vector, b: Vector, radius: Real) -> bool {
    if radius <= 0.0 {
        return true;
    }
    let ball = Ball::new(radius);
    matches!(
        query::cast_shapes(
            pose,
            vector(0.0, 0.0),
            shape,
            &ParryPose::from_translation(a),
            b - a,
            &ball,
            ShapeCastOptions::with_max_time_of_impact(1.0),
        ),
        Ok(None)
    )
}

/// The environment as the moving disk sees it: half-planes by their
/// boundary, polygons by parry shape and bounding box.
struct Environment<'a> {
    planes: Vec<(Vector, Vector)>,
    polygons: Vec<(&'a dyn Shape, ParryPose, Vector, Vector)>,
}

impl<'a> Environment<'a> {
    fn new(world: &'a World) -> Self {
        let mut planes = Vec::new();
        let mut polygons = Vec::new();
        for e in world.environment() {
            match e.shape() {
                ElementShape::HalfPlane { point, normal, .. } => planes.push((*point, *normal)),
                ElementShape::Polygon { vertices, .. } => {
                    let (shape, pose) = e.collider();
                    let lo = vertices
                        .iter()
                        .fold(vector(Real::INFINITY, Real::INFINITY), |a, &v| a.min(v));
                    let hi = vertices.iter().fold(-lo, |a, &v| a.max(v));
                    polygons.push((shape, pose, lo, hi));
                }
            }
        }
        Self { planes, polygons }
    }

    /// Whether the segment `a`-`b` (a point where equal) keeps `d` (less the
    /// tolerance `tol`) from every element.
    fn clear(&self, a: Vector, b: Vector, d: Real, tol: Real) -> bool {
        let keep = d - tol;
        self.planes
            .iter()
            .all(|&(p, n)| (a - p).dot(n) >= keep && (b - p).dot(n) >= keep)
            && self.polygons.iter().all(|&(shape, pose, lo, hi)| {
                let (slo, shi) = (a.min(b) - vector(d, d), a.max(b) + vector(d, d));
                if shi.x < lo.x || shi.y < lo.y || slo.x > hi.x || slo.y > hi.y {
                    return true;
                }
                if a == b {
                    shape.distance_to_point(&pose, a, true) >= keep
                } else {
                    shape.distance_to_point(&pose, a, true) >= keep
                        && cast_clear(shape, &pose, a, b, keep)
                }
            })
    }
}

/// One edge of a group's travel graph: its ends, its weight, and the points
/// between them where it is not straight (a detour or an exact path).
#[derive(Clone, Debug)]
struct Edge {
    a: u32,
    b: u32,
    weight: Real,
    /// The distance it keeps from other fingers' centres (2r, or 2r + c at
    /// clearance).
    keep: Real,
    via: Vec<Vector>,
}

/// One regrasp group's free space: the object at one pose with the other
/// fingers on it, every cell labelled with the part of the space it reaches.
#[derive(Clone, Debug)]
pub struct Travel {
    /// Graph nodes, world frame: the touching samples, then the clear ones.
    points: Vec<Vector>,
    /// Per node whether it is free (inside the model's clearances).
    free: Vec<bool>,
    edges: Vec<Edge>,
    /// Each cell's touching node.
    cell_node: Vec<u32>,
    /// Each cell's label: the least cell index of its part, or
    /// [`UNREACHABLE`].
    labels: Vec<u16>,
    /// Whether the exact search was needed.
    searched: bool,
}

/// Union-find with path halving.
fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        parent[x as usize] = parent[parent[x as usize] as usize];
        x = parent[x as usize];
    }
    x
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        let (lo, hi) = (ra.min(rb), ra.max(rb));
        parent[hi as usize] = lo;
    }
}

impl Travel {
    /// The free space of the group at `pose` whose other fingers are
    /// `others` (placed at that pose): [`Travel::at_pose`], then
    /// [`Travel::with_fingers`].
    pub fn new(curves: &TravelCurves, world: &World, pose: &Pose, others: &[PlacedFinger]) -> Self {
        Self::at_pose(curves, world, pose).with_fingers(curves, world, pose, others)
    }

    /// The free space about the object at `pose` with no other finger: the
    /// walk on both curves, and the exact search where two or more parts
    /// hold cells. Shared by every regrasp group at the pose.
    pub fn at_pose(curves: &TravelCurves, world: &World, pose: &Pose) -> Self {
        let (r, c, tol) = (curves.radius, curves.clearance, curves.tol);
        let big = r + c;
        let env = Environment::new(world);
        let m = curves.samples();
        let mut points = Vec::with_capacity(2 * m);
        let mut free = Vec::with_capacity(2 * m);
        for (l, d) in [r, big].into_iter().enumerate() {
            for p in &curves.points[l] {
                match p {
                    Some(p) => {
                        let w = pose.transform_point(*p);
                        points.push(w);
                        free.push(env.clear(w, w, d, tol));
                    }
                    None => {
                        points.push(vector(Real::NAN, Real::NAN));
                        free.push(false);
                    }
                }
            }
        }
        let mut edges = Vec::new();
        for (l, (d, keep, weight)) in [(r, 2.0 * r, TOUCH_WEIGHT), (big, 2.0 * r + c, 1.0)]
            .into_iter()
            .enumerate()
        {
            let off = l * m;
            for k in 0..m {
                let Some(next) = curves.segments[l][k] else {
                    continue;
                };
                let (a, b) = (off + k, off + next);
                if free[a] && free[b] && env.clear(points[a], points[b], d, tol) {
                    edges.push(Edge {
                        a: a as u32,
                        b: b as u32,
                        weight: weight * (points[b] - points[a]).length(),
                        keep,
                        via: Vec::new(),
                    });
                }
            }
        }
        for k in 0..m {
            let (a, b) = (k, m + k);
            if curves.lifts[k] && free[a] && free[b] && env.clear(points[a], points[b], r, tol) {
                edges.push(Edge {
                    a: a as u32,
                    b: b as u32,
                    weight: (points[b] - points[a]).length(),
                    keep: 2.0 * r,
                    via: Vec::new(),
                });
            }
        }
        let cell_node: Vec<u32> = curves.cell_sample.iter().map(|&k| k as u32).collect();
        let mut travel = Self {
            points,
            free,
            edges,
            cell_node,
            labels: Vec::new(),
            searched: false,
        };
        travel.label();
        travel.join_parts(world, pose, curves);
        travel
    }

    /// This pose's free space with the other fingers `others` on the
    /// object: the nodes and edges that keep their distances from the
    /// fingers' disks (2r touching, 2r + c at clearance), and a detour about
    /// each disk on the clear curve.
    pub fn with_fingers(
        &self,
        curves: &TravelCurves,
        world: &World,
        pose: &Pose,
        others: &[PlacedFinger],
    ) -> Self {
        let (r, c, tol) = (curves.radius, curves.clearance, curves.tol);
        let big = r + c;
        let m = curves.samples();
        let centres: Vec<Vector> = others.iter().map(|f| f.center).collect();
        let fingers_clear = |a: Vector, b: Vector, d: Real| {
            centres.iter().all(|&q| {
                let dist = if a == b {
                    (q - a).length()
                } else {
                    segment_distance(q, a, b)
                };
                dist >= d - tol
            })
        };
        let points = self.points.clone();
        let free: Vec<bool> = (0..2 * m)
            .map(|k| {
                self.free[k]
                    && fingers_clear(
                        points[k],
                        points[k],
                        if k < m { 2.0 * r } else { 2.0 * r + c },
                    )
            })
            .collect();
        let mut edges: Vec<Edge> = self
            .edges
            .iter()
            .filter(|e| {
                free[e.a as usize] && free[e.b as usize] && {
                    let mut prev = points[e.a as usize];
                    e.via
                        .iter()
                        .chain(std::iter::once(&points[e.b as usize]))
                        .all(|&p| {
                            let ok = fingers_clear(prev, p, e.keep);
                            prev = p;
                            ok
                        })
                }
            })
            .cloned()
            .collect();
        let env = Environment::new(world);
        let object_pose = pose.to_parry();
        let object = world.object();
        let free_at_clearance = |a: Vector, b: Vector| {
            env.clear(a, b, big, tol)
                && fingers_clear(a, b, 2.0 * r + c)
                && cast_clear(object.shape(), &object_pose, a, b, big - tol)
        };
        // Detours about each other finger on the clear curve.
        for f in others {
            let q = f.center;
            let rho = (2.0 * r + c) * PUSH;
            let blocked: Vec<bool> = (0..m)
                .map(|k| self.free[m + k] && (points[m + k] - q).length() < 2.0 * r + c - tol)
                .collect();
            if !blocked.iter().any(|&b| b) || blocked.iter().all(|&b| b) {
                continue;
            }
            // Runs of blocked samples, cyclic, each from one that follows an unblocked one.
            let starts: Vec<usize> = (0..m)
                .filter(|&k| blocked[k] && !blocked[(k + m - 1) % m])
                .collect();
            for &k in &starts {
                let before = (k + m - 1) % m;
                let mut end = k;
                while blocked[(end + 1) % m] {
                    end = (end + 1) % m;
                }
                let after = (end + 1) % m;
                let (a, b) = (m + before, m + after);
                if !(free[a] && free[b]) {
                    continue;
                }
                // The tightest of a few widths that keeps every clearance.
                for widen in DETOURS {
                    let via = detour(points[a], points[b], q, -f.inward, rho * widen);
                    let mut path = vec![points[a]];
                    path.extend(&via);
                    path.push(points[b]);
                    if path.windows(2).all(|w| free_at_clearance(w[0], w[1])) {
                        let weight = path.windows(2).map(|w| (w[1] - w[0]).length()).sum();
                        edges.push(Edge {
                            a: a as u32,
                            b: b as u32,
                            weight,
                            keep: 2.0 * r + c,
                            via,
                        });
                        break;
                    }
                }
            }
        }
        let mut travel = Self {
            points,
            free,
            edges,
            cell_node: self.cell_node.clone(),
            labels: Vec::new(),
            searched: self.searched,
        };
        travel.label();
        travel
    }

    /// Labels every cell by its part (the least cell index in it).
    fn label(&mut self) {
        let parent = self.parts();
        let mut parent = parent;
        let mut least = vec![UNREACHABLE; self.points.len()];
        self.labels = self
            .cell_node
            .iter()
            .enumerate()
            .map(|(cell, &n)| {
                if !self.free[n as usize] {
                    return UNREACHABLE;
                }
                let root = find(&mut parent, n) as usize;
                if least[root] == UNREACHABLE {
                    least[root] = cell as u16;
                }
                least[root]
            })
            .collect();
    }

    /// The union-find forest of the graph's edges.
    fn parts(&self) -> Vec<u32> {
        let mut parent: Vec<u32> = (0..self.points.len() as u32).collect();
        for e in &self.edges {
            union(&mut parent, e.a, e.b);
        }
        parent
    }

    /// Where two or more parts hold cells and clear points, joins those the
    /// exact search connects, with the path it found as one edge.
    fn join_parts(&mut self, world: &World, pose: &Pose, curves: &TravelCurves) {
        let m = curves.samples();
        let mut parent = self.parts();
        // Each part with a cell: its first free clear node.
        let mut holds_cell = vec![false; self.points.len()];
        for (cell, &n) in self.cell_node.iter().enumerate() {
            if self.labels[cell] != UNREACHABLE {
                let root = find(&mut parent, n) as usize;
                holds_cell[root] = true;
            }
        }
        let mut reps: Vec<u32> = Vec::new();
        let mut seen = vec![false; self.points.len()];
        for k in m..2 * m {
            if !self.free[k] {
                continue;
            }
            let root = find(&mut parent, k as u32) as usize;
            if holds_cell[root] && !seen[root] {
                seen[root] = true;
                reps.push(k as u32);
            }
        }
        if reps.len() < 2 {
            return;
        }
        self.searched = true;
        let ends: Vec<Vector> = reps.iter().map(|&k| self.points[k as usize]).collect();
        let joined = exact_paths(world, pose, curves, &ends);
        for (i, j, via) in joined {
            let (a, b) = (reps[i], reps[j]);
            let mut path = vec![self.points[a as usize]];
            path.extend(&via);
            path.push(self.points[b as usize]);
            let weight = path.windows(2).map(|w| (w[1] - w[0]).length()).sum();
            let keep = 2.0 * curves.radius + curves.clearance;
            self.edges.push(Edge {
                a,
                b,
                weight,
                keep,
                via,
            });
        }
        self.label();
    }

    /// Each finger cell's label: cells with one label reach each other;
    /// [`UNREACHABLE`] cells reach none.
    pub fn labels(&self) -> &[u16] {
        &self.labels
    }

    /// Whether the exact search joined parts of the graph for this group.
    pub fn searched(&self) -> bool {
        self.searched
    }

    /// The disk centre's path (world frame) from cell `from` to cell `to`:
    /// the shortest in the graph, touching segments weighed 100-fold; `None`
    /// exactly where their labels differ or are [`UNREACHABLE`].
    pub fn path(&self, from: usize, to: usize) -> Option<Vec<Vector>> {
        let (la, lb) = (*self.labels.get(from)?, *self.labels.get(to)?);
        if la == UNREACHABLE || la != lb {
            return None;
        }
        let (a, b) = (self.cell_node[from], self.cell_node[to]);
        if a == b {
            return Some(vec![self.points[a as usize]]);
        }
        let mut graph = petgraph::graph::UnGraph::<(), usize>::new_undirected();
        let ids: Vec<_> = (0..self.points.len()).map(|_| graph.add_node(())).collect();
        for (k, e) in self.edges.iter().enumerate() {
            graph.add_edge(ids[e.a as usize], ids[e.b as usize], k);
        }
        let (_, route) = petgraph::algo::astar(
            &graph,
            ids[a as usize],
            |g| g == ids[b as usize],
            |e| self.edges[*e.weight()].weight,
            |_| 0.0,
        )?;
        let mut out = vec![self.points[a as usize]];
        for w in route.windows(2) {
            let (x, y) = (w[0].index() as u32, w[1].index() as u32);
            let e = graph
                .edges_connecting(w[0], w[1])
                .map(|e| &self.edges[*e.weight()])
                .min_by(|p, q| p.weight.total_cmp(&q.weight))
                .expect("the route follows edges");
            if e.a == x {
                out.extend(&e.via);
            } else {
                out.extend(e.via.iter().rev());
            }
            out.push(self.points[y as usize]);
        }
        Some(out)
    }
}

/// The points of a detour from `a` to `b` about the disk centre `q` at
/// radius `rho`, on the side of `outward` (away from the object): radial
/// steps out to the circle (none where an end lies beyond it) and a polygon
/// circumscribing its arc.
fn detour(a: Vector, b: Vector, q: Vector, outward: Vector, rho: Real) -> Vec<Vector> {
    let ang = |v: Vector| v.y.atan2(v.x);
    let (pa, pb, po) = (ang(a - q), ang(b - q), ang(outward));
    let tau = std::f64::consts::TAU;
    // Counter-clockwise from a to b passes the outward direction, or clockwise does.
    let ccw = (pb - pa).rem_euclid(tau);
    let to_out = (po - pa).rem_euclid(tau);
    let sweep = if to_out <= ccw { ccw } else { ccw - tau };
    let pieces = (sweep.abs() / 30f64.to_radians()).ceil().max(1.0) as usize;
    let half = sweep / (2.0 * pieces as Real);
    let reach = rho / half.cos();
    // Out to the circle from an end inside it; never in from one outside.
    let mut out = vec![q + vector(pa.cos(), pa.sin()) * rho.max((a - q).length())];
    for i in 0..pieces {
        let phi = pa + half * (2 * i + 1) as Real;
        out.push(q + vector(phi.cos(), phi.sin()) * reach);
    }
    out.push(q + vector(pb.cos(), pb.sin()) * rho.max((b - q).length()));
    out
}

/// The exact search between the clear points `ends`: a visibility graph in
/// the free space at clearance c (see the module docs), inside its box.
/// Returns, for every end after the first of each connected set, the pair
/// (the set's first end, this end) and the points between them.
fn exact_paths(
    world: &World,
    pose: &Pose,
    curves: &TravelCurves,
    ends: &[Vector],
) -> Vec<(usize, usize, Vec<Vector>)> {
    let (r, c, tol) = (curves.radius, curves.clearance, curves.tol);
    let big = r + c;
    let object = world.object();
    let object_pose = pose.to_parry();
    let env = Environment::new(world);
    // The box: environment polygons, the object and the other fingers, widened.
    let mut lo = vector(Real::INFINITY, Real::INFINITY);
    let mut hi = -lo;
    let mut add = |p: Vector| {
        lo = lo.min(p);
        hi = hi.max(p);
    };
    for e in world.environment() {
        if let ElementShape::Polygon { vertices, .. } = e.shape() {
            vertices.iter().for_each(|&v| add(v));
        }
    }
    object
        .vertices()
        .iter()
        .for_each(|&v| add(pose.transform_point(v)));
    let pad = object.size() + 4.0 * r + c;
    let (lo, hi) = (lo - vector(pad, pad), hi + vector(pad, pad));
    let inside = |p: Vector| p.x >= lo.x && p.y >= lo.y && p.x <= hi.x && p.y <= hi.y;
    let clear = |a: Vector, b: Vector| {
        env.clear(a, b, big, tol)
            && if a == b {
                object.shape().distance_to_point(&object_pose, a, true) >= big - tol
            } else {
                cast_clear(object.shape(), &object_pose, a, b, big - tol)
            }
    };
    let mut nodes: Vec<Vector> = ends.to_vec();
    let n = object.edge_count();
    let rot = pose.rotation();
    for i in (0..n).filter(|&i| !object.is_reflex(i)) {
        let v = pose.transform_point(object.vertex(i));
        let na = rot.apply(object.edge_normal((i + n - 1) % n));
        let nb = rot.apply(object.edge_normal(i));
        corner_points(&mut nodes, v, na, nb, big * PUSH + tol);
    }
    for e in world.environment() {
        if let ElementShape::Polygon { vertices, .. } = e.shape() {
            let k = vertices.len();
            for i in (0..k).filter(|&i| !crate::polygon::is_reflex(vertices, i)) {
                let normal = |j: usize| {
                    let d = (vertices[(j + 1) % k] - vertices[j]).normalize();
                    vector(d.y, -d.x)
                };
                corner_points(
                    &mut nodes,
                    vertices[i],
                    normal((i + k - 1) % k),
                    normal(i),
                    big * PUSH + tol,
                );
            }
        }
    }
    let keep: Vec<bool> = nodes
        .iter()
        .enumerate()
        .map(|(i, &p)| i < ends.len() || (inside(p) && clear(p, p)))
        .collect();
    let mut graph = petgraph::graph::UnGraph::<(), Real>::new_undirected();
    let ids: Vec<_> = nodes.iter().map(|_| graph.add_node(())).collect();
    for i in (0..nodes.len()).filter(|&i| keep[i]) {
        for k in (i + 1..nodes.len()).filter(|&k| keep[k]) {
            if clear(nodes[i], nodes[k]) {
                graph.add_edge(ids[i], ids[k], (nodes[k] - nodes[i]).length());
            }
        }
    }
    let mut out = Vec::new();
    let mut joined = vec![false; ends.len()];
    for i in 0..ends.len() {
        if joined[i] {
            continue;
        }
        let reach = petgraph::algo::dijkstra(&graph, ids[i], None, |e| *e.weight());
        for k in i + 1..ends.len() {
            if joined[k] || !reach.contains_key(&ids[k]) {
                continue;
            }
            joined[k] = true;
            let (_, route) =
                petgraph::algo::astar(&graph, ids[i], |g| g == ids[k], |e| *e.weight(), |_| 0.0)
                    .expect("reached");
            let via = route[1..route.len() - 1]
                .iter()
                .map(|g| nodes[g.index()])
                .collect();
            out.push((i, k, via));
        }
    }
    out
}

/// Points circumscribing the arc of radius `d` about corner `v` between the
/// outward normals `na` and `nb` (counter-clockwise from `na` to `nb`).
fn corner_points(out: &mut Vec<Vector>, v: Vector, na: Vector, nb: Vector, d: Real) {
    let a0 = na.y.atan2(na.x);
    let turn = (nb.y.atan2(nb.x) - a0).rem_euclid(std::f64::consts::TAU);
    let pieces = (turn / 30f64.to_radians()).ceil().max(1.0) as usize;
    let half = turn / (2.0 * pieces as Real);
    let reach = d / half.cos();
    out.push(v + na * d);
    for i in 0..pieces {
        let phi = a0 + half * (2 * i + 1) as Real;
        out.push(v + vector(phi.cos(), phi.sin()) * reach);
    }
    out.push(v + nb * d);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    #[test]
    fn the_touching_curve_leaves_out_edges_fingers_may_not_touch() {
        // The 4 x 2 box: the touching curve (r = 1) runs along y = -2, x = 3,
        // y = 2 and x = -3 beside edges 0 to 3.
        let scene =
            Scene::from_toml_str(include_str!("../../../../examples/tumbling.toml")).unwrap();
        let object = scene.world().object();
        // A segment beside an edge: both ends on its offset line and over
        // the edge itself (not round a vertex).
        let beside = |p: Vector, q: Vector| -> Option<usize> {
            let same = |a: Real, b: Real| (a - b).abs() < 1e-9;
            let over = |a: Real, b: Real, h: Real| a.abs() <= h + 1e-9 && b.abs() <= h + 1e-9;
            [
                (0, p.y, q.y, -2.0, over(p.x, q.x, 2.0)),
                (1, p.x, q.x, 3.0, over(p.y, q.y, 1.0)),
                (2, p.y, q.y, 2.0, over(p.x, q.x, 2.0)),
                (3, p.x, q.x, -3.0, over(p.y, q.y, 1.0)),
            ]
            .into_iter()
            .find(|&(_, a, b, at, over)| over && same(a, at) && same(b, at))
            .map(|(e, ..)| e)
        };
        let along = |curves: &TravelCurves| -> Vec<usize> {
            let mut edges: Vec<usize> = (0..curves.samples())
                .filter_map(|k| {
                    let next = curves.segments[0][k]?;
                    beside(curves.points[0][k]?, curves.points[0][next]?)
                })
                .collect();
            edges.sort_unstable();
            edges.dedup();
            edges
        };
        let cells = crate::lattice::finger_cells(object, scene.world().fingers()).unwrap();
        let all = TravelCurves::new(object, &cells, 1.0, 0.5, &|_| true);
        assert_eq!(along(&all), vec![0, 1, 2, 3]);
        let top = TravelCurves::new(object, &cells, 1.0, 0.5, &|e| e == 2);
        assert_eq!(along(&top), vec![2]);
        // The clear curve is whole.
        assert!((0..top.samples()).all(|k| top.segments[1][k].is_some()));
    }
}
