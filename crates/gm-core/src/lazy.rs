//! The manipulation-feasibility graph evaluated on demand: a node's geometry
//! and LP run when the search first needs the node, its arcs when it is
//! expanded, and a regrasp group's hold margin the first time the group is
//! reached.
//!
//! Entry points: [`Id`], the identity of a node by which the search orders
//! ties in either mode; [`Expand`], the graph as the search sees it; and
//! [`LazyGraph`], which implements it by evaluating what is asked for. The
//! arcs and costs are those of [`crate::graph`], computed by the same
//! functions ([`graph::test_arc_between`], [`graph::hold_margin`],
//! [`graph::PoseIndex::partners`], [`lattice::evaluate_set`]), so the search
//! finds the same plan in both modes.
//!
//! **Work in batches.** The search hands over every frontier node whose cost
//! ties at once. The nodes their arcs lead to, the arcs and the hold margins
//! they need are collected, deduplicated and sorted, evaluated in parallel
//! with rayon, and used in that order: the result does not depend on the
//! number of threads.
//!
//! **What is stored.** Only evaluated finger sets, one entry each for all
//! their labellings (a key and the margin d, 16 bytes before the map's
//! overhead), the hold margins solved, and the identity of each node the
//! search has reached.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

use rayon::prelude::*;

use crate::contact::{Axis, ContactState, FingerPoint, travel};
use crate::error::{Error, Result};
use crate::graph::{self, ArcEnds, ArcKind, PoseIndex};
use crate::lattice::{self, Outcomes, PoseSample};
use crate::math::Real;
use crate::progress::Progress;
use crate::scene::PlannerSettings;
use crate::stability::CountingSolver;
use crate::world::World;

/// The identity of a graph node, independent of how the graph is stored:
/// the order in which the search breaks ties between equal path costs.
///
/// The fingers are identical disks, so a node is a finger *set*: its cells
/// in increasing order, standing for every labelling of the fingers (the
/// graph of labelled nodes is N! copies of this one, joined nowhere, with the
/// same arc costs). A regrasp hub is the hold that remains when one finger
/// lifts: the other cells, again in increasing order. Nodes order by (state,
/// lattice point, cells); a hub comes after the nodes of its lattice point.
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
    /// ([`graph::cells_code`]).
    pub cells: u64,
    /// A hub's part of the hold's free space, where the lifted finger
    /// travels ([`crate::contact::travel`]); 0 for a node.
    pub part: u16,
}

impl Id {
    /// A node's identity; `cells` in increasing order.
    pub fn node(state: u16, point: u32, cells: &[u16], cell_count: usize) -> Self {
        debug_assert!(cells.windows(2).all(|w| w[0] < w[1]));
        Self {
            state,
            point,
            hub: 0,
            cells: graph::cells_code(cells, cell_count),
            part: 0,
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
        let mut k = code;
        for c in out.iter_mut().rev() {
            *c = (k % cell_count as u64) as u16;
            k /= cell_count as u64;
        }
        out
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

/// One arc out of a node, as the search relaxes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Successor {
    /// The head's handle.
    pub to: u32,
    /// Its cost (eq. 11-12).
    pub cost: Real,
    /// What it does.
    pub kind: ArcKind,
}

/// A graph as the search explores it: nodes are dense handles `0..len()`,
/// handed out as the graph discovers them.
pub trait Expand {
    /// Handles so far.
    fn len(&self) -> usize;
    /// Whether there are none yet.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The identity of node `n`.
    fn id(&self, n: u32) -> Id;
    /// Whether `n` is a goal node.
    fn is_goal(&self, n: u32) -> bool;
    /// Evaluates ahead what expanding `upcoming` will need, where the graph
    /// evaluates lazily: a hint that changes when work is done, never what
    /// [`Expand::expand`] returns.
    fn prefetch(&mut self, upcoming: &[u32], settled: &dyn Fn(u32) -> bool) -> Result<()> {
        let _ = (upcoming, settled);
        Ok(())
    }
    /// The arcs out of each node of `batch` into nodes not `settled`, one
    /// list per node of the batch.
    fn expand(
        &mut self,
        batch: &[u32],
        settled: &dyn Fn(u32) -> bool,
    ) -> Result<Vec<Vec<Successor>>>;
}

/// A fast hasher for the integer keys of the lazy graph (FxHash's multiply
/// and rotate); the maps' iteration order is never used.
#[derive(Default, Clone, Copy)]
pub struct FxHasher(u64);

impl Hasher for FxHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u8(&mut self, i: u8) {
        self.write_u64(u64::from(i));
    }
    fn write_u16(&mut self, i: u16) {
        self.write_u64(u64::from(i));
    }
    fn write_u32(&mut self, i: u32) {
        self.write_u64(u64::from(i));
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }
}

type Fx = BuildHasherDefault<FxHasher>;

/// A finger set at a lattice point: (state, point, sorted cells' code).
type SetKey = (u16, u32, u64);

/// A finger set's d and forces where it is a node, and whether an LP ran.
type Evaluated = (Option<(Real, Vec<Real>)>, bool);

/// What the lazy graph did, for the plan's statistics.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LazyCounts {
    /// Finger sets evaluated (geometry, then an LP where it holds).
    pub sets: u64,
    /// LPs solved for nodes (finger sets whose geometry held).
    pub node_lps: u64,
    /// LPs solved for displacement arcs.
    pub arc_lps: u64,
    /// Hold margins solved (one LP each).
    pub hold_lps: u64,
    /// Valid nodes (d > 0) found, every labelling counted, per state.
    pub valid: Vec<u64>,
    /// Of them, those with d > d_min.
    pub usable: u64,
    /// Arcs handed to the search, by kind.
    pub arcs: crate::plan::ArcStats,
    /// Directed transition arcs handed to the search, per (from, to) state.
    pub transitions: BTreeMap<(u16, u16), u64>,
    /// Nodes and hubs expanded.
    pub expanded: u64,
    /// Regrasps refused for finger travel per state (see
    /// [`crate::plan::StateStats::travel_refused`]).
    pub travel_refused: BTreeMap<u16, u64>,
}

/// The manipulation-feasibility graph, evaluated as the search reaches it.
pub struct LazyGraph<'a> {
    world: &'a World,
    states: &'a [ContactState],
    settings: &'a PlannerSettings,
    cells: &'a [FingerPoint],
    poses: &'a [Vec<PoseSample>],
    index: &'a PoseIndex,
    solver: &'a CountingSolver,
    progress: &'a dyn Progress,
    fingers: usize,
    /// Each evaluated finger set: where its d and finger forces start in
    /// `values`, or `u32::MAX` where it is not a node (geometry fails, or
    /// d ≤ 0).
    sets: HashMap<SetKey, u32, Fx>,
    /// d then |f_j| per finger (in increasing cell order) of each valid set.
    values: Vec<Real>,
    /// Hold margins by (state, point, sorted remaining cells).
    holds: HashMap<SetKey, Real, Fx>,
    /// The finger travel curves and, per hold above d_min, each cell's part
    /// of the free space ([`travel::Travel::labels`]).
    curves: travel::TravelCurves,
    parts: HashMap<SetKey, Vec<u16>, Fx>,
    /// The free space about the object at each lattice point a hold needed.
    at_points: HashMap<(u16, u32), travel::Travel, Fx>,
    /// Displacement tests evaluated and not yet taken by an expansion.
    tests: HashMap<ArcKey, graph::ArcTest, Fx>,
    /// Finger-motion tests evaluated and not yet taken by an expansion.
    moves: HashMap<MoveKey, graph::FingerMoveTest, Fx>,
    /// Handles: their identities and the reverse map.
    ids: Vec<Id>,
    handles: HashMap<Id, u32, Fx>,
    /// Lattice points (state, point) at the goal pose.
    goal_points: HashSet<(u16, u32), Fx>,
    /// The goal's finger cells ([`graph::cells_code`]), when they are given.
    goal_cells: Option<u64>,
    /// What was done.
    pub counts: LazyCounts,
}

impl<'a> LazyGraph<'a> {
    /// A graph over the sampled lattice points `poses` (`poses[s][p]`), with
    /// no node evaluated yet.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        world: &'a World,
        states: &'a [ContactState],
        settings: &'a PlannerSettings,
        cells: &'a [FingerPoint],
        poses: &'a [Vec<PoseSample>],
        index: &'a PoseIndex,
        solver: &'a CountingSolver,
        progress: &'a dyn Progress,
    ) -> Self {
        Self {
            world,
            states,
            settings,
            cells,
            poses,
            index,
            solver,
            progress,
            fingers: world.fingers.count,
            sets: HashMap::default(),
            values: Vec::new(),
            holds: HashMap::default(),
            curves: travel::TravelCurves::of_world(world, cells),
            parts: HashMap::default(),
            at_points: HashMap::default(),
            tests: HashMap::default(),
            moves: HashMap::default(),
            ids: Vec::new(),
            handles: HashMap::default(),
            goal_points: HashSet::default(),
            goal_cells: None,
            counts: LazyCounts {
                valid: vec![0; states.len()],
                ..Default::default()
            },
        }
    }

    /// Finger cells C.
    pub fn cell_count(&self) -> usize {
        self.cells.len()
    }

    /// Marks the lattice points `points` as the goal's, with the finger
    /// cells `cells` (increasing) only when given (`goal.fingers`).
    pub fn set_goal(&mut self, points: &[(u16, u32)], cells: Option<&[u16]>) {
        self.goal_points = points.iter().copied().collect();
        self.goal_cells = cells.map(|c| graph::cells_code(c, self.cells.len()));
    }

    /// Evaluates every finger set at `points` and returns the nodes there
    /// as (identity, d), in identity order.
    pub fn nodes_at(&mut self, points: &[(u16, u32)]) -> Result<Vec<(Id, Real)>> {
        let n = self.fingers;
        let c = self.cells.len();
        let mut keys = Vec::new();
        for &(s, p) in points {
            for_each_set(n, c, |set| keys.push((s, p, graph::cells_code(set, c))));
        }
        self.evaluate(keys)?;
        let mut out = Vec::new();
        for &(s, p) in points {
            for_each_set(n, c, |set| {
                let key = (s, p, graph::cells_code(set, c));
                if let Some(d) = self.valid(&key).map(|v| v[0]) {
                    out.push((Id::node(s, p, set, c), d));
                }
            });
        }
        out.sort_by_key(|a| a.0);
        Ok(out)
    }

    /// The handle of `id`, handed out on first use.
    pub fn handle(&mut self, id: Id) -> u32 {
        if let Some(&h) = self.handles.get(&id) {
            return h;
        }
        let h = self.ids.len() as u32;
        self.ids.push(id);
        self.handles.insert(id, h);
        h
    }

    /// Bytes held by the maps and vectors of the graph (entries at their
    /// sizes, maps at their capacity plus a control byte per slot).
    pub fn heap_bytes(&self) -> u64 {
        use std::mem::size_of;
        let map = |cap: usize, entry: usize| (cap * (entry + 1)) as u64;
        map(self.sets.capacity(), size_of::<(SetKey, u32)>())
            + (self.values.capacity() * size_of::<Real>()) as u64
            + map(self.holds.capacity(), size_of::<(SetKey, Real)>())
            + map(self.tests.capacity(), size_of::<(ArcKey, graph::ArcTest)>())
            + map(
                self.moves.capacity(),
                size_of::<(MoveKey, graph::FingerMoveTest)>(),
            )
            + map(self.handles.capacity(), size_of::<(Id, u32)>())
            + (self.ids.capacity() * size_of::<Id>()) as u64
    }

    /// Evaluates the finger sets of `keys` not evaluated yet, in parallel.
    fn evaluate(&mut self, mut keys: Vec<SetKey>) -> Result<()> {
        keys.retain(|k| !self.sets.contains_key(k));
        keys.sort_unstable();
        keys.dedup();
        if keys.is_empty() {
            return Ok(());
        }
        if self.progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let (world, poses, solver, n, c) = (
            self.world,
            self.poses,
            self.solver,
            self.fingers,
            self.cells.len(),
        );
        let results: Vec<Evaluated> = keys
            .par_iter()
            .map(|&(s, p, code)| {
                let sample = &poses[s as usize][p as usize];
                let Ok(pose) = &sample.pose else {
                    return (None, false);
                };
                let chosen: Vec<usize> = Id::decode(code, n, c)
                    .into_iter()
                    .map(usize::from)
                    .collect();
                let mut out = Outcomes::default();
                let found = lattice::evaluate_set(world, sample, pose, &chosen, solver, &mut out);
                let solved = out.geometry_faults() == 0;
                (found, solved)
            })
            .collect();
        let labellings: u64 = (1..=n as u64).product();
        let d_min = self.settings.d_min;
        self.sets.reserve(keys.len());
        for (key, (d, solved)) in keys.iter().zip(results) {
            self.counts.sets += 1;
            self.counts.node_lps += u64::from(solved);
            let mut slot = u32::MAX;
            if let Some((d, forces)) = d {
                self.counts.valid[key.0 as usize] += labellings;
                if d > d_min {
                    self.counts.usable += labellings;
                }
                slot = self.values.len() as u32;
                self.values.push(d);
                self.values.extend_from_slice(&forces);
            }
            self.sets.insert(*key, slot);
        }
        self.progress.advance(keys.len() as u64);
        Ok(())
    }

    /// d of the node `key`, if it has been evaluated and is usable (d > d_min).
    fn usable_key(&self, key: &SetKey) -> Option<Real> {
        self.valid(key)
            .map(|v| v[0])
            .filter(|&d| d > self.settings.d_min)
    }

    /// d and the finger forces of a valid evaluated set.
    fn valid(&self, key: &SetKey) -> Option<&[Real]> {
        let slot = *self.sets.get(key)?;
        (slot != u32::MAX).then(|| &self.values[slot as usize..slot as usize + 1 + self.fingers])
    }

    fn settled_id(&self, id: &Id, settled: &dyn Fn(u32) -> bool) -> bool {
        self.handles.get(id).is_some_and(|&h| settled(h))
    }
}

/// The hub of node `id` with the finger at `set[j]` lifted, its part still
/// 0, and the key of the hold the other fingers make.
fn hub_and_hold(id: &Id, set: &[u16], j: usize, c: usize) -> (Id, SetKey) {
    let mut others = set.to_vec();
    others.remove(j);
    let hub = Id::hub(id.state, id.point, &others, c, 0);
    (hub, (id.state, id.point, hub.cells))
}

/// Calls `f` with every strictly increasing set of `n` cells of `0..c`, in
/// lexicographic order.
fn for_each_set(n: usize, c: usize, mut f: impl FnMut(&[u16])) {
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

/// An arc to test: (state, lower lattice point, axis, sorted cells' code,
/// direction); the upper end is one step forward.
type ArcKey = (u16, u32, Axis, u64, bool);

/// A finger motion to test: (state, lattice point, the tail's sorted cells'
/// code, the moving finger's cell, its new cell).
type MoveKey = (u16, u32, u64, u16, u16);

/// A node's arcs, as [`LazyGraph`] enumerates them: what each arc of a
/// node needs evaluated, and the arc itself once it is.
///
/// One enumeration serves the preparation of a batch (what to evaluate) and
/// the arcs handed to the search, so the two cannot disagree.
enum Neighbour {
    /// A displacement to lattice point `to` (test key `key`).
    Displace { to: u32, key: ArcKey },
    /// A finger motion to the set `head` (test key `key`).
    Move { head: Vec<u16>, key: MoveKey },
    /// Into the hub `hub` (its part still 0), held by `hold`, the finger at
    /// `cell` lifted.
    Lift { hub: Id, hold: SetKey, cell: u16 },
    /// A transition to lattice point `to` of state `state`.
    Transition { state: u16, to: u32 },
}

impl LazyGraph<'_> {
    /// The arcs out of node `id` (cells `set`, increasing), before testing,
    /// in a fixed order: displacements by axis and direction, finger
    /// motions, lifts by finger, transitions.
    fn neighbours(&self, id: &Id, set: &[u16]) -> Vec<Neighbour> {
        let c = self.cells.len();
        let state = &self.states[id.state as usize];
        let code = id.cells;
        let mut out = Vec::new();
        for axis in state.axes() {
            for forward in [true, false] {
                if let Some(q) = state.neighbour(id.point as usize, axis, forward) {
                    let lower = if forward { id.point } else { q as u32 };
                    out.push(Neighbour::Displace {
                        to: q as u32,
                        key: (id.state, lower, axis, code, forward),
                    });
                }
            }
        }
        if self.world.fingers().moves() {
            for (k, to, head) in graph::finger_moves(set, c) {
                let key = (id.state, id.point, code, set[k], to);
                out.push(Neighbour::Move { head, key });
            }
        }
        for j in 0..set.len() {
            let (hub, hold) = hub_and_hold(id, set, j, c);
            out.push(Neighbour::Lift {
                hub,
                hold,
                cell: set[j],
            });
        }
        for (t, q) in self.index.partners(id.state, id.point) {
            out.push(Neighbour::Transition { state: t, to: q });
        }
        out
    }

    /// The node sets a hub's arcs lead to: its hold plus one more cell.
    fn hub_members(&self, id: &Id) -> Vec<Vec<u16>> {
        let c = self.cells.len();
        let others = id.cells(self.fingers, c);
        (0..c as u16)
            .filter(|cell| !others.contains(cell))
            .map(|cell| {
                let mut member = others.clone();
                let at = member.partition_point(|&x| x < cell);
                member.insert(at, cell);
                member
            })
            .collect()
    }

    /// Evaluates, in parallel, everything the arcs of `ids` into nodes not
    /// `settled` need: the nodes they lead to, then their displacement and
    /// finger-motion tests and the holds of their hubs. Results are kept
    /// until [`Self::arcs_of`] takes them, so preparing nodes ahead of their
    /// expansion changes only when the work is done, never its outcome.
    fn prepare(&mut self, ids: &[Id], settled: &dyn Fn(u32) -> bool) -> Result<()> {
        let (n, c) = (self.fingers, self.cells.len());
        let mut wanted: Vec<SetKey> = Vec::new();
        let mut lists = Vec::with_capacity(ids.len());
        for id in ids {
            let set = id.cells(n, c);
            if id.is_hub() {
                for member in self.hub_members(id) {
                    wanted.push((id.state, id.point, graph::cells_code(&member, c)));
                }
                lists.push(Vec::new());
                continue;
            }
            let list = self.neighbours(id, &set);
            for nb in &list {
                match nb {
                    Neighbour::Displace { to, .. } => wanted.push((id.state, *to, id.cells)),
                    Neighbour::Move { head, .. } => {
                        wanted.push((id.state, id.point, graph::cells_code(head, c)))
                    }
                    Neighbour::Transition { state, to } => wanted.push((*state, *to, id.cells)),
                    Neighbour::Lift { .. } => {}
                }
            }
            lists.push(list);
        }
        self.evaluate(wanted)?;

        let mut tests: Vec<ArcKey> = Vec::new();
        let mut moves: Vec<MoveKey> = Vec::new();
        let mut holds: Vec<SetKey> = Vec::new();
        for (id, list) in ids.iter().zip(&lists) {
            for nb in list {
                match nb {
                    Neighbour::Displace { to, key } => {
                        let target = Id { point: *to, ..*id };
                        if !self.tests.contains_key(key)
                            && self.usable_key(&(id.state, *to, id.cells)).is_some()
                            && !self.settled_id(&target, settled)
                        {
                            tests.push(*key);
                        }
                    }
                    Neighbour::Move { head, key } => {
                        let target = Id::node(id.state, id.point, head, c);
                        if !self.moves.contains_key(key)
                            && self
                                .usable_key(&(id.state, id.point, target.cells))
                                .is_some()
                            && !self.settled_id(&target, settled)
                        {
                            moves.push(*key);
                        }
                    }
                    Neighbour::Lift { hold, .. } => {
                        // A hub's identity needs its hold's free space, so
                        // every hold is solved (an unsolved hold has no
                        // settled hub).
                        if !self.holds.contains_key(hold) {
                            holds.push(*hold);
                        }
                    }
                    Neighbour::Transition { .. } => {}
                }
            }
        }
        tests.sort_unstable();
        tests.dedup();
        moves.sort_unstable();
        moves.dedup();
        holds.sort_unstable();
        holds.dedup();
        if tests.is_empty() && moves.is_empty() && holds.is_empty() {
            return Ok(());
        }
        if self.progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let (world, settings, cells, poses, solver, states) = (
            self.world,
            self.settings,
            self.cells,
            self.poses,
            self.solver,
            self.states,
        );
        let (sets, values) = (&self.sets, &self.values);
        let tested: Vec<graph::ArcTest> = tests
            .par_iter()
            .map(|&(s, lower, axis, code, forward)| {
                let state = &states[s as usize];
                let upper = state
                    .neighbour(lower as usize, axis, true)
                    .expect("tested arcs have a neighbour");
                let sorted = Id::decode(code, n, c);
                let forces = |p: u32| -> &[Real] {
                    let slot = sets[&(s, p, code)] as usize;
                    &values[slot + 1..slot + 1 + n]
                };
                let ends = ArcEnds {
                    a: &poses[s as usize][lower as usize],
                    b: &poses[s as usize][upper],
                    cells: &sorted,
                    forces_a: forces(lower),
                    forces_b: forces(upper as u32),
                };
                graph::test_arc_between(
                    world,
                    state,
                    settings,
                    cells,
                    &ends,
                    axis,
                    Some(forward),
                    solver,
                )
            })
            .collect();
        let moved: Vec<graph::FingerMoveTest> = moves
            .par_iter()
            .map(|&(s, p, code, from, to)| {
                let set = Id::decode(code, n, c);
                let k = set
                    .iter()
                    .position(|&x| x == from)
                    .expect("the moving finger");
                graph::test_finger_move(
                    world,
                    settings,
                    cells,
                    &poses[s as usize][p as usize],
                    &set,
                    k,
                    to,
                    solver,
                )
            })
            .collect();
        let margins: Vec<Real> = holds
            .par_iter()
            .map(|&(s, p, code)| {
                let others = Id::decode(code, n - 1, c);
                graph::hold_margin(world, &poses[s as usize][p as usize], &others, solver)
            })
            .collect();
        self.counts.arc_lps += tested.iter().map(|t| t.lp_solves).sum::<u64>();
        self.counts.arc_lps += moved.iter().map(|t| t.lp_solves).sum::<u64>();
        self.counts.hold_lps += holds.len() as u64;
        self.tests.extend(tests.into_iter().zip(tested));
        self.moves.extend(moves.into_iter().zip(moved));
        // The free space about the object once per lattice point, then each
        // hold above d_min's with its fingers.
        let d_min = settings.d_min;
        let mut points: Vec<(u16, u32)> = holds
            .iter()
            .zip(&margins)
            .filter(|&(_, &d)| d > d_min)
            .map(|(&(s, p, _), _)| (s, p))
            .filter(|k| !self.at_points.contains_key(k))
            .collect();
        points.dedup();
        let curves = &self.curves;
        let spaces: Vec<travel::Travel> = points
            .par_iter()
            .map(|&(s, p)| graph::pose_travel(world, curves, &poses[s as usize][p as usize]))
            .collect();
        for (k, space) in points.into_iter().zip(spaces) {
            self.counts.arcs.travel_searches += u64::from(space.searched());
            self.at_points.insert(k, space);
        }
        let at_points = &self.at_points;
        let labels: Vec<Option<Vec<u16>>> = holds
            .par_iter()
            .zip(&margins)
            .map(|(&(s, p, code), &d)| {
                (d > d_min).then(|| {
                    let others = Id::decode(code, n - 1, c);
                    let sample = &poses[s as usize][p as usize];
                    graph::hold_travel(world, curves, &at_points[&(s, p)], sample, &others)
                        .labels()
                        .to_vec()
                })
            })
            .collect();
        for ((key, d), labels) in holds.into_iter().zip(margins).zip(labels) {
            self.holds.insert(key, d);
            if let Some(labels) = labels {
                self.parts.insert(key, labels);
            }
        }
        Ok(())
    }

    /// The arcs out of `id` into nodes not `settled`, from what
    /// [`Self::prepare`] evaluated; the node's tests are dropped once used.
    fn arcs_of(&mut self, id: &Id, settled: &dyn Fn(u32) -> bool) -> Vec<Successor> {
        let (n, c) = (self.fingers, self.cells.len());
        let half = self.settings.regrasp_cost.map_or(0.0, |x| x / 2.0);
        let d_min = self.settings.d_min;
        let mut succ = Vec::new();
        if id.is_hub() {
            let parts = self.parts[&(id.state, id.point, id.cells)].clone();
            let others = id.cells(n, c);
            let mut refused = 0;
            for member in self.hub_members(id) {
                let to = Id::node(id.state, id.point, &member, c);
                if self.usable_key(&(id.state, id.point, to.cells)).is_none() {
                    continue;
                }
                let cell = member
                    .iter()
                    .copied()
                    .find(|x| !others.contains(x))
                    .expect("a member holds one cell more than its hub");
                if parts[cell as usize] != id.part {
                    refused += u64::from(parts[cell as usize] != travel::UNREACHABLE);
                    continue;
                }
                if self.settled_id(&to, settled) {
                    continue;
                }
                let to = self.handle(to);
                self.counts.arcs.regrasp += 1;
                succ.push(Successor {
                    to,
                    cost: half,
                    kind: ArcKind::Regrasp,
                });
            }
            if refused > 0 {
                *self.counts.travel_refused.entry(id.state).or_insert(0) += refused;
                self.counts.arcs.travel_refused += refused;
            }
            return succ;
        }
        let set = id.cells(n, c);
        for nb in self.neighbours(id, &set) {
            match nb {
                Neighbour::Displace { to, key } => {
                    let Some(test) = self.tests.remove(&key) else {
                        continue;
                    };
                    let target = Id { point: to, ..*id };
                    if self.settled_id(&target, settled) {
                        continue;
                    }
                    let forward = key.4;
                    let cost = if forward { test.forward } else { test.backward };
                    if let Some(cost) = cost {
                        let to = self.handle(target);
                        self.counts.arcs.displace += 1;
                        succ.push(Successor {
                            to,
                            cost,
                            kind: ArcKind::Displace {
                                axis: key.2,
                                forward,
                                sliding: test.sliding,
                            },
                        });
                    }
                }
                Neighbour::Move { head, key } => {
                    let Some(test) = self.moves.remove(&key) else {
                        continue;
                    };
                    let target = Id::node(id.state, id.point, &head, c);
                    let Some((motion, cost)) = test.motion else {
                        continue;
                    };
                    if self.settled_id(&target, settled) {
                        continue;
                    }
                    let to = self.handle(target);
                    let kind = motion.arc_kind();
                    match kind {
                        ArcKind::FingerSlide => self.counts.arcs.finger_slide += 1,
                        _ => self.counts.arcs.finger_roll += 1,
                    }
                    succ.push(Successor { to, cost, kind });
                }
                Neighbour::Lift { hub, hold, cell } => {
                    if self.holds[&hold] <= d_min {
                        continue;
                    }
                    let part = self.parts[&hold][cell as usize];
                    let hub = Id { part, ..hub };
                    if part == travel::UNREACHABLE || self.settled_id(&hub, settled) {
                        continue;
                    }
                    let fresh = !self.handles.contains_key(&hub);
                    let to = self.handle(hub);
                    self.counts.arcs.regrasp_groups += u64::from(fresh);
                    self.counts.arcs.regrasp += 1;
                    succ.push(Successor {
                        to,
                        cost: half,
                        kind: ArcKind::Regrasp,
                    });
                }
                Neighbour::Transition { state, to } => {
                    let target = Id::node(state, to, &set, c);
                    if self.usable_key(&(state, to, id.cells)).is_none()
                        || self.settled_id(&target, settled)
                    {
                        continue;
                    }
                    let to = self.handle(target);
                    self.counts.arcs.transition += 1;
                    *self
                        .counts
                        .transitions
                        .entry((id.state, state))
                        .or_insert(0) += 1;
                    succ.push(Successor {
                        to,
                        cost: 0.0,
                        kind: ArcKind::Transition,
                    });
                }
            }
        }
        succ
    }
}

impl Expand for LazyGraph<'_> {
    fn len(&self) -> usize {
        self.ids.len()
    }

    fn id(&self, n: u32) -> Id {
        self.ids[n as usize]
    }

    fn is_goal(&self, n: u32) -> bool {
        let id = self.ids[n as usize];
        id.hub == 0
            && self.goal_points.contains(&(id.state, id.point))
            && self.goal_cells.is_none_or(|c| id.cells == c)
    }

    fn prefetch(&mut self, upcoming: &[u32], settled: &dyn Fn(u32) -> bool) -> Result<()> {
        let ids: Vec<Id> = upcoming.iter().map(|&h| self.ids[h as usize]).collect();
        self.prepare(&ids, settled)
    }

    fn expand(
        &mut self,
        batch: &[u32],
        settled: &dyn Fn(u32) -> bool,
    ) -> Result<Vec<Vec<Successor>>> {
        let ids: Vec<Id> = batch.iter().map(|&h| self.ids[h as usize]).collect();
        self.counts.expanded += batch.len() as u64;
        self.prepare(&ids, settled)?;
        let held = self.heap_bytes();
        if held > self.settings.max_memory {
            return Err(crate::error::SceneError::new(
                "planner.max_memory",
                format!(
                    "the search holds {} after {} nodes expanded ({} finger sets evaluated), over the budget of {}; coarsen the lattice, raise the budget, or set planner.time_limit",
                    lattice::bytes(held),
                    self.counts.expanded,
                    self.counts.sets,
                    lattice::bytes(self.settings.max_memory)
                ),
            )
            .into());
        }
        Ok(ids.iter().map(|id| self.arcs_of(id, settled)).collect())
    }
}
