//! Regularized Kelvinlet brushes (de Goes and James 2017): grab, twist, scale and pinch, with
//! single-, bi- and tri-scale falloff.
//!
//! Grab, scale and pinch are applied as one evaluation of the displacement field,
//! `D(x̂) = x̂ + u(x̂)`. The twist brush's field turns every sphere about the centre rigidly, so its
//! time-one flow is known in closed form and used instead: each point turns about the twist axis by
//! an angle that depends only on its distance from the centre, which keeps volume exactly
//! (`det J = 1`) at any angle and has a closed-form inverse.

use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

use super::{Deform, Evaluation, Support, outer};
use crate::bounds::Aabb;
use crate::id::{DeformerId, partial_eq_ignoring_id};
use crate::validate::{FieldPath, Validate, ValidationError};

/// Displacement (scene units) below which a Kelvinlet's far field counts as the identity when
/// [`Deform::support`] reports its region.
pub const DEFAULT_DECAY_TOLERANCE: f32 = 1e-4;

/// What a Kelvinlet brush does at its centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum KelvinletBrush {
    /// Drags space: the centre moves by `displacement` (with [`Normalization::Centre`]).
    Grab {
        /// Displacement of the brush centre (or the force, with [`Normalization::Physical`]).
        displacement: Vec3,
    },
    /// Turns space about the centre: `rotation` is an axis times an angle in radians, the turn at
    /// the centre (or the torque, with [`Normalization::Physical`]).
    Twist {
        /// Axis-angle vector of the turn at the centre.
        rotation: Vec3,
    },
    /// Grows (positive) or shrinks (negative) space about the centre: the Jacobian at the centre is
    /// `(1 + rate) I`.
    Scale {
        /// Relative growth at the centre.
        rate: f32,
    },
    /// Stretches space along some axes and squeezes it along others: the Jacobian at the centre is
    /// `I + matrix`. The matrix must be symmetric and traceless.
    Pinch {
        /// Symmetric traceless matrix of the stretch at the centre.
        matrix: Mat3,
    },
}

impl Default for KelvinletBrush {
    fn default() -> Self {
        Self::Grab {
            displacement: Vec3::ZERO,
        }
    }
}

/// How fast a brush's effect dies away with distance from its centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub enum Falloff {
    /// One radius: grab decays as `1/r`, the others as `1/r²`.
    #[default]
    Single,
    /// The difference of two radii, `u_ε − u_outer`: one power of `r²` faster.
    BiScale {
        /// The second, larger radius.
        outer_radius: f32,
    },
    /// Three radii weighted to cancel two powers of `r²`.
    TriScale {
        /// The second radius, between `radius` and `outer_radius`.
        middle_radius: f32,
        /// The third, largest radius.
        outer_radius: f32,
    },
}

/// What the brush amount (displacement, rotation, rate or matrix) means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub enum Normalization {
    /// The amount is what happens at the brush centre (displacement of the centre, or the
    /// Jacobian there); the shear modulus then cancels out.
    #[default]
    Centre,
    /// The amount is the paper's force, torque or force matrix, applied to a material of the
    /// given shear modulus: the stiffer the material, the smaller the effect.
    Physical,
}

/// A regularized Kelvinlet brush: the elastic response of an infinite material to a force
/// spread over a ball of radius `radius` about `centre`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Kelvinlet {
    /// Which deformer this is (runtime only: never saved, ignored by equality).
    #[serde(skip)]
    pub id: DeformerId,
    /// Centre of the brush.
    pub centre: Vec3,
    /// What the brush does and how much.
    pub brush: KelvinletBrush,
    /// Regularization radius `ε`: the size of the brush tip.
    pub radius: f32,
    /// How the effect dies away with distance.
    pub falloff: Falloff,
    /// Shear modulus `μ` of the material (only matters with [`Normalization::Physical`]).
    pub shear_modulus: f32,
    /// Poisson ratio `ν` in `(−1, 0.5]`: 0.5 is incompressible; lower values let space compress.
    pub poisson_ratio: f32,
    /// What the brush amount means.
    pub normalization: Normalization,
}

partial_eq_ignoring_id!(Kelvinlet {
    centre,
    brush,
    radius,
    falloff,
    shear_modulus,
    poisson_ratio,
    normalization
});

impl Default for Kelvinlet {
    fn default() -> Self {
        Self {
            id: DeformerId::fresh(),
            centre: Vec3::ZERO,
            brush: KelvinletBrush::default(),
            radius: 1.0,
            falloff: Falloff::Single,
            shear_modulus: 1.0,
            poisson_ratio: 0.5,
            normalization: Normalization::Centre,
        }
    }
}

/// The radii and weights of the falloff, `count` of them used.
struct Scales {
    radius: [f32; 3],
    weight: [f32; 3],
    count: usize,
}

impl Scales {
    fn iter(&self) -> impl Iterator<Item = (f32, f32)> + '_ {
        (0..self.count).map(|i| (self.radius[i], self.weight[i]))
    }

    /// `Σ wᵢ f(εᵢ)`.
    fn sum(&self, f: impl Fn(f32) -> f32) -> f32 {
        self.iter().map(|(e, w)| w * f(e)).sum()
    }
}

/// Radial profiles of the brush at one point: each value and `(d/dρ value) / ρ`-style gradient
/// factor, so that `∇value = factor · r`.
#[derive(Clone, Copy, Default)]
struct Profile {
    a: f32,
    a_r: f32,
    b: f32,
    b_r: f32,
}

impl Kelvinlet {
    /// `β = b / a = 1 / (4 (1 − ν))`.
    fn beta(&self) -> f32 {
        0.25 / (1.0 - self.poisson_ratio)
    }

    fn scales(&self) -> Scales {
        let e1 = self.radius;
        match self.falloff {
            Falloff::Single => Scales {
                radius: [e1, 0.0, 0.0],
                weight: [1.0, 0.0, 0.0],
                count: 1,
            },
            Falloff::BiScale { outer_radius } => Scales {
                radius: [e1, outer_radius, 0.0],
                weight: [1.0, -1.0, 0.0],
                count: 2,
            },
            Falloff::TriScale {
                middle_radius: e2,
                outer_radius: e3,
            } => {
                let (s1, s2, s3) = (e1 * e1, e2 * e2, e3 * e3);
                Scales {
                    radius: [e1, e2, e3],
                    weight: [1.0, -(s3 - s1) / (s3 - s2), (s2 - s1) / (s3 - s2)],
                    count: 3,
                }
            }
        }
    }

    /// The radial profiles at squared distance `r2`, divided by their value at the centre so the
    /// brush amount is what happens there.
    fn profile(&self, r2: f32) -> Profile {
        let scales = self.scales();
        let beta = self.beta();
        let mut p = Profile::default();
        match self.brush {
            KelvinletBrush::Grab { .. } => {
                // A = (1 − β)/ρ + ε²/(2ρ³), B = β/ρ³; A(0) = (3/2 − β)/ε.
                for (e, w) in scales.iter() {
                    let e2 = e * e;
                    let rho2 = r2 + e2;
                    let inv = 1.0 / rho2.sqrt();
                    let inv2 = inv * inv;
                    let inv3 = inv2 * inv;
                    p.a += w * ((1.0 - beta) * inv + 0.5 * e2 * inv3);
                    p.a_r += w * (-(1.0 - beta) * inv3 - 1.5 * e2 * inv3 * inv2);
                    p.b += w * beta * inv3;
                    p.b_r += w * (-3.0 * beta * inv3 * inv2);
                }
                let norm = scales.sum(|e| (1.5 - beta) / e);
                p.scaled(1.0 / norm)
            }
            KelvinletBrush::Twist { .. } | KelvinletBrush::Scale { .. } => {
                // T = 1/ρ³ + 3ε²/(2ρ⁵); T(0) = 5/(2ε³).
                for (e, w) in scales.iter() {
                    let e2 = e * e;
                    let inv = 1.0 / (r2 + e2).sqrt();
                    let inv2 = inv * inv;
                    let inv3 = inv2 * inv;
                    let inv5 = inv3 * inv2;
                    p.a += w * (inv3 + 1.5 * e2 * inv5);
                    p.a_r += w * (-3.0 * inv5 - 7.5 * e2 * inv5 * inv2);
                }
                let norm = scales.sum(|e| 2.5 / (e * e * e));
                p.scaled(1.0 / norm)
            }
            KelvinletBrush::Pinch { .. } => {
                // P = (2β − 1)/ρ³ − 3ε²/(2ρ⁵), Q = −3β/ρ⁵; P(0) = (2β − 5/2)/ε³.
                for (e, w) in scales.iter() {
                    let e2 = e * e;
                    let inv = 1.0 / (r2 + e2).sqrt();
                    let inv2 = inv * inv;
                    let inv3 = inv2 * inv;
                    let inv5 = inv3 * inv2;
                    let inv7 = inv5 * inv2;
                    p.a += w * ((2.0 * beta - 1.0) * inv3 - 1.5 * e2 * inv5);
                    p.a_r += w * (-3.0 * (2.0 * beta - 1.0) * inv5 + 7.5 * e2 * inv7);
                    p.b += w * (-3.0 * beta * inv5);
                    p.b_r += w * (15.0 * beta * inv7);
                }
                let norm = scales.sum(|e| (2.0 * beta - 2.5) / (e * e * e));
                p.scaled(1.0 / norm)
            }
        }
    }

    /// Factor that turns the authored amount into the centre amount: 1 for
    /// [`Normalization::Centre`], the material's compliance at the centre for
    /// [`Normalization::Physical`].
    fn gain(&self) -> f32 {
        if self.normalization == Normalization::Centre {
            return 1.0;
        }
        let a = 1.0 / (4.0 * std::f32::consts::PI * self.shear_modulus);
        let beta = self.beta();
        let scales = self.scales();
        let twist = scales.sum(|e| 2.5 / (e * e * e));
        match self.brush {
            KelvinletBrush::Grab { .. } => a * scales.sum(|e| (1.5 - beta) / e),
            KelvinletBrush::Twist { .. } => -a * twist,
            KelvinletBrush::Scale { .. } => a * (2.0 * beta - 1.0) * twist,
            KelvinletBrush::Pinch { .. } => a * scales.sum(|e| (2.0 * beta - 2.5) / (e * e * e)),
        }
    }

    /// An upper bound of `|u|` over the sphere of radius `s` about the centre.
    fn envelope(&self, s: f32) -> f32 {
        let p = self.profile(s * s);
        let gain = self.gain().abs();
        match self.brush {
            KelvinletBrush::Grab { displacement } => {
                gain * displacement.length() * (p.a.abs() + p.b.abs() * s * s)
            }
            KelvinletBrush::Twist { rotation } => {
                (gain * rotation.length() * p.a.abs()).min(2.0) * s
            }
            KelvinletBrush::Scale { rate } => gain * rate.abs() * p.a.abs() * s,
            KelvinletBrush::Pinch { matrix } => {
                // The Frobenius norm bounds the spectral norm.
                let f = matrix
                    .to_cols_array()
                    .iter()
                    .map(|v| v * v)
                    .sum::<f32>()
                    .sqrt();
                gain * f * (p.a.abs() * s + p.b.abs() * s * s * s)
            }
        }
    }

    /// A radius about the centre beyond which the brush moves no point by more than `tolerance`,
    /// or infinity if that lies beyond `10⁷ ε`.
    ///
    /// Found by scanning the envelope of `|u|` over spheres whose radii grow by 2 % a step and
    /// requiring `envelope < tolerance / 1.2` beyond the radius returned: between two steps the
    /// profiles (powers up to `1/r⁷`) change by less than that 20 % margin.
    pub fn support_radius(&self, tolerance: f32) -> f32 {
        let smallest = self.radius * 1e-2;
        let largest = self.scales().radius.iter().fold(0.0f32, |m, &e| m.max(e)) * 1e7;
        let mut s = smallest;
        let mut last_above = 0.0;
        while s < largest {
            if self.envelope(s).is_nan() || self.envelope(s) >= tolerance / 1.2 {
                last_above = s;
            }
            s *= 1.02;
        }
        let far = self.envelope(largest);
        if far.is_nan() || far >= tolerance / 1.2 || last_above * 1.02 >= largest {
            f32::INFINITY
        } else if last_above == 0.0 {
            0.0
        } else {
            last_above * 1.02
        }
    }

    /// The closed-form inverse of the twist brush (it keeps distances from the centre, so the
    /// turn angle is known from the deformed point); `None` for the other brushes.
    pub fn inverse(&self, x: Vec3) -> Option<Vec3> {
        let KelvinletBrush::Twist { rotation } = self.brush else {
            return None;
        };
        let omega = rotation * self.gain();
        let angle = omega.length();
        if angle == 0.0 {
            return Some(x);
        }
        let r = x - self.centre;
        let theta = angle * self.profile(r.length_squared()).a;
        Some(self.centre + Mat3::from_axis_angle(omega / angle, -theta) * r)
    }
}

impl Profile {
    fn scaled(self, k: f32) -> Self {
        Self {
            a: self.a * k,
            a_r: self.a_r * k,
            b: self.b * k,
            b_r: self.b_r * k,
        }
    }
}

impl Deform for Kelvinlet {
    /// 17 to 24 M evaluations a second by kind: at most about 60 ns.
    fn eval_cost(&self) -> u64 {
        28
    }

    fn eval(&self, p: Vec3) -> Evaluation {
        let r = p - self.centre;
        let prof = self.profile(r.length_squared());
        let gain = self.gain();
        match self.brush {
            KelvinletBrush::Grab { displacement } => {
                // u = A Δ + B (r·Δ) r.
                let d = displacement * gain;
                let rd = r.dot(d);
                let u = d * prof.a + r * (prof.b * rd);
                let du = outer(d, r * prof.a_r)
                    + (outer(r, d) + Mat3::from_diagonal(Vec3::splat(rd))) * prof.b
                    + outer(r, r * (prof.b_r * rd));
                Evaluation {
                    position: p + u,
                    jacobian: Mat3::IDENTITY + du,
                }
            }
            KelvinletBrush::Twist { rotation } => {
                // Turn by θ(ρ) = |ω| T(ρ) about ω̂; J = R + (n × R r) ∇θᵀ.
                let omega = rotation * gain;
                let angle = omega.length();
                if angle == 0.0 {
                    return Evaluation::identity(p);
                }
                let n = omega / angle;
                let rotation = Mat3::from_axis_angle(n, angle * prof.a);
                let turned = rotation * r;
                Evaluation {
                    position: self.centre + turned,
                    jacobian: rotation + outer(n.cross(turned), r * (angle * prof.a_r)),
                }
            }
            KelvinletBrush::Scale { rate } => {
                // u = σ T r.
                let sigma = rate * gain;
                Evaluation {
                    position: p + r * (sigma * prof.a),
                    jacobian: Mat3::from_diagonal(Vec3::splat(1.0 + sigma * prof.a))
                        + outer(r, r * (sigma * prof.a_r)),
                }
            }
            KelvinletBrush::Pinch { matrix } => {
                // u = P F r + Q (rᵀ F r) r.
                let f = matrix * gain;
                let fr = f * r;
                let rfr = r.dot(fr);
                let u = fr * prof.a + r * (prof.b * rfr);
                let du = f * prof.a
                    + outer(fr, r * prof.a_r)
                    + (Mat3::from_diagonal(Vec3::splat(rfr)) + outer(r, fr * 2.0)) * prof.b
                    + outer(r, r * (prof.b_r * rfr));
                Evaluation {
                    position: p + u,
                    jacobian: Mat3::IDENTITY + du,
                }
            }
        }
    }

    fn support(&self) -> Support {
        let radius = self.support_radius(DEFAULT_DECAY_TOLERANCE);
        if radius.is_finite() {
            Support::Decaying {
                bounds: Aabb::around(self.centre, Vec3::splat(radius)),
                tolerance: DEFAULT_DECAY_TOLERANCE,
            }
        } else {
            Support::Everywhere
        }
    }
}

impl Validate for Kelvinlet {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        path.field("centre").finite_vec(self.centre)?;
        let brush = path.field("brush");
        match self.brush {
            KelvinletBrush::Grab { displacement } => {
                brush.field("displacement").finite_vec(displacement)?
            }
            KelvinletBrush::Twist { rotation } => brush.field("rotation").finite_vec(rotation)?,
            KelvinletBrush::Scale { rate } => brush.field("rate").finite(rate)?,
            KelvinletBrush::Pinch { matrix } => {
                let field = brush.field("matrix");
                if !matrix.is_finite() {
                    return Err(field.error(format!("must have finite entries, found {matrix}")));
                }
                let size = matrix
                    .to_cols_array()
                    .iter()
                    .fold(0.0f32, |m, v| m.max(v.abs()));
                let asymmetry = (matrix - matrix.transpose())
                    .to_cols_array()
                    .iter()
                    .fold(0.0f32, |m, v| m.max(v.abs()));
                let trace = matrix.x_axis.x + matrix.y_axis.y + matrix.z_axis.z;
                if asymmetry > 1e-5 * size.max(1.0) {
                    return Err(field.error(format!("must be symmetric, found {matrix}")));
                }
                if trace.abs() > 1e-5 * size.max(1.0) {
                    return Err(field.error(format!(
                        "must be traceless (a pinch keeps volume at its centre), found trace {trace}"
                    )));
                }
            }
        }
        path.field("radius").positive(self.radius)?;
        match self.falloff {
            Falloff::Single => {}
            Falloff::BiScale { outer_radius } => {
                let field = path.field("falloff").field("outer_radius");
                field.finite(outer_radius)?;
                if outer_radius <= self.radius {
                    return Err(field.error(format!(
                        "must be greater than radius {}, found {outer_radius}",
                        self.radius
                    )));
                }
            }
            Falloff::TriScale {
                middle_radius,
                outer_radius,
            } => {
                let middle = path.field("falloff").field("middle_radius");
                middle.finite(middle_radius)?;
                if middle_radius <= self.radius {
                    return Err(middle.error(format!(
                        "must be greater than radius {}, found {middle_radius}",
                        self.radius
                    )));
                }
                let outer = path.field("falloff").field("outer_radius");
                outer.finite(outer_radius)?;
                if outer_radius <= middle_radius {
                    return Err(outer.error(format!(
                        "must be greater than middle_radius {middle_radius}, found {outer_radius}"
                    )));
                }
            }
        }
        path.field("shear_modulus").positive(self.shear_modulus)?;
        let nu = path.field("poisson_ratio");
        nu.finite(self.poisson_ratio)?;
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio <= 0.5) {
            return Err(nu.error(format!(
                "must be in (-1, 0.5], found {}",
                self.poisson_ratio
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
