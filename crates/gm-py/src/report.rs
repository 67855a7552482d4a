//! `check()`: what `gm check` prints, as data and as the same text.

use gm_core::report::CheckReport;
use pyo3::prelude::*;

use crate::errors::guard;
use crate::scene::{Scene, json_to_py, to_json_value};

/// Validates and sizes a scene as `gm check` does, and returns a `Check`:
/// each state's lattice and candidates, the states planning elaborates first,
/// near misses between states, the memory bound, and a start or goal that
/// touches nothing. `str(check(scene))` is the text `gm check` prints.
///
/// Raises `SceneError` where `gm check` exits 2: a lattice over
/// `planner.max_memory` (a lattice over `planner.max_candidates` is a
/// warning in the result, as in `gm check`).
#[pyfunction]
pub fn check(py: Python<'_>, scene: &Scene) -> PyResult<Check> {
    let name = scene.name();
    guard(py, || CheckReport::of(&scene.inner, &name)).map(|inner| Check { inner })
}

/// What `gm check` reports about a scene (see `check()`): its fields as
/// attributes and as `to_dict()`, its text as `str()`.
#[pyclass(frozen, module = "graspless")]
pub struct Check {
    inner: CheckReport,
}

impl Check {
    fn field<'py, T: serde::Serialize>(
        &self,
        py: Python<'py>,
        value: &T,
    ) -> PyResult<Bound<'py, PyAny>> {
        let value = guard(py, || to_json_value(value))?;
        json_to_py(py, &value)
    }
}

#[pymethods]
impl Check {
    /// The scene's file, or `"scene"`.
    #[getter]
    fn file(&self) -> &str {
        &self.inner.file
    }

    /// `gm check`'s exit code: 0, or 3 / 4 when the start / goal pose
    /// touches nothing (generated states).
    #[getter]
    fn exit_code(&self) -> u8 {
        match self.inner.invalid.as_ref().map(|i| i.endpoint.as_str()) {
            Some("start") => 3,
            Some(_) => 4,
            None => 0,
        }
    }

    /// The object: `vertices`, `perimeter`, `weight`.
    #[getter]
    fn object<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, &self.inner.object)
    }

    /// The fingers: `count`, `radius` and the boundary `cells` they are placed on.
    #[getter]
    fn fingers<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, &self.inner.fingers)
    }

    /// Each state: `name`, `dof`, `sampled`, `theta` and `slide` (each a
    /// dict with `kind`: `range`, `sampled`, `fixed`, `determined` or
    /// `unused`, and its values), `lattice_points`, `candidates`.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, &self.inner.states)
    }

    /// Candidates (lattice points × finger placements) of every state.
    #[getter]
    fn candidates(&self) -> u64 {
        self.inner.candidates
    }

    /// The candidates planning starts with (those of the elaborated states
    /// when states are generated), which `planner.max_candidates` bounds in
    /// the eager mode; the lazy search evaluates only the finger sets it
    /// reaches, and `planner.max_candidates` bounds those.
    #[getter]
    fn planned_candidates(&self) -> u64 {
        self.inner.planned_candidates
    }

    /// `planner.max_candidates`.
    #[getter]
    fn max_candidates(&self) -> u64 {
        self.inner.max_candidates
    }

    /// With generated states, the ones planning elaborates first:
    /// `generated`, `k`, `elaborated` (names), `candidates`; else None.
    #[getter]
    fn contact_states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, &self.inner.contact_states)
    }

    /// Pairs of states that nearly meet but share no configuration: `a`,
    /// `b`, `pose_a`, `pose_b`, `distance`, `tolerance`.
    #[getter]
    fn near_misses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, &self.inner.near_misses)
    }

    /// The memory bound in bytes (`sampling_bytes`, `graph_bytes_per_node`,
    /// `worst_case_bytes`, `max_memory`); None when the lattice is over
    /// `planner.max_candidates`.
    #[getter]
    fn memory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, &self.inner.memory)
    }

    /// The start or goal pose that touches nothing (`endpoint`, `reason`), or None.
    #[getter]
    fn invalid<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, &self.inner.invalid)
    }

    /// Every field as a dict of plain Python values.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, &self.inner)
    }

    /// The text `gm check` prints.
    fn __str__(&self) -> String {
        self.inner.to_string()
    }

    /// The text `gm check` prints.
    fn __repr__(&self) -> String {
        self.inner.to_string()
    }
}
