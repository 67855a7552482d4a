//! The HTML page: a [`Figure`] animated, with every step pre-drawn as an SVG
//! fragment in one view and the plan inlined for the step panel.
//!
//! The page is `page.html` with its style (`page.css`) and script (`page.js`)
//! filled in; it loads nothing from the network.

use serde::Serialize;

use super::figure::Figure;
use super::svg::{self, View, escape};
use crate::plan::Plan;

/// The page of `plan`, drawn from its figure `fig`.
pub(super) fn page(plan: &Plan, fig: &Figure) -> String {
    let view = View::fitting(&fig.bounds, 860.0, 520.0);
    let frames: Vec<String> = fig
        .steps
        .iter()
        .map(|step| {
            let mut s = String::new();
            svg::step_layer(&mut s, fig, &view, step);
            s
        })
        .collect();
    let mut trail = String::new();
    for step in fig.drawn_steps() {
        trail.push_str(&format!(
            r#"<polygon class="trail" data-step="{}" points="{}" fill="none" stroke="{}" stroke-width="1.2" opacity="0.4"/>"#,
            step.index,
            view.points(&step.outline),
            step.colour.stroke
        ));
    }
    let mut background = String::new();
    svg::environment(&mut background, fig, &view, "clip-main");
    svg::start_and_goal(&mut background, fig, &view);

    let mut legend = String::new();
    let legend_h = svg::legend(&mut legend, fig, 0.0, 0.0, 860.0, view.k);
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
        include_str!("page.html"),
        &[
            ("TITLE", &escape(&fig.title)),
            ("STYLE", include_str!("page.css")),
            ("FONT", svg::FONT),
            ("LEGEND_H", &legend_h),
            ("DEFS", &svg::defs(fig, &[("clip-main", &view)])),
            ("LEGEND", &legend),
            ("W", &w),
            ("H", &h),
            ("BACKGROUND", &background),
            ("TRAIL", &trail),
            // The certificate's row, only for a plan certified over a box.
            (
                "ROBUST",
                if plan.summary.certificate.is_some() {
                    "<dt>box</dt><dd id=\"step-robust\">-</dd>\n"
                } else {
                    ""
                },
            ),
            ("DATA", &json),
            ("SCRIPT", include_str!("page.js")),
        ],
    )
}

/// What the page's script reads.
#[derive(Serialize)]
struct PageData<'a> {
    plan: &'a Plan,
    /// Each step drawn as an SVG fragment in the page's view.
    frames: &'a [String],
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fill_replaces_markers_once_and_keeps_unknown_ones() {
        let out = fill("a @@X@@ b @@Y@@ @@Z@@ @@", &[("X", "@@Y@@"), ("Y", "y")]);
        assert_eq!(out, "a @@Y@@ b y @@Z@@ @@");
    }
}
