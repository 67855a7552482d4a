//! Lower bounds on the cost still to come from a node to the goal: the
//! heuristic of the search's A* order (see [`crate::search`]).
//!
//! A bound `h` is *consistent* when h(u) ≤ c(u, v) + h(v) on every arc and
//! h = 0 at every goal node; A* with a consistent bound settles nodes in the
//! order of g + h and returns the least-cost path, exactly as Dijkstra's
//! method does (Hart, Nilsson and Raphael 1968; the proof needs only that
//! costs form an ordered monoid and arcs are non-negative, so it holds for
//! the lexicographic pair (regrasp-hub arcs, Σ c_disp) as for the weighted
//! sum). Below, N is the number of fingers, k = (d_min − δ)(1 − 10⁻⁹) with δ
//! the force rule's tolerance (see [`force_floor`]), S a node's finger cells,
//! p_j(u) finger j's contact point at node u and q_j its point at the goal
//! pose on the same cell.
//!
//! **Load.** Every sample point of a displacement arc (its ends included) or
//! of a finger motion has d > d_min, so every finger presses with a normal
//! force of at least d − δ > d_min − δ there, and |f_j| ≥ k. Its cost
//! Σ_j Σ_w ½(|f_j,w| + |f_j,w+1|) |p_j,w+1 − p_j,w| (the trapezoidal rule of
//! eq. 11) is then at least k Σ_j Σ_w |p_j,w+1 − p_j,w| ≥ k Σ_j |p_j(v) −
//! p_j(u)| by the triangle inequality. Transitions keep pose and cells, and
//! cost 0. Without finger motion a finger keeps its cell until it regrasps,
//! so a_j(u) = |p_j(u) − q_j| changes along an arc by at most what the arc's
//! cost pays for it: h = k Σ_j a_j is consistent over every arc but regrasps.
//! With finger motion the cell may change, and a_j is replaced by the
//! distance to the nearest goal-pose cell point, which is 1-Lipschitz in
//! p_j too.
//!
//! **Regrasps.** Without finger motion only a regrasp changes a cell, and it
//! changes one. A goal node's cells are a usable finger set G at the goal
//! pose, so at least N − m(S) regrasps remain, m(S) = max_G |S ∩ G| over
//! the usable goal sets. A hub holds N − 1 cells O; define its bound by
//! m(O) with one hub arc still to come. Across node → hub, m(O) ≤ m(S)
//! (O ⊂ S); across hub → node, m(S') ≤ m(O) + 1 (one cell added).
//!
//! **Lexicographic** (no X_regr): h(node) = (2(N − m(S)), k Σ a_j if
//! m(S) = N else 0), h(hub) = (2(N − 1 − m(O)) + 1, 0); in hub arcs, two per
//! regrasp. Over displacements, motions and transitions the first part is
//! unchanged and the second is the load bound. Over node → hub (cost (1, 0)):
//! 2(N − m(S)) ≤ 1 + 2(N − 1 − m(O)) + 1 = 2(N − m(O)), with equality only if
//! m(S) = m(O) < N, where the node's second part is 0. Over hub → node:
//! 2(N − 1 − m(O)) + 1 ≤ 1 + 2(N − m(S')), and where equal the hub's second
//! part, 0, is no more than the node's. With finger motion the regrasp part
//! is dropped: h(node) = (0, k Σ_j min-distance), h(hub) = (1, 0).
//!
//! **Weighted** (X = X_regr, X/2 per hub arc): h(node) = max(X (N − m(S)),
//! Σ_j min(X, k a_j)), h(hub) = X/2 + max(X (N − 1 − m(O)), Σ_{j∈O}
//! min(X, k a_j)). Each part alone is consistent, and so is their maximum:
//! min(X, k a_j) changes by at most k |Δp_j| over a displacement and by at
//! most X where finger j regrasps (cost X over its two hub arcs), and the
//! regrasp part as above, scaled by X. With finger motion only the load part
//! remains, with min-distances.
//!
//! Floating point: path costs are sums of non-negative arc costs, and the
//! factor 1 − 10⁻⁹ in k leaves each arc's bound that much below its cost,
//! far above the rounding of one addition.

use std::collections::HashSet;

use crate::contact::FingerPoint;
use crate::lattice::PoseSample;
use crate::lazy::Id;
use crate::math::{Pose, Real, Vector};
use crate::search::PathCost;
use crate::stability::{FMAX_CAP, FORCE_RULE_TOLERANCE};
use crate::world::World;

/// The least finger force any evaluated point of an arc can report, k
/// above: d_min less the force rule's tolerance δ = 10⁻⁶ F (F the largest
/// f_max, at most 1024 W), taken twice over for the solvers' own accuracy,
/// and 10⁻⁹ of it less again for rounding. Never negative.
pub fn force_floor(world: &World, d_min: Real) -> Real {
    let weight = world.object.weight;
    let f = world
        .fmax_environment
        .max(world.fingers.fmax)
        .min(FMAX_CAP * weight);
    ((d_min - 2.0 * FORCE_RULE_TOLERANCE * f) * (1.0 - 1e-9)).max(0.0)
}

/// The consistent lower bound of the module docs for one search.
pub struct GoalBound<'a> {
    poses: &'a [Vec<PoseSample>],
    cells: &'a [FingerPoint],
    fingers: usize,
    /// The goal pose's contact point of each cell, world frame.
    goal_points: Vec<Vector>,
    /// k of the module docs.
    floor: Real,
    /// X_regr, if regrasps are weighted.
    regrasp_cost: Option<Real>,
    /// Whether fingers slide or roll (cells change without regrasps).
    moves: bool,
    /// For each m = 1..=N: the m-cell subsets of usable goal sets, as codes.
    subsets: Vec<HashSet<u64>>,
}

impl<'a> GoalBound<'a> {
    /// The bound towards `goal`, whose usable finger sets are `goal_sets`
    /// (cells increasing).
    pub fn new(
        world: &World,
        poses: &'a [Vec<PoseSample>],
        cells: &'a [FingerPoint],
        goal: &Pose,
        goal_sets: &[Vec<u16>],
        d_min: Real,
        regrasp_cost: Option<Real>,
    ) -> Self {
        let fingers = world.fingers.count;
        let c = cells.len();
        let mut subsets = vec![HashSet::new(); fingers + 1];
        for set in goal_sets {
            for mask in 1u32..(1 << set.len()) {
                let sub: Vec<u16> = (0..set.len())
                    .filter(|&k| mask & (1 << k) != 0)
                    .map(|k| set[k])
                    .collect();
                subsets[sub.len()].insert(crate::graph::cells_code(&sub, c));
            }
        }
        Self {
            poses,
            cells,
            fingers,
            goal_points: cells
                .iter()
                .map(|f| goal.transform_point(f.point))
                .collect(),
            floor: force_floor(world, d_min),
            regrasp_cost,
            moves: world.fingers.moves(),
            subsets,
        }
    }

    /// m(S): the most cells of `set` that one usable goal set holds.
    fn overlap(&self, set: &[u16]) -> usize {
        let c = self.cells.len();
        let n = set.len();
        for m in (1..=n).rev() {
            // Every m-subset of `set`, by bit mask.
            let hit = (1u32..(1 << n))
                .filter(|mask| mask.count_ones() as usize == m)
                .any(|mask| {
                    let sub: Vec<u16> = (0..n)
                        .filter(|&k| mask & (1 << k) != 0)
                        .map(|k| set[k])
                        .collect();
                    self.subsets[m].contains(&crate::graph::cells_code(&sub, c))
                });
            if hit {
                return m;
            }
        }
        0
    }

    /// k × the distance finger at `cell` still has to go, at `pose`.
    fn load(&self, pose: &Pose, cell: u16) -> Real {
        let p = pose.transform_point(self.cells[cell as usize].point);
        let a = if self.moves {
            self.goal_points
                .iter()
                .map(|q| (*q - p).length())
                .fold(Real::INFINITY, Real::min)
        } else {
            (self.goal_points[cell as usize] - p).length()
        };
        self.floor * a
    }

    /// The bound at node or hub `id`.
    pub fn at(&self, id: &Id) -> PathCost {
        let Ok(pose) = &self.poses[id.state as usize][id.point as usize].pose else {
            return PathCost::default();
        };
        let set = id.cells(self.fingers, self.cells.len());
        let n = self.fingers;
        let hub = id.is_hub();
        match self.regrasp_cost {
            None => {
                if self.moves {
                    return if hub {
                        PathCost {
                            hub_arcs: 1,
                            sum: 0.0,
                        }
                    } else {
                        PathCost {
                            hub_arcs: 0,
                            sum: set.iter().map(|&c| self.load(pose, c)).sum(),
                        }
                    };
                }
                let m = self.overlap(&set);
                if hub {
                    PathCost {
                        hub_arcs: 2 * (n - 1 - m) as u64 + 1,
                        sum: 0.0,
                    }
                } else if m == n {
                    PathCost {
                        hub_arcs: 0,
                        sum: set.iter().map(|&c| self.load(pose, c)).sum(),
                    }
                } else {
                    PathCost {
                        hub_arcs: 2 * (n - m) as u64,
                        sum: 0.0,
                    }
                }
            }
            Some(x) => {
                let load: Real = set.iter().map(|&c| self.load(pose, c).min(x)).sum();
                let regrasps = if self.moves {
                    0.0
                } else {
                    let left = set.len() - self.overlap(&set);
                    x * left as Real
                };
                let h = load.max(regrasps);
                PathCost {
                    hub_arcs: 0,
                    sum: if hub { h + x / 2.0 } else { h },
                }
            }
        }
    }
}
