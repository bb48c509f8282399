//! What the handles drawn over the viewport share (the Kelvinlet gizmo, the FFD cage, the joint
//! gizmo, the twist and bend handles): how near the pointer must be to take one, the colour of
//! the one under the pointer, the small target that takes a press on a handle from the
//! viewport beneath it, and a deformer handle's drag step: this frame's pointer and the edited
//! deformer put in the stack through the loader's check.

use super::check::commit;
use super::editor_state::EditorState;
use eframe::egui::{self, Color32};
use glam::Vec2;
use sinew_core::deform::Deformer;
use sinew_core::id::DeformerId;
use sinew_core::scene::Scene;

/// How near a handle the pointer must be to take it, in points.
pub const HIT_POINTS: f32 = 7.0;
/// The handle under the pointer or being dragged (the transform gizmo's highlight).
pub const HOT: Color32 = Color32::from_rgb(255, 220, 90);
/// The side of the press target under the pointer, in points.
const TARGET_POINTS: f32 = 16.0;

/// Puts a small drag target (`salt` names it) under the pointer at `pointer`, so a press there
/// goes to the handle under it rather than to the viewport's click (selection) beneath; call it
/// each frame a handle is under the pointer or dragged (egui hit-tests the last frame's
/// targets, so the pointer must rest on it). Returns where the press began when a drag by the
/// primary button started on it this frame.
pub fn handle_press(ui: &mut egui::Ui, pointer: egui::Pos2, salt: &str) -> Option<Vec2> {
    let target = egui::Rect::from_center_size(pointer, egui::vec2(TARGET_POINTS, TARGET_POINTS));
    let response = ui.interact(target, egui::Id::unique(salt), egui::Sense::drag());
    response
        .drag_started_by(egui::PointerButton::Primary)
        .then(|| {
            let origin = ui.input(|i| i.pointer.press_origin()).unwrap_or(pointer);
            Vec2::new(origin.x, origin.y)
        })
}

/// What the pointer does this frame, for a handle drag in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DragFrame {
    /// The primary button is still held (released: the drag ends).
    pub down: bool,
    /// The secondary button was pressed: the drag is cancelled.
    pub cancel: bool,
    /// Shift is held.
    pub shift: bool,
    /// Ctrl (Cmd) is held: snapping.
    pub snapping: bool,
    /// The pointer, where egui has one.
    pub pointer: Option<Vec2>,
}

impl DragFrame {
    /// This frame's pointer in `ctx`.
    pub fn read(ctx: &egui::Context) -> Self {
        ctx.input(|i| Self {
            down: i.pointer.primary_down(),
            cancel: i.pointer.secondary_pressed(),
            shift: i.modifiers.shift,
            snapping: i.modifiers.command,
            pointer: i.pointer.latest_pos().map(|p| Vec2::new(p.x, p.y)),
        })
    }
}

/// The index in `scene`'s stack of the deformer `id`.
pub fn deformer_index(scene: &Scene, id: DeformerId) -> Option<usize> {
    scene.deformers.iter().position(|d| d.id() == id)
}

/// Puts `edited` in place of the stack's deformer `i` when it differs and the scene with it
/// passes the loader's check; otherwise the loader's message goes to the status bar and the
/// stack stays as it was.
pub fn commit_deformer(scene: &mut Scene, state: &mut EditorState, i: usize, edited: Deformer) {
    if edited != scene.deformers[i]
        && let Err(e) = commit(scene, |s| s.deformers[i] = edited)
    {
        state.notice = Some(e.to_string());
    }
}
