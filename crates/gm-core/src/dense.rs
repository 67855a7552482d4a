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
//! methods below work in place on small stack buffers and allocate nothing.
//!
//! # The LP (section 4.2)
//! Primal simplex on a dictionary x_B = β + D x_N (Chvátal, *Linear
//! Programming*, 1983, ch. 2-3) over the free forces f and margin d, with one
//! slack s_k = margin_k(f) − d ≥ 0 per margin of eq. 1-7 and one variable
//! a_k = e_k − E_k f per balance equality (eq. 10 and W R f = M g), which must
//! end at zero.
//! 1. The equalities are pivoted out by Gauss–Jordan elimination with complete
//!    pivoting: each a_k leaves for good and a force takes its row. An
//!    equality left without a pivot is a combination of the others and must
//!    already hold; if it is clearly violated no forces balance gravity
//!    ([`StabilityStatus::NoEquilibrium`]).
//! 2. d appears in every margin row with coefficient −1, like the auxiliary
//!    variable of Chvátal's phase 1: pivoting it in on the row of the smallest
//!    constant makes the dictionary feasible in one step.
//! 3. Simplex steps. A free force with a nonzero reduced cost enters first; once
//!    basic a free variable never leaves, so there are at most 2n such steps.
//!    Otherwise a slack enters by Dantzig's rule after a step that increased d,
//!    and by Bland's rule after a degenerate one. Cycling needs an endless run
//!    of degenerate steps, which after its first step is pure Bland, and
//!    Bland's rule cannot cycle: the method terminates.
//!
//! The result is then checked against the original data: primal feasibility
//! (balance, every margin ≥ d) and a dual certificate (λ ≥ 0, Σλ = 1,
//! Gᵀλ + Eᵀu = 0 and no duality gap), which together prove d optimal.
//!
//! # The QP (the force rule)
//! Goldfarb and Idnani's dual active-set method (Math. Programming 27, 1983),
//! following the structure of their reference implementation, with Hessian I:
//! from the unconstrained minimum f = 0 it adds the equalities, then the most
//! violated margin constraint at a time, dropping active constraints whose
//! multipliers would turn negative. Each full step strictly increases ‖f‖²,
//! so no active set repeats and the method terminates without an
//! anti-cycling rule. The result is checked by its KKT conditions:
//! feasibility, f = Σ u_i n_i over the active constraints, and u ≥ 0 for the
//! active margins.
//!
//! # Scale
//! Constraint rows are dimensionless (unit normals, rows scaled to unit norm),
//! so pivot and reduced-cost tolerances are absolute; tolerances on forces and
//! margins are relative to F, the largest of the weight and the f_max, and
//! the checks' to the largest of F and the forces found, since rounding grows
//! with the numbers involved (nearly singular balance needs forces ≫ F).

use arrayvec::ArrayVec;

use crate::math::{Real, Vector, cross, right_of};
use crate::stability::{Contact, FORCE_RULE_TOLERANCE, Margin, Mode, StabilityStatus};

/// The most contacts the dense method takes; larger sets go to clarabel.
pub const MAX_CONTACTS: usize = 16;

const MAX_VARS: usize = 2 * MAX_CONTACTS;
/// Force and moment balance, and one cone edge (eq. 5) per sliding contact.
const MAX_EQUALITIES: usize = 3 + MAX_CONTACTS;
/// d_1 and d_3 for every contact, d_2± for a sticking one.
const MAX_MARGINS: usize = 4 * MAX_CONTACTS;
/// The objective row, then margin and equality rows.
const MAX_ROWS: usize = 1 + MAX_MARGINS + MAX_EQUALITIES;
/// The constant column, then forces and d.
const MAX_COLUMNS: usize = 2 + MAX_VARS;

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

/// One margin: `a · (f_x, f_y)` of the contact whose f_x is variable `var`,
/// plus `c`, must be at least d.
#[derive(Clone, Copy, Debug)]
struct MarginRow {
    var: usize,
    a: [Real; 2],
    c: Real,
}

impl MarginRow {
    fn value(&self, f: &[Real]) -> Real {
        self.a[0] * f[self.var] + self.a[1] * f[self.var + 1] + self.c
    }
}

/// The LP data over the forces f = [f_1x, f_1y, ..., f_nx, f_ny].
struct Problem {
    vars: usize,
    /// Equality rows E (unit norm), row-major with stride `vars`.
    eq: ArrayVec<Real, { MAX_EQUALITIES * MAX_VARS }>,
    /// Their right-hand sides e.
    rhs: ArrayVec<Real, MAX_EQUALITIES>,
    margins: ArrayVec<MarginRow, MAX_MARGINS>,
    /// F: the largest of the weight and the f_max.
    scale: Real,
}

impl Problem {
    fn new(contacts: &[Contact], centroid: Vector, weight: Real) -> Option<Self> {
        if contacts.len() > MAX_CONTACTS {
            return None;
        }
        let vars = 2 * contacts.len();
        let scale = contacts
            .iter()
            .map(|c| c.fmax)
            .fold(weight.abs(), Real::max);
        if !(scale.is_finite() && scale > 0.0) {
            return None;
        }
        let mut p = Problem {
            vars,
            eq: ArrayVec::new(),
            rhs: ArrayVec::new(),
            margins: ArrayVec::new(),
            scale,
        };
        // W R f = -M g: the forces carry the weight and their moments about
        // the centroid cancel.
        let mut balance = [[0.0; MAX_VARS]; 3];
        for (i, c) in contacts.iter().enumerate() {
            let (x, y) = (right_of(c.normal), c.normal);
            let r = c.point - centroid;
            for (k, v) in [x, y].into_iter().enumerate() {
                balance[0][2 * i + k] = v.x;
                balance[1][2 * i + k] = v.y;
                balance[2][2 * i + k] = cross(r, v);
            }
        }
        for (row, b) in balance.iter().zip([0.0, weight, 0.0]) {
            p.push_equality(&row[..vars], b);
        }
        for (i, c) in contacts.iter().enumerate() {
            let k = (1.0 + c.mu * c.mu).sqrt();
            if let Mode::Slide { sigma } = c.mode {
                // Eq. 5: μ f_y − σ f_x = 0.
                let mut row = [0.0; MAX_VARS];
                row[2 * i] = -sigma;
                row[2 * i + 1] = c.mu;
                p.push_equality(&row[..vars], 0.0);
            }
            let var = 2 * i;
            p.margins.push(MarginRow {
                var,
                a: [0.0, 1.0],
                c: 0.0,
            });
            p.margins.push(MarginRow {
                var,
                a: [0.0, -1.0],
                c: c.fmax,
            });
            if c.mode == Mode::Stick {
                for s in [-1.0, 1.0] {
                    p.margins.push(MarginRow {
                        var,
                        a: [s / k, c.mu / k],
                        c: 0.0,
                    });
                }
            }
        }
        Some(p)
    }

    /// Adds `row · f = b`, scaled to a unit row. A zero row (the moment row
    /// when every contact is at the centroid) has b = 0 and holds anyway.
    fn push_equality(&mut self, row: &[Real], b: Real) {
        let norm = row.iter().map(|v| v * v).sum::<Real>().sqrt();
        let s = if norm > 0.0 { 1.0 / norm } else { 1.0 };
        self.eq.extend(row.iter().map(|v| v * s));
        self.rhs.push(b * s);
    }

    fn equality(&self, k: usize) -> &[Real] {
        &self.eq[k * self.vars..(k + 1) * self.vars]
    }

    fn equalities(&self) -> usize {
        self.rhs.len()
    }

    /// The tolerance of the checks of forces `f`.
    fn tolerance(&self, f: &[Real]) -> Real {
        CHECK * f.iter().fold(self.scale, |m, x| m.max(x.abs()))
    }

    /// Whether `f` balances gravity and every margin is at least `d`, within
    /// `tol`.
    fn feasible(&self, f: &[Real], d: Real, tol: Real) -> bool {
        (0..self.equalities()).all(|k| (dot(self.equality(k), f) - self.rhs[k]).abs() <= tol)
            && self.margins.iter().all(|m| m.value(f) - d >= -tol)
    }
}

fn dot(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A variable of the dictionary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Var {
    /// Force component `f[i]` (free).
    Force(usize),
    /// The margin d (free).
    D,
    /// The slack of margin row `k` (≥ 0).
    Slack(usize),
    /// The residual of equality `k` (= 0).
    Equality(usize),
}

/// A dictionary x_B = β + D x_N; row 0 is the objective d = z_0 + r x_N.
/// Column 0 holds β (z_0), column 1 + j the coefficients of `nonbasic[j]`.
struct Dictionary {
    stride: usize,
    rows: usize,
    cols: usize,
    t: ArrayVec<Real, { MAX_ROWS * MAX_COLUMNS }>,
    /// `basic[0]` stands for the objective row and is never read.
    basic: ArrayVec<Var, MAX_ROWS>,
    nonbasic: ArrayVec<Var, MAX_COLUMNS>,
}

impl Dictionary {
    /// All forces and d nonbasic at zero; every slack and equality basic.
    fn new(p: &Problem) -> Self {
        let cols = p.vars + 1;
        let stride = cols + 1;
        let mut t = ArrayVec::new();
        let mut basic = ArrayVec::new();
        let zeros = |t: &mut ArrayVec<Real, { MAX_ROWS * MAX_COLUMNS }>| {
            t.extend(std::iter::repeat_n(0.0, stride));
            t.len() - stride
        };
        let o = zeros(&mut t);
        t[o + stride - 1] = 1.0;
        basic.push(Var::D);
        for (k, m) in p.margins.iter().enumerate() {
            let o = zeros(&mut t);
            t[o] = m.c;
            t[o + 1 + m.var] = m.a[0];
            t[o + 2 + m.var] = m.a[1];
            t[o + stride - 1] = -1.0;
            basic.push(Var::Slack(k));
        }
        for k in 0..p.equalities() {
            let o = zeros(&mut t);
            t[o] = p.rhs[k];
            for (x, e) in t[o + 1..o + 1 + p.vars].iter_mut().zip(p.equality(k)) {
                *x = -e;
            }
            basic.push(Var::Equality(k));
        }
        let mut nonbasic: ArrayVec<Var, MAX_COLUMNS> = (0..p.vars).map(Var::Force).collect();
        nonbasic.push(Var::D);
        Dictionary {
            stride,
            rows: basic.len(),
            cols,
            t,
            basic,
            nonbasic,
        }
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
        let (s, w) = (self.stride, self.cols + 1);
        let mut row = [0.0; MAX_COLUMNS];
        let inv = 1.0 / self.t[r * s + 1 + c];
        for (x, &v) in row.iter_mut().zip(&self.t[r * s..r * s + w]) {
            *x = -v * inv;
        }
        row[1 + c] = inv;
        self.t[r * s..r * s + w].copy_from_slice(&row[..w]);
        for i in (0..self.rows).filter(|&i| i != r) {
            let line = &mut self.t[i * s..i * s + w];
            let f = line[1 + c];
            if f != 0.0 {
                line[1 + c] = 0.0;
                for (x, &v) in line.iter_mut().zip(&row[..w]) {
                    *x += f * v;
                }
            }
        }
        std::mem::swap(&mut self.basic[r], &mut self.nonbasic[c]);
    }

    /// Removes nonbasic column `c` (a left equality, fixed at zero).
    fn remove_column(&mut self, c: usize) {
        let last = self.cols - 1;
        for i in 0..self.rows {
            self.t[i * self.stride + 1 + c] = self.t[i * self.stride + 1 + last];
        }
        self.nonbasic.swap_remove(c);
        self.cols -= 1;
    }

    /// Removes row `r` (a dependent equality).
    fn remove_row(&mut self, r: usize) {
        let last = self.rows - 1;
        let s = self.stride;
        self.t.copy_within(last * s..(last + 1) * s, r * s);
        self.t.truncate(last * s);
        self.basic.swap_remove(r);
        self.rows -= 1;
    }
}

/// The LP's outcome.
enum Lp {
    NoEquilibrium,
    Optimal(Real),
}

/// Solves the LP (module docs); `None` on trouble.
fn solve_lp(p: &Problem) -> Option<Lp> {
    let mut t = Dictionary::new(p);
    // Which force took each equality's row: (equality, force variable).
    let mut pivots: ArrayVec<(usize, usize), MAX_EQUALITIES> = ArrayVec::new();

    // 1. Pivot the equalities out, largest pivot first.
    loop {
        let mut best = (0.0, 0, 0);
        let mut any = false;
        for i in 1..t.rows {
            if !matches!(t.basic[i], Var::Equality(_)) {
                continue;
            }
            any = true;
            for j in 0..t.cols {
                if matches!(t.nonbasic[j], Var::Force(_)) && t.coef(i, j).abs() > best.0 {
                    best = (t.coef(i, j).abs(), i, j);
                }
            }
        }
        if !any {
            break;
        }
        let (size, r, c) = best;
        if size <= PIVOT {
            // The rest are combinations of the pivoted rows: each must hold.
            let worst = (1..t.rows)
                .filter(|&i| matches!(t.basic[i], Var::Equality(_)))
                .map(|i| t.constant(i).abs())
                .fold(0.0, Real::max);
            if worst > AMBIGUOUS * p.scale {
                return Some(Lp::NoEquilibrium);
            }
            if worst > CHECK * p.scale {
                return None;
            }
            for i in (1..t.rows).rev() {
                if matches!(t.basic[i], Var::Equality(_)) {
                    t.remove_row(i);
                }
            }
            break;
        }
        let (Var::Equality(k), Var::Force(v)) = (t.basic[r], t.nonbasic[c]) else {
            unreachable!("equality rows pivot on force columns");
        };
        pivots.push((k, v));
        t.pivot(r, c);
        t.remove_column(c);
    }

    // 2. d enters on the row of the smallest constant: every slack ≥ 0.
    let dcol = t.nonbasic.iter().position(|&v| v == Var::D)?;
    let r = (1..t.rows)
        .filter(|&i| matches!(t.basic[i], Var::Slack(_)))
        .min_by(|&a, &b| t.constant(a).total_cmp(&t.constant(b)))?;
    t.pivot(r, dcol);

    // 3. Simplex steps (module docs for the rules).
    let step_zero = ZERO * p.scale;
    let mut bland = false;
    let mut steps = 0;
    loop {
        steps += 1;
        if steps > MAX_STEPS {
            return None;
        }
        let free = (0..t.cols)
            .find(|&j| matches!(t.nonbasic[j], Var::Force(_)) && t.coef(0, j).abs() > COST);
        let (c, dir) = match free {
            Some(j) => (j, t.coef(0, j).signum()),
            None => {
                let slacks = (0..t.cols)
                    .filter(|&j| matches!(t.nonbasic[j], Var::Slack(_)) && t.coef(0, j) > COST);
                let pick = if bland {
                    slacks.min_by_key(|&j| slack_index(t.nonbasic[j]))
                } else {
                    slacks.max_by(|&a, &b| t.coef(0, a).total_cmp(&t.coef(0, b)))
                };
                match pick {
                    Some(j) => (j, 1.0),
                    None => break,
                }
            }
        };
        // Ratio test over the basic slacks (free basics have no bound).
        let ratio = |i: usize| {
            let a = t.coef(i, c) * dir;
            (matches!(t.basic[i], Var::Slack(_)) && a < -PIVOT).then(|| t.constant(i).max(0.0) / -a)
        };
        let least = (1..t.rows)
            .filter_map(ratio)
            .fold(Real::INFINITY, Real::min);
        if !least.is_finite() {
            return None;
        }
        let ties = (1..t.rows).filter(|&i| ratio(i).is_some_and(|q| q <= least + step_zero));
        let r = if bland {
            ties.min_by_key(|&i| slack_index(t.basic[i]))
        } else {
            ties.max_by(|&a, &b| t.coef(a, c).abs().total_cmp(&t.coef(b, c).abs()))
        }?;
        bland = least <= step_zero;
        t.pivot(r, c);
    }

    // The solution: nonbasic variables are zero.
    let mut f = [0.0; MAX_VARS];
    let mut d = None;
    for i in 1..t.rows {
        match t.basic[i] {
            Var::Force(v) => f[v] = t.constant(i),
            Var::D => d = Some(t.constant(i)),
            _ => {}
        }
    }
    let d = d?;
    // λ_k = −r_k for the nonbasic slacks, zero for the basic ones.
    let mut lambda = [0.0; MAX_MARGINS];
    for j in 0..t.cols {
        if let Var::Slack(k) = t.nonbasic[j] {
            lambda[k] = -t.coef(0, j);
        }
    }
    let lambda = &lambda[..p.margins.len()];
    let f = &f[..p.vars];
    let tol = p.tolerance(f);
    (p.feasible(f, d, tol) && optimal(p, d, lambda, &pivots, tol)).then_some(Lp::Optimal(d))
}

fn slack_index(v: Var) -> usize {
    match v {
        Var::Slack(k) => k,
        _ => usize::MAX,
    }
}

/// Checks the dual certificate of `d`: λ ≥ 0, Σλ = 1, Gᵀλ + Eᵀu = 0 for
/// some u, and d = λᵀc − uᵀe (weak duality then bounds every feasible d by
/// this value), the gap within `tol`. u is solved on the pivoted equalities
/// and columns, where the system is square; dependent equalities have u = 0.
fn optimal(p: &Problem, d: Real, lambda: &[Real], pivots: &[(usize, usize)], tol: Real) -> bool {
    if lambda.iter().any(|&l| l < -COST) || (lambda.iter().sum::<Real>() - 1.0).abs() > COST {
        return false;
    }
    let mut g = [0.0; MAX_VARS];
    for (m, &l) in p.margins.iter().zip(lambda) {
        g[m.var] += l * m.a[0];
        g[m.var + 1] += l * m.a[1];
    }
    // Column v_i of Eᵀu = −Gᵀλ, unknowns u_k for the pivoted equalities.
    let q = pivots.len();
    let mut a = [[0.0; MAX_EQUALITIES]; MAX_EQUALITIES];
    let mut u = [0.0; MAX_EQUALITIES];
    for (i, &(_, v)) in pivots.iter().enumerate() {
        for (j, &(k, _)) in pivots.iter().enumerate() {
            a[i][j] = p.equality(k)[v];
        }
        u[i] = -g[v];
    }
    if !solve_square(&mut a[..q], &mut u[..q]) {
        return false;
    }
    let size = 1.0 + u[..q].iter().fold(0.0, |m: Real, x| m.max(x.abs()));
    let mut residual = g;
    let mut dual = 0.0;
    for (&(k, _), &uk) in pivots.iter().zip(&u) {
        for (r, e) in residual.iter_mut().zip(p.equality(k)) {
            *r += e * uk;
        }
        dual -= uk * p.rhs[k];
    }
    dual += p
        .margins
        .iter()
        .zip(lambda)
        .map(|(m, l)| l * m.c)
        .sum::<Real>();
    residual[..p.vars].iter().all(|r| r.abs() <= COST * size) && (d - dual).abs() <= tol * size
}

/// Solves `a x = b` in place (`b` becomes x) by Gaussian elimination with
/// partial pivoting; false if `a` is singular.
fn solve_square(a: &mut [[Real; MAX_EQUALITIES]], b: &mut [Real]) -> bool {
    let n = b.len();
    for col in 0..n {
        let Some(piv) = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
        else {
            return false;
        };
        if a[piv][col].abs() <= PIVOT {
            return false;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let (top, rest) = a.split_at_mut(col + 1);
        let pivot = &top[col];
        for (i, row) in (col + 1..n).zip(rest.iter_mut()) {
            let m = row[col] / pivot[col];
            for (x, &y) in row[col..n].iter_mut().zip(&pivot[col..n]) {
                *x -= m * y;
            }
            b[i] -= m * b[col];
        }
    }
    for i in (0..n).rev() {
        let s: Real = (i + 1..n).map(|j| a[i][j] * b[j]).sum();
        b[i] = (b[i] - s) / a[i][i];
    }
    true
}

/// A constraint of the QP.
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

impl ForceRule<'_> {
    /// The constraint's unit normal n, dense.
    fn normal(&self, c: Constraint) -> [Real; MAX_VARS] {
        let mut n = [0.0; MAX_VARS];
        match c {
            Constraint::Equality(k) => n[..self.p.vars].copy_from_slice(self.p.equality(k)),
            Constraint::Margin(k) => {
                let m = &self.p.margins[k];
                n[m.var] = m.a[0];
                n[m.var + 1] = m.a[1];
            }
        }
        n
    }

    /// n·f − b: zero on an equality, ≥ 0 where a margin holds.
    fn slack(&self, c: Constraint, f: &[Real]) -> Real {
        match c {
            Constraint::Equality(k) => dot(self.p.equality(k), f) - self.p.rhs[k],
            Constraint::Margin(k) => self.p.margins[k].value(f) - self.floor,
        }
    }
}

/// The orthogonal factorisation of Goldfarb–Idnani with Hessian I: the first
/// `q` columns of J span the active normals N = J₁ R, R upper triangular.
/// Both are column-major, `n × n`.
struct Factors {
    n: usize,
    q: usize,
    j: ArrayVec<Real, { MAX_VARS * MAX_VARS }>,
    r: ArrayVec<Real, { MAX_VARS * MAX_VARS }>,
}

impl Factors {
    fn new(n: usize) -> Self {
        let mut j = ArrayVec::new();
        j.extend((0..n * n).map(|k| if k % (n + 1) == 0 { 1.0 } else { 0.0 }));
        let mut r = ArrayVec::new();
        r.extend(std::iter::repeat_n(0.0, n * n));
        Factors { n, q: 0, j, r }
    }

    fn col(&self, k: usize) -> &[Real] {
        &self.j[k * self.n..(k + 1) * self.n]
    }

    /// d = Jᵀ n, z = J₂ d₂ (the primal step) and r = R⁻¹ d₁ (the dual step).
    fn directions(
        &self,
        normal: &[Real],
        d: &mut [Real; MAX_VARS],
        z: &mut [Real; MAX_VARS],
        r: &mut [Real; MAX_VARS],
    ) {
        let n = self.n;
        for (k, dk) in d[..n].iter_mut().enumerate() {
            *dk = dot(self.col(k), &normal[..n]);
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

    /// Makes the constraint with `d = Jᵀ n` active: Givens rotations reduce
    /// d₂ to its first entry, and d₁ becomes R's new column. False if the
    /// normal depends on the active ones.
    fn add(&mut self, d: &mut [Real; MAX_VARS]) -> bool {
        let n = self.n;
        for k in (self.q + 1..n).rev() {
            let Some((c, s, h)) = givens(d[k - 1], d[k]) else {
                continue;
            };
            (d[k - 1], d[k]) = (h, 0.0);
            let (a, b) = self.j.split_at_mut(k * n);
            rotate(&mut a[(k - 1) * n..], &mut b[..n], c, s);
        }
        let q = self.q;
        self.r[q * n..q * n + q + 1].copy_from_slice(&d[..=q]);
        self.q += 1;
        d[q].abs() > PIVOT
    }

    /// Drops active constraint `i` and restores R's triangle by Givens
    /// rotations on its rows and J's columns.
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
            rotate(&mut a[k * n..], &mut b[..n], c, s);
        }
    }
}

/// The Givens reflection [c s; s −c] that maps (a, b) to (h, 0), h ≥ 0, as
/// (c, s, h); `None` if b is already zero.
fn givens(a: Real, b: Real) -> Option<(Real, Real, Real)> {
    if b == 0.0 {
        return None;
    }
    let h = a.hypot(b);
    Some((a / h, b / h, h))
}

/// Applies the reflection [c s; s −c] to the column pair (x, y).
fn rotate(x: &mut [Real], y: &mut [Real], c: Real, s: Real) {
    for (u, v) in x.iter_mut().zip(y.iter_mut()) {
        let (a, b) = (*u, *v);
        *u = c * a + s * b;
        *v = s * a - c * b;
    }
}

/// The least-norm forces with every margin ≥ `floor` (module docs); `None`
/// on trouble.
fn least_norm_forces(p: &Problem, floor: Real) -> Option<[Real; MAX_VARS]> {
    let qp = ForceRule { p, floor };
    let n = p.vars;
    let tol = CHECK * p.scale;
    let mut fac = Factors::new(n);
    let mut f = [0.0; MAX_VARS];
    let mut active: ArrayVec<Constraint, MAX_VARS> = ArrayVec::new();
    let mut u = [0.0; MAX_VARS];
    let (mut d, mut z, mut r) = ([0.0; MAX_VARS], [0.0; MAX_VARS], [0.0; MAX_VARS]);

    for k in 0..p.equalities() {
        let c = Constraint::Equality(k);
        let normal = qp.normal(c);
        fac.directions(&normal, &mut d, &mut z, &mut r);
        if d[fac.q..n].iter().map(|x| x * x).sum::<Real>().sqrt() <= PIVOT {
            // A combination of the active equalities: it must hold already.
            if qp.slack(c, &f).abs() > tol {
                return None;
            }
            continue;
        }
        let t = -qp.slack(c, &f) / dot(&z[..n], &normal[..n]);
        for (x, &zi) in f[..n].iter_mut().zip(&z[..n]) {
            *x += t * zi;
        }
        for (ui, &ri) in u.iter_mut().zip(&r[..fac.q]) {
            *ui -= t * ri;
        }
        u[fac.q] = t;
        if !fac.add(&mut d) {
            return None;
        }
        active.push(c);
    }
    let equalities = active.len();

    let mut steps = 0;
    // The most violated margin, while one is violated.
    while let Some((k, s)) = (0..p.margins.len())
        .filter(|&k| !active.contains(&Constraint::Margin(k)))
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
            // Partial step: the largest dual step keeping u ≥ 0 on the active margins.
            let mut t1 = (Real::INFINITY, usize::MAX);
            for i in equalities..fac.q {
                if r[i] > 0.0 && u[i] / r[i] < t1.0 {
                    t1 = (u[i] / r[i], i);
                }
            }
            // Full step: the primal step that makes the margin hold.
            let zn = dot(&z[..n], &normal[..n]);
            let t2 = if d[fac.q..n].iter().map(|x| x * x).sum::<Real>().sqrt() > PIVOT && zn > 0.0 {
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
                if !fac.add(&mut d) {
                    return None;
                }
                active.push(c);
                break;
            }
            let i = t1.1;
            fac.drop(i);
            active.remove(i);
            u.copy_within(i + 1..=fac.q, i);
            s = qp.slack(c, &f);
        }
    }
    kkt(&qp, &f[..n], &active, &u[..active.len()], equalities).then_some(f)
}

/// Checks the KKT conditions of the force rule: feasibility, active margins
/// at their floor with u ≥ 0, and stationarity f = Σ u_i n_i.
fn kkt(qp: &ForceRule, f: &[Real], active: &[Constraint], u: &[Real], equalities: usize) -> bool {
    let tol = qp.p.tolerance(f);
    if !qp.p.feasible(f, qp.floor, tol) {
        return false;
    }
    let mut g = [0.0; MAX_VARS];
    g[..f.len()].copy_from_slice(f);
    for (i, (&c, &ui)) in active.iter().zip(u).enumerate() {
        if i >= equalities && (ui < -tol || qp.slack(c, f).abs() > tol) {
            return false;
        }
        for (x, nv) in g.iter_mut().zip(qp.normal(c)) {
            *x -= ui * nv;
        }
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
    let none = |status| Margin {
        status,
        d: None,
        forces: Vec::new(),
        fallback: false,
    };
    if contacts.is_empty() {
        return Some(none(StabilityStatus::NoEquilibrium));
    }
    let p = Problem::new(contacts, centroid, weight)?;
    let d = match solve_lp(&p)? {
        Lp::NoEquilibrium => return Some(none(StabilityStatus::NoEquilibrium)),
        Lp::Optimal(d) => d,
    };
    let status = if d > 0.0 {
        StabilityStatus::Stable
    } else {
        StabilityStatus::Unstable
    };
    let forces = if with_forces {
        let fmax = contacts.iter().map(|c| c.fmax).fold(0.0, Real::max);
        let f = least_norm_forces(&p, d - FORCE_RULE_TOLERANCE * fmax)?;
        contacts
            .iter()
            .enumerate()
            .map(|(i, c)| right_of(c.normal) * f[2 * i] + c.normal * f[2 * i + 1])
            .collect()
    } else {
        Vec::new()
    };
    Some(Margin {
        status,
        d: Some(d),
        forces,
        fallback: false,
    })
}
