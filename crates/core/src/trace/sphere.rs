//! Sphere tracing of a straight ray through a Lipschitz-bounded field.

use crate::eval::Evaluator;
use crate::image::Termination;
use glam::Vec3;

/// Limits of one sphere trace.
#[derive(Debug, Clone, Copy)]
pub struct TraceLimits {
    /// Lipschitz bound of the field: each step is |S| / L, which never passes the surface.
    pub lipschitz: f32,
    /// The ray hits when the safe step falls below `hit_per_distance · t` (the pixel footprint
    /// times the hit threshold).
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

/// Sphere-traces `origin + t · dir` for t in `[t_start, t_end]`.
pub fn sphere_trace(
    eval: &mut Evaluator<'_, 1>,
    origin: Vec3,
    dir: Vec3,
    t_start: f32,
    t_end: f32,
    limits: &TraceLimits,
) -> TraceResult {
    let mut t = t_start;
    for i in 0..limits.max_iterations {
        let step = eval.distance(origin + dir * t) / limits.lipschitz;
        // A negative value means the point is inside (the eye sits in the shape): a hit.
        if step < limits.hit_per_distance * t.max(1e-3) {
            return TraceResult {
                t,
                termination: Termination::Hit,
                evals: i + 1,
            };
        }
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
