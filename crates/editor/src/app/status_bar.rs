//! The status bar: backend, frame time, refinement level, S evaluations per pixel, a fold
//! warning naming the deformers that fold space on the shape, and the latest notice or renderer
//! error.

use super::editor_state::EditorState;
use super::viewport::ViewportRuntime;
use eframe::egui;
use sinew_core::scene::Scene;

/// The CPU backend, e.g. "CPU, 2 threads" (the GPU viewport names its adapter).
pub fn backend_text() -> String {
    let threads = std::thread::available_parallelism().map_or(1, usize::from);
    format!(
        "CPU, {}",
        crate::counted::counted(threads, "thread", "threads")
    )
}

/// A message of the bar (a warning, an error, a notice) in `color`: cut to the width left with
/// an ellipsis, the whole of it shown on hover, so a long error cannot push the bar past the
/// window.
fn message(ui: &mut egui::Ui, text: impl Into<String>, color: Option<egui::Color32>) {
    let mut text = egui::RichText::new(text.into());
    if let Some(color) = color {
        text = text.color(color);
    }
    ui.add(egui::Label::new(text).truncate());
}

/// Draws the status bar; `scene` is the project's, whose deformer panel numbers the fold
/// warning's deformers.
pub fn status_bar_ui(
    ui: &mut egui::Ui,
    viewport: &ViewportRuntime,
    state: &EditorState,
    scene: &Scene,
) {
    ui.horizontal(|ui| {
        ui.label(viewport.backend_text());
        ui.separator();
        match viewport.shown() {
            Some(shown) => {
                let level = if shown.downscale == 1 {
                    "full resolution".to_owned()
                } else {
                    format!("preview 1/{}", shown.downscale)
                };
                ui.label(format!(
                    "{} · {level} ({}×{})",
                    shown.method, shown.size[0], shown.size[1]
                ));
                ui.separator();
                ui.label(format!("frame {:.0} ms", shown.elapsed.as_secs_f64() * 1e3));
                if let Some(evals) = shown.evals_per_pixel {
                    ui.separator();
                    ui.label(format!("{evals:.1} S evals/px"));
                }
                if let Some(warning) = super::overlays::fold::warning(&shown.overlay.folds, scene) {
                    ui.separator();
                    message(ui, warning, Some(ui.visuals().warn_fg_color));
                }
            }
            None => {
                ui.label("waiting for the first image");
            }
        }
        if viewport.picking() {
            ui.separator();
            ui.label("picking…");
        }
        if !viewport.worker_running() {
            ui.separator();
            ui.colored_label(ui.visuals().error_fg_color, "the renderer stopped");
        }
        if let Some(failure) = viewport.gpu_failure() {
            ui.separator();
            message(ui, failure, Some(ui.visuals().warn_fg_color));
        }
        if let Some(error) = viewport.error() {
            ui.separator();
            message(ui, error, Some(ui.visuals().error_fg_color));
        }
        if let Some(playing) = super::timeline::status(state) {
            ui.separator();
            ui.label(playing);
        }
        if let Some(notice) = &state.notice {
            ui.separator();
            message(ui, notice.as_str(), None);
        }
    });
}
