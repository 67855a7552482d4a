//! Whether a plan holds over a box of friction, weight and centre of mass:
//! `gm certify` and Python's `Plan.certify`.
//!
//! Entry points: [`certify`] checks a plan's steps against a scene's box
//! ([`crate::stability::robust::Uncertainty`]) and [`certify_plan`] adds the
//! largest interval of μ_env around the nominal over which the whole plan
//! holds, found by bisection on that certified test.
//!
//! What each step is checked for, with the margin taken over the whole box
//! ([`crate::stability::robust::worst_margin`]) and d > d_min required, as
//! the planner's own checks require it:
//! - every step: its configuration, all contacts sticking (the node);
//! - a displacement: the arc from the previous step's configuration, at both
//!   ends and `planner.arc_samples` interior points, under the arc's motion
//!   (environment contacts slide where the motion makes them slide);
//! - a regrasp: the hold of the other fingers while the moved one is off;
//! - a finger slide or roll: every point of the finger's path that the
//!   planner's finger-move test checks (both ends, `planner.arc_samples`
//!   interior points and where it reaches and leaves a vertex it rolls over:
//!   [`crate::contact::finger::finger_path_between`], placed and checked for geometry
//!   by [`crate::mfg::checker::place_finger_path`]), the moving finger sliding
//!   against its slip (a slide) or sticking (a roll), the others sticking.

use crate::assess::{Configuration, configuration};
use crate::contact::{Axis, Coords, FingerPoint, PlacedFinger};
use crate::error::Result;
use crate::math::Real;
use crate::plan::{Plan, Robust, StepKind};
use crate::scene::{Scene, Uncertain};
use crate::stability::robust::{Bound, Corner, Interval, Uncertainty, worst_margin};
use crate::stability::{Contact, Mode, Solver};

pub use crate::plan::{Certificate, RANGE_CAP, RANGE_TOLERANCE};

/// The coordinates of a plan step in its state.
fn step_coords(
    scene: &Scene,
    s: usize,
    coords: &std::collections::BTreeMap<String, Real>,
) -> Coords {
    let base = scene.states()[s].lattice_coords(0);
    Coords {
        theta: coords.get("theta").copied().unwrap_or(base.theta),
        slide: coords.get("slide").copied().or(base.slide),
    }
}

/// The worst margin of one configuration over `u`.
#[allow(clippy::too_many_arguments)]
fn configuration_margin(
    scene: &Scene,
    u: &Uncertainty,
    solver: &Solver,
    s: usize,
    coords: &Coords,
    us: &[Real],
    twist: Option<&crate::math::Twist>,
    modes: &[Mode],
) -> (Real, Corner, Bound) {
    let none = Corner {
        mu_environment: None,
        mu_fingers: None,
        weight: u.weight.lo,
        center_of_mass: [u.centers[0].x, u.centers[0].y],
    };
    let Ok(Configuration {
        pose,
        contacts,
        environment,
        ..
    }) = configuration(scene, s, coords, us, twist, modes)
    else {
        return (Real::NEG_INFINITY, none, Bound::Exact);
    };
    let r = worst_margin(solver, &contacts, environment, &pose, u, false);
    let d = if r.bound == Bound::Refused {
        Real::NEG_INFINITY
    } else {
        r.d
    };
    (d, r.at, r.bound)
}

/// The worst margins over `u` at every point of the path along which finger
/// `f` moves from `before[f]` to `us[f]` (arc lengths; the other fingers at
/// `us`), as the planner's finger-move test places them; one -∞ when the
/// configuration or a point's geometry fails.
#[allow(clippy::too_many_arguments)]
fn finger_move_margins(
    scene: &Scene,
    u: &Uncertainty,
    solver: &Solver,
    s: usize,
    coords: &Coords,
    before: &[Real],
    us: &[Real],
    f: usize,
    slide: bool,
) -> Vec<(Real, Corner, Bound)> {
    let world = scene.world();
    let object = world.object();
    let radius = world.fingers().radius();
    let failed = || {
        let at = Corner {
            mu_environment: None,
            mu_fingers: None,
            weight: u.weight.lo,
            center_of_mass: [u.centers[0].x, u.centers[0].y],
        };
        vec![(Real::NEG_INFINITY, at, Bound::Exact)]
    };
    let Ok(Configuration {
        pose,
        contacts,
        environment,
        ..
    }) = configuration(scene, s, coords, us, None, &[])
    else {
        return failed();
    };
    let (Some(a), Some(b)) = (
        before.get(f).and_then(|&v| FingerPoint::at(object, v)),
        FingerPoint::at(object, us[f]),
    ) else {
        return failed();
    };
    // Adjacent cells: the move goes the short way round.
    let perimeter = object.perimeter();
    let forward = (b.u - a.u).rem_euclid(perimeter) < 0.5 * perimeter;
    let samples = scene.planner().arc_samples;
    let Some(path) =
        crate::contact::finger::finger_path_between(object, &a, &b, forward, radius, samples)
    else {
        return failed();
    };
    let others: Vec<(usize, PlacedFinger)> = us
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != f)
        .filter_map(|(j, &v)| Some((j, FingerPoint::at(object, v)?.placed(&pose, radius))))
        .collect();
    let Some(placed) = crate::mfg::checker::place_finger_path(world, &pose, f, &path, &others)
    else {
        return failed();
    };
    let mode = if slide {
        let last = placed.len() - 1;
        Mode::Slide {
            sigma: crate::contact::finger::slide_sigma(
                placed[0].inward,
                placed[0].point,
                placed[last].point,
            ),
        }
    } else {
        Mode::Stick
    };
    placed
        .iter()
        .map(|p| {
            let mut c = contacts.clone();
            c[environment + f] = Contact {
                mode,
                ..p.contact(world.fingers())
            };
            let r = worst_margin(solver, &c, environment, &pose, u, false);
            let d = if r.bound == Bound::Refused {
                Real::NEG_INFINITY
            } else {
                r.d
            };
            (d, r.at, r.bound)
        })
        .collect()
}

/// Checks every step of `plan` (a found plan of `scene`) over the box of
/// `scene`'s world, as the module docs list; the range of μ_env is left out.
pub fn certify(scene: &Scene, plan: &Plan, solver: &Solver) -> Certificate {
    certify_box(scene, plan, scene.world().uncertainty(), solver)
}

/// [`certify`] with the box `u`.
fn certify_box(scene: &Scene, plan: &Plan, u: &Uncertainty, solver: &Solver) -> Certificate {
    let world = scene.world();
    let d_min = scene.planner().d_min;
    let steps: Vec<Robust> = (0..plan.steps.len())
        .map(|i| certify_step(scene, plan, i, u, solver))
        .collect();
    let worst_step = steps
        .iter()
        .enumerate()
        .min_by(|a, b| {
            let v = |r: &Robust| r.d_worst.unwrap_or(Real::NEG_INFINITY);
            v(a.1).total_cmp(&v(b.1))
        })
        .map(|(i, _)| i);
    let range = |i: Option<Interval>, nominal: Real| i.map_or([nominal; 2], |i| [i.lo, i.hi]);
    Certificate {
        holds: !steps.is_empty() && steps.iter().all(|s| s.holds),
        d_min,
        d_worst: worst_step.and_then(|i| steps[i].d_worst),
        worst_step,
        mu_environment: range(u.mu_environment, world.mu_environment()),
        mu_fingers: range(u.mu_fingers, world.fingers().mu()),
        weight: [u.weight.lo, u.weight.hi],
        center_of_mass: u.centers.iter().map(|c| [c.x, c.y]).collect(),
        steps,
        mu_environment_range: None,
        range_capped: false,
    }
}

/// Step `i` of `plan` over `u`, as the module docs list.
fn certify_step(scene: &Scene, plan: &Plan, i: usize, u: &Uncertainty, solver: &Solver) -> Robust {
    let world = scene.world();
    let object = world.object();
    let d_min = scene.planner().d_min;
    let arc_samples = scene.planner().arc_samples;
    let step = &plan.steps[i];
    let prev: Option<(usize, Coords, Vec<Real>)> = i.checked_sub(1).map(|j| {
        let p = &plan.steps[j];
        let s = scene.state_index(&p.state).unwrap_or(0);
        let us = p.stability.fingers.iter().map(|f| f.u).collect();
        (s, step_coords(scene, s, &p.coords), us)
    });
    {
        let s = scene.state_index(&step.state).unwrap_or(0);
        let coords = step_coords(scene, s, &step.coords);
        let us: Vec<Real> = step.stability.fingers.iter().map(|f| f.u).collect();
        let mut worst = configuration_margin(scene, u, solver, s, &coords, &us, None, &[]);
        let at = worst.1;
        let mut take = |m: (Real, Corner, Bound)| {
            let weaker = m.2 != Bound::Exact && worst.2 == Bound::Exact;
            if m.0 < worst.0 || (m.0 == worst.0 && weaker) {
                worst = m;
            }
        };
        match (step.kind, &prev) {
            (StepKind::Displace, Some((ps, from, _))) if *ps == s => {
                let state = &scene.states()[s];
                let axis = if (coords.theta - from.theta).abs() > 0.0 {
                    Axis::Theta
                } else {
                    Axis::Slide
                };
                let delta = coords.get(axis) - from.get(axis);
                for k in 0..arc_samples + 2 {
                    let t = k as Real / (arc_samples + 1) as Real;
                    let q = from.lerp(&coords, t);
                    let Some(pose) = state.pose(object, &q) else {
                        take((Real::NEG_INFINITY, at, Bound::Exact));
                        continue;
                    };
                    let twist = state.twist(object, &q, &pose, axis).scaled(delta);
                    take(configuration_margin(
                        scene,
                        u,
                        solver,
                        s,
                        &q,
                        &us,
                        Some(&twist),
                        &[],
                    ));
                }
            }
            (StepKind::Regrasp, _) => {
                if let Some(f) = step.finger_moved {
                    let others: Vec<Real> = us
                        .iter()
                        .enumerate()
                        .filter(|&(j, _)| j != f)
                        .map(|(_, &u)| u)
                        .collect();
                    take(configuration_margin(
                        scene,
                        u,
                        solver,
                        s,
                        &coords,
                        &others,
                        None,
                        &[],
                    ));
                }
            }
            (StepKind::FingerSlide | StepKind::FingerRoll, Some((_, _, before))) => {
                if let Some(f) = step.finger_moved {
                    let slide = step.kind == StepKind::FingerSlide;
                    for m in
                        finger_move_margins(scene, u, solver, s, &coords, before, &us, f, slide)
                    {
                        take(m);
                    }
                }
            }
            _ => {}
        }
        let (d, at, bound) = worst;
        Robust {
            d_worst: d.is_finite().then_some(d),
            at,
            bound,
            holds: d > d_min && bound != Bound::Refused,
        }
    }
}

/// Whether every step of `plan` holds over `u`, whose μ_env is an
/// interval, stopping at the first that does not: the step that failed
/// last (`last`) is tried first, and a step `known` to hold over an
/// interval of μ_env containing this one is not checked again (a
/// certificate over a box covers every box inside it).
fn holds_over_box(
    scene: &Scene,
    plan: &Plan,
    u: &Uncertainty,
    solver: &Solver,
    known: &mut [Option<Interval>],
    last: &mut Option<usize>,
) -> bool {
    let Some(mu) = u.mu_environment else {
        return certify_box(scene, plan, u, solver).holds;
    };
    let covered = |k: &Option<Interval>| k.is_some_and(|k| k.lo <= mu.lo && mu.hi <= k.hi);
    let first = *last;
    let order = first
        .into_iter()
        .chain((0..plan.steps.len()).filter(|&i| Some(i) != first));
    for i in order {
        if covered(&known[i]) {
            continue;
        }
        if !certify_step(scene, plan, i, u, solver).holds {
            *last = Some(i);
            return false;
        }
        known[i] = Some(mu);
    }
    !plan.steps.is_empty()
}

/// [`certify`] of `plan` against its own scene with `overrides` set (as
/// `gm certify --set`), and the largest interval of μ_env around the
/// nominal (the plan's own scene's value, or its midpoint) over which the
/// whole plan holds, by bisection on the certified test at each end.
pub fn certify_plan(
    plan: &Plan,
    overrides: &[(String, String)],
    solver: &Solver,
) -> Result<Certificate> {
    let base = Scene::from_spec(plan.scene.clone())?;
    let scene = Scene::from_toml_str_with(&base.to_toml_string(), None, overrides)?;
    let nominal = base.spec().friction.environment.nominal();
    Ok(certify_with_range(&scene, plan, nominal, solver))
}

/// [`certify`] and the largest interval of μ_env around `nominal` over
/// which the whole plan holds, by bisection on the certified test at each
/// end (the planner's certificate, [`certify_plan`]'s after its overrides).
pub fn certify_with_range(
    scene: &Scene,
    plan: &Plan,
    nominal: Real,
    solver: &Solver,
) -> Certificate {
    let mut cert = certify(scene, plan, solver);
    let u = scene.world().uncertainty().clone();
    let mut known = vec![None; plan.steps.len()];
    let mut last = None;
    let mut holds_over = |lo: Real, hi: Real| {
        let b = Uncertainty {
            mu_environment: Some(Interval::new(lo, hi)),
            ..u.clone()
        };
        holds_over_box(scene, plan, &b, solver, &mut known, &mut last)
    };
    if holds_over(nominal, nominal) {
        // Low end: holds over [lo, nominal] is monotone in lo.
        let (mut bad, mut good) = (0.0, nominal);
        if holds_over(0.0, nominal) {
            good = 0.0;
        } else {
            while good - bad > RANGE_TOLERANCE {
                let mid = 0.5 * (bad + good);
                if holds_over(mid, nominal) {
                    good = mid
                } else {
                    bad = mid
                }
            }
        }
        let lo = good;
        let cap = RANGE_CAP.max(2.0 * nominal);
        let (mut good_hi, mut bad_hi) = (nominal, cap);
        let capped = holds_over(nominal, cap);
        if capped {
            good_hi = cap;
        } else {
            while bad_hi - good_hi > RANGE_TOLERANCE {
                let mid = 0.5 * (good_hi + bad_hi);
                if holds_over(nominal, mid) {
                    good_hi = mid
                } else {
                    bad_hi = mid
                }
            }
        }
        cert.mu_environment_range = Some([lo, good_hi]);
        cert.range_capped = capped;
    }
    cert
}

/// The certificate of a plan as its summary and steps hold it (planned over
/// a box), its steps filled in; `None` without one.
pub fn plan_certificate(plan: &Plan) -> Option<Certificate> {
    let mut cert = plan.summary.certificate.clone()?;
    cert.steps = plan.steps.iter().filter_map(|s| s.robust.clone()).collect();
    (cert.steps.len() == plan.steps.len()).then_some(cert)
}

/// `true` when the spec gives any interval or centre-of-mass region.
pub fn has_box(scene: &Scene) -> bool {
    let spec = scene.spec();
    let interval = |v: Uncertain| matches!(v, Uncertain::Interval([lo, hi]) if lo != hi);
    interval(spec.friction.environment)
        || interval(spec.friction.fingers)
        || interval(spec.object.weight)
        || spec.object.center_of_mass_region.is_some()
}
