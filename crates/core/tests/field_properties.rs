//! Properties of compiled fields: every node kind respects its Lipschitz bound, exact primitives
//! are exact distances, and colours blend with the distance blend.
//!
//! Every property test draws from a fixed seed (`common::FIXED_SEED`), so a run of the suite is
//! reproducible and CI cannot fail by chance. To hunt for new failures, run with fresh seeds:
//! `SINEW_FRESH_SEEDS=1 cargo test -p sinew-core --test field_properties` (or set
//! `PROPTEST_RNG_SEED=N` to replay one seed). A failure found that way is written to
//! `tests/field_properties.proptest-regressions`; commit that file, and the failing case is
//! replayed first on every later run, fixed seed or not.

use glam::{UVec3, Vec2, Vec3};
mod common;

use common::config;
use proptest::prelude::*;
use sinew_core::brush::{Brush, CsgOp, Displace, Repeat, Shape, Transform};
use sinew_core::ir::{Op, Program, compile_brushes};
use sinew_core::validate::{FieldPath, Validate};

fn vec3(lo: f32, hi: f32) -> impl Strategy<Value = Vec3> {
    (lo..hi, lo..hi, lo..hi).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// A number in `range`, or exactly `edge` one time in four: the edge of a parameter's domain
/// (a pointed cone, a rounded box rounded all the way, a capsule of zero length).
fn or_edge(edge: f32, range: std::ops::Range<f32>) -> impl Strategy<Value = f32> {
    prop_oneof![1 => Just(edge), 3 => range]
}

/// Primitives whose field is the exact signed distance everywhere, edges of their domains
/// included. A torus counts only while its tube is thinner than its ring (`minor < major`);
/// spindle and horn tori are [`spindle_torus`].
fn exact_shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        (0.1f32..1.5).prop_map(|radius| Shape::Sphere { radius }),
        vec3(0.1, 1.2).prop_map(|half_size| Shape::Box { half_size }),
        (vec3(0.2, 1.2), or_edge(1.0, 0.0..1.0)).prop_map(|(half_size, f)| Shape::RoundedBox {
            half_size,
            radius: f * half_size.min_element(),
        }),
        (
            vec3(-1.0, 1.0),
            vec3(-1.0, 1.0),
            or_edge(0.0, 0.0..1.0),
            0.05f32..0.6
        )
            .prop_map(|(a, b, length, radius)| Shape::Capsule {
                a,
                b: a + (b - a) * length,
                radius
            }),
        (0.1f32..1.0, 0.1f32..1.0).prop_map(|(radius, half_height)| Shape::Cylinder {
            radius,
            half_height
        }),
        (
            0.0f32..1.0,
            or_edge(0.0, 0.0..1.0),
            any::<bool>(),
            0.1f32..1.0
        )
            .prop_map(|(a, b, flip, half_height)| {
                let (radius_bottom, radius_top) = if flip { (b, a + 0.05) } else { (a + 0.05, b) };
                Shape::Cone {
                    radius_bottom,
                    radius_top,
                    half_height,
                }
            }),
        (0.2f32..1.2, 0.05f32..0.95).prop_map(|(major_radius, f)| Shape::Torus {
            major_radius,
            minor_radius: f * major_radius,
        }),
    ]
}

/// Tori whose tube reaches the axis (`minor ≥ major`, horn at equality): a 1-Lipschitz bound,
/// exact outside the shape, and inside never deeper than the true distance.
fn spindle_torus() -> impl Strategy<Value = Shape> {
    (0.1f32..1.0, or_edge(1.0, 1.0..2.5)).prop_map(|(major_radius, f)| Shape::Torus {
        major_radius,
        minor_radius: f * major_radius,
    })
}

fn any_shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        4 => exact_shape(),
        1 => spindle_torus(),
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
    #![proptest_config(config(400))]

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
    /// skipped (|∇S| off 1 by more than 1 %, stencils of two sizes disagreeing, or S not growing
    /// at rate 1 along ∇S), and at least half the samples must be judged.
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
            // Exactly on the medial axis both stencils see the same mix of features, whatever
            // their size (found with fresh seeds: a point where three faces of a box are
            // equidistant gave a unit-length gradient 40° off every face normal). An exact
            // distance grows at rate 1 along its gradient on both sides; a mixed one does not.
            let (n, t) = (g.normalize(), 1e-2);
            let slack = 1e-3 * t + 1e-5 * (1.0 + d.abs());
            let (ahead, behind) = (e1.distance(*p + n * t), e1.distance(*p - n * t));
            if (ahead - d - t).abs() > slack || (d - behind - t).abs() > slack {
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

/// The true signed distance to a spindle or horn torus (`minor ≥ major`), computed apart from the
/// field. The solid is a solid of revolution, so the nearest boundary point lies in the plane
/// through the axis and `p`; there its section is the union of two disks of radius `minor`
/// centred at (±`major`, 0). Inside, the nearest boundary point is the radial projection onto one
/// circle when that lands outside the other disk, else one of the points where the circles cross.
fn spindle_torus_truth(p: Vec3, major: f32, minor: f32) -> f32 {
    let q = Vec2::new(Vec2::new(p.x, p.z).length(), p.y);
    let centres = [Vec2::new(major, 0.0), Vec2::new(-major, 0.0)];
    if (q - centres[0]).length() > minor {
        return (q - centres[0]).length() - minor;
    }
    let crossing = (minor * minor - major * major).max(0.0).sqrt();
    let crossings = [Vec2::new(0.0, crossing), Vec2::new(0.0, -crossing)];
    let mut depth = f32::INFINITY;
    for (c, other) in [(centres[0], centres[1]), (centres[1], centres[0])] {
        let projection = c + (q - c).normalize_or(c.normalize()) * minor;
        depth = depth.min(if (projection - other).length() >= minor {
            ((q - c).length() - minor).abs()
        } else {
            crossings
                .map(|x| (q - x).length())
                .into_iter()
                .fold(f32::INFINITY, f32::min)
        });
    }
    -depth
}

proptest! {
    #![proptest_config(config(300))]

    /// Spindle and horn tori: the field equals the true distance outside (1e-5) and is a bound
    /// inside: negative, and never deeper than the true depth (1e-5 slack for rounding).
    #[test]
    fn spindle_tori_are_exact_outside_and_a_bound_inside(
        shape in spindle_torus(),
        points in prop::collection::vec(vec3(-3.0, 3.0), 64),
    ) {
        let Shape::Torus { major_radius, minor_radius } = shape else { unreachable!() };
        let program = compile(&[Brush::new(shape)]).unwrap();
        prop_assert_eq!(program.lipschitz, 1.0);
        let mut eval = program.evaluator::<1>();
        for p in points {
            let (s, truth) = (eval.distance(p), spindle_torus_truth(p, major_radius, minor_radius));
            if truth > 0.0 {
                prop_assert!((s - truth).abs() <= 1e-5 * (1.0 + truth), "outside at {p}: S = {s}, distance {truth}");
            } else {
                prop_assert!(s <= 1e-5 && s >= truth - 1e-5, "inside at {p}: S = {s}, true depth {}", -truth);
            }
        }
    }
}

/// The case that first showed the gap (issue 11): a placed spindle torus, at a point where the
/// field is 6 % shallower than the true depth. The field stays a bound there; the scene format
/// says so.
#[test]
fn the_first_spindle_torus_found_is_a_bound_not_the_distance() {
    let (major, minor) = (0.369_119_73, 0.415_731_46);
    let transform = Transform {
        translation: Vec3::new(0.140_158_55, 0.570_564_87, -0.764_368_24),
        rotation: Vec3::new(90.3887, 0.0, 0.0),
        scale: 1.712_301_1,
    };
    let brush = Brush {
        transform,
        ..Brush::new(Shape::Torus {
            major_radius: major,
            minor_radius: minor,
        })
    };
    let program = compile(&[brush]).unwrap();
    let p = Vec3::new(0.0, 0.939_193_8, -0.777_783_16);
    let local =
        transform.rotation_matrix().transpose() * (p - transform.translation) / transform.scale;
    let truth = spindle_torus_truth(local, major, minor) * transform.scale;
    let s = program.distance(p);
    assert!(
        s < 0.0 && s >= truth - 1e-5,
        "S = {s}, true signed distance {truth}"
    );
    // Measured: S = −0.474 where the true distance is −0.503.
    assert!(
        s - truth > 0.02,
        "S = {s} is the true distance {truth}: no gap here"
    );
}

/// The smallest non-zero blend of any join in `brushes`, groups included (blends are in world
/// units whatever the group's scale).
fn smallest_blend(brushes: &[Brush]) -> Option<f32> {
    brushes
        .iter()
        .flat_map(|b| {
            let inner = match &b.shape {
                Shape::Group { brushes } => smallest_blend(brushes),
                _ => None,
            };
            [(b.blend > 0.0).then_some(b.blend), inner]
        })
        .flatten()
        .reduce(f32::min)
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
    #![proptest_config(config(300))]

    /// Skipping far brushes never changes the field beyond rounding: values agree with the full
    /// evaluation to 1e-5 (a few ulps of distances up to ~10). Colours agree to 1e-5 plus what
    /// that rounding does through a smooth join: a skipped join returns its left operand exactly,
    /// a saturated one computed in full returns it to an ulp or so, and a later smooth join of
    /// blend k turns a distance change δ into a weight change δ/(2k) (found with fresh seeds:
    /// 1.4e-5 from one ulp at a distance of 6 through a blend of 0.009).
    #[test]
    fn culling_far_brushes_leaves_the_field_unchanged(
        brushes in scene_brushes(),
        points in prop::collection::vec(vec3(-5.0, 5.0), 64),
    ) {
        let Some(program) = compile(&brushes) else { return Ok(()) };
        let full = without_culling(&program);
        let blend = smallest_blend(&brushes);
        let (mut culled, mut exact) = (program.evaluator::<1>(), full.evaluator::<1>());
        for p in points {
            let (a, ca) = culled.distance_color(p);
            let (b, cb) = exact.distance_color(p);
            prop_assert!((a - b).abs() <= 1e-5 * (1.0 + b.abs()), "at {p}: culled {a}, full {b}");
            let rounding = 8.0 * f32::EPSILON * (1.0 + b.abs());
            let limit = 1e-5 + blend.map_or(0.0, |k| rounding / (2.0 * k));
            prop_assert!((ca - cb).length() <= limit, "colour at {p}: culled {ca}, full {cb} (limit {limit})");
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
