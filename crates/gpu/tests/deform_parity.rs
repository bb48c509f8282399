//! Parity of the GPU deformer kernel with the CPU `DeformerStack::eval`, kind by kind: deformed
//! positions and Jacobians at thousands of deterministic points around each deformer's region.
//!
//! Tolerance: `|Δx| ≤ 1e-4 · (1 + |x|)` and `|ΔJ| ≤ 1e-4 · (1 + max|J|)` (largest component
//! difference, relative to the CPU's largest Jacobian entry at that point). Both sides compute in
//! f32 from the same uploaded numbers (the encoder precomputes axes, frames, Kelvinlet constants
//! with the CPU's own operations) and in the same operation order, so they differ only where the
//! GPU's `sin`, `cos`, `sqrt`, division or fused multiply-adds round differently from Rust's:
//! a few ulps each (lavapipe's `sin`/`cos` are polynomials after a range reduction, accurate to
//! about 1e-7 absolute for the angles here, |θ| < 10; WGSL allows 2.5 ulp for division). The
//! longest chains (a tri-scale pinch profile, a B-spline basis, four chained layers) combine a
//! few dozen such operations on quantities of size max(1, |x|) or max(1, |J|), each error
//! amplified by at most the Jacobian's size, i.e. a relative error of order 1e-6, well under the
//! 1e-4 bound, which still catches any wrong formula, sign, parameter offset or layer order (those
//! differ by 1e-2 or more at these amplitudes).
//!
//! The only discontinuities are where a Jacobian jumps (a bend's range ends, an FFD box's faces,
//! B-spline knots are smooth); the deterministic points below do not land within an ulp of them
//! (the test would say which point if one did).
//!
//! These tests need an adapter and FAIL without one (the error says what to install); they never
//! skip. `scripts/test` installs Mesa's software Vulkan.

use glam::Quat;
use glam::{Mat3, Vec3};
use sinew_core::deform::{
    Bend, Deform, Deformer, DeformerStack, Falloff, Ffd, GridWeights, Joint, Kelvinlet,
    KelvinletBrush, Normalization, Pose, SharedWeights, Skin, SkinMode, Twist,
};
use sinew_gpu::{GpuContext, GpuDeformStack, GpuDeformer};
use std::sync::Arc;

use std::sync::OnceLock;

const POINTS: usize = 4096;
const TOLERANCE: f32 = 1e-4;

/// The context every test of this binary shares (one device, as an application holds).
fn context() -> &'static GpuContext {
    static CONTEXT: OnceLock<GpuContext> = OnceLock::new();
    CONTEXT.get_or_init(|| GpuContext::new().unwrap_or_else(|error| panic!("{error}")))
}

/// The kernel every test shares: its pipeline is built once per test binary.
fn shared_deformer() -> &'static GpuDeformer<'static> {
    static KERNEL: OnceLock<GpuDeformer<'static>> = OnceLock::new();
    KERNEL.get_or_init(|| {
        let context = context();
        GpuDeformer::new(context).expect("deform kernel builds")
    })
}

/// xorshift64*, uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }

    fn unit(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32 / (1u64 << 24) as f32
    }

    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    fn vec(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
        lo + (hi - lo) * Vec3::new(self.unit(), self.unit(), self.unit())
    }
}

/// Largest position and Jacobian errors over all points, each relative as in the module comment.
#[derive(Debug, Default, Clone, Copy)]
struct Diff {
    position: f32,
    jacobian: f32,
    /// The point with the largest error relative to the tolerance.
    worst_point: Vec3,
}

fn max_abs(m: &Mat3) -> f32 {
    m.to_cols_array().iter().fold(0.0f32, |a, v| a.max(v.abs()))
}

fn nan_is_inf(e: f32) -> f32 {
    if e.is_nan() { f32::INFINITY } else { e }
}

fn compare(points: &[Vec3], cpu: &[(Vec3, Mat3)], gpu: &[(Vec3, Mat3)]) -> Diff {
    assert_eq!(cpu.len(), gpu.len());
    let mut diff = Diff::default();
    let mut worst = -1.0f32;
    for ((&p, (xc, jc)), (xg, jg)) in points.iter().zip(cpu).zip(gpu) {
        let dx = nan_is_inf((*xg - *xc).abs().max_element() / (1.0 + xc.length()));
        let dj = nan_is_inf(max_abs(&(*jg - *jc)) / (1.0 + max_abs(jc)));
        diff.position = diff.position.max(dx);
        diff.jacobian = diff.jacobian.max(dj);
        if dx.max(dj) > worst {
            worst = dx.max(dj);
            diff.worst_point = p;
        }
    }
    diff
}

/// One parity case: a deformer list and the box its points are drawn from.
struct Case {
    name: String,
    deformers: Vec<Deformer>,
    /// One weight field per skin.
    weights: Vec<SharedWeights>,
    lo: Vec3,
    hi: Vec3,
}

fn case(name: impl Into<String>, deformers: Vec<Deformer>, lo: Vec3, hi: Vec3) -> Case {
    Case {
        name: name.into(),
        deformers,
        weights: Vec::new(),
        lo,
        hi,
    }
}

/// Evaluates every case on both sides and checks the tolerance.
fn check(group: &str, cases: &[Case]) {
    let context = context();
    let deformer = shared_deformer();
    let mut failures = Vec::new();
    for (seed, case) in cases.iter().enumerate() {
        let mut rng = Rng::new(seed as u64 + 101);
        let points: Vec<Vec3> = (0..POINTS).map(|_| rng.vec(case.lo, case.hi)).collect();
        let stack = GpuDeformStack::with_weights(context, &case.deformers, &case.weights)
            .expect("stack uploads");
        assert_eq!(stack.len(), case.deformers.len());
        let gpu = deformer.eval(&stack, &points).expect("GPU eval");
        let cpu_stack = DeformerStack::new(&case.deformers, &case.weights).expect("valid stack");
        let cpu: Vec<(Vec3, Mat3)> = points
            .iter()
            .map(|&p| {
                let e = cpu_stack.eval(p);
                (e.position, e.jacobian)
            })
            .collect();
        // The deformer must actually move most points, or the comparison proves little.
        let moved = cpu
            .iter()
            .zip(&points)
            .filter(|((x, _), p)| (*x - **p).length() > 1e-4)
            .count();
        let diff = compare(&points, &cpu, &gpu);
        println!(
            "{group}/{}: max |Δx|/(1+|x|) = {:.2e}, max |ΔJ|/(1+max|J|) = {:.2e}, \
             {moved}/{POINTS} points moved ({})",
            case.name,
            diff.position,
            diff.jacobian,
            context.adapter_name()
        );
        assert!(
            moved >= POINTS / 4,
            "{group}/{}: only {moved} points moved",
            case.name
        );
        if !(diff.position <= TOLERANCE && diff.jacobian <= TOLERANCE) {
            failures.push(format!("{}: {diff:?}", case.name));
        }
    }
    assert!(
        failures.is_empty(),
        "{group}: GPU and CPU differ beyond {TOLERANCE}: {failures:#?}"
    );
}

fn pinch_matrix() -> Mat3 {
    Mat3::from_cols(
        Vec3::new(0.3, 0.1, -0.2),
        Vec3::new(0.1, -0.5, 0.05),
        Vec3::new(-0.2, 0.05, 0.2),
    )
}

fn kelvinlet_cases() -> Vec<Case> {
    let brushes = [
        (
            "grab",
            KelvinletBrush::Grab {
                displacement: Vec3::new(0.4, -0.3, 0.5),
            },
        ),
        (
            "twist",
            KelvinletBrush::Twist {
                rotation: Vec3::new(0.3, 0.8, -0.4),
            },
        ),
        ("scale", KelvinletBrush::Scale { rate: 0.6 }),
        (
            "pinch",
            KelvinletBrush::Pinch {
                matrix: pinch_matrix(),
            },
        ),
    ];
    // Each falloff with its own material and normalisation, so both normalisations and several
    // Poisson ratios are covered.
    let falloffs = [
        ("single", Falloff::Single, 0.5, Normalization::Centre),
        (
            "biscale",
            Falloff::BiScale { outer_radius: 1.1 },
            0.3,
            Normalization::Physical,
        ),
        (
            "triscale",
            Falloff::TriScale {
                middle_radius: 0.9,
                outer_radius: 1.4,
            },
            0.45,
            Normalization::Centre,
        ),
    ];
    let centre = Vec3::new(0.2, -0.1, 0.3);
    let mut cases = Vec::new();
    for (brush_name, brush) in &brushes {
        for (falloff_name, falloff, poisson_ratio, normalization) in &falloffs {
            let kelvinlet = Kelvinlet {
                id: Default::default(),
                centre,
                brush: brush.clone(),
                radius: 0.6,
                falloff: falloff.clone(),
                shear_modulus: 0.05,
                poisson_ratio: *poisson_ratio,
                normalization: *normalization,
            };
            cases.push(case(
                format!("{brush_name}/{falloff_name}"),
                vec![Deformer::Kelvinlet(kelvinlet)],
                centre - Vec3::splat(1.5),
                centre + Vec3::splat(1.5),
            ));
        }
    }
    cases
}

/// A lattice with every interior control point moved at random.
fn wobbly_ffd(resolution: [u32; 3], seed: u64, amount: f32) -> Ffd {
    let mut ffd = Ffd::at_rest(
        Vec3::new(-1.0, -0.5, -0.8),
        Vec3::new(1.2, 0.9, 1.0),
        resolution,
    );
    let mut rng = Rng::new(seed);
    let [nx, ny, nz] = resolution.map(|n| n as usize);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                if !ffd.is_boundary(i, j, k) {
                    let index = ffd.index(i, j, k);
                    ffd.offsets[index] = rng.vec(Vec3::splat(-amount), Vec3::splat(amount));
                }
            }
        }
    }
    ffd
}

fn ffd_case(name: &str, ffd: Ffd) -> Case {
    let grow = (ffd.max - ffd.min) * 0.15;
    let (lo, hi) = (ffd.min - grow, ffd.max + grow);
    case(name, vec![Deformer::Ffd(ffd)], lo, hi)
}

fn sample_twist() -> Twist {
    Twist {
        id: Default::default(),
        origin: Vec3::new(0.2, -0.1, 0.3),
        axis: Vec3::new(0.3, 1.0, -0.2),
        rate: 1.7,
    }
}

fn sample_bend() -> Bend {
    Bend {
        id: Default::default(),
        origin: Vec3::new(0.1, -0.2, 0.0),
        axis: Vec3::new(0.2, 1.0, 0.1),
        towards: Vec3::new(0.3, 0.1, 1.0),
        rate: 0.8,
        range: [-1.0, 1.2],
    }
}

#[test]
fn kelvinlet_brushes_and_falloffs_match_the_cpu() {
    check("kelvinlet", &kelvinlet_cases());
}

#[test]
fn ffd_lattices_match_the_cpu() {
    check(
        "ffd",
        &[
            ffd_case("bernstein 4x4x4", wobbly_ffd([4, 4, 4], 7, 0.3)),
            ffd_case("b-spline 5x4x6", wobbly_ffd([5, 4, 6], 8, 0.2)),
            ffd_case("b-spline 7x5x8", wobbly_ffd([7, 5, 8], 9, 0.15)),
        ],
    );
}

#[test]
fn barr_twist_and_bend_match_the_cpu() {
    let cube = Vec3::splat(2.0);
    let flat_bend = Bend {
        rate: 0.0,
        ..sample_bend()
    };
    check(
        "barr",
        &[
            case("twist", vec![Deformer::Twist(sample_twist())], -cube, cube),
            case("bend", vec![Deformer::Bend(sample_bend())], -cube, cube),
            // rate 0 is the identity, through `arc`'s k = 0 branch; compose it with a twist so
            // the points still move.
            case(
                "bend rate 0 after twist",
                vec![Deformer::Twist(sample_twist()), Deformer::Bend(flat_bend)],
                -cube,
                cube,
            ),
        ],
    );
}

#[test]
fn random_stacks_of_four_match_the_cpu() {
    // A pool of single deformers of every kind; each stack draws four of them (with repeats).
    let mut pool: Vec<Deformer> = vec![
        Deformer::Twist(Twist {
            rate: 0.6,
            ..sample_twist()
        }),
        Deformer::Bend(Bend {
            rate: 0.4,
            ..sample_bend()
        }),
        Deformer::Ffd(wobbly_ffd([4, 4, 4], 11, 0.2)),
        Deformer::Ffd(wobbly_ffd([5, 4, 6], 12, 0.15)),
    ];
    pool.extend(
        kelvinlet_cases()
            .into_iter()
            .flat_map(|c| c.deformers)
            .step_by(2),
    );
    let mut rng = Rng::new(2024);
    let cases: Vec<Case> = (0..6)
        .map(|s| {
            let deformers: Vec<Deformer> = (0..4)
                .map(|_| {
                    pool[(rng.range(0.0, pool.len() as f32) as usize).min(pool.len() - 1)].clone()
                })
                .collect();
            let kinds: Vec<&str> = deformers
                .iter()
                .map(|d| match d {
                    Deformer::Twist(_) => "twist",
                    Deformer::Bend(_) => "bend",
                    Deformer::Kelvinlet(_) => "kelvinlet",
                    Deformer::Ffd(_) => "ffd",
                    Deformer::Skin(_) => "skin",
                })
                .collect();
            case(
                format!("stack {s} [{}]", kinds.join(", ")),
                deformers,
                Vec3::splat(-1.5),
                Vec3::splat(1.5),
            )
        })
        .collect();
    check("stack", &cases);
}

/// A chain of six joints up y, bent at every joint, over six overlapping weights per node (so
/// the grid prunes each node to its four largest and points between nodes mix more than four):
/// the CPU and the GPU sample the same pruned grid.
fn skin_case(mode: SkinMode) -> Case {
    let joints: Vec<Joint> = (0..6u32)
        .map(|i| {
            let rest = Pose {
                translation: Vec3::new(0.0, if i == 0 { -1.5 } else { 0.6 }, 0.0),
                rotation: Quat::IDENTITY,
            };
            Joint {
                id: Default::default(),
                name: format!("j{i}"),
                parent: i.checked_sub(1),
                rest,
                posed: Pose {
                    rotation: Quat::from_axis_angle(
                        Vec3::new(0.3, 0.2, 1.0).normalize(),
                        0.35 * (i as f32 - 1.5),
                    ),
                    ..rest
                },
            }
        })
        .collect();
    let grid = GridWeights::from_fn(
        Vec3::splat(-2.0),
        Vec3::splat(2.0),
        [9, 11, 7],
        6,
        |p, w| {
            let mut sum = 0.0;
            for (j, wj) in w.iter_mut().enumerate() {
                let centre = -1.5 + 0.6 * j as f32;
                let d = p.y - centre;
                *wj = (-(d * d) * 2.0).exp() * (1.0 + 0.2 * (p.x * (j as f32 + 1.0)).sin());
                sum += *wj;
            }
            for wj in w.iter_mut() {
                *wj /= sum;
            }
        },
    )
    .expect("the weight grid is valid");
    let skin = Skin {
        joints,
        mode,
        clips: Vec::new(),
        ..Skin::default()
    };
    Case {
        name: format!("skin {mode:?}"),
        deformers: vec![Deformer::Skin(skin)],
        weights: vec![Arc::new(grid)],
        lo: Vec3::splat(-1.9),
        hi: Vec3::splat(1.9),
    }
}

#[test]
fn skins_match_the_cpu() {
    check(
        "skin",
        &[skin_case(SkinMode::Lbs), skin_case(SkinMode::Dqs)],
    );
}

#[test]
fn empty_stack_is_the_identity_and_skins_need_weights() {
    let context = context();
    let deformer = shared_deformer();
    let stack = GpuDeformStack::new(context, &[]).expect("empty stack uploads");
    assert!(stack.is_empty());
    let points = [Vec3::new(1.0, -2.0, 3.5), Vec3::ZERO];
    let out = deformer.eval(&stack, &points).expect("GPU eval");
    for (p, (x, j)) in points.iter().zip(&out) {
        assert_eq!(x, p);
        assert_eq!(*j, Mat3::IDENTITY);
    }
    assert!(deformer.eval(&stack, &[]).expect("no points").is_empty());
    let skin = Deformer::Skin(Default::default());
    let error = GpuDeformStack::new(context, &[skin]).unwrap_err();
    assert!(error.to_string().contains("weight field"), "{error}");
}
