//! The boundary of the environment's union: the parts of the elements' edges
//! that face free space, and the corners the object can pivot on.
//!
//! Elements may touch or overlap, as a floor and a wall do, or a step standing
//! on a floor. An edge piece that another element covers is no edge to slide
//! on, and a corner inside or on another element is no corner to pivot on:
//! contacts are enumerated against what is left.
//!
//! An element is a half-plane or a simple polygon, convex or not; a polygon
//! is the union of its convex pieces ([`crate::polygon::convex_pieces`]). The
//! part of a line that lies in a convex piece is one interval, found by
//! clipping the line against the piece's half-planes (Cyrus-Beck); the part
//! in an element is the union of its pieces' intervals. parry answers
//! distance and contact queries between shapes but clips segments only
//! against boxes, so the clipping is written here. An element's own edges are
//! never clipped against its own pieces: the seams between pieces are no
//! surface. A reflex vertex of a polygon is no corner to pivot on: an object
//! edge cannot rest on it, and an object vertex meets it only as a vertex
//! on one of the two edges at their ends.

use crate::contact::EnvEdge;
use crate::math::{Real, Vector, right_of};
use crate::world::{ElementShape, World};

/// An exposed piece of an environment edge.
#[derive(Clone, Debug)]
pub struct Piece {
    /// Its name in state names: the element's name for a half-plane, `name.ek`
    /// for polygon edge k; with `/1`, `/2`, ... (in increasing slide) when
    /// other elements split it.
    pub name: String,
    /// The edge, with `lo..hi` the exposed slides.
    pub edge: EnvEdge,
}

impl Piece {
    /// The piece's end points (`None` for an unbounded end), in slide order.
    pub fn ends(&self) -> [Option<Vector>; 2] {
        let at = |s: Real| {
            s.is_finite()
                .then(|| self.edge.origin + self.edge.tangent() * s)
        };
        [at(self.edge.lo), at(self.edge.hi)]
    }
}

/// A convex corner of the environment's union.
#[derive(Clone, Debug)]
pub struct Corner {
    /// `name.vk`: vertex k of polygon `name`.
    pub name: String,
    /// The element.
    pub element: usize,
    /// The vertex index in the element.
    pub vertex: usize,
    /// The corner, world frame.
    pub point: Vector,
    /// Outward unit normals of the polygon edges before and after the corner:
    /// an object edge may rest on the corner only with its outward normal
    /// pointing against a direction between them.
    pub normals: [Vector; 2],
}

/// The exposed pieces and convex corners of the environment.
#[derive(Clone, Debug, Default)]
pub struct Boundary {
    /// Exposed edge pieces, element by element, edge by edge.
    pub pieces: Vec<Piece>,
    /// Convex corners, element by element.
    pub corners: Vec<Corner>,
}

/// The half-planes `m · p ≤ c` (m unit) of a convex counter-clockwise polygon.
fn polygon_half_planes(vertices: &[Vector]) -> Vec<(Vector, Real)> {
    (0..vertices.len())
        .map(|k| {
            let (a, b) = (vertices[k], vertices[(k + 1) % vertices.len()]);
            let m = right_of((b - a).normalize());
            (m, m.dot(a))
        })
        .collect()
}

/// Element `e` as convex regions, each the intersection of half-planes
/// `m · p ≤ c` (m unit): a half-plane, or a polygon's convex pieces.
fn regions(world: &World, e: usize) -> Vec<Vec<(Vector, Real)>> {
    match world.environment()[e].shape() {
        ElementShape::HalfPlane { point, normal, .. } => vec![vec![(*normal, normal.dot(*point))]],
        ElementShape::Polygon { pieces, .. } => {
            pieces.iter().map(|p| polygon_half_planes(p)).collect()
        }
    }
}

/// Whether `p` lies in element `e`, its boundary within `tol` included.
pub fn inside(world: &World, e: usize, p: Vector, tol: Real) -> bool {
    regions(world, e)
        .iter()
        .any(|r| r.iter().all(|&(m, c)| m.dot(p) - c <= tol))
}

/// The slides `s` in `lo..hi` at which `edge`'s point lies in the convex
/// region `region` (within `tol`), as one interval or none.
fn clip_region(region: &[(Vector, Real)], edge: &EnvEdge, tol: Real) -> Option<(Real, Real)> {
    let t = edge.tangent();
    let (mut lo, mut hi) = (edge.lo, edge.hi);
    for &(m, c) in region {
        // m · (o + s t) ≤ c + tol  ⇔  a s ≤ b.
        let a = m.dot(t);
        let b = c + tol - m.dot(edge.origin);
        if a.abs() <= 1e-12 {
            if b < 0.0 {
                return None;
            }
        } else if a > 0.0 {
            hi = hi.min(b / a);
        } else {
            lo = lo.max(b / a);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Every element edge with its full extent: a half-plane's whole line, a
/// polygon edge from its first vertex (slide 0) back to -length.
fn element_edges(world: &World, e: usize) -> Vec<(String, EnvEdge)> {
    let el = &world.environment()[e];
    match el.shape() {
        ElementShape::HalfPlane { point, normal, .. } => vec![(
            el.name().to_string(),
            EnvEdge {
                element: e,
                origin: *point,
                normal: *normal,
                lo: Real::NEG_INFINITY,
                hi: Real::INFINITY,
            },
        )],
        ElementShape::Polygon { vertices, .. } => (0..vertices.len())
            .map(|k| {
                let (a, b) = (vertices[k], vertices[(k + 1) % vertices.len()]);
                (
                    format!("{}.e{k}", el.name()),
                    EnvEdge {
                        element: e,
                        origin: a,
                        normal: right_of((b - a).normalize()),
                        lo: -(b - a).length(),
                        hi: 0.0,
                    },
                )
            })
            .collect(),
    }
}

/// The boundary of the union of the environment's elements. `scale` sets the
/// tolerances: points within 1e-6 × scale of an element count as on it.
pub fn boundary(world: &World, scale: Real) -> Boundary {
    let tol = 1e-6 * scale;
    // How far off an edge, into free space, another element must reach to
    // cover it there: well above the tolerance, well below any feature.
    let probe = 1e-4 * scale;
    let n = world.environment().len();
    let mut out = Boundary::default();
    for e in 0..n {
        for (name, edge) in element_edges(world, e) {
            let mut covered: Vec<(Real, Real)> = Vec::new();
            for other in (0..n).filter(|&o| o != e) {
                for region in regions(world, other) {
                    // Exactly where possible, so that pieces end where the other
                    // element begins; within the tolerance for edges that lie on
                    // another element's boundary up to rounding.
                    let Some((a, b)) = clip_region(&region, &edge, 0.0)
                        .filter(|(a, b)| b - a > tol)
                        .or_else(|| clip_region(&region, &edge, tol))
                    else {
                        continue;
                    };
                    // The other element covers the interval if it reaches into
                    // free space there (it lies on the edge's outer side). An
                    // unbounded interval is probed at a finite point of it.
                    let mid = match (a.is_finite(), b.is_finite()) {
                        (true, true) => 0.5 * (a + b),
                        (true, false) => a + 1.0 * scale,
                        (false, true) => b - 1.0 * scale,
                        (false, false) => 0.0,
                    };
                    let p = edge.origin + edge.tangent() * mid + edge.normal * probe;
                    if b - a > tol && inside(world, other, p, 0.0) {
                        covered.push((a, b));
                    }
                }
            }
            covered.sort_by(|x, y| x.0.total_cmp(&y.0));
            let mut free = Vec::new();
            let mut at = edge.lo;
            for (a, b) in covered {
                if a > at + tol {
                    free.push((at, a));
                }
                at = at.max(b);
            }
            if edge.hi > at + tol {
                free.push((at, edge.hi));
            }
            let split = free.len() > 1;
            for (k, (lo, hi)) in free.into_iter().enumerate() {
                out.pieces.push(Piece {
                    name: if split {
                        format!("{name}/{}", k + 1)
                    } else {
                        name.clone()
                    },
                    edge: EnvEdge { lo, hi, ..edge },
                });
            }
        }
        if let ElementShape::Polygon { vertices, .. } = world.environment()[e].shape() {
            let m = vertices.len();
            for k in 0..m {
                let p = vertices[k];
                if crate::polygon::is_reflex(vertices, k)
                    || (0..n).any(|o| o != e && inside(world, o, p, tol))
                {
                    continue;
                }
                let before = right_of((p - vertices[(k + m - 1) % m]).normalize());
                let after = right_of((vertices[(k + 1) % m] - p).normalize());
                out.corners.push(Corner {
                    name: format!("{}.v{k}", world.environment()[e].name()),
                    element: e,
                    vertex: k,
                    point: p,
                    normals: [before, after],
                });
            }
        }
    }
    out
}
