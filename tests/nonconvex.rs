//! Non-convex objects and environment polygons: the convex pieces' union is
//! the polygon, the boundary is the polygon's own edges with its convex
//! corners, reflex vertices are no supports in generated or hand-written
//! states, and finger disks keep out of the object near reflex corners.

use gm_core::Scene;
use gm_core::contact::{FingerPoint, GeometryFault, check_geometry};
use gm_core::math::{Pose, Real, Vector, cross, vector};
use gm_core::polygon::{check_simple, convex_pieces, is_reflex, signed_area};
use gm_core::states::boundary::boundary;
use gm_core::world::ElementShape;

#[path = "common/examples.rs"]
mod examples;
#[path = "common/scene.rs"]
mod scene_toml;

use examples::{example_spec as example, example_text};
use scene_toml::SceneToml;

fn pts(p: &[(Real, Real)]) -> Vec<Vector> {
    p.iter().map(|&(x, y)| vector(x, y)).collect()
}

/// Star-shaped polygons with pseudo-random radii (a fixed linear
/// congruential sequence): simple, counter-clockwise, mostly non-convex.
fn stars() -> Vec<Vec<Vector>> {
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 11) as Real / (1u64 << 53) as Real
    };
    (0..40)
        .map(|k| {
            let n = 5 + k % 12;
            (0..n)
                .map(|i| {
                    let phi = std::f64::consts::TAU * (i as Real + 0.4 * next()) / n as Real;
                    let r = 0.3 + 2.0 * next();
                    vector(r * phi.cos(), r * phi.sin())
                })
                .collect()
        })
        .filter(|v: &Vec<Vector>| check_simple(v).is_ok())
        .collect()
}

/// The union of `pieces` is `polygon`: the areas add up, every piece is
/// convex and counter-clockwise, each polygon edge is an edge of exactly one
/// piece, and every other piece edge is a seam that exactly one other piece
/// has the other way round (so no piece edge lies on the outside).
fn assert_union(polygon: &[Vector], pieces: &[Vec<Vector>]) {
    let area = signed_area(polygon);
    let total: Real = pieces.iter().map(|p| signed_area(p)).sum();
    assert!(
        (total - area).abs() <= 1e-9 * area,
        "areas {total} vs {area}"
    );
    let mut edges: Vec<(Vector, Vector)> = Vec::new();
    for p in pieces {
        assert!(signed_area(p) > 0.0, "a piece is clockwise: {p:?}");
        for i in 0..p.len() {
            assert!(
                cross(
                    p[(i + 1) % p.len()] - p[i],
                    p[(i + 2) % p.len()] - p[(i + 1) % p.len()]
                ) >= -1e-12,
                "a piece is not convex: {p:?}"
            );
            edges.push((p[i], p[(i + 1) % p.len()]));
        }
    }
    let n = polygon.len();
    let outline: Vec<(Vector, Vector)> =
        (0..n).map(|i| (polygon[i], polygon[(i + 1) % n])).collect();
    for e in &outline {
        assert_eq!(
            edges.iter().filter(|x| *x == e).count(),
            1,
            "polygon edge {e:?} is not on exactly one piece"
        );
    }
    for e in edges.iter().filter(|e| !outline.contains(e)) {
        let back = (e.1, e.0);
        assert_eq!(
            edges.iter().filter(|x| **x == back).count(),
            1,
            "piece edge {e:?} is neither a polygon edge nor a seam"
        );
    }
}

#[test]
fn the_convex_pieces_union_is_the_polygon() {
    let mut polygons = vec![
        // The L-bracket, the T-shape, the U-channel and the stepped ground.
        pts(&[
            (-1.1, -1.1),
            (1.9, -1.1),
            (1.9, -0.1),
            (-0.1, -0.1),
            (-0.1, 1.9),
            (-1.1, 1.9),
        ]),
        pts(&[
            (-1.5, 0.0),
            (1.5, 0.0),
            (1.5, 0.8),
            (0.4, 0.8),
            (0.4, 2.0),
            (-0.4, 2.0),
            (-0.4, 0.8),
            (-1.5, 0.8),
        ]),
        pts(&[
            (-1.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.2),
            (0.6, 1.2),
            (0.6, 0.4),
            (-0.6, 0.4),
            (-0.6, 1.2),
            (-1.0, 1.2),
        ]),
        pts(&[
            (-4.0, -1.0),
            (12.0, -1.0),
            (12.0, 0.0),
            (4.0, 0.0),
            (4.0, 0.6),
            (-4.0, 0.6),
        ]),
        // A comb with four teeth.
        pts(&[
            (0., 0.),
            (7., 0.),
            (7., 3.),
            (6., 3.),
            (6., 1.),
            (5., 1.),
            (5., 3.),
            (4., 3.),
            (4., 1.),
            (3., 1.),
            (3., 3.),
            (2., 3.),
            (2., 1.),
            (1., 1.),
            (1., 3.),
            (0., 3.),
        ]),
        // A convex hexagon: one piece, itself.
        pts(&[
            (1., 0.),
            (0.5, 0.8),
            (-0.5, 0.8),
            (-1., 0.),
            (-0.5, -0.8),
            (0.5, -0.8),
        ]),
    ];
    polygons.extend(stars());
    assert!(polygons.len() > 30, "the random stars are mostly simple");
    let mut non_convex = 0;
    for v in &polygons {
        check_simple(v).unwrap();
        let pieces = convex_pieces(v).unwrap();
        if (0..v.len()).any(|i| is_reflex(v, i)) {
            non_convex += 1;
            assert!(pieces.len() > 1);
        } else {
            assert_eq!(pieces, vec![v.clone()]);
        }
        assert_union(v, &pieces);
    }
    assert!(non_convex > 25, "{non_convex}");
}

#[test]
fn scenes_keep_the_pieces_of_their_polygons() {
    let scene = Scene::from_spec(example("u-channel")).unwrap();
    let ElementShape::Polygon {
        vertices, pieces, ..
    } = scene.world().environment()[0].shape()
    else {
        panic!("the ground is a polygon")
    };
    assert_union(vertices, pieces);
    assert_eq!(pieces.len(), 2, "{pieces:?}");
    // The object's parry pieces cover its area.
    let object = scene.world().object();
    assert!(!object.is_convex());
    let reflex: Vec<usize> = (0..object.edge_count())
        .filter(|&i| object.is_reflex(i))
        .collect();
    assert_eq!(reflex, [4, 5]);
    let area: Real = object
        .pieces()
        .iter()
        .map(|p| signed_area(p.points()))
        .sum();
    // 2 x 1.2 less the 1.2 x 0.8 channel.
    assert!((area - (2.4 - 0.96)).abs() < 1e-12, "{area}");
    // The weight acts at the area centroid: by hand, the base (2 x 0.4 at
    // y = 0.2) and two walls (0.4 x 0.8 at y = 0.8): (0.16 + 0.512) / 1.44.
    let c = object.centroid();
    assert!(
        c.x.abs() < 1e-12 && (c.y - 0.672 / 1.44).abs() < 1e-12,
        "{c:?}"
    );
}

#[test]
fn a_non_convex_ground_has_its_own_edges_and_only_its_convex_corners() {
    let scene = Scene::from_spec(example("u-channel")).unwrap();
    let b = boundary(scene.world(), scene.length_scale());
    let names: Vec<&str> = b.pieces.iter().map(|p| p.name.as_str()).collect();
    // Every edge of the polygon whole: no seam between its pieces, and none
    // of its edges split by them.
    assert_eq!(
        names,
        [
            "ground.e0",
            "ground.e1",
            "ground.e2",
            "ground.e3",
            "ground.e4",
            "ground.e5"
        ]
    );
    for p in &b.pieces {
        let e = &p.edge;
        assert!(
            e.hi == 0.0 && e.lo < 0.0,
            "{}: {} .. {}",
            p.name,
            e.lo,
            e.hi
        );
    }
    // The riser's foot (vertex 3) is reflex: no corner to pivot on.
    let corners: Vec<&str> = b.corners.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        corners,
        [
            "ground.v0",
            "ground.v1",
            "ground.v2",
            "ground.v4",
            "ground.v5"
        ]
    );
}

#[test]
fn generated_states_of_an_l_bracket_stand_on_no_reflex_vertex() {
    let scene = Scene::from_spec(example("l-bracket")).unwrap();
    let names: Vec<&str> = scene.states().iter().map(|s| s.name()).collect();
    // Vertex 3 is the inner corner: no state rests on it, and the two inner
    // edges cannot lie on the floor (the other leg would be in it).
    assert!(!names.iter().any(|n| n.contains("v3@")), "{names:?}");
    for face in ["e2@floor", "e3@floor"] {
        assert!(!names.contains(&face), "{names:?}");
    }
    for state in ["e0@floor", "e1@floor", "e4@floor", "e5@floor", "v0@floor"] {
        assert!(names.contains(&state), "{state} missing from {names:?}");
    }
    // Upside down on the tips of both legs: two vertices, θ fixed, sliding.
    assert!(names.contains(&"v2@floor+v4@floor"), "{names:?}");
}

/// The L-bracket standing on its foot, and its finger at arc length `u`.
fn l_finger(u: Real) -> (Scene, Pose, gm_core::contact::PlacedFinger) {
    let scene = Scene::from_spec(example("l-bracket")).unwrap();
    let pose = Pose::from_array([0.0, 1.1, 0.0]);
    let r = scene.world().fingers().radius();
    let f = FingerPoint::at(scene.world().object(), u)
        .unwrap()
        .placed(&pose, r);
    (scene, pose, f)
}

#[test]
fn a_finger_disk_that_cuts_into_the_object_near_a_reflex_corner_is_refused() {
    // Edge 2 is the top of the foot, running from (1.9, -0.1) left to the
    // inner corner (-0.1, -0.1) at arc length 6; edge 3 rises from there. A
    // disk of radius 0.4 touching edge 2 at distance a from the corner has its
    // centre a from edge 3's line: it cuts into the upright by 0.4 - a.
    for (a, depth) in [(0.1, 0.3), (0.3, 0.1), (0.39, 0.01)] {
        let (scene, pose, f) = l_finger(6.0 - a);
        match check_geometry(scene.world(), &pose, &[f]) {
            Err(GeometryFault::FingerInObject {
                finger: 0,
                depth: d,
            }) => {
                assert!((d - depth).abs() < 1e-9, "a = {a}: depth {d}")
            }
            other => panic!("a = {a}: {other:?}"),
        }
    }
    for a in [0.41, 0.5, 1.0] {
        let (scene, pose, f) = l_finger(6.0 - a);
        check_geometry(scene.world(), &pose, &[f]).unwrap();
        // On edge 3 too, above the corner.
        let (scene, pose, f) = l_finger(6.0 + a);
        check_geometry(scene.world(), &pose, &[f]).unwrap();
    }
    let (scene, pose, f) = l_finger(6.2);
    assert!(matches!(
        check_geometry(scene.world(), &pose, &[f]),
        Err(GeometryFault::FingerInObject { .. })
    ));
    // The lattice leaves these cells out: at the first state's first valid
    // pose (the bracket standing), of the cells on the two inner edges just
    // the four nearest the corner have no finger.
    let world = scene.world();
    let cells = gm_core::lattice::finger_cells(world.object(), world.fingers()).unwrap();
    let state = &scene.states()[0];
    let sample = (0..state.lattice_size())
        .map(|i| gm_core::lattice::sample_pose(world, state, i, &cells))
        .find(|s| s.pose.is_ok())
        .unwrap();
    for (k, c) in cells
        .iter()
        .enumerate()
        .filter(|(_, c)| c.edge == 2 || c.edge == 3)
    {
        let near = (c.u - 6.0).abs() < 0.4;
        assert_eq!(sample.fingers[k].is_none(), near, "cell {k} at u = {}", c.u);
    }
}

#[test]
fn no_finger_rolls_over_a_reflex_vertex() {
    let scene = Scene::from_spec(example("l-bracket")).unwrap();
    let world = scene.world();
    let cells = gm_core::lattice::finger_cells(world.object(), world.fingers()).unwrap();
    let last_on = |edge: usize| cells.iter().rposition(|c| c.edge == edge).unwrap() as u16;
    let r = world.fingers().radius();
    // Over vertex 1 (convex, from edge 0 to edge 1) a disk rolls; over
    // vertex 3 (reflex, from edge 2 to edge 3) it cannot.
    let path = gm_core::contact::finger::finger_path(
        world.object(),
        &cells,
        last_on(0),
        last_on(0) + 1,
        r,
        3,
    );
    assert!(path.is_some());
    let path = gm_core::contact::finger::finger_path(
        world.object(),
        &cells,
        last_on(2),
        last_on(2) + 1,
        r,
        3,
    );
    assert!(path.is_none());
}

fn with_state(example_name: &str, state: &str) -> gm_core::error::Result<Scene> {
    let text = example_text(example_name);
    Scene::from_toml_str(&format!("{text}\n{state}"))
}

#[test]
fn hand_written_states_on_reflex_vertices_are_refused_with_the_reason() {
    let err = with_state(
        "l-bracket",
        "[[state]]\nname = \"inner\"\ncontacts = [{ vertex = 3, on = \"floor\" }]\ntheta = { from = 0.0, to = 10.0, step = 5.0 }\nslide = 0.0\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("state[0].contacts[0].vertex")
            && err.contains("object vertex 3 is reflex")
            && err.contains("cannot rest on an environment edge"),
        "{err}"
    );
    let err = with_state(
        "u-channel",
        "[[state]]\nname = \"foot\"\ncontacts = [{ env_vertex = \"ground.3\", on_edge = 0 }]\ntheta = 0.0\nslide = 0.5\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("state[0].contacts[0].env_vertex")
            && err.contains("`ground.3` is a reflex corner")
            && err.contains("no object edge can rest on it"),
        "{err}"
    );
    // The convex corner next to it is a corner to rest on.
    with_state(
        "u-channel",
        "[[state]]\nname = \"edge\"\ncontacts = [{ env_vertex = \"ground.4\", on_edge = 0 }]\ntheta = { from = -10.0, to = 0.0, step = 5.0 }\nslide = 0.5\n",
    )
    .unwrap();
}

/// The U-channel upside down on a floor, both feet down.
fn cap() -> SceneToml {
    SceneToml::box_on_floor()
        .vertices(&U)
        .workspace([0.0, -0.5], [9.0, 4.0])
        .fingers(2, 0.3, 1.0, 0.2)
        .planner("slide_step", "0.5")
        .start([2.0, 1.2, 180.0])
        .goal([5.0, 1.2, 180.0])
}

/// The U-channel: 2 wide, 1.2 high, its channel 1.2 wide and 0.8 deep.
const U: [[Real; 2]; 8] = [
    [-1.0, 0.0],
    [1.0, 0.0],
    [1.0, 1.2],
    [0.6, 1.2],
    [0.6, 0.4],
    [-0.6, 0.4],
    [-0.6, 1.2],
    [-1.0, 1.2],
];

#[test]
fn an_upside_down_u_slides_on_both_feet_in_one_state() {
    let scene = Scene::from_toml_str(&cap().toml()).unwrap();
    let names: Vec<&str> = scene.states().iter().map(|s| s.name()).collect();
    // Both feet flush: one state with both faces; the vertex pairs it
    // covers (v2+v6, v2+v7, v3+v6, v3+v7 on the floor) are not kept.
    assert!(names.contains(&"e2@floor+e6@floor"), "{names:?}");
    assert!(
        !names
            .iter()
            .any(|n| n.matches("@floor").count() == 2 && n.starts_with('v')),
        "{names:?}"
    );
    let plan = gm_core::Planner::new(&scene).plan().unwrap();
    assert_eq!(plan.status, gm_core::PlanStatus::Found, "{:?}", plan.reason);
    // The cheapest plan slides it on its feet: every step in that state,
    // with four floor contacts (each foot's two ends).
    for step in &plan.steps {
        assert_eq!(step.state, "e2@floor+e6@floor");
        let floor = step
            .stability
            .contacts
            .iter()
            .filter(|c| c.kind == gm_core::assess::ContactKind::Environment)
            .count();
        assert_eq!(floor, 4);
    }
    // On both feet it stands on its own: by symmetry each foot's two ends
    // carry a quarter of the weight each.
    let state = scene.state_index("e2@floor+e6@floor").unwrap();
    let coords = scene.states()[state].coords_from(None, Some(2.0)).unwrap();
    let report = gm_core::assess::assess(
        &scene,
        state,
        &coords,
        &[],
        None,
        &gm_core::stability::Solver::default(),
    );
    assert!(report.d.unwrap() > 0.0, "{report:?}");
    for c in &report.contacts {
        let f = c.force.unwrap();
        assert!(f[0].abs() < 1e-9 && (f[1] - 0.25).abs() < 1e-9, "{f:?}");
    }
}

#[test]
fn hand_written_faces_on_one_line_slide_and_apart_ones_are_refused() {
    let feet = "name = \"feet\"\ncontacts = [{ edge = 2, on = \"floor\" }, { edge = 6, on = \"floor\" }]\nslide = { from = 1.0, to = 3.0, step = 0.5 }\n";
    let scene = Scene::from_toml_str(&cap().state(feet).toml()).unwrap();
    let st = &scene.states()[0];
    assert_eq!(st.degrees_of_freedom(), 1);
    let refused = |state: String| {
        Scene::from_toml_str(&cap().state(&state).toml())
            .unwrap_err()
            .to_string()
    };
    // Without `slide` the position along the floor is not given.
    let err = refused(feet.replace("slide = { from = 1.0, to = 3.0, step = 0.5 }\n", ""));
    assert!(
        err.contains("state[0].slide") && err.contains("parallel lines"),
        "{err}"
    );
    // A face and a vertex on a line parallel to it but not on it: edge 2
    // (a foot) and vertex 4 (inside the channel, 0.8 above the feet).
    let err = refused(feet.replace(
        "{ edge = 6, on = \"floor\" }",
        "{ vertex = 0, on = \"floor\" }",
    ));
    assert!(
        err.contains("state[0].contacts[1]")
            && err.contains("1.200000 away")
            && err.contains("cannot touch both"),
        "{err}"
    );
    // A face's own end listed again would count twice.
    let err = refused(feet.replace(
        "{ edge = 6, on = \"floor\" }",
        "{ vertex = 3, on = \"floor\" }",
    ));
    assert!(
        err.contains("state[0].contacts[1]") && err.contains("an end of the face"),
        "{err}"
    );
    // A corner first: its slide must stay on its object edge. A channel
    // upright under a ledge that touches its top edge 6 (2 long), on the floor.
    let hook = cap()
        .vertices(&[
            [-1.0, 0.0],
            [-0.6, 0.0],
            [-0.6, 0.8],
            [0.6, 0.8],
            [0.6, 0.0],
            [1.0, 0.0],
            [1.0, 1.2],
            [-1.0, 1.2],
        ])
        .polygon("hook", &[[-5.0, 1.2], [3.0, 1.2], [3.0, 3.0], [-5.0, 3.0]])
        .start([2.0, 0.0, 0.0])
        .goal([2.5, 0.0, 0.0]);
    let under = |slide: &str| {
        hook.clone()
            .state(&format!(
                "name = \"under\"\ncontacts = [{{ env_vertex = \"hook.1\", on_edge = 6 }}, {{ edge = 0, on = \"floor\" }}]\nslide = {slide}\n"
            ))
            .toml()
    };
    let err = Scene::from_toml_str(&under("{ from = 0.0, to = 9.0, step = 0.5 }"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("state[0].slide") && err.contains("must lie in [0, 2]"),
        "{err}"
    );
    let scene = Scene::from_toml_str(&under("{ from = 0.0, to = 2.0, step = 0.5 }")).unwrap();
    assert_eq!(scene.states()[0].degrees_of_freedom(), 1);
}

#[test]
fn a_corner_on_a_convex_vertex_is_no_pair_of_contacts_but_one_in_a_notch_is() {
    // Generated: the step's edge (`ground.v4`) on object edges 0 and 1 puts it
    // on vertex 1, convex: no such state.
    let scene = Scene::from_spec(example("u-channel")).unwrap();
    let names: Vec<&str> = scene.states().iter().map(|s| s.name()).collect();
    assert!(!names.contains(&"e0@ground.v4+e1@ground.v4"), "{names:?}");
    assert!(names.contains(&"e0@ground.v4"), "{names:?}");
    // Hand-written, it is refused with the reason.
    let err = with_state(
        "u-channel",
        "[[state]]\nname = \"tip\"\ncontacts = [{ env_vertex = \"ground.4\", on_edge = 0 }, { env_vertex = \"ground.4\", on_edge = 1 }]\ntheta = { from = -10.0, to = 0.0, step = 5.0 }\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("state[0].contacts[1]") && err.contains("vertex 1, which is convex"),
        "{err}"
    );
    // On edges 3 and 4 it would sit on vertex 4, reflex, the inside corner
    // of the channel: two real contacts, so that pair is accepted.
    with_state(
        "u-channel",
        "[[state]]\nname = \"notch\"\ncontacts = [{ env_vertex = \"ground.4\", on_edge = 3 }, { env_vertex = \"ground.4\", on_edge = 4 }]\ntheta = { from = 170.0, to = 180.0, step = 5.0 }\n",
    )
    .unwrap();
}

#[test]
fn the_finger_fit_bound_counts_notches_whose_trim_fits_and_not_slits() {
    // An L, 2.5 on its outer sides and 0.4 thick: P = 10, one reflex right
    // angle whose edges (2.1 long) take the trim r·tan(45°) = r for r ≤ 1.05.
    // The disk centres' curve is then at most 10 + r(2π + π/2) - 2r = 10 +
    // 5.854r. Eight fingers need 16r: at r = 1 that is 16, over 15.854 (but
    // under the convex bound 10 + 2πr = 16.28); at r = 0.98, 15.68 of 15.74
    // fit.
    let l = [
        [0.0, 0.0],
        [2.5, 0.0],
        [2.5, 0.4],
        [0.4, 0.4],
        [0.4, 2.5],
        [0.0, 2.5],
    ];
    let text = |r: Real| {
        cap()
            .fingers(8, r, 1.0, 0.2)
            .vertices(&l)
            .start([3.0, 0.0, 0.0])
            .goal([5.0, 0.0, 0.0])
            .toml()
    };
    let err = Scene::from_toml_str(&text(1.0)).unwrap_err().to_string();
    assert!(
        err.contains("fingers.radius") && err.contains("cannot fit"),
        "{err}"
    );
    assert!(err.contains("15.85"), "{err}");
    Scene::from_toml_str(&text(0.98)).unwrap();
    // A slit 0.02 wide and 0.3 deep in a 2 x 1 box: its reflex turns are
    // nearly half-turns whose trim cannot fit, so they shorten nothing.
    let slit = cap()
        .vertices(&[
            [-1.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.01, 1.0],
            [0.01, 0.7],
            [-0.01, 0.7],
            [-0.01, 1.0],
            [-1.0, 1.0],
        ])
        .toml();
    Scene::from_toml_str(&slit).unwrap();
}
