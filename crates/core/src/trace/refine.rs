//! Hit refinement shared by every tracer: how a step is chosen near the surface, and the bracketed
//! solve that finds the crossing once a step has passed it.
//!
//! A trace no longer stops where its safe step first drops under the hit distance
//! ε = `hit_threshold` · pixel footprint · t. Instead:
//!
//! - **Secant steps.** With the last two samples (d₀ at the previous point, d₁ here, σ apart, in
//!   units of the safe step d = f/L) the field falls at g = (d₀ − d₁)/σ ≤ 1 per unit of path; where
//!   the predicted crossing d₁/g lies within d₁ + [`SECANT_REACH`] · ε, the step goes there
//!   instead of d₁. Where the value did not fall (moving away from the surface), the step is the
//!   safe one plus ε; near the surface (d₁ < ε) with no slope known, d₁ + ε. A step thus passes
//!   the safe one by at most 2ε, so only a feature thinner than that along the path can be
//!   stepped over.
//! - **Hit.** A sample with d ≥ 0 whose predicted crossing d/g lies within τ = [`REFINE_TOLERANCE`]
//!   · ε is the hit, moved on by d/g (the secant's prediction). A sample with d < 0 after a step
//!   whose secant crossing lies within τ behind it (|d|/g ≤ τ) is the hit too, moved back by d/g
//!   to where the secant between it and the step's start crosses (an interpolation inside the
//!   bracket, so no solve is needed). A first sample with d ≤ τ (the ray starts on or inside the shape) is a hit where it
//!   is. τ is on depth t: along a curve the callers scale it by min(1, |v|), since σ advances t by
//!   dσ/|v|.
//! - **Crossed.** Any other sample with d < 0 after a step brackets the crossing between the step's start
//!   (d > 0) and here: the Illinois variant of regula falsi on the path length σ of that step,
//!   re-integrated from the step start each time, until a sample has |d| ≤ τ (the hit) or the
//!   bracket is τ wide (the hit is then its outside end), at most [`MAX_REFINE_STEPS`] evaluations.
//! - **Graze.** A sample whose value did not fall over the last step is moving away from the
//!   surface, however close it came: it is never the hit. A ray that comes within ε of the surface
//!   without crossing it keeps stepping (by at least ε) and leaves again: a miss, unless it
//!   crosses something farther on.
//!
//! So a hit's depth lies within about τ of a sign change of f, not short of it by up to ε / cos θ.
//! The GPU kernels (`crates/gpu/src/render/nlst.wgsl`) mirror these rules operation for operation.
//! Measured cost and accuracy: `docs/nlst.md`, "Hit refinement".

/// The refinement's tolerance τ as a fraction of the hit distance ε.
pub const REFINE_TOLERANCE: f32 = 1.0 / 4.0;

/// How far past the safe step (in hit distances) a secant step may aim.
pub const SECANT_REACH: f32 = 2.0;

/// Most evaluations of the bracketed solve after the step that crossed.
pub const MAX_REFINE_STEPS: u32 = 8;

/// The path length of the next step from a sample with safe step `d` (f/L), given the previous
/// sample's safe step and the path length from it to here (`prev`), and the hit distance `near`.
/// `scaled` is the step when no secant or near-surface step applies (`d`, or `step_scale · d` for
/// the small-step baseline).
pub fn step_length(d: f32, prev: Option<(f32, f32)>, near: f32, scaled: f32) -> f32 {
    if let Some(g) = slope(d, prev) {
        let landing = d / g;
        if landing <= d + SECANT_REACH * near {
            return landing;
        }
    }
    if rising(d, prev) {
        scaled + near
    } else if d < near {
        d + near
    } else {
        scaled
    }
}

/// Whether a sample with safe step `d` is the hit, and if so how far the surface is predicted to
/// lie ahead of it (the prediction is added to its depth; negative when the sample is past the
/// surface), with the secant slope g from `prev` (as in [`step_length`]):
/// - `d ≥ 0` with a falling value: the hit when the predicted crossing `d / g` lies within `tol`;
/// - `d < 0` after a step (the value fell across the surface): the hit when `|d| / g ≤ tol`, at
///   the secant's crossing `d / g` back inside the step;
/// - the first sample (no `prev`): the hit where it is when `d ≤ tol`, inside included;
/// - a value that did not fall (a graze moving away): never the hit.
pub fn remaining(d: f32, prev: Option<(f32, f32)>, tol: f32) -> Option<f32> {
    match slope(d, prev) {
        Some(g) if d < 0.0 => (-d <= tol * g).then(|| d / g),
        Some(g) => (d <= tol * g).then(|| d / g),
        None => (prev.is_none() && d <= tol).then_some(0.0),
    }
}

/// Whether the value did not fall over the last step (a graze moving away from the surface).
fn rising(d: f32, prev: Option<(f32, f32)>) -> bool {
    prev.is_some_and(|(d_prev, _)| d >= d_prev)
}

/// The secant slope (d₀ − d)/σ, at most 1, when the value fell over the last step.
fn slope(d: f32, prev: Option<(f32, f32)>) -> Option<f32> {
    let (d_prev, sigma) = prev?;
    (sigma > 0.0 && d_prev > d).then(|| ((d_prev - d) / sigma).min(1.0))
}

/// A sign change of the traced value bracketed along a path: `a` (value > 0) and `b` (value < 0)
/// are path lengths from the step start, refined by the Illinois variant of regula falsi.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    /// Path length of the outside end.
    pub a: f32,
    /// Safe step (f/L) at `a`, possibly halved by the Illinois rule.
    pub da: f32,
    /// Path length of the inside end.
    pub b: f32,
    /// Safe step at `b`, possibly halved by the Illinois rule.
    pub db: f32,
    /// Which end moved last: +1 `a`, −1 `b`, 0 neither.
    side: i32,
    /// Evaluations taken inside the bracket.
    pub steps: u32,
}

impl Bracket {
    /// The bracket between the step start (path length 0, safe step `da` > 0) and the sample that
    /// crossed (path length `b`, safe step `db` < 0).
    pub fn new(da: f32, b: f32, db: f32) -> Self {
        Self {
            a: 0.0,
            da,
            b,
            db,
            side: 0,
            steps: 0,
        }
    }

    /// The next path length to evaluate: the regula-falsi root, or the midpoint where rounding
    /// puts that on an end.
    pub fn next(&self) -> f32 {
        let s = self.a + (self.b - self.a) * (self.da / (self.da - self.db));
        if s > self.a && s < self.b {
            s
        } else {
            0.5 * (self.a + self.b)
        }
    }

    /// Takes the sample at path length `s` with safe step `d` in as the new end on its side.
    /// Returns whether it replaced the outside end `a`.
    pub fn update(&mut self, s: f32, d: f32) -> bool {
        self.steps += 1;
        if d > 0.0 {
            self.a = s;
            self.da = d;
            if self.side == 1 {
                self.db *= 0.5;
            }
            self.side = 1;
            true
        } else {
            self.b = s;
            self.db = d;
            if self.side == -1 {
                self.da *= 0.5;
            }
            self.side = -1;
            false
        }
    }

    /// Whether the solve is done: the bracket is at most `tol` wide or the evaluations ran out.
    pub fn done(&self, tol: f32) -> bool {
        self.b - self.a <= tol || self.steps >= MAX_REFINE_STEPS
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn secant_lands_on_a_plane_in_one_step() {
        // f falls at 0.5 per unit: 4 → 2 over a step of 4; the crossing is 4 on.
        assert_eq!(step_length(2.0, Some((4.0, 4.0)), 3.0, 2.0), 4.0);
        // Out of reach (4 > 2 + SECANT_REACH · 0.5): the safe step.
        assert_eq!(step_length(2.0, Some((4.0, 4.0)), 0.5, 2.0), 2.0);
        // Near the surface with the value rising: at least the hit distance past the safe step.
        assert_eq!(step_length(0.1, Some((0.05, 1.0)), 0.5, 0.1), 0.6);
        // The first sample, far away: the scaled step.
        assert_eq!(step_length(2.0, None, 0.5, 0.25), 0.25);
    }

    #[test]
    fn illinois_finds_a_root_of_a_curved_function() {
        // f(s) = 1 − s² on [0, 3]: root at 1.
        let f = |s: f32| 1.0 - s * s;
        let mut b = Bracket::new(f(0.0), 3.0, f(3.0));
        let tol = 1e-4;
        let mut s = 0.0;
        while !b.done(tol) {
            s = b.next();
            let d = f(s);
            if d.abs() <= tol {
                break;
            }
            b.update(s, d);
        }
        assert!(b.steps < MAX_REFINE_STEPS, "took {} steps", b.steps);
        assert!((s - 1.0).abs() < 1e-3, "root at {s}");
    }
}
