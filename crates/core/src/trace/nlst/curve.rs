//! Following one deformed ray as a curve in undeformed space: the hybrid integrator and the naive
//! baseline, over a field that may include deformed-space edits.
//!
//! With edits (brushes in deformed space, [`crate::ir::compile_edits`]) the traced value is
//! `f = E(x, S(x̂))`: the edits joined onto the deformed shape's value at the same ray parameter t,
//! with x = o + tω on the straight ray and x̂ on the curve. Each step advances at most `f / L_S`
//! in undeformed arc length σ *and* at most `f / L_E` in t. Along such a step S changes by at most
//! `L_S · Δσ ≤ f` (S is L_S-Lipschitz and the curve's chord never exceeds its arc length) and each
//! edit by at most `L_E · Δt ≤ f` (the straight ray moves |Δt|); every join (min, max and their
//! quadratic smooth forms) changes by at most the larger change of its operands, because its
//! partial derivatives are non-negative and sum to one. So f stays ≥ 0 over the step: the step
//! never passes the combined surface.

use super::{NlstResult, NlstSettings};
use crate::deform::Deform;
use crate::eval::Evaluator;
use crate::image::Termination;
use crate::trace::sphere::TraceLimits;
use glam::{Mat3, Vec3};

/// The field a curve trace follows: the undeformed program, and optionally deformed-space edits.
pub struct CurveField<'a, 'p> {
    /// Evaluator of the undeformed program S.
    pub base: &'a mut Evaluator<'p, 1>,
    /// Evaluator of the edits program (its input is S's value), if the scene has edits.
    pub edits: Option<&'a mut Evaluator<'p, 1>>,
    /// Lipschitz bound of the edits program (ignored without edits).
    pub edits_lipschitz: f32,
}

impl CurveField<'_, '_> {
    /// The traced value at undeformed `x_hat` on the curve and deformed `x` on the ray, and
    /// whether it came from the edits alone (no evaluation of S would change it).
    pub fn value(&mut self, x_hat: Vec3, x: Vec3) -> f32 {
        let s = self.base.distance(x_hat);
        match self.edits.as_deref_mut() {
            None => s,
            Some(edits) => {
                edits.set_input([s], [Vec3::ZERO]);
                edits.distance(x)
            }
        }
    }

    /// The traced value and the colour at a hit.
    pub fn value_color(&mut self, x_hat: Vec3, x: Vec3) -> (f32, Vec3) {
        let (s, c) = self.base.distance_color(x_hat);
        match self.edits.as_deref_mut() {
            None => (s, c),
            Some(edits) => {
                edits.set_input([s], [c]);
                edits.distance_color(x)
            }
        }
    }

    /// Largest t-advance the edits allow for value `f` (unbounded without edits).
    fn t_cap(&self, f: f32) -> f32 {
        if self.edits.is_some() && self.edits_lipschitz > 0.0 {
            f / self.edits_lipschitz
        } else {
            f32::INFINITY
        }
    }
}

/// One deformed ray and the stretch of it inside one hull interval.
#[derive(Debug, Clone, Copy)]
pub struct CurveRay {
    /// Ray origin (the eye).
    pub origin: Vec3,
    /// Unit direction.
    pub dir: Vec3,
    /// t where the interval starts.
    pub t_start: f32,
    /// t where the interval ends.
    pub t_end: f32,
}

/// Derivative of the state along σ at `x`: `(v/|v|, 1/|v|)` with `v = J⁻¹ ω`; `None` on fold-over.
pub(crate) fn velocity(deform: &dyn Deform, x: Vec3, dir: Vec3) -> Option<(Vec3, f32)> {
    velocity_det(deform, x, dir).map(|(u, dt, _)| (u, dt))
}

/// [`velocity`] and det J at `x`; `None` where det J ≤ 0 or J⁻¹ω is not finite.
pub(crate) fn velocity_det(deform: &dyn Deform, x: Vec3, dir: Vec3) -> Option<(Vec3, f32, f32)> {
    let j: Mat3 = deform.jacobian(x);
    let det = j.determinant();
    if !(det.is_finite() && det > 0.0) {
        return None;
    }
    let v = j.inverse() * dir;
    let speed = v.length();
    if !(speed.is_finite() && speed > 0.0) {
        return None;
    }
    Some((v / speed, 1.0 / speed, det))
}

/// Up to `steps` Newton steps `x̂ ← x̂ − J⁻¹ (D(x̂) − target)`; returns the point and the D/J
/// evaluations used. A step is taken only while it shrinks the residual.
pub(crate) fn newton(deform: &dyn Deform, mut x: Vec3, target: Vec3, steps: u32) -> (Vec3, u32) {
    let mut evals = 0;
    let mut residual = f32::INFINITY;
    for _ in 0..steps {
        let e = deform.eval(x);
        evals += 1;
        let r = e.position - target;
        if e.is_fold_over() || r.length() >= residual {
            break;
        }
        residual = r.length();
        let step = e.jacobian.inverse() * r;
        if !step.is_finite() {
            break;
        }
        x -= step;
    }
    (x, evals)
}

fn folded(mut out: NlstResult) -> NlstResult {
    out.termination = Termination::FoldOver;
    out.fold_over = true;
    out
}

/// Traces `ray` as a curve in undeformed space from `start_undeformed` (≈ D⁻¹ of the ray's point
/// at `t_start`) through `field`.
///
/// Each iteration evaluates the field once; the safe undeformed advance is `d = f/L`; the ray hits
/// when `d < limits.hit_per_distance · t` (the rule of [`crate::trace::sphere::sphere_trace`]).
/// Otherwise the state (x̂, t) is integrated over σ ∈ [0, d]: one Euler step when
/// `d < settings.euler_below`, else the adaptive Bogacki–Shampine 3(2) pair with error control on
/// x̂, each sub-step also kept within the edits' t-advance (see the module doc). The trace misses
/// when t passes `t_end`.
pub fn nlst_trace(
    field: &mut CurveField<'_, '_>,
    deform: &dyn Deform,
    ray: &CurveRay,
    start_undeformed: Vec3,
    limits: &TraceLimits,
    settings: &NlstSettings,
) -> NlstResult {
    let (origin, dir) = (ray.origin, ray.dir);
    let mut out = NlstResult {
        t: ray.t_start,
        x_hat: start_undeformed,
        termination: Termination::MaxIterations,
        sdf_evals: 0,
        deformer_evals: 0,
        fold_over: false,
    };
    let mut x = start_undeformed;
    let mut t = ray.t_start;
    if settings.newton_start {
        let (refined, evals) = newton(deform, x, origin + dir * t, 3);
        x = refined;
        out.deformer_evals += evals;
    }
    // f at the current x (first stage of the next step; FSAL for the Runge–Kutta pair).
    let mut f_here: Option<(Vec3, f32)> = None;
    // Last accepted Runge–Kutta sub-step length.
    let mut h_last = f32::INFINITY;
    for _ in 0..limits.max_iterations {
        out.x_hat = x;
        out.t = t;
        let value = field.value(x, origin + dir * t);
        let d = value / limits.lipschitz;
        out.sdf_evals += 1;
        if d < limits.hit_per_distance * t.max(1e-3) {
            out.termination = Termination::Hit;
            return out;
        }
        let t_limit = t + field.t_cap(value);
        let k1 = match f_here {
            Some(k) => k,
            None => {
                out.deformer_evals += 1;
                match velocity(deform, x, dir) {
                    Some(k) => k,
                    None => return folded(out),
                }
            }
        };
        if d < settings.euler_below {
            // One Euler step, shortened so t stays within the edits' advance.
            let sigma = d.min((t_limit - t) / k1.1);
            x += k1.0 * sigma;
            t += k1.1 * sigma;
            f_here = None;
        } else {
            let tol = (settings.rk_tolerance * limits.hit_per_distance * t.max(1e-3)).max(1e-7);
            let mut sigma = 0.0;
            let mut k1 = k1;
            let mut h = h_last.min(d);
            let mut substeps = 0;
            while sigma < d {
                h = h.min(d - sigma);
                let last_try = substeps >= settings.max_substeps;
                substeps += 1;
                let x2 = x + k1.0 * (0.5 * h);
                out.deformer_evals += 1;
                let Some(k2) = velocity(deform, x2, dir) else {
                    return folded(out);
                };
                let x3 = x + k2.0 * (0.75 * h);
                out.deformer_evals += 1;
                let Some(k3) = velocity(deform, x3, dir) else {
                    return folded(out);
                };
                let xn = x + (k1.0 * (2.0 / 9.0) + k2.0 * (1.0 / 3.0) + k3.0 * (4.0 / 9.0)) * h;
                out.deformer_evals += 1;
                let Some(k4) = velocity(deform, xn, dir) else {
                    return folded(out);
                };
                let err = ((k1.0 * (-5.0 / 72.0)
                    + k2.0 * (1.0 / 12.0)
                    + k3.0 * (1.0 / 9.0)
                    + k4.0 * (-1.0 / 8.0))
                    * h)
                    .length();
                let tn = t + (k1.1 * (2.0 / 9.0) + k2.1 * (1.0 / 3.0) + k3.1 * (4.0 / 9.0)) * h;
                if tn > t_limit && !last_try {
                    // Past the edits' safe advance: retry shorter, in proportion.
                    h *= 0.9 * ((t_limit - t) / (tn - t)).clamp(0.05, 1.0);
                    continue;
                }
                let factor = if err > 0.0 {
                    (0.9 * (tol / err).powf(1.0 / 3.0)).clamp(0.2, 5.0)
                } else {
                    5.0
                };
                if err <= tol || last_try {
                    t = tn;
                    x = xn;
                    sigma += h;
                    k1 = k4;
                    h_last = h;
                    if last_try || t >= t_limit - 1e-7 {
                        // Out of sub-steps, or at the edits' limit: end this step here.
                        break;
                    }
                }
                h *= factor;
            }
            f_here = Some(k1);
        }
        if settings.drift_correction {
            // Newton projection back onto the straight ray: one step, kept only when small
            // against the step just taken (a large one would jump to another branch of D⁻¹).
            let (projected, evals) = newton(deform, x, origin + dir * t, 1);
            out.deformer_evals += evals;
            if (projected - x).length() < 0.5 * d {
                if (projected - x).length() > 0.0 {
                    f_here = None;
                }
                x = projected;
            }
        }
        if t > ray.t_end {
            out.t = ray.t_end;
            out.x_hat = x;
            out.termination = Termination::Miss;
            return out;
        }
    }
    out.x_hat = x;
    out.t = t;
    out
}

/// The naive baseline (the paper's Fig. 5a, and 5b with `step_scale < 1`): one Euler step per
/// evaluation, `x̂ ← x̂ + step_scale · d · v/|v|`, `t ← t + step_scale · d / |v|`, with `d = f/L`.
/// It leaves the true curve wherever the ray bends within a step. With `newton_start` the start
/// point is refined as [`nlst_trace`] refines it, so a comparison isolates the integrator.
pub fn naive_trace(
    field: &mut CurveField<'_, '_>,
    deform: &dyn Deform,
    ray: &CurveRay,
    start_undeformed: Vec3,
    limits: &TraceLimits,
    step_scale: f32,
    newton_start: bool,
) -> NlstResult {
    let (origin, dir) = (ray.origin, ray.dir);
    let mut out = NlstResult {
        t: ray.t_start,
        x_hat: start_undeformed,
        termination: Termination::MaxIterations,
        sdf_evals: 0,
        deformer_evals: 0,
        fold_over: false,
    };
    let (mut x, mut t) = (start_undeformed, ray.t_start);
    if newton_start {
        let (refined, evals) = newton(deform, x, origin + dir * t, 3);
        x = refined;
        out.deformer_evals += evals;
    }
    for _ in 0..limits.max_iterations {
        out.x_hat = x;
        out.t = t;
        let value = field.value(x, origin + dir * t);
        let d = value / limits.lipschitz;
        out.sdf_evals += 1;
        if d < limits.hit_per_distance * t.max(1e-3) {
            out.termination = Termination::Hit;
            return out;
        }
        out.deformer_evals += 1;
        let Some((u, dt)) = velocity(deform, x, dir) else {
            return folded(out);
        };
        let sigma = (step_scale * d).min(field.t_cap(value) / dt);
        x += u * sigma;
        t += dt * sigma;
        if t > ray.t_end {
            out.t = ray.t_end;
            out.termination = Termination::Miss;
            return out;
        }
    }
    out
}
