//! Rigid placement of a brush: rotation, uniform scale, translation.

use crate::validate::{FieldPath, Validate, ValidationError};
use glam::{Mat3, Vec3};
use serde::{Deserialize, Serialize};

/// Places a brush: a point `p` of the brush's own frame lands at `R · (scale · p) + translation`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(default)]
pub struct Transform {
    /// Position of the brush's origin in its parent's frame.
    pub translation: Vec3,
    /// Rotation as Euler angles in degrees, applied about x, then y, then z (extrinsic XYZ).
    pub rotation: Vec3,
    /// Uniform scale; must be positive.
    pub scale: f32,
}

impl Default for Transform {
    fn default() -> Self {
        Self {
            translation: Vec3::ZERO,
            rotation: Vec3::ZERO,
            scale: 1.0,
        }
    }
}

impl Transform {
    /// The rotation matrix `parent_from_local` (no scale).
    pub fn rotation_matrix(&self) -> Mat3 {
        let r = self.rotation * (std::f32::consts::PI / 180.0);
        // Extrinsic x, then y, then z: R = Rz · Ry · Rx.
        Mat3::from_rotation_z(r.z) * Mat3::from_rotation_y(r.y) * Mat3::from_rotation_x(r.x)
    }
}

impl Validate for Transform {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        path.field("translation").finite_vec(self.translation)?;
        path.field("rotation").finite_vec(self.rotation)?;
        path.field("scale").positive(self.scale)?;
        Ok(())
    }
}
