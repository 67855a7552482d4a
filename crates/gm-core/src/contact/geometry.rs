//! The geometry of a configuration: where the fingers sit on the object and
//! whether the object and the finger disks fit the environment.
//!
//! Entry points: [`FingerPoint::at`] places a finger by arc length,
//! [`FingerPoint::placed`] puts it in the world at a pose, and
//! [`check_geometry`] tests a whole configuration with parry's queries.

use std::fmt;

use parry2d_f64::query;
use parry2d_f64::shape::Ball;

use crate::math::{Pose, Real, Vector};
use crate::stability::Contact;
use crate::world::{FingerGap, Fingers, Object, World};

/// Geometric tolerance relative to the object's size: touching within this is
/// contact, deeper is penetration.
pub const GEOMETRY_TOLERANCE: Real = 1e-6;

/// A finger's place on the object boundary, object frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingerPoint {
    /// Arc length from vertex 0, counter-clockwise, in [0, perimeter).
    pub u: Real,
    /// The edge it is on.
    pub edge: usize,
    /// The boundary point, object frame.
    pub point: Vector,
    /// The edge's outward unit normal, object frame.
    pub normal: Vector,
}

impl FingerPoint {
    /// The finger at arc length `u` (taken modulo the perimeter), or `None` when
    /// `u` is within `tol` of a vertex, where the normal is undefined.
    pub fn at(object: &Object, u: Real) -> Option<FingerPoint> {
        let u = u.rem_euclid(object.perimeter());
        let tol = GEOMETRY_TOLERANCE * object.size;
        let edge = object
            .arc_lengths
            .partition_point(|&s| s <= u)
            .saturating_sub(1)
            .min(object.edge_count() - 1);
        let along = u - object.arc_lengths[edge];
        if along <= tol || object.edge_length(edge) - along <= tol {
            return None;
        }
        let point = object.vertex(edge) + object.edge_direction(edge) * along;
        Some(FingerPoint {
            u,
            edge,
            point,
            normal: object.edge_normal(edge),
        })
    }

    /// The boundary point and the disk centre in the world at `pose`.
    pub fn placed(&self, pose: &Pose, radius: Real) -> PlacedFinger {
        let r = pose.rotation();
        let point = pose.transform_point(self.point);
        let outward = r.apply(self.normal);
        PlacedFinger {
            point,
            center: point + outward * radius,
            inward: -outward,
        }
    }
}

/// Whether finger cell `b` follows `a` on the boundary (counter-clockwise
/// when `forward`, else clockwise) with no boundary between them left out
/// of the lattice: the next cell of the same edge, or the first cell of the
/// next edge. `a` and `b` are next to each other in their lattice, which
/// holds every cell of each edge it touches, in order.
pub fn neighbouring_cells(
    object: &Object,
    a: &FingerPoint,
    b: &FingerPoint,
    forward: bool,
) -> bool {
    let n = object.edge_count();
    let (first, second) = if forward { (a, b) } else { (b, a) };
    if first.edge == second.edge {
        // Not the wrap from an edge's last cell to its first.
        first.u < second.u
    } else {
        second.edge == (first.edge + 1) % n
    }
}

/// A finger in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacedFinger {
    /// Contact point on the object boundary.
    pub point: Vector,
    /// Centre of the finger disk (one radius along the outward normal).
    pub center: Vector,
    /// The object's inward unit normal at the contact.
    pub inward: Vector,
}

impl PlacedFinger {
    /// The finger's contact for the stability LP (fingers never slide on the object).
    pub fn contact(&self, fingers: &Fingers) -> Contact {
        fingers.contact(self.point, self.inward)
    }
}

/// Why a configuration's geometry is invalid.
#[derive(Clone, Debug, PartialEq)]
pub enum GeometryFault {
    /// The contacts do not determine the pose.
    Undetermined,
    /// Contact `contact` of the state falls off the end of its environment edge.
    OffEdge {
        /// Index in the state's contacts.
        contact: usize,
    },
    /// Contact `contact` does not touch: its object point is `distance` off
    /// its environment line (a state whose position its other contacts fix).
    Apart {
        /// Index in the state's contacts.
        contact: usize,
        /// The signed distance (positive: a gap, negative: penetration).
        distance: Real,
    },
    /// Under the given motion, the object point of contact `contact` moves
    /// into its environment edge (negative normal velocity) or away from it
    /// (positive: the contact would break).
    ContactMoves {
        /// Index in the state's contacts.
        contact: usize,
        /// The point's velocity along the object's inward normal.
        normal_velocity: Real,
    },
    /// The object penetrates an environment element.
    ObjectPenetrates {
        /// Element index.
        element: usize,
        /// Depth.
        depth: Real,
    },
    /// Object vertex `vertex` lies outside the workspace.
    OutsideWorkspace {
        /// Object vertex index.
        vertex: usize,
    },
    /// A finger sits on a vertex.
    FingerOnVertex {
        /// Finger index.
        finger: usize,
    },
    /// A finger disk penetrates an environment element.
    FingerPenetrates {
        /// Finger index.
        finger: usize,
        /// Element index.
        element: usize,
    },
    /// A finger disk cuts into the object itself, near a reflex corner.
    FingerInObject {
        /// Finger index.
        finger: usize,
        /// Depth.
        depth: Real,
    },
    /// Two finger disks overlap.
    FingersOverlap {
        /// First finger.
        a: usize,
        /// Second finger.
        b: usize,
    },
    /// Two finger disks are further apart than `max_gap`.
    FingersTooFar {
        /// First finger.
        a: usize,
        /// Second finger.
        b: usize,
    },
}

impl GeometryFault {
    /// A sentence for reports, with element names from `world`.
    pub fn describe(&self, world: &World) -> String {
        let name = |e: &usize| world.environment[*e].name.as_str();
        match self {
            GeometryFault::Undetermined => {
                "the contacts do not determine the object's position".into()
            }
            GeometryFault::OffEdge { contact } => {
                format!("contact {contact} falls off the end of its environment edge")
            }
            GeometryFault::Apart { contact, distance } => {
                format!(
                    "contact {contact} does not touch: its point is {distance:.6e} off its environment line"
                )
            }
            GeometryFault::ContactMoves {
                contact,
                normal_velocity,
            } if *normal_velocity < 0.0 => format!(
                "the motion drives contact {contact}'s point into its environment edge (normal velocity {normal_velocity:.6})"
            ),
            GeometryFault::ContactMoves {
                contact,
                normal_velocity,
            } => format!(
                "the motion moves contact {contact}'s point away from its environment edge (normal velocity {normal_velocity:.6}): the contact would break, but the state assumes that all of its contacts hold"
            ),
            GeometryFault::ObjectPenetrates { element, depth } => {
                format!("the object penetrates `{}` by {depth:.3e}", name(element))
            }
            GeometryFault::OutsideWorkspace { vertex } => {
                format!("object vertex {vertex} lies outside the workspace")
            }
            GeometryFault::FingerOnVertex { finger } => {
                format!("finger {finger} sits on a vertex, where the normal is undefined")
            }
            GeometryFault::FingerPenetrates { finger, element } => {
                format!("finger {finger} penetrates `{}`", name(element))
            }
            GeometryFault::FingerInObject { finger, depth } => format!(
                "finger {finger}'s disk cuts into the object by {depth:.3e}, near a reflex corner"
            ),
            GeometryFault::FingersOverlap { a, b } => format!("fingers {a} and {b} overlap"),
            GeometryFault::FingersTooFar { a, b } => {
                format!(
                    "fingers {a} and {b} are more than max_gap = {} apart ({})",
                    world.fingers.max_gap,
                    match world.fingers.gap {
                        FingerGap::Surface => "disk surface to disk surface",
                        FingerGap::ContactPoints => "between their contact points",
                    }
                )
            }
        }
    }
}

impl fmt::Display for GeometryFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{self:?}")
    }
}

/// Whether the object at `pose` penetrates the environment (parry
/// `query::contact`, whose negative distance is the penetration depth).
///
/// The object is queried piece by piece ([`Object::pieces`]), each convex
/// piece against each element (a half-plane, a convex polygon, or a
/// `Compound` of a polygon's convex pieces): the deepest pair decides.
/// The environment shape always comes first: parry 0.31 returns a wrong depth
/// for `contact(shape, half-space)` (it applies the pose the wrong way round),
/// while `contact(half-space, shape)` is right; `tests::halfspace_order` pins
/// it. A `Compound` object against a half-plane would reach that wrong order
/// inside parry, hence the loop over the object's pieces here.
pub fn check_object(world: &World, pose: &Pose) -> Result<(), GeometryFault> {
    check_object_within(world, pose, GEOMETRY_TOLERANCE * world.object.size)
}

/// [`check_object`] with penetration (and leaving the workspace) allowed up
/// to `tol` (length).
pub fn check_object_within(world: &World, pose: &Pose, tol: Real) -> Result<(), GeometryFault> {
    if let Some(w) = &world.workspace {
        for (vertex, &v) in world.object.vertices.iter().enumerate() {
            if !w.contains(pose.transform_point(v), tol) {
                return Err(GeometryFault::OutsideWorkspace { vertex });
            }
        }
    }
    let pos = pose.to_parry();
    for (element, e) in world.environment.iter().enumerate() {
        if let Some(c) = object_contact(world, e, &pos, 0.0)
            && c.dist < -tol
        {
            return Err(GeometryFault::ObjectPenetrates {
                element,
                depth: -c.dist,
            });
        }
    }
    Ok(())
}

/// parry's contact between element `e` and the object at parry pose `pos`
/// within `prediction`: the deepest (or, apart, the nearest) of its pieces'
/// contacts, the element queried first (see [`check_object`]).
pub fn object_contact(
    world: &World,
    e: &crate::world::Element,
    pos: &parry2d_f64::math::Pose,
    prediction: Real,
) -> Option<query::Contact> {
    let (shape, epos) = e.collider();
    world
        .object
        .pieces
        .iter()
        .filter_map(|piece| query::contact(&epos, shape, pos, piece, prediction).ok()?)
        .min_by(|a, b| a.dist.total_cmp(&b.dist))
}

/// Whether finger `index`'s disk, placed on the object at `pose`, penetrates
/// the environment or the object itself. A disk touching a convex object
/// from outside one of its edges cannot enter it; near a reflex corner of a
/// non-convex object it can cut into the neighbouring edge.
pub fn check_finger(
    world: &World,
    pose: &Pose,
    index: usize,
    finger: &PlacedFinger,
) -> Result<(), GeometryFault> {
    let tol = GEOMETRY_TOLERANCE * world.object.size;
    let ball = Ball::new(world.fingers.radius);
    let pos = parry2d_f64::math::Pose::from_translation(finger.center);
    for (element, e) in world.environment.iter().enumerate() {
        let (shape, epos) = e.collider();
        if let Ok(Some(c)) = query::contact(&epos, shape, &pos, &ball, 0.0)
            && c.dist < -tol
        {
            return Err(GeometryFault::FingerPenetrates {
                finger: index,
                element,
            });
        }
    }
    if !world.object.is_convex() {
        let local = pose.inverse_transform_point(finger.center);
        let depth = disk_in_object(&world.object, local, world.fingers.radius);
        if depth > tol {
            return Err(GeometryFault::FingerInObject {
                finger: index,
                depth,
            });
        }
    }
    Ok(())
}

/// How deep a disk of `radius` centred at `center` (object frame) reaches
/// into the object: `radius` less the centre's distance from the solid
/// polygon (parry's point query on its pieces), so positive when it cuts in.
pub fn disk_in_object(object: &Object, center: Vector, radius: Real) -> Real {
    radius - object.shape().distance_to_local_point(center, true)
}

/// Whether two finger disks neither overlap nor stand more than `max_gap`
/// apart, measured disk surface to disk surface or between their contact
/// points as [`Fingers::gap`](crate::world::Fingers::gap) says.
pub fn check_finger_pair(
    world: &World,
    a: (usize, &PlacedFinger),
    b: (usize, &PlacedFinger),
) -> Result<(), GeometryFault> {
    let tol = GEOMETRY_TOLERANCE * world.object.size;
    let ball = Ball::new(world.fingers.radius);
    let pa = parry2d_f64::math::Pose::from_translation(a.1.center);
    let pb = parry2d_f64::math::Pose::from_translation(b.1.center);
    let far = match world.fingers.gap {
        FingerGap::Surface => {
            match query::contact(&pa, &ball, &pb, &ball, world.fingers.max_gap + tol) {
                Ok(Some(c)) if c.dist < -tol => {
                    return Err(GeometryFault::FingersOverlap { a: a.0, b: b.0 });
                }
                Ok(Some(_)) => false,
                _ => true,
            }
        }
        FingerGap::ContactPoints => {
            if let Ok(Some(c)) = query::contact(&pa, &ball, &pb, &ball, 0.0)
                && c.dist < -tol
            {
                return Err(GeometryFault::FingersOverlap { a: a.0, b: b.0 });
            }
            (a.1.point - b.1.point).length() > world.fingers.max_gap + tol
        }
    };
    if far {
        Err(GeometryFault::FingersTooFar { a: a.0, b: b.0 })
    } else {
        Ok(())
    }
}

/// Checks a whole configuration: the object against the environment, each
/// finger against the environment, and every pair of fingers.
pub fn check_geometry(
    world: &World,
    pose: &Pose,
    fingers: &[PlacedFinger],
) -> Result<(), GeometryFault> {
    check_object(world, pose)?;
    for (i, f) in fingers.iter().enumerate() {
        check_finger(world, pose, i, f)?;
    }
    for i in 0..fingers.len() {
        for j in i + 1..fingers.len() {
            check_finger_pair(world, (i, &fingers[i]), (j, &fingers[j]))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::vector;

    #[test]
    fn halfspace_order() {
        // A 4 x 2 box resting on the floor touches it; 0.5 lower it penetrates by 0.5.
        let poly = parry2d_f64::shape::ConvexPolygon::from_convex_polyline_unmodified(vec![
            vector(-2.0, -1.0),
            vector(2.0, -1.0),
            vector(2.0, 1.0),
            vector(-2.0, 1.0),
        ])
        .unwrap();
        let floor = parry2d_f64::shape::HalfSpace::new(vector(0.0, 1.0));
        let id = parry2d_f64::math::Pose::identity();
        for (y, depth) in [(1.0, 0.0), (0.5, 0.5)] {
            let at = parry2d_f64::math::Pose::translation(0.0, y);
            let right = query::contact(&id, &floor, &at, &poly, 0.0)
                .unwrap()
                .unwrap();
            assert!((right.dist + depth).abs() < 1e-12, "{right:?}");
            // The other order is wrong in parry 0.31 (depth 2 for a resting box); if
            // this starts to fail, parry is fixed and the order no longer matters.
            let wrong = query::contact(&at, &poly, &id, &floor, 0.0)
                .unwrap()
                .unwrap();
            assert!((wrong.dist + depth).abs() > 0.4, "{wrong:?}");
        }
    }
}
