//! Planner benchmarks: the eager graph's node sampling and arcs, end-to-end planning of the
//! examples in both graph modes, the lazy graph's targets, and how time grows
//! with the lattice.
//!
//! `cargo bench --bench plan`; the README lists the figures and the machine.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use gm_core::lattice;
use gm_core::mfg::{EagerGraph, Graph, PoseIndex};
use gm_core::progress::Silent;
use gm_core::stability::{CountingSolver, Solver};
use gm_core::{GraphMode, Planner, Scene};

#[path = "../tests/common/examples.rs"]
mod examples;

use examples::{example, graph_settings};

fn nodes_and_arcs(c: &mut Criterion) {
    let scene = example("tumbling", &[]);
    let solver = CountingSolver::new(Solver::default());
    let (world, states) = (scene.world(), scene.states());
    let cells = lattice::finger_cells(world.object(), world.fingers()).unwrap();
    let poses = lattice::sample_poses(world, states, &cells).unwrap();
    let index = PoseIndex::new(&poses, scene.length_scale());
    let settings = graph_settings(&scene);
    let graph = || {
        Graph::new(
            world, states, settings, &cells, &poses, &index, &solver, &Silent,
        )
    };
    let mut group = c.benchmark_group("tumbling");
    group.sample_size(10);
    let size = lattice::LatticeSize::of(world, states);
    group.throughput(Throughput::Elements(size.max_sets.unwrap()));
    group.bench_function("sample_nodes", |b| {
        b.iter(|| EagerGraph::sample(&mut graph()).unwrap())
    });
    group.bench_function("sample_nodes_and_build_arcs", |b| {
        b.iter(|| {
            let mut g = graph();
            let usable = EagerGraph::sample(&mut g).unwrap();
            EagerGraph::build(&mut g, usable.len())
                .unwrap()
                .heap_bytes()
        })
    });
    group.finish();
}

fn plans(c: &mut Criterion) {
    let mut group = c.benchmark_group("plan");
    group.sample_size(10);
    for name in ["tumbling", "slide-tumble-slide", "tumbling-three-fingers"] {
        let scene = example(name, &[]);
        for mode in [GraphMode::Eager, GraphMode::Lazy] {
            group.bench_function(format!("{name}/{}", mode.as_str()), |b| {
                b.iter(|| Planner::new(black_box(&scene)).graph(mode).plan().unwrap())
            });
        }
    }
    group.finish();
}

/// The scenes whose contact states are generated from the geometry, both
/// graph modes: generation and lattice alignment (scene loading) are left
/// out, planning (elaboration of the k shortest paths included) is timed.
fn generated(c: &mut Criterion) {
    let mut group = c.benchmark_group("generated");
    group.sample_size(10);
    for name in [
        "generated-tumbling",
        "generated-slide-tumble-slide",
        "corner",
        "book",
        "step",
        "hexagon",
        "l-bracket",
        "t-shape",
        "u-channel",
    ] {
        let scene = example(name, &[]);
        for mode in [GraphMode::Eager, GraphMode::Lazy] {
            group.bench_function(format!("{name}/{}", mode.as_str()), |b| {
                b.iter(|| Planner::new(black_box(&scene)).graph(mode).plan().unwrap())
            });
        }
        // Generation alone: enumeration, ranges, aligned lattices, the graph.
        let spec = scene.spec().clone();
        group.bench_function(format!("{name}/generate"), |b| {
            b.iter(|| Scene::from_spec(black_box(spec.clone())).unwrap())
        });
    }
    group.finish();
}

/// The targets, both graph modes: the composite scene at finger
/// spacing 0.125 (488,448 candidates), and the slippery tumbling on the
/// coarser lattice, where there is no path and the search exhausts what the
/// start reaches.
fn lazy_targets(c: &mut Criterion) {
    let mut group = c.benchmark_group("lazy");
    group.sample_size(10);
    let cases = [
        (
            "composite-0.125",
            "slide-tumble-slide",
            vec![("fingers.spacing", "0.125")],
        ),
        (
            "no-path",
            "tumbling",
            vec![("friction.environment", "0.2"), ("fingers.spacing", "0.25")],
        ),
    ];
    for (label, name, overrides) in cases {
        let scene = example(name, &overrides);
        for mode in [GraphMode::Eager, GraphMode::Lazy] {
            group.bench_function(format!("{label}/{}", mode.as_str()), |b| {
                b.iter(|| Planner::new(black_box(&scene)).graph(mode).plan().unwrap())
            });
        }
    }
    group.finish();
}

/// Tumbling on ever finer lattices: θ step and finger spacing halved together
/// (so the candidates grow eightfold per halving with two fingers).
fn growth(c: &mut Criterion) {
    let mut group = c.benchmark_group("growth");
    group.sample_size(10);
    for (theta, spacing) in [("-6.0", "0.5"), ("-3.0", "0.25"), ("-1.5", "0.125")] {
        let scene = example(
            "tumbling",
            &[("state.0.theta.step", theta), ("fingers.spacing", spacing)],
        );
        let world = scene.world();
        let candidates = lattice::LatticeSize::of(world, scene.states())
            .candidates
            .unwrap();
        group.throughput(Throughput::Elements(candidates));
        group.bench_with_input(
            BenchmarkId::from_parameter(candidates),
            &scene,
            |b, scene| {
                b.iter(|| {
                    Planner::new(black_box(scene))
                        .graph(GraphMode::Eager)
                        .plan()
                        .unwrap()
                })
            },
        );
        group.bench_with_input(BenchmarkId::new("lazy", candidates), &scene, |b, scene| {
            b.iter(|| {
                Planner::new(black_box(scene))
                    .graph(GraphMode::Lazy)
                    .plan()
                    .unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    nodes_and_arcs,
    plans,
    generated,
    lazy_targets,
    growth
);
criterion_main!(benches);
