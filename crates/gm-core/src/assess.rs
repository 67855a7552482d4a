//! The stability of one configuration of a scene, reported in full: the
//! geometry checks, then the LP with every contact's force. This is what
//! `gm stability` prints, what Python's `graspless.stability()` returns and
//! what each step of a plan carries.
//!
//! Entry points: [`assess`] for a state's coordinates and finger positions,
//! and [`assess_query`] for a [`Query`] as the front ends take it, checked,
//! with errors that name the [`QueryArgument`] at fault.

use serde::{Deserialize, Serialize};

use crate::contact::{self, Coords, FingerPoint, GeometryFault, PlacedFinger};
use crate::math::{Pose, Real, Twist, Vector, vector};
use crate::scene::Scene;
use crate::stability::{Contact, Mode, Solver, StabilityStatus};

/// What a reported contact is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactKind {
    /// The object against an environment element.
    Environment,
    /// A finger against the object.
    Finger,
}

impl ContactKind {
    /// The name used in files, messages and Python (as serde writes it).
    pub fn as_str(&self) -> &'static str {
        match self {
            ContactKind::Environment => "environment",
            ContactKind::Finger => "finger",
        }
    }
}

/// Whether a reported contact sticks or slides.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactMode {
    /// Static friction.
    Stick,
    /// Sliding on the cone edge that opposes the slip.
    Slide,
}

impl ContactMode {
    /// The name used in files, messages and Python (as serde writes it).
    pub fn as_str(&self) -> &'static str {
        match self {
            ContactMode::Stick => "stick",
            ContactMode::Slide => "slide",
        }
    }
}

impl From<Mode> for ContactMode {
    fn from(mode: Mode) -> Self {
        match mode {
            Mode::Stick => ContactMode::Stick,
            Mode::Slide { .. } => ContactMode::Slide,
        }
    }
}

/// A configuration's full stability report: what `gm stability --json` prints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Assessment {
    /// The outcome.
    pub status: StabilityStatus,
    /// The margin d, or `None` where no LP was solved or balance is impossible.
    pub d: Option<Real>,
    /// `[x, y, theta_deg]` of the object frame.
    pub pose: [Real; 3],
    /// The object's centroid, world frame.
    pub centroid: [Real; 2],
    /// Why the configuration is invalid or has no equilibrium; `None` otherwise.
    pub reason: Option<String>,
    /// Every contact: environment contacts first, then fingers in order.
    pub contacts: Vec<ContactReport>,
    /// Every finger.
    pub fingers: Vec<FingerReport>,
}

/// One contact of an [`Assessment`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactReport {
    /// `environment` or `finger`.
    pub kind: ContactKind,
    /// The environment element's name, or the finger's index.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub element: Option<String>,
    /// Finger index for finger contacts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finger: Option<usize>,
    /// Contact point, world frame.
    pub point: [Real; 2],
    /// The object's inward unit normal, world frame.
    pub normal: [Real; 2],
    /// Friction coefficient.
    pub mu: Real,
    /// Normal force limit.
    pub fmax: Real,
    /// `stick` or `slide`.
    pub mode: ContactMode,
    /// Force on the object, world frame, by the force rule; `None` where no
    /// forces were solved.
    pub force: Option<[Real; 2]>,
}

/// One finger of an [`Assessment`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FingerReport {
    /// Arc length from vertex 0, counter-clockwise.
    pub u: Real,
    /// Contact point on the object, world frame.
    pub point: [Real; 2],
    /// Disk centre, world frame.
    pub center: [Real; 2],
}

pub(crate) fn arr(v: Vector) -> [Real; 2] {
    [v.x, v.y]
}

/// Checks the configuration of state `state` at `coords` with fingers at arc
/// lengths `fingers` and, when `twist` is given, the object moving with that
/// velocity (contacts whose points move along their edge slide).
///
/// Fingers may sit anywhere on the boundary (not only on lattice points) except
/// on a vertex; `u` is taken modulo the perimeter.
pub fn assess(
    scene: &Scene,
    state: usize,
    coords: &Coords,
    fingers: &[Real],
    twist: Option<&Twist>,
    solver: &Solver,
) -> Assessment {
    assess_modes(scene, state, coords, fingers, twist, &[], solver)
}

/// The LP contacts of a configuration, or the report of why it is invalid.
pub fn configuration(
    scene: &Scene,
    state: usize,
    coords: &Coords,
    fingers: &[Real],
    twist: Option<&Twist>,
    finger_modes: &[Mode],
) -> Result<Configuration, Box<Assessment>> {
    let world = scene.world();
    let st = &scene.states()[state];
    let object = world.object();
    let invalid =
        |pose: Option<&Pose>, fault: GeometryFault, fingers: Vec<FingerReport>| Assessment {
            status: StabilityStatus::InvalidGeometry,
            d: None,
            pose: pose.map_or([Real::NAN; 3], Pose::to_array),
            centroid: pose.map_or(
                [Real::NAN; 2],
                |p| arr(p.transform_point(object.centroid())),
            ),
            reason: Some(fault.describe(world)),
            contacts: Vec::new(),
            fingers,
        };
    let Some(pose) = st.pose(object, coords) else {
        return Err(Box::new(invalid(
            None,
            GeometryFault::Undetermined,
            Vec::new(),
        )));
    };
    let placed: Vec<Option<PlacedFinger>> = fingers
        .iter()
        .map(|&u| FingerPoint::at(object, u).map(|p| p.placed(&pose, world.fingers().radius())))
        .collect();
    let reports: Vec<FingerReport> = fingers
        .iter()
        .zip(&placed)
        .map(|(&u, p)| {
            let (point, center) = p.map_or(([Real::NAN; 2], [Real::NAN; 2]), |p| {
                (arr(p.point), arr(p.center))
            });
            FingerReport {
                u: u.rem_euclid(object.perimeter()),
                point,
                center,
            }
        })
        .collect();
    if let Some(finger) = placed.iter().position(Option::is_none) {
        return Err(Box::new(invalid(
            Some(&pose),
            GeometryFault::FingerOnVertex { finger },
            reports,
        )));
    }
    let placed: Vec<PlacedFinger> = placed.into_iter().flatten().collect();
    let mut contacts = match st.environment_contacts(world, &pose, twist) {
        Ok(c) => c,
        Err(fault) => return Err(Box::new(invalid(Some(&pose), fault, reports))),
    };
    if let Err(fault) = contact::check_geometry(world, &pose, &placed) {
        return Err(Box::new(invalid(Some(&pose), fault, reports)));
    }
    // Who each LP contact is: the state's environment contacts, then the fingers.
    let who: Vec<(ContactKind, Option<String>, Option<usize>)> = st
        .contact_elements()
        .into_iter()
        .map(|e| {
            let name = world.environment()[e].name().to_string();
            (ContactKind::Environment, Some(name), None)
        })
        .chain((0..placed.len()).map(|i| (ContactKind::Finger, None, Some(i))))
        .collect();
    contacts.extend(placed.iter().enumerate().map(|(i, f)| {
        let mut c = f.contact(world.fingers());
        if let Some(&mode) = finger_modes.get(i) {
            c.mode = mode;
        }
        c
    }));
    Ok(Configuration {
        pose,
        environment: who
            .iter()
            .filter(|w| w.0 == ContactKind::Environment)
            .count(),
        contacts,
        who,
        fingers: reports,
    })
}

/// A configuration's LP contacts, as [`configuration`] builds them.
pub struct Configuration {
    /// The object's pose.
    pub pose: Pose,
    /// The environment contacts, then the fingers'.
    pub contacts: Vec<Contact>,
    /// How many of them are environment contacts.
    pub environment: usize,
    /// Who each contact is: kind, element name, finger index.
    pub who: Vec<(ContactKind, Option<String>, Option<usize>)>,
    /// Every finger.
    pub fingers: Vec<FingerReport>,
}

/// [`assess`] with the fingers' contact modes given: finger i slides or
/// sticks as `finger_modes[i]` says (sticking where the list is short), as
/// while a finger slides over the object.
pub fn assess_modes(
    scene: &Scene,
    state: usize,
    coords: &Coords,
    fingers: &[Real],
    twist: Option<&Twist>,
    finger_modes: &[Mode],
    solver: &Solver,
) -> Assessment {
    let Configuration {
        pose,
        contacts,
        who,
        fingers: reports,
        ..
    } = match configuration(scene, state, coords, fingers, twist, finger_modes) {
        Ok(c) => c,
        Err(invalid) => return *invalid,
    };
    let object = scene.world().object();
    let centroid = pose.transform_point(object.centroid());
    // The nominal parameters: intervals at their midpoints.
    let margin = solver.margin(
        &contacts,
        pose.transform_point(object.center_of_mass()),
        object.weight(),
        true,
    );
    let reason = match margin.status {
        StabilityStatus::NoEquilibrium => Some(
            "no contact forces balance gravity (force and moment balance is infeasible)"
                .to_string(),
        ),
        StabilityStatus::SolverFailed => Some("the LP solver did not converge".to_string()),
        _ => None,
    };
    let contacts = contacts
        .iter()
        .zip(who)
        .enumerate()
        .map(|(i, (c, (kind, element, finger)))| ContactReport {
            kind,
            element,
            finger,
            point: arr(c.point),
            normal: arr(c.normal),
            mu: c.mu,
            fmax: c.fmax,
            mode: c.mode.into(),
            force: margin.forces.get(i).map(|f| arr(*f)),
        })
        .collect();
    Assessment {
        status: margin.status,
        d: margin.d,
        pose: pose.to_array(),
        centroid: arr(centroid),
        reason,
        contacts,
        fingers: reports,
    }
}

/// A configuration as `gm stability` and Python's `graspless.stability` take
/// it: a state by name, coordinates by name (θ in degrees), finger arc lengths
/// and an optional velocity `[dx, dy, dtheta]` (dtheta in degrees).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Query {
    /// The contact state's name.
    pub state: String,
    /// `("theta" | "slide", value)` pairs; fixed coordinates may be left out.
    pub coords: Vec<(String, Real)>,
    /// Finger positions, at most one per finger; fewer test a hold with the
    /// others lifted, as during a regrasp.
    pub fingers: Vec<Real>,
    /// The object's velocity `[dx, dy, dtheta]`, dtheta in degrees.
    pub velocity: Option<Vec<Real>>,
}

/// The part of a [`Query`] an error is about; each front end spells it its
/// own way (`--coords` on the command line, `coords` in Python).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QueryArgument {
    /// [`Query::state`].
    State,
    /// [`Query::coords`].
    Coords,
    /// [`Query::fingers`].
    Fingers,
    /// [`Query::velocity`].
    Velocity,
}

impl QueryArgument {
    /// The field's name: `state`, `coords`, `fingers` or `velocity`.
    pub fn as_str(&self) -> &'static str {
        match self {
            QueryArgument::State => "state",
            QueryArgument::Coords => "coords",
            QueryArgument::Fingers => "fingers",
            QueryArgument::Velocity => "velocity",
        }
    }
}

/// Why a [`Query`] is refused.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct QueryError {
    /// The argument at fault.
    pub argument: QueryArgument,
    /// Why.
    pub reason: String,
}

impl QueryError {
    fn new(argument: QueryArgument, reason: impl Into<String>) -> Self {
        Self {
            argument,
            reason: reason.into(),
        }
    }
}

impl std::fmt::Display for QueryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.argument.as_str(), self.reason)
    }
}

impl std::error::Error for QueryError {}

/// The largest velocity component a [`Query`] may give (length or degrees
/// per unit time).
pub const MAX_VELOCITY: Real = 1e15;

/// Checks `query` and [`assess`]es it.
pub fn assess_query(
    scene: &Scene,
    query: &Query,
    solver: &Solver,
) -> Result<Assessment, QueryError> {
    use QueryArgument as A;
    let state = scene
        .states()
        .iter()
        .position(|s| s.name() == query.state)
        .ok_or_else(|| {
            let names: Vec<_> = scene.states().iter().map(|s| s.name()).collect();
            QueryError::new(
                A::State,
                format!(
                    "no state named `{}` (states: {})",
                    query.state,
                    names.join(", ")
                ),
            )
        })?;
    let finite = |arg: QueryArgument, values: &[Real]| match values.iter().find(|v| !v.is_finite())
    {
        Some(v) => Err(QueryError::new(arg, format!("{v} is not a finite number"))),
        None => Ok(()),
    };
    let (mut theta, mut slide) = (None, None);
    for (k, (coordinate, value)) in query.coords.iter().enumerate() {
        finite(A::Coords, &[*value])?;
        if query.coords[..k].iter().any(|(c, _)| c == coordinate) {
            return Err(QueryError::new(
                A::Coords,
                format!("`{coordinate}` is given twice; give each coordinate once"),
            ));
        }
        match coordinate.as_str() {
            "theta" => theta = Some(*value),
            "slide" => slide = Some(*value),
            other => {
                return Err(QueryError::new(
                    A::Coords,
                    format!("unknown coordinate `{other}` (theta, slide)"),
                ));
            }
        }
    }
    let coords = scene.states()[state]
        .coords_from(theta, slide)
        .map_err(|e| QueryError::new(A::Coords, e))?;
    finite(A::Fingers, &query.fingers)?;
    let count = scene.world().fingers().count();
    if query.fingers.len() > count {
        return Err(QueryError::new(
            A::Fingers,
            format!(
                "the scene has {count} fingers; {} positions given (give at most one per finger)",
                query.fingers.len()
            ),
        ));
    }
    let twist = match &query.velocity {
        None => None,
        Some(v) => {
            finite(A::Velocity, v)?;
            // Slip speeds are squared: past this the LP's inputs overflow.
            if let Some(x) = v.iter().find(|x| x.abs() > MAX_VELOCITY) {
                return Err(QueryError::new(
                    A::Velocity,
                    format!(
                        "{x:e} is larger than {MAX_VELOCITY:e} in magnitude; only the velocity's direction sets the contact modes, so give it in smaller units"
                    ),
                ));
            }
            if v.len() != 3 {
                return Err(QueryError::new(
                    A::Velocity,
                    "give dx, dy, dtheta (dtheta in degrees)",
                ));
            }
            Some(Twist {
                linear: vector(v[0], v[1]),
                angular: v[2].to_radians(),
            })
        }
    };
    // The state assumes every contact holds: a motion must keep each contact
    // point on its environment edge, neither driving it in nor lifting it off.
    if let Some(tw) = &twist {
        let st = &scene.states()[state];
        if let Some(pose) = st.pose(scene.world().object(), &coords)
            && let Err(fault @ GeometryFault::ContactMoves { contact, .. }) =
                st.environment_contacts(scene.world(), &pose, Some(tw))
        {
            return Err(QueryError::new(
                A::Velocity,
                format!(
                    "in state `{}`, contact {contact} ({}): {}",
                    st.name(),
                    st.contact_label(scene.world(), contact),
                    fault.describe(scene.world())
                ),
            ));
        }
    }
    Ok(assess(
        scene,
        state,
        &coords,
        &query.fingers,
        twist.as_ref(),
        solver,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_serde_names() {
        for k in [ContactKind::Environment, ContactKind::Finger] {
            assert_eq!(serde_json::to_value(k).unwrap(), k.as_str());
        }
        for m in [ContactMode::Stick, ContactMode::Slide] {
            assert_eq!(serde_json::to_value(m).unwrap(), m.as_str());
        }
    }
}
