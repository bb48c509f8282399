//! Where a twist's or a bend's handles are in the world: the origin, the axis arrow's tip one
//! unit along the axis, the angle dial (the turn or the bend over one unit of the axis, so the
//! dial reads the rate the panel shows in degrees per unit), and a bend's range ends on the axis.

use glam::{Quat, Vec3};
use sinew_core::deform::{Bend, Deformer, Twist};

/// The axis arrow's length and the stretch of axis the dial's angle is turned over, in world
/// units: the dial shows `rate × UNIT` radians, the angle per unit length.
pub const UNIT: f32 = 1.0;
/// The twist dial's radius in world units: its handle is where the twist carries the point
/// this far from the axis, one unit up it.
pub const TWIST_DIAL_RADIUS: f32 = 0.35;
/// The bend dial's radius in world units: its handle points along the spine's direction one
/// unit into the bend.
pub const BEND_DIAL_RADIUS: f32 = 0.6;

/// A dial: an angle drawn as a spoke from `centre` in the plane of the unit vectors `u` (angle
/// 0) and `v` (angle π/2), `radius` long.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dial {
    /// Where the spoke starts.
    pub centre: Vec3,
    /// The spoke's direction at angle 0.
    pub u: Vec3,
    /// The spoke's direction at angle π/2 (perpendicular to `u`).
    pub v: Vec3,
    /// The spoke's length, in world units.
    pub radius: f32,
    /// The angle shown, in radians.
    pub angle: f32,
}

impl Dial {
    /// The spoke's end at `angle` radians.
    pub fn point(&self, angle: f32) -> Vec3 {
        self.centre + (self.u * angle.cos() + self.v * angle.sin()) * self.radius
    }

    /// The handle: the spoke's end at the dial's angle.
    pub fn handle(&self) -> Vec3 {
        self.point(self.angle)
    }

    /// The dial's plane normal (`u × v`).
    pub fn normal(&self) -> Vec3 {
        self.u.cross(self.v)
    }

    /// The angle about the centre, in (−π, π], of the world point `p` seen along the normal.
    pub fn angle_of(&self, p: Vec3) -> f32 {
        let d = p - self.centre;
        d.dot(self.v).atan2(d.dot(self.u))
    }
}

/// A twist's or a bend's placement: its origin and unit axis.
pub fn placement(d: &Deformer) -> Option<(Vec3, Vec3)> {
    match d {
        Deformer::Twist(t) => Some((t.origin, t.axis.normalize())),
        Deformer::Bend(b) => Some((b.origin, b.axis.normalize())),
        _ => None,
    }
}

/// The axis arrow's tip: [`UNIT`] along the axis from the origin.
pub fn tip(d: &Deformer) -> Option<Vec3> {
    placement(d).map(|(origin, axis)| origin + axis * UNIT)
}

/// The twist's dial: about the axis at the arrow's tip, from an arbitrary fixed direction
/// across the axis (`u`, then `v = axis × u`, the twist's own sense of turn), at the angle
/// `rate × UNIT`. Its handle is where the twist carries the point `u · radius` from the tip.
fn twist_dial(t: &Twist) -> Dial {
    let axis = t.axis.normalize();
    let (u, _) = axis.any_orthonormal_pair();
    Dial {
        centre: t.origin + axis * UNIT,
        u,
        v: axis.cross(u),
        radius: TWIST_DIAL_RADIUS,
        angle: t.rate * UNIT,
    }
}

/// The unit direction a bend curls towards (its `towards` less its part along the axis).
pub fn bend_towards(b: &Bend) -> Vec3 {
    let axis = b.axis.normalize();
    (b.towards - axis * b.towards.dot(axis)).normalize()
}

/// The bend's dial: at the origin, in the plane of the spine and the direction it curls
/// towards, from the axis (angle 0) towards `towards`, at the angle `rate × UNIT`: the spine's
/// direction after one unit of bending.
fn bend_dial(b: &Bend) -> Dial {
    Dial {
        centre: b.origin,
        u: b.axis.normalize(),
        v: bend_towards(b),
        radius: BEND_DIAL_RADIUS,
        angle: b.rate * UNIT,
    }
}

/// The angle dial of a twist or a bend.
pub fn dial(d: &Deformer) -> Option<Dial> {
    match d {
        Deformer::Twist(t) => Some(twist_dial(t)),
        Deformer::Bend(b) => Some(bend_dial(b)),
        _ => None,
    }
}

/// `d` with its rate set so that its dial shows `angle` radians.
pub fn with_angle(d: &Deformer, angle: f32) -> Deformer {
    let mut out = d.clone();
    match &mut out {
        Deformer::Twist(t) => t.rate = angle / UNIT,
        Deformer::Bend(b) => b.rate = angle / UNIT,
        _ => {}
    }
    out
}

/// `d` with its origin at `origin`.
pub fn with_origin(d: &Deformer, origin: Vec3) -> Deformer {
    let mut out = d.clone();
    match &mut out {
        Deformer::Twist(t) => t.origin = origin,
        Deformer::Bend(b) => b.origin = origin,
        _ => {}
    }
    out
}

/// `d` with its axis turned to point from its origin at the world point `tip` (its length
/// kept); a bend's `towards` is turned with it, so the plane it curls in turns with the
/// spine. Unchanged when `tip` is on the origin.
pub fn aimed_at(d: &Deformer, tip: Vec3) -> Deformer {
    let mut out = d.clone();
    let Some((origin, axis)) = placement(d) else {
        return out;
    };
    let Some(aim) = (tip - origin).try_normalize() else {
        return out;
    };
    let turn = Quat::from_rotation_arc(axis, aim);
    match &mut out {
        Deformer::Twist(t) => t.axis = aim * t.axis.length(),
        Deformer::Bend(b) => {
            b.axis = aim * b.axis.length();
            b.towards = turn * b.towards;
        }
        _ => {}
    }
    out
}

/// `d` (a bend) with range end `end` (0: start, 1: end) at `value` along the axis.
pub fn with_range_end(d: &Deformer, end: usize, value: f32) -> Deformer {
    let mut out = d.clone();
    if let Deformer::Bend(b) = &mut out {
        b.range[end] = value;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::deform::Deform;

    fn twist() -> Twist {
        Twist {
            origin: Vec3::new(0.2, -0.1, 0.3),
            axis: Vec3::new(0.3, 2.0, -0.2),
            rate: 0.7,
            ..Twist::default()
        }
    }

    fn bend() -> Bend {
        Bend {
            origin: Vec3::new(-1.0, 0.5, 0.0),
            axis: Vec3::X * 2.0,
            towards: Vec3::new(0.3, 1.0, 0.0),
            rate: 0.4,
            range: [-0.5, 2.0],
            ..Bend::default()
        }
    }

    #[test]
    fn the_twist_dials_handle_is_where_the_twist_carries_its_zero_spoke() {
        let t = twist();
        let d = dial(&Deformer::Twist(t.clone())).unwrap();
        let carried = t.forward(d.point(0.0));
        assert!(
            (carried - d.handle()).length() < 1e-5,
            "{carried} {}",
            d.handle()
        );
        assert!((d.centre - tip(&Deformer::Twist(t)).unwrap()).length() < 1e-6);
        assert!((d.angle_of(d.handle()) - 0.7).abs() < 1e-5);
    }

    #[test]
    fn the_bend_dials_handle_points_along_the_spine_one_unit_into_the_bend() {
        let b = bend();
        let d = dial(&Deformer::Bend(b.clone())).unwrap();
        // The bent spine's tangent at one unit along it, by central differences of the map.
        let axis = b.axis.normalize();
        let at = |s: f32| b.forward(b.origin + axis * s);
        let tangent = (at(UNIT + 1e-3) - at(UNIT - 1e-3)).normalize();
        let spoke = (d.handle() - d.centre).normalize();
        assert!((tangent - spoke).length() < 1e-3, "{tangent} {spoke}");
    }

    #[test]
    fn aiming_keeps_the_axis_length_and_turns_the_bends_plane_with_it() {
        let b = Deformer::Bend(bend());
        let aimed = aimed_at(&b, Vec3::new(-1.0, 1.5, 0.0));
        let Deformer::Bend(a) = &aimed else {
            unreachable!()
        };
        assert!((a.axis - Vec3::Y * 2.0).length() < 1e-5, "{}", a.axis);
        assert!(
            (bend_towards(a) - Vec3::NEG_X).length() < 1e-5,
            "{}",
            a.towards
        );
        assert_eq!(
            aimed_at(&b, bend().origin),
            b,
            "a tip on the origin aims nowhere"
        );
        let t = with_angle(&Deformer::Twist(twist()), 0.25);
        assert_eq!(dial(&t).unwrap().angle, 0.25);
    }
}
