//! Pinhole camera: view math with no UI dependency.
//!
//! Right-handed, +Y up. The ray of pixel (i, j) passes through the pixel centre (i + 0.5, j + 0.5),
//! row 0 at the top of the image; directions are unit length, so t is distance from `eye`.

use crate::validate::{FieldPath, Validate, ValidationError};
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// A pinhole camera looking from `eye` at `target`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Position of the pinhole.
    pub eye: Vec3,
    /// Point the camera looks at (the image centre).
    pub target: Vec3,
    /// Approximate up direction; it need not be orthogonal to the view direction.
    #[serde(default = "default_up")]
    pub up: Vec3,
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov_y: f32,
}

fn default_up() -> Vec3 {
    Vec3::Y
}

fn default_fov() -> f32 {
    40.0
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            eye: Vec3::new(0.0, 1.0, 6.0),
            target: Vec3::ZERO,
            up: default_up(),
            fov_y: default_fov(),
        }
    }
}

/// The camera's orthonormal frame and image-plane scale for one image size.
#[derive(Debug, Clone, Copy)]
pub struct CameraRays {
    eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    /// tan(fov_y / 2).
    tan_half: f32,
    aspect: f32,
    width: u32,
    height: u32,
}

impl Camera {
    /// The camera's orthonormal frame `[forward, right, up]`: forward towards the target,
    /// right = forward × up, and the true up = right × forward. Every projection of this camera
    /// (the tracers' rays, the GPU's raster transform, the editor's overlays) starts from it.
    pub fn frame(&self) -> [Vec3; 3] {
        let forward = (self.target - self.eye).normalize();
        let right = forward.cross(self.up).normalize();
        let up = right.cross(forward);
        [forward, right, up]
    }

    /// tan(fov_y / 2): the half-height of the image plane at distance 1.
    pub fn tan_half_fov(&self) -> f32 {
        (self.fov_y.to_radians() * 0.5).tan()
    }

    /// Ray generator for an image of `width` × `height` pixels.
    pub fn rays(&self, width: u32, height: u32) -> CameraRays {
        let [forward, right, up] = self.frame();
        CameraRays {
            eye: self.eye,
            forward,
            right,
            up,
            tan_half: self.tan_half_fov(),
            aspect: width as f32 / height as f32,
            width,
            height,
        }
    }
}

impl CameraRays {
    /// Origin of every ray.
    pub fn origin(&self) -> Vec3 {
        self.eye
    }

    /// Unit direction of the ray through the centre of pixel (i, j), row 0 at the top.
    pub fn direction(&self, i: u32, j: u32) -> Vec3 {
        let x = ((i as f32 + 0.5) / self.width as f32 * 2.0 - 1.0) * self.tan_half * self.aspect;
        let y = (1.0 - (j as f32 + 0.5) / self.height as f32 * 2.0) * self.tan_half;
        (self.forward + self.right * x + self.up * y).normalize()
    }

    /// Angle (radians, small-angle) one pixel subtends at the image centre: the footprint of a
    /// pixel at distance t is about `t · pixel_angle()`.
    pub fn pixel_angle(&self) -> f32 {
        2.0 * self.tan_half / self.height as f32
    }
}

impl Validate for Camera {
    fn validate(&self, path: &FieldPath) -> Result<(), ValidationError> {
        path.field("eye").finite_vec(self.eye)?;
        path.field("target").finite_vec(self.target)?;
        path.field("up").nonzero_vec(self.up)?;
        let fov = path.field("fov_y");
        fov.finite(self.fov_y)?;
        if !(self.fov_y > 0.0 && self.fov_y < 180.0) {
            return Err(fov.error(format!(
                "must be between 0 and 180 degrees, found {}",
                self.fov_y
            )));
        }
        let view = self.target - self.eye;
        if view.length() < 1e-6 {
            return Err(path.field("target").error("must differ from eye"));
        }
        if view.normalize().cross(self.up.normalize()).length() < 1e-4 {
            return Err(path
                .field("up")
                .error("must not be parallel to the view direction"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_pixel_looks_at_target_and_rows_go_down() {
        let cam = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 90.0,
        };
        let rays = cam.rays(3, 3);
        assert!((rays.direction(1, 1) - Vec3::NEG_Z).length() < 1e-6);
        assert!(rays.direction(1, 0).y > 0.0, "row 0 is the top");
        assert!(rays.direction(2, 1).x > 0.0, "column 2 is to the right");
        assert!((rays.direction(0, 0).length() - 1.0).abs() < 1e-6);
    }
}
