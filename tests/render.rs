//! End to end: plan a coarse slide-tumble-slide scene, draw it as SVG and
//! HTML, and check what the pictures contain and that they draw the figure
//! data.

use std::sync::OnceLock;

use gm_core::plan::StepKind;
use gm_core::progress::Silent;
use gm_core::render::{self, Figure, LegendEntry, RenderSettings, ShapeKind};
use gm_core::{Plan, PlanSettings, PlanStatus, Scene};

/// The colours of state `name` in `figure`'s legend.
fn state_colour<'a>(figure: &'a Figure, name: &str) -> &'a render::StateColour {
    figure
        .colours
        .states
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no colour for state {name}"))
}

/// examples/slide-tumble-slide.toml on a coarse lattice at μ_env = 0.5:
/// found, one regrasp, two transitions, in a second or two.
fn slide_tumble_slide() -> &'static Plan {
    static PLAN: OnceLock<Plan> = OnceLock::new();
    PLAN.get_or_init(|| {
        let set = |k: &str, v: &str| (k.to_string(), v.to_string());
        let scene = Scene::from_toml_file_with(
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../examples/slide-tumble-slide.toml"
            ),
            &[
                set("friction.environment", "0.5"),
                set("fingers.spacing", "0.5"),
                set("state.0.slide.step", "1.0"),
                set("state.1.theta.step", "-9.0"),
                set("state.2.slide.step", "1.0"),
            ],
        )
        .expect("the example loads");
        let plan = gm_core::planner::plan(&scene, &PlanSettings::default(), &Silent)
            .expect("planning runs");
        assert_eq!(plan.status, PlanStatus::Found, "{:?}", plan.reason);
        plan
    })
}

/// The same scene with no plan, as `gm plan` writes one that finds none.
fn no_plan() -> Plan {
    let mut plan = slide_tumble_slide().clone();
    plan.status = PlanStatus::NoPath;
    plan.reason = Some("the start reaches 3 nodes <but> none of the goal's & more".into());
    plan.steps.clear();
    plan.summary.cost = None;
    plan
}

fn class_count(doc: &roxmltree::Document, class: &str) -> usize {
    doc.descendants()
        .filter(|n| n.attribute("class") == Some(class))
        .count()
}

fn text(doc: &roxmltree::Document) -> String {
    doc.descendants()
        .filter_map(|n| n.text())
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn svg_is_well_formed_with_an_outline_and_a_panel_per_drawn_step() {
    let plan = slide_tumble_slide();
    let settings = RenderSettings {
        stride: Some(4),
        title: Some("slide & tumble".into()),
    };
    let svg = render::svg(plan, &settings);
    let doc = roxmltree::Document::parse(&svg).expect("the SVG is well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(
        root.tag_name().namespace(),
        Some("http://www.w3.org/2000/svg")
    );

    let last = plan.steps.len() - 1;
    let drawn: Vec<usize> = (0..=last)
        .filter(|&i| {
            i % 4 == 0
                || i == last
                || matches!(plan.steps[i].kind, StepKind::Regrasp | StepKind::Transition)
        })
        .collect();
    assert!(drawn.len() < plan.steps.len(), "the stride drops steps");
    assert_eq!(class_count(&doc, "outline"), drawn.len());
    assert_eq!(class_count(&doc, "object"), drawn.len());
    let outlined: Vec<usize> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("outline"))
        .map(|n| n.attribute("data-step").unwrap().parse().unwrap())
        .collect();
    assert_eq!(outlined, drawn);
    assert_eq!(
        class_count(&doc, "finger"),
        drawn.len() * plan.scene.fingers.count
    );
    // One regrasp: marked in the overview and in its panel.
    assert_eq!(plan.summary.regrasps, 1);
    assert_eq!(class_count(&doc, "regrasp"), 2);
    assert!(class_count(&doc, "force") > drawn.len());

    let words = text(&doc);
    assert!(
        words.contains("slide & tumble"),
        "the title, unescaped once parsed"
    );
    assert!(words.contains("found"));
    assert!(words.contains("1 regrasp · "));
    assert!(words.contains(&format!("{} steps", plan.summary.steps)));
    assert!(words.contains("cost "));
    for state in ["lying", "pivot", "standing"] {
        assert!(words.contains(state), "{state} in the legend");
    }
}

#[test]
fn svg_of_no_plan_shows_start_goal_and_reason() {
    let svg = render::svg(&no_plan(), &RenderSettings::default());
    let doc = roxmltree::Document::parse(&svg).expect("the SVG is well-formed XML");
    assert_eq!(class_count(&doc, "outline"), 0);
    assert_eq!(class_count(&doc, "start"), 1);
    assert_eq!(class_count(&doc, "goal"), 1);
    assert_eq!(class_count(&doc, "environment"), 1);
    let words = text(&doc);
    assert!(words.contains("no_path"));
    assert!(words.contains("<but> none of the goal's & more"));
}

/// examples/slide-tumble-slide.toml on the coarser finger lattice (0.25),
/// where the start cannot get past θ = -39° in the pivot state: no path.
fn no_path() -> &'static Plan {
    static PLAN: OnceLock<Plan> = OnceLock::new();
    PLAN.get_or_init(|| {
        let scene = Scene::from_toml_file_with(
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../examples/slide-tumble-slide.toml"
            ),
            &[("fingers.spacing".to_string(), "0.25".to_string())],
        )
        .expect("the example loads");
        let plan = gm_core::planner::plan(&scene, &PlanSettings::default(), &Silent)
            .expect("planning runs");
        assert_eq!(plan.status, PlanStatus::NoPath, "{:?}", plan.reason);
        plan
    })
}

#[test]
fn a_failed_plan_draws_the_poses_the_start_reached_and_the_furthest() {
    let plan = no_path();
    let reached = plan
        .reached
        .as_ref()
        .expect("no_path keeps what was reached");
    let samples: usize = reached.states.iter().map(|s| s.poses.len()).sum();
    let figure = render::figure(plan, &RenderSettings::default());
    assert_eq!(figure.outlines.len(), samples + 1);
    let furthest: Vec<_> = figure.outlines.iter().filter(|o| o.emphasis).collect();
    assert_eq!(furthest.len(), 1);
    assert_eq!(furthest[0].name, "furthest reached");
    assert_eq!(furthest[0].state, "pivot");
    // Its outline is the box at the furthest pose: vertex 1, the pivot, on the
    // floor at x = 2, and the box turned by θ = -39°.
    let [x, y, t] = reached.furthest.pose;
    assert_eq!(t, -39.0);
    let (s, c) = t.to_radians().sin_cos();
    let v1 = furthest[0].outline[1];
    assert!((v1[0] - 2.0).abs() < 1e-9 && v1[1].abs() < 1e-9, "{v1:?}");
    assert!((v1[0] - (x + 2.0 * c + s)).abs() < 1e-9);
    assert!((v1[1] - (y + 2.0 * s - c)).abs() < 1e-9);
    // Every outline is in its state's colour and inside the bounds.
    for o in &figure.outlines {
        let colour = state_colour(&figure, &o.state);
        assert_eq!(o.stroke, colour.stroke);
        for p in &o.outline {
            assert!(p[0] >= figure.bounds.lo[0] && p[0] <= figure.bounds.hi[0]);
            assert!(p[1] >= figure.bounds.lo[1] && p[1] <= figure.bounds.hi[1]);
        }
    }
    // The SVG and the page draw them beside start and goal.
    let svg = render::svg(plan, &RenderSettings::default());
    let doc = roxmltree::Document::parse(&svg).expect("the SVG is well-formed XML");
    assert_eq!(class_count(&doc, "extra-outline"), samples + 1);
    assert_eq!(class_count(&doc, "goal"), 1);
    assert!(text(&doc).contains("furthest reached"));
    let html = render::html(plan, &RenderSettings::default());
    assert_eq!(
        html.matches(r#"class="extra-outline""#).count(),
        samples + 1
    );
    // A found plan has none.
    assert!(
        render::figure(slide_tumble_slide(), &RenderSettings::default())
            .outlines
            .is_empty()
    );
}

/// The JSON inside `<script type="application/json" id="plan-data">`.
fn page_data(html: &str) -> serde_json::Value {
    let open = r#"<script type="application/json" id="plan-data">"#;
    let start = html.find(open).expect("the data script") + open.len();
    let end = start + html[start..].find("</script>").expect("its end");
    serde_json::from_str(&html[start..end]).expect("the data is JSON")
}

#[test]
fn html_is_self_contained_and_embeds_every_step() {
    let plan = slide_tumble_slide();
    let html = render::html(plan, &RenderSettings::default());
    for scheme in ["http://", "https://"] {
        assert!(!html.contains(scheme), "nothing loaded from the network");
    }
    for forbidden in ["<link", " src=", "@import", "url(http"] {
        assert!(
            !html.contains(forbidden),
            "no external resource: {forbidden}"
        );
    }
    let data = page_data(&html);
    let steps = data["plan"]["steps"].as_array().expect("steps");
    assert_eq!(steps.len(), plan.steps.len());
    let back: Plan = serde_json::from_value(data["plan"].clone()).expect("the plan reads back");
    assert_eq!(&back, plan);
    // Each step's picture is a well-formed SVG fragment with the object.
    let frames = data["frames"].as_array().expect("frames");
    assert_eq!(frames.len(), plan.steps.len());
    for frame in frames {
        let xml = format!(
            r#"<g xmlns="http://www.w3.org/2000/svg">{}</g>"#,
            frame.as_str().unwrap()
        );
        let doc = roxmltree::Document::parse(&xml).expect("a well-formed frame");
        assert_eq!(class_count(&doc, "object"), 1);
    }
    for id in [
        "play",
        "slider",
        "step-index",
        "step-kind",
        "step-state",
        "step-d",
        "forces",
    ] {
        assert!(
            html.contains(&format!(r#"id="{id}""#)),
            "the page has #{id}"
        );
    }
}

#[test]
fn html_data_cannot_close_its_script() {
    let mut plan = no_plan();
    plan.reason = Some("</script><script>alert(1)</script>".into());
    let html = render::html(&plan, &RenderSettings::default());
    assert_eq!(
        html.matches("</script>").count(),
        2,
        "the data and the code"
    );
    assert_eq!(
        page_data(&html)["plan"]["reason"],
        plan.reason.unwrap().as_str()
    );
}

/// The numbers of a `points` attribute, as pairs.
fn pairs(points: &str) -> Vec<(f64, f64)> {
    points
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').expect("x,y");
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

fn attr(node: roxmltree::Node, name: &str) -> f64 {
    node.attribute(name).expect(name).parse().expect("a number")
}

/// Whether pixel positions written with one decimal match `(x, y)`, computed
/// at a scale read from a width also written with one decimal.
fn near(a: (f64, f64), b: (f64, f64)) -> bool {
    (a.0 - b.0).abs() <= 0.15 && (a.1 - b.1).abs() <= 0.15
}

#[test]
fn figure_json_round_trips() {
    let plan = slide_tumble_slide();
    for figure in [
        render::figure(plan, &RenderSettings::default()),
        render::figure(&no_plan(), &RenderSettings::default()),
    ] {
        let back: Figure = serde_json::from_str(&figure.to_json()).expect("the figure reads back");
        assert_eq!(back, figure);
    }
    let figure = render::figure(plan, &RenderSettings::default());
    let json: serde_json::Value = serde_json::from_str(&figure.to_json()).unwrap();
    for key in [
        "title",
        "status",
        "heading",
        "bounds",
        "stride",
        "drawn",
        "force_scale",
        "colours",
        "captions",
        "environment",
        "poses",
        "finger_paths",
        "steps",
        "legend",
    ] {
        assert!(json.get(key).is_some(), "{key}");
    }
    assert_eq!(json["status"], "found");
    assert_eq!(json["legend"][0]["kind"], "state");
    assert_eq!(json["steps"][0]["kind"], "start");
}

#[test]
fn figure_decides_steps_bounds_colours_and_geometry() {
    let plan = slide_tumble_slide();
    let figure = render::figure(plan, &RenderSettings::default());
    let moves = plan.steps.len() - 1;
    assert_eq!(figure.stride, moves.div_ceil(render::STEPS_DRAWN));
    assert_eq!(figure.steps.len(), plan.steps.len());
    assert_eq!(figure.drawn.first(), Some(&0));
    assert_eq!(figure.drawn.last(), Some(&moves));
    assert_eq!(figure.opacity.len(), figure.drawn.len());
    let (lo, hi) = (figure.bounds.lo, figure.bounds.hi);
    let aspect = (hi[0] - lo[0]) / (hi[1] - lo[1]);
    assert!(
        (1.0 / 1.2 - 1e-9..=4.0 + 1e-9).contains(&aspect),
        "{aspect}"
    );
    let inside = |p: [f64; 2]| (lo[0]..=hi[0]).contains(&p[0]) && (lo[1]..=hi[1]).contains(&p[1]);
    for step in &figure.steps {
        assert!(step.outline.iter().all(|&p| inside(p)));
        for force in &step.forces {
            assert!(inside(force.to), "arrow tips are framed");
        }
    }
    // The largest force is drawn half as long as the object is wide.
    let longest = figure
        .steps
        .iter()
        .flat_map(|s| &s.forces)
        .map(|f| (f.to[0] - f.from[0]).hypot(f.to[1] - f.from[1]))
        .fold(0.0, f64::max);
    assert!((longest - figure.largest_force * figure.force_scale).abs() < 1e-9);
    // The floor, a half-plane, is clipped to the bounds.
    let floor = figure
        .environment
        .iter()
        .find(|s| s.kind == ShapeKind::HalfPlane)
        .expect("a half-plane");
    assert!(floor.polygon.len() >= 3 && floor.polygon.iter().all(|&p| inside(p)));
    assert!(floor.boundary.is_some_and(|[a, b]| inside(a) && inside(b)));
    // One colour per state, used by the steps in that state.
    assert_eq!(figure.colours.states.len(), plan.scene.state.len());
    for step in &figure.steps {
        let state = state_colour(&figure, &step.state);
        assert_eq!(step.colour.stroke, state.stroke);
        assert_eq!(step.colour.fill, state.fill);
    }
    let regrasps: Vec<_> = figure
        .steps
        .iter()
        .filter_map(|s| s.regrasp.as_ref())
        .collect();
    assert_eq!(regrasps.len(), 1);
    assert_eq!(regrasps[0].number, 1);
    assert!(matches!(
        figure.legend.last(),
        Some(LegendEntry::Scale { .. })
    ));
    // Without steps: start and goal only, no finger or force keys.
    let none = render::figure(&no_plan(), &RenderSettings::default());
    assert!(none.drawn.is_empty() && none.steps.is_empty());
    assert!(none.captions.steps.is_none());
    assert!(none.heading.starts_with("no_path: "));
    assert!(
        none.legend
            .iter()
            .all(|e| matches!(e, LegendEntry::State { .. }))
    );
}

#[test]
fn svg_draws_the_figure_steps_bounds_and_forces() {
    let plan = slide_tumble_slide();
    for stride in [None, Some(1), Some(4)] {
        let settings = RenderSettings {
            stride,
            title: None,
        };
        let figure = render::figure(plan, &settings);
        let svg = render::svg(plan, &settings);
        let doc = roxmltree::Document::parse(&svg).expect("the SVG is well-formed XML");

        // The overview: one outline per drawn step, in the figure's order and fade.
        let outlines: Vec<roxmltree::Node> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("outline"))
            .collect();
        let steps: Vec<usize> = outlines
            .iter()
            .map(|n| n.attribute("data-step").unwrap().parse().unwrap())
            .collect();
        assert_eq!(steps, figure.drawn, "stride {stride:?}");
        for (n, o) in outlines.iter().zip(&figure.opacity) {
            assert_eq!(n.attribute("opacity"), Some(format!("{o:.2}").as_str()));
        }

        // The panels show the figure's bounds: their clip has its aspect.
        let clip = doc
            .descendants()
            .find(|n| n.attribute("id") == Some("clip-panel"))
            .and_then(|n| n.first_element_child())
            .expect("the panel clip");
        let (w, h) = (attr(clip, "width"), attr(clip, "height"));
        let (lo, hi) = (figure.bounds.lo, figure.bounds.hi);
        let k = w / (hi[0] - lo[0]);
        assert!((h - (hi[1] - lo[1]) * k).abs() <= 0.051);
        let px = |p: [f64; 2]| ((p[0] - lo[0]) * k, (hi[1] - p[1]) * k);

        // One object per drawn step, at the figure's outline, with its force
        // arrows from the contact point to the figure's tip.
        let objects: Vec<roxmltree::Node> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("object"))
            .collect();
        assert_eq!(objects.len(), figure.drawn.len());
        for (object, step) in objects.iter().zip(figure.drawn_steps()) {
            let drawn = pairs(object.attribute("points").unwrap());
            assert_eq!(drawn.len(), step.outline.len());
            for (a, &b) in drawn.iter().zip(&step.outline) {
                assert!(near(*a, px(b)), "step {}: {a:?} vs {:?}", step.index, px(b));
            }
            assert_eq!(object.attribute("fill"), Some(step.colour.fill.as_str()));
            let arrows: Vec<((f64, f64), (f64, f64))> = object
                .parent()
                .unwrap()
                .children()
                .filter(|n| n.attribute("class") == Some("force"))
                .map(|g| {
                    let line = g.first_element_child().unwrap();
                    let head = line.next_sibling_element().unwrap();
                    let tip = pairs(head.attribute("points").unwrap())[0];
                    ((attr(line, "x1"), attr(line, "y1")), tip)
                })
                .collect();
            let expected: Vec<_> = step
                .forces
                .iter()
                .map(|f| (px(f.from), px(f.to)))
                .filter(|(a, b)| (b.0 - a.0).hypot(b.1 - a.1) >= 1.0)
                .collect();
            assert_eq!(arrows.len(), expected.len(), "step {}", step.index);
            for ((a, b), (c, d)) in arrows.iter().zip(&expected) {
                assert!(
                    near(*a, *c) && near(*b, *d),
                    "step {}: {a:?} {b:?} vs {c:?} {d:?}",
                    step.index
                );
            }
        }
        let Some(LegendEntry::Scale { label, .. }) = figure.legend.last() else {
            panic!("a scale key");
        };
        assert!(text(&doc).contains(label.as_str()));
    }
}

#[test]
fn a_sliding_step_draws_its_forces_during_motion_and_says_so() {
    use gm_core::render::ForcesShown;
    let plan = slide_tumble_slide();
    let fig = Figure::new(plan, &RenderSettings::default());
    let scale = fig.force_scale;
    let mut moving = 0;
    for (f, s) in fig.steps.iter().zip(&plan.steps) {
        // The arrows are the forces of the report they claim to show.
        let contacts = match f.forces_shown {
            ForcesShown::Motion => {
                moving += 1;
                assert_eq!(s.kind, StepKind::Displace);
                assert!(f.caption.contains("(moving)"), "{}", f.caption);
                let m = s.motion.as_ref().unwrap();
                // Motion is shown only where it differs from the static forces.
                assert!(m.contacts.iter().zip(&s.stability.contacts).any(|(a, b)| {
                    a.mode != b.mode || (a.force.unwrap()[0] - b.force.unwrap()[0]).abs() > 1e-9
                }));
                &m.contacts
            }
            ForcesShown::Static => {
                assert!(!f.caption.contains("(moving)"));
                &s.stability.contacts
            }
        };
        assert_eq!(f.forces.len(), contacts.len());
        for (arrow, c) in f.forces.iter().zip(contacts) {
            let force = c.force.unwrap();
            assert!((arrow.to[0] - arrow.from[0] - force[0] * scale).abs() < 1e-9);
            assert!((arrow.to[1] - arrow.from[1] - force[1] * scale).abs() < 1e-9);
        }
    }
    // The box slides on the floor before and after the tumble: those steps
    // draw their push, and the legend says what the marked steps show.
    assert!(
        moving > 0,
        "no sliding step is drawn with its forces during motion"
    );
    assert!(fig.headline.iter().any(|l| l.contains("(moving)")));
    let svg = render::svg(plan, &RenderSettings::default());
    assert!(svg.contains("(moving)"));
    let html = render::html(plan, &RenderSettings::default());
    assert!(html.contains(r#"id="forces-title""#));
}

#[test]
fn non_convex_outlines_are_drawn_as_they_are_not_as_their_hulls() {
    let scene = Scene::from_toml_file_with(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/u-channel.toml"),
        &[],
    )
    .unwrap();
    let plan = gm_core::planner::plan(&scene, &PlanSettings::default(), &Silent).unwrap();
    assert_eq!(plan.status, PlanStatus::Found, "{:?}", plan.reason);
    let svg = render::svg(&plan, &RenderSettings::default());
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let area = |p: &[(f64, f64)]| {
        (0..p.len())
            .map(|i| {
                let (a, b) = (p[i], p[(i + 1) % p.len()]);
                a.0 * b.1 - a.1 * b.0
            })
            .sum::<f64>()
            / 2.0
    };
    let mut upright = 0;
    for node in doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("object"))
    {
        let p = pairs(node.attribute("points").unwrap());
        // All eight vertices, the reflex ones too; y points down on screen,
        // so the counter-clockwise outline turns clockwise there.
        assert_eq!(p.len(), 8);
        assert!(area(&p) < 0.0);
        let (xs, ys): (Vec<f64>, Vec<f64>) = p.iter().copied().unzip();
        let span = |v: &[f64]| {
            v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
        };
        // Standing upright, the channel fills 1.44 of its 2 x 1.2 box: its
        // hull would fill all of it.
        if (p[0].1 - p[1].1).abs() < 0.05 && (p[1].0 - p[2].0).abs() < 0.05 {
            upright += 1;
            let ratio = -area(&p) / (span(&xs) * span(&ys));
            assert!((ratio - 0.6).abs() < 0.02, "{ratio}");
        }
    }
    assert!(upright > 0);
    // The ground polygon, with its reflex vertex, as given.
    let ground = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polygon" && n.attribute("fill") == Some("url(#hatch)"))
        .map(|n| pairs(n.attribute("points").unwrap()))
        .next()
        .unwrap();
    assert_eq!(ground.len(), 6);
    // The HTML page draws from the same figure data: the object's eight
    // vertices, and the ground's six.
    let html = render::html(&plan, &RenderSettings::default());
    let data = page_data(&html);
    let vertices = data["plan"]["scene"]["object"]["vertices"]
        .as_array()
        .unwrap();
    assert_eq!(vertices.len(), 8);
}

/// examples/tumbling.toml planned at `mu_env` (TOML: a number or an interval).
fn tumbling(mu_env: &str) -> Plan {
    let scene = Scene::from_toml_file_with(
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/tumbling.toml"),
        &[("friction.environment".to_string(), mu_env.to_string())],
    )
    .expect("the example loads");
    let plan =
        gm_core::planner::plan(&scene, &PlanSettings::default(), &Silent).expect("planning runs");
    assert_eq!(plan.status, PlanStatus::Found, "{:?}", plan.reason);
    plan
}

#[test]
fn a_certificate_is_drawn_when_the_plan_has_one_and_only_then() {
    let settings = RenderSettings::default();
    // Planned over μ_env [0.4, 0.5]: every step holds over the box.
    let boxed = tumbling("[0.4, 0.5]");
    let cert = boxed.summary.certificate.as_ref().expect("a box gives one");
    assert!(cert.holds && cert.mu_environment_range.is_some());
    let svg = render::svg(&boxed, &settings);
    assert!(
        svg.contains("certificate: holds over μ_env [0.4, 0.5]"),
        "no headline"
    );
    let fig = render::figure(&boxed, &settings);
    let panels = svg.matches("box: holds, worst d ").count();
    assert!(panels > 0 && panels >= fig.steps.len().min(1));
    assert!(!svg.contains("box: FAILS"));
    // Each step's text is its own certificate: the worst d and where.
    for s in &fig.steps {
        let r = boxed.steps[s.index].robust.as_ref().unwrap();
        let [head, at] = s.robust.clone().expect("each step has one");
        assert!(
            head.contains(
                &format!("{:.4}", r.d_worst.unwrap())
                    .trim_end_matches('0')
                    .to_string()
            )
        );
        assert!(at.contains("μ_env 0.4"), "{at}");
    }
    let html = render::html(&boxed, &settings);
    assert!(html.contains(r#"id="step-robust""#) && html.contains("certificate: holds"));
    assert!(html.contains(r#""robust":{"#));

    // No box: neither picture says anything of one.
    let plain = slide_tumble_slide();
    assert!(plain.summary.certificate.is_none());
    let svg = render::svg(plain, &settings);
    assert!(!svg.contains("certificate:") && !svg.contains("box: "));
    let html = render::html(plain, &settings);
    assert!(!html.contains(r#"id="step-robust""#) && !html.contains("certificate:"));
    assert!(!html.contains(r#""robust":"#));

    // The μ 0.5 plan certified over [0.2, 0.5] fails on some steps, drawn
    // as failing, at the low end.
    let mut plan = tumbling("0.5");
    let o = [("friction.environment".to_string(), "[0.2, 0.5]".to_string())];
    let mut cert = gm_core::certify::certify_plan(&plan, &o, &plan.stats.solver).unwrap();
    assert!(!cert.holds);
    for (s, r) in plan.steps.iter_mut().zip(std::mem::take(&mut cert.steps)) {
        s.robust = Some(r);
    }
    plan.summary.certificate = Some(cert);
    let svg = render::svg(
        &plan,
        &RenderSettings {
            stride: Some(1),
            ..settings.clone()
        },
    );
    assert!(svg.contains("certificate: fails over μ_env [0.2, 0.5]"));
    assert!(svg.contains("box: FAILS, worst d ") && svg.contains("at μ_env 0.2,"));
}
