//! The rigging modes' widgets: the mode header over the viewport (top left: Object, Edit, Pose)
//! and the properties panel's Skeleton section (the skin's joints: click to select; the selected
//! joint's name, renamed through the loader's validation).

use super::RigMode;
use super::skeleton;
use crate::app::editor_state::EditorState;
use eframe::egui;
use sinew_core::id::{DeformerId, JointId};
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
/// the old one). Returns whether it drew (outside the rigging modes it draws nothing).
pub fn skeleton_panel_ui(ui: &mut egui::Ui, scene: &mut Scene, state: &mut EditorState) -> bool {
    let Some(id) = state.rig_mode.skin() else {
        return false;
    };
    let Some((_, skin)) = skeleton::skin(scene, id) else {
        return false;
    };
    let joints: Vec<(JointId, String)> =
        skin.joints.iter().map(|j| (j.id, j.name.clone())).collect();
    ui.strong(format!(
        "Skeleton: {} joints ({})",
        joints.len(),
        state.rig_mode.label()
    ));
    let mut only = state.selected_joints.iter();
    if let (Some(&joint), None) = (only.next(), only.next())
        && let Some((_, name)) = joints.iter().find(|(j, _)| *j == joint)
    {
        rename_ui(ui, scene, state, id, joint, name);
    }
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
