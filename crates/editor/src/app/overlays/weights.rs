//! The weights view: the surface coloured by one bone's skinning weight, from 0 to 1 with the
//! heatmap's colour map and the image's shading kept as brightness, and its legend.
//!
//! Each hit pixel's weight is the weight field's own value ([`WeightField::weights`], the
//! trilinear sampling the skin deforms with) at the pixel's undeformed point: the straight ray's
//! hit in an undeformed view, else its Newton inverse through the drawn deformer stack.

use super::{legend_frame, legend_text};
use eframe::egui;
use glam::Vec3;
use sinew_core::camera::Camera;
use sinew_core::deform::{DeformerStack, GridWeights, NewtonOptions, WeightField, invert};
use sinew_core::image::Render;
use sinew_core::image::heatmap::colormap;
use std::sync::Arc;

/// Height of the legend's colour bar, in points.
const BAR_HEIGHT: f32 = 120.0;
/// Tick labels along the bar (0, ¼, ½, ¾ and 1).
const TICKS: u32 = 4;
/// Brightness of an unlit pixel of the ramp: the shading spans the rest, so the shape still
/// reads while the hue gives the weight.
const AMBIENT: f32 = 0.35;
/// Colour of a hit whose undeformed point could not be found (the inverse did not converge).
const UNKNOWN: [u8; 3] = [128, 128, 128];

/// Which weights the worker colours the surface by.
#[derive(Debug, Clone)]
pub struct WeightsView {
    /// The skin's weight field, as computed (the one the skin deforms with).
    pub weights: Arc<GridWeights>,
    /// The bone (joint index in the skin) whose weight is shown.
    pub joint: usize,
}

impl PartialEq for WeightsView {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.weights, &other.weights) && self.joint == other.joint
    }
}

/// Bone `joint`'s weight at undeformed `x_hat`: the field's trilinear value (0 where the field
/// gives that joint nothing).
pub fn weight_at(weights: &GridWeights, joint: usize, x_hat: Vec3) -> f32 {
    let mut found = 0.0;
    weights.weights(x_hat, &mut |w| {
        if w.joint as usize == joint {
            found = w.weight;
        }
    });
    found
}

/// Recolours the hit pixels of `rgb` (sRGB bytes of `render`, seen through `camera`) by `view`'s
/// weights; `stack` is the drawn deformer stack (`None` for an undeformed view).
pub fn colour(
    rgb: &mut [u8],
    render: &Render,
    camera: &Camera,
    view: &WeightsView,
    stack: Option<&DeformerStack>,
) {
    let rays = camera.rays(render.width, render.height);
    let options = NewtonOptions::default();
    for (k, &t) in render.depth.iter().enumerate() {
        if !t.is_finite() {
            continue;
        }
        let (i, j) = (k as u32 % render.width, k as u32 / render.width);
        let point = rays.origin() + rays.direction(i, j) * t;
        let x_hat = match stack {
            None => Some(point),
            Some(stack) => invert(stack, point, point, &options)
                .ok()
                .map(|inv| inv.point),
        };
        let px = &mut rgb[3 * k..3 * k + 3];
        let Some(x_hat) = x_hat else {
            px.copy_from_slice(&UNKNOWN);
            continue;
        };
        let c = render.color[k];
        let light = (0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z).clamp(0.0, 1.0);
        let shade = AMBIENT + (1.0 - AMBIENT) * light.sqrt();
        let ramp = colormap(weight_at(&view.weights, view.joint, x_hat));
        for (out, &r) in px.iter_mut().zip(&ramp) {
            *out = (f32::from(r) * shade).round().min(255.0) as u8;
        }
    }
}

fn ramp_colour(x: f32) -> egui::Color32 {
    let [r, g, b] = colormap(x);
    egui::Color32::from_rgb(r, g, b)
}

/// The legend with its bottom-right corner at `corner`: a vertical bar from weight 0 (bottom) to
/// 1 (top) with tick labels, titled with the bone's name.
pub fn legend(ui: &mut egui::Ui, corner: egui::Pos2, bone: &str) {
    let painter = ui.painter().clone();
    let text = egui::Color32::from_gray(230);
    let frame = egui::Rect::from_min_max(corner - egui::vec2(110.0, BAR_HEIGHT + 44.0), corner);
    legend_frame(&painter, frame);
    legend_text(ui, frame.left_top(), egui::Align2::LEFT_TOP, "weight of");
    legend_text(
        ui,
        frame.left_top() + egui::vec2(0.0, 14.0),
        egui::Align2::LEFT_TOP,
        bone,
    );
    let bar = egui::Rect::from_min_max(
        frame.left_top() + egui::vec2(2.0, 36.0),
        frame.left_bottom() + egui::vec2(16.0, -6.0),
    );
    let strips = 64;
    for k in 0..strips {
        let y0 = bar.top() + bar.height() * k as f32 / strips as f32;
        let y1 = bar.top() + bar.height() * (k + 1) as f32 / strips as f32;
        let strip = egui::Rect::from_x_y_ranges(bar.x_range(), y0..=y1 + 0.5);
        let x = 1.0 - (k as f32 + 0.5) / strips as f32;
        painter.rect_filled(strip, 0.0, ramp_colour(x));
    }
    for tick in 0..=TICKS {
        let f = tick as f32 / TICKS as f32;
        let y = bar.bottom() - bar.height() * f;
        painter.line_segment(
            [egui::pos2(bar.right(), y), egui::pos2(bar.right() + 4.0, y)],
            egui::Stroke::new(1.0, text),
        );
        legend_text(
            ui,
            egui::pos2(bar.right() + 7.0, y),
            egui::Align2::LEFT_CENTER,
            &format!("{f:.2}"),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two joints whose weights ramp linearly along x over [-1, 1].
    fn ramp() -> Arc<GridWeights> {
        let grid =
            GridWeights::from_fn(Vec3::splat(-1.0), Vec3::splat(1.0), [5, 3, 3], 2, |p, w| {
                w[0] = (0.5 - 0.5 * p.x).clamp(0.0, 1.0);
                w[1] = 1.0 - w[0];
            })
            .unwrap();
        Arc::new(grid)
    }

    #[test]
    fn a_point_takes_the_fields_own_weight() {
        let weights = ramp();
        assert!((weight_at(&weights, 0, Vec3::new(-1.0, 0.0, 0.0)) - 1.0).abs() < 1e-6);
        assert!((weight_at(&weights, 1, Vec3::new(0.5, 0.2, 0.0)) - 0.75).abs() < 1e-6);
    }

    #[test]
    fn hits_get_the_ramp_and_the_background_keeps_its_colour() {
        // A camera on the +z axis looking at the origin; the middle pixel hits at distance 4
        // (the point (0, 0, 0), weight ½), the others miss.
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 4.0),
            target: Vec3::ZERO,
            ..Camera::default()
        };
        let mut render = Render::new(3, 3);
        render.depth[4] = 4.0;
        render.color[4] = Vec3::ONE;
        let mut rgb = vec![7u8; 27];
        let view = WeightsView {
            weights: ramp(),
            joint: 1,
        };
        colour(&mut rgb, &render, &camera, &view, None);
        assert_eq!(
            &rgb[12..15],
            &colormap(0.5),
            "a fully lit hit is the ramp itself"
        );
        assert!(rgb[..12].iter().chain(&rgb[15..]).all(|&b| b == 7));
    }
}
