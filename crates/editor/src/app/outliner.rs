//! The outliner: the brush tree with groups, to select, hide, and set each brush's CSG op and
//! blend radius.

use super::actions::Action;
use super::add_menu::kind_name;
use super::brush_path::BrushPath;
use super::check::commit_brush;
use super::editor_state::EditorState;
use eframe::egui;
use sinew_core::brush::{Brush, CsgOp, Shape};
use sinew_core::scene::Scene;

/// The symbol and name of each CSG op.
pub const OPS: [(CsgOp, &str, &str); 3] = [
    (CsgOp::Union, "+", "Union"),
    (CsgOp::Subtract, "-", "Subtract"),
    (CsgOp::Intersect, "&", "Intersect"),
];

/// The short symbol of `op`.
pub fn op_symbol(op: CsgOp) -> &'static str {
    OPS.iter()
        .find(|(o, _, _)| *o == op)
        .map_or("?", |(_, symbol, _)| symbol)
}

/// The name the outliner shows for a brush: its own, or its kind when it has none.
pub fn display_name(brush: &Brush) -> String {
    if !brush.name.is_empty() {
        return brush.name.clone();
    }
    let kind = kind_name(&brush.shape).1;
    format!("({kind})")
}

/// Draws the outliner; edits of op and blend go into `scene` through the loader's validation.
pub fn outliner_ui(ui: &mut egui::Ui, scene: &mut Scene, state: &mut EditorState) -> Vec<Action> {
    let mut actions = Vec::new();
    ui.heading("Outliner");
    ui.label(format!("{} brushes", scene.brush_count()));
    ui.separator();
    let snapshot = scene.brushes.clone();
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .show(ui, |ui| {
            for (i, brush) in snapshot.iter().enumerate() {
                brush_row_ui(ui, scene, state, brush, &BrushPath::top(i), &mut actions);
            }
        });
    actions
}

/// One brush's row, and for a group its children below a disclosure triangle.
fn brush_row_ui(
    ui: &mut egui::Ui,
    scene: &mut Scene,
    state: &mut EditorState,
    brush: &Brush,
    path: &BrushPath,
    actions: &mut Vec<Action>,
) {
    match &brush.shape {
        Shape::Group { brushes } => {
            let id = ui.make_persistent_id(("outliner group", path));
            egui::collapsing_header::CollapsingState::load_with_default_open(ui.ctx(), id, false)
                .show_header(ui, |ui| row_ui(ui, scene, state, brush, path, actions))
                .body(|ui| {
                    for (i, child) in brushes.iter().enumerate() {
                        brush_row_ui(ui, scene, state, child, &path.child(i), actions);
                    }
                });
        }
        _ => {
            ui.horizontal(|ui| row_ui(ui, scene, state, brush, path, actions));
        }
    }
}

fn row_ui(
    ui: &mut egui::Ui,
    scene: &mut Scene,
    state: &mut EditorState,
    brush: &Brush,
    path: &BrushPath,
    actions: &mut Vec<Action>,
) {
    let name = display_name(brush);
    let shown = !state.hidden.contains(path);
    let mut visible = shown;
    ui.checkbox(&mut visible, "")
        .accessible_name(format!("{name} visible"))
        .on_hover_text("Show in the viewport (H hides the selected brush)");
    if visible != shown {
        actions.push(Action::ToggleHidden(path.clone()));
    }
    let selected = state.selection.as_ref() == Some(path);
    let label = egui::RichText::new(&name);
    let label = if shown { label } else { label.weak() };
    if ui.selectable_label(selected, label).clicked() {
        actions.push(Action::Select(Some(path.clone())));
    }
    ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
        let mut candidate = brush.clone();
        ui.add(
            egui::DragValue::new(&mut candidate.blend)
                .speed(0.005)
                .max_decimals(3),
        )
        .accessible_name(format!("blend of {name}"))
        .on_hover_text("Blend radius of the join, in world units (0: sharp)");
        egui::ComboBox::from_id_salt(("op", path))
            .width(28.0)
            .selected_text(op_symbol(candidate.op))
            .show_ui(ui, |ui| {
                for (op, symbol, op_name) in OPS {
                    ui.selectable_value(&mut candidate.op, op, format!("{symbol} {op_name}"));
                }
            })
            .response
            .accessible_name(format!("op of {name}"))
            .on_hover_text("How this brush joins the brushes before it");
        if candidate != *brush {
            state.field_error = commit_brush(scene, path, candidate).err();
        }
    });
}
