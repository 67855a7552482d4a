//! What the search minimises: the path cost of eq. 11-12, as a weighted sum
//! or as the pair (regrasps, load) compared lexicographically, and the order
//! in which the search expands nodes by it.

use std::cmp::Ordering;

use crate::math::Real;

/// The cost of a path: the regrasp-hub arcs it takes (two per regrasp),
/// counted only when paths compare lexicographically, then the sum of its arc
/// costs. Ordered lexicographically (the derived order of its fields).
#[derive(Clone, Copy, Debug, Default, PartialEq, PartialOrd)]
pub struct PathCost {
    /// Regrasp-hub arcs, or 0 under the weighted sum.
    pub hub_arcs: u64,
    /// Σ arc costs: Σ c_disp, plus X_regr / 2 per hub arc under the weighted sum.
    pub sum: Real,
}

impl std::ops::Add for PathCost {
    type Output = PathCost;

    fn add(self, other: PathCost) -> PathCost {
        PathCost {
            hub_arcs: self.hub_arcs + other.hub_arcs,
            sum: self.sum + other.sum,
        }
    }
}

impl PathCost {
    /// The lesser of the two.
    pub(crate) fn min_with(self, other: PathCost) -> PathCost {
        if other.key() < self.key() {
            other
        } else {
            self
        }
    }

    /// The greater of the two.
    pub(crate) fn max_with(self, other: PathCost) -> PathCost {
        if other.key() > self.key() {
            other
        } else {
            self
        }
    }

    /// A total order for the search's queue: path costs are finite and not
    /// negative, where it agrees with the derived order.
    pub(crate) fn key(&self) -> (u64, OrdReal) {
        (self.hub_arcs, OrdReal(self.sum))
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct OrdReal(Real);

impl Eq for OrdReal {}

impl PartialOrd for OrdReal {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for OrdReal {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Which nodes the search expands first.
///
/// **Why the bounded order keeps its factor.** Write w ⊙ (r, s) = (r, w s)
/// for the lexicographic pair (regrasp-hub arcs first) and w ⊙ c = w c for a
/// weighted cost: it distributes over sums, keeps order, and a ≤ w ⊙ a for
/// a ≥ 0. The bounded order expands by f' = g + w ⊙ h, h consistent, and
/// never expands a node twice (weighted A* without re-expansions; Likhachev,
/// Gordon and Thrun 2003). Claim: every expanded node u has
/// g(u) ≤ w ⊙ g*(u). By induction over expansions: on a least-cost path to u
/// let s be the first node not expanded yet (the start, or a node whose
/// expanded predecessor p relaxed it): g(s) ≤ g(p) + c(p, s) ≤ w ⊙ g*(p) +
/// w ⊙ c(p, s) = w ⊙ g*(s), and s is on the frontier. As u is taken first,
/// g(u) + w ⊙ h(u) ≤ g(s) + w ⊙ h(s) ≤ w ⊙ (g*(s) + h(s)) ≤ w ⊙ (g*(u) +
/// h(u)) by consistency along the path, so g(u) ≤ w ⊙ g*(u). For the goal:
/// the plan has the least number of regrasps under the lexicographic cost,
/// and at most w times the least Σ c_disp (or weighted cost). The same s
/// gives the lower bound reported with the plan: C* ≥ g*(s) + h(s) ≥
/// g(s) ⊘ w + h(s), the least of which over the frontier is taken (and at
/// least cost ⊘ w).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Order {
    /// A* on the consistent bound: the least-cost path, exactly.
    Exact,
    /// Weighted A* without re-expansions: a path within `w` of the least.
    Bounded {
        /// The suboptimality factor w ≥ 1.
        w: Real,
    },
}
