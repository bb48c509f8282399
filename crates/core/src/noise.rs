//! Bounded smooth noise for surface detail, with a known gradient bound.
//!
//! One octave is `sin(x) · sin(y) · sin(z)` of `(x, y, z) = f · R · p + φ`, for a rotation `R` and
//! phase `φ` drawn from a seed. Its value lies in [−1, 1] and its gradient has length at most `f`:
//! with `a = sin²x`, `b = sin²y`, `c = sin²z`, the squared gradient over `f²` is
//! `(1−a)bc + a(1−b)c + ab(1−c) ≤ 1` on the unit cube. Octaves sum with amplitudes `aᵢ`, so the
//! displacement changes the distance by at most `Σ aᵢ` and adds `Σ aᵢ fᵢ` to its Lipschitz bound.

use glam::{Mat3, Vec3};

/// One octave: amplitude, frequency, rotation and phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Octave {
    /// Peak contribution of this octave.
    pub amplitude: f32,
    /// Spatial frequency (radians per unit length).
    pub frequency: f32,
    /// Rotation applied to the point before the frequency.
    pub rotation: Mat3,
    /// Phase added per axis.
    pub phase: Vec3,
}

impl Octave {
    /// Value of this octave at `p`.
    #[inline]
    pub fn value(&self, p: Vec3) -> f32 {
        let q = self.rotation * p * self.frequency + self.phase;
        self.amplitude * q.x.sin() * q.y.sin() * q.z.sin()
    }

    /// Bound on the length of this octave's gradient.
    pub fn lipschitz(&self) -> f32 {
        self.amplitude * self.frequency
    }
}

/// The octaves of a displacement: amplitudes halve and frequencies double, and the amplitudes sum
/// to exactly `amplitude` so that it bounds the displacement.
pub fn octaves(amplitude: f32, frequency: f32, count: u32, seed: u32) -> Vec<Octave> {
    let total: f32 = (0..count).map(|i| 0.5f32.powi(i as i32)).sum();
    let mut state = seed.wrapping_mul(0x9E37_79B9).wrapping_add(0x7F4A_7C15);
    let mut next = move || {
        // xorshift32: deterministic across platforms, enough for picking angles.
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        (state >> 8) as f32 / (1u32 << 24) as f32
    };
    (0..count)
        .map(|i| {
            let tau = std::f32::consts::TAU;
            let rotation = Mat3::from_euler(
                glam::EulerRot::XYZ,
                next() * tau,
                next() * tau,
                next() * tau,
            );
            let phase = Vec3::new(next(), next(), next()) * tau;
            Octave {
                amplitude: amplitude * 0.5f32.powi(i as i32) / total,
                frequency: frequency * 2f32.powi(i as i32),
                rotation,
                phase,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn octave_amplitudes_sum_to_the_bound() {
        let o = octaves(0.05, 3.0, 4, 7);
        let sum: f32 = o.iter().map(|o| o.amplitude).sum();
        assert!((sum - 0.05).abs() < 1e-6, "{sum}");
        assert_eq!(o[3].frequency, 24.0);
    }

    #[test]
    fn gradient_never_exceeds_bound() {
        let o = octaves(1.0, 2.0, 1, 3)[0];
        let mut worst: f32 = 0.0;
        for i in 0..20000 {
            let p = Vec3::new(
                (i as f32 * 0.37).sin(),
                (i as f32 * 0.11).cos(),
                i as f32 * 0.013,
            ) * 3.0;
            let h = 1e-3;
            let g = Vec3::new(
                o.value(p + Vec3::X * h) - o.value(p - Vec3::X * h),
                o.value(p + Vec3::Y * h) - o.value(p - Vec3::Y * h),
                o.value(p + Vec3::Z * h) - o.value(p - Vec3::Z * h),
            ) / (2.0 * h);
            worst = worst.max(g.length() / o.lipschitz());
        }
        // Central differences in f32 at h = 1e-3 carry about 1e-3 relative error.
        assert!(worst <= 1.0 + 2e-3, "gradient ratio {worst}");
        assert!(worst > 0.9, "bound should be nearly tight, ratio {worst}");
    }
}
