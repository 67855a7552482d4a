//! Small scenes written as TOML text: one builder for the boxes, channels and
//! corners the tests set up by hand. A base scene (`SceneToml::box_on_floor`,
//! `SceneToml::corner`, ...) is changed by typed setters and written by
//! `toml()`; the text goes to `Scene::from_toml_str` or to a file for `gm`.
//! It holds no defaults of its own beyond what a base scene says: every key
//! the test relies on is written out.
#![allow(dead_code)]

use std::fmt::Write;

/// A scene, table by table, in the order the TOML text lists them.
#[derive(Clone, Debug)]
pub struct SceneToml {
    vertices: Vec<[f64; 2]>,
    environment: Vec<String>,
    workspace: Option<([f64; 2], [f64; 2])>,
    friction: [f64; 2],
    limits: [f64; 2],
    fingers: Fingers,
    planner: Vec<(String, String)>,
    states: Vec<String>,
    start: Option<[f64; 3]>,
    goal: Option<[f64; 3]>,
}

/// `[fingers]`: count, radius, max_gap, spacing and, when given, motion.
#[derive(Clone, Debug)]
struct Fingers {
    count: usize,
    radius: f64,
    max_gap: f64,
    spacing: f64,
    motion: Option<Vec<String>>,
}

/// A list of points as a TOML array, `[[x, y], ...]`.
fn points(p: &[[f64; 2]]) -> String {
    let items: Vec<String> = p.iter().map(|[x, y]| format!("[{x:?}, {y:?}]")).collect();
    format!("[{}]", items.join(", "))
}

impl SceneToml {
    /// A 2 x 2 box of weight 1 on a floor (μ = 0.5 everywhere, normal forces
    /// at most 10), two fingers of radius 0.5 (gap 1, spacing 0.5), d_min =
    /// 0.05 and 3 arc samples; no workspace, states, start or goal.
    pub fn box_on_floor() -> Self {
        SceneToml {
            vertices: vec![[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
            environment: Vec::new(),
            workspace: None,
            friction: [0.5, 0.5],
            limits: [10.0, 10.0],
            fingers: Fingers {
                count: 2,
                radius: 0.5,
                max_gap: 1.0,
                spacing: 0.5,
                motion: None,
            },
            planner: vec![
                ("d_min".into(), "0.05".into()),
                ("arc_samples".into(), "3".into()),
            ],
            states: Vec::new(),
            start: None,
            goal: None,
        }
        .half_plane("floor", [0.0, 0.0], [0.0, 1.0])
    }

    /// A 4 x 2 box on a floor in a corner with a wall at x = 5, its states
    /// generated: it lies at the start [2, 1, 0] and stands in the corner at
    /// the goal [4, 2, -90]. Fingers of radius 1 (gap 2, spacing 0.2),
    /// slide step 0.5, regrasp cost 1e7.
    pub fn corner() -> Self {
        Self::box_on_floor()
            .vertices(&[[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]])
            .half_plane("wall", [5.0, 0.0], [-1.0, 0.0])
            .workspace([-0.5, -1.0], [6.0, 6.0])
            .fingers(2, 1.0, 2.0, 0.2)
            .planner("regrasp_cost", "1e7")
            .planner("slide_step", "0.5")
            .start([2.0, 1.0, 0.0])
            .goal([4.0, 2.0, -90.0])
    }

    /// The object polygon.
    pub fn vertices(mut self, v: &[[f64; 2]]) -> Self {
        self.vertices = v.to_vec();
        self
    }

    /// Adds an `[[environment]]` half-plane.
    pub fn half_plane(mut self, name: &str, point: [f64; 2], normal: [f64; 2]) -> Self {
        let [px, py] = point;
        let [nx, ny] = normal;
        self.environment.push(format!(
            "name = \"{name}\"\nhalf_plane = {{ point = [{px:?}, {py:?}], normal = [{nx:?}, {ny:?}] }}\n"
        ));
        self
    }

    /// Adds an `[[environment]]` polygon.
    pub fn polygon(mut self, name: &str, p: &[[f64; 2]]) -> Self {
        self.environment
            .push(format!("name = \"{name}\"\npolygon = {}\n", points(p)));
        self
    }

    /// `[workspace]`, or none.
    pub fn workspace(mut self, min: [f64; 2], max: [f64; 2]) -> Self {
        self.workspace = Some((min, max));
        self
    }

    /// `[friction]`: μ of the environment and of the fingers.
    pub fn friction(mut self, environment: f64, fingers: f64) -> Self {
        self.friction = [environment, fingers];
        self
    }

    /// `[fingers]`: count, radius, max_gap, spacing.
    pub fn fingers(mut self, count: usize, radius: f64, max_gap: f64, spacing: f64) -> Self {
        self.fingers = Fingers {
            count,
            radius,
            max_gap,
            spacing,
            motion: self.fingers.motion,
        };
        self
    }

    /// `fingers.motion`.
    pub fn motion(mut self, motion: &[&str]) -> Self {
        self.fingers.motion = Some(motion.iter().map(|m| m.to_string()).collect());
        self
    }

    /// Sets `planner.KEY` to the TOML value `value` (replacing it if set).
    pub fn planner(mut self, key: &str, value: &str) -> Self {
        match self.planner.iter_mut().find(|(k, _)| k == key) {
            Some(kv) => kv.1 = value.to_string(),
            None => self.planner.push((key.to_string(), value.to_string())),
        }
        self
    }

    /// Adds a `[[state]]` table: its body, `key = value` lines.
    pub fn state(mut self, body: &str) -> Self {
        self.states.push(body.to_string());
        self
    }

    /// `[start]` pose, [x, y, θ in degrees].
    pub fn start(mut self, pose: [f64; 3]) -> Self {
        self.start = Some(pose);
        self
    }

    /// `[goal]` pose, [x, y, θ in degrees].
    pub fn goal(mut self, pose: [f64; 3]) -> Self {
        self.goal = Some(pose);
        self
    }

    /// `[start]` and `[goal]` both at `pose`.
    pub fn at(self, pose: [f64; 3]) -> Self {
        self.start(pose).goal(pose)
    }

    /// The TOML text.
    pub fn toml(&self) -> String {
        let mut t = String::from("version = 1\n");
        let [mu_env, mu_fingers] = self.friction;
        let [f_env, f_fingers] = self.limits;
        let f = &self.fingers;
        let _ = write!(
            t,
            "[object]\nvertices = {}\nweight = 1.0\n",
            points(&self.vertices)
        );
        for e in &self.environment {
            let _ = write!(t, "[[environment]]\n{e}");
        }
        if let Some(([x0, y0], [x1, y1])) = self.workspace {
            let _ = write!(
                t,
                "[workspace]\nmin = [{x0:?}, {y0:?}]\nmax = [{x1:?}, {y1:?}]\n"
            );
        }
        let _ = write!(
            t,
            "[friction]\nenvironment = {mu_env:?}\nfingers = {mu_fingers:?}\n\
             [limits]\nenvironment_normal_force = {f_env:?}\nfinger_normal_force = {f_fingers:?}\n\
             [fingers]\ncount = {}\nradius = {:?}\nmax_gap = {:?}\nspacing = {:?}\n",
            f.count, f.radius, f.max_gap, f.spacing
        );
        if let Some(m) = &f.motion {
            let m: Vec<String> = m.iter().map(|m| format!("\"{m}\"")).collect();
            let _ = writeln!(t, "motion = [{}]", m.join(", "));
        }
        t.push_str("[planner]\n");
        for (k, v) in &self.planner {
            let _ = writeln!(t, "{k} = {v}");
        }
        for s in &self.states {
            let _ = write!(t, "[[state]]\n{s}");
            if !s.ends_with('\n') {
                t.push('\n');
            }
        }
        for (table, pose) in [("start", self.start), ("goal", self.goal)] {
            if let Some([x, y, th]) = pose {
                let _ = write!(t, "[{table}]\npose = [{x:?}, {y:?}, {th:?}]\n");
            }
        }
        t
    }
}
