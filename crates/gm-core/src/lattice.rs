//! Sampling the lattice of each contact state into valid nodes (section 5.2).
//!
//! Entry points: [`finger_cells`] places the finger lattice on the object
//! boundary; [`sample_nodes`] evaluates every candidate (object lattice point ×
//! finger placement) and keeps those whose geometry is valid and whose static
//! margin d > 0.

use crate::contact::FingerPoint;
use crate::math::Real;
use crate::scene::Object;

/// The finger lattice: each edge split into `round(length / spacing)` equal
/// cells (at least one), a finger at each cell centre, so never on a vertex.
/// Cells are in counter-clockwise order from vertex 0.
pub fn finger_cells(object: &Object, spacing: Real) -> Vec<FingerPoint> {
    let mut cells = Vec::new();
    for edge in 0..object.edge_count() {
        let length = object.edge_length(edge);
        let n = ((length / spacing).round() as usize).max(1);
        for k in 0..n {
            let u = object.arc_lengths[edge] + (k as Real + 0.5) * length / n as Real;
            cells.push(FingerPoint {
                u,
                edge,
                point: object.vertex(edge)
                    + object.edge_direction(edge) * ((k as Real + 0.5) * length / n as Real),
                normal: object.edge_normal(edge),
            });
        }
    }
    cells
}
