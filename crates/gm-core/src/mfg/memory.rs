//! What the eager graph and its search may hold per usable node, for the
//! budget checked before its arcs are evaluated.

use std::mem::size_of;

use crate::lattice::heap;
use crate::mfg::{Id, Successor};

/// An upper bound on the bytes that [`crate::mfg::EagerGraph::build`] and
/// the search add per usable node, for `fingers` fingers, `partners`
/// transition partners per lattice point at most, with finger motion or not,
/// and `cells` finger cells.
///
/// A node has at most two displacement arcs per axis of a 2-DOF state (four),
/// two finger motions per finger, one lift per finger and one transition per
/// partner; it belongs to `fingers` regrasp groups, so hubs number at most
/// `fingers` per node, with one arc back per member, one hold margin each
/// and one travel part label per cell. Vectors that grow by doubling count
/// twice, maps three times their entries (while they grow). The search keeps
/// a score, a predecessor and a heap entry per handle and per arc.
pub fn bytes_per_node(fingers: usize, partners: usize, finger_moves: bool, cells: u64) -> u64 {
    let n = fingers as u64;
    let moves = if finger_moves { 2 * n } else { 0 };
    let arcs = 4 + moves + n + partners as u64 + n;
    let successor = size_of::<Successor>() as u64;
    let handle = 2 * size_of::<Id>() as u64 + 3 * (size_of::<(Id, u32)>() as u64 + 1);
    let handles = (1 + n) * (handle + 2 * 8);
    let holds = n * (3 * (24 + 1) + 3 * (16 + 24 + 1) + heap(2 * cells));
    let tests = 2 * 3 * (size_of::<(u16, u32, u8, u64, bool)>() as u64 + 48 + 1);
    let search = (1 + n) * 3 * 40 + arcs * 2 * 24;
    2 * arcs * successor + handles + holds + tests + search
}
