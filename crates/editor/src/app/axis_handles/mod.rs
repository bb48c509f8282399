//! The twist and bend handles in the viewport.
//!
//! With a twist or a bend selected in the deformer panel (and the panel shown), its
//! handles (`gizmo`) are drawn over the viewport: the axis through the origin with an arrow one
//! unit long, the angle dial showing the turn (or the bend) over that unit, and a bend's range
//! ends on the axis. Dragging the origin moves it in the view's plane, the arrow's tip re-aims
//! the axis, the dial's handle sets the rate from the angle it is turned to, a range end slides
//! along the axis (`drag`); Ctrl snaps (0.1 units, 15° per unit). Each drag is one undo
//! step, every step checked with the loader's rules (a refused value never enters the project;
//! its message goes to the status bar); Escape or a right click puts the stack back exactly.

mod drag;
mod geometry;
mod gizmo;

pub use geometry::{BEND_DIAL_RADIUS, Dial, TWIST_DIAL_RADIUS, UNIT, dial};

use super::editor_state::EditorState;
use super::transform::math::View;
use super::viewport_handles::{DragFrame, commit_deformer, deformer_index, handle_press};
use drag::{DialTurn, Handle, Motion, dragged};
use eframe::egui;
use gizmo::AxisGizmo;
use glam::Vec2;
use sinew_core::deform::Deformer;
use sinew_core::id::DeformerId;
use sinew_core::scene::Scene;

/// A drag of one handle in progress.
#[derive(Debug, Clone)]
struct Drag {
    id: DeformerId,
    handle: Handle,
    /// The deformer as the drag found it: every step is measured from it.
    start: Deformer,
    press: Vec2,
    turn: DialTurn,
    /// The stack before the drag, for Escape and a right click.
    before: Vec<Deformer>,
}

/// The twist and bend handles' state: the drag in progress, if any.
#[derive(Debug, Default)]
pub struct AxisHandles {
    drag: Option<Drag>,
}

/// The selected deformer, when it is a twist or a bend.
fn selected(scene: &Scene, state: &EditorState) -> Option<Deformer> {
    let id = state.deformer?;
    let d = scene.deformers.iter().find(|d| d.id() == id)?;
    matches!(d, Deformer::Twist(_) | Deformer::Bend(_)).then(|| d.clone())
}

impl AxisHandles {
    /// Whether a drag is in progress (the history waits for its end).
    pub fn is_dragging(&self) -> bool {
        self.drag.is_some()
    }

    /// Escape cancels a drag in progress (taken before the shortcuts see it, so it does not
    /// also deselect).
    pub fn keys(&mut self, ctx: &egui::Context, scene: &mut Scene) {
        if self.drag.is_some()
            && ctx.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::Escape))
        {
            self.cancel(scene);
        }
    }

    fn cancel(&mut self, scene: &mut Scene) {
        if let Some(drag) = self.drag.take() {
            scene.deformers = drag.before;
        }
    }

    /// Over the viewport at `rect` (drawn with `view`): steps the drag in progress, and draws
    /// and takes the selected twist's or bend's handles while the deformer panel is shown.
    pub fn viewport_ui(
        &mut self,
        ui: &mut egui::Ui,
        rect: egui::Rect,
        view: View,
        scene: &mut Scene,
        state: &mut EditorState,
    ) {
        let ctx = ui.ctx().clone();
        self.step(&ctx, &view, scene, state);
        if !state.persisted.panels.deformers {
            self.cancel(scene);
            return;
        }
        let Some(gizmo) = selected(scene, state).and_then(|d| AxisGizmo::new(view, &d)) else {
            return;
        };
        let pointer = ctx.pointer_hover_pos().filter(|p| rect.contains(*p));
        let alt = ui.input(|i| i.modifiers.alt);
        let hovered = pointer
            .filter(|_| !alt && self.drag.is_none())
            .and_then(|p| gizmo.hit(Vec2::new(p.x, p.y)));
        if let (Some(p), Some(handle)) = (pointer, hovered)
            && let Some(at) = handle_press(ui, p, "sinew axis handles")
            && let Some(start) = selected(scene, state)
            && let Some(dial) = geometry::dial(&start)
        {
            self.drag = Some(Drag {
                id: start.id(),
                handle: gizmo.hit(at).unwrap_or(handle),
                turn: DialTurn::new(&dial, &view, at),
                start,
                press: at,
                before: scene.deformers.clone(),
            });
            self.step(&ctx, &view, scene, state);
        }
        let hot = self.drag.as_ref().map(|d| d.handle).or(hovered);
        // Drawn as the deformer is now (after this frame's step).
        if let Some(gizmo) = selected(scene, state).and_then(|d| AxisGizmo::new(view, &d)) {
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
            self.cancel(scene);
            return;
        }
        let Some(i) = deformer_index(scene, drag.id) else {
            self.drag = None;
            return;
        };
        if let (Some(now), Some(dial)) = (input.pointer, geometry::dial(&drag.start)) {
            let motion = Motion {
                press: drag.press,
                now,
                turned: drag.turn.step(&dial, view, now),
                snapping: input.snapping,
            };
            let moved = dragged(&drag.start, drag.handle, view, motion);
            commit_deformer(scene, state, i, moved);
        }
        if !input.down {
            self.drag = None;
        }
    }
}
