//! Every found plan's trajectory, checked apart from the exporter's own
//! queries: each regrasp has its path (`path_found` on every sample, no
//! notes), and every sample's geometry holds (parry distances and half-plane
//! arithmetic): the object penetrates nothing, touching fingers pass the
//! configuration check, and a lifted disk penetrates neither the object, nor
//! the environment, nor another disk.

use gm_core::Scene;
use gm_core::contact::{FingerPoint, PlacedFinger, check_geometry};
use gm_core::math::{Pose, vector};
use gm_core::plan::{Plan, PlanStatus, StepKind};
use gm_core::trajectory::{Trajectory, trajectory};
use gm_core::world::ElementShape;
use parry2d_f64::query;
use parry2d_f64::shape::Ball;

/// Checks every sample of `t` (see the module docs); returns how many lifted
/// finger samples it saw.
pub fn check_samples(scene: &Scene, plan: &Plan, t: &Trajectory) -> usize {
    let world = scene.world();
    let object = world.object();
    let r = world.fingers().radius();
    let tol = 1e-6 * object.size();
    let mut lifted = 0;
    for (k, s) in t.samples.iter().enumerate() {
        let pose = Pose::from_array(s.pose);
        let step = &plan.steps[s.phase];
        let mut touching: Vec<PlacedFinger> = Vec::new();
        // A sliding or rolling finger is between its cells until s = 1.
        let moving = match step.kind {
            StepKind::FingerSlide | StepKind::FingerRoll if s.s < 1.0 => step.finger_moved,
            _ => None,
        };
        for (i, f) in s.fingers.iter().enumerate() {
            let c = vector(f.center[0], f.center[1]);
            if moving == Some(i) {
                continue;
            }
            if f.contact {
                // The disk touches the object at the step's arc length.
                let placed = FingerPoint::at(object, step.stability.fingers[i].u)
                    .unwrap()
                    .placed(&pose, r);
                assert!(
                    (placed.center - c).length() < 1e-9,
                    "sample {k}, finger {i}"
                );
                touching.push(placed);
                continue;
            }
            lifted += 1;
            assert!(f.force[0].is_nan() && f.force[1].is_nan());
            if !s.path_found {
                assert!(c.x.is_nan());
                continue;
            }
            let ball = Ball::new(r);
            let at = parry2d_f64::math::Pose::from_translation(c);
            // parry's contact query: a negative distance is the penetration depth.
            let depth = |p: &parry2d_f64::math::Pose, shape: &dyn parry2d_f64::shape::Shape| {
                query::contact(p, shape, &at, &ball, 0.0)
                    .unwrap()
                    .map_or(0.0, |c| -c.dist)
            };
            let d = depth(&pose.to_parry(), object.shape());
            assert!(d <= tol, "sample {k}: finger {i} in the object by {d}");
            for e in world.environment() {
                match e.shape() {
                    ElementShape::HalfPlane { point, normal, .. } => {
                        let h = normal.dot(c - *point);
                        assert!(h >= r - tol, "sample {k}: finger {i} in `{}`", e.name());
                    }
                    ElementShape::Polygon { shape, .. } => {
                        let id = parry2d_f64::math::Pose::identity();
                        let d = depth(&id, shape.as_ref());
                        assert!(d <= tol, "sample {k}: finger {i} in `{}`", e.name());
                    }
                }
            }
            for (m, g) in s.fingers.iter().enumerate().filter(|&(m, _)| m != i) {
                let gap = (vector(g.center[0], g.center[1]) - c).length();
                assert!(
                    gap >= 2.0 * r - tol,
                    "sample {k}: fingers {i} and {m} overlap"
                );
            }
        }
        if moving.is_some() {
            continue;
        }
        check_geometry(world, &pose, &touching)
            .unwrap_or_else(|e| panic!("sample {k}: {}", e.describe(world)));
    }
    lifted
}

/// A found plan exports with a path for every regrasp, and every sample's
/// geometry holds; `samples` per phase. Plans without a path pass.
pub fn check_export(scene: &Scene, plan: &Plan, samples: usize) {
    if plan.status != PlanStatus::Found {
        return;
    }
    let t = trajectory(plan, samples).unwrap();
    assert!(t.notes.is_empty(), "{:?}", t.notes);
    assert!(t.samples.iter().all(|s| s.path_found));
    let regrasps = plan.summary.regrasps;
    assert_eq!(check_samples(scene, plan, &t), regrasps * (samples - 1));
}
