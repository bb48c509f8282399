//! Termination reasons in colour: hits in the shaded image's grey, misses dark, and each failure
//! in the colour `sinew render --debug-failures` gives it; the legend names every reason with
//! its share of the pixels.

use super::{legend_frame, legend_text};
use eframe::egui;
use glam::Vec3;
use sinew_core::image::{Render, Termination, linear_to_srgb8};

/// What misses are painted.
const MISS: Vec3 = Vec3::new(0.05, 0.05, 0.07);

/// The colour of a pixel that stopped for `reason`; `shaded` is its lit colour.
fn colour(reason: Termination, shaded: Vec3) -> Vec3 {
    match reason {
        // The surface stays readable: its own shading, in grey.
        Termination::Hit => Vec3::splat(shaded.dot(Vec3::new(0.2126, 0.7152, 0.0722))),
        Termination::Miss => MISS,
        failure => failure.debug_color().unwrap_or(Vec3::ONE),
    }
}

/// The termination image's sRGB bytes of `render`.
pub fn colours(render: &Render) -> Vec<u8> {
    render
        .termination
        .iter()
        .zip(&render.color)
        .flat_map(|(&t, &c)| colour(t, c).to_array().map(linear_to_srgb8))
        .collect()
}

/// The name the legend gives `reason`.
pub fn name(reason: Termination) -> &'static str {
    match reason {
        Termination::Hit => "hit (grey)",
        Termination::Miss => "miss",
        Termination::MaxIterations => "out of iterations",
        Termination::FoldOver => "fold-over (det J <= 0)",
        Termination::NewtonFailure => "Newton failure",
    }
}

/// The legend with its bottom-right corner at `corner`: a swatch, name and share of the pixels
/// for every reason.
pub fn legend(ui: &mut egui::Ui, corner: egui::Pos2, counts: &[u64; 5]) {
    let painter = ui.painter().clone();
    let total = counts.iter().sum::<u64>().max(1) as f64;
    let row = 15.0;
    let frame = egui::Rect::from_min_max(
        corner - egui::vec2(190.0, row * (Termination::ALL.len() as f32 + 1.0)),
        corner,
    );
    legend_frame(&painter, frame);
    legend_text(ui, frame.left_top(), egui::Align2::LEFT_TOP, "Termination");
    for (k, (&reason, &count)) in Termination::ALL.iter().zip(counts).enumerate() {
        let y = frame.top() + row * (k as f32 + 1.5);
        let shown = colour(reason, Vec3::splat(0.6))
            .to_array()
            .map(linear_to_srgb8);
        let swatch =
            egui::Rect::from_center_size(egui::pos2(frame.left() + 5.0, y), egui::vec2(10.0, 10.0));
        painter.rect_filled(
            swatch,
            1.0,
            egui::Color32::from_rgb(shown[0], shown[1], shown[2]),
        );
        let share = 100.0 * count as f64 / total;
        legend_text(
            ui,
            egui::pos2(frame.left() + 16.0, y),
            egui::Align2::LEFT_CENTER,
            &format!("{} {share:.1} %", name(reason)),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_reason_has_its_own_colour() {
        let colours: Vec<_> = Termination::ALL
            .iter()
            .map(|&r| colour(r, Vec3::splat(0.6)).to_array().map(linear_to_srgb8))
            .collect();
        for (i, a) in colours.iter().enumerate() {
            for b in &colours[i + 1..] {
                assert_ne!(a, b);
            }
        }
    }
}
