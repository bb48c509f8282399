//! Cubic free-form deformation (Sederberg and Parry 1986) over an axis-aligned lattice box.
//!
//! The basis along each axis is the clamped uniform cubic B-spline on the lattice's control points;
//! with four points per axis that is exactly the cubic Bernstein basis of the paper, and with more
//! it stays cubic and local (each point moves only the four cells around it).

use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

mod resample;

use super::{Deform, Evaluation, Support};
use crate::bounds::Aabb;
use crate::id::{DeformerId, partial_eq_ignoring_id};
use crate::validate::{FieldPath, Validate, ValidationError};

/// Most control points a lattice may hold (a 100³ lattice), to keep a scene file's mistakes from
/// allocating without bound.
const MAX_POINTS: u64 = 1_000_000;

/// A lattice of control points over the box from `min` to `max`; moving a point drags space.
///
/// Each control point sits at its rest position plus its offset. With every offset zero the
/// lattice is the identity; outside the box space is never moved. Control points on the box's
/// faces must stay at rest, so space cannot tear at the faces.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Ffd {
    /// Which deformer this is (runtime only: never saved, ignored by equality).
    #[serde(skip)]
    pub id: DeformerId,
    /// Smallest corner of the lattice box.
    pub min: Vec3,
    /// Largest corner of the lattice box.
    pub max: Vec3,
    /// Control points along x, y and z; at least 4 each (4 is the Bernstein lattice).
    pub resolution: [u32; 3],
    /// Offset of each control point from its rest position, x fastest, then y, then z
    /// (see [`Ffd::index`]).
    pub offsets: Vec<Vec3>,
}

partial_eq_ignoring_id!(Ffd {
    min,
    max,
    resolution,
    offsets
});

impl Default for Ffd {
    fn default() -> Self {
        Self::at_rest(Vec3::splat(-1.0), Vec3::splat(1.0), [4, 4, 4])
    }
}

/// The non-zero basis functions of `n` control points at `s ∈ [0, 1]`: the index of the first,
/// their values and their derivatives with respect to `s`.
fn basis(n: u32, s: f32) -> (usize, [f32; 4], [f32; 4]) {
    if n == 4 {
        // Cubic Bernstein polynomials and their derivatives.
        let t = 1.0 - s;
        return (
            0,
            [t * t * t, 3.0 * s * t * t, 3.0 * s * s * t, s * s * s],
            [
                -3.0 * t * t,
                3.0 * t * t - 6.0 * s * t,
                6.0 * s * t - 3.0 * s * s,
                3.0 * s * s,
            ],
        );
    }
    // Clamped uniform knots 0,0,0,0,1,2,…,m,m,m,m over u = m s, with m = n − 3 spans.
    let m = (n - 3) as i32;
    let knot = |k: i32| (k - 3).clamp(0, m) as f32;
    let u = s * m as f32;
    let span = (u.floor() as i32).clamp(0, m - 1) + 3;
    // Cox–de Boor triangle: after degree d, `values[0..=d]` are the degree-d functions
    // span−d ..= span. The degree-2 row is kept for the derivative.
    let mut values = [1.0, 0.0, 0.0, 0.0];
    let mut quadratic = [0.0; 3];
    let mut left = [0.0; 4];
    let mut right = [0.0; 4];
    for d in 1..=3usize {
        left[d] = u - knot(span + 1 - d as i32);
        right[d] = knot(span + d as i32) - u;
        let mut saved = 0.0;
        for r in 0..d {
            let temp = values[r] / (right[r + 1] + left[d - r]);
            values[r] = saved + right[r + 1] * temp;
            saved = left[d - r] * temp;
        }
        values[d] = saved;
        if d == 2 {
            quadratic.copy_from_slice(&values[..3]);
        }
    }
    // N′ᵢ,₃ = 3 (Nᵢ,₂ / (tᵢ₊₃ − tᵢ) − Nᵢ₊₁,₂ / (tᵢ₊₄ − tᵢ₊₁)), times du/ds = m.
    let first = span - 3;
    let quad = |i: i32| {
        let at = i - (span - 2);
        if (0..3).contains(&at) {
            quadratic[at as usize]
        } else {
            0.0
        }
    };
    let term = |i: i32| {
        let width = knot(i + 3) - knot(i);
        if width > 0.0 { quad(i) / width } else { 0.0 }
    };
    let mut derivatives = [0.0; 4];
    for (r, d) in derivatives.iter_mut().enumerate() {
        let i = first + r as i32;
        *d = 3.0 * (term(i) - term(i + 1)) * m as f32;
    }
    (first as usize, values, derivatives)
}

/// The Greville abscissa of control point `c` of `n` along an axis, in `[0, 1]` of the box:
/// where the rest lattice puts it.
fn greville(c: usize, n: u32) -> f32 {
    let m = (n - 3) as f32;
    let knot = |k: usize| ((k as f32) - 3.0).clamp(0.0, m);
    (knot(c + 1) + knot(c + 2) + knot(c + 3)) / (3.0 * m)
}

impl Ffd {
    /// A lattice at rest (the identity) over the box from `min` to `max`.
    pub fn at_rest(min: Vec3, max: Vec3, resolution: [u32; 3]) -> Self {
        let count = resolution.iter().map(|&n| n as usize).product();
        Self {
            id: Default::default(),
            min,
            max,
            resolution,
            offsets: vec![Vec3::ZERO; count],
        }
    }

    /// Position in [`Ffd::offsets`] of control point `(i, j, k)`.
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        let [nx, ny, _] = self.resolution.map(|n| n as usize);
        i + nx * (j + ny * k)
    }

    /// Control point `(i, j, k)` at position `index` of [`Ffd::offsets`] (the inverse of
    /// [`Ffd::index`]).
    pub fn coordinates(&self, index: usize) -> (usize, usize, usize) {
        let [nx, ny, _] = self.resolution.map(|n| n as usize);
        (index % nx, (index / nx) % ny, index / (nx * ny))
    }

    /// Whether control point `(i, j, k)` lies on a face of the box (and so must stay at rest).
    pub fn is_boundary(&self, i: usize, j: usize, k: usize) -> bool {
        [i, j, k]
            .iter()
            .zip(self.resolution)
            .any(|(&c, n)| c == 0 || c + 1 == n as usize)
    }

    /// Rest position of control point `(i, j, k)`: the Greville abscissae of the knots, which make
    /// the rest lattice reproduce space exactly (evenly spaced thirds for a Bernstein lattice).
    pub fn rest_point(&self, i: usize, j: usize, k: usize) -> Vec3 {
        let t = Vec3::new(
            greville(i, self.resolution[0]),
            greville(j, self.resolution[1]),
            greville(k, self.resolution[2]),
        );
        self.min + (self.max - self.min) * t
    }

    /// Position of control point `(i, j, k)`: its rest position plus its offset.
    pub fn control_point(&self, i: usize, j: usize, k: usize) -> Vec3 {
        self.rest_point(i, j, k) + self.offsets[self.index(i, j, k)]
    }
}

impl Deform for Ffd {
    /// Every lattice sums 4³ control points: 2.3 M evaluations a second at 8³, about 430 ns.
    fn eval_cost(&self) -> u64 {
        210
    }

    fn eval(&self, p: Vec3) -> Evaluation {
        let size = self.max - self.min;
        let s = (p - self.min) / size;
        if !(s.cmpge(Vec3::ZERO).all() && s.cmple(Vec3::ONE).all()) {
            return Evaluation::identity(p);
        }
        let [nx, ny, _] = self.resolution.map(|n| n as usize);
        let (i0, bx, dx) = basis(self.resolution[0], s.x);
        let (j0, by, dy) = basis(self.resolution[1], s.y);
        let (k0, bz, dz) = basis(self.resolution[2], s.z);
        // D = x̂ + Σ Bᵢ(s) Bⱼ(t) Bₖ(u) δᵢⱼₖ, since the rest lattice reproduces x̂ exactly.
        let mut offset = Vec3::ZERO;
        let mut grad = [Vec3::ZERO; 3];
        for c in 0..4 {
            for b in 0..4 {
                let row = i0 + nx * ((j0 + b) + ny * (k0 + c));
                let (wyz, dyz_y, dyz_z) = (by[b] * bz[c], dy[b] * bz[c], by[b] * dz[c]);
                for a in 0..4 {
                    let delta = self.offsets[row + a];
                    offset += delta * (bx[a] * wyz);
                    grad[0] += delta * (dx[a] * wyz);
                    grad[1] += delta * (bx[a] * dyz_y);
                    grad[2] += delta * (bx[a] * dyz_z);
                }
            }
        }
        Evaluation {
            position: p + offset,
            jacobian: Mat3::IDENTITY
                + Mat3::from_cols(grad[0] / size.x, grad[1] / size.y, grad[2] / size.z),
        }
    }

    fn support(&self) -> Support {
        if self.offsets.iter().all(|d| *d == Vec3::ZERO) {
            Support::Bounded(Aabb::empty())
        } else {
            Support::Bounded(Aabb::new(self.min, self.max))
        }
    }
}

impl Validate for Ffd {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        path.field("min").finite_vec(self.min)?;
        path.field("max").finite_vec(self.max)?;
        if !self.max.cmpgt(self.min).all() {
            return Err(path.field("max").error(format!(
                "every component must be greater than min {}, found {}",
                self.min, self.max
            )));
        }
        let resolution = path.field("resolution");
        for (axis, &n) in self.resolution.iter().enumerate() {
            if n < 4 {
                return Err(resolution.index(axis).error(format!(
                    "a cubic lattice needs at least 4 control points per axis, found {n}"
                )));
            }
        }
        // Three u32 factors fit in u128 (a u64 product overflows: found by fuzzing).
        let count: u128 = self.resolution.iter().map(|&n| u128::from(n)).product();
        if count > u128::from(MAX_POINTS) {
            return Err(resolution.error(format!(
                "at most {MAX_POINTS} control points are allowed, found {count}"
            )));
        }
        let [nx, ny, nz] = self.resolution;
        if self.offsets.len() as u128 != count {
            return Err(path.field("offsets").error(format!(
                "a {nx}×{ny}×{nz} lattice needs {count} control point offsets, found {}",
                self.offsets.len()
            )));
        }
        for k in 0..nz as usize {
            for j in 0..ny as usize {
                for i in 0..nx as usize {
                    let index = self.index(i, j, k);
                    let offset = self.offsets[index];
                    let field = path.field("offsets").index(index);
                    field.finite_vec(offset)?;
                    if offset != Vec3::ZERO && self.is_boundary(i, j, k) {
                        return Err(field.error(format!(
                            "control point ({i}, {j}, {k}) lies on the lattice boundary and must \
                             stay at rest, or space tears at the box faces; found offset {offset}"
                        )));
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deform::testing::{Rng, STEP, TOLERANCE, check_jacobian};

    /// A lattice with every interior control point moved at random.
    fn wobbly(resolution: [u32; 3], seed: u64, amount: f32) -> Ffd {
        let mut ffd = Ffd::at_rest(
            Vec3::new(-1.0, -0.5, -0.8),
            Vec3::new(1.2, 0.9, 1.0),
            resolution,
        );
        let mut rng = Rng::new(seed);
        let [nx, ny, nz] = resolution.map(|n| n as usize);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    if !ffd.is_boundary(i, j, k) {
                        let index = ffd.index(i, j, k);
                        ffd.offsets[index] = rng.cube(amount);
                    }
                }
            }
        }
        ffd
    }

    /// Cox–de Boor's recursion written out directly, in f64, as an independent reference.
    fn reference_basis(n: usize, i: usize, s: f64) -> f64 {
        let m = (n - 3) as f64;
        let knot = |k: usize| ((k as f64) - 3.0).clamp(0.0, m) / m;
        fn rec(knot: &dyn Fn(usize) -> f64, i: usize, d: usize, s: f64, last: bool) -> f64 {
            if d == 0 {
                let (a, b) = (knot(i), knot(i + 1));
                // Half-open spans, except the last non-empty one, which closes at s = 1.
                return if (a <= s && s < b) || (last && s == b && a < b && b == 1.0) {
                    1.0
                } else {
                    0.0
                };
            }
            let mut value = 0.0;
            let w1 = knot(i + d) - knot(i);
            if w1 > 0.0 {
                value += (s - knot(i)) / w1 * rec(knot, i, d - 1, s, last);
            }
            let w2 = knot(i + d + 1) - knot(i + 1);
            if w2 > 0.0 {
                value += (knot(i + d + 1) - s) / w2 * rec(knot, i + 1, d - 1, s, last);
            }
            value
        }
        rec(&knot, i, 3, s, true)
    }

    /// Points inside the box but not within the stencil's reach of its faces, where the map is only
    /// continuous, nor (for B-spline lattices) of a knot plane, where the third derivative jumps and
    /// the five-point stencil's error grows to `h² · jump`.
    fn smooth_points(ffd: &Ffd, seed: u64, count: usize) -> Vec<Vec3> {
        let mut rng = Rng::new(seed);
        let size = ffd.max - ffd.min;
        let mut points = Vec::new();
        while points.len() < count {
            let p = rng.vec(ffd.min, ffd.max);
            let s = (p - ffd.min) / size;
            let clear = (0..3).all(|a| {
                let spans = (ffd.resolution[a] - 3) as f32;
                let u = s[a] * spans;
                let margin = 2.5 * STEP / size[a] * spans;
                (u - u.round()).abs() > margin
            });
            if clear {
                points.push(p);
            }
        }
        points
    }

    #[test]
    fn rest_lattice_is_the_identity() {
        for resolution in [[4, 4, 4], [5, 7, 6]] {
            let ffd = Ffd::at_rest(Vec3::splat(-1.0), Vec3::new(2.0, 1.0, 0.5), resolution);
            let mut rng = Rng::new(9);
            for _ in 0..500 {
                let p = rng.cube(2.5);
                let e = ffd.eval(p);
                assert_eq!(e.position, p);
                assert_eq!(e.jacobian, Mat3::IDENTITY);
            }
        }
    }

    #[test]
    fn rest_points_reproduce_space() {
        // The rest lattice's control points, blended by the basis, give back the point.
        for resolution in [[4, 4, 4], [6, 5, 8]] {
            let ffd = Ffd::at_rest(Vec3::splat(-1.0), Vec3::new(2.0, 1.0, 0.5), resolution);
            let mut rng = Rng::new(10);
            for _ in 0..200 {
                let p = rng.vec(ffd.min, ffd.max);
                let s = (p - ffd.min) / (ffd.max - ffd.min);
                let (i0, bx, _) = basis(resolution[0], s.x);
                let (j0, by, _) = basis(resolution[1], s.y);
                let (k0, bz, _) = basis(resolution[2], s.z);
                let mut blended = Vec3::ZERO;
                for (c, wz) in bz.iter().enumerate() {
                    for (b, wy) in by.iter().enumerate() {
                        for (a, wx) in bx.iter().enumerate() {
                            blended += ffd.rest_point(i0 + a, j0 + b, k0 + c) * (wx * wy * wz);
                        }
                    }
                }
                assert!((blended - p).length() < 1e-5, "{blended} vs {p}");
            }
        }
    }

    #[test]
    fn moving_one_point_moves_space_by_the_bernstein_basis() {
        let mut ffd = Ffd::at_rest(Vec3::ZERO, Vec3::new(3.0, 2.0, 1.0), [4, 4, 4]);
        let delta = Vec3::new(0.2, -0.3, 0.15);
        let index = ffd.index(1, 2, 1);
        ffd.offsets[index] = delta;
        let bernstein = |i: i32, s: f64| {
            let binomial = [1.0, 3.0, 3.0, 1.0][i as usize];
            binomial * s.powi(i) * (1.0 - s).powi(3 - i)
        };
        let mut rng = Rng::new(11);
        for _ in 0..1000 {
            let p = rng.vec(ffd.min, ffd.max);
            let s = (p.as_dvec3() - ffd.min.as_dvec3()) / (ffd.max - ffd.min).as_dvec3();
            let weight = bernstein(1, s.x) * bernstein(2, s.y) * bernstein(1, s.z);
            let moved = (ffd.forward(p) - p).as_dvec3();
            let want = delta.as_dvec3() * weight;
            assert!((moved - want).length() < 1e-6, "{moved} vs {want} at {p}");
        }
        assert!(ffd.validate(&FieldPath::root()).is_ok());
    }

    #[test]
    fn b_spline_basis_matches_the_recursive_definition() {
        for n in [5u32, 6, 9] {
            let mut rng = Rng::new(u64::from(n));
            for step in 0..=400 {
                let s = if step == 400 {
                    1.0
                } else {
                    rng.range(0.0, 1.0)
                };
                let (first, values, _) = basis(n, s);
                for i in 0..n as usize {
                    let want = reference_basis(n as usize, i, f64::from(s));
                    let got = if (first..first + 4).contains(&i) {
                        values[i - first]
                    } else {
                        0.0
                    };
                    assert!(
                        (f64::from(got) - want).abs() < 1e-6,
                        "n = {n}, i = {i}, s = {s}: {got} vs {want}"
                    );
                }
            }
        }
    }

    #[test]
    fn jacobian_matches_central_differences() {
        for (resolution, seed) in [([4, 4, 4], 12), ([6, 5, 7], 13)] {
            let ffd = wobbly(resolution, seed, 0.15);
            check_jacobian(
                &format!("ffd {resolution:?}"),
                &ffd,
                smooth_points(&ffd, seed, 3000),
                STEP,
                TOLERANCE,
            );
        }
    }

    #[test]
    fn continuous_at_the_box_faces() {
        let ffd = wobbly([5, 6, 4], 14, 0.3);
        let mut rng = Rng::new(15);
        for _ in 0..500 {
            // A point on a random face, approached from inside.
            let mut p = rng.vec(ffd.min, ffd.max);
            let axis = (rng.range(0.0, 3.0) as usize).min(2);
            p[axis] = if rng.range(0.0, 1.0) < 0.5 {
                ffd.min[axis]
            } else {
                ffd.max[axis]
            };
            let moved = ffd.forward(p);
            assert!(
                (moved - p).length() < 1e-6,
                "face point {p} moved to {moved}"
            );
        }
    }

    #[test]
    fn validation_names_the_bad_field() {
        let mut short = Ffd::default();
        short.offsets.pop();
        let error = short
            .validate(&FieldPath::root().field("deformers").index(1))
            .unwrap_err();
        assert_eq!(error.path, "deformers[1].offsets");
        assert!(error.message.contains("needs 64"), "{}", error.message);

        let mut torn = Ffd::default();
        torn.offsets[0] = Vec3::X;
        assert_eq!(
            torn.validate(&FieldPath::root()).unwrap_err().path,
            "offsets[0]"
        );

        let mut nan = Ffd::default();
        let inner = nan.index(1, 1, 1);
        nan.offsets[inner] = Vec3::splat(f32::NAN);
        assert_eq!(
            nan.validate(&FieldPath::root()).unwrap_err().path,
            format!("offsets[{inner}]")
        );

        let coarse = Ffd::at_rest(Vec3::ZERO, Vec3::ONE, [4, 3, 4]);
        assert_eq!(
            coarse.validate(&FieldPath::root()).unwrap_err().path,
            "resolution[1]"
        );
        let flat = Ffd::at_rest(Vec3::ZERO, Vec3::new(1.0, 0.0, 1.0), [4, 4, 4]);
        assert_eq!(flat.validate(&FieldPath::root()).unwrap_err().path, "max");
    }

    #[test]
    fn a_resolution_whose_point_count_overflows_u64_is_refused_not_a_panic() {
        // Found by fuzzing: three u32 resolutions multiplied in u64 overflowed (a panic in
        // debug builds, a wrapped count in release).
        let huge = Ffd {
            resolution: [u32::MAX; 3],
            ..Ffd::default()
        };
        let error = huge.validate(&FieldPath::root()).unwrap_err();
        assert_eq!(error.path, "resolution");
        assert!(
            error.message.starts_with("at most 1000000 control points"),
            "{}",
            error.message
        );
    }
}
