//! A node's identity, independent of how the graph is stored, and the
//! fingers' labels along a found path.

/// The identity of a graph node, independent of how the graph is stored:
/// the order in which the search breaks ties between equal path costs.
///
/// The fingers are identical disks, so a node is a finger *set*: its cells
/// in increasing order, standing for every labelling of the fingers (the
/// graph of labelled nodes is N! copies of this one, joined nowhere, with the
/// same arc costs). A regrasp hub is the hold that remains when one finger
/// lifts: the other cells, again in increasing order. Nodes order by (state,
/// lattice point, cells); a hub comes after the nodes of its lattice point,
/// and copies of one node at different whole turns by their turns.
/// [`label_path`] gives the fingers of a found path their identities.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Id {
    /// The contact state.
    pub state: u16,
    /// The object lattice point within the state.
    pub point: u32,
    /// 0 for a node, 1 for a regrasp hub.
    pub hub: u8,
    /// The fingers' cells in increasing order (a hub's: the fingers that
    /// stay), as base-C digits, the first most significant
    /// ([`cells_code`]).
    pub cells: u64,
    /// A hub's part of the hold's free space, where the lifted finger
    /// travels ([`crate::contact::travel`]); 0 for a node.
    pub part: u16,
    /// Whole turns of the object beyond its lattice orientation, where the
    /// search counts them ([`crate::search::turns`]); 0 in the graphs.
    pub turns: i16,
}

impl Id {
    /// A node's identity; `cells` in increasing order.
    pub fn node(state: u16, point: u32, cells: &[u16], cell_count: usize) -> Self {
        debug_assert!(cells.windows(2).all(|w| w[0] < w[1]));
        Self {
            state,
            point,
            hub: 0,
            cells: cells_code(cells, cell_count),
            part: 0,
            turns: 0,
        }
    }

    /// The identity of the hub where the fingers at `others` (increasing)
    /// hold the object while one more finger travels in `part` of the free
    /// space.
    pub fn hub(state: u16, point: u32, others: &[u16], cell_count: usize, part: u16) -> Self {
        Self {
            hub: 1,
            part,
            ..Self::node(state, point, others, cell_count)
        }
    }

    /// Whether this is a regrasp hub.
    pub fn is_hub(&self) -> bool {
        self.hub > 0
    }

    /// The cells of a node (`fingers` of them) or of a hub (one fewer).
    pub fn cells(&self, fingers: usize, cell_count: usize) -> Vec<u16> {
        Self::decode(self.cells, fingers - usize::from(self.is_hub()), cell_count)
    }

    /// The `n` cells of `cells` (base-`cell_count` digits), first finger first.
    pub fn decode(code: u64, n: usize, cell_count: usize) -> Vec<u16> {
        let mut out = vec![0u16; n];
        Self::decode_into(code, cell_count, &mut out);
        out
    }

    /// The cells of `code`, as many as `out` holds, into `out`: [`Self::decode`]
    /// into a buffer the caller keeps.
    pub fn decode_into<T: From<u16>>(code: u64, cell_count: usize, out: &mut [T]) {
        let mut k = code;
        for c in out.iter_mut().rev() {
            *c = T::from((k % cell_count as u64) as u16);
            k /= cell_count as u64;
        }
    }
}

/// The fingers of a found path, labelled: finger j keeps its identity from
/// the start (where the fingers are numbered in increasing cell order)
/// through every step. For each element of `path`: the fingers' cells in
/// finger order, and at a hub the finger that lifts (its cell there is the
/// one it leaves). Between nodes, displacements and transitions keep every
/// cell, a finger motion changes one, and a regrasp through a hub puts the
/// lifted finger on the one new cell.
pub fn label_path(
    path: &[Id],
    fingers: usize,
    cell_count: usize,
) -> Vec<(Vec<u16>, Option<usize>)> {
    let mut out = Vec::with_capacity(path.len());
    let Some(first) = path.first() else {
        return out;
    };
    let mut labels = first.cells(fingers, cell_count);
    let mut lifted = None;
    for id in path {
        let cells = id.cells(fingers, cell_count);
        if id.is_hub() {
            let j = labels
                .iter()
                .position(|c| !cells.contains(c))
                .expect("a hub holds all the fingers but one");
            lifted = Some(j);
            out.push((labels.clone(), lifted));
            continue;
        }
        let left: Vec<usize> = (0..fingers)
            .filter(|&k| !cells.contains(&labels[k]))
            .collect();
        let new: Vec<u16> = cells
            .iter()
            .copied()
            .filter(|c| !labels.contains(c))
            .collect();
        match (left.as_slice(), new.as_slice()) {
            ([], []) => {}
            ([k], [to]) => labels[lifted.unwrap_or(*k)] = *to,
            _ => unreachable!("an arc moves at most one finger"),
        }
        lifted = None;
        out.push((labels.clone(), None));
    }
    out
}

/// Finger cells as the digits of a base-`cell_count` number, the first
/// finger most significant: ordered as the cell lists are.
pub fn cells_code(cells: &[u16], cell_count: usize) -> u64 {
    cells
        .iter()
        .fold(0u64, |k, &c| k * cell_count as u64 + c as u64)
}
