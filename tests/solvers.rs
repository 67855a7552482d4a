//! The dense solver against clarabel, the reference, on random contact sets
//! (issue 6): the same status, the same d and the same forces under the force
//! rule, plus the invariants of every dense result.
//!
//! Tolerances. Both solve the same LP; clarabel stops at relative accuracy
//! 1e-10 and the dense simplex is exact up to rounding, so d agrees within
//! 1e-7 · max(1, |d|): absolutely where d is of the size of the forces
//! (margins are at most f_max/2 ≤ 10 here), relatively where nearly singular
//! balance drives the forces and d to thousands. The force rule's
//! QP has a unique solution, so the forces agree to the solvers' accuracy,
//! taken as 1e-6 · f_max (the largest f_max of the set) per component: the
//! rule's region has width δ = 1e-6 · f_max, and clarabel's forces are only as
//! accurate as its d and its QP.
//!
//! Where the reference is not one, the dense answer is certified here
//! instead, by code independent of the solver:
//! - clarabel fails to converge on some sets whose balance equations have no
//!   solution; the dense NoEquilibrium is then certified by the equations'
//!   least-squares residual. On a few others it fails on a solvable LP and is
//!   asked again on equivalent ones ([`reference`]);
//! - on thin force-rule regions clarabel's QP may stop early (AlmostSolved)
//!   a little off the solution. Where the forces differ, the dense ones are
//!   certified by the rule's KKT conditions, and clarabel's norm must respect
//!   the lower bound that the dense multipliers give by weak duality for its
//!   forces, however far they miss the constraints.

use gm_core::math::{Real, Vector, cross, right_of, vector};
use gm_core::stability::dense;
use gm_core::stability::{Contact, FORCE_RULE_TOLERANCE, Margin, Mode, Solver, StabilityStatus};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

const D_TOLERANCE: Real = 1e-7;
/// Slack of the dual bound on ½‖f‖², relative to f_max²: rounding only.
const BOUND_TOLERANCE: Real = 1e-9;
const FORCE_TOLERANCE: Real = 1e-6;

/// One test case: contacts, the centroid and the weight (always 1).
struct Case {
    contacts: Vec<Contact>,
    centroid: Vector,
}

impl Case {
    /// The largest f_max.
    fn scale(&self) -> Real {
        self.contacts.iter().map(|c| c.fmax).fold(0.0, Real::max)
    }

    /// d − δ of the force rule for margin `m`.
    fn floor(&self, m: &Margin) -> Real {
        m.d.expect("a margin") - FORCE_RULE_TOLERANCE * self.scale()
    }
}

fn unit(rng: &mut StdRng) -> Vector {
    let a: Real = rng.random_range(0.0..std::f64::consts::TAU);
    vector(a.cos(), a.sin())
}

fn sigma(rng: &mut StdRng) -> Real {
    if rng.random_bool(0.5) { 1.0 } else { -1.0 }
}

fn contact(rng: &mut StdRng, point: Vector, normal: Vector, mode: Mode) -> Contact {
    Contact {
        point,
        normal,
        mu: rng.random_range(0.0..=1.0),
        fmax: rng.random_range(1.0..=20.0),
        mode,
    }
}

/// 1-6 contacts at random points around the centroid with random normals; a
/// third of them slide.
fn random_case(rng: &mut StdRng) -> Case {
    let centroid = vector(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
    let n = rng.random_range(1..=6);
    let contacts = (0..n)
        .map(|_| {
            let p = centroid + vector(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
            let normal = unit(rng);
            let mode = if rng.random_bool(0.3) {
                Mode::Slide { sigma: sigma(rng) }
            } else {
                Mode::Stick
            };
            contact(rng, p, normal, mode)
        })
        .collect();
    Case { contacts, centroid }
}

/// A box of half sizes (a, b) on the floor y = 0, turned by θ ≤ 0 about its
/// bottom-right corner: resting (θ = 0, both bottom corners touch) or
/// tumbling (the corner alone), the floor contacts sticking or sliding, with
/// 0-3 fingers on its left, right and top sides.
fn box_case(rng: &mut StdRng) -> Case {
    let (a, b) = (rng.random_range(1.0..3.0), rng.random_range(0.5..2.0));
    let resting = rng.random_bool(0.5);
    let theta: Real = if resting {
        0.0
    } else {
        rng.random_range(-90.0..0.0_f64).to_radians()
    };
    let (s, c) = theta.sin_cos();
    let turn = move |v: Vector| vector(c * v.x - s * v.y, s * v.x + c * v.y);
    // Object frame at the box centre; the corner (a, -b) sits at (a, 0).
    let world = move |p: Vector| vector(a, 0.0) + turn(p - vector(a, -b));
    let floor_mode = if rng.random_bool(0.5) {
        Mode::Slide { sigma: sigma(rng) }
    } else {
        Mode::Stick
    };
    let floor_mu = rng.random_range(0.1..=0.8);
    let floor = |x: Real| Contact {
        point: vector(x, 0.0),
        normal: vector(0.0, 1.0),
        mu: floor_mu,
        fmax: 10.0,
        mode: floor_mode,
    };
    let mut contacts = vec![floor(a)];
    if resting {
        contacts.push(floor(-a));
    }
    for _ in 0..rng.random_range(0..=3) {
        let (p, n) = match rng.random_range(0..3) {
            0 => (vector(-a, rng.random_range(-b..b)), vector(1.0, 0.0)),
            1 => (vector(a, rng.random_range(-b..b)), vector(-1.0, 0.0)),
            _ => (vector(rng.random_range(-a..a), b), vector(0.0, -1.0)),
        };
        let mut f = contact(rng, world(p), turn(n), Mode::Stick);
        f.mu = rng.random_range(0.2..=1.0);
        contacts.push(f);
    }
    let offset = vector(rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1));
    Case {
        contacts,
        centroid: world(offset),
    }
}

/// Balance within 1e-8, eq. 5 on sliding contacts, every margin ≥ d − δ.
fn check_invariants(case: &Case, m: &Margin) -> Result<(), String> {
    if m.d.is_none() {
        return Ok(());
    }
    let total = m.forces.iter().fold(vector(0.0, 0.0), |s, f| s + *f);
    let moment: Real = case
        .contacts
        .iter()
        .zip(&m.forces)
        .map(|(c, f)| cross(c.point - case.centroid, *f))
        .sum();
    if (total - vector(0.0, 1.0)).length() > 1e-8 || moment.abs() > 1e-8 {
        return Err(format!("unbalanced: force {total:?}, moment {moment}"));
    }
    let floor = case.floor(m);
    for (c, f) in case.contacts.iter().zip(&m.forces) {
        let (fx, fy) = c.local(*f);
        if let Mode::Slide { sigma } = c.mode
            && (fx - sigma * c.mu * fy).abs() > 1e-8
        {
            return Err(format!("off the cone edge: {fx} vs σμ·{fy}"));
        }
        if let Some(low) = c.margins(*f).into_iter().find(|&x| x < floor - 1e-9) {
            return Err(format!("margin {low} below d − δ = {floor}"));
        }
    }
    Ok(())
}

fn dot(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The balance equations of `case` (W R f = -M g and eq. 5) as rows over the
/// local forces [f_1x, f_1y, ...], with their right-hand sides.
fn balance(case: &Case) -> Vec<(Vec<Real>, Real)> {
    let n = 2 * case.contacts.len();
    let mut rows = vec![
        (vec![0.0; n], 0.0),
        (vec![0.0; n], 1.0),
        (vec![0.0; n], 0.0),
    ];
    for (i, c) in case.contacts.iter().enumerate() {
        for (k, v) in [right_of(c.normal), c.normal].into_iter().enumerate() {
            rows[0].0[2 * i + k] = v.x;
            rows[1].0[2 * i + k] = v.y;
            rows[2].0[2 * i + k] = cross(c.point - case.centroid, v);
        }
        if let Mode::Slide { sigma } = c.mode {
            let mut r = vec![0.0; n];
            r[2 * i] = -sigma;
            r[2 * i + 1] = c.mu;
            rows.push((r, 0.0));
        }
    }
    rows
}

/// The least-squares residual min ‖E f − e‖ of the balance equations: the
/// distance of e from the span of E's columns, by modified Gram–Schmidt.
fn balance_residual(case: &Case) -> Real {
    let rows = balance(case);
    let mut e: Vec<Real> = rows.iter().map(|r| r.1).collect();
    let mut basis: Vec<Vec<Real>> = Vec::new();
    for j in 0..2 * case.contacts.len() {
        let mut v: Vec<Real> = rows.iter().map(|r| r.0[j]).collect();
        for b in &basis {
            let p = dot(&v, b);
            v.iter_mut().zip(b).for_each(|(x, y)| *x -= p * y);
        }
        let norm = dot(&v, &v).sqrt();
        if norm > 1e-9 {
            basis.push(v.iter().map(|x| x / norm).collect());
        }
    }
    for b in &basis {
        let p = dot(&e, b);
        e.iter_mut().zip(b).for_each(|(x, y)| *x -= p * y);
    }
    dot(&e, &e).sqrt()
}

/// Every margin of `case` as (row over the local forces, constant), eq. 1-7.
fn margin_rows(case: &Case) -> Vec<(Vec<Real>, Real)> {
    let n = 2 * case.contacts.len();
    let mut rows = Vec::new();
    for (i, c) in case.contacts.iter().enumerate() {
        let k = (1.0 + c.mu * c.mu).sqrt();
        let mut sides = vec![([0.0, 1.0], 0.0), ([0.0, -1.0], c.fmax)];
        if c.mode == Mode::Stick {
            sides.extend([([-1.0 / k, c.mu / k], 0.0), ([1.0 / k, c.mu / k], 0.0)]);
        }
        for (a, b) in sides {
            let mut r = vec![0.0; n];
            r[2 * i] = a[0];
            r[2 * i + 1] = a[1];
            rows.push((r, b));
        }
    }
    rows
}

/// The local forces [f_1x, f_1y, ...] of `m`.
fn local_forces(case: &Case, m: &Margin) -> Vec<Real> {
    case.contacts
        .iter()
        .zip(&m.forces)
        .flat_map(|(c, f)| {
            let (x, y) = c.local(*f);
            [x, y]
        })
        .collect()
}

/// Whether forces `m` meet the KKT conditions of the force rule,
/// min ½‖f‖² over balance and margins ≥ d − δ: f = Σ u_i n_i over the
/// balance rows (u free) and the margins at the floor (u ≥ 0), with the
/// multipliers from the normal equations. If so, returns the lower bound
/// that weak duality then gives for ½‖g‖² of the forces g of `other`:
/// ½‖g‖² ≥ ½‖f‖² + Σ u_i (n_i·g − b_i) ≥ ½‖f‖² − Σ |u_i| · (how far g
/// misses row i).
fn force_rule_kkt(case: &Case, m: &Margin, other: &Margin) -> Result<Real, String> {
    let floor = case.floor(m);
    let f = local_forces(case, m);
    let equalities = balance(case).len();
    // (n_i, b_i): n_i · f = b_i on balance rows, ≥ b_i on the margins.
    let rows: Vec<(Vec<Real>, Real)> = balance(case)
        .into_iter()
        .chain(
            margin_rows(case)
                .into_iter()
                .filter(|(r, c)| dot(r, &f) + c - floor <= 1e-9 * case.scale())
                .map(|(r, c)| (r, floor - c)),
        )
        .collect();
    let normals: Vec<&[Real]> = rows.iter().map(|r| r.0.as_slice()).collect();
    let q = normals.len();
    // (Nᵀ N) u = Nᵀ f by Gauss–Jordan elimination with partial pivoting.
    let mut a: Vec<Vec<Real>> = (0..q)
        .map(|i| {
            let mut row: Vec<Real> = (0..q).map(|j| dot(normals[i], normals[j])).collect();
            row.push(dot(normals[i], &f));
            row
        })
        .collect();
    for col in 0..q {
        let p = (col..q)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .expect("a row");
        a.swap(col, p);
        if a[col][col].abs() < 1e-12 {
            return Err("dependent active constraints".into());
        }
        let pivot = a[col].clone();
        for row in a
            .iter_mut()
            .enumerate()
            .filter(|(i, _)| *i != col)
            .map(|(_, r)| r)
        {
            let r = row[col] / pivot[col];
            row.iter_mut()
                .zip(&pivot)
                .skip(col)
                .for_each(|(x, y)| *x -= r * y);
        }
    }
    let u: Vec<Real> = (0..q).map(|i| a[i][q] / a[i][i]).collect();
    let tol = 1e-8 * case.scale();
    if let Some(k) = (equalities..q).find(|&k| u[k] < -tol) {
        return Err(format!("negative multiplier {}", u[k]));
    }
    let worst = (0..f.len())
        .map(|j| (f[j] - (0..q).map(|i| u[i] * normals[i][j]).sum::<Real>()).abs())
        .fold(0.0, Real::max);
    if worst > tol {
        return Err(format!("not stationary: residual {worst}"));
    }
    let g = local_forces(case, other);
    let miss: Real = rows
        .iter()
        .zip(&u)
        .enumerate()
        .map(|(i, ((n, b), u))| {
            let r = dot(n, &g) - b;
            u.abs()
                * if i < equalities {
                    r.abs()
                } else {
                    (-r).max(0.0)
                }
        })
        .sum();
    Ok(0.5 * dot(&f, &f) - miss)
}

/// How a dense result was checked.
enum Check {
    /// Against clarabel.
    Reference,
    /// Clarabel failed; NoEquilibrium certified by the balance residual.
    ReferenceFailed,
    /// Clarabel's forces are off; the dense ones certified by KKT.
    ReferenceInexact,
}

fn compare(case: &Case, dense: &Margin, reference: &Margin) -> Result<Check, String> {
    if reference.status == StabilityStatus::SolverFailed
        && dense.status == StabilityStatus::NoEquilibrium
    {
        let r = balance_residual(case);
        return if r > 1e-6 {
            Ok(Check::ReferenceFailed)
        } else {
            Err(format!("clarabel failed; the balance residual is only {r}"))
        };
    }
    if dense.status != reference.status {
        return Err(format!(
            "status {:?} vs {:?} (d {:?} vs {:?})",
            dense.status, reference.status, dense.d, reference.d
        ));
    }
    if let (Some(a), Some(b)) = (dense.d, reference.d)
        && (a - b).abs() > D_TOLERANCE * a.abs().max(1.0)
    {
        return Err(format!("d {a} vs {b}"));
    }
    if dense.forces.len() != reference.forces.len() {
        return Err("different numbers of forces".into());
    }
    let tol = FORCE_TOLERANCE * case.scale();
    for (i, (a, b)) in dense.forces.iter().zip(&reference.forces).enumerate() {
        if (a.x - b.x).abs() > tol || (a.y - b.y).abs() > tol {
            let differ = format!("force {i}: {a:?} vs {b:?}");
            let lower = force_rule_kkt(case, dense, reference)
                .map_err(|e| format!("{differ}; dense: {e}"))?;
            let nc = 0.5
                * reference
                    .forces
                    .iter()
                    .map(|f| f.length_squared())
                    .sum::<Real>();
            if nc < lower - BOUND_TOLERANCE * case.scale().powi(2) {
                return Err(format!("{differ}; ½‖f‖² {nc} below the dual bound {lower}"));
            }
            return Ok(Check::ReferenceInexact);
        }
    }
    Ok(Check::Reference)
}

/// Statuses seen, fallbacks taken and cases certified without clarabel.
#[derive(Debug, Default)]
struct Tally {
    stable: usize,
    unstable: usize,
    no_equilibrium: usize,
    fallbacks: usize,
    reference_failed: usize,
    reference_retried: usize,
    reference_inexact: usize,
}

/// Clarabel's answer for `case`, and whether it took a second try: where it
/// fails, it is asked again on equivalent LPs, the contacts reversed, then
/// also the weight and every f_max scaled by 2 or 1/2 (which scales d and the
/// forces alike).
fn reference(case: &Case) -> (Margin, bool) {
    let first = Solver::Clarabel.margin(&case.contacts, case.centroid, 1.0, true);
    if first.status != StabilityStatus::SolverFailed {
        return (first, false);
    }
    for scale in [1.0, 2.0, 0.5] {
        let variant: Vec<Contact> = case
            .contacts
            .iter()
            .rev()
            .map(|c| Contact {
                fmax: c.fmax * scale,
                ..*c
            })
            .collect();
        let mut m = Solver::Clarabel.margin(&variant, case.centroid, scale, true);
        if m.status != StabilityStatus::SolverFailed {
            m.d = m.d.map(|d| d / scale);
            m.forces = m.forces.iter().rev().map(|f| *f / scale).collect();
            return (m, true);
        }
    }
    (first, false)
}

fn run(cases: usize, seed: u64, make: fn(&mut StdRng) -> Case) -> Tally {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut tally = Tally::default();
    let mut failures = Vec::new();
    for i in 0..cases {
        let case = make(&mut rng);
        let (reference, retried) = reference(&case);
        tally.reference_retried += usize::from(retried);
        let Some(fast) = dense::stability_margin(&case.contacts, case.centroid, 1.0, true) else {
            tally.fallbacks += 1;
            continue;
        };
        match fast.status {
            StabilityStatus::Stable => tally.stable += 1,
            StabilityStatus::Unstable => tally.unstable += 1,
            _ => tally.no_equilibrium += 1,
        }
        match check_invariants(&case, &fast).and_then(|()| compare(&case, &fast, &reference)) {
            Ok(Check::Reference) => {}
            Ok(Check::ReferenceFailed) => tally.reference_failed += 1,
            Ok(Check::ReferenceInexact) => tally.reference_inexact += 1,
            Err(e) => failures.push(format!(
                "case {i}: {e}\n  contacts {:?}\n  centroid {:?}",
                case.contacts, case.centroid
            )),
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {cases} cases differ; first: {}",
        failures.len(),
        failures[0]
    );
    eprintln!("{cases} cases: {tally:?}");
    tally
}

/// At most 1 in 1000 solves may fall back, and at most 1 in 100 be checked
/// otherwise than against clarabel's first answer.
fn assert_rare(cases: usize, t: &Tally) {
    assert!(t.fallbacks * 1000 <= cases, "{t:?}");
    let special = t.reference_failed + t.reference_retried + t.reference_inexact;
    assert!(special * 100 <= cases, "{t:?}");
}

#[test]
fn dense_matches_clarabel_on_random_contact_sets() {
    let t = run(6000, 1, random_case);
    assert!(t.unstable > 1000 && t.no_equilibrium > 500, "{t:?}");
    assert_rare(6000, &t);
}

#[test]
fn dense_matches_clarabel_on_boxes_with_fingers() {
    let t = run(6000, 2, box_case);
    assert!(
        t.stable > 1000 && t.unstable > 1000 && t.no_equilibrium > 100,
        "{t:?}"
    );
    assert_rare(6000, &t);
}

#[test]
fn dense_solver_falls_back_beyond_its_size() {
    let mut rng = StdRng::seed_from_u64(3);
    let centroid = vector(0.0, 1.0);
    let contacts: Vec<Contact> = (0..=dense::MAX_CONTACTS)
        .map(|i| {
            let p = vector(i as Real - 8.0, 0.0);
            contact(&mut rng, p, vector(0.0, 1.0), Mode::Stick)
        })
        .collect();
    assert!(dense::stability_margin(&contacts, centroid, 1.0, true).is_none());
    let m = Solver::Dense.margin(&contacts, centroid, 1.0, true);
    assert!(m.fallback);
    assert_eq!(m.status, StabilityStatus::Stable);
}
