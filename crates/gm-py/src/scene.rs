//! `Scene`: a validated scene, read from TOML or built from a dict.

use std::path::PathBuf;

use gm_core::scene::SceneSpec;
use gm_core::{Error, SceneError};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::errors::guard;

/// A validated scene: the object, the environment, the fingers, the contact
/// states and their lattices, the start and the goal.
///
/// Build one with `Scene.from_toml(path)`, `Scene.from_str(text)` or
/// `Scene.from_dict(d)`; `to_dict()` returns the fields of the TOML file, so a
/// parameter can be changed without editing files::
///
///     d = scene.to_dict()
///     d["friction"]["environment"] = 0.3
///     scene = Scene.from_dict(d)
///
/// Angles are in degrees, as in the file. Scenes are immutable, compare equal
/// when their fields are equal, and pickle.
#[pyclass(frozen, module = "graspless")]
pub struct Scene {
    pub inner: gm_core::Scene,
}

/// A JSON value as plain Python objects (dicts, lists, floats, ...).
/// A dict of `key -> value` overrides as the (key, TOML text) pairs that
/// `gm --set KEY=VALUE` gives; a list `[lo, hi]` is an interval.
pub fn override_texts(
    py: Python<'_>,
    overrides: &Bound<'_, PyAny>,
) -> PyResult<Vec<(String, String)>> {
    let pairs: Vec<(String, serde_json::Value)> = pythonize::depythonize(overrides)
        .map_err(|e| {
            crate::errors::to_py_err(
                py,
                Error::argument("overrides", format!("give a dict of key -> value: {e}")),
            )
        })
        .map(|m: std::collections::BTreeMap<String, serde_json::Value>| m.into_iter().collect())?;
    guard(py, || {
        pairs
            .iter()
            .map(|(key, value)| {
                let v = toml::Value::try_from(value)
                    .map_err(|e| SceneError::new(key, format!("{value} has no TOML form: {e}")))?;
                Ok((key.clone(), v.to_string()))
            })
            .collect::<Result<Vec<_>, SceneError>>()
            .map_err(Error::from)
    })
}

pub fn json_to_py<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(pythonize::pythonize(py, value)?)
}

/// `value` as a JSON value (arrays become lists, as in the JSON files).
pub fn to_json_value<T: serde::Serialize>(value: &T) -> Result<serde_json::Value, Error> {
    serde_json::to_value(value).map_err(|e| Error::argument("value", e.to_string()))
}

impl Scene {
    /// The scene's file as `gm` names it in reports, or `scene`.
    pub fn name(&self) -> String {
        self.inner.file().unwrap_or("scene").to_string()
    }
}

#[pymethods]
impl Scene {
    /// Reads and validates a scene file (TOML).
    ///
    /// Raises `SceneError` naming the field for a bad scene, and `OSError`
    /// (e.g. `FileNotFoundError`) when the file cannot be read.
    #[staticmethod]
    fn from_toml(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        guard(py, || gm_core::Scene::from_toml_file(&path)).map(|inner| Self { inner })
    }

    /// Validates a scene given as TOML text. Raises `SceneError`.
    #[staticmethod]
    fn from_str(py: Python<'_>, text: &str) -> PyResult<Self> {
        guard(py, || gm_core::Scene::from_toml_str(text)).map(|inner| Self { inner })
    }

    /// Validates a scene given as a dict with the fields of the TOML file (the
    /// form `to_dict()` returns). Raises `SceneError` naming the field.
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Self> {
        guard(py, || {
            let mut de = pythonize::Depythonizer::from_object(d);
            let spec: SceneSpec = serde_path_to_error::deserialize(&mut de).map_err(|e| {
                let field = e.path().to_string();
                // The root is `.`, an unknown key `?`.
                let field = if field == "." || field == "?" {
                    String::new()
                } else {
                    field
                };
                SceneError::new(field, e.into_inner().to_string())
            })?;
            gm_core::Scene::from_spec(spec)
        })
        .map(|inner| Self { inner })
    }

    /// This scene with overrides set, as `gm --set KEY=VALUE` sets them: keys
    /// are dotted paths (`"friction.environment"`, `"state.0.slide"`), values
    /// plain Python numbers, strings, lists or dicts. Raises `SceneError`
    /// naming the key when it does not exist or the result is invalid.
    fn with_overrides(&self, py: Python<'_>, overrides: &Bound<'_, PyAny>) -> PyResult<Self> {
        let texts = override_texts(py, overrides)?;
        guard(py, || self.inner.with_overrides(&texts)).map(|inner| Self { inner })
    }

    /// The scene's fields as a dict of plain Python values, laid out as the
    /// TOML file (angles in degrees).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value = guard(py, || to_json_value(&self.inner.spec()))?;
        json_to_py(py, &value)
    }

    /// The scene as TOML text, readable by `Scene.from_str` and `gm`.
    fn to_toml(&self, py: Python<'_>) -> PyResult<String> {
        guard(py, || Ok(self.inner.to_toml_string()))
    }

    /// The names of the contact states, in file order.
    #[getter]
    fn states(&self) -> Vec<String> {
        self.inner
            .states()
            .iter()
            .map(|s| s.name().to_string())
            .collect()
    }

    /// The contact-state graph before planning, as `gm states --json` prints
    /// it: the form of `Plan.contact_states`, with the states on the
    /// `planner.contact_paths` shortest paths marked `elaborated` (what the
    /// planner elaborates first) and `attempts` empty. None when the states
    /// are written by hand (`[[state]]` tables).
    fn contact_states<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(report) = gm_core::plan::ContactStates::of(&self.inner) else {
            return Ok(None);
        };
        let value = guard(py, || to_json_value(&report))?;
        json_to_py(py, &value).map(Some)
    }

    /// What `gm states` prints, as text: the generated contact states, their
    /// edges, the start's and goal's states and the k shortest paths, or the
    /// states written by hand (`contact_states()` is the same as data).
    fn states_report(&self, py: Python<'_>) -> PyResult<String> {
        guard(py, || {
            Ok(gm_core::report::StatesReport::of(&self.inner, &self.name()).to_string())
        })
    }

    /// The number of fingers N.
    #[getter]
    fn finger_count(&self) -> usize {
        self.inner.world().fingers().count()
    }

    /// The file the scene was read from, or None.
    #[getter]
    fn file(&self) -> Option<String> {
        self.inner.file().map(str::to_string)
    }

    /// Jupyter's picture of the scene, as `gm check --svg` draws it: the
    /// environment, the start and goal poses (dashed) and each state's
    /// object outline at the ends of its coordinate ranges.
    fn _repr_svg_(&self, py: Python<'_>) -> PyResult<String> {
        guard(py, || {
            // A lattice over the memory budget is still drawn.
            let (report, _) = gm_core::report::CheckReport::partial(&self.inner, &self.name());
            let settings = gm_core::render::RenderSettings {
                title: self.inner.file().map(|f| {
                    std::path::Path::new(f)
                        .file_name()
                        .map_or(f.to_string(), |n| n.to_string_lossy().into())
                }),
                ..Default::default()
            };
            Ok(report.scene_svg(&self.inner, &settings))
        })
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Scene>()
            .is_ok_and(|o| o.get().inner.spec() == self.inner.spec())
    }

    fn __repr__(&self) -> String {
        let file = self
            .inner
            .file()
            .map_or(String::new(), |f| format!("file={f:?}, "));
        format!("Scene({file}states={:?})", self.states())
    }

    /// Pickles as the TOML text (the file name is not kept).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let from_str = py.get_type::<Scene>().getattr("from_str")?;
        (from_str, (self.to_toml(py)?,)).into_pyobject(py)
    }
}
