//! What a drag of each twist or bend handle does, with no egui in it: the origin moves in the
//! view's plane, the tip re-aims the axis, the dial's handle turns the angle (so the rate), a
//! range end slides along the axis. Every drag is measured from where it began, so a drag is the
//! same however many frames it took; the caller checks the result with the loader's rules.

use super::geometry::{self, Dial};
use crate::app::transform::math::{View, closest_on_axis, pointer_move, ray_plane, snap};
use crate::app::transform::{MOVE_STEP, ROTATE_STEP};
use glam::{Vec2, Vec3};
use sinew_core::deform::Deformer;
use std::f32::consts::{PI, TAU};

/// A part of the twist and bend handles the pointer can take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Handle {
    /// The origin: drag to move it in the view's plane.
    Origin,
    /// The axis arrow's tip: drag to re-aim the axis.
    Tip,
    /// The angle dial's handle: drag around the dial to set the rate.
    Angle,
    /// A bend's range end (0: start, 1: end): drag along the axis.
    Range(usize),
}

/// `a` taken into (−π, π].
fn wrapped(a: f32) -> f32 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// The angle about `dial`'s centre of the point where the ray through the viewport point
/// `screen` meets the dial's plane; `None` where the plane is seen edge-on or lies behind.
pub fn pointer_angle(dial: &Dial, view: &View, screen: Vec2) -> Option<f32> {
    let (origin, dir) = view.ray(screen);
    let p = ray_plane(dial.centre, dial.normal(), origin, dir)?;
    Some(dial.angle_of(p))
}

/// Counts the turn the pointer makes about a dial frame by frame, so that it goes on past half
/// a turn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DialTurn {
    /// The pointer's angle about the dial last frame, where it met the dial's plane.
    last: Option<f32>,
    /// The angle turned since the press, in radians.
    turned: f32,
}

impl DialTurn {
    /// A count from a press at `press`.
    pub fn new(dial: &Dial, view: &View, press: Vec2) -> Self {
        Self {
            last: pointer_angle(dial, view, press),
            turned: 0.0,
        }
    }

    /// The angle turned since the press, with the pointer now at `pointer` (once per frame). A
    /// frame where the ray misses the dial's plane adds nothing.
    pub fn step(&mut self, dial: &Dial, view: &View, pointer: Vec2) -> f32 {
        if let Some(now) = pointer_angle(dial, view, pointer) {
            if let Some(last) = self.last {
                self.turned += wrapped(now - last);
            }
            self.last = Some(now);
        }
        self.turned
    }
}

/// A drag's pointer: where it was pressed, where it is, the dial turn counted so far and
/// whether Ctrl snaps (0.1 units, 15° per unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Where the drag was pressed.
    pub press: Vec2,
    /// Where the pointer is now.
    pub now: Vec2,
    /// The angle turned about the dial since the press (radians, [`DialTurn::step`]).
    pub turned: f32,
    /// Ctrl is held.
    pub snapping: bool,
}

/// `start` (a twist or a bend, as the drag found it) after a drag of `handle` in `view`.
/// Unchecked: the caller validates the result.
pub fn dragged(start: &Deformer, handle: Handle, view: &View, m: Motion) -> Deformer {
    let Some((origin, axis)) = geometry::placement(start) else {
        return start.clone();
    };
    let snap_to = m.snapping.then_some(MOVE_STEP);
    let moved = |at: Vec3| pointer_move(view, at, None, m.press, m.now, snap_to);
    match handle {
        Handle::Origin => match moved(origin) {
            Some(delta) => geometry::with_origin(start, origin + delta),
            None => start.clone(),
        },
        Handle::Tip => match (geometry::tip(start), geometry::tip(start).and_then(moved)) {
            (Some(tip), Some(delta)) => geometry::aimed_at(start, tip + delta),
            _ => start.clone(),
        },
        Handle::Angle => {
            let Some(dial) = geometry::dial(start) else {
                return start.clone();
            };
            let mut angle = dial.angle + m.turned;
            if m.snapping {
                angle = snap(angle.to_degrees(), ROTATE_STEP).to_radians();
            }
            geometry::with_angle(start, angle)
        }
        Handle::Range(end) => {
            let along = |p: Vec2| {
                let (o, d) = view.ray(p);
                closest_on_axis(origin, axis, o, d)
            };
            let (Some(from), Some(to), Deformer::Bend(b)) = (along(m.press), along(m.now), start)
            else {
                return start.clone();
            };
            let mut value = b.range[end] + (to - from);
            if let Some(step) = snap_to {
                value = snap(value, step);
            }
            geometry::with_range_end(start, end, value)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::camera::Camera;
    use sinew_core::deform::{Bend, Twist};

    /// From above and in front, so that no dial is seen edge-on.
    fn view() -> View {
        let camera = Camera {
            eye: Vec3::new(2.0, 3.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 50.0,
        };
        View::new(&camera, [400, 300], Vec2::ZERO, Vec2::new(400.0, 300.0))
    }

    fn screen(p: Vec3) -> Vec2 {
        view().project(p).unwrap()
    }

    #[test]
    fn turning_the_dial_past_half_a_turn_counts_on() {
        let twist = Deformer::Twist(Twist {
            axis: Vec3::Y,
            rate: 0.2,
            ..Twist::default()
        });
        let dial = geometry::dial(&twist).unwrap();
        let press = screen(dial.handle());
        let mut count = DialTurn::new(&dial, &view(), press);
        let mut turned = 0.0;
        // Three quarters of a turn in 30 steps, each pointer at the dial's own point.
        for i in 1..=30 {
            let at = screen(dial.point(0.2 + 1.5 * PI * i as f32 / 30.0));
            turned = count.step(&dial, &view(), at);
        }
        assert!((turned - 1.5 * PI).abs() < 1e-4, "{turned}");
        let m = Motion {
            press,
            now: screen(dial.point(0.2 + 1.5 * PI)),
            turned,
            snapping: false,
        };
        let Deformer::Twist(t) = dragged(&twist, Handle::Angle, &view(), m) else {
            unreachable!()
        };
        assert!((t.rate - (0.2 + 1.5 * PI)).abs() < 1e-4, "{}", t.rate);
        let snapped = dragged(
            &twist,
            Handle::Angle,
            &view(),
            Motion {
                snapping: true,
                ..m
            },
        );
        let Deformer::Twist(t) = snapped else {
            unreachable!()
        };
        assert!(
            (t.rate.to_degrees() - 285.0).abs() < 1e-3,
            "{}",
            t.rate.to_degrees()
        );
    }

    #[test]
    fn a_range_end_slides_along_the_axis_and_the_origin_in_the_view_plane() {
        let bend = Deformer::Bend(Bend {
            origin: Vec3::new(-1.0, 0.0, 0.0),
            axis: Vec3::X,
            towards: Vec3::Y,
            rate: 0.3,
            range: [0.0, 1.5],
            ..Bend::default()
        });
        let m = Motion {
            press: screen(Vec3::new(0.5, 0.0, 0.0)),
            now: screen(Vec3::new(1.25, 0.0, 0.0)),
            turned: 0.0,
            snapping: false,
        };
        let Deformer::Bend(b) = dragged(&bend, Handle::Range(1), &view(), m) else {
            unreachable!()
        };
        assert!((b.range[1] - 2.25).abs() < 1e-4, "{:?}", b.range);
        assert_eq!((b.range[0], b.rate), (0.0, 0.3));
        // Moves in the plane facing the view through the origin and the tip are exact.
        let across = view().forward().cross(Vec3::Y).normalize() * 0.5;
        let origin = Vec3::new(-1.0, 0.0, 0.0);
        let slide = Motion {
            press: screen(origin),
            now: screen(origin + across),
            ..m
        };
        let Deformer::Bend(b) = dragged(&bend, Handle::Origin, &view(), slide) else {
            unreachable!()
        };
        assert!(
            (b.origin - (origin + across)).length() < 1e-4,
            "{}",
            b.origin
        );
        assert_eq!((b.axis, b.range), (Vec3::X, [0.0, 1.5]));
        let up = view().forward().cross(across).normalize();
        let aim = Motion {
            press: screen(Vec3::ZERO),
            now: screen(up),
            ..m
        };
        let Deformer::Bend(b) = dragged(&bend, Handle::Tip, &view(), aim) else {
            unreachable!()
        };
        let want = (up - origin).normalize();
        assert!(
            (b.axis - want).length() < 1e-4,
            "the axis aims at the tip: {}",
            b.axis
        );
        assert!(b.towards.dot(b.axis).abs() < 1e-4, "towards turned with it");
    }
}
