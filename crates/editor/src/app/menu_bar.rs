//! The menu bar: File, Edit, Add and View.

use super::actions::Action;
use super::add_menu::add_menu_ui;
use super::editor_state::EditorState;
use super::history::History;
use super::orbit::AxisView;
use super::project::Project;
use super::shortcuts::{Command, shortcut_text};
use eframe::egui;

/// A menu entry with its shortcut shown; returns whether it was clicked.
fn entry(ui: &mut egui::Ui, label: &str, command: Command, enabled: bool) -> bool {
    let mut button = egui::Button::new(label);
    if let Some(text) = shortcut_text(ui.ctx(), command) {
        button = button.shortcut_text(text);
    }
    ui.add_enabled(enabled, button).clicked()
}

/// Draws the menu bar; returns the action picked, if any.
pub fn menu_bar_ui(
    ui: &mut egui::Ui,
    project: &Project,
    history: &History,
    state: &mut EditorState,
) -> Option<Action> {
    let mut action = None;
    egui::MenuBar::new().ui(ui, |ui| {
        ui.menu_button("File", |ui| {
            if entry(ui, "New", Command::New, true) {
                action = Some(Action::New);
            }
            if entry(ui, "Open…", Command::Open, true) {
                action = Some(Action::Open);
            }
            ui.menu_button("Open recent", |ui| {
                if state.persisted.recent.is_empty() {
                    ui.label("No recent files");
                }
                for path in &state.persisted.recent {
                    if ui.button(path.display().to_string()).clicked() {
                        action = Some(Action::OpenPath(path.clone()));
                    }
                }
            });
            ui.separator();
            if entry(ui, "Save", Command::Save, true) {
                action = Some(Action::Save);
            }
            if entry(ui, "Save As…", Command::SaveAs, true) {
                action = Some(Action::SaveAs);
            }
            for kind in super::export_render::ExportKind::ALL {
                if ui.button(format!("{}…", kind.title())).clicked() {
                    action = Some(Action::Export(kind));
                }
            }
            if ui.button("Import glTF skeleton…").clicked() {
                action = Some(Action::ImportSkeleton);
            }
            super::recovery::autosave_menu_ui(ui, &mut state.persisted.autosave);
            ui.separator();
            if entry(ui, "Quit", Command::Quit, true) {
                action = Some(Action::Quit);
            }
        });
        ui.menu_button("Edit", |ui| {
            if entry(ui, "Undo", Command::Undo, history.undo_len() > 0) {
                action = Some(Action::Undo);
            }
            if entry(ui, "Redo", Command::Redo, history.redo_len() > 0) {
                action = Some(Action::Redo);
            }
            ui.separator();
            let selected = state.selection.is_some();
            if entry(ui, "Duplicate", Command::Duplicate, selected) {
                action = Some(Action::Duplicate);
            }
            if entry(ui, "Delete", Command::Delete, selected) {
                action = Some(Action::Delete);
            }
            if entry(
                ui,
                "Unhide all",
                Command::UnhideAll,
                !state.hidden.is_empty(),
            ) {
                action = Some(Action::UnhideAll);
            }
        });
        ui.menu_button("Add", |ui| {
            if let Some(a) = add_menu_ui(ui) {
                action = Some(a);
            }
            ui.separator();
            ui.menu_button("Deformer", |ui| {
                if let Some(kind) = super::deformer_panel::add_deformer_menu_ui(ui) {
                    action = Some(Action::AddDeformer(kind));
                }
            });
        });
        ui.menu_button("View", |ui| {
            let panels = &mut state.persisted.panels;
            ui.checkbox(&mut panels.outliner, "Outliner");
            ui.checkbox(&mut panels.properties, "Properties");
            ui.checkbox(&mut panels.history, "History");
            ui.checkbox(&mut panels.deformers, "Deformers");
            ui.checkbox(&mut panels.timeline, "Timeline");
            ui.menu_button("Overlays", |ui| {
                super::overlays::toggles_ui(ui, &mut state.persisted.overlays);
            });
            ui.separator();
            for (label, command, view, opposite) in [
                ("Front", Command::FrontView, AxisView::Front, false),
                ("Right", Command::RightView, AxisView::Right, false),
                ("Top", Command::TopView, AxisView::Top, false),
                ("Back", Command::BackView, AxisView::Front, true),
                ("Left", Command::LeftView, AxisView::Right, true),
                ("Bottom", Command::BottomView, AxisView::Top, true),
            ] {
                if entry(ui, label, command, true) {
                    action = Some(Action::AxisView(view, opposite));
                }
            }
            ui.separator();
            if entry(ui, "Frame selected", Command::FrameSelected, true) {
                action = Some(Action::FrameSelected);
            }
            if entry(ui, "Frame all", Command::FrameAll, true) {
                action = Some(Action::FrameAll);
            }
        });
        ui.separator();
        let mark = if project.is_dirty() { " •" } else { "" };
        ui.label(format!("{}{mark}", project.file_name()));
    });
    action
}
