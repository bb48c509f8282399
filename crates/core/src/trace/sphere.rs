//! Sphere tracing of a straight ray through a Lipschitz-bounded field.

use crate::eval::Evaluator;
use crate::image::Termination;
use crate::trace::refine::{Bracket, REFINE_TOLERANCE, remaining, step_length};
use glam::Vec3;

/// Limits of one sphere trace.
#[derive(Debug, Clone, Copy)]
pub struct TraceLimits {
    /// Lipschitz bound of the field: each step is |S| / L, which never passes the surface.
    pub lipschitz: f32,
    /// The hit distance per unit t (the pixel footprint times the hit threshold): near the surface
    /// steps may overshoot the safe step by this much, and the refinement's tolerance is
    /// [`crate::trace::refine::REFINE_TOLERANCE`] of it.
    pub hit_per_distance: f32,
    /// Iteration budget.
    pub max_iterations: u32,
}

/// Where a trace stopped and what it cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceResult {
    /// Distance along the ray where the trace stopped.
    pub t: f32,
    /// Why it stopped.
    pub termination: Termination,
    /// SDF evaluations it took.
    pub evals: u32,
}

/// Sphere-traces `origin + t · dir` for t in `[t_start, t_end]`, with hit refinement
/// ([`crate::trace::refine`]): secant steps near the surface, and a bracketed solve once a step
/// passes the surface, so a hit lies within τ of a sign change of the field (or |f|/L ≤ τ).
pub fn sphere_trace(
    eval: &mut Evaluator<'_, 1>,
    origin: Vec3,
    dir: Vec3,
    t_start: f32,
    t_end: f32,
    limits: &TraceLimits,
) -> TraceResult {
    let mut t = t_start;
    // The previous sample (t, safe step), and the bracket once a step has crossed.
    let mut prev: Option<(f32, f32)> = None;
    let mut bracket: Option<(f32, Bracket)> = None;
    for i in 0..limits.max_iterations {
        let d = eval.distance(origin + dir * t) / limits.lipschitz;
        let near = limits.hit_per_distance * t.max(1e-3);
        let tol = REFINE_TOLERANCE * near;
        let hit = |t| TraceResult {
            t,
            termination: Termination::Hit,
            evals: i + 1,
        };
        if let Some((base, b)) = bracket.as_mut() {
            if d.abs() <= tol {
                return hit(t);
            }
            b.update(t - *base, d);
            if b.done(tol) {
                return hit(*base + b.a);
            }
            t = *base + b.next();
            continue;
        }
        let prev_step = prev.map(|(tp, dp)| (dp, t - tp));
        if let Some(rest) = remaining(d, prev_step, tol) {
            return hit(t + rest);
        }
        if d < 0.0
            && let Some((t_prev, d_prev)) = prev
        {
            // Past the surface after a step, its secant crossing more than τ back: bracket the
            // crossing within that step. (A first sample inside is a hit, above.)
            let b = Bracket::new(d_prev, t - t_prev, d);
            t = t_prev + b.next();
            bracket = Some((t_prev, b));
            continue;
        }
        let step = step_length(d, prev_step, near, d);
        prev = Some((t, d));
        t += step;
        if t > t_end {
            return TraceResult {
                t: t_end,
                termination: Termination::Miss,
                evals: i + 1,
            };
        }
    }
    TraceResult {
        t,
        termination: Termination::MaxIterations,
        evals: limits.max_iterations,
    }
}
