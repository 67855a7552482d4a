//! The layout of gm-core: the modules' `use crate::` graph has no cycle, and
//! the stability LP depends on `math` alone.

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
            deps.extend(names.into_iter().filter(|n| !n.is_empty() && *n != module));
        }
    }
    graph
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
    for m in [
        "stability",
        "world",
        "contact",
        "scene",
        "lattice",
        "graph",
        "search",
        "plan",
    ] {
        assert!(graph.contains_key(m), "module {m} not found: {graph:?}");
    }
    assert_eq!(find_cycle(&graph), None, "{graph:?}");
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
