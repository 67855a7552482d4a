//! Lattice points of different states with one pose: the transitions
//! between states (section 6), and the start's and goal's lattice points.

use std::collections::BTreeMap;

use crate::contact::ContactState;
use crate::lattice::PoseSample;
use crate::math::{Pose, Real};
use crate::world::World;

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
