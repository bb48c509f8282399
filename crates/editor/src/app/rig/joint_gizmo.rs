//! The rotation gizmo on the selected joints in pose mode (the toolbar's Rotate tool): the
//! brushes' gizmo (`transform::Gizmo`) at the joints' mean posed position, with the world's axes
//! or, with Local, the active joint's own. Dragging a ring turns the joints about that axis,
//! the outer ring about the view's axis, as R does; Escape or a right click cancels the drag
//! (`Rig::keys`).

use super::joint_modal::{self, JointKind, JointModal};
use crate::app::transform::math::View;
use crate::app::transform::{Constraint, Gizmo, Handle, Kind};
use crate::app::viewport_handles::handle_press;
use eframe::egui;
use glam::{Vec2, Vec3};
use sinew_core::deform::Skin;
use sinew_core::id::JointId;
use sinew_core::scene::Scene;
use std::collections::BTreeSet;

/// A ring drag in progress.
#[derive(Debug, Clone)]
pub struct JointDrag {
    handle: Handle,
    modal: JointModal,
}

impl JointDrag {
    /// Ends the drag, putting the project back as it found it.
    pub fn cancel(self, scene: &mut Scene) {
        self.modal.cancel(scene);
    }
}

/// What the joint gizmo acts on this frame.
pub struct GizmoInput<'a> {
    /// The viewport's rectangle and projection.
    pub rect: egui::Rect,
    /// The projection of the viewport.
    pub view: View,
    /// The skin in the project now.
    pub skin: &'a Skin,
    /// The selected joints.
    pub ids: &'a BTreeSet<JointId>,
    /// The joint clicked last (its own axes for Local).
    pub active: Option<JointId>,
    /// The gizmo's axes are the active joint's own.
    pub local: bool,
}

/// Draws the rotation gizmo on the selected joints and turns them by a ring drag (`drag` holds
/// the drag between frames).
pub fn gizmo_ui(
    ui: &mut egui::Ui,
    input: &GizmoInput<'_>,
    scene: &mut Scene,
    drag: &mut Option<JointDrag>,
) {
    let Some((pivot, own)) =
        joint_modal::frame(JointKind::Turn, input.skin, input.ids, input.active)
    else {
        *drag = None;
        return;
    };
    let axes = if input.local {
        [Vec3::X, Vec3::Y, Vec3::Z].map(|a| own * a)
    } else {
        [Vec3::X, Vec3::Y, Vec3::Z]
    };
    // During a drag the gizmo stays where the drag began.
    let origin = drag.as_ref().map_or(pivot, |d| d.modal.pivot());
    let Some(gizmo) = Gizmo::new(Kind::Rotate, input.view, origin, axes) else {
        return;
    };
    let pointer = ui
        .ctx()
        .pointer_hover_pos()
        .filter(|p| input.rect.contains(*p));
    let hovered = pointer.and_then(|p| gizmo.hit(Vec2::new(p.x, p.y)));
    if let Some(p) = pointer.filter(|_| hovered.is_some() || drag.is_some()) {
        if let Some(start) = handle_press(ui, p, "sinew joint gizmo") {
            let handle = gizmo.hit(start).or(hovered);
            *drag = handle.and_then(|handle| {
                let mut modal = JointModal::new(
                    JointKind::Turn,
                    scene,
                    input.skin,
                    input.ids,
                    input.active,
                    start,
                )?;
                modal.set_constraint(match handle {
                    Handle::Axis(axis) => Some(Constraint {
                        axis,
                        local: input.local,
                    }),
                    Handle::Free => None,
                });
                Some(JointDrag { handle, modal })
            });
        }
        if let Some(d) = drag.as_mut() {
            let snapping = ui.input(|i| i.modifiers.command);
            d.modal
                .follow(&input.view, Some(Vec2::new(p.x, p.y)), snapping, scene);
        }
    }
    if drag.is_some() && !ui.input(|i| i.pointer.primary_down()) {
        *drag = None;
    }
    let hot = drag.as_ref().map(|d| d.handle).or(hovered);
    gizmo.paint(&ui.painter_at(input.rect), hot);
}
