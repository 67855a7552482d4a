//! The example scenes of `examples/`, loaded by name (without `.toml`).
#![allow(dead_code)]

use gm_core::Scene;
use gm_core::scene::SceneSpec;

/// The path of `examples/NAME.toml`.
pub fn example_path(name: &str) -> String {
    format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"))
}

/// The text of `examples/NAME.toml`.
pub fn example_text(name: &str) -> String {
    std::fs::read_to_string(example_path(name)).unwrap()
}

/// `examples/NAME.toml` as a spec, unvalidated, to change before
/// `Scene::from_spec`.
pub fn example_spec(name: &str) -> SceneSpec {
    toml::from_str(&example_text(name)).unwrap()
}

/// `examples/NAME.toml` validated with `overrides` (`key`, TOML value), as
/// `gm --set key=value` gives them.
pub fn example(name: &str, overrides: &[(&str, &str)]) -> Scene {
    let overrides: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    Scene::from_toml_file_with(example_path(name), &overrides).expect("the example is valid")
}

/// The graph settings of `scene`'s `[planner]` keys, as the planner takes
/// them, for tests and benchmarks that build the graph themselves.
pub fn graph_settings(scene: &Scene) -> gm_core::mfg::GraphSettings {
    gm_core::planner::graph_settings(scene.planner())
}
