//! One transform in progress, by the gizmo or the keyboard: the selected brushes it acts on,
//! where they started, the pivot they turn and scale about, and how a pointer position turns
//! into a move, a turn or a scale of them. Brushes inside groups are moved in their group's
//! frame, so a move by a world vector moves them by that vector in the world.

use super::math::{
    ParentFrame, TurnCounter, View, closest_on_axis, moved, ray_plane, rotated, scaled, snap,
    world_pose,
};
use crate::app::brush_path::{BrushPath, brush, brush_mut, outermost};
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
    /// Moves the brushes.
    Move,
    /// Turns the brushes about the pivot (one brush: about its origin).
    Rotate,
    /// Scales the brushes (uniformly: brushes have one scale) about the pivot.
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

/// The world direction of `constraint` for a brush turned by `rotation` in the world.
fn axis_of(rotation: Mat3, constraint: Constraint) -> Vec3 {
    if constraint.local {
        rotation.col(constraint.axis).normalize()
    } else {
        Vec3::AXES[constraint.axis]
    }
}

/// The axis a turn held to `constraint` is about: the view's axis when there is none.
fn about(constraint: Option<Constraint>, view: &View) -> About {
    constraint.map_or(About::World(-view.forward()), About::Held)
}

/// The parent frame of the brush at `path`: `None` for a top-level brush.
pub(crate) fn parent_frame(scene: &Scene, path: &BrushPath) -> Option<ParentFrame> {
    frame_inside(scene, &path.parent()?)
}

/// The frame of the brushes inside the group at `group`; `None` when there is no group there.
pub(crate) fn frame_inside(scene: &Scene, group: &BrushPath) -> Option<ParentFrame> {
    let (first, rest) = group.indices().split_first()?;
    let mut b = scene.brushes.get(*first)?;
    let mut frame = ParentFrame::of(&b.transform);
    for &i in rest {
        let Shape::Group { brushes } = &b.shape else {
            return None;
        };
        b = brushes.get(i)?;
        frame = frame.child(&b.transform);
    }
    matches!(b.shape, Shape::Group { .. }).then_some(frame)
}

/// One brush a session moves, as it was when the session began.
#[derive(Debug, Clone)]
struct Item {
    path: BrushPath,
    id: BrushId,
    start: Transform,
    parent: Option<ParentFrame>,
    /// Its origin in the world.
    origin: Vec3,
    /// Its rotation in the world.
    rotation: Mat3,
}

impl Item {
    fn begin(scene: &Scene, path: &BrushPath) -> Option<Self> {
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
        })
    }

    /// The world direction of `constraint` for this brush: a world axis, or its own.
    fn axis(&self, constraint: Constraint) -> Vec3 {
        axis_of(self.rotation, constraint)
    }

    /// The start transform with the origin moved by the world vector `delta` (exactly the start
    /// when `delta` is zero).
    fn shifted(&self, t: Transform, delta: Vec3) -> Transform {
        if delta == Vec3::ZERO {
            t
        } else {
            moved(self.parent, &t, delta)
        }
    }

    /// Its transform after `change` about `pivot`.
    fn changed(&self, change: Change, pivot: Vec3) -> Transform {
        match change {
            Change::None => self.start,
            Change::Along(c, amount) => moved(self.parent, &self.start, self.axis(c) * amount),
            Change::By(delta) => moved(self.parent, &self.start, delta),
            Change::Turn(_, 0.0) => self.start,
            Change::Turn(about, degrees) => {
                let axis = match about {
                    About::Held(c) => self.axis(c),
                    About::World(axis) => axis,
                };
                let angle = degrees.to_radians();
                let turned = rotated(self.parent, &self.start, axis, angle);
                let turn = Mat3::from_axis_angle(axis.normalize(), angle);
                let arm = self.origin - pivot;
                let delta = if arm == Vec3::ZERO {
                    Vec3::ZERO
                } else {
                    turn * arm - arm
                };
                self.shifted(turned, delta)
            }
            Change::Scale(factor) => {
                let factor = factor.max(MIN_FACTOR);
                let delta = (self.origin - pivot) * (factor - 1.0);
                self.shifted(scaled(&self.start, factor), delta)
            }
        }
    }
}

/// The axis of a turn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum About {
    /// A world axis, or each brush's own (local).
    Held(Constraint),
    /// This world direction (the view's axis), the same for every brush.
    World(Vec3),
}

/// What a transform does to the brushes it moves, from where they began.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// Nothing (yet): every brush as it began.
    None,
    /// Each brush moved by this many world units along the constraint's axis (a local one is
    /// each brush's own).
    Along(Constraint, f32),
    /// Each brush moved by this world vector.
    By(Vec3),
    /// Each brush turned by this many degrees, its origin about the pivot.
    Turn(About, f32),
    /// Each brush scaled by this factor, its origin from the pivot.
    Scale(f32),
}

/// What turns and scales are about, as Blender's Transform Pivot Point (moves are the same
/// under every pivot).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Pivot {
    /// The mean of the brushes' origins in the world (Blender's default).
    #[default]
    MedianPoint,
    /// Each brush about its own origin (the gizmo sits at the median point).
    IndividualOrigins,
    /// The 3D cursor.
    Cursor,
    /// The active brush's origin.
    ActiveElement,
}

impl Pivot {
    /// Every pivot, in the order the toolbar lists them.
    pub const ALL: [Pivot; 4] = [
        Pivot::MedianPoint,
        Pivot::IndividualOrigins,
        Pivot::Cursor,
        Pivot::ActiveElement,
    ];

    /// The name the toolbar shows (Blender's).
    pub fn label(self) -> &'static str {
        match self {
            Pivot::MedianPoint => "Median point",
            Pivot::IndividualOrigins => "Individual origins",
            Pivot::Cursor => "3D cursor",
            Pivot::ActiveElement => "Active element",
        }
    }
}

/// A transform of the selected brushes from the state they had when it began, about a
/// [`Pivot`]: by default the median point (mean) of their origins in the world.
#[derive(Debug, Clone)]
pub struct Session {
    /// The brushes it moves: the selection without brushes inside a selected group.
    items: Vec<Item>,
    /// The pivot in the world (the median point for individual origins): where the gizmo
    /// sits, what turns and scales are about.
    pub origin: Vec3,
    /// Each brush turns and scales about its own origin instead of `origin`.
    individual: bool,
    /// The active brush's rotation in the world (the gizmo's local axes).
    pub rotation: Mat3,
    /// The pointer when the session began.
    pub start_pointer: Vec2,
    /// The pointer's turn about the pivot so far.
    turn: TurnCounter,
}

impl Session {
    /// A session on the brushes at `selected` (the active one first) with the pointer at
    /// `pointer`, turning and scaling about `pivot` (`cursor`: the 3D cursor); `None` without
    /// an active brush.
    pub fn begin(
        scene: &Scene,
        selected: &[BrushPath],
        pointer: Vec2,
        pivot: Pivot,
        cursor: Vec3,
    ) -> Option<Self> {
        let active = selected.first()?;
        let (active_origin, rotation) = world_pose(
            parent_frame(scene, active),
            &brush(scene, active)?.transform,
        );
        let items: Vec<Item> = outermost(selected)
            .iter()
            .filter_map(|p| Item::begin(scene, p))
            .collect();
        let sum = items.iter().fold(Vec3::ZERO, |s, i| s + i.origin);
        let median = sum / items.len().max(1) as f32;
        Some(Self {
            origin: match pivot {
                Pivot::MedianPoint | Pivot::IndividualOrigins => median,
                Pivot::Cursor => cursor,
                Pivot::ActiveElement => active_origin,
            },
            individual: pivot == Pivot::IndividualOrigins,
            items,
            rotation,
            start_pointer: pointer,
            turn: TurnCounter::new(pointer),
        })
    }

    /// The world direction of `constraint` for the gizmo and the pointer: a world axis, or the
    /// active brush's own.
    pub fn axis(&self, constraint: Constraint) -> Vec3 {
        axis_of(self.rotation, constraint)
    }

    /// Gives each brush its transform after `change`, if it is still the brush the session
    /// began on.
    pub fn apply(&self, scene: &mut Scene, change: Change) {
        for item in &self.items {
            if let Some(b) = brush_mut(scene, &item.path).filter(|b| b.id == item.id) {
                let pivot = if self.individual {
                    item.origin
                } else {
                    self.origin
                };
                b.transform = item.changed(change, pivot);
            }
        }
    }

    /// How far the pointer moved the pivot along `constraint` (world units, snapped with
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

    /// How far the pointer moved the pivot in the view's plane through it.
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
    /// pivot on screen: counter-clockwise on screen is positive about an axis that
    /// points at the eye. Call once per frame: it counts whole turns.
    pub fn pointer_turn(
        &mut self,
        view: &View,
        axis: Vec3,
        pointer: Vec2,
        snapping: bool,
    ) -> Option<f32> {
        self.turn.step_snapped(
            view,
            self.origin,
            axis,
            pointer,
            snapping.then_some(ROTATE_STEP),
        )
    }

    /// What the pointer at `pointer` does in a transform of `kind` held to `constraint` (the
    /// view's plane for a move, the view's axis for a turn, when there is none): the change,
    /// and the amount as the status bar shows it.
    pub fn follow(
        &mut self,
        kind: Kind,
        constraint: Option<Constraint>,
        view: &View,
        pointer: Vec2,
        snapping: bool,
    ) -> Option<(Change, String)> {
        match (kind, constraint) {
            (Kind::Move, Some(c)) => {
                let amount = self.pointer_along(view, c, pointer, snapping)?;
                Some((Change::Along(c, amount), format!("{amount:.3}")))
            }
            (Kind::Move, None) => {
                let d = self.pointer_free(view, pointer, snapping)?;
                let text = format!("{:.3}, {:.3}, {:.3}", d.x, d.y, d.z);
                Some((Change::By(d), text))
            }
            (Kind::Rotate, c) => {
                let axis = c.map_or(-view.forward(), |c| self.axis(c));
                let degrees = self.pointer_turn(view, axis, pointer, snapping)?;
                Some((
                    Change::Turn(about(c, view), degrees),
                    format!("{degrees:.1}°"),
                ))
            }
            (Kind::Scale, _) => {
                let factor = self.pointer_scale(view, pointer, snapping)?;
                Some((Change::Scale(factor), format!("{factor:.3}")))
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
    ) -> Change {
        match kind {
            Kind::Move => Change::Along(constraint.unwrap_or(GLOBAL_X), amount),
            Kind::Rotate => Change::Turn(about(constraint, view), amount),
            Kind::Scale => Change::Scale(amount),
        }
    }

    /// The scale factor of the pointer's distance from the pivot on screen to its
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
    use sinew_core::brush::Brush;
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
        let s = Session::begin(
            &scene,
            &[BrushPath::top(0)],
            pointer,
            Pivot::MedianPoint,
            Vec3::ZERO,
        )
        .unwrap();
        (scene, s)
    }

    /// A sphere at (1, 0, 0) and a group turned 90° about y, doubled and lifted by 2, holding
    /// a sphere at (0.5, 0, 0) of its frame, (0, 2, −1) in the world.
    fn a_brush_and_a_grouped_one() -> Scene {
        let sphere = || Brush::new(Shape::Sphere { radius: 0.2 });
        let mut group = Brush::new(Shape::Group {
            brushes: vec![sphere().at(Vec3::new(0.5, 0.0, 0.0)), sphere()],
        });
        group.transform = Transform {
            translation: Vec3::new(0.0, 2.0, 0.0),
            rotation: Vec3::new(0.0, 90.0, 0.0),
            scale: 2.0,
        };
        let mut scene = Scene::default_scene();
        scene.brushes = vec![sphere().at(Vec3::X), group];
        scene
    }

    fn world_origin(scene: &Scene, path: &BrushPath) -> Vec3 {
        world_pose(
            parent_frame(scene, path),
            &brush(scene, path).unwrap().transform,
        )
        .0
    }

    fn near(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-5
    }

    #[test]
    fn several_brushes_move_turn_and_scale_about_their_median_point_in_the_world() {
        let scene = a_brush_and_a_grouped_one();
        let (top, inner) = (BrushPath::top(0), BrushPath::top(1).child(0));
        let selected = [inner.clone(), top.clone()];
        let o = [&top, &inner].map(|p| world_origin(&scene, p));
        assert!(near(o[1], Vec3::new(0.0, 2.0, -1.0)), "{}", o[1]);
        let s = Session::begin(
            &scene,
            &selected,
            Vec2::ZERO,
            Pivot::MedianPoint,
            Vec3::ZERO,
        )
        .unwrap();
        let pivot = (o[0] + o[1]) / 2.0;
        assert!(near(s.origin, pivot), "the median point: {}", s.origin);

        // A move by a world vector moves both by it in the world, the top one exactly.
        let mut moved = scene.clone();
        s.apply(&mut moved, Change::Along(GLOBAL_X, 0.5));
        assert_eq!(
            brush(&moved, &top).unwrap().transform.translation,
            Vec3::new(1.5, 0.0, 0.0)
        );
        assert!(near(world_origin(&moved, &inner), o[1] + Vec3::X * 0.5));
        let v = Vec3::new(0.3, -0.2, 0.7);
        let mut moved = scene.clone();
        s.apply(&mut moved, Change::By(v));
        for (p, o) in [&top, &inner].into_iter().zip(o) {
            assert!(near(world_origin(&moved, p), o + v), "{p:?}");
        }

        // A quarter turn about the world's y turns both origins about the pivot and both
        // brushes' axes with them.
        let mut turned = scene.clone();
        let y = Constraint {
            axis: 1,
            local: false,
        };
        s.apply(&mut turned, Change::Turn(About::Held(y), 90.0));
        let turn = Mat3::from_rotation_y(std::f32::consts::FRAC_PI_2);
        for (p, o) in [&top, &inner].into_iter().zip(o) {
            assert!(
                near(world_origin(&turned, p), pivot + turn * (o - pivot)),
                "{p:?}"
            );
            let (_, before) = world_pose(
                parent_frame(&scene, p),
                &brush(&scene, p).unwrap().transform,
            );
            let (_, after) = world_pose(
                parent_frame(&turned, p),
                &brush(&turned, p).unwrap().transform,
            );
            assert!(near(after * Vec3::X, turn * (before * Vec3::X)), "{p:?}");
        }

        // Scaling doubles both and their distances from the pivot.
        let mut scaled = scene.clone();
        s.apply(&mut scaled, Change::Scale(2.0));
        for (p, o) in [&top, &inner].into_iter().zip(o) {
            assert!(
                near(world_origin(&scaled, p), pivot + (o - pivot) * 2.0),
                "{p:?}"
            );
            let scale = |scene: &Scene| brush(scene, p).unwrap().transform.scale;
            assert_eq!(scale(&scaled), scale(&scene) * 2.0);
        }

        // Nothing yet gives the start back exactly.
        s.apply(&mut scaled, Change::None);
        assert_eq!(scaled, scene);
    }

    #[test]
    fn each_pivot_turns_the_brushes_about_its_own_point() {
        let scene = a_brush_and_a_grouped_one();
        let (top, inner) = (BrushPath::top(0), BrushPath::top(1).child(0));
        let o = [&top, &inner].map(|p| world_origin(&scene, p));
        let cursor = Vec3::new(0.0, 0.0, 3.0);
        let turn = Mat3::from_rotation_y(std::f32::consts::FRAC_PI_2);
        let y = About::Held(Constraint {
            axis: 1,
            local: false,
        });
        // The grouped brush is active: its origin is the active element's.
        let pivots = [
            (Pivot::MedianPoint, Some((o[0] + o[1]) / 2.0)),
            (Pivot::IndividualOrigins, None),
            (Pivot::Cursor, Some(cursor)),
            (Pivot::ActiveElement, Some(o[1])),
        ];
        for (pivot, about) in pivots {
            let selected = [inner.clone(), top.clone()];
            let s = Session::begin(&scene, &selected, Vec2::ZERO, pivot, cursor).unwrap();
            let mut turned = scene.clone();
            s.apply(&mut turned, Change::Turn(y, 90.0));
            for (p, o) in [&top, &inner].into_iter().zip(o) {
                let want = about.map_or(o, |c| c + turn * (o - c));
                let got = world_origin(&turned, p);
                assert!(near(got, want), "{pivot:?} {p:?}: {got}, expected {want}");
            }
        }
    }

    #[test]
    fn a_brush_inside_a_selected_group_moves_with_the_group_only() {
        let scene = a_brush_and_a_grouped_one();
        let (group, inner) = (BrushPath::top(1), BrushPath::top(1).child(0));
        let s = Session::begin(
            &scene,
            &[inner.clone(), group],
            Vec2::ZERO,
            Pivot::MedianPoint,
            Vec3::ZERO,
        )
        .unwrap();
        let before = world_origin(&scene, &inner);
        let mut moved = scene.clone();
        s.apply(&mut moved, Change::By(Vec3::Y));
        assert!(
            near(world_origin(&moved, &inner), before + Vec3::Y),
            "moved once"
        );
        assert_eq!(brush(&moved, &inner), brush(&scene, &inner));
        // The active brush (the grouped one) still gives the gizmo its local axes.
        let local_x = s.axis(Constraint {
            axis: 0,
            local: true,
        });
        assert!(near(local_x, Vec3::NEG_Z), "{local_x}");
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
