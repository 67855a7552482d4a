//! The `gm` binary: exit codes, messages and JSON output.

use std::process::Command;

#[path = "common/scene.rs"]
mod scene_toml;

use scene_toml::SceneToml;

/// What a run of `gm` gave: its arguments, exit code, stdout and stderr.
struct Run {
    args: Vec<String>,
    code: i32,
    out: String,
    err: String,
}

impl Run {
    fn new(args: &[&str], out: std::process::Output) -> Run {
        Run {
            args: args.iter().map(|a| a.to_string()).collect(),
            code: out.status.code().unwrap_or(-1),
            out: String::from_utf8_lossy(&out.stdout).into_owned(),
            err: String::from_utf8_lossy(&out.stderr).into_owned(),
        }
    }

    /// Fails, showing the run, unless `gm` exited with `code`.
    #[track_caller]
    fn expect_exit(self, code: i32) -> Run {
        assert_eq!(
            self.code, code,
            "gm {:?}\nstdout: {}\nstderr: {}",
            self.args, self.out, self.err
        );
        self
    }

    /// Fails, showing stderr, unless it holds every one of `parts`.
    #[track_caller]
    fn stderr_contains(self, parts: &[&str]) -> Run {
        for part in parts {
            assert!(self.err.contains(part), "`{part}` not in: {}", self.err);
        }
        self
    }

    /// Fails, showing stdout, unless it holds every one of `parts`.
    #[track_caller]
    fn stdout_contains(self, parts: &[&str]) -> Run {
        for part in parts {
            assert!(self.out.contains(part), "`{part}` not in: {}", self.out);
        }
        self
    }

    fn stdout(&self) -> &str {
        &self.out
    }
}

/// Runs `gm` with `args` from the workspace root.
fn gm(args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_gm"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .expect("gm runs");
    Run::new(args, out)
}

fn temp(name: &str) -> String {
    let dir = std::env::temp_dir().join(format!("gm-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name).display().to_string()
}

#[test]
fn check_prints_each_state() {
    let Run { out, .. } = gm(&["check", "examples/slide-tumble-slide.toml"]).expect_exit(0);
    // The pivot state: θ and slide are the contact state's two freedoms; only
    // θ is sampled (slide is held at 2).
    assert!(
        out.contains("state pivot: 2 DOF of the contact state, 1 sampled on the lattice")
            && out.contains("state lying: 1 DOF of the contact state, 1 sampled on the lattice")
            && out.contains("31 lattice points x 3600 finger placements"),
        "{out}"
    );
    // 60 finger cells: 3600 placements per pose; 9 + 31 + 13 lattice points.
    assert!(out.contains("total: 190800 candidates"), "{out}");
    assert!(!out.contains("warning"), "{out}");
    // The two freedoms, both sampled.
    gm(&[
        "check",
        "examples/tumbling.toml",
        "--set",
        "state.pivot.slide={ from = 1.0, to = 2.0, step = 0.5 }",
    ])
    .expect_exit(0)
    .stdout_contains(&["state pivot: 2 DOF of the contact state, 2 sampled on the lattice"]);
}

#[test]
fn check_draws_the_scene_and_warns_of_a_lattice_over_the_budget() {
    let svg = temp("check.svg");
    let Run { out, .. } = gm(&[
        "check",
        "examples/slide-tumble-slide.toml",
        "--svg",
        &svg,
        "--set",
        "planner.max_candidates=190799",
    ])
    .expect_exit(0);
    assert!(
        out.contains(
            "warning: the lattice has 190800 candidates, more than planner.max_candidates = 190799"
        ),
        "{out}"
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    // Start and goal, and each state's outline at both ends of its range.
    assert_eq!(
        text.matches(r#"class="extra-outline""#).count(),
        6,
        "{text}"
    );
    for label in [
        "lying slide -6",
        "lying slide -2",
        "pivot theta 0",
        "pivot theta -90",
        "standing slide 2",
        "standing slide 8",
        ">start<",
        ">goal<",
    ] {
        assert!(text.contains(label), "{label}");
    }
    assert!(text.contains("gm plan --graph eager` will refuse it"));
    // The budget itself is not over it.
    let Run { out, .. } = gm(&[
        "check",
        "examples/slide-tumble-slide.toml",
        "--set",
        "planner.max_candidates=190800",
    ])
    .expect_exit(0);
    assert!(!out.contains("warning"), "{out}");
    // The eager graph refuses what `gm check` warned of; the lazy search
    // evaluates far fewer finger sets and plans.
    gm(&[
        "plan",
        "examples/slide-tumble-slide.toml",
        "--set",
        "planner.max_candidates=190799",
        "--graph",
        "eager",
        "-q",
    ])
    .expect_exit(2)
    .stderr_contains(&["planner.max_candidates"]);
    gm(&[
        "plan",
        "examples/slide-tumble-slide.toml",
        "--set",
        "planner.max_candidates=190799",
        "-q",
    ])
    .expect_exit(0);
}

#[test]
fn the_summary_counts_transitions_per_pair_of_states() {
    let out_file = temp("transitions.json");
    // The eager graph holds every transition arc; the lazy one counts those
    // the search relaxed.
    let Run { out, .. } = gm(&[
        "plan",
        "examples/slide-tumble-slide.toml",
        "--graph",
        "eager",
        "--out",
        &out_file,
        "-q",
    ])
    .expect_exit(0);
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_file).unwrap()).unwrap();
    let pairs = plan["stats"]["transitions"].as_array().unwrap();
    let total: u64 = pairs.iter().map(|p| p["count"].as_u64().unwrap()).sum();
    assert_eq!(total, plan["stats"]["arcs"]["transition"].as_u64().unwrap());
    // Lying and standing share no configuration; the others join both ways
    // with equal counts.
    let count = |from: &str, to: &str| {
        pairs
            .iter()
            .find(|p| p["from"] == from && p["to"] == to)
            .map(|p| p["count"].as_u64().unwrap())
    };
    assert_eq!(count("lying", "standing"), None);
    assert_eq!(count("lying", "pivot"), count("pivot", "lying"));
    assert_eq!(count("standing", "pivot"), count("pivot", "standing"));
    assert!(count("lying", "pivot").unwrap() > 0);
    assert!(count("pivot", "standing").unwrap() > 0);
    let line = format!(
        "transitions: lying -> pivot {}, pivot -> lying {}, pivot -> standing {}, standing -> pivot {}",
        count("lying", "pivot").unwrap(),
        count("pivot", "lying").unwrap(),
        count("pivot", "standing").unwrap(),
        count("standing", "pivot").unwrap()
    );
    assert!(out.contains(&line), "{out}");
}

#[test]
fn a_velocity_that_breaks_or_penetrates_a_contact_is_refused() {
    let query = |velocity: &str| {
        gm(&[
            "stability",
            "examples/tumbling.toml",
            "--state",
            "pivot",
            "--coords",
            "theta=-30",
            "--fingers",
            "7.5,10.5",
            "--velocity",
            velocity,
        ])
    };
    // Straight down drives the pivot corner into the floor.
    query("0,-1,0").expect_exit(2).stderr_contains(&[
        "--velocity",
        "contact 0 (object vertex 1 on `floor`)",
        "into its environment edge",
    ]);
    // Straight up lifts it off.
    query("0,1,0")
        .expect_exit(2)
        .stderr_contains(&["contact 0 (object vertex 1 on `floor`)", "would break"]);
    // Turning about the origin at θ = -30° moves the corner off the floor line.
    query("0,0,1").expect_exit(2);
    // Sliding along the floor, or turning about the corner, keeps the contact:
    // v = ω × (o - c) with the corner c at (2, 0) and the origin o at
    // c - R(-30°) (2, -1) = (0.767949, 1.866025) gives
    // v = ω (-1.866025, -1.232051) per radian.
    let floor = |out: &str| {
        out.lines()
            .find(|l| l.contains("floor"))
            .unwrap()
            .to_string()
    };
    let Run { out, .. } = query("1,0,0").expect_exit(0);
    assert!(floor(&out).contains("slide"), "{out}");
    let w = 1f64.to_radians();
    let Run { out, .. } = query(&format!(
        "{},{},1",
        -1.8660254037844386 * w,
        -1.2320508075688772 * w
    ))
    .expect_exit(0);
    assert!(floor(&out).contains("stick"), "{out}");
}

#[test]
fn stability_takes_any_value_of_a_fixed_coordinate() {
    // The pivot state holds slide at 2; a query may put the corner elsewhere,
    // which moves the object by the difference.
    let at = |coords: &str| {
        let Run { out, .. } = gm(&[
            "stability",
            "examples/tumbling.toml",
            "--state",
            "pivot",
            "--coords",
            coords,
            "--fingers",
            "7.5,10.5",
            "--json",
        ])
        .expect_exit(0);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        (v["pose"][0].as_f64().unwrap(), v["d"].as_f64().unwrap())
    };
    let (x2, d2) = at("theta=-30");
    let (x_same, d_same) = at("theta=-30,slide=2");
    let (x1, d1) = at("theta=-30,slide=1.25");
    assert_eq!((x2, d2), (x_same, d_same));
    assert!((x2 - x1 - 0.75).abs() < 1e-12, "{x2} {x1}");
    // On a flat floor the statics do not depend on where the corner is.
    assert!((d2 - d1).abs() < 1e-9, "{d2} {d1}");
    // A coordinate the contacts fix is still refused.
    gm(&[
        "stability",
        "examples/slide-tumble-slide.toml",
        "--state",
        "lying",
        "--coords",
        "theta=3,slide=-4",
        "--fingers",
        "7.5",
    ])
    .expect_exit(2)
    .stderr_contains(&["the contacts fix `theta` at 0: omit it"]);
}

#[test]
fn overrides_address_a_state_by_name_or_index() {
    let check = |set: &str| gm(&["check", "examples/slide-tumble-slide.toml", "--set", set]);
    let Run { out: by_name, .. } =
        check("state.pivot.theta={ from = 0.0, to = -90.0, step = -9.0 }").expect_exit(0);
    let Run { out: by_index, .. } =
        check("state.1.theta={ from = 0.0, to = -90.0, step = -9.0 }").expect_exit(0);
    assert_eq!(by_name, by_index);
    assert!(
        by_name.contains("theta 11 values from 0 to -90"),
        "{by_name}"
    );
    check("state.tipping.slide=1")
        .expect_exit(2)
        .stderr_contains(&["state.tipping.slide"]);
}

#[test]
fn a_bad_scene_exits_2_naming_file_and_field() {
    let path = temp("bad.toml");
    std::fs::write(
        &path,
        include_str!("../examples/tumbling.toml").replace("radius = 1.0", "radius = -1.0"),
    )
    .unwrap();
    let Run { err, .. } = gm(&["check", &path]).expect_exit(2);
    assert!(
        err.contains(&path) && err.contains("fingers.radius: must be positive"),
        "{err}"
    );
    gm(&["plan", "examples/nothere.toml"]).expect_exit(2);
}

#[test]
fn stability_json_has_every_field() {
    let Run { out, .. } = gm(&[
        "stability",
        "examples/tumbling.toml",
        "--state",
        "pivot",
        "--coords",
        "theta=-30",
        "--fingers",
        "10.5,9",
        "--json",
    ])
    .expect_exit(0);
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
    gm(&[
        "stability",
        "examples/tumbling.toml",
        "--state",
        "pivot",
        "--coords",
        "phi=1",
        "--fingers",
        "1,2",
    ])
    .expect_exit(2)
    .stderr_contains(&["unknown coordinate `phi`"]);
    gm(&[
        "stability",
        "examples/tumbling.toml",
        "--state",
        "flat",
        "--fingers",
        "1",
    ])
    .expect_exit(2)
    .stderr_contains(&["no state named `flat`"]);
}

#[test]
fn plan_exit_codes_tell_the_outcomes_apart() {
    let out = temp("plan.json");
    let Run { out: stdout, .. } =
        gm(&["plan", "examples/tumbling.toml", "--out", &out, "--quiet"]).expect_exit(0);
    assert!(stdout.contains("status: found"));
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(plan["status"], "found");
    assert_eq!(plan["steps"][0]["kind"], "start");
    for (sets, code_expected, status) in [
        (&["start.pose=[0.0, 1.5, 0.0]"][..], 3, "invalid_start"),
        (&["goal.pose=[3.0, 2.0, -91.0]"], 4, "invalid_goal"),
        // Slippery, on the coarser finger lattice.
        (
            &["friction.environment=0.2", "fingers.spacing=0.25"],
            5,
            "no_path",
        ),
    ] {
        let mut args = vec!["plan", "examples/tumbling.toml", "--quiet"];
        for set in sets {
            args.extend(["--set", set]);
        }
        gm(&args)
            .expect_exit(code_expected)
            .stdout_contains(&[&format!("status: {status}"), "reason: "]);
    }
}

#[test]
fn render_draws_a_saved_plan_and_rejects_a_bad_one() {
    let plan = temp("render-plan.json");
    gm(&["plan", "examples/tumbling.toml", "--out", &plan, "-q"]).expect_exit(0);
    let (svg, html) = (temp("plan.svg"), temp("plan.html"));
    gm(&["render", &plan, "--svg", &svg, "--html", &html]).expect_exit(0);
    assert!(
        std::fs::read_to_string(&svg).unwrap().starts_with("<svg")
            || std::fs::read_to_string(&svg).unwrap().starts_with("<?xml")
    );
    assert!(std::fs::read_to_string(&html).unwrap().contains("<html"));
    let junk = temp("junk.json");
    std::fs::write(&junk, "{\"status\": 3}").unwrap();
    gm(&["render", &junk, "--svg", &svg]).expect_exit(2);
}

#[test]
fn failing_to_write_an_output_file_exits_1() {
    let missing = "/nonexistent-dir/x.json";
    let Run { err, .. } =
        gm(&["plan", "examples/tumbling.toml", "--out", missing, "-q"]).expect_exit(1);
    assert!(err.contains(missing), "{err}");
    let plan = temp("write-plan.json");
    gm(&["plan", "examples/tumbling.toml", "--out", &plan, "-q"]).expect_exit(0);
    for flag in ["--svg", "--html", "--figure"] {
        gm(&["render", &plan, flag, missing]).expect_exit(1);
    }
    // A missing input is still bad input.
    gm(&["render", "/nonexistent-dir/plan.json", "--svg", missing]).expect_exit(2);
    gm(&["--help"])
        .expect_exit(0)
        .stdout_contains(&["1 failure (e.g. an output file could not be written)"]);
}

#[test]
fn render_writes_the_figure_data() {
    let plan = temp("figure-plan.json");
    gm(&["plan", "examples/tumbling.toml", "--out", &plan, "-q"]).expect_exit(0);
    let figure = temp("figure.json");
    gm(&["render", &plan, "--figure", &figure, "--stride", "4"])
        .expect_exit(0)
        .stdout_contains(&["wrote"]);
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
    gm(&["render", "--help"]).expect_exit(0);
    gm(&["render", &temp("figure-plan.json")])
        .expect_exit(2)
        .stderr_contains(&["--figure"]);
}

/// Runs `gm` and fails if it has not finished in a minute (then kills it): a
/// guard against blocking forever, not a measure of speed.
fn gm_guarded(args: &[&str]) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gm"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("gm runs");
    for _ in 0..600 {
        if child.try_wait().unwrap().is_some() {
            return Run::new(args, child.wait_with_output().unwrap());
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
            gm_guarded(&[cmd, "examples/tumbling.toml", "--set", &set])
                .expect_exit(2)
                .stderr_contains(&[
                    "examples/tumbling.toml: fingers.spacing:",
                    "more than the 65536 the planner can index",
                ]);
        }
    }
    gm_guarded(&[
        "check",
        "examples/tumbling.toml",
        "--set",
        "fingers.spacing=0.001",
        "--set",
        "planner.max_candidates=1000000000000",
    ])
    .expect_exit(2)
    .stdout_contains(&["total: 4464000000 candidates"])
    .stderr_contains(&["planner.max_memory: sampling the 4464000000 candidates"]);
    gm(&["check", "examples/tumbling.toml"])
        .expect_exit(0)
        .stdout_contains(&["memory: at most ", "budget 4.0 GiB"]);
    // A search that reaches the budget part way stops with its own status
    // and exit code, and says where.
    let out = std::env::temp_dir().join(format!("gm-over-budget-{}.json", std::process::id()));
    gm(&[
        "plan",
        "examples/step.toml",
        "--set",
        "planner.max_memory=20000000",
        "--out",
        out.to_str().unwrap(),
    ])
    .expect_exit(8)
    .stdout_contains(&[
        "status: over_budget",
        "in the attempt k = 8 over 8 of 44 states: planner.max_memory: the search holds",
        "attempts: k = 8: 8 states, over_budget",
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("\"status\": \"over_budget\""), "{text}");
    let _ = std::fs::remove_file(&out);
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
    gm_guarded(&["check", &fifo])
        .expect_exit(2)
        .stderr_contains(&["is a FIFO (named pipe), not a regular file"]);
    let svg = temp("fifo.svg");
    gm_guarded(&["render", &fifo, "--svg", &svg])
        .expect_exit(2)
        .stderr_contains(&["FIFO"]);
    std::fs::remove_file(&fifo).unwrap();
    gm_guarded(&["plan", "/dev/zero"])
        .expect_exit(2)
        .stderr_contains(&["/dev/zero: is a character device"]);
}

#[test]
fn duplicate_coordinates_and_override_errors_are_named() {
    gm(&[
        "stability",
        "examples/tumbling.toml",
        "--state",
        "pivot",
        "--coords",
        "theta=-30,theta=-60",
        "--fingers",
        "10.5,9",
    ])
    .expect_exit(2)
    .stderr_contains(&["--coords: `theta` is given twice"]);
    gm(&[
        "check",
        "examples/tumbling.toml",
        "--set",
        "fingers.count=\"two\"",
    ])
    .expect_exit(2)
    .stderr_contains(&[
        "examples/tumbling.toml: fingers.count: invalid type",
        "(set by --set fingers.count=\"two\")",
    ]);
    // A name with an escape sequence is escaped in the message.
    let Run { err, .. } = gm(&[
        "stability",
        "examples/tumbling.toml",
        "--state",
        "\u{1b}[2J",
        "--fingers",
        "10.5,9",
    ])
    .expect_exit(2);
    assert!(!err.trim_end().chars().any(char::is_control), "{err:?}");
}

#[test]
fn render_refuses_an_inconsistent_plan_and_never_writes_nan() {
    let plan = temp("checked-plan.json");
    gm(&["plan", "examples/tumbling.toml", "--out", &plan, "-q"]).expect_exit(0);
    let svg = temp("checked.svg");
    gm(&["render", &plan, "--svg", &svg]).expect_exit(0);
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
        let Run { err, .. } = gm(&["render", &path, "--svg", &svg]).expect_exit(2);
        assert!(err.contains(reason), "`{err}` lacks `{reason}`");
        assert!(!std::path::Path::new(&svg).exists(), "drew a refused plan");
    }
}

#[test]
fn export_writes_the_trajectory_and_refuses_bad_requests() {
    let plan = temp("export-plan.json");
    gm(&["plan", "examples/tumbling.toml", "--quiet", "--out", &plan]).expect_exit(0);
    let csv = temp("export.csv");
    let Run { out, .. } = gm(&["export", &plan, "--csv", &csv, "--samples", "4"]).expect_exit(0);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("phase,kind,s,t,x,y,theta,cx_0,cy_0,turn_0,fx_0,fy_0,contact_0,")
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    let steps = json["steps"].as_array().unwrap().len();
    assert_eq!(lines.count(), 1 + 4 * (steps - 1));
    assert!(
        out.contains(&format!("{} samples, 4 per step", 1 + 4 * (steps - 1))),
        "{out}"
    );
    // --samples 0 is refused.
    gm(&["export", &plan, "--csv", &csv, "--samples", "0"])
        .expect_exit(2)
        .stderr_contains(&["--samples: must be at least 1"]);
    // A plan that was not found has no trajectory.
    let none = temp("export-none.json");
    gm(&[
        "plan",
        "examples/tumbling.toml",
        "--quiet",
        "--set",
        "friction.environment=0.2",
        "--set",
        "fingers.spacing=0.25",
        "--out",
        &none,
    ])
    .expect_exit(5);
    gm(&["export", &none, "--csv", &csv])
        .expect_exit(2)
        .stderr_contains(&["export-none.json", "`no_path`"]);
}

/// `SceneToml::corner()`, whose states are generated, in a file of its own
/// for test `tag` (tests run at once).
fn corner_scene(tag: &str) -> String {
    let path = temp(&format!("corner-{tag}.toml"));
    std::fs::write(&path, SceneToml::corner().toml()).unwrap();
    path
}

fn states_json(args: &[&str]) -> serde_json::Value {
    let Run { out, .. } = gm(&[&["states"], args, &["--json"]].concat()).expect_exit(0);
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}

fn names(v: &serde_json::Value) -> Vec<String> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn states_json_is_the_graph_the_planner_elaborates() {
    let scene = corner_scene("json");
    let report = states_json(&[&scene]);
    let states = report["states"].as_array().unwrap();
    let state_names: Vec<&str> = states.iter().map(|s| s["name"].as_str().unwrap()).collect();
    assert!(states.len() > 10, "{report}");
    // The box lies on its edge 0 at the start, its vertices 0 and 1 on the
    // floor; at the goal it stands in the corner on edge 1 against the wall.
    let start = names(&report["start"]);
    for s in ["v0@floor", "v1@floor", "e0@floor"] {
        assert!(start.contains(&s.to_string()), "{start:?}");
    }
    assert!(names(&report["goal"]).contains(&"e1@floor+e2@wall".to_string()));
    let lying = &states[state_names.iter().position(|&n| n == "e0@floor").unwrap()];
    assert_eq!(lying["dof"], 1);
    assert_eq!(lying["contacts"][0], "object edge 0 on `floor`");
    assert_eq!(lying["coordinates"]["theta"], serde_json::json!([0.0, 0.0]));
    // k shortest paths and those tied with the k-th: from a start state to a
    // goal state along edges, cheapest first; their states, and only those,
    // are elaborated.
    assert_eq!(report["k"], 4);
    assert_eq!(report["attempts"], serde_json::json!([]));
    let edges = report["edges"].as_array().unwrap();
    let joined = |a: &str, b: &str| {
        edges
            .iter()
            .any(|e| (e["a"] == a && e["b"] == b) || (e["a"] == b && e["b"] == a))
    };
    for e in edges {
        assert!(state_names.contains(&e["a"].as_str().unwrap()), "{e}");
        assert!(state_names.contains(&e["b"].as_str().unwrap()), "{e}");
        assert!(e["cost"].as_f64().unwrap() > 0.0 && e["shared"].as_u64().unwrap() > 0);
    }
    let paths = report["paths"].as_array().unwrap();
    assert!(paths.len() >= 4, "{paths:?}");
    let cost = |p: &serde_json::Value| p["cost"].as_f64().unwrap();
    for p in &paths[4..] {
        assert!((cost(p) - cost(&paths[3])).abs() < 1e-6, "{paths:?}");
    }
    let mut on_paths = std::collections::BTreeSet::new();
    let mut last_cost = 0.0;
    for p in paths {
        let ps = names(&p["states"]);
        assert!(start.contains(&ps[0]), "{p}");
        assert!(names(&report["goal"]).contains(ps.last().unwrap()), "{p}");
        for w in ps.windows(2) {
            assert!(joined(&w[0], &w[1]), "{p}");
        }
        let cost = p["cost"].as_f64().unwrap();
        assert!(cost >= last_cost, "{paths:?}");
        last_cost = cost;
        on_paths.extend(ps);
    }
    for s in states {
        let name = s["name"].as_str().unwrap();
        assert_eq!(s["elaborated"], on_paths.contains(name), "{name}");
    }
    // --set reaches the generation settings.
    let two = states_json(&[&scene, "--set", "planner.contact_paths=2"]);
    assert_eq!(two["k"], 2);
    let two_paths = two["paths"].as_array().unwrap();
    assert_eq!(two_paths[..2], paths[..2]);
    for p in &two_paths[2..] {
        assert!((cost(p) - cost(&paths[1])).abs() < 1e-6, "{two_paths:?}");
    }

    // `gm plan` reports the same graph, with its attempts.
    let out_file = temp("corner-plan.json");
    let Run { out, .. } = gm(&["plan", &scene, "--out", &out_file, "-q"]).expect_exit(0);
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_file).unwrap()).unwrap();
    let planned = &plan["contact_states"];
    for key in ["states", "edges", "start", "goal", "k", "paths"] {
        assert_eq!(planned[key], report[key], "{key}");
    }
    let attempts = planned["attempts"].as_array().unwrap();
    assert_eq!(attempts.last().unwrap()["status"], "found");
    let elaborated = states.iter().filter(|s| s["elaborated"] == true).count();
    // The summary names them.
    let line = out
        .lines()
        .find(|l| l.starts_with("contact states: "))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(
        line.starts_with(&format!(
            "contact states: {elaborated} of {} elaborated (k = 4; paths: {} | ",
            states.len(),
            names(&paths[0]["states"]).join(" > ")
        )),
        "{line}"
    );
    assert!(
        line.ends_with(&format!("attempts: k = 4: {elaborated} states, found")),
        "{line}"
    );
    // A scene with hand-written states has no such line.
    let run = gm(&["plan", "examples/tumbling.toml", "-q"]);
    assert!(!run.stdout().contains("contact states"), "{}", run.stdout());
}

#[test]
fn states_prints_each_state_edge_and_path() {
    let scene = corner_scene("text");
    let report = states_json(&[&scene]);
    let Run { out, .. } = gm(&["states", &scene]).expect_exit(0);
    let n = report["states"].as_array().unwrap().len();
    let e = report["edges"].as_array().unwrap().len();
    assert!(
        out.contains(&format!("{scene}: {n} contact states generated (")),
        "{out}"
    );
    assert!(out.contains(&format!(", {e} edges\n")), "{out}");
    assert!(
        out.contains("start [2, 1, 0]: ") && out.contains("goal [4, 2, -90]: "),
        "{out}"
    );
    assert!(out.contains("paths: the 4 shortest by rough cost"), "{out}");
    for (i, p) in report["paths"].as_array().unwrap().iter().enumerate() {
        let line = format!("  {}. {}  (cost ", i + 1, names(&p["states"]).join(" > "));
        assert!(out.contains(&line), "{line}\n{out}");
    }
    for s in report["states"].as_array().unwrap() {
        let mark = if s["elaborated"] == true { "*" } else { " " };
        let line = format!(
            "{mark} {}: {} DOF; {}; ",
            s["name"].as_str().unwrap(),
            s["dof"],
            names(&s["contacts"]).join(", ")
        );
        assert!(out.contains(&line), "{line}\n{out}");
    }
    assert!(
        out.contains(
            "* v1@floor: 2 DOF; object vertex 1 on `floor`; theta -90 to 0, slide -0.5 to "
        ),
        "{out}"
    );
    assert!(out.contains("  e0@floor+e1@wall: 0 DOF; object edge 0 on `floor`, object edge 1 on `wall`; theta 0; 1 lattice point\n"), "{out}");
    for edge in report["edges"].as_array().unwrap() {
        let line = format!(
            "  {} -- {}: cost ",
            edge["a"].as_str().unwrap(),
            edge["b"].as_str().unwrap()
        );
        assert!(out.contains(&line), "{line}");
    }
}

#[test]
fn states_svg_draws_every_state() {
    let scene = corner_scene("svg");
    let report = states_json(&[&scene]);
    let svg = temp("corner-states.svg");
    let Run { out, .. } = gm(&["states", &scene, "--svg", &svg]).expect_exit(0);
    assert!(out.contains(&format!("wrote {svg}")), "{out}");
    let text = std::fs::read_to_string(&svg).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed SVG");
    let class_has = |n: &roxmltree::Node, c: &str| {
        n.attribute("class")
            .is_some_and(|v| v.split_whitespace().any(|x| x == c))
    };
    let nodes: Vec<roxmltree::Node> = doc
        .descendants()
        .filter(|n| n.has_tag_name("g") && class_has(n, "state"))
        .collect();
    let states = report["states"].as_array().unwrap();
    assert_eq!(nodes.len(), states.len());
    for s in states {
        let name = s["name"].as_str().unwrap();
        let node = nodes
            .iter()
            .find(|n| n.attribute("data-state") == Some(name))
            .unwrap_or_else(|| panic!("no node for {name}"));
        // Its name under its picture, the object drawn, and the environment.
        let label = node
            .descendants()
            .find(|n| n.has_tag_name("text") && class_has(n, "state-name"))
            .and_then(|n| n.text());
        assert_eq!(label, Some(name));
        assert!(
            node.descendants().any(|n| class_has(&n, "object")),
            "{name}"
        );
        assert!(
            node.descendants().any(|n| class_has(&n, "environment")),
            "{name}"
        );
        assert_eq!(
            class_has(node, "elaborated"),
            s["elaborated"] == true,
            "{name}"
        );
        let badge = |b: &str| {
            node.descendants()
                .any(|n| n.has_tag_name("g") && class_has(&n, b))
        };
        assert_eq!(
            badge("start"),
            names(&report["start"]).contains(&name.to_string()),
            "{name}"
        );
        assert_eq!(
            badge("goal"),
            names(&report["goal"]).contains(&name.to_string()),
            "{name}"
        );
    }
    let edges = doc
        .descendants()
        .filter(|n| n.has_tag_name("path") && class_has(n, "edge"))
        .count();
    assert_eq!(edges, report["edges"].as_array().unwrap().len());
    // The first path is the boldest: its one state's node, or its edges.
    let first = names(&report["paths"][0]["states"]);
    let first_nodes: Vec<&str> = nodes
        .iter()
        .filter(|n| class_has(n, "first-path"))
        .filter_map(|n| n.attribute("data-state"))
        .collect();
    assert_eq!(first_nodes, &first[..1]);
    let first_edges = doc.descendants().filter(|n| class_has(n, "first")).count();
    assert_eq!(first_edges, first.len() - 1);
}

#[test]
fn states_of_hand_written_states_says_so() {
    let Run { out, .. } = gm(&["states", "examples/slide-tumble-slide.toml"]).expect_exit(0);
    assert!(
        out.starts_with("examples/slide-tumble-slide.toml: the states are written by hand (3 [[state]] tables), so there is no contact-state graph"),
        "{out}"
    );
    assert!(
        out.contains("state pivot: 2 DOF; object vertex 1 on `floor`; theta -90 to 0, slide 2; 31 lattice points\n"),
        "{out}"
    );
    assert!(out.contains("state lying: 1 DOF; "), "{out}");
    let run = gm(&["states", "examples/tumbling.toml", "--json"]).expect_exit(0);
    assert_eq!(run.stdout().trim(), "null");
    let svg = temp("hand-written-states.svg");
    gm(&["states", "examples/tumbling.toml", "--svg", &svg])
        .expect_exit(2)
        .stderr_contains(&["--svg: the states of examples/tumbling.toml are written by hand"]);
    assert!(!std::path::Path::new(&svg).exists());
}

#[test]
fn states_refuses_bad_files_and_overrides_naming_the_field() {
    gm(&["states", "examples/no-such-scene.toml"])
        .expect_exit(2)
        .stderr_contains(&["examples/no-such-scene.toml"]);
    let scene = corner_scene("bad");
    for (set, field) in [
        ("planner.contact_paths=0", "planner.contact_paths"),
        ("planner.theta_step=-3", "planner.theta_step"),
        (
            "planner.slide_stp=1",
            "planner: unknown key `slide_stp` (did you mean `slide_step`?)",
        ),
    ] {
        let Run { out, err, .. } = gm(&["states", &scene, "--set", set]).expect_exit(2);
        assert!(out.is_empty(), "{out}");
        assert!(err.contains(field) && err.contains(&scene), "{set}: {err}");
    }
    gm(&["states", &scene, "--set", "planner.contact_paths"])
        .expect_exit(2)
        .stderr_contains(&["--set: `planner.contact_paths` is not KEY=VALUE"]);
}

#[test]
fn check_names_hand_written_states_whose_lattices_nearly_meet() {
    // The pivot's slide mistyped as 2.00003: lying's end pose and the pivot's
    // first pose miss each other by 3e-5, over the matching tolerance.
    gm(&[
        "check",
        "examples/slide-tumble-slide.toml",
        "--set",
        "state.pivot.slide=2.00003",
    ])
    .expect_exit(0)
    .stdout_contains(&[
        "warning: states `lying` and `pivot` nearly meet",
        "3.000e-5 apart",
    ]);
    // Aligned, no warning; and 1e-7 off is within the tolerance, a match.
    for ok in ["2.0", "2.0000001"] {
        let Run { out, .. } = gm(&[
            "check",
            "examples/slide-tumble-slide.toml",
            "--set",
            &format!("state.pivot.slide={ok}"),
        ])
        .expect_exit(0);
        assert!(!out.contains("nearly meet"), "{ok}: {out}");
    }
}

#[test]
fn every_generated_example_checks_with_lattices_that_meet() {
    for name in [
        "generated-tumbling",
        "corner",
        "hexagon",
        "book",
        "step",
        "generated-slide-tumble-slide",
        "l-bracket",
        "t-shape",
        "u-channel",
    ] {
        let Run { out, .. } = gm(&["check", &format!("examples/{name}.toml")]).expect_exit(0);
        assert!(out.contains("@"), "{name}: generated state names: {out}");
        assert!(!out.contains("nearly meet"), "{name}: {out}");
    }
}

#[test]
fn check_explains_a_hand_written_state_on_a_reflex_vertex() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/l-bracket.toml"
    ))
    .unwrap();
    let path = temp("reflex.toml");
    std::fs::write(
        &path,
        format!(
            "{text}\n[[state]]\nname = \"inner\"\ncontacts = [{{ vertex = 3, on = \"floor\" }}]\ntheta = 0.0\nslide = 0.0\n"
        ),
    )
    .unwrap();
    let run = gm(&["check", &path]);
    assert_ne!(run.code, 0, "{}", run.stdout());
    run.stderr_contains(&[
        "state[0].contacts[0].vertex",
        "object vertex 3 is reflex",
        "edge 2 or 3",
    ]);
}

#[test]
fn export_refuses_too_many_cells_and_a_plan_that_lies_exits_2() {
    let plan = temp("cells-plan.json");
    gm(&["plan", "examples/tumbling.toml", "--quiet", "--out", &plan]).expect_exit(0);
    let csv = temp("cells.csv");
    gm(&["export", &plan, "--csv", &csv, "--samples", "100000"])
        .expect_exit(2)
        .stderr_contains(&["--samples: 100000 per step", "cells a trajectory may hold"]);
    // The pose of step 5 pushed 0.5 into the floor.
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    let y = json["steps"][5]["pose"][1].as_f64().unwrap();
    json["steps"][5]["pose"][1] = serde_json::json!(y - 0.5);
    let lie = temp("cells-lie.json");
    std::fs::write(&lie, json.to_string()).unwrap();
    for args in [
        &["export", &lie, "--csv", &csv][..],
        &["render", &lie, "--svg", &temp("lie.svg")][..],
    ] {
        gm(args)
            .expect_exit(2)
            .stderr_contains(&["cells-lie.json: steps[5].pose: "]);
    }
}

#[test]
fn check_exits_3_or_4_when_an_endpoint_touches_nothing() {
    let scene = "examples/generated-tumbling.toml";
    gm(&["check", scene, "--set", "start.pose=[0.0, 3.0, 0.0]"])
        .expect_exit(3)
        .stdout_contains(&["invalid start: "]);
    gm(&["check", scene, "--set", "goal.pose=[3.0, 2.5, -90.0]"])
        .expect_exit(4)
        .stdout_contains(&["invalid goal: "]);
    gm(&["check", scene]).expect_exit(0);
    // Numbers at a sensible precision: no 300-digit decimals.
    gm(&[
        "check",
        "examples/tumbling.toml",
        "--set",
        "object.weight=1e300",
    ])
    .expect_exit(0)
    .stdout_contains(&["weight 1e300"]);
}

/// The figures of a `gm plan` output line after `label` (`nodes: 1786 valid`).
fn figure_after(out: &str, label: &str) -> f64 {
    let at = out
        .find(label)
        .unwrap_or_else(|| panic!("no {label:?} in {out}"))
        + label.len();
    out[at..]
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no number after {label:?} in {out}"))
}

#[test]
fn the_memory_line_per_node_times_the_nodes_is_its_whole() {
    for graph in ["eager", "lazy"] {
        let out_file = temp(&format!("memory-{graph}.json"));
        let Run { out, .. } = gm(&[
            "plan",
            "examples/tumbling.toml",
            "--graph",
            graph,
            "--quiet",
            "--out",
            &out_file,
        ])
        .expect_exit(0);
        let plan: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out_file).unwrap()).unwrap();
        let stats = &plan["stats"];
        let m = &stats["memory"];
        let whole = ["nodes", "arcs", "graph"]
            .iter()
            .map(|k| m[k].as_u64().unwrap())
            .sum::<u64>() as f64;
        // In the JSON: each figure per node times its count is the whole
        // (with the eager graph it used to be per finger set but counted
        // against every labelling, twice the whole with two fingers).
        let valid = stats["valid_nodes"].as_f64().unwrap();
        let evaluated = stats["nodes_evaluated"].as_f64().unwrap();
        let per_valid = m["bytes_per_valid_node"].as_f64().unwrap();
        let per_evaluated = m["bytes_per_evaluated_node"].as_f64().unwrap();
        assert!(whole > 0.0, "{m}");
        assert!(
            (per_valid * valid - whole).abs() <= 1e-9 * whole,
            "{graph}: {m}"
        );
        assert!(
            (per_evaluated * evaluated - whole).abs() <= 1e-9 * whole,
            "{graph}: {m}"
        );
        // The printed line agrees with the JSON and with itself, up to its
        // rounding (0.05 MiB, half a byte per node).
        let mib = (1u64 << 20) as f64;
        let printed = figure_after(&out, "memory: ");
        assert!((printed - whole / mib).abs() <= 0.05 + 1e-9, "{out}");
        assert_eq!(figure_after(&out, "nodes: "), valid, "{out}");
        let per = figure_after(&out, "nodes and arcs (");
        assert!(
            (per * valid / mib - printed).abs() <= 0.05 + 0.5 * valid / mib,
            "{graph}: {per} bytes x {valid} valid nodes is not the {printed} MiB printed: {out}"
        );
        // Eager: the structures stay under the estimate printed beside them.
        if graph == "eager" {
            assert!(whole <= m["estimate"].as_f64().unwrap(), "{m}");
        }
    }
}
