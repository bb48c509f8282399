//! Forward map plus Jacobian evaluations per second, for each deformer kind and a stack of four.
//!
//! Each iteration evaluates `D` and `J_D` at 1024 fixed points in `[-1, 1]³`; criterion reports
//! the throughput in elements (evaluations) per second.

use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{Quat, Vec3};
use sinew_core::deform::{
    Bend, Deform, Deformer, DeformerStack, Falloff, Ffd, GridWeights, Joint, Kelvinlet,
    KelvinletBrush, Pose, SharedWeights, Skin, SkinMode, Twist,
};

const POINTS: usize = 1024;

/// Points on a scrambled lattice in `[-1, 1]³` (no random source needed).
fn points() -> Vec<Vec3> {
    (0..POINTS)
        .map(|i| {
            let f = |k: usize| ((i * k) % 1021) as f32 / 510.5 - 1.0;
            Vec3::new(f(7), f(13), f(29))
        })
        .collect()
}

fn twist() -> Deformer {
    Deformer::Twist(Twist {
        id: Default::default(),
        origin: Vec3::ZERO,
        axis: Vec3::Y,
        rate: 0.8,
    })
}

fn bend() -> Deformer {
    Deformer::Bend(Bend {
        rate: 0.4,
        range: [-0.8, 0.8],
        ..Bend::default()
    })
}

fn kelvinlet(brush: KelvinletBrush, falloff: Falloff) -> Deformer {
    Deformer::Kelvinlet(Kelvinlet {
        centre: Vec3::new(0.2, 0.1, 0.0),
        brush,
        radius: 0.5,
        falloff,
        poisson_ratio: 0.45,
        ..Kelvinlet::default()
    })
}

fn ffd(n: u32) -> Deformer {
    let mut ffd = Ffd::at_rest(Vec3::splat(-1.2), Vec3::splat(1.2), [n, n, n]);
    let inner = ffd.index(1, 2, 1);
    ffd.offsets[inner] = Vec3::new(0.1, 0.2, -0.1);
    Deformer::Ffd(ffd)
}

/// A chain of four joints up y, each turned a little, over a 16³ grid of blended weights.
fn skin(mode: SkinMode) -> (Deformer, SharedWeights) {
    let joints = (0..4u32)
        .map(|i| Joint {
            id: Default::default(),
            name: format!("joint {i}"),
            parent: i.checked_sub(1),
            rest: Pose {
                translation: Vec3::new(0.0, if i == 0 { -1.0 } else { 0.6 }, 0.0),
                rotation: Quat::IDENTITY,
            },
            posed: Pose {
                translation: Vec3::new(0.0, if i == 0 { -1.0 } else { 0.6 }, 0.0),
                rotation: Quat::from_axis_angle(Vec3::Z, 0.2),
            },
        })
        .collect();
    let weights = GridWeights::from_fn(
        Vec3::splat(-1.2),
        Vec3::splat(1.2),
        [16, 16, 16],
        4,
        |p, w| {
            // Hat functions along y, one per joint, summing to one.
            let t = ((p.y + 1.0) / 0.6).clamp(0.0, 3.0);
            for (j, out) in w.iter_mut().enumerate() {
                *out = (1.0 - (t - j as f32).abs()).max(0.0);
            }
        },
    )
    .expect("the hat weights sum to one at every node");
    (
        Deformer::Skin(Skin {
            joints,
            mode,
            clips: Vec::new(),
            ..Skin::default()
        }),
        Arc::new(weights),
    )
}

fn bench_stack(c: &mut Criterion, name: &str, deformers: &[Deformer], weights: &[SharedWeights]) {
    let stack = DeformerStack::new(deformers, weights).expect("benchmark deformers are valid");
    let points = points();
    let mut group = c.benchmark_group("forward+jacobian");
    group.throughput(Throughput::Elements(POINTS as u64));
    group.bench_function(name, |b| {
        b.iter(|| {
            let mut det = 0.0;
            for &p in &points {
                det += stack.eval(black_box(p)).det();
            }
            black_box(det)
        })
    });
    group.finish();
}

fn deformers(c: &mut Criterion) {
    bench_stack(c, "twist", &[twist()], &[]);
    bench_stack(c, "bend", &[bend()], &[]);
    let grab = || KelvinletBrush::Grab {
        displacement: Vec3::new(0.1, 0.3, 0.0),
    };
    bench_stack(
        c,
        "kelvinlet grab",
        &[kelvinlet(grab(), Falloff::Single)],
        &[],
    );
    bench_stack(
        c,
        "kelvinlet grab bi-scale",
        &[kelvinlet(grab(), Falloff::BiScale { outer_radius: 0.8 })],
        &[],
    );
    bench_stack(
        c,
        "kelvinlet twist",
        &[kelvinlet(
            KelvinletBrush::Twist {
                rotation: Vec3::new(0.0, 0.8, 0.0),
            },
            Falloff::Single,
        )],
        &[],
    );
    bench_stack(
        c,
        "kelvinlet scale",
        &[kelvinlet(
            KelvinletBrush::Scale { rate: 0.2 },
            Falloff::Single,
        )],
        &[],
    );
    bench_stack(
        c,
        "kelvinlet pinch",
        &[kelvinlet(
            KelvinletBrush::Pinch {
                matrix: glam::Mat3::from_diagonal(Vec3::new(0.2, -0.1, -0.1)),
            },
            Falloff::Single,
        )],
        &[],
    );
    bench_stack(c, "ffd 4x4x4 bernstein", &[ffd(4)], &[]);
    bench_stack(c, "ffd 8x8x8 b-spline", &[ffd(8)], &[]);
    let (lbs, weights) = skin(SkinMode::Lbs);
    bench_stack(
        c,
        "skin lbs 4 joints",
        std::slice::from_ref(&lbs),
        std::slice::from_ref(&weights),
    );
    let (dqs, _) = skin(SkinMode::Dqs);
    bench_stack(
        c,
        "skin dqs 4 joints",
        &[dqs],
        std::slice::from_ref(&weights),
    );
    bench_stack(
        c,
        "stack of four (ffd, grab, twist, lbs)",
        &[ffd(4), kelvinlet(grab(), Falloff::Single), twist(), lbs],
        &[weights],
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(20);
    targets = deformers
}
criterion_main!(benches);
