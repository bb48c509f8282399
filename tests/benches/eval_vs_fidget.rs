//! Program evaluations per second of the default scene: sinew's CPU interpreter side by side
//! with the same scene evaluated by `fidget` 0.5.1's JIT.
//!
//! The fidget expression is built by a *symbolic execution* of our [`Program`]: the walk below
//! mirrors `sinew_core::eval::Evaluator::run` instruction by instruction, with fidget [`Tree`]s
//! in place of lane values (the point is three trees, the value stack holds trees, and the
//! uniform scale is a plain `f32` because only constants ever change it). Before anything is
//! timed, both evaluators are compared at random points and the bench panics if they disagree,
//! so the two timings are of the same function.
//!
//! Run with `cargo bench -p sinew-tests --features fidget --bench eval_vs_fidget`. After the four benchmarks it
//! prints the sinew / fidget throughput ratios (read back from criterion's estimates).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, SystemTime};

use criterion::{Criterion, Throughput};
use fidget::context::{Context, Tree};
use fidget::jit::JitShape;
use fidget::shape::EzShape;
use glam::{Mat3, Vec3};
use sinew_core::eval::distances_batch;
use sinew_core::ir::{Op, Program};
use sinew_core::scene::Scene;

/// Points per single-point iteration (each one a separate single-point call).
const SINGLE_POINTS: usize = 1024;
/// Points per batch call.
const BATCH: usize = 4096;
/// Random points of the agreement check.
const CHECK_POINTS: usize = 1000;
/// Allowed disagreement, relative to the largest extent of the program's bounds.
const RELATIVE_TOLERANCE: f32 = 1e-4;

/// A point whose coordinates are fidget expressions.
#[derive(Clone)]
struct TreeVec3 {
    x: Tree,
    y: Tree,
    z: Tree,
}

impl TreeVec3 {
    fn axes() -> Self {
        let (x, y, z) = Tree::axes();
        Self { x, y, z }
    }

    fn map(&self, f: impl Fn(usize, &Tree) -> Tree) -> Self {
        Self {
            x: f(0, &self.x),
            y: f(1, &self.y),
            z: f(2, &self.z),
        }
    }

    fn get(&self, axis: usize) -> &Tree {
        [&self.x, &self.y, &self.z][axis]
    }

    /// `self − v`, component-wise.
    fn sub(&self, v: Vec3) -> Self {
        self.map(|i, t| t.clone() - v[i])
    }

    /// `m · self`, in glam's order: `(c0 x + c1 y) + c2 z`.
    fn transform(&self, m: Mat3) -> Self {
        let row = |i: usize| {
            self.x.clone() * m.x_axis[i]
                + self.y.clone() * m.y_axis[i]
                + self.z.clone() * m.z_axis[i]
        };
        Self {
            x: row(0),
            y: row(1),
            z: row(2),
        }
    }

    /// glam's `dot(self, self)`: `(x x + y y) + z z`.
    fn length_squared(&self) -> Tree {
        self.x.square() + self.y.square() + self.z.square()
    }

    fn length(&self) -> Tree {
        self.length_squared().sqrt()
    }

    /// glam's `max_element`: `max(max(x, y), z)`.
    fn max_element(&self) -> Tree {
        self.x.max(self.y.clone()).max(self.z.clone())
    }
}

/// Length of the 2-vector `(a, b)`: `sqrt(a a + b b)`.
fn length2(a: &Tree, b: &Tree) -> Tree {
    (a.square() + b.square()).sqrt()
}

/// `clamp(t, lo, hi)` as glam and std compute it for non-NaN inputs: `min(max(t, lo), hi)`.
fn clamp(t: Tree, lo: f32, hi: f32) -> Tree {
    t.max(lo).min(hi)
}

/// 1 where `a < b`, else 0. fidget has no comparison operators returning booleans; its
/// `compare(b, a)` is the sign of `b − a` (−1, 0, 1), so `max(compare(b, a), 0)` is the mask.
fn less_than(a: &Tree, b: impl Into<Tree>) -> Tree {
    b.into().compare(a.clone()).max(0.0)
}

/// `if mask { a } else { b }` for a 0/1 mask and finite constants: exact, since `1·a + 0·b = a`.
/// fidget has no select; this is the branch of `cone_distance` on the sign of `q.y`.
fn select(mask: &Tree, a: f32, b: f32) -> Tree {
    mask.clone() * a + (Tree::constant(1.0) - mask.clone()) * b
}

/// `box_distance(p, h)` of `sinew_core::brush`.
fn box_distance(p: &TreeVec3, h: Vec3) -> Tree {
    let q = p.map(|i, t| t.abs() - h[i]);
    q.map(|_, t| t.max(0.0)).length() + q.max_element().min(0.0)
}

/// `cone_distance(p, r1, r2, h)` of `sinew_core::brush`, with its two branches as 0/1 masks.
fn cone_distance(p: &TreeVec3, r1: f32, r2: f32, h: f32) -> Tree {
    let qx = length2(&p.x, &p.z);
    let qy = p.y.clone();
    let cap_radius = select(&less_than(&qy, 0.0), r1, r2);
    let to_cap_x = qx.clone() - qx.min(cap_radius);
    let to_cap_y = qy.abs() - h;
    let (top_x, top_y) = (r2, h);
    let (side_x, side_y) = (r2 - r1, 2.0 * h);
    let side_len2 = side_x * side_x + side_y * side_y;
    let s = clamp(
        ((Tree::constant(top_x) - qx.clone()) * side_x
            + (Tree::constant(top_y) - qy.clone()) * side_y)
            / side_len2,
        0.0,
        1.0,
    );
    let to_side_x = (qx - top_x) + s.clone() * side_x;
    let to_side_y = (qy - top_y) + s * side_y;
    let inside = less_than(&to_side_x, 0.0) * less_than(&to_cap_y, 0.0);
    let to_cap_len2 = to_cap_x.square() + to_cap_y.square();
    let to_side_len2 = to_side_x.square() + to_side_y.square();
    let d = to_cap_len2.min(to_side_len2).sqrt();
    // `if inside { -d } else { d }`; d ≥ 0 and the factor is exactly ±1.
    d * (Tree::constant(1.0) - inside * 2.0)
}

/// A fidget expression computing the same distance as `program` (colours are not translated).
///
/// Walks `program.instrs` exactly as `Evaluator::run` does; every `Op` has an arm, with no
/// wildcard, so a new opcode fails to compile this bench until it is translated.
fn program_to_tree(program: &Program) -> Tree {
    let consts = program.consts.as_slice();
    let mut p = TreeVec3::axes();
    let mut scale = 1.0f32;
    let mut points: Vec<(TreeVec3, f32)> = Vec::new();
    let mut values: Vec<Tree> = Vec::new();

    for ins in &program.instrs {
        let k = &consts[ins.offset as usize..];
        let v3 = |i: usize| Vec3::new(k[i], k[i + 1], k[i + 2]);
        // A primitive: its distance in the brush frame, times the accumulated scale.
        let primitive = |d: Tree| d * scale;
        macro_rules! binary {
            (|$a:ident, $b:ident| $e:expr) => {{
                let $b = values.pop().expect("value stack underflow");
                let $a = values.pop().expect("value stack underflow");
                values.push($e);
            }};
        }
        match ins.op {
            Op::PushTransform => {
                let m = Mat3::from_cols_slice(&k[0..9]);
                let t = v3(9);
                points.push((p.clone(), scale));
                p = p.sub(t).transform(m);
                scale *= k[12];
            }
            Op::PopPoint => {
                (p, scale) = points.pop().expect("point stack underflow");
            }
            Op::RepeatBegin => {
                let period = v3(0);
                let count = v3(3);
                let gap = k[6];
                let all_center = v3(7);
                let all_half = v3(10);
                points.push((p.clone(), scale));
                // `(p / period).round().clamp(-count, count)`. fidget's `round` rounds half away
                // from zero, like `f32::round`.
                let cell =
                    p.map(|i, t| clamp((t.clone() / period[i]).round(), -count[i], count[i]));
                let q = p.map(|i, t| t.clone() - cell.get(i).clone() * period[i]);
                // The bound: min over the cell faces that have a neighbour. Which faces do is a
                // runtime test (`cell < count`, `cell > −count`); fidget has no select, so a
                // face without a neighbour adds `FAR` to its candidate instead of being skipped.
                // A face with a neighbour adds exactly 0, and on an axis with count ≥ 1 at least
                // one face has one, so the min is exact wherever the candidates are below
                // `FAR` (i.e. anywhere within 1e30 of the origin). An axis with count 0 never
                // has a neighbour, which is known here, so it adds no term at all.
                const FAR: f32 = 1e30;
                let mut bound: Option<Tree> = None;
                for axis in 0..3 {
                    let n = count[axis];
                    assert!(n >= 0.0, "negative repeat count {n}");
                    if n == 0.0 {
                        continue;
                    }
                    let half = period[axis] * 0.5;
                    let (c, qa) = (cell.get(axis), q.get(axis));
                    let has_upper = less_than(c, n);
                    let has_lower = less_than(&Tree::constant(-n), c.clone());
                    let upper = (Tree::constant(half) - qa.clone())
                        + (Tree::constant(1.0) - has_upper) * FAR;
                    let lower = (qa.clone() + half) + (Tree::constant(1.0) - has_lower) * FAR;
                    let face = upper.min(lower);
                    bound = Some(match bound {
                        None => face,
                        Some(b) => b.min(face),
                    });
                }
                let to_all = box_distance(&p.sub(all_center), all_half).max(0.0);
                values.push(match bound {
                    Some(b) => (b + gap).max(to_all) * scale,
                    // `(∞ + gap).max(to_all) · scale` is ∞ (scales are positive).
                    None => Tree::constant((f32::INFINITY + gap) * scale),
                });
                p = q;
            }
            Op::RepeatEnd => {
                (p, scale) = points.pop().expect("point stack underflow");
                binary!(|bound, d| d.min(bound));
            }
            Op::Sphere => values.push(primitive(p.length() - k[3])),
            Op::Box => values.push(primitive(box_distance(&p, v3(3)))),
            Op::RoundedBox => {
                let r = k[6];
                values.push(primitive(box_distance(&p, v3(3) - Vec3::splat(r)) - r));
            }
            Op::Capsule => {
                let (a, b, r) = (v3(3), v3(6), k[9]);
                let pa = p.sub(a);
                let ba = b - a;
                let len2 = ba.length_squared();
                let d = if len2 > 0.0 {
                    let dot = pa.x.clone() * ba.x + pa.y.clone() * ba.y + pa.z.clone() * ba.z;
                    let h = clamp(dot / len2, 0.0, 1.0);
                    pa.map(|i, t| t.clone() - h.clone() * ba[i]).length()
                } else {
                    pa.length()
                };
                values.push(primitive(d - r));
            }
            Op::Cylinder => {
                let (r, h) = (k[3], k[4]);
                let dx = length2(&p.x, &p.z) - r;
                let dy = p.y.abs() - h;
                let d = dx.max(dy.clone()).min(0.0) + length2(&dx.max(0.0), &dy.max(0.0));
                values.push(primitive(d));
            }
            Op::Cone => values.push(primitive(cone_distance(&p, k[3], k[4], k[5]))),
            Op::Torus => {
                let (major, minor) = (k[3], k[4]);
                let ring = length2(&p.x, &p.z) - major;
                values.push(primitive(length2(&ring, &p.y) - minor));
            }
            Op::Ellipsoid => {
                let radii = v3(3);
                let d = (p.map(|i, t| t.clone() / radii[i]).length() - 1.0) * radii.min_element();
                values.push(primitive(d));
            }
            Op::Plane => values.push(primitive(p.y.clone())),
            Op::Union => binary!(|a, b| a.min(b)),
            Op::Intersect => binary!(|a, b| a.max(b)),
            Op::Subtract => binary!(|a, b| a.max(-b)),
            Op::SmoothUnion => {
                let kk = k[0];
                binary!(|a, b| {
                    let h = clamp((b.clone() - a.clone()) * 0.5 / kk + 0.5, 0.0, 1.0);
                    (b.clone() + (a - b) * h.clone()) - h.clone() * kk * (Tree::constant(1.0) - h)
                });
            }
            Op::SmoothIntersect => {
                let kk = k[0];
                binary!(|a, b| {
                    let h = clamp(
                        Tree::constant(0.5) - (b.clone() - a.clone()) * 0.5 / kk,
                        0.0,
                        1.0,
                    );
                    (b.clone() + (a - b) * h.clone()) + h.clone() * kk * (Tree::constant(1.0) - h)
                });
            }
            Op::SmoothSubtract => {
                let kk = k[0];
                binary!(|a, b| {
                    let nb = -b;
                    let h = clamp(
                        Tree::constant(0.5) - (nb.clone() - a.clone()) * 0.5 / kk,
                        0.0,
                        1.0,
                    );
                    (nb.clone() + (a - nb) * h.clone()) + h.clone() * kk * (Tree::constant(1.0) - h)
                });
            }
            Op::Displace => {
                let octaves = k[0] as usize;
                let mut d = values.pop().expect("value stack underflow");
                for o in 0..octaves {
                    let c = &k[1 + 14 * o..];
                    let (amplitude, frequency) = (c[0], c[1]);
                    let rotation = Mat3::from_cols_slice(&c[2..11]);
                    let phase = Vec3::new(c[11], c[12], c[13]);
                    // `rotation * p * frequency + phase`.
                    let q = p
                        .transform(rotation)
                        .map(|i, t| t.clone() * frequency + phase[i]);
                    d += (q.x.sin() * amplitude) * q.y.sin() * q.z.sin();
                }
                values.push(d);
            }
            Op::Shell => {
                let d = values.pop().expect("value stack underflow");
                values.push(d.abs() - k[0]);
            }
            // A jump taken only where the skipped brush cannot change the value: the tree
            // computes the same function by evaluating every brush.
            Op::SkipIfFar => {}
            Op::Input => panic!("the default scene's program takes no input"),
        }
    }
    assert_eq!(values.len(), 1, "a program leaves exactly one value");
    values.pop().unwrap()
}

/// A small deterministic generator (SplitMix64), so the bench needs no `rand`.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    fn points_in(&mut self, min: Vec3, max: Vec3, n: usize) -> Vec<Vec3> {
        (0..n)
            .map(|_| {
                let t = Vec3::new(self.next_f32(), self.next_f32(), self.next_f32());
                min + (max - min) * t
            })
            .collect()
    }
}

/// Split points into fidget's structure-of-arrays layout.
fn soa(points: &[Vec3]) -> [Vec<f32>; 3] {
    [
        points.iter().map(|p| p.x).collect(),
        points.iter().map(|p| p.y).collect(),
        points.iter().map(|p| p.z).collect(),
    ]
}

struct Setup {
    program: Program,
    shape: JitShape,
    single: Vec<Vec3>,
    batch: Vec<Vec3>,
}

fn setup() -> Setup {
    let program = Scene::default_scene()
        .compile()
        .expect("the default scene compiles");
    let bounds = program.bounds;
    assert!(
        bounds.is_finite(),
        "the default scene has finite bounds: {bounds:?}"
    );

    let tree = program_to_tree(&program);
    let mut ctx = Context::new();
    let node = ctx.import(&tree);
    let shape = JitShape::new(&ctx, node).expect("fidget builds the JIT shape");
    println!(
        "default scene: {} instructions, {} constants; fidget: {} context nodes, \
         {} clauses in the JIT tape",
        program.instrs.len(),
        program.consts.len(),
        ctx.len(),
        shape.size(),
    );

    let mut rng = SplitMix64(0x5EED_5EED);
    let check = rng.points_in(bounds.min, bounds.max, CHECK_POINTS);
    check_agreement(&program, &shape, &check);

    Setup {
        single: rng.points_in(bounds.min, bounds.max, SINGLE_POINTS),
        batch: rng.points_in(bounds.min, bounds.max, BATCH),
        program,
        shape,
    }
}

/// Panics unless fidget's point and slice evaluators and ours (single and batch) agree.
fn check_agreement(program: &Program, shape: &JitShape, points: &[Vec3]) {
    let size = program.bounds.size().max_element();
    let tolerance = RELATIVE_TOLERANCE * size;

    let mut ours = program.evaluator::<1>();
    let ours_single: Vec<f32> = points.iter().map(|&p| ours.distance(p)).collect();
    let mut ours_batch = vec![0.0; points.len()];
    distances_batch(program, points, &mut ours_batch);

    let mut point_eval = JitShape::new_point_eval();
    let point_tape = shape.ez_point_tape();
    let fidget_single: Vec<f32> = points
        .iter()
        .map(|p| {
            point_eval
                .eval(&point_tape, p.x, p.y, p.z)
                .expect("fidget point eval")
                .0
        })
        .collect();
    let [xs, ys, zs] = soa(points);
    let mut slice_eval = JitShape::new_float_slice_eval();
    let slice_tape = shape.ez_float_slice_tape();
    let fidget_batch = slice_eval
        .eval(&slice_tape, &xs, &ys, &zs)
        .expect("fidget slice eval")
        .to_vec();

    let mut worst = (0.0f32, 0usize);
    for i in 0..points.len() {
        let reference = ours_single[i];
        for (what, v) in [
            ("sinew batch", ours_batch[i]),
            ("fidget point", fidget_single[i]),
            ("fidget slice", fidget_batch[i]),
        ] {
            let err = (v - reference).abs();
            assert!(
                err <= tolerance,
                "{what} disagrees with sinew's single-point interpreter at {:?}: {v} vs \
                 {reference} (error {err:e} > tolerance {tolerance:e} = {RELATIVE_TOLERANCE:e} \
                 of the scene size {size}); the fidget translation and the interpreter compute \
                 different functions",
                points[i],
            );
            if err > worst.0 {
                worst = (err, i);
            }
        }
    }
    println!(
        "agreement: {} random points within the bounds, max |fidget − sinew| = {:e} \
         ({:e} of the scene size {size}; tolerance {RELATIVE_TOLERANCE:e}), worst at {:?}",
        points.len(),
        worst.0,
        worst.0 / size,
        points[worst.1],
    );
}

fn bench(c: &mut Criterion, s: &Setup) {
    {
        let mut group = c.benchmark_group("single_point");
        group.throughput(Throughput::Elements(s.single.len() as u64));
        group.bench_function("sinew", |b| {
            let mut eval = s.program.evaluator::<1>();
            b.iter(|| {
                for &p in &s.single {
                    black_box(eval.distance(black_box(p)));
                }
            });
        });
        group.bench_function("fidget_jit", |b| {
            let mut eval = JitShape::new_point_eval();
            let tape = s.shape.ez_point_tape();
            b.iter(|| {
                for p in &s.single {
                    let p = black_box(p);
                    black_box(eval.eval(&tape, p.x, p.y, p.z).unwrap().0);
                }
            });
        });
        group.finish();
    }
    {
        let mut group = c.benchmark_group(format!("batch_{BATCH}"));
        group.throughput(Throughput::Elements(s.batch.len() as u64));
        group.bench_function("sinew", |b| {
            let mut out = vec![0.0; s.batch.len()];
            b.iter(|| {
                distances_batch(&s.program, black_box(&s.batch), &mut out);
                black_box(&out);
            });
        });
        group.bench_function("fidget_jit", |b| {
            let mut eval = JitShape::new_float_slice_eval();
            let tape = s.shape.ez_float_slice_tape();
            let [xs, ys, zs] = soa(&s.batch);
            b.iter(|| {
                black_box(
                    eval.eval(&tape, black_box(&xs), black_box(&ys), black_box(&zs))
                        .unwrap(),
                );
            });
        });
        group.finish();
    }
}

/// Seconds per element of one benchmark, from criterion's estimates written after `since`.
fn seconds_per_element(group: &str, name: &str, elements: usize, since: SystemTime) -> Option<f64> {
    // Where criterion writes (its own lookup, less the `cargo metadata` call).
    let home = std::env::var_os("CRITERION_HOME")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("CARGO_TARGET_DIR").map(|d| PathBuf::from(d).join("criterion"))
        })
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/criterion"));
    let path = home.join(group).join(name).join("new/estimates.json");
    if path.metadata().ok()?.modified().ok()? < since {
        return None; // stale: this run did not measure it (filtered out)
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    // Criterion's "typical" estimate: the slope where it has one, else the mean.
    let ns = ["slope", "mean"]
        .iter()
        .find_map(|k| json.get(k)?.get("point_estimate")?.as_f64())?;
    Some(ns * 1e-9 / elements as f64)
}

fn report(start: SystemTime) {
    println!("\nevaluations per second, and sinew / fidget_jit:");
    for (group, elements) in [
        ("single_point".to_string(), SINGLE_POINTS),
        (format!("batch_{BATCH}"), BATCH),
    ] {
        let ours = seconds_per_element(&group, "sinew", elements, start);
        let theirs = seconds_per_element(&group, "fidget_jit", elements, start);
        match (ours, theirs) {
            (Some(o), Some(t)) => println!(
                "  {group}: sinew {:.3e}/s, fidget_jit {:.3e}/s, ratio {:.3}",
                1.0 / o,
                1.0 / t,
                t / o
            ),
            _ => println!("  {group}: not measured in this run"),
        }
    }
}

fn main() {
    let start = SystemTime::now();
    let s = setup();
    let mut c = Criterion::default()
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1))
        .sample_size(20)
        .configure_from_args();
    bench(&mut c, &s);
    c.final_summary();
    report(start);
}
