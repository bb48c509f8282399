//! Distance functions of the primitives, each in the primitive's own frame.
//!
//! One function per primitive, shared by the interpreter and the tests that check it, so the math
//! exists once on the CPU (the WGSL kernels mirror it under a parity test).

use glam::{Vec2, Vec3};

/// Signed distance to a ball of radius `r` at the origin.
#[inline]
pub fn sphere_distance(p: Vec3, r: f32) -> f32 {
    p.length() - r
}

/// Signed distance to the box from −`h` to `h`.
#[inline]
pub fn box_distance(p: Vec3, h: Vec3) -> f32 {
    let q = p.abs() - h;
    q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
}

/// Signed distance to the box of half size `h` whose edges are rounded by `r`.
#[inline]
pub fn rounded_box_distance(p: Vec3, h: Vec3, r: f32) -> f32 {
    box_distance(p, h - Vec3::splat(r)) - r
}

/// Signed distance to the capsule of radius `r` around segment `a`–`b`.
#[inline]
pub fn capsule_distance(p: Vec3, a: Vec3, b: Vec3, r: f32) -> f32 {
    let pa = p - a;
    let ba = b - a;
    let len2 = ba.length_squared();
    let h = if len2 > 0.0 {
        (pa.dot(ba) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (pa - ba * h).length() - r
}

/// Signed distance to the capped cylinder of radius `r` along Y from −`h` to `h`.
#[inline]
pub fn cylinder_distance(p: Vec3, r: f32, h: f32) -> f32 {
    let d = Vec2::new(Vec2::new(p.x, p.z).length() - r, p.y.abs() - h);
    d.max_element().min(0.0) + d.max(Vec2::ZERO).length()
}

/// Signed distance to the capped cone along Y from −`h` (radius `r1`) to `h` (radius `r2`).
#[inline]
pub fn cone_distance(p: Vec3, r1: f32, r2: f32, h: f32) -> f32 {
    // In the (radial, height) half-plane the cone is a trapezoid; the distance is the smaller of
    // the distances to its caps (`to_cap`) and to its slanted side (`to_side`).
    let q = Vec2::new(Vec2::new(p.x, p.z).length(), p.y);
    let cap_radius = if q.y < 0.0 { r1 } else { r2 };
    let to_cap = Vec2::new(q.x - q.x.min(cap_radius), q.y.abs() - h);
    let top = Vec2::new(r2, h);
    let side = Vec2::new(r2 - r1, 2.0 * h);
    let s = ((top - q).dot(side) / side.length_squared()).clamp(0.0, 1.0);
    let to_side = q - top + side * s;
    let inside = to_side.x < 0.0 && to_cap.y < 0.0;
    let d = to_cap.length_squared().min(to_side.length_squared()).sqrt();
    if inside { -d } else { d }
}

/// Signed distance to the torus in the XZ plane with ring radius `major` and tube radius `minor`.
#[inline]
pub fn torus_distance(p: Vec3, major: f32, minor: f32) -> f32 {
    Vec2::new(Vec2::new(p.x, p.z).length() - major, p.y).length() - minor
}

/// A 1-Lipschitz signed bound for the ellipsoid with semi-axes `radii`.
///
/// `(|p / radii| − 1) · min(radii)`: zero on the surface, and its gradient has length at most 1
/// because ∇|p / radii| has length at most 1 / min(radii).
#[inline]
pub fn ellipsoid_distance(p: Vec3, radii: Vec3) -> f32 {
    ((p / radii).length() - 1.0) * radii.min_element()
}
