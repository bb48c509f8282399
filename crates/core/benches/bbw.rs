//! Bounded biharmonic weights for ten bones (the rigging issue asks for a 48³ grid in
//! seconds on this machine): a helical chain of capsules (48 cells along the longest axis), a
//! ball holding a ten-bone chain (a full 24³ grid, half of it inside the shape), and the default
//! creature at its authored resolution. Prints each solver report (active nodes, iterations per
//! bone) once before timing.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use sinew_core::brush::{Brush, Shape};
use sinew_core::deform::{Deformer, Joint, Pose, Skin};
use sinew_core::ir::compile_brushes;
use sinew_core::rig::{BbwSettings, solve_bbw};
use sinew_core::scene::Scene;
use sinew_core::validate::FieldPath;
use std::time::{Duration, Instant};

/// A chain of joints at `points`, each the child of the one before.
fn chain(points: &[Vec3]) -> Skin {
    let joints = points
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let pose = Pose {
                translation: if i == 0 { p } else { p - points[i - 1] },
                ..Pose::default()
            };
            Joint {
                id: Default::default(),
                name: format!("j{i}"),
                parent: i.checked_sub(1).map(|p| p as u32),
                rest: pose,
                posed: pose,
            }
        })
        .collect();
    Skin {
        joints,
        ..Skin::default()
    }
}

/// A ball of radius 3 with a ten-joint zig-zag chain inside, on a 24-cell grid on every axis
/// with about half its nodes active: the worst case for the sparse Cholesky factorization (a
/// compact solid has large separators). At 48³ one solve takes tens of minutes on this machine
/// (see docs/rigging.md), too long for a benchmark.
fn bench_ball(c: &mut Criterion) {
    let program = compile_brushes(
        &[Brush::new(Shape::Sphere { radius: 3.0 })],
        &FieldPath::root(),
    )
    .expect("the ball compiles");
    let points: Vec<Vec3> = (0..10)
        .map(|i| {
            let t = i as f32 / 9.0;
            let side = if i % 2 == 0 { 0.8 } else { -0.8 };
            Vec3::new(-2.2 + 4.4 * t, side, 0.4 * side)
        })
        .collect();
    let skin = chain(&points);
    let settings = BbwSettings {
        resolution: 24,
        ..BbwSettings::default()
    };
    let start = Instant::now();
    let report = solve_bbw(&program, &skin, &settings, &mut |_| {})
        .expect("BBW solves")
        .report;
    println!("ball: {:.1} s, {report:?}", start.elapsed().as_secs_f64());
    let mut group = c.benchmark_group("bbw");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(30))
        .warm_up_time(Duration::from_secs(1));
    group.bench_function("ball_24_cubed_10_bones", |b| {
        b.iter(|| solve_bbw(&program, &skin, &settings, &mut |_| {}).expect("BBW solves"))
    });
    group.finish();
}

/// The default creature (21 joints) at the resolution its skin asks for.
fn bench_creature(c: &mut Criterion) {
    let scene = Scene::default_scene();
    let program = scene.compile().expect("the creature compiles");
    let Some(Deformer::Skin(skin)) = scene.deformers.first() else {
        panic!("the default creature's first deformer is its skin");
    };
    let settings = skin.weights.bbw();
    let start = Instant::now();
    let report = solve_bbw(&program, skin, &settings, &mut |_| {})
        .expect("BBW solves")
        .report;
    println!(
        "creature: {:.1} s, {report:?}",
        start.elapsed().as_secs_f64()
    );
    let mut group = c.benchmark_group("bbw");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20))
        .warm_up_time(Duration::from_secs(1));
    group.bench_function("creature", |b| {
        b.iter(|| solve_bbw(&program, skin, &settings, &mut |_| {}).expect("BBW solves"))
    });
    group.finish();
}

fn bench(c: &mut Criterion) {
    let points: Vec<Vec3> = (0..10)
        .map(|i| {
            let t = i as f32 * 0.75;
            Vec3::new(3.0 * t.cos(), 3.0 * t.sin(), -3.0 + 0.667 * i as f32)
        })
        .collect();
    let mut brushes: Vec<Brush> = points
        .windows(2)
        .map(|p| {
            Brush::new(Shape::Capsule {
                a: p[0],
                b: p[1],
                radius: 0.5,
            })
        })
        .collect();
    let last = points[9] + (points[9] - points[8]) * 0.6;
    brushes.push(Brush::new(Shape::Capsule {
        a: points[9],
        b: last,
        radius: 0.5,
    }));
    let program = compile_brushes(&brushes, &FieldPath::root()).expect("the helix compiles");
    let joints = points
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let pose = Pose {
                translation: if i == 0 { p } else { p - points[i - 1] },
                ..Pose::default()
            };
            Joint {
                id: Default::default(),
                name: format!("j{i}"),
                parent: i.checked_sub(1).map(|p| p as u32),
                rest: pose,
                posed: pose,
            }
        })
        .collect();
    let skin = Skin {
        joints,
        ..Skin::default()
    };
    let settings = BbwSettings {
        resolution: 48,
        ..BbwSettings::default()
    };
    let report = solve_bbw(&program, &skin, &settings, &mut |_| {})
        .expect("BBW solves")
        .report;
    println!("{report:?}");
    let mut group = c.benchmark_group("bbw");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20))
        .warm_up_time(Duration::from_secs(1));
    group.bench_function("helix_48_cells_10_bones", |b| {
        b.iter(|| solve_bbw(&program, &skin, &settings, &mut |_| {}).expect("BBW solves"))
    });
    group.finish();
}

criterion_group!(benches, bench, bench_ball, bench_creature);
criterion_main!(benches);
