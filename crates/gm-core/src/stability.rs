//! The stability LP (section 4, eq. 1-10) and its margin d.
//!
//! Entry points: [`stability_margin`] solves the LP for a list of contacts;
//! [`assess`] checks a whole configuration (geometry, then the LP) and reports
//! every contact with its force.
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
//! margin is at least d - δ, δ = [`FORCE_RULE_TOLERANCE`] · (largest f_max).
//! That set is a polytope and the norm is strictly convex, so the forces are
//! unique and do not depend on the solver. They come from a second, small QP.
//!
//! # Solvers
//! [`Solver::Dense`] (the default) solves both problems with the exact dense
//! methods of [`crate::dense`] and falls back to clarabel's interior-point
//! method, [`Solver::Clarabel`] and the reference, where they report trouble.
//! A [`CountingSolver`] counts those fallbacks over a planning run.

use std::sync::atomic::{AtomicU64, Ordering};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus, SupportedConeT, ZeroConeT,
};
use serde::{Deserialize, Serialize};

use crate::contact::{self, Coords, FingerPoint, GeometryFault, PlacedFinger};
use crate::dense;
use crate::math::{Pose, Real, Twist, Vector, cross, right_of, vector};
use crate::scene::Scene;

/// δ of the force rule, relative to the largest f_max of the contacts.
pub const FORCE_RULE_TOLERANCE: Real = 1e-6;

/// Margins within this fraction of the largest f_max of zero are reported as
/// exactly 0 (the solver's accuracy), so that d > 0 is not decided by noise.
pub const ZERO_MARGIN: Real = 1e-9;

/// What a contact is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactKind {
    /// A contact with environment element `element`.
    Environment {
        /// Element index.
        element: usize,
    },
    /// Finger `index`.
    Finger {
        /// Finger index.
        index: usize,
    },
}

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
    /// Environment or finger.
    pub kind: ContactKind,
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
    fn axes(&self) -> (Vector, Vector) {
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
        let k = (1.0 + self.mu * self.mu).sqrt();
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

fn settings() -> DefaultSettings<Real> {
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
        let k = (1.0 + c.mu * c.mu).sqrt();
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
    /// The exact dense methods of [`crate::dense`], falling back to clarabel
    /// where they report trouble.
    #[default]
    Dense,
    /// Clarabel's interior-point method (the reference).
    Clarabel,
}

impl Solver {
    /// [`stability_margin`] with this solver; [`Margin::fallback`] tells
    /// whether the dense method handed over to clarabel.
    pub fn margin(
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

    /// Fallbacks so far.
    pub fn fallbacks(&self) -> u64 {
        self.fallbacks.load(Ordering::Relaxed)
    }
}

/// A configuration's full stability report: what `gm stability --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Assessment {
    /// The outcome.
    pub status: StabilityStatus,
    /// The margin d, or `None` where no LP was solved or balance is impossible.
    pub d: Option<Real>,
    /// `[x, y, theta_deg]` of the object frame.
    pub pose: [Real; 3],
    /// The object's centroid, world frame.
    pub centroid: [Real; 2],
    /// Why the configuration is invalid or has no equilibrium; `None` otherwise.
    pub reason: Option<String>,
    /// Every contact: environment contacts first, then fingers in order.
    pub contacts: Vec<ContactReport>,
    /// Every finger.
    pub fingers: Vec<FingerReport>,
}

/// One contact of an [`Assessment`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactReport {
    /// `environment` or `finger`.
    pub kind: String,
    /// The environment element's name, or the finger's index.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub element: Option<String>,
    /// Finger index for finger contacts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finger: Option<usize>,
    /// Contact point, world frame.
    pub point: [Real; 2],
    /// The object's inward unit normal, world frame.
    pub normal: [Real; 2],
    /// Friction coefficient.
    pub mu: Real,
    /// Normal force limit.
    pub fmax: Real,
    /// `stick` or `slide`.
    pub mode: String,
    /// Force on the object, world frame, by the force rule; `None` where no
    /// forces were solved.
    pub force: Option<[Real; 2]>,
}

/// One finger of an [`Assessment`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FingerReport {
    /// Arc length from vertex 0, counter-clockwise.
    pub u: Real,
    /// Contact point on the object, world frame.
    pub point: [Real; 2],
    /// Disk centre, world frame.
    pub center: [Real; 2],
}

fn arr(v: Vector) -> [Real; 2] {
    [v.x, v.y]
}

/// Checks the configuration of state `state` at `coords` with fingers at arc
/// lengths `fingers` and, when `twist` is given, the object moving with that
/// velocity (contacts whose points move along their edge slide).
///
/// Fingers may sit anywhere on the boundary (not only on lattice points) except
/// on a vertex; `u` is taken modulo the perimeter.
pub fn assess(
    scene: &Scene,
    state: usize,
    coords: &Coords,
    fingers: &[Real],
    twist: Option<&Twist>,
    solver: &Solver,
) -> Assessment {
    let st = &scene.states[state];
    let object = &scene.object;
    let invalid =
        |pose: Option<&Pose>, fault: GeometryFault, fingers: Vec<FingerReport>| Assessment {
            status: StabilityStatus::InvalidGeometry,
            d: None,
            pose: pose.map_or([Real::NAN; 3], Pose::to_array),
            centroid: pose.map_or([Real::NAN; 2], |p| arr(p.transform_point(object.centroid))),
            reason: Some(fault.describe(scene)),
            contacts: Vec::new(),
            fingers,
        };
    let Some(pose) = st.pose(object, coords) else {
        return invalid(None, GeometryFault::Undetermined, Vec::new());
    };
    let points: Vec<Option<FingerPoint>> = fingers
        .iter()
        .map(|&u| FingerPoint::at(object, u))
        .collect();
    let placed: Vec<Option<PlacedFinger>> = points
        .iter()
        .map(|p| p.map(|p| p.placed(&pose, scene.fingers.radius)))
        .collect();
    let reports: Vec<FingerReport> = fingers
        .iter()
        .zip(&placed)
        .map(|(&u, p)| {
            let (point, center) = p.map_or(([Real::NAN; 2], [Real::NAN; 2]), |p| {
                (arr(p.point), arr(p.center))
            });
            FingerReport {
                u: u.rem_euclid(object.perimeter()),
                point,
                center,
            }
        })
        .collect();
    if let Some(finger) = placed.iter().position(Option::is_none) {
        return invalid(
            Some(&pose),
            GeometryFault::FingerOnVertex { finger },
            reports,
        );
    }
    let placed: Vec<PlacedFinger> = placed.into_iter().flatten().collect();
    let mut contacts = match st.environment_contacts(scene, &pose, twist) {
        Ok(c) => c,
        Err(fault) => return invalid(Some(&pose), fault, reports),
    };
    if let Err(fault) = contact::check_geometry(scene, &pose, &placed) {
        return invalid(Some(&pose), fault, reports);
    }
    contacts.extend(placed.iter().enumerate().map(|(i, f)| f.contact(i, scene)));
    let centroid = pose.transform_point(object.centroid);
    let margin = solver.margin(&contacts, centroid, object.weight, true);
    let reason = match margin.status {
        StabilityStatus::NoEquilibrium => Some(
            "no contact forces balance gravity (force and moment balance is infeasible)"
                .to_string(),
        ),
        StabilityStatus::SolverFailed => Some("the LP solver did not converge".to_string()),
        _ => None,
    };
    let contacts = contacts
        .iter()
        .enumerate()
        .map(|(i, c)| ContactReport {
            kind: match c.kind {
                ContactKind::Environment { .. } => "environment".into(),
                ContactKind::Finger { .. } => "finger".into(),
            },
            element: match c.kind {
                ContactKind::Environment { element } => {
                    Some(scene.environment[element].name.clone())
                }
                ContactKind::Finger { .. } => None,
            },
            finger: match c.kind {
                ContactKind::Finger { index } => Some(index),
                ContactKind::Environment { .. } => None,
            },
            point: arr(c.point),
            normal: arr(c.normal),
            mu: c.mu,
            fmax: c.fmax,
            mode: match c.mode {
                Mode::Stick => "stick".into(),
                Mode::Slide { .. } => "slide".into(),
            },
            force: margin.forces.get(i).map(|f| arr(*f)),
        })
        .collect();
    Assessment {
        status: margin.status,
        d: margin.d,
        pose: pose.to_array(),
        centroid: arr(centroid),
        reason,
        contacts,
        fingers: reports,
    }
}

/// A configuration as `gm stability` and Python's `graspless.stability` take
/// it: a state by name, coordinates by name (θ in degrees), finger arc lengths
/// and an optional velocity `[dx, dy, dtheta]` (dtheta in degrees).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Query {
    /// The contact state's name.
    pub state: String,
    /// `("theta" | "slide", value)` pairs; fixed coordinates may be left out.
    pub coords: Vec<(String, Real)>,
    /// Finger positions, at most one per finger; fewer test a hold with the
    /// others lifted, as during a regrasp.
    pub fingers: Vec<Real>,
    /// The object's velocity `[dx, dy, dtheta]`, dtheta in degrees.
    pub velocity: Option<Vec<Real>>,
}

/// Checks `query` and [`assess`]es it. Errors name the argument through
/// `name` (e.g. `"coords"` → `"--coords"` for the command line).
pub fn assess_query(
    scene: &Scene,
    query: &Query,
    solver: &Solver,
    name: impl Fn(&str) -> String,
) -> crate::Result<Assessment> {
    use crate::Error;
    let state = scene.state_index(&query.state)?;
    let finite = |arg: &str, values: &[Real]| match values.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(Error::argument(
            name(arg),
            format!("{v} is not a finite number"),
        )),
        None => Ok(()),
    };
    let (mut theta, mut slide) = (None, None);
    for (coordinate, value) in &query.coords {
        finite("coords", &[*value])?;
        match coordinate.as_str() {
            "theta" => theta = Some(*value),
            "slide" => slide = Some(*value),
            other => {
                return Err(Error::argument(
                    name("coords"),
                    format!("unknown coordinate `{other}` (theta, slide)"),
                ));
            }
        }
    }
    let coords = scene.states[state]
        .coords_from(theta, slide)
        .map_err(|e| Error::argument(name("coords"), e))?;
    finite("fingers", &query.fingers)?;
    if query.fingers.len() > scene.fingers.count {
        return Err(Error::argument(
            name("fingers"),
            format!(
                "the scene has {} fingers; {} positions given (give at most one per finger)",
                scene.fingers.count,
                query.fingers.len()
            ),
        ));
    }
    let twist = match &query.velocity {
        None => None,
        Some(v) => {
            finite("velocity", v)?;
            if v.len() != 3 {
                return Err(Error::argument(
                    name("velocity"),
                    "give dx, dy, dtheta (dtheta in degrees)",
                ));
            }
            Some(Twist {
                linear: vector(v[0], v[1]),
                angular: v[2].to_radians(),
            })
        }
    };
    Ok(assess(
        scene,
        state,
        &coords,
        &query.fingers,
        twist.as_ref(),
        solver,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floor_contact(x: Real, mu: Real) -> Contact {
        Contact {
            kind: ContactKind::Environment { element: 0 },
            point: vector(x, 0.0),
            normal: vector(0.0, 1.0),
            mu,
            fmax: 10.0,
            mode: Mode::Stick,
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
