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
/// Nodes order by (state, lattice point, finger cells); a regrasp hub comes
/// after the nodes of its lattice point, by (moving finger, other fingers'
/// cells).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Id {
    /// The contact state.
    pub state: u16,
    /// The object lattice point within the state.
    pub point: u32,
    /// 0 for a node; j + 1 for the hub where finger j moves.
    pub hub: u8,
    /// The fingers' cells in finger order (a hub's: the other fingers'), as
    /// base-C digits, the first finger most significant ([`graph::cells_code`]).
    pub cells: u64,
    /// A hub's part of the group's free space: the least cell of the moving
    /// finger's that reaches it ([`crate::contact::travel`]); 0 for a node.
    pub part: u16,
}

impl Id {
    /// A node's identity.
    pub fn node(state: u16, point: u32, cells: &[u16], cell_count: usize) -> Self {
        Self {
            state,
            point,
            hub: 0,
            cells: graph::cells_code(cells, cell_count),
            part: 0,
        }
    }

    /// The finger that moves at this hub, if it is one.
    pub fn hub_finger(&self) -> Option<usize> {
        self.hub.checked_sub(1).map(usize::from)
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
    /// Handles: their identities and the reverse map.
    ids: Vec<Id>,
    handles: HashMap<Id, u32, Fx>,
    /// Lattice points (state, point) at the goal pose.
    goal_points: HashSet<(u16, u32), Fx>,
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
            ids: Vec::new(),
            handles: HashMap::default(),
            goal_points: HashSet::default(),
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

    /// Marks the lattice points `points` as the goal's.
    pub fn set_goal(&mut self, points: &[(u16, u32)]) {
        self.goal_points = points.iter().copied().collect();
    }

    /// Evaluates every finger set at `points` and returns the nodes there
    /// (every labelling of each valid set) as (identity, d), in identity order.
    pub fn nodes_at(&mut self, points: &[(u16, u32)]) -> Result<Vec<(Id, Real)>> {
        let n = self.fingers;
        let c = self.cells.len();
        let mut keys = Vec::new();
        for &(s, p) in points {
            for_each_set(n, c, |set| keys.push((s, p, graph::cells_code(set, c))));
        }
        self.evaluate(keys)?;
        let perms = permutations(n);
        let mut out = Vec::new();
        for &(s, p) in points {
            for_each_set(n, c, |set| {
                let key = (s, p, graph::cells_code(set, c));
                if let Some(d) = self.valid(&key).map(|v| v[0]) {
                    for perm in &perms {
                        let labelled: Vec<u16> = perm.iter().map(|&k| set[k]).collect();
                        out.push((Id::node(s, p, &labelled, c), d));
                    }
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
                let centroid = pose.transform_point(world.object.centroid);
                let found =
                    lattice::evaluate_set(world, sample, centroid, &chosen, solver, &mut out);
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

    /// d of the node `(s, p, cells)` (any labelling), if it has been
    /// evaluated and is usable (d > d_min).
    fn usable(&self, s: u16, p: u32, sorted: &[u16]) -> Option<Real> {
        let key = (s, p, graph::cells_code(sorted, self.cells.len()));
        self.valid(&key)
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

/// The hub of node `id` with finger `j` (of its cells `labelled`) lifted,
/// its part still 0, and the key of the hold the other fingers make.
fn hub_and_hold(id: &Id, labelled: &[u16], j: usize, c: usize) -> (Id, SetKey) {
    let mut others = labelled.to_vec();
    others.remove(j);
    let hub = Id {
        state: id.state,
        point: id.point,
        hub: j as u8 + 1,
        cells: graph::cells_code(&others, c),
        part: 0,
    };
    others.sort_unstable();
    (hub, (id.state, id.point, graph::cells_code(&others, c)))
}

/// Sorted copy of `cells`, or `None` where two fingers share a cell (never a
/// node: geometry rejects it).
fn sorted_distinct(cells: &[u16]) -> Option<Vec<u16>> {
    let mut s = cells.to_vec();
    s.sort_unstable();
    s.windows(2).all(|w| w[0] < w[1]).then_some(s)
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

/// All permutations of `0..n`, in lexicographic order.
fn permutations(n: usize) -> Vec<Vec<usize>> {
    if n == 0 {
        return vec![Vec::new()];
    }
    let mut out = Vec::new();
    for first in 0..n {
        for rest in permutations(n - 1) {
            let mut p = vec![first];
            p.extend(rest.into_iter().map(|r| if r >= first { r + 1 } else { r }));
            out.push(p);
        }
    }
    out
}

/// An arc to test: (state, lower lattice point, axis, sorted cells' code,
/// direction); the upper end is one step forward.
type ArcKey = (u16, u32, Axis, u64, bool);

/// A finger motion to test: (state, lattice point, the tail's sorted cells'
/// code, the moving finger's cell, its new cell).
type MoveKey = (u16, u32, u64, u16, u16);

impl Expand for LazyGraph<'_> {
    fn len(&self) -> usize {
        self.ids.len()
    }

    fn id(&self, n: u32) -> Id {
        self.ids[n as usize]
    }

    fn is_goal(&self, n: u32) -> bool {
        let id = self.ids[n as usize];
        id.hub == 0 && self.goal_points.contains(&(id.state, id.point))
    }

    fn expand(
        &mut self,
        batch: &[u32],
        settled: &dyn Fn(u32) -> bool,
    ) -> Result<Vec<Vec<Successor>>> {
        let n = self.fingers;
        let c = self.cells.len();
        let states = self.states;
        let batch_ids: Vec<Id> = batch.iter().map(|&h| self.ids[h as usize]).collect();
        self.counts.expanded += batch.len() as u64;

        // 1. The nodes the batch's arcs lead to.
        let mut wanted: Vec<SetKey> = Vec::new();
        for id in &batch_ids {
            let state = &states[id.state as usize];
            let labelled = Id::decode(id.cells, n - usize::from(id.hub > 0), c);
            match id.hub_finger() {
                None => {
                    let sorted = sorted_distinct(&labelled).expect("nodes have distinct cells");
                    let code = graph::cells_code(&sorted, c);
                    for axis in state.axes() {
                        for forward in [true, false] {
                            if let Some(q) = state.neighbour(id.point as usize, axis, forward) {
                                wanted.push((id.state, q as u32, code));
                            }
                        }
                    }
                    for (t, q) in self.index.partners(id.state, id.point) {
                        wanted.push((t, q, code));
                    }
                    if self.world.fingers().moves() {
                        for (_, _, head) in graph::finger_moves(&sorted, c) {
                            wanted.push((id.state, id.point, graph::cells_code(&head, c)));
                        }
                    }
                }
                Some(j) => {
                    for cell in 0..c as u16 {
                        let mut member = labelled.clone();
                        member.insert(j, cell);
                        if let Some(sorted) = sorted_distinct(&member) {
                            wanted.push((id.state, id.point, graph::cells_code(&sorted, c)));
                        }
                    }
                }
            }
        }
        self.evaluate(wanted)?;

        // 2. The displacement and finger motion arcs to test and the hold
        // margins to solve.
        let mut tests: Vec<ArcKey> = Vec::new();
        let mut moves: Vec<MoveKey> = Vec::new();
        let mut holds: Vec<SetKey> = Vec::new();
        for id in batch_ids.iter().filter(|id| id.hub == 0) {
            let state = &states[id.state as usize];
            let labelled = Id::decode(id.cells, n, c);
            let sorted = sorted_distinct(&labelled).expect("nodes have distinct cells");
            let code = graph::cells_code(&sorted, c);
            for axis in state.axes() {
                for forward in [true, false] {
                    let Some(q) = state.neighbour(id.point as usize, axis, forward) else {
                        continue;
                    };
                    let to = Id::node(id.state, q as u32, &labelled, c);
                    if self.usable(id.state, q as u32, &sorted).is_none()
                        || self.settled_id(&to, settled)
                    {
                        continue;
                    }
                    let lower = if forward { id.point } else { q as u32 };
                    tests.push((id.state, lower, axis, code, forward));
                }
            }
            if self.world.fingers().moves() {
                for (k, to, head) in graph::finger_moves(&sorted, c) {
                    let mut labelled_head = labelled.clone();
                    let f = labelled
                        .iter()
                        .position(|&x| x == sorted[k])
                        .expect("the moving finger");
                    labelled_head[f] = to;
                    let target = Id::node(id.state, id.point, &labelled_head, c);
                    if self.usable(id.state, id.point, &head).is_none()
                        || self.settled_id(&target, settled)
                    {
                        continue;
                    }
                    moves.push((id.state, id.point, code, sorted[k], to));
                }
            }
            for j in 0..n {
                let (_, key) = hub_and_hold(id, &labelled, j, c);
                // A hub exists only once its hold is solved: an unsolved
                // hold has no settled hub.
                if !self.holds.contains_key(&key) {
                    holds.push(key);
                }
            }
        }
        tests.sort_unstable();
        tests.dedup();
        moves.sort_unstable();
        moves.dedup();
        holds.sort_unstable();
        holds.dedup();
        if self.progress.cancelled() {
            return Err(Error::Cancelled);
        }
        let (world, settings, cells, poses, solver) = (
            self.world,
            self.settings,
            self.cells,
            self.poses,
            self.solver,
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
                let (fa, fb) = (forces(lower), forces(upper as u32));
                let ends = ArcEnds {
                    a: &poses[s as usize][lower as usize],
                    b: &poses[s as usize][upper],
                    cells: &sorted,
                    forces_a: fa,
                    forces_b: fb,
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
        self.counts.arc_lps += moved.iter().map(|t| t.lp_solves).sum::<u64>();
        let curves = &self.curves;
        let margins: Vec<Real> = holds
            .par_iter()
            .map(|&(s, p, code)| {
                let others = Id::decode(code, n - 1, c);
                graph::hold_margin(world, &poses[s as usize][p as usize], &others, solver)
            })
            .collect();
        // The free space about the object once per lattice point, then each
        // hold above d_min's with its fingers.
        let mut points: Vec<(u16, u32)> = holds
            .iter()
            .zip(&margins)
            .filter(|&(_, &d)| d > settings.d_min)
            .map(|(&(s, p, _), _)| (s, p))
            .filter(|k| !self.at_points.contains_key(k))
            .collect();
        points.dedup();
        let spaces: Vec<travel::Travel> = points
            .par_iter()
            .map(|&(s, p)| graph::pose_travel(world, curves, &poses[s as usize][p as usize]))
            .collect();
        for (k, space) in points.into_iter().zip(spaces) {
            self.counts.arcs.travel_searches += u64::from(space.searched());
            self.at_points.insert(k, space);
        }
        let at_points = &self.at_points;
        let margins: Vec<(Real, Option<travel::Travel>)> = holds
            .par_iter()
            .zip(margins)
            .map(|(&(s, p, code), d)| {
                let space = (d > settings.d_min).then(|| {
                    let others = Id::decode(code, n - 1, c);
                    let sample = &poses[s as usize][p as usize];
                    graph::hold_travel(world, curves, &at_points[&(s, p)], sample, &others)
                });
                (d, space)
            })
            .collect();
        self.counts.hold_lps += holds.len() as u64;
        self.counts.arc_lps += tested.iter().map(|t| t.lp_solves).sum::<u64>();
        for (key, (d, space)) in holds.into_iter().zip(margins) {
            self.holds.insert(key, d);
            if let Some(space) = space {
                self.parts.insert(key, space.labels().to_vec());
            }
        }

        // 3. The arcs, node by node in the batch's order.
        let half = self.settings.regrasp_cost.map_or(0.0, |x| x / 2.0);
        let d_min = self.settings.d_min;
        let mut out = Vec::with_capacity(batch.len());
        for id in &batch_ids {
            let mut succ = Vec::new();
            let state = &states[id.state as usize];
            match id.hub_finger() {
                None => {
                    let labelled = Id::decode(id.cells, n, c);
                    let sorted = sorted_distinct(&labelled).expect("nodes have distinct cells");
                    let code = graph::cells_code(&sorted, c);
                    for axis in state.axes() {
                        for forward in [true, false] {
                            let Some(q) = state.neighbour(id.point as usize, axis, forward) else {
                                continue;
                            };
                            let lower = if forward { id.point } else { q as u32 };
                            let Ok(k) =
                                tests.binary_search(&(id.state, lower, axis, code, forward))
                            else {
                                continue;
                            };
                            let test = &tested[k];
                            let cost = if forward { test.forward } else { test.backward };
                            if let Some(cost) = cost {
                                let to = self.handle(Id::node(id.state, q as u32, &labelled, c));
                                self.counts.arcs.displace += 1;
                                succ.push(Successor {
                                    to,
                                    cost,
                                    kind: ArcKind::Displace {
                                        axis,
                                        forward,
                                        sliding: test.sliding,
                                    },
                                });
                            }
                        }
                    }
                    for (k, to, _) in graph::finger_moves(&sorted, c) {
                        let key = (id.state, id.point, code, sorted[k], to);
                        let Ok(m) = moves.binary_search(&key) else {
                            continue;
                        };
                        let Some((motion, cost)) = moved[m].motion else {
                            continue;
                        };
                        let mut head = labelled.clone();
                        let f = head
                            .iter()
                            .position(|&x| x == sorted[k])
                            .expect("the moving finger");
                        head[f] = to;
                        let to = self.handle(Id::node(id.state, id.point, &head, c));
                        let kind = motion.arc_kind();
                        match kind {
                            ArcKind::FingerSlide => self.counts.arcs.finger_slide += 1,
                            _ => self.counts.arcs.finger_roll += 1,
                        }
                        succ.push(Successor { to, cost, kind });
                    }
                    for j in 0..n {
                        let (hub, key) = hub_and_hold(id, &labelled, j, c);
                        if self.holds[&key] > d_min {
                            let part = self.parts[&key][labelled[j] as usize];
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
                    }
                    let partners: Vec<(u16, u32)> =
                        self.index.partners(id.state, id.point).collect();
                    for (t, q) in partners {
                        if self.usable(t, q, &sorted).is_some() {
                            let to = Id::node(t, q, &labelled, c);
                            if self.settled_id(&to, settled) {
                                continue;
                            }
                            let to = self.handle(to);
                            self.counts.arcs.transition += 1;
                            *self.counts.transitions.entry((id.state, t)).or_insert(0) += 1;
                            succ.push(Successor {
                                to,
                                cost: 0.0,
                                kind: ArcKind::Transition,
                            });
                        }
                    }
                }
                Some(j) => {
                    let others = Id::decode(id.cells, n - 1, c);
                    let mut hold = others.clone();
                    hold.sort_unstable();
                    let key = (id.state, id.point, graph::cells_code(&hold, c));
                    let parts = self.parts[&key].clone();
                    let mut refused = 0;
                    for cell in 0..c as u16 {
                        let mut member = others.clone();
                        member.insert(j, cell);
                        let Some(sorted) = sorted_distinct(&member) else {
                            continue;
                        };
                        if self.usable(id.state, id.point, &sorted).is_none() {
                            continue;
                        }
                        if parts[cell as usize] != id.part {
                            refused += u64::from(parts[cell as usize] != travel::UNREACHABLE);
                            continue;
                        }
                        let to = Id::node(id.state, id.point, &member, c);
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
                }
            }
            out.push(succ);
        }
        Ok(out)
    }
}
