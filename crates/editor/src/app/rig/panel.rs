//! The rigging modes' widgets: the mode header over the viewport (top left: Object, Edit, Pose)
//! and the properties panel's Skeleton section (the skin's joints: click to select; the selected
//! joint's name, renamed through the loader's validation; the skin's weights: the grid
//! resolution, Compute with its progress bar and Cancel, what went wrong, and the weights view's
//! toggle).

use super::RigMode;
use super::skeleton;
use super::weights::{Status, Weights};
use crate::app::editor_state::EditorState;
use crate::counted::counted;
use eframe::egui;
use sinew_core::id::{DeformerId, JointId};
use sinew_core::rig::{MAX_WEIGHT_RESOLUTION, MIN_WEIGHT_RESOLUTION};
use sinew_core::scene::Scene;

/// The mode header at the top left of the viewport at `rect` (under the caption): a button per mode, the current
/// one lit; clicking one sets `mode` (Object, or the same skin's edit or pose mode).
pub fn header_ui(ui: &mut egui::Ui, rect: egui::Rect, mode: &mut RigMode) {
    let Some(id) = mode.skin() else { return };
    egui::Area::new(egui::Id::unique("sinew rig mode header"))
        .fixed_pos(rect.left_top() + egui::vec2(6.0, 24.0))
        .pivot(egui::Align2::LEFT_TOP)
        .constrain_to(rect)
        .show(ui.ctx(), |ui| {
            egui::Frame::new()
                .fill(egui::Color32::from_black_alpha(140))
                .corner_radius(4.0)
                .inner_margin(3.0)
                .show(ui, |ui| {
                    ui.horizontal(|ui| {
                        for choice in [RigMode::Object, RigMode::Edit(id), RigMode::Pose(id)] {
                            ui.selectable_value(mode, choice, choice.label());
                        }
                    });
                });
        });
}

/// The name being typed for a joint in the properties panel (egui temp data).
#[derive(Debug, Clone)]
struct Renaming {
    joint: JointId,
    text: String,
}

/// In edit and pose mode, the properties panel's Skeleton section: the rigged skin's joints,
/// each a button that selects it, and a name field for the one selected joint (Enter renames
/// it, if the loader takes the name; otherwise the status bar says why and the project keeps
/// the old one), then the skin's `weights_ui`. Returns whether it drew (outside the rigging
/// modes it draws nothing).
pub fn skeleton_panel_ui(
    ui: &mut egui::Ui,
    scene: &mut Scene,
    state: &mut EditorState,
    weights: &mut Weights,
) -> bool {
    let Some(id) = state.rig_mode.skin() else {
        return false;
    };
    let Some((_, skin)) = skeleton::skin(scene, id) else {
        return false;
    };
    let joints: Vec<(JointId, String)> =
        skin.joints.iter().map(|j| (j.id, j.name.clone())).collect();
    ui.strong(format!(
        "Skeleton: {} ({})",
        counted(joints.len(), "joint", "joints"),
        state.rig_mode.label()
    ));
    let mut only = state.selected_joints.iter();
    if let (Some(&joint), None) = (only.next(), only.next())
        && let Some((_, name)) = joints.iter().find(|(j, _)| *j == joint)
    {
        rename_ui(ui, scene, state, id, joint, name);
    }
    ui.separator();
    weights_ui(ui, scene, state, weights, id);
    ui.separator();
    egui::ScrollArea::vertical()
        .id_salt("sinew skeleton joints")
        .show(ui, |ui| {
            for (joint, name) in &joints {
                let on = state.selected_joints.contains(joint);
                if ui.selectable_label(on, name).clicked() {
                    state.selected_joints = [*joint].into();
                }
            }
        });
    true
}

/// The skin's weights: its grid resolution (through the loader's check, one undo step), Compute
/// (off the UI thread; while it runs a progress bar and Cancel), the result or what went wrong,
/// and the weights view's toggle.
fn weights_ui(
    ui: &mut egui::Ui,
    scene: &mut Scene,
    state: &mut EditorState,
    weights: &mut Weights,
    id: DeformerId,
) {
    let Some((_, skin)) = skeleton::skin(scene, id) else {
        return;
    };
    let mut resolution = skin.weights.resolution;
    let status = weights.status(scene, state, id);
    let running = matches!(status, Status::Running(_));
    ui.horizontal(|ui| {
        ui.label("Weight grid");
        let range = MIN_WEIGHT_RESOLUTION..=MAX_WEIGHT_RESOLUTION;
        let field = egui::DragValue::new(&mut resolution)
            .range(range)
            .suffix(" cells");
        ui.add_enabled(!running, field)
            .on_hover_text("Grid cells along the shape's longest axis")
            .accessible_name("weight grid resolution");
    });
    if resolution != skin.weights.resolution
        && let Err(e) = skeleton::set_weight_resolution(scene, id, resolution)
    {
        state.notice = Some(format!("cannot set the weight grid: {e}"));
    }
    match &status {
        Status::Running(done) => {
            ui.horizontal(|ui| {
                ui.add(
                    egui::ProgressBar::new(*done)
                        .show_percentage()
                        .desired_width(140.0),
                );
                if ui.button("Cancel").clicked() {
                    weights.cancel();
                }
            });
        }
        _ => {
            let label = if status == Status::None {
                "Compute weights"
            } else {
                "Compute weights again"
            };
            if ui.button(label).clicked() {
                weights.start(scene, state, id);
            }
        }
    }
    match &status {
        Status::Current => {
            if let Some(c) = weights.computed() {
                let [x, y, z] = c.weights.dims();
                ui.label(format!(
                    "Weights computed in {:.1} s on {x}×{y}×{z} nodes",
                    c.elapsed.as_secs_f64()
                ));
            }
        }
        Status::Stale => {
            ui.label("Weights out of date (shape, joints or grid changed): compute them again");
        }
        Status::Cancelled => {
            ui.label("Weights cancelled");
        }
        Status::Failed(message) => {
            ui.colored_label(egui::Color32::from_rgb(255, 140, 110), message);
        }
        Status::None | Status::Running(_) => {}
    }
    ui.checkbox(&mut weights.show, "Show weights")
        .on_hover_text("Colour the surface by the selected bone's weight");
    if weights.show && status == Status::Current && state.selected_joints.len() != 1 {
        ui.label("Select one bone to see its weights");
    }
}

/// The selected joint's name field.
fn rename_ui(
    ui: &mut egui::Ui,
    scene: &mut Scene,
    state: &mut EditorState,
    id: DeformerId,
    joint: JointId,
    name: &str,
) {
    let key = egui::Id::unique("sinew joint rename");
    let mut renaming = ui
        .data(|d| d.get_temp::<Renaming>(key))
        .filter(|r| r.joint == joint)
        .unwrap_or_else(|| Renaming {
            joint,
            text: name.to_owned(),
        });
    let response = ui
        .horizontal(|ui| {
            ui.label("Name");
            ui.add(egui::TextEdit::singleline(&mut renaming.text).desired_width(140.0))
        })
        .inner
        .accessible_name("joint name");
    if response.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
        if let Err(e) = skeleton::rename_joint(scene, id, joint, &renaming.text) {
            state.notice = Some(format!("cannot rename the joint: {e}"));
        }
        ui.data_mut(|d| d.remove::<Renaming>(key));
    } else if response.has_focus() {
        ui.data_mut(|d| d.insert_temp(key, renaming));
    } else {
        ui.data_mut(|d| d.remove::<Renaming>(key));
    }
}
