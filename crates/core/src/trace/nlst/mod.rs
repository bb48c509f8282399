//! Non-linear sphere tracing (Seyb et al. 2019) of a deformed field on the CPU.
//!
//! The straight deformed camera ray `p + t ω` is followed in undeformed space as the curve
//! `dx̂/dt = J_D(x̂)⁻¹ ω`, parameterised by undeformed arc length σ (`dx̂/dσ = v/|v|`,
//! `dt/dσ = 1/|v|`). Each sphere-tracing step evaluates S once and integrates the curve over
//! σ ∈ [0, |S|/L] with an adaptive Bogacki–Shampine 3(2) pair (or one Euler step when the step is
//! short); the sub-steps cost only evaluations of D and J. Rays start where they enter the
//! deformed hull ([`crate::hull`]) and stop where they leave it. See `docs/nlst.md`.

mod curve;
mod pixel;
mod render;

pub(crate) use curve::velocity_det;
pub use curve::{CurveField, CurveRay, naive_trace, nlst_trace};
pub(crate) use pixel::{CurvedRays, PixelScratch, gap_evaluator};
pub(crate) use render::shade_deformed;
pub use render::{CurveMethod, NlstStats, render_curved, render_nlst};

use crate::image::Termination;
use glam::Vec3;

/// Tuning of the curved-ray integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NlstSettings {
    /// Local error allowed per Runge–Kutta sub-step on x̂, as a fraction of the hit distance
    /// (`limits.hit_per_distance · t`, the pixel footprint times the hit threshold).
    pub rk_tolerance: f32,
    /// Sphere-tracing steps whose σ-length (undeformed arc length) is below this fraction of the
    /// scene's bounding diagonal take one Euler step instead of the Runge–Kutta pair.
    pub euler_below: f32,
    /// Most Runge–Kutta sub-steps (accepted or rejected) inside one sphere-tracing step; when they
    /// run out, the rest of the step is taken in one sub-step without error control.
    pub max_substeps: u32,
    /// Refine the hull's interpolated start point with three Newton steps
    /// `x̂ ← x̂ − J⁻¹ (D(x̂) − p₀)` before tracing.
    pub newton_start: bool,
    /// After each sphere-tracing step, project x̂ back so that D(x̂) lies on the straight ray
    /// (one Newton step, kept only when smaller than half the step): removes integration drift.
    pub drift_correction: bool,
}

impl Default for NlstSettings {
    fn default() -> Self {
        Self {
            rk_tolerance: 0.02,
            euler_below: 5e-4,
            max_substeps: 64,
            newton_start: true,
            drift_correction: false,
        }
    }
}

/// The smallest hit threshold (in pixel footprints) the integrator's tolerance follows: below it,
/// [`NlstSettings::rk_tolerance_at`] holds the per-sub-step error at `rk_tolerance` × this many
/// footprints, a few thousandths of a pixel, which no image can show. Without the floor a
/// threshold of 0.005 asks for errors near f32's resolution of x̂ and the sub-steps shrink
/// without end (on lavapipe, skinned scenes then ran out of iterations).
pub const RK_THRESHOLD_FLOOR: f32 = 0.05;

impl NlstSettings {
    /// The Runge–Kutta tolerance as a fraction of the hit distance at `hit_threshold`: the
    /// setting, loosened where the threshold is below [`RK_THRESHOLD_FLOOR`]. The CPU and GPU
    /// tracers both take it from here.
    pub fn rk_tolerance_at(&self, hit_threshold: f32) -> f32 {
        self.rk_tolerance * (RK_THRESHOLD_FLOOR / hit_threshold).max(1.0)
    }

    /// The `nlst-plus` variant: drift correction on as well as the Newton start refinement (which
    /// plain `nlst` uses too, since the evaluation shows it pays).
    pub fn plus() -> Self {
        Self {
            newton_start: true,
            drift_correction: true,
            ..Self::default()
        }
    }
}

/// Where a curved trace stopped and what it cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NlstResult {
    /// Distance along the straight deformed ray where the trace stopped.
    pub t: f32,
    /// The undeformed point reached: the hit point for a hit, the point where `det J ≤ 0` was
    /// met for a fold-over.
    pub x_hat: Vec3,
    /// Why it stopped ([`Termination::FoldOver`] with `fold_over` set at a fold-over).
    pub termination: Termination,
    /// Evaluations of S (one per sphere-tracing step).
    pub sdf_evals: u32,
    /// Evaluations of D and J (Newton start, Runge–Kutta stages, Euler steps).
    pub deformer_evals: u32,
    /// Whether the trace stopped because `det J ≤ 0` or J was not finite at a point of the curve:
    /// `J⁻¹ ω` does not exist there, so the curve cannot be followed.
    pub fold_over: bool,
}

#[cfg(test)]
mod tests;
