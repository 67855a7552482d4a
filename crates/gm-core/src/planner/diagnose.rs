//! Why there is no plan: a start or goal pose that touches nothing or has
//! no usable node, how far the start got, and what kept the finger sets of a
//! state from being stable.

use std::collections::BTreeMap;

use crate::contact::FingerPoint;
use crate::lattice;
use crate::math::{self, Pose, Real};
use crate::mfg::{self, Graph, Id, checker};
use crate::plan::{REACHED_SAMPLES, Reached, ReachedPose, ReachedState};
use crate::scene::Scene;
use crate::stability::CountingSolver;

/// Why a pose belongs to no generated state: it penetrates an element, or
/// it touches nothing, with the nearest object feature, element and distance.
pub fn untouched_reason(scene: &Scene, pose: &Pose, which: &str) -> String {
    let world = scene.world();
    let object = world.object();
    let pos = pose.to_parry();
    let [x, y, t] = pose.to_array();
    let mut nearest: Option<(Real, String)> = None;
    for e in world.environment() {
        let Some(c) = crate::contact::geometry::object_contact(world, e, &pos, Real::MAX) else {
            continue;
        };
        if c.dist < -1e-6 * object.size() {
            return format!(
                "the {which} pose [{x}, {y}, {t}] penetrates `{}` by {:.6}",
                e.name(),
                -c.dist
            );
        }
        // The object feature nearest the closest point: a vertex, else an edge.
        let p = c.point2;
        let (v, dv) = (0..object.edge_count())
            .map(|i| (i, (pose.transform_point(object.vertex(i)) - p).length()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("vertices");
        let feature = if dv <= 1e-6 * object.size() {
            format!("object vertex {v}")
        } else {
            let j = (0..object.edge_count())
                .min_by(|&a, &b| {
                    let d = |j: usize| {
                        let a0 = pose.transform_point(object.vertex(j));
                        let a1 = pose.transform_point(object.vertex(j + 1));
                        crate::math::segment_distance(p, a0, a1)
                    };
                    d(a).total_cmp(&d(b))
                })
                .expect("edges");
            format!("object edge {j}")
        };
        if nearest.as_ref().is_none_or(|(d, _)| c.dist < *d) {
            nearest = Some((c.dist, format!("{feature} and `{}`", e.name())));
        }
    }
    match nearest {
        Some((d, what)) if d > 1e-6 * object.size() => format!(
            "the {which} pose [{x}, {y}, {t}] touches nothing: the nearest contact is {what}, {d:.6} apart"
        ),
        _ => format!(
            "the {which} pose [{x}, {y}, {t}] is no configuration of any generated contact state"
        ),
    }
}

/// Why no node has `pose`: which states have it on their lattice and how many
/// nodes there are, or the nearest lattice pose.
/// `at(s, p)` gives the number of valid nodes at lattice point `p` of state
/// `s`, and of those with d > d_min, wherever the lattice point has the pose.
pub(super) fn endpoint_reason(
    scene: &Scene,
    cells: &[FingerPoint],
    poses: &[Vec<lattice::PoseSample>],
    at: &dyn Fn(usize, usize) -> (usize, usize),
    solver: &CountingSolver,
    pose: &Pose,
    which: &str,
) -> String {
    let scale = scene.length_scale();
    let mut on_lattice = Vec::new();
    let mut nearest: Option<(Real, [Real; 3], &str)> = None;
    for (s, st) in scene.states().iter().enumerate() {
        for (p, sample) in poses[s].iter().enumerate() {
            let Some(lp) = st.pose(scene.world().object(), &sample.coords) else {
                continue;
            };
            if mfg::same_pose(&lp, pose, scale) {
                let (here, usable) = at(s, p);
                let why = match &sample.pose {
                    Err(fault) => format!(
                        "the object cannot be there: {}",
                        fault.describe(scene.world())
                    ),
                    Ok(_) if here == 0 => {
                        let outcomes = lattice::pose_outcomes(scene.world(), sample, cells, solver);
                        format!(
                            "0 valid nodes (d > 0): {}",
                            why_unstable(scene, s, &outcomes)
                        )
                    }
                    Ok(_) => format!(
                        "{here} valid nodes (d > 0), {usable} with d > d_min = {}",
                        math::number(scene.planner().d_min)
                    ),
                };
                on_lattice.push(format!("state `{}`: {why}", st.name()));
            }
            let dist = (lp.position - pose.position).length()
                + scale
                    * ((lp.theta_deg - pose.theta_deg + 180.0).rem_euclid(360.0) - 180.0)
                        .abs()
                        .to_radians();
            if nearest.is_none_or(|(d, _, _)| dist < d) {
                nearest = Some((dist, lp.to_array(), st.name()));
            }
        }
    }
    let tried: Vec<&str> = scene.states().iter().map(|s| s.name()).collect();
    let [x, y, t] = pose.to_array();
    if on_lattice.is_empty() {
        let near = nearest.map_or(String::new(), |(_, p, s)| {
            format!(
                "; the nearest lattice pose is [{}, {}, {}] in state `{s}`",
                p[0], p[1], p[2]
            )
        });
        format!(
            "no lattice point of any state (tried {}) has the {which} pose [{x}, {y}, {t}]{near}",
            tried.join(", ")
        )
    } else {
        format!(
            "no node with d > d_min has the {which} pose [{x}, {y}, {t}]: {}",
            on_lattice.join("; ")
        )
    }
}

/// Where finger travel keeps reached nodes from regrasping to some cells:
/// a sentence for the `no_path` reason, from the geometry of the reached
/// nodes alone (so the same in both graph modes), or `None`.
pub(super) fn travel_note(
    scene: &Scene,
    cells: &[FingerPoint],
    poses: &[Vec<lattice::PoseSample>],
    reached: &[Id],
    graph: &Graph,
) -> Option<String> {
    let world = scene.world();
    let n = world.fingers().count();
    if n < 2 {
        return None;
    }
    let curves = crate::contact::travel::TravelCurves::of_world(world, cells);
    let mut at_points: BTreeMap<(u16, u32), crate::contact::travel::Travel> = BTreeMap::new();
    let mut per_state: BTreeMap<u16, u64> = BTreeMap::new();
    let apart = |labels: &[u16], own: u16| {
        labels
            .iter()
            .any(|&l| l != own && l != crate::contact::travel::UNREACHABLE)
    };
    for id in reached.iter().filter(|id| id.hub == 0) {
        let sample = &poses[id.state as usize][id.point as usize];
        if sample.pose.is_err() {
            continue;
        }
        let labelled = Id::decode(id.cells, n, cells.len());
        let kept = (0..n).any(|j| {
            let mut others = labelled.clone();
            others.remove(j);
            others.sort_unstable();
            let key = (id.state, id.point, mfg::cells_code(&others, cells.len()));
            // The search evaluated the holds of every node it reached; a
            // hold that does not hold keeps no finger back by travel.
            match graph.travel_parts(&key) {
                Some(Some(labels)) => apart(labels, labels[labelled[j] as usize]),
                Some(None) => false,
                None => {
                    let at_point = at_points
                        .entry((id.state, id.point))
                        .or_insert_with(|| checker::pose_travel(world, &curves, sample));
                    let space = checker::hold_travel(world, &curves, at_point, sample, &others);
                    let labels = space.labels();
                    apart(labels, labels[labelled[j] as usize])
                }
            }
        });
        if kept {
            *per_state.entry(id.state).or_insert(0) += 1;
        }
    }
    if per_state.is_empty() {
        return None;
    }
    let total: u64 = per_state.values().sum();
    let states: Vec<String> = per_state
        .iter()
        .map(|(s, k)| format!("{k} in `{}`", scene.states()[*s as usize].name()))
        .collect();
    Some(format!(
        "finger travel keeps {total} of the reached nodes from regrasping to some finger cells ({}): the lifted finger cannot travel there around the object, the environment and the other fingers",
        states.join(", ")
    ))
}

/// How far the start got: reached nodes per state, with the span of each
/// sampled coordinate among them.
/// `empty_state(s)` gives what became of every finger set of state `s` when
/// it has no valid node, else `None`.
pub(super) fn no_path_reason(
    scene: &Scene,
    reached: &[Id],
    goals: usize,
    empty_state: &dyn Fn(usize) -> Option<lattice::Outcomes>,
) -> String {
    let mut parts = Vec::new();
    let mut total = 0;
    for (s, st) in scene.states().iter().enumerate() {
        let here: Vec<usize> = reached
            .iter()
            .filter(|id| id.state as usize == s)
            .map(|id| id.point as usize)
            .collect();
        if here.is_empty() {
            continue;
        }
        total += here.len();
        let spans: Vec<String> = st
            .axes()
            .into_iter()
            .map(|axis| {
                let values = here.iter().map(|&p| st.lattice_coords(p).get(axis));
                let (lo, hi) = values.fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
                format!("{} {lo} to {hi}", axis.name())
            })
            .collect();
        parts.push(format!(
            "{}: {} nodes{}",
            st.name(),
            here.len(),
            if spans.is_empty() {
                String::new()
            } else {
                format!(", {}", spans.join(", "))
            }
        ));
    }
    let mut reason = format!(
        "the start reaches {total} nodes ({}) but none of the {goals} goal nodes",
        if parts.is_empty() {
            "none".to_string()
        } else {
            parts.join("; ")
        }
    );
    for (s, st) in scene.states().iter().enumerate() {
        if let Some(outcomes) = empty_state(s) {
            reason.push_str(&format!(
                "; state `{}` has no node with d > 0: {}",
                st.name(),
                why_unstable(scene, s, &outcomes)
            ));
        }
    }
    reason
}

/// The poses the start reached, per state, and the one nearest the goal.
pub(super) fn reached_poses(
    scene: &Scene,
    poses: &[Vec<lattice::PoseSample>],
    reached: &[Id],
) -> Option<Reached> {
    let scale = scene.length_scale();
    let goal = scene.goal();
    let mut states = Vec::new();
    let mut furthest: Option<(Real, ReachedPose)> = None;
    for (s, st) in scene.states().iter().enumerate() {
        let mut lattice: Vec<usize> = reached
            .iter()
            .filter(|id| id.state as usize == s)
            .map(|id| id.point as usize)
            .collect();
        let count = lattice.len() as u64;
        if lattice.is_empty() {
            continue;
        }
        lattice.sort_unstable();
        lattice.dedup();
        let poses: Vec<[Real; 3]> = lattice
            .iter()
            .filter_map(|&p| poses[s][p].pose.as_ref().ok())
            .map(|p| p.to_array())
            .collect();
        for pose in &poses {
            let p = Pose::from_array(*pose);
            let dist = (p.position - goal.position).length()
                + scale
                    * ((p.theta_deg - goal.theta_deg + 180.0).rem_euclid(360.0) - 180.0)
                        .abs()
                        .to_radians();
            if furthest.as_ref().is_none_or(|(d, _)| dist < *d) {
                furthest = Some((
                    dist,
                    ReachedPose {
                        state: st.name().to_string(),
                        pose: *pose,
                    },
                ));
            }
        }
        let k = poses.len();
        let picks = REACHED_SAMPLES.min(k);
        let sample: Vec<[Real; 3]> = (0..picks)
            .map(|i| {
                let at = if picks == 1 {
                    0
                } else {
                    i * (k - 1) / (picks - 1)
                };
                poses[at]
            })
            .collect();
        states.push(ReachedState {
            name: st.name().to_string(),
            nodes: count,
            pose_count: k as u64,
            poses: sample,
        });
    }
    furthest.map(|(_, furthest)| Reached { states, furthest })
}

/// Why no finger set of `outcomes` (lattice points of state `s`) is stable,
/// in mechanical terms: the geometric fault that rejects them, or what keeps
/// the margin d from exceeding 0.
fn why_unstable(scene: &Scene, s: usize, o: &lattice::Outcomes) -> String {
    let world = scene.world();
    let state = &scene.states()[s];
    let fingers = world.fingers();
    if o.sets == 0 {
        return "there are no finger sets to try".to_string();
    }
    let solved = o.sets - o.geometry_faults();
    if solved == 0 {
        let mut faults = vec![
            (
                o.object_fault,
                match &o.first_object_fault {
                    Some(f) => format!("the object cannot be there ({})", f.describe(world)),
                    None => "the object cannot be there".to_string(),
                },
            ),
            (
                o.finger_penetrates,
                "a finger disk penetrates the environment".to_string(),
            ),
            (o.fingers_overlap, "two finger disks overlap".to_string()),
            (
                o.fingers_too_far,
                format!(
                    "two fingers are more than max_gap = {} apart ({})",
                    fingers.max_gap(),
                    fingers.gap().as_str()
                ),
            ),
        ];
        faults.retain(|(n, _)| *n > 0);
        faults.sort_by_key(|f| std::cmp::Reverse(f.0));
        let list: Vec<String> = faults
            .iter()
            .map(|(n, what)| format!("{what}: {n}"))
            .collect();
        return format!(
            "all {} finger sets fail the geometry before any LP, most often because {} ({})",
            o.sets,
            faults[0].1,
            list.join(", ")
        );
    }
    let mut why = Vec::new();
    let env_points = state.contact_elements().len();
    if world.mu_environment() == 0.0 && env_points > 0 {
        why.push(
            "μ_env = 0: a sticking environment contact's cone margins (μ f_n ∓ f_t)/√(1+μ²) sum to 0, so one of them is at most 0 and d cannot exceed 0"
                .to_string(),
        );
    }
    if fingers.mu() == 0.0 {
        why.push(
            "μ_fingers = 0: a finger contact's cone margins (μ f_n ∓ f_t)/√(1+μ²) sum to 0, so one of them is at most 0 and d cannot exceed 0"
                .to_string(),
        );
    }
    let capacity =
        env_points as Real * world.fmax_environment() + fingers.count() as Real * fingers.fmax();
    if capacity < world.object().weight() {
        why.push(format!(
            "the normal force limits sum to {}, less than the weight {}",
            math::number(capacity),
            math::number(world.object().weight())
        ));
    }
    let best = o.best_d.map_or("no LP had a margin".to_string(), |d| {
        format!("the largest margin found is d = {d:.4}")
    });
    let lp = format!(
        "of {} finger sets, {} fail the geometry, {} cannot balance gravity (no equilibrium), {} balance it only with d ≤ 0{}; {best}",
        o.sets,
        o.geometry_faults(),
        o.no_equilibrium,
        o.unstable,
        if o.solver_failed > 0 {
            format!(", {} LPs failed", o.solver_failed)
        } else {
            String::new()
        }
    );
    if why.is_empty() {
        if o.no_equilibrium == solved {
            why.push(
                "no contact forces within the friction cones and force limits balance gravity at any configuration with valid geometry".to_string(),
            );
        } else {
            why.push(
                "wherever balance is possible, some contact is at its friction cone's edge, at zero normal force or at its force limit"
                    .to_string(),
            );
        }
    }
    format!("{} ({lp})", why.join("; "))
}
