//! Sampling the lattice of each contact state into valid nodes (section 5.2).
//!
//! Entry points: [`finger_cells`] places the finger lattice on the object
//! boundary; [`sample_pose`] places the object at a lattice point with its
//! environment contacts and every finger cell in the world; [`evaluate_set`]
//! tests one finger set there (its geometry, then the LP): a node is a set
//! whose geometry is valid and whose static margin d > 0. [`LatticeSize`]
//! counts it all before anything is built.

use crate::contact::{self, ContactState, Coords, FingerPoint, GeometryFault, PlacedFinger};
use crate::error::{Result, SceneError};
use crate::math::{Pose, Real};
use crate::stability::{Contact, CountingSolver, StabilityStatus};
use crate::world::{Fingers, MAX_FINGER_CELLS, Object, World};

/// The finger lattice: each edge fingers may touch ([`Fingers::edges`]) split
/// into `round(length / spacing)` equal cells (at least one), a finger at each
/// cell centre, so never on a vertex. Cells are in counter-clockwise order
/// from vertex 0; an edge fingers may not touch has none. Counted before they
/// are placed: more than [`MAX_FINGER_CELLS`] is an error, not an allocation.
pub fn finger_cells(object: &Object, fingers: &Fingers) -> Result<Vec<FingerPoint>> {
    cells_on(object, fingers.spacing, |j| fingers.touches_edge(j))
}

fn cells_on(
    object: &Object,
    spacing: Real,
    touches: impl Fn(usize) -> bool,
) -> Result<Vec<FingerPoint>> {
    let count = (0..object.edge_count())
        .filter(|&j| touches(j))
        .try_fold(0u64, |total, j| {
            total.checked_add(object.edge_cell_count(j, spacing)?)
        })
        .filter(|&c| c <= MAX_FINGER_CELLS)
        .ok_or_else(|| {
            SceneError::new(
                "fingers.spacing",
                format!("{spacing} gives more than {MAX_FINGER_CELLS} finger cells"),
            )
        })?;
    let mut cells = Vec::new();
    reserve(&mut cells, count, "finger cells")?;
    for edge in (0..object.edge_count()).filter(|&j| touches(j)) {
        let length = object.edge_length(edge);
        let n = object
            .edge_cell_count(edge, spacing)
            .expect("counted above") as usize;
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
    Ok(cells)
}

/// Reserves room for `additional` more elements, or says why it cannot: a
/// size that comes from the input never aborts the process.
pub(crate) fn reserve<T>(v: &mut Vec<T>, additional: u64, what: &str) -> Result<()> {
    usize::try_from(additional)
        .ok()
        .and_then(|n| v.try_reserve_exact(n).ok())
        .ok_or_else(|| {
            SceneError::new(
                "planner.max_memory",
                format!(
                    "cannot reserve memory for {additional} {what}; coarsen the lattice or lower the budget"
                ),
            )
            .into()
        })
}

/// The sizes of a scene's lattice, computed without building it; `None`
/// where a count overflows 64 bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LatticeSize {
    /// Finger cells C along the boundary.
    pub cells: u64,
    /// Fingers N.
    pub fingers: usize,
    /// Object lattice points of all states.
    pub lattice_points: u64,
    /// The most lattice points of one state.
    pub largest_state: u64,
    /// Lattice points × C^N, summed over the states.
    pub candidates: Option<u64>,
    /// Lattice points × C!/(C-N)!: the most nodes there can be (a node's
    /// fingers are on distinct cells).
    pub max_nodes: Option<u64>,
    /// Lattice points × C!/(N!(C-N)!): the most finger sets, each solved once.
    pub max_sets: Option<u64>,
    /// C!/(N!(C-N)!): the finger sets at one lattice point.
    pub sets_per_point: Option<u64>,
    /// The states.
    pub states: u64,
}

impl LatticeSize {
    /// Counts the lattice of `states` in `world`.
    pub fn of(world: &World, states: &[ContactState]) -> Self {
        let n = world.fingers.count;
        let cells = world.fingers.cell_count(&world.object).unwrap_or(u64::MAX);
        let placements = cells.checked_pow(n as u32);
        let falling = (0..n as u64).try_fold(1u64, |p, k| p.checked_mul(cells.saturating_sub(k)));
        let factorial: u64 = (1..=n as u64).product();
        let binomial = falling.map(|f| f / factorial);
        let points: Vec<u64> = states.iter().map(|s| s.lattice_size() as u64).collect();
        let lattice_points = points.iter().fold(0u64, |a, &b| a.saturating_add(b));
        let times = |per: Option<u64>| per.and_then(|per| lattice_points.checked_mul(per));
        Self {
            cells,
            fingers: n,
            lattice_points,
            largest_state: points.iter().copied().max().unwrap_or(0),
            candidates: times(placements),
            max_nodes: times(falling),
            max_sets: times(binomial),
            sets_per_point: binomial,
            states: states.len() as u64,
        }
    }

    /// The bytes the lazy graph holds before it evaluates a finger set:
    /// every lattice point's sample. `None` when it overflows.
    pub fn lazy_bytes(&self) -> Option<u64> {
        self.point_bytes()?.checked_mul(self.lattice_points)
    }

    /// The finger sets at `points` lattice points, which the lazy graph
    /// evaluates at the start's and goal's before its search. `None` when
    /// it overflows.
    pub fn sets_at(&self, points: u64) -> Option<u64> {
        self.sets_per_point?.checked_mul(points)
    }

    /// An upper bound on the bytes `sets` evaluated finger sets hold in the
    /// lazy graph, each with its key, its entry and its d and forces.
    /// `None` when it overflows.
    pub fn set_bytes(&self, sets: u64) -> Option<u64> {
        sets.checked_mul(128 + 8 * self.fingers as u64)
    }

    /// A lattice point's sample: the sample, its finger placements and at
    /// most four environment contacts (two contacts, a face contact counting
    /// its two ends).
    fn point_bytes(&self) -> Option<u64> {
        use std::mem::size_of;
        (size_of::<PoseSample>() as u64)
            .checked_add(heap(
                self.cells
                    .checked_mul(size_of::<Option<PlacedFinger>>() as u64)?,
            ))?
            .checked_add(heap(4 * size_of::<Contact>() as u64))
    }

    /// An upper bound on the bytes that the eager mode holds once it has
    /// evaluated every finger set ([`crate::mfg::EagerGraph::sample`]): every
    /// lattice point's sample, one map entry per set (a 16-byte key and a
    /// slot, with its control byte, three times over while the map grows), and
    /// per set as if every set were a usable node its d and forces (twice
    /// over, in a vector that grows by doubling) and its handle (a 24-byte
    /// identity in a vector and a map); the sets of one batch in flight with
    /// their results. `None` when it overflows.
    pub fn sampling_bytes(&self) -> Option<u64> {
        let n = self.fingers as u64;
        let per_set = 3 * (24 + 1);
        let per_node = 2 * 8 * (1 + n) + 2 * 24 + 3 * (32 + 1);
        let batch = SETS_PER_BATCH * (16 + 40 + heap(8 * n));
        self.point_bytes()?
            .checked_mul(self.lattice_points)?
            .checked_add((per_set + per_node).checked_mul(self.max_sets?)?)?
            .checked_add(batch)
    }
}

/// Finger sets evaluated together when the eager mode samples its nodes.
pub(crate) const SETS_PER_BATCH: u64 = 1 << 16;

/// `n` bytes for messages, in MiB or GiB.
pub fn bytes(n: u64) -> String {
    if n >= 1 << 30 {
        format!("{:.1} GiB", n as f64 / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", n as f64 / (1u64 << 20) as f64)
    }
}

/// [`bytes`] of a size computed in checked arithmetic: `None` overflowed.
pub fn bytes_or_more(n: Option<u64>) -> String {
    n.map_or("more than 2^64 bytes".to_string(), bytes)
}

/// A count computed in checked arithmetic, for messages: `None` overflowed.
pub fn count(n: Option<u64>) -> String {
    n.map_or("more than 2^64".to_string(), |n| n.to_string())
}

/// Bytes an allocation of `bytes` takes from the allocator, conservatively
/// (16-byte granules, a header, at least 32).
pub(crate) fn heap(bytes: u64) -> u64 {
    bytes.saturating_add(8 + 15).max(32) / 16 * 16
}

/// Every lattice point of every state placed ([`sample_pose`]), in
/// parallel: `poses[s][p]`. Cheap beside the LPs: geometry only.
pub fn sample_poses(
    world: &World,
    states: &[ContactState],
    cells: &[FingerPoint],
) -> Result<Vec<Vec<PoseSample>>> {
    use rayon::prelude::*;
    let mut poses = Vec::with_capacity(states.len());
    for state in states {
        let mut points = Vec::new();
        reserve(&mut points, state.lattice_size() as u64, "lattice points")?;
        points.par_extend(
            (0..state.lattice_size())
                .into_par_iter()
                .map(|i| sample_pose(world, state, i, cells)),
        );
        poses.push(points);
    }
    Ok(poses)
}

/// What one object lattice point of a state looks like: its pose, its
/// environment contacts and where each finger cell lands in the world.
#[derive(Clone, Debug)]
pub struct PoseSample {
    /// The state's coordinates at this lattice point.
    pub coords: Coords,
    /// The object's pose, or why the object cannot be there.
    pub pose: Result<Pose, GeometryFault>,
    /// Static (sticking) environment contacts at the pose.
    pub contacts: Vec<Contact>,
    /// Each finger cell placed at the pose; `None` where the disk penetrates
    /// the environment.
    pub fingers: Vec<Option<PlacedFinger>>,
}

/// Samples one lattice point: pose, contacts, object and finger geometry.
pub fn sample_pose(
    world: &World,
    state: &ContactState,
    index: usize,
    cells: &[FingerPoint],
) -> PoseSample {
    let coords = state.lattice_coords(index);
    let pose = state
        .pose(&world.object, &coords)
        .ok_or(GeometryFault::Undetermined);
    let checked = pose.clone().and_then(|pose| {
        let contacts = state.environment_contacts(world, &pose, None)?;
        contact::check_object(world, &pose)?;
        Ok((pose, contacts))
    });
    match checked {
        Ok((pose, contacts)) => {
            let fingers = cells
                .iter()
                .map(|c| {
                    let placed = c.placed(&pose, world.fingers.radius);
                    contact::check_finger(world, &pose, 0, &placed)
                        .ok()
                        .map(|_| placed)
                })
                .collect();
            PoseSample {
                coords,
                pose: Ok(pose),
                contacts,
                fingers,
            }
        }
        Err(fault) => PoseSample {
            coords,
            pose: Err(fault),
            contacts: Vec::new(),
            fingers: Vec::new(),
        },
    }
}

/// What became of the finger sets (each set once, not once per labelling) of
/// some lattice points: the first geometric fault that rejected them, or the
/// outcome of their LP.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outcomes {
    /// Finger sets considered.
    pub sets: u64,
    /// Sets at lattice points where the object itself cannot be.
    pub object_fault: u64,
    /// The first reason the object could not be at a lattice point.
    pub first_object_fault: Option<GeometryFault>,
    /// Sets where a finger disk penetrates the environment.
    pub finger_penetrates: u64,
    /// Sets where two finger disks overlap.
    pub fingers_overlap: u64,
    /// Sets where two fingers stand more than `max_gap` apart.
    pub fingers_too_far: u64,
    /// Sets whose contact forces cannot balance gravity.
    pub no_equilibrium: u64,
    /// Sets where balance is possible but d ≤ 0.
    pub unstable: u64,
    /// Sets whose LP did not converge.
    pub solver_failed: u64,
    /// Sets with d > 0.
    pub stable: u64,
    /// The largest d among the sets whose LP had a margin.
    pub best_d: Option<Real>,
}

impl Outcomes {
    /// Adds `other`'s counts to these.
    pub fn add(&mut self, other: &Outcomes) {
        self.sets += other.sets;
        self.object_fault += other.object_fault;
        if self.first_object_fault.is_none() {
            self.first_object_fault = other.first_object_fault.clone();
        }
        self.finger_penetrates += other.finger_penetrates;
        self.fingers_overlap += other.fingers_overlap;
        self.fingers_too_far += other.fingers_too_far;
        self.no_equilibrium += other.no_equilibrium;
        self.unstable += other.unstable;
        self.solver_failed += other.solver_failed;
        self.stable += other.stable;
        self.best_d = match (self.best_d, other.best_d) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
    }

    /// Sets rejected by geometry before any LP.
    pub fn geometry_faults(&self) -> u64 {
        self.object_fault + self.finger_penetrates + self.fingers_overlap + self.fingers_too_far
    }
}

/// The number of k-subsets of n things.
pub(crate) fn binomial(n: usize, k: usize) -> u64 {
    if k > n {
        return 0;
    }
    (0..k).fold(1u64, |acc, i| {
        acc.saturating_mul((n - i) as u64) / (i as u64 + 1)
    })
}

/// What becomes of every finger set at lattice point `sample` (for reasons).
pub fn pose_outcomes(
    world: &World,
    sample: &PoseSample,
    cells: &[FingerPoint],
    solver: &CountingSolver,
) -> Outcomes {
    let (n, c) = (world.fingers.count, cells.len());
    let sets = binomial(c, n);
    let mut out = Outcomes::default();
    match &sample.pose {
        Err(fault) => {
            out.sets = sets;
            out.object_fault = sets;
            out.first_object_fault = (sets > 0).then(|| fault.clone());
        }
        Ok(pose) => for_each_set(n, c, |set| {
            let chosen: Vec<usize> = set.iter().map(|&k| usize::from(k)).collect();
            out.sets += 1;
            evaluate_set(world, sample, pose, &chosen, solver, &mut out);
        }),
    }
    out
}

/// Calls `f` with every strictly increasing set of `n` cells of `0..c`, in
/// lexicographic order.
pub(crate) fn for_each_set(n: usize, c: usize, mut f: impl FnMut(&[u16])) {
    if n > c {
        return;
    }
    let mut chosen: Vec<u16> = (0..n as u16).collect();
    loop {
        f(&chosen);
        let Some(k) = (0..n).rev().find(|&k| (chosen[k] as usize) + (n - k) < c) else {
            return;
        };
        chosen[k] += 1;
        for j in k + 1..n {
            chosen[j] = chosen[j - 1] + 1;
        }
    }
}

/// Evaluates one finger set at lattice point `sample` (whose pose is valid,
/// its centroid in the world at `centroid`), the fingers at cells `chosen` in
/// increasing order: the geometry, then the LP with the finger contacts in
/// that order. Tallies what became of it in `out`; returns d and each
/// finger's |f| by the force rule where d > 0.
pub fn evaluate_set(
    world: &World,
    sample: &PoseSample,
    pose: &crate::math::Pose,
    chosen: &[usize],
    solver: &CountingSolver,
    out: &mut Outcomes,
) -> Option<(Real, Vec<Real>)> {
    for (k, &cell) in chosen.iter().enumerate() {
        let Some(f) = &sample.fingers[cell] else {
            out.finger_penetrates += 1;
            return None;
        };
        for (l, &other) in chosen[..k].iter().enumerate() {
            let g = sample.fingers[other].as_ref().expect("checked above");
            match contact::check_finger_pair(world, (l, g), (k, f)) {
                Ok(()) => continue,
                Err(GeometryFault::FingersOverlap { .. }) => out.fingers_overlap += 1,
                Err(_) => out.fingers_too_far += 1,
            }
            return None;
        }
    }
    // The geometry holds (most sets fail it): the contacts for the LP.
    let mut contacts = Vec::with_capacity(sample.contacts.len() + chosen.len());
    contacts.extend_from_slice(&sample.contacts);
    contacts.extend(chosen.iter().map(|&cell| {
        let f = sample.fingers[cell].as_ref().expect("checked above");
        f.contact(&world.fingers)
    }));
    let env = sample.contacts.len();
    let margin = solver.margin_under(&contacts, env, pose, &world.uncertainty, true);
    match margin.status {
        StabilityStatus::Stable => out.stable += 1,
        StabilityStatus::Unstable => out.unstable += 1,
        StabilityStatus::NoEquilibrium => out.no_equilibrium += 1,
        _ => out.solver_failed += 1,
    }
    if let Some(d) = margin.d {
        out.best_d = Some(out.best_d.map_or(d, |b: Real| b.max(d)));
    }
    let d = margin.d.filter(|&d| d > 0.0)?;
    let forces = margin.forces[sample.contacts.len()..]
        .iter()
        .map(|f| f.length())
        .collect();
    Some((d, forces))
}

/// Why the finger set `set` (cells, increasing) given by `field`
/// (`start.fingers` or `goal.fingers`) is no usable node at any of the
/// lattice points `points` (state, point) of the pose: per state, the
/// geometry fault or the margin d against d_min. For a `no_path` reason.
#[allow(clippy::too_many_arguments)]
pub fn placement_reason(
    world: &World,
    states: &[ContactState],
    poses: &[Vec<PoseSample>],
    points: &[(u16, u32)],
    cells: &[FingerPoint],
    set: &[u16],
    field: &str,
    d_min: Real,
    solver: &CountingSolver,
) -> String {
    let us: Vec<String> = set
        .iter()
        .map(|&c| format!("{:.6}", cells[c as usize].u))
        .collect();
    let mut why = Vec::new();
    for &(s, p) in points {
        let sample = &poses[s as usize][p as usize];
        let Ok(pose) = &sample.pose else {
            continue;
        };
        let name = states[s as usize].name();
        let mut out = Outcomes::default();
        let chosen: Vec<usize> = set.iter().map(|&c| c as usize).collect();
        let fault = chosen.iter().enumerate().find_map(|(k, &c)| {
            if sample.fingers[c].is_none() {
                let placed = cells[c].placed(pose, world.fingers.radius);
                return contact::check_finger(world, pose, k, &placed).err();
            }
            let f = sample.fingers[c].as_ref()?;
            chosen[..k].iter().enumerate().find_map(|(l, &o)| {
                let g = sample.fingers[o].as_ref()?;
                contact::check_finger_pair(world, (l, g), (k, f)).err()
            })
        });
        why.push(match fault {
            Some(fault) => format!("in state `{name}` {}", fault.describe(world)),
            None => match evaluate_set(world, sample, pose, &chosen, solver, &mut out) {
                Some((d, _)) if d > d_min => return String::new(),
                Some((d, _)) => format!("in state `{name}` d = {d:.6}, not above d_min = {d_min}"),
                None => format!(
                    "in state `{name}` the fingers cannot hold the object (best d = {})",
                    out.best_d.map_or("none".to_string(), |d| format!("{d:.6}"))
                ),
            },
        });
    }
    format!(
        "the fingers {field} = [{}] (finger cells' centres) do not hold the object stably at that pose: {}",
        us.join(", "),
        if why.is_empty() {
            "no state holds the pose".to_string()
        } else {
            why.join("; ")
        }
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;
    use crate::scene::Scene;

    fn tumbling(extra: &str) -> Scene {
        let text = include_str!("../../../examples/tumbling.toml")
            .replace("[fingers]", &format!("[fingers]\n{extra}"));
        Scene::from_toml_str(&text).unwrap()
    }

    #[test]
    fn a_spacing_past_validation_is_refused() {
        let scene = tumbling("");
        let r = cells_on(scene.world().object(), 1e-9, |_| true);
        assert!(
            matches!(r, Err(Error::Scene(ref e)) if e.field == "fingers.spacing"),
            "{r:?}"
        );
    }

    #[test]
    fn cells_lie_only_on_the_edges_fingers_may_touch() {
        let all = tumbling("");
        let some = tumbling("edges = [0, 2]");
        let world = some.world();
        let every = finger_cells(all.world().object(), all.world().fingers()).unwrap();
        let cells = finger_cells(world.object(), world.fingers()).unwrap();
        // The same cells as the full lattice's on those edges, in order.
        let kept: Vec<&FingerPoint> = every.iter().filter(|c| c.edge % 2 == 0).collect();
        assert_eq!(cells.iter().collect::<Vec<_>>(), kept);
        assert!(cells.iter().any(|c| c.edge == 2) && cells.iter().any(|c| c.edge == 0));
        assert_eq!(
            world.fingers().cell_count(world.object()),
            Some(cells.len() as u64)
        );
    }
}
