//! Axis-aligned bounding boxes, used to clip rays and (later) to place hulls and grids.

use glam::{Mat3, Vec3};

/// An axis-aligned box from `min` to `max`; infinite components mean unbounded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The box from `min` to `max`.
    pub fn new(min: Vec3, max: Vec3) -> Self {
        Self { min, max }
    }

    /// The box that contains everything.
    pub fn everything() -> Self {
        Self::new(Vec3::NEG_INFINITY, Vec3::INFINITY)
    }

    /// The box that contains nothing (the identity of [`Aabb::union`]).
    pub fn empty() -> Self {
        Self::new(Vec3::INFINITY, Vec3::NEG_INFINITY)
    }

    /// A cube of half-size `half` around `center`.
    pub fn around(center: Vec3, half: Vec3) -> Self {
        Self::new(center - half, center + half)
    }

    /// Whether the box holds no point.
    pub fn is_empty(&self) -> bool {
        self.min.cmpgt(self.max).any()
    }

    /// Whether every corner is finite.
    pub fn is_finite(&self) -> bool {
        self.min.is_finite() && self.max.is_finite()
    }

    /// The smallest box holding both.
    pub fn union(&self, other: &Self) -> Self {
        Self::new(self.min.min(other.min), self.max.max(other.max))
    }

    /// The overlap of both boxes (possibly empty).
    pub fn intersection(&self, other: &Self) -> Self {
        Self::new(self.min.max(other.min), self.max.min(other.max))
    }

    /// The box grown by `margin` on every side.
    pub fn expand(&self, margin: f32) -> Self {
        Self::new(
            self.min - Vec3::splat(margin),
            self.max + Vec3::splat(margin),
        )
    }

    /// Whether `p` lies inside or on the box.
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// Centre of a finite box.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Edge lengths of the box.
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// The box holding this one after `p ↦ rotation · (scale · p) + translation`.
    pub fn transformed(&self, rotation: Mat3, scale: f32, translation: Vec3) -> Self {
        if self.is_empty() {
            return *self;
        }
        if !self.is_finite() {
            return Self::everything();
        }
        let center = rotation * (self.center() * scale) + translation;
        let half = self.size() * 0.5 * scale;
        // Each world half-extent is the sum of |R_ij| times the local half-extents.
        let abs = Mat3::from_cols(
            rotation.x_axis.abs(),
            rotation.y_axis.abs(),
            rotation.z_axis.abs(),
        );
        Self::around(center, abs * half)
    }

    /// Distances `(t_near, t_far)` where the ray `origin + t · dir` is inside the box, if it is.
    pub fn ray_interval(&self, origin: Vec3, dir: Vec3) -> Option<(f32, f32)> {
        let inv = dir.recip();
        let t0 = (self.min - origin) * inv;
        let t1 = (self.max - origin) * inv;
        // NaN appears for 0 · inf on an axis the ray runs parallel to; treat as unbounded there.
        let lo = t0.min(t1);
        let hi = t0.max(t1);
        let lo = Vec3::select(lo.is_nan_mask(), Vec3::NEG_INFINITY, lo);
        let hi = Vec3::select(hi.is_nan_mask(), Vec3::INFINITY, hi);
        let near = lo.max_element().max(0.0);
        let far = hi.min_element();
        (near <= far).then_some((near, far))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_hits_unit_box_at_expected_distances() {
        let b = Aabb::around(Vec3::ZERO, Vec3::ONE);
        let (near, far) = b.ray_interval(Vec3::new(0.0, 0.0, -5.0), Vec3::Z).unwrap();
        assert!(
            (near - 4.0).abs() < 1e-6 && (far - 6.0).abs() < 1e-6,
            "{near} {far}"
        );
        assert!(b.ray_interval(Vec3::new(0.0, 3.0, -5.0), Vec3::Z).is_none());
    }

    #[test]
    fn rotated_box_contains_rotated_corners() {
        let b = Aabb::around(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0));
        let r = Mat3::from_euler(glam::EulerRot::XYZ, 0.3, 0.7, -1.1);
        let t = b.transformed(r, 2.0, Vec3::X);
        for i in 0..8 {
            let c = Vec3::new(
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -2.0 } else { 2.0 },
                if i & 4 == 0 { -3.0 } else { 3.0 },
            );
            assert!(t.expand(1e-4).contains(r * (c * 2.0) + Vec3::X));
        }
    }
}
