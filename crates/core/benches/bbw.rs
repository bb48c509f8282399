//! Bounded biharmonic weights for ten bones on a 48-cell grid (the rigging issue's target:
//! seconds on this machine), over a helical chain of capsules so the grid is near cubic.
//! Prints the solver's report (active nodes, iterations per bone) once before timing.

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use sinew_core::brush::{Brush, Shape};
use sinew_core::deform::{Joint, Pose, Skin};
use sinew_core::ir::compile_brushes;
use sinew_core::rig::{BbwSettings, solve_bbw};
use sinew_core::validate::FieldPath;
use std::time::Duration;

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

criterion_group!(benches, bench);
criterion_main!(benches);
