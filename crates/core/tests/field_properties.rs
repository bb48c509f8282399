//! Properties of compiled fields: every node kind respects its Lipschitz bound, exact primitives
//! are exact distances, and colours blend with the distance blend.

use glam::{UVec3, Vec3};
use proptest::prelude::*;
use sinew_core::brush::{Brush, CsgOp, Displace, Repeat, Shape, Transform};
use sinew_core::ir::{Op, Program, compile_brushes};
use sinew_core::validate::{FieldPath, Validate};

fn vec3(lo: f32, hi: f32) -> impl Strategy<Value = Vec3> {
    (lo..hi, lo..hi, lo..hi).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn exact_shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        (0.1f32..1.5).prop_map(|radius| Shape::Sphere { radius }),
        vec3(0.1, 1.2).prop_map(|half_size| Shape::Box { half_size }),
        (vec3(0.2, 1.2), 0.0f32..1.0).prop_map(|(half_size, f)| Shape::RoundedBox {
            half_size,
            radius: f * half_size.min_element(),
        }),
        (vec3(-1.0, 1.0), vec3(-1.0, 1.0), 0.05f32..0.6)
            .prop_map(|(a, b, radius)| Shape::Capsule { a, b, radius }),
        (0.1f32..1.0, 0.1f32..1.0).prop_map(|(radius, half_height)| Shape::Cylinder {
            radius,
            half_height
        }),
        (0.0f32..1.0, 0.0f32..1.0, 0.1f32..1.0).prop_map(|(a, b, half_height)| Shape::Cone {
            radius_bottom: a + 0.05,
            radius_top: b,
            half_height,
        }),
        (0.2f32..1.2, 0.05f32..0.5).prop_map(|(major_radius, minor_radius)| Shape::Torus {
            major_radius,
            minor_radius
        }),
    ]
}

fn any_shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        4 => exact_shape(),
        1 => vec3(0.1, 1.5).prop_map(|radii| Shape::Ellipsoid { radii }),
        1 => Just(Shape::Plane),
    ]
}

fn transform() -> impl Strategy<Value = Transform> {
    (vec3(-1.0, 1.0), vec3(-180.0, 180.0), 0.3f32..2.5).prop_map(
        |(translation, rotation, scale)| Transform {
            translation,
            rotation,
            scale,
        },
    )
}

fn op() -> impl Strategy<Value = CsgOp> {
    prop_oneof![
        Just(CsgOp::Union),
        Just(CsgOp::Subtract),
        Just(CsgOp::Intersect)
    ]
}

fn brush(shape: impl Strategy<Value = Shape>) -> impl Strategy<Value = Brush> {
    (
        shape,
        transform(),
        op(),
        prop_oneof![Just(0.0f32), 0.01f32..0.8],
        vec3(0.0, 1.0),
    )
        .prop_map(|(shape, transform, op, blend, color)| Brush {
            transform,
            op,
            blend,
            color,
            ..Brush::new(shape)
        })
}

/// A brush with optional modifiers; repeats get a period that keeps copies apart.
fn modified_brush() -> impl Strategy<Value = Brush> {
    (
        brush(exact_shape()),
        any::<bool>(),
        prop::option::of((0.01f32..0.2, 0.5f32..8.0, 1u32..4, any::<u32>())),
        prop::option::of(0.01f32..0.3),
        (0u32..3, 0u32..3, 0u32..3),
        0.0f32..1.0,
    )
        .prop_map(|(mut b, repeat, displace, shell, count, margin)| {
            b.transform.translation = Vec3::ZERO;
            if repeat {
                let bounds = b.shape.local_bounds().unwrap();
                let extent = bounds.min.abs().max(bounds.max.abs());
                b.repeat = Some(Repeat {
                    period: extent * 2.0 + Vec3::splat(margin + 0.01),
                    count: UVec3::new(count.0, count.1, count.2),
                });
            }
            b.displace = displace.map(|(amplitude, frequency, octaves, seed)| Displace {
                amplitude,
                frequency,
                octaves,
                seed,
            });
            b.shell = shell;
            b
        })
}

fn scene_brushes() -> impl Strategy<Value = Vec<Brush>> {
    let leaf = prop_oneof![3 => brush(any_shape()), 2 => modified_brush()];
    let group = (
        prop::collection::vec(leaf.clone(), 1..4),
        transform(),
        op(),
        0.0f32..0.5,
    )
        .prop_map(|(brushes, transform, op, blend)| Brush {
            transform,
            op,
            blend,
            ..Brush::new(Shape::Group { brushes })
        });
    prop::collection::vec(prop_oneof![3 => leaf, 1 => group], 1..5)
}

fn compile(brushes: &[Brush]) -> Option<Program> {
    let path = FieldPath::root().field("brushes");
    for (i, b) in brushes.iter().enumerate() {
        b.validate(&path.index(i)).ok()?;
    }
    compile_brushes(brushes, &path).ok()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// |S(a) − S(b)| ≤ L·|a − b| for near and far pairs. Slack: 1e-4 absolute for f32 rounding
    /// of distances up to ~10 through a few dozen operations.
    #[test]
    fn every_field_respects_its_lipschitz_bound(
        brushes in scene_brushes(),
        pairs in prop::collection::vec((vec3(-4.0, 4.0), vec3(-1.0, 1.0), prop_oneof![Just(1e-2f32), Just(0.1f32), Just(1.0f32)]), 64),
    ) {
        let Some(program) = compile(&brushes) else { return Ok(()) };
        let mut eval = program.evaluator::<1>();
        for (a, dir, len) in pairs {
            let b = a + dir.normalize_or(Vec3::X) * len;
            let (sa, sb) = (eval.distance(a), eval.distance(b));
            let limit = program.lipschitz * (a - b).length() + 1e-4;
            prop_assert!((sa - sb).abs() <= limit,
                "|S(a) − S(b)| = {} > L·|a − b| = {} (L = {}) at a = {a}, b = {b}",
                (sa - sb).abs(), limit, program.lipschitz);
        }
    }

    /// Exact primitives: stepping |S(p)| along −∇S lands on the surface, so the nearest surface
    /// point is no farther than |S(p)|; with the Lipschitz-1 bound above (|S| ≤ distance), S is
    /// the exact distance. Points near the medial axis, where the gradient is undefined, are
    /// skipped (|∇S| off 1 by more than 1 %), and at least half the samples must be judged.
    #[test]
    fn exact_primitives_are_exact_distances(
        b in brush(exact_shape()),
        points in prop::collection::vec(vec3(-3.0, 3.0), 32),
    ) {
        let brushes = [Brush { op: CsgOp::Union, ..b }];
        let program = compile(&brushes).unwrap();
        prop_assert_eq!(program.lipschitz, 1.0);
        let mut e1 = program.evaluator::<1>();
        let mut e4 = program.evaluator::<4>();
        let mut judged = 0;
        for p in &points {
            let d = e1.distance(*p);
            let g = e4.gradient(*p, 1e-3);
            // Near the medial axis the stencil straddles two nearest features; gradients at
            // two step sizes then disagree.
            let coarse = e4.gradient(*p, 5e-3);
            if (g.length() - 1.0).abs() > 1e-2 || (g - coarse).length() > 1e-2 {
                continue;
            }
            judged += 1;
            let q = *p - g.normalize() * d;
            prop_assert!(e1.distance(q).abs() < 2e-3 * (1.0 + d.abs()),
                "projected point {q} has S = {} (from p = {p}, S(p) = {d})", e1.distance(q));
        }
        prop_assert!(judged * 2 >= points.len(), "only {judged} of {} points judged", points.len());
    }
}

/// The same program with every `SkipIfFar` disabled (an infinite box is never "far").
fn without_culling(program: &Program) -> Program {
    let mut consts = program.consts.clone();
    for ins in &program.instrs {
        if ins.op == Op::SkipIfFar {
            let o = ins.offset as usize;
            consts[o + 3..o + 6].fill(f32::INFINITY);
        }
    }
    program.with_consts(consts).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Skipping far brushes never changes the field beyond rounding: values and colours agree
    /// with the full evaluation to 1e-5 (a few ulps of distances up to ~10).
    #[test]
    fn culling_far_brushes_leaves_the_field_unchanged(
        brushes in scene_brushes(),
        points in prop::collection::vec(vec3(-5.0, 5.0), 64),
    ) {
        let Some(program) = compile(&brushes) else { return Ok(()) };
        let full = without_culling(&program);
        let (mut culled, mut exact) = (program.evaluator::<1>(), full.evaluator::<1>());
        for p in points {
            let (a, ca) = culled.distance_color(p);
            let (b, cb) = exact.distance_color(p);
            prop_assert!((a - b).abs() <= 1e-5 * (1.0 + b.abs()), "at {p}: culled {a}, full {b}");
            prop_assert!((ca - cb).length() <= 1e-5, "colour at {p}: culled {ca}, full {cb}");
        }
    }
}

#[test]
fn culling_skips_most_brushes_far_from_the_creature() {
    use sinew_core::scene::Scene;
    let program = Scene::default_scene().compile().unwrap();
    let full = without_culling(&program);
    let skips = program
        .instrs
        .iter()
        .filter(|i| i.op == Op::SkipIfFar)
        .count();
    assert!(skips >= 25, "only {skips} skip points in the creature");
    // Same values at points around the creature.
    let (mut a, mut b) = (program.evaluator::<1>(), full.evaluator::<1>());
    for i in 0..5000 {
        let f = i as f32;
        let p = Vec3::new(
            (f * 0.731).sin() * 3.5,
            (f * 0.377).cos() * 1.5 + 1.0,
            (f * 0.193).sin() * 1.5,
        );
        let (x, y) = (a.distance(p), b.distance(p));
        assert!(
            (x - y).abs() <= 1e-5 * (1.0 + y.abs()),
            "at {p}: {x} vs {y}"
        );
    }
}

#[test]
fn edits_join_onto_the_input_value() {
    use sinew_core::ir::compile_edits;
    let ball = Brush::new(Shape::Sphere { radius: 0.5 })
        .at(Vec3::new(2.0, 0.0, 0.0))
        .colored(Vec3::Y);
    let carve = Brush::new(Shape::Sphere { radius: 0.3 }).joined(CsgOp::Subtract, 0.0);
    let program =
        compile_edits(&[ball, carve], &FieldPath::root().field("deformed_brushes")).unwrap();
    assert_eq!(program.lipschitz, 1.0);
    let mut eval = program.evaluator::<1>();
    // The input is a unit ball's value at p, as a deformed shape would supply.
    for p in [
        Vec3::ZERO,
        Vec3::new(2.0, 0.1, 0.0),
        Vec3::new(0.9, 0.0, 0.0),
        Vec3::new(1.4, 0.3, 0.0),
    ] {
        let input = p.length() - 1.0;
        eval.set_input([input], [Vec3::X]);
        let (d, c) = eval.distance_color(p);
        let want = input
            .min((p - Vec3::new(2.0, 0.0, 0.0)).length() - 0.5)
            .max(-(p.length() - 0.3));
        assert!((d - want).abs() < 1e-6, "at {p}: {d} vs {want}");
        let nearer_edit = (p - Vec3::new(2.0, 0.0, 0.0)).length() - 0.5 < input;
        if want > -(p.length() - 0.3) {
            assert_eq!(
                c,
                if nearer_edit { Vec3::Y } else { Vec3::X },
                "colour at {p}"
            );
        }
    }
}

/// Independent closed forms for the sphere, capsule and torus.
#[test]
fn primitives_match_independent_closed_forms() {
    type Case = (Shape, fn(Vec3) -> f32);
    let cases: [Case; 3] = [
        (Shape::Sphere { radius: 0.7 }, |p| p.length() - 0.7),
        (
            Shape::Capsule {
                a: Vec3::new(-1.0, 0.0, 0.0),
                b: Vec3::new(1.0, 0.0, 0.0),
                radius: 0.3,
            },
            |p| Vec3::new((p.x.abs() - 1.0).max(0.0), p.y, p.z).length() - 0.3,
        ),
        (
            Shape::Torus {
                major_radius: 1.0,
                minor_radius: 0.25,
            },
            |p| ((p.x * p.x + p.z * p.z).sqrt() - 1.0).hypot(p.y) - 0.25,
        ),
    ];
    for (shape, truth) in cases {
        let program = compile(&[Brush::new(shape.clone())]).unwrap();
        for i in 0..2000 {
            let f = i as f32;
            let p = Vec3::new((f * 0.731).sin(), (f * 0.377).cos(), (f * 0.193).sin()) * 2.5;
            let (got, want) = (program.distance(p), truth(p));
            assert!(
                (got - want).abs() < 1e-5,
                "{shape:?} at {p}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn colours_blend_with_the_distance_weight() {
    let red = Brush::new(Shape::Sphere { radius: 1.0 })
        .at(Vec3::new(-0.9, 0.0, 0.0))
        .colored(Vec3::X);
    let blue = Brush::new(Shape::Sphere { radius: 1.0 })
        .at(Vec3::new(0.9, 0.0, 0.0))
        .colored(Vec3::Z)
        .joined(CsgOp::Union, 0.5);
    let program = compile(&[red, blue]).unwrap();
    // Halfway the two distances are equal: weight 1/2 each.
    let (_, mid) = program.distance_color(Vec3::new(0.0, 0.8, 0.0));
    assert!((mid - Vec3::new(0.5, 0.0, 0.5)).length() < 1e-6, "{mid}");
    // On the left the red sphere is nearer by more than k: pure red.
    let (_, left) = program.distance_color(Vec3::new(-1.9, 0.0, 0.0));
    assert_eq!(left, Vec3::X);
    // In between, the weight of red is h = clamp(1/2 + (d_blue − d_red) / (2k)).
    let p = Vec3::new(-0.1, 0.5, 0.0);
    let (dr, db) = (
        (p + Vec3::new(0.9, 0.0, 0.0)).length() - 1.0,
        (p - Vec3::new(0.9, 0.0, 0.0)).length() - 1.0,
    );
    let h = (0.5 + 0.5 * (db - dr) / 0.5).clamp(0.0, 1.0);
    let (_, c) = program.distance_color(p);
    assert!(
        (c - Vec3::new(h, 0.0, 1.0 - h)).length() < 1e-5,
        "{c} vs h = {h}"
    );
}
