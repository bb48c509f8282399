//! The Kelvinlet tool and gizmo.
//!
//! With the toolbar's **Kelvinlet** tool, a press on the surface asks the viewport for the
//! surface point under the pointer (`PickPurpose::KelvinletGrab`: at once in an undeformed
//! scene, from the picker thread a frame or more later in a deformed one). The answer appends a
//! new Kelvinlet grab centred there, its radius [`GRAB_RADIUS_POINTS`] on screen, selects it,
//! and starts a drag of its displacement from the pointer's position at that moment: the
//! displacement follows the pointer in the view's plane (Shift: along the view), the viewport
//! redrawing the deformed shape each frame. Release ends it as one undo step (a grab that moved
//! nothing is taken back); Escape or a right click cancels it, putting the stack back exactly.
//!
//! With a Kelvinlet selected in the deformer panel (and the panel shown, or the tool on), its
//! [gizmo](gizmo) is drawn, and each of its handles is dragged the same way: one undo step per
//! drag, every step checked with the loader's rules (a refused value never enters the project;
//! the loader's message goes to the status bar).

mod gizmo;

use gizmo::{Handle, KelvinletGizmo, dragged};

use super::check::commit;
use super::editor_state::EditorState;
use super::pick::PickAnswer;
use super::transform::math::View;
use super::viewport_handles::{DragFrame, commit_deformer, deformer_index, handle_press};
use eframe::egui;
use glam::{Vec2, Vec3};
use sinew_core::deform::{Deformer, Kelvinlet, KelvinletBrush};
use sinew_core::id::DeformerId;
use sinew_core::scene::Scene;

/// A new grab's radius, in viewport points at the picked point's depth: as Blender's sculpt
/// brushes, whose radius is 50 pixels on screen by default, it is set by how near the view is.
pub const GRAB_RADIUS_POINTS: f32 = 50.0;

/// A drag in progress: of a handle of one Kelvinlet, or of a new grab's displacement.
#[derive(Debug, Clone)]
struct Drag {
    id: DeformerId,
    handle: Handle,
    /// The pointer when the last step was taken.
    last: Vec2,
    /// The stack and the deformer selection before the drag, for Escape.
    before: (Vec<Deformer>, Option<DeformerId>),
    /// The drag made the Kelvinlet (a new grab).
    created: bool,
}

/// The Kelvinlet tool's state: the drag in progress, if any.
#[derive(Debug, Default)]
pub struct KelvinletTool {
    drag: Option<Drag>,
}

/// The selected deformer, when it is a Kelvinlet: its index and value.
fn selected(scene: &Scene, state: &EditorState) -> Option<(usize, Kelvinlet)> {
    let id = state.deformer?;
    scene
        .deformers
        .iter()
        .enumerate()
        .find_map(|(i, d)| match d {
            Deformer::Kelvinlet(k) if k.id == id => Some((i, k.clone())),
            _ => None,
        })
}

impl KelvinletTool {
    /// Whether a drag is in progress.
    pub fn is_dragging(&self) -> bool {
        self.drag.is_some()
    }

    /// Escape cancels a drag in progress (taken before the shortcuts see it, so it does not
    /// also deselect).
    pub fn keys(&mut self, ctx: &egui::Context, scene: &mut Scene, state: &mut EditorState) {
        if self.drag.is_some()
            && ctx.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::Escape))
        {
            self.cancel(scene, state);
        }
    }

    fn cancel(&mut self, scene: &mut Scene, state: &mut EditorState) {
        if let Some(drag) = self.drag.take() {
            (scene.deformers, state.deformer) = drag.before;
        }
    }

    /// Starts a new grab at the surface `picked` for a press with the tool, if the press is
    /// still held.
    fn start_grab(
        &mut self,
        ctx: &egui::Context,
        view: &View,
        scene: &mut Scene,
        state: &mut EditorState,
        picked: PickAnswer,
    ) {
        let held = ctx.input(|i| i.pointer.primary_down());
        let pointer = ctx.pointer_latest_pos();
        let (true, None, Some(pointer)) = (held, &self.drag, pointer) else {
            return;
        };
        let point = match picked.hit {
            Ok(Some(hit)) => hit.point,
            Ok(None) => {
                state.notice = Some("Kelvinlet: press on the shape to grab it".to_owned());
                return;
            }
            Err(message) => {
                state.notice = Some(format!("cannot pick: {message}"));
                return;
            }
        };
        let grab = Kelvinlet {
            centre: point,
            brush: KelvinletBrush::Grab {
                displacement: Vec3::ZERO,
            },
            radius: GRAB_RADIUS_POINTS * view.world_per_point(point),
            ..Kelvinlet::default()
        };
        let before = (scene.deformers.clone(), state.deformer);
        let id = grab.id;
        match commit(scene, |s| s.deformers.push(Deformer::Kelvinlet(grab))) {
            Ok(()) => {
                state.deformer = Some(id);
                state.deformer_error = None;
                self.drag = Some(Drag {
                    id,
                    handle: Handle::Displacement,
                    last: Vec2::new(pointer.x, pointer.y),
                    before,
                    created: true,
                });
            }
            Err(e) => state.notice = Some(e.to_string()),
        }
    }

    /// Over the viewport at `rect` (drawn with `view`): starts a grab from the viewport's
    /// `picked` answer for a press with the tool (`tool_on`), steps the drag in progress, and
    /// draws and takes the selected Kelvinlet's gizmo.
    #[allow(clippy::too_many_arguments)]
    pub fn viewport_ui(
        &mut self,
        ui: &mut egui::Ui,
        rect: egui::Rect,
        view: View,
        scene: &mut Scene,
        state: &mut EditorState,
        picked: Option<PickAnswer>,
        tool_on: bool,
    ) {
        let ctx = ui.ctx().clone();
        if let Some(picked) = picked.filter(|_| tool_on) {
            self.start_grab(&ctx, &view, scene, state, picked);
        }
        self.step(&ctx, &view, scene, state);
        let shown = tool_on || state.persisted.panels.deformers;
        let Some(gizmo) = selected(scene, state)
            .filter(|_| shown)
            .and_then(|(_, k)| KelvinletGizmo::new(view, &k))
        else {
            return;
        };
        let pointer = ctx.pointer_hover_pos().filter(|p| rect.contains(*p));
        let alt = ui.input(|i| i.modifiers.alt);
        let hovered = pointer
            .filter(|_| !alt && self.drag.is_none())
            .and_then(|p| gizmo.hit(Vec2::new(p.x, p.y)));
        if let (Some(p), Some(handle)) = (pointer, hovered)
            && let Some(at) = handle_press(ui, p, "sinew kelvinlet gizmo")
            && let Some(k) = selected(scene, state)
        {
            self.drag = Some(Drag {
                id: k.1.id,
                handle: gizmo.hit(at).unwrap_or(handle),
                last: at,
                before: (scene.deformers.clone(), state.deformer),
                created: false,
            });
            self.step(&ctx, &view, scene, state);
        }
        let hot = self.drag.as_ref().map(|d| d.handle).or(hovered);
        // Drawn as the Kelvinlet is now (after this frame's step).
        if let Some(gizmo) = selected(scene, state).and_then(|(_, k)| KelvinletGizmo::new(view, &k))
        {
            gizmo.paint(&ui.painter_at(rect), hot);
        }
    }

    /// Moves the dragged handle to the pointer; ends the drag on release, cancels it on a right
    /// click.
    fn step(
        &mut self,
        ctx: &egui::Context,
        view: &View,
        scene: &mut Scene,
        state: &mut EditorState,
    ) {
        let Some(drag) = self.drag.as_mut() else {
            return;
        };
        let input = DragFrame::read(ctx);
        if input.cancel {
            self.cancel(scene, state);
            return;
        }
        let Some(i) = deformer_index(scene, drag.id) else {
            self.drag = None;
            return;
        };
        if let (Some(now), Deformer::Kelvinlet(k)) = (input.pointer, &scene.deformers[i]) {
            let moved = dragged(k, drag.handle, view, drag.last, now, input.shift);
            drag.last = now;
            commit_deformer(scene, state, i, Deformer::Kelvinlet(moved));
        }
        if !input.down {
            let drag = self.drag.take().expect("a drag in progress");
            let still = matches!(
                &scene.deformers[i],
                Deformer::Kelvinlet(Kelvinlet {
                    brush: KelvinletBrush::Grab { displacement },
                    ..
                }) if *displacement == Vec3::ZERO
            );
            if drag.created && still {
                // A click without a drag adds nothing.
                (scene.deformers, state.deformer) = drag.before;
            }
        }
    }
}
