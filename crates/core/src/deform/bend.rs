//! Barr's bend of a spine into a circular arc, with its closed-form inverse (a ground-truth
//! deformation).

use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

use super::{Deform, Evaluation, Support};
use crate::id::{DeformerId, partial_eq_ignoring_id};
use crate::validate::{FieldPath, Validate, ValidationError};

/// Barr's (1984) bend: the spine (the line through `origin` along `axis`) curls towards `towards`
/// into a circle of radius `1 / rate`, over the stretch `range` of the spine; beyond the range the
/// shape continues rigidly along the arc's end tangents.
///
/// In the local frame `y` along the spine, `z` towards the bend and `x = y × z`, with
/// `ŷ = clamp(y, range)`, `θ = rate · ŷ`, `C = cos θ`, `S = sin θ`:
/// `Y = −S z + S / rate + C (y − ŷ)`, `Z = C z + (1 − C) / rate + S (y − ŷ)`, `X = x`.
/// `det J = 1 − rate · z` inside the range, so space folds over beyond the bend's centre of
/// curvature (`rate · z ≥ 1`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Bend {
    /// Which deformer this is (runtime only: never saved, ignored by equality).
    #[serde(skip)]
    pub id: DeformerId,
    /// The point of the spine where the bend angle is zero.
    pub origin: Vec3,
    /// Direction of the spine; any nonzero length.
    pub axis: Vec3,
    /// Direction the spine curls towards; only its part perpendicular to `axis` counts.
    pub towards: Vec3,
    /// Curvature: radians of bend per unit length of spine (1 / radius of the arc).
    pub rate: f32,
    /// Stretch of the spine that bends, as distances from `origin` along `axis` (`[start, end]`).
    pub range: [f32; 2],
}

partial_eq_ignoring_id!(Bend {
    origin,
    axis,
    towards,
    rate,
    range
});

impl Default for Bend {
    fn default() -> Self {
        Self {
            id: DeformerId::fresh(),
            origin: Vec3::ZERO,
            axis: Vec3::Y,
            towards: Vec3::Z,
            rate: 0.0,
            range: [-1.0, 1.0],
        }
    }
}

/// `(sin θ, cos θ, sin θ / k, (1 − cos θ) / k)` for `θ = k y`, stable as `k → 0`.
fn arc(k: f32, y: f32) -> (f32, f32, f32, f32) {
    if k == 0.0 {
        return (0.0, 1.0, y, 0.0);
    }
    let theta = k * y;
    let (s, c) = theta.sin_cos();
    let half = (0.5 * theta).sin();
    (s, c, s / k, 2.0 * half * half / k)
}

impl Bend {
    /// Columns: `x = y × z`, `y` along the spine, `z` towards the bend.
    fn frame(&self) -> Mat3 {
        let y = self.axis.normalize();
        let z = (self.towards - y * self.towards.dot(y)).normalize();
        Mat3::from_cols(y.cross(z), y, z)
    }

    /// The map and its Jacobian in the local frame.
    fn local(&self, l: Vec3) -> (Vec3, Mat3) {
        let k = self.rate;
        let y_hat = l.y.clamp(self.range[0], self.range[1]);
        let (s, c, s_k, c_k) = arc(k, y_hat);
        let beyond = l.y - y_hat;
        let position = Vec3::new(l.x, -s * l.z + s_k + c * beyond, c * l.z + c_k + s * beyond);
        // Inside the range θ varies with y (dθ/dy = k); outside the map is rigid.
        let inside = l.y >= self.range[0] && l.y <= self.range[1];
        let stretch = if inside { 1.0 - k * l.z } else { 1.0 };
        let jacobian = Mat3::from_cols(
            Vec3::X,
            Vec3::new(0.0, c * stretch, s * stretch),
            Vec3::new(0.0, -s, c),
        );
        (position, jacobian)
    }

    /// The closed-form inverse, or `None` where no undeformed point maps to `x`.
    ///
    /// Inside the range the deformed point's angle about the centre of curvature gives `θ`; its
    /// distance from it gives `z`. Where several points map to `x` (a bend of more than half a
    /// turn), this returns the one whose bend angle lies in `(−π, π]`, preferring the arc over the
    /// rigid ends.
    pub fn inverse(&self, x: Vec3) -> Option<Vec3> {
        let frame = self.frame();
        let l = frame.transpose() * (x - self.origin);
        let k = self.rate;
        let [lo, hi] = self.range;
        if k == 0.0 {
            return Some(x);
        }
        let local = |p: Vec3| Some(self.origin + frame * p);
        // On the arc: (−k Y, 1 − k Z) = (1 − k z) (−S, C) with 1 − k z > 0.
        let theta = (k * l.y).atan2(1.0 - k * l.z);
        let y = theta / k;
        if (lo..=hi).contains(&y) {
            let h = (k * l.y).hypot(1.0 - k * l.z);
            // z = (1 − h) / k, rewritten without cancellation for small k.
            let z = (2.0 * l.z - k * (l.y * l.y + l.z * l.z)) / (1.0 + h);
            return local(Vec3::new(l.x, y, z));
        }
        // On a rigid end: undo the rotation by the end's angle and the arc's offset.
        for (end, before) in [(lo, true), (hi, false)] {
            let (s, c, s_k, c_k) = arc(k, end);
            let (dy, dz) = (l.y - s_k, l.z - c_k);
            let y = end + c * dy + s * dz;
            let z = -s * dy + c * dz;
            if (before && y <= end) || (!before && y >= end) {
                return local(Vec3::new(l.x, y, z));
            }
        }
        None
    }
}

impl Deform for Bend {
    fn eval(&self, p: Vec3) -> Evaluation {
        let frame = self.frame();
        let (position, jacobian) = self.local(frame.transpose() * (p - self.origin));
        Evaluation {
            position: self.origin + frame * position,
            jacobian: frame * jacobian * frame.transpose(),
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

impl Validate for Bend {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        path.field("origin").finite_vec(self.origin)?;
        path.field("axis").nonzero_vec(self.axis)?;
        path.field("towards").nonzero_vec(self.towards)?;
        let axis = self.axis.normalize();
        let across = self.towards - axis * self.towards.dot(axis);
        if across.length() <= 1e-4 * self.towards.length() {
            return Err(path.field("towards").error(format!(
                "must not be parallel to the axis {}, found {}",
                self.axis, self.towards
            )));
        }
        path.field("rate").finite(self.rate)?;
        let range = path.field("range");
        range.index(0).finite(self.range[0])?;
        range.index(1).finite(self.range[1])?;
        if self.range[0] > self.range[1] {
            return Err(range.error(format!(
                "start must not exceed end, found [{}, {}]",
                self.range[0], self.range[1]
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deform::testing::{Rng, STEP, TOLERANCE, check_jacobian};
    use crate::deform::{NewtonOptions, invert};

    fn sample() -> Bend {
        Bend {
            id: Default::default(),
            origin: Vec3::new(0.1, -0.2, 0.0),
            axis: Vec3::new(0.2, 1.0, 0.1),
            towards: Vec3::new(0.0, 0.3, 1.0),
            rate: 0.8,
            range: [-0.9, 1.2],
        }
    }

    /// Local coordinates of `p` in the bend's frame.
    fn local(bend: &Bend, p: Vec3) -> Vec3 {
        bend.frame().transpose() * (p - bend.origin)
    }

    /// Points away from the range ends, where the bend is only C¹ and the stencil would straddle
    /// a jump in curvature, and short of the fold at `rate · z = 1`.
    fn smooth_points(bend: &Bend, seed: u64, count: usize) -> Vec<Vec3> {
        let mut rng = Rng::new(seed);
        let mut points = Vec::with_capacity(count);
        while points.len() < count {
            let p = rng.cube(2.0);
            let l = local(bend, p);
            let near_end = bend.range.iter().any(|end| (l.y - end).abs() < 3.0 * STEP);
            if !near_end && bend.rate * l.z < 0.8 {
                points.push(p);
            }
        }
        points
    }

    #[test]
    fn jacobian_matches_central_differences() {
        let bend = sample();
        check_jacobian(
            "bend",
            &bend,
            smooth_points(&bend, 4, 4000),
            STEP,
            TOLERANCE,
        );
        let negative = Bend {
            rate: -1.3,
            ..sample()
        };
        check_jacobian(
            "bend (negative rate)",
            &negative,
            smooth_points(&negative, 5, 2000),
            STEP,
            TOLERANCE,
        );
    }

    #[test]
    fn closed_form_inverse_agrees_with_newton_and_round_trips() {
        let bend = sample();
        for undeformed in smooth_points(&bend, 6, 2000) {
            let x = bend.forward(undeformed);
            let closed = bend
                .inverse(x)
                .expect("a bend of under half a turn is one-to-one");
            assert!(
                (closed - undeformed).length() < 1e-4,
                "D⁻¹(D({undeformed})) = {closed}"
            );
            let back = bend.forward(closed);
            assert!((back - x).length() < 2e-5, "D(D⁻¹({x})) = {back}");
            let newton = invert(
                &bend,
                x,
                undeformed + Vec3::splat(0.05),
                &NewtonOptions::default(),
            )
            .unwrap();
            assert!(
                (newton.point - closed).length() < 1e-4,
                "Newton {} vs closed form {closed}",
                newton.point
            );
        }
    }

    #[test]
    fn spine_follows_the_arc_and_folds_beyond_its_centre() {
        let bend = Bend {
            rate: 0.5,
            range: [0.0, 10.0],
            ..Bend::default()
        };
        // A quarter turn of spine (length π / (2 · 0.5) = π) ends at (y, z) = (2, 2).
        let end = bend.forward(Vec3::new(0.0, std::f32::consts::PI, 0.0));
        assert!((end - Vec3::new(0.0, 2.0, 2.0)).length() < 1e-5, "{end}");
        let inside = bend.eval(Vec3::new(0.0, 1.0, 1.0));
        assert!(
            (inside.det() - 0.5).abs() < 1e-5,
            "det J = {}",
            inside.det()
        );
        assert!(!inside.is_fold_over());
        assert!(bend.eval(Vec3::new(0.0, 1.0, 2.5)).is_fold_over());
        // Below the range the bend leaves space alone.
        let below = Vec3::new(0.3, -1.0, 0.2);
        assert_eq!(bend.forward(below), below);
    }

    #[test]
    fn validation_names_the_bad_field() {
        let parallel = Bend {
            towards: Vec3::new(0.4, 2.0, 0.2),
            ..sample()
        };
        assert_eq!(
            parallel.validate(&FieldPath::root()).unwrap_err().path,
            "towards"
        );
        let reversed = Bend {
            range: [1.0, -1.0],
            ..sample()
        };
        assert_eq!(
            reversed.validate(&FieldPath::root()).unwrap_err().path,
            "range"
        );
        let zero = Bend {
            axis: Vec3::ZERO,
            ..sample()
        };
        assert_eq!(zero.validate(&FieldPath::root()).unwrap_err().path, "axis");
    }
}
