//! `plan()`: the whole pipeline with the GIL released, cancellable by Ctrl-C;
//! `Plan`: its result, as `gm plan --out` writes it.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::Duration;

use gm_core::assess::{ContactKind, ContactReport};
use gm_core::math::Real;
use gm_core::progress::Progress;
use gm_core::{Error, GraphMode, PlanSettings};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::errors::{guard, internal_error, to_py_err};
use crate::scene::{Scene, json_to_py, override_texts, to_json_value};
use crate::stability::parse_solver;

/// How often the waiting thread takes the GIL to run Python's signal handlers.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Progress that reports nothing and cancels once `stop` is set; the planner
/// polls it from its worker threads.
#[derive(Default)]
struct Cancel {
    stop: AtomicBool,
}

impl Progress for Cancel {
    fn start(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
    fn finish(&self) {}
    fn cancelled(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

/// Plans the scene's manipulation from its start pose to its goal pose.
///
/// `threads` is the number of worker threads (default: one per core; the plan
/// does not depend on it); `solver` the LP solver (`"dense"`, the default, or `"clarabel"`);
/// `graph` when the graph is evaluated (`"lazy"`, the default: as the search
/// reaches its nodes and arcs, or `"eager"`: all of it before the search; the
/// plan does not depend on it); `search` the search's order (`"optimal"`, the
/// default, or `"bounded"`), `suboptimality` the bounded search's w, and
/// `time_limit` the seconds the search may take (past them the plan's status
/// is `"timed_out"`): the scene's `planner.search`, `planner.suboptimality`
/// and `planner.time_limit` for this call.
/// The GIL is released while planning, so other Python threads run. Every
/// outcome is a `Plan` (see `Plan.status`); bad input raises `SceneError`
/// (e.g. an eager lattice over `planner.max_candidates`) or `ArgumentError`;
/// a lazy search past `planner.max_candidates` finger sets evaluated or
/// `planner.max_memory` bytes held stops with status `"over_budget"`.
/// Called from the main thread, Ctrl-C (SIGINT) stops planning within
/// milliseconds and raises `KeyboardInterrupt`, or whatever the Python signal
/// handler raises.
#[pyfunction]
#[pyo3(signature = (scene, threads=None, solver=None, graph=None, search=None, suboptimality=None, time_limit=None))]
#[allow(clippy::too_many_arguments)]
pub fn plan(
    py: Python<'_>,
    scene: &Scene,
    threads: Option<i64>,
    solver: Option<&str>,
    graph: Option<&str>,
    search: Option<&str>,
    suboptimality: Option<f64>,
    time_limit: Option<f64>,
) -> PyResult<Plan> {
    let settings = guard(py, || {
        let threads = threads
            .map(|n| {
                usize::try_from(n).map_err(|_| Error::argument("threads", "must be at least 1"))
            })
            .transpose()?;
        Ok(PlanSettings {
            threads,
            solver: parse_solver(solver)?,
            graph: graph.map_or(Ok(GraphMode::default()), |g| GraphMode::parse(g, "graph"))?,
            ..PlanSettings::default()
        })
    })?;
    let mut overrides = Vec::new();
    if let Some(s) = search {
        overrides.push(("planner.search".to_string(), format!("{s:?}")));
    }
    if let Some(w) = suboptimality {
        overrides.push(("planner.suboptimality".to_string(), format!("{w:?}")));
    }
    if let Some(t) = time_limit {
        overrides.push(("planner.time_limit".to_string(), format!("{t:?}")));
    }
    let owned;
    let scene = if overrides.is_empty() {
        &scene.inner
    } else {
        owned = guard(py, || scene.inner.with_overrides(&overrides))?;
        &owned
    };
    let cancel = Cancel::default();
    // The planner runs on a scoped thread while this (usually the main) thread
    // waits, taking the GIL now and then to run signal handlers: Python runs
    // them only on the main thread, never on the planner's workers.
    let (outcome, interrupt) = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel();
            let (settings, cancel) = (&settings, &cancel);
            s.spawn(move || {
                let result = catch_unwind(AssertUnwindSafe(|| {
                    gm_core::planner::plan(scene, settings, cancel)
                }));
                let _ = tx.send(result);
            });
            let mut interrupt: Option<PyErr> = None;
            loop {
                match rx.recv_timeout(SIGNAL_POLL) {
                    Ok(result) => break (Some(result), interrupt),
                    Err(RecvTimeoutError::Disconnected) => break (None, interrupt),
                    Err(RecvTimeoutError::Timeout) if interrupt.is_none() => {
                        if let Err(e) = Python::attach(|py| py.check_signals()) {
                            interrupt = Some(e);
                            cancel.stop.store(true, Ordering::Relaxed);
                        }
                    }
                    Err(RecvTimeoutError::Timeout) => {}
                }
            }
        })
    });
    // A handled signal is raised even if planning finished first, so that
    // Ctrl-C is never swallowed.
    if let Some(e) = interrupt {
        return Err(e);
    }
    match outcome {
        Some(Ok(result)) => result
            .map(|inner| Plan { inner })
            .map_err(|e| to_py_err(py, e)),
        Some(Err(payload)) => Err(internal_error(payload)),
        None => Err(internal_error(Box::new(
            "the planner thread ended without a result",
        ))),
    }
}

/// The result of `plan()`: the status, the steps from start to goal, and
/// statistics; the same content as the JSON file of `gm plan --out`.
///
/// Array attributes have one row per step, K = len(steps), starting at the
/// start configuration; N is the number of fingers. Plans compare equal when
/// their contents are equal apart from timings (`stats["seconds"]`), and
/// pickle.
#[pyclass(frozen, module = "graspless")]
pub struct Plan {
    inner: gm_core::Plan,
}

/// Finger `i`'s force among `contacts`, if it has one.
fn finger_force(contacts: &[ContactReport], i: usize) -> Option<[Real; 2]> {
    contacts
        .iter()
        .find(|c| c.kind == ContactKind::Finger && c.finger == Some(i))
        .and_then(|c| c.force)
}

impl Plan {
    /// N, the number of fingers of the planned scene.
    fn fingers(&self) -> usize {
        self.inner.scene.fingers.count
    }

    /// A (K, N, 2) array with `value(step, finger)` per finger of each step.
    fn per_finger<'py>(
        &self,
        py: Python<'py>,
        value: impl Fn(&gm_core::plan::Step, usize) -> Option<[Real; 2]>,
    ) -> PyResult<Bound<'py, PyArray3<Real>>> {
        let n = self.fingers();
        let mut flat = Vec::with_capacity(self.inner.steps.len() * n * 2);
        for step in &self.inner.steps {
            for i in 0..n {
                flat.extend(value(step, i).unwrap_or([Real::NAN; 2]));
            }
        }
        PyArray1::from_vec(py, flat).reshape([self.inner.steps.len(), n, 2])
    }
}

/// Whether `a` and `b` are equal but for their timings (`stats.seconds`).
fn same_but_timings(a: &gm_core::Plan, b: &gm_core::Plan) -> bool {
    // Destructured, so that a new field cannot be left out of the comparison.
    let gm_core::Plan {
        status,
        reason,
        summary,
        stats,
        steps,
        reached,
        contact_states,
        scene,
    } = a;
    let untimed = |s: &gm_core::plan::Stats| {
        let mut s = s.clone();
        s.seconds = Default::default();
        s
    };
    *status == b.status
        && *reason == b.reason
        && *summary == b.summary
        && *steps == b.steps
        && *reached == b.reached
        && *contact_states == b.contact_states
        && *scene == b.scene
        && untimed(stats) == untimed(&b.stats)
}

#[pymethods]
impl Plan {
    /// `"found"`, `"invalid_start"` (no usable node has the start pose),
    /// `"invalid_goal"`, `"no_path"` (the graph does not join them),
    /// `"timed_out"` (the time limit passed first) or `"over_budget"` (the
    /// search reached `planner.max_memory` part way).
    #[getter]
    fn status(&self) -> &'static str {
        self.inner.status.as_str()
    }

    /// Why there is no plan; None when found.
    #[getter]
    fn reason(&self) -> Option<String> {
        self.inner.reason.clone()
    }

    /// The number of regrasp steps.
    #[getter]
    fn regrasps(&self) -> usize {
        self.inner.summary.regrasps
    }

    /// The number of steps on which a finger slides over the object
    /// (`fingers.motion` with `"slide"`).
    #[getter]
    fn finger_slides(&self) -> usize {
        self.inner.summary.finger_slides
    }

    /// The number of steps on which a finger rolls along the object
    /// (`fingers.motion` with `"roll"`).
    #[getter]
    fn finger_rolls(&self) -> usize {
        self.inner.summary.finger_rolls
    }

    /// Total cost, always finite: X_regr per regrasp plus the displacement
    /// costs (eq. 11-12), or the displacement costs alone when the scene gives
    /// no `planner.regrasp_cost` (paths then compare as (regrasps, cost));
    /// None without a plan.
    #[getter]
    fn cost(&self) -> Option<Real> {
        self.inner.summary.cost
    }

    /// The steps as dicts, as in the JSON file: `kind` (`start`, `displace`,
    /// `regrasp`, `transition`, `finger_slide`, `finger_roll`), `state`,
    /// `coords` (theta in degrees), `finger_moved`, `cost`, the
    /// configuration's stability report (`status`, `d`, `pose`, `centroid`,
    /// `contacts`, `fingers`) and `motion`, the forces during the step's
    /// motion (None for the start, regrasps and transitions).
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value = guard(py, || to_json_value(&self.inner.steps))?;
        json_to_py(py, &value)
    }

    /// Statistics as a dict: `candidates`, `valid_nodes`, `usable_nodes`,
    /// `states`, `arcs`, `lp_solves`, `threads`, `solver` and `seconds` per phase.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value = guard(py, || to_json_value(&self.inner.stats))?;
        json_to_py(py, &value)
    }

    /// The contact-state graph of a scene whose states were generated, as a
    /// dict (the form of `gm states --json`): `states` (each with `name`,
    /// `contacts` in words, `dof`, `coordinates` as [least, greatest] per
    /// coordinate, `lattice_points`, `elaborated`), `edges` (`a`, `b`, rough
    /// `cost`, `shared` lattice points), `start` and `goal` (the states
    /// holding those poses), `k` and the k shortest `paths` of the last
    /// elaboration (`states`, `cost`), and `attempts` (`k`, `states`
    /// elaborated, `status`), one per elaboration. None for hand-written states.
    #[getter]
    fn contact_states<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(cs) = &self.inner.contact_states else {
            return Ok(None);
        };
        let value = guard(py, || to_json_value(cs))?;
        json_to_py(py, &value).map(Some)
    }

    /// The scene that was planned (embedded in the plan).
    #[getter]
    fn scene(&self, py: Python<'_>) -> PyResult<Scene> {
        guard(py, || gm_core::Scene::from_spec(self.inner.scene.clone()))
            .map(|inner| Scene { inner })
    }

    /// The object's pose `[x, y, theta]` per step, theta in degrees, (K, 3).
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<Real>>> {
        let flat: Vec<Real> = self
            .inner
            .steps
            .iter()
            .flat_map(|s| s.stability.pose)
            .collect();
        PyArray1::from_vec(py, flat).reshape([self.inner.steps.len(), 3])
    }

    /// Each finger's contact point on the object per step, world frame, (K, N, 2).
    #[getter]
    fn finger_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<Real>>> {
        self.per_finger(py, |step, i| step.stability.fingers.get(i).map(|f| f.point))
    }

    /// Each finger's force on the object per step by the force rule, world
    /// frame, (K, N, 2); NaN where none was solved.
    #[getter]
    fn finger_forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<Real>>> {
        self.per_finger(py, |step, i| finger_force(&step.stability.contacts, i))
    }

    /// Each finger's force on the object while the object moves, per step,
    /// world frame, (K, N, 2): the force rule under the displacement's own
    /// motion (environment contacts sliding where it slides them). NaN for
    /// the start, regrasps and transitions, which have no motion.
    #[getter]
    fn motion_forces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<Real>>> {
        self.per_finger(py, |step, i| {
            step.motion
                .as_ref()
                .and_then(|m| finger_force(&m.contacts, i))
        })
    }

    /// The margin d per step while the object moves, (K,); NaN where a step
    /// has no motion.
    #[getter]
    fn motion_margins<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Real>> {
        let d: Vec<Real> = self
            .inner
            .steps
            .iter()
            .map(|s| s.motion.as_ref().and_then(|m| m.d).unwrap_or(Real::NAN))
            .collect();
        PyArray1::from_vec(py, d)
    }

    /// The plan sampled in time for a robot, `samples` times per step (at
    /// least 1): one row per sample, 1 + samples × (len(steps) - 1) in all.
    /// Columns: `phase` (the step reached; 0 for the start sample), `kind`,
    /// `s` (time within the phase, in (0, 1]), `t` (phase - 1 + s), the
    /// object's `x`, `y`, `theta` (degrees), per finger i `cx_i`, `cy_i` (disk
    /// centre), `turn_i` (turning angle, 0), `fx_i`, `fy_i` (force on the
    /// object: during motion for displacements, NaN while lifted),
    /// `contact_i` (1 touching, 0 lifted), and `path_found` (0 on a regrasp
    /// whose finger has no collision-free path; its lifted centres are NaN).
    /// A pandas DataFrame (notes in `df.attrs["notes"]`) when pandas is
    /// importable and `frame` is not False, else a dict of numpy arrays with
    /// the notes under `"notes"`. Raises `ArgumentError` for `samples` < 1 or a
    /// plan that was not found.
    #[pyo3(signature = (samples=10, frame=None))]
    fn trajectory<'py>(
        &self,
        py: Python<'py>,
        samples: i64,
        frame: Option<bool>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let t = guard(py, || {
            let k = usize::try_from(samples)
                .map_err(|_| Error::argument("samples", "must be at least 1 (samples per step)"))?;
            gm_core::trajectory::trajectory(&self.inner, k)
        })?;
        let columns = pyo3::types::PyDict::new(py);
        let col = |f: &dyn Fn(&gm_core::trajectory::Sample) -> Real| -> Vec<Real> {
            t.samples.iter().map(f).collect()
        };
        let ints = |f: &dyn Fn(&gm_core::trajectory::Sample) -> i64| -> Vec<i64> {
            t.samples.iter().map(f).collect()
        };
        columns.set_item("phase", PyArray1::from_vec(py, ints(&|s| s.phase as i64)))?;
        let kinds: Vec<&str> = t.samples.iter().map(|s| s.kind.as_str()).collect();
        columns.set_item("kind", kinds)?;
        columns.set_item("s", PyArray1::from_vec(py, col(&|s| s.s)))?;
        columns.set_item("t", PyArray1::from_vec(py, col(&|s| s.t)))?;
        for (k, name) in ["x", "y", "theta"].iter().enumerate() {
            columns.set_item(*name, PyArray1::from_vec(py, col(&|s| s.pose[k])))?;
        }
        for i in 0..self.fingers() {
            let f = |s: &gm_core::trajectory::Sample| s.fingers[i];
            type Column<'a> = (&'a str, &'a dyn Fn(&gm_core::trajectory::Sample) -> Real);
            let reals: [Column; 5] = [
                ("cx", &|s| f(s).center[0]),
                ("cy", &|s| f(s).center[1]),
                ("turn", &|s| f(s).turn),
                ("fx", &|s| f(s).force[0]),
                ("fy", &|s| f(s).force[1]),
            ];
            for (name, value) in reals {
                columns.set_item(format!("{name}_{i}"), PyArray1::from_vec(py, col(value)))?;
            }
            columns.set_item(
                format!("contact_{i}"),
                PyArray1::from_vec(py, ints(&|s| i64::from(f(s).contact))),
            )?;
        }
        columns.set_item(
            "path_found",
            PyArray1::from_vec(py, ints(&|s| i64::from(s.path_found))),
        )?;
        py.import("graspless.trajectory")?
            .getattr("_finish")?
            .call1((columns, t.notes.clone(), frame))
    }

    /// Whether the plan holds over intervals of friction and weight and a
    /// centre-of-mass region, as `gm certify --json` reports it: a dict with
    /// `holds`, `d_worst`, `worst_step`, the box, `steps` (each `d_worst`,
    /// `at`, `bound`, `holds`) and `mu_environment_range`, the largest
    /// interval of μ_env around the nominal over which the plan holds.
    /// `overrides` as in `Scene.with_overrides`, e.g.
    /// `{"friction.environment": [0.2, 0.6]}`; without them the plan's own
    /// scene's box. Raises `ArgumentError` for a plan that was not found.
    #[pyo3(signature = (overrides=None))]
    fn certify<'py>(
        &self,
        py: Python<'py>,
        overrides: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let texts = match overrides {
            Some(o) => override_texts(py, o)?,
            None => Vec::new(),
        };
        let value = guard(py, || {
            if self.inner.status != gm_core::PlanStatus::Found {
                return Err(Error::argument(
                    "plan",
                    format!(
                        "the plan's status is `{}`: only a found plan can be certified",
                        self.inner.status.as_str()
                    ),
                ));
            }
            let cert =
                gm_core::certify::certify_plan(&self.inner, &texts, &self.inner.stats.solver)?;
            to_json_value(&cert)
        })?;
        json_to_py(py, &value)
    }

    /// The plan as JSON text, the format of `gm plan --out`.
    fn to_json(&self, py: Python<'_>) -> PyResult<String> {
        guard(py, || Ok(self.inner.to_json()))
    }

    /// Reads a plan from JSON text (`to_json()` or a `gm plan --out` file).
    /// Raises `PlanFileError`.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<Self> {
        guard(py, || gm_core::Plan::from_json(text)).map(|inner| Self { inner })
    }

    /// The plan drawn as a standalone SVG document, as `gm render --svg` draws
    /// it: every `stride`-th step (about ten by default), always keeping the
    /// start, the last step, regrasps and state changes.
    #[pyo3(signature = (stride=None))]
    fn to_svg(&self, py: Python<'_>, stride: Option<usize>) -> PyResult<String> {
        let settings = gm_core::render::RenderSettings {
            stride,
            ..Default::default()
        };
        guard(py, || Ok(gm_core::render::svg(&self.inner, &settings)))
    }

    /// The figure data that `to_svg()` draws, as a dict: the format of
    /// `gm render --figure` (whose help lists the fields). World bounds, the
    /// steps drawn (every `stride`-th, about ten by default, always keeping
    /// the start, the last step, regrasps and state changes), the force scale,
    /// colours, captions, and each step's outline, finger disks, force arrows
    /// and regrasp move in world coordinates. The title names the scene's
    /// states.
    #[pyo3(signature = (stride=None))]
    fn figure<'py>(&self, py: Python<'py>, stride: Option<usize>) -> PyResult<Bound<'py, PyAny>> {
        let settings = gm_core::render::RenderSettings {
            stride,
            ..Default::default()
        };
        let value = guard(py, || {
            to_json_value(&gm_core::render::figure(&self.inner, &settings))
        })?;
        json_to_py(py, &value)
    }

    /// Draws the plan with matplotlib (`pip install 'graspless[plot]'`) into
    /// `ax`, or a new figure's axes when `ax` is None, and returns the axes.
    /// Without `step`, the overview of every `stride`-th step; with `step=i`,
    /// step i with its finger disks and force arrows. It draws `figure(stride)`.
    #[pyo3(signature = (ax=None, *, step=None, stride=None))]
    fn plot<'py>(
        &self,
        py: Python<'py>,
        ax: Option<Bound<'py, PyAny>>,
        step: Option<usize>,
        stride: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let figure = self.figure(py, stride)?;
        let kwargs = pyo3::types::PyDict::new(py);
        kwargs.set_item("step", step)?;
        py.import("graspless.plot")?
            .getattr("plot_figure")?
            .call((figure, ax), Some(&kwargs))
    }

    /// What `gm plan` prints about the plan, as text: the status and reason,
    /// the plan's regrasps, steps and cost, the nodes, arcs, LP solves,
    /// search, seconds and memory of its statistics, and its contact-state
    /// graph (the process's peak memory is left out: it is the Python
    /// process's).
    fn report(&self, py: Python<'_>) -> PyResult<String> {
        guard(py, || {
            Ok(gm_core::report::PlanReport::of(&self.inner, None).to_string())
        })
    }

    /// Jupyter's picture of the plan: `to_svg()`, the SVG filmstrip.
    fn _repr_svg_(&self, py: Python<'_>) -> PyResult<String> {
        self.to_svg(py, None)
    }

    /// Jupyter's rich display of the plan: the animated HTML page that
    /// `gm render --html` writes (self-contained; play, pause and a step
    /// slider).
    fn _repr_html_(&self, py: Python<'_>) -> PyResult<String> {
        let settings = gm_core::render::RenderSettings::default();
        guard(py, || Ok(gm_core::render::html(&self.inner, &settings)))
    }

    /// Equal contents, timings (`stats["seconds"]`) aside.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<Plan>()
            .is_ok_and(|o| same_but_timings(&o.get().inner, &self.inner))
    }

    fn __repr__(&self) -> String {
        match self.inner.summary.cost {
            Some(cost) => format!(
                "Plan(status={:?}, regrasps={}, steps={}, cost={cost})",
                self.status(),
                self.inner.summary.regrasps,
                self.inner.steps.len()
            ),
            None => format!("Plan(status={:?})", self.status()),
        }
    }

    /// Pickles as the JSON text.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let from_json = py.get_type::<Plan>().getattr("from_json")?;
        (from_json, (self.to_json(py)?,)).into_pyobject(py)
    }
}
