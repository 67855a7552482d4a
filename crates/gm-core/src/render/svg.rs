//! The SVG writer: a [`Figure`] laid out in pixels.
//!
//! The SVG is written by hand with `format!`: polygons, circles, paths and text
//! need no dependency. Text is escaped.
//!
//! World frame: x right, y up. SVG's y axis points down, so every world point
//! goes through a `View`, which flips it. A force is drawn as an arrow from
//! its contact point to the figure's tip, at one scale per picture (the legend
//! shows it).

use std::fmt::Write as _;

use super::figure::{Bounds, Colours, Figure, FigureStep, LegendEntry, Point, Shape, ShapeKind};
use super::layout::{GAP, MARGIN, WIDTH, panel_width};
use crate::math::Real;
use crate::plan::StepKind;

/// `write!` into a `String`, which cannot fail.
macro_rules! put {
    ($out:expr, $($arg:tt)*) => {{
        let _ = write!($out, $($arg)*);
    }};
}

/// A step's certificate that fails over the box.
const FAILS: &str = "#b3261e";
/// Height of a panel's caption, pixels.
const CAPTION: Real = 20.0;
pub(super) const FONT: &str = "system-ui, -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif";
pub(super) const WHITE: &str = "#ffffff";

/// The figure as a standalone SVG document.
pub(super) fn document(fig: &Figure) -> String {
    let inner = WIDTH - 2.0 * MARGIN;
    let mut body = String::new();
    let mut y = MARGIN;
    let b = &fig.bounds;
    let aspect = (b.hi[0] - b.lo[0]) / (b.hi[1] - b.lo[1]);
    let panel = View::of(b, panel_width(aspect, inner));
    y += legend(&mut body, fig, MARGIN, y, inner, panel.k);
    body.push('\n');
    y += 14.0;

    let overview = View::fitting(&fig.bounds, inner, 360.0);
    let x = MARGIN + (inner - overview.w) / 2.0;
    put!(
        body,
        r##"<text x="{MARGIN}" y="{:.1}" class="caption">{}</text>"##,
        y + 10.0,
        escape(&fig.captions.overview)
    );
    y += 18.0;
    put!(body, r#"<g transform="translate({x:.1},{y:.1})">"#);
    overview_layer(&mut body, fig, &overview);
    body.push_str("</g>\n");
    y += overview.h + 18.0;

    if let Some(caption) = &fig.captions.steps {
        put!(
            body,
            r#"<text x="{MARGIN}" y="{:.1}" class="caption">{}</text>"#,
            y + 10.0,
            escape(caption)
        );
        y += 18.0;
        let columns = ((inner + GAP) / (panel.w + GAP)).floor().max(1.0) as usize;
        let row_h = CAPTION + panel.h + GAP;
        for (n, step) in fig.drawn_steps().enumerate() {
            let (col, row) = (n % columns, n / columns);
            let px = MARGIN + col as Real * (panel.w + GAP);
            let py = y + row as Real * row_h;
            put!(body, r#"<g transform="translate({px:.1},{py:.1})">"#);
            panel_layer(&mut body, fig, &panel, step);
            body.push_str("</g>\n");
        }
        y += fig.drawn.len().div_ceil(columns) as Real * row_h - GAP;
    }
    let height = y + MARGIN;

    body.push('\n');
    standalone(
        fig,
        height,
        &[("clip-overview", &overview), ("clip-panel", &panel)],
        &body,
    )
}

/// A standalone SVG document `height` tall around `body`: the title and the
/// definitions of `fig` (with the clip paths `clips`) on a white background.
pub(super) fn standalone(
    fig: &Figure,
    height: Real,
    clips: &[(&str, &View)],
    body: &str,
) -> String {
    let mut out = String::new();
    put!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height:.0}" viewBox="0 0 {WIDTH} {height:.0}" font-family="{FONT}">"#
    );
    out.push('\n');
    put!(out, "<title>{}</title>\n", escape(&fig.title));
    out.push_str(&defs(fig, clips));
    put!(out, r#"<rect width="100%" height="100%" fill="{WHITE}"/>"#);
    out.push('\n');
    out.push_str(body);
    out.push_str("</svg>\n");
    out
}

/// Escapes text for SVG and HTML content and attribute values.
pub(super) fn escape(text: &str) -> String {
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

/// The shared `<defs>`: the hatch of solid environment, styles and one clip
/// rectangle per named view.
pub(super) fn defs(fig: &Figure, clips: &[(&str, &View)]) -> String {
    let c = &fig.colours;
    let mut out = String::new();
    put!(
        out,
        r#"<defs><pattern id="hatch" patternUnits="userSpaceOnUse" width="7" height="7" patternTransform="rotate(45)"><rect width="7" height="7" fill="{}"/><line x1="0" y1="0" x2="0" y2="7" stroke="{}" stroke-width="2.2"/></pattern>"#,
        c.environment.fill,
        c.hatch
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
        "<style>text{{fill:{}}} .caption{{font-size:12px;fill:{muted}}} .small{{font-size:11px;fill:{muted}}} .label{{font-size:12px}} .title{{font-size:18px;font-weight:600}}</style></defs>\n",
        c.ink,
        muted = c.muted
    );
    out
}

/// World to pixels: x right, y down, `k` pixels per world unit.
#[derive(Clone, Copy, Debug)]
pub(super) struct View {
    /// World x at the left edge.
    left: Real,
    /// World y at the top edge.
    top: Real,
    /// Pixels per world unit.
    pub(super) k: Real,
    /// Width and height, pixels.
    pub(super) w: Real,
    pub(super) h: Real,
}

impl View {
    /// The view of `bounds` `width` pixels wide.
    pub(super) fn of(bounds: &Bounds, width: Real) -> View {
        let k = width / (bounds.hi[0] - bounds.lo[0]);
        View {
            left: bounds.lo[0],
            top: bounds.hi[1],
            k,
            w: width,
            h: (bounds.hi[1] - bounds.lo[1]) * k,
        }
    }

    /// The view of `bounds` that fits `width` × `height` pixels.
    pub(super) fn fitting(bounds: &Bounds, width: Real, height: Real) -> View {
        let v = View::of(bounds, width);
        if v.h > height {
            View::of(bounds, width * height / v.h)
        } else {
            v
        }
    }

    pub(super) fn at(&self, p: Point) -> (Real, Real) {
        ((p[0] - self.left) * self.k, (self.top - p[1]) * self.k)
    }

    fn point(&self, p: Point) -> String {
        let (x, y) = self.at(p);
        format!("{x:.1},{y:.1}")
    }

    pub(super) fn points(&self, ps: &[Point]) -> String {
        ps.iter()
            .map(|&p| self.point(p))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// An arrow from `a` to `b` (pixels), head at `b`.
fn arrow(
    out: &mut String,
    a: (Real, Real),
    b: (Real, Real),
    colour: &str,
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

/// The environment, clipped to the view by the clip path `clip`: solid
/// sides hatched, boundaries drawn.
pub(super) fn environment(out: &mut String, fig: &Figure, view: &View, clip: &str) {
    shapes(out, &fig.environment, &fig.colours, view, clip);
}

/// Environment `shapes` in `view`, clipped by the clip path `clip`, in the
/// figure's `colours` (see [`environment`]).
pub(super) fn shapes(
    out: &mut String,
    shapes: &[Shape],
    colours: &Colours,
    view: &View,
    clip: &str,
) {
    let ground = &colours.environment.stroke;
    put!(out, r#"<g class="environment" clip-path="url(#{clip})">"#);
    for shape in shapes {
        match shape.kind {
            ShapeKind::HalfPlane => {
                if !shape.polygon.is_empty() {
                    put!(
                        out,
                        r#"<polygon points="{}" fill="url(#hatch)"/>"#,
                        view.points(&shape.polygon)
                    );
                }
                if let Some([a, b]) = shape.boundary {
                    let ((x1, y1), (x2, y2)) = (view.at(a), view.at(b));
                    put!(
                        out,
                        r#"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" stroke="{ground}" stroke-width="2"/>"#
                    );
                }
            }
            ShapeKind::Polygon => put!(
                out,
                r#"<polygon points="{}" fill="url(#hatch)" stroke="{ground}" stroke-width="2" stroke-linejoin="round"/>"#,
                view.points(&shape.polygon)
            ),
        }
    }
    out.push_str("</g>");
}

/// The start and goal poses, dashed, and the extra outlines in their states'
/// colours (the emphasised one bolder, with its label).
pub(super) fn start_and_goal(out: &mut String, fig: &Figure, view: &View) {
    for o in &fig.outlines {
        let (width, opacity) = if o.emphasis { (2.4, 1.0) } else { (1.0, 0.6) };
        put!(
            out,
            r#"<polygon class="extra-outline" points="{}" fill="none" stroke="{}" stroke-width="{width}" opacity="{opacity}"/>"#,
            view.points(&o.outline),
            escape(&o.stroke)
        );
        if !o.name.is_empty() {
            let (x, y) = view.at(o.label_at);
            put!(
                out,
                r#"<text x="{x:.1}" y="{:.1}" class="small" text-anchor="middle">{}</text>"#,
                y - 5.0,
                escape(&o.name)
            );
        }
    }
    for pose in &fig.poses {
        put!(
            out,
            r#"<polygon class="{}" points="{}" fill="none" stroke="{}" stroke-width="1.2" stroke-dasharray="5 4"/>"#,
            escape(&pose.name),
            view.points(&pose.outline),
            fig.colours.muted
        );
        let (x, y) = view.at(pose.label_at);
        put!(
            out,
            r#"<text x="{x:.1}" y="{:.1}" class="small" text-anchor="middle">{}</text>"#,
            y - 5.0,
            escape(&pose.name)
        );
    }
}

/// The overview: environment, start and goal, the outline of every drawn
/// step, the fingers' paths and the regrasp jumps.
fn overview_layer(out: &mut String, fig: &Figure, view: &View) {
    put!(
        out,
        r##"<rect width="{:.1}" height="{:.1}" fill="{}" stroke="#dee2e6"/>"##,
        view.w,
        view.h,
        fig.colours.background
    );
    environment(out, fig, view, "clip-overview");
    start_and_goal(out, fig, view);
    let Some(last) = fig.steps.last() else {
        return;
    };
    let finger = &fig.colours.finger;
    for paths in &fig.finger_paths {
        let mut d = String::new();
        for path in paths {
            for (n, &p) in path.iter().enumerate() {
                put!(d, "{}{} ", if n == 0 { "M" } else { "L" }, view.point(p));
            }
        }
        put!(
            out,
            r#"<path class="finger-path" d="{}" fill="none" stroke="{}" stroke-width="1.2" stroke-dasharray="1 3" stroke-linecap="round"/>"#,
            d.trim_end(),
            finger.stroke
        );
    }
    for (step, opacity) in fig.drawn_steps().zip(&fig.opacity) {
        put!(
            out,
            r#"<polygon class="outline" data-step="{}" points="{}" fill="none" stroke="{}" stroke-width="1.6" stroke-linejoin="round" opacity="{opacity:.2}"/>"#,
            step.index,
            view.points(&step.outline),
            step.colour.stroke
        );
    }
    // The goal configuration's fingers, and the regrasp jumps numbered.
    let r = fig.finger_radius * view.k;
    for disk in &last.fingers {
        let (x, y) = view.at(disk.centre);
        put!(
            out,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="{r:.1}" fill="{}" fill-opacity="0.5" stroke="{}" stroke-width="1"/>"#,
            finger.fill,
            finger.stroke
        );
    }
    for step in &fig.steps {
        regrasp_mark(out, view, step, r);
        finger_move_mark(out, view, step, r, false);
    }
}

/// A finger slide or roll: the finger's old place dashed and its disk
/// centre's path with an arrow at the end; nothing for other steps. With
/// `spoke`, a rolling disk also gets a radius line (class `roll-spoke`)
/// whose `data-turn` is the turn in SVG degrees, which the HTML page
/// animates.
fn finger_move_mark(out: &mut String, view: &View, step: &FigureStep, r: Real, spoke: bool) {
    let Some(m) = &step.finger_move else { return };
    let a = view.at(m.old);
    let colour = &m.colour;
    put!(
        out,
        r#"<g class="finger-{}"><circle cx="{:.1}" cy="{:.1}" r="{r:.1}" fill="none" stroke="{colour}" stroke-width="1.1" stroke-dasharray="3 3"/>"#,
        m.motion,
        a.0,
        a.1
    );
    let pts: Vec<(Real, Real)> = m.path.iter().map(|p| view.at(*p)).collect();
    let line: Vec<String> = pts
        .iter()
        .map(|p| format!("{:.1},{:.1}", p.0, p.1))
        .collect();
    put!(
        out,
        r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="1.5"/>"#,
        line.join(" ")
    );
    if let [.., p, q] = pts[..] {
        arrow(out, p, q, colour, 1.5, "finger-move");
    }
    if spoke && m.motion == "roll" {
        let c = view.at(m.new);
        // Screen y points down: a counter-clockwise turn is a negative SVG rotation.
        put!(
            out,
            r#"<line class="roll-spoke" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{colour}" stroke-width="2" data-turn="{:.2}" data-cx="{:.1}" data-cy="{:.1}"/>"#,
            c.0,
            c.1,
            c.0,
            c.1 - r,
            -m.turn.to_degrees(),
            c.0,
            c.1
        );
    }
    put!(out, "</g>");
}

/// A regrasp step's mark: the finger's old place dashed, an arrow to the new,
/// and its number; nothing for other steps.
fn regrasp_mark(out: &mut String, view: &View, step: &FigureStep, r: Real) {
    let Some(m) = &step.regrasp else { return };
    let (a, b) = (view.at(m.old), view.at(m.new));
    let colour = &m.colour;
    put!(
        out,
        r#"<g class="regrasp"><circle cx="{:.1}" cy="{:.1}" r="{r:.1}" fill="none" stroke="{colour}" stroke-width="1.3" stroke-dasharray="4 3"/>"#,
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
            colour,
            1.5,
            "regrasp-move",
        );
    }
    let (mx, my) = ((a.0 + b.0) / 2.0, (a.1 + b.1) / 2.0 - 10.0);
    put!(
        out,
        r#"<circle cx="{mx:.1}" cy="{my:.1}" r="8" fill="{colour}"/><text x="{mx:.1}" y="{:.1}" font-size="11" font-weight="700" text-anchor="middle" style="fill:{WHITE}">{}</text></g>"#,
        my + 4.0,
        m.number
    );
}

/// A step in `view`: the object filled in its state's colour, the centroid,
/// the fingers (a regrasped one highlighted, with its old place) and the
/// contact forces.
pub(super) fn step_layer(out: &mut String, fig: &Figure, view: &View, step: &FigureStep) {
    let ink = &fig.colours.ink;
    let r = fig.finger_radius * view.k;
    regrasp_mark(out, view, step, r);
    finger_move_mark(out, view, step, r, true);
    put!(
        out,
        r#"<polygon class="object" fill="{}" points="{}" stroke="{}" stroke-width="2" stroke-linejoin="round"/>"#,
        step.colour.fill,
        view.points(&step.outline),
        step.colour.stroke
    );
    let (cx, cy) = view.at(step.centroid);
    put!(
        out,
        r#"<g class="centroid" stroke="{ink}" stroke-width="1"><circle cx="{cx:.1}" cy="{cy:.1}" r="3" fill="none"/><line x1="{:.1}" y1="{cy:.1}" x2="{:.1}" y2="{cy:.1}"/><line x1="{cx:.1}" y1="{:.1}" x2="{cx:.1}" y2="{:.1}"/></g>"#,
        cx - 5.0,
        cx + 5.0,
        cy - 5.0,
        cy + 5.0
    );
    for disk in &step.fingers {
        let (x, y) = view.at(disk.centre);
        let r = disk.radius * view.k;
        let (fill, stroke) = (&disk.fill, &disk.stroke);
        put!(
            out,
            r#"<circle class="finger" cx="{x:.1}" cy="{y:.1}" r="{r:.1}" fill="{fill}" stroke="{stroke}" stroke-width="1.5"/>"#
        );
        if r >= 8.0 {
            put!(
                out,
                r#"<text x="{x:.1}" y="{:.1}" font-size="{:.0}" text-anchor="middle" style="fill:{stroke}">{}</text>"#,
                y + 0.35 * r.min(14.0),
                r.min(14.0),
                disk.finger
            );
        }
    }
    let width = (view.k * 0.06).clamp(1.5, 3.0);
    for force in &step.forces {
        let (x, y) = view.at(force.from);
        let colour = &force.colour;
        put!(
            out,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="2.2" fill="{colour}"/>"#
        );
        arrow(out, (x, y), view.at(force.to), colour, width, "force");
    }
}

/// A filmstrip panel for a step: caption, environment, goal and the step.
fn panel_layer(out: &mut String, fig: &Figure, view: &View, step: &FigureStep) {
    put!(
        out,
        r#"<text x="2" y="14" class="label"><tspan font-weight="600">{}</tspan> · {} <tspan style="fill:{}">{}</tspan></text><text x="{:.1}" y="14" class="label" text-anchor="end">d {}</text>"#,
        step.index,
        escape(&step.caption),
        step.colour.stroke,
        escape(&step.state),
        view.w - 2.0,
        escape(&step.d)
    );
    put!(out, r#"<g transform="translate(0,{CAPTION})">"#);
    let stroke_w = if step.kind == StepKind::Displace {
        1.0
    } else {
        2.0
    };
    put!(
        out,
        r#"<rect width="{:.1}" height="{:.1}" fill="{}" stroke="{}" stroke-width="{stroke_w}"/>"#,
        view.w,
        view.h,
        fig.colours.background,
        step.border
    );
    environment(out, fig, view, "clip-panel");
    if let Some(goal) = fig.pose("goal") {
        put!(
            out,
            r#"<polygon points="{}" fill="none" stroke="{}" stroke-width="1" stroke-dasharray="4 3" opacity="0.7"/>"#,
            view.points(&goal.outline),
            fig.colours.muted
        );
    }
    step_layer(out, fig, view, step);
    if let Some(lines) = &step.robust {
        // The step's certificate over the box, at the panel's foot.
        let colour = if lines[0].contains("holds") {
            fig.colours.muted.as_str()
        } else {
            FAILS
        };
        for (k, l) in lines.iter().enumerate() {
            put!(
                out,
                r#"<text x="4" y="{:.1}" class="small robust" style="fill:{colour}">{}</text>"#,
                view.h - 18.0 + 13.0 * k as Real,
                escape(l)
            );
        }
    }
    out.push_str("</g>");
}

/// The legend at `(x, y)`, `width` wide: title, status, figures, settings
/// and keys, with the force scale at `k` pixels per world unit. Returns its
/// height.
pub(super) fn legend(
    out: &mut String,
    fig: &Figure,
    x: Real,
    y: Real,
    width: Real,
    k: Real,
) -> Real {
    put!(
        out,
        r#"<text x="{x}" y="{:.1}" class="title">{}</text>"#,
        y + 18.0,
        escape(&fig.title)
    );
    let status = fig.status.map_or("scene", |s| s.as_str());
    let badge_w = 16.0 + 8.0 * status.len() as Real;
    put!(
        out,
        r#"<g class="status"><rect x="{:.1}" y="{y:.1}" width="{badge_w:.1}" height="22" rx="11" fill="{}"/><text x="{:.1}" y="{:.1}" font-size="13" font-weight="600" text-anchor="middle" style="fill:{WHITE}">{status}</text></g>"#,
        x + width - badge_w,
        fig.colours.status,
        x + width - badge_w / 2.0,
        y + 15.5
    );
    let mut line_y = y + 40.0;
    let mut line = |out: &mut String, text: &str, class: &str| {
        put!(
            out,
            r#"<text x="{x}" y="{line_y:.1}" class="{class}">{}</text>"#,
            escape(text)
        );
        line_y += 17.0;
    };
    for l in &fig.headline {
        line(out, l, "label");
    }
    line(out, &fig.parameters, "small");

    // Keys, flowing onto new rows as needed.
    let mut kx = x;
    let mut ky = line_y + 2.0;
    let text_w = |s: &str| 6.4 * s.chars().count() as Real;
    for entry in &fig.legend {
        let w = match entry {
            LegendEntry::State { label, .. } => 22.0 + text_w(label),
            LegendEntry::Finger { label, .. } => 17.0 + text_w(label),
            LegendEntry::Force { label, .. } => 30.0 + text_w(label),
            LegendEntry::Scale { label, length, .. } => length * k + 6.0 + text_w(label),
        };
        if kx + w > x + width {
            kx = x;
            ky += 22.0;
        }
        match entry {
            LegendEntry::State {
                label,
                fill,
                stroke,
            } => put!(
                out,
                r#"<rect x="{kx:.1}" y="{:.1}" width="16" height="11" fill="{fill}" stroke="{stroke}" stroke-width="1.5"/><text x="{:.1}" y="{ky:.1}" class="small">{}</text>"#,
                ky - 10.0,
                kx + 22.0,
                escape(label)
            ),
            LegendEntry::Finger {
                label,
                fill,
                stroke,
            } => put!(
                out,
                r#"<circle cx="{:.1}" cy="{:.1}" r="6" fill="{fill}" stroke="{stroke}" stroke-width="1.5"/><text x="{:.1}" y="{ky:.1}" class="small">{}</text>"#,
                kx + 6.0,
                ky - 4.0,
                kx + 17.0,
                escape(label)
            ),
            LegendEntry::Force { label, colour } => {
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
                    r#"<text x="{:.1}" y="{ky:.1}" class="small">{}</text>"#,
                    kx + 30.0,
                    escape(label)
                );
            }
            LegendEntry::Scale {
                label,
                colour,
                length,
                ..
            } => {
                let px = length * k;
                arrow(out, (kx, ky - 4.0), (kx + px, ky - 4.0), colour, 2.0, "key");
                put!(
                    out,
                    r#"<text x="{:.1}" y="{ky:.1}" class="small">{}</text>"#,
                    kx + px + 6.0,
                    escape(label)
                );
            }
        }
        kx += w + 18.0;
    }
    ky + 6.0 - y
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
    fn views_flip_y() {
        let bounds = Bounds {
            lo: [-1.0, -1.0],
            hi: [3.0, 2.0],
        };
        let v = View::of(&bounds, 40.0);
        assert_eq!((v.k, v.w, v.h), (10.0, 40.0, 30.0));
        assert_eq!(v.at([-1.0, 2.0]), (0.0, 0.0));
        assert_eq!(v.at([1.0, 0.0]), (20.0, 20.0));
        let fit = View::fitting(&bounds, 40.0, 15.0);
        assert_eq!((fit.w, fit.h), (20.0, 15.0));
    }
}
