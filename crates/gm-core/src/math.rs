//! Scalar, vector and pose types shared by the whole pipeline.
//!
//! World frame: x right, y up, gravity along -y. Angles are radians in code and
//! degrees in files and reports; [`Pose::theta_deg`] and [`sin_cos_deg`] are the
//! only places that convert.

pub use parry2d_f64::math::{Real, Vector};

/// Builds a [`Vector`] from its two components.
pub fn vector(x: Real, y: Real) -> Vector {
    Vector::new(x, y)
}

/// 2D cross product `a × b` (the z component of the 3D cross product).
pub fn cross(a: Vector, b: Vector) -> Real {
    a.x * b.y - a.y * b.x
}

/// `v` turned by -90° (clockwise): for a contact normal `n` this is the
/// tangent `t = (n_y, -n_x)` that completes a right-handed local frame.
pub fn right_of(v: Vector) -> Vector {
    vector(v.y, -v.x)
}

/// Sine and cosine of an angle in degrees, exact at multiples of 90°.
///
/// Lattice angles such as -90° must give the same pose whichever state computes
/// it, so the common right angles are not left to `f64::sin_cos` rounding.
pub fn sin_cos_deg(deg: Real) -> (Real, Real) {
    let r = deg.rem_euclid(360.0);
    match r {
        0.0 => (0.0, 1.0),
        90.0 => (1.0, 0.0),
        180.0 => (0.0, -1.0),
        270.0 => (-1.0, 0.0),
        _ => r.to_radians().sin_cos(),
    }
}

/// The signed turn from orientation `a` to `b` (degrees) in (-180, 180].
pub fn turn_between(a: Real, b: Real) -> Real {
    180.0 - (180.0 - (b - a)).rem_euclid(360.0)
}

/// Carries θ continuously (degrees): the object is at `carried`, which is
/// the lattice orientation `from` up to whole turns, and moves to the
/// lattice orientation `to` by the shorter turn, in (-180°, 180°]. The
/// result is `to` up to whole turns, and exactly `to` where they agree.
///
/// This is the one rule by which a plan's θ is carried along its steps
/// (`plan::carry_theta`) and by which the search counts whole turns
/// (`search::turns`).
pub fn carry_turn(carried: Real, from: Real, to: Real) -> Real {
    let next = carried + turn_between(from, to);
    to + 360.0 * ((next - to) / 360.0).round()
}

/// The whole turns by which the carried orientation `carried` differs from
/// the lattice orientation `lattice` (degrees).
pub fn whole_turns(carried: Real, lattice: Real) -> i64 {
    ((carried - lattice) / 360.0).round() as i64
}

/// A rotation by `theta`, stored as its sine and cosine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rotation {
    /// sin θ.
    pub sin: Real,
    /// cos θ.
    pub cos: Real,
}

impl Rotation {
    /// The rotation by `deg` degrees counter-clockwise.
    pub fn from_degrees(deg: Real) -> Self {
        let (sin, cos) = sin_cos_deg(deg);
        Self { sin, cos }
    }

    /// `R v`.
    pub fn apply(&self, v: Vector) -> Vector {
        vector(
            self.cos * v.x - self.sin * v.y,
            self.sin * v.x + self.cos * v.y,
        )
    }

    /// `Rᵀ v`, the inverse rotation.
    pub fn apply_inverse(&self, v: Vector) -> Vector {
        vector(
            self.cos * v.x + self.sin * v.y,
            -self.sin * v.x + self.cos * v.y,
        )
    }

    /// `R' v`, the derivative of `R(θ) v` with respect to θ (per radian).
    pub fn derivative(&self, v: Vector) -> Vector {
        vector(
            -self.sin * v.x - self.cos * v.y,
            self.cos * v.x - self.sin * v.y,
        )
    }
}

/// The pose of the object frame in the world: origin `(x, y)` and orientation θ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Position of the object frame's origin, world frame.
    pub position: Vector,
    /// Orientation in degrees, counter-clockwise (kept in degrees so lattice
    /// values stay exact; see [`sin_cos_deg`]).
    pub theta_deg: Real,
}

impl Pose {
    /// A pose from `[x, y, theta_deg]`.
    pub fn from_array(a: [Real; 3]) -> Self {
        Self {
            position: vector(a[0], a[1]),
            theta_deg: a[2],
        }
    }

    /// `[x, y, theta_deg]`.
    pub fn to_array(&self) -> [Real; 3] {
        [self.position.x, self.position.y, self.theta_deg]
    }

    /// The pose's rotation.
    pub fn rotation(&self) -> Rotation {
        Rotation::from_degrees(self.theta_deg)
    }

    /// Maps a point from the object frame to the world frame.
    pub fn transform_point(&self, p: Vector) -> Vector {
        self.rotation().apply(p) + self.position
    }

    /// Maps a point from the world frame to the object frame.
    pub fn inverse_transform_point(&self, p: Vector) -> Vector {
        self.rotation().apply_inverse(p - self.position)
    }

    /// The same pose as a parry isometry, for geometric queries.
    pub fn to_parry(&self) -> parry2d_f64::math::Pose {
        let r = self.rotation();
        parry2d_f64::math::Pose::from_parts(
            self.position,
            parry2d_f64::math::Rotation::from_cos_sin_unchecked(r.cos, r.sin),
        )
    }
}

/// The velocity of the object frame: its origin's velocity and its turning rate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Twist {
    /// Velocity of the object frame's origin, world frame.
    pub linear: Vector,
    /// Turning rate, radians per unit of motion (counter-clockwise positive).
    pub angular: Real,
}

impl Twist {
    /// Velocity of the object point currently at world position `p`, when the
    /// object frame's origin is at `origin`.
    pub fn velocity_at(&self, origin: Vector, p: Vector) -> Vector {
        let r = p - origin;
        self.linear + vector(-self.angular * r.y, self.angular * r.x)
    }

    /// The twist scaled by `s`.
    pub fn scaled(&self, s: Real) -> Self {
        Self {
            linear: self.linear * s,
            angular: self.angular * s,
        }
    }
}

/// The distance from `p` to the segment from `a` to `b`.
pub fn segment_distance(p: Vector, a: Vector, b: Vector) -> Real {
    let d = b - a;
    let l2 = d.dot(d);
    let s = if l2 > 0.0 {
        ((p - a).dot(d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + d * s - p).length()
}

/// A number for text output: at most 6 decimals, no trailing zeros, no `-0`;
/// in exponent form (shortest round trip) from 1e9 in magnitude and for
/// infinities and NaN.
pub fn number(v: Real) -> String {
    if !v.is_finite() || v.abs() >= 1e9 {
        return format!("{v:e}");
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn right_angles_are_exact() {
        assert_eq!(sin_cos_deg(-90.0), (-1.0, 0.0));
        assert_eq!(sin_cos_deg(450.0), (1.0, 0.0));
        let (s, c) = sin_cos_deg(30.0);
        assert!((s - 0.5).abs() < 1e-15 && (c - 0.75f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn rotation_derivative_matches_finite_difference() {
        let v = vector(0.3, -1.7);
        let h: Real = 1e-6;
        let a = Rotation::from_degrees(37.0);
        let fd = (Rotation::from_degrees(37.0 + h.to_degrees()).apply(v)
            - Rotation::from_degrees(37.0 - h.to_degrees()).apply(v))
            / (2.0 * h);
        assert!((a.derivative(v) - fd).length() < 1e-8);
    }
}
