//! The Kelvinlet gizmo over the viewport image: the centre as a dot, the radius and the outer
//! radii of bi- and tri-scale falloff as circles (each sphere's outline, drawn as a circle of its
//! radius at the centre's depth), and the brush's own handle: the grab's displacement as an
//! arrow, the twist's angle as a ring about its axis, the scale's rate as a radial handle, the
//! pinch's stretches as three axis handles. Drawn and hit-tested through the transform gizmo's
//! [`View`], so it sits on the traced image; [`dragged`] is what a drag of each handle does.

use crate::app::transform::math::{View, closest_on_axis, ray_plane, screen_angle, to_segment};
use crate::app::viewport_handles::{HIT_POINTS, HOT};
use eframe::egui::{self, Color32, Pos2, Stroke};
use glam::{Mat3, Vec2, Vec3};
use sinew_core::deform::{Falloff, Kelvinlet, KelvinletBrush};

/// Radius of the centre dot, in points.
const CENTRE_POINTS: f32 = 5.0;
/// Points on the twist ring.
const RING_SEGMENTS: usize = 64;
/// The twist ring's radius, in brush radii: outside the radius circle, so that one stays
/// draggable when the twist axis faces the eye.
const TWIST_RING: f32 = 1.25;
/// The scale handle's direction on screen (up and to the right, clear of the axes' corner).
const SCALE_DIRECTION: Vec2 = Vec2::new(std::f32::consts::FRAC_1_SQRT_2, -0.707_106_77);

const CENTRE: Color32 = Color32::from_rgb(245, 245, 245);
const RADIUS: Color32 = Color32::from_rgb(90, 210, 230);
const OUTER: Color32 = Color32::from_rgb(60, 140, 160);
const DISPLACEMENT: Color32 = Color32::from_rgb(250, 150, 60);
const TWIST: Color32 = Color32::from_rgb(220, 110, 230);
const SCALE: Color32 = Color32::from_rgb(120, 220, 110);
/// X red, Y green, Z blue, as the transform gizmo's axes.
const AXIS_COLORS: [Color32; 3] = [
    Color32::from_rgb(230, 80, 80),
    Color32::from_rgb(110, 200, 80),
    Color32::from_rgb(80, 140, 240),
];

/// A part of the Kelvinlet gizmo the pointer can take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handle {
    /// The centre: drag to move the brush (in the view's plane; Shift: along the view).
    Centre,
    /// The grab's arrow tip: drag to set the displacement (in the view's plane; Shift: along
    /// the view).
    Displacement,
    /// A radius circle: 0 is `radius`, then the falloff's radii from the inside out.
    Radius(usize),
    /// The twist's ring: drag along it to turn the angle.
    TwistRing,
    /// The scale's radial handle: its distance from the centre is `(1 + rate)` radii.
    ScaleRate,
    /// A pinch axis handle: its distance from the centre along world axis `i` is
    /// `(1 + matrix[i][i])` radii.
    PinchAxis(usize),
}

fn pos(v: Vec2) -> Pos2 {
    Pos2::new(v.x, v.y)
}

/// Every radius of `k`'s falloff, `radius` first, from the inside out.
pub fn radii(k: &Kelvinlet) -> Vec<f32> {
    match k.falloff {
        Falloff::Single => vec![k.radius],
        Falloff::BiScale { outer_radius } => vec![k.radius, outer_radius],
        Falloff::TriScale {
            middle_radius,
            outer_radius,
        } => vec![k.radius, middle_radius, outer_radius],
    }
}

/// `k` with radius `i` of [`radii`] set to `value`.
fn with_radius(k: &Kelvinlet, i: usize, value: f32) -> Kelvinlet {
    let mut k = k.clone();
    match (&mut k.falloff, i) {
        (_, 0) => k.radius = value,
        (Falloff::BiScale { outer_radius }, 1) => *outer_radius = value,
        (Falloff::TriScale { middle_radius, .. }, 1) => *middle_radius = value,
        (Falloff::TriScale { outer_radius, .. }, 2) => *outer_radius = value,
        _ => {}
    }
    k
}

/// The twist's axis (unit), or the view's axis towards the eye when the twist is zero.
fn twist_axis(rotation: Vec3, view: &View) -> Vec3 {
    rotation.try_normalize().unwrap_or(-view.forward())
}

/// How far the pointer moved the world point `at`, from `from` to `to`: in the plane through
/// `at` facing the view, or with `along_view` (Shift) along the view's axis, away from the eye
/// as the pointer goes up.
pub fn view_motion(view: &View, at: Vec3, from: Vec2, to: Vec2, along_view: bool) -> Vec3 {
    if along_view {
        return view.forward() * (from.y - to.y) * view.world_per_point(at);
    }
    let on_plane = |p: Vec2| {
        let (origin, dir) = view.ray(p);
        ray_plane(at, view.forward(), origin, dir)
    };
    match (on_plane(from), on_plane(to)) {
        (Some(a), Some(b)) => b - a,
        _ => Vec3::ZERO,
    }
}

/// `k` after its `handle` was dragged from `from` to `to` (viewport points) in `view`.
/// Unchecked: the caller validates the result.
pub fn dragged(
    k: &Kelvinlet,
    handle: Handle,
    view: &View,
    from: Vec2,
    to: Vec2,
    along_view: bool,
) -> Kelvinlet {
    let mut out = k.clone();
    let Some(centre) = view.project(k.centre) else {
        return out;
    };
    let per_point = view.world_per_point(k.centre);
    match (handle, &mut out.brush) {
        (Handle::Centre, _) => out.centre += view_motion(view, k.centre, from, to, along_view),
        (Handle::Displacement, KelvinletBrush::Grab { displacement }) => {
            *displacement += view_motion(view, k.centre + *displacement, from, to, along_view);
        }
        (Handle::Radius(i), _) => return with_radius(k, i, to.distance(centre) * per_point),
        (Handle::TwistRing, KelvinletBrush::Twist { rotation }) => {
            let axis = twist_axis(*rotation, view);
            // A turn that is counter-clockwise on screen is positive about an axis towards
            // the eye.
            let facing = if axis.dot(-view.forward()) < 0.0 {
                -1.0
            } else {
                1.0
            };
            let angle = rotation.length() + facing * screen_angle(centre, from, to);
            *rotation = axis * angle;
        }
        (Handle::ScaleRate, KelvinletBrush::Scale { rate }) => {
            *rate = to.distance(centre) * per_point / k.radius - 1.0;
        }
        (Handle::PinchAxis(i), KelvinletBrush::Pinch { matrix }) => {
            let (origin, dir) = view.ray(to);
            if let Some(s) = closest_on_axis(k.centre, Vec3::AXES[i], origin, dir) {
                let change = s / k.radius - 1.0 - matrix.col(i)[i];
                *matrix = stretched(*matrix, i, change);
            }
        }
        _ => {}
    }
    out
}

/// `m` with `change` added to its diagonal entry `i` and half of it taken from each other
/// diagonal entry, so a traceless matrix stays traceless and symmetric.
fn stretched(m: Mat3, i: usize, change: f32) -> Mat3 {
    let mut cols = m.to_cols_array_2d();
    for (j, col) in cols.iter_mut().enumerate() {
        col[j] += if j == i { change } else { -0.5 * change };
    }
    Mat3::from_cols_array_2d(&cols)
}

/// The gizmo of one Kelvinlet in one view.
#[derive(Debug, Clone)]
pub struct KelvinletGizmo {
    k: Kelvinlet,
    view: View,
    /// Where the centre is drawn.
    centre: Vec2,
    /// World units per point at the centre's depth.
    per_point: f32,
}

impl KelvinletGizmo {
    /// The gizmo of `k` in `view`; `None` when its centre is behind the eye.
    pub fn new(view: View, k: &Kelvinlet) -> Option<Self> {
        Some(Self {
            centre: view.project(k.centre)?,
            per_point: view.world_per_point(k.centre),
            k: k.clone(),
            view,
        })
    }

    /// Each radius circle's radius on screen, in points, `radius` first.
    pub fn circles(&self) -> Vec<f32> {
        radii(&self.k).iter().map(|r| r / self.per_point).collect()
    }

    /// Where the grab's arrow ends (the displaced centre), for a grab.
    pub fn tip(&self) -> Option<Vec2> {
        match self.k.brush {
            KelvinletBrush::Grab { displacement } => {
                self.view.project(self.k.centre + displacement)
            }
            _ => None,
        }
    }

    /// The twist's ring: a circle of [`TWIST_RING`] radii about its axis, as drawn.
    fn ring(&self) -> Vec<Vec2> {
        let KelvinletBrush::Twist { rotation } = self.k.brush else {
            return Vec::new();
        };
        let (u, v) = twist_axis(rotation, &self.view).any_orthonormal_pair();
        (0..=RING_SEGMENTS)
            .filter_map(|i| {
                let a = i as f32 / RING_SEGMENTS as f32 * std::f32::consts::TAU;
                let offset = (u * a.cos() + v * a.sin()) * self.k.radius * TWIST_RING;
                self.view.project(self.k.centre + offset)
            })
            .collect()
    }

    /// Where the scale's radial handle is, for a scale.
    pub fn scale_handle(&self) -> Option<Vec2> {
        let KelvinletBrush::Scale { rate } = self.k.brush else {
            return None;
        };
        let points = self.k.radius * (1.0 + rate).max(0.0) / self.per_point;
        Some(self.centre + SCALE_DIRECTION * points)
    }

    /// Where pinch axis handle `i` is, for a pinch.
    pub fn pinch_handle(&self, i: usize) -> Option<Vec2> {
        let KelvinletBrush::Pinch { matrix } = self.k.brush else {
            return None;
        };
        let length = self.k.radius * (1.0 + matrix.col(i)[i]);
        self.view.project(self.k.centre + Vec3::AXES[i] * length)
    }

    /// The handle under the pointer at `p`, if any: the centre and the brush's handles before
    /// the circles, and of the circles the nearest.
    pub fn hit(&self, p: Vec2) -> Option<Handle> {
        let near = |at: Option<Vec2>| at.is_some_and(|at| at.distance(p) <= HIT_POINTS);
        if p.distance(self.centre) <= CENTRE_POINTS + 2.0 {
            return Some(Handle::Centre);
        }
        if near(self.tip()) {
            return Some(Handle::Displacement);
        }
        if near(self.scale_handle()) {
            return Some(Handle::ScaleRate);
        }
        if let Some(i) = (0..3).find(|&i| near(self.pinch_handle(i))) {
            return Some(Handle::PinchAxis(i));
        }
        let ring = self.ring();
        if ring
            .windows(2)
            .any(|w| to_segment(p, w[0], w[1]) <= HIT_POINTS)
        {
            return Some(Handle::TwistRing);
        }
        let from_centre = p.distance(self.centre);
        self.circles()
            .into_iter()
            .enumerate()
            .map(|(i, r)| (i, (from_centre - r).abs()))
            .filter(|(_, d)| *d <= HIT_POINTS)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| Handle::Radius(i))
    }

    /// Draws the gizmo; `hot` is the handle under the pointer or being dragged.
    pub fn paint(&self, painter: &egui::Painter, hot: Option<Handle>) {
        let color = |h: Handle, base: Color32| if hot == Some(h) { HOT } else { base };
        let centre = pos(self.centre);
        for (i, r) in self.circles().into_iter().enumerate() {
            let (base, width) = if i == 0 { (RADIUS, 1.5) } else { (OUTER, 1.0) };
            let stroke = Stroke::new(width, color(Handle::Radius(i), base));
            painter.circle_stroke(centre, r, stroke);
        }
        if let Some(tip) = self.tip() {
            let c = color(Handle::Displacement, DISPLACEMENT);
            painter.line_segment([centre, pos(tip)], Stroke::new(2.0, c));
            painter.circle_filled(pos(tip), 4.0, c);
        }
        let ring: Vec<Pos2> = self.ring().into_iter().map(pos).collect();
        if !ring.is_empty() {
            let c = color(Handle::TwistRing, TWIST);
            painter.add(egui::Shape::line(ring, Stroke::new(2.0, c)));
        }
        if let Some(handle) = self.scale_handle() {
            let c = color(Handle::ScaleRate, SCALE);
            painter.line_segment([centre, pos(handle)], Stroke::new(1.0, c));
            let square = egui::Rect::from_center_size(pos(handle), egui::vec2(9.0, 9.0));
            painter.rect_filled(square, 1.0, c);
        }
        for (i, base) in AXIS_COLORS.into_iter().enumerate() {
            let Some(handle) = self.pinch_handle(i) else {
                continue;
            };
            let c = color(Handle::PinchAxis(i), base);
            painter.line_segment([centre, pos(handle)], Stroke::new(1.5, c));
            let square = egui::Rect::from_center_size(pos(handle), egui::vec2(8.0, 8.0));
            painter.rect_filled(square, 1.0, c);
        }
        let c = color(Handle::Centre, CENTRE);
        painter.circle_filled(centre, CENTRE_POINTS, c);
        painter.circle_stroke(centre, CENTRE_POINTS, Stroke::new(1.0, Color32::BLACK));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::camera::Camera;

    /// Looking down −z from 5 units away with a 90° field of view over 400 points: at the
    /// origin's depth, one point is 2·5·tan 45° / 400 = 0.025 units.
    fn view() -> View {
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 90.0,
        };
        View::new(&camera, [400, 400], Vec2::ZERO, Vec2::new(400.0, 400.0))
    }

    const PER_POINT: f32 = 0.025;

    fn kelvinlet(brush: KelvinletBrush, falloff: Falloff) -> Kelvinlet {
        Kelvinlet {
            brush,
            falloff,
            radius: 1.0,
            ..Kelvinlet::default()
        }
    }

    fn grab(displacement: Vec3) -> KelvinletBrush {
        KelvinletBrush::Grab { displacement }
    }

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-4
    }

    #[test]
    fn the_circles_have_the_radii_and_are_taken_on_their_lines() {
        let falloff = Falloff::TriScale {
            middle_radius: 2.0,
            outer_radius: 3.0,
        };
        let g = KelvinletGizmo::new(view(), &kelvinlet(grab(Vec3::ZERO), falloff)).unwrap();
        let c = g.centre;
        assert_eq!(c, Vec2::new(200.0, 200.0));
        let circles = g.circles();
        for (r, want) in circles.iter().zip([40.0, 80.0, 120.0]) {
            assert!((r - want).abs() < 1e-3, "{circles:?}");
        }
        assert_eq!(g.hit(c), Some(Handle::Centre));
        assert_eq!(g.hit(c + Vec2::new(0.0, 42.0)), Some(Handle::Radius(0)));
        assert_eq!(g.hit(c + Vec2::new(-79.0, 0.0)), Some(Handle::Radius(1)));
        assert_eq!(g.hit(c + Vec2::new(0.0, -121.0)), Some(Handle::Radius(2)));
        assert_eq!(g.hit(c + Vec2::new(0.0, 60.0)), None);
    }

    #[test]
    fn dragging_a_radius_circle_sets_that_radius_to_the_pointers_distance() {
        let k = kelvinlet(grab(Vec3::ZERO), Falloff::BiScale { outer_radius: 2.0 });
        let c = Vec2::new(200.0, 200.0);
        let out = dragged(
            &k,
            Handle::Radius(1),
            &view(),
            c + Vec2::new(80.0, 0.0),
            c + Vec2::new(0.0, 100.0),
            false,
        );
        assert_eq!(out.falloff, Falloff::BiScale { outer_radius: 2.5 });
        assert_eq!(out.radius, 1.0);
        let out = dragged(&k, Handle::Radius(0), &view(), c, c + Vec2::X * 20.0, false);
        assert!((out.radius - 0.5).abs() < 1e-5, "{}", out.radius);
    }

    #[test]
    fn the_grab_arrow_follows_the_pointer_in_the_view_plane_and_shift_goes_along_the_view() {
        let k = kelvinlet(grab(Vec3::ZERO), Falloff::Single);
        let g = KelvinletGizmo::new(view(), &k).unwrap();
        let c = g.centre;
        assert_eq!(
            g.hit(c),
            Some(Handle::Centre),
            "the centre wins over the tip"
        );
        let moved = dragged(
            &k,
            Handle::Displacement,
            &view(),
            c,
            c + Vec2::new(40.0, -20.0),
            false,
        );
        let KelvinletBrush::Grab { displacement } = moved.brush else {
            unreachable!()
        };
        assert!(
            close(displacement, Vec3::new(1.0, 0.5, 0.0)),
            "{displacement}"
        );
        let g = KelvinletGizmo::new(view(), &moved).unwrap();
        let tip = g.tip().unwrap();
        assert!(tip.distance(c + Vec2::new(40.0, -20.0)) < 1e-3, "{tip}");
        assert_eq!(g.hit(tip + Vec2::ONE), Some(Handle::Displacement));
        // Shift: up by 40 points pushes the tip 40 × (world per point at its depth) away.
        let pushed = dragged(
            &moved,
            Handle::Displacement,
            &view(),
            tip,
            tip - Vec2::Y * 40.0,
            true,
        );
        let KelvinletBrush::Grab { displacement } = pushed.brush else {
            unreachable!()
        };
        assert!(
            close(displacement, Vec3::new(1.0, 0.5, -40.0 * PER_POINT)),
            "{displacement}"
        );
        let centred = dragged(
            &k,
            Handle::Centre,
            &view(),
            c,
            c + Vec2::new(0.0, 40.0),
            false,
        );
        assert!(
            close(centred.centre, Vec3::new(0.0, -1.0, 0.0)),
            "{}",
            centred.centre
        );
        assert_eq!(centred.brush, k.brush);
    }

    #[test]
    fn the_twist_ring_turns_by_the_angle_swept_about_the_centre() {
        let k = kelvinlet(
            KelvinletBrush::Twist {
                rotation: Vec3::Z * 0.5,
            },
            Falloff::Single,
        );
        let g = KelvinletGizmo::new(view(), &k).unwrap();
        let c = g.centre;
        // The axis faces the eye: the ring is a circle of 1.25 radii, 50 points; the radius
        // circle inside it stays draggable.
        let on_ring = c + Vec2::new(0.0, -50.0);
        assert_eq!(g.hit(on_ring), Some(Handle::TwistRing));
        assert_eq!(g.hit(c + Vec2::new(0.0, 40.0)), Some(Handle::Radius(0)));
        // A quarter turn counter-clockwise on screen (top to left) adds π/2 about +z.
        let out = dragged(
            &k,
            Handle::TwistRing,
            &view(),
            on_ring,
            c - Vec2::X * 50.0,
            false,
        );
        let KelvinletBrush::Twist { rotation } = out.brush else {
            unreachable!()
        };
        assert!(
            close(rotation, Vec3::Z * (0.5 + std::f32::consts::FRAC_PI_2)),
            "{rotation}"
        );
        // About −z, the same sweep turns the other way.
        let back = kelvinlet(
            KelvinletBrush::Twist {
                rotation: -Vec3::Z * 0.5,
            },
            Falloff::Single,
        );
        let out = dragged(
            &back,
            Handle::TwistRing,
            &view(),
            on_ring,
            c - Vec2::X * 50.0,
            false,
        );
        let KelvinletBrush::Twist { rotation } = out.brush else {
            unreachable!()
        };
        assert!(
            close(rotation, -Vec3::Z * (0.5 - std::f32::consts::FRAC_PI_2)),
            "{rotation}"
        );
    }

    #[test]
    fn the_scale_handle_sits_at_one_plus_rate_radii_and_sets_the_rate() {
        let k = kelvinlet(KelvinletBrush::Scale { rate: 0.5 }, Falloff::Single);
        let g = KelvinletGizmo::new(view(), &k).unwrap();
        let handle = g.scale_handle().unwrap();
        assert!((handle.distance(g.centre) - 60.0).abs() < 1e-3, "{handle}");
        assert_eq!(g.hit(handle), Some(Handle::ScaleRate));
        let out = dragged(
            &k,
            Handle::ScaleRate,
            &view(),
            handle,
            g.centre + Vec2::X * 20.0,
            false,
        );
        let KelvinletBrush::Scale { rate } = out.brush else {
            unreachable!()
        };
        assert!((rate + 0.5).abs() < 1e-5, "{rate}");
    }

    #[test]
    fn a_pinch_axis_handle_stretches_its_axis_and_keeps_the_matrix_traceless() {
        let k = kelvinlet(
            KelvinletBrush::Pinch { matrix: Mat3::ZERO },
            Falloff::Single,
        );
        let g = KelvinletGizmo::new(view(), &k).unwrap();
        let x = g.pinch_handle(0).unwrap();
        assert!(x.distance(g.centre + Vec2::X * 40.0) < 1e-3, "{x}");
        assert_eq!(g.hit(x), Some(Handle::PinchAxis(0)));
        assert_eq!(
            g.pinch_handle(2).map(|z| g.hit(z)),
            Some(Some(Handle::Centre))
        );
        let out = dragged(
            &k,
            Handle::PinchAxis(0),
            &view(),
            x,
            x + Vec2::X * 20.0,
            false,
        );
        let KelvinletBrush::Pinch { matrix } = out.brush else {
            unreachable!()
        };
        let want = Mat3::from_diagonal(Vec3::new(0.5, -0.25, -0.25));
        assert!(matrix.abs_diff_eq(want, 1e-5), "{matrix}");
    }
}
