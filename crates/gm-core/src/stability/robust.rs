//! Margins that hold over a box of parameters: intervals of the friction
//! coefficients μ_env and μ_fingers and of the weight W, and a convex region
//! of the centre of mass c.
//!
//! Entry point: [`worst_margin`] gives the least of the LP's d over the box
//! ([`Uncertainty`]), where it lies and whether that value is exact or a
//! certified lower bound. A configuration is *certified* when that value is
//! above d_min: then for every parameter value in the box forces exist with
//! d > d_min under the configuration's contact modes. Sampling never
//! certifies anything here; every claim rests on one of the facts below.
//!
//! Write D(p) for the LP's maximal d at parameters p (module
//! [`super`]: d = min of all margins, maximised over forces that balance
//! gravity). d_min ≥ 0 (validation).
//!
//! # Fact 1: sticking contacts only, D is nondecreasing in μ where D ≥ 0
//! A sticking contact's margins are f_y, f_max - f_y and the two cone sides
//! s± = (μ f_y ∓ f_x)/√(1+μ²). One cone side alone is *not* monotone in μ:
//! ∂/∂μ (μ a - b)/√(1+μ²) = (a + μ b)/(1+μ²)^{3/2}, which is negative for
//! the side s+ when f_x < -f_y/μ (a force inside the cone, leaning far to
//! one side, with μ > 1). But the two sides enter d only through their
//! minimum, min(s+, s-) = (μ f_y - |f_x|)/√(1+μ²), whose derivative is
//! (f_y + μ |f_x|)/(1+μ²)^{3/2} ≥ 0 whenever f_y ≥ 0. So for a fixed force
//! with f_y ≥ 0 the contact's margin min(f_y, f_max - f_y, s+, s-) is
//! nondecreasing in μ. Balance does not involve μ when no contact of that μ
//! slides. Take the maximiser f at μ with D(μ) ≥ 0: every f_y ≥ D(μ) ≥ 0,
//! so at μ' > μ the same f has every margin at least as large, and
//! D(μ') ≥ D(μ). Hence {μ : D(μ) > d_min} is an up-set, and the interval's
//! low end decides, exactly: D over [lo, hi] is least at lo (when that least
//! value is ≥ 0; below 0 the configuration fails anyway). The same holds for
//! each coefficient separately, so with several the low corner decides.
//!
//! # Fact 2: weight and centre of mass, the vertices decide exactly
//! Gravity enters balance only through the right-hand side: the force -W ŷ
//! and the moment -W (c × ŷ) about any fixed point, linear in (W, m = W c).
//! The margins do not involve W or c. So the set of (f, d, W, m) with
//! balance and all margins ≥ d is a polyhedron, and D(W, m) = max d over
//! it is a concave function of (W, m) (the value of an LP is concave in its
//! right-hand side). The parameter set {(W, W c) : W ∈ [W_lo, W_hi], c ∈ R}
//! for a convex polygon R is the slab of the cone over R between W_lo and
//! W_hi: convex, with extreme points (W_lo, W_lo r) and (W_hi, W_hi r) for
//! the vertices r of R. A concave function is least over a polytope at an
//! extreme point, so min D = the least of D at the 2·|R| corners, exactly.
//! A region given as a radius is replaced by the regular
//! [`DISK_SIDES`]-gon circumscribed about the disk: a superset, so sound
//! but slightly conservative (at most 1/cos(π/16) - 1 ≈ 2 % further out).
//!
//! # Fact 2b: of the centres, only world x matters; two decide
//! Balance about the world origin reads Σ f_i = W ŷ and Σ p_i × f_i =
//! W c_x: gravity -W ŷ at c has moment c × (-W ŷ) = -W c_x, so
//! only the world x-coordinate of c enters (the LP is solved about c for
//! scaling, which changes no feasible force). So D at weight W is a
//! concave function g_W(x) of c_x alone (Fact 2 on the line m = W x). For
//! the vertices r_k of R with world x-coordinates x_k, x_lo = min x_k and
//! x_hi = max x_k, write x_k = (1-t) x_lo + t x_hi with t ∈ [0, 1]; then
//! g_W(x_k) ≥ (1-t) g_W(x_lo) + t g_W(x_hi) ≥ min(g_W(x_lo), g_W(x_hi)).
//! So the least over the region at each weight (and each value of μ,
//! for which the same holds) is at the vertex of least or of greatest
//! world x: two LPs per weight, not |R|, exactly. The other vertices are
//! solved only where that interpolation bound is within [`TIE_MARGIN`] of
//! the worst d so far (a near-tie, such as a D flat in c_x): there the
//! corner whose forces are reported is chosen among the near-equal LP
//! values as the full enumeration chooses it (the first least in a fixed
//! order). Skipping a vertex never lowers the least, so the skip is sound
//! whatever the LPs' rounding; the margin only serves to pick the same
//! corner. Where a coefficient takes pieces (Fact 4 and below), whose bounds
//! are not exact values of D, every centre is solved and bounded as
//! without Fact 2b, so that the bound and its corner stay those of the
//! full enumeration.
//!
//! # Fact 3: one sliding contact, the interval ends decide exactly
//! Let the contacts of one coefficient μ be sliding contacts whose friction
//! wrench per unit normal force, w_t = (σ t, (p - o) × σ t), is the same
//! for all of them (one contact, or several on one line sliding the same
//! way, such as a box's two corners on a floor), and let no sticking
//! contact share μ. Their forces are N_i (n_i + σ μ t_i), so with
//! M = μ Σ N_i balance is linear in (N, M, other forces) and the margins
//! (N_i, f_max - N_i and the others') do not involve μ: the set P_δ of
//! those variables with every margin ≥ δ is a polyhedron, and
//! {μ : D(μ) ≥ δ} is its image under M / Σ N_i (Σ N_i ≥ δ > 0 on P_δ), a
//! linear-fractional map, which takes convex sets to convex sets: an
//! interval. So every superlevel set of D in μ is an interval (D is
//! quasi-concave in μ) and its least over [lo, hi] is at an end. With two
//! coefficients, each monotone or of this kind, each line of the box along
//! one coefficient has its least at an end, so the corners decide; with
//! Fact 2 (for fixed μ), the corners of the whole box decide, exactly.
//!
//! # Fact 4: several wrenches, or sticking contacts sharing μ: corners bound a piece
//! Sliding contacts of one μ with different friction wrenches, or sliding
//! and sticking contacts sharing μ, break Fact 3 (the feasible μ need not
//! form an interval), but a bound from the dense LP remains. On a piece
//! [a, b] of the interval, group the coefficient's sliding contacts by
//! friction wrench, give group g its own coefficient μ_g, and hold the
//! sticking contacts at μ = a; write D'(μ_1, …, μ_k) for that LP's d.
//! - D(μ) ≥ D'(μ, …, μ) wherever the right side is ≥ 0: a force feasible
//!   for D' with every margin ≥ δ ≥ 0 has f_y ≥ δ at every contact, so at
//!   the true μ ≥ a its sticking contacts' margins are no smaller (Fact 1,
//!   for a fixed force), while balance and the sliding contacts are the
//!   same.
//! - Along any one μ_g, the others fixed, only group g's contacts vary
//!   with it and they share one wrench: by Fact 3 every superlevel set
//!   {D' ≥ δ}, δ > 0, meets that line in an interval, so on a segment
//!   whose ends have D' ≥ δ > 0, D' ≥ δ throughout. Applied to one
//!   coordinate after another at the level δ of the least corner, D' on the
//!   cube [a, b]^k is at least the least of its 2^k corners, where that
//!   least is positive.
//!
//! So min D over the piece ≥ the least of D' at the cube's corners, when it
//! is positive: 2^k LPs of the dense solver (k ≤ [`MAX_GROUPS`]), the first
//! corner being D(a). The bound tightens as pieces shrink, towards D.
//!
//! # Where the corners do not clear d_min: the piece LP
//! On a piece whose Fact 4 bound does not exceed d_min (or with more
//! groups than [`MAX_GROUPS`]) the *piece LP* keeps each sliding contact's
//! normal force N_i the same over the piece and lets every other force be affine in μ: it
//! chooses forces F^a and F^b balancing gravity at μ = a and at μ = b with
//! the common N_i. At μ = (1-λ)a + λb the forces N_i and
//! F(μ) = (1-λ)F^a + λF^b balance exactly (both sides are affine in μ).
//! Linear margins of F(μ) are at least the smaller of those of F^a and
//! F^b; a sticking contact of the same μ is bounded with its cone at μ = a,
//! which by Fact 1 is no larger than at μ (f_y ≥ 0) and is concave in the
//! force. So the piece LP's optimum is a lower bound of D on the whole piece.
//! The interval is split in halves up to [`MAX_PIECES`] pieces until every
//! piece's bound exceeds d_min; where that fails the configuration is not
//! certified ([`Bound::Lower`] with the failing bound). Two coefficients
//! both of this kind are refused outright. The piece LP is solved with
//! clarabel and its answer is checked: the balance residual of the returned
//! forces must be below [`PIECE_RESIDUAL`] weights, and the bound is the
//! margin recomputed from those forces, not the solver's objective.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT, ZeroConeT,
};
use serde::{Deserialize, Serialize};

use super::{Contact, Margin, Mode, Solver, StabilityStatus, cone_norm};
use crate::math::{Pose, Real, Vector, cross, vector};

/// Sides of the polygon that replaces a disk-shaped centre-of-mass region.
pub const DISK_SIDES: usize = 16;

/// The most pieces an interval is split into (Fact 4 and the piece LP).
pub const MAX_PIECES: usize = 32;

/// The most groups of sliding contacts of one friction wrench that Fact 4
/// takes (2^groups LPs per piece); more go to the piece LP.
pub const MAX_GROUPS: usize = 3;

/// The largest balance residual, in weights, of a piece LP's forces.
pub const PIECE_RESIDUAL: Real = 1e-7;

/// In weights: a centre of mass other than the two extremes of world x is
/// solved when its interpolation bound (Fact 2b) is within this of the
/// worst d so far. Far above the LPs' rounding, so that a centre the bound
/// skips is one whose own LP would not have been the least either.
pub const TIE_MARGIN: Real = 1e-7;

/// A closed interval `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Low end.
    pub lo: Real,
    /// High end (≥ lo).
    pub hi: Real,
}

impl Interval {
    /// `[lo, hi]`.
    pub fn new(lo: Real, hi: Real) -> Self {
        Self { lo, hi }
    }

    /// `[v, v]`.
    pub fn point(v: Real) -> Self {
        Self { lo: v, hi: v }
    }

    /// Whether lo = hi.
    pub fn is_point(&self) -> bool {
        self.lo == self.hi
    }
}

/// The box of parameters a configuration must hold for.
#[derive(Clone, Debug, PartialEq)]
pub struct Uncertainty {
    /// μ of the environment contacts; `None` keeps each contact's own μ.
    pub mu_environment: Option<Interval>,
    /// μ of the finger contacts; `None` keeps each contact's own μ.
    pub mu_fingers: Option<Interval>,
    /// The weight W.
    pub weight: Interval,
    /// Object frame: the centre of mass, or the vertices of the convex
    /// region it may lie in.
    pub centers: Vec<Vector>,
    /// d_min: pieces are split until their bound exceeds it.
    pub d_min: Real,
}

impl Uncertainty {
    /// One weight and one centre of mass, each contact's own μ.
    pub fn nominal(weight: Real, center: Vector, d_min: Real) -> Self {
        Self {
            mu_environment: None,
            mu_fingers: None,
            weight: Interval::point(weight),
            centers: vec![center],
            d_min,
        }
    }

    /// Whether the box is a single point with each contact's own μ: then
    /// [`worst_margin`] is one LP.
    pub fn is_nominal(&self) -> bool {
        self.mu_environment.is_none_or(|i| i.is_point())
            && self.mu_fingers.is_none_or(|i| i.is_point())
            && self.weight.is_point()
            && self.centers.len() == 1
    }

    /// The weights of Fact 2's corners: the interval's ends.
    fn weights(&self) -> Vec<Real> {
        if self.weight.is_point() {
            vec![self.weight.lo]
        } else {
            vec![self.weight.lo, self.weight.hi]
        }
    }
}

/// The indices of the first point of least x and the first of greatest x.
fn extremes(points: &[Vector]) -> (usize, usize) {
    let (mut left, mut right) = (0, 0);
    for (k, p) in points.iter().enumerate() {
        if p.x < points[left].x {
            left = k;
        }
        if p.x > points[right].x {
            right = k;
        }
    }
    (left, right)
}

/// The vertices of the regular [`DISK_SIDES`]-gon circumscribed about the
/// disk of `radius` around `center`, counter-clockwise.
pub fn disk_polygon(center: Vector, radius: Real) -> Vec<Vector> {
    let n = DISK_SIDES as Real;
    let r = radius / (std::f64::consts::PI / n).cos();
    (0..DISK_SIDES)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as Real / n;
            center + vector(r * a.cos(), r * a.sin())
        })
        .collect()
}

/// Parameter values in the box: where a worst case lies.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Corner {
    /// μ of the environment contacts (`None`: the contacts' own, or none).
    pub mu_environment: Option<Real>,
    /// μ of the finger contacts.
    pub mu_fingers: Option<Real>,
    /// The weight.
    pub weight: Real,
    /// The centre of mass, object frame.
    pub center_of_mass: [Real; 2],
}

/// How good [`RobustMargin::margin`]'s d is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bound {
    /// The least d over the box (Facts 1-3).
    Exact,
    /// A proved lower bound of d over the box (Fact 4 or the piece LP).
    Lower,
    /// Certification was refused (two coefficients outside Facts 1-3); d is
    /// the least found at the box's corners, an upper bound only.
    Refused,
}

impl Bound {
    /// The name used in files and Python.
    pub fn as_str(&self) -> &'static str {
        match self {
            Bound::Exact => "exact",
            Bound::Lower => "lower",
            Bound::Refused => "refused",
        }
    }
}

/// The worst margin over a box.
#[derive(Clone, Debug, PartialEq)]
pub struct RobustMargin {
    /// The margin the callers judge: d (see [`RobustMargin::bound`]) with
    /// the forces at [`RobustMargin::at`] when requested. For
    /// [`Bound::Refused`] it has no d and is [`StabilityStatus::Unstable`],
    /// so that no caller counts it as certified.
    pub margin: Margin,
    /// The least d: exact, a lower bound, or (refused) the least at the
    /// corners; -∞ where balance is impossible somewhere in the box.
    pub d: Real,
    /// Where the worst case lies.
    pub at: Corner,
    /// Exact, a lower bound, or refused.
    pub bound: Bound,
}

/// What one coefficient does over its interval.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// No interval: the contacts keep their μ.
    Own,
    /// One value for every contact of it.
    Value(Real),
    /// Fact 1: the low end decides.
    Monotone(Interval),
    /// Fact 3: the ends decide.
    Ends(Interval),
    /// The piece LP.
    Pieces(Interval),
}

impl Kind {
    fn of(interval: Option<Interval>, contacts: &[Contact]) -> Self {
        let Some(i) = interval else {
            return Kind::Own;
        };
        if i.is_point() || contacts.is_empty() {
            return Kind::Value(i.lo);
        }
        let sliding: Vec<&Contact> = contacts.iter().filter(|c| c.mode != Mode::Stick).collect();
        if sliding.is_empty() {
            return Kind::Monotone(i);
        }
        if sliding.len() < contacts.len() {
            return Kind::Pieces(i);
        }
        if one_wrench(&sliding) {
            Kind::Ends(i)
        } else {
            Kind::Pieces(i)
        }
    }

    /// The values of μ whose LPs decide (for pieces, the interval's ends).
    fn values(&self) -> Vec<Option<Real>> {
        match *self {
            Kind::Own => vec![None],
            Kind::Value(v) => vec![Some(v)],
            Kind::Monotone(i) => vec![Some(i.lo)],
            Kind::Ends(i) => vec![Some(i.lo), Some(i.hi)],
            Kind::Pieces(i) => vec![Some(i.lo), Some(i.hi)],
        }
    }
}

/// Whether the sliding contacts `sliding` (at least one) have one friction
/// wrench per unit normal force (Fact 3): the same direction σ t, and the
/// points on one line along it.
fn one_wrench(sliding: &[&Contact]) -> bool {
    let wrench = |c: &Contact| {
        let Mode::Slide { sigma } = c.mode else {
            unreachable!("sliding contacts only")
        };
        (c.axes().0 * sigma, c.point)
    };
    let (t0, p0) = wrench(sliding[0]);
    let spread = sliding
        .iter()
        .map(|c| (c.point - p0).length())
        .fold(0.0, Real::max);
    sliding.iter().all(|c| {
        let (t, p) = wrench(c);
        (t - t0).length() <= 1e-9 && cross(p - p0, t0).abs() <= 1e-9 * spread.max(1e-300)
    })
}

/// `contacts` with μ set: the first `environment` to `mu_env`, the rest to
/// `mu_fingers` (each where given).
pub(crate) fn with_mu(
    contacts: &[Contact],
    environment: usize,
    mu_env: Option<Real>,
    mu_fingers: Option<Real>,
) -> Vec<Contact> {
    contacts
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let mu = if i < environment { mu_env } else { mu_fingers };
            Contact {
                mu: mu.unwrap_or(c.mu),
                ..*c
            }
        })
        .collect()
}

/// The least margin d of `contacts` over the box `u` at `pose` (the object's
/// pose, to place the centres of mass), by the module docs' facts: the
/// first `environment` contacts take μ_env, the rest μ_fingers.
pub fn worst_margin(
    solver: &Solver,
    contacts: &[Contact],
    environment: usize,
    pose: &Pose,
    u: &Uncertainty,
    with_forces: bool,
) -> RobustMargin {
    worst_margin_until(solver, contacts, environment, pose, u, with_forces, None)
}

/// [`worst_margin`], stopping at the first corner evaluated whose d is at
/// most `stop`, if given: the configuration fails there whatever the others
/// give, and its d is then that corner's, an upper bound of the least. The
/// planner stops at -∞ (no balance at some corner: nothing is lower).
///
/// The corners are evaluated as Fact 2b of the module docs allows: at each
/// weight and value of μ first the two centres of mass with the least and
/// the greatest world x, then any other centre only where the
/// interpolation bound does not clear the worst d so far by
/// [`TIE_MARGIN`] (every centre where a coefficient takes pieces). The
/// worst corner reported is the first least in the
/// order weight, centre, μ_env, μ_fingers among those evaluated.
pub fn worst_margin_until(
    solver: &Solver,
    contacts: &[Contact],
    environment: usize,
    pose: &Pose,
    u: &Uncertainty,
    with_forces: bool,
    stop: Option<Real>,
) -> RobustMargin {
    let (env, fingers) = contacts.split_at(environment.min(contacts.len()));
    let kinds = [
        Kind::of(u.mu_environment, env),
        Kind::of(u.mu_fingers, fingers),
    ];
    let pieces = kinds
        .iter()
        .filter(|k| matches!(k, Kind::Pieces(_)))
        .count();
    let weights = u.weights();
    let mus: Vec<(Option<Real>, Option<Real>)> = kinds[0]
        .values()
        .into_iter()
        .flat_map(|e| kinds[1].values().into_iter().map(move |f| (e, f)))
        .collect();
    let points: Vec<Vector> = u.centers.iter().map(|&c| pose.transform_point(c)).collect();
    let (left, right) = extremes(&points);
    // Solved first, in the table's order.
    let mut sides = vec![left.min(right), left.max(right)];
    sides.dedup();
    let (nk, nm) = (points.len(), mus.len());
    let single = pieces == 0 && weights.len() * nk * nm == 1;
    let index = |w: usize, k: usize, j: usize| (w * nk + k) * nm + j;
    let corner = |w: usize, k: usize, j: usize| Corner {
        mu_environment: mus[j].0.or(env.first().map(|c| c.mu)),
        mu_fingers: mus[j].1.or(fingers.first().map(|c| c.mu)),
        weight: weights[w],
        center_of_mass: [u.centers[k].x, u.centers[k].y],
    };
    let mut fallback = false;
    // The corners' margins, in the order weight, centre, μ; `None` where
    // not evaluated.
    let mut table: Vec<Option<Margin>> = vec![None; weights.len() * nk * nm];
    let mut worst = Real::INFINITY;
    let mut stopped = false;
    let mut solve = |w: usize, k: usize, j: usize, table: &mut Vec<Option<Margin>>| {
        let c = with_mu(contacts, environment, mus[j].0, mus[j].1);
        // With one corner and no pieces its LP is the answer: solve it with
        // the forces at once.
        let m = solver.margin(&c, points[k], weights[w], with_forces && single);
        fallback |= m.fallback;
        let d = m.value();
        table[index(w, k, j)] = Some(m);
        d
    };
    // The centres of least and greatest world x decide (Fact 2b).
    'ends: for w in 0..weights.len() {
        for &k in &sides {
            for j in 0..nm {
                let d = solve(w, k, j, &mut table);
                worst = worst.min(d);
                if stop.is_some_and(|s| d <= s) {
                    stopped = true;
                    break 'ends;
                }
            }
        }
    }
    // Any other centre only where its interpolation bound does not clear
    // the worst so far: there a near-tie is decided as the LPs decide it.
    let span = points[right].x - points[left].x;
    'rest: for w in 0..weights.len() {
        if stopped {
            break;
        }
        let tie = TIE_MARGIN * weights[w];
        for k in (0..nk).filter(|k| !sides.contains(k)) {
            let t = if span > 0.0 {
                ((points[k].x - points[left].x) / span).clamp(0.0, 1.0)
            } else {
                0.0
            };
            for j in 0..nm {
                let value = |k: usize| {
                    table[index(w, k, j)]
                        .as_ref()
                        .map_or(Real::NAN, |m| m.value())
                };
                let (a, b) = (value(left), value(right));
                let needed = if pieces != 1 && a.is_finite() && b.is_finite() {
                    (1.0 - t) * a + t * b <= worst + tie
                } else {
                    true
                };
                if needed {
                    let d = solve(w, k, j, &mut table);
                    worst = worst.min(d);
                    if stop.is_some_and(|s| d <= s) {
                        stopped = true;
                        break 'rest;
                    }
                }
            }
        }
    }
    // The worst corner: the first least in the order of the table.
    let mut least: Option<(Real, usize)> = None;
    // Per weight and centre, the least d of the loads up to it: the piece
    // LP runs at a load whose corners so far all exceed d_min.
    let mut lower: Option<(Real, Corner)> = None;
    for w in 0..weights.len() {
        for k in 0..nk {
            for j in 0..nm {
                if let Some(m) = &table[index(w, k, j)]
                    && least.is_none_or(|(d, _)| m.value() < d)
                {
                    least = Some((m.value(), index(w, k, j)));
                }
            }
            if pieces != 1 || stopped || least.is_none_or(|(d, _)| d <= u.d_min) {
                continue;
            }
            // The piece LP over the one coefficient outside Facts 1 and 3,
            // at each value of the other that decides (Fact 1 or 3 for
            // fixed μ).
            let (p, other) = if matches!(kinds[0], Kind::Pieces(_)) {
                (0, 1)
            } else {
                (1, 0)
            };
            let Kind::Pieces(interval) = kinds[p] else {
                unreachable!("one coefficient takes pieces")
            };
            let (point, weight, center) = (points[k], weights[w], u.centers[k]);
            for v in kinds[other].values() {
                let (mu_env, mu_f) = if p == 0 { (None, v) } else { (v, None) };
                let c = with_mu(contacts, environment, mu_env, mu_f);
                let range = if p == 0 {
                    0..environment
                } else {
                    environment..contacts.len()
                };
                let (bound, at) =
                    certify_pieces(solver, &c, range, interval, point, weight, u.d_min);
                if lower.is_none_or(|(d, _)| bound < d) {
                    let mut corner = Corner {
                        mu_environment: mu_env.or(env.first().map(|c| c.mu)),
                        mu_fingers: mu_f.or(fingers.first().map(|c| c.mu)),
                        weight,
                        center_of_mass: [center.x, center.y],
                    };
                    if p == 0 {
                        corner.mu_environment = Some(at);
                    } else {
                        corner.mu_fingers = Some(at);
                    }
                    lower = Some((bound, corner));
                }
            }
        }
    }
    let (corner_d, i) = least.expect("at least one corner is evaluated");
    let (w, k, j) = (i / (nk * nm), (i / nm) % nk, i % nm);
    let corner_at = corner(w, k, j);
    let m = table[i].take().expect("the least is evaluated");
    let (bound, d, at) = match lower {
        Some((b, at_b)) if b < corner_d => (Bound::Lower, b, at_b),
        _ if pieces == 2 => (Bound::Refused, corner_d, corner_at),
        _ if pieces == 1 => (Bound::Lower, corner_d, corner_at),
        _ => (Bound::Exact, corner_d, corner_at),
    };
    // The reported forces: those at the worst corner, solved again only when
    // asked for.
    let mut margin = if with_forces && m.d.is_some() && !single {
        let c = with_mu(contacts, environment, at.mu_environment, at.mu_fingers);
        let point = pose.transform_point(vector(at.center_of_mass[0], at.center_of_mass[1]));
        let f = solver.margin(&c, point, at.weight, true);
        fallback |= f.fallback;
        f
    } else {
        m
    };
    if margin.d.is_some() {
        margin.d = (bound != Bound::Refused).then_some(d);
        margin.status = if d > 0.0 && bound != Bound::Refused {
            StabilityStatus::Stable
        } else {
            StabilityStatus::Unstable
        };
    }
    margin.fallback |= fallback;
    RobustMargin {
        margin,
        d,
        at,
        bound,
    }
}

/// Splits `interval` of the coefficient of `contacts[range]` into pieces
/// until the bound on each (Fact 4's corners, else the piece LP) exceeds
/// `d_min`, or [`MAX_PIECES`], or the LP at a piece's midpoint fails
/// (d ≤ d_min there, a genuine failure): the least bound (or that
/// midpoint's d) and where.
fn certify_pieces(
    solver: &Solver,
    contacts: &[Contact],
    range: std::ops::Range<usize>,
    interval: Interval,
    point: Vector,
    weight: Real,
    d_min: Real,
) -> (Real, Real) {
    let mut todo = vec![(interval.lo, interval.hi)];
    let mut least: Option<(Real, Real)> = None;
    let mut pieces = 1;
    while let Some((a, b)) = todo.pop() {
        // Fact 4's 2^k corner LPs first; the piece LP where they do not clear
        // d_min.
        let bound = match corners_bound(solver, contacts, &range, (a, b), point, weight, d_min) {
            Some(d) if d > d_min => d,
            _ => piece_bound(contacts, range.clone(), a, b, point, weight)
                .unwrap_or(Real::NEG_INFINITY),
        };
        if bound <= d_min && pieces < MAX_PIECES {
            let mid = 0.5 * (a + b);
            // A genuine failure at the midpoint ends the search: no split
            // can certify the interval then.
            let at_mid = with_range_mu(contacts, &range, mid);
            let d = solver.margin(&at_mid, point, weight, false).value();
            if d <= d_min {
                return (d, mid);
            }
            todo.push((mid, b));
            todo.push((a, mid));
            pieces += 1;
            continue;
        }
        if least.is_none_or(|(d, _)| bound < d) {
            least = Some((bound, a));
        }
        if bound <= d_min {
            break;
        }
    }
    least.expect("at least one piece")
}

/// Fact 4 of the module docs on μ ∈ [a, b] for the contacts in `range`:
/// the least of D over the corners of the groups' coefficients, each
/// sliding group of one friction wrench at a or b and the sticking contacts
/// at a. A lower bound of D over the piece wherever it is positive; the
/// first corner at or below `d_min` is returned as soon as it is found.
/// `None` for more than [`MAX_GROUPS`] groups.
fn corners_bound(
    solver: &Solver,
    contacts: &[Contact],
    range: &std::ops::Range<usize>,
    (a, b): (Real, Real),
    point: Vector,
    weight: Real,
    d_min: Real,
) -> Option<Real> {
    // Each sliding contact of the coefficient joins the first group whose
    // first contact has its wrench.
    let mut group = vec![usize::MAX; contacts.len()];
    let mut firsts: Vec<usize> = Vec::new();
    for i in range.clone() {
        if contacts[i].mode == Mode::Stick {
            continue;
        }
        let g = firsts
            .iter()
            .position(|&f| one_wrench(&[&contacts[f], &contacts[i]]))
            .unwrap_or_else(|| {
                firsts.push(i);
                firsts.len() - 1
            });
        group[i] = g;
    }
    if firsts.len() > MAX_GROUPS {
        return None;
    }
    let mut least = Real::INFINITY;
    let mut corner = contacts.to_vec();
    for mask in 0..1usize << firsts.len() {
        for i in range.clone() {
            let high = group[i] != usize::MAX && mask & (1 << group[i]) != 0;
            corner[i].mu = if high { b } else { a };
        }
        let d = solver.margin(&corner, point, weight, false).value();
        least = least.min(d);
        if least <= d_min {
            break;
        }
    }
    Some(least)
}

/// `contacts` with μ = `mu` for those in `range`.
fn with_range_mu(contacts: &[Contact], range: &std::ops::Range<usize>, mu: Real) -> Vec<Contact> {
    contacts
        .iter()
        .enumerate()
        .map(|(i, c)| Contact {
            mu: if range.contains(&i) { mu } else { c.mu },
            ..*c
        })
        .collect()
}

/// The piece LP of the module docs on μ ∈ [a, b] for the contacts in
/// `range` (the others keep their μ), weight `weight` at `point`: a lower
/// bound of d over the piece, `None` when it has no solution the check
/// accepts.
fn piece_bound(
    contacts: &[Contact],
    range: std::ops::Range<usize>,
    a: Real,
    b: Real,
    point: Vector,
    weight: Real,
) -> Option<Real> {
    // Units: lengths in the largest distance from the centre of mass,
    // forces in the weight.
    let length = contacts
        .iter()
        .map(|c| (c.point - point).length())
        .fold(0.0, Real::max)
        .max(Real::MIN_POSITIVE);
    let ours = |i: usize| range.contains(&i);
    let sliding_ours = |i: usize| ours(i) && contacts[i].mode != Mode::Stick;
    // Columns: one N per sliding contact of the coefficient, four (f^a, f^b
    // in the local frame) per other contact, then d.
    let mut column = Vec::with_capacity(contacts.len());
    let mut columns = 0;
    for i in 0..contacts.len() {
        column.push(columns);
        columns += if sliding_ours(i) { 1 } else { 4 };
    }
    let d_col = columns;
    columns += 1;
    let zero = || vec![0.0; columns];
    let mut rows = vec![zero(); 6];
    let mut rhs = vec![0.0, 1.0, 0.0, 0.0, 1.0, 0.0];
    for (i, c) in contacts.iter().enumerate() {
        let (x, y) = c.axes();
        let p = (c.point - point) / length;
        let wrench = |v: Vector| [v.x, v.y, cross(p, v)];
        for (copy, mu) in [(0, a), (1, b)] {
            if sliding_ours(i) {
                let Mode::Slide { sigma } = c.mode else {
                    unreachable!()
                };
                let w = wrench(y + x * (sigma * mu));
                for r in 0..3 {
                    rows[3 * copy + r][column[i]] = w[r];
                }
            } else {
                let (wx, wy) = (wrench(x), wrench(y));
                for r in 0..3 {
                    rows[3 * copy + r][column[i] + 2 * copy] = wx[r];
                    rows[3 * copy + r][column[i] + 2 * copy + 1] = wy[r];
                }
            }
        }
    }
    // Sliding contacts of the other coefficient: f_x = σ μ f_y in each copy.
    for (i, c) in contacts.iter().enumerate() {
        if let (Mode::Slide { sigma }, false) = (c.mode, ours(i)) {
            for copy in 0..2 {
                let mut r = zero();
                r[column[i] + 2 * copy] = -sigma;
                r[column[i] + 2 * copy + 1] = c.mu;
                rows.push(r);
                rhs.push(0.0);
            }
        }
    }
    let equalities = rows.len();
    // margin ≥ d, written -(margin's linear part) + d ≤ constant part.
    let mut at_least = |coeffs: &[(usize, Real)], constant: Real| {
        let mut r = zero();
        for &(k, v) in coeffs {
            r[k] -= v;
        }
        r[d_col] = 1.0;
        rows.push(r);
        rhs.push(constant);
    };
    for (i, c) in contacts.iter().enumerate() {
        let fmax = c.fmax / weight;
        if sliding_ours(i) {
            at_least(&[(column[i], 1.0)], 0.0);
            at_least(&[(column[i], -1.0)], fmax);
            continue;
        }
        // A sticking contact of the coefficient: its cone at μ = a (Fact 1).
        let mu = if ours(i) { a } else { c.mu };
        let k = cone_norm(mu);
        for copy in 0..2 {
            let (fx, fy) = (column[i] + 2 * copy, column[i] + 2 * copy + 1);
            at_least(&[(fy, 1.0)], 0.0);
            at_least(&[(fy, -1.0)], fmax);
            if c.mode == Mode::Stick {
                at_least(&[(fy, mu / k), (fx, -1.0 / k)], 0.0);
                at_least(&[(fy, mu / k), (fx, 1.0 / k)], 0.0);
            }
        }
    }
    let rows_n = rows.len();
    let mut colptr = vec![0];
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    for col in 0..columns {
        for (r, row) in rows.iter().enumerate() {
            if row[col] != 0.0 {
                rowval.push(r);
                nzval.push(row[col]);
            }
        }
        colptr.push(rowval.len());
    }
    let matrix = CscMatrix::new(rows_n, columns, colptr, rowval, nzval);
    let cones: Vec<SupportedConeT<Real>> =
        vec![ZeroConeT(equalities), NonnegativeConeT(rows_n - equalities)];
    let mut q = vec![0.0; columns];
    q[d_col] = -1.0;
    let p = CscMatrix::zeros((columns, columns));
    let mut solver = DefaultSolver::new(
        &p,
        &q,
        &matrix,
        &rhs,
        &cones,
        super::interior_point::settings(),
    )
    .ok()?;
    solver.solve();
    if !matches!(
        solver.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        return None;
    }
    let z = &solver.solution.x;
    // The check: balance (and the other coefficient's sliding) from the
    // returned forces, and the bound from their margins.
    let residual = rows[..equalities]
        .iter()
        .zip(&rhs)
        .map(|(row, b)| (row[..d_col].iter().zip(z).map(|(r, v)| r * v).sum::<Real>() - b).abs())
        .fold(0.0, Real::max);
    if residual > PIECE_RESIDUAL {
        return None;
    }
    let bound = rows[equalities..]
        .iter()
        .zip(&rhs[equalities..])
        .map(|(row, b)| b - row[..d_col].iter().zip(z).map(|(r, v)| r * v).sum::<Real>())
        .fold(Real::INFINITY, Real::min);
    Some(bound * weight)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_cone_side_falls_with_mu_but_their_minimum_does_not() {
        // f_y = 1, f_x = -2: inside the cone for μ > 2. The side
        // (μ f_y - f_x)/√(1+μ²) falls with μ there; the minimum rises.
        let side = |mu: Real| (mu - -2.0) / cone_norm(mu);
        let least = |mu: Real| (mu - 2.0) / cone_norm(mu);
        assert!(side(4.0) < side(3.0));
        assert!(least(4.0) > least(3.0));
        let c = Contact {
            point: vector(0.0, 0.0),
            normal: vector(0.0, 1.0),
            mu: 3.0,
            fmax: 10.0,
            mode: Mode::Stick,
        };
        let m = |mu: Real| {
            Contact { mu, ..c }
                .margins(vector(-2.0, 1.0))
                .into_iter()
                .fold(Real::INFINITY, Real::min)
        };
        assert!(m(4.0) > m(3.0) && m(3.0) > m(2.5));
    }

    #[test]
    fn a_disk_polygon_contains_its_disk() {
        let v = disk_polygon(vector(1.0, 2.0), 0.5);
        for k in 0..v.len() {
            let (a, b) = (v[k], v[(k + 1) % v.len()]);
            // The centre's distance from each side is the radius.
            let t = (b - a).normalize();
            let dist = cross(t, vector(1.0, 2.0) - a);
            assert!((dist - 0.5).abs() < 1e-12, "{dist}");
        }
    }
}
