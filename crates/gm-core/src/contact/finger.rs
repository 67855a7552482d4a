//! A finger on the object's boundary: how it moves along it without
//! lifting, its cell's neighbours, and the path its contact point takes.

use crate::contact::FingerPoint;
use crate::math::{Real, Vector};

/// How a finger moves along the object without lifting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FingerMotion {
    /// The disk rolls without slipping: its contact sticks.
    Roll,
    /// The finger slips over the object: its force lies on the friction
    /// cone's edge that opposes the slip.
    Slide,
}

/// The finger cell next to `cell` along the boundary: the next one
/// counter-clockwise when `forward`, else the previous, wrapping around the
/// perimeter.
pub fn adjacent_cell(cell: u16, forward: bool, count: usize) -> u16 {
    let c = count as u32;
    let k = u32::from(cell);
    (if forward {
        (k + 1) % c
    } else {
        (k + c - 1) % c
    }) as u16
}

/// One point of a finger's path along the boundary, object frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerPathPoint {
    /// The contact point on the object boundary.
    pub point: Vector,
    /// The outward unit normal of the contact: the edge's, or on a vertex
    /// the direction from the vertex to the disk's centre.
    pub outward: Vector,
    /// How far the disk has turned since the path's start if it rolls, in
    /// radians, counter-clockwise positive: Δu / radius along an edge and
    /// the exterior angle over a vertex.
    pub turn: Real,
}

/// The path of a finger from cell `from` to the adjacent cell `to` (see
/// [`adjacent_cell`]), object frame: both ends and `samples` interior points
/// evenly spaced along the disk centre's path, with the points where it
/// reaches and leaves a vertex it rolls over. `None` unless the cells are
/// adjacent on the boundary (no edge fingers may not touch between them),
/// or when the vertex between them is reflex.
pub fn finger_path(
    object: &crate::world::Object,
    cells: &[FingerPoint],
    from: u16,
    to: u16,
    radius: Real,
    samples: usize,
) -> Option<Vec<FingerPathPoint>> {
    let c = cells.len();
    let forward = adjacent_cell(from, true, c) == to;
    if !forward && adjacent_cell(from, false, c) != to || from == to {
        return None;
    }
    let (a, b) = (&cells[from as usize], &cells[to as usize]);
    if !crate::contact::neighbouring_cells(object, a, b, forward) {
        // Cells next to each other in a lattice that leaves edges out
        // (`fingers.edges`) but not on the boundary.
        return None;
    }
    finger_path_between(object, a, b, forward, radius, samples)
}

/// [`finger_path`] from the finger point `a` to `b`, forward (increasing
/// u) or not: the points the finger-move test checks, also for certifying
/// a plan's finger slides and rolls ([`crate::certify`]). `None` when the
/// vertex between them is reflex.
pub fn finger_path_between(
    object: &crate::world::Object,
    a: &FingerPoint,
    b: &FingerPoint,
    forward: bool,
    radius: Real,
    samples: usize,
) -> Option<Vec<FingerPathPoint>> {
    let sign = if forward { 1.0 } else { -1.0 };
    let m = samples;
    let mut out = Vec::with_capacity(m + 4);
    if a.edge == b.edge {
        let length = (b.point - a.point).length();
        for k in 0..m + 2 {
            let t = k as Real / (m + 1) as Real;
            let point = if k == m + 1 {
                b.point
            } else {
                a.point + (b.point - a.point) * t
            };
            out.push(FingerPathPoint {
                point,
                outward: a.normal,
                turn: sign * length * t / radius,
            });
        }
        return Some(out);
    }
    // Over the vertex between the two edges: along a's edge to the vertex,
    // about the vertex through the exterior angle, along b's edge. A disk
    // cannot roll over a reflex vertex: it would turn into the object.
    let corner = if forward { a.edge + 1 } else { a.edge };
    if object.is_reflex(corner) {
        return None;
    }
    let vertex = object.vertex(corner);
    let la = (vertex - a.point).length();
    let lb = (b.point - vertex).length();
    let cross = a.normal.x * b.normal.y - a.normal.y * b.normal.x;
    let phi = cross.atan2(a.normal.dot(b.normal));
    let arc = radius * phi.abs();
    let total = la + arc + lb;
    let mut at: Vec<Real> = (0..m + 2)
        .map(|k| total * k as Real / (m + 1) as Real)
        .collect();
    at.extend([la, la + arc]);
    at.sort_by(Real::total_cmp);
    at.dedup_by(|x, y| (*x - *y).abs() <= 1e-12 * total);
    let last = at.len() - 1;
    for (k, &s) in at.iter().enumerate() {
        let p = if k == 0 {
            FingerPathPoint {
                point: a.point,
                outward: a.normal,
                turn: 0.0,
            }
        } else if k == last {
            FingerPathPoint {
                point: b.point,
                outward: b.normal,
                turn: sign * (la + lb) / radius + phi,
            }
        } else if s <= la {
            FingerPathPoint {
                point: a.point + (vertex - a.point) * (s / la),
                outward: a.normal,
                turn: sign * s / radius,
            }
        } else if s <= la + arc {
            let psi = phi.signum() * (s - la) / radius;
            let (sin, cos) = psi.sin_cos();
            let n = a.normal;
            FingerPathPoint {
                point: vertex,
                outward: crate::math::vector(cos * n.x - sin * n.y, sin * n.x + cos * n.y),
                turn: sign * la / radius + psi,
            }
        } else {
            let along = s - la - arc;
            FingerPathPoint {
                point: vertex + (b.point - vertex) * (along / lb),
                outward: b.normal,
                turn: sign * (la + along) / radius + phi,
            }
        };
        out.push(p);
    }
    Some(out)
}

/// σ of a finger sliding from `a` to `b` (world points) on a contact with
/// inward normal `inward`: friction on the object drags it along the
/// finger's slip, so σ is the sign of the slip along the local x axis.
pub fn slide_sigma(inward: Vector, a: Vector, b: Vector) -> Real {
    crate::math::right_of(inward).dot(b - a).signum()
}

/// The finger motions out of finger set `set` (increasing cells), in order:
/// (index in `set` of the moving finger, its new cell, the head's cells in
/// increasing order), each to an adjacent cell that no other finger holds.
pub fn finger_moves(set: &[u16], cell_count: usize) -> Vec<(usize, u16, Vec<u16>)> {
    let mut out = Vec::new();
    for (k, &from) in set.iter().enumerate() {
        for forward in [true, false] {
            let to = adjacent_cell(from, forward, cell_count);
            if to == from
                || set.contains(&to)
                || (!forward && adjacent_cell(from, true, cell_count) == to)
            {
                continue;
            }
            let mut head = set.to_vec();
            head[k] = to;
            head.sort_unstable();
            out.push((k, to, head));
        }
    }
    out
}
