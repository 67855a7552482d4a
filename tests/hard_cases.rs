//! Numerically hard cases: near-parallel normals, the tipping point, zero
//! friction, fingers next to vertices, and scenes scaled by 1e-3 and 1e3.

use gm_core::assess::assess;
use gm_core::contact::Coords;
use gm_core::math::{Real, vector};
use gm_core::plan::PlanStatus;
use gm_core::scene::{CoordinateSpec, SceneSpec};
use gm_core::stability::{Contact, Mode, Solver, StabilityStatus, stability_margin};
use gm_core::{Planner, Scene};

fn tumbling() -> SceneSpec {
    toml::from_str(include_str!("../examples/tumbling.toml")).unwrap()
}

fn floor(x: Real, normal: gm_core::math::Vector) -> Contact {
    Contact {
        point: vector(x, 0.0),
        normal,
        mu: 0.5,
        fmax: 10.0,
        mode: Mode::Stick,
    }
}

#[test]
fn nearly_parallel_normals_behave_like_parallel_ones() {
    let exact = stability_margin(
        &[floor(-2.0, vector(0.0, 1.0)), floor(2.0, vector(0.0, 1.0))],
        vector(0.0, 1.0),
        1.0,
        true,
    );
    for eps in [1e-6f64, 1e-9, 1e-12] {
        let tilted = vector(eps.sin(), eps.cos());
        let near = stability_margin(
            &[floor(-2.0, vector(0.0, 1.0)), floor(2.0, tilted)],
            vector(0.0, 1.0),
            1.0,
            true,
        );
        assert_eq!(near.status, exact.status);
        assert!(
            (near.d.unwrap() - exact.d.unwrap()).abs() < 1e-6,
            "eps {eps}: {near:?}"
        );
        for (a, b) in near.forces.iter().zip(&exact.forces) {
            assert!((*a - *b).length() < 1e-5, "eps {eps}");
        }
    }
}

#[test]
fn zero_friction_leaves_no_stable_node() {
    // With μ = 0 a sticking contact's cone margin is -|f_x| ≤ 0, so d ≤ 0
    // everywhere (eq. 2): the start has no node and the reason says so.
    let mut spec = tumbling();
    spec.friction.environment = 0.0.into();
    spec.friction.fingers = 0.0.into();
    let scene = Scene::from_spec(spec).unwrap();
    let plan = Planner::new(&scene).plan().unwrap();
    assert_eq!(plan.status, PlanStatus::InvalidStart);
    let reason = plan.reason.unwrap();
    assert!(reason.contains("0 valid nodes (d > 0)"), "{reason}");
    // The reason says why in mechanical terms, for both frictions.
    assert!(
        reason.contains("μ_env = 0: a sticking environment contact's cone margins")
            && reason.contains("μ_fingers = 0")
            && reason.contains("d cannot exceed 0"),
        "{reason}"
    );
    assert_eq!(plan.stats.valid_nodes, 0);
    let a = assess(
        &scene,
        0,
        &Coords {
            theta: -30.0,
            slide: Some(2.0),
        },
        &[7.5, 10.5],
        None,
        &Solver::default(),
    );
    assert_eq!(a.status, StabilityStatus::Unstable);
    assert!(a.d.unwrap() <= 0.0);
}

#[test]
fn fingers_next_to_a_vertex() {
    // u = 6 is vertex 2: exactly there, or within the geometric tolerance, the
    // normal is undefined; a little further the finger is an ordinary contact.
    let scene = Scene::from_spec(tumbling()).unwrap();
    let q = Coords {
        theta: 0.0,
        slide: Some(2.0),
    };
    for u in [6.0, 6.0 + 1e-9, 6.0 - 1e-9] {
        let a = assess(&scene, 0, &q, &[u, 8.5], None, &Solver::default());
        assert_eq!(a.status, StabilityStatus::InvalidGeometry, "u {u}");
        assert!(a.reason.unwrap().contains("vertex"));
    }
    for u in [6.0 + 1e-3, 6.0 - 1e-3] {
        let a = assess(&scene, 0, &q, &[u, 8.5], None, &Solver::default());
        assert_ne!(
            a.status,
            StabilityStatus::InvalidGeometry,
            "u {u}: {:?}",
            a.reason
        );
    }
}

#[test]
fn the_tipping_point_is_sharp() {
    // The box balances on its corner alone only at θ* = atan2(-2, 1); a
    // millionth of a degree off, balance needs a moment the corner cannot give.
    let scene = Scene::from_spec(tumbling()).unwrap();
    let st = &scene.states()[0];
    let tip = (-2.0f64).atan2(1.0).to_degrees();
    for (theta, status) in [
        (tip, StabilityStatus::Stable),
        (tip + 1e-6, StabilityStatus::NoEquilibrium),
    ] {
        let q = Coords {
            theta,
            slide: Some(2.0),
        };
        let pose = st.pose(scene.world().object(), &q).unwrap();
        let contacts = st.environment_contacts(scene.world(), &pose, None).unwrap();
        let m = stability_margin(
            &contacts,
            pose.transform_point(scene.world().object().centroid()),
            1.0,
            false,
        );
        assert_eq!(m.status, status, "θ {theta}");
    }
}

fn scaled(s: Real) -> SceneSpec {
    let mut spec = tumbling();
    for v in &mut spec.object.vertices {
        *v = [v[0] * s, v[1] * s];
    }
    let h = spec.environment[0].half_plane.as_mut().unwrap();
    h.point = [h.point[0] * s, h.point[1] * s];
    spec.fingers.radius *= s;
    spec.fingers.max_gap *= s;
    spec.fingers.spacing *= s;
    if let Some(CoordinateSpec::Fixed(v)) = &mut spec.state[0].slide {
        *v *= s;
    }
    for p in [&mut spec.start.pose, &mut spec.goal.pose] {
        p[0] *= s;
        p[1] *= s;
    }
    // X_regr is a cost like c_disp: force × length.
    spec.planner.regrasp_cost = spec.planner.regrasp_cost.map(|x| x * s);
    spec
}

#[test]
fn scaled_scenes_give_the_same_plan_up_to_scale() {
    let reference = Planner::new(&Scene::from_spec(scaled(1.0)).unwrap())
        .plan()
        .unwrap();
    assert_eq!(reference.status, PlanStatus::Found);
    for s in [1e-3, 1e3] {
        let plan = Planner::new(&Scene::from_spec(scaled(s)).unwrap())
            .plan()
            .unwrap();
        assert_eq!(
            plan.status,
            PlanStatus::Found,
            "scale {s}: {:?}",
            plan.reason
        );
        assert_eq!(
            plan.stats.valid_nodes, reference.stats.valid_nodes,
            "scale {s}"
        );
        assert_eq!(plan.summary.regrasps, reference.summary.regrasps);
        assert_eq!(plan.steps.len(), reference.steps.len(), "scale {s}");
        for (a, b) in plan.steps.iter().zip(&reference.steps) {
            assert_eq!(a.kind, b.kind);
            let (da, db) = (a.stability.d.unwrap(), b.stability.d.unwrap());
            assert!((da - db).abs() < 1e-6, "scale {s}: d {da} vs {db}");
            for (fa, fb) in a.stability.fingers.iter().zip(&b.stability.fingers) {
                assert!(
                    (fa.u - fb.u * s).abs() < 1e-9 * s,
                    "scale {s}: u {} vs {}; cost {:?} vs {:?}",
                    fa.u,
                    fb.u * s,
                    plan.summary.cost,
                    reference.summary.cost
                );
            }
            // c_disp = Σ |f| |Δp| scales with length; forces do not.
            assert!(
                (a.cost - b.cost * s).abs() < 1e-6 * b.cost.max(1.0) * s,
                "scale {s}"
            );
        }
    }
}

#[test]
fn zero_environment_friction_alone_is_named_as_the_cause() {
    let mut spec = tumbling();
    spec.friction.environment = 0.0.into();
    let scene = Scene::from_spec(spec).unwrap();
    let plan = Planner::new(&scene).plan().unwrap();
    assert_eq!(plan.status, PlanStatus::InvalidStart);
    let reason = plan.reason.unwrap();
    assert!(
        reason.contains("μ_env = 0") && !reason.contains("μ_fingers = 0"),
        "{reason}"
    );
    // Every finger set at the start pose is counted once: C(60, 2) = 1770.
    assert!(reason.contains("of 1770 finger sets"), "{reason}");
    // Independently: no finger pair at the start pose has d > 0.
    let q = Coords {
        theta: 0.0,
        slide: Some(2.0),
    };
    for (a, b) in [(7.5, 10.5), (6.1, 9.9), (1.0, 5.0)] {
        let s = assess(&scene, 0, &q, &[a, b], None, &Solver::default());
        assert!(s.d.is_none_or(|d| d <= 1e-12), "{a}, {b}: {:?}", s.d);
    }
}

#[test]
fn a_state_that_sinks_into_the_floor_is_explained_by_its_geometry() {
    // Tipping the other way about the bottom-right corner drives vertex 0
    // into the floor: no candidate of that state passes the geometry. The
    // plan still fails for another reason (the coarse lattice at μ = 0.2),
    // and the reason names both.
    let mut spec: SceneSpec =
        toml::from_str(include_str!("../examples/slide-tumble-slide.toml")).unwrap();
    spec.fingers.spacing = 0.25;
    let mut sunk = spec.state[1].clone();
    sunk.name = "sunk".into();
    sunk.theta = Some(CoordinateSpec::Range(gm_core::scene::RangeSpec {
        from: 3.0,
        to: 30.0,
        step: 3.0,
    }));
    spec.state.push(sunk);
    let scene = Scene::from_spec(spec).unwrap();
    let plan = Planner::new(&scene).plan().unwrap();
    assert_eq!(plan.status, PlanStatus::NoPath, "{:?}", plan.reason);
    let reason = plan.reason.unwrap();
    assert!(
        reason.contains("state `sunk` has no node with d > 0: all 11280 finger sets fail the geometry before any LP, most often because the object cannot be there (the object penetrates `floor`"),
        "{reason}"
    );
    assert!(!reason.contains("state `pivot` has no node"), "{reason}");
}
