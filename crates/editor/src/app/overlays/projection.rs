//! World points to viewport points, with the same pinhole model the tracers use
//! (`sinew_core::camera`), so painted overlays line up with the traced image.

use eframe::egui;
use glam::Vec3;
use sinew_core::camera::Camera;

/// Points closer to the eye than this (along the view) are clipped away.
const NEAR: f32 = 1e-3;

/// The viewport camera's frame and the rectangle its image fills.
#[derive(Debug, Clone, Copy)]
pub struct Projection {
    eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_half: f32,
    rect: egui::Rect,
}

impl Projection {
    /// The projection of `camera` (already fitted to the view) onto `rect`.
    pub fn new(camera: &Camera, rect: egui::Rect) -> Self {
        let forward = (camera.target - camera.eye).normalize();
        let right = forward.cross(camera.up).normalize();
        let up = right.cross(forward);
        Self {
            eye: camera.eye,
            forward,
            right,
            up,
            tan_half: (camera.fov_y.to_radians() * 0.5).tan(),
            rect,
        }
    }

    /// The point `p` in camera coordinates: (right, up, along the view).
    fn view(&self, p: Vec3) -> Vec3 {
        let v = p - self.eye;
        Vec3::new(v.dot(self.right), v.dot(self.up), v.dot(self.forward))
    }

    fn screen(&self, v: Vec3) -> egui::Pos2 {
        let aspect = self.rect.width() / self.rect.height().max(1.0);
        let x = v.x / (v.z * self.tan_half * aspect);
        let y = v.y / (v.z * self.tan_half);
        self.rect.center() + egui::vec2(x, -y) * (self.rect.size() * 0.5)
    }

    /// Where `p` appears, or `None` behind the eye.
    pub fn point(&self, p: Vec3) -> Option<egui::Pos2> {
        let v = self.view(p);
        (v.z > NEAR).then(|| self.screen(v))
    }

    /// The visible part of the segment from `a` to `b` (clipped at the near plane).
    pub fn segment(&self, a: Vec3, b: Vec3) -> Option<[egui::Pos2; 2]> {
        let (mut va, mut vb) = (self.view(a), self.view(b));
        if va.z <= NEAR && vb.z <= NEAR {
            return None;
        }
        if va.z <= NEAR {
            va = vb + (va - vb) * ((vb.z - NEAR) / (vb.z - va.z));
        } else if vb.z <= NEAR {
            vb = va + (vb - va) * ((va.z - NEAR) / (va.z - vb.z));
        }
        Some([self.screen(va), self.screen(vb)])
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
        let projection = Projection::new(&camera, rect);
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
