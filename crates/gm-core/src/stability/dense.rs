//! An exact dense solver for the stability LP and the force-rule QP of
//! [`crate::stability`], fast enough for the millions of tiny problems a plan
//! solves.
//!
//! Entry point: [`stability_margin`]. It answers `None` wherever it cannot
//! vouch for its result (too many contacts, an iteration limit, a tiny pivot,
//! a failed check, an ambiguous equilibrium), so that the caller can ask
//! clarabel instead; [`crate::stability::Solver`] does exactly that.
//!
//! Why by hand: a configuration has a handful of contacts, so the LP has at
//! most 2·16 + 1 variables and 4·16 inequalities. The maintained LP and QP
//! crates are built for large sparse problems: they allocate per solve and set
//! up factorisations whose cost is many times that of the solve itself. The
//! methods below work in place in buffers kept per thread, so a solve
//! allocates nothing but the forces it returns.
//!
//! # Variables
//! A sticking contact has both local force components (f_x, f_y); a sliding
//! one only f_y, since eq. 5 fixes f_x = σ μ f_y and so substitutes it away.
//! What remains are the three balance equalities W R f = −M g (force and
//! moment about the centroid), the margin rows of eq. 1-7 and d.
//!
//! # The LP (section 4.2)
//! Primal simplex on a dictionary x_B = β + D x_N (Chvátal, *Linear
//! Programming*, 1983, ch. 2-3) over the free forces f and margin d, with one
//! slack s_k = margin_k(f) − d ≥ 0 per margin row.
//! 1. The balance equalities E f = e are eliminated first by Gauss–Jordan
//!    elimination with complete pivoting on their own 3 × n system: each is
//!    solved for one force, which is substituted into the margin rows and
//!    stays basic. An equality left without a pivot is a combination of the
//!    others and must already hold; if it is clearly violated no forces
//!    balance gravity ([`StabilityStatus::NoEquilibrium`]).
//! 2. d appears in every margin row with coefficient −1, like the auxiliary
//!    variable of Chvátal's phase 1: pivoting it in on the row of the smallest
//!    constant makes the dictionary feasible in one step.
//! 3. Simplex steps. A free force with a nonzero reduced cost enters first;
//!    once basic a free variable never leaves, so there are at most 2n such
//!    steps. Otherwise a slack enters by Dantzig's rule after a step that
//!    increased d, and by Bland's rule after a degenerate one. Cycling needs
//!    an endless run of degenerate steps, which after its first step is pure
//!    Bland, and Bland's rule cannot cycle: the method terminates.
//!
//! The result is then checked against the original data: primal feasibility
//! (balance, every margin ≥ d) and a dual certificate (λ ≥ 0, Σλ = 1,
//! Gᵀλ + Eᵀu = 0 and no duality gap), which together prove d optimal.
//!
//! # The QP (the force rule)
//! Goldfarb and Idnani's dual active-set method (Math. Programming 27, 1983),
//! following the structure of their reference implementation. The Hessian is
//! diagonal: ‖f‖² weighs a sliding contact's f_y by 1 + μ², its f_x being
//! σ μ f_y. From the unconstrained minimum f = 0 the method adds the
//! equalities, then the most violated margin row at a time, dropping active
//! rows whose multipliers would turn negative. Each full step strictly
//! increases ‖f‖², so no active set repeats and the method terminates without
//! an anti-cycling rule. The result is checked by its KKT conditions:
//! feasibility, H f = Σ u_i n_i over the active rows, u ≥ 0 on the active
//! margins.
//!
//! # Scale
//! Constraint rows are dimensionless (unit normals, rows scaled to unit norm),
//! so pivot and reduced-cost tolerances are absolute; tolerances on forces and
//! margins are relative to F, the largest of the weight and the f_max, and
//! the checks' to the largest of F and the forces found, since rounding grows
//! with the numbers involved (nearly singular balance needs forces ≫ F).
//! [`crate::stability::Solver::margin`] hands over contacts in units of the
//! weight, with any f_max far above it capped, so F stays near the forces
//! that matter.

use std::cell::RefCell;

use super::{Contact, FORCE_RULE_TOLERANCE, Margin, Mode, StabilityStatus, cone_norm, judge};
use crate::math::{Real, Vector, cross, right_of};

/// The most contacts the dense method takes; larger sets go to clarabel.
pub const MAX_CONTACTS: usize = 16;

const MAX_VARS: usize = 2 * MAX_CONTACTS;
/// Force (x, y) and moment balance.
const BALANCE: usize = 3;
/// The widest dictionary: constant, forces and d, padded to a multiple of 8.
const MAX_STRIDE: usize = (MAX_VARS + 2).next_multiple_of(8);

/// Smallest pivot, and the rank threshold of the equalities.
const PIVOT: Real = 1e-9;
/// Reduced costs (dimensionless) below this count as zero.
const COST: Real = 1e-9;
/// Steps and violations below this (relative to F) count as zero.
const ZERO: Real = 1e-12;
/// How far a checked result may miss (relative to F or the largest force).
const CHECK: Real = 1e-10;
/// A dependent equality violated by more than CHECK but at most this
/// (relative to F) is too close to call: clarabel decides.
const AMBIGUOUS: Real = 1e-6;
/// Simplex pivots or active-set steps before giving up.
const MAX_STEPS: usize = 500;

thread_local! {
    /// Buffers reused by every solve on this thread: once grown, a solve
    /// allocates nothing in them.
    static WORKSPACE: RefCell<Workspace> = const { RefCell::new(Workspace::new()) };
}

struct Workspace {
    problem: Problem,
    eliminated: Eliminated,
    table: Dictionary,
    factors: Factors,
}

impl Workspace {
    const fn new() -> Self {
        Workspace {
            problem: Problem::new(),
            eliminated: Eliminated::new(),
            table: Dictionary::new(),
            factors: Factors::new(),
        }
    }
}

/// One margin: Σ coefficient · f[var] over its two terms, plus `c`, must be
/// at least d. A one-term row repeats its variable with coefficient 0.
#[derive(Clone, Copy, Debug)]
struct MarginRow {
    terms: [(usize, Real); 2],
    c: Real,
}

impl MarginRow {
    fn value(&self, f: &[Real]) -> Real {
        let [(i, a), (j, b)] = self.terms;
        a * f[i] + b * f[j] + self.c
    }
}

/// The LP data over the remaining forces f (module docs).
struct Problem {
    vars: usize,
    /// The balance rows E, scaled to unit norm.
    eq: [[Real; MAX_VARS]; BALANCE],
    /// Their right-hand sides e.
    rhs: [Real; BALANCE],
    margins: Vec<MarginRow>,
    /// √h for each variable, h its weight in ‖f‖²: 1, or 1 + μ² for the f_y
    /// of a sliding contact.
    root_weight: [Real; MAX_VARS],
    /// F: the largest of the weight and the f_max.
    scale: Real,
}

impl Problem {
    const fn new() -> Self {
        Problem {
            vars: 0,
            eq: [[0.0; MAX_VARS]; BALANCE],
            rhs: [0.0; BALANCE],
            margins: Vec::new(),
            root_weight: [1.0; MAX_VARS],
            scale: 1.0,
        }
    }

    /// Sets up the problem of `contacts`; false if there are too many or
    /// their force scale F is not finite and positive.
    fn fill(&mut self, contacts: &[Contact], centroid: Vector, weight: Real) -> bool {
        if contacts.len() > MAX_CONTACTS {
            return false;
        }
        self.scale = contacts
            .iter()
            .map(|c| c.fmax)
            .fold(weight.abs(), Real::max);
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return false;
        }
        self.margins.clear();
        let mut v = 0;
        for c in contacts {
            let (x, y) = (right_of(c.normal), c.normal);
            let r = c.point - centroid;
            let k = cone_norm(c.mu);
            // W R: the world force and its moment per unit of variable v.
            let mut column = |v: usize, dir: Vector| {
                self.eq[0][v] = dir.x;
                self.eq[1][v] = dir.y;
                self.eq[2][v] = cross(r, dir);
            };
            let (fy, rows) = match c.mode {
                Mode::Stick => {
                    column(v, x);
                    column(v + 1, y);
                    self.root_weight[v] = 1.0;
                    self.root_weight[v + 1] = 1.0;
                    (v + 1, 2)
                }
                Mode::Slide { sigma } => {
                    column(v, y + x * (sigma * c.mu));
                    self.root_weight[v] = k;
                    (v, 1)
                }
            };
            // d_1 = f_y and d_3 = f_max − f_y; for sticking, d_2± = (μ f_y ∓ f_x)/k.
            self.margins.push(MarginRow {
                terms: [(fy, 1.0), (fy, 0.0)],
                c: 0.0,
            });
            self.margins.push(MarginRow {
                terms: [(fy, -1.0), (fy, 0.0)],
                c: c.fmax,
            });
            if c.mode == Mode::Stick {
                for s in [-1.0, 1.0] {
                    self.margins.push(MarginRow {
                        terms: [(v, s / k), (fy, c.mu / k)],
                        c: 0.0,
                    });
                }
            }
            v += rows;
        }
        self.vars = v;
        self.rhs = [0.0, weight, 0.0];
        for (row, b) in self.eq.iter_mut().zip(&mut self.rhs) {
            // A zero row (the moment row with every contact at the centroid)
            // has b = 0 and holds anyway.
            // Where the plain norm overflows (huge μ), it is taken scaled by
            // the largest entry.
            let mut norm = dot(&row[..v], &row[..v]).sqrt();
            if !norm.is_finite() {
                let big = row[..v].iter().fold(0.0, |m: Real, x| m.max(x.abs()));
                norm = big
                    * row[..v]
                        .iter()
                        .map(|x| (x / big).powi(2))
                        .sum::<Real>()
                        .sqrt();
            }
            if norm > 0.0 {
                row[..v].iter_mut().for_each(|x| *x /= norm);
                *b /= norm;
            }
        }
        true
    }

    /// The tolerance of the checks of forces `f`.
    fn tolerance(&self, f: &[Real]) -> Real {
        CHECK * f.iter().fold(self.scale, |m, x| m.max(x.abs()))
    }

    /// Whether `f` balances gravity and every margin is at least `d`, within
    /// `tol`.
    fn feasible(&self, f: &[Real], d: Real, tol: Real) -> bool {
        let v = self.vars;
        self.eq
            .iter()
            .zip(&self.rhs)
            .all(|(row, b)| (dot(&row[..v], f) - b).abs() <= tol)
            && self.margins.iter().all(|m| m.value(f) - d >= -tol)
    }
}

fn dot(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A variable of the dictionary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Var {
    /// Force variable `i` (free).
    Force(usize),
    /// The margin d (free).
    D,
    /// The slack of margin row `k` (≥ 0).
    Slack(usize),
}

/// The balance equalities after Gauss–Jordan elimination: row k of `e`
/// solved for its pivot variable, f_v = rhs_k − Σ_j e_kj f_j over the
/// variables j that are not pivots.
struct Eliminated {
    e: [[Real; MAX_VARS]; BALANCE],
    rhs: [Real; BALANCE],
    /// (row, pivot variable) in pivot order.
    pivots: [(usize, usize); BALANCE],
    rank: usize,
    /// For each variable, its index in `pivots` if it is a pivot.
    pivot_of: [Option<usize>; MAX_VARS],
}

impl Eliminated {
    const fn new() -> Self {
        Eliminated {
            e: [[0.0; MAX_VARS]; BALANCE],
            rhs: [0.0; BALANCE],
            pivots: [(0, 0); BALANCE],
            rank: 0,
            pivot_of: [None; MAX_VARS],
        }
    }

    /// Eliminates the balance equalities of `p` with complete pivoting. An
    /// equality left without a pivot is a combination of the others and must
    /// hold already: `Err(Some(NoEquilibrium))` if it clearly does not,
    /// `Err(None)` if it is too close to call.
    fn eliminate(&mut self, p: &Problem) -> Result<(), Option<Lp>> {
        let n = p.vars;
        for (e, q) in self.e.iter_mut().zip(&p.eq) {
            e[..n].copy_from_slice(&q[..n]);
        }
        self.rhs = p.rhs;
        self.rank = 0;
        self.pivot_of[..n].fill(None);
        let mut done = [false; BALANCE];
        while self.rank < BALANCE {
            // Pivot columns are exactly zero in the rows left (below), so
            // only those rows need scanning.
            let mut best = (0.0, 0, 0);
            for (k, row) in self.e.iter().enumerate().filter(|&(k, _)| !done[k]) {
                for (v, x) in row[..n].iter().enumerate() {
                    if x.abs() > best.0 {
                        best = (x.abs(), k, v);
                    }
                }
            }
            let (size, k, v) = best;
            if size <= PIVOT {
                let worst = (0..BALANCE)
                    .filter(|&k| !done[k])
                    .map(|k| self.rhs[k].abs())
                    .fold(0.0, Real::max);
                return if worst > AMBIGUOUS * p.scale {
                    Err(Some(Lp::NoEquilibrium))
                } else if worst > CHECK * p.scale {
                    Err(None)
                } else {
                    Ok(())
                };
            }
            let inv = 1.0 / self.e[k][v];
            self.e[k][..n].iter_mut().for_each(|x| *x *= inv);
            self.e[k][v] = 1.0;
            self.rhs[k] *= inv;
            let (row, b) = (self.e[k], self.rhs[k]);
            for i in (0..BALANCE).filter(|&i| i != k) {
                let m = self.e[i][v];
                for (x, y) in self.e[i][..n].iter_mut().zip(&row[..n]) {
                    *x -= m * y;
                }
                // Exactly zero, whatever the rounding of m · 1.
                self.e[i][v] = 0.0;
                self.rhs[i] -= m * b;
            }
            done[k] = true;
            self.pivot_of[v] = Some(self.rank);
            self.pivots[self.rank] = (k, v);
            self.rank += 1;
        }
        Ok(())
    }
}

/// A dictionary x_B = β + D x_N; row 0 is the objective d = z_0 + r x_N.
/// Column 0 holds β (z_0), column 1 + j the coefficients of `nonbasic[j]`.
struct Dictionary {
    stride: usize,
    rows: usize,
    cols: usize,
    t: Vec<Real>,
    /// `basic[0]` stands for the objective row and is never read.
    basic: Vec<Var>,
    nonbasic: Vec<Var>,
}

impl Dictionary {
    const fn new() -> Self {
        Dictionary {
            stride: 0,
            rows: 0,
            cols: 0,
            t: Vec::new(),
            basic: Vec::new(),
            nonbasic: Vec::new(),
        }
    }

    /// The dictionary of `p` with the balance equalities eliminated (`el`):
    /// the other forces and d nonbasic at zero. The pivot forces are
    /// substituted into the margin rows and get no rows of their own: they
    /// never leave the basis, and [`Eliminated`] gives them at the end.
    fn fill(&mut self, p: &Problem, el: &Eliminated) {
        let n = p.vars;
        self.nonbasic.clear();
        let mut col = [0; MAX_VARS];
        for v in (0..n).filter(|&v| el.pivot_of[v].is_none()) {
            col[v] = 1 + self.nonbasic.len();
            self.nonbasic.push(Var::Force(v));
        }
        let d = 1 + self.nonbasic.len();
        self.nonbasic.push(Var::D);
        self.cols = self.nonbasic.len();
        // Padded to a width `pivot` is compiled for; the padding stays zero.
        self.stride = (self.cols + 1).next_multiple_of(8);
        let s = self.stride;
        let (margins, rank) = (p.margins.len(), el.rank);
        self.rows = 1 + margins;
        self.t.clear();
        self.t.resize((self.rows + rank) * s, 0.0);
        self.basic.clear();
        self.basic.push(Var::D);
        self.basic.extend((0..margins).map(Var::Slack));
        self.t[d] = 1.0;
        // The pivot forces in dictionary form, f_v = rhs_k − Σ e_kj f_j, for
        // the substitution, below the table.
        let (head, forces) = self.t.split_at_mut(self.rows * s);
        for (&(k, _), row) in el.pivots[..rank].iter().zip(forces.chunks_exact_mut(s)) {
            row[0] = el.rhs[k];
            for j in (0..n).filter(|&j| el.pivot_of[j].is_none()) {
                row[col[j]] = -el.e[k][j];
            }
        }
        for (m, row) in p.margins.iter().zip(head[s..].chunks_exact_mut(s)) {
            row[0] = m.c;
            for (v, a) in m.terms {
                match el.pivot_of[v] {
                    None => row[col[v]] += a,
                    Some(i) => {
                        for (x, y) in row.iter_mut().zip(&forces[i * s..(i + 1) * s]) {
                            *x += a * y;
                        }
                    }
                }
            }
            row[d] = -1.0;
        }
        self.t.truncate(self.rows * s);
    }

    /// Coefficient of nonbasic column `j` in row `i`.
    fn coef(&self, i: usize, j: usize) -> Real {
        self.t[i * self.stride + 1 + j]
    }

    /// The constant of row `i`.
    fn constant(&self, i: usize) -> Real {
        self.t[i * self.stride]
    }

    /// Exchanges basic variable `r` with nonbasic variable `c`.
    fn pivot(&mut self, r: usize, c: usize) {
        let t = &mut self.t;
        match self.stride {
            8 => pivot_rows::<8>(t, r, c),
            16 => pivot_rows::<16>(t, r, c),
            24 => pivot_rows::<24>(t, r, c),
            32 => pivot_rows::<32>(t, r, c),
            _ => pivot_rows::<MAX_STRIDE>(t, r, c),
        }
        std::mem::swap(&mut self.basic[r], &mut self.nonbasic[c]);
    }

    fn is_slack(&self, i: usize) -> bool {
        matches!(self.basic[i], Var::Slack(_))
    }
}

/// The dictionary pivot on row `r`, column `c` (table column 1 + c) of a
/// table of width `W`: x_c = (x_r − β_r − Σ D_rj x_j) / D_rc, substituted into
/// every other row. A fixed width lets the row update compile to a few
/// vector operations.
fn pivot_rows<const W: usize>(t: &mut [Real], r: usize, c: usize) {
    let (before, rest) = t.split_at_mut(r * W);
    let (row, after) = rest.split_at_mut(W);
    let row: &mut [Real; W] = row.try_into().expect("rows have width W");
    let inv = 1.0 / row[1 + c];
    row.iter_mut().for_each(|x| *x *= -inv);
    row[1 + c] = inv;
    let row = *row;
    for part in [before, after] {
        for line in part.chunks_exact_mut(W) {
            let f = line[1 + c];
            if f != 0.0 {
                line[1 + c] = 0.0;
                for (x, v) in line.iter_mut().zip(&row) {
                    *x += f * v;
                }
            }
        }
    }
}

/// The LP's outcome.
enum Lp {
    NoEquilibrium,
    Optimal(Real),
}

/// Solves the LP (module docs) in `t`; `None` on trouble.
fn solve_lp(p: &Problem, el: &mut Eliminated, t: &mut Dictionary) -> Option<Lp> {
    // 1. The balance equalities.
    if let Err(outcome) = el.eliminate(p) {
        return outcome;
    }
    t.fill(p, el);

    // 2. d enters on the row of the smallest constant: every slack ≥ 0.
    let mut r = 1;
    for i in 2..=p.margins.len() {
        if t.constant(i) < t.constant(r) {
            r = i;
        }
    }
    t.pivot(r, t.cols - 1);

    // 3. Simplex steps (module docs for the rules).
    let step_zero = ZERO * p.scale;
    let mut bland = false;
    for _ in 0..MAX_STEPS {
        let mut entering = None;
        for j in 0..t.cols {
            let rc = t.coef(0, j);
            match t.nonbasic[j] {
                Var::Force(_) if rc.abs() > COST => {
                    entering = Some((j, rc.signum()));
                    break;
                }
                // Bland: the first eligible slack; Dantzig: the largest cost.
                Var::Slack(_)
                    if rc > COST
                        && entering.is_none_or(|(e, _)| {
                            if bland {
                                slack_index(t.nonbasic[j]) < slack_index(t.nonbasic[e])
                            } else {
                                rc > t.coef(0, e)
                            }
                        }) =>
                {
                    entering = Some((j, 1.0));
                }
                _ => {}
            }
        }
        let Some((c, dir)) = entering else {
            return certify(p, t, el);
        };
        // Ratio test over the basic slacks (free basics have no bound); of
        // rows within `step_zero` of the least ratio, Bland takes the lowest
        // slack, Dantzig the largest pivot.
        let mut best: Option<(usize, Real, Real)> = None;
        for (i, line) in t.t.chunks_exact(t.stride).enumerate().skip(1) {
            let a = -line[1 + c] * dir;
            if a <= PIVOT || !t.is_slack(i) {
                continue;
            }
            let q = line[0].max(0.0) / a;
            let better = best.is_none_or(|(b, least, size)| {
                q < least - step_zero
                    || (q <= least + step_zero
                        && if bland {
                            slack_index(t.basic[i]) < slack_index(t.basic[b])
                        } else {
                            a > size
                        })
            });
            if better {
                best = Some((i, q, a));
            }
        }
        let (r, least, _) = best?;
        bland = least <= step_zero;
        t.pivot(r, c);
    }
    None
}

fn slack_index(v: Var) -> usize {
    match v {
        Var::Slack(k) => k,
        _ => usize::MAX,
    }
}

/// Reads the optimum off the final dictionary and checks it: primal
/// feasibility, and the dual certificate λ ≥ 0, Σλ = 1, Gᵀλ + Eᵀu = 0 with
/// d = λᵀc − uᵀe (weak duality then bounds every feasible d by this value).
/// λ_k is minus the reduced cost of a nonbasic slack; u is solved on the
/// pivoted equalities and columns, where the system is square, and is zero
/// on dependent equalities.
fn certify(p: &Problem, t: &Dictionary, el: &Eliminated) -> Option<Lp> {
    let n = p.vars;
    let pivots = &el.pivots[..el.rank];
    let mut f = [0.0; MAX_VARS];
    let mut d = None;
    for i in 1..t.rows {
        match t.basic[i] {
            Var::Force(v) => f[v] = t.constant(i),
            Var::D => d = Some(t.constant(i)),
            Var::Slack(_) => {}
        }
    }
    for &(k, v) in pivots {
        f[v] = el.rhs[k] - dot(&el.e[k][..n], &f[..n]);
    }
    let d = d?;
    let f = &f[..n];
    let tol = p.tolerance(f);
    if !p.feasible(f, d, tol) {
        return None;
    }
    let (mut g, mut sum, mut dual) = ([0.0; MAX_VARS], 0.0, 0.0);
    for j in 0..t.cols {
        if let Var::Slack(k) = t.nonbasic[j] {
            let l = -t.coef(0, j);
            if l < -COST {
                return None;
            }
            let m = &p.margins[k];
            for (v, a) in m.terms {
                g[v] += l * a;
            }
            sum += l;
            dual += l * m.c;
        }
    }
    // Column v_i of Eᵀu = −Gᵀλ, unknowns u_j of the pivoted equalities.
    let q = pivots.len();
    let mut a = [[0.0; BALANCE]; BALANCE];
    let mut u = [0.0; BALANCE];
    for (i, &(_, v)) in pivots.iter().enumerate() {
        for (j, &(k, _)) in pivots.iter().enumerate() {
            a[i][j] = p.eq[k][v];
        }
        u[i] = -g[v];
    }
    if !solve_square(&mut a[..q], &mut u[..q]) {
        return None;
    }
    let size = 1.0 + u[..q].iter().fold(0.0, |m: Real, x| m.max(x.abs()));
    for (&(k, _), &uk) in pivots.iter().zip(&u) {
        for (r, e) in g[..n].iter_mut().zip(&p.eq[k]) {
            *r += e * uk;
        }
        dual -= uk * p.rhs[k];
    }
    ((sum - 1.0).abs() <= COST
        && g[..n].iter().all(|r| r.abs() <= COST * size)
        && (d - dual).abs() <= tol * size)
        .then_some(Lp::Optimal(d))
}

/// Solves `a x = b` in place (`b` becomes x) by Gaussian elimination with
/// partial pivoting; false if `a` is singular.
fn solve_square(a: &mut [[Real; BALANCE]], b: &mut [Real]) -> bool {
    let n = b.len();
    for col in 0..n {
        let mut piv = col;
        for i in col + 1..n {
            if a[i][col].abs() > a[piv][col].abs() {
                piv = i;
            }
        }
        if a[piv][col].abs() <= PIVOT {
            return false;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let pivot = a[col];
        for i in col + 1..n {
            let m = a[i][col] / pivot[col];
            for j in col..n {
                a[i][j] -= m * pivot[j];
            }
            b[i] -= m * b[col];
        }
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in i + 1..n {
            s -= a[i][j] * b[j];
        }
        b[i] = s / a[i][i];
    }
    true
}

/// A row of the QP.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Constraint {
    Equality(usize),
    Margin(usize),
}

/// The force-rule QP: min ‖f‖² s.t. E f = e and every margin ≥ `floor`.
struct ForceRule<'a> {
    p: &'a Problem,
    floor: Real,
}

/// A row's normal n: a balance row is dense, a margin row has two terms.
enum Normal<'a> {
    Dense(&'a [Real]),
    Sparse([(usize, Real); 2]),
}

impl Normal<'_> {
    /// n · x.
    fn dot(&self, x: &[Real]) -> Real {
        match self {
            Normal::Dense(n) => dot(n, x),
            Normal::Sparse([(i, a), (j, b)]) => a * x[*i] + b * x[*j],
        }
    }

    /// x −= u n.
    fn subtract(&self, u: Real, x: &mut [Real]) {
        match self {
            Normal::Dense(n) => x.iter_mut().zip(*n).for_each(|(x, a)| *x -= u * a),
            Normal::Sparse(terms) => terms.iter().for_each(|&(v, a)| x[v] -= u * a),
        }
    }
}

impl ForceRule<'_> {
    /// The row's normal.
    fn normal(&self, c: Constraint) -> Normal<'_> {
        match c {
            Constraint::Equality(k) => Normal::Dense(&self.p.eq[k][..self.p.vars]),
            Constraint::Margin(k) => Normal::Sparse(self.p.margins[k].terms),
        }
    }

    /// n·f − b: zero on an equality, ≥ 0 where a margin holds.
    fn slack(&self, c: Constraint, f: &[Real]) -> Real {
        match c {
            Constraint::Equality(k) => dot(&self.p.eq[k][..self.p.vars], f) - self.p.rhs[k],
            Constraint::Margin(k) => self.p.margins[k].value(f) - self.floor,
        }
    }
}

/// The factorisation of Goldfarb–Idnani: J = L⁻ᵀ Q for the Hessian H = L Lᵀ
/// with Jᵀ N = [R; 0] for the `q` active normals N, R upper triangular. Both
/// are column-major, `n × n`.
struct Factors {
    n: usize,
    q: usize,
    j: Vec<Real>,
    r: Vec<Real>,
}

impl Factors {
    const fn new() -> Self {
        Factors {
            n: 0,
            q: 0,
            j: Vec::new(),
            r: Vec::new(),
        }
    }

    /// No active rows: J = L⁻ᵀ = diag(1/√h).
    fn reset(&mut self, p: &Problem) {
        let n = p.vars;
        self.n = n;
        self.q = 0;
        self.j.clear();
        self.j.resize(n * n, 0.0);
        for v in 0..n {
            self.j[v * n + v] = 1.0 / p.root_weight[v];
        }
        self.r.clear();
        self.r.resize(n * n, 0.0);
    }

    fn col(&self, k: usize) -> &[Real] {
        &self.j[k * self.n..(k + 1) * self.n]
    }

    /// d = Jᵀ n, z = J₂ d₂ (the primal step) and r = R⁻¹ d₁ (the dual step).
    fn directions(
        &self,
        normal: &Normal,
        d: &mut [Real; MAX_VARS],
        z: &mut [Real; MAX_VARS],
        r: &mut [Real; MAX_VARS],
    ) {
        let n = self.n;
        for (k, dk) in d[..n].iter_mut().enumerate() {
            *dk = normal.dot(self.col(k));
        }
        z[..n].fill(0.0);
        for (k, &dk) in d[..n].iter().enumerate().skip(self.q) {
            for (zi, &jk) in z[..n].iter_mut().zip(self.col(k)) {
                *zi += dk * jk;
            }
        }
        for i in (0..self.q).rev() {
            let s: Real = (i + 1..self.q).map(|k| self.r[k * n + i] * r[k]).sum();
            r[i] = (d[i] - s) / self.r[i * n + i];
        }
    }

    /// ‖d₂‖: how far the normal with `d = Jᵀ n` is from the active ones.
    fn distance(&self, d: &[Real; MAX_VARS]) -> Real {
        let d2 = &d[self.q..self.n];
        dot(d2, d2).sqrt()
    }

    /// Makes the row with `d = Jᵀ n` active: Givens reflections reduce d₂ to
    /// its first entry, and d₁ becomes R's new column. False if the normal
    /// depends on the active ones.
    fn add(&mut self, d: &mut [Real; MAX_VARS]) -> bool {
        let n = self.n;
        for k in (self.q + 1..n).rev() {
            let Some((c, s, h)) = givens(d[k - 1], d[k]) else {
                continue;
            };
            (d[k - 1], d[k]) = (h, 0.0);
            let (a, b) = self.j.split_at_mut(k * n);
            reflect(&mut a[(k - 1) * n..], &mut b[..n], c, s);
        }
        let q = self.q;
        self.r[q * n..q * n + q + 1].copy_from_slice(&d[..=q]);
        self.q += 1;
        d[q].abs() > PIVOT
    }

    /// Drops active row `i` and restores R's triangle by Givens reflections
    /// on its rows and J's columns.
    fn drop(&mut self, i: usize) {
        let n = self.n;
        self.r.copy_within((i + 1) * n..self.q * n, i * n);
        self.r[(self.q - 1) * n..self.q * n].fill(0.0);
        self.q -= 1;
        for k in i..self.q {
            let (x, y) = (k * n + k, k * n + k + 1);
            let Some((c, s, h)) = givens(self.r[x], self.r[y]) else {
                continue;
            };
            (self.r[x], self.r[y]) = (h, 0.0);
            for col in k + 1..self.q {
                let (u, v) = (self.r[col * n + k], self.r[col * n + k + 1]);
                self.r[col * n + k] = c * u + s * v;
                self.r[col * n + k + 1] = s * u - c * v;
            }
            let (a, b) = self.j.split_at_mut((k + 1) * n);
            reflect(&mut a[k * n..], &mut b[..n], c, s);
        }
    }
}

/// The Givens reflection [c s; s −c] that maps (a, b) to (h, 0), h ≥ 0, as
/// (c, s, h); `None` if b is already zero.
fn givens(a: Real, b: Real) -> Option<(Real, Real, Real)> {
    if b == 0.0 {
        return None;
    }
    // Forces are far from overflow, so no need for the slower `hypot`.
    let h = (a * a + b * b).sqrt();
    Some((a / h, b / h, h))
}

/// Applies the reflection [c s; s −c] to the column pair (x, y).
fn reflect(x: &mut [Real], y: &mut [Real], c: Real, s: Real) {
    for (u, v) in x.iter_mut().zip(y.iter_mut()) {
        let (a, b) = (*u, *v);
        *u = c * a + s * b;
        *v = s * a - c * b;
    }
}

/// The least-norm forces with every margin ≥ `floor` (module docs), in
/// `fac`; `None` on trouble.
fn least_norm_forces(p: &Problem, fac: &mut Factors, floor: Real) -> Option<[Real; MAX_VARS]> {
    let qp = ForceRule { p, floor };
    let n = p.vars;
    fac.reset(p);
    let mut f = [0.0; MAX_VARS];
    let mut active = [Constraint::Equality(0); MAX_VARS];
    let mut u = [0.0; MAX_VARS];
    let (mut d, mut z, mut r) = ([0.0; MAX_VARS], [0.0; MAX_VARS], [0.0; MAX_VARS]);

    for k in 0..BALANCE {
        let c = Constraint::Equality(k);
        let normal = qp.normal(c);
        fac.directions(&normal, &mut d, &mut z, &mut r);
        if fac.distance(&d) <= PIVOT {
            // A combination of the active equalities: it must hold already.
            if qp.slack(c, &f).abs() > CHECK * p.scale {
                return None;
            }
            continue;
        }
        let t = -qp.slack(c, &f) / normal.dot(&z[..n]);
        for (x, &zi) in f[..n].iter_mut().zip(&z[..n]) {
            *x += t * zi;
        }
        for (ui, &ri) in u.iter_mut().zip(&r[..fac.q]) {
            *ui -= t * ri;
        }
        u[fac.q] = t;
        active[fac.q] = c;
        if !fac.add(&mut d) {
            return None;
        }
    }
    let equalities = fac.q;

    let mut steps = 0;
    // The most violated margin, while one is violated.
    while let Some((k, s)) = (0..p.margins.len())
        .filter(|&k| !active[equalities..fac.q].contains(&Constraint::Margin(k)))
        .map(|k| (k, qp.slack(Constraint::Margin(k), &f)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .filter(|&(_, s)| s < -ZERO * p.scale)
    {
        let c = Constraint::Margin(k);
        let normal = qp.normal(c);
        let mut s = s;
        let mut added = 0.0;
        loop {
            steps += 1;
            if steps > MAX_STEPS {
                return None;
            }
            fac.directions(&normal, &mut d, &mut z, &mut r);
            // Partial step: the largest dual step keeping u ≥ 0 on the
            // active margins.
            let mut t1 = (Real::INFINITY, usize::MAX);
            for i in equalities..fac.q {
                if r[i] > 0.0 && u[i] / r[i] < t1.0 {
                    t1 = (u[i] / r[i], i);
                }
            }
            // Full step: the primal step that makes the margin hold.
            let zn = normal.dot(&z[..n]);
            let t2 = if fac.distance(&d) > PIVOT && zn > 0.0 {
                -s / zn
            } else {
                Real::INFINITY
            };
            let t = t1.0.min(t2);
            if !t.is_finite() {
                return None;
            }
            for (ui, &ri) in u.iter_mut().zip(&r[..fac.q]) {
                *ui -= t * ri;
            }
            added += t;
            if t2.is_finite() {
                for (x, &zi) in f[..n].iter_mut().zip(&z[..n]) {
                    *x += t * zi;
                }
            }
            if t2 <= t1.0 {
                u[fac.q] = added;
                active[fac.q] = c;
                if !fac.add(&mut d) {
                    return None;
                }
                break;
            }
            let i = t1.1;
            fac.drop(i);
            active.copy_within(i + 1..=fac.q, i);
            u.copy_within(i + 1..=fac.q, i);
            s = qp.slack(c, &f);
        }
    }
    kkt(&qp, &f[..n], &active[..fac.q], &u[..fac.q], equalities).then_some(f)
}

/// Checks the KKT conditions of the force rule: feasibility, active margins
/// at their floor with u ≥ 0, and stationarity H f = Σ u_i n_i.
fn kkt(qp: &ForceRule, f: &[Real], active: &[Constraint], u: &[Real], equalities: usize) -> bool {
    let p = qp.p;
    let tol = p.tolerance(f);
    if !p.feasible(f, qp.floor, tol) {
        return false;
    }
    let mut g = [0.0; MAX_VARS];
    for ((x, &fv), &w) in g.iter_mut().zip(f).zip(&p.root_weight) {
        *x = w * w * fv;
    }
    for (i, (&c, &ui)) in active.iter().zip(u).enumerate() {
        if i >= equalities && (ui < -tol || qp.slack(c, f).abs() > tol) {
            return false;
        }
        qp.normal(c).subtract(ui, &mut g);
    }
    g.iter().all(|x| x.abs() <= tol)
}

/// [`crate::stability::stability_margin`] by the dense methods, or `None`
/// where they report trouble (module docs).
pub fn stability_margin(
    contacts: &[Contact],
    centroid: Vector,
    weight: Real,
    with_forces: bool,
) -> Option<Margin> {
    let none = Margin::unsolved;
    if contacts.is_empty() {
        return Some(none(StabilityStatus::NoEquilibrium));
    }
    WORKSPACE.with_borrow_mut(|w| {
        let p = &mut w.problem;
        if !p.fill(contacts, centroid, weight) {
            return None;
        }
        let d = match solve_lp(p, &mut w.eliminated, &mut w.table)? {
            Lp::NoEquilibrium => return Some(none(StabilityStatus::NoEquilibrium)),
            Lp::Optimal(d) => d,
        };
        let (d, status) = judge(d, contacts);
        let fmax = contacts.iter().map(|c| c.fmax).fold(0.0, Real::max);
        let mut forces = Vec::new();
        if with_forces {
            let f = least_norm_forces(p, &mut w.factors, d - FORCE_RULE_TOLERANCE * fmax)?;
            let mut v = 0;
            forces.extend(contacts.iter().map(|c| {
                let (x, y) = (right_of(c.normal), c.normal);
                match c.mode {
                    Mode::Stick => {
                        v += 2;
                        x * f[v - 2] + y * f[v - 1]
                    }
                    Mode::Slide { sigma } => {
                        v += 1;
                        (x * (sigma * c.mu) + y) * f[v - 1]
                    }
                }
            }));
        }
        Some(Margin {
            status,
            d: Some(d),
            forces,
            fallback: false,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vector;

    fn floor(x: Real, mu: Real, mode: Mode) -> Contact {
        Contact {
            point: vector(x, 0.0),
            normal: vector(0.0, 1.0),
            mu,
            fmax: 10.0,
            mode,
        }
    }

    fn finger(point: Vector, normal: Vector) -> Contact {
        Contact {
            point,
            normal,
            mu: 0.5,
            fmax: 10.0,
            mode: Mode::Stick,
        }
    }

    #[test]
    fn box_on_two_corners_shares_its_weight() {
        // d = min(0.5, 10 − 0.5, μ·0.5/√(1+μ²)) with μ = 0.5, and the least
        // forces are the vertical halves of the weight.
        let c = [floor(-2.0, 0.5, Mode::Stick), floor(2.0, 0.5, Mode::Stick)];
        let m = stability_margin(&c, vector(0.0, 1.0), 1.0, true).unwrap();
        assert_eq!(m.status, StabilityStatus::Stable);
        assert!(
            (m.d.unwrap() - 0.25 / 1.25f64.sqrt()).abs() < 1e-12,
            "{m:?}"
        );
        for f in &m.forces {
            assert!((f.y - 0.5).abs() < 1e-9 && f.x.abs() < 1e-9, "{f:?}");
        }
    }

    #[test]
    fn a_single_corner_cannot_balance_an_offset_weight() {
        let c = [floor(2.0, 0.5, Mode::Stick)];
        let m = stability_margin(&c, vector(0.0, 1.0), 1.0, true).unwrap();
        assert_eq!((m.status, m.d), (StabilityStatus::NoEquilibrium, None));
    }

    #[test]
    fn sliding_without_a_push_has_no_equilibrium() {
        let slide = Mode::Slide { sigma: 1.0 };
        let c = [floor(-2.0, 0.5, slide), floor(2.0, 0.5, slide)];
        let m = stability_margin(&c, vector(0.0, 1.0), 1.0, false).unwrap();
        assert_eq!(m.status, StabilityStatus::NoEquilibrium);
    }

    #[test]
    fn a_pushed_sliding_box_rides_the_cone_edges() {
        // Sliding right (friction along −x, σ = −1) on both corners, pushed
        // at the height of the centroid: each corner's force lies on its cone
        // edge, f_x = −μ f_y.
        let slide = Mode::Slide { sigma: -1.0 };
        let c = [
            floor(-2.0, 0.3, slide),
            floor(2.0, 0.3, slide),
            finger(vector(-2.0, 1.0), vector(1.0, 0.0)),
        ];
        let m = stability_margin(&c, vector(0.0, 1.0), 1.0, true).unwrap();
        assert_eq!(m.status, StabilityStatus::Stable, "{m:?}");
        for f in &m.forces[..2] {
            assert!((f.x + 0.3 * f.y).abs() < 1e-12, "{f:?}");
        }
        let total = m.forces.iter().fold(vector(0.0, 0.0), |s, f| s + *f);
        assert!((total - vector(0.0, 1.0)).length() < 1e-12, "{total:?}");
    }

    #[test]
    fn coincident_contacts_leave_a_dependent_balance_row() {
        // Two floor contacts at one point below the centroid: the moment row
        // is a multiple of the x force row, yet balance holds.
        let c = [floor(0.0, 0.5, Mode::Stick), floor(0.0, 0.5, Mode::Stick)];
        let m = stability_margin(&c, vector(0.0, 1.0), 1.0, true).unwrap();
        assert_eq!(m.status, StabilityStatus::Stable, "{m:?}");
        assert!(
            (m.d.unwrap() - 0.25 / 1.25f64.sqrt()).abs() < 1e-12,
            "{m:?}"
        );
    }

    #[test]
    fn too_many_contacts_are_left_to_clarabel() {
        let c: Vec<Contact> = (0..=MAX_CONTACTS)
            .map(|i| floor(i as Real, 0.5, Mode::Stick))
            .collect();
        assert!(stability_margin(&c, vector(3.0, 1.0), 1.0, false).is_none());
    }
}
