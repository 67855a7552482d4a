//! Pictures of a plan, as in the paper's figures 8 and 10: a standalone SVG
//! filmstrip and a self-contained HTML page that animates the plan.
//!
//! Entry points: [`svg`] and [`html`], with [`RenderSettings`] choosing the
//! steps drawn and the title. Both draw from the [`Plan`] alone (its steps and
//! the scene it carries), so a plan file renders without its scene file.
//!
//! The SVG is written by hand with `format!`: polygons, circles, paths and text
//! need no dependency. Text from the plan is escaped; the page loads nothing
//! from the network.
//!
//! World frame: x right, y up. SVG's y axis points down, so every world point
//! goes through a `View`, which flips it. A force is drawn as an arrow from
//! its contact point along the force on the object, at one scale per picture
//! (the legend shows it).

use std::fmt::{self, Write as _};

use serde::Serialize;

use crate::math::{Pose, Real, Vector, vector};
use crate::plan::{Plan, PlanStatus, Step, StepKind};
use crate::scene::SceneSpec;

/// `write!` into a `String`, which cannot fail.
macro_rules! put {
    ($out:expr, $($arg:tt)*) => {{
        let _ = write!($out, $($arg)*);
    }};
}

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

/// The plan as a standalone SVG document: legend, an overview of every drawn
/// outline with the fingers' paths, and a filmstrip of the drawn steps with
/// finger disks and force arrows. A plan without steps shows the environment
/// and the start and goal poses, with the reason in the legend.
pub fn svg(plan: &Plan, settings: &RenderSettings) -> String {
    let pic = Picture::new(plan, settings);
    let width = 1080.0;
    let margin = 20.0;
    let inner = width - 2.0 * margin;
    let mut body = String::new();
    let mut y = margin;
    let panel = pic.view(pic.panel_width(inner));
    y += pic.legend(&mut body, margin, y, inner, panel.k);
    body.push('\n');
    y += 14.0;

    let overview = pic.overview_view(inner, 360.0);
    let x = margin + (inner - overview.w) / 2.0;
    put!(
        body,
        r##"<text x="{margin}" y="{:.1}" class="caption">{}</text>"##,
        y + 10.0,
        match (pic.steps().is_empty(), plan.summary.regrasps) {
            (true, _) => "Start and goal poses (dashed)",
            (false, 0) =>
                "Overview: the object at each drawn step, fading in from start to goal, and the fingers' paths",
            _ =>
                "Overview: the object at each drawn step, fading in from start to goal, the fingers' paths and the regrasps, numbered",
        }
    );
    y += 18.0;
    put!(body, r#"<g transform="translate({x:.1},{y:.1})">"#);
    pic.overview(&mut body, &overview);
    body.push_str("</g>\n");
    y += overview.h + 18.0;

    if !pic.steps().is_empty() {
        put!(
            body,
            r#"<text x="{margin}" y="{:.1}" class="caption">Steps: {}</text>"#,
            y + 10.0,
            escape(&pic.drawn_description())
        );
        y += 18.0;
        let columns = ((inner + GAP) / (panel.w + GAP)).floor().max(1.0) as usize;
        let row_h = CAPTION + panel.h + GAP;
        for (n, &i) in pic.drawn.iter().enumerate() {
            let (col, row) = (n % columns, n / columns);
            let px = margin + col as Real * (panel.w + GAP);
            let py = y + row as Real * row_h;
            put!(body, r#"<g transform="translate({px:.1},{py:.1})">"#);
            pic.panel(&mut body, &panel, i);
            body.push_str("</g>\n");
        }
        y += pic.drawn.len().div_ceil(columns) as Real * row_h - GAP;
    }
    let height = y + margin;

    let mut out = String::new();
    put!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height:.0}" viewBox="0 0 {width} {height:.0}" font-family="{FONT}">"#
    );
    out.push('\n');
    put!(out, "<title>{}</title>\n", escape(&pic.title));
    out.push_str(&defs(&[
        ("clip-overview", &overview),
        ("clip-panel", &panel),
    ]));
    put!(
        out,
        r##"<rect width="100%" height="100%" fill="#ffffff"/>"##
    );
    out.push('\n');
    out.push_str(&body);
    out.push_str("\n</svg>\n");
    out
}

/// The plan as one self-contained HTML page: the scene, the object, fingers
/// and forces at the current step, play/pause, a step slider and a panel with
/// the step's kind, state, d and contact forces. The plan is inlined as JSON;
/// the page honours `#step=N` (and `?step=N`) and `#play` in its URL.
pub fn html(plan: &Plan, settings: &RenderSettings) -> String {
    let pic = Picture::new(plan, settings);
    let view = pic.overview_view(860.0, 520.0);
    let frames: Vec<String> = (0..pic.steps().len())
        .map(|i| {
            let mut s = String::new();
            pic.step_layer(&mut s, &view, i);
            s
        })
        .collect();
    let mut trail = String::new();
    for &i in &pic.drawn {
        let step = &pic.steps()[i];
        put!(
            trail,
            r#"<polygon class="trail" data-step="{i}" points="{}" fill="none" stroke="{}" stroke-width="1.2" opacity="0.4"/>"#,
            view.points(&pic.outline(step.stability.pose)),
            pic.state_colour(&step.state)
        );
    }
    let mut background = String::new();
    pic.environment(&mut background, &view, "clip-main");
    pic.start_and_goal(&mut background, &view);

    let mut legend = String::new();
    let legend_h = pic.legend(&mut legend, 0.0, 0.0, 860.0, view.k);
    let data = PageData {
        plan,
        frames: &frames,
    };
    let json = serde_json::to_string(&data)
        .expect("plans serialise")
        // JSON has `<` only inside strings, where \u003c is the same text; the
        // script element then cannot be closed by the data.
        .replace('<', "\\u003c");
    let legend_h = format!("{}", legend_h.ceil());
    let (w, h) = (format!("{}", view.w.round()), format!("{}", view.h.round()));
    fill(
        include_str!("render/page.html"),
        &[
            ("TITLE", &escape(&pic.title)),
            ("STYLE", include_str!("render/page.css")),
            ("FONT", FONT),
            ("LEGEND_H", &legend_h),
            ("DEFS", &defs(&[("clip-main", &view)])),
            ("LEGEND", &legend),
            ("W", &w),
            ("H", &h),
            ("BACKGROUND", &background),
            ("TRAIL", &trail),
            ("DATA", &json),
            ("SCRIPT", include_str!("render/page.js")),
        ],
    )
}

/// `template` with each `@@NAME@@` replaced by its value, in one pass (a value
/// is never searched for markers).
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out = String::with_capacity(template.len());
    let mut rest = template;
    while let Some(start) = rest.find("@@") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        let name = after.find("@@").map(|end| &after[..end]);
        match name.and_then(|n| values.iter().find(|(k, _)| *k == n)) {
            Some((name, value)) => {
                out.push_str(value);
                rest = &after[name.len() + 2..];
            }
            None => {
                out.push_str("@@");
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// What the page's script reads.
#[derive(Serialize)]
struct PageData<'a> {
    plan: &'a Plan,
    /// Each step drawn as an SVG fragment in the page's view.
    frames: &'a [String],
}

/// Escapes text for SVG and HTML content and attribute values.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

const FONT: &str = "system-ui, -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif";
/// Largest width of a filmstrip panel, pixels.
const FILM_PANEL: Real = 340.0;
/// Space between panels, pixels.
const GAP: Real = 12.0;
/// Height of a panel's caption, pixels.
const CAPTION: Real = 20.0;

/// An sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rgb(u8, u8, u8);

impl Rgb {
    /// The colour mixed with white, `share` of it kept (0..=1).
    fn tint(self, share: Real) -> Rgb {
        let mix = |c: u8| (255.0 - (255.0 - c as Real) * share).round() as u8;
        Rgb(mix(self.0), mix(self.1), mix(self.2))
    }
}

impl fmt::Display for Rgb {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// One colour per contact state, in scene order (then repeating).
const STATE_COLOURS: [Rgb; 6] = [
    Rgb(0x2a, 0x9d, 0x8f),
    Rgb(0x7b, 0x61, 0xc9),
    Rgb(0x6a, 0x99, 0x4e),
    Rgb(0xe0, 0x9f, 0x3e),
    Rgb(0x57, 0x75, 0x90),
    Rgb(0xbc, 0x6c, 0x25),
];
const FINGER_FILL: Rgb = Rgb(0xf3, 0xe3, 0xbd);
const FINGER_STROKE: Rgb = Rgb(0x8d, 0x6a, 0x2f);
const REGRASP: Rgb = Rgb(0xd6, 0x33, 0x6c);
const FINGER_FORCE: Rgb = Rgb(0xe8, 0x59, 0x0c);
const ENVIRONMENT_FORCE: Rgb = Rgb(0x18, 0x64, 0xab);
const INK: Rgb = Rgb(0x21, 0x25, 0x29);
const MUTED: Rgb = Rgb(0x6c, 0x75, 0x7d);
const GROUND: Rgb = Rgb(0x6f, 0x66, 0x5a);
const FOUND: Rgb = Rgb(0x2b, 0x8a, 0x3e);
const NOT_FOUND: Rgb = Rgb(0xc9, 0x2a, 0x2a);

/// Share of the state colour in an object's fill.
const FILL_SHARE: Real = 0.35;

/// The shared `<defs>`: the hatch of solid environment, styles and one clip
/// rectangle per named view.
fn defs(clips: &[(&str, &View)]) -> String {
    let mut out = String::new();
    put!(
        out,
        r##"<defs><pattern id="hatch" patternUnits="userSpaceOnUse" width="7" height="7" patternTransform="rotate(45)"><rect width="7" height="7" fill="#efebe4"/><line x1="0" y1="0" x2="0" y2="7" stroke="#c4baab" stroke-width="2.2"/></pattern>"##
    );
    for (id, v) in clips {
        put!(
            out,
            r#"<clipPath id="{id}"><rect width="{:.1}" height="{:.1}"/></clipPath>"#,
            v.w,
            v.h
        );
    }
    put!(
        out,
        "<style>text{{fill:{INK}}} .caption{{font-size:12px;fill:{MUTED}}} .small{{font-size:11px;fill:{MUTED}}} .label{{font-size:12px}} .title{{font-size:18px;font-weight:600}}</style></defs>\n"
    );
    out
}

/// World to pixels: x right, y down, `k` pixels per world unit.
#[derive(Clone, Copy, Debug)]
struct View {
    /// World x at the left edge.
    left: Real,
    /// World y at the top edge.
    top: Real,
    /// Pixels per world unit.
    k: Real,
    /// Width and height, pixels.
    w: Real,
    h: Real,
}

impl View {
    fn at(&self, p: Vector) -> (Real, Real) {
        ((p.x - self.left) * self.k, (self.top - p.y) * self.k)
    }

    fn point(&self, p: Vector) -> String {
        let (x, y) = self.at(p);
        format!("{x:.1},{y:.1}")
    }

    fn points(&self, ps: &[Vector]) -> String {
        ps.iter()
            .map(|&p| self.point(p))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The world point at pixel `(x, y)`.
    fn world(&self, x: Real, y: Real) -> Vector {
        vector(self.left + x / self.k, self.top - y / self.k)
    }
}

/// An arrow from `a` to `b` (pixels), head at `b`.
fn arrow(
    out: &mut String,
    a: (Real, Real),
    b: (Real, Real),
    colour: Rgb,
    width: Real,
    class: &str,
) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = dx.hypot(dy);
    if len < 1.0 {
        return;
    }
    let (ux, uy) = (dx / len, dy / len);
    let head = (3.0 * width + 4.0).min(0.6 * len);
    let base = (b.0 - ux * head, b.1 - uy * head);
    let half = 0.45 * head;
    put!(
        out,
        r#"<g class="{class}"><line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{colour}" stroke-width="{width}" stroke-linecap="round"/><polygon points="{:.1},{:.1} {:.1},{:.1} {:.1},{:.1}" fill="{colour}"/></g>"#,
        a.0,
        a.1,
        base.0,
        base.1,
        b.0,
        b.1,
        base.0 - uy * half,
        base.1 + ux * half,
        base.0 + uy * half,
        base.1 - ux * half
    );
}

/// A number with at most `digits` decimals, without trailing zeros.
fn number(v: Real, digits: usize) -> String {
    let s = format!("{v:.digits$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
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

/// The object's outline (`vertices`, object frame) at `pose`
/// (`[x, y, theta_deg]`), world frame.
fn outline(vertices: &[Vector], pose: [Real; 3]) -> Vec<Vector> {
    let pose = Pose::from_array(pose);
    vertices.iter().map(|&v| pose.transform_point(v)).collect()
}

/// The world bounds around every outline, finger and arrow of `plan` and its
/// start and goal, padded, with an aspect ratio between 1:1.2 and 4:1.
fn bounds(plan: &Plan, vertices: &[Vector], force_scale: Real, size: Real) -> (Vector, Vector) {
    let scene = &plan.scene;
    let r = scene.fingers.radius;
    let mut pts: Vec<Vector> = Vec::new();
    for pose in [scene.start.pose, scene.goal.pose] {
        pts.extend(outline(vertices, pose));
    }
    for step in &plan.steps {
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
    let room = if plan.steps.is_empty() { 2.0 * r } else { 0.0 };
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

/// A plan with what every drawing of it shares: bounds, force scale, the
/// steps drawn.
struct Picture<'a> {
    plan: &'a Plan,
    title: String,
    /// Object vertices, object frame.
    vertices: Vec<Vector>,
    /// World bounds of everything drawn, padded.
    lo: Vector,
    hi: Vector,
    /// World length of an arrow per unit of force.
    force_scale: Real,
    /// The largest contact force of any step (at least the weight).
    largest_force: Real,
    stride: usize,
    drawn: Vec<usize>,
    /// For each step, its regrasp's number (1, 2, ...) if it is one.
    regrasp_number: Vec<Option<usize>>,
}

impl<'a> Picture<'a> {
    fn new(plan: &'a Plan, settings: &RenderSettings) -> Self {
        let scene = &plan.scene;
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
        let steps = &plan.steps;
        let largest = steps
            .iter()
            .flat_map(|s| &s.stability.contacts)
            .filter_map(|c| c.force)
            .map(|f| vector(f[0], f[1]).length())
            .fold(scene.object.weight, Real::max);
        // The largest force is drawn half as long as the object is wide.
        let force_scale = 0.5 * size / largest;
        let moves = steps.len().saturating_sub(1);
        let stride = settings
            .stride
            .unwrap_or_else(|| moves.div_ceil(STEPS_DRAWN))
            .max(1);
        let kinds: Vec<StepKind> = steps.iter().map(|s| s.kind).collect();
        let drawn = drawn_steps(&kinds, stride);
        let mut count = 0;
        let regrasp_number = steps
            .iter()
            .map(|s| {
                (s.kind == StepKind::Regrasp).then(|| {
                    count += 1;
                    count
                })
            })
            .collect();
        let title = settings.title.clone().unwrap_or_else(|| {
            let names: Vec<&str> = scene.state.iter().map(|s| s.name.as_str()).collect();
            format!("states {}", names.join(", "))
        });
        let (lo, hi) = bounds(plan, &vertices, force_scale, size);
        Picture {
            plan,
            title,
            vertices,
            lo,
            hi,
            force_scale,
            largest_force: largest,
            stride,
            drawn,
            regrasp_number,
        }
    }

    fn scene(&self) -> &SceneSpec {
        &self.plan.scene
    }

    fn steps(&self) -> &[Step] {
        &self.plan.steps
    }

    /// The view of the bounds `width` pixels wide.
    fn view(&self, width: Real) -> View {
        let k = width / (self.hi.x - self.lo.x);
        View {
            left: self.lo.x,
            top: self.hi.y,
            k,
            w: width,
            h: (self.hi.y - self.lo.y) * k,
        }
    }

    /// The view of the bounds that fits `width` × `height` pixels.
    fn overview_view(&self, width: Real, height: Real) -> View {
        let v = self.view(width);
        if v.h > height {
            self.view(width * height / v.h)
        } else {
            v
        }
    }

    /// A filmstrip panel's width: as many columns as keep panels about 160
    /// pixels high, at most [`FILM_PANEL`] wide.
    fn panel_width(&self, inner: Real) -> Real {
        let aspect = (self.hi.x - self.lo.x) / (self.hi.y - self.lo.y);
        let width = |c: Real| (inner - (c - 1.0) * GAP) / c;
        let columns = (1..=6)
            .map(|c| c as Real)
            .filter(|&c| width(c) <= FILM_PANEL)
            .min_by(|&a, &b| {
                let off = |c: Real| (width(c) / aspect - 160.0).abs();
                off(a).total_cmp(&off(b))
            })
            .unwrap_or(6.0);
        width(columns)
    }

    /// The object's outline at `pose` (`[x, y, theta_deg]`), world frame.
    fn outline(&self, pose: [Real; 3]) -> Vec<Vector> {
        outline(&self.vertices, pose)
    }

    fn state_colour(&self, state: &str) -> Rgb {
        let i = self
            .scene()
            .state
            .iter()
            .position(|s| s.name == state)
            .unwrap_or(0);
        STATE_COLOURS[i % STATE_COLOURS.len()]
    }

    /// "every 3rd step, with ...", for captions.
    fn drawn_description(&self) -> String {
        let n = self.steps().len();
        if self.stride == 1 {
            return format!("every step ({n})");
        }
        let every = format!("every {} step", ordinal(self.stride));
        let has = |kind| self.steps().iter().any(|s| s.kind == kind);
        let also = match (has(StepKind::Regrasp), has(StepKind::Transition)) {
            (true, true) => ", regrasps and transitions",
            (true, false) => " and regrasps",
            (false, true) => " and transitions",
            (false, false) => "",
        };
        format!("{every}, with the last{also} ({} of {n})", self.drawn.len())
    }

    /// The environment, clipped to the view by the clip path `clip`: solid
    /// sides hatched, boundaries drawn.
    fn environment(&self, out: &mut String, view: &View, clip: &str) {
        put!(out, r#"<g class="environment" clip-path="url(#{clip})">"#);
        let centre = view.world(view.w / 2.0, view.h / 2.0);
        let reach = (view.w + view.h) / view.k;
        for e in &self.scene().environment {
            if let Some(hp) = &e.half_plane {
                let n = vector(hp.normal[0], hp.normal[1]).normalize_or_zero();
                let t = vector(-n.y, n.x);
                let p = vector(hp.point[0], hp.point[1]);
                // The boundary point nearest the view's centre, and a square on
                // the solid side (opposite the normal) that covers the view.
                let base = centre - n * (centre - p).dot(n);
                let (a, b) = (base - t * reach, base + t * reach);
                let solid = [a, b, b - n * 2.0 * reach, a - n * 2.0 * reach];
                let ((x1, y1), (x2, y2)) = (view.at(a), view.at(b));
                put!(
                    out,
                    r#"<polygon points="{}" fill="url(#hatch)"/><line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="{GROUND}" stroke-width="2"/>"#,
                    view.points(&solid)
                );
            }
            if let Some(poly) = &e.polygon {
                let pts: Vec<Vector> = poly.iter().map(|p| vector(p[0], p[1])).collect();
                put!(
                    out,
                    r#"<polygon points="{}" fill="url(#hatch)" stroke="{GROUND}" stroke-width="2" stroke-linejoin="round"/>"#,
                    view.points(&pts)
                );
            }
        }
        out.push_str("</g>");
    }

    /// The start and goal poses, dashed.
    fn start_and_goal(&self, out: &mut String, view: &View) {
        for (pose, name) in [
            (self.scene().start.pose, "start"),
            (self.scene().goal.pose, "goal"),
        ] {
            let outline = self.outline(pose);
            put!(
                out,
                r#"<polygon class="{name}" points="{}" fill="none" stroke="{MUTED}" stroke-width="1.2" stroke-dasharray="5 4"/>"#,
                view.points(&outline)
            );
            let top = outline
                .iter()
                .map(|p| p.y)
                .fold(Real::NEG_INFINITY, Real::max);
            let cx = outline.iter().map(|p| p.x).sum::<Real>() / outline.len() as Real;
            let (x, y) = view.at(vector(cx, top));
            put!(
                out,
                r#"<text x="{x:.1}" y="{:.1}" class="small" text-anchor="middle">{name}</text>"#,
                y - 5.0
            );
        }
    }

    /// The overview: environment, start and goal, the outline of every drawn
    /// step, the fingers' paths and the regrasp jumps.
    fn overview(&self, out: &mut String, view: &View) {
        put!(
            out,
            r##"<rect width="{:.1}" height="{:.1}" fill="#fcfcfb" stroke="#dee2e6"/>"##,
            view.w,
            view.h
        );
        self.environment(out, view, "clip-overview");
        self.start_and_goal(out, view);
        let steps = self.steps();
        if steps.is_empty() {
            return;
        }
        // Finger paths through every step, broken where a finger is moved.
        for f in 0..self.scene().fingers.count {
            let mut path = String::new();
            for (i, s) in steps.iter().enumerate() {
                let Some(c) = s.stability.fingers.get(f) else {
                    continue;
                };
                let jump = i == 0 || s.kind == StepKind::Regrasp && s.finger_moved == Some(f);
                put!(
                    path,
                    "{}{} ",
                    if jump { "M" } else { "L" },
                    view.point(vector(c.center[0], c.center[1]))
                );
            }
            put!(
                out,
                r#"<path class="finger-path" d="{}" fill="none" stroke="{FINGER_STROKE}" stroke-width="1.2" stroke-dasharray="1 3" stroke-linecap="round"/>"#,
                path.trim_end()
            );
        }
        let last = self.drawn.len().saturating_sub(1).max(1) as Real;
        for (n, &i) in self.drawn.iter().enumerate() {
            let s = &steps[i];
            let opacity = 0.25 + 0.75 * n as Real / last;
            put!(
                out,
                r#"<polygon class="outline" data-step="{i}" points="{}" fill="none" stroke="{}" stroke-width="1.6" stroke-linejoin="round" opacity="{opacity:.2}"/>"#,
                view.points(&self.outline(s.stability.pose)),
                self.state_colour(&s.state)
            );
        }
        // The goal configuration's fingers, and the regrasp jumps numbered.
        let r = self.scene().fingers.radius * view.k;
        if let Some(s) = steps.last() {
            for f in &s.stability.fingers {
                let (x, y) = view.at(vector(f.center[0], f.center[1]));
                put!(
                    out,
                    r#"<circle cx="{x:.1}" cy="{y:.1}" r="{r:.1}" fill="{FINGER_FILL}" fill-opacity="0.5" stroke="{FINGER_STROKE}" stroke-width="1"/>"#
                );
            }
        }
        for i in 0..steps.len() {
            if let Some((from, to, no)) = self.regrasp_move(i) {
                self.regrasp_mark(out, view.at(from), view.at(to), r, no);
            }
        }
    }

    /// Where step `i`'s regrasp moves its finger from and to (disk centres),
    /// and the regrasp's number; `None` unless step `i` is a regrasp.
    fn regrasp_move(&self, i: usize) -> Option<(Vector, Vector, usize)> {
        let steps = self.steps();
        let no = self.regrasp_number[i]?;
        let f = steps[i].finger_moved?;
        let from = steps.get(i.checked_sub(1)?)?.stability.fingers.get(f)?;
        let to = steps[i].stability.fingers.get(f)?;
        Some((
            vector(from.center[0], from.center[1]),
            vector(to.center[0], to.center[1]),
            no,
        ))
    }

    /// A regrasp: the finger's old place dashed, an arrow to the new, and its
    /// number.
    fn regrasp_mark(&self, out: &mut String, a: (Real, Real), b: (Real, Real), r: Real, no: usize) {
        put!(
            out,
            r#"<g class="regrasp"><circle cx="{:.1}" cy="{:.1}" r="{r:.1}" fill="none" stroke="{REGRASP}" stroke-width="1.3" stroke-dasharray="4 3"/>"#,
            a.0,
            a.1
        );
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = dx.hypot(dy);
        if len > 2.0 * r {
            let (ux, uy) = (dx / len, dy / len);
            arrow(
                out,
                (a.0 + ux * r, a.1 + uy * r),
                (b.0 - ux * r, b.1 - uy * r),
                REGRASP,
                1.5,
                "regrasp-move",
            );
        }
        let (mx, my) = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0 - 10.0);
        put!(
            out,
            r##"<circle cx="{mx:.1}" cy="{my:.1}" r="8" fill="{REGRASP}"/><text x="{mx:.1}" y="{:.1}" font-size="11" font-weight="700" text-anchor="middle" style="fill:#ffffff">{no}</text></g>"##,
            my + 4.0
        );
    }

    /// Step `i` in `view`: the object filled in its state's colour, the
    /// centroid, the fingers (a regrasped one highlighted, with its old place)
    /// and the contact forces.
    fn step_layer(&self, out: &mut String, view: &View, i: usize) {
        let s = &self.steps()[i];
        let a = &s.stability;
        let colour = self.state_colour(&s.state);
        let r = self.scene().fingers.radius * view.k;
        if let Some((from, to, no)) = self.regrasp_move(i) {
            self.regrasp_mark(out, view.at(from), view.at(to), r, no);
        }
        put!(
            out,
            r#"<polygon class="object" fill="{}" points="{}" stroke="{colour}" stroke-width="2" stroke-linejoin="round"/>"#,
            colour.tint(FILL_SHARE),
            view.points(&self.outline(a.pose))
        );
        let (cx, cy) = view.at(vector(a.centroid[0], a.centroid[1]));
        put!(
            out,
            r#"<g class="centroid" stroke="{INK}" stroke-width="1"><circle cx="{cx:.1}" cy="{cy:.1}" r="3" fill="none"/><line x1="{:.1}" y1="{cy:.1}" x2="{:.1}" y2="{cy:.1}"/><line x1="{cx:.1}" y1="{:.1}" x2="{cx:.1}" y2="{:.1}"/></g>"#,
            cx - 5.0,
            cx + 5.0,
            cy - 5.0,
            cy + 5.0
        );
        for (f, finger) in a.fingers.iter().enumerate() {
            let (x, y) = view.at(vector(finger.center[0], finger.center[1]));
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            let moved = s.kind == StepKind::Regrasp && s.finger_moved == Some(f);
            let (fill, stroke) = if moved {
                (REGRASP.tint(0.3), REGRASP)
            } else {
                (FINGER_FILL, FINGER_STROKE)
            };
            put!(
                out,
                r#"<circle class="finger" cx="{x:.1}" cy="{y:.1}" r="{r:.1}" fill="{fill}" stroke="{stroke}" stroke-width="1.5"/>"#
            );
            if r >= 8.0 {
                put!(
                    out,
                    r#"<text x="{x:.1}" y="{:.1}" font-size="{:.0}" text-anchor="middle" style="fill:{stroke}">{f}</text>"#,
                    y + 0.35 * r.min(14.0),
                    r.min(14.0)
                );
            }
        }
        let width = (view.k * 0.06).clamp(1.5, 3.0);
        for c in &a.contacts {
            let Some(force) = c.force else { continue };
            let p = vector(c.point[0], c.point[1]);
            let tip = p + vector(force[0], force[1]) * self.force_scale;
            let colour = if c.kind == crate::assess::ContactKind::Finger {
                FINGER_FORCE
            } else {
                ENVIRONMENT_FORCE
            };
            let (x, y) = view.at(p);
            put!(
                out,
                r#"<circle cx="{x:.1}" cy="{y:.1}" r="2.2" fill="{colour}"/>"#
            );
            arrow(out, (x, y), view.at(tip), colour, width, "force");
        }
    }

    /// A filmstrip panel for step `i`: caption, environment, goal and the step.
    fn panel(&self, out: &mut String, view: &View, i: usize) {
        let s = &self.steps()[i];
        let (border, what) = match s.kind {
            StepKind::Start => (MUTED, "start ·".to_string()),
            StepKind::Displace => (Rgb(0xde, 0xe2, 0xe6), "displace ·".to_string()),
            StepKind::Regrasp => (
                REGRASP,
                format!(
                    "regrasp {} (finger {}) ·",
                    self.regrasp_number[i].unwrap_or(0),
                    s.finger_moved.map_or("?".into(), |f| f.to_string())
                ),
            ),
            StepKind::Transition => (self.state_colour(&s.state), "transition →".to_string()),
        };
        let d = s.stability.d.map_or("-".into(), |d| number(d, 3));
        put!(
            out,
            r#"<text x="2" y="14" class="label"><tspan font-weight="600">{i}</tspan> · {} <tspan style="fill:{}">{}</tspan></text><text x="{:.1}" y="14" class="label" text-anchor="end">d {d}</text>"#,
            escape(&what),
            self.state_colour(&s.state),
            escape(&s.state),
            view.w - 2.0
        );
        put!(out, r#"<g transform="translate(0,{CAPTION})">"#);
        let stroke_w = if s.kind == StepKind::Displace {
            1.0
        } else {
            2.0
        };
        put!(
            out,
            r##"<rect width="{:.1}" height="{:.1}" fill="#fcfcfb" stroke="{border}" stroke-width="{stroke_w}"/>"##,
            view.w,
            view.h
        );
        self.environment(out, view, "clip-panel");
        let goal = self.outline(self.scene().goal.pose);
        put!(
            out,
            r#"<polygon points="{}" fill="none" stroke="{MUTED}" stroke-width="1" stroke-dasharray="4 3" opacity="0.7"/>"#,
            view.points(&goal)
        );
        self.step_layer(out, view, i);
        out.push_str("</g>");
    }

    /// The legend at `(x, y)`, `width` wide: title, status, figures, settings
    /// and keys, with the force scale at `k` pixels per world unit. Returns its
    /// height.
    fn legend(&self, out: &mut String, x: Real, y: Real, width: Real, k: Real) -> Real {
        let plan = self.plan;
        let scene = self.scene();
        let found = plan.status == PlanStatus::Found;
        put!(
            out,
            r#"<text x="{x}" y="{:.1}" class="title">{}</text>"#,
            y + 18.0,
            escape(&self.title)
        );
        let status = plan.status.as_str();
        let badge_w = 16.0 + 8.0 * status.len() as Real;
        put!(
            out,
            r##"<g class="status"><rect x="{:.1}" y="{y:.1}" width="{badge_w:.1}" height="22" rx="11" fill="{}"/><text x="{:.1}" y="{:.1}" font-size="13" font-weight="600" text-anchor="middle" style="fill:#ffffff">{status}</text></g>"##,
            x + width - badge_w,
            if found { FOUND } else { NOT_FOUND },
            x + width - badge_w / 2.0,
            y + 15.5
        );
        let mut line_y = y + 40.0;
        let mut line = |out: &mut String, text: &str, class: &str| {
            put!(
                out,
                r#"<text x="{x}" y="{line_y:.1}" class="{class}">{text}</text>"#
            );
            line_y += 17.0;
        };
        if found {
            let cost = plan.summary.cost.unwrap_or(Real::NAN);
            let regrasps = plan.summary.regrasps;
            let displacement = cost - regrasps as Real * scene.planner.regrasp_cost;
            let terms = if regrasps == 0 {
                "Σ c_disp".to_string()
            } else {
                format!(
                    "{regrasps} × X_regr {:e} + Σ c_disp {}",
                    scene.planner.regrasp_cost,
                    number(displacement, 3)
                )
            };
            line(
                out,
                &format!(
                    "{regrasps} regrasp{} · {} steps · cost {} ({terms})",
                    if regrasps == 1 { "" } else { "s" },
                    plan.summary.steps,
                    number(cost, 3),
                ),
                "label",
            );
        } else {
            let reason = plan.reason.as_deref().unwrap_or("no reason given");
            for (n, l) in wrap(reason, 130).iter().enumerate() {
                let text = if n == 0 {
                    format!("no plan: {l}")
                } else {
                    l.clone()
                };
                line(out, &escape(&text), "label");
            }
        }
        line(
            out,
            &format!(
                "μ environment {} · μ fingers {} · f_max {} / {} · d_min {} · {} finger{} of radius {} · weight {}",
                number(scene.friction.environment, 3),
                number(scene.friction.fingers, 3),
                number(scene.limits.environment_normal_force, 3),
                number(scene.limits.finger_normal_force, 3),
                number(scene.planner.d_min, 4),
                scene.fingers.count,
                if scene.fingers.count == 1 { "" } else { "s" },
                number(scene.fingers.radius, 3),
                number(scene.object.weight, 3)
            ),
            "small",
        );

        // Keys, flowing onto new rows as needed.
        let mut kx = x;
        let mut ky = line_y + 2.0;
        let mut key = |out: &mut String, w: Real, draw: &dyn Fn(&mut String, Real, Real)| {
            if kx + w > x + width {
                kx = x;
                ky += 22.0;
            }
            draw(out, kx, ky);
            kx += w + 18.0;
        };
        let text_w = |s: &str| 6.4 * s.chars().count() as Real;
        for st in &scene.state {
            let c = self.state_colour(&st.name);
            let name = st.name.clone();
            key(out, 22.0 + text_w(&name), &|out, kx, ky| {
                put!(
                    out,
                    r#"<rect x="{kx:.1}" y="{:.1}" width="16" height="11" fill="{}" stroke="{c}" stroke-width="1.5"/><text x="{:.1}" y="{ky:.1}" class="small">{}</text>"#,
                    ky - 10.0,
                    c.tint(FILL_SHARE),
                    kx + 22.0,
                    escape(&name)
                );
            });
        }
        let finger_key = |fill: Rgb, stroke: Rgb, label: &'static str| {
            move |out: &mut String, kx: Real, ky: Real| {
                put!(
                    out,
                    r#"<circle cx="{:.1}" cy="{:.1}" r="6" fill="{fill}" stroke="{stroke}" stroke-width="1.5"/><text x="{:.1}" y="{ky:.1}" class="small">{label}</text>"#,
                    kx + 6.0,
                    ky - 4.0,
                    kx + 17.0
                );
            }
        };
        if self.steps().is_empty() {
            return ky + 6.0 - y;
        }
        key(
            out,
            17.0 + text_w("finger"),
            &finger_key(FINGER_FILL, FINGER_STROKE, "finger"),
        );
        if plan.summary.regrasps > 0 {
            let regrasp_label = "finger regrasped (old place dashed)";
            key(
                out,
                17.0 + text_w(regrasp_label),
                &finger_key(REGRASP.tint(0.3), REGRASP, regrasp_label),
            );
        }
        // A round force near 40 % of the largest, drawn at least 20 pixels long.
        let reference = round_up((0.4 * self.largest_force).max(20.0 / (self.force_scale * k)));
        let reference_px = reference * self.force_scale * k;
        for (colour, label) in [
            (FINGER_FORCE, "finger force".to_string()),
            (ENVIRONMENT_FORCE, "environment force".to_string()),
        ] {
            key(out, 30.0 + text_w(&label), &|out, kx, ky| {
                arrow(
                    out,
                    (kx, ky - 4.0),
                    (kx + 24.0, ky - 4.0),
                    colour,
                    2.0,
                    "key",
                );
                put!(
                    out,
                    r#"<text x="{:.1}" y="{ky:.1}" class="small">{label}</text>"#,
                    kx + 30.0
                );
            });
        }
        let scale_label = format!(
            "force {} (weight {})",
            number(reference, 3),
            number(scene.object.weight, 3)
        );
        key(
            out,
            reference_px + 6.0 + text_w(&scale_label),
            &|out, kx, ky| {
                arrow(
                    out,
                    (kx, ky - 4.0),
                    (kx + reference_px, ky - 4.0),
                    INK,
                    2.0,
                    "key",
                );
                put!(
                    out,
                    r#"<text x="{:.1}" y="{ky:.1}" class="small">{}</text>"#,
                    kx + reference_px + 6.0,
                    escape(&scale_label)
                );
            },
        );
        ky + 6.0 - y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escape_covers_markup_and_quotes() {
        assert_eq!(
            escape(r#"<a href="x">&'</a>"#),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;&lt;/a&gt;"
        );
        assert_eq!(escape("μ θ"), "μ θ");
    }

    #[test]
    fn fill_replaces_markers_once_and_keeps_unknown_ones() {
        let out = fill("a @@X@@ b @@Y@@ @@Z@@ @@", &[("X", "@@Y@@"), ("Y", "y")]);
        assert_eq!(out, "a @@Y@@ b y @@Z@@ @@");
    }

    #[test]
    fn numbers_drop_trailing_zeros() {
        assert_eq!(number(1.5, 3), "1.5");
        assert_eq!(number(2.0, 3), "2");
        assert_eq!(number(-0.0001, 3), "0");
        assert_eq!(number(0.05, 4), "0.05");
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
    fn views_flip_y() {
        let v = View {
            left: -1.0,
            top: 2.0,
            k: 10.0,
            w: 40.0,
            h: 30.0,
        };
        assert_eq!(v.at(vector(-1.0, 2.0)), (0.0, 0.0));
        assert_eq!(v.at(vector(1.0, 0.0)), (20.0, 20.0));
        assert_eq!(v.world(20.0, 20.0), vector(1.0, 0.0));
    }
}
