//! Barr's twist about an axis, with its closed-form inverse (a ground-truth deformation).

use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

use super::{Deform, Evaluation, Support, outer};
use crate::id::{DeformerId, partial_eq_ignoring_id};
use crate::validate::{FieldPath, Validate, ValidationError};

/// Barr's (1984) twist: each point turns about an axis by an angle that grows linearly along it.
///
/// With `n` the unit axis, `r = x̂ − origin` and `z = r·n`, the point turns by `θ = rate · z`
/// about `n` (right-handed): `D(x̂) = origin + R(n, θ) r`. Points in the plane through `origin`
/// normal to the axis stay put. `det J = 1` everywhere: a twist keeps volume.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Twist {
    /// Which deformer this is (runtime only: never saved, ignored by equality).
    #[serde(skip)]
    pub id: DeformerId,
    /// A point on the axis; the twist angle is zero in the plane through it.
    pub origin: Vec3,
    /// Direction of the axis; any nonzero length.
    pub axis: Vec3,
    /// Radians of turn per unit length along the axis.
    pub rate: f32,
}

partial_eq_ignoring_id!(Twist { origin, axis, rate });

impl Default for Twist {
    fn default() -> Self {
        Self {
            id: DeformerId::fresh(),
            origin: Vec3::ZERO,
            axis: Vec3::Y,
            rate: 0.0,
        }
    }
}

impl Twist {
    /// The closed-form inverse: a point keeps its height along the axis, so turning it back by
    /// `−rate · z` undoes the twist.
    pub fn inverse(&self, x: Vec3) -> Vec3 {
        let n = self.axis.normalize();
        let r = x - self.origin;
        self.origin + Mat3::from_axis_angle(n, -self.rate * r.dot(n)) * r
    }
}

impl Deform for Twist {
    /// 20 M evaluations a second: about 50 ns.
    fn eval_cost(&self) -> u64 {
        24
    }

    fn forward(&self, p: Vec3) -> Vec3 {
        let n = self.axis.normalize();
        let r = p - self.origin;
        self.origin + Mat3::from_axis_angle(n, self.rate * r.dot(n)) * r
    }

    fn eval(&self, p: Vec3) -> Evaluation {
        let n = self.axis.normalize();
        let r = p - self.origin;
        let rotation = Mat3::from_axis_angle(n, self.rate * r.dot(n));
        let turned = rotation * r;
        // ∂(R(θ) r)/∂θ = n × R r, and ∇θ = rate · n.
        Evaluation {
            position: self.origin + turned,
            jacobian: rotation + outer(n.cross(turned), n * self.rate),
        }
    }

    fn support(&self) -> Support {
        if self.rate == 0.0 {
            Support::Bounded(crate::bounds::Aabb::empty())
        } else {
            Support::Everywhere
        }
    }
}

impl Validate for Twist {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        path.field("origin").finite_vec(self.origin)?;
        path.field("axis").nonzero_vec(self.axis)?;
        path.field("rate").finite(self.rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deform::testing::{Rng, STEP, TOLERANCE, check_jacobian};
    use crate::deform::{NewtonOptions, invert};

    fn sample() -> Twist {
        Twist {
            id: Default::default(),
            origin: Vec3::new(0.2, -0.1, 0.3),
            axis: Vec3::new(0.3, 1.0, -0.2),
            rate: 1.7,
        }
    }

    #[test]
    fn jacobian_matches_central_differences() {
        let twist = sample();
        let mut rng = Rng::new(1);
        let points: Vec<Vec3> = (0..4000).map(|_| rng.cube(2.0)).collect();
        check_jacobian("twist", &twist, points, STEP, TOLERANCE);
    }

    #[test]
    fn closed_form_inverse_agrees_with_newton_and_round_trips() {
        let twist = sample();
        let mut rng = Rng::new(2);
        for _ in 0..2000 {
            let x = rng.cube(2.0);
            let closed = twist.inverse(x);
            let back = twist.forward(closed);
            assert!((back - x).length() < 2e-5, "D(D⁻¹({x})) = {back}");
            // Start Newton from the deformed point itself, as a tracer without a hull would.
            let newton = invert(&twist, x, x, &NewtonOptions::default()).unwrap();
            assert!(
                (newton.point - closed).length() < 1e-4,
                "Newton {} vs closed form {closed} for {x}",
                newton.point
            );
        }
    }

    #[test]
    fn keeps_volume_and_turns_by_rate_times_height() {
        let twist = Twist {
            id: Default::default(),
            origin: Vec3::ZERO,
            axis: Vec3::Z,
            rate: 0.5,
        };
        let moved = twist.forward(Vec3::new(1.0, 0.0, 2.0));
        // Height 2 at rate 0.5 turns by 1 radian about +z.
        let want = Vec3::new(1.0f32.cos(), 1.0f32.sin(), 2.0);
        assert!((moved - want).length() < 1e-6, "{moved} vs {want}");
        let mut rng = Rng::new(3);
        for _ in 0..100 {
            let det = twist.eval(rng.cube(3.0)).det();
            assert!((det - 1.0).abs() < 1e-5, "det J = {det}");
        }
    }

    #[test]
    fn validation_names_the_zero_axis() {
        let twist = Twist {
            axis: Vec3::ZERO,
            ..sample()
        };
        let error = twist
            .validate(&FieldPath::root().field("deformers").index(0))
            .unwrap_err();
        assert_eq!(error.path, "deformers[0].axis");
        let twist = Twist {
            rate: f32::NAN,
            ..sample()
        };
        assert_eq!(twist.validate(&FieldPath::root()).unwrap_err().path, "rate");
    }
}
