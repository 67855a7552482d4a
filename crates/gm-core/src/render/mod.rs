//! Pictures of a plan, as in the paper's figures 8 and 10: a standalone SVG
//! filmstrip, a self-contained HTML page that animates the plan, and the
//! figure data behind both.
//!
//! Entry points: [`figure`], [`svg`] and [`html`], with [`RenderSettings`]
//! choosing the steps drawn and the title; [`scene_svg`] draws a scene
//! without a plan and [`states_svg`] its contact-state graph. Everything is drawn from the
//! [`Plan`] alone (its steps and the scene it carries), so a plan file renders
//! without its scene file.
//!
//! [`Figure`] decides once what a picture shows: bounds, the steps drawn, the
//! force scale, colours, captions and world geometry. The SVG writer
//! (`svg.rs`) and the HTML page (`html.rs`, with `page.html`, `page.css` and
//! `page.js`) only lay it out in pixels, and so does Python's matplotlib plot,
//! which reads the same data (`gm render --figure`, `Plan.figure()`).

mod figure;
mod html;
mod layout;
mod states;
mod svg;

pub use figure::{
    Arrow, Bounds, Captions, Colours, Disk, Extra, Figure, FigureStep, ForcesShown, LegendEntry,
    MarkedPose, Outline, Paint, Point, RegraspMove, Shape, ShapeKind, StateColour,
};

use crate::plan::{ContactStates, Plan};
use crate::scene::{Scene, SceneSpec};

/// Which steps a picture draws, and its title.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderSettings {
    /// Draw every `stride`-th step, and always the start, the last step, every
    /// regrasp and every transition. `None` (the default) picks the stride that
    /// draws about [`STEPS_DRAWN`] steps; 0 is taken as 1. The HTML page
    /// animates every step whatever the stride.
    pub stride: Option<usize>,
    /// The title shown in the legend, e.g. the scene file's name; `None`
    /// names the scene by its contact states.
    pub title: Option<String>,
}

/// About how many steps the default stride draws.
pub const STEPS_DRAWN: usize = 10;

/// The figure data of `plan`: what [`svg`] and [`html`] draw.
pub fn figure(plan: &Plan, settings: &RenderSettings) -> Figure {
    Figure::new(plan, settings)
}

/// The plan as a standalone SVG document: legend, an overview of every drawn
/// outline with the fingers' paths, and a filmstrip of the drawn steps with
/// finger disks and force arrows. A plan without steps shows the environment
/// and the start and goal poses, with the reason in the legend.
pub fn svg(plan: &Plan, settings: &RenderSettings) -> String {
    svg::document(&figure(plan, settings))
}

/// The plan as one self-contained HTML page: the scene, the object, fingers
/// and forces at the current step, play/pause, a step slider and a panel with
/// the step's kind, state, d and contact forces. The plan is inlined as JSON;
/// the page honours `#step=N` (and `?step=N`) and `#play` in its URL.
pub fn html(plan: &Plan, settings: &RenderSettings) -> String {
    html::page(plan, &figure(plan, settings))
}

/// A scene without a plan as a standalone SVG document: the environment, the
/// start and goal poses (dashed), the outlines in `extra` and `notes` in the
/// legend (what `gm check --svg` draws).
pub fn scene_svg(
    scene: &SceneSpec,
    extra: &[Extra],
    notes: Vec<String>,
    settings: &RenderSettings,
) -> String {
    svg::document(&Figure::scene(scene, extra, notes, settings))
}

/// The contact-state graph of `scene` (whose states were generated), as
/// `report` gives it ([`ContactStates::of`], or a plan's `contact_states`),
/// as a standalone SVG document: one node per state in bands by degrees of
/// freedom, each a picture of the object at a typical configuration of the
/// state with its name; edges labelled with their rough cost; the start's
/// and goal's states marked, the elaborated states filled and the k
/// shortest paths drawn heavier, the first boldest (what `gm states --svg`
/// draws). `settings.title` names the scene.
pub fn states_svg(scene: &Scene, report: &ContactStates, settings: &RenderSettings) -> String {
    states::document(scene, report, settings)
}
