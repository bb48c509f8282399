//! The 3D cursor: where Add puts new brushes. Shift+right click places it on the surface under
//! the pointer (the same pick as click-to-select, along the curved ray in a deformed view); off
//! the surface it goes to the point under the pointer at the cursor's current depth, as Blender
//! does.

use super::projection::Projection;
use eframe::egui;
use glam::Vec3;
use sinew_core::camera::Camera;

/// Radius of the cursor's ring, in points.
const RING: f32 = 9.0;

/// Where Shift+right click at pixel `pixel` of a `size` view through `camera` puts the cursor
/// that is now at `current`, given the surface point the pick found there (`None`: background).
pub fn place_cursor(
    hit: Option<Vec3>,
    camera: &Camera,
    size: (u32, u32),
    pixel: (u32, u32),
    current: Vec3,
) -> Vec3 {
    if let Some(hit) = hit {
        return hit;
    }
    // The view-facing plane through the current cursor.
    let rays = camera.rays(size.0, size.1);
    let dir = rays.direction(pixel.0, pixel.1);
    let [forward, ..] = camera.frame();
    let depth = (current - camera.eye).dot(forward).max(0.1);
    camera.eye + dir * (depth / dir.dot(forward).max(1e-3))
}

/// Paints the cursor at `at`: a red and white ring with a cross, Blender's look.
pub fn paint(painter: &egui::Painter, projection: &Projection, at: Vec3) {
    let Some(centre) = projection.point(at) else {
        return;
    };
    let segments = 16;
    for k in 0..segments {
        let angle = |k: usize| std::f32::consts::TAU * k as f32 / segments as f32;
        let p = |a: f32| centre + RING * egui::vec2(a.cos(), a.sin());
        let colour = if k % 2 == 0 {
            egui::Color32::from_rgb(230, 40, 40)
        } else {
            egui::Color32::WHITE
        };
        painter.line_segment(
            [p(angle(k)), p(angle(k + 1))],
            egui::Stroke::new(1.5, colour),
        );
    }
    let stroke = egui::Stroke::new(1.0, egui::Color32::from_gray(20));
    for d in [egui::vec2(1.0, 0.0), egui::vec2(0.0, 1.0)] {
        painter.line_segment(
            [centre + d * (RING - 4.0), centre + d * (RING + 5.0)],
            stroke,
        );
        painter.line_segment(
            [centre - d * (RING - 4.0), centre - d * (RING + 5.0)],
            stroke,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cursor_lands_on_the_surface_or_keeps_its_depth() {
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 40.0,
        };
        let surface = Vec3::new(0.0, 0.0, 1.0);
        let hit = place_cursor(Some(surface), &camera, (101, 101), (50, 50), Vec3::ZERO);
        assert_eq!(hit, surface);
        // On the background it keeps its depth: the view plane through it, under the pointer.
        let off = place_cursor(None, &camera, (101, 101), (2, 50), surface);
        assert!((off.z - 1.0).abs() < 1e-4 && off.x < -1.0, "{off}");
    }
}
