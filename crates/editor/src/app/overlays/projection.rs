//! World points to viewport points for the painted overlays: the transform gizmo's
//! [`View`] (the render worker's pinhole, so overlays line up with the traced image), with
//! segments clipped at the near plane.

use crate::app::transform::math::View;
use eframe::egui;
use glam::{Vec2, Vec3};
use sinew_core::camera::Camera;

/// Points closer to the eye than this (along the view) are clipped away.
const NEAR: f32 = 1e-3;

/// The viewport camera's projection onto the rectangle its image fills.
#[derive(Debug, Clone, Copy)]
pub struct Projection {
    view: View,
    eye: Vec3,
}

impl Projection {
    /// The projection of `camera` (already fitted to the view), traced at `pixels`, onto
    /// `rect`.
    pub fn new(camera: &Camera, pixels: [u32; 2], rect: egui::Rect) -> Self {
        let view = View::new(
            camera,
            pixels,
            Vec2::new(rect.min.x, rect.min.y),
            Vec2::new(rect.width(), rect.height()),
        );
        Self {
            view,
            eye: camera.eye,
        }
    }

    fn depth(&self, p: Vec3) -> f32 {
        (p - self.eye).dot(self.view.forward())
    }

    /// Where `p` appears, or `None` behind the eye.
    pub fn point(&self, p: Vec3) -> Option<egui::Pos2> {
        if self.depth(p) <= NEAR {
            return None;
        }
        self.view.project(p).map(|v| egui::pos2(v.x, v.y))
    }

    /// The visible part of the segment from `a` to `b` (clipped at the near plane).
    pub fn segment(&self, a: Vec3, b: Vec3) -> Option<[egui::Pos2; 2]> {
        let (da, db) = (self.depth(a) - 2.0 * NEAR, self.depth(b) - 2.0 * NEAR);
        if da <= 0.0 && db <= 0.0 {
            return None;
        }
        let cut = |inside: Vec3, outside: Vec3, di: f32, d_o: f32| {
            inside + (outside - inside) * (di / (di - d_o))
        };
        let (a, b) = match (da > 0.0, db > 0.0) {
            (true, true) => (a, b),
            (false, _) => (cut(b, a, db, da), b),
            (_, false) => (a, cut(a, b, da, db)),
        };
        Some([self.point(a)?, self.point(b)?])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_land_where_the_tracer_sends_their_pixel_ray() {
        let camera = Camera {
            eye: Vec3::new(0.5, 1.0, 5.0),
            target: Vec3::new(0.0, 0.2, 0.0),
            up: Vec3::Y,
            fov_y: 40.0,
        };
        let (w, h) = (200u32, 100u32);
        let rect = egui::Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(200.0, 100.0));
        let projection = Projection::new(&camera, [w, h], rect);
        let rays = camera.rays(w, h);
        for (i, j) in [(0, 0), (37, 81), (199, 99), (100, 50)] {
            let p = rays.origin() + rays.direction(i, j) * 3.7;
            let at = projection.point(p).unwrap();
            let centre = rect.min + egui::vec2(i as f32 + 0.5, j as f32 + 0.5);
            assert!(
                (at - centre).length() < 1e-3,
                "pixel ({i}, {j}): {at:?} vs {centre:?}"
            );
        }
        let behind = camera.eye + (camera.eye - camera.target);
        assert!(projection.point(behind).is_none());
        let [a, _] = projection.segment(behind, camera.target).unwrap();
        assert!(
            a.x.is_finite() && a.y.is_finite(),
            "clipped at the near plane"
        );
    }
}
