//! The geometry of transforming by the pointer, with no egui in it: the viewport's projection and
//! pointer rays, the closest point of an axis to a ray, angles about a screen point, snapping,
//! and the brush-frame conversions (Euler angles, parent frames).

use glam::{EulerRot, Mat3, Quat, Vec2, Vec3};
use sinew_core::brush::Transform;
use sinew_core::camera::Camera;

/// How the viewport maps the world to its rectangle (in points, y down) and back: the same
/// pinhole as the render worker's camera, so a gizmo drawn with it sits on the image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    tan_half: f32,
    /// Width over height of the traced image (whole pixels), stretched over the viewport.
    aspect: f32,
    /// Top-left corner of the viewport.
    min: Vec2,
    /// Size of the viewport.
    size: Vec2,
}

impl View {
    /// The view of `camera`, traced at `pixels` and drawn into the rectangle at `min` of
    /// `size` points.
    pub fn new(camera: &Camera, pixels: [u32; 2], min: Vec2, size: Vec2) -> Self {
        let [forward, right, up] = camera.frame();
        Self {
            eye: camera.eye,
            forward,
            right,
            up,
            tan_half: camera.tan_half_fov(),
            aspect: pixels[0].max(1) as f32 / pixels[1].max(1) as f32,
            min,
            size: size.max(Vec2::ONE),
        }
    }

    fn aspect(&self) -> f32 {
        self.aspect
    }

    /// The direction the camera looks along.
    pub fn forward(&self) -> Vec3 {
        self.forward
    }

    /// Where `point_in_world` appears in the viewport; `None` behind the eye.
    pub fn project(&self, point_in_world: Vec3) -> Option<Vec2> {
        let d = point_in_world - self.eye;
        let depth = d.dot(self.forward);
        if depth <= 1e-6 {
            return None;
        }
        let x = d.dot(self.right) / (depth * self.tan_half * self.aspect());
        let y = d.dot(self.up) / (depth * self.tan_half);
        Some(self.min + Vec2::new((x + 1.0) * 0.5, (1.0 - y) * 0.5) * self.size)
    }

    /// The unit ray (origin, direction) through the viewport point `screen`.
    pub fn ray(&self, screen: Vec2) -> (Vec3, Vec3) {
        let uv = (screen - self.min) / self.size;
        let x = (uv.x * 2.0 - 1.0) * self.tan_half * self.aspect();
        let y = (1.0 - uv.y * 2.0) * self.tan_half;
        (
            self.eye,
            (self.forward + self.right * x + self.up * y).normalize(),
        )
    }

    /// World units per point of the viewport at the depth of `point_in_world`.
    pub fn world_per_point(&self, point_in_world: Vec3) -> f32 {
        let depth = (point_in_world - self.eye).dot(self.forward).max(1e-6);
        2.0 * depth * self.tan_half / self.size.y
    }
}

/// The parameter `s` of the point `origin + s·axis` closest to the ray `(ray_origin, ray_dir)`;
/// `None` when the two are parallel (the axis points at the eye).
pub fn closest_on_axis(origin: Vec3, axis: Vec3, ray_origin: Vec3, ray_dir: Vec3) -> Option<f32> {
    let w = origin - ray_origin;
    let (a, b, c) = (axis.dot(axis), axis.dot(ray_dir), ray_dir.dot(ray_dir));
    let (d, e) = (axis.dot(w), ray_dir.dot(w));
    let denom = a * c - b * b;
    if denom.abs() < 1e-6 * a * c {
        return None;
    }
    Some((b * e - c * d) / denom)
}

/// Where the ray meets the plane through `origin` with `normal`; `None` when parallel or behind.
pub fn ray_plane(origin: Vec3, normal: Vec3, ray_origin: Vec3, ray_dir: Vec3) -> Option<Vec3> {
    let denom = ray_dir.dot(normal);
    if denom.abs() < 1e-6 {
        return None;
    }
    let t = (origin - ray_origin).dot(normal) / denom;
    (t > 0.0).then(|| ray_origin + ray_dir * t)
}

/// How far a pointer going from `from` to `to` moves the world point `pivot`: along `axis` (a
/// unit world direction) when given, else in the plane through `pivot` facing the view; each
/// component rounded to a multiple of `snap_to` when given (Ctrl held). `None` while the axis
/// points at the eye. The keyboard and gizmo moves of joints and of lattice points use it.
pub fn pointer_move(
    view: &View,
    pivot: Vec3,
    axis: Option<Vec3>,
    from: Vec2,
    to: Vec2,
    snap_to: Option<f32>,
) -> Option<Vec3> {
    let delta = match axis {
        Some(axis) => {
            let at = |p: Vec2| {
                let (o, d) = view.ray(p);
                closest_on_axis(pivot, axis, o, d)
            };
            axis * (at(to)? - at(from)?)
        }
        None => {
            let at = |p: Vec2| {
                let (o, d) = view.ray(p);
                ray_plane(pivot, view.forward(), o, d)
            };
            at(to)? - at(from)?
        }
    };
    Some(match snap_to {
        Some(step) => Vec3::from_array(delta.to_array().map(|c| snap(c, step))),
        None => delta,
    })
}

/// Distance from the screen point `p` to the segment from `a` to `b` (how near the pointer is
/// to a gizmo's line).
pub fn to_segment(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
    p.distance(a + ab * t)
}

/// The angle in radians, counter-clockwise as seen on screen (y down), from `from` to `to`
/// about `centre`; in (−π, π].
pub fn screen_angle(centre: Vec2, from: Vec2, to: Vec2) -> f32 {
    let (a, b) = (from - centre, to - centre);
    // Screen y grows downwards, so the counter-clockwise angle is the negated cross product.
    (-a.perp_dot(b)).atan2(a.dot(b))
}

/// Counts the turn a pointer makes about a point of the world as drawn, frame by frame, so that
/// it goes on past half a turn (the gizmo's rings and R, of brushes and of joints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnCounter {
    last: Vec2,
    /// The screen angle turned so far (radians, counter-clockwise).
    turned: f32,
}

impl TurnCounter {
    /// A count from the pointer at `pointer`.
    pub fn new(pointer: Vec2) -> Self {
        Self {
            last: pointer,
            turned: 0.0,
        }
    }

    /// The turn in degrees the pointer made since [`TurnCounter::new`] about the world `axis`
    /// around `pivot` on screen: counter-clockwise on screen is positive about an axis that
    /// points at the eye. Call once per frame; `None` while the pivot is behind the eye.
    pub fn step(&mut self, view: &View, pivot: Vec3, axis: Vec3, pointer: Vec2) -> Option<f32> {
        let centre = view.project(pivot)?;
        if pointer.distance(centre) > 1.0 && self.last.distance(centre) > 1.0 {
            self.turned += screen_angle(centre, self.last, pointer);
        }
        self.last = pointer;
        let sign = if axis.dot(view.forward()) > 0.0 {
            -1.0
        } else {
            1.0
        };
        Some((self.turned * sign).to_degrees())
    }

    /// [`TurnCounter::step`], rounded to a multiple of `snap_to` degrees when given (Ctrl held).
    pub fn step_snapped(
        &mut self,
        view: &View,
        pivot: Vec3,
        axis: Vec3,
        pointer: Vec2,
        snap_to: Option<f32>,
    ) -> Option<f32> {
        let degrees = self.step(view, pivot, axis, pointer)?;
        Some(snap_to.map_or(degrees, |step| snap(degrees, step)))
    }
}

/// `value` rounded to the nearest multiple of `step`.
pub fn snap(value: f32, step: f32) -> f32 {
    (value / step).round() * step
}

/// The rotation of Euler angles in degrees (about x, then y, then z), as the brush uses them.
pub fn rotation_from_degrees(degrees: Vec3) -> Mat3 {
    Transform {
        rotation: degrees,
        ..Transform::default()
    }
    .rotation_matrix()
}

/// Euler angles are kept to this many degrees, so a turn by a round amount gives round angles
/// in the file (82, not 81.99999).
const DEGREE_STEP: f32 = 1e-4;

/// The Euler angles in degrees (about x, then y, then z) of the rotation `m`, to
/// `DEGREE_STEP`, with no negative zeros.
pub fn degrees_from_rotation(m: Mat3) -> Vec3 {
    // R = Rz·Ry·Rx is glam's ZYX order, which returns the angles as (z, y, x).
    let (z, y, x) = Quat::from_mat3(&m).normalize().to_euler(EulerRot::ZYX);
    let degrees = Vec3::new(x, y, z) * (180.0 / std::f32::consts::PI);
    Vec3::from_array(degrees.to_array().map(|d| snap(d, DEGREE_STEP) + 0.0))
}

/// Where a brush's parent frame sits in the world: `world = translation + scale · rotation · p`.
/// Top-level brushes have none (`None` where it is used), so their edits stay exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParentFrame {
    /// Rotation of the parent frame.
    pub rotation: Mat3,
    /// Uniform scale of the parent frame.
    pub scale: f32,
    /// Origin of the parent frame.
    pub translation: Vec3,
}

impl ParentFrame {
    /// The frame of the brushes inside a brush with transform `t`, placed in this frame.
    pub fn child(self, t: &Transform) -> Self {
        Self {
            rotation: self.rotation * t.rotation_matrix(),
            scale: self.scale * t.scale,
            translation: self.point(t.translation),
        }
    }

    /// The frame of a top-level brush's children.
    pub fn of(t: &Transform) -> Self {
        Self {
            rotation: t.rotation_matrix(),
            scale: t.scale,
            translation: t.translation,
        }
    }

    /// `point` of this frame in the world.
    pub fn point(self, point: Vec3) -> Vec3 {
        self.translation + self.rotation * point * self.scale
    }

    /// The world vector `v` in this frame.
    pub fn vector_from_world(self, v: Vec3) -> Vec3 {
        self.rotation.transpose() * v / self.scale
    }
}

/// Where the origin of a brush with transform `t` in `parent` is, and its world rotation.
pub fn world_pose(parent: Option<ParentFrame>, t: &Transform) -> (Vec3, Mat3) {
    match parent {
        None => (t.translation, t.rotation_matrix()),
        Some(p) => (p.point(t.translation), p.rotation * t.rotation_matrix()),
    }
}

/// Where a brush with transform `t` in `parent` sits in the world, as the frame of the brushes
/// inside it.
pub fn placement(parent: Option<ParentFrame>, t: &Transform) -> ParentFrame {
    match parent {
        None => ParentFrame::of(t),
        Some(p) => p.child(t),
    }
}

/// The transform that puts a brush at `world` (its placement in the world) inside `parent`:
/// the inverse of [`placement`], to the Euler angles' `DEGREE_STEP`.
pub fn transform_in(parent: Option<ParentFrame>, world: ParentFrame) -> Transform {
    let (translation, rotation, scale) = match parent {
        None => (world.translation, world.rotation, world.scale),
        Some(p) => (
            p.vector_from_world(world.translation - p.translation),
            p.rotation.transpose() * world.rotation,
            world.scale / p.scale,
        ),
    };
    Transform {
        translation,
        rotation: degrees_from_rotation(rotation),
        scale,
    }
}

/// `t` moved by the world vector `delta`.
pub fn moved(parent: Option<ParentFrame>, t: &Transform, delta: Vec3) -> Transform {
    let local = parent.map_or(delta, |p| p.vector_from_world(delta));
    Transform {
        translation: t.translation + local,
        ..*t
    }
}

/// `t` turned by `angle` radians about the world direction `axis` through its own origin.
pub fn rotated(parent: Option<ParentFrame>, t: &Transform, axis: Vec3, angle: f32) -> Transform {
    let turn = Mat3::from_axis_angle(axis.normalize(), angle);
    let local_turn = match parent {
        None => turn,
        Some(p) => p.rotation.transpose() * turn * p.rotation,
    };
    Transform {
        rotation: degrees_from_rotation(local_turn * t.rotation_matrix()),
        ..*t
    }
}

/// `t` scaled by `factor` about its own origin.
pub fn scaled(t: &Transform, factor: f32) -> Transform {
    Transform {
        scale: t.scale * factor,
        ..*t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn front_view() -> View {
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 90.0,
        };
        View::new(
            &camera,
            [200, 100],
            Vec2::new(10.0, 20.0),
            Vec2::new(200.0, 100.0),
        )
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-4
    }

    #[test]
    fn projection_and_rays_agree_and_match_the_pinhole() {
        let view = front_view();
        // The target lands in the middle; x = 5·tan 45°·2 (the half-width at depth 5) at the
        // right edge.
        assert_eq!(view.project(Vec3::ZERO), Some(Vec2::new(110.0, 70.0)));
        let right = view.project(Vec3::new(10.0, 0.0, 0.0)).unwrap();
        assert!((right - Vec2::new(210.0, 70.0)).length() < 1e-3, "{right}");
        assert!(view.project(Vec3::new(0.0, 0.0, 6.0)).is_none(), "behind");
        let p = Vec3::new(1.0, -2.0, -3.0);
        let (o, d) = view.ray(view.project(p).unwrap());
        assert!(close(o + d * (p - o).length(), p));
        assert!((view.world_per_point(Vec3::ZERO) - 0.1).abs() < 1e-6);
    }

    #[test]
    fn the_closest_point_of_an_axis_to_a_ray() {
        // The ray along −z through x = 2 meets the x axis at s = 2 (from the origin).
        let s = closest_on_axis(Vec3::ZERO, Vec3::X, Vec3::new(2.0, 1.0, 5.0), Vec3::NEG_Z);
        assert!((s.unwrap() - 2.0).abs() < 1e-6);
        // A scaled axis gives the parameter in its own units.
        let s = closest_on_axis(Vec3::ONE, Vec3::Y * 2.0, Vec3::new(0.0, 5.0, 0.0), Vec3::X);
        assert!((s.unwrap() - 2.0).abs() < 1e-6);
        assert_eq!(
            closest_on_axis(Vec3::ZERO, Vec3::Z, Vec3::new(0.0, 0.0, 5.0), Vec3::NEG_Z),
            None,
            "an axis pointing at the eye"
        );
        let hit = ray_plane(Vec3::ZERO, Vec3::Z, Vec3::new(1.0, 2.0, 5.0), Vec3::NEG_Z);
        assert_eq!(hit, Some(Vec3::new(1.0, 2.0, 0.0)));
        assert_eq!(ray_plane(Vec3::ZERO, Vec3::Z, Vec3::Z, Vec3::Z), None);
    }

    #[test]
    fn screen_angles_turn_counter_clockwise_and_snap() {
        let c = Vec2::new(50.0, 50.0);
        // Right of the centre to above it (y down): a quarter turn counter-clockwise.
        let a = screen_angle(c, c + Vec2::X, c - Vec2::Y * 3.0);
        assert!((a - std::f32::consts::FRAC_PI_2).abs() < 1e-6, "{a}");
        assert!((screen_angle(c, c + Vec2::X, c + Vec2::Y) + a).abs() < 1e-6);
        assert_eq!(snap(0.26, 0.1), 0.3);
        assert_eq!(snap(-22.0, 15.0), -15.0);
    }

    #[test]
    fn euler_angles_round_trip_through_a_matrix() {
        for degrees in [
            Vec3::ZERO,
            Vec3::new(10.0, -20.0, 30.0),
            Vec3::new(-80.0, 45.0, 170.0),
        ] {
            let back = degrees_from_rotation(rotation_from_degrees(degrees));
            assert!(close(back, degrees), "{degrees} came back as {back}");
        }
    }

    #[test]
    fn edits_in_a_parent_frame_are_world_edits() {
        let group = Transform {
            translation: Vec3::new(1.0, 2.0, 3.0),
            rotation: Vec3::new(0.0, 90.0, 0.0),
            scale: 2.0,
        };
        let parent = Some(ParentFrame::of(&group));
        let child = Transform {
            translation: Vec3::new(0.5, 0.0, 0.0),
            ..Transform::default()
        };
        let (origin, _) = world_pose(parent, &child);
        // +x of the group is −z of the world after 90° about y, and the group doubles lengths.
        assert!(close(origin, Vec3::new(1.0, 2.0, 2.0)), "{origin}");
        let shifted = moved(parent, &child, Vec3::X);
        assert!(close(world_pose(parent, &shifted).0, origin + Vec3::X));
        let turned = rotated(parent, &child, Vec3::Y, std::f32::consts::FRAC_PI_2);
        let (o, r) = world_pose(parent, &turned);
        assert!(close(o, origin), "a turn keeps the origin");
        assert!(
            close(r * Vec3::X, Vec3::NEG_X),
            "two quarter turns about y: {}",
            r * Vec3::X
        );
        // Placing the child in the world and back into the group gives it again.
        let world = placement(parent, &turned);
        let back = transform_in(parent, world);
        assert!(close(back.translation, turned.translation));
        assert!(close(back.rotation, turned.rotation), "{}", back.rotation);
        assert!((back.scale - turned.scale).abs() < 1e-6);
        let top = transform_in(None, world);
        assert!(close(top.translation, o) && (top.scale - 2.0).abs() < 1e-6);
        // Top level: the exact sum.
        let t = Transform::default();
        assert_eq!(moved(None, &t, Vec3::X * 0.5).translation, Vec3::X * 0.5);
        assert_eq!(scaled(&t, 2.0).scale, 2.0);
    }
}
