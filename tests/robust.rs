//! Margins over a box of friction, weight and centre of mass
//! (`stability::robust`), plans that hold over it and their certificates
//! (`certify`): every exactness claim against dense sampling with clarabel,
//! certified plan steps against dense sampling, and the scene keys' errors.

use gm_core::assess::{Configuration, configuration};
use gm_core::certify::certify_plan;
use gm_core::contact::finger;
use gm_core::contact::{Axis, Coords, FingerPoint};
use gm_core::math::{Pose, Real, Vector, vector};
use gm_core::plan::{Plan, StepKind};
use gm_core::stability::robust::{Bound, Interval, Uncertainty, worst_margin};
use gm_core::stability::{Contact, Mode, Solver, stability_margin};
use gm_core::{Error, Planner, Scene};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

#[path = "common/examples.rs"]
mod examples;

use examples::{example, example_path};

/// The worst margin, by the dense solver, over `u` of the box at the
/// origin held by `contacts`, its first two on the environment.
fn worst_on_box(contacts: &[Contact], u: &Uncertainty) -> gm_core::stability::robust::RobustMargin {
    worst_margin(
        &Solver::Dense,
        contacts,
        2,
        &Pose::from_array([0.0; 3]),
        u,
        false,
    )
}

fn plan(scene: &Scene) -> Plan {
    let p = Planner::new(scene).plan().unwrap();
    assert_eq!(p.status, gm_core::PlanStatus::Found, "{:?}", p.reason);
    p
}

/// The LP's d by clarabel, with μ of the first `env` contacts `mu_env` and
/// of the rest `mu_f`, weight `w` at `com` (world).
fn reference(
    contacts: &[Contact],
    env: usize,
    mu_env: Real,
    mu_f: Real,
    com: Vector,
    w: Real,
) -> Real {
    let mu: Vec<Real> = (0..contacts.len())
        .map(|i| if i < env { mu_env } else { mu_f })
        .collect();
    reference_each(contacts, &mu, com, w)
}

fn floor(x: Real, mode: Mode) -> Contact {
    Contact {
        point: vector(x, 0.0),
        normal: vector(0.0, 1.0),
        mu: 0.5,
        fmax: 10.0,
        mode,
    }
}

fn finger(point: Vector, normal: Vector) -> Contact {
    Contact {
        point,
        normal,
        mu: 0.5,
        fmax: 10.0,
        mode: Mode::Stick,
    }
}

fn mu_box(env: Interval) -> Uncertainty {
    Uncertainty {
        mu_environment: Some(env),
        ..Uncertainty::nominal(1.0, vector(0.0, 1.0), 0.0)
    }
}

/// The least of `f` over `n` evenly spaced values of `interval`.
fn sampled_min(interval: Interval, n: usize, f: impl Fn(Real) -> Real) -> Real {
    (0..n)
        .map(|k| f(interval.lo + (interval.hi - interval.lo) * k as Real / (n - 1) as Real))
        .fold(Real::INFINITY, Real::min)
}

#[test]
fn sticking_only_the_low_end_decides() {
    // A box on two floor corners pushed sideways by a finger on its left
    // face: friction must carry the push, so d grows with μ_env.
    let contacts = [
        floor(-2.0, Mode::Stick),
        floor(2.0, Mode::Stick),
        finger(vector(-2.0, 1.0), vector(1.0, 0.0)),
    ];
    let interval = Interval::new(0.05, 1.5);
    let r = worst_on_box(&contacts, &mu_box(interval));
    assert_eq!(r.bound, Bound::Exact);
    assert_eq!(r.at.mu_environment, Some(0.05));
    let sampled = sampled_min(interval, 200, |mu| {
        reference(&contacts, 2, mu, 0.5, vector(0.0, 1.0), 1.0)
    });
    assert!((r.d - sampled).abs() < 1e-7, "{} vs {sampled}", r.d);
    // The claim would fail for a single cone side: its margin falls with μ
    // (see the unit test in stability::robust); here d never does.
    let d = |mu| reference(&contacts, 2, mu, 0.5, vector(0.0, 1.0), 1.0);
    assert!(d(1.5) >= d(0.05));
}

#[test]
fn weight_and_centre_of_mass_the_vertices_decide() {
    // Two corners and a finger pressing down on the top face: the worst
    // case over a square region of the centre of mass and a weight interval.
    let contacts = [
        floor(-2.0, Mode::Stick),
        floor(2.0, Mode::Stick),
        finger(vector(0.5, 2.0), vector(0.0, -1.0)),
    ];
    let region = vec![
        vector(-1.5, 0.5),
        vector(1.8, 0.5),
        vector(1.8, 1.5),
        vector(-1.5, 1.5),
    ];
    let u = Uncertainty {
        weight: Interval::new(0.5, 3.0),
        centers: region.clone(),
        ..Uncertainty::nominal(1.0, vector(0.0, 1.0), 0.0)
    };
    let r = worst_on_box(&contacts, &u);
    assert_eq!(r.bound, Bound::Exact);
    // Dense sampling of the box: 200 weights, 60 points inside the region.
    let mut rng = StdRng::seed_from_u64(7);
    let mut least = Real::INFINITY;
    for k in 0..200 {
        let w = 0.5 + 2.5 * k as Real / 199.0;
        for _ in 0..60 {
            let c = vector(rng.random_range(-1.5..1.8), rng.random_range(0.5..1.5));
            least = least.min(reference(&contacts, 2, 0.5, 0.5, c, w));
        }
    }
    assert!(r.d <= least + 1e-7, "{} above sampled {least}", r.d);
    // The worst case is at a corner: the sampled minimum approaches it.
    let corner = region
        .iter()
        .flat_map(|&c| [0.5, 3.0].map(|w| reference(&contacts, 2, 0.5, 0.5, c, w)))
        .fold(Real::INFINITY, Real::min);
    assert!((r.d - corner).abs() < 1e-7);
    // Had the centroid alone been checked, the margin would be larger: the
    // region matters.
    let nominal = reference(&contacts, 2, 0.5, 0.5, vector(0.0, 1.0), 1.0);
    assert!(nominal > r.d + 1e-3);
}

#[test]
fn of_the_centres_only_world_x_matters_and_its_extremes_decide() {
    // A box on two corners with two fingers, turned by 0.6 rad, and an
    // irregular region: the premise of Fact 2b (the same d for centres of
    // equal world x), then the least over the region's vertices by clarabel
    // against worst_margin, which solves only the extremes of world x.
    let pose = Pose::from_array([0.3, -0.2, 0.6]);
    let contacts = [
        floor(-2.0, Mode::Stick),
        floor(2.0, Mode::Stick),
        finger(vector(-2.0, 1.2), vector(1.0, 0.0)),
        finger(vector(0.5, 2.0), vector(0.0, -1.0)),
    ];
    let d_at = |c: Vector, w: Real| reference(&contacts, 2, 0.5, 0.5, c, w);
    for (a, b) in [
        (vector(0.2, 0.3), vector(0.2, 1.7)),
        (vector(-0.6, 0.9), vector(-0.6, 0.1)),
    ] {
        assert!((d_at(a, 1.0) - d_at(b, 1.0)).abs() < 1e-7, "{a:?} {b:?}");
    }
    let region: Vec<Vector> = (0..9)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as Real / 9.0;
            let r = 0.4 + 0.15 * (3.0 * a).cos();
            vector(0.1 + r * a.cos(), 1.0 + 0.8 * r * a.sin())
        })
        .collect();
    for weight in [Interval::point(1.0), Interval::new(0.6, 2.5)] {
        let u = Uncertainty {
            weight,
            centers: region.clone(),
            ..Uncertainty::nominal(1.0, vector(0.0, 1.0), 0.0)
        };
        let identity = Pose::from_array([0.0; 3]);
        let world = turned_contacts(&contacts, &pose);
        for (c, p) in [(&contacts[..], identity), (&world[..], pose)] {
            let r = worst_margin(&Solver::Dense, c, 2, &p, &u, false);
            assert_eq!(r.bound, Bound::Exact);
            let all = region
                .iter()
                .flat_map(|&v| [weight.lo, weight.hi].map(|w| (v, w)))
                .map(|(v, w)| reference(c, 2, 0.5, 0.5, p.transform_point(v), w))
                .fold(Real::INFINITY, Real::min);
            assert!((r.d - all).abs() < 1e-7, "{} against {all}", r.d);
            // The two vertices of least and greatest world x alone give it
            // (where d is flat in x another may be reported, at the same d).
            let by_x = |sign: Real| {
                region
                    .iter()
                    .copied()
                    .min_by(|a, b| {
                        (sign * p.transform_point(*a).x)
                            .total_cmp(&(sign * p.transform_point(*b).x))
                    })
                    .unwrap()
            };
            let ends = [by_x(1.0), by_x(-1.0)]
                .iter()
                .flat_map(|&v| [weight.lo, weight.hi].map(|w| (v, w)))
                .map(|(v, w)| reference(c, 2, 0.5, 0.5, p.transform_point(v), w))
                .fold(Real::INFINITY, Real::min);
            assert!((ends - all).abs() < 1e-7, "{ends} against {all}");
        }
    }
}

/// `contacts` (object frame) in the world at `pose`.
fn turned_contacts(contacts: &[Contact], pose: &Pose) -> Vec<Contact> {
    contacts
        .iter()
        .map(|c| Contact {
            point: pose.transform_point(c.point),
            normal: pose.rotation().apply(c.normal),
            ..*c
        })
        .collect()
}

#[test]
fn one_sliding_contact_the_ends_decide() {
    // A box sliding right on its two floor corners (one friction wrench) and
    // pushed by a finger low on its left face: too little μ and the finger
    // must push hard... too much and it cannot push enough before f_max.
    let slide = Mode::Slide { sigma: -1.0 };
    let contacts = [
        floor(-2.0, slide),
        floor(2.0, slide),
        Contact {
            fmax: 0.8,
            ..finger(vector(-2.0, 0.5), vector(1.0, 0.0))
        },
    ];
    let interval = Interval::new(0.1, 1.2);
    let r = worst_on_box(&contacts, &mu_box(interval));
    assert_eq!(r.bound, Bound::Exact);
    let d = |mu| reference(&contacts, 2, mu, 0.5, vector(0.0, 1.0), 1.0);
    let sampled = sampled_min(interval, 400, d);
    assert!((r.d - sampled).abs() < 1e-7, "{} vs {sampled}", r.d);
    // Not monotone: here the high end decides, where Fact 1 would take the low.
    assert!(d(1.2) < d(0.1), "{} {}", d(1.2), d(0.1));
    assert_eq!(r.at.mu_environment, Some(1.2));
}

#[test]
fn sliding_and_sticking_sharing_mu_get_a_proved_lower_bound() {
    // One corner slides, a side contact of the same μ sticks: the piece LP.
    let contacts = [
        floor(2.0, Mode::Slide { sigma: 1.0 }),
        Contact {
            point: vector(-2.0, 1.0),
            normal: vector(1.0, 0.0),
            ..floor(0.0, Mode::Stick)
        },
        finger(vector(0.0, 2.0), vector(0.0, -1.0)),
        finger(vector(2.0, 1.5), vector(-1.0, 0.0)),
    ];
    let interval = Interval::new(0.2, 0.8);
    let u = Uncertainty {
        d_min: 0.01,
        ..mu_box(interval)
    };
    let r = worst_on_box(&contacts, &u);
    assert_eq!(r.bound, Bound::Lower);
    let sampled = sampled_min(interval, 300, |mu| {
        reference(&contacts, 2, mu, 0.5, vector(0.0, 1.0), 1.0)
    });
    assert!(
        r.d <= sampled + 1e-7,
        "bound {} above sampled {sampled}",
        r.d
    );
    if r.d > u.d_min {
        assert!(sampled > u.d_min);
    }
}

/// The LP's d by clarabel with each contact's own μ.
fn reference_each(contacts: &[Contact], mu: &[Real], com: Vector, w: Real) -> Real {
    let c: Vec<Contact> = contacts
        .iter()
        .zip(mu)
        .map(|(c, &mu)| Contact { mu, ..*c })
        .collect();
    stability_margin(&c, com, w, false).value()
}

#[test]
fn several_wrenches_sharing_mu_are_bounded_by_the_corners() {
    // Fact 4: a box in a corner whose floor and wall contacts slide (two
    // friction wrenches), or one slides and one sticks, with random fingers
    // and intervals. The bound is never above dense sampling of the true μ
    // by clarabel. On the whole interval it is the least of the corners'
    // LPs (each contact's μ at an end, sticking ones at the low end), also
    // by clarabel: the corners decided, not the piece LP. With d_min set
    // between that bound and the sampled least, the interval must be split,
    // and what is then certified must still hold.
    let mut rng = StdRng::seed_from_u64(4);
    let (mut cases, mut by_corners, mut interior, mut split) = (0, 0, 0, 0);
    while cases < 120 {
        let floor_mode = Mode::Slide {
            sigma: if rng.random_bool(0.5) { 1.0 } else { -1.0 },
        };
        let wall_mode = if rng.random_bool(0.7) {
            Mode::Slide {
                sigma: if rng.random_bool(0.5) { 1.0 } else { -1.0 },
            }
        } else {
            Mode::Stick
        };
        let contacts = [
            floor(rng.random_range(-2.0..2.0), floor_mode),
            Contact {
                point: vector(-2.0, rng.random_range(0.2..1.8)),
                normal: vector(1.0, 0.0),
                ..floor(0.0, wall_mode)
            },
            finger(
                vector(rng.random_range(-1.5..1.5), 2.0),
                vector(rng.random_range(-0.5..0.5), -1.0).normalize(),
            ),
            finger(
                vector(2.0, rng.random_range(0.2..1.8)),
                vector(-1.0, rng.random_range(-0.5..0.5)).normalize(),
            ),
        ];
        let lo = rng.random_range(0.1..0.6);
        let interval = Interval::new(lo, lo + rng.random_range(0.05..0.4));
        let com = vector(0.0, 1.0);
        let d = |mu| reference(&contacts, 2, mu, 0.5, com, 1.0);
        let (at_lo, at_hi) = (d(interval.lo), d(interval.hi));
        if at_lo.min(at_hi) <= 0.01 {
            // Fails at an end: nothing to certify.
            continue;
        }
        cases += 1;
        let sampled = sampled_min(interval, 200, d);
        interior += usize::from(sampled < at_lo.min(at_hi) - 1e-6);
        let u = Uncertainty {
            d_min: 0.01,
            ..mu_box(interval)
        };
        let r = worst_on_box(&contacts, &u);
        assert_eq!(r.bound, Bound::Lower);
        assert!(
            r.d <= sampled + 1e-7,
            "case {cases}: bound {} above sampled {sampled} on {interval:?}",
            r.d
        );
        // The corners: the floor's μ and (if it slides) the wall's at
        // either end, a sticking wall at the low end.
        let ends = [interval.lo, interval.hi];
        let walls: &[Real] = if wall_mode == Mode::Stick {
            &ends[..1]
        } else {
            &ends
        };
        let corners = ends
            .iter()
            .flat_map(|&f| walls.iter().map(move |&w| [f, w, 0.5, 0.5]))
            .map(|mu| reference_each(&contacts, &mu, com, 1.0))
            .fold(Real::INFINITY, Real::min);
        if r.d > u.d_min && (r.d - corners).abs() < 1e-6 {
            by_corners += 1;
        }
        // Between the whole interval's bound and the sampled least: only
        // pieces can certify.
        if sampled - r.d > 1e-3 {
            let tight = Uncertainty {
                d_min: 0.5 * (r.d + sampled),
                ..u
            };
            let r2 = worst_on_box(&contacts, &tight);
            assert!(
                r2.d <= sampled + 1e-7,
                "case {cases}: split bound {} above {sampled}",
                r2.d
            );
            if r2.d > tight.d_min {
                split += 1;
                assert!(sampled > tight.d_min);
            }
        }
    }
    eprintln!(
        "{by_corners} of {cases} by the corners, {split} after splitting, {interior} with an interior least"
    );
    assert!(
        by_corners >= 60,
        "{by_corners} of {cases} decided by the corners"
    );
    assert!(split >= 20, "{split} certified after splitting");
    // Cases whose least lies inside the interval, where the interval's two
    // ends alone would claim too much.
    assert!(interior >= 2, "{interior} cases with an interior least");
}

/// Every configuration `certify` checks for a step, as (state, coords,
/// fingers, twist): the node, the displacement arc's points under its
/// motion, a regrasp's hold.
fn checked(scene: &Scene, plan: &Plan) -> Vec<Configuration> {
    let object = scene.world().object();
    let mut out = Vec::new();
    let mut prev: Option<(usize, Coords)> = None;
    for step in &plan.steps {
        let s = scene.state_index(&step.state).unwrap();
        let base = scene.states()[s].lattice_coords(0);
        let coords = Coords {
            theta: step.coords.get("theta").copied().unwrap_or(base.theta),
            slide: step.coords.get("slide").copied().or(base.slide),
        };
        let us: Vec<Real> = step.stability.fingers.iter().map(|f| f.u).collect();
        out.extend(configuration(scene, s, &coords, &us, None, &[]).ok());
        match (step.kind, &prev) {
            (StepKind::Displace, Some((ps, from))) if *ps == s => {
                let axis = if coords.theta != from.theta {
                    Axis::Theta
                } else {
                    Axis::Slide
                };
                let delta = coords.get(axis) - from.get(axis);
                let m = scene.planner().arc_samples;
                for k in 0..m + 2 {
                    let q = from.lerp(&coords, k as Real / (m + 1) as Real);
                    let st = &scene.states()[s];
                    let pose = st.pose(object, &q).unwrap();
                    let twist = st.twist(object, &q, &pose, axis).scaled(delta);
                    out.extend(configuration(scene, s, &q, &us, Some(&twist), &[]).ok());
                }
            }
            (StepKind::Regrasp, _) => {
                let f = step.finger_moved.unwrap();
                let others: Vec<Real> = us
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != f)
                    .map(|(_, &u)| u)
                    .collect();
                out.extend(configuration(scene, s, &coords, &others, None, &[]).ok());
            }
            _ => {}
        }
        prev = Some((s, coords));
    }
    out
}

/// Dense sampling of a certified plan: 200 values of μ_env and, where the
/// scene has a region, 50 centres of mass inside it (each paired with
/// random values of the other parameters), every LP by clarabel.
fn check_by_sampling(scene: &Scene, plan: &Plan) {
    let u = scene.world().uncertainty();
    let d_min = scene.planner().d_min;
    let mu_env = u
        .mu_environment
        .unwrap_or(Interval::point(scene.world().mu_environment()));
    let mu_f = u
        .mu_fingers
        .unwrap_or(Interval::point(scene.world().fingers().mu()));
    let mut rng = StdRng::seed_from_u64(11);
    // Points of the region: convex combinations of its vertices.
    let com = |rng: &mut StdRng| {
        let w: Vec<Real> = u
            .centers
            .iter()
            .map(|_| rng.random_range(0.0..1.0))
            .collect();
        let sum: Real = w.iter().sum();
        u.centers
            .iter()
            .zip(&w)
            .fold(vector(0.0, 0.0), |a, (c, w)| a + *c * (*w / sum))
    };
    let mut samples = Vec::new();
    for k in 0..200 {
        let m = mu_env.lo + (mu_env.hi - mu_env.lo) * k as Real / 199.0;
        let c = com(&mut rng);
        samples.push((
            m,
            rng.random_range(mu_f.lo..=mu_f.hi),
            rng.random_range(u.weight.lo..=u.weight.hi),
            c,
        ));
    }
    if u.centers.len() > 1 {
        for &c in u.centers.iter() {
            samples.push((mu_env.lo, mu_f.lo, u.weight.hi, c));
        }
        for _ in 0..50 {
            let c = com(&mut rng);
            samples.push((
                rng.random_range(mu_env.lo..=mu_env.hi),
                mu_f.lo,
                u.weight.lo,
                c,
            ));
        }
    }
    assert!(
        plan.steps
            .iter()
            .all(|s| s.robust.as_ref().is_some_and(|r| r.holds))
    );
    for cfg in checked(scene, plan) {
        for &(m, mf, w, c) in &samples {
            let d = reference(
                &cfg.contacts,
                cfg.environment,
                m,
                mf,
                cfg.pose.transform_point(c),
                w,
            );
            assert!(
                d > d_min,
                "d {d} ≤ d_min at μ_env {m}, μ_f {mf}, W {w}, c {c:?}"
            );
        }
    }
}

#[test]
fn tumbling_over_a_friction_interval_takes_the_regrasps_the_low_end_needs() {
    let boxed = example("tumbling", &[("friction.environment", "[0.2, 0.5]")]);
    let low = example("tumbling", &[("friction.environment", "0.2")]);
    let high = example("tumbling", &[("friction.environment", "0.5")]);
    let (pb, pl, ph) = (plan(&boxed), plan(&low), plan(&high));
    assert_eq!(ph.summary.regrasps, 0);
    assert_eq!(pl.summary.regrasps, 2);
    assert_eq!(pb.summary.regrasps, pl.summary.regrasps);
    // Sticking only: the low end decides every node and arc, so the plan
    // is the low end's, step for step.
    assert_eq!(pb.summary.cost, pl.summary.cost);
    for s in &pb.steps {
        let r = s.robust.as_ref().unwrap();
        assert_eq!(r.bound, Bound::Exact);
        assert_eq!(r.at.mu_environment, Some(0.2));
    }
    check_by_sampling(&boxed, &pb);

    // The μ 0.5 plan fails over the box, below a μ between 0.2 and 0.5.
    let set = [("friction.environment".to_string(), "[0.2, 0.5]".to_string())];
    let cert = certify_plan(&ph, &set, &Solver::Dense).unwrap();
    assert!(!cert.holds);
    let [lo, _] = cert.mu_environment_range.unwrap();
    assert!(lo > 0.2 && lo < 0.5, "{lo}");
    assert!(cert.summary().contains(&format!("fails below {lo:.3}")));
    // Just above the named μ it holds and just below it fails, each by the
    // clarabel LPs of every checked configuration.
    let at = |mu: Real| {
        let s = example("tumbling", &[("friction.environment", &mu.to_string())]);
        checked(&s, &ph).iter().all(|cfg| {
            reference(
                &cfg.contacts,
                cfg.environment,
                mu,
                0.5,
                cfg.pose
                    .transform_point(s.world().object().center_of_mass()),
                1.0,
            ) > s.planner().d_min
        })
    };
    assert!(at(lo + 1e-3));
    assert!(!at(lo - 2e-3));
    // The box plan itself holds over the box.
    let cert = certify_plan(&pb, &set, &Solver::Dense).unwrap();
    assert!(cert.holds, "{}", cert.summary());
}

#[test]
fn a_centre_of_mass_region_plans_more_conservatively() {
    // At μ_env 0.2 the tumbling plan's regrasps leave little margin.
    let mu = ("friction.environment", "0.2");
    let scene = example("tumbling", &[mu, ("object.center_of_mass_region", "0.05")]);
    let centroid = example("tumbling", &[mu]);
    let (pr, pc) = (plan(&scene), plan(&centroid));
    check_by_sampling(&scene, &pr);
    // Other finger places: the region's plan is not the centroid's.
    let places = |p: &Plan| -> Vec<Vec<Real>> {
        p.steps
            .iter()
            .map(|s| s.stability.fingers.iter().map(|f| f.u).collect())
            .collect()
    };
    assert_ne!(places(&pr), places(&pc));
    // The centroid's plan does not hold over the region; the region's does.
    let set = [(
        "object.center_of_mass_region".to_string(),
        "0.05".to_string(),
    )];
    let cert = certify_plan(&pc, &set, &Solver::Dense).unwrap();
    assert!(!cert.holds, "{}", cert.summary());
    assert!(certify_plan(&pr, &set, &Solver::Dense).unwrap().holds);
}

#[test]
fn sliding_plans_hold_by_sampling() {
    // The box slides on two corners (Fact 3), tumbles (Fact 1) and slides.
    let scene = example(
        "slide-tumble-slide",
        &[
            ("friction.environment", "[0.4, 0.5]"),
            ("object.weight", "[0.8, 1.2]"),
        ],
    );
    let p = plan(&scene);
    check_by_sampling(&scene, &p);
}

#[test]
fn a_box_sliding_into_a_corner_holds_by_sampling() {
    // Floor and wall contacts slide at once (two friction wrenches sharing
    // μ_env): those steps rest on fact 4's corners, a lower bound.
    let scene = example("corner", &[("friction.environment", "[0.4, 0.5]")]);
    let p = plan(&scene);
    let lower = p
        .steps
        .iter()
        .filter(|s| s.robust.as_ref().is_some_and(|r| r.bound == Bound::Lower))
        .count();
    assert!(lower > 0, "no step rests on a lower bound");
    check_by_sampling(&scene, &p);
}

#[test]
fn a_region_across_a_notch_is_outside_the_object() {
    // The tumbling box with a narrow slot cut down from its top at
    // x in [0.3, 0.4], to y = -0.5. The region, a band across the slot, has
    // every vertex and edge midpoint inside the box and no corner of the
    // box inside it, yet it is not inside: the slot's sides cross it.
    let path = format!(
        "{}/../../examples/tumbling.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let notched = "[[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [0.4, 1.0], [0.4, -0.5], [0.3, -0.5], [0.3, 1.0], [-2.0, 1.0]]";
    let set = |region: &str| {
        vec![
            ("object.vertices".to_string(), notched.to_string()),
            (
                "object.center_of_mass_region".to_string(),
                region.to_string(),
            ),
        ]
    };
    let across = "[[-1.0, -0.1], [1.0, -0.1], [1.0, 0.1], [-1.0, 0.1]]";
    let err = Scene::from_toml_file_with(&path, &set(across)).expect_err("across the slot");
    let Error::Scene(e) = err else {
        panic!("{err}")
    };
    assert_eq!(e.field, "object.center_of_mass_region");
    assert!(
        e.reason.contains("passes through the region"),
        "{}",
        e.reason
    );
    // Below the slot the same band is inside, and so is one touching the
    // slot's bottom from below.
    for inside in [
        "[[-1.0, -0.9], [1.0, -0.9], [1.0, -0.7], [-1.0, -0.7]]",
        "[[-1.0, -0.7], [1.0, -0.7], [1.0, -0.5], [-1.0, -0.5]]",
    ] {
        Scene::from_toml_file_with(&path, &set(inside)).expect(inside);
    }
}

#[test]
fn bad_intervals_and_regions_name_their_key() {
    let cases = [
        (
            "friction.environment",
            "[0.5, 0.2]",
            "friction.environment",
            "low end above",
        ),
        (
            "friction.fingers",
            "[-0.1, 0.2]",
            "friction.fingers[0]",
            "negative",
        ),
        (
            "object.weight",
            "[0.0, 1.0]",
            "object.weight[0]",
            "positive",
        ),
        ("object.weight", "[1.0, 2.0, 3.0]", "object.weight", "2"),
        ("object.weight", "nan", "object.weight", "finite"),
        (
            "object.center_of_mass",
            "[5.0, 0.0]",
            "object.center_of_mass",
            "outside",
        ),
        (
            "object.center_of_mass_region",
            "1.5",
            "object.center_of_mass_region",
            "outside",
        ),
        (
            "object.center_of_mass_region",
            "-0.1",
            "object.center_of_mass_region",
            "positive",
        ),
        (
            "object.center_of_mass_region",
            "[[0.0, 0.0], [1.0, 0.0], [0.2, 0.2], [0.0, 1.0]]",
            "object.center_of_mass_region",
            "convex",
        ),
        (
            "object.center_of_mass_region",
            "[[0.0, 0.0], [0.0, 0.5], [0.5, 0.0]]",
            "object.center_of_mass_region",
            "counter-clockwise",
        ),
    ];
    for (key, value, field, reason) in cases {
        let err = Scene::from_toml_file_with(
            example_path("tumbling"),
            &[(key.to_string(), value.to_string())],
        )
        .expect_err(value);
        let Error::Scene(e) = err else {
            panic!("{key} = {value}: {err}")
        };
        assert_eq!(e.field, field, "{key} = {value}: {e}");
        assert!(e.reason.contains(reason), "{key} = {value}: {}", e.reason);
    }
}

/// d by clarabel at every point of the path along which a plan's finger
/// slide or roll `i` moves its finger, as the planner's finger-move test
/// places them ([`gm_core::contact::finger::finger_path_between`]), the moving finger
/// sliding against its slip or sticking; `None` where the geometry fails.
fn finger_path_margins(scene: &Scene, plan: &Plan, i: usize) -> Option<Vec<Real>> {
    let world = scene.world();
    let object = world.object();
    let radius = world.fingers().radius();
    let step = &plan.steps[i];
    let f = step.finger_moved?;
    let s = scene.state_index(&step.state).unwrap();
    let base = scene.states()[s].lattice_coords(0);
    let coords = Coords {
        theta: step.coords.get("theta").copied().unwrap_or(base.theta),
        slide: step.coords.get("slide").copied().or(base.slide),
    };
    let us: Vec<Real> = step.stability.fingers.iter().map(|f| f.u).collect();
    let before = plan.steps[i - 1].stability.fingers[f].u;
    let conf = configuration(scene, s, &coords, &us, None, &[]).ok()?;
    let a = FingerPoint::at(object, before)?;
    let b = FingerPoint::at(object, us[f])?;
    let forward = (b.u - a.u).rem_euclid(object.perimeter()) < 0.5 * object.perimeter();
    let path =
        finger::finger_path_between(object, &a, &b, forward, radius, scene.planner().arc_samples)?;
    let mut out = Vec::new();
    let first = conf.pose.transform_point(path[0].point);
    let last = conf.pose.transform_point(path[path.len() - 1].point);
    for p in &path {
        let point = conf.pose.transform_point(p.point);
        let normal = -conf.pose.rotation().apply(p.outward);
        let mut c = conf.contacts.clone();
        let right = vector(normal.y, -normal.x);
        c[conf.environment + f] = Contact {
            point,
            normal,
            mode: if step.kind == StepKind::FingerSlide {
                Mode::Slide {
                    sigma: right.dot(last - first).signum(),
                }
            } else {
                Mode::Stick
            },
            ..c[conf.environment + f]
        };
        let com = conf.pose.transform_point(world.object().center_of_mass());
        out.push(stability_margin(&c, com, world.object().weight(), false).value());
    }
    Some(out)
}

#[test]
fn finger_slides_and_rolls_are_certified_along_their_whole_path() {
    // The composite scene at μ_env 0.2 with walking fingers: a roll over a
    // vertex whose interior is weaker than both its ends (the contact stays
    // on the vertex while its normal turns).
    let scene = example(
        "slide-tumble-slide",
        &[
            ("friction.environment", "0.2"),
            ("fingers.spacing", "0.2"),
            ("fingers.motion", r#"["slide", "roll"]"#),
        ],
    );
    let p = plan(&scene);
    let solver = Solver::Dense;
    let cert = certify_plan(&p, &[], &solver).unwrap();
    let mut weak = None;
    for i in 1..p.steps.len() {
        if !matches!(
            p.steps[i].kind,
            StepKind::FingerSlide | StepKind::FingerRoll
        ) {
            continue;
        }
        let m = finger_path_margins(&scene, &p, i).expect("the planner checked the path");
        let least = m.iter().copied().fold(Real::INFINITY, Real::min);
        let ends = m[0].min(m[m.len() - 1]);
        // The certificate's d is the least over the path (and the node).
        let d = cert.steps[i].d_worst.unwrap();
        assert!(d <= least + 1e-6, "step {i}: {d} above the path's {least}");
        assert!(
            d >= least.min(p.steps[i].stability.d.unwrap()) - 1e-6,
            "step {i}"
        );
        if least < ends - 1e-3 && weak.is_none() {
            weak = Some((i, least, ends));
        }
    }
    // The premise: a move whose interior is weaker than its ends.
    let (i, least, ends) = weak.expect("a finger move weaker inside than at its ends");
    // With d_min between the two, the ends hold and the move does not.
    let d_min = 0.5 * (least + ends);
    let o = [("planner.d_min".to_string(), format!("{d_min}"))];
    let cert = certify_plan(&p, &o, &solver).unwrap();
    assert!(
        !cert.steps[i].holds,
        "step {i} holds though its interior fails"
    );
    assert!(cert.steps[i].d_worst.unwrap() < d_min);
    let node = p.steps[i].stability.d.unwrap();
    assert!(node > d_min && ends > d_min, "{node} {ends} {d_min}");
    assert!(!cert.holds);
}
