//! The layout of gm-core: the README's Layout lists every module of the
//! tree, one line each, with the top-level modules in layer order; each
//! top-level module's `use crate::` imports name only modules above it (so
//! the graph has no cycle), and the stability LP depends on `math` alone.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Graph = BTreeMap<String, BTreeSet<String>>;

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn identifier(text: &str) -> String {
    text.trim()
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect()
}

/// Top-level module → the other top-level modules its code names through
/// `crate::`, outside comments and `#[cfg(test)]` blocks (tests may reach
/// anywhere).
/// `stability/dense.rs` belongs to `stability`; `lib.rs` is left out.
fn module_graph() -> Graph {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut graph = Graph::new();
    for file in files {
        let rel = file.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_str()
            .unwrap();
        let module = first.strip_suffix(".rs").unwrap_or(first).to_string();
        if module == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        // Code only: no tests, and no comments (doc links are not imports).
        let code: String = text
            .split("#[cfg(test)]")
            .next()
            .unwrap_or("")
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        let deps = graph.entry(module.clone()).or_default();
        for (i, _) in code.match_indices("crate::") {
            let rest = &code[i + "crate::".len()..];
            let names: Vec<String> = match rest.strip_prefix('{') {
                Some(group) => group[..group.find('}').unwrap_or(group.len())]
                    .split(',')
                    .map(identifier)
                    .collect(),
                None => vec![identifier(rest)],
            };
            deps.extend(
                names
                    .into_iter()
                    .map(|n| reexported(&n).map_or(n, str::to_string))
                    .filter(|n| !n.is_empty() && *n != module),
            );
        }
    }
    graph
}

/// The module of a name that `lib.rs` re-exports at the crate root.
fn reexported(name: &str) -> Option<&'static str> {
    Some(match name {
        "Error" | "Result" | "SceneError" => "error",
        "Plan" | "PlanStatus" => "plan",
        "GraphMode" | "PlanSettings" | "Planner" => "planner",
        "Scene" => "scene",
        "World" => "world",
        _ => return None,
    })
}

/// The layers of gm-core, lowest first: the README's order.
const LAYERS: &[&str] = &[
    "math",
    "error",
    "input",
    "progress",
    "polygon",
    "stability",
    "world",
    "contact",
    "states",
    "lattice",
    "scene",
    "assess",
    "mfg",
    "search",
    "plan",
    "certify",
    "planner",
    "trajectory",
    "render",
    "report",
];

/// The README's Layout block for gm-core: each listed path (`mfg/graph.rs`)
/// in order, rebuilt from the indentation (two spaces per level).
fn readme_layout() -> Vec<String> {
    let readme = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md");
    let text = std::fs::read_to_string(readme).unwrap();
    let block = text
        .split("## Layout")
        .nth(1)
        .expect("a Layout section")
        .split("```text")
        .nth(1)
        .expect("a text block")
        .split("```")
        .next()
        .unwrap();
    let mut out = Vec::new();
    let mut dirs: Vec<String> = Vec::new();
    let mut inside = false;
    for line in block.lines() {
        if line.starts_with("crates/gm-core/src/") {
            inside = true;
            continue;
        }
        if !inside {
            continue;
        }
        let indent = line.len() - line.trim_start().len();
        if indent == 0 {
            break;
        }
        let Some(name) = line.split_whitespace().next() else {
            continue;
        };
        // Continuation lines of a description are indented past the names.
        if indent > 2 + 2 * dirs.len() || !(name.ends_with(".rs") || name.ends_with('/')) {
            continue;
        }
        dirs.truncate(indent / 2 - 1);
        let path = format!("{}{name}", dirs.concat());
        if name.ends_with('/') {
            dirs.push(name.to_string());
        }
        out.push(path);
    }
    out
}

/// A cycle of `graph`, if it has one, as the modules along it.
fn find_cycle(graph: &Graph) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        graph: &Graph,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if done.contains(n) {
            return None;
        }
        if let Some(k) = stack.iter().position(|s| s == n) {
            let mut cycle = stack[k..].to_vec();
            cycle.push(n.to_string());
            return Some(cycle);
        }
        stack.push(n.to_string());
        for m in graph.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, graph, stack, done) {
                return Some(c);
            }
        }
        stack.pop();
        done.insert(n.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|n| visit(n, graph, &mut Vec::new(), &mut done))
}

#[test]
fn the_module_graph_has_no_cycle() {
    let graph = module_graph();
    assert_eq!(find_cycle(&graph), None, "{graph:?}");
}

#[test]
fn every_module_imports_only_modules_of_lower_layers() {
    let graph = module_graph();
    let layers: BTreeSet<&str> = LAYERS.iter().copied().collect();
    for m in graph.keys() {
        assert!(
            layers.contains(m.as_str()),
            "module `{m}` is in no layer: add it to LAYERS and to the README's Layout"
        );
    }
    for (k, m) in LAYERS.iter().enumerate() {
        let deps = graph
            .get(*m)
            .unwrap_or_else(|| panic!("layer `{m}` has no module"));
        for d in deps {
            let at = LAYERS.iter().position(|l| l == d);
            assert!(
                at.is_some_and(|j| j < k),
                "`{m}` imports `{d}`, which is not below it in the layers {LAYERS:?}"
            );
        }
    }
}

#[test]
fn the_readme_layout_lists_every_module_in_layer_order() {
    let listed = readme_layout();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut tree: BTreeSet<String> = files
        .iter()
        .map(|f| {
            f.strip_prefix(&src)
                .unwrap()
                .to_str()
                .unwrap()
                .replace(std::path::MAIN_SEPARATOR, "/")
        })
        .collect();
    let listed_files: BTreeSet<String> = listed
        .iter()
        .filter(|p| p.ends_with(".rs"))
        .cloned()
        .collect();
    for f in &tree {
        assert!(
            listed_files.contains(f),
            "`{f}` is not in the README's Layout"
        );
    }
    for f in &listed_files {
        assert!(
            tree.contains(f),
            "the README's Layout lists `{f}`, which is not in the tree"
        );
    }
    tree.clear();
    // The top-level modules, in the README's order, are the layers.
    let top: Vec<String> = listed
        .iter()
        .filter(|p| p.matches('/').count() == usize::from(p.ends_with('/')) && *p != "lib.rs")
        .map(|p| p.trim_end_matches('/').trim_end_matches(".rs").to_string())
        .collect();
    assert_eq!(top, LAYERS, "the README's Layout order is not the layers'");
    // And no listed path twice.
    let unique: BTreeSet<&String> = listed.iter().collect();
    assert_eq!(
        unique.len(),
        listed.len(),
        "a path is listed twice: {listed:?}"
    );
}

#[test]
fn the_lp_depends_on_math_alone() {
    let graph = module_graph();
    let deps = &graph["stability"];
    assert!(
        deps.iter().all(|d| d == "math"),
        "stability imports {deps:?}"
    );
}

#[test]
fn a_cycle_is_found() {
    let mut graph = Graph::new();
    for (a, b) in [
        ("scene", "contact"),
        ("contact", "stability"),
        ("stability", "scene"),
    ] {
        graph.entry(a.into()).or_default().insert(b.into());
    }
    graph.entry("math".into()).or_default();
    let cycle = find_cycle(&graph).expect("a cycle");
    assert_eq!(cycle.first(), cycle.last());
    assert_eq!(cycle.len(), 4);
    graph.get_mut("stability").unwrap().clear();
    assert_eq!(find_cycle(&graph), None);
}
