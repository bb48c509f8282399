//! Blender's keyboard transforms of joints: R turns and G moves the selected joints of the posed
//! skeleton (pose mode), G moves them in the rest pose (edit mode). As the brushes' (see
//! `transform::modal`): the pointer drives it, X, Y or Z holds it to a world axis (again: the
//! active joint's own axis; a third time: free), typed digits give the exact amount (degrees or
//! units), Ctrl snaps, Enter or a left click confirms, Escape or a right click puts the project
//! back exactly. While it runs it takes every key.

use super::skeleton::{self, Space};
use crate::app::transform::math::{TurnCounter, View, pointer_move};
use crate::app::transform::{Constraint, MOVE_STEP, Outcome, ROTATE_STEP, Typing};
use eframe::egui;
use glam::{Quat, Vec2, Vec3};
use sinew_core::deform::Skin;
use sinew_core::id::JointId;
use sinew_core::scene::Scene;
use std::collections::BTreeSet;

/// What a joint transform does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Turns the posed joints about their own positions (R in pose mode).
    Turn,
    /// Moves the rest joints (G in edit mode).
    Move,
    /// Moves the posed joints, their descendants with them (G in pose mode).
    PoseMove,
}

/// A keyboard transform of joints in progress.
#[derive(Debug, Clone)]
pub struct JointModal {
    kind: JointKind,
    /// The skin as it began.
    start: Skin,
    ids: BTreeSet<JointId>,
    /// The project as it began, put back on cancel.
    start_scene: Scene,
    /// Where the turn is centred on screen, and the move's plane passes: the selected joints'
    /// mean position.
    pivot: Vec3,
    /// The active joint's world rotation: its own axes.
    own: Quat,
    typing: Typing,
    start_pointer: Vec2,
    /// The pointer's turn about the pivot so far.
    turn: TurnCounter,
    shown: String,
}

/// Where a transform of `kind` of the joints `ids` of `skin` is centred (their mean position,
/// posed in pose mode, at rest for a move in edit mode) and the own axes it uses (the world rotation of
/// `active`, else of the last selected joint); `None` when none of them is in the skin.
pub fn frame(
    kind: JointKind,
    skin: &Skin,
    ids: &BTreeSet<JointId>,
    active: Option<JointId>,
) -> Option<(Vec3, Quat)> {
    let space = match kind {
        JointKind::Turn | JointKind::PoseMove => Space::Posed,
        JointKind::Move => Space::Rest,
    };
    let frames = skeleton::world_frames(skin, space);
    let picked: Vec<usize> = (0..skin.joints.len())
        .filter(|&j| ids.contains(&skin.joints[j].id))
        .collect();
    if picked.is_empty() {
        return None;
    }
    let pivot = picked.iter().map(|&j| frames[j].1).sum::<Vec3>() / picked.len() as f32;
    let own = active
        .and_then(|a| skin.joints.iter().position(|j| j.id == a))
        .filter(|j| picked.contains(j))
        .or(picked.last().copied())
        .map_or(Quat::IDENTITY, |j| frames[j].0);
    Some((pivot, own))
}

impl JointModal {
    /// A transform of `kind` of the joints `ids` (`active` gives the own axes) of `skin` in
    /// `scene`, with the pointer at `pointer`; `None` when none of them is in the skin.
    pub fn new(
        kind: JointKind,
        scene: &Scene,
        skin: &Skin,
        ids: &BTreeSet<JointId>,
        active: Option<JointId>,
        pointer: Vec2,
    ) -> Option<Self> {
        let (pivot, own) = frame(kind, skin, ids, active)?;
        Some(Self {
            kind,
            start: skin.clone(),
            ids: ids.clone(),
            start_scene: scene.clone(),
            pivot,
            own,
            typing: Typing::default(),
            start_pointer: pointer,
            turn: TurnCounter::new(pointer),
            shown: String::new(),
        })
    }

    /// What the status bar shows, e.g. "Rotate joints X 90".
    pub fn status(&self) -> String {
        let mut text = match self.kind {
            JointKind::Turn => "Rotate joints".to_owned(),
            JointKind::Move => "Move joints".to_owned(),
            JointKind::PoseMove => "Move posed joints".to_owned(),
        };
        let typed = &self.typing.typed;
        let constraint = match (self.kind, self.typing.constraint) {
            (JointKind::Move | JointKind::PoseMove, None) if !typed.is_empty() => {
                Some(Constraint {
                    axis: 0,
                    local: false,
                })
            }
            (_, c) => c,
        };
        if let Some(c) = constraint {
            text.push(' ');
            text.push_str(&c.label());
        }
        text.push(' ');
        text.push_str(if typed.is_empty() { &self.shown } else { typed });
        text
    }

    fn axis(&self, c: Constraint) -> Vec3 {
        let axis = Vec3::AXES[c.axis];
        if c.local { self.own * axis } else { axis }
    }

    /// Steps the transform by this frame's keys and pointer, taking every key event, and
    /// writes it into `scene`.
    pub fn update(&mut self, ctx: &egui::Context, view: &View, scene: &mut Scene) -> Outcome {
        let (outcome, pointer, snapping) = self.typing.step(ctx);
        if outcome == Outcome::Cancelled {
            self.cancel(scene);
            return outcome;
        }
        self.follow(view, pointer, snapping, scene);
        outcome
    }

    /// Where the transform is centred.
    pub fn pivot(&self) -> Vec3 {
        self.pivot
    }

    /// Puts the project back as the transform found it.
    pub fn cancel(&self, scene: &mut Scene) {
        *scene = self.start_scene.clone();
    }

    /// Holds the transform to `constraint` (a gizmo ring's axis), or frees it.
    pub fn set_constraint(&mut self, constraint: Option<Constraint>) {
        self.typing.constraint = constraint;
    }

    /// Writes into `scene` the transform the typed amount gives, else the pointer at `pointer`
    /// (a gizmo drag calls this once per frame).
    pub fn follow(
        &mut self,
        view: &View,
        pointer: Option<Vec2>,
        snapping: bool,
        scene: &mut Scene,
    ) {
        match self.kind {
            JointKind::Turn => {
                let axis = self
                    .typing
                    .constraint
                    .map_or(-view.forward(), |c| self.axis(c));
                let degrees = match self.typing.amount() {
                    Some(amount) => amount,
                    None => {
                        let d = pointer
                            .and_then(|p| self.pointer_turn(view, axis, p, snapping))
                            .unwrap_or(0.0);
                        self.shown = format!("{d:.1}°");
                        d
                    }
                };
                let turn = Quat::from_axis_angle(axis.normalize(), degrees.to_radians());
                skeleton::turn_posed(scene, &self.start, &self.ids, |_| turn);
            }
            JointKind::Move | JointKind::PoseMove => {
                let delta = match self.typing.amount() {
                    Some(amount) => {
                        let c = self.typing.constraint.unwrap_or(Constraint {
                            axis: 0,
                            local: false,
                        });
                        self.axis(c) * amount
                    }
                    None => {
                        let d = pointer
                            .and_then(|p| self.pointer_move(view, p, snapping))
                            .unwrap_or(Vec3::ZERO);
                        self.shown = format!("{:.3}, {:.3}, {:.3}", d.x, d.y, d.z);
                        d
                    }
                };
                if self.kind == JointKind::Move {
                    skeleton::move_rest(scene, &self.start, &self.ids, delta);
                } else if let Err(e) = skeleton::move_posed(scene, &self.start, &self.ids, delta) {
                    self.shown = format!("refused: {e}");
                }
            }
        }
    }

    /// The turn in degrees the pointer made about `axis` around the pivot on screen, snapped
    /// with `snapping`. Once per frame.
    fn pointer_turn(
        &mut self,
        view: &View,
        axis: Vec3,
        pointer: Vec2,
        snapping: bool,
    ) -> Option<f32> {
        self.turn.step_snapped(
            view,
            self.pivot,
            axis,
            pointer,
            snapping.then_some(ROTATE_STEP),
        )
    }

    /// The world move the pointer made: along the constraint's axis, else in the view's plane
    /// through the pivot.
    fn pointer_move(&self, view: &View, pointer: Vec2, snapping: bool) -> Option<Vec3> {
        let axis = self.typing.constraint.map(|c| self.axis(c));
        let snap_to = snapping.then_some(MOVE_STEP);
        pointer_move(view, self.pivot, axis, self.start_pointer, pointer, snap_to)
    }
}
