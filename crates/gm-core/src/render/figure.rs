//! The figure data: everything a picture of a plan decides, computed once.
//!
//! [`Figure::new`] takes a [`Plan`] and [`RenderSettings`] and fixes the world
//! bounds, the steps drawn, the force scale, every colour, caption and title,
//! and the geometry in world coordinates: object outlines, finger disks,
//! force arrows, regrasp moves, the environment clipped to the bounds and the
//! legend's entries. The SVG writer, the HTML page and Python's matplotlib
//! plot (through `gm render --figure` or `Plan.figure()`) only draw it.
//!
//! World frame: x right, y up; points are `[x, y]`. Colours are `#rrggbb`.

use std::fmt;

use serde::{Deserialize, Serialize};

use super::{RenderSettings, STEPS_DRAWN};
use crate::assess::ContactKind;
use crate::math::{Pose, Real, Vector, vector};
use crate::plan::{Plan, PlanStatus, Step, StepKind, Summary};
use crate::scene::SceneSpec;

/// A world point `[x, y]`.
pub type Point = [Real; 2];

/// A picture of a plan, ready to draw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// The title, e.g. the plan file's name, or the scene's states.
    pub title: String,
    /// The plan's status; `None` in a picture of a scene alone (`gm check --svg`).
    pub status: Option<PlanStatus>,
    /// One line for a plot's title: `found · 1 regrasp · 12 steps · cost 3.2`,
    /// or `no_path: the reason`.
    pub heading: String,
    /// The legend's headline lines: the plan's figures, or why there is none.
    pub headline: Vec<String>,
    /// The legend's line of scene parameters (friction, limits, fingers).
    pub parameters: String,
    /// The world rectangle every view shows: everything drawn, padded, with an
    /// aspect ratio (width : height) between 1 : 1.2 and 4 : 1.
    pub bounds: Bounds,
    /// Every `stride`-th step is drawn.
    pub stride: usize,
    /// The steps drawn in the overview and filmstrip, in order: every
    /// `stride`-th, the start, the last, regrasps and transitions.
    pub drawn: Vec<usize>,
    /// The overview's opacity of each drawn step's outline (same order as
    /// `drawn`), fading in from start to goal.
    pub opacity: Vec<Real>,
    /// World length of a force arrow per unit of force.
    pub force_scale: Real,
    /// The largest contact force of any step, at least the object's weight;
    /// drawn half as long as the object is wide.
    pub largest_force: Real,
    /// The finger disks' radius, world units.
    pub finger_radius: Real,
    /// The palette.
    pub colours: Colours,
    /// Captions above the overview and the filmstrip.
    pub captions: Captions,
    /// The environment, clipped to the bounds.
    pub environment: Vec<Shape>,
    /// The start and goal poses' outlines (drawn dashed).
    pub poses: Vec<MarkedPose>,
    /// Extra outlines: for a plan without a path, a sample of the poses the
    /// start reached and the furthest of them; for a scene, each state's
    /// coordinate ranges at their ends.
    #[serde(default)]
    pub outlines: Vec<Outline>,
    /// Each finger's path through every step: polylines, broken where the
    /// finger is regrasped.
    pub finger_paths: Vec<Vec<Vec<Point>>>,
    /// Every step of the plan (`drawn` picks those of the overview and the
    /// filmstrip; the HTML page animates them all).
    pub steps: Vec<FigureStep>,
    /// The legend's keys, in order.
    pub legend: Vec<LegendEntry>,
}

/// A world rectangle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    /// The lower left corner.
    pub lo: Point,
    /// The upper right corner.
    pub hi: Point,
}

/// The colours of a figure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Colours {
    /// One per contact state, in scene order.
    pub states: Vec<StateColour>,
    /// A finger disk.
    pub finger: Paint,
    /// A regrasped finger's disk; regrasp marks use its stroke.
    pub regrasp: Paint,
    /// Finger forces.
    pub finger_force: String,
    /// Environment forces.
    pub environment_force: String,
    /// Solid environment (`fill`, hatched with `hatch`) and its boundaries
    /// (`stroke`).
    pub environment: Paint,
    /// The hatch lines of solid environment.
    pub hatch: String,
    /// The background of the overview and the panels.
    pub background: String,
    /// Text and the centroid mark.
    pub ink: String,
    /// Secondary text, start and goal poses.
    pub muted: String,
    /// The status badge: green when found, red otherwise.
    pub status: String,
}

/// A fill and an outline colour.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Paint {
    /// Fill colour.
    pub fill: String,
    /// Outline colour.
    pub stroke: String,
}

/// A contact state's colours: the outline (`stroke`) and the object's fill.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StateColour {
    /// The state's name.
    pub name: String,
    /// Outline colour.
    pub stroke: String,
    /// The object's fill in this state (the stroke mixed with white).
    pub fill: String,
}

/// Captions of the picture's parts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Captions {
    /// Above the overview.
    pub overview: String,
    /// Above the filmstrip; `None` without steps.
    pub steps: Option<String>,
}

/// Whether a [`Shape`] came from a half-plane or a polygon.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    /// A half-plane: its solid side within the bounds, and its boundary line.
    HalfPlane,
    /// A polygon, as the scene gives it (drawn with its outline).
    Polygon,
}

/// One environment element, world frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shape {
    /// Half-plane or polygon.
    pub kind: ShapeKind,
    /// The solid region: a half-plane's clipped to the bounds (empty if
    /// outside), a polygon's vertices.
    pub polygon: Vec<Point>,
    /// A half-plane's boundary clipped to the bounds; `None` for polygons and
    /// boundaries outside the bounds.
    pub boundary: Option<[Point; 2]>,
}

/// The start or goal pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MarkedPose {
    /// `start` or `goal`.
    pub name: String,
    /// The object's outline.
    pub outline: Vec<Point>,
    /// Where its label goes: above the outline's top, at its mean x.
    pub label_at: Point,
}

/// An extra outline of the object: a pose the start reached when there is no
/// path, or (in `gm check`'s picture) the end of a state's coordinate range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Outline {
    /// Its label; empty for an unlabelled one.
    pub name: String,
    /// The contact state it belongs to.
    pub state: String,
    /// The object's outline.
    pub outline: Vec<Point>,
    /// Where its label goes: above the outline's top, at its mean x.
    pub label_at: Point,
    /// Stroke colour (its state's).
    pub stroke: String,
    /// Drawn bolder: the furthest pose reached.
    pub emphasis: bool,
}

/// One step of the plan, ready to draw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FigureStep {
    /// The step's index in the plan.
    pub index: usize,
    /// What the step does.
    pub kind: StepKind,
    /// The contact state after it.
    pub state: String,
    /// The object's colours: its state's.
    pub colour: Paint,
    /// A filmstrip panel's border.
    pub border: String,
    /// The panel's caption between index and state, e.g. `displace ·` or
    /// `regrasp 1 (finger 0) ·`.
    pub caption: String,
    /// The margin d, formatted (`-` without one).
    pub d: String,
    /// One line for a plot of this step: `step 3 · displace · lying · d 0.12`.
    pub title: String,
    /// The object's outline.
    pub outline: Vec<Point>,
    /// The object's centroid.
    pub centroid: Point,
    /// The finger disks (those with a finite centre).
    pub fingers: Vec<Disk>,
    /// The contact forces on the object, as arrows from the contact point:
    /// those during motion where a displacement's differ from its static
    /// ones, else the static ones (see `forces_shown`).
    pub forces: Vec<Arrow>,
    /// Which forces `forces` holds.
    pub forces_shown: ForcesShown,
    /// The move of a regrasp step.
    pub regrasp: Option<RegraspMove>,
    /// The move of a finger slide or roll step.
    #[serde(default)]
    pub finger_move: Option<FingerMoveFigure>,
    /// Where the plan was certified over a box: whether the step holds over
    /// it and its worst d, e.g. `box: holds, worst d 0.0501`, and where,
    /// e.g. `at μ_env 0.2, weight 1, c (0, 0)`.
    #[serde(default)]
    pub robust: Option<[String; 2]>,
}

/// A finger sliding or rolling along the object, drawn as its old place
/// dashed and its disk centre's path with an arrow; a roll also turns the
/// disk (the HTML page animates a radius line on it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FingerMoveFigure {
    /// The finger moved.
    pub finger: usize,
    /// `slide` or `roll`.
    pub motion: String,
    /// Its disk centre before the step.
    pub old: Point,
    /// Its disk centre after.
    pub new: Point,
    /// The disk centre's path, from `old` to `new` (around the vertex for
    /// a roll over one).
    pub path: Vec<Point>,
    /// The disk's turn during the step in radians, counter-clockwise
    /// positive: Δu / radius plus the exterior angle of a vertex rolled
    /// over; 0 for a slide.
    pub turn: Real,
    /// The mark's colour.
    pub colour: String,
}

/// Which of a step's forces a figure draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForcesShown {
    /// The forces that hold the object still at the step's configuration.
    Static,
    /// The forces while the object moves as the displacement moves it, drawn
    /// where they differ from the static ones (a sliding step's push).
    Motion,
}

/// Whether a displacement's forces during motion differ from its static
/// ones by more than drawing can hide (1e-6 of the largest force).
fn motion_differs(step: &crate::plan::Step, largest: Real) -> bool {
    let Some(m) = &step.motion else {
        return false;
    };
    let static_ = &step.stability.contacts;
    m.contacts.len() != static_.len()
        || m.contacts.iter().zip(static_).any(|(a, b)| {
            a.mode != b.mode
                || match (a.force, b.force) {
                    (Some(f), Some(g)) => {
                        (f[0] - g[0]).abs().max((f[1] - g[1]).abs()) > 1e-6 * largest
                    }
                    (None, None) => false,
                    _ => true,
                }
        })
}

/// A finger disk.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Disk {
    /// The finger's index.
    pub finger: usize,
    /// The disk's centre.
    pub centre: Point,
    /// Its radius.
    pub radius: Real,
    /// Fill colour.
    pub fill: String,
    /// Outline colour.
    pub stroke: String,
    /// Whether this step regrasps this finger.
    pub moved: bool,
}

/// A force arrow: the force on the object at `from`, scaled by the figure's
/// `force_scale`, ends at `to`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Arrow {
    /// `finger` or `environment`.
    pub kind: ContactKind,
    /// The contact point.
    pub from: Point,
    /// The arrow's tip.
    pub to: Point,
    /// Its colour.
    pub colour: String,
}

/// A regrasp: a finger lifted from `old` and put down at `new` (disk centres).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegraspMove {
    /// The regrasp's number in the plan, from 1.
    pub number: usize,
    /// The finger moved.
    pub finger: usize,
    /// Its disk centre before the step.
    pub old: Point,
    /// Its disk centre after.
    pub new: Point,
    /// The mark's colour.
    pub colour: String,
}

/// A key of the legend.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum LegendEntry {
    /// A contact state: a swatch.
    State {
        /// The state's name.
        label: String,
        /// Swatch fill.
        fill: String,
        /// Swatch outline.
        stroke: String,
    },
    /// A finger disk (plain or regrasped).
    Finger {
        /// What it shows.
        label: String,
        /// Disk fill.
        fill: String,
        /// Disk outline.
        stroke: String,
    },
    /// A kind of force arrow.
    Force {
        /// What it shows.
        label: String,
        /// Arrow colour.
        colour: String,
    },
    /// The force scale: an arrow of a round `force`, `length` world units long.
    Scale {
        /// E.g. `force 5 (weight 1)`.
        label: String,
        /// Arrow colour.
        colour: String,
        /// The force shown.
        force: Real,
        /// Its arrow's world length (`force × force_scale`).
        length: Real,
    },
}

impl Figure {
    /// The figure of `plan`: `settings` chooses the stride and the title. A
    /// plan without a path also shows the poses the start reached.
    pub fn new(plan: &Plan, settings: &RenderSettings) -> Self {
        let mut extra = Vec::new();
        if let Some(reached) = &plan.reached {
            for st in &reached.states {
                for pose in &st.poses {
                    extra.push(Extra {
                        name: String::new(),
                        state: st.name.clone(),
                        pose: *pose,
                        emphasis: false,
                    });
                }
            }
            extra.push(Extra {
                name: "furthest reached".to_string(),
                state: reached.furthest.state.clone(),
                pose: reached.furthest.pose,
                emphasis: true,
            });
        }
        let head = Head::Plan {
            status: plan.status,
            reason: plan.reason.as_deref(),
            summary: &plan.summary,
        };
        Self::build(&plan.scene, &plan.steps, head, &extra, settings)
    }

    /// A picture of a scene without a plan: the environment, the start and
    /// goal poses and the outlines in `extra`, with `notes` as the headline.
    pub fn scene(
        scene: &SceneSpec,
        extra: &[Extra],
        notes: Vec<String>,
        settings: &RenderSettings,
    ) -> Self {
        Self::build(scene, &[], Head::Scene { notes }, extra, settings)
    }

    fn build(
        scene: &SceneSpec,
        steps: &[Step],
        head: Head,
        extra: &[Extra],
        settings: &RenderSettings,
    ) -> Self {
        let no_summary = Summary::default();
        let (status, reason, summary) = match &head {
            Head::Plan {
                status,
                reason,
                summary,
            } => (Some(*status), *reason, *summary),
            Head::Scene { .. } => (None, None, &no_summary),
        };
        let vertices: Vec<Vector> = scene
            .object
            .vertices
            .iter()
            .map(|v| vector(v[0], v[1]))
            .collect();
        let size = vertices
            .iter()
            .flat_map(|a| vertices.iter().map(move |b| (*a - *b).length()))
            .fold(0.0, Real::max)
            .max(1e-9);
        let largest_force = largest_force(scene, steps);
        // The largest force is drawn half as long as the object is wide.
        let force_scale = 0.5 * size / largest_force;
        let moves = steps.len().saturating_sub(1);
        let stride = settings
            .stride
            .unwrap_or_else(|| moves.div_ceil(STEPS_DRAWN))
            .max(1);
        let kinds: Vec<StepKind> = steps.iter().map(|s| s.kind).collect();
        let drawn = drawn_steps(&kinds, stride);
        let fade = drawn.len().saturating_sub(1).max(1) as Real;
        let opacity = (0..drawn.len())
            .map(|n| 0.25 + 0.75 * n as Real / fade)
            .collect();
        let extra_outlines: Vec<Vec<Vector>> =
            extra.iter().map(|e| outline(&vertices, e.pose)).collect();
        let (lo, hi) = bounds(scene, steps, &extra_outlines, &vertices, force_scale, size);
        let bounds = Bounds {
            lo: [lo.x, lo.y],
            hi: [hi.x, hi.y],
        };
        let title = settings.title.clone().unwrap_or_else(|| {
            let names: Vec<&str> = scene.state.iter().map(|s| s.name.as_str()).collect();
            format!("states {}", names.join(", "))
        });

        let states = state_colours(scene);
        let colours = colours(status, &states);

        let r = scene.fingers.radius;
        let mut regrasps = 0;
        // The scene, for the paths of fingers moving along the object.
        let built = steps
            .iter()
            .any(|s| matches!(s.kind, StepKind::FingerSlide | StepKind::FingerRoll))
            .then(|| crate::Scene::from_spec(scene.clone()).ok())
            .flatten();
        let style = StepStyle {
            states: &states,
            vertices: &vertices,
            built: built.as_ref(),
            largest_force,
            force_scale,
            radius: r,
        };
        let figure_steps: Vec<FigureStep> = steps
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let number = (s.kind == StepKind::Regrasp).then(|| {
                    regrasps += 1;
                    regrasps
                });
                figure_step(steps, i, number, &style)
            })
            .collect();

        // Finger paths through every step, broken where a finger is moved.
        let finger_paths = finger_paths(scene, steps);

        let poses = marked_poses(scene, &vertices);

        let outlines = extra_outline_marks(extra, &extra_outlines, &states);

        let environment = environment_shapes(scene, lo, hi);

        let description = drawn_description(&kinds, stride, drawn.len());
        let captions = captions(steps.is_empty(), summary.regrasps, &description);

        let motion_shown = figure_steps
            .iter()
            .any(|s| s.forces_shown == ForcesShown::Motion);
        let (heading, headline) =
            heading(head, status, reason, summary, scene, steps, motion_shown);
        let parameters = parameters(scene);

        let legend = legend(
            &states,
            steps.is_empty(),
            summary.regrasps,
            &colours,
            &bounds,
            largest_force,
            force_scale,
            scene,
        );

        Figure {
            title,
            status,
            heading,
            headline,
            parameters,
            bounds,
            stride,
            drawn,
            opacity,
            force_scale,
            largest_force,
            finger_radius: r,
            colours,
            captions,
            environment,
            poses,
            outlines,
            finger_paths,
            steps: figure_steps,
            legend,
        }
    }

    /// The figure as JSON text, the format of `gm render --figure`.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("figures serialise")
    }

    /// The steps drawn in the overview and filmstrip.
    pub fn drawn_steps(&self) -> impl Iterator<Item = &FigureStep> {
        self.drawn.iter().map(|&i| &self.steps[i])
    }

    /// The start or goal pose.
    pub fn pose(&self, name: &str) -> Option<&MarkedPose> {
        self.poses.iter().find(|p| p.name == name)
    }
}

/// What the legend heads: a plan's outcome, or a scene's notes.
enum Head<'a> {
    Plan {
        status: PlanStatus,
        reason: Option<&'a str>,
        summary: &'a Summary,
    },
    Scene {
        notes: Vec<String>,
    },
}

/// An extra object outline to draw (see [`Outline`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Extra {
    /// Its label; empty for none.
    pub name: String,
    /// Its contact state (for the colour).
    pub state: String,
    /// The pose `[x, y, theta]`.
    pub pose: [Real; 3],
    /// Drawn bolder.
    pub emphasis: bool,
}

/// The shortest force key arrow in the SVG, pixels.
const KEY_PIXELS: Real = 20.0;

/// An sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Rgb(u8, u8, u8);

impl Rgb {
    /// The colour mixed with white, `share` of it kept (0..=1).
    pub(super) fn tint(self, share: Real) -> Rgb {
        let mix = |c: u8| (255.0 - (255.0 - c as Real) * share).round() as u8;
        Rgb(mix(self.0), mix(self.1), mix(self.2))
    }
}

impl fmt::Display for Rgb {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

fn paint(fill: Rgb, stroke: Rgb) -> Paint {
    Paint {
        fill: fill.to_string(),
        stroke: stroke.to_string(),
    }
}

/// The figure of finger `f`'s slide or roll from `prev` to `step`, or
/// `None` where its places are not adjacent finger cells of `scene`.
fn finger_move_figure(
    scene: &crate::Scene,
    prev: &Step,
    step: &Step,
    f: usize,
) -> Option<FingerMoveFigure> {
    let world = scene.world();
    let object = world.object();
    let cells = crate::lattice::finger_cells(object, world.fingers()).ok()?;
    let cell = |u: Real| {
        cells
            .iter()
            .position(|c| (c.u - u).abs() <= 1e-9 * object.perimeter())
            .map(|k| k as u16)
    };
    let (a, b) = (
        cell(prev.stability.fingers.get(f)?.u)?,
        cell(step.stability.fingers.get(f)?.u)?,
    );
    let r = world.fingers().radius();
    let path = crate::contact::finger::finger_path(object, &cells, a, b, r, 8)?;
    let pose = crate::math::Pose::from_array(step.stability.pose);
    let centres = path
        .iter()
        .map(|p| {
            let c = pose.transform_point(p.point + p.outward * r);
            [c.x, c.y]
        })
        .collect();
    let roll = step.kind == StepKind::FingerRoll;
    Some(FingerMoveFigure {
        finger: f,
        motion: if roll { "roll" } else { "slide" }.to_string(),
        old: prev.stability.fingers[f].center,
        new: step.stability.fingers[f].center,
        path: centres,
        turn: if roll {
            path.last().map_or(0.0, |p| p.turn)
        } else {
            0.0
        },
        colour: FINGER_MOVE.to_string(),
    })
}

/// One colour per contact state, in scene order (then repeating).
pub(super) const STATE_COLOURS: [Rgb; 6] = [
    Rgb(0x2a, 0x9d, 0x8f),
    Rgb(0x7b, 0x61, 0xc9),
    Rgb(0x6a, 0x99, 0x4e),
    Rgb(0xe0, 0x9f, 0x3e),
    Rgb(0x57, 0x75, 0x90),
    Rgb(0xbc, 0x6c, 0x25),
];
const FINGER_FILL: Rgb = Rgb(0xf3, 0xe3, 0xbd);
const FINGER_STROKE: Rgb = Rgb(0x8d, 0x6a, 0x2f);
pub(super) const REGRASP: Rgb = Rgb(0xd6, 0x33, 0x6c);
pub(super) const FINGER_MOVE: Rgb = Rgb(0x0c, 0x85, 0x99);
pub(super) const FINGER_FORCE: Rgb = Rgb(0xe8, 0x59, 0x0c);
pub(super) const ENVIRONMENT_FORCE: Rgb = Rgb(0x18, 0x64, 0xab);
pub(super) const INK: Rgb = Rgb(0x21, 0x25, 0x29);
pub(super) const MUTED: Rgb = Rgb(0x6c, 0x75, 0x7d);
const GROUND: Rgb = Rgb(0x6f, 0x66, 0x5a);
const SOLID: Rgb = Rgb(0xef, 0xeb, 0xe4);
const HATCH: Rgb = Rgb(0xc4, 0xba, 0xab);
const BACKGROUND: Rgb = Rgb(0xfc, 0xfc, 0xfb);
pub(super) const PANEL_BORDER: Rgb = Rgb(0xde, 0xe2, 0xe6);
pub(super) const FOUND: Rgb = Rgb(0x2b, 0x8a, 0x3e);
const NOT_FOUND: Rgb = Rgb(0xc9, 0x2a, 0x2a);

/// Share of the state colour in an object's fill.
pub(super) const FILL_SHARE: Real = 0.35;

/// The colour of `state` (the first state's for an unknown name).
fn state_colour(states: &[StateColour], state: &str) -> Rgb {
    let i = states.iter().position(|s| s.name == state).unwrap_or(0);
    STATE_COLOURS[i % STATE_COLOURS.len()]
}

/// A number with at most `digits` decimals, without trailing zeros.
pub(super) fn number_text(v: Real, digits: usize) -> String {
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// [`number_text`] of a value, or `[lo, hi]` of an interval.
pub(super) fn uncertain_text(v: crate::scene::Uncertain, digits: usize) -> String {
    match v {
        crate::scene::Uncertain::Value(v) => number_text(v, digits),
        crate::scene::Uncertain::Interval([lo, hi]) => {
            format!("[{}, {}]", number_text(lo, digits), number_text(hi, digits))
        }
    }
}

/// The least round number (1, 2 or 5 times a power of ten) at least `f`.
fn round_up(f: Real) -> Real {
    if f <= 0.0 || !f.is_finite() {
        return 1.0;
    }
    let p = 10f64.powf(f.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&v| v >= f * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

/// The steps to draw, given each step's kind: every `stride`-th, the start,
/// the last, regrasps and transitions.
fn drawn_steps(kinds: &[StepKind], stride: usize) -> Vec<usize> {
    let last = kinds.len().saturating_sub(1);
    (0..kinds.len())
        .filter(|&i| {
            i % stride == 0
                || i == last
                || matches!(kinds[i], StepKind::Regrasp | StepKind::Transition)
        })
        .collect()
}

/// A step's certificate in two short lines: whether it holds over the box
/// and its worst d, then where that lies.
fn robust_text(r: &crate::plan::Robust) -> [String; 2] {
    let d = r
        .d_worst
        .map_or("no equilibrium".to_string(), |d| number_text(d, 4));
    let mut at = Vec::new();
    if let Some(m) = r.at.mu_environment {
        at.push(format!("μ_env {}", number_text(m, 3)));
    }
    if let Some(m) = r.at.mu_fingers {
        at.push(format!("μ_f {}", number_text(m, 3)));
    }
    at.push(format!("W {}", number_text(r.at.weight, 3)));
    at.push(format!(
        "c ({}, {})",
        number_text(r.at.center_of_mass[0], 3),
        number_text(r.at.center_of_mass[1], 3)
    ));
    [
        format!(
            "box: {}, worst d {d}{}",
            if r.holds { "holds" } else { "FAILS" },
            if r.bound == crate::stability::robust::Bound::Exact {
                String::new()
            } else {
                format!(" ({})", r.bound.as_str())
            }
        ),
        format!("at {}", at.join(", ")),
    ]
}

/// "every 3rd step, with ...", for captions.
fn drawn_description(kinds: &[StepKind], stride: usize, drawn: usize) -> String {
    let n = kinds.len();
    if stride == 1 {
        return format!("every step ({n})");
    }
    let every = format!("every {} step", ordinal(stride));
    let has = |kind| kinds.contains(&kind);
    let also = match (has(StepKind::Regrasp), has(StepKind::Transition)) {
        (true, true) => ", regrasps and transitions",
        (true, false) => " and regrasps",
        (false, true) => " and transitions",
        (false, false) => "",
    };
    format!("{every}, with the last{also} ({drawn} of {n})")
}

/// The object's outline (`vertices`, object frame) at `pose`
/// (`[x, y, theta_deg]`), world frame.
pub(super) fn outline(vertices: &[Vector], pose: [Real; 3]) -> Vec<Vector> {
    let pose = Pose::from_array(pose);
    vertices.iter().map(|&v| pose.transform_point(v)).collect()
}

pub(super) fn points(ps: &[Vector]) -> Vec<Point> {
    ps.iter().map(|p| [p.x, p.y]).collect()
}

/// The scene's environment elements within the world rectangle `lo`..`hi`:
/// half-planes clipped to it with their boundary line, polygons as given.
pub(super) fn environment_shapes(scene: &SceneSpec, lo: Vector, hi: Vector) -> Vec<Shape> {
    scene
        .environment
        .iter()
        .flat_map(|e| {
            let half_plane = e.half_plane.as_ref().map(|hp| {
                let n = vector(hp.normal[0], hp.normal[1]).normalize_or_zero();
                let p = vector(hp.point[0], hp.point[1]);
                Shape {
                    kind: ShapeKind::HalfPlane,
                    polygon: points(&clip_half_plane(p, n, lo, hi)),
                    boundary: clip_line(p, vector(-n.y, n.x), lo, hi)
                        .map(|(a, b)| [[a.x, a.y], [b.x, b.y]]),
                }
            });
            let polygon = e.polygon.as_ref().map(|poly| Shape {
                kind: ShapeKind::Polygon,
                polygon: poly.clone(),
                boundary: None,
            });
            half_plane.into_iter().chain(polygon)
        })
        .collect()
}

/// The world bounds around every outline, finger and arrow of `plan` and its
/// start and goal, padded, with an aspect ratio between 1:1.2 and 4:1.
fn bounds(
    scene: &SceneSpec,
    steps: &[Step],
    extra: &[Vec<Vector>],
    vertices: &[Vector],
    force_scale: Real,
    size: Real,
) -> (Vector, Vector) {
    let r = scene.fingers.radius;
    let mut pts: Vec<Vector> = Vec::new();
    for pose in [scene.start.pose, scene.goal.pose] {
        pts.extend(outline(vertices, pose));
    }
    for o in extra {
        pts.extend(o);
    }
    for step in steps {
        pts.extend(outline(vertices, step.stability.pose));
        for f in &step.stability.fingers {
            let c = vector(f.center[0], f.center[1]);
            pts.extend([c - vector(r, r), c + vector(r, r)]);
        }
        for c in &step.stability.contacts {
            if let Some(f) = c.force {
                pts.push(vector(c.point[0], c.point[1]) + vector(f[0], f[1]) * force_scale);
            }
        }
    }
    pts.retain(|p| p.x.is_finite() && p.y.is_finite());
    let (mut lo, mut hi) = (vector(0.0, 0.0), vector(1.0, 1.0));
    if let Some(&first) = pts.first() {
        (lo, hi) = pts
            .iter()
            .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    }
    // Without steps there are no fingers to frame: leave room for them.
    let room = if steps.is_empty() { 2.0 * r } else { 0.0 };
    let pad = 0.06 * (hi - lo).max_element().max(size) + room;
    lo -= vector(pad, pad);
    hi += vector(pad, pad);
    let (w, h) = (hi.x - lo.x, hi.y - lo.y);
    if w > 4.0 * h {
        let grow = (w / 4.0 - h) / 2.0;
        (lo.y, hi.y) = (lo.y - grow, hi.y + grow);
    } else if h > 1.2 * w {
        let grow = (h / 1.2 - w) / 2.0;
        (lo.x, hi.x) = (lo.x - grow, hi.x + grow);
    }
    (lo, hi)
}

/// The solid side of the half-plane through `p` with outward unit normal `n`
/// (the points `x` with `n · (x - p) <= 0`) within the rectangle `lo`..`hi`,
/// counter-clockwise; empty when they meet in less than an area.
fn clip_half_plane(p: Vector, n: Vector, lo: Vector, hi: Vector) -> Vec<Vector> {
    if n == Vector::ZERO {
        return Vec::new();
    }
    let corners = [lo, vector(hi.x, lo.y), hi, vector(lo.x, hi.y)];
    let side = |x: Vector| n.dot(x - p);
    let mut out = Vec::new();
    for (k, &a) in corners.iter().enumerate() {
        let b = corners[(k + 1) % corners.len()];
        let (da, db) = (side(a), side(b));
        if da <= 0.0 {
            out.push(a);
        }
        if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    if out.len() < 3 {
        out.clear();
    }
    out
}

/// The part of the line through `p` along `t` within the rectangle
/// `lo`..`hi`; `None` when it misses (Liang and Barsky's method).
fn clip_line(p: Vector, t: Vector, lo: Vector, hi: Vector) -> Option<(Vector, Vector)> {
    if t == Vector::ZERO {
        return None;
    }
    let (mut t0, mut t1) = (Real::NEG_INFINITY, Real::INFINITY);
    for (p, t, lo, hi) in [(p.x, t.x, lo.x, hi.x), (p.y, t.y, lo.y, hi.y)] {
        if t == 0.0 {
            if p < lo || p > hi {
                return None;
            }
        } else {
            let (a, b) = ((lo - p) / t, (hi - p) / t);
            t0 = t0.max(a.min(b));
            t1 = t1.min(a.max(b));
        }
    }
    (t0 < t1).then(|| (p + t * t0, p + t * t1))
}

/// 1st, 2nd, 3rd, 4th, ..., 11th, ..., 21st.
fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (_, 11..=13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// Splits `text` into lines of at most about `width` characters.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let line = lines.last_mut().expect("one line at least");
        if !line.is_empty() && line.len() + 1 + word.len() > width {
            lines.push(word.to_string());
        } else {
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
    }
    lines
}

/// A step panel's border colour, its label and its caption; `number` is a
/// regrasp's count, `moving` whether forces during motion are drawn.
fn step_label(
    s: &Step,
    number: Option<usize>,
    moving: bool,
    states: &[StateColour],
) -> (Rgb, String, String) {
    match s.kind {
        StepKind::Start => (MUTED, "start".to_string(), "start ·".to_string()),
        StepKind::Displace if moving => (
            PANEL_BORDER,
            "displace, forces during motion".to_string(),
            "displace (moving) ·".to_string(),
        ),
        StepKind::Displace => (
            PANEL_BORDER,
            "displace".to_string(),
            "displace ·".to_string(),
        ),
        StepKind::Regrasp => {
            let what = format!(
                "regrasp {} (finger {})",
                number.unwrap_or(0),
                s.finger_moved.map_or("?".into(), |f| f.to_string())
            );
            (REGRASP, what.clone(), format!("{what} ·"))
        }
        StepKind::Transition => (
            state_colour(states, &s.state),
            "transition".to_string(),
            "transition →".to_string(),
        ),
        StepKind::FingerSlide | StepKind::FingerRoll => {
            let what = format!(
                "{} (finger {})",
                if s.kind == StepKind::FingerSlide {
                    "finger slide"
                } else {
                    "finger roll"
                },
                s.finger_moved.map_or("?".into(), |f| f.to_string())
            );
            (FINGER_MOVE, what.clone(), format!("{what} ·"))
        }
    }
}

/// The finger disks of step `s` (radius `r`), the moved one marked.
fn finger_disks(s: &Step, r: Real) -> Vec<Disk> {
    s.stability
        .fingers
        .iter()
        .enumerate()
        .filter(|(_, f)| f.center.iter().all(|c| c.is_finite()))
        .map(|(f, finger)| {
            let moved = s.kind == StepKind::Regrasp && s.finger_moved == Some(f);
            let slid = matches!(s.kind, StepKind::FingerSlide | StepKind::FingerRoll)
                && s.finger_moved == Some(f);
            let (fill, stroke) = if moved {
                (REGRASP.tint(0.3), REGRASP)
            } else if slid {
                (FINGER_MOVE.tint(0.3), FINGER_MOVE)
            } else {
                (FINGER_FILL, FINGER_STROKE)
            };
            Disk {
                finger: f,
                centre: finger.center,
                radius: r,
                fill: fill.to_string(),
                stroke: stroke.to_string(),
                moved,
            }
        })
        .collect()
}

/// The force arrows of `contacts`, drawn `force_scale` long per unit force.
fn force_arrows(contacts: &[crate::assess::ContactReport], force_scale: Real) -> Vec<Arrow> {
    contacts
        .iter()
        .filter_map(|c| {
            let force = c.force?;
            let from = vector(c.point[0], c.point[1]);
            let to = from + vector(force[0], force[1]) * force_scale;
            let colour = if c.kind == ContactKind::Finger {
                FINGER_FORCE
            } else {
                ENVIRONMENT_FORCE
            };
            Some(Arrow {
                kind: c.kind,
                from: c.point,
                to: [to.x, to.y],
                colour: colour.to_string(),
            })
        })
        .collect()
}

/// Each finger's paths through every step, broken where it is regrasped.
fn finger_paths(scene: &SceneSpec, steps: &[Step]) -> Vec<Vec<Vec<Point>>> {
    (0..scene.fingers.count)
        .map(|f| {
            let mut paths: Vec<Vec<Point>> = Vec::new();
            for (i, s) in steps.iter().enumerate() {
                let Some(c) = s.stability.fingers.get(f) else {
                    continue;
                };
                if !c.center.iter().all(|v| v.is_finite()) {
                    continue;
                }
                let jump = i == 0 || s.kind == StepKind::Regrasp && s.finger_moved == Some(f);
                match paths.last_mut() {
                    Some(path) if !jump => path.push(c.center),
                    _ => paths.push(vec![c.center]),
                }
            }
            paths
        })
        .collect()
}

/// The start and goal outlines of the object (`vertices`), labelled.
fn marked_poses(scene: &SceneSpec, vertices: &[Vector]) -> Vec<MarkedPose> {
    [("start", scene.start.pose), ("goal", scene.goal.pose)]
        .into_iter()
        .map(|(name, pose)| {
            let outline = outline(vertices, pose);
            let top = outline
                .iter()
                .map(|p| p.y)
                .fold(Real::NEG_INFINITY, Real::max);
            let cx = outline.iter().map(|p| p.x).sum::<Real>() / outline.len() as Real;
            MarkedPose {
                name: name.to_string(),
                outline: points(&outline),
                label_at: [cx, top],
            }
        })
        .collect()
}

/// The scene's parameters, one line.
fn parameters(scene: &SceneSpec) -> String {
    format!(
        "μ environment {} · μ fingers {} · f_max {} / {} · d_min {} · {} finger{} of radius {} · weight {}",
        uncertain_text(scene.friction.environment, 3),
        uncertain_text(scene.friction.fingers, 3),
        number_text(scene.limits.environment_normal_force, 3),
        number_text(scene.limits.finger_normal_force, 3),
        number_text(scene.planner.d_min, 4),
        scene.fingers.count,
        if scene.fingers.count == 1 { "" } else { "s" },
        number_text(scene.fingers.radius, 3),
        uncertain_text(scene.object.weight, 3)
    )
}

/// The figure's heading and headline lines: the scene's notes, a found
/// plan's figures and certificate, or why there is no plan.
fn heading(
    head: Head,
    status: Option<PlanStatus>,
    reason: Option<&str>,
    summary: &Summary,
    scene: &SceneSpec,
    steps: &[Step],
    motion_shown: bool,
) -> (String, Vec<String>) {
    let found = status == Some(PlanStatus::Found);
    let status_text = status.map_or("scene", |s| s.as_str());
    if let Head::Scene { notes } = head {
        (format!("scene · {}", notes.join(" · ")), notes)
    } else if found {
        let cost = summary.cost.unwrap_or(Real::NAN);
        let regrasps = summary.regrasps;
        let terms = match scene.planner.regrasp_cost {
            Some(x) if regrasps > 0 => format!(
                "{regrasps} × X_regr {x:e} + Σ c_disp {}",
                number_text(cost - regrasps as Real * x, 3)
            ),
            _ => "Σ c_disp".to_string(),
        };
        let figures = format!(
            "{regrasps} regrasp{} · {} steps · cost {}",
            if regrasps == 1 { "" } else { "s" },
            summary.steps,
            number_text(cost, 3),
        );
        let mut lines = vec![format!("{figures} ({terms})")];
        if let Some(mut cert) = summary.certificate.clone() {
            cert.steps = steps.iter().filter_map(|s| s.robust.clone()).collect();
            lines.extend(wrap(&format!("certificate: {}", cert.summary()), 130));
        }
        if motion_shown {
            lines.push(
                    "forces hold the object still, except on displacements marked (moving): there they are the forces while it moves"
                        .to_string(),
                );
        }
        (format!("{status_text} · {figures}"), lines)
    } else {
        let reason = reason.unwrap_or("no reason given");
        let lines = wrap(reason, 130)
            .into_iter()
            .enumerate()
            .map(|(n, l)| if n == 0 { format!("no plan: {l}") } else { l })
            .collect();
        (format!("{status_text}: {reason}"), lines)
    }
}

/// The legend: the states' colours and, where there are steps, the fingers,
/// the forces and a force scale (`largest_force` drawn `force_scale` long
/// per unit).
#[allow(clippy::too_many_arguments)]
fn legend(
    states: &[StateColour],
    no_steps: bool,
    regrasps: usize,
    colours: &Colours,
    bounds: &Bounds,
    largest_force: Real,
    force_scale: Real,
    scene: &SceneSpec,
) -> Vec<LegendEntry> {
    let mut legend: Vec<LegendEntry> = states
        .iter()
        .map(|s| LegendEntry::State {
            label: s.name.clone(),
            fill: s.fill.clone(),
            stroke: s.stroke.clone(),
        })
        .collect();
    if !no_steps {
        legend.push(LegendEntry::Finger {
            label: "finger".into(),
            fill: colours.finger.fill.clone(),
            stroke: colours.finger.stroke.clone(),
        });
        if regrasps > 0 {
            legend.push(LegendEntry::Finger {
                label: "finger regrasped (old place dashed)".into(),
                fill: colours.regrasp.fill.clone(),
                stroke: colours.regrasp.stroke.clone(),
            });
        }
        for (label, colour) in [
            ("finger force", FINGER_FORCE),
            ("environment force", ENVIRONMENT_FORCE),
        ] {
            legend.push(LegendEntry::Force {
                label: label.into(),
                colour: colour.to_string(),
            });
        }
        // A round force near 40 % of the largest, its arrow at least
        // `KEY_PIXELS` long in the SVG's filmstrip.
        let k = super::layout::filmstrip_scale(
            bounds.hi[0] - bounds.lo[0],
            bounds.hi[1] - bounds.lo[1],
        );
        let force = round_up((0.4 * largest_force).max(KEY_PIXELS / (force_scale * k)));
        legend.push(LegendEntry::Scale {
            label: format!(
                "force {} (weight {})",
                number_text(force, 3),
                uncertain_text(scene.object.weight, 3)
            ),
            colour: INK.to_string(),
            force,
            length: force * force_scale,
        });
    }
    legend
}

/// A state's fill and stroke.
fn state_paint(states: &[StateColour], state: &str) -> Paint {
    let c = state_colour(states, state);
    Paint {
        fill: c.tint(FILL_SHARE).to_string(),
        stroke: c.to_string(),
    }
}

/// What drawing a step needs of the figure.
struct StepStyle<'a> {
    states: &'a [StateColour],
    vertices: &'a [Vector],
    /// The scene, where fingers move along the object.
    built: Option<&'a crate::Scene>,
    largest_force: Real,
    force_scale: Real,
    radius: Real,
}

/// The panel of step `i` of `steps`; `number` counts a regrasp.
fn figure_step(steps: &[Step], i: usize, number: Option<usize>, style: &StepStyle) -> FigureStep {
    let s = &steps[i];
    let a = &s.stability;
    let regrasp = number.and_then(|number| {
        let f = s.finger_moved?;
        let old = steps.get(i.checked_sub(1)?)?.stability.fingers.get(f)?;
        let new = a.fingers.get(f)?;
        Some(RegraspMove {
            number,
            finger: f,
            old: old.center,
            new: new.center,
            colour: REGRASP.to_string(),
        })
    });
    let finger_move = style.built.and_then(|built| {
        let f = s.finger_moved?;
        let prev = steps.get(i.checked_sub(1)?)?;
        finger_move_figure(built, prev, s, f)
    });
    let moving = motion_differs(s, style.largest_force);
    let (border, label, caption) = step_label(s, number, moving, style.states);
    // The margin drawn is the one of the forces drawn.
    let shown_d = match (&s.motion, moving) {
        (Some(m), true) => m.d,
        _ => a.d,
    };
    let d = shown_d.map_or("-".into(), |d| number_text(d, 3));
    let fingers = finger_disks(s, style.radius);
    let (shown, forces_shown) = match (&s.motion, moving) {
        (Some(m), true) => (&m.contacts, ForcesShown::Motion),
        _ => (&a.contacts, ForcesShown::Static),
    };
    let forces = force_arrows(shown, style.force_scale);
    FigureStep {
        index: i,
        kind: s.kind,
        state: s.state.clone(),
        colour: state_paint(style.states, &s.state),
        border: border.to_string(),
        title: format!("step {i} · {label} · {} · d {d}", s.state),
        caption,
        d,
        outline: points(&outline(style.vertices, a.pose)),
        centroid: a.centroid,
        fingers,
        forces,
        forces_shown,
        regrasp,
        finger_move,
        robust: s.robust.as_ref().map(robust_text),
    }
}

/// The largest force drawn (static or during motion), at least the weight.
fn largest_force(scene: &SceneSpec, steps: &[Step]) -> Real {
    steps
        .iter()
        .flat_map(|s| {
            let moving = s.motion.iter().flat_map(|m| &m.contacts);
            s.stability.contacts.iter().chain(moving)
        })
        .filter_map(|c| c.force)
        .map(|f| vector(f[0], f[1]).length())
        .fold(scene.object.weight.bounds().1, Real::max)
}

/// Each state's colour, in the scene's order.
fn state_colours(scene: &SceneSpec) -> Vec<StateColour> {
    scene
        .state
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let c = STATE_COLOURS[i % STATE_COLOURS.len()];
            StateColour {
                name: s.name.clone(),
                stroke: c.to_string(),
                fill: c.tint(FILL_SHARE).to_string(),
            }
        })
        .collect()
}

/// The extra outlines, labelled and coloured by their states.
fn extra_outline_marks(
    extra: &[Extra],
    outlines: &[Vec<Vector>],
    states: &[StateColour],
) -> Vec<Outline> {
    extra
        .iter()
        .zip(outlines)
        .map(|(e, o)| {
            let top = o.iter().map(|p| p.y).fold(Real::NEG_INFINITY, Real::max);
            let cx = o.iter().map(|p| p.x).sum::<Real>() / o.len() as Real;
            Outline {
                name: e.name.clone(),
                state: e.state.clone(),
                outline: points(o),
                label_at: [cx, top],
                stroke: state_colour(states, &e.state).to_string(),
                emphasis: e.emphasis,
            }
        })
        .collect()
}

/// The overview's and the steps' captions.
fn captions(no_steps: bool, regrasps: usize, description: &str) -> Captions {
    let overview = match (no_steps, regrasps) {
        (true, _) => "Start and goal poses (dashed)",
        (false, 0) => {
            "Overview: the object at each drawn step, fading in from start to goal, and the fingers' paths"
        }
        _ => {
            "Overview: the object at each drawn step, fading in from start to goal, the fingers' paths and the regrasps, numbered"
        }
    };
    Captions {
        overview: overview.to_string(),
        steps: (!no_steps).then(|| format!("Steps: {description}")),
    }
}

/// The figure's colours: fixed ones, the status colour, the states'.
fn colours(status: Option<PlanStatus>, states: &[StateColour]) -> Colours {
    Colours {
        finger: paint(FINGER_FILL, FINGER_STROKE),
        regrasp: paint(REGRASP.tint(0.3), REGRASP),
        finger_force: FINGER_FORCE.to_string(),
        environment_force: ENVIRONMENT_FORCE.to_string(),
        environment: paint(SOLID, GROUND),
        hatch: HATCH.to_string(),
        background: BACKGROUND.to_string(),
        ink: INK.to_string(),
        muted: MUTED.to_string(),
        status: match status {
            Some(PlanStatus::Found) => FOUND,
            Some(_) => NOT_FOUND,
            None => MUTED,
        }
        .to_string(),
        states: states.to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_drop_trailing_zeros() {
        assert_eq!(number_text(1.5, 3), "1.5");
        assert_eq!(number_text(2.0, 3), "2");
        assert_eq!(number_text(-0.0001, 3), "0");
        assert_eq!(number_text(0.05, 4), "0.05");
    }

    #[test]
    fn round_numbers_are_one_two_or_five() {
        assert_eq!(round_up(4.3), 5.0);
        assert_eq!(round_up(5.0), 5.0);
        assert_eq!(round_up(0.7), 1.0);
        assert_eq!(round_up(13.0), 20.0);
        assert_eq!(round_up(0.3), 0.5);
        assert_eq!(round_up(0.0), 1.0);
    }

    #[test]
    fn drawn_steps_keep_regrasps_transitions_and_the_last() {
        use StepKind::*;
        let kinds = [
            Start, Displace, Displace, Transition, Displace, Regrasp, Displace, Displace,
        ];
        assert_eq!(drawn_steps(&kinds, 3), vec![0, 3, 5, 6, 7]);
        assert_eq!(drawn_steps(&kinds, 1), (0..8).collect::<Vec<_>>());
        assert!(drawn_steps(&[], 2).is_empty());
        assert_eq!(
            drawn_description(&kinds, 3, 5),
            "every 3rd step, with the last, regrasps and transitions (5 of 8)"
        );
        assert_eq!(drawn_description(&kinds, 1, 8), "every step (8)");
    }

    #[test]
    fn ordinals() {
        let names: Vec<String> = [1, 2, 3, 4, 11, 12, 13, 21, 22, 101, 111]
            .map(ordinal)
            .into();
        assert_eq!(
            names,
            [
                "1st", "2nd", "3rd", "4th", "11th", "12th", "13th", "21st", "22nd", "101st",
                "111th"
            ]
        );
    }

    #[test]
    fn tints_mix_with_white() {
        assert_eq!(Rgb(0, 100, 255).tint(1.0), Rgb(0, 100, 255));
        assert_eq!(Rgb(0, 100, 255).tint(0.0), Rgb(255, 255, 255));
        assert_eq!(Rgb(0x2a, 0x9d, 0x8f).to_string(), "#2a9d8f");
    }

    #[test]
    fn half_planes_clip_to_the_bounds() {
        let (lo, hi) = (vector(-1.0, -1.0), vector(3.0, 2.0));
        // The floor y <= 0: the rectangle's lower part.
        let floor = clip_half_plane(vector(5.0, 0.0), vector(0.0, 1.0), lo, hi);
        assert_eq!(
            floor,
            [
                vector(-1.0, -1.0),
                vector(3.0, -1.0),
                vector(3.0, 0.0),
                vector(-1.0, 0.0)
            ]
        );
        let line = clip_line(vector(5.0, 0.0), vector(-1.0, 0.0), lo, hi);
        assert_eq!(line, Some((vector(3.0, 0.0), vector(-1.0, 0.0))));
        // A wall x >= 2 (normal -x) keeps the right strip.
        let wall = clip_half_plane(vector(2.0, 0.0), vector(-1.0, 0.0), lo, hi);
        assert_eq!(wall.len(), 4);
        assert!(wall.iter().all(|p| p.x >= 2.0));
        // Outside the bounds: nothing.
        let far = vector(0.0, -5.0);
        assert!(clip_half_plane(far, vector(0.0, 1.0), lo, hi).is_empty());
        assert_eq!(clip_line(far, vector(1.0, 0.0), lo, hi), None);
        // A diagonal cut: a triangle.
        let n = vector(1.0, 1.0).normalize();
        assert!(clip_half_plane(lo, n, lo, hi).is_empty());
        let cut = clip_half_plane(vector(0.0, 0.0), n, lo, hi);
        assert_eq!(cut.len(), 3);
    }
}
