//! Test helpers: a seeded random source and the finite-difference Jacobian check.
//!
//! The check differentiates the f32 map with the five-point central stencil, evaluated in f64 at
//! offsets that are exact in f32 (a power-of-two step around points of magnitude below 2¹⁰), so the
//! only errors are (a) the stencil's truncation, `h⁴ |D⁽⁵⁾| / 30`, and (b) the f32 rounding of the
//! four evaluations, at most `(1 + 8 + 8 + 1) δ / (12 h) = 1.5 δ / h` for an evaluation error `δ`.
//! With `h = 2⁻⁶` and `|D| ≲ 4`, one ulp of `D` (2.4·10⁻⁷) gives 2.3·10⁻⁵ in (b), and (a) is below
//! 10⁻⁵ for features no smaller than 0.3. The tolerance, 2·10⁻⁴ relative to `max(1, max |J|)`,
//! allows about eight ulps of evaluation error; the errors measured are 0.5–4·10⁻⁵, and a dropped
//! or wrong term of the Jacobian shows up at 10⁻¹.

use glam::{DMat3, DVec3, Mat3, Vec3};

use super::Deform;

/// Step of the finite-difference stencil: a power of two, so `p ± h` and `p ± 2h` are exact.
pub(crate) const STEP: f32 = 1.0 / 64.0;

/// Largest accepted error of an analytic Jacobian entry against the stencil, relative to
/// `max(1, max |J|)`; derived in the module comment.
pub(crate) const TOLERANCE: f64 = 2e-4;

/// A small deterministic random source (SplitMix64), so failures reproduce.
pub(crate) struct Rng(u64);

impl Rng {
    /// A source seeded with `seed`.
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    pub(crate) fn range(&mut self, lo: f32, hi: f32) -> f32 {
        let unit = (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
        lo + (hi - lo) * unit
    }

    /// Uniform in the box `[lo, hi)`.
    pub(crate) fn vec(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
        Vec3::new(
            self.range(lo.x, hi.x),
            self.range(lo.y, hi.y),
            self.range(lo.z, hi.z),
        )
    }

    /// Uniform in the cube `[-half, half)³`.
    pub(crate) fn cube(&mut self, half: f32) -> Vec3 {
        self.vec(Vec3::splat(-half), Vec3::splat(half))
    }

    /// A random unit vector.
    pub(crate) fn unit(&mut self) -> Vec3 {
        loop {
            let v = self.cube(1.0);
            let len = v.length();
            if len > 0.1 && len <= 1.0 {
                return v / len;
            }
        }
    }
}

/// The five-point central-difference Jacobian of `map` at `p`, computed in f64.
pub(crate) fn fd_jacobian<D: Deform + ?Sized>(map: &D, p: Vec3, h: f32) -> DMat3 {
    let column = |axis: Vec3| -> DVec3 {
        let at = |k: f32| map.forward(p + axis * (k * h)).as_dvec3();
        (at(-2.0) - at(2.0) + (at(1.0) - at(-1.0)) * 8.0) / (12.0 * f64::from(h))
    };
    DMat3::from_cols(column(Vec3::X), column(Vec3::Y), column(Vec3::Z))
}

/// The largest entry of `|J − J_fd|`, relative to `max(1, max |J_fd|)`.
pub(crate) fn jacobian_error(analytic: Mat3, fd: DMat3) -> f64 {
    let diff = analytic.as_dmat3() - fd;
    let largest = |m: DMat3| {
        m.to_cols_array()
            .iter()
            .fold(0.0f64, |acc, v| acc.max(v.abs()))
    };
    largest(diff) / largest(fd).max(1.0)
}

/// Checks the analytic Jacobian of `map` against [`fd_jacobian`] at every point, panicking with
/// the worst point if an error exceeds `tolerance`; returns the largest error found.
pub(crate) fn check_jacobian<D: Deform + ?Sized>(
    name: &str,
    map: &D,
    points: impl IntoIterator<Item = Vec3>,
    h: f32,
    tolerance: f64,
) -> f64 {
    let mut worst = (0.0f64, Vec3::ZERO);
    let mut count = 0usize;
    for p in points {
        let analytic = map.eval(p);
        let forward = map.forward(p);
        assert!(
            (analytic.position - forward).length() <= 1e-5 * (1.0 + forward.length()),
            "{name}: eval gives {} but forward gives {forward} at {p}",
            analytic.position
        );
        let error = jacobian_error(analytic.jacobian, fd_jacobian(map, p, h));
        assert!(error.is_finite(), "{name}: non-finite Jacobian at {p}");
        if error > worst.0 {
            worst = (error, p);
        }
        count += 1;
    }
    assert!(count > 0, "{name}: no points checked");
    let (error, at) = worst;
    assert!(
        error <= tolerance,
        "{name}: Jacobian error {error:e} > {tolerance:e} at {at}: analytic {:?}, fd {:?}",
        map.jacobian(at),
        fd_jacobian(map, at, h)
    );
    eprintln!("{name}: max Jacobian error {error:.2e} over {count} points");
    error
}
