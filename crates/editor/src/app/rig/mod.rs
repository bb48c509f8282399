//! Rigging modes, as Blender's armature modes: **Object** (the default: brushes are edited),
//! **Edit** (Tab: the selected skin's rest skeleton; click the surface to add a joint inside the
//! shape, G moves joints, X deletes them, the properties panel renames them; the viewport shows
//! the rest pose) and **Pose** (Ctrl+Tab: R turns and G moves the selected joints of the posed
//! skeleton; poses have no scale, so there is no S; the viewport shows the posed shape). In both, the bones are drawn over the image and a click on a
//! bone selects its joint (Shift+click adds or takes it out).
//!
//! The mode and the selected joints are editor state ([`EditorState::rig_mode`],
//! [`EditorState::selected_joints`]); every joint edit goes through the loader's validation and
//! is one undo step. The editor calls [`Rig::keys`] before the shortcuts and
//! [`Rig::viewport_ui`] over the viewport; [`Rig::is_busy`] holds the history back while a joint
//! transform runs.

pub mod bones;
mod joint_gizmo;
mod joint_modal;
pub mod panel;
mod place;
pub mod skeleton;
pub mod weights;

use super::editor_state::EditorState;
use super::overlays::WeightsView;
use super::pick::{PickPurpose, PickRequest, pick_now, pixel_at};
use super::transform::math::View;
use super::transform::{Outcome, Tool};
use super::viewport::fit_width;
use crate::counted::counted;
use bones::Highlight;
use eframe::egui::{self, Key, Modifiers};
use glam::Vec2;
use joint_modal::{JointKind, JointModal};
use sinew_core::deform::Deformer;
use sinew_core::id::{DeformerId, JointId};
use sinew_core::scene::Scene;
use skeleton::Space;
use std::sync::Arc;

/// Pointer distance (points) within which a click picks a bone.
const PICK_RADIUS: f32 = 8.0;
/// Pointer distance (points) within which a click picks the joint drawn there (its circle),
/// before any bone that passes.
const HEAD_RADIUS: f32 = 5.0;

/// What the viewport edits: brushes, or a skin's skeleton.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RigMode {
    /// Brushes (the default).
    #[default]
    Object,
    /// The rest skeleton of this skin.
    Edit(DeformerId),
    /// The posed skeleton of this skin.
    Pose(DeformerId),
}

impl RigMode {
    /// The skin being rigged, outside object mode.
    pub fn skin(self) -> Option<DeformerId> {
        match self {
            RigMode::Object => None,
            RigMode::Edit(id) | RigMode::Pose(id) => Some(id),
        }
    }

    /// The name the viewport's header shows.
    pub fn label(self) -> &'static str {
        match self {
            RigMode::Object => "Object Mode",
            RigMode::Edit(_) => "Edit Mode",
            RigMode::Pose(_) => "Pose Mode",
        }
    }
}

/// `drawn` as edit mode shows it: the edited skin at rest (the skeleton is edited in the
/// undeformed shape, as Blender's edit mode shows the rest pose).
pub fn show_rest(drawn: &mut Scene, mode: RigMode) {
    let RigMode::Edit(id) = mode else { return };
    for d in &mut drawn.deformers {
        if let Deformer::Skin(skin) = d
            && skin.id == id
        {
            for joint in &mut skin.joints {
                joint.posed = joint.rest;
            }
        }
    }
}

/// The rigging modes' runtime: the joint transform or gizmo drag in progress.
#[derive(Debug, Default)]
pub struct Rig {
    modal: Option<JointModal>,
    /// The viewport as last drawn.
    view: Option<(egui::Rect, View)>,
    /// The joint clicked last: the parent of added joints, the own axes of a transform.
    active: Option<JointId>,
    /// A click ended a joint transform: the pointer is the transform's until released.
    swallow: bool,
    /// The status bar's message before the joint transform took it.
    saved_notice: Option<Option<String>>,
    /// A drag of the joint rotation gizmo in progress.
    gizmo_drag: Option<joint_gizmo::JointDrag>,
    /// The skin's weights: the computation in flight, the result and the weights view.
    weights: weights::Weights,
    /// The weights view drawn this frame.
    weights_view: Option<WeightsView>,
}

/// The skin Tab and Ctrl+Tab act on: the deformer panel's selection if it is a skin, else the
/// scene's first skin.
fn target_skin(scene: &Scene, state: &EditorState) -> Option<DeformerId> {
    crate::app::timeline::skin_index(scene, state.deformer).map(|i| scene.deformers[i].id())
}

impl Rig {
    /// Whether a joint transform is in progress (the history waits for its end).
    pub fn is_busy(&self) -> bool {
        self.modal.is_some() || self.swallow || self.gizmo_drag.is_some()
    }

    /// The joint clicked last.
    pub fn active(&self) -> Option<JointId> {
        self.active
    }

    /// The skin's weights: the computation in flight and its result.
    pub fn weights(&self) -> &weights::Weights {
        &self.weights
    }

    /// The skin's weights, for the properties panel.
    pub fn weights_mut(&mut self) -> &mut weights::Weights {
        &mut self.weights
    }

    /// The weights view the viewport draws this frame (the selected bone's current weights,
    /// while the view is on).
    pub fn weights_view(&self) -> Option<WeightsView> {
        self.weights_view.clone()
    }

    /// Switches modes on Tab (edit ↔ object; pose → edit) and Ctrl+Tab (pose ↔ object; edit →
    /// pose); in edit mode G moves and X or Delete deletes the selected joints, in pose mode R
    /// turns and G moves them; steps the joint transform in progress. Takes the keys it uses before the
    /// shortcuts see them.
    pub fn keys(&mut self, ctx: &egui::Context, scene: &mut Scene, state: &mut EditorState) {
        if self.swallow && ctx.input(|i| !i.pointer.any_down() && !i.pointer.any_released()) {
            self.swallow = false;
        }
        self.forget_missing(scene, state);
        if self.gizmo_drag.is_some() {
            // Escape (taken from the shortcuts) or a right click cancels a gizmo drag; the
            // pointer is the gizmo's until released.
            let cancel = ctx.input_mut(|i| {
                i.consume_key(Modifiers::NONE, Key::Escape)
                    || i.pointer.button_pressed(egui::PointerButton::Secondary)
            });
            if let Some(drag) = self.gizmo_drag.take_if(|_| cancel) {
                drag.cancel(scene);
                self.swallow = true;
            }
            return;
        }
        if let Some(modal) = self.modal.as_mut() {
            let Some((_, view)) = self.view else { return };
            let outcome = modal.update(ctx, &view, scene);
            state.notice = Some(modal.status());
            if outcome != Outcome::Going {
                self.modal = None;
                state.notice = self.saved_notice.take().flatten();
                self.swallow = ctx.input(|i| i.pointer.any_pressed());
            }
            return;
        }
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let pressed = |modifiers, key| ctx.input_mut(|i| i.consume_key(modifiers, key));
        if pressed(Modifiers::COMMAND, Key::Tab) {
            let next = match state.rig_mode {
                RigMode::Pose(_) => Some(RigMode::Object),
                _ => target_skin(scene, state).map(RigMode::Pose),
            };
            self.switch(scene, state, next);
        } else if pressed(Modifiers::NONE, Key::Tab) {
            let next = match state.rig_mode {
                RigMode::Edit(_) => Some(RigMode::Object),
                _ => target_skin(scene, state).map(RigMode::Edit),
            };
            self.switch(scene, state, next);
        }
        let Some(id) = state.rig_mode.skin() else {
            return;
        };
        let edit = matches!(state.rig_mode, RigMode::Edit(_));
        if edit && (pressed(Modifiers::NONE, Key::X) || pressed(Modifiers::NONE, Key::Delete)) {
            self.delete(scene, state, id);
        }
        let kind = if edit {
            pressed(Modifiers::NONE, Key::G).then_some(JointKind::Move)
        } else if pressed(Modifiers::NONE, Key::G) {
            Some(JointKind::PoseMove)
        } else {
            pressed(Modifiers::NONE, Key::R).then_some(JointKind::Turn)
        };
        if let Some(kind) = kind {
            self.start_modal(ctx, scene, state, id, kind);
        }
        if pressed(Modifiers::NONE, Key::Escape) {
            state.selected_joints.clear();
        }
    }

    /// Enters `next` (a mode, or `None`: no skin to rig, said in the status bar).
    fn switch(&mut self, scene: &Scene, state: &mut EditorState, next: Option<RigMode>) {
        let Some(next) = next else {
            state.notice = Some("no skin to rig: the scene has no skin deformer".to_owned());
            return;
        };
        if state.rig_mode == RigMode::Object && next != RigMode::Object {
            // The skeleton takes the viewport's clicks and keys: no brush stays selected.
            state.select(None);
        }
        if next.skin() != state.rig_mode.skin() {
            state.selected_joints.clear();
        }
        state.rig_mode = next;
        if let Some((_, skin)) = next.skin().and_then(|id| skeleton::skin(scene, id)) {
            state.notice = Some(format!(
                "{}: {} (Tab: edit mode, Ctrl+Tab: pose mode)",
                next.label(),
                counted(skin.joints.len(), "joint", "joints")
            ));
        } else {
            state.notice = None;
        }
    }

    /// Back to object mode when the skin is gone (undo, a deleted deformer); selected joints
    /// that are no longer in it are forgotten.
    fn forget_missing(&mut self, scene: &Scene, state: &mut EditorState) {
        let Some(id) = state.rig_mode.skin() else {
            return;
        };
        match skeleton::skin(scene, id) {
            None => {
                state.rig_mode = RigMode::Object;
                state.selected_joints.clear();
                self.modal = None;
            }
            Some((_, skin)) => {
                let present = |j: &JointId| skin.joints.iter().any(|joint| joint.id == *j);
                state.selected_joints.retain(present);
                if !self.active.as_ref().is_some_and(present) {
                    self.active = None;
                }
            }
        }
    }

    fn delete(&mut self, scene: &mut Scene, state: &mut EditorState, id: DeformerId) {
        if state.selected_joints.is_empty() {
            return;
        }
        match skeleton::delete_joints(scene, id, &state.selected_joints) {
            Ok(()) => state.selected_joints.clear(),
            Err(e) => state.notice = Some(format!("cannot delete the joints: {e}")),
        }
    }

    fn start_modal(
        &mut self,
        ctx: &egui::Context,
        scene: &Scene,
        state: &mut EditorState,
        id: DeformerId,
        kind: JointKind,
    ) {
        let Some((rect, _)) = self.view else { return };
        let Some(pointer) = ctx.pointer_hover_pos().filter(|p| rect.contains(*p)) else {
            return;
        };
        let Some((_, skin)) = skeleton::skin(scene, id) else {
            return;
        };
        let at = Vec2::new(pointer.x, pointer.y);
        let ids = &state.selected_joints;
        if let Some(modal) = JointModal::new(kind, scene, skin, ids, self.active, at) {
            self.saved_notice = Some(state.notice.take());
            state.notice = Some(modal.status());
            self.modal = Some(modal);
        }
    }

    /// In edit and pose mode: draws the skeleton and the mode header over
    /// the viewport at `rect`, and takes its clicks (select a joint; in edit mode, a click on
    /// the surface adds one); in pose mode with the toolbar's Rotate `tool`, the rotation gizmo
    /// on the selected joints (`local`: the active joint's own axes).
    pub fn viewport_ui(
        &mut self,
        ui: &mut egui::Ui,
        rect: egui::Rect,
        scene: &mut Scene,
        state: &mut EditorState,
        (tool, local): (Tool, bool),
    ) {
        let ppp = ui.ctx().pixels_per_point();
        let px = |v: f32| (v * ppp).round().max(1.0) as u32;
        let pixels = [px(rect.width()), px(rect.height())];
        let camera = fit_width(state.camera.camera(), pixels[0], pixels[1]);
        let min = Vec2::new(rect.min.x, rect.min.y);
        let view = View::new(&camera, pixels, min, Vec2::new(rect.width(), rect.height()));
        self.view = Some((rect, view));
        self.weights_frame(ui, rect, scene, state);
        let Some(id) = state.rig_mode.skin() else {
            return;
        };
        let Some((_, skin)) = skeleton::skin(scene, id) else {
            return;
        };
        let space = match state.rig_mode {
            RigMode::Edit(_) => Space::Rest,
            _ => Space::Posed,
        };
        let bones = skeleton::bones(skin, space);
        let projection = super::overlays::Projection::new(&camera, pixels, rect);

        let sense = if self.is_busy() {
            egui::Sense::click_and_drag()
        } else {
            egui::Sense::click()
        };
        let response = ui.interact(rect, egui::Id::unique("sinew rig viewport"), sense);
        if !self.is_busy()
            && let Some(pos) = response
                .clicked()
                .then(|| response.interact_pointer_pos())
                .flatten()
        {
            let shift = ui.input(|i| i.modifiers.shift);
            let hit = nearest_bone(&bones, &view, Vec2::new(pos.x, pos.y));
            let joint = hit.map(|j| skin.joints[j].id);
            match (joint, state.rig_mode) {
                (Some(joint), _) => self.select(state, joint, shift),
                (None, RigMode::Edit(_)) => {
                    let request = PickRequest {
                        scene: Arc::new(state.drawn_scene(scene).unwrap_or_else(|| scene.clone())),
                        camera,
                        size: (pixels[0], pixels[1]),
                        pixel: pixel_at(pos, rect, ppp, (pixels[0], pixels[1])),
                        purpose: PickPurpose::Cursor,
                    };
                    self.add_on_surface(scene, state, id, &request);
                }
                (None, _) if !shift => state.selected_joints.clear(),
                (None, _) => {}
            }
        }

        let Some((_, skin)) = skeleton::skin(scene, id) else {
            return;
        };
        let bones = skeleton::bones(skin, space);
        let chain = skeleton::chain(skin, &state.selected_joints);
        let drawn: Vec<_> = bones
            .iter()
            .map(|b| {
                let highlight = if state.selected_joints.contains(&skin.joints[b.joint].id) {
                    Highlight::Selected
                } else if chain[b.joint] {
                    Highlight::Chain
                } else {
                    Highlight::None
                };
                (*b, highlight)
            })
            .collect();
        bones::paint(&ui.painter_at(rect), &projection, &drawn);
        if matches!(state.rig_mode, RigMode::Pose(_))
            && tool == Tool::Rotate
            && self.modal.is_none()
        {
            let skin = skin.clone();
            let input = joint_gizmo::GizmoInput {
                rect,
                view,
                skin: &skin,
                ids: &state.selected_joints,
                active: self.active,
                local,
            };
            joint_gizmo::gizmo_ui(ui, &input, scene, &mut self.gizmo_drag);
        } else {
            self.gizmo_drag = None;
        }
        let mut mode = state.rig_mode;
        panel::header_ui(ui, rect, &mut mode);
        if mode != state.rig_mode {
            let next = (mode != RigMode::Object).then_some(mode);
            self.switch(scene, state, next.or(Some(RigMode::Object)));
        }
    }

    /// Takes a finished weight computation (asking for frames while one runs), and shows the
    /// weights view's legend when the view is drawn.
    fn weights_frame(
        &mut self,
        ui: &mut egui::Ui,
        rect: egui::Rect,
        scene: &Scene,
        state: &EditorState,
    ) {
        self.weights.poll();
        if self.weights.is_running() {
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(50));
        }
        self.weights_view = self.weights.view(scene, state);
        let Some(view) = &self.weights_view else {
            return;
        };
        let name = state
            .rig_mode
            .skin()
            .and_then(|id| skeleton::skin(scene, id))
            .and_then(|(_, skin)| skin.joints.get(view.joint))
            .map_or(String::new(), |j| j.name.clone());
        super::overlays::weights::legend(ui, super::overlays::legend_corner(rect), &name);
    }

    /// Selects `joint` alone, or with `add` (Shift) adds it to the selection or takes it out.
    fn select(&mut self, state: &mut EditorState, joint: JointId, add: bool) {
        if !add {
            state.selected_joints.clear();
        }
        if add && state.selected_joints.remove(&joint) {
            if self.active == Some(joint) {
                self.active = state.selected_joints.last().copied();
            }
            return;
        }
        state.selected_joints.insert(joint);
        self.active = Some(joint);
    }

    /// Adds a joint inside the shape under `request`'s pixel (halfway between where the ray
    /// enters and leaves it), parented to the active joint, and selects it.
    fn add_on_surface(
        &mut self,
        scene: &mut Scene,
        state: &mut EditorState,
        id: DeformerId,
        request: &PickRequest,
    ) {
        let Some(hit) = pick_now(request) else {
            state.notice = Some(
                "joints are added in undeformed views only: hide the other deformers".to_owned(),
            );
            return;
        };
        let hit = match hit {
            Ok(Some(hit)) => hit,
            Ok(None) => {
                state.selected_joints.clear();
                return;
            }
            Err(e) => {
                state.notice = Some(format!("cannot pick: {e}"));
                return;
            }
        };
        let dir = (hit.point - request.camera.eye).normalize();
        let at = match place::inside(&request.scene, hit.point, dir) {
            Ok(at) => at,
            Err(e) => {
                state.notice = Some(format!("cannot place the joint: {e}"));
                return;
            }
        };
        let parent = self
            .active
            .filter(|a| state.selected_joints.contains(a))
            .or_else(|| state.selected_joints.last().copied());
        match skeleton::add_joint(scene, id, parent, at) {
            Ok(joint) => {
                state.selected_joints = [joint].into();
                self.active = Some(joint);
            }
            Err(e) => state.notice = Some(format!("cannot add a joint: {e}")),
        }
    }
}

/// The joint under `pointer` on screen: the joint whose drawn circle (its bone's head) is
/// nearest within [`HEAD_RADIUS`], else the one whose bone passes nearest within
/// [`PICK_RADIUS`].
fn nearest_bone(bones: &[skeleton::Bone], view: &View, pointer: Vec2) -> Option<usize> {
    let nearest = |radius: f32, distance: &dyn Fn(Vec2, Vec2) -> f32| {
        bones
            .iter()
            .filter_map(|b| {
                let d = distance(view.project(b.head)?, view.project(b.tail)?);
                (d <= radius).then_some((b.joint, d))
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .map(|(j, _)| j)
    };
    let to_head = |a: Vec2, _: Vec2| pointer.distance(a);
    let to_bone = |a: Vec2, c: Vec2| crate::app::transform::math::to_segment(pointer, a, c);
    nearest(HEAD_RADIUS, &to_head).or_else(|| nearest(PICK_RADIUS, &to_bone))
}
