//! Clarabel's interior-point method on the stability LP and the force-rule
//! QP: the reference solver, and the fallback of [`super::dense`].
//!
//! Balance feasibility is decided before the LP by least squares (nalgebra's
//! SVD), since with d free the inequalities can always be met and the
//! interior-point method reports infeasibility less reliably than it solves.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};

use super::{Contact, FORCE_RULE_TOLERANCE, Margin, Mode, StabilityStatus, cone_norm, judge};
use crate::math::{Real, Vector, cross};

pub(super) fn settings() -> DefaultSettings<Real> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .tol_feas(1e-10)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_infeas_abs(1e-10)
        .tol_infeas_rel(1e-10)
        .max_iter(200)
        .build()
        .expect("the settings are valid")
}

/// Dense row-major constraints `A z + s = b`, `s` in the zero cone for the
/// first `equalities` rows and in the non-negative cone after.
struct Constraints {
    columns: usize,
    rows: Vec<Vec<Real>>,
    b: Vec<Real>,
    equalities: usize,
}

impl Constraints {
    fn matrix(&self) -> CscMatrix<Real> {
        let m = self.rows.len();
        let mut colptr = vec![0];
        let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
        for c in 0..self.columns {
            for (r, row) in self.rows.iter().enumerate() {
                if row[c] != 0.0 {
                    rowval.push(r);
                    nzval.push(row[c]);
                }
            }
            colptr.push(rowval.len());
        }
        CscMatrix::new(m, self.columns, colptr, rowval, nzval)
    }

    fn cones(&self) -> Vec<SupportedConeT<Real>> {
        vec![
            ZeroConeT(self.equalities),
            NonnegativeConeT(self.rows.len() - self.equalities),
        ]
    }
}

/// Whether the equalities (balance and sliding) have a solution. With d free
/// the inequalities can always be met, so this alone decides feasibility; it
/// is settled here by least squares (nalgebra's SVD) rather than left to the
/// interior-point method, which reports infeasibility less reliably.
fn balance_possible(cons: &Constraints) -> bool {
    let (m, n) = (cons.equalities, cons.columns - 1);
    // Rows are equilibrated first: moment rows scale with the scene's size.
    let norms: Vec<Real> = (0..m)
        .map(|r| cons.rows[r][..n].iter().map(|v| v * v).sum::<Real>().sqrt())
        .collect();
    if (0..m).any(|r| norms[r] == 0.0 && cons.b[r] != 0.0) {
        return false;
    }
    let e = nalgebra::DMatrix::from_fn(m, n, |r, c| {
        if norms[r] > 0.0 {
            cons.rows[r][c] / norms[r]
        } else {
            0.0
        }
    });
    let g = nalgebra::DVector::from_fn(m, |r, _| {
        if norms[r] > 0.0 {
            cons.b[r] / norms[r]
        } else {
            0.0
        }
    });
    let svd = e.clone().svd(true, true);
    let Ok(x) = svd.solve(&g, 1e-10) else {
        return false;
    };
    (&e * &x - &g).amax() <= 1e-9 * g.amax().max(1.0)
}

/// Builds the LP of section 4.2 over z = [f_1x, f_1y, ..., f_nx, f_ny, d].
fn constraints(contacts: &[Contact], centroid: Vector, weight: Real) -> Constraints {
    let n = contacts.len();
    let columns = 2 * n + 1;
    let zero = || vec![0.0; columns];
    let mut rows = vec![zero(), zero(), zero()];
    let mut b = vec![0.0, weight, 0.0];
    // W R f = -M g: the contact forces carry the weight, and their moments
    // about the centroid cancel (gravity acts at the centroid).
    for (i, c) in contacts.iter().enumerate() {
        let (x, y) = c.axes();
        let p = c.point - centroid;
        rows[0][2 * i] = x.x;
        rows[0][2 * i + 1] = y.x;
        rows[1][2 * i] = x.y;
        rows[1][2 * i + 1] = y.y;
        rows[2][2 * i] = cross(p, x);
        rows[2][2 * i + 1] = cross(p, y);
    }
    // B f = 0 for sliding contacts (eq. 5): μ f_y - σ f_x = 0.
    for (i, c) in contacts.iter().enumerate() {
        if let Mode::Slide { sigma } = c.mode {
            let mut r = zero();
            r[2 * i] = -sigma;
            r[2 * i + 1] = c.mu;
            rows.push(r);
            b.push(0.0);
        }
    }
    let equalities = rows.len();
    // A f - c ≥ d, written as -(A f) + d ≤ -c.
    for (i, c) in contacts.iter().enumerate() {
        let k = cone_norm(c.mu);
        let mut lower = zero();
        lower[2 * i + 1] = -1.0;
        lower[2 * n] = 1.0;
        rows.push(lower);
        b.push(0.0);
        let mut upper = zero();
        upper[2 * i + 1] = 1.0;
        upper[2 * n] = 1.0;
        rows.push(upper);
        b.push(c.fmax);
        if c.mode == Mode::Stick {
            for s in [1.0, -1.0] {
                let mut r = zero();
                r[2 * i] = s / k;
                r[2 * i + 1] = -c.mu / k;
                r[2 * n] = 1.0;
                rows.push(r);
                b.push(0.0);
            }
        }
    }
    Constraints {
        columns,
        rows,
        b,
        equalities,
    }
}

/// The largest stability margin d of the contacts (eq. 8) and, when
/// `with_forces`, the contact forces by the force rule (module docs).
///
/// `centroid` is where the weight `weight` acts (along -y); forces act on the object.
pub fn stability_margin(
    contacts: &[Contact],
    centroid: Vector,
    weight: Real,
    with_forces: bool,
) -> Margin {
    let failed = Margin::unsolved;
    if contacts.is_empty() {
        return failed(StabilityStatus::NoEquilibrium);
    }
    let n = contacts.len();
    let cons = constraints(contacts, centroid, weight);
    if !balance_possible(&cons) {
        return failed(StabilityStatus::NoEquilibrium);
    }
    let a = cons.matrix();
    let mut q = vec![0.0; 2 * n + 1];
    q[2 * n] = -1.0;
    let p = CscMatrix::zeros((2 * n + 1, 2 * n + 1));
    let Ok(mut solver) = DefaultSolver::new(&p, &q, &a, &cons.b, &cons.cones(), settings()) else {
        return failed(StabilityStatus::SolverFailed);
    };
    solver.solve();
    let d = match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => solver.solution.x[2 * n],
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            return failed(StabilityStatus::NoEquilibrium);
        }
        _ => return failed(StabilityStatus::SolverFailed),
    };
    let (d, status) = judge(d, contacts);
    let fscale = contacts.iter().map(|c| c.fmax).fold(0.0, Real::max);
    if !with_forces {
        return Margin {
            status,
            d: Some(d),
            forces: Vec::new(),
            fallback: false,
        };
    }
    // The force rule: least-norm forces with margin ≥ d - δ.
    let mut cons = cons;
    let mut row = vec![0.0; 2 * n + 1];
    row[2 * n] = -1.0;
    cons.rows.push(row);
    cons.b.push(-(d - FORCE_RULE_TOLERANCE * fscale));
    let a = cons.matrix();
    let diag: Vec<Real> = (0..=2 * n)
        .map(|i| if i < 2 * n { 1.0 } else { 0.0 })
        .collect();
    let p = CscMatrix::new(
        2 * n + 1,
        2 * n + 1,
        (0..=2 * n + 1).map(|i| i.min(2 * n)).collect(),
        (0..2 * n).collect(),
        diag[..2 * n].to_vec(),
    );
    let q = vec![0.0; 2 * n + 1];
    let Ok(mut solver) = DefaultSolver::new(&p, &q, &a, &cons.b, &cons.cones(), settings()) else {
        return failed(StabilityStatus::SolverFailed);
    };
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        _ => return failed(StabilityStatus::SolverFailed),
    }
    let x = &solver.solution.x;
    let forces = contacts
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let (ax, ay) = c.axes();
            ax * x[2 * i] + ay * x[2 * i + 1]
        })
        .collect();
    Margin {
        status,
        d: Some(d),
        forces,
        fallback: false,
    }
}
