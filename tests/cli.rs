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

/// Runs `gm` and fails if it has not finished in a minute (then kills it): a
/// guard against blocking forever, not a measure of speed.
fn gm_guarded(args: &[&str]) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gm"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("gm runs");
    for _ in 0..600 {
        if child.try_wait().unwrap().is_some() {
            let out = child.wait_with_output().unwrap();
            return (
                out.status.code().unwrap_or(-1),
                String::from_utf8_lossy(&out.stdout).into_owned(),
                String::from_utf8_lossy(&out.stderr).into_owned(),
            );
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    child.kill().unwrap();
    panic!("gm {args:?} blocked");
}

#[test]
fn a_tiny_spacing_or_a_huge_lattice_is_refused_with_exit_2() {
    for spacing in ["1e-9", "1e-7"] {
        let set = format!("fingers.spacing={spacing}");
        for cmd in ["check", "plan"] {
            let (code, _, err) = gm_guarded(&[cmd, "examples/tumbling.toml", "--set", &set]);
            assert_eq!(code, 2, "{err}");
            assert!(
                err.contains("examples/tumbling.toml: fingers.spacing:")
                    && err.contains("more than the 65536 the planner can index"),
                "{err}"
            );
        }
    }
    let (code, out, err) = gm_guarded(&[
        "check",
        "examples/tumbling.toml",
        "--set",
        "fingers.spacing=0.001",
        "--set",
        "planner.max_candidates=1000000000000",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(out.contains("total: 4464000000 candidates"), "{out}");
    assert!(
        err.contains("planner.max_memory: sampling the 4464000000 candidates"),
        "{err}"
    );
    let (code, out, err) = gm(&["check", "examples/tumbling.toml"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("memory: at most ") && out.contains("budget 4.0 GiB"),
        "{out}"
    );
}

#[cfg(unix)]
#[test]
fn special_files_are_refused_at_once() {
    let fifo = temp("scene.fifo");
    let _ = std::fs::remove_file(&fifo);
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let (code, _, err) = gm_guarded(&["check", &fifo]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("is a FIFO (named pipe), not a regular file"),
        "{err}"
    );
    let svg = temp("fifo.svg");
    let (code, _, err) = gm_guarded(&["render", &fifo, "--svg", &svg]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("FIFO"), "{err}");
    std::fs::remove_file(&fifo).unwrap();
    let (code, _, err) = gm_guarded(&["plan", "/dev/zero"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("/dev/zero: is a character device"), "{err}");
}

#[test]
fn duplicate_coordinates_and_override_errors_are_named() {
    let (code, _, err) = gm(&[
        "stability",
        "examples/tumbling.toml",
        "--state",
        "pivot",
        "--coords",
        "theta=-30,theta=-60",
        "--fingers",
        "10.5,9",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--coords: `theta` is given twice"), "{err}");
    let (code, _, err) = gm(&[
        "check",
        "examples/tumbling.toml",
        "--set",
        "fingers.count=\"two\"",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("examples/tumbling.toml: fingers.count: invalid type")
            && err.contains("(set by --set fingers.count=\"two\")"),
        "{err}"
    );
    // A name with an escape sequence is escaped in the message.
    let (code, _, err) = gm(&[
        "stability",
        "examples/tumbling.toml",
        "--state",
        "\u{1b}[2J",
        "--fingers",
        "10.5,9",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(!err.trim_end().chars().any(char::is_control), "{err:?}");
}

#[test]
fn render_refuses_an_inconsistent_plan_and_never_writes_nan() {
    let plan = temp("checked-plan.json");
    let (code, _, err) = gm(&["plan", "examples/tumbling.toml", "--out", &plan, "-q"]);
    assert_eq!(code, 0, "{err}");
    let svg = temp("checked.svg");
    let (code, _, err) = gm(&["render", &plan, "--svg", &svg]);
    assert_eq!(code, 0, "{err}");
    let drawn = std::fs::read_to_string(&svg).unwrap();
    assert!(
        !drawn.contains("NaN") && !drawn.contains("inf"),
        "an SVG with NaN"
    );
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    type Spoil = fn(&mut serde_json::Value);
    let cases: [(&str, Spoil); 3] = [
        ("steps[1].fingers: 3 fingers, but the scene has 2", |p| {
            let f = p["steps"][1]["fingers"][0].clone();
            p["steps"][1]["fingers"].as_array_mut().unwrap().push(f);
        }),
        ("scene.fingers.count: between 1 and 8 fingers", |p| {
            p["scene"]["fingers"]["count"] = serde_json::json!(0);
        }),
        ("steps[2].centroid: 1e300 is larger", |p| {
            p["steps"][2]["centroid"][1] = serde_json::json!(1e300);
        }),
    ];
    for (reason, spoil) in cases {
        let mut bad = good.clone();
        spoil(&mut bad);
        let path = temp("spoilt-plan.json");
        std::fs::write(&path, bad.to_string()).unwrap();
        let _ = std::fs::remove_file(&svg);
        let (code, _, err) = gm(&["render", &path, "--svg", &svg]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(reason), "`{err}` lacks `{reason}`");
        assert!(!std::path::Path::new(&svg).exists(), "drew a refused plan");
    }
}
