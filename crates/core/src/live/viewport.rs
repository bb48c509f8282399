//! What a view asks for, apart from the scene it draws.

use crate::camera::Camera;
use crate::scene::Scene;
use crate::trace::method::Method;

/// How finely a view is drawn: every `downscale`-th pixel along each axis (1: full resolution).
/// An editor draws a coarse frame first after an edit and refines while the view is still.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Quality {
    /// Pixels of the view per traced pixel along each axis; at least 1.
    pub downscale: u32,
}

impl Quality {
    /// Every pixel traced.
    pub const FULL: Self = Self { downscale: 1 };

    /// One traced pixel per `downscale` × `downscale` block.
    pub fn preview(downscale: u32) -> Self {
        Self {
            downscale: downscale.max(1),
        }
    }
}

/// A camera, an image size, a method and a quality: everything a frame needs beyond the scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viewport {
    /// Where the view looks from and to.
    pub camera: Camera,
    /// Width of the view in pixels.
    pub width: u32,
    /// Height of the view in pixels.
    pub height: u32,
    /// How rays are traced.
    pub method: Method,
    /// How finely.
    pub quality: Quality,
}

impl Viewport {
    /// The view a scene file describes: its camera and image size, at full quality.
    pub fn of_scene(scene: &Scene, method: Method) -> Self {
        Self {
            camera: scene.camera,
            width: scene.render.width,
            height: scene.render.height,
            method,
            quality: Quality::FULL,
        }
    }

    /// The size actually traced: the view's size divided by the quality's downscale, rounded up,
    /// and at least one pixel.
    pub fn traced_size(&self) -> (u32, u32) {
        let d = self.quality.downscale.max(1);
        (
            self.width.div_ceil(d).max(1),
            self.height.div_ceil(d).max(1),
        )
    }
}
