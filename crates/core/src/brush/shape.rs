//! Primitive shapes and their parameters, each in the brush's own frame.

use super::Brush;
use crate::bounds::Aabb;
use crate::validate::{FieldPath, Validate, ValidationError};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// What a brush is. Axis-symmetric shapes (cylinder, cone, torus) use +Y as their axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Shape {
    /// Ball of `radius` around the origin. Exact distance.
    Sphere {
        /// Radius.
        radius: f32,
    },
    /// Box from −`half_size` to `half_size`. Exact distance.
    Box {
        /// Half the edge lengths.
        half_size: Vec3,
    },
    /// Box with its edges rounded by `radius` (outer size stays `half_size`). Exact distance.
    RoundedBox {
        /// Half the edge lengths, rounding included.
        half_size: Vec3,
        /// Edge rounding radius, at most the smallest half size.
        radius: f32,
    },
    /// All points within `radius` of the segment from `a` to `b`. Exact distance.
    Capsule {
        /// First end of the segment.
        a: Vec3,
        /// Second end of the segment.
        b: Vec3,
        /// Radius around the segment.
        radius: f32,
    },
    /// Capped cylinder along Y from −`half_height` to `half_height`. Exact distance.
    Cylinder {
        /// Radius.
        radius: f32,
        /// Half the height.
        half_height: f32,
    },
    /// Capped cone along Y from −`half_height` (radius `radius_bottom`) to `half_height`
    /// (radius `radius_top`). Exact distance.
    Cone {
        /// Radius at the bottom cap.
        radius_bottom: f32,
        /// Radius at the top cap (0 for a pointed cone).
        radius_top: f32,
        /// Half the height.
        half_height: f32,
    },
    /// Ring in the XZ plane. Exact distance while `minor_radius < major_radius`. A spindle or
    /// horn torus (`minor_radius ≥ major_radius`, the tube reaching the axis) is allowed: its
    /// field is exact outside and a 1-Lipschitz bound inside, shallower than the true depth where
    /// the tube overlaps itself.
    Torus {
        /// Distance from the centre to the middle of the tube.
        major_radius: f32,
        /// Radius of the tube.
        minor_radius: f32,
    },
    /// Axis-aligned ellipsoid. Not exact: a 1-Lipschitz bound that underestimates far along the
    /// long axes by up to the ratio of the largest to the smallest radius.
    Ellipsoid {
        /// Semi-axes along x, y, z.
        radii: Vec3,
    },
    /// The half-space y ≤ 0 of the brush frame (rotate the brush to tilt it). Exact distance.
    Plane,
    /// A nested list of brushes, joined among themselves first, then treated as one shape.
    Group {
        /// The brushes of the group, joined in order.
        brushes: Vec<Brush>,
    },
}

impl Shape {
    /// Bounds of the primitive in its own frame; `None` for groups (bounded by their children).
    pub fn local_bounds(&self) -> Option<Aabb> {
        let b = match *self {
            Shape::Sphere { radius } => Aabb::around(Vec3::ZERO, Vec3::splat(radius)),
            Shape::Box { half_size } | Shape::RoundedBox { half_size, .. } => {
                Aabb::around(Vec3::ZERO, half_size)
            }
            Shape::Capsule { a, b, radius } => Aabb::new(a.min(b), a.max(b)).expand(radius),
            Shape::Cylinder {
                radius,
                half_height,
            } => Aabb::around(Vec3::ZERO, Vec3::new(radius, half_height, radius)),
            Shape::Cone {
                radius_bottom,
                radius_top,
                half_height,
            } => {
                let r = radius_bottom.max(radius_top);
                Aabb::around(Vec3::ZERO, Vec3::new(r, half_height, r))
            }
            Shape::Torus {
                major_radius,
                minor_radius,
            } => {
                let r = major_radius + minor_radius;
                Aabb::around(Vec3::ZERO, Vec3::new(r, minor_radius, r))
            }
            Shape::Ellipsoid { radii } => Aabb::around(Vec3::ZERO, radii),
            Shape::Plane => Aabb::new(
                Vec3::NEG_INFINITY,
                Vec3::new(f32::INFINITY, 0.0, f32::INFINITY),
            ),
            Shape::Group { .. } => return None,
        };
        Some(b)
    }
}

impl Validate for Shape {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        match self {
            Shape::Sphere { radius } => path.field("radius").positive(*radius),
            Shape::Box { half_size } => path.field("half_size").positive_vec(*half_size),
            Shape::RoundedBox { half_size, radius } => {
                path.field("half_size").positive_vec(*half_size)?;
                let r = path.field("radius");
                r.non_negative(*radius)?;
                if *radius > half_size.min_element() {
                    return Err(r.error(format!(
                        "must not exceed the smallest half size {}, found {radius}",
                        half_size.min_element()
                    )));
                }
                Ok(())
            }
            Shape::Capsule { a, b, radius } => {
                path.field("a").finite_vec(*a)?;
                path.field("b").finite_vec(*b)?;
                path.field("radius").positive(*radius)
            }
            Shape::Cylinder {
                radius,
                half_height,
            } => {
                path.field("radius").positive(*radius)?;
                path.field("half_height").positive(*half_height)
            }
            Shape::Cone {
                radius_bottom,
                radius_top,
                half_height,
            } => {
                path.field("radius_bottom").non_negative(*radius_bottom)?;
                path.field("radius_top").non_negative(*radius_top)?;
                path.field("half_height").positive(*half_height)?;
                if radius_bottom.max(*radius_top) <= 0.0 {
                    return Err(path.error(
                        "at least one of radius_bottom and radius_top must be greater than 0",
                    ));
                }
                Ok(())
            }
            Shape::Torus {
                major_radius,
                minor_radius,
            } => {
                path.field("major_radius").positive(*major_radius)?;
                path.field("minor_radius").positive(*minor_radius)
            }
            Shape::Ellipsoid { radii } => path.field("radii").positive_vec(*radii),
            Shape::Plane => Ok(()),
            Shape::Group { brushes } => {
                let list = path.field("brushes");
                if brushes.is_empty() {
                    return Err(list.error("a group needs at least one brush"));
                }
                for (i, brush) in brushes.iter().enumerate() {
                    brush.validate(&list.index(i))?;
                }
                Ok(())
            }
        }
    }
}
