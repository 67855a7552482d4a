//! The stability LP (section 4, eq. 1-10) and its margin d.
//!
//! Entry point: [`Solver::margin`] solves the LP for a list of contacts, a
//! weight and the point where it acts. This module knows nothing of scenes,
//! contact states or fingers: a [`Contact`] is a point, an inward normal, μ,
//! f_max and a mode, and everything here depends on [`crate::math`] alone.
//! [`crate::assess`] checks whole configurations of a scene with it.
//!
//! Each contact has a local frame whose y axis is the object's inward normal
//! (a force pushing into the object is positive) and whose x axis is that
//! normal turned by -90°. With f = (f_x, f_y) in that frame the margins are
//! d_1 = f_y, d_3 = f_max - f_y and, for a sticking contact, the two cone sides
//! d_2± = (μ f_y ∓ f_x)/√(1+μ²); a sliding contact instead holds f_x = σ μ f_y
//! (eq. 5). The LP maximises d = min of all margins subject to force and moment
//! balance with gravity about the centroid. d is free, so an unstable
//! configuration reports a negative d rather than an infeasible LP; only
//! impossible balance is infeasible ([`StabilityStatus::NoEquilibrium`]).
//!
//! # The force rule
//! At the maximal d the forces are rarely unique. The reported forces are the
//! least-norm ones (Euclidean norm of all contact forces) among those whose
//! margin is at least d - δ, δ = [`FORCE_RULE_TOLERANCE`] · F, F the largest
//! f_max of the contacts but at most [`FMAX_CAP`] · W (see *Scale*).
//! That set is a polytope and the norm is strictly convex, so the forces are
//! unique and do not depend on the solver. They come from a second, small QP.
//!
//! # Scale
//! [`Solver::margin`] solves each LP in its own units: forces in the weight W
//! and lengths in the largest distance of a contact from the centroid, both
//! rounded to powers of two so that scaling is exact, and scales d and the
//! forces back. Scaling every force or every length therefore changes
//! nothing but the units of the answer. An f_max above [`FMAX_CAP`] · W is
//! capped there while solving, so that a limit far above anything balance
//! needs leaves the tolerances (relative to the f_max solved with) alone; the
//! cap is kept only where it provably does not bind (see the proof in
//! [`Solver::margin`]), else the LP is solved uncapped. Cone rows use
//! hypot(1, μ), finite for any finite μ.
//!
//! # Solvers
//! [`Solver::Dense`] (the default) solves both problems with the exact dense
//! methods of [`dense`] and falls back to clarabel's interior-point method
//! ([`interior_point`], [`Solver::Clarabel`], the reference) where they
//! report trouble.
//! A [`CountingSolver`] counts those fallbacks over a planning run.

use std::sync::atomic::{AtomicU64, Ordering};

use serde::{Deserialize, Serialize};

use crate::math::{Pose, Real, Vector, right_of};
use robust::Uncertainty;

pub mod dense;
pub mod interior_point;
pub mod robust;

pub use interior_point::stability_margin;

/// δ of the force rule, relative to the largest f_max of the contacts.
pub const FORCE_RULE_TOLERANCE: Real = 1e-6;

/// Margins within this fraction of the largest f_max of zero are reported as
/// exactly 0 (the solver's accuracy), so that d > 0 is not decided by noise.
pub const ZERO_MARGIN: Real = 1e-9;

/// Whether a contact sticks or slides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// Static friction: the force lies inside the cone (eq. 1-3).
    Stick,
    /// Sliding: the force lies on the cone edge f_x = σ μ f_y (eq. 4-6).
    Slide {
        /// σ = ±1, the sign of friction along the local x axis (opposing the slip).
        sigma: Real,
    },
}

/// One contact of a configuration, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// The contact point.
    pub point: Vector,
    /// The object's inward unit normal: the local y axis.
    pub normal: Vector,
    /// Friction coefficient μ.
    pub mu: Real,
    /// Largest normal force f_max.
    pub fmax: Real,
    /// Stick or slide.
    pub mode: Mode,
}

impl Contact {
    /// The world vectors of the local x and y axes.
    pub(crate) fn axes(&self) -> (Vector, Vector) {
        (right_of(self.normal), self.normal)
    }

    /// The force `f` (world) in the local frame.
    pub fn local(&self, f: Vector) -> (Real, Real) {
        let (x, y) = self.axes();
        (x.dot(f), y.dot(f))
    }

    /// The margins d_ij of force `f` (world), eq. 1-7; for a sliding contact
    /// the cone edge is an equality and only d_1, d_3 count.
    pub fn margins(&self, f: Vector) -> Vec<Real> {
        let (fx, fy) = self.local(f);
        let k = cone_norm(self.mu);
        match self.mode {
            Mode::Stick => vec![
                fy,
                self.fmax - fy,
                (self.mu * fy - fx) / k,
                (self.mu * fy + fx) / k,
            ],
            Mode::Slide { .. } => vec![fy, self.fmax - fy],
        }
    }
}

/// √(1+μ²), the norm of a cone side's row, without overflow for huge μ.
pub(crate) fn cone_norm(mu: Real) -> Real {
    mu.hypot(1.0)
}

/// The outcome of a stability test.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StabilityStatus {
    /// d > 0.
    Stable,
    /// Balance is possible but d ≤ 0.
    Unstable,
    /// No contact forces balance gravity, whatever the margins.
    NoEquilibrium,
    /// The configuration's geometry is invalid; no LP was solved.
    InvalidGeometry,
    /// The solver did not converge (reported, never hidden).
    SolverFailed,
}

impl StabilityStatus {
    /// The name used in files, messages and Python (as serde writes it).
    pub fn as_str(&self) -> &'static str {
        match self {
            StabilityStatus::Stable => "stable",
            StabilityStatus::Unstable => "unstable",
            StabilityStatus::NoEquilibrium => "no_equilibrium",
            StabilityStatus::InvalidGeometry => "invalid_geometry",
            StabilityStatus::SolverFailed => "solver_failed",
        }
    }
}

/// The LP's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Margin {
    /// Stable, unstable, no equilibrium or solver failure.
    pub status: StabilityStatus,
    /// The maximal d, when balance is possible.
    pub d: Option<Real>,
    /// Contact forces on the object, world frame, by the force rule; empty
    /// unless requested and balance is possible.
    pub forces: Vec<Vector>,
    /// Whether clarabel answered because the dense method reported trouble.
    pub fallback: bool,
}

impl Margin {
    /// A result without a margin (no equilibrium, or solver failure).
    pub fn unsolved(status: StabilityStatus) -> Self {
        Self {
            status,
            d: None,
            forces: Vec::new(),
            fallback: false,
        }
    }

    /// d, or -∞ where there is none (for comparisons with d_min).
    pub fn value(&self) -> Real {
        self.d.unwrap_or(Real::NEG_INFINITY)
    }
}

/// A solved maximal margin as reported, whichever solver found it: within
/// [`ZERO_MARGIN`] of zero it is zero (a frictionless contact's cone margin is
/// exactly -|f_x| ≤ 0, not a solver's +1e-10), and d > 0 is stable.
pub(crate) fn judge(d: Real, contacts: &[Contact]) -> (Real, StabilityStatus) {
    let fscale = contacts.iter().map(|c| c.fmax).fold(0.0, Real::max);
    let d = if d.abs() <= ZERO_MARGIN * fscale {
        0.0
    } else {
        d
    };
    let status = if d > 0.0 {
        StabilityStatus::Stable
    } else {
        StabilityStatus::Unstable
    };
    (d, status)
}

/// Which LP solver computes margins (`dense` or `clarabel` in files).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// The exact dense methods of [`dense`], falling back to clarabel
    /// where they report trouble.
    #[default]
    Dense,
    /// Clarabel's interior-point method (the reference).
    Clarabel,
}

impl Solver {
    /// The name used in files, on the command line and in Python.
    pub fn as_str(&self) -> &'static str {
        match self {
            Solver::Dense => "dense",
            Solver::Clarabel => "clarabel",
        }
    }

    /// The solver named `name` (`"dense"`, `"clarabel"`).
    pub fn from_name(name: &str) -> Option<Self> {
        [Solver::Dense, Solver::Clarabel]
            .into_iter()
            .find(|s| s.as_str() == name)
    }
}

impl Solver {
    /// [`stability_margin`] with this solver, in the units of the module
    /// docs' *Scale*; [`Margin::fallback`] tells whether the dense method
    /// handed over to clarabel.
    pub fn margin(
        &self,
        contacts: &[Contact],
        centroid: Vector,
        weight: Real,
        with_forces: bool,
    ) -> Margin {
        let Some(units) = Units::of(contacts, centroid, weight) else {
            return self.solve(contacts, centroid, weight, with_forces);
        };
        // The scaled copy lives in a buffer kept per thread: this runs for
        // every node and arc sample, and the dense solver allocates nothing.
        SCALED.with_borrow_mut(|scaled| {
            units.fill(contacts, centroid, Some(FMAX_CAP), scaled);
            self.margin_in(&units, contacts, centroid, weight, scaled, with_forces)
        })
    }

    /// [`Solver::margin`] with `scaled`, the contacts in `units` with every
    /// f_max capped at [`FMAX_CAP`] weights.
    fn margin_in(
        &self,
        units: &Units,
        contacts: &[Contact],
        centroid: Vector,
        weight: Real,
        scaled: &[Contact],
        with_forces: bool,
    ) -> Margin {
        let (zero, w) = (Vector::default(), weight / units.force);
        let capped = scaled
            .iter()
            .zip(contacts)
            .any(|(s, c)| s.fmax < c.fmax / units.force);
        let mut m = self.solve(scaled, zero, w, with_forces);
        if capped && m.d.is_some() {
            // v(c), the largest d with every f_max capped at c, is concave
            // and nondecreasing in c (the LP's value is concave and
            // nondecreasing in the right-hand sides, and min(f_max, c) is
            // concave in c). If v(2C) = v(C), concavity gives v(c) ≤ v(2C)
            // for every c > 2C and monotonicity v(c) ≥ v(C): the caps never
            // bind and d is the uncapped one. The forces are the uncapped
            // ones too when no capped row is active at them: the force-rule
            // QP is convex, so its minimum without an inactive row is the same.
            let doubled = units.contacts(contacts, centroid, Some(2.0 * FMAX_CAP));
            let check = self.solve(&doubled, zero, w, false);
            let same_d = check.status == m.status
                && (check.value() - m.value()).abs() <= ZERO_MARGIN * FMAX_CAP;
            let floor = m.value() - FORCE_RULE_TOLERANCE * FMAX_CAP;
            let inactive = m
                .forces
                .iter()
                .zip(scaled)
                .zip(contacts)
                .all(|((f, s), c)| {
                    s.fmax >= c.fmax / units.force
                        || s.fmax - s.local(*f).1 > floor + ZERO_MARGIN * FMAX_CAP
                });
            if !(same_d && inactive) {
                let uncapped = units.contacts(contacts, centroid, None);
                m = self.solve(&uncapped, zero, w, with_forces);
            }
            m.fallback |= check.fallback;
        }
        units.back(m)
    }

    /// One solve in the given units.
    fn solve(
        &self,
        contacts: &[Contact],
        centroid: Vector,
        weight: Real,
        with_forces: bool,
    ) -> Margin {
        match self {
            Solver::Dense => dense::stability_margin(contacts, centroid, weight, with_forces)
                .unwrap_or_else(|| Margin {
                    fallback: true,
                    ..stability_margin(contacts, centroid, weight, with_forces)
                }),
            Solver::Clarabel => stability_margin(contacts, centroid, weight, with_forces),
        }
    }
}

thread_local! {
    /// [`Solver::margin`]'s scaled contacts, kept per thread.
    static SCALED: std::cell::RefCell<Vec<Contact>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// f_max above this many weights is capped while solving (module docs).
pub const FMAX_CAP: Real = 1024.0;

/// The force and length units of one LP: powers of two, so that scaling by
/// them is exact.
#[derive(Clone, Copy, Debug)]
struct Units {
    force: Real,
    length: Real,
}

/// The power of two nearest `x` (positive and finite).
fn power_of_two(x: Real) -> Real {
    Real::exp2(x.log2().round())
}

impl Units {
    /// The weight and the largest distance of a contact from the centroid;
    /// `None` when they cannot serve as units (the LP is then solved as
    /// given and reports the trouble).
    fn of(contacts: &[Contact], centroid: Vector, weight: Real) -> Option<Self> {
        let spread = contacts
            .iter()
            .map(|c| (c.point.x - centroid.x).hypot(c.point.y - centroid.y))
            .fold(0.0, Real::max);
        let usable = |x: Real| x.is_normal() && x > 0.0;
        let ok = usable(weight)
            && spread.is_finite()
            && contacts
                .iter()
                .all(|c| c.fmax.is_finite() && c.mu.is_finite() && c.point.is_finite());
        ok.then(|| Units {
            force: power_of_two(weight),
            length: if usable(spread) {
                power_of_two(spread)
            } else {
                1.0
            },
        })
    }

    /// `contacts` in these units about the centroid, f_max capped at `cap`.
    fn contacts(&self, contacts: &[Contact], centroid: Vector, cap: Option<Real>) -> Vec<Contact> {
        let mut out = Vec::with_capacity(contacts.len());
        self.fill(contacts, centroid, cap, &mut out);
        out
    }

    /// [`Units::contacts`] into `out`, replacing what it held.
    fn fill(
        &self,
        contacts: &[Contact],
        centroid: Vector,
        cap: Option<Real>,
        out: &mut Vec<Contact>,
    ) {
        out.clear();
        out.extend(contacts.iter().map(|c| {
            let fmax = c.fmax / self.force;
            Contact {
                point: (c.point - centroid) / self.length,
                fmax: cap.map_or(fmax, |cap| fmax.min(cap)),
                ..*c
            }
        }));
    }

    /// A margin found in these units, in the caller's.
    fn back(&self, mut m: Margin) -> Margin {
        m.d = m.d.map(|d| d * self.force);
        m.forces.iter_mut().for_each(|f| *f *= self.force);
        m
    }
}

/// A [`Solver`] shared by the threads of a planning run, counting its
/// fallbacks from the dense method to clarabel.
#[derive(Debug, Default)]
pub struct CountingSolver {
    solver: Solver,
    fallbacks: AtomicU64,
}

impl CountingSolver {
    /// Counts the fallbacks of `solver`, from zero.
    pub fn new(solver: Solver) -> Self {
        Self {
            solver,
            fallbacks: AtomicU64::new(0),
        }
    }

    /// The solver.
    pub fn solver(&self) -> &Solver {
        &self.solver
    }

    /// [`Solver::margin`], counting a fallback.
    pub fn margin(
        &self,
        contacts: &[Contact],
        centroid: Vector,
        weight: Real,
        with_forces: bool,
    ) -> Margin {
        let m = self.solver.margin(contacts, centroid, weight, with_forces);
        if m.fallback {
            self.fallbacks.fetch_add(1, Ordering::Relaxed);
        }
        m
    }

    /// The least margin over the box `u` ([`robust::worst_margin`]) of
    /// `contacts` at the object's `pose`, the first `environment` of them
    /// environment contacts; one LP, as [`CountingSolver::margin`], when the
    /// box is a point.
    pub fn margin_under(
        &self,
        contacts: &[Contact],
        environment: usize,
        pose: &Pose,
        u: &Uncertainty,
        with_forces: bool,
    ) -> Margin {
        if u.is_nominal() {
            let point = pose.transform_point(u.centers[0]);
            let mu = |i: Option<robust::Interval>| i.map(|i| i.lo);
            if u.mu_environment.is_none() && u.mu_fingers.is_none() {
                return self.margin(contacts, point, u.weight.lo, with_forces);
            }
            let c = robust::with_mu(
                contacts,
                environment,
                mu(u.mu_environment),
                mu(u.mu_fingers),
            );
            return self.margin(&c, point, u.weight.lo, with_forces);
        }
        // A corner without balance fails the configuration whatever the
        // others give: stop there.
        let m = robust::worst_margin_until(
            &self.solver,
            contacts,
            environment,
            pose,
            u,
            with_forces,
            Some(Real::NEG_INFINITY),
        )
        .margin;
        if m.fallback {
            self.fallbacks.fetch_add(1, Ordering::Relaxed);
        }
        m
    }

    /// Fallbacks so far.
    pub fn fallbacks(&self) -> u64 {
        self.fallbacks.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vector;

    fn floor_contact(x: Real, mu: Real) -> Contact {
        Contact {
            point: vector(x, 0.0),
            normal: vector(0.0, 1.0),
            mu,
            fmax: 10.0,
            mode: Mode::Stick,
        }
    }

    #[test]
    fn names_are_serde_names() {
        for s in [
            StabilityStatus::Stable,
            StabilityStatus::Unstable,
            StabilityStatus::NoEquilibrium,
            StabilityStatus::InvalidGeometry,
            StabilityStatus::SolverFailed,
        ] {
            assert_eq!(serde_json::to_value(s).unwrap(), s.as_str());
        }
        for s in [Solver::Dense, Solver::Clarabel] {
            assert_eq!(serde_json::to_value(s).unwrap(), s.as_str());
            assert_eq!(Solver::from_name(s.as_str()), Some(s));
        }
    }

    #[test]
    fn box_on_two_corners_shares_its_weight() {
        // Symmetric support: each corner carries W/2 = 0.5 with no friction
        // needed. d = min(0.5, 10 - 0.5, μ·0.5/√(1+μ²)) with μ = 0.5.
        let c = [floor_contact(-2.0, 0.5), floor_contact(2.0, 0.5)];
        let m = stability_margin(&c, vector(0.0, 1.0), 1.0, true);
        let expect = 0.5 * 0.5 / (1.25f64).sqrt();
        assert_eq!(m.status, StabilityStatus::Stable);
        assert!((m.d.unwrap() - expect).abs() < 1e-7, "{:?}", m.d);
        for f in &m.forces {
            assert!((f.y - 0.5).abs() < 1e-6 && f.x.abs() < 1e-6, "{f:?}");
        }
    }

    #[test]
    fn a_single_corner_cannot_balance_an_offset_weight() {
        let c = [floor_contact(2.0, 0.5)];
        let m = stability_margin(&c, vector(0.0, 1.0), 1.0, false);
        assert_eq!(m.status, StabilityStatus::NoEquilibrium);
        assert_eq!(m.d, None);
    }

    #[test]
    fn no_contacts_means_no_equilibrium() {
        let m = stability_margin(&[], vector(0.0, 1.0), 1.0, true);
        assert_eq!(m.status, StabilityStatus::NoEquilibrium);
    }

    #[test]
    fn sliding_contacts_need_a_push() {
        // A box sliding right on two corners: friction -μN on each. Nothing
        // pushes it, so horizontal balance is impossible.
        let mut c = [floor_contact(-2.0, 0.5), floor_contact(2.0, 0.5)];
        for k in &mut c {
            k.mode = Mode::Slide { sigma: 1.0 };
        }
        let m = stability_margin(&c, vector(0.0, 1.0), 1.0, false);
        assert_eq!(m.status, StabilityStatus::NoEquilibrium);
    }
}
