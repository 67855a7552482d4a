//! One stability LP (issue 6), with each solver, with and without the force
//! rule's QP: a sticking one (a 4 × 2 box tumbling over its corner, held by
//! two fingers) and a sliding one (the box lying on the floor, sliding right
//! on both bottom corners, pushed by two fingers).
//!
//! `cargo bench --bench lp`; the dense solver's target is a median below 1 µs
//! for one LP.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gm_core::math::{Real, Vector, vector};
use gm_core::stability::{Contact, Mode, Solver, StabilityStatus};

fn contact(point: Vector, normal: Vector, mu: Real, mode: Mode) -> Contact {
    Contact {
        point,
        normal,
        mu,
        fmax: 10.0,
        mode,
    }
}

/// Turned by θ = -30° about the pivot (2, 0): the pivot sticks on the floor,
/// one finger pushes the left side and one holds the top.
fn tumbling() -> (Vec<Contact>, Vector) {
    let (s, c) = (-30.0_f64).to_radians().sin_cos();
    let turn = |v: Vector| vector(c * v.x - s * v.y, s * v.x + c * v.y);
    // Object frame at the box centre; the corner (2, -1) sits at (2, 0).
    let world = |p: Vector| vector(2.0, 0.0) + turn(p - vector(2.0, -1.0));
    let contacts = vec![
        contact(vector(2.0, 0.0), vector(0.0, 1.0), 0.5, Mode::Stick),
        contact(
            world(vector(-2.0, 0.5)),
            turn(vector(1.0, 0.0)),
            0.5,
            Mode::Stick,
        ),
        contact(
            world(vector(-1.0, 1.0)),
            turn(vector(0.0, -1.0)),
            0.5,
            Mode::Stick,
        ),
    ];
    (contacts, world(vector(0.0, 0.0)))
}

/// Lying on the floor and sliding right (friction σ = -1 along the local x
/// axis, which is world +x here): one finger pushes the left side, one
/// presses on the top.
fn sliding() -> (Vec<Contact>, Vector) {
    let slide = Mode::Slide { sigma: -1.0 };
    let floor = |x: Real| contact(vector(x, 0.0), vector(0.0, 1.0), 0.3, slide);
    let contacts = vec![
        floor(-2.0),
        floor(2.0),
        contact(vector(-2.0, 0.5), vector(1.0, 0.0), 0.5, Mode::Stick),
        contact(vector(-1.0, 2.0), vector(0.0, -1.0), 0.5, Mode::Stick),
    ];
    (contacts, vector(0.0, 1.0))
}

fn bench(c: &mut Criterion) {
    for (name, (contacts, centroid)) in [("sticking", tumbling()), ("sliding", sliding())] {
        for solver in [Solver::Dense, Solver::Clarabel] {
            let m = solver.margin(&contacts, centroid, 1.0, true);
            assert_eq!(m.status, StabilityStatus::Stable, "{name}: {m:?}");
            assert!(!m.fallback, "{name}: the dense method fell back");
            let label = format!("{solver:?}").to_lowercase();
            for (what, forces) in [("margin", false), ("forces", true)] {
                c.bench_function(&format!("lp/{name}/{label}/{what}"), |b| {
                    b.iter(|| {
                        solver.margin(
                            black_box(&contacts),
                            black_box(centroid),
                            black_box(1.0),
                            forces,
                        )
                    })
                });
            }
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
