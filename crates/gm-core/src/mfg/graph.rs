//! The graph's one enumeration of a node's arcs, and their evaluation: a
//! node's geometry and LP run when they are first needed, its arcs when it is
//! expanded (or, in the eager mode, when [`crate::mfg::eager`] asks), and a
//! regrasp group's hold margin the first time the group is reached.
//!
//! [`Graph`] implements [`Expand`] by evaluating what the search asks for:
//! the lazy mode. The arcs of a node are listed by `neighbours` and tested by
//! [`checker`]'s functions ([`checker::test_arc_between`],
//! [`checker::test_finger_move`], [`checker::hold_margin`]); the same list
//! says what to evaluate before an expansion and which arcs come out of it,
//! so the two cannot disagree, in either mode.
//!
//! **Work in batches.** The search hands over every frontier node whose cost
//! ties at once. The nodes their arcs lead to, the arcs and the hold margins
//! they need are collected, deduplicated and sorted, evaluated in parallel
//! with rayon, and used in that order: the result does not depend on the
//! number of threads.
//!
//! **What is stored.** Each evaluated finger set once for all its
//! labellings: a slot in a `SetIndex` (a map entry in the lazy mode, four
//! bytes of a dense array in the eager mode, which evaluates every set),
//! with d, the finger forces and a handle where it is a node; each hold
//! solved, with its cells' parts of the free space where it is above d_min;
//! and the identity of each node and hub handed to the search.

use std::collections::{BTreeMap, HashMap, HashSet};

use rayon::prelude::*;

use crate::contact::{Axis, ContactState, FingerPoint, SweepShapes, finger, travel};
use crate::error::{Error, Result};
use crate::lattice::{self, Outcomes, PoseSample, for_each_set};
use crate::math::Real;
use crate::mfg::checker::{self, ArcEnds};
use crate::mfg::sets::{Fx, SetIndex, SetKey};
use crate::mfg::{ArcKind, ArcStats, Expand, GraphSettings, Id, PoseIndex, Successor, cells_code};
use crate::progress::Progress;
use crate::stability::CountingSolver;
use crate::world::World;

/// A finger set's d and forces where it is a node, and whether an LP ran.
type Evaluated = (Option<(Real, Vec<Real>)>, bool);

/// The slot of an evaluated finger set that is no node.
const NOT_A_NODE: u32 = u32::MAX - 1;

/// A valid set's handle before it is handed out.
const NO_HANDLE: u32 = u32::MAX;

/// The slot of a solved hold whose d ≤ d_min.
const HOLD_TOO_WEAK: u32 = u32::MAX - 1;

/// What the graph evaluated and handed out, for the plan's statistics.
#[non_exhaustive]
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Counts {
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
    pub arcs: ArcStats,
    /// Directed transition arcs handed to the search, per (from, to) state.
    pub transitions: BTreeMap<(u16, u16), u64>,
    /// Nodes and hubs expanded.
    pub expanded: u64,
    /// Regrasps refused for finger travel per state (see
    /// [`crate::plan::StateStats::travel_refused`]).
    pub travel_refused: BTreeMap<u16, u64>,
}

/// The manipulation-feasibility graph, evaluated as the search reaches it.
pub struct Graph<'a> {
    world: &'a World,
    states: &'a [ContactState],
    settings: GraphSettings,
    cells: &'a [FingerPoint],
    poses: &'a [Vec<PoseSample>],
    index: &'a PoseIndex,
    solver: &'a CountingSolver,
    progress: &'a dyn Progress,
    fingers: usize,
    /// Each evaluated finger set: where its d and finger forces start in
    /// `values`, or [`NOT_A_NODE`] (geometry fails, or d ≤ 0).
    sets: SetIndex,
    /// d then |f_j| per finger (in increasing cell order) of each valid set.
    values: Vec<Real>,
    /// Each solved hold (state, point, sorted remaining cells): where its
    /// cells' parts of the free space are in `parts`, or [`HOLD_TOO_WEAK`].
    holds: SetIndex,
    /// The finger travel curves and, for each hold above d_min, each cell's
    /// part of the free space ([`travel::Travel::labels`]), C per hold.
    curves: travel::TravelCurves,
    parts: Vec<u16>,
    /// The world's shapes for the swept check of displacement arcs.
    shapes: SweepShapes,
    /// The free space about the object at each lattice point a hold needed.
    at_points: HashMap<(u16, u32), travel::Travel, Fx>,
    /// Displacement tests evaluated and not yet taken by an expansion.
    tests: HashMap<ArcKey, checker::ArcTest, Fx>,
    /// Finger-motion tests evaluated and not yet taken by an expansion.
    moves: HashMap<MoveKey, checker::FingerMoveTest, Fx>,
    /// Handles: their identities and the reverse map.
    ids: Vec<Id>,
    /// The handle of each valid set, in the order of `values`, or
    /// [`NO_HANDLE`]; the handles of hubs.
    node_handles: Vec<u32>,
    hub_handles: HashMap<Id, u32, Fx>,
    /// Lattice points (state, point) at the goal pose.
    goal_points: HashSet<(u16, u32), Fx>,
    /// Whether a displacement test serves both of its arcs (eager), or only
    /// the one an expansion needs (lazy: the other end is settled by then).
    both_ways: bool,
    /// Whether every finger set at every lattice point is evaluated.
    complete: bool,
    /// The goal's finger cells ([`cells_code`]), when they are given.
    goal_cells: Option<u64>,
    /// What was done.
    pub counts: Counts,
}

impl<'a> Graph<'a> {
    /// A graph over the sampled lattice points `poses` (`poses[s][p]`), with
    /// no node evaluated yet.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        world: &'a World,
        states: &'a [ContactState],
        settings: GraphSettings,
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
            sets: SetIndex::default(),
            values: Vec::new(),
            holds: SetIndex::default(),
            curves: travel::TravelCurves::of_world(world, cells),
            parts: Vec::new(),
            shapes: SweepShapes::of_world(world),
            at_points: HashMap::default(),
            tests: HashMap::default(),
            moves: HashMap::default(),
            ids: Vec::new(),
            node_handles: Vec::new(),
            hub_handles: HashMap::default(),
            goal_points: HashSet::default(),
            both_ways: false,
            complete: false,
            goal_cells: None,
            counts: Counts {
                valid: vec![0; states.len()],
                ..Default::default()
            },
        }
    }

    /// Makes each displacement test serve both of its arcs, for a graph
    /// whose every node is expanded.
    pub(crate) fn test_both_ways(&mut self) {
        self.both_ways = true;
    }

    /// Records that every finger set at every lattice point is evaluated.
    pub(crate) fn set_complete(&mut self) {
        self.complete = true;
    }

    /// Keeps the finger sets and the holds in dense arrays from now on, for
    /// a graph that evaluates every one of them ([`SetIndex::make_dense`]).
    pub(crate) fn index_densely(&mut self) -> Result<()> {
        let points: Vec<usize> = self.poses.iter().map(Vec::len).collect();
        let (n, c) = (self.fingers, self.cells.len());
        self.sets.make_dense(&points, c, n)?;
        self.holds.make_dense(&points, c, n.saturating_sub(1))
    }

    /// The settings the graph was made with.
    pub fn settings(&self) -> &GraphSettings {
        &self.settings
    }

    /// The progress the graph reports to.
    pub(crate) fn progress(&self) -> &dyn Progress {
        self.progress
    }

    /// Every lattice point (state, point), in order.
    pub(crate) fn points(&self) -> Vec<(u16, u32)> {
        self.poses
            .iter()
            .enumerate()
            .flat_map(|(s, p)| (0..p.len() as u32).map(move |p| (s as u16, p)))
            .collect()
    }

    /// Fingers N.
    pub fn fingers(&self) -> usize {
        self.fingers
    }

    /// Finger cells C.
    pub fn cell_count(&self) -> usize {
        self.cells.len()
    }

    /// Marks the lattice points `points` as the goal's, with the finger
    /// cells `cells` (increasing) only when given (`goal.fingers`).
    pub fn set_goal(&mut self, points: &[(u16, u32)], cells: Option<&[u16]>) {
        self.goal_points = points.iter().copied().collect();
        self.goal_cells = cells.map(|c| cells_code(c, self.cells.len()));
    }

    /// Evaluates every finger set at `points` and returns the nodes there
    /// as (identity, d), in identity order.
    pub fn nodes_at(&mut self, points: &[(u16, u32)]) -> Result<Vec<(Id, Real)>> {
        let n = self.fingers;
        let c = self.cells.len();
        // A set with a finger that penetrates the environment fails its
        // geometry before any LP. Where the index is dense (the eager mode
        // samples every set once) such sets are only counted, and their
        // slots stay unseen, which reads as invalid; in a map they are
        // entered as evaluated and invalid. The rest are evaluated in
        // parallel.
        let mut keys = Vec::new();
        let mut failed = 0;
        let dense = self.sets.is_dense();
        let mut set = vec![0u16; n];
        for &(s, p) in points {
            let sample = &self.poses[s as usize][p as usize];
            let placed: Vec<u16> = (0..c as u16)
                .filter(|&k| sample.pose.is_ok() && sample.fingers[k as usize].is_some())
                .collect();
            if dense {
                // Before `set_complete` each lattice point comes here once
                // (the eager sampling), so the sets it skips are counted once.
                if !self.complete {
                    failed += lattice::binomial(c, n) - lattice::binomial(placed.len(), n);
                }
                for_each_set(n, placed.len(), |at| {
                    for (x, &k) in set.iter_mut().zip(at) {
                        *x = placed[k as usize];
                    }
                    keys.push((s, p, cells_code(&set, c)));
                });
                continue;
            }
            for_each_set(n, c, |set| {
                let key = (s, p, cells_code(set, c));
                if set.iter().all(|k| placed.binary_search(k).is_ok()) {
                    keys.push(key);
                } else if !self.sets.contains(&key) {
                    self.sets.insert(key, NOT_A_NODE);
                    failed += 1;
                }
            });
        }
        self.counts.sets += failed;
        self.progress.advance(failed);
        self.evaluate(&keys)?;
        let mut out = Vec::new();
        for key in keys {
            if let Some(d) = self.valid(&key).map(|v| v[0]) {
                let (s, p, code) = key;
                out.push((Id::node(s, p, &Id::decode(code, n, c), c), d));
            }
        }
        out.sort_by_key(|a| a.0);
        Ok(out)
    }

    /// The handle of `id`, handed out on first use.
    pub fn handle(&mut self, id: Id) -> u32 {
        if let Some(h) = self.handle_of(&id) {
            return h;
        }
        let h = self.ids.len() as u32;
        self.ids.push(id);
        if id.is_hub() {
            self.hub_handles.insert(id, h);
        } else {
            let valid = self
                .valid_index(&id)
                .expect("a node with a handle is valid");
            self.node_handles[valid] = h;
        }
        h
    }

    /// The travel parts of the hold `key` (state, lattice point, the cells
    /// code of the fingers that stay) as the graph evaluated it: the part of
    /// each cell, `Some(None)` where the hold itself does not hold (d ≤
    /// d_min), `None` where it was never evaluated.
    pub(crate) fn travel_parts(&self, key: &SetKey) -> Option<Option<&[u16]>> {
        let slot = self.holds.get(key)?;
        let c = self.cells.len();
        Some(
            (slot != HOLD_TOO_WEAK)
                .then(|| &self.parts[slot as usize * c..(slot as usize + 1) * c]),
        )
    }

    /// The handle of `id`, if it has one.
    fn handle_of(&self, id: &Id) -> Option<u32> {
        if id.is_hub() {
            return self.hub_handles.get(id).copied();
        }
        let h = self.node_handles[self.valid_index(id)?];
        (h != NO_HANDLE).then_some(h)
    }

    /// The position of node `id` among the valid sets evaluated, if it is one.
    fn valid_index(&self, id: &Id) -> Option<usize> {
        let slot = self.sets.get(&(id.state, id.point, id.cells))?;
        (slot != NOT_A_NODE).then(|| slot as usize / (1 + self.fingers))
    }

    /// Bytes held by the maps and vectors of the graph (entries at their
    /// sizes, maps at their capacity plus a control byte per slot).
    pub fn heap_bytes(&self) -> u64 {
        use std::mem::size_of;
        let map = |cap: usize, entry: usize| (cap * (entry + 1)) as u64;
        self.sets.heap_bytes()
            + (self.values.capacity() * size_of::<Real>()) as u64
            + self.holds.heap_bytes()
            + (self.parts.capacity() * size_of::<u16>()) as u64
            + map(
                self.tests.capacity(),
                size_of::<(ArcKey, checker::ArcTest)>(),
            )
            + map(
                self.moves.capacity(),
                size_of::<(MoveKey, checker::FingerMoveTest)>(),
            )
            + (self.node_handles.capacity() * size_of::<u32>()) as u64
            + map(self.hub_handles.capacity(), size_of::<(Id, u32)>())
            + (self.ids.capacity() * size_of::<Id>()) as u64
    }

    /// Evaluates the finger sets of `keys` not evaluated yet, in parallel.
    fn evaluate(&mut self, keys: &[SetKey]) -> Result<()> {
        let mut keys: Vec<SetKey> = keys
            .iter()
            .filter(|k| !self.sets.contains(k))
            .copied()
            .collect();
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
            .map_init(
                || vec![0usize; n],
                |chosen, &(s, p, code)| {
                    let sample = &poses[s as usize][p as usize];
                    let Ok(pose) = &sample.pose else {
                        return (None, false);
                    };
                    Id::decode_into(code, c, chosen);
                    let mut out = Outcomes::default();
                    let found =
                        lattice::evaluate_set(world, sample, pose, chosen, solver, &mut out);
                    let solved = out.geometry_faults() == 0;
                    (found, solved)
                },
            )
            .collect();
        let labellings: u64 = (1..=n as u64).product();
        let d_min = self.settings.d_min;
        self.sets.reserve(keys.len());
        for (key, (d, solved)) in keys.iter().zip(results) {
            self.counts.sets += 1;
            self.counts.node_lps += u64::from(solved);
            let mut slot = NOT_A_NODE;
            if let Some((d, forces)) = d {
                self.counts.valid[key.0 as usize] += labellings;
                if d > d_min {
                    self.counts.usable += labellings;
                }
                slot = self.values.len() as u32;
                self.values.push(d);
                self.values.extend_from_slice(&forces);
                self.node_handles.push(NO_HANDLE);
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
        let slot = self.sets.get(key)?;
        (slot != NOT_A_NODE).then(|| &self.values[slot as usize..slot as usize + 1 + self.fingers])
    }

    /// Where the parts of the solved hold `key` start in `parts`, if its
    /// d > d_min.
    fn hold_parts(&self, key: &SetKey) -> Option<usize> {
        let slot = self.holds.get(key).expect("a solved hold");
        (slot != HOLD_TOO_WEAK).then(|| slot as usize * self.cells.len())
    }

    fn settled_id(&self, id: &Id, settled: &dyn Fn(u32) -> bool) -> bool {
        if self.both_ways {
            // Every node is expanded with nothing settled.
            return false;
        }
        self.handle_of(id).is_some_and(settled)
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

/// An arc to test: (state, lower lattice point, axis, sorted cells' code,
/// direction); the upper end is one step forward.
type ArcKey = (u16, u32, Axis, u64, bool);

/// A finger motion to test: (state, lattice point, the tail's sorted cells'
/// code, the moving finger's cell, its new cell).
type MoveKey = (u16, u32, u64, u16, u16);

/// A node's arcs, as [`Graph`] enumerates them: what each arc of a
/// node needs evaluated, and the arc itself once it is.
///
/// One enumeration serves the preparation of a batch (what to evaluate) and
/// the arcs handed to the search, so the two cannot disagree.
pub(crate) enum Neighbour {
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

impl Graph<'_> {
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
            for (k, to, head) in finger::finger_moves(set, c) {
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

    /// The node sets a hub's arcs lead to, its hold plus one more cell: that
    /// cell and the set's code, in cell order.
    fn hub_members(&self, id: &Id) -> Vec<(u16, u64)> {
        let c = self.cells.len();
        let others = id.cells(self.fingers, c);
        let mut member = Vec::with_capacity(others.len() + 1);
        (0..c as u16)
            .filter(|cell| !others.contains(cell))
            .map(|cell| {
                member.clear();
                member.extend_from_slice(&others);
                let at = member.partition_point(|&x| x < cell);
                member.insert(at, cell);
                (cell, cells_code(&member, c))
            })
            .collect()
    }

    /// Evaluates, in parallel, everything the arcs of `ids` into nodes not
    /// `settled` need: the nodes they lead to, then their displacement and
    /// finger-motion tests and the holds of their hubs. Results are kept
    /// until [`Self::arcs_of`] takes them, so preparing nodes ahead of their
    /// expansion changes only when the work is done, never its outcome.
    pub(crate) fn prepare(
        &mut self,
        ids: &[Id],
        settled: &dyn Fn(u32) -> bool,
    ) -> Result<Vec<Vec<Neighbour>>> {
        let (n, c) = (self.fingers, self.cells.len());
        let mut wanted: Vec<SetKey> = Vec::new();
        let mut lists = Vec::with_capacity(ids.len());
        for id in ids {
            if id.is_hub() {
                if !self.complete {
                    for (_, code) in self.hub_members(id) {
                        wanted.push((id.state, id.point, code));
                    }
                }
                lists.push(Vec::new());
                continue;
            }
            let list = self.neighbours(id, &id.cells(n, c));
            if self.complete {
                lists.push(list);
                continue;
            }
            for nb in &list {
                match nb {
                    Neighbour::Displace { to, .. } => wanted.push((id.state, *to, id.cells)),
                    Neighbour::Move { head, .. } => {
                        wanted.push((id.state, id.point, cells_code(head, c)))
                    }
                    Neighbour::Transition { state, to } => wanted.push((*state, *to, id.cells)),
                    Neighbour::Lift { .. } => {}
                }
            }
            lists.push(list);
        }
        if !self.complete {
            self.evaluate(&wanted)?;
        }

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
                            let (s, lower, axis, code, forward) = *key;
                            tests.push((s, lower, axis, code, forward || self.both_ways));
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
                        if !self.holds.contains(hold) {
                            holds.push(*hold);
                        }
                    }
                    Neighbour::Transition { .. } => {}
                }
            }
        }
        tests.par_sort_unstable();
        tests.dedup();
        moves.par_sort_unstable();
        moves.dedup();
        holds.par_sort_unstable();
        holds.dedup();
        if tests.is_empty() && moves.is_empty() && holds.is_empty() {
            return Ok(lists);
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
        let (sets, values, both_ways) = (&self.sets, &self.values, self.both_ways);
        let shapes = &self.shapes;
        let tested: Vec<checker::ArcTest> = tests
            .par_iter()
            .map(|&(s, lower, axis, code, forward)| {
                let state = &states[s as usize];
                let upper = state
                    .neighbour(lower as usize, axis, true)
                    .expect("tested arcs have a neighbour");
                let sorted = Id::decode(code, n, c);
                let forces = |p: u32| -> &[Real] {
                    let slot = sets.get(&(s, p, code)).expect("an evaluated end") as usize;
                    &values[slot + 1..slot + 1 + n]
                };
                let ends = ArcEnds {
                    a: &poses[s as usize][lower as usize],
                    b: &poses[s as usize][upper],
                    cells: &sorted,
                    forces_a: forces(lower),
                    forces_b: forces(upper as u32),
                };
                checker::test_arc_between(
                    world,
                    shapes,
                    state,
                    &settings,
                    cells,
                    &ends,
                    axis,
                    (!both_ways).then_some(forward),
                    solver,
                )
            })
            .collect();
        let moved: Vec<checker::FingerMoveTest> = moves
            .par_iter()
            .map(|&(s, p, code, from, to)| {
                let set = Id::decode(code, n, c);
                let k = set
                    .iter()
                    .position(|&x| x == from)
                    .expect("the moving finger");
                checker::test_finger_move(
                    world,
                    &settings,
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
                checker::hold_margin(world, &poses[s as usize][p as usize], &others, solver)
            })
            .collect();
        self.counts.arc_lps += tested.iter().map(|t| t.lp_solves).sum::<u64>();
        self.counts.arc_lps += moved.iter().map(|t| t.lp_solves).sum::<u64>();
        self.counts.hold_lps += holds.len() as u64;
        if both_ways {
            for (&(s, lower, axis, code, _), test) in tests.iter().zip(&tested) {
                self.tests
                    .insert((s, lower, axis, code, false), test.clone());
            }
        }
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
            .map(|&(s, p)| checker::pose_travel(world, curves, &poses[s as usize][p as usize]))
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
                    checker::hold_travel(world, curves, &at_points[&(s, p)], sample, &others)
                        .labels()
                        .to_vec()
                })
            })
            .collect();
        self.holds.reserve(holds.len());
        for (key, labels) in holds.into_iter().zip(labels) {
            let slot = match labels {
                Some(labels) => {
                    debug_assert_eq!(labels.len(), c, "a part per cell");
                    self.parts.extend_from_slice(&labels);
                    (self.parts.len() / c - 1) as u32
                }
                None => HOLD_TOO_WEAK,
            };
            self.holds.insert(key, slot);
        }
        Ok(lists)
    }

    /// The arcs out of `id` into nodes not `settled`, from what
    /// [`Self::prepare`] evaluated and the neighbours it listed for `id`;
    /// the node's tests are dropped once used.
    pub(crate) fn arcs_of(
        &mut self,
        id: &Id,
        neighbours: Vec<Neighbour>,
        settled: &dyn Fn(u32) -> bool,
    ) -> Vec<Successor> {
        let (n, c) = (self.fingers, self.cells.len());
        let half = self.settings.regrasp_cost.map_or(0.0, |x| x / 2.0);
        let mut succ = Vec::new();
        if id.is_hub() {
            let parts = self
                .hold_parts(&(id.state, id.point, id.cells))
                .expect("a hub's hold is above d_min");
            let mut refused = 0;
            for (cell, code) in self.hub_members(id) {
                let to = Id {
                    hub: 0,
                    cells: code,
                    part: 0,
                    ..*id
                };
                if self.usable_key(&(id.state, id.point, code)).is_none() {
                    continue;
                }
                let part = self.parts[parts + cell as usize];
                if part != id.part {
                    refused += u64::from(part != travel::UNREACHABLE);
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
        for nb in neighbours {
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
                    let kind = ArcKind::from(motion);
                    match kind {
                        ArcKind::FingerSlide => self.counts.arcs.finger_slide += 1,
                        _ => self.counts.arcs.finger_roll += 1,
                    }
                    succ.push(Successor { to, cost, kind });
                }
                Neighbour::Lift { hub, hold, cell } => {
                    let Some(parts) = self.hold_parts(&hold) else {
                        continue;
                    };
                    let part = self.parts[parts + cell as usize];
                    let hub = Id { part, ..hub };
                    if part == travel::UNREACHABLE || self.settled_id(&hub, settled) {
                        continue;
                    }
                    let fresh = self.handle_of(&hub).is_none();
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

impl Expand for Graph<'_> {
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
        self.prepare(&ids, settled).map(drop)
    }

    fn expand(
        &mut self,
        batch: &[u32],
        settled: &dyn Fn(u32) -> bool,
    ) -> Result<Vec<Vec<Successor>>> {
        let ids: Vec<Id> = batch.iter().map(|&h| self.ids[h as usize]).collect();
        self.counts.expanded += batch.len() as u64;
        let lists = self.prepare(&ids, settled)?;
        if self.counts.sets > self.settings.max_sets {
            return Err(crate::error::SceneError::new(
                "planner.max_candidates",
                format!(
                    "the search evaluated {} finger sets after {} nodes expanded, more than the budget of {}; coarsen the lattice, raise the budget, or set planner.time_limit",
                    self.counts.sets, self.counts.expanded, self.settings.max_sets
                ),
            )
            .into());
        }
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
        Ok(ids
            .iter()
            .zip(lists)
            .map(|(id, list)| self.arcs_of(id, list, settled))
            .collect())
    }
}
