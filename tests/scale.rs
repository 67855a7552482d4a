//! The margin does not depend on the units, and the objective is exactly
//! "fewest regrasps, then least load".
//!
//! Scaling every length, or every force, of a scene by s leaves statuses,
//! node counts and plans unchanged (d and forces scale with the force unit,
//! c_disp with force × length); raising a limit or friction past every value
//! that binds changes nothing; paths compare as (regrasps, Σ c_disp) where
//! `planner.regrasp_cost` is omitted.

use std::sync::OnceLock;

use gm_core::math::Real;
use gm_core::plan::{Plan, PlanStatus};
use gm_core::scene::{CoordinateSpec, SceneSpec};
use gm_core::stability::{Contact, Mode, Solver, StabilityStatus};
use gm_core::{Planner, Scene};
use proptest::prelude::*;

fn example(name: &str) -> SceneSpec {
    let path = format!("{}/../../examples/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The tumbling example on a coarser lattice (6°, spacing 0.5).
fn coarse_tumbling() -> SceneSpec {
    let mut spec = example("tumbling");
    spec.fingers.spacing = 0.5;
    if let Some(CoordinateSpec::Range(r)) = &mut spec.state[0].theta {
        r.step = -6.0;
    }
    spec
}

fn plan(spec: SceneSpec) -> Plan {
    let scene = Scene::from_spec(spec).unwrap();
    Planner::new(&scene).threads(2).plan().unwrap()
}

fn base() -> &'static Plan {
    static BASE: OnceLock<Plan> = OnceLock::new();
    BASE.get_or_init(|| plan(coarse_tumbling()))
}

fn scale_coord(c: &mut Option<CoordinateSpec>, s: Real) {
    match c {
        Some(CoordinateSpec::Fixed(x)) => *x *= s,
        Some(CoordinateSpec::Range(r)) => {
            r.from *= s;
            r.to *= s;
            r.step *= s;
        }
        None => {}
    }
}

/// Every length of `spec` times `s` (θ unchanged; X_regr is force × length).
fn scale_lengths(mut spec: SceneSpec, s: Real) -> SceneSpec {
    spec.object
        .vertices
        .iter_mut()
        .flatten()
        .for_each(|x| *x *= s);
    for e in &mut spec.environment {
        if let Some(h) = &mut e.half_plane {
            h.point.iter_mut().for_each(|x| *x *= s);
        }
        if let Some(p) = &mut e.polygon {
            p.iter_mut().flatten().for_each(|x| *x *= s);
        }
    }
    spec.fingers.radius *= s;
    spec.fingers.max_gap *= s;
    spec.fingers.spacing *= s;
    for st in &mut spec.state {
        scale_coord(&mut st.slide, s);
    }
    for p in [&mut spec.start, &mut spec.goal] {
        p.pose[0] *= s;
        p.pose[1] *= s;
    }
    spec.planner.regrasp_cost = spec.planner.regrasp_cost.map(|x| x * s);
    spec
}

/// Every force of `spec` times `s`: weight, limits, d_min and X_regr.
fn scale_forces(mut spec: SceneSpec, s: Real) -> SceneSpec {
    spec.object.weight *= s;
    spec.limits.environment_normal_force *= s;
    spec.limits.finger_normal_force *= s;
    spec.planner.d_min *= s;
    spec.planner.regrasp_cost = spec.planner.regrasp_cost.map(|x| x * s);
    spec
}

fn close(a: Real, b: Real, unit: Real) -> bool {
    (a - b).abs() <= 1e-7 * unit.max(a.abs()).max(b.abs())
}

/// `b` is `a` with lengths scaled by `length` and forces by `force`.
fn assert_same_plan(a: &Plan, b: &Plan, length: Real, force: Real) {
    assert_eq!(a.status, b.status, "{:?}", b.reason);
    assert_eq!(a.stats.candidates, b.stats.candidates);
    assert_eq!(a.stats.valid_nodes, b.stats.valid_nodes);
    assert_eq!(a.stats.usable_nodes, b.stats.usable_nodes);
    assert_eq!(a.stats.arcs, b.stats.arcs);
    assert_eq!(a.summary.regrasps, b.summary.regrasps);
    assert_eq!(a.summary.steps, b.summary.steps);
    let work = force * length;
    match (a.summary.cost, b.summary.cost) {
        (Some(x), Some(y)) => assert!(close(x * work, y, work), "cost {x} vs {y}"),
        (x, y) => assert_eq!(x, y),
    }
    assert_eq!(a.steps.len(), b.steps.len());
    for (k, (p, q)) in a.steps.iter().zip(&b.steps).enumerate() {
        assert_eq!(p.kind, q.kind, "step {k}");
        assert_eq!(p.state, q.state, "step {k}");
        assert_eq!(p.finger_moved, q.finger_moved, "step {k}");
        assert!(close(p.cost * work, q.cost, work), "step {k} cost");
        for (axis, x) in &p.coords {
            let unit = if axis == "slide" { length } else { 1.0 };
            assert!(close(x * unit, q.coords[axis], unit), "step {k} {axis}");
        }
        assert_eq!(p.stability.status, q.stability.status, "step {k}");
        let (dp, dq) = (p.stability.d.unwrap(), q.stability.d.unwrap());
        assert!(close(dp * force, dq, force), "step {k}: d {dp} vs {dq}");
        for (c, e) in p.stability.contacts.iter().zip(&q.stability.contacts) {
            let (f, g) = (c.force.unwrap(), e.force.unwrap());
            for i in 0..2 {
                assert!(close(f[i] * force, g[i], force), "step {k}: {f:?} vs {g:?}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn scaling_every_length_changes_only_the_units(e in -6.0..6.0f64) {
        let s = 10f64.powf(e);
        let scaled = plan(scale_lengths(coarse_tumbling(), s));
        assert_same_plan(base(), &scaled, s, 1.0);
    }

    #[test]
    fn scaling_every_force_changes_only_the_units(e in -6.0..6.0f64) {
        let s = 10f64.powf(e);
        let scaled = plan(scale_forces(coarse_tumbling(), s));
        assert_same_plan(base(), &scaled, 1.0, s);
    }
}

#[test]
fn the_extreme_scales_change_only_the_units() {
    for s in [1e-6, 1e6] {
        assert_same_plan(base(), &plan(scale_lengths(coarse_tumbling(), s)), s, 1.0);
        assert_same_plan(base(), &plan(scale_forces(coarse_tumbling(), s)), 1.0, s);
    }
}

#[test]
fn raising_the_environment_limit_past_every_binding_value_changes_nothing() {
    let with = |f: Real| {
        let mut spec = coarse_tumbling();
        spec.limits.environment_normal_force = f;
        plan(spec)
    };
    let reference = with(1e6);
    assert_eq!(reference.status, PlanStatus::Found);
    for f in [1e9, 1e15, 1e300] {
        assert_same_plan(&reference, &with(f), 1.0, 1.0);
    }
}

#[test]
fn raising_environment_friction_past_every_binding_value_changes_nothing() {
    // With μ ≥ 1e100 the cone sides (μ f_y ∓ f_x)/√(1+μ²) equal f_y to
    // within rounding, so every larger μ gives the same LPs.
    let with = |mu: Real| {
        let mut spec = coarse_tumbling();
        spec.friction.environment = mu.into();
        plan(spec)
    };
    let reference = with(1e100);
    assert_eq!(
        reference.status,
        PlanStatus::Found,
        "{:?}",
        reference.reason
    );
    for mu in [1e200, 1e300] {
        assert_same_plan(&reference, &with(mu), 1.0, 1.0);
    }
}

/// A box on two floor corners pushed down by a finger at the centre with
/// f_max 0.1: d by hand statics, whatever the floor's limit above what binds.
#[test]
fn a_huge_limit_does_not_swamp_a_small_margin() {
    let contacts = |floor_fmax: Real| {
        let floor = |x: Real| Contact {
            point: gm_core::math::vector(x, 0.0),
            normal: gm_core::math::vector(0.0, 1.0),
            mu: 0.5,
            fmax: floor_fmax,
            mode: Mode::Stick,
        };
        vec![
            floor(-2.0),
            floor(2.0),
            Contact {
                point: gm_core::math::vector(0.0, 2.0),
                normal: gm_core::math::vector(0.0, -1.0),
                mu: 0.5,
                fmax: 0.1,
                mode: Mode::Stick,
            },
        ]
    };
    // Hand statics: the finger pushes down with p, each corner carries
    // (1 + p)/2 with no friction needed. The margins are p, 0.1 - p, the
    // finger's cone sides r p (r = μ/√(1+μ²), f_x = 0) and the corners' larger
    // ones, so d = max over p of min(r p, 0.1 - p): p = 0.1/(1 + r), d = r p.
    let r = 0.5 / 1.25f64.sqrt();
    let (p, d_hand) = (0.1 / (1.0 + r), 0.1 * r / (1.0 + r));
    for solver in [Solver::Dense, Solver::Clarabel] {
        for fmax in [10.0, 1e6, 1e9, 1e200, 1e300] {
            let m = solver.margin(&contacts(fmax), gm_core::math::vector(0.0, 1.0), 1.0, true);
            assert_eq!(m.status, StabilityStatus::Stable, "{solver:?} {fmax}");
            let d = m.d.unwrap();
            assert!(
                (d - d_hand).abs() < 1e-7,
                "{solver:?} f_max {fmax}: d = {d}"
            );
            // The force rule may give up δ = 1e-6 · min(f_max, 1024 W) of d:
            // every margin of the forces is at least d - δ, so the finger's
            // push p' has r p' ≥ d - δ and p' ≤ p.
            let delta = 1e-6 * Real::min(fmax, 1024.0);
            let cs = contacts(fmax);
            for (c, f) in cs.iter().zip(&m.forces) {
                for margin in c.margins(*f) {
                    assert!(margin >= d - delta - 1e-9, "{solver:?} {fmax}: {margin}");
                }
            }
            let push = -m.forces[2].y;
            assert!(
                (d_hand - delta) / r - 1e-9 <= push && push <= p + 1e-9,
                "{solver:?} {fmax}: {push} vs {p}"
            );
        }
    }
}

/// Two frictional fingers squeezing a weightless-looking box: d grows with
/// f_max, so a cap at 1024 W would bind; the uncapped LP must answer.
#[test]
fn a_limit_that_binds_is_never_capped() {
    let pinch = |fmax: Real| {
        let side = |x: Real, nx: Real| Contact {
            point: gm_core::math::vector(x, 0.0),
            normal: gm_core::math::vector(nx, 0.0),
            mu: 1.0,
            fmax,
            mode: Mode::Stick,
        };
        vec![side(-1.0, 1.0), side(1.0, -1.0)]
    };
    // Hand statics: squeeze N on each side, friction W/2 = 0.5 each. The
    // margins are N, fmax - N and (N ∓ 0.5)/√2; the best N balances
    // (N - 0.5)/√2 = fmax - N, so d = fmax - N with N = (√2 fmax + 0.5)/(1 + √2).
    for solver in [Solver::Dense, Solver::Clarabel] {
        for fmax in [10.0, 1e4, 1e8] {
            let m = solver.margin(&pinch(fmax), gm_core::math::vector(0.0, 0.0), 1.0, false);
            let n = (2f64.sqrt() * fmax + 0.5) / (1.0 + 2f64.sqrt());
            let d = m.d.unwrap();
            assert!(
                (d - (fmax - n)).abs() <= 1e-7 * fmax,
                "{solver:?} {fmax}: {d} vs {}",
                fmax - n
            );
        }
    }
}

#[test]
fn without_regrasp_cost_paths_compare_as_regrasps_then_load() {
    let weighted = |x: Option<Real>| {
        let mut spec = example("slide-tumble-slide");
        spec.planner.regrasp_cost = x;
        plan(spec)
    };
    let lex = weighted(None);
    let paper = weighted(Some(1e7));
    assert_eq!(lex.status, PlanStatus::Found);
    // X_regr = 1e7 already makes the paper's plan the one with fewest
    // regrasps: the two agree on the steps, and the costs differ by X_regr.
    assert_eq!(lex.summary.regrasps, paper.summary.regrasps);
    let kinds = |p: &Plan| {
        p.steps
            .iter()
            .map(|s| (s.kind, s.state.clone()))
            .collect::<Vec<_>>()
    };
    assert_eq!(kinds(&lex), kinds(&paper));
    let lc = lex.summary.cost.unwrap();
    let pc = paper.summary.cost.unwrap();
    assert!(
        close(lc + 1e7 * paper.summary.regrasps as Real, pc, 1.0),
        "{lc} vs {pc}"
    );
    // Σ c_disp is the sum of the steps' costs; regrasps cost nothing here.
    let sum: Real = lex.steps.iter().map(|s| s.cost).sum();
    assert!(close(sum, lc, 1.0), "{sum} vs {lc}");
    // A cheap regrasp may be traded for load; never so without X_regr.
    let cheap = weighted(Some(1e-3));
    assert!(lex.summary.regrasps <= cheap.summary.regrasps);
    if lex.summary.regrasps == cheap.summary.regrasps {
        let c = cheap.summary.cost.unwrap() - 1e-3 * cheap.summary.regrasps as Real;
        assert!(lc <= c + 1e-9 * c.abs().max(1.0), "{lc} vs {c}");
    } else {
        assert!(cheap.summary.cost.unwrap() <= lc + 1e-9 * lc);
    }
    for p in [&lex, &paper, &cheap] {
        let json: serde_json::Value = serde_json::from_str(&p.to_json()).unwrap();
        assert!(json["summary"]["cost"].as_f64().unwrap().is_finite());
        assert_eq!(&Plan::from_json(&p.to_json()).unwrap(), p);
    }
    // The scene file without X_regr stays without it.
    let json: serde_json::Value = serde_json::from_str(&lex.to_json()).unwrap();
    assert!(json["scene"]["planner"].get("regrasp_cost").is_none());
}

#[test]
fn the_same_plan_on_one_or_many_threads_without_regrasp_cost() {
    let mut spec = example("slide-tumble-slide");
    spec.planner.regrasp_cost = None;
    let scene = Scene::from_spec(spec).unwrap();
    let one = Planner::new(&scene).threads(1).plan().unwrap();
    let many = Planner::new(&scene).threads(3).plan().unwrap();
    assert_eq!(one.steps, many.steps);
    assert_eq!(one.summary, many.summary);
}
