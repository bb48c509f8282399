//! The FFD tool: a lattice's control points picked and moved in the viewport.
//!
//! With an FFD selected in the deformer panel (and the panel shown, or the tool on), its
//! [cage](cage) is drawn over the shape. With the toolbar's **FFD** tool (which selects the
//! stack's last lattice when the panel shows another deformer), a click takes the control
//! point under the pointer (Shift: adds it or takes it out), a drag from elsewhere selects the
//! points inside its box (Shift: adds them), a click on nothing clears. Boundary points are
//! locked at rest by the format's rule: drawn as grey squares, never selected, and a click on
//! one says so (and, without Shift, clears the selection as a click on nothing does). The selected points move with the move gizmo at their mean position (an arrow:
//! along that world axis; the centre: in the view's plane) or with G (X, Y, Z and typed
//! distances as for brushes, see [`point_move`]). Each drag or G is one undo step, every step
//! checked with the loader's rules; Escape or a right click puts the lattice back exactly.
//!
//! A new lattice (Add > Deformer > FFD lattice) is fitted to the selected brushes' box; the
//! deformer panel's resolution fields resample its offsets ([`Ffd::resampled`]).

mod cage;
mod point_move;

use cage::Cage;
use point_move::{PointMove, lattice, mean_point};

use super::editor_state::EditorState;
use super::transform::math::View;
use super::transform::{Gizmo, Handle, Kind, Outcome};
use super::viewport_handles::handle_press;
use eframe::egui;
use glam::{Vec2, Vec3};
use sinew_core::deform::{Deformer, Ffd};
use sinew_core::id::DeformerId;
use sinew_core::scene::Scene;
use std::collections::BTreeSet;

/// How far the pointer may go between press and release for a click rather than a box, in
/// points.
const CLICK_SLOP: f32 = 3.0;

/// What the status bar says of a click on a boundary point.
pub const LOCKED_NOTICE: &str =
    "FFD: boundary points stay at rest (the format's rule, so space does not tear at the box)";

const BOX_FILL: egui::Color32 = egui::Color32::from_rgba_premultiplied(40, 60, 90, 60);
const BOX_STROKE: egui::Color32 = egui::Color32::from_rgb(140, 180, 240);

/// A move of points in progress.
#[derive(Debug, Clone)]
struct Moving {
    points: PointMove,
    /// The gizmo handle it was started by; `None` for G.
    handle: Option<Handle>,
}

/// The FFD tool's state: the selected control points and what is in progress.
#[derive(Debug, Default)]
pub struct FfdTool {
    /// The lattice the selected points belong to, with its resolution then (a change of
    /// either clears the selection).
    lattice: Option<(DeformerId, [u32; 3])>,
    /// The selected control points, as indices of the offsets; never a boundary point.
    selected: BTreeSet<usize>,
    /// A press on the viewport with the tool: where, and whether Shift was held.
    press: Option<(Vec2, bool)>,
    moving: Option<Moving>,
    /// The status bar's message before G took it.
    saved_notice: Option<Option<String>>,
    /// A click ended G: the pointer is the move's until released.
    swallow: bool,
}

/// The selected deformer, when it is a lattice.
fn selected_lattice<'a>(scene: &'a Scene, state: &EditorState) -> Option<&'a Ffd> {
    lattice(scene, state.deformer?).map(|(_, f)| f)
}

/// Whether `p` is over the viewport itself rather than a window or toolbar drawn over it.
fn on_viewport(ui: &egui::Ui, rect: egui::Rect, p: egui::Pos2) -> bool {
    rect.contains(p) && ui.ctx().layer_id_at(p).is_none_or(|l| l == ui.layer_id())
}

impl FfdTool {
    /// Whether a move or a press is in progress (the history waits for its end).
    pub fn is_busy(&self) -> bool {
        self.moving.is_some() || self.press.is_some() || self.swallow
    }

    /// The selected control points (indices of the lattice's offsets).
    pub fn selected(&self) -> &BTreeSet<usize> {
        &self.selected
    }

    /// Steps G (started over the viewport at `view` with the tool on and points selected)
    /// and cancels a gizmo drag on Escape; taken before the shortcuts and the brushes'
    /// transforms see the keys.
    pub fn keys(
        &mut self,
        ctx: &egui::Context,
        view: Option<(egui::Rect, View)>,
        scene: &mut Scene,
        state: &mut EditorState,
        tool_on: bool,
    ) {
        if self.swallow && ctx.input(|i| !i.pointer.any_down() && !i.pointer.any_released()) {
            self.swallow = false;
        }
        let Some((rect, view)) = view else { return };
        match &mut self.moving {
            Some(Moving {
                points,
                handle: Some(_),
            }) => {
                let escape =
                    ctx.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::Escape));
                if escape || ctx.input(|i| i.pointer.secondary_pressed()) {
                    points.cancel(scene);
                    self.moving = None;
                    self.swallow = true;
                }
            }
            Some(Moving {
                points,
                handle: None,
            }) => {
                let (outcome, refused) = points.update(ctx, &view, scene);
                state.notice = Some(match refused {
                    Some(e) => e.to_string(),
                    None => points.status(),
                });
                if outcome != Outcome::Going {
                    self.moving = None;
                    state.notice = self.saved_notice.take().flatten();
                    self.swallow = ctx.input(|i| i.pointer.any_pressed());
                }
            }
            None => {
                let pointer = ctx.pointer_hover_pos().filter(|p| rect.contains(*p));
                let (Some(p), Some((id, _)), true) = (pointer, self.lattice, tool_on) else {
                    return;
                };
                if self.selected.is_empty() || ctx.egui_wants_keyboard_input() {
                    return;
                }
                if ctx.input_mut(|i| i.consume_key(egui::Modifiers::NONE, egui::Key::G)) {
                    let points: Vec<usize> = self.selected.iter().copied().collect();
                    let at = Vec2::new(p.x, p.y);
                    if let Some(points) = PointMove::new(scene, id, &points, at) {
                        self.saved_notice = Some(state.notice.take());
                        state.notice = Some(points.status());
                        self.moving = Some(Moving {
                            points,
                            handle: None,
                        });
                    }
                }
            }
        }
    }

    /// Over the viewport at `rect` (drawn with `view`): draws the selected lattice's cage and,
    /// with the tool on (`tool_on`), takes clicks and boxes on its points and drags of the move
    /// gizmo on the selected ones.
    pub fn viewport_ui(
        &mut self,
        ui: &mut egui::Ui,
        rect: egui::Rect,
        view: View,
        scene: &mut Scene,
        state: &mut EditorState,
        tool_on: bool,
    ) {
        if tool_on && selected_lattice(scene, state).is_none() {
            state.deformer = scene.deformers.iter().rev().find_map(|d| match d {
                Deformer::Ffd(f) => Some(f.id),
                _ => None,
            });
        }
        let Some(ffd) = selected_lattice(scene, state).cloned() else {
            self.lattice = None;
            self.selected.clear();
            if tool_on {
                hint(
                    ui,
                    rect,
                    "FFD: add a lattice with Add > Deformer > FFD lattice",
                );
            }
            return;
        };
        if self.lattice != Some((ffd.id, ffd.resolution)) {
            self.lattice = Some((ffd.id, ffd.resolution));
            self.selected.clear();
        }
        if !(tool_on || state.persisted.panels.deformers) {
            return;
        }
        let ctx = ui.ctx().clone();
        let pointer = ctx
            .pointer_hover_pos()
            .filter(|p| on_viewport(ui, rect, *p) && !ui.input(|i| i.modifiers.alt))
            .map(|p| Vec2::new(p.x, p.y));
        let mut hot_handle = None;
        if tool_on && self.press.is_none() {
            hot_handle = self.gizmo_ui(ui, view, scene, state, pointer);
        }
        // Drawn as the lattice is now (after this frame's step of a move).
        let Some(ffd) = selected_lattice(scene, state).cloned() else {
            return;
        };
        let cage = Cage::new(&view, &ffd);
        let idle = tool_on && self.moving.is_none() && !self.swallow && hot_handle.is_none();
        if idle {
            self.press_ui(ui, &cage, state, pointer);
        }
        let hot = pointer
            .filter(|_| idle && self.press.is_none())
            .and_then(|p| cage.hit(p));
        let painter = ui.painter_at(rect);
        cage.paint(&painter, &self.selected, hot);
        if let Some(i) = hot.filter(|&i| cage.is_locked(i))
            && let Some(at) = cage.point(i)
        {
            painter.text(
                egui::pos2(at.x + 8.0, at.y - 8.0),
                egui::Align2::LEFT_BOTTOM,
                "locked at rest",
                egui::FontId::proportional(12.0),
                egui::Color32::from_gray(220),
            );
        }
        if let (Some((from, _)), Some(to)) = (self.press, pointer)
            && from.distance(to) > CLICK_SLOP
        {
            let r = egui::Rect::from_two_pos(egui::pos2(from.x, from.y), egui::pos2(to.x, to.y));
            painter.rect_filled(r, 0.0, BOX_FILL);
            let stroke = egui::Stroke::new(1.0, BOX_STROKE);
            painter.rect_stroke(r, 0.0, stroke, egui::StrokeKind::Inside);
        }
        if tool_on && !self.selected.is_empty() {
            let pivot = match &self.moving {
                Some(m) => Some(m.points.pivot()),
                None => mean_point(&ffd, self.selected.iter().copied()),
            };
            let hot = self.moving.as_ref().and_then(|m| m.handle).or(hot_handle);
            if let Some(gizmo) = pivot.and_then(|p| Gizmo::new(Kind::Move, view, p, AXES)) {
                gizmo.paint(&painter, hot);
            }
        }
    }

    /// A press, then a click or a box: selects control points of the lattice drawn as `cage`.
    fn press_ui(
        &mut self,
        ui: &egui::Ui,
        cage: &Cage,
        state: &mut EditorState,
        pointer: Option<Vec2>,
    ) {
        let (pressed, down, shift) = ui.input(|i| {
            (
                i.pointer.primary_pressed(),
                i.pointer.primary_down(),
                i.modifiers.shift,
            )
        });
        if pressed && let Some(p) = pointer {
            self.press = Some((p, shift));
        }
        let Some((from, shift)) = self.press else {
            return;
        };
        if down {
            return;
        }
        self.press = None;
        let to = ui
            .ctx()
            .pointer_latest_pos()
            .map_or(from, |p| Vec2::new(p.x, p.y));
        if from.distance(to) > CLICK_SLOP {
            let picked = cage.in_box(from, to);
            if !shift {
                self.selected.clear();
            }
            self.selected.extend(picked);
            return;
        }
        match cage.hit(from) {
            Some(i) if cage.is_locked(i) => {
                state.notice = Some(LOCKED_NOTICE.to_owned());
                if !shift {
                    self.selected.clear();
                }
            }
            Some(i) if shift => {
                if !self.selected.remove(&i) {
                    self.selected.insert(i);
                }
            }
            Some(i) => self.selected = BTreeSet::from([i]),
            None if shift => {}
            None => self.selected.clear(),
        }
    }

    /// The move gizmo on the selected points: hovered, pressed and dragged. Returns the handle
    /// under the pointer.
    fn gizmo_ui(
        &mut self,
        ui: &mut egui::Ui,
        view: View,
        scene: &mut Scene,
        state: &mut EditorState,
        pointer: Option<Vec2>,
    ) -> Option<Handle> {
        let (id, _) = self.lattice?;
        let ffd = selected_lattice(scene, state)?;
        let pivot = match &self.moving {
            Some(m) => m.points.pivot(),
            None => mean_point(ffd, self.selected.iter().copied())?,
        };
        let gizmo = Gizmo::new(Kind::Move, view, pivot, AXES)?;
        let hovered = pointer
            .filter(|_| self.moving.is_none() && !self.swallow)
            .and_then(|p| gizmo.hit(p));
        let dragging = matches!(
            self.moving,
            Some(Moving {
                handle: Some(_),
                ..
            })
        );
        if let Some(p) = pointer.filter(|_| hovered.is_some() || dragging) {
            if let Some(origin) = handle_press(ui, egui::pos2(p.x, p.y), "sinew ffd gizmo") {
                let points: Vec<usize> = self.selected.iter().copied().collect();
                let handle = gizmo.hit(origin).or(hovered);
                self.moving = handle.and_then(|handle| {
                    let mut points = PointMove::new(scene, id, &points, origin)?;
                    points.set_axis(match handle {
                        Handle::Axis(axis) => Some(axis),
                        Handle::Free => None,
                    });
                    Some(Moving {
                        points,
                        handle: Some(handle),
                    })
                });
            }
            if let Some(Moving {
                points,
                handle: Some(_),
            }) = self.moving.as_mut()
            {
                let snapping = ui.input(|i| i.modifiers.command);
                if let Err(e) = points.follow(&view, Some(p), snapping, scene) {
                    state.notice = Some(e.to_string());
                }
            }
        }
        if dragging && !ui.input(|i| i.pointer.primary_down()) {
            self.moving = None;
        }
        hovered
    }
}

/// The gizmo's axes: the world's (control points have no axes of their own).
const AXES: [Vec3; 3] = [Vec3::X, Vec3::Y, Vec3::Z];

/// A line of guidance at the top of the viewport.
fn hint(ui: &egui::Ui, rect: egui::Rect, text: &str) {
    ui.painter_at(rect).text(
        rect.center_top() + egui::vec2(0.0, 28.0),
        egui::Align2::CENTER_TOP,
        text,
        egui::FontId::proportional(14.0),
        egui::Color32::from_gray(230),
    );
}
