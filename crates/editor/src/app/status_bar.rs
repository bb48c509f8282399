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
        "CPU, {threads} thread{}",
        if threads == 1 { "" } else { "s" }
    )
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
                    ui.colored_label(ui.visuals().warn_fg_color, warning);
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
            ui.colored_label(ui.visuals().warn_fg_color, failure);
        }
        if let Some(error) = viewport.error() {
            ui.separator();
            ui.colored_label(ui.visuals().error_fg_color, error);
        }
        if let Some(playing) = super::timeline::status(state) {
            ui.separator();
            ui.label(playing);
        }
        if let Some(notice) = &state.notice {
            ui.separator();
            ui.label(notice);
        }
    });
}
