//! The stability LP against an independent formulation and solver: microlp's
//! simplex on world-frame force variables, over thousands of random contact
//! sets, plus the invariants every reported solution must satisfy.

use gm_core::math::{Real, Vector, cross, right_of, vector};
use gm_core::stability::{Contact, FORCE_RULE_TOLERANCE, Mode, StabilityStatus, stability_margin};
use microlp::{ComparisonOp, OptimizationDirection, Problem, SolveOutcome};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

/// max d by microlp, with forces as world vectors: N = n·F, T = t·F.
fn microlp_margin(contacts: &[Contact], centroid: Vector, weight: Real) -> Option<Real> {
    let mut p = Problem::new(OptimizationDirection::Maximize);
    let free = (Real::NEG_INFINITY, Real::INFINITY);
    let d = p.add_var(1.0, free);
    let f: Vec<_> = contacts
        .iter()
        .map(|_| (p.add_var(0.0, free), p.add_var(0.0, free)))
        .collect();
    p.add_constraint(
        f.iter().map(|v| (v.0, 1.0)).collect::<Vec<_>>(),
        ComparisonOp::Eq,
        0.0,
    );
    p.add_constraint(
        f.iter().map(|v| (v.1, 1.0)).collect::<Vec<_>>(),
        ComparisonOp::Eq,
        weight,
    );
    let moment: Vec<_> = contacts
        .iter()
        .zip(&f)
        .flat_map(|(c, v)| {
            let r = c.point - centroid;
            // r × F = r_x F_y - r_y F_x
            [(v.0, -r.y), (v.1, r.x)]
        })
        .collect();
    p.add_constraint(moment, ComparisonOp::Eq, 0.0);
    for (c, v) in contacts.iter().zip(&f) {
        let n = c.normal;
        let t = right_of(n);
        let k = (1.0 + c.mu * c.mu).sqrt();
        // N - d ≥ 0 and N + d ≤ f_max.
        p.add_constraint([(v.0, n.x), (v.1, n.y), (d, -1.0)], ComparisonOp::Ge, 0.0);
        p.add_constraint([(v.0, n.x), (v.1, n.y), (d, 1.0)], ComparisonOp::Le, c.fmax);
        match c.mode {
            Mode::Stick => {
                for s in [1.0, -1.0] {
                    // (μN - sT)/k - d ≥ 0
                    p.add_constraint(
                        [
                            (v.0, (c.mu * n.x - s * t.x) / k),
                            (v.1, (c.mu * n.y - s * t.y) / k),
                            (d, -1.0),
                        ],
                        ComparisonOp::Ge,
                        0.0,
                    );
                }
            }
            Mode::Slide { sigma } => {
                // T = σ μ N
                p.add_constraint(
                    [
                        (v.0, t.x - sigma * c.mu * n.x),
                        (v.1, t.y - sigma * c.mu * n.y),
                    ],
                    ComparisonOp::Eq,
                    0.0,
                );
            }
        }
    }
    match p.solve() {
        Ok(SolveOutcome::Solution(s)) => Some(s.objective()),
        Err(microlp::Error::Infeasible) => None,
        other => panic!("microlp: {other:?}"),
    }
}

/// A random contact set: up to five contacts around the centroid, normals
/// biased to push towards it so that many sets are stable.
fn random_contacts(rng: &mut StdRng) -> (Vec<Contact>, Vector) {
    let centroid = vector(rng.random_range(-1.0..1.0), rng.random_range(0.0..2.0));
    let n = rng.random_range(1..=5);
    let contacts = (0..n)
        .map(|_| {
            let point = centroid + vector(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
            let towards = (centroid - point).normalize_or_zero();
            let noise = vector(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let normal =
                (towards * rng.random_range(0.0..2.0) + noise).normalize_or(vector(0.0, 1.0));
            let mode = if rng.random_bool(0.3) {
                Mode::Slide {
                    sigma: if rng.random_bool(0.5) { 1.0 } else { -1.0 },
                }
            } else {
                Mode::Stick
            };
            Contact {
                point,
                normal,
                mu: rng.random_range(0.0..1.0),
                fmax: rng.random_range(1.0..20.0),
                mode,
            }
        })
        .collect();
    (contacts, centroid)
}

#[test]
fn clarabel_agrees_with_an_independent_simplex_and_its_solutions_are_sound() {
    let mut rng = StdRng::seed_from_u64(2001);
    let (mut stable, mut unstable, mut none) = (0, 0, 0);
    for case in 0..4000 {
        let (contacts, centroid) = random_contacts(&mut rng);
        let m = stability_margin(&contacts, centroid, 1.0, true);
        let reference = microlp_margin(&contacts, centroid, 1.0);
        match (m.status, reference) {
            (StabilityStatus::NoEquilibrium, None) => {
                none += 1;
                continue;
            }
            (StabilityStatus::Stable | StabilityStatus::Unstable, Some(r)) => {
                let d = m.d.unwrap();
                assert!(
                    (d - r).abs() < 1e-7,
                    "case {case}: clarabel {d} vs simplex {r}: {contacts:?}"
                );
                if d > 0.0 { stable += 1 } else { unstable += 1 }
            }
            (status, r) => {
                panic!("case {case}: clarabel {status:?} vs simplex {r:?}: {contacts:?}")
            }
        }
        // Invariants of the reported forces, to 1e-8 of the largest force
        // (strongly unstable sets can need forces of a hundred weights).
        let d = m.d.unwrap();
        let tol = 1e-8 * m.forces.iter().map(|f| f.length()).fold(1.0, Real::max);
        let total = m.forces.iter().fold(vector(0.0, 0.0), |s, f| s + *f);
        let moment: Real = contacts
            .iter()
            .zip(&m.forces)
            .map(|(c, f)| cross(c.point - centroid, *f))
            .sum();
        assert!(
            (total - vector(0.0, 1.0)).length() < tol,
            "case {case}: force balance {total:?}"
        );
        assert!(moment.abs() < tol, "case {case}: moment balance {moment}");
        let delta = FORCE_RULE_TOLERANCE * contacts.iter().map(|c| c.fmax).fold(0.0, Real::max);
        let mut smallest = Real::INFINITY;
        for (c, f) in contacts.iter().zip(&m.forces) {
            for margin in c.margins(*f) {
                assert!(
                    margin >= d - delta - tol,
                    "case {case}: margin {margin} below d {d}"
                );
                smallest = smallest.min(margin);
            }
            if let Mode::Slide { sigma } = c.mode {
                let (fx, fy) = c.local(*f);
                assert!(
                    (fx - sigma * c.mu * fy).abs() < tol,
                    "case {case}: off the cone edge"
                );
            }
        }
        assert!(
            smallest <= d + tol,
            "case {case}: the smallest slack {smallest} exceeds d {d}"
        );
    }
    // The generator must exercise every outcome.
    assert!(
        stable > 300 && unstable > 300 && none > 100,
        "{stable} stable, {unstable} unstable, {none} none"
    );
}
