//! The twist and bend handles on screen: the axis drawn through the origin with an arrow to its
//! tip one unit along it, the origin as a dot, the angle dial (a twist's: the helix the twist
//! makes of a line beside the axis over that unit, ending at the handle; a bend's: the arc from
//! the axis to the spine's direction one unit into the bend), the rate as a label beside the
//! handle, and a bend's range as a thick stretch of the axis between two end bars. Drawn and
//! hit-tested through the transform gizmo's [`View`], so they sit on the traced image.

use super::drag::Handle;
use super::geometry::{self, Dial, UNIT};
use crate::app::transform::math::View;
use crate::app::viewport_handles::{HIT_POINTS, HOT};
use eframe::egui::{self, Color32, Pos2, Stroke};
use glam::{Vec2, Vec3};
use sinew_core::deform::Deformer;

/// Radius of the origin dot, in points.
const ORIGIN_POINTS: f32 = 5.0;
/// Points along a drawn arc or helix.
const SEGMENTS: usize = 32;
/// Half the length of a range end's bar across the axis, in points.
const BAR_POINTS: f32 = 7.0;

const ORIGIN: Color32 = Color32::from_rgb(245, 245, 245);
const AXIS: Color32 = Color32::from_rgb(90, 210, 230);
const DIAL: Color32 = Color32::from_rgb(220, 110, 230);
const DIAL_GUIDE: Color32 = Color32::from_rgba_premultiplied(150, 80, 160, 150);
const RANGE: Color32 = Color32::from_rgb(250, 150, 60);
const LABEL: Color32 = Color32::from_gray(235);
const LABEL_PLATE: Color32 = Color32::from_black_alpha(170);

fn pos(v: Vec2) -> Pos2 {
    Pos2::new(v.x, v.y)
}

/// The handles of one twist or bend in one view.
#[derive(Debug, Clone)]
pub struct AxisGizmo {
    view: View,
    origin: Vec3,
    axis: Vec3,
    dial: Dial,
    /// A bend's range, `[start, end]` along the axis.
    range: Option<[f32; 2]>,
    twist: bool,
}

impl AxisGizmo {
    /// The handles of `d` in `view`; `None` when it is neither a twist nor a bend.
    pub fn new(view: View, d: &Deformer) -> Option<Self> {
        let (origin, axis) = geometry::placement(d)?;
        Some(Self {
            view,
            origin,
            axis,
            dial: geometry::dial(d)?,
            range: match d {
                Deformer::Bend(b) => Some(b.range),
                _ => None,
            },
            twist: matches!(d, Deformer::Twist(_)),
        })
    }

    fn on_axis(&self, s: f32) -> Option<Vec2> {
        self.view.project(self.origin + self.axis * s)
    }

    fn origin_at(&self) -> Option<Vec2> {
        self.view.project(self.origin)
    }

    fn tip_at(&self) -> Option<Vec2> {
        self.on_axis(UNIT)
    }

    fn angle_at(&self) -> Option<Vec2> {
        self.view.project(self.dial.handle())
    }

    /// The ends of the drawn axis: over the unit either side of the origin and the range.
    fn axis_span(&self) -> [f32; 2] {
        let [lo, hi] = self.range.unwrap_or([0.0, 0.0]);
        [lo.min(-UNIT), hi.max(UNIT)]
    }

    /// The handle under the pointer at `p`, if any: the origin, the angle handle, the tip, then
    /// the nearer range end.
    pub fn hit(&self, p: Vec2) -> Option<Handle> {
        let near = |at: Option<Vec2>, reach: f32| at.is_some_and(|at| at.distance(p) <= reach);
        if near(self.origin_at(), ORIGIN_POINTS + 2.0) {
            return Some(Handle::Origin);
        }
        if near(self.angle_at(), HIT_POINTS) {
            return Some(Handle::Angle);
        }
        if near(self.tip_at(), HIT_POINTS) {
            return Some(Handle::Tip);
        }
        let range = self.range?;
        (0..2)
            .filter_map(|end| Some((end, self.on_axis(range[end])?.distance(p))))
            .filter(|(_, d)| *d <= HIT_POINTS)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(end, _)| Handle::Range(end))
    }

    /// The drawn curve of the dial: a twist's helix from the origin's spoke to the handle, a
    /// bend's arc from the axis to the handle.
    fn dial_curve(&self) -> Vec<Pos2> {
        let d = &self.dial;
        (0..=SEGMENTS)
            .filter_map(|i| {
                let f = i as f32 / SEGMENTS as f32;
                let mut at = d.point(d.angle * f);
                if self.twist {
                    // Down the axis to the origin's plane as the angle goes back to 0.
                    at -= self.axis * UNIT * (1.0 - f);
                }
                self.view.project(at).map(pos)
            })
            .collect()
    }

    /// The dial's own arc about its centre, from angle 0 to the handle (a twist's, at the tip).
    fn dial_arc(&self) -> Vec<Pos2> {
        let d = &self.dial;
        (0..=SEGMENTS)
            .filter_map(|i| {
                let a = d.angle * i as f32 / SEGMENTS as f32;
                self.view.project(d.point(a)).map(pos)
            })
            .collect()
    }

    /// Draws the handles; `hot` is the one under the pointer or being dragged.
    pub fn paint(&self, painter: &egui::Painter, hot: Option<Handle>) {
        let color = |h: Handle, base: Color32| if hot == Some(h) { HOT } else { base };
        let [from, to] = self.axis_span();
        if let (Some(a), Some(b)) = (self.on_axis(from), self.on_axis(to)) {
            painter.line_segment([pos(a), pos(b)], Stroke::new(1.0, AXIS.gamma_multiply(0.6)));
        }
        self.paint_range(painter, &color);
        let (Some(origin), Some(tip)) = (self.origin_at(), self.tip_at()) else {
            return;
        };
        let c = color(Handle::Tip, AXIS);
        painter.line_segment([pos(origin), pos(tip)], Stroke::new(2.0, c));
        if let Some(dir) = (tip - origin).try_normalize() {
            let side = dir.perp() * 5.0;
            let back = tip - dir * 10.0;
            let head = vec![pos(tip), pos(back + side), pos(back - side)];
            painter.add(egui::Shape::convex_polygon(head, c, Stroke::NONE));
        }
        self.paint_dial(painter, &color);
        let c = color(Handle::Origin, ORIGIN);
        painter.circle_filled(pos(origin), ORIGIN_POINTS, c);
        painter.circle_stroke(pos(origin), ORIGIN_POINTS, Stroke::new(1.0, Color32::BLACK));
    }

    fn paint_range(&self, painter: &egui::Painter, color: &dyn Fn(Handle, Color32) -> Color32) {
        let Some(range) = self.range else { return };
        let ends = range.map(|s| self.on_axis(s));
        if let [Some(a), Some(b)] = ends {
            painter.line_segment(
                [pos(a), pos(b)],
                Stroke::new(3.0, RANGE.gamma_multiply(0.7)),
            );
        }
        let along = match ends {
            [Some(a), Some(b)] => (b - a).try_normalize(),
            _ => None,
        }
        .unwrap_or(Vec2::X);
        for (end, at) in ends.into_iter().enumerate() {
            let Some(at) = at else { continue };
            let bar = along.perp() * BAR_POINTS;
            let stroke = Stroke::new(3.0, color(Handle::Range(end), RANGE));
            painter.line_segment([pos(at - bar), pos(at + bar)], stroke);
        }
    }

    fn paint_dial(&self, painter: &egui::Painter, color: &dyn Fn(Handle, Color32) -> Color32) {
        let d = &self.dial;
        let (Some(centre), Some(handle)) = (self.view.project(d.centre), self.angle_at()) else {
            return;
        };
        let guide = Stroke::new(1.0, DIAL_GUIDE);
        if self.twist {
            // The angle-0 spoke at the origin and at the tip, and the angle between at the tip.
            let zero_at_origin = d.point(0.0) - self.axis * UNIT;
            if let (Some(o), Some(z)) = (self.origin_at(), self.view.project(zero_at_origin)) {
                painter.line_segment([pos(o), pos(z)], guide);
            }
            if let Some(z) = self.view.project(d.point(0.0)) {
                painter.line_segment([pos(centre), pos(z)], guide);
            }
            painter.add(egui::Shape::line(self.dial_arc(), guide));
        }
        let c = color(Handle::Angle, DIAL);
        painter.add(egui::Shape::line(self.dial_curve(), Stroke::new(2.0, c)));
        painter.line_segment([pos(centre), pos(handle)], Stroke::new(1.5, c));
        let square = egui::Rect::from_center_size(pos(handle), egui::vec2(9.0, 9.0));
        painter.rect_filled(square, 1.0, c);
        // The rate on a dark plate, readable over a light shape.
        let text = format!("{:.1}°/unit", d.angle.to_degrees() / UNIT);
        let galley = painter.layout_no_wrap(text, egui::FontId::proportional(12.0), LABEL);
        let at = pos(handle) + egui::vec2(8.0, -8.0 - galley.size().y);
        let plate = egui::Rect::from_min_size(at, galley.size()).expand(2.0);
        painter.rect_filled(plate, 3.0, LABEL_PLATE);
        painter.galley(at, galley, LABEL);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::camera::Camera;
    use sinew_core::deform::{Bend, Twist};

    fn view() -> View {
        let camera = Camera {
            eye: Vec3::new(2.0, 3.0, 6.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 50.0,
        };
        View::new(&camera, [400, 300], Vec2::ZERO, Vec2::new(400.0, 300.0))
    }

    #[test]
    fn each_handle_is_taken_where_it_is_drawn() {
        let twist = Deformer::Twist(Twist {
            origin: Vec3::new(0.0, -0.5, 0.0),
            axis: Vec3::Y,
            rate: 1.0,
            ..Twist::default()
        });
        let g = AxisGizmo::new(view(), &twist).unwrap();
        assert_eq!(g.hit(g.origin_at().unwrap()), Some(Handle::Origin));
        assert_eq!(g.hit(g.tip_at().unwrap()), Some(Handle::Tip));
        let angle = g.angle_at().unwrap();
        assert_eq!(g.hit(angle + Vec2::new(3.0, -3.0)), Some(Handle::Angle));
        assert_eq!(
            g.hit(g.origin_at().unwrap() + Vec2::new(150.0, 150.0)),
            None
        );

        let bend = Deformer::Bend(Bend {
            axis: Vec3::X,
            towards: Vec3::Y,
            rate: 0.5,
            range: [-1.5, 2.0],
            ..Bend::default()
        });
        let g = AxisGizmo::new(view(), &bend).unwrap();
        let end = g.on_axis(2.0).unwrap();
        assert_eq!(g.hit(end + Vec2::new(0.0, 4.0)), Some(Handle::Range(1)));
        assert_eq!(g.hit(g.on_axis(-1.5).unwrap()), Some(Handle::Range(0)));
        assert_eq!(g.hit(g.on_axis(0.5).unwrap()), None, "between the ends");
        assert_eq!(g.axis_span(), [-1.5, 2.0]);
    }
}
