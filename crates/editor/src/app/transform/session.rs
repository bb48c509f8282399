//! One transform in progress, by the gizmo or the keyboard: the brush it acts on, where it
//! started, and how a pointer position turns into a move, a turn or a scale of it.

use super::math::{
    ParentFrame, View, closest_on_axis, moved, ray_plane, rotated, scaled, screen_angle, snap,
    world_pose,
};
use crate::app::brush_path::{BrushPath, brush, brush_mut};
use glam::{Mat3, Vec2, Vec3};
use sinew_core::brush::{BrushId, Shape, Transform};
use sinew_core::scene::Scene;

/// Ctrl snaps moves to this many world units.
pub const MOVE_STEP: f32 = 0.1;
/// Ctrl snaps turns to this many degrees.
pub const ROTATE_STEP: f32 = 15.0;
/// Ctrl snaps scale factors to this step.
pub const SCALE_STEP: f32 = 0.1;
/// The smallest scale factor a pointer gives (the loader refuses a scale of 0).
const MIN_FACTOR: f32 = 1e-3;

/// What a transform does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Moves the brush.
    Move,
    /// Turns the brush about its origin.
    Rotate,
    /// Scales the brush (uniformly: brushes have one scale) about its origin.
    Scale,
}

impl Kind {
    /// The word the status bar uses.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Move => "Move",
            Kind::Rotate => "Rotate",
            Kind::Scale => "Scale",
        }
    }
}

/// An axis a transform is held to: 0, 1, 2 for x, y, z, of the world or of the brush.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Constraint {
    /// 0, 1 or 2.
    pub axis: usize,
    /// The brush's own axis instead of the world's.
    pub local: bool,
}

impl Constraint {
    /// "X", or "local X".
    pub fn label(self) -> String {
        let name = ["X", "Y", "Z"][self.axis];
        if self.local {
            format!("local {name}")
        } else {
            name.to_owned()
        }
    }
}

/// The world's x axis: where a typed move goes without an axis.
pub const GLOBAL_X: Constraint = Constraint {
    axis: 0,
    local: false,
};

/// The parent frame of the brush at `path`: `None` for a top-level brush.
fn parent_frame(scene: &Scene, path: &BrushPath) -> Option<ParentFrame> {
    let (_, parents) = path.indices().split_last()?;
    let (first, rest) = parents.split_first()?;
    let mut b = scene.brushes.get(*first)?;
    let mut frame = ParentFrame::of(&b.transform);
    for &i in rest {
        let Shape::Group { brushes } = &b.shape else {
            return None;
        };
        b = brushes.get(i)?;
        frame = frame.child(&b.transform);
    }
    Some(frame)
}

/// A transform of one brush from the state it had when it began.
#[derive(Debug, Clone)]
pub struct Session {
    /// The brush.
    pub path: BrushPath,
    id: BrushId,
    /// Its transform when the session began.
    pub start: Transform,
    parent: Option<ParentFrame>,
    /// Its origin in the world.
    pub origin: Vec3,
    /// Its rotation in the world.
    pub rotation: Mat3,
    /// The pointer when the session began.
    pub start_pointer: Vec2,
    last_pointer: Vec2,
    /// The screen angle turned so far (radians, counter-clockwise), across half turns.
    turned: f32,
}

impl Session {
    /// A session on the brush at `path` with the pointer at `pointer`; `None` without a brush.
    pub fn begin(scene: &Scene, path: &BrushPath, pointer: Vec2) -> Option<Self> {
        let b = brush(scene, path)?;
        let parent = parent_frame(scene, path);
        let (origin, rotation) = world_pose(parent, &b.transform);
        Some(Self {
            path: path.clone(),
            id: b.id,
            start: b.transform,
            parent,
            origin,
            rotation,
            start_pointer: pointer,
            last_pointer: pointer,
            turned: 0.0,
        })
    }

    /// The world direction of `constraint`.
    pub fn axis(&self, constraint: Constraint) -> Vec3 {
        if constraint.local {
            self.rotation.col(constraint.axis).normalize()
        } else {
            Vec3::AXES[constraint.axis]
        }
    }

    /// Gives the brush `transform`, if it is still the brush the session began on.
    pub fn apply(&self, scene: &mut Scene, transform: Transform) {
        if let Some(b) = brush_mut(scene, &self.path).filter(|b| b.id == self.id) {
            b.transform = transform;
        }
    }

    /// The start transform moved by `amount` along `constraint`.
    pub fn move_along(&self, constraint: Constraint, amount: f32) -> Transform {
        moved(self.parent, &self.start, self.axis(constraint) * amount)
    }

    /// The start transform moved by the world vector `delta`.
    pub fn move_by(&self, delta: Vec3) -> Transform {
        moved(self.parent, &self.start, delta)
    }

    /// The start transform turned by `degrees` about the world direction `axis` (no turn gives
    /// the start exactly, not its Euler angles recomputed).
    pub fn turn(&self, axis: Vec3, degrees: f32) -> Transform {
        if degrees == 0.0 {
            return self.start;
        }
        rotated(self.parent, &self.start, axis, degrees.to_radians())
    }

    /// The start transform scaled by `factor`.
    pub fn scale(&self, factor: f32) -> Transform {
        scaled(&self.start, factor.max(MIN_FACTOR))
    }

    /// How far the pointer moved the brush along `constraint` (world units, snapped with
    /// `snapping`); `None` while the axis points at the eye.
    pub fn pointer_along(
        &self,
        view: &View,
        constraint: Constraint,
        pointer: Vec2,
        snapping: bool,
    ) -> Option<f32> {
        let axis = self.axis(constraint);
        let at = |p: Vec2| {
            let (o, d) = view.ray(p);
            closest_on_axis(self.origin, axis, o, d)
        };
        let amount = at(pointer)? - at(self.start_pointer)?;
        Some(if snapping {
            snap(amount, MOVE_STEP)
        } else {
            amount
        })
    }

    /// How far the pointer moved the brush in the view's plane through its origin.
    pub fn pointer_free(&self, view: &View, pointer: Vec2, snapping: bool) -> Option<Vec3> {
        let at = |p: Vec2| {
            let (o, d) = view.ray(p);
            ray_plane(self.origin, view.forward(), o, d)
        };
        let delta = at(pointer)? - at(self.start_pointer)?;
        Some(if snapping {
            Vec3::from_array(delta.to_array().map(|c| snap(c, MOVE_STEP)))
        } else {
            delta
        })
    }

    /// The turn in degrees the pointer made about `axis` (a world direction) around the
    /// brush's origin on screen: counter-clockwise on screen is positive about an axis that
    /// points at the eye. Call once per frame: it counts whole turns.
    pub fn pointer_turn(
        &mut self,
        view: &View,
        axis: Vec3,
        pointer: Vec2,
        snapping: bool,
    ) -> Option<f32> {
        let centre = view.project(self.origin)?;
        if pointer.distance(centre) > 1.0 && self.last_pointer.distance(centre) > 1.0 {
            self.turned += screen_angle(centre, self.last_pointer, pointer);
        }
        self.last_pointer = pointer;
        let sign = if axis.dot(view.forward()) > 0.0 {
            -1.0
        } else {
            1.0
        };
        let degrees = (self.turned * sign).to_degrees();
        Some(if snapping {
            snap(degrees, ROTATE_STEP)
        } else {
            degrees
        })
    }

    /// What the pointer at `pointer` does in a transform of `kind` held to `constraint` (the
    /// view's plane for a move, the view's axis for a turn, when there is none): the new
    /// transform, and the amount as the status bar shows it.
    pub fn follow(
        &mut self,
        kind: Kind,
        constraint: Option<Constraint>,
        view: &View,
        pointer: Vec2,
        snapping: bool,
    ) -> Option<(Transform, String)> {
        match (kind, constraint) {
            (Kind::Move, Some(c)) => {
                let amount = self.pointer_along(view, c, pointer, snapping)?;
                Some((self.move_along(c, amount), format!("{amount:.3}")))
            }
            (Kind::Move, None) => {
                let d = self.pointer_free(view, pointer, snapping)?;
                let text = format!("{:.3}, {:.3}, {:.3}", d.x, d.y, d.z);
                Some((self.move_by(d), text))
            }
            (Kind::Rotate, c) => {
                let axis = c.map_or(-view.forward(), |c| self.axis(c));
                let degrees = self.pointer_turn(view, axis, pointer, snapping)?;
                Some((self.turn(axis, degrees), format!("{degrees:.1}°")))
            }
            (Kind::Scale, _) => {
                let factor = self.pointer_scale(view, pointer, snapping)?;
                Some((self.scale(factor), format!("{factor:.3}")))
            }
        }
    }

    /// What a typed `amount` does in a transform of `kind`: a move along `constraint` (world X
    /// when there is none), a turn in degrees about it (the view's axis when there is none), a
    /// scale factor.
    pub fn typed(
        &self,
        kind: Kind,
        constraint: Option<Constraint>,
        view: &View,
        amount: f32,
    ) -> Transform {
        match kind {
            Kind::Move => self.move_along(constraint.unwrap_or(GLOBAL_X), amount),
            Kind::Rotate => {
                let axis = constraint.map_or(-view.forward(), |c| self.axis(c));
                self.turn(axis, amount)
            }
            Kind::Scale => self.scale(amount),
        }
    }

    /// The scale factor of the pointer's distance from the brush's origin on screen to its
    /// distance when the session began.
    pub fn pointer_scale(&self, view: &View, pointer: Vec2, snapping: bool) -> Option<f32> {
        let centre = view.project(self.origin)?;
        let start = self.start_pointer.distance(centre);
        if start < 1.0 {
            return None;
        }
        let factor = pointer.distance(centre) / start;
        Some(if snapping {
            snap(factor, SCALE_STEP).max(SCALE_STEP)
        } else {
            factor
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::camera::Camera;

    fn front() -> View {
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 90.0,
        };
        View::new(&camera, [100, 100], Vec2::ZERO, Vec2::new(100.0, 100.0))
    }

    fn session(pointer: Vec2) -> (Scene, Session) {
        let scene = Scene::default_scene();
        let s = Session::begin(&scene, &BrushPath::top(0), pointer).unwrap();
        (scene, s)
    }

    #[test]
    fn a_pointer_drag_along_x_moves_by_the_projected_distance() {
        let view = front();
        let (_, s) = session(Vec2::new(50.0, 50.0));
        let x = Constraint {
            axis: 0,
            local: false,
        };
        // 100 points span 10 units at the body's depth (5, fov 90°): 10 points are 1 unit. The
        // body's origin (0, 1, 0) is drawn at row 40.
        let along = s
            .pointer_along(&view, x, Vec2::new(60.0, 40.0), false)
            .unwrap();
        assert!((along - 1.0).abs() < 1e-4, "{along}");
        assert_eq!(
            s.pointer_along(&view, x, Vec2::new(61.3, 50.0), true),
            Some(1.1)
        );
        let free = s.pointer_free(&view, Vec2::new(60.0, 40.0), false).unwrap();
        assert!((free - Vec3::new(1.0, 1.0, 0.0)).length() < 1e-4, "{free}");
    }

    #[test]
    fn turns_count_past_half_a_turn_and_scale_by_distance() {
        let view = front();
        // The body's origin (0, 1, 0) is drawn at (50, 40).
        let centre = view.project(Vec3::Y).unwrap();
        let (_, mut s) = session(centre + Vec2::X * 10.0);
        let toward_eye = Vec3::Z;
        for step in 1..=6 {
            // Counter-clockwise on screen (y down) in steps of 45°.
            let a = (step as f32 * 45.0).to_radians();
            let p = centre + Vec2::new(a.cos(), -a.sin()) * 10.0;
            let turned = s.pointer_turn(&view, toward_eye, p, false).unwrap();
            assert!((turned - step as f32 * 45.0).abs() < 1e-3, "{turned}");
        }
        let away = s
            .pointer_turn(&view, -toward_eye, centre + Vec2::Y * 10.0, false)
            .unwrap();
        assert!((away + 270.0).abs() < 1e-3, "{away}");
        let (_, s) = session(centre + Vec2::X * 10.0);
        let factor = s.pointer_scale(&view, centre + Vec2::Y * 25.0, false);
        assert!((factor.unwrap() - 2.5).abs() < 1e-5);
    }
}
