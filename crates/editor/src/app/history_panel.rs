//! The history panel (View → History): every undo step with a label of its change, the current
//! state highlighted; clicking a row undoes or redoes as many steps as it takes to get there.

use super::actions::Action;
use super::history::History;
use eframe::egui;

/// Draws the list; returns the undo or redo actions a clicked row asks for.
pub fn history_ui(ui: &mut egui::Ui, history: &History) -> Vec<Action> {
    ui.heading("History");
    ui.label(format!(
        "{} of at most {} steps",
        history.undo_len(),
        super::history::MAX_STEPS
    ));
    ui.separator();
    let mut jump = 0isize;
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .stick_to_bottom(true)
        .show(ui, |ui| {
            for entry in history.entries() {
                if ui.selectable_label(entry.current, &entry.label).clicked() {
                    jump = entry.offset;
                }
            }
        });
    let step = if jump < 0 { Action::Undo } else { Action::Redo };
    std::iter::repeat_n(step, jump.unsigned_abs()).collect()
}
