//! A move of selected lattice control points in progress, by the move gizmo or by G: as the
//! brushes' keyboard move (`transform::modal`), the pointer drives it in the view's plane, X, Y
//! or Z holds it to a world axis (points have no axes of their own, so "local" is the world's
//! too), typed digits give the exact distance, Ctrl snaps, Enter or a left click confirms,
//! Escape or a right click puts the project back exactly. Each step goes through the loader's
//! validation; only interior points are ever moved.

use crate::app::check::commit;
use crate::app::transform::math::{View, pointer_move};
use crate::app::transform::{Constraint, MOVE_STEP, Outcome, Typing};
use eframe::egui;
use glam::{Vec2, Vec3};
use sinew_core::deform::{Deformer, Ffd};
use sinew_core::id::DeformerId;
use sinew_core::scene::Scene;
use sinew_core::validate::ValidationError;

/// A move of control points of one lattice.
#[derive(Debug, Clone)]
pub struct PointMove {
    id: DeformerId,
    /// The lattice as the move found it.
    start: Ffd,
    /// The points it moves (interior ones only).
    points: Vec<usize>,
    /// The points' mean position when the move began: where the gizmo sits and the plane of a
    /// free move passes.
    pivot: Vec3,
    start_pointer: Vec2,
    typing: Typing,
    /// The project as it began, put back on cancel.
    start_scene: Scene,
    /// The amount shown while nothing is typed.
    shown: String,
}

/// The lattice with identity `id` in `scene`, with its place in the stack.
pub fn lattice(scene: &Scene, id: DeformerId) -> Option<(usize, &Ffd)> {
    scene
        .deformers
        .iter()
        .enumerate()
        .find_map(|(i, d)| match d {
            Deformer::Ffd(f) if f.id == id => Some((i, f)),
            _ => None,
        })
}

/// The mean position of control points `points` of `ffd`; `None` when there are none.
pub fn mean_point(ffd: &Ffd, points: impl IntoIterator<Item = usize>) -> Option<Vec3> {
    let (sum, count) =
        points
            .into_iter()
            .filter(|&p| p < ffd.offsets.len())
            .fold((Vec3::ZERO, 0), |(s, c), p| {
                let (i, j, k) = ffd.coordinates(p);
                (s + ffd.control_point(i, j, k), c + 1)
            });
    (count > 0).then(|| sum / count as f32)
}

impl PointMove {
    /// A move of the interior points among `points` of the lattice `id` in `scene`, with the
    /// pointer at `pointer`; `None` when the lattice is gone or none of them can move.
    pub fn new(scene: &Scene, id: DeformerId, points: &[usize], pointer: Vec2) -> Option<Self> {
        let (_, ffd) = lattice(scene, id)?;
        let points: Vec<usize> = points
            .iter()
            .copied()
            .filter(|&p| p < ffd.offsets.len())
            .filter(|&p| {
                let (i, j, k) = ffd.coordinates(p);
                !ffd.is_boundary(i, j, k)
            })
            .collect();
        Some(Self {
            pivot: mean_point(ffd, points.iter().copied())?,
            id,
            start: ffd.clone(),
            points,
            start_pointer: pointer,
            typing: Typing::default(),
            start_scene: scene.clone(),
            shown: String::new(),
        })
    }

    /// Where the move is centred: the points' mean position when it began.
    pub fn pivot(&self) -> Vec3 {
        self.pivot
    }

    /// What the status bar shows, e.g. "Move points X 0.5".
    pub fn status(&self) -> String {
        let typed = &self.typing.typed;
        let axis = match self.typing.constraint {
            None if !typed.is_empty() => Some(0),
            c => c.map(|c| c.axis),
        };
        let mut text = "Move points".to_owned();
        if let Some(axis) = axis {
            text.push(' ');
            text.push_str(["X", "Y", "Z"][axis]);
        }
        text.push(' ');
        text.push_str(if typed.is_empty() { &self.shown } else { typed });
        text
    }

    /// Holds the move to a world axis (a gizmo arrow's), or frees it.
    pub fn set_axis(&mut self, axis: Option<usize>) {
        self.typing.constraint = axis.map(|axis| Constraint { axis, local: false });
    }

    /// Puts the project back as the move found it.
    pub fn cancel(&self, scene: &mut Scene) {
        *scene = self.start_scene.clone();
    }

    /// Steps the keyboard move by this frame's keys and pointer, taking every key event, and
    /// writes it into `scene`; a refused step's message is returned with the outcome.
    pub fn update(
        &mut self,
        ctx: &egui::Context,
        view: &View,
        scene: &mut Scene,
    ) -> (Outcome, Option<ValidationError>) {
        let (outcome, pointer, snapping) = self.typing.step(ctx);
        if outcome == Outcome::Cancelled {
            self.cancel(scene);
            return (outcome, None);
        }
        (outcome, self.follow(view, pointer, snapping, scene).err())
    }

    /// Writes into `scene` the move the typed distance gives (along the held axis, X without
    /// one), else the pointer at `pointer` (a gizmo drag calls this once per frame); through the
    /// loader's validation.
    pub fn follow(
        &mut self,
        view: &View,
        pointer: Option<Vec2>,
        snapping: bool,
        scene: &mut Scene,
    ) -> Result<(), ValidationError> {
        let axis = self.typing.constraint.map(|c| Vec3::AXES[c.axis]);
        let delta = match self.typing.amount() {
            Some(amount) => axis.unwrap_or(Vec3::X) * amount,
            None => {
                let snap_to = snapping.then_some(MOVE_STEP);
                let d = pointer
                    .and_then(|p| {
                        pointer_move(view, self.pivot, axis, self.start_pointer, p, snap_to)
                    })
                    .unwrap_or(Vec3::ZERO);
                self.shown = format!("{:.3}, {:.3}, {:.3}", d.x, d.y, d.z);
                d
            }
        };
        let Some((i, _)) = lattice(scene, self.id) else {
            return Ok(());
        };
        let mut moved = self.start.clone();
        for &p in &self.points {
            moved.offsets[p] = self.start.offsets[p] + delta;
        }
        if scene.deformers[i] == Deformer::Ffd(moved.clone()) {
            return Ok(());
        }
        commit(scene, |s| s.deformers[i] = Deformer::Ffd(moved))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_interior_points_move_and_the_pivot_is_their_mean() {
        let mut scene = Scene::default_scene();
        let ffd = Ffd::at_rest(Vec3::splat(-1.5), Vec3::splat(1.5), [4, 4, 4]);
        let id = ffd.id;
        scene.deformers = vec![Deformer::Ffd(ffd.clone())];
        let (corner, inner) = (ffd.index(0, 0, 0), ffd.index(1, 2, 1));
        assert!(PointMove::new(&scene, id, &[corner], Vec2::ZERO).is_none());
        let mut m = PointMove::new(&scene, id, &[corner, inner], Vec2::ZERO).unwrap();
        assert_eq!(m.points, vec![inner]);
        assert_eq!(m.pivot(), ffd.control_point(1, 2, 1));
        m.typing.typed = "0.25".into();
        m.set_axis(Some(1));
        let view = View::new(
            &sinew_core::camera::Camera::default(),
            [100, 100],
            Vec2::ZERO,
            Vec2::splat(100.0),
        );
        m.follow(&view, None, false, &mut scene).unwrap();
        let Deformer::Ffd(out) = &scene.deformers[0] else {
            unreachable!()
        };
        assert_eq!(out.offsets[inner], Vec3::new(0.0, 0.25, 0.0));
        assert_eq!(out.offsets[corner], Vec3::ZERO);
        assert_eq!(m.status(), "Move points Y 0.25");
        m.cancel(&mut scene);
        assert_eq!(scene.deformers[0], Deformer::Ffd(ffd));
    }
}
