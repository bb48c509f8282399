//! The 3D cursor: where Add puts new brushes. Shift+right click places it on the surface under
//! the pointer (the same ray and hit as click-to-select); off the surface, or in a deformed
//! scene (picking follows straight rays only), it goes to the point under the pointer at the
//! cursor's current depth, as Blender does.

use super::projection::Projection;
use crate::app::brush_path::BrushPath;
use crate::app::pick::surface_point;
use eframe::egui;
use glam::Vec3;
use sinew_core::camera::Camera;
use sinew_core::scene::Scene;
use std::collections::BTreeSet;

/// Radius of the cursor's ring, in points.
const RING: f32 = 9.0;

/// Where Shift+right click at pixel `pixel` of a `size` view through `camera` puts the cursor
/// that is now at `current`.
pub fn place_cursor(
    scene: &Scene,
    hidden: &BTreeSet<BrushPath>,
    camera: &Camera,
    size: (u32, u32),
    pixel: (u32, u32),
    current: Vec3,
) -> Vec3 {
    if let Some(hit) = surface_point(scene, hidden, camera, size, pixel) {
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
    use sinew_core::brush::{Brush, Shape};

    #[test]
    fn the_cursor_lands_on_the_surface_or_keeps_its_depth() {
        let mut scene = Scene::default_scene();
        scene.deformers.clear();
        scene.brushes = vec![Brush::new(Shape::Sphere { radius: 1.0 })];
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 40.0,
        };
        let none = BTreeSet::new();
        let hit = place_cursor(&scene, &none, &camera, (101, 101), (50, 50), Vec3::ZERO);
        assert!((hit - Vec3::new(0.0, 0.0, 1.0)).length() < 0.01, "{hit}");
        let off = place_cursor(
            &scene,
            &none,
            &camera,
            (101, 101),
            (2, 50),
            Vec3::new(0.0, 0.0, 1.0),
        );
        assert!((off.z - 1.0).abs() < 1e-4 && off.x < -1.0, "{off}");
    }
}
