//! When an undeformed hull built for one brush tree still encloses the shape of another: a
//! proven bound on how far an edit moves the field, for reusing a hull during a drag.
//!
//! The argument (written out in `docs/hull.md`): the hull of S_old at offset δ classifies each
//! lattice corner c as inside when S_old(c) < δ, and δ exceeds L·h·√3 by the slack
//! σ = δ · margin / (1 + margin). If |S_new − S_old| ≤ Δ < σ wherever S_new ≤ 0 can hold, every
//! point p of the new shape has S_old(p) ≤ Δ, so every corner of a cube around p has
//! S_old(c) ≤ Δ + L·h·√3 < δ, and the cube lies inside the old hull.
//!
//! [`field_change_bound`] computes such a Δ for edits it can bound exactly: moving or turning a
//! brush or group (the field of a rigidly moved brush changes by at most L · |T(x) − x|, and
//! |T(x) − x| is convex in x, so its largest value on a box is at a corner), a blend radius (a
//! quadratic smooth min or max moves by at most |Δk| / 4), a sphere's radius (|Δr| in the
//! brush's world scale) and colours or names (no change). Every join (min, max, their smooth
//! forms, subtraction) and every modifier is 1-Lipschitz in its operands in the max norm, so the
//! changes of several brushes add up to a bound on the change of S. Anything else returns
//! `None`: the caller rebuilds.

use crate::bounds::Aabb;
use crate::brush::{Brush, Shape, Transform};
use glam::{Affine3A, Mat3, Vec3};

/// A bound on sup |S_new − S_old| over `region`, where S_old and S_new are the fields of `old`
/// and `new` (same tree shape) and `lipschitz` bounds every brush's world-unit Lipschitz
/// constant in both; `None` when an edit is of a kind this cannot bound.
pub fn field_change_bound(
    old: &[Brush],
    new: &[Brush],
    region: &Aabb,
    lipschitz: f32,
) -> Option<f32> {
    if !region.is_finite() {
        return None;
    }
    list_bound(old, new, Affine3A::IDENTITY, 1.0, region, lipschitz)
}

/// The bound for two lists inside a frame placed by `parent` (world from frame) with
/// accumulated uniform scale `parent_scale`.
fn list_bound(
    old: &[Brush],
    new: &[Brush],
    parent: Affine3A,
    parent_scale: f32,
    region: &Aabb,
    lipschitz: f32,
) -> Option<f32> {
    if old.len() != new.len() {
        return None;
    }
    let mut total = 0.0;
    for (i, (o, n)) in old.iter().zip(new).enumerate() {
        if o == n {
            continue;
        }
        if o.op != n.op || o.repeat != n.repeat || o.displace != n.displace || o.shell != n.shell {
            return None;
        }
        // The first brush of a list is not joined: its blend is unused.
        if i > 0 {
            if (o.blend > 0.0) != (n.blend > 0.0) {
                return None;
            }
            total += (o.blend - n.blend).abs() / 4.0;
        }
        let world_old = parent * placement(&o.transform);
        let scale = parent_scale * o.transform.scale;
        if o.transform != n.transform {
            if o.transform.scale != n.transform.scale {
                return None;
            }
            // S_new(x) = S_old-of-this-brush(T x) with T = world_old ∘ world_new⁻¹.
            let world_new = parent * placement(&n.transform);
            let t = world_old * world_new.inverse();
            let moved = corners(region)
                .into_iter()
                .map(|c| (t.transform_point3(c) - c).length())
                .fold(0.0f32, f32::max);
            total += lipschitz * moved;
            // Shapes are compared under the old placement from here on: the move is counted.
        }
        total += match (&o.shape, &n.shape) {
            (a, b) if a == b => 0.0,
            (Shape::Sphere { radius: a }, Shape::Sphere { radius: b }) => (a - b).abs() * scale,
            (Shape::Group { brushes: a }, Shape::Group { brushes: b }) => {
                if o.transform != n.transform {
                    // The children were compared under the new placement only if it is the old.
                    return None;
                }
                list_bound(a, b, world_old, scale, region, lipschitz)?
            }
            _ => return None,
        };
    }
    Some(total)
}

/// World-from-local of one brush: `p ↦ R · (s · p) + t`.
fn placement(t: &Transform) -> Affine3A {
    Affine3A::from_mat3_translation(
        t.rotation_matrix() * Mat3::from_diagonal(Vec3::splat(t.scale)),
        t.translation,
    )
}

fn corners(b: &Aabb) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::compile_brushes;
    use crate::scene::Scene;
    use crate::validate::FieldPath;

    /// The largest |S_new − S_old| found at a dense lattice of `region` (an independent,
    /// sampled lower estimate of the true supremum).
    fn sampled_change(old: &[Brush], new: &[Brush], region: &Aabb) -> f32 {
        let a = compile_brushes(old, &FieldPath::root()).unwrap();
        let b = compile_brushes(new, &FieldPath::root()).unwrap();
        let n = 24;
        let mut worst = 0.0f32;
        for i in 0..=n {
            for j in 0..=n {
                for k in 0..=n {
                    let f = Vec3::new(i as f32, j as f32, k as f32) / n as f32;
                    let p = region.min + f * region.size();
                    worst = worst.max((a.distance(p) - b.distance(p)).abs());
                }
            }
        }
        worst
    }

    fn creature() -> (Vec<Brush>, Aabb, f32) {
        let scene = Scene::default_scene();
        let program = scene.compile().unwrap();
        (scene.brushes, program.bounds, program.lipschitz)
    }

    fn named<'a>(brushes: &'a mut [Brush], name: &str) -> &'a mut Brush {
        brushes.iter_mut().find(|b| b.name == name).unwrap()
    }

    #[test]
    fn the_bound_holds_and_is_tight_for_the_edits_it_knows() {
        let (old, region, l) = creature();
        type Edit = fn(&mut Vec<Brush>);
        let edits: [(&str, Edit); 5] = [
            ("move", |b| {
                named(b, "belly").transform.translation += Vec3::new(0.01, -0.02, 0.0)
            }),
            ("turn", |b| named(b, "neck").transform.rotation.z += 1.5),
            ("blend", |b| named(b, "neck").blend += 0.04),
            ("colour", |b| named(b, "belly").color = Vec3::X),
            ("move two", |b| {
                named(b, "belly").transform.translation.y += 0.01;
                named(b, "neck").transform.translation.x -= 0.01;
            }),
        ];
        for (name, edit) in edits {
            let mut new = old.clone();
            edit(&mut new);
            let bound = field_change_bound(&old, &new, &region, l).expect(name);
            let seen = sampled_change(&old, &new, &region);
            assert!(
                seen <= bound * (1.0 + 1e-4) + 1e-6,
                "{name}: sampled {seen} > bound {bound}"
            );
            if name == "colour" {
                assert_eq!(bound, 0.0);
            } else {
                assert!(
                    seen > 0.0 && bound < 20.0 * seen,
                    "{name}: bound {bound} far above {seen}"
                );
            }
        }
    }

    #[test]
    fn a_sphere_radius_is_bounded_and_other_shape_edits_are_not() {
        let old = vec![
            Brush::new(Shape::Sphere { radius: 0.5 }),
            Brush::new(Shape::Box {
                half_size: Vec3::splat(0.3),
            })
            .at(Vec3::X),
        ];
        let region = Aabb::new(Vec3::splat(-2.0), Vec3::splat(2.0));
        let mut new = old.clone();
        new[0].shape = Shape::Sphere { radius: 0.53 };
        let bound = field_change_bound(&old, &new, &region, 1.0).unwrap();
        assert!((bound - 0.03).abs() < 1e-6, "{bound}");
        assert!(sampled_change(&old, &new, &region) <= bound + 1e-6);
        new[1].shape = Shape::Box {
            half_size: Vec3::splat(0.31),
        };
        assert_eq!(field_change_bound(&old, &new, &region, 1.0), None);
    }
}
