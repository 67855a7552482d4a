//! `gm`: plan graspless manipulation from scene files.

use std::fmt::Write as _;
use std::io::{IsTerminal as _, Write as _};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use gm_core::assess::{Query, assess_query};
use gm_core::contact::Axis;
use gm_core::math::Real;
use gm_core::progress::Progress;
use gm_core::render::{self, RenderSettings};
use gm_core::stability::Solver;
use gm_core::{Error, GraphMode, PlanSettings, PlanStatus, Scene};

/// `writeln!` into a `String`, which cannot fail.
macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {{
        let _ = writeln!($out, $($arg)*);
    }};
}

/// Exit codes, documented in `gm --help`.
mod exit {
    /// A plan was found, or the command succeeded.
    pub const OK: u8 = 0;
    /// Something failed that is not the input's fault: writing an output
    /// file, or planning was cancelled.
    pub const FAILURE: u8 = 1;
    /// Bad input: the scene, a plan file or an argument.
    pub const BAD_INPUT: u8 = 2;
    /// `gm plan`: no usable node has the start pose.
    pub const INVALID_START: u8 = 3;
    /// `gm plan`: no usable node has the goal pose.
    pub const INVALID_GOAL: u8 = 4;
    /// `gm plan`: the graph does not join start and goal.
    pub const NO_PATH: u8 = 5;
    /// `gm plan`: the time limit passed before the search ended.
    pub const TIMED_OUT: u8 = 7;
    /// `gm certify`: the plan does not hold over the whole box.
    pub const NOT_CERTIFIED: u8 = 6;
}

#[derive(Parser)]
#[command(
    name = "gm",
    version,
    about = "Plan graspless manipulation (pushing, tumbling, sliding) by multiple robot fingers",
    long_about = "Plan graspless manipulation by multiple robot fingers: a planar object is pushed, \
tumbled and slid over a polygonal environment by N disk fingers, with regrasps where needed \
(Maeda, Kijimoto, Aiyama and Arai, ICRA 2001).",
    after_help = "Exit codes: 0 success (a plan was found), 1 failure (e.g. an output file could not be written), \
2 bad input (scene, plan file or argument), 3 invalid start, 4 invalid goal, 5 no path, 6 `gm certify`: the plan does not hold over the box, 7 `gm plan`: timed out."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Validate a scene and print each state's degrees of freedom and lattice size.
    Check {
        #[command(flatten)]
        scene: SceneArgs,
        /// Draw the scene as SVG into this file: the environment, the start
        /// and goal poses, and each state's object outline at the ends of its
        /// coordinate ranges.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// The contact-state graph of a scene whose states are generated: each
    /// state, the edges with their rough costs, the start's and goal's states
    /// and the k shortest paths the planner elaborates first.
    States(StatesArgs),
    /// The stability margin d at one configuration, with every contact force.
    Stability(StabilityArgs),
    /// Plan a manipulation from the scene's start pose to its goal pose.
    Plan(PlanArgs),
    /// Draw a plan file (from `gm plan --out`) as an SVG filmstrip or an animated HTML page,
    /// or write the figure data they are drawn from as JSON.
    Render(RenderArgs),
    /// Export a found plan's trajectory for a robot: the object's pose and each
    /// finger's disk centre, turning angle, force and contact, sampled in time.
    Export(ExportArgs),
    /// Check whether a plan holds over intervals of friction and weight and a
    /// centre-of-mass region (its own scene's, or set with --set): per step
    /// and for the whole plan, the worst d and where, and the largest
    /// interval of μ_env around the nominal over which the plan holds.
    Certify(CertifyArgs),
}

#[derive(Args)]
struct CertifyArgs {
    /// The plan file (JSON, from `gm plan --out`).
    plan: PathBuf,
    /// Override a value of the plan's scene, e.g.
    /// `--set friction.environment=[0.2,0.6]` (values in TOML syntax); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
    /// Print the certificate as one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct StatesArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Print one JSON object instead of text: the form of a plan's
    /// `contact_states` (`states`, `edges`, `start`, `goal`, `k`, `paths`,
    /// and `attempts`, empty before planning); `null` for hand-written states.
    #[arg(long)]
    json: bool,
    /// Draw the graph as SVG into this file: one node per state (a picture of
    /// the object in it), rows by degrees of freedom, edges labelled with
    /// their rough costs, the k shortest paths highlighted.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
}

#[derive(Args)]
struct ExportArgs {
    /// The plan file (JSON, from `gm plan --out`).
    plan: PathBuf,
    /// Write the trajectory as CSV to this file.
    ///
    /// Columns: `phase` (the step reached; 0 for the start sample), `kind`,
    /// `s` (time within the phase, in (0, 1]), `t` (phase - 1 + s), the
    /// object's `x`, `y`, `theta` (degrees), then per finger i `cx_i`, `cy_i`
    /// (disk centre), `turn_i` (turning angle, degrees), `fx_i`, `fy_i` (force
    /// on the object; NaN while lifted), `contact_i` (1 touching, 0 lifted),
    /// and `path_found` (0 on a regrasp whose finger has no collision-free
    /// path inside the workspace; its lifted centres are then NaN).
    #[arg(long, value_name = "FILE")]
    csv: PathBuf,
    /// Samples per step (at least 1).
    #[arg(long, value_name = "K", default_value_t = 10)]
    samples: u64,
}

#[derive(Args)]
struct PlanArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Write the plan as JSON to this file.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Draw the plan as SVG into this file (also when no plan is found).
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Worker threads (default: one per core). The plan does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// The LP solver.
    #[arg(long, value_enum, default_value_t = SolverArg::Dense)]
    solver: SolverArg,
    /// How the graph is evaluated: as the search reaches its nodes and arcs
    /// (lazy, the default), or all of it before the search (eager). The plan
    /// does not depend on it.
    #[arg(long, value_enum, default_value_t = GraphArg::Lazy)]
    graph: GraphArg,
    /// Seconds the search may take (the same as `--set planner.time_limit=S`):
    /// past them the status is `timed_out`, with a lower bound on any plan's
    /// cost.
    #[arg(long, value_name = "S")]
    time_limit: Option<f64>,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

/// `--solver`: which solver computes the stability margins.
#[derive(Clone, Copy, ValueEnum)]
enum SolverArg {
    /// Exact dense simplex and active-set methods, falling back to clarabel
    /// where they report trouble.
    Dense,
    /// Clarabel's interior-point method (the reference).
    Clarabel,
}

impl From<SolverArg> for Solver {
    fn from(s: SolverArg) -> Self {
        match s {
            SolverArg::Dense => Solver::Dense,
            SolverArg::Clarabel => Solver::Clarabel,
        }
    }
}

/// `--graph`: when the graph's nodes and arcs are evaluated.
#[derive(Clone, Copy, ValueEnum)]
enum GraphArg {
    /// Every node and arc of every state, before the search.
    Eager,
    /// Each node when the search first needs it, its arcs when it is expanded.
    Lazy,
}

impl From<GraphArg> for GraphMode {
    fn from(g: GraphArg) -> Self {
        match g {
            GraphArg::Eager => GraphMode::Eager,
            GraphArg::Lazy => GraphMode::Lazy,
        }
    }
}

#[derive(Args)]
struct RenderArgs {
    /// The plan file (JSON, from `gm plan --out`).
    plan: PathBuf,
    /// Write a standalone SVG picture to this file.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Write a self-contained HTML page that animates the plan to this file.
    #[arg(long)]
    html: Option<PathBuf>,
    /// Write the figure data that the SVG and the HTML page draw as JSON to
    /// this file (`--help` lists its fields).
    ///
    /// The data is decided once, in world coordinates (x right, y up). Its
    /// fields: `title`, `status`, `heading`, `headline` and `parameters`
    /// (legend text); `bounds` (`lo`, `hi`: the world rectangle shown, after
    /// the aspect clamp); `stride`, `drawn` (the indices of the steps drawn)
    /// and `opacity` (their overview fade); `force_scale` (world length per
    /// unit of force), `largest_force`, `finger_radius`; `colours` (per state,
    /// fingers, regrasps, forces, environment, text); `captions`;
    /// `environment` (half-planes clipped to the bounds as polygons with their
    /// boundary segment, polygons as given); `poses` (start and goal
    /// outlines); `finger_paths`; `steps` (every step: caption, title, colours,
    /// object outline, centroid, finger disks, force arrows from contact point
    /// to tip, regrasp move from old to new disk centre); `legend` (keys).
    #[arg(long, value_name = "FILE")]
    figure: Option<PathBuf>,
    /// Draw every N-th step in the SVG and the figure data (regrasps,
    /// transitions and the goal always); default: about ten steps.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    stride: Option<u64>,
}

#[derive(Args)]
struct SceneArgs {
    /// The scene file (TOML).
    scene: PathBuf,
    /// Override a scene value, e.g. `--set friction.environment=0.2` or
    /// `--set state.0.slide=1.5` (values in TOML syntax); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl SceneArgs {
    fn load(&self) -> Result<Scene, Error> {
        Scene::from_toml_file_with(&self.scene, &split_overrides(&self.overrides)?)
    }
}

/// `--set KEY=VALUE` arguments as (key, value) pairs.
fn split_overrides(overrides: &[String]) -> Result<Vec<(String, String)>, Error> {
    overrides
        .iter()
        .map(|o| {
            o.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .ok_or_else(|| Error::argument("--set", format!("`{o}` is not KEY=VALUE")))
        })
        .collect()
}

#[derive(Args)]
struct StabilityArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// The contact state.
    #[arg(long)]
    state: String,
    /// The state's coordinates, e.g. `theta=-30,slide=2` (θ in degrees); fixed
    /// coordinates may be left out.
    #[arg(long, default_value = "")]
    coords: String,
    /// Finger positions: arc lengths along the boundary from vertex 0,
    /// counter-clockwise, e.g. `13.5,9.75` (taken modulo the perimeter). Give
    /// fewer than the scene's fingers to test a hold with the others lifted,
    /// as during a regrasp.
    #[arg(long, allow_hyphen_values = true)]
    fingers: String,
    /// Object velocity `dx,dy,dtheta` (origin velocity; turning rate in degrees):
    /// environment contacts whose points move along their edge slide.
    #[arg(long, allow_hyphen_values = true)]
    velocity: Option<String>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// The LP solver.
    #[arg(long, value_enum, default_value_t = SolverArg::Dense)]
    solver: SolverArg,
}

fn numbers(name: &str, text: &str) -> Result<Vec<Real>, Error> {
    text.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            s.trim()
                .parse::<Real>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    Error::argument(name, format!("`{}` is not a finite number", s.trim()))
                })
        })
        .collect()
}

/// Why a command failed: bad input (or a cancelled plan), or an output file
/// that could not be written.
enum Failure {
    /// From gm-core: the scene, a plan file, an argument, or cancellation.
    Core(Error),
    /// Writing an output file.
    Write(Error),
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::Core(e)
    }
}

impl Failure {
    fn exit_code(&self) -> u8 {
        match self {
            Failure::Write(_) | Failure::Core(Error::Cancelled) => exit::FAILURE,
            Failure::Core(
                Error::Scene(_)
                | Error::Argument { .. }
                | Error::PlanFile { .. }
                | Error::Io { .. },
            ) => exit::BAD_INPUT,
        }
    }

    fn error(&self) -> &Error {
        match self {
            Failure::Core(e) | Failure::Write(e) => e,
        }
    }
}

fn check(args: &SceneArgs, svg: Option<&Path>, out: &mut String) -> Result<u8, Failure> {
    let scene = args.load()?;
    let world = scene.world();
    let (object, fingers) = (world.object(), world.fingers());
    let size = gm_core::lattice::LatticeSize::of(world, scene.states());
    let placements = size.cells.saturating_pow(fingers.count() as u32);
    outln!(out, "{}: ok", args.scene.display());
    outln!(
        out,
        "object: {} vertices, perimeter {}, weight {}; {} finger(s) of radius {}, {} boundary cells",
        object.vertices().len(),
        number(object.perimeter()),
        number(object.weight()),
        fingers.count(),
        number(fingers.radius()),
        size.cells
    );
    let mut total = 0u64;
    for st in scene.states() {
        let describe = |axis: Axis| {
            use gm_core::contact::Coordinate::*;
            match st.coordinate(axis) {
                Range(r) => format!(
                    "{} {} values from {} to {}",
                    axis.name(),
                    r.count,
                    number(r.from),
                    number(r.value(r.count - 1))
                ),
                Sampled { from, to, step } => format!(
                    "{} {} values from {} to {} (grid step {}, with the states' meeting points)",
                    axis.name(),
                    st.lattice_values(axis),
                    number(*from),
                    number(*to),
                    number(*step)
                ),
                Fixed(v) => format!("{} fixed at {}", axis.name(), number(*v)),
                Determined(v) => {
                    format!("{} = {} (fixed by the contacts)", axis.name(), number(*v))
                }
                Unused => format!("{} determined by the contacts", axis.name()),
            }
        };
        let candidates = (st.lattice_size() as u64).saturating_mul(placements);
        total = total.saturating_add(candidates);
        outln!(
            out,
            "state {}: {} DOF of the contact state, {} sampled on the lattice ({}; {}), {} lattice points x {} finger placements = {} candidates",
            st.name(),
            st.degrees_of_freedom(),
            st.axes().len(),
            describe(Axis::Theta),
            describe(Axis::Slide),
            st.lattice_size(),
            placements,
            candidates
        );
    }
    outln!(out, "total: {total} candidates");
    // Generated states: planning elaborates the states on the k shortest
    // paths of the contact-state graph first, so the budget applies to them.
    let first = scene.contact_graph().map(|graph| {
        let k = scene.planner().generation.contact_paths;
        let (keep, _, _) = graph.elaborated(k);
        let sub = scene.with_states(&keep);
        let names: Vec<&str> = sub.states().iter().map(|s| s.name()).collect();
        let candidates = gm_core::lattice::LatticeSize::of(sub.world(), sub.states())
            .candidates
            .unwrap_or(u64::MAX);
        outln!(
            out,
            "contact states: {} generated from the geometry; planning elaborates first the {} on the {k} shortest paths of the contact-state graph ({candidates} candidates): {}",
            scene.states().len(),
            keep.len(),
            names.join(", ")
        );
        (sub, candidates)
    });
    let (budget_scene, total) = match &first {
        Some((sub, candidates)) => (sub, *candidates),
        None => (&scene, total),
    };
    let max_candidates = scene.planner().max_candidates;
    if total > max_candidates {
        outln!(
            out,
            "warning: the lattice has {total} candidates, more than planner.max_candidates = {max_candidates}: `gm plan` will refuse it"
        );
    }
    let states = scene.states();
    for m in gm_core::graph::near_misses(scene.world(), states) {
        let [ax, ay, at] = m.pose_a.to_array();
        let [bx, by, bt] = m.pose_b.to_array();
        outln!(
            out,
            "warning: states `{}` and `{}` nearly meet but share no configuration: [{ax}, {ay}, {at}] and [{bx}, {by}, {bt}] are {:.3e} apart, over the matching tolerance {:.3e}; align their lattices (more decimals) for a transition there",
            states[m.a].name(),
            states[m.b].name(),
            m.distance,
            gm_core::graph::POSE_TOLERANCE * scene.length_scale()
        );
    }
    if let Some(path) = svg {
        let settings = titled(&args.scene);
        let mut notes = vec![format!(
            "{} states · {total} candidates · start and goal dashed, each state's outline at the ends of its coordinate ranges",
            scene.states().len()
        )];
        if total > max_candidates {
            notes.push(format!(
                "over the budget planner.max_candidates = {max_candidates}: `gm plan` will refuse it"
            ));
        }
        let svg = render::scene_svg(scene.spec(), &range_ends(&scene), notes, &settings);
        write_file(path, &svg)?;
        outln!(out, "wrote {}", path.display());
    }
    // A lattice over max_candidates was warned of above; over the memory
    // budget, what is above is printed and the error follows.
    if total <= max_candidates {
        let budget = gm_core::planner::budget(budget_scene)?;
        let mib = gm_core::planner::bytes;
        outln!(
            out,
            "memory: at most {} to sample the nodes; the graph adds at most {} bytes per valid node ({} if every candidate were valid); budget {}",
            mib(budget.sampling_bytes),
            budget.graph_bytes_per_node,
            budget
                .worst_case_bytes()
                .map_or("more than 2^64 bytes".to_string(), mib),
            mib(scene.planner().max_memory)
        );
    }
    // As `gm plan` does: a start or goal in no generated state exits 3 or 4.
    if let Some(graph) = scene.contact_graph() {
        for (list, pose, which, code) in [
            (&graph.start, scene.start(), "start", exit::INVALID_START),
            (&graph.goal, scene.goal(), "goal", exit::INVALID_GOAL),
        ] {
            if list.is_empty() {
                outln!(
                    out,
                    "invalid {which}: {}",
                    gm_core::planner::untouched_reason(&scene, pose, which)
                );
                return Ok(code);
            }
        }
    }
    Ok(exit::OK)
}

/// Render settings titled by the name of the file drawn from.
fn titled(file: &Path) -> RenderSettings {
    RenderSettings {
        title: file.file_name().map(|n| n.to_string_lossy().into()),
        ..Default::default()
    }
}

/// Each state's object pose at the ends of its coordinate ranges (every
/// combination of first and last lattice value), labelled with the values.
fn range_ends(scene: &Scene) -> Vec<render::Extra> {
    use gm_core::contact::{Coordinate, Coords};
    let mut out = Vec::new();
    for st in scene.states() {
        let ends = |c: &Coordinate| -> Vec<Option<Real>> {
            match c.span() {
                Some((lo, hi)) if c.is_sampled() => vec![Some(lo), Some(hi)],
                Some((v, _)) => vec![Some(v)],
                None => vec![None],
            }
        };
        for theta in ends(st.coordinate(Axis::Theta)) {
            for slide in ends(st.coordinate(Axis::Slide)) {
                let Some(theta) = theta else { continue };
                let coords = Coords { theta, slide };
                let Some(pose) = st.pose(scene.world().object(), &coords) else {
                    continue;
                };
                let mut label = vec![st.name().to_string()];
                for axis in st.axes() {
                    label.push(format!("{} {}", axis.name(), coords.get(axis)));
                }
                out.push(render::Extra {
                    name: label.join(" "),
                    state: st.name().to_string(),
                    pose: pose.to_array(),
                    emphasis: false,
                });
            }
        }
    }
    out
}

/// A coordinate's span in words: `theta -90 to 0` or `slide 2`.
fn span_text(name: &str, [lo, hi]: [Real; 2]) -> String {
    if lo == hi {
        format!("{name} {}", number(lo))
    } else {
        format!("{name} {} to {}", number(lo), number(hi))
    }
}

/// A number for text output: at most 6 decimals, no trailing zeros; in
/// exponent form (shortest round trip) from 1e9 in magnitude.
fn number(v: Real) -> String {
    if !v.is_finite() || v.abs() >= 1e9 {
        return format!("{v:e}");
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

fn states(args: &StatesArgs, out: &mut String) -> Result<(), Failure> {
    let scene = args.scene.load()?;
    let file = args.scene.scene.display();
    let Some(report) = gm_core::plan::ContactStates::of(&scene) else {
        if args.svg.is_some() {
            return Err(Error::argument(
                "--svg",
                format!(
                    "the states of {file} are written by hand: there is no contact-state graph to draw (`gm check --svg` draws the scene)"
                ),
            )
            .into());
        }
        if args.json {
            outln!(out, "null");
            return Ok(());
        }
        outln!(
            out,
            "{file}: the states are written by hand ({} [[state]] table{}), so there is no contact-state graph: `gm plan` elaborates every state",
            scene.states().len(),
            if scene.states().len() == 1 { "" } else { "s" }
        );
        for st in scene.states() {
            let contacts: Vec<String> = (0..st.contacts().len())
                .map(|c| st.contact_label(scene.world(), c))
                .collect();
            let coords: Vec<String> = [Axis::Theta, Axis::Slide]
                .into_iter()
                .filter_map(|a| {
                    let (lo, hi) = st.coordinate(a).span()?;
                    Some(span_text(a.name(), [lo, hi]))
                })
                .collect();
            outln!(
                out,
                "state {}: {} DOF; {}; {}; {}",
                st.name(),
                st.degrees_of_freedom(),
                contacts.join(", "),
                coords.join(", "),
                points_text(st.lattice_size())
            );
        }
        return Ok(());
    };
    if let Some(path) = &args.svg {
        let settings = titled(&args.scene.scene);
        write_file(path, &render::states_svg(&scene, &report, &settings))?;
    }
    if args.json {
        outln!(
            out,
            "{}",
            serde_json::to_string(&report).expect("reports serialise")
        );
        return Ok(());
    }
    let count = |d: usize| report.states.iter().filter(|s| s.dof == d).count();
    let elaborated: Vec<&str> = report
        .states
        .iter()
        .filter(|s| s.elaborated)
        .map(|s| s.name.as_str())
        .collect();
    outln!(
        out,
        "{file}: {} contact states generated ({} with 2 DOF, {} with 1 DOF, {} with 0 DOF), {} edges",
        report.states.len(),
        count(2),
        count(1),
        count(0),
        report.edges.len()
    );
    let pose = |p: &gm_core::math::Pose| {
        let [x, y, t] = p.to_array();
        format!("[{}, {}, {}]", number(x), number(y), number(t))
    };
    outln!(
        out,
        "start {}: {}",
        pose(scene.start()),
        list_or_none(&report.start)
    );
    outln!(
        out,
        "goal {}: {}",
        pose(scene.goal()),
        list_or_none(&report.goal)
    );
    outln!(
        out,
        "paths: the {} shortest by rough cost (planner.contact_paths = {}; {} found)",
        report.k,
        report.k,
        report.paths.len()
    );
    for (i, p) in report.paths.iter().enumerate() {
        outln!(
            out,
            "  {}. {}  (cost {})",
            i + 1,
            p.states.join(" > "),
            number(p.cost)
        );
    }
    outln!(
        out,
        "elaborated: {} of {} states: {}",
        elaborated.len(),
        report.states.len(),
        if elaborated.is_empty() {
            "none".to_string()
        } else {
            elaborated.join(", ")
        }
    );
    outln!(out, "states (* elaborated):");
    for st in &report.states {
        let coords: Vec<String> = ["theta", "slide"]
            .into_iter()
            .filter_map(|k| Some(span_text(k, *st.coordinates.get(k)?)))
            .collect();
        outln!(
            out,
            "{} {}: {} DOF; {}; {}; {}",
            if st.elaborated { "*" } else { " " },
            st.name,
            st.dof,
            st.contacts.join(", "),
            coords.join(", "),
            points_text(st.lattice_points)
        );
    }
    outln!(out, "edges (rough cost, shared lattice points):");
    for e in &report.edges {
        outln!(
            out,
            "  {} -- {}: cost {}, {} shared",
            e.a,
            e.b,
            number(e.cost),
            e.shared
        );
    }
    if let Some(path) = &args.svg {
        outln!(out, "wrote {}", path.display());
    }
    Ok(())
}

fn points_text(n: usize) -> String {
    format!("{n} lattice point{}", if n == 1 { "" } else { "s" })
}

fn list_or_none(names: &[String]) -> String {
    if names.is_empty() {
        "no state holds it".to_string()
    } else {
        names.join(", ")
    }
}

fn stability(args: &StabilityArgs, out: &mut String) -> Result<(), Error> {
    let scene = args.scene.load()?;
    let mut coords = Vec::new();
    for part in args.coords.split(',').filter(|s| !s.trim().is_empty()) {
        let (k, v) = part
            .split_once('=')
            .ok_or_else(|| Error::argument("--coords", format!("`{part}` is not NAME=VALUE")))?;
        let v = numbers("--coords", v)?
            .first()
            .copied()
            .ok_or_else(|| Error::argument("--coords", "empty value"))?;
        coords.push((k.trim().to_string(), v));
    }
    let query = Query {
        state: args.state.clone(),
        coords,
        fingers: numbers("--fingers", &args.fingers)?,
        velocity: args
            .velocity
            .as_deref()
            .map(|v| numbers("--velocity", v))
            .transpose()?,
    };
    let report = assess_query(&scene, &query, &args.solver.into())
        .map_err(|e| Error::argument(format!("--{}", e.argument.as_str()), e.reason))?;
    if args.json {
        outln!(
            out,
            "{}",
            serde_json::to_string(&report).expect("reports serialise")
        );
        return Ok(());
    }
    outln!(out, "status: {}", report.status.as_str());
    match report.d {
        Some(d) => outln!(out, "d: {d:.6}"),
        None => outln!(out, "d: none"),
    }
    if let Some(reason) = &report.reason {
        outln!(out, "reason: {reason}");
    }
    outln!(
        out,
        "pose: x {:.6}, y {:.6}, theta {:.3} deg; centroid ({:.6}, {:.6})",
        report.pose[0],
        report.pose[1],
        report.pose[2],
        report.centroid[0],
        report.centroid[1]
    );
    for c in &report.contacts {
        let who = c
            .element
            .clone()
            .unwrap_or_else(|| format!("finger {}", c.finger.unwrap_or(0)));
        let force = c
            .force
            .map_or("-".to_string(), |f| format!("({:.6}, {:.6})", f[0], f[1]));
        outln!(
            out,
            "  {:<12} at ({:.4}, {:.4}) normal ({:.4}, {:.4}) {}  force {force}",
            who,
            c.point[0],
            c.point[1],
            c.normal[0],
            c.normal[1],
            c.mode.as_str()
        );
    }
    Ok(())
}

/// A progress bar on stderr, hidden when stderr is not a terminal or with `--quiet`.
struct Bar {
    bar: indicatif::ProgressBar,
}

impl Bar {
    fn new(quiet: bool) -> Self {
        let bar = if quiet || !std::io::stderr().is_terminal() {
            indicatif::ProgressBar::hidden()
        } else {
            indicatif::ProgressBar::new(0)
        };
        bar.set_style(
            indicatif::ProgressStyle::with_template("{prefix:>9} [{bar:40}] {pos}/{len} ({eta})")
                .expect("the template is valid")
                .progress_chars("=> "),
        );
        Self { bar }
    }
}

impl Progress for Bar {
    fn start(&self, phase: &str, total: u64) {
        self.bar.reset();
        self.bar.set_length(total);
        self.bar.set_prefix(phase.to_string());
    }
    fn advance(&self, n: u64) {
        self.bar.inc(n);
    }
    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

fn plan(args: &PlanArgs, out: &mut String) -> Result<u8, Failure> {
    let scene = match args.time_limit {
        None => args.scene.load()?,
        Some(t) => {
            let mut with = args.scene.overrides.clone();
            with.push(format!("planner.time_limit={t:?}"));
            SceneArgs {
                scene: args.scene.scene.clone(),
                overrides: with,
            }
            .load()?
        }
    };
    let bar = Bar::new(args.quiet);
    let settings = PlanSettings {
        threads: args.threads,
        solver: args.solver.into(),
        graph: args.graph.into(),
        ..PlanSettings::default()
    };
    let plan = gm_core::planner::plan(&scene, &settings, &bar)?;
    if let Some(path) = &args.out {
        write_file(path, &plan.to_json())?;
    }
    if let Some(path) = &args.svg {
        let settings = titled(&args.scene.scene);
        write_file(path, &render::svg(&plan, &settings))?;
    }
    let st = &plan.stats;
    outln!(out, "status: {}", plan.status.as_str());
    if let Some(reason) = &plan.reason {
        outln!(out, "reason: {reason}");
    }
    if plan.status == PlanStatus::Found {
        let moves = if plan.summary.finger_slides + plan.summary.finger_rolls > 0 {
            format!(
                ", {} finger slides, {} finger rolls",
                plan.summary.finger_slides, plan.summary.finger_rolls
            )
        } else {
            String::new()
        };
        outln!(
            out,
            "plan: {} regrasps{moves}, {} steps, cost {:.6}",
            plan.summary.regrasps,
            plan.summary.steps,
            plan.summary.cost.unwrap_or(Real::NAN)
        );
        if let Some(cert) = gm_core::certify::plan_certificate(&plan) {
            outln!(out, "certificate: {}", cert.summary());
        }
    }
    for s in &st.states {
        outln!(
            out,
            "state {}: {} valid nodes of {} candidates",
            s.name,
            s.valid_nodes,
            s.candidates
        );
    }
    outln!(
        out,
        "nodes: {} valid of {} candidates ({} with d > d_min)",
        st.valid_nodes,
        st.candidates,
        st.usable_nodes
    );
    let finger_arcs = if st.arcs.finger_slide + st.arcs.finger_roll > 0 {
        format!(
            ", {} finger slide, {} finger roll",
            st.arcs.finger_slide, st.arcs.finger_roll
        )
    } else {
        String::new()
    };
    outln!(
        out,
        "arcs: {} displace, {} regrasp ({} groups), {} transition{finger_arcs}",
        st.arcs.displace,
        st.arcs.regrasp,
        st.arcs.regrasp_groups,
        st.arcs.transition
    );
    if st.arcs.travel_refused + st.arcs.travel_searches > 0 {
        let per_state: Vec<String> = st
            .states
            .iter()
            .filter(|s| s.travel_refused > 0)
            .map(|s| format!("{} {}", s.name, s.travel_refused))
            .collect();
        outln!(
            out,
            "finger travel: {} regrasps refused ({}), {} lattice points needed the exact search",
            st.arcs.travel_refused,
            if per_state.is_empty() {
                "none".to_string()
            } else {
                per_state.join(", ")
            },
            st.arcs.travel_searches
        );
    }
    if !st.transitions.is_empty() {
        let pairs: Vec<String> = st
            .transitions
            .iter()
            .map(|t| format!("{} -> {} {}", t.from, t.to, t.count))
            .collect();
        outln!(out, "transitions: {}", pairs.join(", "));
    }
    let secs: Vec<String> = st
        .seconds
        .iter()
        .map(|(k, v)| format!("{k} {v:.3}"))
        .collect();
    outln!(
        out,
        "LP solves: {} ({} solver, {} fallbacks, {} threads)",
        st.lp_solves,
        st.solver.as_str(),
        st.fallbacks,
        st.threads
    );
    let optimality = match &st.optimality {
        Some(o) => match o.gap {
            Some(0.0) => "; proved least cost".to_string(),
            Some(gap) => format!(
                "; cost within {:.3} % of the least (lower bound {:.6})",
                100.0 * gap,
                o.lower_bound
            ),
            None => format!("; lower bound on any plan's cost {:.6}", o.lower_bound),
        },
        None => String::new(),
    };
    outln!(
        out,
        "search: {} ({} graph), {} nodes evaluated, {} expanded{optimality}",
        st.search,
        st.graph,
        st.nodes_evaluated,
        st.nodes_expanded
    );
    outln!(out, "seconds: {}", secs.join(", "));
    let estimate = if st.memory.estimate > 0 {
        format!(
            "; estimated at most {}",
            gm_core::planner::bytes(st.memory.estimate)
        )
    } else {
        String::new()
    };
    outln!(
        out,
        "memory: {:.1} MiB in nodes and arcs ({:.0} bytes per valid node, {:.0} per evaluated node{estimate}){}",
        (st.memory.nodes + st.memory.arcs + st.memory.graph) as f64 / (1 << 20) as f64,
        st.memory.bytes_per_valid_node,
        st.memory.bytes_per_evaluated_node,
        peak_memory().map_or(String::new(), |kib| format!(
            "; process peak {:.1} MiB",
            kib as f64 / 1024.0
        ))
    );
    if let Some(cs) = &plan.contact_states {
        outln!(out, "{}", contact_states_summary(cs));
    }
    for path in [&args.out, &args.svg].into_iter().flatten() {
        outln!(out, "wrote {}", path.display());
    }
    Ok(match plan.status {
        PlanStatus::Found => exit::OK,
        PlanStatus::InvalidStart => exit::INVALID_START,
        PlanStatus::InvalidGoal => exit::INVALID_GOAL,
        PlanStatus::NoPath => exit::NO_PATH,
        PlanStatus::TimedOut => exit::TIMED_OUT,
    })
}

/// One line on a plan's contact-state graph: how many states were
/// elaborated, the k and the paths of the last attempt, and every attempt.
fn contact_states_summary(cs: &gm_core::plan::ContactStates) -> String {
    let elaborated = cs.states.iter().filter(|s| s.elaborated).count();
    let paths: Vec<String> = cs.paths.iter().map(|p| p.states.join(" > ")).collect();
    let attempts: Vec<String> = cs
        .attempts
        .iter()
        .map(|a| format!("k = {}: {} states, {}", a.k, a.states, a.status.as_str()))
        .collect();
    format!(
        "contact states: {elaborated} of {} elaborated (k = {}; paths: {}); attempts: {}",
        cs.states.len(),
        cs.k,
        if paths.is_empty() {
            "none".to_string()
        } else {
            paths.join(" | ")
        },
        attempts.join(", ")
    )
}

/// Writes an output file; failing is not the input's fault.
fn write_file(path: &Path, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text).map_err(|source| {
        Failure::Write(Error::Io {
            path: path.display().to_string(),
            source,
        })
    })
}

fn render(args: &RenderArgs, out: &mut String) -> Result<(), Failure> {
    if args.svg.is_none() && args.html.is_none() && args.figure.is_none() {
        return Err(Error::argument(
            "gm render",
            "give at least one of --svg FILE, --html FILE and --figure FILE",
        )
        .into());
    }
    let plan = gm_core::Plan::from_json_file(&args.plan.display().to_string())?;
    let settings = RenderSettings {
        stride: args.stride.map(|n| n as usize),
        ..titled(&args.plan)
    };
    if let Some(path) = &args.svg {
        write_file(path, &render::svg(&plan, &settings))?;
        outln!(out, "wrote {}", path.display());
    }
    if let Some(path) = &args.html {
        write_file(path, &render::html(&plan, &settings))?;
        outln!(out, "wrote {}", path.display());
    }
    if let Some(path) = &args.figure {
        write_file(path, &render::figure(&plan, &settings).to_json())?;
        outln!(out, "wrote {}", path.display());
    }
    Ok(())
}

fn export(args: &ExportArgs, out: &mut String) -> Result<(), Failure> {
    let plan = gm_core::Plan::from_json_file(&args.plan.display().to_string())?;
    let samples = usize::try_from(args.samples).unwrap_or(usize::MAX);
    let trajectory = gm_core::trajectory::trajectory(&plan, samples).map_err(|e| match e {
        Error::Argument { name, reason } => Error::argument(
            if name == "samples" {
                "--samples".to_string()
            } else {
                args.plan.display().to_string()
            },
            reason,
        ),
        other => other,
    })?;
    let written = std::fs::File::create(&args.csv).and_then(|f| {
        let mut w = std::io::BufWriter::new(f);
        trajectory.write_csv(&mut w)
    });
    written.map_err(|source| {
        Failure::Write(Error::Io {
            path: args.csv.display().to_string(),
            source,
        })
    })?;
    for note in &trajectory.notes {
        outln!(out, "warning: {note}");
    }
    outln!(
        out,
        "wrote {} ({} samples, {} per step)",
        args.csv.display(),
        trajectory.samples.len(),
        trajectory.samples_per_step
    );
    Ok(())
}

fn certify(args: &CertifyArgs, out: &mut String) -> Result<u8, Failure> {
    let name = args.plan.display().to_string();
    let plan = gm_core::Plan::from_json_file(&name)?;
    if plan.status != gm_core::PlanStatus::Found {
        return Err(Error::PlanFile {
            path: name,
            reason: format!(
                "the plan has status `{}`: only a found plan can be certified",
                plan.status.as_str()
            ),
        }
        .into());
    }
    let overrides = split_overrides(&args.overrides)?;
    let cert = gm_core::certify::certify_plan(&plan, &overrides, &plan.stats.solver)?;
    if args.json {
        outln!(
            out,
            "{}",
            serde_json::to_string_pretty(&cert).expect("certificates serialise")
        );
    } else {
        for (i, (step, r)) in plan.steps.iter().zip(&cert.steps).enumerate() {
            let d = r
                .d_worst
                .map_or("no equilibrium".into(), |d| format!("{d:.6}"));
            let mu =
                r.at.mu_environment
                    .map_or(String::new(), |m| format!(" μ_env {m:.4}"));
            outln!(
                out,
                "step {i:3} {:<12} {} d_worst {d} ({}) at{mu} weight {} com [{:.4}, {:.4}]",
                step.kind.as_str(),
                if r.holds { "holds" } else { "FAILS" },
                r.bound.as_str(),
                r.at.weight,
                r.at.center_of_mass[0],
                r.at.center_of_mass[1],
            );
        }
        outln!(out, "{}", cert.summary());
    }
    Ok(if cert.holds {
        exit::OK
    } else {
        exit::NOT_CERTIFIED
    })
}

/// The process's peak resident memory in KiB, where the system reports it (Linux).
fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let mut out = String::new();
    let result = match &cli.command {
        Command::Check { scene, svg } => check(scene, svg.as_deref(), &mut out),
        Command::States(args) => states(args, &mut out).map(|()| exit::OK),
        Command::Stability(args) => stability(args, &mut out)
            .map(|()| exit::OK)
            .map_err(Failure::from),
        Command::Plan(args) => plan(args, &mut out),
        Command::Render(args) => render(args, &mut out).map(|()| exit::OK),
        Command::Export(args) => export(args, &mut out).map(|()| exit::OK),
        Command::Certify(args) => certify(args, &mut out),
    };
    // A closed pipe (`gm ... | head`) is not an error worth a panic.
    let _ = std::io::stdout().write_all(out.as_bytes());
    match result {
        Ok(code) => ExitCode::from(code),
        Err(failure) => {
            eprintln!("error: {}", failure.error());
            ExitCode::from(failure.exit_code())
        }
    }
}
