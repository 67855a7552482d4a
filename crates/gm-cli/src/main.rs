//! `gm`: plan graspless manipulation from scene files.

use std::fmt::Write as _;
use std::io::{IsTerminal as _, Write as _};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use gm_core::assess::{Query, assess_query};
use gm_core::math::Real;
use gm_core::progress::Progress;
use gm_core::render::{self, RenderSettings};
use gm_core::report::{CheckReport, PlanReport, StatesReport, process_peak_bytes};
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
    /// `gm plan`: the search reached `planner.max_memory` or
    /// `planner.max_candidates` before it ended, or a wider contact-state
    /// attempt was over one before it ran.
    pub const OVER_BUDGET: u8 = 8;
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
2 bad input (scene, plan file or argument), 3 invalid start, 4 invalid goal, 5 no path, 6 `gm certify`: the plan does not hold over the box, 7 `gm plan`: timed out, 8 `gm plan`: over budget \
(planner.max_memory or planner.max_candidates reached part way; the plan file says where)."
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
    /// does not depend on it, but the budgets do: `planner.max_candidates`
    /// bounds the eager lattice's candidates and the finger sets the lazy
    /// search evaluates.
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
    let (mut report, refused) = CheckReport::partial(&scene, &args.scene.display().to_string());
    if let Some(path) = svg {
        let svg = report.scene_svg(&scene, &titled(&args.scene));
        if let Err(e) = write_file(path, &svg) {
            // What was found before the file is printed, as it comes.
            report.memory = None;
            report.invalid = None;
            out.push_str(&report.to_string());
            return Err(e);
        }
        report.wrote.push(path.display().to_string());
    }
    out.push_str(&report.to_string());
    if let Some(e) = refused {
        return Err(e.into());
    }
    Ok(match report.invalid.as_ref().map(|i| i.endpoint.as_str()) {
        Some("start") => exit::INVALID_START,
        Some(_) => exit::INVALID_GOAL,
        None => exit::OK,
    })
}

/// Render settings titled by the name of the file drawn from.
fn titled(file: &Path) -> RenderSettings {
    RenderSettings {
        title: file.file_name().map(|n| n.to_string_lossy().into()),
        ..Default::default()
    }
}

fn states(args: &StatesArgs, out: &mut String) -> Result<(), Failure> {
    let scene = args.scene.load()?;
    let file = args.scene.scene.display();
    let mut report = StatesReport::of(&scene, &file.to_string());
    let Some(graph) = report.graph() else {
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
        } else {
            out.push_str(&report.to_string());
        }
        return Ok(());
    };
    if let Some(path) = &args.svg {
        let settings = titled(&args.scene.scene);
        write_file(path, &render::states_svg(&scene, graph, &settings))?;
    }
    if args.json {
        outln!(
            out,
            "{}",
            serde_json::to_string(graph).expect("reports serialise")
        );
        return Ok(());
    }
    if let (Some(path), StatesReport::Generated { wrote, .. }) = (&args.svg, &mut report) {
        wrote.push(path.display().to_string());
    }
    out.push_str(&report.to_string());
    Ok(())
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
    let mut report = PlanReport::of(&plan, process_peak_bytes());
    report.wrote = [&args.out, &args.svg]
        .into_iter()
        .flatten()
        .map(|p| p.display().to_string())
        .collect();
    out.push_str(&report.to_string());
    Ok(match plan.status {
        PlanStatus::Found => exit::OK,
        PlanStatus::InvalidStart => exit::INVALID_START,
        PlanStatus::InvalidGoal => exit::INVALID_GOAL,
        PlanStatus::NoPath => exit::NO_PATH,
        PlanStatus::TimedOut => exit::TIMED_OUT,
        PlanStatus::OverBudget => exit::OVER_BUDGET,
    })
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
    let plan = gm_core::Plan::from_json_file(&args.plan)?;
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
    let plan = gm_core::Plan::from_json_file(&args.plan)?;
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
