//! Parity of the GPU interpreter with the CPU one (`sinew_core::eval`), op by op.
//!
//! Tolerance: both sides compute in f32 with the same operation order, so they differ only where
//! the GPU's `sqrt`, `sin`, division or fused multiply-adds round differently from Rust's (a few
//! ulps each; lavapipe's `sin` is a polynomial with a range reduction). A distance of size |d|
//! built from a chain of a few such operations is then off by a few ulps of max(1, |d|), well
//! under 1e-4 · (1 + |d|), which still catches any wrong formula, constant index or stack slip.
//! Colours are blends of constants with weights in [0, 1]: within 1e-4.
//!
//! These tests need an adapter and FAIL without one (the error says what to install); they never
//! skip. `scripts/test` installs Mesa's software Vulkan.

use glam::{UVec3, Vec3};
use sinew_core::brush::{Brush, CsgOp, Displace, Repeat, Shape, Transform};
use sinew_core::ir::{Op, Program, compile_brushes, compile_edits};
use sinew_core::scene::Scene;
use sinew_core::validate::FieldPath;
use sinew_gpu::{GpuContext, GpuEvaluator, GpuProgram};

use std::sync::OnceLock;

const POINTS: usize = 4096;

/// The context every test of this binary shares (one device, as an application holds).
fn context() -> &'static GpuContext {
    static CONTEXT: OnceLock<GpuContext> = OnceLock::new();
    CONTEXT.get_or_init(|| GpuContext::new().unwrap_or_else(|error| panic!("{error}")))
}

/// The kernel every test shares: its pipeline is built once per test binary.
fn shared_evaluator() -> &'static GpuEvaluator<'static> {
    static KERNEL: OnceLock<GpuEvaluator<'static>> = OnceLock::new();
    KERNEL.get_or_init(|| {
        let context = context();
        GpuEvaluator::new(context).expect("eval kernel builds")
    })
}

/// Deterministic points in the program's bounds grown by half their size (and at most ±4).
fn sample_points(program: &Program, seed: u64) -> Vec<Vec3> {
    let limit = Vec3::splat(4.0);
    let (lo, hi) = if program.bounds.is_empty() {
        (-limit, limit)
    } else {
        let (lo, hi) = (
            program.bounds.min.max(-limit),
            program.bounds.max.min(limit),
        );
        let grow = (hi - lo) * 0.5 + Vec3::splat(0.1);
        ((lo - grow).max(-limit), (hi + grow).min(limit))
    };
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    let mut unit = move || {
        // xorshift64*
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..POINTS)
        .map(|_| lo + (hi - lo) * Vec3::new(unit(), unit(), unit()))
        .collect()
}

/// Largest distance error relative to 1 + |d| and largest colour error over all points.
#[derive(Debug, Default, Clone, Copy)]
struct Diff {
    distance: f32,
    color: f32,
}

fn compare(cpu: &[(f32, Vec3)], gpu: &[(f32, Vec3)]) -> Diff {
    assert_eq!(cpu.len(), gpu.len());
    let mut diff = Diff::default();
    for (&(dc, cc), &(dg, cg)) in cpu.iter().zip(gpu) {
        let e = if dc == dg {
            0.0
        } else {
            (dg - dc).abs() / (1.0 + dc.abs())
        };
        diff.distance = diff
            .distance
            .max(if e.is_nan() { f32::INFINITY } else { e });
        diff.color = diff.color.max((cg - cc).abs().max_element());
    }
    diff
}

/// Evaluates every case on both sides and checks the tolerance; returns the worst difference.
fn check_programs(group: &str, cases: &[(&str, Program)]) {
    let context = context();
    let evaluator = shared_evaluator();
    let mut worst = Diff::default();
    for (seed, (name, program)) in cases.iter().enumerate() {
        let points = sample_points(program, seed as u64 + 1);
        let gpu_program = GpuProgram::new(context, program).expect("program uploads");
        let gpu = evaluator.eval(&gpu_program, &points).expect("GPU eval");
        let mut cpu_eval = program.evaluator::<1>();
        let cpu: Vec<_> = points.iter().map(|&p| cpu_eval.distance_color(p)).collect();
        let diff = compare(&cpu, &gpu);
        println!(
            "{group}/{name}: max |Δd|/(1+|d|) = {:.2e}, max |Δcolour| = {:.2e} ({})",
            diff.distance,
            diff.color,
            context.adapter_name()
        );
        assert!(
            diff.distance <= 1e-4 && diff.color <= 1e-4,
            "{group}/{name}: GPU and CPU differ: {diff:?}"
        );
        worst.distance = worst.distance.max(diff.distance);
        worst.color = worst.color.max(diff.color);
    }
    println!("{group}: worst {worst:?}");
}

fn compile(brushes: &[Brush]) -> Program {
    compile_brushes(brushes, &FieldPath::root()).expect("test brushes compile")
}

fn ops_of(program: &Program) -> Vec<Op> {
    program.instrs.iter().map(|i| i.op).collect()
}

fn primitives() -> Vec<(&'static str, Shape)> {
    vec![
        ("sphere", Shape::Sphere { radius: 0.8 }),
        (
            "box",
            Shape::Box {
                half_size: Vec3::new(0.5, 0.8, 0.3),
            },
        ),
        (
            "rounded_box",
            Shape::RoundedBox {
                half_size: Vec3::new(0.6, 0.4, 0.7),
                radius: 0.15,
            },
        ),
        (
            "capsule",
            Shape::Capsule {
                a: Vec3::new(-0.5, -0.2, 0.1),
                b: Vec3::new(0.6, 0.4, -0.3),
                radius: 0.25,
            },
        ),
        (
            "cylinder",
            Shape::Cylinder {
                radius: 0.5,
                half_height: 0.7,
            },
        ),
        (
            "cone",
            Shape::Cone {
                radius_bottom: 0.7,
                radius_top: 0.2,
                half_height: 0.6,
            },
        ),
        (
            "torus",
            Shape::Torus {
                major_radius: 0.7,
                minor_radius: 0.2,
            },
        ),
        (
            "ellipsoid",
            Shape::Ellipsoid {
                radii: Vec3::new(0.9, 0.4, 0.6),
            },
        ),
        ("plane", Shape::Plane),
    ]
}

fn placed(shape: Shape) -> Brush {
    let mut brush = Brush::new(shape).colored(Vec3::new(0.9, 0.3, 0.1));
    brush.transform = Transform {
        translation: Vec3::new(0.2, -0.1, 0.3),
        rotation: Vec3::new(20.0, -35.0, 50.0),
        scale: 1.3,
    };
    brush
}

#[test]
fn primitives_match_the_cpu() {
    let cases: Vec<_> = primitives()
        .into_iter()
        .map(|(name, shape)| (name, compile(&[placed(shape)])))
        .collect();
    check_programs("primitive", &cases);
}

#[test]
fn csg_ops_match_the_cpu() {
    let a = Brush::new(Shape::Box {
        half_size: Vec3::new(0.7, 0.5, 0.6),
    })
    .colored(Vec3::new(0.1, 0.6, 0.9));
    let b = |op, blend| {
        Brush::new(Shape::Sphere { radius: 0.6 })
            .at(Vec3::new(0.5, 0.3, 0.1))
            .colored(Vec3::new(0.9, 0.2, 0.3))
            .joined(op, blend)
    };
    let mut cases = Vec::new();
    for (name, op, blend) in [
        ("union", CsgOp::Union, 0.0),
        ("intersect", CsgOp::Intersect, 0.0),
        ("subtract", CsgOp::Subtract, 0.0),
        ("smooth_union", CsgOp::Union, 0.3),
        ("smooth_intersect", CsgOp::Intersect, 0.3),
        ("smooth_subtract", CsgOp::Subtract, 0.3),
    ] {
        cases.push((name, compile(&[a.clone(), b(op, blend)])));
    }
    // Far-apart brushes: SkipIfFar jumps for most points.
    let far: Vec<Brush> = (0..6)
        .map(|i| {
            Brush::new(Shape::Sphere { radius: 0.3 })
                .at(Vec3::new(i as f32 * 1.2 - 3.0, 0.0, 0.0))
                .colored(Vec3::new(0.1 * i as f32, 0.5, 0.2))
                .joined(
                    if i == 4 {
                        CsgOp::Subtract
                    } else {
                        CsgOp::Union
                    },
                    0.1,
                )
        })
        .collect();
    let skipping = compile(&far);
    assert!(ops_of(&skipping).contains(&Op::SkipIfFar));
    cases.push(("skip_if_far", skipping));
    check_programs("csg", &cases);
}

#[test]
fn modifiers_and_groups_match_the_cpu() {
    let mut repeated = placed(Shape::Sphere { radius: 0.2 });
    repeated.repeat = Some(Repeat {
        period: Vec3::new(0.6, 0.7, 0.5),
        count: UVec3::new(2, 1, 0),
    });
    let mut displaced = placed(Shape::Torus {
        major_radius: 0.7,
        minor_radius: 0.25,
    });
    displaced.displace = Some(Displace {
        amplitude: 0.05,
        frequency: 3.0,
        octaves: 3,
        seed: 7,
    });
    let mut shelled = placed(Shape::Box {
        half_size: Vec3::splat(0.6),
    });
    shelled.shell = Some(0.05);
    shelled.displace = Some(Displace {
        amplitude: 0.02,
        frequency: 5.0,
        octaves: 2,
        seed: 1,
    });

    let inner = vec![
        placed(Shape::Cylinder {
            radius: 0.3,
            half_height: 0.6,
        }),
        Brush::new(Shape::Sphere { radius: 0.4 })
            .at(Vec3::new(0.0, 0.5, 0.0))
            .joined(CsgOp::Union, 0.2),
    ];
    let mut group = Brush::new(Shape::Group { brushes: inner });
    group.transform = Transform {
        translation: Vec3::new(-0.3, 0.2, 0.1),
        rotation: Vec3::new(0.0, 45.0, 10.0),
        scale: 0.7,
    };
    let mut outer = Brush::new(Shape::Group {
        brushes: vec![
            group,
            Brush::new(Shape::Box {
                half_size: Vec3::splat(0.3),
            })
            .at(Vec3::new(0.8, 0.0, 0.0))
            .joined(CsgOp::Subtract, 0.1),
        ],
    });
    outer.transform.scale = 1.6;

    let cases = vec![
        ("repeat", compile(&[repeated])),
        ("displace", compile(&[displaced])),
        ("shell", compile(&[shelled])),
        ("groups", compile(&[outer])),
    ];
    for (op, (name, program)) in [Op::RepeatBegin, Op::Displace, Op::Shell, Op::PushTransform]
        .into_iter()
        .zip(&cases)
    {
        assert!(ops_of(program).contains(&op), "{name} lacks {op:?}");
    }
    check_programs("modifier", &cases);
}

#[test]
fn default_scene_matches_the_cpu() {
    let program = Scene::default_scene()
        .compile()
        .expect("default scene compiles");
    check_programs("scene", &[("default", program)]);
}

#[test]
fn input_matches_the_cpu() {
    let edits = [
        Brush::new(Shape::Sphere { radius: 0.5 })
            .at(Vec3::new(0.6, 0.0, 0.0))
            .colored(Vec3::new(0.2, 0.8, 0.4))
            .joined(CsgOp::Union, 0.2),
        Brush::new(Shape::Box {
            half_size: Vec3::splat(0.3),
        })
        .at(Vec3::new(-0.6, 0.2, 0.0))
        .joined(CsgOp::Subtract, 0.0),
    ];
    let program = compile_edits(&edits, &FieldPath::root()).expect("edits compile");
    assert_eq!(program.instrs[0].op, Op::Input);
    let points = sample_points(&program, 99);
    let inputs: Vec<(f32, Vec3)> = points
        .iter()
        .map(|p| (p.length() - 0.9, p.abs().min(Vec3::ONE)))
        .collect();

    let context = context();
    let evaluator = shared_evaluator();
    let gpu_program = GpuProgram::new(context, &program).expect("program uploads");
    let gpu = evaluator
        .eval_with_input(&gpu_program, &points, &inputs)
        .expect("GPU eval");
    let mut cpu_eval = program.evaluator::<1>();
    let cpu: Vec<_> = points
        .iter()
        .zip(&inputs)
        .map(|(&p, &(d, c))| {
            cpu_eval.set_input([d], [c]);
            cpu_eval.distance_color(p)
        })
        .collect();
    let diff = compare(&cpu, &gpu);
    println!("input/edits: {diff:?}");
    assert!(diff.distance <= 1e-4 && diff.color <= 1e-4, "{diff:?}");

    // Without an input, Input pushes (+inf, black) on both sides.
    let gpu = evaluator.eval(&gpu_program, &points).expect("GPU eval");
    let mut cpu_eval = program.evaluator::<1>();
    let cpu: Vec<_> = points.iter().map(|&p| cpu_eval.distance_color(p)).collect();
    let diff = compare(&cpu, &gpu);
    println!("input/none: {diff:?}");
    assert!(diff.distance <= 1e-4 && diff.color <= 1e-4, "{diff:?}");
}

#[test]
fn constant_updates_need_no_rebuild() {
    let program = compile(&[placed(Shape::Sphere { radius: 0.8 })]);
    let moved = compile(&[placed(Shape::Sphere { radius: 0.5 }).at(Vec3::new(1.0, 0.0, 0.0))]);
    let context = context();
    let evaluator = shared_evaluator();
    let gpu_program = GpuProgram::new(context, &program).expect("program uploads");
    assert!(gpu_program.same_topology(&moved));
    gpu_program
        .update_consts(context, &moved.consts)
        .expect("same constant count");
    let points = sample_points(&moved, 5);
    let gpu = evaluator.eval(&gpu_program, &points).expect("GPU eval");
    let cpu: Vec<_> = points.iter().map(|&p| moved.distance_color(p)).collect();
    let diff = compare(&cpu, &gpu);
    assert!(diff.distance <= 1e-4 && diff.color <= 1e-4, "{diff:?}");
    assert!(gpu_program.update_consts(context, &[1.0]).is_err());
}

#[test]
fn missing_adapter_error_says_what_to_install() {
    let message = sinew_gpu::GpuError::NoAdapter("none".into()).to_string();
    assert!(message.contains("mesa-vulkan-drivers") && message.contains("WGPU_BACKEND=vulkan"));
}
