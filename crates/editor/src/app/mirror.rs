//! Mirror editing: while it is on, an edit of a selected brush is also made, mirrored, to its
//! partner across a world plane (x = 0 for the X mirror); with several brushes selected, to
//! each one's partner (once, and not to a partner that is itself selected).
//!
//! The partner is the brush named as the mirror of this one, the way Blender pairs names
//! (`arm.L`/`arm.R`, `arm_l`/`arm_r`, `L_arm`/`R_arm`, `left arm`/`right arm`, `Left`/`Right`);
//! failing that, the brush whose transform and shape are this one's mirror image (within
//! [`MATCH_TOLERANCE`]). The mirror of a brush negates the mirrored coordinate of its
//! translation and of its shape's points (capsule ends), conjugates its rotation by the
//! reflection (keeps the Euler angle about the mirror axis and negates the other two), and keeps
//! its scale and its other parameters. A move moves the partner by the mirrored amount (so an
//! exact pair stays exact); any other changed field is copied over, mirrored. Names are not.
//! Brushes inside groups are mirrored in their group's frame.

use super::brush_path::{BrushPath, all_paths, brush, brush_mut, outermost, path_of_id};
use glam::Vec3;
use serde::{Deserialize, Serialize};
use sinew_core::brush::{Brush, Shape, Transform};
use sinew_core::scene::Scene;

/// How near a transform (and shape) must be to another's mirror image to be its partner.
pub const MATCH_TOLERANCE: f32 = 1e-4;

/// The world axis a mirror negates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MirrorAxis {
    /// Across the plane x = 0 (left and right of a character facing ±z).
    X,
    /// Across the plane y = 0.
    Y,
    /// Across the plane z = 0 (the default creature faces +x: its left side is +z).
    Z,
}

impl MirrorAxis {
    /// Every axis, in order.
    pub const ALL: [MirrorAxis; 3] = [MirrorAxis::X, MirrorAxis::Y, MirrorAxis::Z];

    fn index(self) -> usize {
        self as usize
    }

    /// "X", "Y" or "Z".
    pub fn label(self) -> &'static str {
        ["X", "Y", "Z"][self.index()]
    }
}

/// `v` reflected across the mirror plane. `0 − x` rather than `−x`, so a zero stays `0.0` and a
/// saved file shows no `-0.0`.
pub fn mirror_vector(v: Vec3, axis: MirrorAxis) -> Vec3 {
    let mut out = v;
    out[axis.index()] = 0.0 - v[axis.index()];
    out
}

/// The Euler angles (degrees, about x then y then z) of the rotation conjugated by the
/// reflection: the angle about the mirror axis stays, the other two change sign.
pub fn mirror_rotation(degrees: Vec3, axis: MirrorAxis) -> Vec3 {
    let mut out = Vec3::ZERO - degrees;
    out[axis.index()] = degrees[axis.index()];
    out
}

/// `t` reflected: the mirror image's placement.
pub fn mirror_transform(t: &Transform, axis: MirrorAxis) -> Transform {
    Transform {
        translation: mirror_vector(t.translation, axis),
        rotation: mirror_rotation(t.rotation, axis),
        scale: t.scale,
    }
}

/// `shape` reflected in its own frame: only capsule ends and groups change (every other
/// primitive is symmetric about its frame's planes). A group's brushes keep the identities of
/// `onto`'s where the two groups have as many brushes, so compiled spans stay valid.
pub fn mirror_shape(shape: &Shape, onto: Option<&Shape>, axis: MirrorAxis) -> Shape {
    match shape {
        Shape::Capsule { a, b, radius } => Shape::Capsule {
            a: mirror_vector(*a, axis),
            b: mirror_vector(*b, axis),
            radius: *radius,
        },
        Shape::Group { brushes } => {
            let old = match onto {
                Some(Shape::Group { brushes: old }) if old.len() == brushes.len() => Some(old),
                _ => None,
            };
            let brushes = brushes
                .iter()
                .enumerate()
                .map(|(i, b)| {
                    let mut m = mirror_brush(b, old.map(|o| &o[i]), axis);
                    m.id = old.map_or_else(|| b.clone().with_fresh_ids().id, |o| o[i].id);
                    m
                })
                .collect();
            Shape::Group { brushes }
        }
        other => other.clone(),
    }
}

/// The mirror image of `b`, named as its partner would be.
fn mirror_brush(b: &Brush, onto: Option<&Brush>, axis: MirrorAxis) -> Brush {
    let mut m = b.clone();
    m.name = flip_name(&b.name).unwrap_or_else(|| b.name.clone());
    m.transform = mirror_transform(&b.transform, axis);
    m.shape = mirror_shape(&b.shape, onto.map(|o| &o.shape), axis);
    m
}

/// The name of a brush's mirror partner, Blender's way; `None` when the name has no side.
pub fn flip_name(name: &str) -> Option<String> {
    const SEPARATORS: [char; 4] = ['.', '_', '-', ' '];
    let flip = |c: char| match c {
        'L' => Some('R'),
        'R' => Some('L'),
        'l' => Some('r'),
        'r' => Some('l'),
        _ => None,
    };
    let chars: Vec<char> = name.chars().collect();
    let n = chars.len();
    // A one-letter side after a separator at the end ("arm.L") or before one at the start
    // ("L_arm").
    if n >= 3
        && SEPARATORS.contains(&chars[n - 2])
        && let Some(side) = flip(chars[n - 1])
    {
        return Some(chars[..n - 1].iter().chain([&side]).collect());
    }
    if n >= 3
        && SEPARATORS.contains(&chars[1])
        && let Some(side) = flip(chars[0])
    {
        return Some([&side].into_iter().chain(&chars[1..]).collect());
    }
    // A whole word "left" or "right", in any of three cases; the last one is flipped.
    let words = [
        ("left", "right"),
        ("Left", "Right"),
        ("LEFT", "RIGHT"),
        ("right", "left"),
        ("Right", "Left"),
        ("RIGHT", "LEFT"),
    ];
    let is_word_edge = |i: usize| {
        name[..i]
            .chars()
            .next_back()
            .is_none_or(|c| !c.is_alphanumeric())
    };
    let is_word_end = |i: usize| {
        name[i..]
            .chars()
            .next()
            .is_none_or(|c| !c.is_alphanumeric())
    };
    words
        .iter()
        .filter_map(|(from, to)| {
            let at = name
                .match_indices(from)
                .map(|(i, _)| i)
                .filter(|&i| is_word_edge(i) && is_word_end(i + from.len()))
                .last()?;
            Some((at, from.len(), to))
        })
        .max_by_key(|(at, _, _)| *at)
        .map(|(at, len, to)| format!("{}{to}{}", &name[..at], &name[at + len..]))
}

/// The parameters of a shape, in a fixed order, for comparing shapes within a tolerance.
fn parameters(shape: &Shape) -> Vec<f32> {
    match *shape {
        Shape::Sphere { radius } => vec![radius],
        Shape::Box { half_size } => half_size.to_array().to_vec(),
        Shape::RoundedBox { half_size, radius } => [half_size.to_array(), [radius; 3]].concat(),
        Shape::Capsule { a, b, radius } => [a.to_array(), b.to_array(), [radius; 3]].concat(),
        Shape::Cylinder {
            radius,
            half_height,
        } => vec![radius, half_height],
        Shape::Cone {
            radius_bottom,
            radius_top,
            half_height,
        } => vec![radius_bottom, radius_top, half_height],
        Shape::Torus {
            major_radius,
            minor_radius,
        } => vec![major_radius, minor_radius],
        Shape::Ellipsoid { radii } => radii.to_array().to_vec(),
        Shape::Plane => Vec::new(),
        Shape::Group { ref brushes } => vec![brushes.len() as f32],
    }
}

/// How far `b` is from being the mirror image of `a` (the largest difference of a transform or
/// shape number); `None` when their shapes are of different kinds.
fn mirror_distance(a: &Brush, b: &Brush, axis: MirrorAxis) -> Option<f32> {
    let mirrored = mirror_shape(&a.shape, None, axis);
    if std::mem::discriminant(&mirrored) != std::mem::discriminant(&b.shape) {
        return None;
    }
    let t = mirror_transform(&a.transform, axis);
    let numbers = |t: &Transform, s: &Shape| {
        let mut v = [
            t.translation.to_array(),
            t.rotation.to_array(),
            [t.scale; 3],
        ]
        .concat();
        v.extend(parameters(s));
        v
    };
    let (x, y) = (numbers(&t, &mirrored), numbers(&b.transform, &b.shape));
    Some(
        x.iter()
            .zip(&y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f32::max),
    )
}

/// The mirror partner of the brush at `path`: by name, else by placement; never itself.
pub fn partner(scene: &Scene, path: &BrushPath, axis: MirrorAxis) -> Option<BrushPath> {
    let this = brush(scene, path)?;
    let others = || all_paths(scene).into_iter().filter(move |p| p != path);
    if let Some(name) = flip_name(&this.name) {
        // A sibling first, then anywhere in the tree.
        let named: Vec<BrushPath> = others()
            .filter(|p| brush(scene, p).is_some_and(|b| b.name == name))
            .collect();
        let sibling = named
            .iter()
            .find(|p| p.indices().len() == path.indices().len() && p.sibling(0) == path.sibling(0));
        if let Some(found) = sibling.or(named.first()) {
            return Some(found.clone());
        }
    }
    others()
        .filter_map(|p| {
            let d = mirror_distance(this, brush(scene, &p)?, axis)?;
            (d <= MATCH_TOLERANCE).then_some((d, p))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, p)| p)
}

/// The partner's new state after the brush went from `before` to `now`, given the partner's
/// state `partner` before the edit.
pub fn follow_edit(before: &Brush, now: &Brush, partner: &Brush, axis: MirrorAxis) -> Brush {
    let mut out = partner.clone();
    let (b, n, p) = (&before.transform, &now.transform, &partner.transform);
    if n.translation != b.translation {
        out.transform.translation = if p.translation == mirror_vector(b.translation, axis) {
            mirror_vector(n.translation, axis)
        } else {
            p.translation + mirror_vector(n.translation - b.translation, axis)
        };
    }
    if n.rotation != b.rotation {
        out.transform.rotation = mirror_rotation(n.rotation, axis);
    }
    if n.scale != b.scale {
        out.transform.scale = n.scale;
    }
    if now.shape != before.shape {
        out.shape = mirror_shape(&now.shape, Some(&partner.shape), axis);
    }
    macro_rules! copy_changed {
        ($($field:ident),*) => {
            $(if now.$field != before.$field {
                out.$field = now.$field.clone();
            })*
        };
    }
    copy_changed!(color, op, blend, repeat, displace, shell);
    out
}

/// A selected brush and its partner as they were before the edit in progress.
#[derive(Debug, Clone)]
struct Baseline {
    brush: Brush,
    partner: Brush,
    /// Whether the partner was written since (so an edit taken back restores it).
    wrote: bool,
}

/// Keeps the selected brushes' partners following their edits.
#[derive(Debug, Clone, Default)]
pub struct MirrorFollow {
    baselines: Vec<Baseline>,
}

/// The path of the brush with the identity of `b`.
fn find(scene: &Scene, b: &Brush) -> Option<BrushPath> {
    path_of_id(scene, b.id)
}

impl MirrorFollow {
    /// Makes each partner follow whatever changed its selected brush since [`Self::rebase`].
    pub fn apply(&mut self, scene: &mut Scene, axis: Option<MirrorAxis>) {
        let Some(axis) = axis else { return };
        for base in &mut self.baselines {
            let Some(now) = find(scene, &base.brush).and_then(|p| brush(scene, &p).cloned()) else {
                continue;
            };
            if now == base.brush && !base.wrote {
                continue;
            }
            let Some(partner) = find(scene, &base.partner) else {
                continue;
            };
            let followed = follow_edit(&base.brush, &now, &base.partner, axis);
            if let Some(b) = brush_mut(scene, &partner) {
                *b = followed;
                base.wrote = true;
            }
        }
    }

    /// Takes the selected brushes (`selected`, the active one first) and their partners as they
    /// are now as the state edits start from (between edits: no pointer held, no transform in
    /// progress). A partner that is selected too, lies inside or holds a selected brush, or is
    /// another selected brush's partner already is left out: the edit reaches it once, or not
    /// at all.
    pub fn rebase(&mut self, scene: &Scene, selected: &[BrushPath], axis: Option<MirrorAxis>) {
        self.baselines.clear();
        let Some(axis) = axis else { return };
        let moved = outermost(selected);
        let mut taken: Vec<BrushPath> = Vec::new();
        for path in &moved {
            let Some(other) = partner(scene, path, axis) else {
                continue;
            };
            let clashes = |p: &BrushPath| other.starts_with(p) || p.starts_with(&other);
            if moved.iter().any(clashes) || taken.contains(&other) {
                continue;
            }
            let (Some(b), Some(p)) = (brush(scene, path), brush(scene, &other)) else {
                continue;
            };
            self.baselines.push(Baseline {
                brush: b.clone(),
                partner: p.clone(),
                wrote: false,
            });
            taken.push(other);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_flip_the_way_blender_pairs_them() {
        for (name, flipped) in [
            ("arm.L", "arm.R"),
            ("arm_r", "arm_l"),
            ("L-arm", "R-arm"),
            ("front thigh left", "front thigh right"),
            ("Right hand", "Left hand"),
            ("LEFT_EYE", "RIGHT_EYE"),
            ("left of right", "left of left"),
        ] {
            assert_eq!(flip_name(name).as_deref(), Some(flipped), "{name}");
        }
        for name in ["body", "bright", "leftover", "tail.001", "A.B"] {
            assert_eq!(flip_name(name), None, "{name}");
        }
    }

    #[test]
    fn a_mirrored_brush_is_the_reflection_of_the_original() {
        use sinew_core::ir::compile_brushes;
        use sinew_core::validate::FieldPath;
        let b = Brush::new(Shape::Capsule {
            a: Vec3::new(0.1, 0.2, 0.3),
            b: Vec3::new(0.5, -0.2, 0.1),
            radius: 0.1,
        });
        let b = Brush {
            transform: Transform {
                translation: Vec3::new(0.4, 0.5, -0.6),
                rotation: Vec3::new(20.0, -35.0, 50.0),
                scale: 1.5,
            },
            ..b
        };
        for axis in MirrorAxis::ALL {
            let m = mirror_brush(&b, None, axis);
            let field = |b: &Brush| compile_brushes(std::slice::from_ref(b), &FieldPath::root());
            let (f, g) = (field(&b).unwrap(), field(&m).unwrap());
            for p in [
                Vec3::new(0.3, 0.1, 0.2),
                Vec3::new(-1.0, 0.7, 0.4),
                Vec3::ONE,
            ] {
                let (d, e) = (f.distance(p), g.distance(mirror_vector(p, axis)));
                assert!((d - e).abs() < 1e-5, "{axis:?} at {p}: {d} vs {e}");
            }
        }
    }

    #[test]
    fn the_creatures_legs_pair_by_name_and_mirrored_placements_by_transform() {
        let mut scene = Scene::default_scene();
        let at = |scene: &Scene, name: &str| {
            all_paths(scene)
                .into_iter()
                .find(|p| brush(scene, p).unwrap().name == name)
                .unwrap()
        };
        let left = at(&scene, "front thigh left");
        let right = at(&scene, "front thigh right");
        assert_eq!(partner(&scene, &left, MirrorAxis::Z), Some(right.clone()));
        let claw = at(&scene, "hind claws left");
        assert_eq!(
            partner(&scene, &claw, MirrorAxis::Z),
            Some(at(&scene, "hind claws right"))
        );
        // Unnamed, the thighs still pair across z = 0 (not across x = 0), and the body has none.
        brush_mut(&mut scene, &left).unwrap().name = "a".into();
        brush_mut(&mut scene, &right).unwrap().name = "b".into();
        assert_eq!(partner(&scene, &left, MirrorAxis::Z), Some(right));
        assert_eq!(partner(&scene, &left, MirrorAxis::X), None);
        assert_eq!(partner(&scene, &at(&scene, "body"), MirrorAxis::Z), None);
    }

    #[test]
    fn the_partner_follows_moves_exactly_and_copies_other_changes() {
        let axis = MirrorAxis::X;
        let left = Brush::new(Shape::Sphere { radius: 0.2 }).at(Vec3::new(0.7, 0.1, 0.0));
        let right = mirror_brush(&left, None, axis);
        let mut now = left.clone();
        now.transform.translation.x += 0.3;
        now.transform.rotation = Vec3::new(10.0, 20.0, 0.0);
        now.color = Vec3::new(1.0, 0.0, 0.0);
        let followed = follow_edit(&left, &now, &right, axis);
        assert_eq!(
            followed.transform.translation.x,
            -now.transform.translation.x
        );
        assert_eq!(followed.transform.rotation, Vec3::new(10.0, -20.0, 0.0));
        assert_eq!(followed.color, now.color);
        assert_eq!(followed.name, right.name);
        assert_eq!(followed.id, right.id);
        // A partner off the exact mirror moves by the mirrored amount.
        let mut off = right.clone();
        off.transform.translation.x = -0.5;
        let moved = follow_edit(&left, &now, &off, axis);
        let step = now.transform.translation.x - 0.7;
        assert_eq!(moved.transform.translation.x, -0.5 - step);
    }
}
