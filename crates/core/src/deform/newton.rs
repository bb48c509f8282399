//! Damped Newton inverse of any deformation: solves `D(x̂) = x` for `x̂`, shared by every kind.

use glam::Vec3;

use super::Deform;

/// Settings of [`invert`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Converged when `|D(x̂) − x| ≤ tolerance · max(1, |x|)`: relative to the target's size,
    /// because an f32 evaluation of `D` cannot resolve finer than a few ulps of `|x|`.
    pub tolerance: f32,
    /// Newton iterations before giving up.
    pub max_iterations: u32,
    /// Smallest damping factor the backtracking line search tries before giving up.
    pub min_damping: f32,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-5,
            max_iterations: 40,
            min_damping: 1.0 / 1024.0,
        }
    }
}

/// A solution of `D(x̂) = x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inverse {
    /// The undeformed point `x̂`.
    pub point: Vec3,
    /// `|D(x̂) − x|` at that point.
    pub residual: f32,
    /// Newton iterations taken.
    pub iterations: u32,
}

/// Why [`invert`] found no solution.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum InvertError {
    /// The Jacobian is (numerically) singular, so no Newton step exists.
    #[error("the Jacobian is singular at {at} (det J = {det})")]
    Singular {
        /// Where Newton stopped.
        at: Vec3,
        /// The determinant found there.
        det: f32,
    },
    /// The residual did not fall below the tolerance within the iterations, or the line search
    /// could not reduce it.
    #[error("Newton did not converge: residual {residual} after {iterations} iterations at {best}")]
    NotConverged {
        /// The point with the smallest residual found.
        best: Vec3,
        /// Its residual `|D(x̂) − x|`.
        residual: f32,
        /// Iterations taken.
        iterations: u32,
    },
    /// The target, the guess or an evaluation of the map was not finite.
    #[error("a non-finite value appeared while inverting the deformation")]
    NonFinite,
}

/// Solves `D(x̂) = target` by Newton's method from `guess`, damped by backtracking on `|D(x̂) − x|`.
///
/// Each step `δ = −J⁻¹ (D(x̂) − x)` is halved until the residual drops by the Armijo factor
/// `1 − 10⁻⁴ λ`; a step that cannot be accepted above `min_damping` ends the search. Fold-over
/// regions (`det J < 0`) are crossed like any other; only a singular Jacobian stops it.
pub fn invert<D: Deform + ?Sized>(
    map: &D,
    target: Vec3,
    guess: Vec3,
    options: &NewtonOptions,
) -> Result<Inverse, InvertError> {
    if !target.is_finite() || !guess.is_finite() {
        return Err(InvertError::NonFinite);
    }
    let tolerance = options.tolerance * target.length().max(1.0);
    let mut point = guess;
    let mut eval = map.eval(point);
    let mut residual = eval.position - target;
    let mut norm = residual.length();
    if !norm.is_finite() {
        return Err(InvertError::NonFinite);
    }
    for iteration in 0..options.max_iterations {
        if norm <= tolerance {
            return Ok(Inverse {
                point,
                residual: norm,
                iterations: iteration,
            });
        }
        let j = eval.jacobian;
        let det = j.determinant();
        // Hadamard's inequality bounds |det J| by the product of the column lengths; a ratio this
        // small means J⁻¹ would amplify rounding errors by more than 10⁶.
        let scale = j.x_axis.length() * j.y_axis.length() * j.z_axis.length();
        if !det.is_finite() || det.abs() <= 1e-6 * scale {
            return Err(InvertError::Singular { at: point, det });
        }
        let step = j.inverse() * -residual;
        let mut damping = 1.0;
        loop {
            let trial = point + step * damping;
            let trial_eval = map.eval(trial);
            let trial_residual = trial_eval.position - target;
            let trial_norm = trial_residual.length();
            if trial_norm.is_finite() && trial_norm <= (1.0 - 1e-4 * damping) * norm {
                point = trial;
                eval = trial_eval;
                residual = trial_residual;
                norm = trial_norm;
                break;
            }
            damping *= 0.5;
            if damping < options.min_damping {
                return Err(InvertError::NotConverged {
                    best: point,
                    residual: norm,
                    iterations: iteration + 1,
                });
            }
        }
    }
    if norm <= tolerance {
        Ok(Inverse {
            point,
            residual: norm,
            iterations: options.max_iterations,
        })
    } else {
        Err(InvertError::NotConverged {
            best: point,
            residual: norm,
            iterations: options.max_iterations,
        })
    }
}

#[cfg(test)]
mod tests {
    use glam::Mat3;

    use super::*;
    use crate::deform::{Evaluation, Support};

    /// `x ↦ x + x³` per component: monotone, so the inverse exists, but far from linear.
    struct Cubic;

    impl Deform for Cubic {
        fn eval(&self, p: Vec3) -> Evaluation {
            Evaluation {
                position: p + p * p * p,
                jacobian: Mat3::from_diagonal(Vec3::ONE + 3.0 * p * p),
            }
        }
        fn support(&self) -> Support {
            Support::Everywhere
        }
    }

    /// A constant map: its Jacobian is zero everywhere.
    struct Collapse;

    impl Deform for Collapse {
        fn eval(&self, _: Vec3) -> Evaluation {
            Evaluation {
                position: Vec3::ZERO,
                jacobian: Mat3::ZERO,
            }
        }
        fn support(&self) -> Support {
            Support::Everywhere
        }
    }

    #[test]
    fn solves_a_nonlinear_map_from_a_far_guess() {
        let target = Vec3::new(10.0, -2.0, 0.5);
        let found = invert(&Cubic, target, Vec3::ZERO, &NewtonOptions::default()).unwrap();
        let back = Cubic.forward(found.point);
        assert!(
            (back - target).length() <= 1e-4,
            "D(x̂) = {back}, want {target}"
        );
        assert!(found.iterations > 1, "a cubic needs more than one step");
    }

    #[test]
    fn reports_a_singular_jacobian() {
        let result = invert(&Collapse, Vec3::ONE, Vec3::ZERO, &NewtonOptions::default());
        assert!(
            matches!(result, Err(InvertError::Singular { .. })),
            "got {result:?}"
        );
    }

    #[test]
    fn reports_running_out_of_iterations() {
        let options = NewtonOptions {
            max_iterations: 1,
            ..NewtonOptions::default()
        };
        let result = invert(&Cubic, Vec3::splat(100.0), Vec3::ZERO, &options);
        assert!(
            matches!(result, Err(InvertError::NotConverged { iterations: 1, .. })),
            "got {result:?}"
        );
    }

    #[test]
    fn rejects_non_finite_input() {
        let result = invert(&Cubic, Vec3::NAN, Vec3::ZERO, &NewtonOptions::default());
        assert_eq!(result, Err(InvertError::NonFinite));
    }
}
