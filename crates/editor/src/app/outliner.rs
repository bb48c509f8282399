//! The outliner: the brush tree with groups, to select (Shift+click adds), hide, rename
//! (double-click), reorder and re-parent (drag a name), and set each brush's CSG op and blend
//! radius.
//!
//! A drag drops between rows to reorder, or onto a group's row to go inside it (last). A brush
//! that changes group keeps its place in the world (Blender's "keep transform"): its transform
//! is recomputed in its new parents' frame. Every move and rename is checked with the loader's
//! rules before it enters the project, and is one undo step.

use super::actions::Action;
use super::add_menu::kind_name;
use super::brush_path::{self, BrushPath, brush, brush_mut};
use super::check::{check, commit_brush};
use super::editor_state::EditorState;
use super::transform::math::{placement, transform_in};
use super::transform::{frame_inside, parent_frame};
use crate::counted::counted;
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

/// Where a dragged brush goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Drop {
    /// Before this brush, in its list.
    Before(BrushPath),
    /// After this brush, in its list.
    After(BrushPath),
    /// Inside this group, after its last child.
    Into(BrushPath),
}

/// The path made of `indices` (never empty).
fn path_of(indices: &[usize]) -> BrushPath {
    let mut path = BrushPath::top(indices[0]);
    for &i in &indices[1..] {
        path = path.child(i);
    }
    path
}

/// `path` once the brush at `removed` was taken out of its list (`path` is not inside it).
fn after_removal(path: &BrushPath, removed: &BrushPath) -> BrushPath {
    let (p, r) = (path.indices(), removed.indices());
    let d = r.len() - 1;
    let mut moved = p.to_vec();
    if p.len() > d && p[..d] == r[..d] && p[d] > r[d] {
        moved[d] -= 1;
    }
    path_of(&moved)
}

/// Moves the brush at `from` to `to` in `scene`, after the loader's check; the moved brush
/// becomes the selection and keeps its hidden marks. A refused move leaves `scene` as it was
/// and says why in the status bar.
pub fn move_brush(scene: &mut Scene, state: &mut EditorState, from: &BrushPath, to: &Drop) {
    match moved(scene, from, to) {
        Ok(Some((trial, at))) => {
            let hidden: Vec<Vec<usize>> = state
                .hidden
                .iter()
                .filter(|p| p.starts_with(from))
                .map(|p| p.indices()[from.indices().len()..].to_vec())
                .collect();
            state.after_remove(from);
            state.after_insert(&at);
            for suffix in hidden {
                state
                    .hidden
                    .insert(path_of(&[at.indices(), &suffix].concat()));
            }
            state.select(Some(at));
            *scene = trial;
        }
        Ok(None) => {}
        Err(message) => state.notice = Some(format!("cannot move the brush: {message}")),
    }
}

/// The scene with the brush at `from` moved to `to`, and its new path; `None` when the move
/// changes nothing.
fn moved(scene: &Scene, from: &BrushPath, to: &Drop) -> Result<Option<(Scene, BrushPath)>, String> {
    let (list, index) = match to {
        Drop::Before(p) => (p.parent(), p.last()),
        Drop::After(p) => (p.parent(), p.last() + 1),
        Drop::Into(g) => match brush(scene, g).map(|b| &b.shape) {
            Some(Shape::Group { brushes }) => (Some(g.clone()), brushes.len()),
            _ => return Err(format!("there is no group at {}", g.field_path())),
        },
    };
    if list.as_ref().is_some_and(|l| l.starts_with(from)) {
        return Err("a group cannot go inside itself".to_owned());
    }
    let mut trial = scene.clone();
    let mut taken = brush_path::remove(&mut trial, from).map_err(|e| e.to_string())?;
    let list = list.map(|l| after_removal(&l, from));
    let mut index = index;
    let same_list = list == from.parent();
    if same_list && index > from.last() {
        index -= 1;
    }
    if !same_list {
        // Blender's "keep transform": the brush stays where it is in the world, its transform
        // recomputed in its new parents' frame.
        let world = placement(parent_frame(scene, from), &taken.transform);
        let frame = list.as_ref().and_then(|g| frame_inside(&trial, g));
        taken.transform = transform_in(frame, world);
    }
    let brushes = match &list {
        None => &mut trial.brushes,
        Some(g) => match brush_mut(&mut trial, g).map(|b| &mut b.shape) {
            Some(Shape::Group { brushes }) => brushes,
            _ => return Err(format!("there is no group at {}", g.field_path())),
        },
    };
    let index = index.min(brushes.len());
    brushes.insert(index, taken);
    let at = list.map_or_else(|| BrushPath::top(index), |g| g.child(index));
    if at == *from {
        return Ok(None);
    }
    check(&trial).map_err(|e| e.to_string())?;
    Ok(Some((trial, at)))
}

/// Draws the outliner; edits of op and blend go into `scene` through the loader's validation.
pub fn outliner_ui(ui: &mut egui::Ui, scene: &mut Scene, state: &mut EditorState) -> Vec<Action> {
    let mut actions = Vec::new();
    ui.heading("Outliner");
    ui.label(counted(scene.brush_count(), "brush", "brushes"));
    ui.separator();
    let snapshot = scene.brushes.clone();
    egui::ScrollArea::vertical()
        .auto_shrink([false, false])
        .show(ui, |ui| {
            for (i, brush) in snapshot.iter().enumerate() {
                brush_row_ui(ui, scene, state, brush, &BrushPath::top(i), &mut actions);
            }
            deformed_space_ui(ui, &scene.deformed_brushes);
        });
    actions
}

/// The scene's deformed-space brushes (`deformed_brushes`, joined after the deformers act),
/// listed read-only below the tree: each one's op and name, a group with its brush count.
fn deformed_space_ui(ui: &mut egui::Ui, brushes: &[Brush]) {
    if brushes.is_empty() {
        return;
    }
    ui.separator();
    ui.strong(format!("Deformed space ({})", brushes.len()))
        .on_hover_text(
            "Brushes joined after the deformers act, in the deformed world; listed here \
             read-only (edit them in the scene file)",
        );
    for brush in brushes {
        ui.horizontal(|ui| {
            ui.weak(op_symbol(brush.op));
            ui.label(display_name(brush));
            if let Shape::Group { brushes } = &brush.shape {
                ui.weak(format!("group of {}", brushes.len()));
            }
        });
    }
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
        .on_hover_text(
            "Show in the viewport; on a selected brush, the whole selection (H hides the \
             selected brushes)",
        );
    if visible != shown {
        actions.push(Action::ToggleHidden(path.clone()));
    }
    let selected = state.selection.as_ref() == Some(path) || state.also_selected.contains(path);
    let label = egui::RichText::new(&name);
    let label = if shown { label } else { label.weak() };
    let label = if state.selection.as_ref() == Some(path) {
        label.strong()
    } else {
        label
    };
    if !rename_ui(ui, scene, state, brush, path) {
        let response = ui
            .add(egui::Button::selectable(selected, label).sense(egui::Sense::click_and_drag()))
            .on_hover_text(
                "Click to select, Shift+click to add; double-click to rename; drag to move",
            );
        response.dnd_set_drag_payload(path.clone());
        if response.double_clicked() {
            start_rename(ui.ctx(), path, &brush.name);
        } else if response.clicked() {
            let shift = ui.input(|i| i.modifiers.shift);
            actions.push(if shift {
                Action::ToggleSelected(path.clone())
            } else {
                Action::Select(Some(path.clone()))
            });
        }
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
    let group = matches!(brush.shape, Shape::Group { .. });
    drop_zone(ui, ui.min_rect(), path, group, actions);
}

/// The name being typed in place of a row's label, and whether its field still needs focus.
#[derive(Debug, Clone)]
struct Renaming {
    path: BrushPath,
    text: String,
    focus: bool,
}

fn rename_id() -> egui::Id {
    egui::Id::unique("sinew outliner rename")
}

/// Starts renaming the brush at `path` (double-click on its name).
fn start_rename(ctx: &egui::Context, path: &BrushPath, name: &str) {
    let renaming = Renaming {
        path: path.clone(),
        text: name.to_owned(),
        focus: true,
    };
    ctx.data_mut(|d| d.insert_temp(rename_id(), renaming));
}

/// The rename field, when the brush at `path` is being renamed; returns whether it is. Enter
/// commits through the loader's check (a refused name shows its message in the status bar),
/// Escape or a click elsewhere cancels.
fn rename_ui(
    ui: &mut egui::Ui,
    scene: &mut Scene,
    state: &mut EditorState,
    brush: &Brush,
    path: &BrushPath,
) -> bool {
    let Some(mut renaming) = ui
        .data(|d| d.get_temp::<Renaming>(rename_id()))
        .filter(|r| r.path == *path)
    else {
        return false;
    };
    let response = ui.add(
        egui::TextEdit::singleline(&mut renaming.text)
            .desired_width(110.0)
            .id_salt(("rename", path)),
    );
    let response = response.accessible_name("rename brush");
    if renaming.focus {
        // Blender's way: the whole name is selected, so typing replaces it.
        response.request_focus();
        let mut edit =
            egui::text_edit::TextEditState::load(ui.ctx(), response.id).unwrap_or_default();
        let all = egui::text_selection::CCursorRange::select_all_str(&renaming.text);
        edit.cursor.set_char_range(Some(all));
        edit.store(ui.ctx(), response.id);
        renaming.focus = false;
    }
    let enter = ui.input(|i| i.key_pressed(egui::Key::Enter));
    if response.lost_focus() {
        ui.data_mut(|d| d.remove::<Renaming>(rename_id()));
        if enter && renaming.text != brush.name {
            let mut candidate = brush.clone();
            candidate.name = renaming.text;
            match commit_brush(scene, path, candidate) {
                Ok(()) => state.field_error = None,
                Err(e) => {
                    state.notice = Some(format!("cannot rename: {e}"));
                    state.field_error = Some(e);
                }
            }
        }
    } else {
        ui.data_mut(|d| d.insert_temp(rename_id(), renaming));
    }
    true
}

/// Takes a dragged brush dropped on the row in `rect` (the brush at `path`; `group` when it is
/// one): the top half of the row drops before it, the bottom half after it, and the middle half
/// of a group's row into it. Marks where the drop would go while a drag hovers.
fn drop_zone(
    ui: &mut egui::Ui,
    rect: egui::Rect,
    path: &BrushPath,
    group: bool,
    actions: &mut Vec<Action>,
) {
    let response = ui.interact(
        rect,
        ui.make_persistent_id(("outliner drop", path)),
        egui::Sense::hover(),
    );
    let Some(dragged) = response.dnd_hover_payload::<BrushPath>() else {
        return;
    };
    if path.starts_with(&dragged) {
        return;
    }
    let Some(pointer) = ui.input(|i| i.pointer.interact_pos()) else {
        return;
    };
    let f = (pointer.y - rect.top()) / rect.height().max(1.0);
    let drop = if group && (0.25..0.75).contains(&f) {
        Drop::Into(path.clone())
    } else if f < 0.5 {
        Drop::Before(path.clone())
    } else {
        Drop::After(path.clone())
    };
    let stroke = egui::Stroke::new(2.0, ui.visuals().selection.stroke.color);
    let painter = ui.painter();
    match &drop {
        Drop::Into(_) => {
            painter.rect_stroke(rect, 2.0, stroke, egui::StrokeKind::Inside);
        }
        Drop::Before(_) => {
            painter.hline(rect.x_range(), rect.top(), stroke);
        }
        Drop::After(_) => {
            painter.hline(rect.x_range(), rect.bottom(), stroke);
        }
    }
    if let Some(dragged) = response.dnd_release_payload::<BrushPath>() {
        actions.push(Action::MoveBrush((*dragged).clone(), drop));
    }
}
