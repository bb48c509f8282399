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
use crate::trace::refine::{Bracket, REFINE_TOLERANCE, remaining, step_length};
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

/// `out` stopped at a fold-over met at `at`.
fn folded(mut out: NlstResult, at: Vec3) -> NlstResult {
    out.termination = Termination::FoldOver;
    out.fold_over = true;
    out.x_hat = at;
    out
}

/// How the curve is integrated over one sphere-tracing step.
#[derive(Clone, Copy)]
enum Integrator<'s> {
    /// The hybrid integrator of [`nlst_trace`].
    Hybrid(&'s NlstSettings),
    /// One Euler step, the step scaled by `step_scale` away from the surface ([`naive_trace`]).
    Euler { step_scale: f32 },
}

/// The state at the start of one sphere-tracing step, kept so that the hit refinement can
/// re-integrate the step from there.
#[derive(Clone, Copy)]
struct StepStart {
    x: Vec3,
    t: f32,
    /// The derivative at `x` (the first stage).
    k1: (Vec3, f32),
    /// Largest t the edits allow this step to reach.
    t_limit: f32,
    /// The safe step at `x`.
    d: f32,
}

/// The end of one integration.
struct Integrated {
    x: Vec3,
    t: f32,
    /// The derivative at the end, where the integrator has it (FSAL).
    k_end: Option<(Vec3, f32)>,
    /// The σ covered.
    covered: f32,
}

/// The state (x̂, t) integrated from `start` over σ ∈ [0, `sigma_target`] (less where the edits'
/// t-limit ends the step first), by the hybrid's Euler step when `step` (the length of the
/// sphere-tracing step this belongs to) is below its threshold, else its Runge–Kutta pair;
/// at a fold-over, the stage point where it was met.
fn integrate(
    deform: &dyn Deform,
    dir: Vec3,
    start: &StepStart,
    (sigma_target, step): (f32, f32),
    integrator: Integrator<'_>,
    rk_tol: f32,
    (h_last, deformer_evals): (&mut f32, &mut u32),
) -> Result<Integrated, Vec3> {
    let (mut x, mut t, t_limit) = (start.x, start.t, start.t_limit);
    let k1 = start.k1;
    let settings = match integrator {
        Integrator::Hybrid(s) if step >= s.euler_below => s,
        _ => {
            // One Euler step, shortened so t stays within the edits' advance.
            let sigma = sigma_target.min((t_limit - t) / k1.1);
            return Ok(Integrated {
                x: x + k1.0 * sigma,
                t: t + k1.1 * sigma,
                k_end: None,
                covered: sigma,
            });
        }
    };
    let mut sigma = 0.0;
    let mut k1 = k1;
    let mut h = h_last.min(sigma_target);
    let mut substeps = 0;
    while sigma < sigma_target {
        h = h.min(sigma_target - sigma);
        let last_try = substeps >= settings.max_substeps;
        substeps += 1;
        let x2 = x + k1.0 * (0.5 * h);
        *deformer_evals += 1;
        let k2 = velocity(deform, x2, dir).ok_or(x2)?;
        let x3 = x + k2.0 * (0.75 * h);
        *deformer_evals += 1;
        let k3 = velocity(deform, x3, dir).ok_or(x3)?;
        let xn = x + (k1.0 * (2.0 / 9.0) + k2.0 * (1.0 / 3.0) + k3.0 * (4.0 / 9.0)) * h;
        *deformer_evals += 1;
        let k4 = velocity(deform, xn, dir).ok_or(xn)?;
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
            (0.9 * (rk_tol / err).powf(1.0 / 3.0)).clamp(0.2, 5.0)
        } else {
            5.0
        };
        if err <= rk_tol || last_try {
            t = tn;
            x = xn;
            sigma += h;
            k1 = k4;
            *h_last = h;
            if last_try || t >= t_limit - 1e-7 {
                // Out of sub-steps, or at the edits' limit: end this step here.
                break;
            }
        }
        h *= factor;
    }
    Ok(Integrated {
        x,
        t,
        k_end: Some(k1),
        covered: sigma,
    })
}

/// Traces `ray` as a curve in undeformed space from `start_undeformed` (≈ D⁻¹ of the ray's point
/// at `t_start`) through `field`.
///
/// Each iteration evaluates the field once; the safe undeformed advance is `d = f/L`. Steps follow
/// the hit refinement's rules ([`crate::trace::refine`]: secant steps near the surface, a hit
/// within τ of the predicted crossing, a bracketed solve in σ of the step that crossed,
/// re-integrating the step from its start with the same integrator). The state (x̂, t) is
/// integrated over σ ∈ [0, step]: one Euler step when the step is below `settings.euler_below`,
/// else the adaptive Bogacki–Shampine 3(2) pair with error control on x̂, each sub-step also kept
/// within the edits' t-advance (see the module doc). The trace misses when t passes `t_end`.
pub fn nlst_trace(
    field: &mut CurveField<'_, '_>,
    deform: &dyn Deform,
    ray: &CurveRay,
    start_undeformed: Vec3,
    limits: &TraceLimits,
    settings: &NlstSettings,
) -> NlstResult {
    trace_curve(
        field,
        deform,
        ray,
        start_undeformed,
        limits,
        Integrator::Hybrid(settings),
        settings.newton_start,
    )
}

/// The naive baseline (the paper's Fig. 5a, and 5b with `step_scale < 1`): one Euler step per
/// evaluation, `x̂ ← x̂ + σ · v/|v|`, `t ← t + σ / |v|`, with σ = `step_scale · d` and `d = f/L`
/// away from the surface, and the hit refinement's steps near it ([`crate::trace::refine`]). It
/// leaves the true curve wherever the ray bends within a step. With `newton_start` the start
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
    trace_curve(
        field,
        deform,
        ray,
        start_undeformed,
        limits,
        Integrator::Euler { step_scale },
        newton_start,
    )
}

/// Undeformed arc length per unit depth, at most 1, for the derivative `k` = (v/|v|, 1/|v|): the
/// hit refinement's tolerance τ is on depth, and σ advances t by dσ/|v|.
fn sigma_per_t(k: (Vec3, f32)) -> f32 {
    (1.0 / k.1).min(1.0)
}

/// The body of [`nlst_trace`] and [`naive_trace`].
fn trace_curve(
    field: &mut CurveField<'_, '_>,
    deform: &dyn Deform,
    ray: &CurveRay,
    start_undeformed: Vec3,
    limits: &TraceLimits,
    integrator: Integrator<'_>,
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
    let mut x = start_undeformed;
    let mut t = ray.t_start;
    if newton_start {
        let (refined, evals) = newton(deform, x, origin + dir * t, 3);
        x = refined;
        out.deformer_evals += evals;
    }
    let (step_scale, drift_correction) = match integrator {
        Integrator::Hybrid(s) => (1.0, s.drift_correction),
        Integrator::Euler { step_scale } => (step_scale, false),
    };
    // f at the current x (first stage of the next step; FSAL for the Runge–Kutta pair).
    let mut f_here: Option<(Vec3, f32)> = None;
    // Last accepted Runge–Kutta sub-step length.
    let mut h_last = f32::INFINITY;
    // The last step's start and the σ it covered; once a step has crossed the surface, the
    // bracket in σ of that step, its σ here, and the state at its outside end.
    let mut prev: Option<(StepStart, f32)> = None;
    let mut bracket: Option<(Bracket, f32, Vec3, f32)> = None;
    // The length of the step the bracket refines (it picks the integrator, as for that step).
    let mut crossed = 0.0;
    for _ in 0..limits.max_iterations {
        out.x_hat = x;
        out.t = t;
        let value = field.value(x, origin + dir * t);
        let d = value / limits.lipschitz;
        out.sdf_evals += 1;
        let near = limits.hit_per_distance * t.max(1e-3);
        let tol = REFINE_TOLERANCE * near;
        let rk_tol = |t: f32| {
            let settings = match integrator {
                Integrator::Hybrid(s) => s.rk_tolerance,
                Integrator::Euler { .. } => 0.0,
            };
            (settings * limits.hit_per_distance * t.max(1e-3)).max(1e-7)
        };
        // The σ to integrate to from `from` next.
        let (from, sigma) = if let Some((b, sigma_here, xa, ta)) = bracket.as_mut() {
            let from = prev.expect("a bracket follows a step").0;
            let tol = tol * sigma_per_t(from.k1);
            if d.abs() <= tol {
                out.termination = Termination::Hit;
                return out;
            }
            if b.update(*sigma_here, d) {
                (*xa, *ta) = (x, t);
            }
            if b.done(tol) {
                (out.x_hat, out.t) = (*xa, *ta);
                out.termination = Termination::Hit;
                return out;
            }
            *sigma_here = b.next();
            (from, *sigma_here)
        } else {
            let prev_step = prev.map(|(p, sigma)| (p.d, sigma));
            if f_here.is_none() {
                out.deformer_evals += 1;
                f_here = velocity(deform, x, dir);
            }
            // τ is a tolerance on depth t; σ advances t by dσ/|v|.
            let tol = f_here.map_or(tol, |k| tol * sigma_per_t(k));
            if let Some(rest) = remaining(d, prev_step, tol) {
                // The hit, moved to the secant's predicted crossing (a first sample inside: where
                // it is).
                if let Some(k) = f_here {
                    out.x_hat = x + k.0 * rest;
                    out.t = t + k.1 * rest;
                }
                out.termination = Termination::Hit;
                return out;
            }
            if d < 0.0
                && let Some((from, sigma)) = prev
            {
                // Past the surface after a step, its secant crossing more than τ back: bracket
                // the crossing in σ of that step.
                let b = Bracket::new(from.d, sigma, d);
                let s = b.next();
                crossed = sigma;
                bracket = Some((b, s, from.x, from.t));
                (from, s)
            } else {
                let Some(k1) = f_here else {
                    return folded(out, x);
                };
                let from = StepStart {
                    x,
                    t,
                    k1,
                    t_limit: t + field.t_cap(value),
                    d,
                };
                (from, step_length(d, prev_step, near, step_scale * d))
            }
        };
        let end = match integrate(
            deform,
            dir,
            &from,
            (sigma, if bracket.is_some() { crossed } else { sigma }),
            integrator,
            rk_tol(from.t),
            (&mut h_last, &mut out.deformer_evals),
        ) {
            Ok(end) => end,
            Err(at) => return folded(out, at),
        };
        (x, t, f_here) = (end.x, end.t, end.k_end);
        if bracket.is_some() {
            continue;
        }
        prev = Some((from, end.covered));
        if drift_correction {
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
