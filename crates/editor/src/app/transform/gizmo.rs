//! The transform gizmo over the viewport image: arrows to move along an axis (and a centre ring
//! to move in the view's plane), rings to turn about an axis (and an outer ring about the view's
//! axis), and square-tipped handles to scale. Drawn with egui's painter through the viewport's
//! own projection; brushes have one uniform scale, so every scale handle scales uniformly.

use super::math::{View, to_segment};
use super::session::Kind;
use eframe::egui::{self, Color32, Pos2, Stroke};
use glam::{Vec2, Vec3};

/// Length of an arrow on screen, in points.
pub const ARROW_POINTS: f32 = 70.0;
/// How near a handle the pointer must be to take it, in points.
const HIT_POINTS: f32 = 7.0;
/// Radius of the centre ring, in points.
const CENTRE_POINTS: f32 = 8.0;
/// The outer (view-axis) ring's radius, in arrow lengths.
const OUTER_RING: f32 = 1.25;
/// Points on a ring.
const RING_SEGMENTS: usize = 48;
/// An arrow seen more end-on than this many points long is left out (it cannot be dragged).
const SHORTEST_ARROW: f32 = 12.0;

/// X red, Y green, Z blue, as the axes in the viewport's corner.
const AXIS_COLORS: [Color32; 3] = [
    Color32::from_rgb(230, 80, 80),
    Color32::from_rgb(110, 200, 80),
    Color32::from_rgb(80, 140, 240),
];
/// The colour of the handle under the pointer or being dragged.
const HOT: Color32 = Color32::from_rgb(255, 220, 90);

/// A part of the gizmo the pointer can take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handle {
    /// An axis of the gizmo: its arrow, ring or scale handle.
    Axis(usize),
    /// The centre ring (move in the view's plane, scale) or the outer ring (turn about the
    /// view's axis).
    Free,
}

fn pos(v: Vec2) -> Pos2 {
    Pos2::new(v.x, v.y)
}

/// The gizmo of one brush in one view.
#[derive(Debug, Clone)]
pub struct Gizmo {
    kind: Kind,
    view: View,
    origin: Vec3,
    /// The world directions of its axes (the world's, or the brush's own).
    axes: [Vec3; 3],
    /// Where the origin is drawn.
    centre: Vec2,
    /// An arrow's length in world units at the origin's depth.
    length: f32,
}

impl Gizmo {
    /// The gizmo of a `kind` transform at `origin` with `axes`; `None` behind the eye.
    pub fn new(kind: Kind, view: View, origin: Vec3, axes: [Vec3; 3]) -> Option<Self> {
        Some(Self {
            kind,
            view,
            origin,
            axes,
            centre: view.project(origin)?,
            length: ARROW_POINTS * view.world_per_point(origin),
        })
    }

    /// Where the tip of axis `i` is drawn, if it is long enough on screen to take.
    pub fn tip(&self, i: usize) -> Option<Vec2> {
        let tip = self
            .view
            .project(self.origin + self.axes[i] * self.length)?;
        (tip.distance(self.centre) >= SHORTEST_ARROW).then_some(tip)
    }

    /// The ring about axis `i`, as drawn.
    fn ring(&self, i: usize) -> Vec<Vec2> {
        let axis = self.axes[i];
        let u = self.axes[(i + 1) % 3];
        let v = axis.cross(u);
        (0..=RING_SEGMENTS)
            .filter_map(|k| {
                let a = k as f32 / RING_SEGMENTS as f32 * std::f32::consts::TAU;
                self.view
                    .project(self.origin + (u * a.cos() + v * a.sin()) * self.length)
            })
            .collect()
    }

    fn outer_radius(&self) -> f32 {
        ARROW_POINTS * OUTER_RING
    }

    /// The handle under the pointer at `p`, if any.
    pub fn hit(&self, p: Vec2) -> Option<Handle> {
        let near = |d: f32| d <= HIT_POINTS;
        let axis = (0..3).find(|&i| match self.kind {
            Kind::Rotate => self
                .ring(i)
                .windows(2)
                .any(|w| near(to_segment(p, w[0], w[1]))),
            Kind::Move | Kind::Scale => self.tip(i).is_some_and(|tip| {
                // The shaft near the centre belongs to the centre ring.
                let from = self.centre + (tip - self.centre) * 0.25;
                near(to_segment(p, from, tip))
            }),
        });
        if let Some(i) = axis {
            return Some(Handle::Axis(i));
        }
        let from_centre = p.distance(self.centre);
        let free = match self.kind {
            Kind::Rotate => near((from_centre - self.outer_radius()).abs()),
            Kind::Move | Kind::Scale => from_centre <= CENTRE_POINTS + HIT_POINTS * 0.5,
        };
        free.then_some(Handle::Free)
    }

    /// Draws the gizmo; `hot` is the handle under the pointer or being dragged.
    pub fn paint(&self, painter: &egui::Painter, hot: Option<Handle>) {
        let color = |h: Handle, base: Color32| if hot == Some(h) { HOT } else { base };
        let centre = pos(self.centre);
        let free = color(Handle::Free, Color32::from_gray(235));
        match self.kind {
            Kind::Rotate => {
                painter.circle_stroke(centre, self.outer_radius(), Stroke::new(1.5, free));
                for (i, base) in AXIS_COLORS.into_iter().enumerate() {
                    let line: Vec<Pos2> = self.ring(i).into_iter().map(pos).collect();
                    let c = color(Handle::Axis(i), base);
                    painter.add(egui::Shape::line(line, Stroke::new(2.0, c)));
                }
            }
            Kind::Move | Kind::Scale => {
                for (i, base) in AXIS_COLORS.into_iter().enumerate() {
                    let Some(tip) = self.tip(i) else { continue };
                    let c = color(Handle::Axis(i), base);
                    painter.line_segment([centre, pos(tip)], Stroke::new(2.5, c));
                    let dir = (tip - self.centre).normalize();
                    if self.kind == Kind::Move {
                        let (back, side) = (tip - dir * 12.0, dir.perp() * 5.0);
                        let head = vec![pos(tip + dir * 2.0), pos(back + side), pos(back - side)];
                        painter.add(egui::Shape::convex_polygon(head, c, Stroke::NONE));
                    } else {
                        let square = egui::Rect::from_center_size(pos(tip), egui::vec2(9.0, 9.0));
                        painter.rect_filled(square, 1.0, c);
                    }
                }
                painter.circle_stroke(centre, CENTRE_POINTS, Stroke::new(1.5, free));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::camera::Camera;

    fn gizmo(kind: Kind) -> Gizmo {
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 90.0,
        };
        let view = View::new(&camera, [400, 400], Vec2::ZERO, Vec2::new(400.0, 400.0));
        Gizmo::new(kind, view, Vec3::ZERO, [Vec3::X, Vec3::Y, Vec3::Z]).unwrap()
    }

    #[test]
    fn arrows_point_along_their_axes_and_are_taken_near_their_tips() {
        let g = gizmo(Kind::Move);
        let c = g.centre;
        assert_eq!(c, Vec2::new(200.0, 200.0));
        let x = g.tip(0).unwrap();
        assert!((x - (c + Vec2::X * ARROW_POINTS)).length() < 1e-3, "{x}");
        assert!(g.tip(1).unwrap().y < c.y, "y is up on screen");
        assert_eq!(g.tip(2), None, "z points at the eye: no arrow to take");
        assert_eq!(g.hit(x - Vec2::X * 5.0), Some(Handle::Axis(0)));
        assert_eq!(g.hit(c + Vec2::new(3.0, 3.0)), Some(Handle::Free));
        assert_eq!(g.hit(c + Vec2::new(40.0, 40.0)), None);
    }

    #[test]
    fn rings_are_taken_on_their_lines() {
        let g = gizmo(Kind::Rotate);
        let c = g.centre;
        // The ring about z faces the eye: a circle of one arrow length (the rings about x and
        // y are seen edge-on, as the lines through the centre).
        let diagonal = Vec2::new(1.0, 1.0).normalize() * ARROW_POINTS;
        assert_eq!(g.hit(c + diagonal), Some(Handle::Axis(2)));
        assert_eq!(g.hit(c + Vec2::new(0.0, 50.0)), Some(Handle::Axis(0)));
        assert_eq!(
            g.hit(c + Vec2::new(0.0, -ARROW_POINTS * OUTER_RING)),
            Some(Handle::Free)
        );
        assert_eq!(g.hit(c + Vec2::new(20.0, 30.0)), None);
    }
}
