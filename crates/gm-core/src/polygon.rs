//! Simple polygons: the checks a scene's polygons must pass, their reflex
//! vertices, and their decomposition into convex pieces for parry's queries.
//!
//! Objects and environment polygons may be any simple counter-clockwise
//! polygon. parry's contact and distance queries work on convex shapes (a
//! `Compound` of them for the rest), so a non-convex polygon is split once,
//! when the scene is validated: parry's ear clipping
//! ([`TriMesh::from_polygon`](parry2d_f64::shape::TriMesh::from_polygon))
//! triangulates it exactly, and parry's Hertel-Mehlhorn merge
//! ([`hertel_mehlhorn`](parry2d_f64::transformation::hertel_mehlhorn))
//! joins the triangles into convex pieces, at most four times the fewest
//! possible. parry's VHACD decomposition is not used: it approximates the
//! shape through a voxel grid, and the pieces' union must be the polygon
//! itself, or contacts would be found where there is no surface.
//!
//! The pieces serve the geometry queries only; contacts are always taken on
//! the polygon's own edges, never on the seams between pieces.

use crate::math::{Real, Vector, cross};

/// Why a list of vertices is not a simple counter-clockwise polygon.
#[derive(Clone, Debug, PartialEq)]
pub enum PolygonFault {
    /// Fewer than three vertices.
    TooFew(usize),
    /// Vertices `0` and `1` coincide (a zero-length edge).
    Coincide(usize, usize),
    /// Zero area.
    Degenerate,
    /// Edges `0` and `1` cross or touch, or the outline doubles back.
    SelfIntersecting(usize, usize),
    /// The vertices run clockwise.
    Clockwise,
    /// Vertex `0` lies on the line of its neighbours.
    Collinear(usize),
    /// The polygon could not be split into convex pieces.
    Undecomposable,
}

impl PolygonFault {
    /// A sentence for an error message.
    pub fn describe(&self) -> String {
        match self {
            PolygonFault::TooFew(n) => format!("a polygon needs at least 3 vertices, got {n}"),
            PolygonFault::Coincide(i, j) => {
                format!("vertices {i} and {j} coincide (zero-length edge)")
            }
            PolygonFault::Degenerate => "the polygon is degenerate (zero area)".into(),
            PolygonFault::SelfIntersecting(a, b) => format!(
                "the polygon is self-intersecting: edges {a} and {b} meet (edge k runs from vertex k to vertex k+1)"
            ),
            PolygonFault::Clockwise => "vertices are clockwise; list them counter-clockwise".into(),
            PolygonFault::Collinear(i) => {
                format!("vertex {i} lies on the line of its neighbours; remove it")
            }
            PolygonFault::Undecomposable => {
                "the polygon could not be split into convex pieces".into()
            }
        }
    }
}

/// Signed area (positive counter-clockwise), by the shoelace formula.
pub fn signed_area(v: &[Vector]) -> Real {
    let n = v.len();
    (0..n).map(|i| cross(v[i], v[(i + 1) % n])).sum::<Real>() / 2.0
}

/// Area centroid of a simple polygon.
pub fn centroid(v: &[Vector]) -> Vector {
    let n = v.len();
    let (mut area, mut c) = (0.0, Vector::ZERO);
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        let w = cross(a, b);
        area += w / 2.0;
        c += (a + b) * (w / 6.0);
    }
    c / area
}

/// Whether vertex `i` of a counter-clockwise polygon is reflex: its interior
/// angle exceeds 180°.
pub fn is_reflex(v: &[Vector], i: usize) -> bool {
    let n = v.len();
    let (a, b, c) = (v[(i + n - 1) % n], v[i], v[(i + 1) % n]);
    cross(b - a, c - b) < 0.0
}

/// Whether closed segments `a0 a1` and `b0 b1` meet (within `tol`).
fn segments_meet(a0: Vector, a1: Vector, b0: Vector, b1: Vector, tol: Real) -> bool {
    crate::math::segment_distance(a0, b0, b1) <= tol
        || crate::math::segment_distance(a1, b0, b1) <= tol
        || crate::math::segment_distance(b0, a0, a1) <= tol
        || crate::math::segment_distance(b1, a0, a1) <= tol
        || {
            // A proper crossing: each segment's ends on opposite sides of the other.
            let side = |p: Vector, q: Vector, r: Vector| cross(q - p, r - p);
            side(a0, a1, b0) * side(a0, a1, b1) < 0.0 && side(b0, b1, a0) * side(b0, b1, a1) < 0.0
        }
}

/// Checks that `v` is a simple counter-clockwise polygon without repeated or
/// collinear vertices. Edges are tested pairwise (O(n²)): scene polygons
/// have few vertices.
pub fn check_simple(v: &[Vector]) -> Result<(), PolygonFault> {
    let n = v.len();
    if n < 3 {
        return Err(PolygonFault::TooFew(n));
    }
    let scale = v
        .iter()
        .map(|p| p.length())
        .fold(0.0, Real::max)
        .max(1e-300);
    for i in 0..n {
        if (v[(i + 1) % n] - v[i]).length() <= 1e-12 * scale {
            return Err(PolygonFault::Coincide(i, (i + 1) % n));
        }
    }
    // All on one line: no area, whatever the order.
    let far = v
        .iter()
        .max_by(|a, b| (**a - v[0]).length().total_cmp(&(**b - v[0]).length()))
        .copied()
        .unwrap_or(v[0]);
    if v.iter()
        .all(|p| cross(far - v[0], *p - v[0]).abs() <= 1e-12 * scale * scale)
    {
        return Err(PolygonFault::Degenerate);
    }
    // Adjacent edges that double back overlap; straight on is a collinear vertex.
    let mut collinear = None;
    for i in 0..n {
        let a = (v[(i + 1) % n] - v[i]).normalize();
        let b = (v[(i + 2) % n] - v[(i + 1) % n]).normalize();
        if cross(a, b).abs() <= 1e-12 {
            if a.dot(b) < 0.0 {
                return Err(PolygonFault::SelfIntersecting(i, (i + 1) % n));
            }
            collinear.get_or_insert((i + 1) % n);
        }
    }
    let tol = 1e-12 * scale;
    for i in 0..n {
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue; // adjacent through vertex 0
            }
            if segments_meet(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n], tol) {
                return Err(PolygonFault::SelfIntersecting(i, j));
            }
        }
    }
    let area = signed_area(v);
    if area.abs() <= 1e-12 * scale * scale {
        return Err(PolygonFault::Degenerate);
    }
    if area < 0.0 {
        return Err(PolygonFault::Clockwise);
    }
    if let Some(i) = collinear {
        return Err(PolygonFault::Collinear(i));
    }
    Ok(())
}

/// Splits a simple counter-clockwise polygon (one that passed
/// [`check_simple`]) into convex counter-clockwise pieces whose union is the
/// polygon: a convex polygon is its own single piece; otherwise parry's ear
/// clipping, then its Hertel-Mehlhorn merge. The pieces' areas are checked to
/// sum to the polygon's.
pub fn convex_pieces(v: &[Vector]) -> Result<Vec<Vec<Vector>>, PolygonFault> {
    let n = v.len();
    if (0..n).all(|i| !is_reflex(v, i)) {
        return Ok(vec![v.to_vec()]);
    }
    let mesh = parry2d_f64::shape::TriMesh::from_polygon(v.to_vec())
        .ok_or(PolygonFault::Undecomposable)?;
    let pieces = parry2d_f64::transformation::hertel_mehlhorn(mesh.vertices(), mesh.indices());
    let total: Real = pieces.iter().map(|p| signed_area(p)).sum();
    let area = signed_area(v);
    let convex = pieces
        .iter()
        .all(|p| p.len() >= 3 && (0..p.len()).all(|i| !is_reflex(p, i)) && signed_area(p) > 0.0);
    if !convex || (total - area).abs() > 1e-9 * area {
        return Err(PolygonFault::Undecomposable);
    }
    Ok(pieces)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vector;

    fn l_shape() -> Vec<Vector> {
        [(0., 0.), (2., 0.), (2., 1.), (1., 1.), (1., 2.), (0., 2.)]
            .iter()
            .map(|&(x, y)| vector(x, y))
            .collect()
    }

    #[test]
    fn reflex_vertices_and_pieces() {
        let v = l_shape();
        let reflex: Vec<bool> = (0..v.len()).map(|i| is_reflex(&v, i)).collect();
        assert_eq!(reflex, [false, false, false, true, false, false]);
        let pieces = convex_pieces(&v).unwrap();
        assert_eq!(pieces.len(), 2, "{pieces:?}");
        let total: Real = pieces.iter().map(|p| signed_area(p)).sum();
        assert!((total - 3.0).abs() < 1e-12);
        // The centroid of an L of three unit squares, by hand: (5/6, 5/6).
        let c = centroid(&v);
        assert!((c - vector(5.0 / 6.0, 5.0 / 6.0)).length() < 1e-12);
    }

    #[test]
    fn faults() {
        let sq = |pts: &[(Real, Real)]| pts.iter().map(|&(x, y)| vector(x, y)).collect::<Vec<_>>();
        // A bow tie: edges 0 and 2 cross.
        assert_eq!(
            check_simple(&sq(&[(0., 0.), (1., 1.), (1., 0.), (0., 1.)])),
            Err(PolygonFault::SelfIntersecting(0, 2))
        );
        // A vertex touching a non-adjacent edge.
        assert!(matches!(
            check_simple(&sq(&[(0., 0.), (2., 0.), (2., 2.), (1., 0.), (0., 2.)])),
            Err(PolygonFault::SelfIntersecting(..))
        ));
        // A spike that doubles back on itself.
        assert!(matches!(
            check_simple(&sq(&[(0., 0.), (2., 0.), (3., 0.), (2.5, 0.), (2., 1.)])),
            Err(PolygonFault::SelfIntersecting(..))
        ));
        let mut l = l_shape();
        assert_eq!(check_simple(&l), Ok(()));
        l.reverse();
        assert_eq!(check_simple(&l), Err(PolygonFault::Clockwise));
    }
}
