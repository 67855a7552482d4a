//! The manipulation-feasibility graph: displacement and regrasp arcs within a
//! state (section 5.3) and transitions between states (section 6).
//!
//! Entry point: [`build_graph`]. Node indices `0..V` are the valid nodes of
//! [`Nodes`]; indices from `V` on are regrasp hubs.
//!
//! Costs follow section 7.1: an arc whose end has d ≤ d_min is left out
//! (infinite cost); a displacement arc costs c_disp = Σ_j |f_j| |Δp_j| (eq. 11)
//! and a regrasp X_regr (eq. 12).
//!
//! **Displacement cost.** c_disp integrates |f_j| |dp_j| along the arc by the
//! trapezoidal rule over its sample points: f_j is finger j's force by the force
//! rule (see [`crate::stability`]) at each sample point under the arc's own
//! motion (sliding contacts included), and Δp_j the world distance finger j's
//! contact point moves between consecutive samples.
//!
//! **Regrasps through hubs.** Every node of a regrasp group (same state, pose and
//! other fingers; finger j anywhere) may reach every other one at cost X_regr.
//! Instead of a clique, each member has an arc to the group's hub and back, each
//! costing X_regr / 2: memory grows linearly with the nodes, and a regrasp path
//! costs exactly X_regr.

use std::collections::BTreeMap;

use rayon::prelude::*;

use crate::contact::{self, Axis, ContactState, FingerPoint, PlacedFinger, travel};
use crate::error::{Error, Result};
use crate::lattice::{PoseSample, Sampling};
use crate::math::{Pose, Real, Vector};
use crate::plan::ArcStats;
use crate::progress::Progress;
use crate::scene::PlannerSettings;
use crate::stability::{Contact, CountingSolver, Mode};
use crate::world::World;

/// What an arc does, kept with it so that a path is reported without testing
/// its arcs again.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArcKind {
    /// The object moves one lattice step along `axis` with the fingers fixed
    /// on it: towards the next lattice value when `forward`, else the previous.
    Displace {
        /// The coordinate that changes.
        axis: Axis,
        /// Whether the coordinate's lattice index grows.
        forward: bool,
        /// Whether an environment contact slides on the way.
        sliding: bool,
    },
    /// Into or out of a regrasp hub (X_regr / 2 each way).
    Regrasp,
    /// A change of contact state at an unchanged configuration.
    Transition,
    /// One finger slides over the object to an adjacent cell of its edge
    /// while the object and the other fingers stay.
    FingerSlide,
    /// One finger rolls without slipping to an adjacent cell (over a vertex
    /// where the cells lie on two edges) while the object and the other
    /// fingers stay.
    FingerRoll,
    /// From the search's virtual start, or into its virtual goal.
    Endpoint,
}

/// A directed arc of the manipulation-feasibility graph.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arc {
    /// Tail node.
    pub from: u32,
    /// Head node.
    pub to: u32,
    /// Its cost (eq. 11-12).
    pub cost: Real,
    /// What it does.
    pub kind: ArcKind,
}

impl Arc {
    fn new(from: u32, to: u32, cost: Real, kind: ArcKind) -> Self {
        Self {
            from,
            to,
            cost,
            kind,
        }
    }
}

/// A regrasp hub: the group of nodes among which one finger moves while
/// the others hold the object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hub {
    /// The state of the group.
    pub state: u16,
    /// Its lattice point.
    pub pose: u32,
    /// The other fingers' cells, in increasing order, as base-C digits (see
    /// [`cells_code`]).
    pub others: u64,
    /// The margin d with that finger removed (> d_min).
    pub d_hold: Real,
    /// The group's part of the free space the finger travels in: the least
    /// cell of its members (see [`crate::contact::travel`]).
    pub part: u16,
}

/// The graph's arcs, before the search adds its virtual start and goal.
#[derive(Clone, Debug, Default)]
pub struct Arcs {
    /// Every arc, in a deterministic order.
    pub arcs: Vec<Arc>,
    /// Regrasp hubs; hub `h` is graph node `V + h`.
    pub hubs: Vec<Hub>,
    /// Counts by kind.
    pub counts: ArcStats,
    /// LPs solved while building arcs.
    pub lp_solves: u64,
    /// Directed transition arcs per (from state, to state), in state order.
    pub transitions: BTreeMap<(u16, u16), u64>,
    /// Regrasps refused for finger travel per state (see
    /// [`crate::plan::StateStats::travel_refused`]).
    pub travel_refused: BTreeMap<u16, u64>,
}

/// An upper bound on the bytes that [`build_graph`] and the search add per
/// valid node, for `fingers` fingers and `states` - 1 transition partners
/// per lattice point (see [`transition_partners`]), and with
/// `finger_moves` when fingers slide or roll. A node has
/// at most two displacement arcs per axis (one pair with each lattice
/// neighbour it tests), two regrasp arcs per finger, one hub per finger, and
/// transition arcs to each other state (taken twice, for poses repeated
/// within a state). Vectors that grow by doubling count twice, and once
/// more for the copy while they move; maps count twice their entries.
pub fn bytes_per_node(fingers: usize, states: usize, finger_moves: bool) -> u64 {
    use std::mem::size_of;
    let n = fingers as u64;
    let other_states = states.saturating_sub(1) as u64;
    let heap = crate::lattice::heap;
    let arc = size_of::<Arc>() as u64;
    let displace = 4;
    let regrasp = 2 * n;
    let transition = 2 * other_states;
    // A finger that slides or rolls moves to either neighbouring cell.
    let moves = if finger_moves { 2 * n } else { 0 };
    let arcs = displace + regrasp + transition + moves;
    let usable = 1;
    let tests = 2 * size_of::<Result<Vec<(Axis, ArcTest)>>>() as u64
        + heap(2 * size_of::<(Axis, ArcTest)>() as u64);
    let arc_list = 3 * arcs * arc + 2 * (regrasp + transition) * arc;
    let group_key = size_of::<((u16, u32, u8, Vec<u16>), Vec<u32>)>() as u64;
    let groups = n * (2 * group_key + heap(2 * n) + 2 * 4);
    let holds = n * (2 * size_of::<(u16, u32, Vec<u16>)>() as u64 + heap(2 * n));
    let margins = n * (size_of::<Result<Real>>() + size_of::<Real>()) as u64;
    let hubs = 2 * n * size_of::<Hub>() as u64;
    let keyed = 2 * size_of::<((i64, i64, i64), &[u16], u16, u32)>() as u64;
    // The search: its edge list and compressed graph (a row offset per node,
    // a column and a weight per arc), a heap entry per arc and a score and a
    // predecessor per node, hubs included.
    let edge = size_of::<(u32, u32, (Real, ArcKind))>() as u64;
    let weight = size_of::<(Real, ArcKind)>() as u64 + 4;
    let graph_nodes = 1 + n;
    let search = arcs * (edge + weight + 2 * 24) + graph_nodes * (8 + 2 * 2 * 24);
    usable + tests + arc_list + groups + holds + margins + hubs + keyed + search
}

/// Poses closer than this, relative to the scene's length scale (the object's
/// size; angles weigh as size × radians), are the same configuration: for
/// transitions between states and for the start and goal.
pub const POSE_TOLERANCE: Real = 1e-6;

/// Whether two poses are one configuration within [`POSE_TOLERANCE`] × `scale`.
pub fn same_pose(a: &Pose, b: &Pose, scale: Real) -> bool {
    crate::states::same_pose(a, b, scale, POSE_TOLERANCE * scale)
}

/// Every lattice point's pose with its state, sorted by x: a pose's matches
/// within a tolerance then lie in a window of the list.
fn lattice_poses(world: &World, states: &[ContactState]) -> Vec<(Pose, usize)> {
    lattice_points_by_x(world, states)
        .into_iter()
        .map(|(p, s, _)| (p, s))
        .collect()
}

/// [`lattice_poses`] with each point's index in its state's lattice.
fn lattice_points_by_x(world: &World, states: &[ContactState]) -> Vec<(Pose, usize, usize)> {
    let mut poses: Vec<(Pose, usize, usize)> = states
        .iter()
        .enumerate()
        .flat_map(|(s, st)| {
            st.lattice()
                .points()
                .iter()
                .enumerate()
                .filter_map(move |(i, q)| st.pose(world.object(), q).map(|p| (p, s, i)))
        })
        .collect();
    poses.sort_unstable_by(|a, b| a.0.position.x.total_cmp(&b.0.position.x));
    poses
}

/// For each state and each of its lattice points, how many lattice points of
/// other states share its pose (within [`POSE_TOLERANCE`]): a node there has
/// at most that many transition partners with its finger cells.
pub fn transition_partner_counts(world: &World, states: &[ContactState]) -> Vec<Vec<u32>> {
    let scale = world.length_scale();
    let tol = POSE_TOLERANCE * scale;
    let poses = lattice_points_by_x(world, states);
    let mut out: Vec<Vec<u32>> = states
        .iter()
        .map(|st| vec![0; st.lattice().points().len()])
        .collect();
    for (k, (p, s, i)) in poses.iter().enumerate() {
        let mut count = 0;
        for (q, t, _) in poses[k + 1..].iter() {
            if q.position.x - p.position.x > tol {
                break;
            }
            count += u32::from(t != s && same_pose(p, q, scale));
        }
        for (q, t, _) in poses[..k].iter().rev() {
            if p.position.x - q.position.x > tol {
                break;
            }
            count += u32::from(t != s && same_pose(p, q, scale));
        }
        out[*s][*i] = count;
    }
    out
}

/// The most lattice points of other states that share one lattice point's
/// pose (within [`POSE_TOLERANCE`]): a node has at most this many transition
/// partners with its finger cells. From the lattices' poses alone.
pub fn transition_partners(world: &World, states: &[ContactState]) -> usize {
    transition_partner_counts(world, states)
        .iter()
        .flatten()
        .copied()
        .max()
        .unwrap_or(0) as usize
}

/// Two states whose lattices come close but do not meet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NearMiss {
    /// One state.
    pub a: usize,
    /// The other.
    pub b: usize,
    /// The closest pose of `a`'s lattice to one of `b`'s.
    pub pose_a: Pose,
    /// That pose of `b`'s lattice.
    pub pose_b: Pose,
    /// Their distance (position plus size × angle).
    pub distance: Real,
}

/// Every pair of states that shares no lattice pose (within
/// [`POSE_TOLERANCE`]) but has two within 100 × that tolerance: a
/// transition that rounding has most likely killed. The closest such
/// pair of poses per pair of states, in state order.
pub fn near_misses(world: &World, states: &[ContactState]) -> Vec<NearMiss> {
    let scale = world.length_scale();
    let tol = POSE_TOLERANCE * scale;
    let far = 100.0 * tol;
    let poses = lattice_poses(world, states);
    let distance = |a: &Pose, b: &Pose| {
        let dt = (a.theta_deg - b.theta_deg + 180.0).rem_euclid(360.0) - 180.0;
        (a.position - b.position).length() + scale * dt.to_radians().abs()
    };
    let mut meets = BTreeMap::new();
    let mut closest: BTreeMap<(usize, usize), NearMiss> = BTreeMap::new();
    for (k, (p, s)) in poses.iter().enumerate() {
        for (q, t) in &poses[k + 1..] {
            if q.position.x - p.position.x > far {
                break;
            }
            if s == t {
                continue;
            }
            let key = ((*s).min(*t), (*s).max(*t));
            if same_pose(p, q, scale) {
                meets.insert(key, ());
                continue;
            }
            let d = distance(p, q);
            if d <= far && closest.get(&key).is_none_or(|m| d < m.distance) {
                let (pa, pb) = if *s < *t { (*p, *q) } else { (*q, *p) };
                closest.insert(
                    key,
                    NearMiss {
                        a: key.0,
                        b: key.1,
                        pose_a: pa,
                        pose_b: pb,
                        distance: d,
                    },
                );
            }
        }
    }
    closest
        .into_iter()
        .filter(|(key, _)| !meets.contains_key(key))
        .map(|(_, m)| m)
        .collect()
}

/// Builds every arc of the manipulation-feasibility graph.
pub fn build_graph(
    world: &World,
    states: &[ContactState],
    settings: &PlannerSettings,
    cells: &[FingerPoint],
    sampling: &Sampling,
    solver: &CountingSolver,
    progress: &dyn Progress,
) -> Result<Arcs> {
    let nodes = &sampling.nodes;
    let d_min = settings.d_min;
    let usable: Vec<bool> = nodes.d.iter().map(|&d| d > d_min).collect();

    progress.start("arcs", nodes.len() as u64);
    let tests: Vec<Result<Vec<(Axis, ArcTest)>>> = (0..nodes.len())
        .into_par_iter()
        .map(|i| {
            if progress.cancelled() {
                return Err(Error::Cancelled);
            }
            let out = if usable[i] {
                displacement_tests(world, states, settings, cells, sampling, &usable, i, solver)
            } else {
                Vec::new()
            };
            progress.advance(1);
            Ok(out)
        })
        .collect();
    progress.finish();
    let tests: Vec<Vec<(Axis, ArcTest)>> = tests.into_iter().collect::<Result<_>>()?;
    let mut lp_solves: u64 = tests.iter().flatten().map(|(_, t)| t.lp_solves).sum();
    let mut arcs = Vec::new();
    for i in (0..nodes.len()).filter(|&i| usable[i]) {
        let s = nodes.state[i] as usize;
        let p = nodes.pose[i] as usize;
        for (axis, test) in &tests[i] {
            let q = states[s]
                .neighbour(p, *axis, true)
                .expect("tested arcs have a neighbour");
            let j = nodes
                .find(s, q, nodes.cells_of(i), cells.len())
                .expect("and so does its neighbour");
            let kind = |forward| ArcKind::Displace {
                axis: *axis,
                forward,
                sliding: test.sliding,
            };
            if let Some(c) = test.forward {
                arcs.push(Arc::new(i as u32, j as u32, c, kind(true)));
            }
            if let Some(c) = test.backward {
                arcs.push(Arc::new(j as u32, i as u32, c, kind(false)));
            }
        }
    }
    let mut counts = ArcStats {
        displace: arcs.len() as u64,
        ..Default::default()
    };

    if world.fingers.moves() {
        let (moves, lps) =
            finger_move_arcs(world, settings, cells, sampling, &usable, solver, progress)?;
        lp_solves += lps;
        counts.finger_slide = moves
            .iter()
            .filter(|a| a.kind == ArcKind::FingerSlide)
            .count() as u64;
        counts.finger_roll = moves.len() as u64 - counts.finger_slide;
        arcs.extend(moves);
    }

    let (hubs, regrasp, lps, travel) =
        regrasp_arcs(world, settings, cells, sampling, &usable, solver, progress)?;
    lp_solves += lps;
    counts.regrasp = regrasp.len() as u64;
    counts.regrasp_groups = hubs.len() as u64;
    counts.travel_refused = travel.refused.values().sum();
    counts.travel_searches = travel.searches;
    arcs.extend(regrasp);

    let index = PoseIndex::new(&sampling.poses, world.length_scale());
    let transitions = transition_arcs(sampling, &index, &usable, cells.len());
    counts.transition = transitions.len() as u64;
    let mut per_pair = BTreeMap::new();
    for a in &transitions {
        let pair = (nodes.state[a.from as usize], nodes.state[a.to as usize]);
        *per_pair.entry(pair).or_insert(0) += 1;
    }
    arcs.extend(transitions);

    Ok(Arcs {
        arcs,
        hubs,
        counts,
        lp_solves,
        transitions: per_pair,
        travel_refused: travel.refused,
    })
}

/// Tests the displacement arcs from node `i` to its forward lattice neighbour
/// along each axis (both directions, each on its own where a contact slides).
#[allow(clippy::too_many_arguments)]
fn displacement_tests(
    world: &World,
    states: &[ContactState],
    settings: &PlannerSettings,
    cells: &[FingerPoint],
    sampling: &Sampling,
    usable: &[bool],
    i: usize,
    solver: &CountingSolver,
) -> Vec<(Axis, ArcTest)> {
    let nodes = &sampling.nodes;
    let s = nodes.state[i] as usize;
    let state = &states[s];
    let p = nodes.pose[i] as usize;
    state
        .axes()
        .into_iter()
        .filter_map(|axis| {
            let q = state.neighbour(p, axis, true)?;
            let j = nodes.find(s, q, nodes.cells_of(i), cells.len())?;
            usable[j].then(|| {
                let test = test_arc(world, state, settings, cells, sampling, i, j, axis, solver);
                (axis, test)
            })
        })
        .collect()
}

/// The outcome of testing one displacement arc.
#[derive(Clone, Debug, PartialEq)]
pub struct ArcTest {
    /// c_disp from the first node to the second, if feasible.
    pub forward: Option<Real>,
    /// c_disp from the second node to the first, if feasible.
    pub backward: Option<Real>,
    /// Whether any environment contact slides along the arc.
    pub sliding: bool,
    /// LPs solved.
    pub lp_solves: u64,
}

/// One sample point of an arc.
struct ArcPoint {
    pose: Pose,
    fingers: Vec<PlacedFinger>,
    /// Environment contacts under the forward motion.
    contacts: Vec<Contact>,
}

/// Tests the displacement arc between nodes `a` and `b`, lattice neighbours
/// along `axis` (b one step forward), at its end points and `arc_samples`
/// interior points: geometry must hold and d > d_min under the motion.
#[allow(clippy::too_many_arguments)]
pub fn test_arc(
    world: &World,
    state: &ContactState,
    settings: &PlannerSettings,
    cells: &[FingerPoint],
    sampling: &Sampling,
    a: usize,
    b: usize,
    axis: Axis,
    solver: &CountingSolver,
) -> ArcTest {
    let nodes = &sampling.nodes;
    let s = nodes.state[a] as usize;
    let ends = ArcEnds {
        a: &sampling.poses[s][nodes.pose[a] as usize],
        b: &sampling.poses[s][nodes.pose[b] as usize],
        cells: nodes.cells_of(a),
        forces_a: nodes.forces_of(a),
        forces_b: nodes.forces_of(b),
    };
    test_arc_between(world, state, settings, cells, &ends, axis, None, solver)
}

/// The two ends of a displacement arc: their lattice points, the fingers'
/// cells (one labelling, the same at both ends) and each end's static finger
/// force magnitudes in that labelling.
#[derive(Clone, Copy, Debug)]
pub struct ArcEnds<'a> {
    /// The first end's lattice point.
    pub a: &'a PoseSample,
    /// The second end's, one step forward along the arc's axis.
    pub b: &'a PoseSample,
    /// The finger cells.
    pub cells: &'a [u16],
    /// |f_j| at the first end.
    pub forces_a: &'a [Real],
    /// |f_j| at the second end.
    pub forces_b: &'a [Real],
}

/// [`test_arc`] on the ends' data rather than node indices, for a graph that
/// evaluates its nodes only when it needs them. With `only = Some(forward)`
/// just that direction is tested where a contact slides (the other is left
/// `None`); where nothing slides, one test serves both.
#[allow(clippy::too_many_arguments)]
pub fn test_arc_between(
    world: &World,
    state: &ContactState,
    settings: &PlannerSettings,
    cells: &[FingerPoint],
    ends: &ArcEnds,
    axis: Axis,
    only: Option<bool>,
    solver: &CountingSolver,
) -> ArcTest {
    let object = &world.object;
    let d_min = settings.d_min;
    let fail = |lp_solves| ArcTest {
        forward: None,
        backward: None,
        sliding: false,
        lp_solves,
    };
    let pa: &PoseSample = ends.a;
    let pb: &PoseSample = ends.b;
    // The arc's length along its axis, signed (b lies one step forward).
    let step = pb.coords.get(axis) - pa.coords.get(axis);
    let m = settings.arc_samples;
    let finger_cells = ends.cells;
    // Fingers enter LPs and sums in increasing cell order, as in node
    // sampling, so that relabelled grasps get bit-identical results.
    let mut order: Vec<usize> = (0..finger_cells.len()).collect();
    order.sort_unstable_by_key(|&j| finger_cells[j]);

    let mut points = Vec::with_capacity(m + 2);
    for k in 0..m + 2 {
        let t = k as Real / (m + 1) as Real;
        let coords = pa.coords.lerp(&pb.coords, t);
        let Some(pose) = state.pose(object, &coords) else {
            return fail(0);
        };
        let twist = state.twist(object, &coords, &pose, axis).scaled(step);
        let Ok(contacts) = state.environment_contacts(world, &pose, Some(&twist)) else {
            return fail(0);
        };
        let fingers: Vec<PlacedFinger> = finger_cells
            .iter()
            .map(|&c| cells[c as usize].placed(&pose, world.fingers.radius))
            .collect();
        if k > 0 && k < m + 1 && contact::check_geometry(world, &pose, &fingers).is_err() {
            return fail(0);
        }
        points.push(ArcPoint {
            pose,
            fingers,
            contacts,
        });
    }
    let sliding = points
        .iter()
        .any(|p| p.contacts.iter().any(|c| c.mode != Mode::Stick));
    let mut lp_solves = 0;
    let mut run = |flip: bool| -> Option<Real> {
        let mut magnitudes = Vec::with_capacity(points.len());
        for (k, p) in points.iter().enumerate() {
            let stick = p.contacts.iter().all(|c| c.mode == Mode::Stick);
            let end = if k == 0 {
                Some(ends.forces_a)
            } else if k == m + 1 {
                Some(ends.forces_b)
            } else {
                None
            };
            if let (Some(forces), true) = (end, stick) {
                // The same LP as the node's own: reuse it.
                magnitudes.push(forces.to_vec());
                continue;
            }
            let mut contacts: Vec<Contact> = p
                .contacts
                .iter()
                .map(|c| match (c.mode, flip) {
                    (Mode::Slide { sigma }, true) => Contact {
                        mode: Mode::Slide { sigma: -sigma },
                        ..*c
                    },
                    _ => *c,
                })
                .collect();
            let env = contacts.len();
            contacts.extend(order.iter().map(|&j| p.fingers[j].contact(&world.fingers)));
            lp_solves += 1;
            let margin = solver.margin_under(&contacts, env, &p.pose, &world.uncertainty, true);
            if margin.value() <= d_min {
                return None;
            }
            let mut by_label = vec![0.0; order.len()];
            for (&j, f) in order.iter().zip(&margin.forces[env..]) {
                by_label[j] = f.length();
            }
            magnitudes.push(by_label);
        }
        let mut cost = 0.0;
        for k in 0..points.len() - 1 {
            for &j in &order {
                let dp = (points[k + 1].fingers[j].point - points[k].fingers[j].point).length();
                cost += 0.5 * (magnitudes[k][j] + magnitudes[k + 1][j]) * dp;
            }
        }
        Some(cost)
    };
    let (forward, backward) = match (sliding, only) {
        (false, _) => {
            let both = run(false);
            (both, both)
        }
        (true, None) => (run(false), run(true)),
        (true, Some(true)) => (run(false), None),
        (true, Some(false)) => (None, run(true)),
    };
    ArcTest {
        forward,
        backward,
        sliding,
        lp_solves,
    }
}

/// The finger motion arcs of every usable node.
fn finger_move_arcs(
    world: &World,
    settings: &PlannerSettings,
    cells: &[FingerPoint],
    sampling: &Sampling,
    usable: &[bool],
    solver: &CountingSolver,
    progress: &dyn Progress,
) -> Result<(Vec<Arc>, u64)> {
    let nodes = &sampling.nodes;
    let c = cells.len();
    progress.start("finger moves", nodes.len() as u64);
    type Tested = Vec<(u32, FingerMotion, Real)>;
    let tests: Vec<Result<(Tested, u64)>> = (0..nodes.len())
        .into_par_iter()
        .map(|i| {
            if progress.cancelled() {
                return Err(Error::Cancelled);
            }
            let set = nodes.cells_of(i);
            let mut out = Vec::new();
            let mut lps = 0;
            if usable[i] {
                let (s, p) = (nodes.state[i] as usize, nodes.pose[i] as usize);
                let sample = &sampling.poses[s][p];
                for (k, to, head) in finger_moves(set, c) {
                    if !nodes.find(s, p, &head, c).is_some_and(|j| usable[j]) {
                        continue;
                    }
                    let t = test_finger_move(world, settings, cells, sample, set, k, to, solver);
                    lps += t.lp_solves;
                    if let Some((motion, cost)) = t.motion {
                        let j = nodes.find(s, p, &head, c).expect("tested above");
                        out.push((j as u32, motion, cost));
                    }
                }
            }
            progress.advance(1);
            Ok((out, lps))
        })
        .collect();
    progress.finish();
    let tests: Vec<(Tested, u64)> = tests.into_iter().collect::<Result<_>>()?;
    let lp_solves = tests.iter().map(|t| t.1).sum();
    let mut arcs = Vec::new();
    for (i, (tested, _)) in tests.iter().enumerate() {
        for &(j, motion, cost) in tested {
            arcs.push(Arc::new(i as u32, j, cost, motion.arc_kind()));
        }
    }
    Ok((arcs, lp_solves))
}

/// A hold's margin d and, above d_min, each cell's part of its free space.
type HoldTravel = (Real, Option<Vec<u16>>);

/// What the travel test refused while the regrasp arcs were built.
#[derive(Default)]
struct TravelCounts {
    refused: BTreeMap<u16, u64>,
    searches: u64,
}

/// Regrasp groups, their hubs and arcs. The margin with one finger removed
/// depends only on the pose and the other fingers' cells, so it is solved
/// once per such hold; so is the free space the lifted finger travels in
/// ([`crate::contact::travel`]), whose connected parts split the group: a
/// hub per part, joining the members whose moving finger's cell lies in it.
fn regrasp_arcs(
    world: &World,
    settings: &PlannerSettings,
    cells: &[FingerPoint],
    sampling: &Sampling,
    usable: &[bool],
    solver: &CountingSolver,
    progress: &dyn Progress,
) -> Result<(Vec<Hub>, Vec<Arc>, u64, TravelCounts)> {
    let cell_count = cells.len();
    let nodes = &sampling.nodes;
    let n = nodes.fingers;
    let v = nodes.len();
    // Group key: (state, pose, the other fingers' cells in increasing
    // order): the hold that remains when one finger lifts.
    let mut groups: BTreeMap<(u16, u32, Vec<u16>), Vec<u32>> = BTreeMap::new();
    for i in (0..v).filter(|&i| usable[i]) {
        let cells = nodes.cells_of(i);
        for j in 0..n {
            let mut others = cells.to_vec();
            others.remove(j);
            groups
                .entry((nodes.state[i], nodes.pose[i], others))
                .or_default()
                .push(i as u32);
        }
    }
    groups.retain(|_, members| members.len() >= 2);
    let holds: Vec<(u16, u32, Vec<u16>)> = groups.keys().cloned().collect();
    let curves = travel::TravelCurves::of_world(world, cells);
    let searches = std::sync::atomic::AtomicU64::new(0);
    progress.start("regrasps", holds.len() as u64);
    // By lattice point: the free space about the object is found once per
    // point, then each hold's with its fingers.
    let by_point: Vec<&[(u16, u32, Vec<u16>)]> =
        holds.chunk_by(|a, b| (a.0, a.1) == (b.0, b.1)).collect();
    let margins: Vec<Result<Vec<HoldTravel>>> = by_point
        .par_iter()
        .map(|chunk| {
            if progress.cancelled() {
                return Err(Error::Cancelled);
            }
            let (s, p) = (chunk[0].0, chunk[0].1);
            let sample = &sampling.poses[s as usize][p as usize];
            let mut at_point: Option<travel::Travel> = None;
            let out = chunk
                .iter()
                .map(|(_, _, others)| {
                    let margin = hold_margin(world, sample, others, solver);
                    let labels = (margin > settings.d_min).then(|| {
                        let space =
                            at_point.get_or_insert_with(|| pose_travel(world, &curves, sample));
                        hold_travel(world, &curves, space, sample, others)
                            .labels()
                            .to_vec()
                    });
                    (margin, labels)
                })
                .collect();
            if at_point.as_ref().is_some_and(|t| t.searched()) {
                searches.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            progress.advance(chunk.len() as u64);
            Ok(out)
        })
        .collect();
    progress.finish();
    let margins: Vec<HoldTravel> = margins
        .into_iter()
        .collect::<Result<Vec<_>>>()?
        .into_iter()
        .flatten()
        .collect();
    let lp_solves = holds.len() as u64;
    let mut counts = TravelCounts {
        searches: searches.into_inner(),
        ..Default::default()
    };

    // Without X_regr, regrasp arcs cost no c_disp; the search counts them.
    let half = settings.regrasp_cost.map_or(0.0, |x| x / 2.0);
    let mut hubs = Vec::new();
    let mut arcs = Vec::new();
    for (((s, p, others), members), (d_hold, labels)) in groups.into_iter().zip(margins) {
        if d_hold <= settings.d_min {
            continue;
        }
        let labels = labels.expect("a hold above d_min has its space");
        // The members by part, in order of their least cell.
        let mut parts: BTreeMap<u16, Vec<u32>> = BTreeMap::new();
        for &m in &members {
            let moving = nodes
                .cells_of(m as usize)
                .iter()
                .copied()
                .find(|c| !others.contains(c))
                .expect("a member holds one cell more than its hold");
            parts.entry(labels[moving as usize]).or_default().push(m);
        }
        let reachable = members.len() as u64
            - parts
                .get(&travel::UNREACHABLE)
                .map_or(0, |m| m.len() as u64);
        for (part, inside) in parts {
            if part == travel::UNREACHABLE {
                continue;
            }
            let refused = reachable - inside.len() as u64;
            if refused > 0 {
                *counts.refused.entry(s).or_insert(0) += refused;
            }
            // A part of one member still has its hub, as the lazy graph
            // reaches it: the searches expand the same nodes.
            let hub = (v + hubs.len()) as u32;
            hubs.push(Hub {
                state: s,
                pose: p,
                others: cells_code(&others, cell_count),
                d_hold,
                part,
            });
            for m in inside {
                arcs.push(Arc::new(m, hub, half, ArcKind::Regrasp));
                arcs.push(Arc::new(hub, m, half, ArcKind::Regrasp));
            }
        }
    }
    Ok((hubs, arcs, lp_solves, counts))
}

/// The free space about the object at lattice point `sample`, before any
/// finger is placed: one per lattice point.
pub fn pose_travel(
    world: &World,
    curves: &travel::TravelCurves,
    sample: &PoseSample,
) -> travel::Travel {
    let pose = sample.pose.as_ref().expect("nodes have valid poses");
    travel::Travel::at_pose(curves, world, pose)
}

/// The free space of a regrasp group's finger at lattice point `sample`
/// (its [`pose_travel`] `at_point`) with the other fingers at `others`
/// (their cells): one per hold, whichever finger moves.
pub fn hold_travel(
    world: &World,
    curves: &travel::TravelCurves,
    at_point: &travel::Travel,
    sample: &PoseSample,
    others: &[u16],
) -> travel::Travel {
    let pose = sample.pose.as_ref().expect("nodes have valid poses");
    let placed: Vec<PlacedFinger> = others
        .iter()
        .map(|&c| sample.fingers[c as usize].expect("nodes have valid fingers"))
        .collect();
    at_point.with_fingers(curves, world, pose, &placed)
}

/// Zero-cost arcs both ways between nodes of different states with the same
/// pose and finger cells: an instant of contact-state transition.
fn transition_arcs(
    sampling: &Sampling,
    index: &PoseIndex,
    usable: &[bool],
    cell_count: usize,
) -> Vec<Arc> {
    let nodes = &sampling.nodes;
    let mut arcs = Vec::new();
    for i in (0..nodes.len()).filter(|&i| usable[i]) {
        let (s, p) = (nodes.state[i], nodes.pose[i]);
        for (t, q) in index.partners(s, p) {
            if let Some(j) = nodes.find(t as usize, q as usize, nodes.cells_of(i), cell_count)
                && usable[j]
            {
                arcs.push(Arc::new(i as u32, j as u32, 0.0, ArcKind::Transition));
            }
        }
    }
    arcs.sort_unstable_by_key(|a| (a.from, a.to));
    arcs
}

/// The margin d of the hold that remains at lattice point `sample` with the
/// fingers at `others` (in increasing cell order) alone: a regrasp group's
/// hold, solved once per group.
pub fn hold_margin(
    world: &World,
    sample: &PoseSample,
    others: &[u16],
    solver: &CountingSolver,
) -> Real {
    let pose = sample.pose.as_ref().expect("nodes have valid poses");
    let mut contacts = sample.contacts.clone();
    for &c in others {
        let f = sample.fingers[c as usize]
            .as_ref()
            .expect("nodes have valid fingers");
        contacts.push(f.contact(&world.fingers));
    }
    let env = sample.contacts.len();
    solver
        .margin_under(&contacts, env, pose, &world.uncertainty, false)
        .value()
}

/// Finger cells as the digits of a base-`cell_count` number, the first
/// finger most significant: ordered as the cell lists are.
pub fn cells_code(cells: &[u16], cell_count: usize) -> u64 {
    cells
        .iter()
        .fold(0u64, |k, &c| k * cell_count as u64 + c as u64)
}

/// Every lattice point's pose, for finding the points of other states with
/// the same pose within [`POSE_TOLERANCE`] × the scene's scale: transition
/// partners, and the start's and goal's lattice points.
#[derive(Clone, Debug)]
pub struct PoseIndex {
    /// (x, pose, state, lattice point) of every lattice point with a valid
    /// pose, sorted by x.
    entries: Vec<(Real, Pose, u16, u32)>,
    /// Per state and lattice point, its partners' range in `partners`.
    slot: Vec<Vec<(u32, u32)>>,
    /// Partners (state, point), each point's in (state, point) order.
    partners: Vec<(u16, u32)>,
    scale: Real,
}

impl PoseIndex {
    /// Indexes every state's lattice points (`poses[s][p]`); poses match
    /// within [`POSE_TOLERANCE`] of `scale` (see [`same_pose`]).
    pub fn new(poses: &[Vec<PoseSample>], scale: Real) -> Self {
        let mut entries: Vec<(Real, Pose, u16, u32)> = poses
            .iter()
            .enumerate()
            .flat_map(|(s, points)| {
                points.iter().enumerate().filter_map(move |(p, sample)| {
                    let pose = sample.pose.as_ref().ok()?;
                    Some((pose.position.x, *pose, s as u16, p as u32))
                })
            })
            .collect();
        entries.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then((a.2, a.3).cmp(&(b.2, b.3))));
        let mut slot: Vec<Vec<(u32, u32)>> = poses.iter().map(|p| vec![(0, 0); p.len()]).collect();
        let mut partners = Vec::new();
        let mut found = Vec::new();
        for (k, e) in entries.iter().enumerate() {
            found.clear();
            found.extend(
                Self::near(&entries, k, scale)
                    .filter(|o| o.2 != e.2)
                    .map(|o| (o.2, o.3)),
            );
            found.sort_unstable();
            let start = partners.len() as u32;
            partners.extend_from_slice(&found);
            slot[e.2 as usize][e.3 as usize] = (start, partners.len() as u32);
        }
        Self {
            entries,
            slot,
            partners,
            scale,
        }
    }

    /// The entries other than `k` within the tolerance of entry `k`'s pose.
    fn near(
        entries: &[(Real, Pose, u16, u32)],
        k: usize,
        scale: Real,
    ) -> impl Iterator<Item = &(Real, Pose, u16, u32)> {
        let tol = POSE_TOLERANCE * scale;
        let (x, pose) = (entries[k].0, entries[k].1);
        let lo = entries.partition_point(|e| e.0 < x - tol);
        let hi = entries.partition_point(|e| e.0 <= x + tol);
        entries[lo..hi]
            .iter()
            .enumerate()
            .filter(move |(i, e)| lo + i != k && same_pose(&e.1, &pose, scale))
            .map(|(_, e)| e)
    }

    /// The lattice points (state, point) of other states than `state` with
    /// the pose of lattice point `point` of `state`, in (state, point) order.
    pub fn partners(&self, state: u16, point: u32) -> impl Iterator<Item = (u16, u32)> + '_ {
        let (a, b) = self.slot[state as usize][point as usize];
        self.partners[a as usize..b as usize].iter().copied()
    }

    /// The lattice points (state, point) of every state with pose `pose`, in
    /// (state, point) order.
    pub fn at(&self, pose: &Pose) -> Vec<(u16, u32)> {
        let tol = POSE_TOLERANCE * self.scale;
        let x = pose.position.x;
        let lo = self.entries.partition_point(|e| e.0 < x - tol);
        let hi = self.entries.partition_point(|e| e.0 <= x + tol);
        let mut out: Vec<(u16, u32)> = self.entries[lo..hi]
            .iter()
            .filter(|e| same_pose(&e.1, pose, self.scale))
            .map(|e| (e.2, e.3))
            .collect();
        out.sort_unstable();
        out
    }
}

/// How a finger moves along the object without lifting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FingerMotion {
    /// The disk rolls without slipping: its contact sticks.
    Roll,
    /// The finger slips over the object: its force lies on the friction
    /// cone's edge that opposes the slip.
    Slide,
}

impl FingerMotion {
    /// The arc kind of this motion.
    pub fn arc_kind(self) -> ArcKind {
        match self {
            FingerMotion::Roll => ArcKind::FingerRoll,
            FingerMotion::Slide => ArcKind::FingerSlide,
        }
    }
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
/// adjacent, or when the vertex between them is reflex.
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
    finger_path_between(
        object,
        &cells[from as usize],
        &cells[to as usize],
        forward,
        radius,
        samples,
    )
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

/// The outcome of testing one finger motion arc.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerMoveTest {
    /// The cheaper feasible motion and its cost (eq. 11 on the moving
    /// finger), if any is.
    pub motion: Option<(FingerMotion, Real)>,
    /// LPs solved.
    pub lp_solves: u64,
}

/// σ of a finger sliding from `a` to `b` (world points) on a contact with
/// inward normal `inward`: friction on the object drags it along the
/// finger's slip, so σ is the sign of the slip along the local x axis.
pub fn slide_sigma(inward: Vector, a: Vector, b: Vector) -> Real {
    crate::math::right_of(inward).dot(b - a).signum()
}

/// The finger labelled `k` placed at each point of `path` (object frame) at
/// the object's `pose`, or `None` where the geometry fails at one of them:
/// the disk against the environment and `max_gap`, and against the other
/// fingers `others` (label, placed). The points [`test_finger_move`]
/// checks, and [`crate::certify`] with it.
pub fn place_finger_path(
    world: &World,
    pose: &Pose,
    k: usize,
    path: &[FingerPathPoint],
    others: &[(usize, PlacedFinger)],
) -> Option<Vec<PlacedFinger>> {
    let rotation = pose.rotation();
    let mut placed = Vec::with_capacity(path.len());
    for p in path {
        let point = pose.transform_point(p.point);
        let outward = rotation.apply(p.outward);
        let f = PlacedFinger {
            point,
            center: point + outward * world.fingers.radius,
            inward: -outward,
        };
        if contact::check_finger(world, pose, k, &f).is_err()
            || others
                .iter()
                .any(|(l, g)| contact::check_finger_pair(world, (*l, g), (k, &f)).is_err())
        {
            return None;
        }
        placed.push(f);
    }
    Some(placed)
}

/// Tests the arc on which the finger at cell `set[k]` of the finger set
/// `set` (increasing cells) at lattice point `sample` moves to the adjacent
/// cell `to`, the object and the other fingers still: shared by both graph
/// modes. Each motion the scene allows is tried (a slide only along one
/// edge, a roll over a vertex too): the geometry (the moving disk against
/// the environment and the other disks, `max_gap`) and d > d_min must hold
/// at both ends and at the path's interior points ([`finger_path`]), the
/// moving finger sliding on its cone's edge against the slip or sticking as
/// it rolls, every other contact sticking. The cost is ∫ |f| |dp| of the
/// moving finger along its contact point's path (eq. 11), by the
/// trapezoidal rule; the cheaper feasible motion is kept, a roll on a tie.
/// The reverse arc is a test of its own.
#[allow(clippy::too_many_arguments)]
pub fn test_finger_move(
    world: &World,
    settings: &PlannerSettings,
    cells: &[FingerPoint],
    sample: &PoseSample,
    set: &[u16],
    k: usize,
    to: u16,
    solver: &CountingSolver,
) -> FingerMoveTest {
    let fingers = &world.fingers;
    let none = FingerMoveTest {
        motion: None,
        lp_solves: 0,
    };
    let Ok(pose) = &sample.pose else {
        return none;
    };
    let from = set[k];
    let Some(path) = finger_path(
        &world.object,
        cells,
        from,
        to,
        fingers.radius,
        settings.arc_samples,
    ) else {
        return none;
    };
    let same_edge = cells[from as usize].edge == cells[to as usize].edge;
    let mut motions = Vec::new();
    if fingers.roll {
        motions.push(FingerMotion::Roll);
    }
    if fingers.slide && same_edge {
        motions.push(FingerMotion::Slide);
    }
    if motions.is_empty() {
        return none;
    }
    let others: Vec<(usize, PlacedFinger)> = set
        .iter()
        .enumerate()
        .filter(|&(l, _)| l != k)
        .map(|(l, &c)| {
            let placed = sample.fingers[c as usize].expect("node fingers are placed");
            (l, placed)
        })
        .collect();
    let Some(placed) = place_finger_path(world, pose, k, &path, &others) else {
        return none;
    };
    let sigma = slide_sigma(
        placed[0].inward,
        placed[0].point,
        placed[placed.len() - 1].point,
    );
    let env = sample.contacts.len();
    let mut lp_solves = 0;
    let mut best: Option<(FingerMotion, Real)> = None;
    'motion: for motion in motions {
        let mut magnitudes = Vec::with_capacity(placed.len());
        for f in &placed {
            let mut contacts = sample.contacts.clone();
            for (l, &c) in set.iter().enumerate() {
                if l == k {
                    let mut contact = f.contact(fingers);
                    if motion == FingerMotion::Slide {
                        contact.mode = Mode::Slide { sigma };
                    }
                    contacts.push(contact);
                } else {
                    let g = sample.fingers[c as usize].expect("node fingers are placed");
                    contacts.push(g.contact(fingers));
                }
            }
            lp_solves += 1;
            let margin = solver.margin_under(&contacts, env, pose, &world.uncertainty, true);
            if margin.value() <= settings.d_min {
                continue 'motion;
            }
            magnitudes.push(margin.forces[env + k].length());
        }
        let mut cost = 0.0;
        for w in 0..placed.len() - 1 {
            let dp = (placed[w + 1].point - placed[w].point).length();
            cost += 0.5 * (magnitudes[w] + magnitudes[w + 1]) * dp;
        }
        if best.is_none_or(|(_, c)| cost < c) {
            best = Some((motion, cost));
        }
    }
    FingerMoveTest {
        motion: best,
        lp_solves,
    }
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
