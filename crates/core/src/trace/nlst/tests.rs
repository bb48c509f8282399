use super::*;
use crate::brush::{Brush, Shape};
use crate::camera::Camera;
use crate::deform::Twist;
use crate::hull::HullSettings;
use crate::image::Render;
use crate::ir::{Program, compile_brushes};
use crate::scene::{Light, RenderSettings};
use crate::trace::ground_truth::{GroundTruthSettings, ground_truth_twist_depth};
use crate::trace::{RenderControl, RenderJob, render};
use crate::validate::FieldPath;
use std::f32::consts::PI;

fn bar() -> Program {
    let brushes = vec![Brush::new(Shape::Box {
        half_size: Vec3::new(2.0, 0.3, 0.3),
    })];
    compile_brushes(&brushes, &FieldPath::root()).unwrap()
}

/// 180° of turn over the bar's length 4, about its long axis.
fn half_turn(rate: f32) -> Twist {
    Twist {
        id: Default::default(),
        origin: Vec3::ZERO,
        axis: Vec3::X,
        rate,
    }
}

fn job(program: &Program) -> RenderJob<'_> {
    RenderJob {
        program,
        camera: Camera {
            eye: Vec3::new(0.0, 1.5, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 50.0,
        },
        light: Light::default(),
        settings: RenderSettings {
            width: 64,
            height: 64,
            max_iterations: 512,
            // A tight hit threshold, so the depth bias of stopping short of the surface
            // (≈ threshold · pixel angle · t) stays well below the depth tolerance.
            hit_threshold: 0.005,
            max_distance: 100.0,
            ..RenderSettings::default()
        },
    }
}

fn percentile(mut v: Vec<f32>, q: f32) -> f32 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f32::total_cmp);
    v[((v.len() - 1) as f32 * q).round() as usize]
}

#[test]
fn twisted_bar_matches_closed_form_ground_truth() {
    let program = bar();
    let job = job(&program);
    let twist = half_turn(PI / 4.0);
    let (nlst, stats) = render_nlst(
        &job,
        &twist,
        &HullSettings::default(),
        &NlstSettings::default(),
        &RenderControl::silent(),
    )
    .unwrap();
    let (w, h) = (job.settings.width, job.settings.height);
    let truth = ground_truth_twist_depth(&job, &twist, &GroundTruthSettings::default()).render;
    let mut mismatch = 0;
    let mut errors = Vec::new();
    for (want, got) in truth.depth.iter().zip(&nlst.depth) {
        match (want.is_finite(), got.is_finite()) {
            (true, true) => errors.push((want - got).abs()),
            (false, false) => {}
            _ => mismatch += 1,
        }
    }
    let pixels = (w * h) as f32;
    let diagonal = program.bounds.size().length();
    let p99 = percentile(errors.clone(), 0.99);
    let hits = nlst.depth.iter().filter(|d| d.is_finite()).count();
    let nlst_evals = nlst.evals.iter().map(|&e| f64::from(e)).sum::<f64>() / f64::from(w * h);
    let plain = render(&job, &RenderControl::silent());
    let plain_evals = plain.evals.iter().map(|&e| f64::from(e)).sum::<f64>() / f64::from(w * h);
    let over_hits = |r: &Render| {
        let (sum, n) = r
            .evals
            .iter()
            .zip(&r.depth)
            .filter(|(_, d)| d.is_finite())
            .fold((0u64, 0u64), |(s, n), (&e, _)| (s + u64::from(e), n + 1));
        sum as f64 / n.max(1) as f64
    };
    eprintln!(
        "twist: S evals per hit pixel nlst {:.2} vs undeformed {:.2}",
        over_hits(&nlst),
        over_hits(&plain)
    );
    eprintln!(
        "twist: hits {hits}, mismatch {:.2} %, p99 depth error {p99:.2e} ({:.4} % of diagonal), \
         S evals/pixel nlst {nlst_evals:.2} vs undeformed sphere trace {plain_evals:.2}, \
         D/J evals/pixel {:.2}, hull triangles {}, fold-overs {}",
        100.0 * mismatch as f32 / pixels,
        100.0 * p99 / diagonal,
        stats.deformer_evals_total as f64 / f64::from(w * h),
        stats.hull_triangles,
        stats.fold_over_pixels,
    );
    assert!(hits > 200, "the bar should cover many pixels, got {hits}");
    // Tolerances: at most 1 % of pixels disagree on hit/miss (silhouette pixels), and the 99th
    // percentile of |depth − true depth| over common hits is at most 0.2 % of the bounds diagonal.
    assert!(
        mismatch as f32 <= 0.01 * pixels,
        "{mismatch} mismatched pixels"
    );
    assert!(p99 <= 0.002 * diagonal, "p99 depth error {p99}");
    assert_eq!(stats.fold_over_pixels, 0);
}

#[test]
fn identity_twist_matches_plain_sphere_tracing() {
    let program = bar();
    let job = job(&program);
    let (nlst, _) = render_nlst(
        &job,
        &half_turn(0.0),
        &HullSettings::default(),
        &NlstSettings::default(),
        &RenderControl::silent(),
    )
    .unwrap();
    let plain = render(&job, &RenderControl::silent());
    let rays = job.camera.rays(job.settings.width, job.settings.height);
    let hit_per_distance = job.settings.hit_threshold * rays.pixel_angle();
    let mut mismatch = 0;
    let mut worst = 0.0f32;
    for (a, b) in nlst.depth.iter().zip(&plain.depth) {
        match (a.is_finite(), b.is_finite()) {
            (true, true) => {
                // Both stop once the safe step is below the hit distance ε = threshold · angle · t;
                // for a box seen at incidence θ the two stops differ by at most ε / cos θ, so allow
                // a few ε.
                let eps = hit_per_distance * b;
                worst = worst.max((a - b).abs() / eps);
            }
            (false, false) => {}
            _ => mismatch += 1,
        }
    }
    eprintln!("identity: mismatch {mismatch}, worst |Δt| / ε = {worst:.2}");
    assert!(mismatch as f32 <= 0.01 * nlst.depth.len() as f32);
    assert!(worst <= 8.0, "worst depth difference {worst} hit distances");
}

/// Deformed-space edits: under the identity deformation, NLST of the shape plus its edits must
/// match plain sphere tracing of the same brushes compiled as one list. Tolerance: both stop
/// within their hit distance of the surface, so depths agree to a few hit distances; pixels on
/// silhouettes may flip (between hit and miss, or between a rim and what lies behind it).
#[test]
fn edits_after_deformation_match_one_compiled_list_under_identity() {
    use crate::brush::CsgOp;
    use crate::deform::Deformer;
    use crate::scene::Scene;
    use crate::trace::method::{CurveOptions, Method, render_scene};
    let base = vec![Brush::new(Shape::Sphere { radius: 0.8 }).colored(Vec3::X)];
    let edits = vec![
        Brush::new(Shape::Box {
            half_size: Vec3::new(0.4, 0.4, 0.4),
        })
        .at(Vec3::new(0.8, 0.3, 0.0))
        .joined(CsgOp::Union, 0.2),
        Brush::new(Shape::Sphere { radius: 0.35 })
            .at(Vec3::new(-0.4, 0.4, 0.6))
            .joined(CsgOp::Subtract, 0.05),
    ];
    let camera = Camera {
        eye: Vec3::new(0.5, 1.0, 4.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y: 45.0,
    };
    let settings = RenderSettings {
        width: 64,
        height: 64,
        max_iterations: 512,
        hit_threshold: 0.05,
        max_distance: 20.0,
        ..RenderSettings::default()
    };
    let edited = Scene {
        version: 1,
        camera,
        light: Light::default(),
        render: settings.clone(),
        brushes: base.clone(),
        deformers: vec![Deformer::Twist(half_turn(0.0))],
        deformed_brushes: edits.clone(),
    };
    let combined = Scene {
        brushes: base.into_iter().chain(edits).collect(),
        deformers: Vec::new(),
        deformed_brushes: Vec::new(),
        ..edited.clone()
    };
    let options = CurveOptions::default();
    let nlst = render_scene(
        &edited,
        Method::Nlst(NlstSettings::default()),
        &options,
        &[],
        &|_| {},
    )
    .unwrap();
    let plain = render_scene(&combined, Method::Undeformed, &options, &[], &|_| {}).unwrap();
    let rays = camera.rays(64, 64);
    let (mut flips, mut hits) = (0, 0);
    for k in 0..64 * 64 {
        let (a, b) = (nlst.render.depth[k], plain.render.depth[k]);
        match (a.is_finite(), b.is_finite()) {
            (true, true) => {
                hits += 1;
                // A ray that grazes the crater's rim within the hit refinement's tolerance may
                // count as a hit on the rim for one tracer and go on to the floor behind it for
                // the other: a silhouette disagreement like a hit/miss flip.
                let eps = settings.hit_threshold * rays.pixel_angle() * b;
                if (a - b).abs() > 20.0 * eps + 1e-4 {
                    flips += 1;
                }
            }
            (false, false) => {}
            _ => flips += 1,
        }
    }
    assert!(hits > 500, "{hits} hits");
    assert!(flips <= 64, "{flips} pixels disagree on hit or miss");
    // The edits' colour shows: the box is not red.
    let box_pixel = nlst
        .render
        .color
        .iter()
        .zip(&nlst.render.depth)
        .filter(|(_, d)| d.is_finite())
        .any(|(c, _)| c.x < c.y + 0.05);
    assert!(box_pixel, "no pixel shows the edit's colour");
}
