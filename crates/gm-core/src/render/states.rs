//! The contact-state graph as an SVG picture (`gm states --svg`).
//!
//! One node per state, in bands by degrees of freedom (2, then 1, then 0),
//! [`COLUMNS`] to a row. Each node is a small picture of the object at a
//! typical configuration of its state ([`typical_pose`]: the valid lattice
//! point nearest the state's mean configuration) against the environment
//! around it, with the state's name below. Within a band the states of the k
//! shortest paths come first, in the order the paths visit them, then the
//! others from left to right by their mean centroid.
//!
//! Edges are lines between nodes (arcs over a row between nodes of one row)
//! labelled with their rough cost. The edges of the paths are drawn heavier
//! and the first path's boldest; the elaborated states are filled in colour;
//! badges mark the states holding the start and the goal pose, whose
//! outlines those pictures show dashed.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use super::RenderSettings;
use super::figure::{
    self, Bounds, Colours, ENVIRONMENT_FORCE, FILL_SHARE, FINGER_FORCE, FOUND, Figure, MUTED,
    PANEL_BORDER, STATE_COLOURS, number_text,
};
use super::layout::{MARGIN, WIDTH};
use super::svg::{View, WHITE, escape, legend, shapes, standalone};
use crate::math::{Real, Vector, vector};
use crate::plan::ContactStates;
use crate::scene::Scene;
use crate::states::typical_pose;

/// `write!` into a `String`, which cannot fail.
macro_rules! put {
    ($out:expr, $($arg:tt)*) => {{
        let _ = write!($out, $($arg)*);
    }};
}

/// Nodes per row.
pub(super) const COLUMNS: usize = 8;
/// A node's picture, pixels.
const NODE_W: Real = 118.0;
const NODE_H: Real = 84.0;
/// The name below a picture, pixels.
const NAME_H: Real = 16.0;
/// Between rows of nodes: room for edges and their labels, pixels.
const ROW_GAP: Real = 50.0;
/// A band's caption, with room above its first row for arcs, pixels.
const BAND_HEAD: Real = 52.0;
/// Colour of edges on no path.
const EDGE: &str = "#b8bfc6";

/// Where a node is drawn: its picture's top left corner, pixels, and the
/// row it is in.
#[derive(Clone, Copy, Debug)]
struct Place {
    x: Real,
    y: Real,
    row: usize,
}

impl Place {
    fn centre_x(&self) -> Real {
        self.x + NODE_W / 2.0
    }
    fn bottom(&self) -> Real {
        self.y + NODE_H + NAME_H
    }
}

/// The contact-state graph of `scene` as reported in `report` (the same
/// scene's), as a standalone SVG document.
pub(super) fn document(scene: &Scene, report: &ContactStates, settings: &RenderSettings) -> String {
    let n = report.states.len();
    let index = |name: &str| report.state(name);
    let world = scene.world();
    let object = world.object();
    let size = object.size();
    let vertices: Vec<Vector> = scene
        .spec()
        .object
        .vertices
        .iter()
        .map(|v| vector(v[0], v[1]))
        .collect();
    let graph = scene.contact_graph();
    let means: Vec<[Real; 3]> = (0..n)
        .map(|s| {
            graph
                .and_then(|g| g.info.get(s))
                .map_or([0.0; 3], |i| i.mean)
        })
        .collect();
    let poses: Vec<Option<[Real; 3]>> = (0..n)
        .map(|s| {
            let st = scene.states().get(s)?;
            typical_pose(world, st, means[s]).map(|p| p.to_array())
        })
        .collect();

    // Path ranks: the first path a state or an edge is on.
    let (order, state_rank, edge_rank) = path_ranks(report, &means);

    let inner = WIDTH - 2.0 * MARGIN;
    // The graph is laid out from y = 0 and placed below the legend at the end.
    let mut body = String::new();
    let mut captions = String::new();

    // Bands by degrees of freedom.
    let (places, graph_height) = bands(report, &order, &mut captions);

    // Edges: those on no path first, the first path's last (on top).
    let mut edges: Vec<(Option<usize>, usize, usize, Real, usize)> = report
        .edges
        .iter()
        .filter_map(|e| {
            let (a, b) = (index(&e.a)?, index(&e.b)?);
            let rank = edge_rank.get(&(a.min(b), a.max(b))).copied();
            Some((rank, a, b, e.cost, e.shared))
        })
        .collect();
    edges.sort_by_key(|&(rank, ..)| rank.map_or(0, |r| usize::MAX - r));
    // Labels: every path edge's; another's where it covers no node and no
    // label placed before it (its tooltip always gives the cost).
    let node_boxes: Vec<[Real; 4]> = places
        .iter()
        .flatten()
        .map(|p| [p.x, p.y, p.x + NODE_W, p.bottom()])
        .collect();
    body.push_str(r#"<g class="edges">"#);
    let drawn: Vec<_> = edges
        .iter()
        .filter_map(|&(rank, a, b, cost, shared)| {
            let (pa, pb) = (places[a]?, places[b]?);
            Some((rank, a, b, cost, shared, edge_path(pa, pb)))
        })
        .collect();
    draw_edges(&mut body, &drawn, report);
    // Path edges' labels first, so that they always find room.
    let (labels, unlabelled) = edge_labels(&drawn, &node_boxes);
    body.push_str("</g>\n");

    // Nodes, in the figures' colours.
    let colours = Figure::scene(scene.spec(), &[], Vec::new(), &RenderSettings::default()).colours;
    let start = report
        .start
        .iter()
        .filter_map(|s| index(s))
        .collect::<Vec<_>>();
    let goal = report
        .goal
        .iter()
        .filter_map(|s| index(s))
        .collect::<Vec<_>>();
    let spec = scene.spec();
    for &s in &order {
        let Some(place) = places[s] else { continue };
        let st = &report.states[s];
        let mut marks = Vec::new();
        if start.contains(&s) {
            marks.push(("start", spec.start.pose, FOUND.to_string()));
        }
        if goal.contains(&s) {
            marks.push(("goal", spec.goal.pose, ENVIRONMENT_FORCE.to_string()));
        }
        let node = Node {
            place,
            name: &st.name,
            tooltip: tooltip(report, s),
            pose: poses[s],
            elaborated: st.elaborated,
            rank: state_rank[s],
            marks,
        };
        node.draw(&mut body, &colours, scene, &vertices, size);
    }
    body.push_str(r#"<g class="edge-costs">"#);
    body.push_str(&labels);
    body.push_str("</g>\n");
    body.push_str(&captions);

    let fig = Figure::scene(
        scene.spec(),
        &[],
        headline(report, unlabelled),
        &RenderSettings {
            title: Some(
                settings
                    .title
                    .clone()
                    .map_or("contact states".to_string(), |t| {
                        format!("{t} · contact states")
                    }),
            ),
            ..settings.clone()
        },
    );
    let mut page = String::new();
    let mut y = MARGIN;
    y += legend(&mut page, &fig, MARGIN, y, inner, 1.0);
    y += key(&mut page, MARGIN, y + 6.0) + 6.0;
    put!(page, r#"<g class="graph" transform="translate(0,{y:.1})">"#);
    page.push_str(&body);
    page.push_str("</g>\n");
    let height = y + graph_height + MARGIN;

    svg_document(&fig, &page, height)
}

/// The legend's headline: counts, and what the rough costs are.
fn headline(report: &ContactStates, unlabelled: usize) -> Vec<String> {
    let count = |d: usize| report.states.iter().filter(|s| s.dof == d).count();
    let elaborated = report.states.iter().filter(|s| s.elaborated).count();
    let mut lines = vec![
        format!(
            "{} contact states ({} with 2 DOF, {} with 1, {} with 0) · {} edges · the {} shortest paths elaborate {} states",
            report.states.len(),
            count(2),
            count(1),
            count(0),
            report.edges.len(),
            report.k,
            elaborated
        ),
        "rough cost of an edge: one object size for the change of contact plus the object's motion between the states' mean configurations".to_string(),
    ];
    if unlabelled > 0 {
        lines.push(format!(
            "{unlabelled} of the costs are not shown where they would cover a state or another cost: hover an edge for its cost"
        ));
    }
    lines
}

/// What a band of nodes holds.
fn band_caption(dof: usize) -> &'static str {
    match dof {
        2 => "2 DOF: one point contact, θ and the slide free",
        1 => "1 DOF: a face or two parallel contacts sliding, or two point contacts turning",
        _ => "0 DOF: the object held in one configuration",
    }
}

/// A state's details for its node's tooltip.
fn tooltip(report: &ContactStates, s: usize) -> String {
    let st = &report.states[s];
    let coords: Vec<String> = st
        .coordinates
        .iter()
        .map(|(k, [lo, hi])| {
            if lo == hi {
                format!("{k} {}", number_text(*lo, 3))
            } else {
                format!("{k} {} to {}", number_text(*lo, 3), number_text(*hi, 3))
            }
        })
        .collect();
    format!(
        "{}: {} DOF; {}; {}; {} lattice points{}",
        st.name,
        st.dof,
        st.contacts.join(", "),
        coords.join(", "),
        st.lattice_points,
        if st.elaborated { "; elaborated" } else { "" }
    )
}

/// The key: path edges, elaborated states, start and goal. Returns its height.
fn key(out: &mut String, x: Real, y: Real) -> Real {
    let teal = STATE_COLOURS[0];
    let mut kx = x;
    let ky = y + 10.0;
    let line = |out: &mut String, kx: Real, colour: &str, width: Real| {
        put!(
            out,
            r#"<line x1="{kx:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{colour}" stroke-width="{width}" stroke-linecap="round"/>"#,
            ky - 4.0,
            kx + 24.0,
            ky - 4.0
        );
    };
    let text = |out: &mut String, kx: Real, label: &str| {
        put!(
            out,
            r#"<text x="{kx:.1}" y="{ky:.1}" class="small">{}</text>"#,
            escape(label)
        );
        kx + 6.4 * label.chars().count() as Real + 18.0
    };
    out.push_str(r#"<g class="key">"#);
    line(out, kx, &FINGER_FORCE.to_string(), 5.0);
    kx = text(out, kx + 30.0, "first path");
    line(out, kx, &FINGER_FORCE.tint(0.45).to_string(), 2.6);
    kx = text(out, kx + 30.0, "other shortest paths");
    line(out, kx, EDGE, 1.0);
    kx = text(out, kx + 30.0, "edge (rough cost)");
    put!(
        out,
        r#"<rect x="{kx:.1}" y="{:.1}" width="16" height="11" fill="{}" stroke="{teal}" stroke-width="2"/>"#,
        ky - 10.0,
        teal.tint(FILL_SHARE)
    );
    kx = text(out, kx + 22.0, "elaborated state");
    put!(
        out,
        r#"<rect x="{kx:.1}" y="{:.1}" width="16" height="11" fill="{}" stroke="{MUTED}" stroke-width="1"/>"#,
        ky - 10.0,
        PANEL_BORDER
    );
    kx = text(out, kx + 22.0, "not elaborated");
    for (label, colour) in [
        ("start", FOUND.to_string()),
        ("goal", ENVIRONMENT_FORCE.to_string()),
    ] {
        kx = badge(out, kx, ky - 11.0, label, &colour) + 8.0;
    }
    text(out, kx, "state holding the start or goal pose (dashed)");
    out.push_str("</g>\n");
    18.0
}

/// A small rounded label at `(x, y)` (its top left); returns its right end.
fn badge(out: &mut String, x: Real, y: Real, label: &str, colour: &str) -> Real {
    let w = 8.0 + 6.2 * label.chars().count() as Real;
    put!(
        out,
        r#"<g class="badge {label}"><rect x="{x:.1}" y="{y:.1}" width="{w:.1}" height="14" rx="7" fill="{colour}"/><text x="{:.1}" y="{:.1}" font-size="10" font-weight="600" text-anchor="middle" style="fill:{WHITE}">{}</text></g>"#,
        x + w / 2.0,
        y + 10.5,
        escape(label)
    );
    x + w
}

/// An edge's SVG path between two nodes and the point where its label goes:
/// a straight line from the upper node's bottom to the lower node's top, or
/// within a row an arc over it between the nodes' tops.
fn edge_path(a: Place, b: Place) -> (String, (Real, Real)) {
    if a.row == b.row {
        let (x0, x1) = (a.centre_x(), b.centre_x());
        let lift = (14.0 + 0.08 * (x1 - x0).abs()).min(34.0);
        let top = a.y;
        let c = ((x0 + x1) / 2.0, top - 2.0 * lift);
        (
            format!("M{x0:.1},{top:.1} Q{:.1},{:.1} {x1:.1},{top:.1}", c.0, c.1),
            (c.0, top - lift),
        )
    } else {
        let (up, down) = if a.row < b.row { (a, b) } else { (b, a) };
        let p = (up.centre_x(), up.bottom());
        let q = (down.centre_x(), down.y);
        (
            format!("M{:.1},{:.1} L{:.1},{:.1}", p.0, p.1, q.0, q.1),
            ((p.0 + q.0) / 2.0, (p.1 + q.1) / 2.0),
        )
    }
}

/// One node of the graph, ready to draw.
struct Node<'a> {
    place: Place,
    name: &'a str,
    tooltip: String,
    /// The pose pictured; `None` draws the environment alone.
    pose: Option<[Real; 3]>,
    elaborated: bool,
    /// The first path it is on.
    rank: Option<usize>,
    /// Start and goal: label, pose and colour.
    marks: Vec<(&'static str, [Real; 3], String)>,
}

impl Node<'_> {
    fn draw(
        &self,
        out: &mut String,
        colours: &Colours,
        scene: &Scene,
        vertices: &[Vector],
        size: Real,
    ) {
        let teal = STATE_COLOURS[0];
        let Place { x, y, .. } = self.place;
        let outline = self.pose.map(|p| figure::outline(vertices, p));
        // The world window: the object's box, padded, at the picture's aspect.
        let (mut lo, mut hi) = match &outline {
            Some(o) => o.iter().fold(
                (
                    vector(Real::INFINITY, Real::INFINITY),
                    vector(Real::NEG_INFINITY, Real::NEG_INFINITY),
                ),
                |(lo, hi), &p| (lo.min(p), hi.max(p)),
            ),
            None => (vector(-size, -size), vector(size, size)),
        };
        let pad = 0.45 * size;
        lo -= vector(pad, pad);
        hi += vector(pad, pad);
        let (w, h) = (hi.x - lo.x, hi.y - lo.y);
        let aspect = NODE_W / NODE_H;
        if w < aspect * h {
            let grow = (aspect * h - w) / 2.0;
            (lo.x, hi.x) = (lo.x - grow, hi.x + grow);
        } else {
            let grow = (w / aspect - h) / 2.0;
            (lo.y, hi.y) = (lo.y - grow, hi.y + grow);
        }
        let view = View::of(
            &Bounds {
                lo: [lo.x, lo.y],
                hi: [hi.x, hi.y],
            },
            NODE_W,
        );
        let class = match (self.elaborated, self.rank) {
            (_, Some(0)) => "state elaborated first-path",
            (true, _) => "state elaborated",
            (false, _) => "state",
        };
        put!(
            out,
            r#"<g class="{class}" data-state="{}" transform="translate({x:.1},{y:.1})"><title>{}</title>"#,
            escape(self.name),
            escape(&self.tooltip)
        );
        let (border, border_w) = match (self.rank, self.elaborated) {
            (Some(0), _) => (FINGER_FORCE.to_string(), 3.0),
            (_, true) => (teal.to_string(), 2.2),
            _ => (PANEL_BORDER.to_string(), 1.0),
        };
        put!(
            out,
            r#"<rect width="{NODE_W}" height="{NODE_H}" fill="{}"/>"#,
            colours.background
        );
        let env = figure::environment_shapes(scene.spec(), lo, hi);
        shapes(out, &env, colours, &view, "clip-node");
        for (_, pose, colour) in &self.marks {
            let o = figure::outline(vertices, *pose);
            put!(
                out,
                r#"<polygon class="pose-mark" points="{}" fill="none" stroke="{colour}" stroke-width="1.2" stroke-dasharray="4 3" clip-path="url(#clip-node)"/>"#,
                view.points(&figure::points(&o))
            );
        }
        if let Some(o) = &outline {
            let (fill, stroke) = if self.elaborated {
                (teal.tint(FILL_SHARE).to_string(), teal.to_string())
            } else {
                ("#e9ecef".to_string(), MUTED.to_string())
            };
            put!(
                out,
                r#"<polygon class="object" points="{}" fill="{fill}" stroke="{stroke}" stroke-width="1.6" stroke-linejoin="round" clip-path="url(#clip-node)"/>"#,
                view.points(&figure::points(o))
            );
        }
        put!(
            out,
            r#"<rect width="{NODE_W}" height="{NODE_H}" fill="none" stroke="{border}" stroke-width="{border_w}"/>"#
        );
        let mut bx = 3.0;
        for (label, _, colour) in &self.marks {
            bx = badge(out, bx, 3.0, label, colour) + 3.0;
        }
        let weight = if self.elaborated { "600" } else { "400" };
        put!(
            out,
            r#"<text class="state-name" x="{:.1}" y="{:.1}" font-size="11" font-weight="{weight}" text-anchor="middle">{}</text></g>"#,
            NODE_W / 2.0,
            NODE_H + 12.0,
            escape(self.name)
        );
        out.push('\n');
    }
}

/// An edge as drawn: its rank, ends, rough cost, shared lattice points, and
/// its path and midpoint.
type DrawnEdge = (
    Option<usize>,
    usize,
    usize,
    Real,
    usize,
    (String, (Real, Real)),
);

/// The cost labels of the drawn edges: every path edge's, another's where it
/// covers no node (`node_boxes`) and no label placed before it; and how many
/// were left out.
fn edge_labels(drawn: &[DrawnEdge], node_boxes: &[[Real; 4]]) -> (String, usize) {
    let mut placed: Vec<[Real; 4]> = Vec::new();
    let overlaps =
        |a: &[Real; 4], b: &[Real; 4]| a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3];
    let mut labels = String::new();
    let mut unlabelled = 0;
    let mut by_rank: Vec<&_> = drawn.iter().collect();
    by_rank.sort_by_key(|e| e.0.unwrap_or(usize::MAX));
    for (rank, _, _, cost, _, (_, mid)) in by_rank {
        let text = number_text(*cost, 2);
        let w = 6.0 * text.chars().count() as Real + 4.0;
        let bbox = [mid.0 - w / 2.0, mid.1 - 6.0, mid.0 + w / 2.0, mid.1 + 6.0];
        let free = !node_boxes.iter().any(|n| overlaps(n, &bbox))
            && !placed.iter().any(|l| overlaps(l, &bbox));
        if rank.is_none() && !free {
            unlabelled += 1;
            continue;
        }
        placed.push(bbox);
        let (weight, colour) = match rank {
            Some(_) => ("600", FINGER_FORCE.to_string()),
            None => ("400", MUTED.to_string()),
        };
        put!(
            labels,
            r#"<text class="edge-cost" x="{:.1}" y="{:.1}" font-size="9.5" font-weight="{weight}" text-anchor="middle" stroke="{WHITE}" stroke-width="3" paint-order="stroke" style="fill:{colour}">{text}</text>"#,
            mid.0,
            mid.1 + 3.5,
        );
    }
    (labels, unlabelled)
}

/// The standalone SVG around `page` (the legend, key and graph), `height`
/// tall, titled and styled as `fig`.
fn svg_document(fig: &Figure, page: &str, height: Real) -> String {
    let clip = View::of(
        &Bounds {
            lo: [0.0, 0.0],
            hi: [NODE_W, NODE_H],
        },
        NODE_W,
    );
    standalone(fig, height, &[("clip-node", &clip)], page)
}

/// The drawn edges' paths, path edges thick and in the force colour, with
/// their costs as tooltips.
fn draw_edges(body: &mut String, drawn: &[DrawnEdge], report: &ContactStates) {
    for (rank, a, b, cost, shared, (d, _)) in drawn {
        let (colour, width, class) = match rank {
            Some(0) => (FINGER_FORCE.to_string(), 5.0, "edge path first"),
            Some(_) => (FINGER_FORCE.tint(0.45).to_string(), 2.6, "edge path"),
            None => (EDGE.to_string(), 0.8, "edge"),
        };
        put!(
            body,
            r#"<path class="{class}" d="{d}" fill="none" stroke="{colour}" stroke-width="{width}" stroke-linecap="round"><title>{}</title></path>"#,
            escape(&format!(
                "{} – {}: rough cost {}, {shared} shared lattice points",
                report.states[*a].name,
                report.states[*b].name,
                number_text(*cost, 3)
            ))
        );
    }
}

/// The states in drawing order, each state's rank and each edge's.
type PathRanks = (
    Vec<usize>,
    Vec<Option<usize>>,
    BTreeMap<(usize, usize), usize>,
);

/// The states in drawing order (by the first path each is on, then the
/// rest by their mean pose), and each state's and each edge's rank: the
/// first path it is on.
fn path_ranks(report: &ContactStates, means: &[[Real; 3]]) -> PathRanks {
    let n = report.states.len();
    let index = |name: &str| report.state(name);
    let mut state_rank: Vec<Option<usize>> = vec![None; n];
    let mut edge_rank: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    let mut order: Vec<usize> = Vec::new();
    for (rank, path) in report.paths.iter().enumerate() {
        let ids: Vec<usize> = path.states.iter().filter_map(|s| index(s)).collect();
        for &s in &ids {
            if state_rank[s].is_none() {
                state_rank[s] = Some(rank);
                order.push(s);
            }
        }
        for w in ids.windows(2) {
            edge_rank
                .entry((w[0].min(w[1]), w[0].max(w[1])))
                .or_insert(rank);
        }
    }
    let mut rest: Vec<usize> = (0..n).filter(|&s| state_rank[s].is_none()).collect();
    rest.sort_by(|&a, &b| {
        let (p, q) = (means[a], means[b]);
        p[0].total_cmp(&q[0]).then(p[2].total_cmp(&q[2]))
    });
    order.extend(rest);
    (order, state_rank, edge_rank)
}

/// The nodes' places in bands by degrees of freedom, from y = 0, with the
/// bands' captions written to `captions`; and the height they take.
fn bands(
    report: &ContactStates,
    order: &[usize],
    captions: &mut String,
) -> (Vec<Option<Place>>, Real) {
    let n = report.states.len();
    let inner = WIDTH - 2.0 * MARGIN;
    let mut y = 0.0;
    let hgap = (inner - COLUMNS as Real * NODE_W) / (COLUMNS - 1) as Real;
    let mut places: Vec<Option<Place>> = vec![None; n];
    let mut rows = 0;
    for dof in [2, 1, 0] {
        let band: Vec<usize> = order
            .iter()
            .copied()
            .filter(|&s| report.states[s].dof == dof)
            .collect();
        if band.is_empty() {
            continue;
        }
        put!(
            captions,
            r#"<text x="{MARGIN}" y="{:.1}" class="caption band" stroke="{WHITE}" stroke-width="4" paint-order="stroke">{}</text>"#,
            y + 11.0,
            escape(&format!("{} ({})", band_caption(dof), band.len()))
        );
        y += BAND_HEAD;
        for (k, &s) in band.iter().enumerate() {
            let (col, row) = (k % COLUMNS, k / COLUMNS);
            places[s] = Some(Place {
                x: MARGIN + col as Real * (NODE_W + hgap),
                y: y + row as Real * (NODE_H + NAME_H + ROW_GAP),
                row: rows + row,
            });
        }
        let band_rows = band.len().div_ceil(COLUMNS);
        rows += band_rows;
        y += band_rows as Real * (NODE_H + NAME_H + ROW_GAP) - ROW_GAP + 10.0;
    }
    (places, y)
}
