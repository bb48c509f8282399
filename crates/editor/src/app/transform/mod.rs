//! Moving, turning and scaling the selected brushes in the viewport: the gizmo (picked from a
//! small toolbar in the viewport's bottom-right corner, with the world's or the brush's own axes), Blender's
//! keyboard transforms (G, R, S), and mirror editing (the toolbar's Mirror X/Y/Z). Several
//! selected brushes move together, turning and scaling about the toolbar's pivot (the median
//! point by default; `session::Session`).
//!
//! The editor calls [`Sculpt`] at four points of each frame: [`Sculpt::keys`] before the panels
//! (a keyboard transform takes the keys before the shortcuts see them), [`Sculpt::viewport_ui`]
//! over the viewport image, [`Sculpt::mirror_edits`] once the panels made their edits (before
//! undo or a tree change could be taken for one), and [`Sculpt::end_frame`] after the history
//! settled. While a transform is in progress [`Sculpt::is_busy`] holds the history back, so a
//! whole gizmo drag or keyboard transform is one undo step.

mod gizmo;
pub mod math;
mod modal;
mod session;

pub use gizmo::ARROW_POINTS;
pub(crate) use gizmo::{Gizmo, Handle};
pub(crate) use modal::{Outcome, Typing};
pub use session::{Constraint, Kind, MOVE_STEP, Pivot, ROTATE_STEP, SCALE_STEP};
pub(crate) use session::{frame_inside, parent_frame};

use super::brush_path::BrushPath;
use super::editor_state::EditorState;
use super::mirror::{MirrorAxis, MirrorFollow};
use super::viewport::fit_width;
use eframe::egui;
use glam::{Vec2, Vec3};
use math::View;
use modal::Modal;
use session::Session;
use sinew_core::scene::Scene;

/// The viewport tool: a gizmo of one kind, or none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Tool {
    /// Clicks select; no gizmo (Blender's default tool).
    #[default]
    Select,
    /// The move gizmo.
    Move,
    /// The rotate gizmo.
    Rotate,
    /// The scale gizmo.
    Scale,
    /// Press and drag on the surface to grab it with a new Kelvinlet (`app::kelvinlet_tool`).
    Kelvinlet,
    /// Pick and move the selected lattice's control points (`app::ffd_tool`).
    Ffd,
}

impl Tool {
    const ALL: [Tool; 6] = [
        Tool::Select,
        Tool::Move,
        Tool::Rotate,
        Tool::Scale,
        Tool::Kelvinlet,
        Tool::Ffd,
    ];

    fn kind(self) -> Option<Kind> {
        match self {
            Tool::Select | Tool::Kelvinlet | Tool::Ffd => None,
            Tool::Move => Some(Kind::Move),
            Tool::Rotate => Some(Kind::Rotate),
            Tool::Scale => Some(Kind::Scale),
        }
    }

    fn label(self) -> &'static str {
        match self {
            Tool::Select => "Select",
            Tool::Move => "Move",
            Tool::Rotate => "Rotate",
            Tool::Scale => "Scale",
            Tool::Kelvinlet => "Kelvinlet",
            Tool::Ffd => "FFD",
        }
    }
}

/// A gizmo drag in progress.
#[derive(Debug, Clone)]
struct Drag {
    handle: Handle,
    kind: Kind,
    session: Session,
    /// The project when the drag began, put back when Escape or a right click cancels it.
    start_scene: Scene,
}

/// Whether Escape (taken from the shortcuts) or a right click cancels a gizmo drag this frame.
fn cancels(ctx: &egui::Context) -> bool {
    let escape = ctx.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::Escape));
    escape || ctx.input(|i| i.pointer.button_pressed(egui::PointerButton::Secondary))
}

/// The transform tools' state and what they are doing.
#[derive(Debug, Default)]
pub struct Sculpt {
    /// The viewport tool.
    pub tool: Tool,
    /// Gizmo axes are the brush's own rather than the world's.
    pub local: bool,
    /// What turns and scales are about.
    pub pivot: Pivot,
    /// Mirror editing across this axis's plane, when on.
    pub mirror: Option<MirrorAxis>,
    /// The viewport as last drawn.
    view: Option<(egui::Rect, View)>,
    drag: Option<Drag>,
    modal: Option<Modal>,
    /// The status bar's message before the keyboard transform took it.
    saved_notice: Option<Option<String>>,
    /// A click ended a keyboard transform: the pointer is the transform's until released.
    swallow: bool,
    follow: MirrorFollow,
    /// The toolbar's size as last laid out (its corner is placed by it).
    toolbar_size: Option<egui::Vec2>,
}

impl Sculpt {
    /// Whether a transform is in progress (the history waits for its end).
    pub fn is_busy(&self) -> bool {
        self.modal.is_some() || self.drag.is_some() || self.swallow
    }

    /// The viewport's rectangle and projection as last drawn (for tests that aim at the gizmo).
    pub fn view(&self) -> Option<(egui::Rect, View)> {
        self.view
    }

    /// Starts a keyboard transform when G, R or S is pressed over the viewport, and steps the
    /// one in progress by this frame's keys and pointer.
    pub fn keys(&mut self, ctx: &egui::Context, scene: &mut Scene, state: &mut EditorState) {
        if self.swallow && ctx.input(|i| !i.pointer.any_down() && !i.pointer.any_released()) {
            self.swallow = false;
        }
        if self.drag.is_some() && cancels(ctx) {
            // As Blender's: the drag ends and the project is put back exactly; the pointer is
            // the gizmo's until released.
            if let Some(drag) = self.drag.take() {
                *scene = drag.start_scene;
            }
            self.swallow = true;
            return;
        }
        if self.modal.is_none() {
            self.start_modal(ctx, scene, state);
        }
        let (Some(modal), Some((_, view))) = (self.modal.as_mut(), self.view) else {
            return;
        };
        let outcome = modal.update(ctx, &view, scene);
        state.notice = Some(modal.status());
        if outcome != Outcome::Going {
            self.modal = None;
            state.notice = self.saved_notice.take().flatten();
            self.swallow = ctx.input(|i| i.pointer.any_pressed());
        }
    }

    fn start_modal(&mut self, ctx: &egui::Context, scene: &Scene, state: &mut EditorState) {
        let Some((rect, _)) = self.view else { return };
        let selected: Vec<BrushPath> = state.selected().cloned().collect();
        if selected.is_empty() {
            return;
        }
        let pointer = ctx.pointer_hover_pos().filter(|p| rect.contains(*p));
        if self.drag.is_some() || ctx.egui_wants_keyboard_input() {
            return;
        }
        let Some(pointer) = pointer else { return };
        let kind = ctx.input_mut(|i| {
            let mut found = None;
            i.events.retain(|e| match e {
                egui::Event::Key {
                    key,
                    pressed: true,
                    modifiers,
                    ..
                } if found.is_none() && modifiers.is_none() => {
                    found = modal::KEYS
                        .iter()
                        .find(|(k, _)| k == key)
                        .map(|(_, kind)| *kind);
                    found.is_none()
                }
                _ => true,
            });
            found
        });
        let Some(kind) = kind else { return };
        let pointer = Vec2::new(pointer.x, pointer.y);
        if let Some(session) = Session::begin(scene, &selected, pointer, self.pivot, state.cursor) {
            self.modal = Some(Modal::new(kind, session, scene));
            self.saved_notice = Some(state.notice.take());
        }
    }

    /// Makes the selected brushes' mirror partners follow this frame's edits of them.
    pub fn mirror_edits(&mut self, scene: &mut Scene) {
        self.follow.apply(scene, self.mirror);
    }

    /// Ends the frame: between edits, takes the selection as the state mirror edits start from.
    pub fn end_frame(&mut self, scene: &Scene, state: &EditorState, interacting: bool) {
        if !interacting {
            let selected: Vec<BrushPath> = state.selected().cloned().collect();
            self.follow.rebase(scene, &selected, self.mirror);
        }
    }

    /// Draws the gizmo and the toolbar over the viewport at `rect`, and moves the selected
    /// brushes by a gizmo drag.
    pub fn viewport_ui(
        &mut self,
        ui: &mut egui::Ui,
        rect: egui::Rect,
        scene: &mut Scene,
        state: &EditorState,
    ) {
        let ppp = ui.ctx().pixels_per_point();
        // The traced image's size, as the viewport asks the worker for it.
        let px = |v: f32| (v * ppp).round().max(1.0) as u32;
        let pixels = [px(rect.width()), px(rect.height())];
        let camera = fit_width(state.camera.camera(), pixels[0], pixels[1]);
        let view = View::new(
            &camera,
            pixels,
            Vec2::new(rect.min.x, rect.min.y),
            Vec2::new(rect.width(), rect.height()),
        );
        self.view = Some((rect, view));
        if self.modal.is_some() || self.swallow {
            // The pointer belongs to the keyboard transform: no clicks reach the viewport.
            ui.interact(
                rect,
                egui::Id::unique("sinew modal transform"),
                egui::Sense::click_and_drag(),
            );
        } else {
            self.gizmo_ui(ui, rect, view, scene, state);
        }
        self.toolbar_ui(ui, rect);
    }

    fn gizmo_ui(
        &mut self,
        ui: &mut egui::Ui,
        rect: egui::Rect,
        view: View,
        scene: &mut Scene,
        state: &EditorState,
    ) {
        let selected: Vec<BrushPath> = state.selected().cloned().collect();
        let (Some(kind), false) = (self.tool.kind(), selected.is_empty()) else {
            self.drag = None;
            return;
        };
        let (pivot, cursor) = (self.pivot, state.cursor);
        let Some(session) = Session::begin(scene, &selected, Vec2::ZERO, pivot, cursor) else {
            return;
        };
        // During a drag the gizmo stays where the drag began, as Blender's does.
        let at = self.drag.as_ref().map_or(&session, |d| &d.session);
        let axes = if self.local {
            [0, 1, 2].map(|axis| at.axis(Constraint { axis, local: true }))
        } else {
            [Vec3::X, Vec3::Y, Vec3::Z]
        };
        let Some(gizmo) = Gizmo::new(kind, view, at.origin, axes) else {
            return;
        };
        let pointer = ui.ctx().pointer_hover_pos().filter(|p| rect.contains(*p));
        let alt = ui.input(|i| i.modifiers.alt);
        let hovered = pointer
            .filter(|_| !alt)
            .and_then(|p| gizmo.hit(Vec2::new(p.x, p.y)));
        let id = egui::Id::unique("sinew gizmo");
        if let Some(p) = pointer.filter(|_| hovered.is_some() || self.drag.is_some()) {
            // A small target under the pointer takes the press from the viewport (its rect
            // is the last frame's when egui hit-tests, so the pointer must rest on it).
            let target = egui::Rect::from_center_size(p, egui::vec2(16.0, 16.0));
            let response = ui.interact(target, id, egui::Sense::drag());
            let snapping = ui.input(|i| i.modifiers.command);
            if response.drag_started_by(egui::PointerButton::Primary) {
                let origin = ui.input(|i| i.pointer.press_origin()).unwrap_or(p);
                let handle = gizmo.hit(Vec2::new(origin.x, origin.y)).or(hovered);
                self.drag = handle.and_then(|handle| {
                    let start = Vec2::new(origin.x, origin.y);
                    Some(Drag {
                        handle,
                        kind,
                        session: Session::begin(scene, &selected, start, pivot, cursor)?,
                        start_scene: scene.clone(),
                    })
                });
            }
            if let Some(drag) = self.drag.as_mut() {
                let constraint = match drag.handle {
                    Handle::Axis(axis) => Some(Constraint {
                        axis,
                        local: self.local,
                    }),
                    Handle::Free => None,
                };
                let at = Vec2::new(p.x, p.y);
                if let Some((change, _)) = drag
                    .session
                    .follow(drag.kind, constraint, &view, at, snapping)
                {
                    drag.session.apply(scene, change);
                }
            }
        }
        if self.drag.is_some() && !ui.input(|i| i.pointer.primary_down()) {
            self.drag = None;
        }
        let hot = self.drag.as_ref().map(|d| d.handle).or(hovered);
        gizmo.paint(&ui.painter_at(rect), hot);
    }

    /// The tool, orientation, pivot and mirror buttons in the viewport's bottom-right corner
    /// (the floor, out of the way of the shape and of the Overlays button above). Each row
    /// wraps where the viewport is narrower than it, so every button stays in view.
    fn toolbar_ui(&mut self, ui: &mut egui::Ui, rect: egui::Rect) {
        const MARGIN: f32 = 6.0;
        const PADDING: f32 = 3.0;
        let shown = egui::Area::new(egui::Id::unique("sinew transform toolbar"))
            .fixed_pos(rect.right_bottom() + egui::vec2(-MARGIN, -MARGIN))
            .pivot(egui::Align2::RIGHT_BOTTOM)
            .constrain_to(rect)
            .show(ui.ctx(), |ui| {
                egui::Frame::new()
                    .fill(egui::Color32::from_black_alpha(140))
                    .corner_radius(4.0)
                    .inner_margin(PADDING)
                    .show(ui, |ui| {
                        ui.set_max_width((rect.width() - 2.0 * (MARGIN + PADDING)).max(0.0));
                        ui.spacing_mut().item_spacing.x = 2.0;
                        // A button that does not fit its row goes to the next one whole.
                        ui.style_mut().wrap_mode = Some(egui::TextWrapMode::Extend);
                        ui.horizontal_wrapped(|ui| {
                            for tool in Tool::ALL {
                                ui.selectable_value(&mut self.tool, tool, tool.label());
                            }
                        });
                        ui.horizontal_wrapped(|ui| self.orientation_ui(ui));
                        ui.horizontal_wrapped(|ui| self.mirror_ui(ui));
                    });
            });
        // The area is placed by its size of the frame before: when the rows wrapped anew (the
        // viewport changed width), lay the frame out again rather than show it out of place.
        let size = shown.response.rect.size();
        if self.toolbar_size.is_some_and(|last| last != size) {
            ui.ctx().request_discard("the toolbar's rows wrapped anew");
        }
        self.toolbar_size = Some(size);
    }

    /// The toolbar's gizmo axes (Local) and pivot.
    fn orientation_ui(&mut self, ui: &mut egui::Ui) {
        ui.toggle_value(&mut self.local, "Local")
            .on_hover_text("Gizmo axes: the brush's own (on) or the world's");
        egui::ComboBox::from_label("Pivot")
            .selected_text(self.pivot.label())
            .show_ui(ui, |ui| {
                for pivot in Pivot::ALL {
                    ui.selectable_value(&mut self.pivot, pivot, pivot.label());
                }
            })
            .response
            .on_hover_text("What Rotate and Scale turn and scale the selected brushes about");
    }

    /// The toolbar's mirror axes.
    fn mirror_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("Mirror");
        for axis in MirrorAxis::ALL {
            let on = self.mirror == Some(axis);
            let across = axis.label().to_lowercase();
            let button = ui
                .selectable_label(on, axis.label())
                .on_hover_text(format!("Edit the brush's partner across {across} = 0 too"));
            if button.clicked() {
                self.mirror = (!on).then_some(axis);
            }
        }
    }
}
