//! Deformers: forward maps from undeformed to deformed space with exact Jacobians.
//!
//! A [`Deformer`] is authored scene data, one plain struct per kind. Every kind, the runtime
//! [`SkinDeformer`] and the composed [`DeformerStack`] implement [`Deform`]: the forward map
//! `x̂ ↦ x`, its analytic Jacobian, the region where it moves space ([`Support`]) and a damped
//! Newton inverse ([`invert`]). The formulas are written out in `docs/deformers.md`.

mod bend;
mod ffd;
mod kelvinlet;
mod newton;
mod skin;
mod stack;
mod twist;
mod weights;

#[cfg(test)]
mod testing;

pub use bend::Bend;
pub use ffd::Ffd;
pub use kelvinlet::{DEFAULT_DECAY_TOLERANCE, Falloff, Kelvinlet, KelvinletBrush, Normalization};
pub use newton::{Inverse, InvertError, NewtonOptions, invert};
pub use skin::{Joint, MAX_JOINTS, MIN_BONE_LENGTH, Pose, Skin, SkinDeformer, SkinError, SkinMode};
pub use stack::{DeformerStack, SharedWeights, StackError};
pub use twist::Twist;
pub use weights::{GridWeights, GridWeightsError, JointWeight, MAX_NODE_INFLUENCES, WeightField};

use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

use crate::bounds::Aabb;
use crate::id::{DeformerId, JointId};
use crate::validate::{FieldPath, Validate, ValidationError};

/// One deformation as the scene file holds it: a closed set of kinds with plain-data parameters,
/// so the same numbers drive the CPU evaluator and the GPU kernels.
///
/// A list of them composes in order: `deformers[0]` acts first on the undeformed point. Skins need a
/// weight field at run time, so evaluate a list through [`DeformerStack`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Deformer {
    /// Barr's twist about an axis.
    Twist(Twist),
    /// Barr's bend of a spine into a circular arc.
    Bend(Bend),
    /// A regularized Kelvinlet brush (grab, twist, scale or pinch).
    Kelvinlet(Kelvinlet),
    /// A cubic free-form deformation lattice.
    Ffd(Ffd),
    /// Linear blend or dual-quaternion skinning over a skeleton.
    Skin(Skin),
}

impl Deformer {
    /// This deformer's identity.
    pub fn id(&self) -> DeformerId {
        match self {
            Self::Twist(d) => d.id,
            Self::Bend(d) => d.id,
            Self::Kelvinlet(d) => d.id,
            Self::Ffd(d) => d.id,
            Self::Skin(d) => d.id,
        }
    }

    /// This deformer with a fresh identity, and fresh ones for a skin's joints: a duplicate
    /// that a selection or undo step can tell apart from the original.
    pub fn with_fresh_ids(mut self) -> Self {
        let id = match &mut self {
            Self::Twist(d) => &mut d.id,
            Self::Bend(d) => &mut d.id,
            Self::Kelvinlet(d) => &mut d.id,
            Self::Ffd(d) => &mut d.id,
            Self::Skin(d) => {
                for joint in &mut d.joints {
                    joint.id = JointId::fresh();
                }
                &mut d.id
            }
        };
        *id = DeformerId::fresh();
        self
    }
}

impl Validate for Deformer {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        match self {
            Self::Twist(d) => d.validate(path),
            Self::Bend(d) => d.validate(path),
            Self::Kelvinlet(d) => d.validate(path),
            Self::Ffd(d) => d.validate(path),
            Self::Skin(d) => d.validate(path),
        }
    }
}

/// The forward map and its Jacobian at one undeformed point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// The deformed point `x = D(x̂)`.
    pub position: Vec3,
    /// The Jacobian `J_D(x̂) = ∂x/∂x̂` (column `k` is the derivative along undeformed axis `k`).
    pub jacobian: Mat3,
}

impl Evaluation {
    /// The identity map evaluated at `p`.
    pub fn identity(p: Vec3) -> Self {
        Self {
            position: p,
            jacobian: Mat3::IDENTITY,
        }
    }

    /// `det J`: the local volume ratio, deformed over undeformed.
    pub fn det(&self) -> f32 {
        jacobian_det(&self.jacobian)
    }

    /// Whether the map folds space over itself here (`det J ≤ 0` or not a number).
    pub fn is_fold_over(&self) -> bool {
        is_fold_over(&self.jacobian)
    }
}

/// `det J`, the local volume ratio of a Jacobian.
pub fn jacobian_det(jacobian: &Mat3) -> f32 {
    jacobian.determinant()
}

/// Whether a Jacobian folds space over itself: `det J ≤ 0`, or a determinant that is not a number.
///
/// The tracer cannot follow a ray through such a point, since `J⁻¹` flips or does not exist.
pub fn is_fold_over(jacobian: &Mat3) -> bool {
    let det = jacobian_det(jacobian);
    det.is_nan() || det <= 0.0
}

/// Where a deformation moves space.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Support {
    /// Outside `bounds` (in undeformed space) the map is exactly the identity.
    Bounded(Aabb),
    /// Outside `bounds` the map moves no point by more than `tolerance` (scene units), but it never
    /// becomes exactly the identity (Kelvinlets decay as a power of distance).
    Decaying {
        /// Region outside which the displacement is below `tolerance`.
        bounds: Aabb,
        /// Largest displacement outside `bounds`.
        tolerance: f32,
    },
    /// The map moves points arbitrarily far from any region (Barr's twist and bend, skins).
    Everywhere,
}

impl Support {
    /// The region outside which the map is (within the tolerance) the identity.
    pub fn bounds(&self) -> Aabb {
        match self {
            Self::Bounded(b) | Self::Decaying { bounds: b, .. } => *b,
            Self::Everywhere => Aabb::everything(),
        }
    }

    /// The largest displacement outside [`Support::bounds`] (0 for an exact bound).
    pub fn tolerance(&self) -> f32 {
        match self {
            Self::Bounded(_) => 0.0,
            Self::Decaying { tolerance, .. } => *tolerance,
            Self::Everywhere => f32::INFINITY,
        }
    }

    /// The support of two maps applied one after the other.
    ///
    /// Outside both regions the first map leaves a point within its tolerance, and the second does
    /// the same, so the tolerances add. (For decaying maps this is exact only for points whose first
    /// displacement does not carry them into the second region; the bounds are grown by the first
    /// tolerance to cover that.)
    pub fn then(self, next: Support) -> Support {
        match (self, next) {
            (Self::Everywhere, _) | (_, Self::Everywhere) => Self::Everywhere,
            (Self::Bounded(a), Self::Bounded(b)) => Self::Bounded(a.union(&b)),
            (a, b) => {
                let tolerance = a.tolerance() + b.tolerance();
                let bounds = a.bounds().union(&b.bounds().expand(a.tolerance()));
                Self::Decaying { bounds, tolerance }
            }
        }
    }
}

/// A deformation map `D: x̂ ↦ x` from undeformed to deformed space, with its analytic Jacobian.
pub trait Deform {
    /// The deformed point `D(x̂)`.
    fn forward(&self, p: Vec3) -> Vec3 {
        self.eval(p).position
    }

    /// `D(x̂)` and `J_D(x̂)` together (cheaper than asking for each).
    fn eval(&self, p: Vec3) -> Evaluation;

    /// The Jacobian `J_D(x̂)`.
    fn jacobian(&self, p: Vec3) -> Mat3 {
        self.eval(p).jacobian
    }

    /// Where the map moves space.
    fn support(&self) -> Support;

    /// Solves `D(x̂) = x` by damped Newton from `guess`, with [`NewtonOptions::default`].
    fn invert(&self, x: Vec3, guess: Vec3) -> Result<Inverse, InvertError> {
        invert(self, x, guess, &NewtonOptions::default())
    }

    /// Which of this map's layers folds space at `p`, where `det J_D(p) ≤ 0`: the index of the
    /// first layer whose own Jacobian has `det ≤ 0` (or not a number) at the point it receives,
    /// else the one with the smallest determinant (the product can round to ≤ 0 while no factor
    /// does). A single map is its own only layer, 0. Costs one evaluation of each layer.
    fn fold_layer(&self, _p: Vec3) -> usize {
        0
    }

    /// Cost of one [`Deform::eval`] in the units of [`crate::hull::point_cost`] (one
    /// interpreter instruction at one point, about 2.1 ns): what the tracers charge to a render's
    /// work budget ([`crate::trace::control::RenderControl`]) for each evaluation. The kinds'
    /// figures come from the `deformers` benchmark (`docs/deformers.md`); a map that does not
    /// say is charged as a bend, the dearest of the closed-form maps.
    fn eval_cost(&self) -> u64 {
        32
    }
}

/// `a bᵀ`, the outer product of two vectors.
pub(crate) fn outer(a: Vec3, b: Vec3) -> Mat3 {
    Mat3::from_cols(a * b.x, a * b.y, a * b.z)
}
