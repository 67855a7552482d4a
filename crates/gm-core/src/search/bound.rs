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
//! of a finger motion has d > d_min, so every margin row of every finger is
//! at least d − δ > d_min − δ there, and with its cone rows |f_j| ≥ k. Its cost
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
//! **Regrasps and load together.** Without finger motion only a regrasp
//! changes a cell, and it changes one. A goal node's cells are a usable
//! finger set G at the goal pose, so the fingers that never regrasp again
//! form a subset T of S held by some usable G (T = ∅ always qualifies), each
//! of them pays at least k a_j, and each other finger regrasps at least once.
//! So h(S) = min over such T of ((N − |T|) regrasps, k Σ_{j∈T} a_j),
//! combined as the cost combines them: (2(N − |T|), k Σ_T a_j) under the
//! lexicographic cost (hub arcs, two per regrasp), X (N − |T|) + k Σ_T a_j
//! under the weighted one (X = X_regr). A hub holds N − 1 cells O with one
//! hub arc to come: h(O) = min over T ⊆ O held by some G of
//! (1 + 2(N − 1 − |T|), k Σ_T a_j), or X/2 + X (N − 1 − |T|) + k Σ_T a_j.
//! At a goal node T = S gives 0.
//!
//! Consistency, for each T: over displacements, motions and transitions the
//! cells and T stay and k Σ_T a_j changes by at most the arc's cost. Over a
//! regrasp that moves cell c to c' (node S, hub O = S \ {c}, node S' =
//! O ∪ {c'}), let T' be best for S'. If c' ∉ T', T' ⊆ O is a choice for O
//! and for S with the same load, one regrasp more than at S' for S, and
//! h(S) ≤ X + h(S'), h(O) ≤ X/2 + h(S') (in hub arcs: 2 and 1). If c' ∈ T',
//! T' \ {c'} is a choice for O and S with one regrasp more and a_{c'} less
//! load. Node → hub: T best for O is a choice for S with one regrasp more,
//! the cost of the two hub arcs still to come from the hub. The minimum over
//! T of consistent bounds is consistent.
//!
//! **With finger motion** cells change without regrasps, and each finger's
//! distance to its nearest goal-pose cell point stands alone:
//! h(node) = (0, k Σ_j b_j), h(hub) = (1, 0) under the lexicographic cost
//! (any regrasp costs more than any load), Σ_j min(X, k b_j) (+ X/2 at a
//! hub) under the weighted one, where b_j changes by at most |Δp_j| and a
//! regrasp replaces one finger's term, at most X.
//!
//! Floating point: the factor 1 − 10⁻⁹ in k leaves each displacement's
//! bound that much below its cost. Where X_regr and small loads are added
//! the sums round at X_regr's magnitude (about 10⁻¹⁶ of it), so the bound is
//! consistent up to that rounding; `tests/search.rs` checks it arc by arc
//! to 10⁻¹² of the costs, and A* against Dijkstra's method bit for bit.

use std::collections::HashSet;

use crate::contact::FingerPoint;
use crate::lattice::PoseSample;
use crate::math::{Pose, Real, Vector};
use crate::mfg::{Id, cells_code};
use crate::search::PathCost;

use crate::stability::{FMAX_CAP, FORCE_RULE_TOLERANCE};
use crate::world::World;

/// The least finger force any evaluated point of an arc can report, k
/// above: every margin row of a finger is at least d − δ > d_min − δ, δ =
/// 10⁻⁶ F (F the largest f_max, at most 1024 W in the solver's force unit,
/// the power of two nearest the weight solved at: at most √2 times the
/// largest weight of the box), taken twice over for the solvers' own
/// accuracy; times the cone factor of [`cone_factor`]; and 10⁻⁹ of it less
/// again for rounding. Never negative.
pub fn force_floor(world: &World, d_min: Real) -> Real {
    let weight = world.object.weight.max(world.uncertainty.weight.hi);
    let f = world
        .fmax_environment
        .max(world.fingers.fmax)
        .min(FMAX_CAP * std::f64::consts::SQRT_2 * weight);
    let margin = (d_min - 2.0 * FORCE_RULE_TOLERANCE * f).max(0.0);
    margin * cone_factor(world) * (1.0 - 1e-9)
}

/// How much larger than its least margin row a finger's force is at least.
///
/// A sticking finger's rows (eq. 1-3) include the two cone sides
/// (μ f_y ∓ f_x)/√(1+μ²) ≥ m; their sum gives f_y ≥ m √(1+μ²)/μ, and
/// |f| ≥ f_y. A sliding finger (finger motion) has f_x = σ μ f_y and
/// f_y ≥ m, so |f| = f_y √(1+μ²) ≥ m √(1+μ²). The first factor falls and
/// the second grows with μ, so over the μ a margin may be taken at (the
/// finger's own, or any in `uncertainty.mu_fingers`) the least is
/// √(1+μ_hi²)/μ_hi for sticking fingers and, where fingers may slide, the
/// smaller of that and √(1+μ_lo²). The row f_y ≥ m alone gives 1, the
/// floor of the result (and the value where μ = 0, which leaves no valid
/// node at all).
pub fn cone_factor(world: &World) -> Real {
    let own = world.fingers.mu;
    let (lo, hi) = match world.uncertainty.mu_fingers {
        Some(i) => (own.min(i.lo), own.max(i.hi)),
        None => (own, own),
    };
    let mut factor = Real::hypot(1.0, hi) / hi;
    if world.fingers.slides() {
        factor = factor.min(Real::hypot(1.0, lo));
    }
    // A factor so large that k could overflow comes only with μ near 0,
    // where no node is valid: 1 then, as at μ = 0.
    if factor.is_finite() && factor < 1e100 {
        factor.max(1.0)
    } else {
        1.0
    }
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
                subsets[sub.len()].insert(cells_code(&sub, c));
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

    /// The kept subsets T of `set` (bit masks): those that one usable goal
    /// set holds, the empty set included.
    fn kept(&self, set: &[u16]) -> impl Iterator<Item = u32> + '_ {
        let c = self.cells.len();
        let n = set.len();
        let set = set.to_vec();
        (0u32..(1 << n)).filter(move |&mask| {
            let sub: Vec<u16> = (0..n)
                .filter(|&k| mask & (1 << k) != 0)
                .map(|k| set[k])
                .collect();
            sub.is_empty() || self.subsets[sub.len()].contains(&cells_code(&sub, c))
        })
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
        let loads: Vec<Real> = set.iter().map(|&c| self.load(pose, c)).collect();
        let hub = id.is_hub();
        if self.moves {
            // Cells change without regrasps: each finger's own least.
            return match self.regrasp_cost {
                None if hub => PathCost {
                    hub_arcs: 1,
                    sum: 0.0,
                },
                None => PathCost {
                    hub_arcs: 0,
                    sum: loads.iter().sum(),
                },
                Some(x) => PathCost {
                    hub_arcs: 0,
                    sum: loads.iter().map(|&l| l.min(x)).sum::<Real>()
                        + if hub { x / 2.0 } else { 0.0 },
                },
            };
        }
        // min over the kept subsets T of (regrasps of the others, load of T).
        let mut best: Option<PathCost> = None;
        for mask in self.kept(&set) {
            let kept = mask.count_ones() as u64;
            let load: Real = (0..set.len())
                .filter(|&k| mask & (1 << k) != 0)
                .map(|k| loads[k])
                .sum();
            let regrasps = set.len() as u64 - kept;
            let h = match self.regrasp_cost {
                None => PathCost {
                    hub_arcs: 2 * regrasps + u64::from(hub),
                    sum: load,
                },
                Some(x) => PathCost {
                    hub_arcs: 0,
                    sum: x * regrasps as Real + load + if hub { x / 2.0 } else { 0.0 },
                },
            };
            if best.is_none_or(|b| h.key() < b.key()) {
                best = Some(h);
            }
        }
        best.expect("the empty subset is always kept")
    }
}
