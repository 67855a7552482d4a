//! `stability()`: the static stability of one configuration, as `gm stability`.

use std::collections::BTreeMap;

use gm_core::Error;
use gm_core::assess::{Assessment, ContactReport, Query, assess_query};
use gm_core::math::Real;
use gm_core::stability::Solver;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

use crate::errors::guard;
use crate::scene::{Scene, json_to_py, to_json_value};

/// Rows of `[x, y]` pairs as an (n, 2) array.
pub fn pairs<'py>(
    py: Python<'py>,
    rows: impl Iterator<Item = [Real; 2]>,
) -> PyResult<Bound<'py, PyArray2<Real>>> {
    let flat: Vec<Real> = rows.flatten().collect();
    let n = flat.len() / 2;
    PyArray1::from_vec(py, flat).reshape([n, 2])
}

/// Parses a solver name (`"clarabel"`); None is the default solver.
pub fn parse_solver(name: Option<&str>) -> Result<Solver, Error> {
    match name {
        None => Ok(Solver::default()),
        Some(name) => Solver::from_name(name).ok_or_else(|| {
            Error::argument(
                "solver",
                format!("unknown solver `{name}` (dense, clarabel)"),
            )
        }),
    }
}

/// The static stability of one configuration: its status, the margin d, the
/// object's pose, and every contact with its force by the force rule.
#[pyclass(frozen, module = "graspless")]
pub struct Stability {
    inner: Assessment,
}

#[pymethods]
impl Stability {
    /// `"stable"` (d > 0), `"unstable"` (balance possible, d <= 0),
    /// `"no_equilibrium"`, `"invalid_geometry"` or `"solver_failed"`.
    #[getter]
    fn status(&self) -> &'static str {
        self.inner.status.as_str()
    }

    /// The stability margin d, or None where no LP was solved or balance is impossible.
    #[getter]
    fn d(&self) -> Option<Real> {
        self.inner.d
    }

    /// Why the configuration is invalid or has no equilibrium; None otherwise.
    #[getter]
    fn reason(&self) -> Option<String> {
        self.inner.reason.clone()
    }

    /// `[x, y, theta]` of the object frame, world frame, theta in degrees (NaN
    /// where the state's coordinates give no pose).
    #[getter]
    fn pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        PyArray1::from_slice(py, &self.inner.pose)
    }

    /// The object's centroid, world frame.
    #[getter]
    fn centroid<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        PyArray1::from_slice(py, &self.inner.centroid)
    }

    /// Every contact: environment contacts first, then the fingers in order
    /// (empty for invalid geometry).
    #[getter]
    fn contacts(&self) -> Contacts {
        Contacts {
            inner: self.inner.contacts.clone(),
        }
    }

    /// Each finger's contact point on the object, world frame, (N, 2).
    #[getter]
    fn finger_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<Real>>> {
        pairs(py, self.inner.fingers.iter().map(|f| f.point))
    }

    /// Each finger disk's centre, world frame, (N, 2).
    #[getter]
    fn finger_centers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<Real>>> {
        pairs(py, self.inner.fingers.iter().map(|f| f.center))
    }

    /// The report as a dict, the object `gm stability --json` prints.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value = guard(py, || to_json_value(&self.inner))?;
        json_to_py(py, &value)
    }

    fn __repr__(&self) -> String {
        let d = self
            .inner
            .d
            .map_or("None".to_string(), |d| format!("{d:.6}"));
        format!(
            "Stability(status={:?}, d={d}, contacts={})",
            self.status(),
            self.inner.contacts.len()
        )
    }
}

/// The contacts of a `Stability`, as parallel arrays: M contacts, environment
/// first, then fingers. Points and normals are in the world frame; normals
/// are the object's inward unit normals.
#[pyclass(frozen, module = "graspless")]
pub struct Contacts {
    inner: Vec<ContactReport>,
}

#[pymethods]
impl Contacts {
    /// `"environment"` or `"finger"` per contact.
    #[getter]
    fn kinds(&self) -> Vec<&'static str> {
        self.inner.iter().map(|c| c.kind.as_str()).collect()
    }

    /// The environment element's name per contact (None for fingers).
    #[getter]
    fn elements(&self) -> Vec<Option<String>> {
        self.inner.iter().map(|c| c.element.clone()).collect()
    }

    /// The finger index per contact (None for environment contacts).
    #[getter]
    fn fingers(&self) -> Vec<Option<usize>> {
        self.inner.iter().map(|c| c.finger).collect()
    }

    /// `"stick"` or `"slide"` per contact.
    #[getter]
    fn modes(&self) -> Vec<&'static str> {
        self.inner.iter().map(|c| c.mode.as_str()).collect()
    }

    /// Contact points, world frame, (M, 2).
    #[getter]
    fn points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<Real>>> {
        pairs(py, self.inner.iter().map(|c| c.point))
    }

    /// The object's inward unit normals, world frame, (M, 2).
    #[getter]
    fn normals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<Real>>> {
        pairs(py, self.inner.iter().map(|c| c.normal))
    }

    /// Forces on the object by the force rule, world frame, (M, 2); NaN rows
    /// where no forces were solved (no equilibrium).
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<Real>>> {
        pairs(
            py,
            self.inner.iter().map(|c| c.force.unwrap_or([Real::NAN; 2])),
        )
    }

    /// Friction coefficient per contact, (M,).
    #[getter]
    fn mu<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        PyArray1::from_iter(py, self.inner.iter().map(|c| c.mu))
    }

    /// Normal force limit per contact, (M,).
    #[getter]
    fn fmax<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        PyArray1::from_iter(py, self.inner.iter().map(|c| c.fmax))
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Contacts({} contacts: {:?})",
            self.inner.len(),
            self.kinds()
        )
    }
}

/// The static stability of one configuration, as `gm stability` reports it.
///
/// `state` is a contact state's name; `coords` its coordinates, e.g.
/// `{"theta": -30, "slide": 2}` (theta in degrees; coordinates the state fixes
/// may be left out); `fingers` at most one arc length per finger along the
/// boundary from vertex 0, counter-clockwise (taken modulo the perimeter, not
/// on a vertex; fewer than the scene's fingers test a hold with the others
/// lifted, as during a regrasp); `velocity` an optional object velocity `(dx, dy, dtheta)` (origin
/// velocity, turning rate in degrees per unit), under which environment
/// contacts whose points move along their edge slide; `solver` the LP solver
/// (`"dense"`, the default, or `"clarabel"`).
///
/// Bad arguments raise `ArgumentError`; an unstable or invalid configuration
/// is a status, not an error.
#[pyfunction]
#[pyo3(signature = (scene, state, coords, fingers, velocity=None, solver=None))]
pub fn stability(
    py: Python<'_>,
    scene: &Scene,
    state: &str,
    coords: BTreeMap<String, Real>,
    fingers: Vec<Real>,
    velocity: Option<Vec<Real>>,
    solver: Option<&str>,
) -> PyResult<Stability> {
    let scene = &scene.inner;
    guard(py, || {
        let query = Query {
            state: state.to_string(),
            coords: coords.iter().map(|(k, v)| (k.clone(), *v)).collect(),
            fingers: fingers.clone(),
            velocity: velocity.clone(),
        };
        let solver = parse_solver(solver)?;
        assess_query(scene, &query, &solver)
            .map_err(|e| Error::argument(e.argument.as_str(), e.reason))
    })
    .map(|inner| Stability { inner })
}
