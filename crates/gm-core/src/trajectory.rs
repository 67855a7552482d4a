//! Finger trajectories of a found plan, time-parametrised for a robot:
//! what `gm export --csv` writes and Python's `Plan.trajectory` returns.
//!
//! Entry point: [`trajectory`].
//!
//! **Parametrisation.** Phase k (k ≥ 1) is the move from step k-1 to step k;
//! its local time s runs over (0, 1], sampled at s = i/K, i = 1..K, and the
//! global time is t = k - 1 + s. One more sample, phase 0 at t = s = 0, is the
//! start configuration. So a plan of S steps gives 1 + K (S - 1) samples, and
//! the sample at s = 1 of phase k is step k's configuration exactly.
//!
//! - A **displacement** interpolates the state's coordinates linearly,
//!   q(s) = q_{k-1} + s (q_k - q_{k-1}); the pose is the state's pose at q(s)
//!   and the fingers are carried along at their arc lengths. The forces are
//!   those during the motion: the force rule with the environment contacts
//!   sliding or sticking under the step's own velocity.
//! - A **transition** is instantaneous: the object and the fingers stay, and
//!   every sample holds step k's static forces.
//! - A **regrasp** moves one finger j while the object and the others stay,
//!   along the path of the finger travel model that the planner's regrasp
//!   arcs use ([`crate::contact::travel`]): it slides touching-clear out of
//!   a wedge, notch or gap where it cannot lift at once, lifts by
//!   `fingers.clearance`, goes round keeping that clearance from the object,
//!   the environment and the other fingers, and comes down and in to its new
//!   place. The path is parametrised by arc length: s = 0 at the old place,
//!   s = 1 at the new one. While lifted, the finger has no force (NaN,
//!   `contact` 0) and the others hold the object with the forces of the hold
//!   without it. A regrasp the model refuses (only in a plan file edited by
//!   hand or made otherwise) is marked `path_found = false`, and the lifted
//!   samples of the finger have no centre (NaN): the export never draws a
//!   path through an obstacle.
//!
//! The disk's turning angle about its centre is 0 throughout: fingers do not
//! roll on the object.

use crate::assess::{ContactKind, assess};
use crate::contact::travel::{Travel, TravelCurves};
use crate::contact::{Axis, Coords, FingerPoint, GEOMETRY_TOLERANCE};
use crate::error::{Error, Result};
use crate::math::{Real, Vector, vector};
use crate::plan::{Plan, PlanStatus, Step, StepKind};
use crate::scene::Scene;

/// The most samples a trajectory may hold (after the start sample).
pub const MAX_SAMPLES: usize = 10_000_000;

/// The most cells (samples × CSV columns) a trajectory may hold, checked
/// before anything is allocated: about 10 bytes of memory and 16 of CSV each.
pub const MAX_CELLS: usize = 10_000_000;

/// The CSV columns of a trajectory with `fingers` fingers.
pub fn csv_columns(fingers: usize) -> usize {
    8 + 6 * fingers
}

/// One sample of a trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The step this phase reaches (0 for the start sample).
    pub phase: usize,
    /// The kind of that step.
    pub kind: StepKind,
    /// Local time in the phase, (0, 1] (0 for the start sample).
    pub s: Real,
    /// Global time `phase - 1 + s` (0 for the start sample).
    pub t: Real,
    /// The object's pose `[x, y, theta]`, theta in degrees.
    pub pose: [Real; 3],
    /// Per finger.
    pub fingers: Vec<FingerSample>,
    /// False only on a regrasp whose finger has no collision-free path.
    pub path_found: bool,
}

/// One finger at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerSample {
    /// Disk centre, world frame; NaN while lifted on a regrasp without a path.
    pub center: [Real; 2],
    /// The disk's turning angle about its centre, degrees (0: no rolling).
    pub turn: Real,
    /// Force on the object, world frame; NaN while lifted or where no force
    /// was solved.
    pub force: [Real; 2],
    /// Whether the finger touches the object.
    pub contact: bool,
}

/// A plan's trajectory: [`Sample`]s in time order, and what could not be done.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Samples per phase.
    pub samples_per_step: usize,
    /// 1 + K (steps - 1) samples.
    pub samples: Vec<Sample>,
    /// One sentence per regrasp without a collision-free path.
    pub notes: Vec<String>,
}

/// Refuses a request the trajectory cannot answer: no samples, a plan that
/// was not found, or more samples or cells than a trajectory may hold
/// (checked before anything is allocated).
fn check_request(plan: &Plan, samples: usize) -> Result<()> {
    if samples == 0 {
        return Err(Error::argument(
            "samples",
            "must be at least 1 (samples per step)",
        ));
    }
    if plan.status != PlanStatus::Found {
        return Err(Error::argument(
            "plan",
            format!(
                "the plan's status is `{}`: only a found plan has a trajectory",
                plan.status.as_str()
            ),
        ));
    }
    let phases = plan.steps.len().saturating_sub(1);
    if samples.checked_mul(phases).is_none_or(|n| n > MAX_SAMPLES) {
        return Err(Error::argument(
            "samples",
            format!(
                "{samples} per step over the plan's {phases} moves is more than the {MAX_SAMPLES} samples a trajectory may hold"
            ),
        ));
    }
    let columns = csv_columns(plan.scene.fingers.count);
    let rows = samples.saturating_mul(phases).saturating_add(1);
    if rows.checked_mul(columns).is_none_or(|n| n > MAX_CELLS) {
        return Err(Error::argument(
            "samples",
            format!(
                "{samples} per step over the plan's {phases} moves gives {rows} rows of {columns} columns, more than the {MAX_CELLS} cells a trajectory may hold; use at most {} per step",
                ((MAX_CELLS / columns).saturating_sub(1) / phases.max(1)).max(1)
            ),
        ));
    }
    Ok(())
}

/// The trajectory of a found plan with `samples` samples per phase (see the
/// module docs). An argument error for `samples == 0` or a plan that was not
/// found.
pub fn trajectory(plan: &Plan, samples: usize) -> Result<Trajectory> {
    check_request(plan, samples)?;
    let scene = Scene::from_spec(plan.scene.clone())?;
    let solver = plan.stats.solver;
    let world = scene.world();
    let cells = crate::lattice::finger_cells(world.object(), world.fingers())?;
    let curves = TravelCurves::of_world(world, &cells);
    let mut out = Vec::with_capacity(1 + samples * plan.steps.len().saturating_sub(1));
    let mut notes = Vec::new();
    let Some(first) = plan.steps.first() else {
        return Ok(Trajectory {
            samples_per_step: samples,
            samples: out,
            notes,
        });
    };
    out.push(still(first, 0, 0.0, 0.0, &static_forces(first)));
    // Each disk's turning angle so far (degrees): rolls turn it.
    let mut turns = vec![0.0; first.stability.fingers.len()];
    for (k, pair) in plan.steps.windows(2).enumerate() {
        let (prev, step) = (&pair[0], &pair[1]);
        let phase = k + 1;
        let before = out.len();
        let times = (1..=samples).map(|i| i as Real / samples as Real);
        match step.kind {
            StepKind::Displace => {
                for s in times {
                    out.push(displaced(&scene, prev, step, phase, s, &solver)?);
                }
            }
            StepKind::Regrasp => {
                let j = step.finger_moved.ok_or_else(|| {
                    Error::argument(
                        "plan",
                        format!("steps[{phase}]: a regrasp without finger_moved"),
                    )
                })?;
                let path = regrasp_path(&scene, &cells, &curves, prev, step, j, phase)?;
                if path.is_none() {
                    notes.push(format!(
                        "phase {phase}: finger {j} has no collision-free path from its old place to its new one: the finger travel model refuses this regrasp"
                    ));
                }
                // The hold without finger j: the other fingers' forces while it is lifted.
                let hold = hold_forces(&scene, step, j, &solver)?;
                let last = static_forces(step);
                for s in times {
                    let mut sample = still(step, phase, s, phase as Real - 1.0 + s, &last);
                    sample.path_found = path.is_some();
                    if s < 1.0 {
                        for (i, f) in sample.fingers.iter_mut().enumerate() {
                            f.force = hold[i];
                        }
                        let f = &mut sample.fingers[j];
                        f.contact = false;
                        f.force = [Real::NAN; 2];
                        f.center = path
                            .as_ref()
                            .map_or([Real::NAN; 2], |p| arr(point_along(p, s)));
                    }
                    out.push(sample);
                }
            }
            StepKind::FingerSlide | StepKind::FingerRoll => {
                let j = step.finger_moved.ok_or_else(|| {
                    Error::argument(
                        "plan",
                        format!("steps[{phase}]: a finger motion without finger_moved"),
                    )
                })?;
                let path = finger_move_path(&scene, prev, step, j, 8 * samples)?;
                let forces = step
                    .motion
                    .as_ref()
                    .map(|m| finger_forces(&m.contacts, step.stability.fingers.len()))
                    .unwrap_or_else(|| static_forces(step));
                let start = out.len();
                for s in times {
                    let mut sample = still(step, phase, s, phase as Real - 1.0 + s, &forces);
                    if s < 1.0 {
                        let (center, turn) = along_finger_path(&scene, step, &path, s);
                        sample.fingers[j].center = arr(center);
                        sample.fingers[j].turn = turn;
                    } else {
                        sample.fingers[j].turn = path.last().map_or(0.0, |p| p.turn);
                    }
                    out.push(sample);
                }
                if step.kind == StepKind::FingerRoll {
                    for sample in &mut out[start..] {
                        sample.fingers[j].turn = turns[j] + sample.fingers[j].turn.to_degrees();
                    }
                    turns[j] += path.last().map_or(0.0, |p| p.turn).to_degrees();
                } else {
                    for sample in &mut out[start..] {
                        sample.fingers[j].turn = turns[j];
                    }
                }
                for sample in &mut out[start..] {
                    for (i, f) in sample.fingers.iter_mut().enumerate() {
                        if i != j {
                            f.turn = turns[i];
                        }
                    }
                }
            }
            StepKind::Transition | StepKind::Start => {
                let f = static_forces(step);
                for s in times {
                    out.push(still(step, phase, s, phase as Real - 1.0 + s, &f));
                }
            }
        }
        if !matches!(step.kind, StepKind::FingerSlide | StepKind::FingerRoll) {
            for sample in &mut out[before..] {
                for (f, turn) in sample.fingers.iter_mut().zip(&turns) {
                    f.turn = *turn;
                }
            }
        }
    }
    Ok(Trajectory {
        samples_per_step: samples,
        samples: out,
        notes,
    })
}

/// The finger cell nearest arc length `u`.
fn nearest_cell(cells: &[FingerPoint], perimeter: Real, u: Real) -> u16 {
    cells
        .iter()
        .enumerate()
        .min_by(|a, b| {
            let d = |c: &FingerPoint| {
                let x = (c.u - u).abs();
                x.min(perimeter - x)
            };
            d(a.1).total_cmp(&d(b.1))
        })
        .map(|(k, _)| k as u16)
        .expect("at least one cell")
}

/// The path of finger `j` from its place at `prev` to its place at `step`,
/// adjacent finger cells, with `interior` points inside.
fn finger_move_path(
    scene: &Scene,
    prev: &Step,
    step: &Step,
    j: usize,
    interior: usize,
) -> Result<Vec<crate::contact::finger::FingerPathPoint>> {
    let world = scene.world();
    let cells = crate::lattice::finger_cells(world.object(), world.fingers())?;
    let cell = |u: Real| nearest_cell(&cells, world.object().perimeter(), u);
    let (a, b) = (
        cell(prev.stability.fingers[j].u),
        cell(step.stability.fingers[j].u),
    );
    crate::contact::finger::finger_path(
        world.object(),
        &cells,
        a,
        b,
        world.fingers().radius(),
        interior,
    )
    .ok_or_else(|| {
        Error::argument(
            "plan",
            format!("finger {j} moves between cells {a} and {b}, which are not adjacent"),
        )
    })
}

/// The moving finger's path for the regrasp into `step`, world frame: the
/// finger travel model's path in the free space of the group (the pose and
/// the other fingers' cells, as the planner evaluated it). `None` where the
/// model refuses the regrasp.
fn regrasp_path(
    scene: &Scene,
    cells: &[FingerPoint],
    curves: &TravelCurves,
    prev: &Step,
    step: &Step,
    j: usize,
    phase: usize,
) -> Result<Option<Vec<Vector>>> {
    let world = scene.world();
    let object = world.object();
    let r = world.fingers().radius();
    let st = scene.state_index(&step.state)?;
    let q = step_coords(scene, st, step, phase)?;
    let pose = scene.states()[st].pose(object, &q).ok_or_else(|| {
        Error::argument(
            "plan",
            format!("steps[{phase}]: the contacts do not determine the pose"),
        )
    })?;
    let cell = |u: Real| nearest_cell(cells, object.perimeter(), u) as usize;
    let (Some(from), Some(to)) = (prev.stability.fingers.get(j), step.stability.fingers.get(j))
    else {
        return Err(Error::argument(
            "plan",
            format!("steps[{phase}]: no finger {j}"),
        ));
    };
    let others: Vec<_> = step
        .stability
        .fingers
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != j)
        .map(|(_, f)| cells[cell(f.u)].placed(&pose, r))
        .collect();
    let space = Travel::new(curves, world, &pose, &others);
    Ok(space.path(cell(from.u), cell(to.u)))
}

/// The disk centre (world) and turn (radians) of a finger at time `s` along
/// `path`, the object at `step`'s pose (see [`centre_along`]).
fn along_finger_path(
    scene: &Scene,
    step: &Step,
    path: &[crate::contact::finger::FingerPathPoint],
    s: Real,
) -> (Vector, Real) {
    let pose = crate::math::Pose::from_array(step.stability.pose);
    let (local, turn) = centre_along(path, scene.world().fingers().radius(), s);
    (pose.transform_point(local), turn)
}

/// The disk centre (object frame) and turn of a finger of radius `r` at time
/// `s` along `path`: linear between two points on one edge, and between two
/// points on one vertex a rotation about the vertex, as the disk turns
/// there (a chord would cut into the object by r(1 - cos(Δφ/2))).
fn centre_along(
    path: &[crate::contact::finger::FingerPathPoint],
    r: Real,
    s: Real,
) -> (Vector, Real) {
    let x = s * (path.len() - 1) as Real;
    let k = (x.floor() as usize).min(path.len() - 2);
    let t = x - k as Real;
    let (p, q) = (&path[k], &path[k + 1]);
    let turn = p.turn + (q.turn - p.turn) * t;
    if (p.point - q.point).length() <= GEOMETRY_TOLERANCE * r.max(1e-300) {
        let phi = crate::math::cross(p.outward, q.outward).atan2(p.outward.dot(q.outward));
        let (sin, cos) = (phi * t).sin_cos();
        let a = p.outward;
        let dir = vector(a.x * cos - a.y * sin, a.x * sin + a.y * cos);
        return (p.point + dir * r, turn);
    }
    let centre = |p: &crate::contact::finger::FingerPathPoint| p.point + p.outward * r;
    (centre(p) + (centre(q) - centre(p)) * t, turn)
}

fn arr(v: Vector) -> [Real; 2] {
    [v.x, v.y]
}

/// Each finger's static force at `step`, NaN where none was solved.
fn static_forces(step: &Step) -> Vec<[Real; 2]> {
    finger_forces(&step.stability.contacts, step.stability.fingers.len())
}

fn finger_forces(contacts: &[crate::assess::ContactReport], n: usize) -> Vec<[Real; 2]> {
    (0..n)
        .map(|i| {
            contacts
                .iter()
                .find(|c| c.kind == ContactKind::Finger && c.finger == Some(i))
                .and_then(|c| c.force)
                .unwrap_or([Real::NAN; 2])
        })
        .collect()
}

/// A sample at `step`'s configuration, every finger touching.
fn still(step: &Step, phase: usize, s: Real, t: Real, forces: &[[Real; 2]]) -> Sample {
    Sample {
        phase,
        kind: step.kind,
        s,
        t,
        pose: step.stability.pose,
        fingers: step
            .stability
            .fingers
            .iter()
            .zip(forces)
            .map(|(f, force)| FingerSample {
                center: f.center,
                turn: 0.0,
                force: *force,
                contact: true,
            })
            .collect(),
        path_found: true,
    }
}

fn step_coords(scene: &Scene, state: usize, step: &Step, phase: usize) -> Result<Coords> {
    scene.states()[state]
        .coords_from(
            step.coords.get("theta").copied(),
            step.coords.get("slide").copied(),
        )
        .map_err(|r| Error::argument("plan", format!("steps[{phase}].coords: {r}")))
}

/// A sample at local time `s` of the displacement from `prev` to `step`.
fn displaced(
    scene: &Scene,
    prev: &Step,
    step: &Step,
    phase: usize,
    s: Real,
    solver: &crate::stability::Solver,
) -> Result<Sample> {
    let st = scene.state_index(&step.state)?;
    let state = &scene.states()[st];
    let object = scene.world().object();
    let bad = |r: &str| Error::argument("plan", format!("steps[{phase}]: {r}"));
    let a = step_coords(scene, st, prev, phase - 1)?;
    let b = step_coords(scene, st, step, phase)?;
    let (axis, delta) = if a.theta != b.theta {
        (Axis::Theta, b.theta - a.theta)
    } else {
        (Axis::Slide, b.get(Axis::Slide) - a.get(Axis::Slide))
    };
    // s = 1 is the step itself, bit for bit.
    let q = if s == 1.0 { b } else { a.lerp(&b, s) };
    let pose = state
        .pose(object, &q)
        .ok_or_else(|| bad("the contacts do not determine the pose"))?;
    let twist = state.twist(object, &q, &pose, axis).scaled(delta);
    let us: Vec<Real> = step.stability.fingers.iter().map(|f| f.u).collect();
    let report = assess(scene, st, &q, &us, Some(&twist), solver);
    let forces = finger_forces(&report.contacts, us.len());
    let radius = scene.world().fingers().radius();
    let fingers = us
        .iter()
        .zip(forces)
        .map(|(&u, force)| {
            let center = FingerPoint::at(object, u)
                .map_or([Real::NAN; 2], |p| arr(p.placed(&pose, radius).center));
            FingerSample {
                center,
                turn: 0.0,
                force,
                contact: true,
            }
        })
        .collect();
    // θ as the plan carries it: the step's lattice θ up to whole turns.
    let mut at = pose.to_array();
    at[2] += step.stability.pose[2] - b.theta;
    Ok(Sample {
        phase,
        kind: step.kind,
        s,
        t: phase as Real - 1.0 + s,
        pose: at,
        fingers,
        path_found: true,
    })
}

/// The other fingers' forces at `step` while finger `j` is lifted; NaN for
/// finger `j` (and for all where no force was solved).
fn hold_forces(
    scene: &Scene,
    step: &Step,
    j: usize,
    solver: &crate::stability::Solver,
) -> Result<Vec<[Real; 2]>> {
    let st = scene.state_index(&step.state)?;
    let q = step_coords(scene, st, step, 0)?;
    let n = step.stability.fingers.len();
    let others: Vec<usize> = (0..n).filter(|&i| i != j).collect();
    let us: Vec<Real> = others
        .iter()
        .map(|&i| step.stability.fingers[i].u)
        .collect();
    let report = assess(scene, st, &q, &us, None, solver);
    let solved = finger_forces(&report.contacts, us.len());
    let mut out = vec![[Real::NAN; 2]; n];
    for (k, &i) in others.iter().enumerate() {
        out[i] = solved[k];
    }
    Ok(out)
}

/// The point at fraction `s` of a polyline's length.
fn point_along(path: &[Vector], s: Real) -> Vector {
    let total: Real = path.windows(2).map(|w| (w[1] - w[0]).length()).sum();
    let mut left = s * total;
    for w in path.windows(2) {
        let l = (w[1] - w[0]).length();
        if left <= l && l > 0.0 {
            return w[0] + (w[1] - w[0]) * (left / l);
        }
        left -= l;
    }
    *path.last().expect("a path has points")
}

impl Trajectory {
    /// The CSV header: `phase,kind,s,t,x,y,theta`, then per finger i
    /// `cx_i,cy_i,turn_i,fx_i,fy_i,contact_i`, then `path_found`.
    pub fn csv_header(&self) -> String {
        let n = self.samples.first().map_or(0, |s| s.fingers.len());
        let mut cols: Vec<String> = ["phase", "kind", "s", "t", "x", "y", "theta"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        for i in 0..n {
            for c in ["cx", "cy", "turn", "fx", "fy", "contact"] {
                cols.push(format!("{c}_{i}"));
            }
        }
        cols.push("path_found".into());
        cols.join(",")
    }

    /// The samples as CSV text, one row per sample after the header; NaN is
    /// written `NaN`.
    pub fn to_csv(&self) -> String {
        let mut out = Vec::new();
        self.write_csv(&mut out).expect("writing to memory");
        String::from_utf8(out).expect("CSV is UTF-8")
    }

    /// [`Trajectory::to_csv`], written row by row to `out` (wrap a file in
    /// a `BufWriter`).
    pub fn write_csv(&self, out: &mut impl std::io::Write) -> std::io::Result<()> {
        writeln!(out, "{}", self.csv_header())?;
        for s in &self.samples {
            write!(
                out,
                "{},{},{},{},{},{},{}",
                s.phase,
                s.kind.as_str(),
                s.s,
                s.t,
                s.pose[0],
                s.pose[1],
                s.pose[2]
            )?;
            for f in &s.fingers {
                write!(
                    out,
                    ",{},{},{},{},{},{}",
                    f.center[0],
                    f.center[1],
                    f.turn,
                    f.force[0],
                    f.force[1],
                    u8::from(f.contact)
                )?;
            }
            writeln!(out, ",{}", u8::from(s.path_found))?;
        }
        out.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::finger::FingerPathPoint;

    #[test]
    fn a_roll_over_a_vertex_keeps_the_disk_on_its_circle() {
        // Over the corner at the origin from the bottom edge's normal (0, -1)
        // to the right edge's (1, 0): a quarter turn about the vertex.
        let at = |outward: Vector, turn: Real| FingerPathPoint {
            point: vector(0.0, 0.0),
            outward,
            turn,
        };
        let path = [
            at(vector(0.0, -1.0), 0.0),
            at(vector(1.0, 0.0), std::f64::consts::FRAC_PI_2),
        ];
        let r = 0.5;
        for s in [0.25, 0.5, 0.75] {
            let (c, turn) = centre_along(&path, r, s);
            assert!(
                (c.length() - r).abs() < 1e-12,
                "s = {s}: |c| = {}",
                c.length()
            );
            // The direction turns counter-clockwise with the disk.
            let angle = c.y.atan2(c.x) + std::f64::consts::FRAC_PI_2;
            assert!((angle - turn).abs() < 1e-12, "s = {s}: {angle} vs {turn}");
        }
        // Along an edge the centre moves on the offset line.
        let edge = [
            FingerPathPoint {
                point: vector(0.0, 0.0),
                outward: vector(0.0, -1.0),
                turn: 0.0,
            },
            FingerPathPoint {
                point: vector(2.0, 0.0),
                outward: vector(0.0, -1.0),
                turn: 4.0,
            },
        ];
        let (c, _) = centre_along(&edge, r, 0.5);
        assert!((c - vector(1.0, -0.5)).length() < 1e-15);
    }
}
