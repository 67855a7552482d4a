//! End to end: plan a coarse slide-tumble-slide scene, draw it as SVG and
//! HTML, and check what the pictures contain.

use std::sync::OnceLock;

use gm_core::plan::StepKind;
use gm_core::progress::Silent;
use gm_core::render::{self, RenderSettings};
use gm_core::{Plan, PlanSettings, PlanStatus, Scene};

/// examples/slide-tumble-slide.toml on a coarse lattice: found, one regrasp,
/// two transitions, in a second or two.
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
