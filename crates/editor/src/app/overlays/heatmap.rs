//! The S-evaluation heatmap: each pixel coloured by how many times the visibility trace
//! evaluated the field there, from 0 to the image's maximum, with `sinew render --heatmap`'s
//! colour map; and its legend, a colour bar labelled with numbers.

use super::{legend_frame, legend_text};
use eframe::egui;
use sinew_core::image::Render;
use sinew_core::image::heatmap::colormap;

/// Height of the legend's colour bar, in points.
const BAR_HEIGHT: f32 = 140.0;
/// Tick labels along the bar (0, ¼, ½, ¾ and the maximum).
const TICKS: u32 = 4;

/// The heatmap's sRGB bytes of `render`, `max` evaluations at the top of the map.
pub fn colours(render: &Render, max: u32) -> Vec<u8> {
    let max = max.max(1) as f32;
    render
        .evals
        .iter()
        .flat_map(|&e| colormap(e as f32 / max))
        .collect()
}

fn colour(x: f32) -> egui::Color32 {
    let [r, g, b] = colormap(x);
    egui::Color32::from_rgb(r, g, b)
}

/// The legend with its bottom-right corner at `corner`: a vertical bar from 0 (bottom) to
/// `max` (top), with tick labels, titled "S evals / px".
pub fn legend(ui: &mut egui::Ui, corner: egui::Pos2, max: u32) {
    let painter = ui.painter().clone();
    let text = egui::Color32::from_gray(230);
    let frame = egui::Rect::from_min_max(corner - egui::vec2(84.0, BAR_HEIGHT + 30.0), corner);
    legend_frame(&painter, frame);
    legend_text(ui, frame.left_top(), egui::Align2::LEFT_TOP, "S evals / px");
    let bar = egui::Rect::from_min_max(
        frame.left_top() + egui::vec2(2.0, 22.0),
        frame.left_bottom() + egui::vec2(16.0, -6.0),
    );
    // The bar as a stack of thin strips, top (max) to bottom (0).
    let strips = 64;
    for k in 0..strips {
        let y0 = bar.top() + bar.height() * k as f32 / strips as f32;
        let y1 = bar.top() + bar.height() * (k + 1) as f32 / strips as f32;
        let strip = egui::Rect::from_x_y_ranges(bar.x_range(), y0..=y1 + 0.5);
        painter.rect_filled(strip, 0.0, colour(1.0 - (k as f32 + 0.5) / strips as f32));
    }
    for tick in 0..=TICKS {
        let f = tick as f32 / TICKS as f32;
        let y = bar.bottom() - bar.height() * f;
        let value = (max as f32 * f).round() as u32;
        painter.line_segment(
            [egui::pos2(bar.right(), y), egui::pos2(bar.right() + 4.0, y)],
            egui::Stroke::new(1.0, text),
        );
        legend_text(
            ui,
            egui::pos2(bar.right() + 7.0, y),
            egui::Align2::LEFT_CENTER,
            &value.to_string(),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_costliest_pixel_is_brightest() {
        let mut render = Render::new(3, 1);
        render.evals = vec![0, 5, 10];
        let rgb = colours(&render, 10);
        assert_eq!(&rgb[0..3], &colormap(0.0));
        assert_eq!(&rgb[3..6], &colormap(0.5));
        assert_eq!(&rgb[6..9], &colormap(1.0));
    }
}
