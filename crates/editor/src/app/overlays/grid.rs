//! The ground grid: lines every unit on the y = 0 plane (the camera's +Y is up), the X axis red
//! and the Z axis blue, composited into the image by the worker where the plane lies in front
//! of the traced surface, so the shape hides the grid behind it.

use sinew_core::camera::Camera;
use sinew_core::image::Render;

/// Grid lines fade out beyond this distance from the eye.
const FADE_DISTANCE: f32 = 40.0;
/// Lines fade out where a pixel covers more than this much of a unit square (moiré).
const FADE_FOOTPRINT: f32 = 0.3;

/// Blends the grid into `rgb` (sRGB bytes of `render`, row 0 at the top) seen through `camera`.
pub fn composite(rgb: &mut [u8], render: &Render, camera: &Camera) {
    let (w, h) = (render.width, render.height);
    if w == 0 || h == 0 {
        return;
    }
    let rays = camera.rays(w, h);
    let eye = rays.origin();
    let pixel_angle = rays.pixel_angle();
    for j in 0..h {
        for i in 0..w {
            let dir = rays.direction(i, j);
            let at = (j * w + i) as usize;
            if dir.y.abs() < 1e-6 {
                continue;
            }
            let t = -eye.y / dir.y;
            if !(t > 0.0 && t < render.depth[at] && t < FADE_DISTANCE) {
                continue;
            }
            let p = eye + dir * t;
            // A pixel's footprint on the plane, widened at grazing angles.
            let footprint = t * pixel_angle / dir.y.abs().sqrt();
            let fade = (1.0 - footprint / FADE_FOOTPRINT).clamp(0.0, 1.0)
                * (1.0 - t / FADE_DISTANCE).clamp(0.0, 1.0);
            if fade <= 0.0 {
                continue;
            }
            let cover = |d: f32| (1.0 - d / footprint).clamp(0.0, 1.0);
            let line = |v: f32| cover((v - v.round()).abs());
            let (colour, alpha) = if cover(p.z.abs() / 1.5) > 0.0 {
                ([220u8, 70, 70], cover(p.z.abs() / 1.5))
            } else if cover(p.x.abs() / 1.5) > 0.0 {
                ([70, 120, 230], cover(p.x.abs() / 1.5))
            } else {
                ([150, 150, 150], line(p.x).max(line(p.z)) * 0.6)
            };
            let a = alpha * fade;
            if a <= 0.0 {
                continue;
            }
            for (c, &l) in rgb[at * 3..at * 3 + 3].iter_mut().zip(&colour) {
                *c = (f32::from(*c) * (1.0 - a) + f32::from(l) * a).round() as u8;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn lines_show_on_the_ground_and_hide_behind_the_surface() {
        let camera = Camera {
            eye: Vec3::new(0.3, 2.0, 4.0),
            target: Vec3::new(0.3, 0.0, 0.0),
            up: Vec3::Y,
            fov_y: 40.0,
        };
        let (w, h) = (64, 64);
        let mut render = Render::new(w, h);
        let rgb0 = vec![0u8; (w * h * 3) as usize];
        let mut open = rgb0.clone();
        composite(&mut open, &render, &camera);
        assert_ne!(open, rgb0, "the grid shows on an empty view");
        // The lower half of the view sees the ground; a surface right in front of the eye hides
        // all of it.
        render.depth = vec![0.5; (w * h) as usize];
        let mut hidden = rgb0.clone();
        composite(&mut hidden, &render, &camera);
        assert_eq!(hidden, rgb0);
    }
}
