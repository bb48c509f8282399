//! The viewport camera as Blender users move it: a turntable orbit about a target point.

use glam::Vec3;
use serde::{Deserialize, Serialize};
use sinew_core::bounds::Aabb;
use sinew_core::camera::Camera;

/// Degrees of orbit per pixel of pointer motion.
const DEGREES_PER_PIXEL: f32 = 0.4;
/// Distance factor of one wheel notch (zooming in shortens the distance by 10 %).
const ZOOM_PER_NOTCH: f32 = 0.9;
/// Closest the eye gets to the target.
const MIN_DISTANCE: f32 = 1e-3;

/// One of the axis views of the numpad.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxisView {
    /// Numpad 1: looking from +Z towards −Z (Ctrl: from −Z).
    Front,
    /// Numpad 3: looking from +X towards −X (Ctrl: from −X).
    Right,
    /// Numpad 7: looking down from +Y (Ctrl: up from −Y).
    Top,
}

/// A camera orbiting `target` at `distance`, turned by `yaw` about +Y and tilted by `pitch`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrbitCamera {
    /// The point the view orbits and looks at.
    pub target: Vec3,
    /// Distance from the eye to the target.
    pub distance: f32,
    /// Turn about +Y in degrees; 0 puts the eye on +Z.
    pub yaw: f32,
    /// Tilt in degrees, −90 (from below) to 90 (from above).
    pub pitch: f32,
    /// Vertical field of view in degrees.
    pub fov_y: f32,
}

impl OrbitCamera {
    /// The orbit that sees what `camera` sees (its roll, if any, is dropped).
    pub fn from_camera(camera: &Camera) -> Self {
        let offset = camera.eye - camera.target;
        let distance = offset.length().max(MIN_DISTANCE);
        Self {
            target: camera.target,
            distance,
            yaw: offset.x.atan2(offset.z).to_degrees(),
            pitch: (offset.y / distance).clamp(-1.0, 1.0).asin().to_degrees(),
            fov_y: camera.fov_y,
        }
    }

    /// The unit vector from the target towards the eye.
    fn backward(&self) -> Vec3 {
        let (y, p) = (self.yaw.to_radians(), self.pitch.to_radians());
        Vec3::new(p.cos() * y.sin(), p.sin(), p.cos() * y.cos())
    }

    /// The screen's up direction: orthogonal to the view, so the top view stays valid.
    fn up(&self) -> Vec3 {
        let (y, p) = (self.yaw.to_radians(), self.pitch.to_radians());
        Vec3::new(-p.sin() * y.sin(), p.cos(), -p.sin() * y.cos())
    }

    /// The pinhole camera of this orbit.
    pub fn camera(&self) -> Camera {
        Camera {
            eye: self.target + self.backward() * self.distance,
            target: self.target,
            up: self.up(),
            fov_y: self.fov_y,
        }
    }

    /// Orbits by a pointer motion of `dx`, `dy` pixels (drag right turns the scene right).
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.yaw = (self.yaw - dx * DEGREES_PER_PIXEL).rem_euclid(360.0);
        self.pitch = (self.pitch + dy * DEGREES_PER_PIXEL).clamp(-90.0, 90.0);
    }

    /// Moves the target with a pointer motion of `dx`, `dy` pixels in a view `height_px` tall,
    /// so the point under the pointer follows it.
    pub fn pan(&mut self, dx: f32, dy: f32, height_px: f32) {
        let world_per_px =
            2.0 * self.distance * (self.fov_y.to_radians() * 0.5).tan() / height_px.max(1.0);
        let right = self.up().cross(self.backward());
        self.target += (-right * dx + self.up() * dy) * world_per_px;
    }

    /// Zooms by `notches` of the wheel (positive: closer).
    pub fn zoom(&mut self, notches: f32) {
        self.distance = (self.distance * ZOOM_PER_NOTCH.powf(notches)).max(MIN_DISTANCE);
    }

    /// Looks along an axis; `opposite` looks from the other side (Ctrl in Blender).
    pub fn axis_view(&mut self, view: AxisView, opposite: bool) {
        let flip = if opposite { 180.0 } else { 0.0 };
        (self.yaw, self.pitch) = match view {
            AxisView::Front => (flip, 0.0),
            AxisView::Right => (90.0 + flip, 0.0),
            AxisView::Top => (0.0, if opposite { -90.0 } else { 90.0 }),
        };
    }

    /// Centres `bounds` and backs off until its bounding sphere fills the view's height.
    /// Infinite or empty bounds (a plane) leave the camera as it is.
    pub fn frame(&mut self, bounds: &Aabb) {
        if bounds.is_empty() || !bounds.is_finite() {
            return;
        }
        let radius = (bounds.size().length() * 0.5).max(0.01);
        self.target = bounds.center();
        self.distance = radius / (self.fov_y.to_radians() * 0.5).sin() * 1.1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::validate::{FieldPath, Validate};

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-4
    }

    #[test]
    fn an_orbit_made_from_a_camera_sees_the_same_view() {
        let camera = Camera {
            eye: Vec3::new(2.5, 2.6, 8.7),
            target: Vec3::new(-0.3, 0.9, 0.0),
            up: Vec3::Y,
            fov_y: 36.0,
        };
        let back = OrbitCamera::from_camera(&camera).camera();
        assert!(close(back.eye, camera.eye), "{back:?}");
        assert!(close(back.target, camera.target));
        assert_eq!(back.fov_y, 36.0);
    }

    #[test]
    fn axis_views_look_along_the_axes_and_stay_valid() {
        let mut orbit = OrbitCamera::from_camera(&Camera::default());
        for (view, backward) in [
            (AxisView::Front, Vec3::Z),
            (AxisView::Right, Vec3::X),
            (AxisView::Top, Vec3::Y),
        ] {
            for opposite in [false, true] {
                orbit.axis_view(view, opposite);
                let c = orbit.camera();
                let expected = if opposite { -backward } else { backward };
                assert!(
                    close((c.eye - c.target).normalize(), expected),
                    "{view:?} {opposite}: {c:?}"
                );
                c.validate(&FieldPath::root()).expect("a valid camera");
            }
        }
    }

    #[test]
    fn pan_moves_the_target_across_the_view_and_zoom_the_distance() {
        let mut orbit = OrbitCamera::from_camera(&Camera::default());
        orbit.axis_view(AxisView::Front, false);
        let (target, distance) = (orbit.target, orbit.distance);
        // Dragging right by the view's height moves the target left by the visible height.
        orbit.pan(100.0, 0.0, 100.0);
        let visible = 2.0 * distance * (orbit.fov_y.to_radians() * 0.5).tan();
        assert!(
            close(orbit.target, target - Vec3::X * visible),
            "{:?}",
            orbit.target
        );
        assert_eq!(orbit.distance, distance);
        orbit.zoom(1.0);
        assert!((orbit.distance - distance * 0.9).abs() < 1e-5);
    }

    #[test]
    fn framing_puts_the_bounds_in_the_middle_and_in_view() {
        let mut orbit = OrbitCamera::from_camera(&Camera::default());
        let bounds = Aabb::new(Vec3::new(1.0, 1.0, 1.0), Vec3::new(3.0, 2.0, 2.0));
        orbit.frame(&bounds);
        assert!(close(orbit.target, bounds.center()));
        let radius = bounds.size().length() * 0.5;
        let half_angle = (radius / orbit.distance).asin().to_degrees();
        assert!(
            half_angle < orbit.fov_y * 0.5,
            "the bounding sphere fits the view"
        );
        let before = orbit;
        orbit.frame(&Aabb::everything());
        assert_eq!(orbit, before, "infinite bounds leave the view alone");
    }
}
