//! Hand-derived statics: the stability LP against figures worked out on paper.

use gm_core::Scene;
use gm_core::assess::{ContactKind, ContactMode, assess};
use gm_core::contact::Coords;
use gm_core::math::{Real, vector};
use gm_core::stability::{Solver, StabilityStatus, stability_margin};

/// The paper's 4 x 2 box on a floor with three states, at friction `mu`.
fn box_scene(mu: Real) -> Scene {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/slide-tumble-slide.toml"
    ))
    .expect("the example exists");
    let mut spec: gm_core::scene::SceneSpec = toml::from_str(&text).expect("the example parses");
    spec.friction.environment = mu.into();
    Scene::from_spec(spec).expect("the example is valid")
}

fn state(scene: &Scene, name: &str) -> usize {
    scene.state_index(name).unwrap()
}

#[test]
fn lying_box_shares_its_weight_between_two_corners() {
    // Two corners at x = -2 and x = 2 under a centroid at x = 0: each carries W/2
    // with no friction, so d = min(W/2, f_max - W/2, μ (W/2) / √(1+μ²)).
    for mu in [0.5, 0.2] {
        let scene = box_scene(mu);
        let st = &scene.states()[state(&scene, "lying")];
        let coords = st.coords_from(None, Some(-4.0)).unwrap();
        let pose = st.pose(scene.world().object(), &coords).unwrap();
        assert_eq!(pose.to_array(), [-2.0, 1.0, 0.0]);
        let contacts = st.environment_contacts(scene.world(), &pose, None).unwrap();
        assert_eq!(contacts.len(), 2);
        let m = stability_margin(
            &contacts,
            pose.transform_point(scene.world().object().centroid()),
            1.0,
            true,
        );
        let expect = mu * 0.5 / (1.0 + mu * mu).sqrt();
        assert_eq!(m.status, StabilityStatus::Stable);
        assert!(
            (m.d.unwrap() - expect).abs() < 1e-8,
            "mu {mu}: d {:?} vs {expect}",
            m.d
        );
        // The least-norm rule picks the symmetric split.
        for f in &m.forces {
            assert!((f.x).abs() < 1e-6 && (f.y - 0.5).abs() < 1e-6, "{f:?}");
        }
    }
}

#[test]
fn box_balances_on_its_corner_only_at_the_tipping_point() {
    // The centroid sits above vertex 1 when its offset (-2, 1) is rotated by
    // θ* = atan2(-2, 1) = -63.43°. There the corner alone carries the weight:
    // d = min(W, f_max - W, μ W / √(1+μ²)) = 0.5/√1.25 for μ = 0.5.
    let scene = box_scene(0.5);
    let st = &scene.states()[state(&scene, "pivot")];
    let tip = (-2.0f64).atan2(1.0).to_degrees();
    for (theta, expect) in [
        (tip, Some(0.5 / 1.25f64.sqrt())),
        (tip + 1.0, None),
        (tip - 1.0, None),
    ] {
        let coords = Coords {
            theta,
            slide: Some(2.0),
        };
        let pose = st.pose(scene.world().object(), &coords).unwrap();
        let contacts = st.environment_contacts(scene.world(), &pose, None).unwrap();
        let m = stability_margin(
            &contacts,
            pose.transform_point(scene.world().object().centroid()),
            1.0,
            true,
        );
        match expect {
            Some(d) => {
                assert_eq!(m.status, StabilityStatus::Stable);
                assert!((m.d.unwrap() - d).abs() < 1e-7, "θ {theta}: {:?}", m.d);
                assert!((m.forces[0] - vector(0.0, 1.0)).length() < 1e-6);
            }
            None => assert_eq!(m.status, StabilityStatus::NoEquilibrium, "θ {theta}"),
        }
    }
}

#[test]
fn fingers_on_the_tipping_box_keep_it_balanced() {
    // At the tipping point the corner alone balances the weight, so with two
    // fingers added balance stays possible: d > 0, and the reported forces
    // (by the force rule) sum to the weight.
    let scene = box_scene(0.5);
    let st = state(&scene, "pivot");
    let tip = (-2.0f64).atan2(1.0).to_degrees();
    let coords = Coords {
        theta: tip,
        slide: Some(2.0),
    };
    let a = assess(&scene, st, &coords, &[8.0, 10.5], None, &Solver::default());
    assert_eq!(a.status, StabilityStatus::Stable, "{a:?}");
    let total: (Real, Real) = a.contacts.iter().fold((0.0, 0.0), |s, c| {
        let f = c.force.unwrap();
        (s.0 + f[0], s.1 + f[1])
    });
    assert!(
        total.0.abs() < 1e-8 && (total.1 - 1.0).abs() < 1e-8,
        "{total:?}"
    );
}

#[test]
fn geometry_faults_are_reported_before_any_lp() {
    let scene = box_scene(0.5);
    let pivot = state(&scene, "pivot");
    let cases: [(Real, [Real; 2], &str); 5] = [
        (0.0, [5.0, 9.0], "more than max_gap"), // right side and top, far apart
        (0.0, [4.5, 7.0], "penetrates `floor`"), // a finger low on the right side
        (0.0, [6.0, 8.0], "sits on a vertex"),  // u = 6 is vertex 2
        (0.0, [7.0, 7.5], "overlap"),           // two disks 0.5 apart on the top
        (10.0, [7.0, 9.0], "object penetrates"), // tipped the wrong way into the floor
    ];
    for (theta, fingers, why) in cases {
        let coords = Coords {
            theta,
            slide: Some(2.0),
        };
        let a = assess(&scene, pivot, &coords, &fingers, None, &Solver::default());
        assert_eq!(a.status, StabilityStatus::InvalidGeometry, "{fingers:?}");
        assert_eq!(a.d, None);
        assert!(
            a.reason.as_deref().unwrap().contains(why),
            "{:?} lacks {why}",
            a.reason
        );
    }
}

#[test]
fn a_lying_box_pushed_sideways_slides_with_friction_on_its_cone_edges() {
    // Sliding right on two corners, friction μN opposes the motion at each; a
    // finger on the left edge must supply μW horizontally. With the finger
    // also free to lift by its own friction, the LP finds a positive margin
    // at μ = 0.2, and every environment force lies on its cone edge.
    let scene = box_scene(0.2);
    let lying = state(&scene, "lying");
    let coords = Coords {
        theta: 0.0,
        slide: Some(-4.0),
    };
    let twist = gm_core::math::Twist {
        linear: vector(1.0, 0.0),
        angular: 0.0,
    };
    let a = assess(
        &scene,
        lying,
        &coords,
        &[10.25, 8.0],
        Some(&twist),
        &Solver::default(),
    );
    assert_eq!(a.status, StabilityStatus::Stable, "{a:?}");
    for c in a
        .contacts
        .iter()
        .filter(|c| c.kind == ContactKind::Environment)
    {
        assert_eq!(c.mode, ContactMode::Slide);
        let f = c.force.unwrap();
        assert!((f[0] + 0.2 * f[1]).abs() < 1e-8, "friction -μN: {f:?}");
    }
    // Without motion the same grasp sticks.
    let a = assess(
        &scene,
        lying,
        &coords,
        &[10.25, 8.0],
        None,
        &Solver::default(),
    );
    assert!(a.contacts.iter().all(|c| c.mode == ContactMode::Stick));
}
