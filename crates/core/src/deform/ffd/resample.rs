//! A lattice's offsets carried onto another resolution over the same box, so that a change of
//! resolution does not make the shape jump.
//!
//! The old lattice's displacement field u(p) = D(p) − p is sampled at the new lattice's rest
//! points (the Greville abscissae, a tensor grid) and the new offsets are the ones whose field
//! interpolates those samples. The new lattice is a tensor product of one-dimensional splines, so
//! the interpolation is solved axis by axis with one small matrix per axis (the collocation
//! matrix of the interior points; the boundary stays at rest, where the old field is zero too).
//!
//! When the old field lies in the new lattice's spline space the map is unchanged up to rounding:
//! from a 4-point (Bernstein) lattice to any finer one, since the clamped cubic splines hold every
//! cubic, and whenever the new lattice's spans subdivide the old ones (n − 3 divides n′ − 3).
//! Otherwise (a coarser lattice, or spans that do not nest) the new map equals the old at the new
//! rest points and is the nearest cubic spline through them elsewhere; the tests measure how far.

use super::{Ffd, MAX_POINTS, basis, greville};
use crate::deform::Deform;
use glam::{DVec3, Vec3};

/// The inverse of the collocation matrix of the interior points of an `n`-point axis: row r,
/// column c is basis function c at the rest point r, for r and c in `1..n − 1`.
fn interior_inverse(n: u32) -> Vec<Vec<f64>> {
    let size = n as usize - 2;
    // Gauss–Jordan on [A | I] with partial pivoting (A is at most a few dozen square).
    let mut rows: Vec<Vec<f64>> = (0..size)
        .map(|r| {
            let mut row = vec![0.0; 2 * size];
            let (first, values, _) = basis(n, greville(r + 1, n));
            for (a, v) in values.iter().enumerate() {
                let c = first + a;
                if (1..=size).contains(&c) {
                    row[c - 1] = f64::from(*v);
                }
            }
            row[size + r] = 1.0;
            row
        })
        .collect();
    for col in 0..size {
        let pivot = (col..size)
            .max_by(|&a, &b| rows[a][col].abs().total_cmp(&rows[b][col].abs()))
            .expect("a column to pivot on");
        rows.swap(col, pivot);
        let p = rows[col][col];
        rows[col].iter_mut().for_each(|v| *v /= p);
        let pivot_row = rows[col].clone();
        for (r, row) in rows.iter_mut().enumerate() {
            let f = row[col];
            if r != col && f != 0.0 {
                row.iter_mut()
                    .zip(&pivot_row)
                    .for_each(|(v, p)| *v -= f * p);
            }
        }
    }
    rows.into_iter().map(|row| row[size..].to_vec()).collect()
}

impl Ffd {
    /// This lattice at `resolution` over the same box, its offsets chosen so that its
    /// displacement equals this one's at every new rest point (see the module's note for when the
    /// map is unchanged everywhere); boundary points stay at rest. A resolution the loader
    /// refuses, or a lattice whose offsets do not match its resolution, gives the new lattice at
    /// rest (for the loader to judge).
    pub fn resampled(&self, resolution: [u32; 3]) -> Ffd {
        let mut out = Ffd::at_rest(self.min, self.max, resolution);
        out.id = self.id;
        let count: u128 = resolution.iter().map(|&n| u128::from(n)).product();
        let old: usize = self.resolution.iter().map(|&n| n as usize).product();
        let usable = resolution.iter().chain(&self.resolution).all(|&n| n >= 4)
            && count <= u128::from(MAX_POINTS)
            && self.offsets.len() == old
            && self.max.cmpgt(self.min).all();
        if !usable {
            return out;
        }
        let [nx, ny, nz] = resolution.map(|n| n as usize);
        // The old field at the new rest points, x fastest as the offsets are.
        let mut values: Vec<DVec3> = Vec::with_capacity(nx * ny * nz);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let p = out.rest_point(i, j, k);
                    values.push((self.eval(p).position - p).as_dvec3());
                }
            }
        }
        let strides = [1, nx, nx * ny];
        for axis in 0..3 {
            let n = resolution[axis] as usize;
            let inverse = interior_inverse(resolution[axis]);
            let stride = strides[axis];
            // Every line of points along `axis`: the starts are the points whose coordinate on
            // it is 0.
            for start in (0..values.len()).filter(|s| (s / stride) % n == 0) {
                let line: Vec<DVec3> = (1..n - 1).map(|r| values[start + r * stride]).collect();
                for (r, row) in inverse.iter().enumerate() {
                    let solved = row.iter().zip(&line).map(|(w, v)| *v * *w).sum();
                    values[start + (r + 1) * stride] = solved;
                }
                values[start] = DVec3::ZERO;
                values[start + (n - 1) * stride] = DVec3::ZERO;
            }
        }
        for (offset, v) in out.offsets.iter_mut().zip(values) {
            *offset = v.as_vec3();
        }
        // Exactly at rest where the format requires it (the solve leaves the faces at zero).
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    if out.is_boundary(i, j, k) {
                        let index = out.index(i, j, k);
                        out.offsets[index] = Vec3::ZERO;
                    }
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deform::testing::Rng;
    use crate::validate::{FieldPath, Validate};

    /// A lattice with every interior point moved at random by up to `amount` per axis, over a
    /// box about 2 units across.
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

    /// The largest |D_a(p) − D_b(p)| over 2000 random points inside the box.
    fn largest_change(a: &Ffd, b: &Ffd) -> f32 {
        let mut rng = Rng::new(7);
        (0..2000)
            .map(|_| {
                let p = rng.vec(a.min, a.max);
                (a.eval(p).position - b.eval(p).position).length()
            })
            .fold(0.0, f32::max)
    }

    /// Rounding bound for a map that should not change: f32 sums of 64 terms of about 0.3
    /// units and the f64 solve rounded back to f32, a few ulps of the 2-unit box.
    const UNCHANGED: f32 = 2e-6;

    #[test]
    fn refining_a_lattice_keeps_the_map_up_to_rounding() {
        let bernstein = wobbly([4, 4, 4], 1, 0.3);
        // From 4 to any finer lattice, and between nested spans (5 → 7: 2 spans into 4).
        for (from, to) in [
            (bernstein.clone(), [5, 6, 9]),
            (bernstein, [7, 7, 7]),
            (wobbly([5, 5, 5], 2, 0.3), [7, 7, 7]),
        ] {
            let out = from.resampled(to);
            out.validate(&FieldPath::root()).unwrap();
            let change = largest_change(&from, &out);
            assert!(
                change < UNCHANGED,
                "{:?} → {to:?}: moved by {change}",
                from.resolution
            );
        }
    }

    #[test]
    fn the_same_resolution_gives_the_same_offsets() {
        let ffd = wobbly([6, 5, 4], 3, 0.3);
        let out = ffd.resampled(ffd.resolution);
        for (a, b) in ffd.offsets.iter().zip(&out.offsets) {
            assert!((*a - *b).length() < UNCHANGED, "{a} vs {b}");
        }
        assert_eq!(out.id, ffd.id);
    }

    /// A coarser lattice (or spans that do not nest) cannot hold the old field: it matches at
    /// its own rest points and is near it elsewhere. Measured over 2000 points, with the largest
    /// offset L: every interior point of a 6³ lattice moved at random (the hardest field, noise
    /// from point to point) to 4³, 0.123 units with L = 0.46 (27 % of L); one interior point of a
    /// 7³ lattice lifted by 0.3 (a typical edit) to 5³, 0.036 units (12 % of L). Each is held
    /// to its measure and a third.
    #[test]
    fn a_coarser_lattice_matches_at_its_rest_points_and_stays_near_elsewhere() {
        let mut one = Ffd::at_rest(Vec3::splat(-1.0), Vec3::splat(1.0), [7, 7, 7]);
        let lifted = one.index(3, 2, 4);
        one.offsets[lifted] = Vec3::new(0.0, 0.3, 0.0);
        for (fine, to, measured) in [
            (wobbly([6, 6, 6], 4, 0.3), [4, 4, 4], 0.27),
            (one, [5, 5, 5], 0.122),
        ] {
            let coarse = fine.resampled(to);
            coarse.validate(&FieldPath::root()).unwrap();
            let [nx, ny, nz] = to.map(|n| n as usize);
            for k in 0..nz {
                for j in 0..ny {
                    for i in 0..nx {
                        let p = coarse.rest_point(i, j, k);
                        let d = (fine.eval(p).position - coarse.eval(p).position).length();
                        assert!(d < 1e-5, "at rest point ({i}, {j}, {k}): {d}");
                    }
                }
            }
            let largest = fine.offsets.iter().map(|o| o.length()).fold(0.0, f32::max);
            let change = largest_change(&fine, &coarse);
            assert!(
                change < measured * 4.0 / 3.0 * largest,
                "moved by {change} of {largest}"
            );
            assert!(change > UNCHANGED, "a coarser lattice cannot be exact here");
        }
    }

    #[test]
    fn a_refused_resolution_gives_the_lattice_at_rest() {
        let ffd = wobbly([5, 5, 5], 5, 0.3);
        let out = ffd.resampled([3, 5, 5]);
        assert_eq!(out.resolution, [3, 5, 5]);
        assert!(out.offsets.iter().all(|o| *o == Vec3::ZERO));
    }
}
