//! The rigging modes' widgets over the viewport: the mode header (top left: Object, Edit, Pose)
//! and the Skeleton window (closed at first; the skin's joints: click to select; the selected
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

/// The Skeleton window in the viewport's top-right corner (closed until its title is clicked): the joints of skin `id`, each a
/// button that selects it, and a name field for the one selected joint (Enter renames it, if the
/// loader takes the name; otherwise the status bar says why and the project keeps the old one).
pub fn skeleton_ui(
    ui: &mut egui::Ui,
    rect: egui::Rect,
    scene: &mut Scene,
    state: &mut EditorState,
    id: DeformerId,
    rename: &mut Option<(JointId, String)>,
) {
    let Some((_, skin)) = skeleton::skin(scene, id) else {
        return;
    };
    let joints: Vec<(JointId, String)> =
        skin.joints.iter().map(|j| (j.id, j.name.clone())).collect();
    egui::Window::new("Skeleton")
        .id(egui::Id::unique("sinew skeleton window"))
        .default_pos(rect.right_top() + egui::vec2(-186.0, 58.0))
        .default_open(false)
        .default_width(170.0)
        .resizable(false)
        .constrain_to(rect)
        .show(ui.ctx(), |ui| {
            egui::ScrollArea::vertical()
                .max_height(160.0)
                .show(ui, |ui| {
                    for (joint, name) in &joints {
                        let on = state.selected_joints.contains(joint);
                        if ui.selectable_label(on, name).clicked() {
                            state.selected_joints = [*joint].into();
                        }
                    }
                });
            let mut only = state.selected_joints.iter();
            let (Some(&joint), None) = (only.next(), only.next()) else {
                *rename = None;
                return;
            };
            let Some((_, name)) = joints.iter().find(|(j, _)| *j == joint) else {
                return;
            };
            if rename.as_ref().is_none_or(|(j, _)| *j != joint) {
                *rename = Some((joint, name.clone()));
            }
            let Some((_, text)) = rename.as_mut() else {
                return;
            };
            ui.separator();
            let response = ui
                .horizontal(|ui| {
                    ui.label("Name");
                    ui.add(egui::TextEdit::singleline(text).desired_width(110.0))
                })
                .inner
                .accessible_name("joint name");
            if response.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
                match skeleton::rename_joint(scene, id, joint, text) {
                    Ok(()) => state.notice = None,
                    Err(e) => {
                        state.notice = Some(format!("cannot rename the joint: {e}"));
                        *text = name.clone();
                    }
                }
            }
        });
}
