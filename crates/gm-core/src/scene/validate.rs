//! Validation: a [`SceneSpec`] into a [`Scene`]. Every check names the field
//! it rejects; polygons must be simple and counter-clockwise, without
//! repeated or collinear vertices ([`crate::polygon::check_simple`]).

use std::collections::BTreeSet;

use super::spec::{
    CoordinateSpec, DEFAULT_CONTACT_PATHS, DEFAULT_SUBOPTIMALITY, DEFAULT_THETA_STEP, ElementSpec,
    FORMAT_VERSION, FingersSpec, ObjectSpec, PlannerSpec, PoseSpec, RegionSpec, SceneSpec,
    StateSpec, Uncertain, WorkspaceSpec,
};
use super::{PlannerSettings, Scene, SearchMode};
use crate::contact::state::{angle_close, face_angle, parallel_thetas};
use crate::contact::{ContactState, Coordinate, EnvEdge, Range, StateContact};
use crate::error::{Result, SceneError};
use crate::math::{Pose, Real, Vector, right_of, vector};
use crate::stability::robust::{self, Interval, Uncertainty};
use crate::states::{Generation, MAX_CONTACT_PATHS, MAX_GENERATION_PRODUCT};
use crate::world::{
    DEFAULT_CLEARANCE, Element, ElementShape, FingerGap, Fingers, MAX_FINGER_CELLS, Object,
    Workspace, World,
};

/// Validates a scene specification.
pub fn scene(spec: SceneSpec) -> Result<Scene> {
    if spec.version != FORMAT_VERSION {
        return Err(SceneError::new(
            "version",
            format!(
                "format version {} is not supported (this is version {FORMAT_VERSION})",
                spec.version
            ),
        )
        .into());
    }
    let mut object = build_object(&spec.object)?;
    resolvable_coordinates(&spec, object.size)?;
    let (center_of_mass, centers) = center_of_mass_region(&spec.object, &object)?;
    object.center_of_mass = center_of_mass;
    let environment = build_environment(&spec.environment)?;
    let f = &spec.friction;
    let mu_environment = interval("friction.environment", f.environment, non_negative)?;
    let mu_fingers = interval("friction.fingers", f.fingers, non_negative)?;
    positive(
        "limits.environment_normal_force",
        spec.limits.environment_normal_force,
    )?;
    positive(
        "limits.finger_normal_force",
        spec.limits.finger_normal_force,
    )?;
    let fingers = build_fingers(&spec, &object)?;
    let p = &spec.planner;
    non_negative("planner.d_min", p.d_min)?;
    if let Some(x) = p.regrasp_cost {
        regrasp_cost(x, &object)?;
    }
    if p.arc_samples > 1000 {
        return Err(
            SceneError::new("planner.arc_samples", "at most 1000 sample points per arc").into(),
        );
    }
    let generation = build_generation(p, &object)?;
    let search = build_search(p)?;
    if let Some(t) = p.time_limit
        && !(t > 0.0 && t.is_finite())
    {
        return Err(SceneError::new(
            "planner.time_limit",
            format!("must be a positive number of seconds, not {t}"),
        )
        .into());
    }
    let planner = PlannerSettings {
        d_min: p.d_min,
        regrasp_cost: p.regrasp_cost,
        arc_samples: p.arc_samples,
        max_candidates: p.max_candidates,
        max_memory: p.max_memory,
        generation,
        search,
        time_limit: p.time_limit,
    };
    let start = build_pose("start.pose", &spec.start)?;
    let goal = build_pose("goal.pose", &spec.goal)?;
    let workspace = spec.workspace.as_ref().map(build_workspace).transpose()?;
    let uncertainty = Uncertainty {
        mu_environment: (!mu_environment.is_point()).then_some(mu_environment),
        mu_fingers: (!mu_fingers.is_point()).then_some(mu_fingers),
        weight: interval("object.weight", spec.object.weight, positive)?,
        centers,
        d_min: spec.planner.d_min,
    };
    let world = World {
        uncertainty,
        object,
        environment,
        mu_environment: f.environment.nominal(),
        fmax_environment: spec.limits.environment_normal_force,
        fingers,
        workspace,
    };
    if let Some(w) = &world.workspace {
        for (which, pose) in [("start", &start), ("goal", &goal)] {
            for (k, &v) in world.object.vertices.iter().enumerate() {
                let p = pose.transform_point(v);
                if !w.contains(p, 1e-6 * world.object.size) {
                    return Err(SceneError::new(
                        "workspace",
                        format!(
                            "the {which} pose puts object vertex {k} at [{}, {}], outside the workspace [{}, {}] to [{}, {}]",
                            p.x, p.y, w.min.x, w.min.y, w.max.x, w.max.y
                        ),
                    )
                    .into());
                }
            }
        }
    }
    let start_fingers = endpoint_fingers("start.fingers", spec.start.fingers.as_deref(), &world)?;
    let goal_fingers = endpoint_fingers("goal.fingers", spec.goal.fingers.as_deref(), &world)?;
    let finger_positions = [&start_fingers, &goal_fingers].map(|set| {
        set.as_ref().map(|set| {
            let cells =
                crate::lattice::finger_cells(&world.object, &world.fingers).expect("placed above");
            set.iter().map(|&c| cells[c as usize].u).collect()
        })
    });
    if spec.state.is_empty() {
        sample_turn("planner.theta_step", generation.theta_step, p.arc_samples)?;
        generation_cost(&world)?;
        let (states, graph) = crate::states::generate(&world, &generation, &start, &goal)
            .map_err(|e| SceneError::new(e.field, e.reason))?;
        return Ok(Scene {
            file: None,
            spec,
            world,
            planner,
            states,
            contact_graph: Some(graph),
            start,
            goal,
            start_fingers,
            goal_fingers,
            finger_positions,
        });
    }
    let mut names = BTreeSet::new();
    let mut states = Vec::new();
    for (i, s) in spec.state.iter().enumerate() {
        control_free(&format!("state[{i}].name"), &s.name)?;
        if !names.insert(s.name.as_str()) {
            return Err(SceneError::new(
                format!("state[{i}].name"),
                format!("duplicate state name `{}`", s.name),
            )
            .into());
        }
        let st = state(&world, i, s)?;
        if let Coordinate::Range(r) = st.theta {
            sample_turn(
                &format!("state[{i}].theta.step"),
                r.step.abs(),
                p.arc_samples,
            )?;
        }
        states.push(st);
    }
    Ok(Scene {
        file: None,
        spec,
        world,
        planner,
        states,
        contact_graph: None,
        start,
        goal,
        start_fingers,
        goal_fingers,
        finger_positions,
    })
}

/// Whether two angles (degrees) agree within `tol` degrees, modulo 360.
fn angle_close_within(a: Real, b: Real, tol: Real) -> bool {
    ((a - b + 180.0).rem_euclid(360.0) - 180.0).abs() <= tol
}

/// `[workspace]`: finite, `min` below `max` on both axes.
fn build_workspace(spec: &WorkspaceSpec) -> Result<Workspace, SceneError> {
    for (name, v) in [("min", spec.min), ("max", spec.max)] {
        for (axis, x) in ["x", "y"].iter().zip(v) {
            if !x.is_finite() {
                return Err(SceneError::new(
                    format!("workspace.{name}"),
                    format!("{axis} must be a finite number, not {x}"),
                ));
            }
        }
    }
    if spec.min[0] >= spec.max[0] || spec.min[1] >= spec.max[1] {
        return Err(SceneError::new(
            "workspace.max",
            format!(
                "must exceed `min` on both axes: min = [{}, {}], max = [{}, {}]",
                spec.min[0], spec.min[1], spec.max[0], spec.max[1]
            ),
        ));
    }
    Ok(Workspace {
        min: vector(spec.min[0], spec.min[1]),
        max: vector(spec.max[0], spec.max[1]),
    })
}

/// `planner.search` and `planner.suboptimality`.
fn build_search(p: &PlannerSpec) -> Result<SearchMode> {
    match (p.search.as_deref(), p.suboptimality) {
        (None | Some("optimal"), None) => Ok(SearchMode::Optimal),
        (None | Some("optimal"), Some(_)) => Err(SceneError::new(
            "planner.suboptimality",
            "applies only with planner.search = \"bounded\" (the optimal search finds the least cost exactly)",
        )
        .into()),
        (Some("bounded"), w) => {
            let w = w.unwrap_or(DEFAULT_SUBOPTIMALITY);
            if !(w >= 1.0 && w.is_finite()) {
                return Err(SceneError::new(
                    "planner.suboptimality",
                    format!("must be a finite number of at least 1 (the plan costs at most w times the least), not {w}"),
                )
                .into());
            }
            Ok(SearchMode::Bounded { w })
        }
        (Some(other), _) => Err(SceneError::new(
            "planner.search",
            format!("must be \"optimal\" or \"bounded\", not {other:?}"),
        )
        .into()),
    }
}

/// `planner.theta_step`, `slide_step` and `contact_paths`, with defaults.
fn build_generation(p: &PlannerSpec, object: &Object) -> Result<Generation, SceneError> {
    let theta_step = p.theta_step.unwrap_or(DEFAULT_THETA_STEP);
    if !(theta_step.is_finite() && theta_step > 0.0 && theta_step <= 90.0) {
        return Err(SceneError::new(
            "planner.theta_step",
            format!("must lie in (0, 90] degrees, not {theta_step}"),
        ));
    }
    let shortest = (0..object.edge_count())
        .map(|j| object.edge_length(j))
        .fold(Real::INFINITY, Real::min);
    let slide_step = p.slide_step.unwrap_or(shortest / 4.0);
    if !(slide_step.is_finite() && slide_step > 0.0) {
        return Err(SceneError::new(
            "planner.slide_step",
            format!("must be a positive length, not {slide_step}"),
        ));
    }
    if slide_step < 1e-6 * object.size {
        return Err(SceneError::new(
            "planner.slide_step",
            format!(
                "{slide_step} is below the geometric tolerance (1e-6 of the object's size {})",
                object.size
            ),
        ));
    }
    let contact_paths = p.contact_paths.unwrap_or(DEFAULT_CONTACT_PATHS);
    if contact_paths == 0 || contact_paths > MAX_CONTACT_PATHS {
        return Err(SceneError::new(
            "planner.contact_paths",
            format!(
                "must lie in 1 to {MAX_CONTACT_PATHS}, not {contact_paths} (past {MAX_CONTACT_PATHS} paths the planner elaborates every state instead)"
            ),
        ));
    }
    Ok(Generation {
        theta_step,
        slide_step,
        contact_paths,
    })
}

/// Builds contact state `index` in a world that is already checked.
fn state(world: &World, index: usize, spec: &StateSpec) -> Result<ContactState, SceneError> {
    let field = format!("state[{index}]");
    if spec.contacts.is_empty() {
        return Err(SceneError::new(
            format!("{field}.contacts"),
            "a state needs at least one contact",
        ));
    }
    let n = world.object.edge_count();
    let mut contacts = Vec::new();
    for (c, cs) in spec.contacts.iter().enumerate() {
        let f = format!("{field}.contacts[{c}]");
        if let Some(k) = spec.contacts[..c].iter().position(|other| other == cs) {
            return Err(SceneError::new(
                f,
                format!("duplicated contact: the same as contacts[{k}]; list each contact once"),
            ));
        }
        let index_in = |what: &str, i: usize| {
            if i < n {
                Ok(i)
            } else {
                Err(SceneError::new(
                    format!("{f}.{what}"),
                    format!(
                        "the object has {n} {} (0 to {}); {i} does not exist",
                        plural(what),
                        n - 1
                    ),
                ))
            }
        };
        let contact = match (cs.vertex, cs.edge, &cs.on, &cs.env_vertex, cs.on_edge) {
            (Some(v), None, Some(on), None, None) => {
                let vertex = index_in("vertex", v)?;
                if world.object.is_reflex(vertex) {
                    return Err(SceneError::new(
                        format!("{f}.vertex"),
                        format!(
                            "object vertex {vertex} is reflex (its interior angle exceeds 180°): it cannot rest on an environment edge, since the object on either side of it would be inside the environment; it touches the environment only at the end of edge {} or {}, which a contact on that edge or a convex environment corner (`env_vertex`, `on_edge`) describes",
                            (vertex + n - 1) % n,
                            vertex
                        ),
                    ));
                }
                StateContact::Vertex {
                    vertex,
                    on: env_edge(world, &format!("{f}.on"), on)?,
                }
            }
            (None, Some(e), Some(on), None, None) => StateContact::Edge {
                edge: index_in("edge", e)?,
                on: env_edge(world, &format!("{f}.on"), on)?,
            },
            (None, None, None, Some(ev), Some(e)) => {
                let (element, corner) = env_vertex(world, &format!("{f}.env_vertex"), ev)?;
                StateContact::EnvVertex {
                    element,
                    corner,
                    edge: index_in("on_edge", e)?,
                }
            }
            _ => {
                return Err(SceneError::new(
                    f,
                    "a contact is `{ vertex = i, on = ENV }`, `{ edge = j, on = ENV }` or `{ env_vertex = \"name.k\", on_edge = j }`",
                ));
            }
        };
        contacts.push(contact);
    }

    // One environment corner on two object edges that meet at a convex
    // vertex sits on that vertex, where the contact has no normal.
    for (c, contact) in contacts.iter().enumerate() {
        for (k, other) in contacts[..c].iter().enumerate() {
            if let (
                StateContact::EnvVertex {
                    corner: p, edge: a, ..
                },
                StateContact::EnvVertex {
                    corner: q, edge: b, ..
                },
            ) = (contact, other)
                && p == q
                && let Some(v) = world
                    .object
                    .shared_vertex(*a, *b)
                    .filter(|&v| !world.object.is_reflex(v))
            {
                return Err(SceneError::new(
                    format!("{field}.contacts[{c}]"),
                    format!(
                        "with contacts[{k}] this puts one corner on object edges {b} and {a}, so on their shared vertex {v}, which is convex: there the contact has no normal; write a state on either edge, or a vertex contact"
                    ),
                ));
            }
        }
    }

    // θ: fixed by the first face contact, or given.
    let mut face_theta = None;
    for (c, contact) in contacts.iter().enumerate() {
        if let StateContact::Edge { edge, on } = contact {
            let t = face_angle(&world.object, *edge, on);
            match face_theta {
                None => face_theta = Some(t),
                Some(t0) if angle_close(t0, t) => {}
                Some(t0) => {
                    return Err(SceneError::new(
                        format!("{field}.contacts[{c}]"),
                        format!(
                            "this face contact needs θ = {t:.6}°, but an earlier one fixes θ = {t0:.6}°"
                        ),
                    ));
                }
            }
        }
    }
    // Two point contacts on parallel lines fix θ and leave the position free
    // along them: `slide` places the object there.
    if let [
        StateContact::Vertex { vertex: a, on: ea },
        StateContact::Vertex { vertex: b, on: eb },
    ] = contacts.as_slice()
        && ea.element == eb.element
        && ea.origin == eb.origin
        && ea.normal == eb.normal
        && (((a + 1) % n == *b) || ((b + 1) % n == *a))
    {
        let edge = if (a + 1) % n == *b { *a } else { *b };
        return Err(SceneError::new(
            format!("{field}.contacts"),
            format!(
                "object vertices {a} and {b} on one environment edge are the face of object edge {edge}: write `{{ edge = {edge}, on = ... }}`"
            ),
        ));
    }
    // A face with other contacts on lines parallel to it (two feet of an
    // upside-down U, a face and a collinear vertex): θ is the face's and the
    // position is free along the lines, so `slide` places the object.
    if let Some(t) = face_theta
        && contacts.len() >= 2
        && {
            let r = crate::math::Rotation::from_degrees(t);
            let normal = |c: &StateContact| match c {
                StateContact::Vertex { on, .. } | StateContact::Edge { on, .. } => on.normal,
                StateContact::EnvVertex { edge, .. } => -r.apply(world.object.edge_normal(*edge)),
            };
            let n0 = normal(&contacts[0]);
            contacts
                .iter()
                .all(|c| crate::math::cross(n0, normal(c)).abs() <= 1e-9)
        }
    {
        if spec.theta.is_some() {
            return Err(SceneError::new(
                format!("{field}.theta"),
                "a face contact (`edge = ...`) already fixes θ: omit `theta`",
            ));
        }
        let Some(slide) = &spec.slide else {
            return Err(SceneError::new(
                format!("{field}.slide"),
                format!(
                    "the contacts lie on parallel lines at the face's θ = {t:.6}°, so the position along them is free: give `slide` as a range or a value (the first contact's place along its edge)"
                ),
            ));
        };
        // A face's own ends are on its line already: listed again they would
        // count twice.
        for (c, contact) in contacts.iter().enumerate() {
            for (k, face) in contacts.iter().enumerate() {
                let StateContact::Edge { edge, on } = face else {
                    continue;
                };
                let duplicate = match contact {
                    StateContact::Vertex { vertex, on: o } => {
                        o.element == on.element
                            && o.origin == on.origin
                            && o.normal == on.normal
                            && (*vertex == *edge || *vertex == (*edge + 1) % n)
                    }
                    StateContact::EnvVertex { corner, .. } => {
                        let tol = 1e-9 * world.object.size;
                        [on.lo, on.hi].iter().any(|&s| {
                            s.is_finite()
                                && (on.origin + on.tangent() * s - *corner).length() <= tol
                        })
                    }
                    StateContact::Edge { .. } => false,
                };
                if duplicate {
                    return Err(SceneError::new(
                        format!("{field}.contacts[{c}]"),
                        format!(
                            "it is an end of the face contact contacts[{k}], which holds it already: list it once"
                        ),
                    ));
                }
            }
        }
        let slide = coordinate(&format!("{field}.slide"), slide)?;
        check_corner_slide(world, &field, &contacts, &slide)?;
        let state = ContactState::new(
            spec.name.clone(),
            contacts,
            Coordinate::Determined(t),
            slide,
        );
        let q = state.lattice_coords(0);
        if let Some(pose) = state.pose(&world.object, &q) {
            let tol = crate::contact::GEOMETRY_TOLERANCE * world.object.size;
            let gaps = state.contact_gaps(world, &pose);
            if let Some((c, gap)) = gaps.iter().enumerate().find(|(_, g)| g.abs() > tol) {
                return Err(SceneError::new(
                    format!("{field}.contacts[{c}]"),
                    format!(
                        "its line is parallel to the first contact's but {:.6} away from where the object touches it: the object cannot touch both",
                        gap.abs()
                    ),
                ));
            }
        }
        return Ok(state);
    }
    let parallel = match contacts.as_slice() {
        [a, b] if face_theta.is_none() => parallel_thetas(&world.object, a, b),
        _ => None,
    };
    if let Some(solutions) = &parallel {
        let listed = solutions
            .iter()
            .map(|t| format!("{:.6}°", (t + 180.0).rem_euclid(360.0) - 180.0))
            .collect::<Vec<_>>()
            .join(" or ");
        if solutions.is_empty() {
            return Err(SceneError::new(
                format!("{field}.contacts"),
                "the two contacts' lines are parallel and too far apart for the object to touch both",
            ));
        }
        let theta = match &spec.theta {
            Some(CoordinateSpec::Fixed(v)) => solutions
                .iter()
                .find(|t| angle_close_within(**t, *v, 1e-6))
                .map(|t| *v + ((t - v + 180.0).rem_euclid(360.0) - 180.0))
                .ok_or_else(|| {
                    SceneError::new(
                        format!("{field}.theta"),
                        format!(
                            "the two contacts' lines are parallel, which fixes θ at {listed}; {v}° is neither"
                        ),
                    )
                })?,
            _ => {
                return Err(SceneError::new(
                    format!("{field}.theta"),
                    format!(
                        "the two contacts' lines are parallel, which fixes θ at {listed}: give `theta` as one of these values, and `slide` for the position along the lines"
                    ),
                ));
            }
        };
        let Some(slide) = &spec.slide else {
            return Err(SceneError::new(
                format!("{field}.slide"),
                "the two contacts' lines are parallel, so the position along them is free: give `slide` as a range or a value (the first contact's place along its edge)",
            ));
        };
        let slide = coordinate(&format!("{field}.slide"), slide)?;
        return Ok(ContactState::new(
            spec.name.clone(),
            contacts,
            Coordinate::Determined(theta),
            slide,
        ));
    }
    let theta = match (face_theta, &spec.theta) {
        (Some(_), Some(_)) => {
            return Err(SceneError::new(
                format!("{field}.theta"),
                "a face contact (`edge = ...`) already fixes θ: omit `theta`",
            ));
        }
        (Some(t), None) => Coordinate::Determined(t),
        (None, None) => {
            return Err(SceneError::new(
                format!("{field}.theta"),
                "no face contact fixes the orientation: give `theta` as a range or a value (degrees)",
            ));
        }
        (None, Some(t)) => coordinate(&format!("{field}.theta"), t)?,
    };
    let slide = match &spec.slide {
        Some(s) => coordinate(&format!("{field}.slide"), s)?,
        None => Coordinate::Unused,
    };

    // Position: one row per contact plus one for slide must make two.
    let rows = contacts.len() + usize::from(slide != Coordinate::Unused);
    if rows < 2 {
        return Err(SceneError::new(
            format!("{field}.slide"),
            "the contacts leave the object's position free along their edge: give `slide` as a range or a value",
        ));
    }
    if rows > 2 {
        return Err(if slide != Coordinate::Unused {
            SceneError::new(
                format!("{field}.slide"),
                "the contacts already fix the object's position: omit `slide`",
            )
        } else {
            SceneError::new(
                format!("{field}.contacts"),
                format!(
                    "{} contacts over-constrain the object's position (at most two point constraints, or one face and one point)",
                    contacts.len()
                ),
            )
        });
    }
    check_corner_slide(world, &field, &contacts, &slide)?;
    let state = ContactState::new(spec.name.clone(), contacts, theta, slide);
    let q = state.lattice_coords(0);
    if state.pose(&world.object, &q).is_none() {
        return Err(SceneError::new(
            format!("{field}.contacts"),
            "the contacts and `slide` do not determine the object's position (their lines are parallel)",
        ));
    }
    Ok(state)
}

/// A corner contact's slide is the corner's place along the object edge: it
/// must lie on the edge.
fn check_corner_slide(
    world: &World,
    field: &str,
    contacts: &[StateContact],
    slide: &Coordinate,
) -> Result<(), SceneError> {
    if let Some(StateContact::EnvVertex { edge, .. }) = contacts.first()
        && *slide != Coordinate::Unused
    {
        let length = world.object.edge_length(*edge);
        let tol = 1e-9 * world.object.size;
        let (lo, hi) = slide.span().expect("a given slide is a range or a value");
        if lo < -tol || hi > length + tol {
            return Err(SceneError::new(
                format!("{field}.slide"),
                format!(
                    "the corner's place along object edge {edge} must lie in [0, {length}] (the edge's length); the slide runs from {lo} to {hi}"
                ),
            ));
        }
    }
    Ok(())
}

fn coordinate(field: &str, spec: &CoordinateSpec) -> Result<Coordinate, SceneError> {
    match spec {
        CoordinateSpec::Fixed(v) if v.is_finite() => Ok(Coordinate::Fixed(*v)),
        CoordinateSpec::Fixed(v) => Err(SceneError::new(
            field,
            format!("must be a finite number, not {v}"),
        )),
        CoordinateSpec::Range(r) => {
            for (name, v) in [("from", r.from), ("to", r.to), ("step", r.step)] {
                if !v.is_finite() {
                    return Err(SceneError::new(
                        format!("{field}.{name}"),
                        format!("must be a finite number, not {v}"),
                    ));
                }
            }
            if r.step == 0.0 {
                return Err(SceneError::new(format!("{field}.step"), "must not be zero"));
            }
            let k = (r.to - r.from) / r.step;
            if k < -1e-9 {
                return Err(SceneError::new(
                    format!("{field}.step"),
                    format!(
                        "step {} points away from `to` = {} (from {}): flip its sign",
                        r.step, r.to, r.from
                    ),
                ));
            }
            let n = k.round();
            if (n - k).abs() > 1e-6 {
                return Err(SceneError::new(
                    field,
                    format!(
                        "the range does not reach its end: {} + k*{} never equals {} (k = {k:.4}); adjust `to` or `step`",
                        r.from, r.step, r.to
                    ),
                ));
            }
            if n >= 1e7 {
                return Err(SceneError::new(
                    field,
                    format!("{n} lattice values is too many"),
                ));
            }
            Ok(Coordinate::Range(Range {
                from: r.from,
                step: r.step,
                count: n as usize + 1,
            }))
        }
    }
}

/// The plural of an index's noun: "vertices", "edges".
fn plural(what: &str) -> &'static str {
    match what {
        "vertex" => "vertices",
        _ => "edges",
    }
}

/// `"name.k"` for edge k of a polygon.
fn env_edge(world: &World, field: &str, reference: &str) -> Result<EnvEdge, SceneError> {
    let (name, index) = split_reference(reference);
    let element = element_named(world, field, name)?;
    match (&world.environment[element].shape, index) {
        (ElementShape::HalfPlane { point, normal, .. }, None) => Ok(EnvEdge {
            element,
            origin: *point,
            normal: *normal,
            lo: Real::NEG_INFINITY,
            hi: Real::INFINITY,
        }),
        (ElementShape::HalfPlane { .. }, Some(_)) => Err(SceneError::new(
            field,
            format!("`{name}` is a half-plane: name it without an edge index"),
        )),
        (ElementShape::Polygon { .. }, None) => Err(SceneError::new(
            field,
            format!("`{name}` is a polygon: name one of its edges as `{name}.k`"),
        )),
        (ElementShape::Polygon { vertices, .. }, Some(k)) => {
            let k = parse_index(field, name, k, vertices.len(), "edge")?;
            let a = vertices[k];
            let b = vertices[(k + 1) % vertices.len()];
            let normal = right_of((b - a).normalize());
            Ok(EnvEdge {
                element,
                origin: a,
                normal,
                lo: -(b - a).length(),
                hi: 0.0,
            })
        }
    }
}

/// The index of the environment element `name`, or an error naming `field`
/// and the elements there are.
fn element_named(world: &World, field: &str, name: &str) -> Result<usize, SceneError> {
    world
        .environment
        .iter()
        .position(|e| e.name == name)
        .ok_or_else(|| {
            SceneError::new(
                field,
                format!(
                    "no environment element named `{name}`{}",
                    element_names(world)
                ),
            )
        })
}

/// Resolves an environment corner reference `"name.k"`.
fn env_vertex(world: &World, field: &str, reference: &str) -> Result<(usize, Vector), SceneError> {
    let (name, index) = split_reference(reference);
    let element = element_named(world, field, name)?;
    match (&world.environment[element].shape, index) {
        (ElementShape::Polygon { vertices, .. }, Some(k)) => {
            let k = parse_index(field, name, k, vertices.len(), "vertex")?;
            if crate::polygon::is_reflex(vertices, k) {
                let m = vertices.len();
                return Err(SceneError::new(
                    field,
                    format!(
                        "`{name}.{k}` is a reflex corner (its interior angle exceeds 180°): no object edge can rest on it, since the environment on either side of it would be inside the object; an object vertex meets it only at the end of `{name}.{}` or `{name}.{k}`, as a contact `{{ vertex = i, on = ... }}` on that edge",
                        (k + m - 1) % m
                    ),
                ));
            }
            Ok((element, vertices[k]))
        }
        (ElementShape::Polygon { .. }, None) => Err(SceneError::new(
            field,
            format!("name a corner of `{name}` as `{name}.k`"),
        )),
        (ElementShape::HalfPlane { .. }, _) => Err(SceneError::new(
            field,
            format!("`{name}` is a half-plane: it has no corners"),
        )),
    }
}

fn element_names(world: &World) -> String {
    let names: Vec<_> = world
        .environment
        .iter()
        .map(|e| format!("`{}`", e.name))
        .collect();
    format!(" (elements: {})", names.join(", "))
}

fn split_reference(reference: &str) -> (&str, Option<&str>) {
    match reference.rsplit_once('.') {
        Some((name, k)) => (name, Some(k)),
        None => (reference, None),
    }
}

fn parse_index(
    field: &str,
    name: &str,
    k: &str,
    len: usize,
    what: &str,
) -> Result<usize, SceneError> {
    match k.parse::<usize>() {
        Ok(k) if k < len => Ok(k),
        Ok(k) => Err(SceneError::new(
            field,
            format!(
                "`{name}` has {len} {} (0 to {}); {k} does not exist",
                plural(what),
                len - 1
            ),
        )),
        Err(_) => Err(SceneError::new(
            field,
            format!("`{k}` is not a {what} index of `{name}`"),
        )),
    }
}

/// Refuses names with control characters, which would garble messages and
/// drawings wherever they are printed.
fn control_free(field: &str, name: &str) -> Result<(), SceneError> {
    let chars = name.chars().count();
    if chars > MAX_NAME_CHARS {
        return Err(SceneError::new(
            field,
            format!("names may have at most {MAX_NAME_CHARS} characters, not {chars}"),
        ));
    }
    match name.chars().position(char::is_control) {
        Some(k) => Err(SceneError::new(
            field,
            format!(
                "names must not contain control characters (`{}` at character {k})",
                name.chars()
                    .nth(k)
                    .map_or(String::new(), |c| c.escape_default().collect())
            ),
        )),
        None => Ok(()),
    }
}

fn finite(field: &str, v: Real) -> Result<Real, SceneError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SceneError::new(
            field,
            format!("must be a finite number, not {v}"),
        ))
    }
}

/// The largest X_regr, in units of weight × object size (the scale of one
/// c_disp): below it a sum of X_regr over a thousand regrasps still resolves
/// c_disp to better than 1e-3 of that unit, and no sum overflows.
pub const MAX_REGRASP_COST: Real = 1e9;

/// X_regr: positive, and small enough that X_regr · regrasps + Σ c_disp
/// neither overflows nor rounds Σ c_disp away.
fn regrasp_cost(x: Real, object: &Object) -> Result<Real, SceneError> {
    let field = "planner.regrasp_cost";
    positive(field, x)?;
    let limit = MAX_REGRASP_COST * object.weight() * object.size();
    if x > limit {
        return Err(SceneError::new(
            field,
            format!(
                "{x:e} is more than {MAX_REGRASP_COST:e} × weight × object size = {limit:e}: sums \
                 with c_disp would lose it to rounding or overflow; omit planner.regrasp_cost to \
                 compare paths by (regrasps, Σ c_disp) exactly"
            ),
        ));
    }
    Ok(x)
}

fn positive(field: &str, v: Real) -> Result<Real, SceneError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(SceneError::new(field, format!("must be positive, not {v}")))
    }
}

fn non_negative(field: &str, v: Real) -> Result<Real, SceneError> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(SceneError::new(
            field,
            format!("must not be negative, not {v}"),
        ))
    }
}

/// The largest coordinate, in units of the object's size: beyond it the
/// spacing of f64 values (2.2e-16 of the value) exceeds 1e-10 of the size,
/// and the geometry, whose tolerance is 1e-6 of the size and whose ranges
/// are bisected to 1e-12 of their length, is no longer resolved.
pub const MAX_COORDINATE_RATIO: Real = 1e6;

/// The smallest finger radius, as a fraction of the object's size: below
/// it a disk centre lies within the geometric tolerance (1e-6 of the size)
/// of the boundary and cannot be told from one inside the object.
pub const MIN_RADIUS_FRACTION: Real = 1e-4;

/// Refuses coordinates (environment, workspace, start and goal) more than
/// [`MAX_COORDINATE_RATIO`] × the object's size from the origin.
fn resolvable_coordinates(spec: &SceneSpec, size: Real) -> Result<(), SceneError> {
    let bound = MAX_COORDINATE_RATIO * size;
    let mut places: Vec<(String, [Real; 2])> = Vec::new();
    for (i, e) in spec.environment.iter().enumerate() {
        if let Some(h) = &e.half_plane {
            places.push((format!("environment[{i}].half_plane.point"), h.point));
        }
        for (k, v) in e.polygon.iter().flatten().enumerate() {
            places.push((format!("environment[{i}].polygon[{k}]"), *v));
        }
    }
    if let Some(w) = &spec.workspace {
        places.push(("workspace.min".into(), w.min));
        places.push(("workspace.max".into(), w.max));
    }
    places.push((
        "start.pose".into(),
        [spec.start.pose[0], spec.start.pose[1]],
    ));
    places.push(("goal.pose".into(), [spec.goal.pose[0], spec.goal.pose[1]]));
    for (field, [x, y]) in places {
        // Non-finite values are named by the checks that follow.
        if (x.is_finite() && x.abs() > bound) || (y.is_finite() && y.abs() > bound) {
            return Err(SceneError::new(
                field,
                format!(
                    "[{x:e}, {y:e}] is more than {MAX_COORDINATE_RATIO:e} × the object's size {size:e} from the origin: f64 cannot resolve the object's geometry there; move the scene nearer the origin (a half-plane's point can be any point of its boundary line)"
                ),
            ));
        }
    }
    for (k, t) in [
        ("start.pose", spec.start.pose[2]),
        ("goal.pose", spec.goal.pose[2]),
    ] {
        if t.is_finite() && t.abs() > 1e6 {
            return Err(SceneError::new(
                k,
                format!("θ = {t:e} degrees: give an angle of at most 1e6 degrees in magnitude"),
            ));
        }
    }
    Ok(())
}

/// The largest turn between the checked points of a displacement arc
/// (degrees): its ends and `planner.arc_samples` points between.
pub const MAX_SAMPLE_TURN: Real = 5.0;

/// Refuses a θ step whose displacement arcs would turn the object more than
/// [`MAX_SAMPLE_TURN`] between checked points, where a collision between
/// them could go unseen.
fn sample_turn(field: &str, step: Real, arc_samples: usize) -> Result<(), SceneError> {
    let turn = step / (arc_samples as Real + 1.0);
    if turn > MAX_SAMPLE_TURN {
        let need = (step / MAX_SAMPLE_TURN).ceil() as usize - 1;
        return Err(SceneError::new(
            field,
            format!(
                "a θ step of {step}° with planner.arc_samples = {arc_samples} checks displacement arcs only every {turn}°, more than the {MAX_SAMPLE_TURN}° a check may skip; use a step of at most {}° or planner.arc_samples = {need} or more",
                MAX_SAMPLE_TURN * (arc_samples as Real + 1.0)
            ),
        ));
    }
    Ok(())
}

/// The most vertices of one polygon (object or environment element).
pub const MAX_POLYGON_VERTICES: usize = 1000;

/// Characters an element name may not hold: generated state names join
/// element names with them.
const RESERVED_NAME_CHARS: &str = "+@./";

/// The most characters of a state or element name.
pub const MAX_NAME_CHARS: usize = 64;

/// Refuses a generated scene whose generation would run for minutes: the
/// object's vertices × the environment's edges over
/// [`MAX_GENERATION_PRODUCT`], checked before anything is generated.
fn generation_cost(world: &World) -> Result<(), SceneError> {
    let n = world.object.edge_count();
    let edges: usize = world
        .environment
        .iter()
        .map(|e| match &e.shape {
            ElementShape::HalfPlane { .. } => 1,
            ElementShape::Polygon { vertices, .. } => vertices.len(),
        })
        .sum();
    let product = n.saturating_mul(edges);
    if product > MAX_GENERATION_PRODUCT {
        return Err(SceneError::new(
            "object.vertices",
            format!(
                "generating contact states for {n} object vertices against {edges} environment edges ({product} pairs) is over the bound of {MAX_GENERATION_PRODUCT} object vertices × environment edges; simplify the outlines, or write the states by hand as [[state]] tables"
            ),
        ));
    }
    Ok(())
}

/// `value` as an interval, each end checked by `check` and lo ≤ hi.
fn interval(
    field: &str,
    value: Uncertain,
    check: fn(&str, Real) -> Result<Real, SceneError>,
) -> Result<Interval, SceneError> {
    let (lo, hi) = value.bounds();
    if let Uncertain::Interval(_) = value {
        check(&format!("{field}[0]"), lo)?;
        check(&format!("{field}[1]"), hi)?;
        if lo > hi {
            return Err(SceneError::new(
                field,
                format!("the interval [{lo}, {hi}] has its low end above its high end"),
            ));
        }
    } else {
        check(field, lo)?;
    }
    Ok(Interval::new(lo, hi))
}

/// The centres of mass of Fact 2 ([`crate::stability::robust`]): the
/// region's vertices, or the centre of mass alone; each inside the object.
fn center_of_mass_region(
    spec: &ObjectSpec,
    object: &Object,
) -> Result<(Vector, Vec<Vector>), SceneError> {
    let inside = |p: Vector| {
        let proj = object.shape().project_local_point(p, true);
        proj.is_inside || (proj.point - p).length() <= 1e-9 * object.size
    };
    let center = match spec.center_of_mass {
        Some(c) => {
            let c = points("object.center_of_mass", &[c])?[0];
            if !inside(c) {
                return Err(SceneError::new(
                    "object.center_of_mass",
                    format!("[{}, {}] lies outside the object", c.x, c.y),
                ));
            }
            c
        }
        None => object.centroid,
    };
    let field = "object.center_of_mass_region";
    let region = match &spec.center_of_mass_region {
        None => return Ok((center, vec![center])),
        Some(RegionSpec::Radius(r)) => {
            positive(field, *r)?;
            robust::disk_polygon(center, *r)
        }
        Some(RegionSpec::Polygon(v)) => {
            let v = points(field, v)?;
            if v.len() < 3 || crate::polygon::signed_area(&v) <= 0.0 {
                return Err(SceneError::new(
                    field,
                    "needs at least three counter-clockwise points enclosing an area",
                ));
            }
            if (0..v.len()).any(|i| crate::polygon::is_reflex(&v, i)) {
                return Err(SceneError::new(field, "the region must be convex"));
            }
            v
        }
    };
    // Inside, exactly: a convex region R lies in the (closed) object P when
    // one interior point of R is in P and no edge of P meets R's interior:
    // then int R, connected and disjoint from P's boundary, lies in int P,
    // so R lies in P. The vertex and midpoint tests and the corner test come
    // first only for their clearer messages; the edge test decides.
    let n = region.len();
    for i in 0..n {
        for p in [region[i], 0.5 * (region[i] + region[(i + 1) % n])] {
            if !inside(p) {
                return Err(SceneError::new(
                    field,
                    format!(
                        "the region reaches outside the object at [{}, {}] (a radius is \
                         replaced by the {}-gon around its disk)",
                        p.x,
                        p.y,
                        robust::DISK_SIDES
                    ),
                ));
            }
        }
    }
    let tol = 1e-9 * object.size;
    if let Some(q) = object.vertices.iter().find(|&&q| {
        (0..n).all(|i| {
            let (a, b) = (region[i], region[(i + 1) % n]);
            crate::math::cross(b - a, q - a) > tol * (b - a).length()
        })
    }) {
        return Err(SceneError::new(
            field,
            format!(
                "the object's corner [{}, {}] lies inside the region",
                q.x, q.y
            ),
        ));
    }
    let m = object.vertices.len();
    if let Some(k) = (0..m).find(|&k| {
        meets_interior(
            &region,
            object.vertices[k],
            object.vertices[(k + 1) % m],
            tol,
        )
    }) {
        let (a, b) = (object.vertices[k], object.vertices[(k + 1) % m]);
        return Err(SceneError::new(
            field,
            format!(
                "the object's edge from [{}, {}] to [{}, {}] passes through the region",
                a.x, a.y, b.x, b.y
            ),
        ));
    }
    if !inside(crate::polygon::centroid(&region)) {
        return Err(SceneError::new(field, "the region lies outside the object"));
    }
    Ok((center, region))
}

/// Whether the segment from `p` to `q` meets the interior of the convex
/// counter-clockwise polygon `region`, shrunk by `tol` (touching its
/// boundary does not count): the segment clipped to each edge's open inner
/// half-plane (Cyrus-Beck) keeps a piece. Written here because parry's
/// intersection tests take closed shapes, where touching counts.
fn meets_interior(region: &[Vector], p: Vector, q: Vector, tol: Real) -> bool {
    let (mut lo, mut hi) = (0.0, 1.0);
    let n = region.len();
    for i in 0..n {
        let (a, b) = (region[i], region[(i + 1) % n]);
        let len = (b - a).length();
        // Signed distance inside the edge, less tol, at the segment's ends.
        let g0 = crate::math::cross(b - a, p - a) / len - tol;
        let g1 = crate::math::cross(b - a, q - a) / len - tol;
        match (g0 > 0.0, g1 > 0.0) {
            (false, false) => return false,
            (true, true) => {}
            (true, false) => hi = Real::min(hi, g0 / (g0 - g1)),
            (false, true) => lo = Real::max(lo, g0 / (g0 - g1)),
        }
        if lo >= hi {
            return false;
        }
    }
    lo < hi
}

fn points(field: &str, raw: &[[Real; 2]]) -> Result<Vec<Vector>, SceneError> {
    if raw.len() > MAX_POLYGON_VERTICES {
        return Err(SceneError::new(
            field,
            format!(
                "{} vertices are more than the {MAX_POLYGON_VERTICES} a polygon may have",
                raw.len()
            ),
        ));
    }
    raw.iter()
        .enumerate()
        .map(|(i, p)| {
            finite(&format!("{field}[{i}]"), p[0])?;
            finite(&format!("{field}[{i}]"), p[1])?;
            Ok(vector(p[0], p[1]))
        })
        .collect()
}

/// Checks that `v` is a simple counter-clockwise polygon and splits it into
/// convex pieces, or names what is wrong with it.
fn simple_polygon(field: &str, v: &[Vector]) -> Result<Vec<Vec<Vector>>, SceneError> {
    let fail = |f: crate::polygon::PolygonFault| SceneError::new(field, f.describe());
    crate::polygon::check_simple(v).map_err(fail)?;
    crate::polygon::convex_pieces(v).map_err(fail)
}

/// parry's shape for convex `pieces`: the one polygon, or a `Compound`.
fn pieces_shape(
    field: &str,
    pieces: &[Vec<Vector>],
) -> Result<
    (
        Vec<parry2d_f64::shape::ConvexPolygon>,
        parry2d_f64::shape::SharedShape,
    ),
    SceneError,
> {
    use parry2d_f64::shape::{ConvexPolygon, SharedShape};
    let convex: Vec<ConvexPolygon> = pieces
        .iter()
        .map(|p| {
            ConvexPolygon::from_convex_polyline(p.clone()).ok_or_else(|| {
                SceneError::new(
                    field,
                    "a convex piece of the polygon is too thin for the geometry library (a sliver: nearly collinear vertices); widen it or drop the vertex that makes it",
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let shape = if convex.len() == 1 {
        SharedShape::new(convex[0].clone())
    } else {
        SharedShape::compound(
            convex
                .iter()
                .map(|c| {
                    (
                        parry2d_f64::math::Pose::identity(),
                        SharedShape::new(c.clone()),
                    )
                })
                .collect(),
        )
    };
    Ok((convex, shape))
}

fn build_object(spec: &ObjectSpec) -> Result<Object, SceneError> {
    let vertices = points("object.vertices", &spec.vertices)?;
    // The outline far from its own origin: f64 cannot hold its shape there.
    if let Some(first) = vertices.first() {
        let spread = vertices
            .iter()
            .map(|v| (*v - *first).length())
            .fold(0.0, Real::max);
        if let Some((k, v)) = vertices
            .iter()
            .enumerate()
            .find(|(_, v)| v.x.abs().max(v.y.abs()) > MAX_COORDINATE_RATIO * spread)
        {
            return Err(SceneError::new(
                format!("object.vertices[{k}]"),
                format!(
                    "[{:e}, {:e}] is more than {MAX_COORDINATE_RATIO:e} × the object's extent {spread:e} from the object frame's origin: at that distance f64 cannot resolve the outline's geometry; put the object frame's origin inside the object",
                    v.x, v.y
                ),
            ));
        }
    }
    let pieces = simple_polygon("object.vertices", &vertices)?;
    interval("object.weight", spec.weight, positive)?;
    let n = vertices.len();
    let centroid = crate::polygon::centroid(&vertices);
    let mut arc_lengths = vec![0.0];
    for i in 0..n {
        let l = (vertices[(i + 1) % n] - vertices[i]).length();
        arc_lengths.push(arc_lengths[i] + l);
    }
    let (pieces, shape) = pieces_shape("object.vertices", &pieces)?;
    let reflex = (0..n)
        .map(|i| crate::polygon::is_reflex(&vertices, i))
        .collect();
    let size = vertices
        .iter()
        .map(|v| (*v - centroid).length())
        .fold(0.0, Real::max);
    Ok(Object {
        vertices,
        centroid,
        center_of_mass: centroid,
        weight: spec.weight.nominal(),
        arc_lengths,
        pieces,
        shape,
        reflex,
        size,
    })
}

fn build_environment(spec: &[ElementSpec]) -> Result<Vec<Element>, SceneError> {
    if spec.is_empty() {
        return Err(SceneError::new(
            "environment",
            "the scene needs at least one [[environment]] element",
        ));
    }
    let mut names = BTreeSet::new();
    spec.iter()
        .enumerate()
        .map(|(i, e)| {
            let field = format!("environment[{i}]");
            control_free(&format!("{field}.name"), &e.name)?;
            if let Some(c) = e.name.chars().find(|c| RESERVED_NAME_CHARS.contains(*c)) {
                return Err(SceneError::new(
                    format!("{field}.name"),
                    format!(
                        "`{c}` is reserved: element names may not contain `+`, `@`, `.` or `/`, which generated state names use to join contacts (`v1@floor+e0@step.v2`, `step.e2/1`)"
                    ),
                ));
            }
            if e.name.is_empty() {
                return Err(SceneError::new(
                    format!("{field}.name"),
                    "names must be non-empty",
                ));
            }
            if !names.insert(e.name.as_str()) {
                return Err(SceneError::new(
                    format!("{field}.name"),
                    format!("duplicate element name `{}`", e.name),
                ));
            }
            let shape = match (&e.half_plane, &e.polygon) {
                (Some(h), None) => {
                    let point = points(&format!("{field}.half_plane.point"), &[h.point])?[0];
                    let n = points(&format!("{field}.half_plane.normal"), &[h.normal])?[0];
                    if n.length() <= 1e-300 {
                        return Err(SceneError::new(
                            format!("{field}.half_plane.normal"),
                            "the normal must not be zero",
                        ));
                    }
                    let normal = n.normalize();
                    ElementShape::HalfPlane {
                        point,
                        normal,
                        shape: parry2d_f64::shape::HalfSpace::new(normal),
                    }
                }
                (None, Some(p)) => {
                    let f = format!("{field}.polygon");
                    let vertices = points(&f, p)?;
                    let pieces = simple_polygon(&f, &vertices)?;
                    let (_, shape) = pieces_shape(&f, &pieces)?;
                    ElementShape::Polygon {
                        vertices,
                        pieces,
                        shape,
                    }
                }
                _ => {
                    return Err(SceneError::new(
                        field,
                        "give exactly one of `half_plane` or `polygon`",
                    ));
                }
            };
            Ok(Element {
                name: e.name.clone(),
                shape,
            })
        })
        .collect()
}

fn build_fingers(spec: &SceneSpec, object: &Object) -> Result<Fingers, SceneError> {
    let f = &spec.fingers;
    if f.count == 0 || f.count > 8 {
        return Err(SceneError::new(
            "fingers.count",
            format!("between 1 and 8 fingers are supported, not {}", f.count),
        ));
    }
    positive("fingers.radius", f.radius)?;
    if f.radius < MIN_RADIUS_FRACTION * object.size {
        return Err(SceneError::new(
            "fingers.radius",
            format!(
                "{:e} is below {MIN_RADIUS_FRACTION:e} of the object's size {}: a disk that small cannot be told from a point inside the object at the geometric tolerance (1e-6 of the size); point fingers are not supported",
                f.radius, object.size
            ),
        ));
    }
    non_negative("fingers.max_gap", f.max_gap)?;
    positive("fingers.spacing", f.spacing)?;
    if let Some(c) = f.clearance {
        non_negative("fingers.clearance", c)?;
    }
    // Disk centres lie on the boundary offset by one radius: offset edges no
    // longer than the edges, and arcs of r times the exterior angle at convex
    // vertices, whose angles sum to 2π plus the reflex turns β. So P + r(2π +
    // Σβ) bounds its length; where both of a reflex vertex's edges are long
    // enough for the trim, 2r·tan(β/2) comes off it (a narrow notch or slit,
    // whose trim does not fit, keeps the bound without it). N disks that may
    // not overlap need N·2r of it.
    let n = object.edge_count();
    let reflex: Real = (0..n)
        .filter(|&i| object.is_reflex(i))
        .map(|i| {
            let (din, dout) = (object.edge_direction(i + n - 1), object.edge_direction(i));
            let beta = crate::math::cross(din, dout).atan2(din.dot(dout)).abs();
            let trim = f.radius * (beta / 2.0).tan();
            let room = 0.5
                * object
                    .edge_length((i + n - 1) % n)
                    .min(object.edge_length(i));
            if trim <= room {
                f.radius * beta - 2.0 * trim
            } else {
                f.radius * beta
            }
        })
        .sum();
    let room = object.perimeter() + std::f64::consts::TAU * f.radius + reflex;
    if f.count as Real * 2.0 * f.radius > room {
        return Err(SceneError::new(
            "fingers.radius",
            format!(
                "{} fingers of radius {} cannot fit around the object without overlapping (they need {:.4} of the {:.4} available)",
                f.count,
                f.radius,
                f.count as Real * 2.0 * f.radius,
                room
            ),
        ));
    }
    let edges = finger_edges(f, object)?;
    // Finger cells are indexed by u16 in the node arrays; counted without
    // placing them, so a tiny spacing allocates nothing.
    let cells = object.finger_cell_count(f.spacing);
    if cells.is_none_or(|c| c > MAX_FINGER_CELLS) {
        let count = cells.map_or("more than 2^53".to_string(), |c| c.to_string());
        return Err(SceneError::new(
            "fingers.spacing",
            format!(
                "{} gives {count} finger cells along the boundary, more than the {} the planner can index; use a spacing of at least {}",
                f.spacing,
                MAX_FINGER_CELLS,
                object.perimeter() / MAX_FINGER_CELLS as Real
            ),
        ));
    }
    if f.spacing > object.perimeter() {
        return Err(SceneError::new(
            "fingers.spacing",
            format!(
                "{} is longer than the object's perimeter {}",
                f.spacing,
                object.perimeter()
            ),
        ));
    }
    let gap = match f.gap.as_str() {
        "surface" => FingerGap::Surface,
        "contact_points" => FingerGap::ContactPoints,
        other => {
            return Err(SceneError::new(
                "fingers.gap",
                format!(
                    "`{other}` is not a distance between fingers: use \"surface\" (disk surface to disk surface) or \"contact_points\" (between the contact points on the object)"
                ),
            ));
        }
    };
    let (mut slide, mut roll) = (false, false);
    for (k, m) in f.motion.iter().enumerate() {
        let seen = match m.as_str() {
            "slide" => std::mem::replace(&mut slide, true),
            "roll" => std::mem::replace(&mut roll, true),
            other => {
                return Err(SceneError::new(
                    format!("fingers.motion[{k}]"),
                    format!(
                        "`{}` is not a finger motion: use \"slide\" (the finger slips over the object) or \"roll\" (the disk rolls without slipping)",
                        other.escape_debug()
                    ),
                ));
            }
        };
        if seen {
            return Err(SceneError::new(
                format!("fingers.motion[{k}]"),
                format!("`{m}` is listed twice; list each motion once"),
            ));
        }
    }
    Ok(Fingers {
        slide,
        roll,
        count: f.count,
        radius: f.radius,
        max_gap: f.max_gap,
        gap,
        spacing: f.spacing,
        clearance: f.clearance.unwrap_or(DEFAULT_CLEARANCE * f.radius),
        mu: spec.friction.fingers.nominal(),
        fmax: spec.limits.finger_normal_force,
        edges,
    })
}

/// `fingers.edges`: indices of object edges, each once, at least one;
/// increasing. `None` when the key is omitted.
fn finger_edges(f: &FingersSpec, object: &Object) -> Result<Option<Vec<usize>>, SceneError> {
    let Some(list) = &f.edges else {
        return Ok(None);
    };
    let n = object.edge_count();
    if list.is_empty() {
        return Err(SceneError::new(
            "fingers.edges",
            "lists no edge: give at least one object edge, or omit the key to let fingers touch every edge",
        ));
    }
    for (k, &j) in list.iter().enumerate() {
        if j >= n {
            return Err(SceneError::new(
                format!("fingers.edges[{k}]"),
                format!(
                    "the object has no edge {j}: its {n} edges are 0 to {} (edge j runs from vertex j to j + 1)",
                    n - 1
                ),
            ));
        }
        if let Some(first) = list[..k].iter().position(|&e| e == j) {
            return Err(SceneError::new(
                format!("fingers.edges[{k}]"),
                format!(
                    "edge {j} is listed twice (also as fingers.edges[{first}]); list each edge once"
                ),
            ));
        }
    }
    let mut edges = list.clone();
    edges.sort_unstable();
    let cells: u64 = edges
        .iter()
        .map(|&j| object.edge_cell_count(j, f.spacing).unwrap_or(u64::MAX))
        .fold(0, u64::saturating_add);
    if cells < f.count as u64 {
        return Err(SceneError::new(
            "fingers.edges",
            format!(
                "edges {edges:?} hold {cells} finger cells at spacing {}, fewer than the {} fingers",
                f.spacing, f.count
            ),
        ));
    }
    Ok(Some(edges))
}

/// `start.fingers` or `goal.fingers` as finger cells in increasing order:
/// each arc length (modulo the perimeter) snapped to the centre of the
/// finger cell it lies in, at most half a cell away; one per finger, on
/// edges fingers may touch, not on a vertex, no two in one cell.
fn endpoint_fingers(field: &str, list: Option<&[Real]>, world: &World) -> Result<Option<Vec<u16>>> {
    let Some(list) = list else {
        return Ok(None);
    };
    let (object, fingers) = (&world.object, &world.fingers);
    if list.len() != fingers.count {
        return Err(SceneError::new(
            field,
            format!(
                "{} finger positions, but fingers.count is {}: give one arc length per finger",
                list.len(),
                fingers.count
            ),
        )
        .into());
    }
    let cells = crate::lattice::finger_cells(object, fingers)?;
    let perimeter = object.perimeter();
    let mut out: Vec<u16> = Vec::with_capacity(list.len());
    for (k, &u) in list.iter().enumerate() {
        let at = format!("{field}[{k}]");
        finite(&at, u)?;
        if u.abs() > 1e6 * perimeter {
            return Err(SceneError::new(
                at,
                format!("{u} is more than 1e6 perimeters ({perimeter}) from vertex 0"),
            )
            .into());
        }
        let Some(p) = crate::contact::FingerPoint::at(object, u) else {
            return Err(SceneError::new(
                at,
                format!("u = {u} is on a vertex of the object, where a finger has no normal"),
            )
            .into());
        };
        if !fingers.touches_edge(p.edge) {
            return Err(SceneError::new(
                at,
                format!(
                    "u = {u} is on object edge {}, which fingers.edges = {:?} leaves out",
                    p.edge,
                    fingers.edges().unwrap_or_default()
                ),
            )
            .into());
        }
        // Cells split their edge equally: the nearest centre on the edge is
        // the cell `u` lies in.
        let cell = (0..cells.len())
            .filter(|&c| cells[c].edge == p.edge)
            .min_by(|&a, &b| {
                (cells[a].u - p.u)
                    .abs()
                    .total_cmp(&(cells[b].u - p.u).abs())
            })
            .expect("an edge fingers may touch has a cell") as u16;
        if let Some(j) = out.iter().position(|&c| c == cell) {
            return Err(SceneError::new(
                at,
                format!(
                    "u = {u} lies in the same finger cell (centre u = {}) as {field}[{j}]: fingers need distinct cells, at least fingers.spacing = {} apart",
                    cells[cell as usize].u, fingers.spacing
                ),
            )
            .into());
        }
        out.push(cell);
    }
    out.sort_unstable();
    Ok(Some(out))
}

fn build_pose(field: &str, spec: &PoseSpec) -> Result<Pose, SceneError> {
    for v in spec.pose {
        finite(field, v)?;
    }
    Ok(Pose::from_array(spec.pose))
}
