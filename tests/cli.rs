//! The `gm` binary: exit codes, messages and JSON output.

use std::process::Command;

fn gm(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gm"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .expect("gm runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn temp(name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("gm-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name).display().to_string()
}

#[test]
fn check_prints_each_state() {
    let (code, out, _) = gm(&["check", "examples/slide-tumble-slide.toml"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("state pivot: 2 DOF")
            && out.contains("31 lattice points x 2304 finger placements"),
        "{out}"
    );
    assert!(out.contains("total: 122112 candidates"));
}

#[test]
fn a_bad_scene_exits_2_naming_file_and_field() {
    let path = temp("bad.toml");
    std::fs::write(
        &path,
        include_str!("../examples/tumbling.toml").replace("radius = 1.0", "radius = -1.0"),
    )
    .unwrap();
    let (code, _, err) = gm(&["check", &path]);
    assert_eq!(code, 2);
    assert!(
        err.contains(&path) && err.contains("fingers.radius: must be positive"),
        "{err}"
    );
    let (code, _, err) = gm(&["plan", "examples/nothere.toml"]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn stability_json_has_every_field() {
    let (code, out, err) = gm(&[
        "stability",
        "examples/tumbling.toml",
        "--state",
        "pivot",
        "--coords",
        "theta=-30",
        "--fingers",
        "10.5,9",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "stable");
    assert!(v["d"].as_f64().unwrap() > 0.0);
    assert_eq!(v["pose"][2], -30.0);
    assert_eq!(v["contacts"].as_array().unwrap().len(), 3);
    for key in ["kind", "point", "normal", "mu", "fmax", "mode", "force"] {
        assert!(v["contacts"][0].get(key).is_some(), "{key}");
    }
    assert_eq!(v["fingers"][0]["u"], 10.5);
    // Bad arguments are bad input.
    let (code, _, err) = gm(&[
        "stability",
        "examples/tumbling.toml",
        "--state",
        "pivot",
        "--coords",
        "phi=1",
        "--fingers",
        "1,2",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("unknown coordinate `phi`"), "{err}");
    let (code, _, err) = gm(&[
        "stability",
        "examples/tumbling.toml",
        "--state",
        "flat",
        "--fingers",
        "1",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("no state named `flat`"), "{err}");
}

#[test]
fn plan_exit_codes_tell_the_outcomes_apart() {
    let out = temp("plan.json");
    let (code, stdout, err) = gm(&["plan", "examples/tumbling.toml", "--out", &out, "--quiet"]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("status: found"));
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(plan["status"], "found");
    assert_eq!(plan["steps"][0]["kind"], "start");
    for (set, code_expected, status) in [
        ("start.pose=[0.0, 1.5, 0.0]", 3, "invalid_start"),
        ("goal.pose=[3.0, 2.0, -91.0]", 4, "invalid_goal"),
        ("friction.environment=0.2", 5, "no_path"),
    ] {
        let (code, stdout, err) = gm(&["plan", "examples/tumbling.toml", "--set", set, "--quiet"]);
        assert_eq!(code, code_expected, "{set}: {err}");
        assert!(stdout.contains(&format!("status: {status}")), "{stdout}");
        assert!(stdout.contains("reason: "), "{stdout}");
    }
}

#[test]
fn render_draws_a_saved_plan_and_rejects_a_bad_one() {
    let plan = temp("render-plan.json");
    let (code, _, err) = gm(&["plan", "examples/tumbling.toml", "--out", &plan, "-q"]);
    assert_eq!(code, 0, "{err}");
    let (svg, html) = (temp("plan.svg"), temp("plan.html"));
    let (code, _, err) = gm(&["render", &plan, "--svg", &svg, "--html", &html]);
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::read_to_string(&svg).unwrap().starts_with("<svg")
            || std::fs::read_to_string(&svg).unwrap().starts_with("<?xml")
    );
    assert!(std::fs::read_to_string(&html).unwrap().contains("<html"));
    let junk = temp("junk.json");
    std::fs::write(&junk, "{\"status\": 3}").unwrap();
    let (code, _, err) = gm(&["render", &junk, "--svg", &svg]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn failing_to_write_an_output_file_exits_1() {
    let missing = "/nonexistent-dir/x.json";
    let (code, _, err) = gm(&["plan", "examples/tumbling.toml", "--out", missing, "-q"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains(missing), "{err}");
    let plan = temp("write-plan.json");
    let (code, _, err) = gm(&["plan", "examples/tumbling.toml", "--out", &plan, "-q"]);
    assert_eq!(code, 0, "{err}");
    for flag in ["--svg", "--html", "--figure"] {
        let (code, _, err) = gm(&["render", &plan, flag, missing]);
        assert_eq!(code, 1, "{flag}: {err}");
    }
    // A missing input is still bad input.
    let (code, _, err) = gm(&["render", "/nonexistent-dir/plan.json", "--svg", missing]);
    assert_eq!(code, 2, "{err}");
    let (code, out, _) = gm(&["--help"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("1 failure (e.g. an output file could not be written)"),
        "{out}"
    );
}

#[test]
fn render_writes_the_figure_data() {
    let plan = temp("figure-plan.json");
    let (code, _, err) = gm(&["plan", "examples/tumbling.toml", "--out", &plan, "-q"]);
    assert_eq!(code, 0, "{err}");
    let figure = temp("figure.json");
    let (code, out, err) = gm(&["render", &plan, "--figure", &figure, "--stride", "4"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("wrote"), "{out}");
    let fig: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&figure).unwrap()).unwrap();
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    assert_eq!(fig["stride"], 4);
    assert_eq!(fig["title"], "figure-plan.json");
    let steps = plan["steps"].as_array().unwrap().len();
    assert_eq!(fig["steps"].as_array().unwrap().len(), steps);
    let drawn: Vec<u64> = fig["drawn"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i.as_u64().unwrap())
        .collect();
    assert_eq!(drawn.first(), Some(&0));
    assert_eq!(drawn.last(), Some(&(steps as u64 - 1)));
    assert!(fig["force_scale"].as_f64().unwrap() > 0.0);
    for key in ["lo", "hi"] {
        assert_eq!(fig["bounds"][key].as_array().unwrap().len(), 2);
    }
    let (code, _, err) = gm(&["render", "--help"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = gm(&["render", &temp("figure-plan.json")]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--figure"), "{err}");
}
