//! Accuracy at the **default** render settings (hit threshold 0.5 pixel footprints, 256
//! iterations), where users render (issue 16): hit refinement must find the surface crossing, so
//! silhouettes grow no halo and depth is not short by a fraction of a footprint.
//!
//! Bar (issue 16), at 128×128: hit/miss disagreement on at most 0.1 % of pixels and a
//! 99th-percentile depth error on common hits of at most 0.05 % of the scene's bounding diagonal,
//! for `nlst` and `nlst-plus` against the independent ground truth on held-out-style deformed
//! scenes, and for `undeformed` against closed-form depth of a sphere and a rotated box. The ground
//! truth bisects to 1e-6 of the scene size (twists: closed-form inverse; the Kelvinlet: a march in
//! steps of 1e-3 of the scene size), far below the bar.
//!
//! Cost bar: issue 16 asks that the mean S evaluations per pixel rise by at most 20 % over the
//! tracers without refinement ([`COST_BAR`]). The `BEFORE_*` constants are the means without
//! refinement, measured at commit 81f2501 (the last one without it) by this very test's renders;
//! `docs/nlst.md` lists them with the new ones.

use glam::{Mat3, Vec3};
use sinew_core::image::metrics::accuracy_against;
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, MethodRender, render_scene};
use sinew_core::trace::nlst::NlstSettings;

const SIZE: u32 = 128;
const CAMERA: &str = "camera: Camera(eye: (2.2, 2.4, 5.2), target: (0.0, 0.0, 0.0), up: (0.0, 1.0, 0.0), fov_y: 38.0)";

fn scene(brushes: &str, deformers: &str) -> Scene {
    let text = format!(
        "Scene(version: 1, {CAMERA}, render: RenderSettings(width: {SIZE}, height: {SIZE}), \
         brushes: [{brushes}], deformers: [{deformers}])"
    );
    let scene = Scene::from_ron(&text, "held-out").unwrap_or_else(|e| panic!("{e}"));
    // The defaults this test is about.
    assert_eq!(scene.render.hit_threshold, 0.5);
    assert_eq!(scene.render.max_iterations, 256);
    scene
}

fn run(scene: &Scene, method: Method) -> MethodRender {
    render_scene(scene, method, &CurveOptions::default(), &[], &|_| {})
        .unwrap_or_else(|e| panic!("{}: {e}", method.name()))
}

fn evals(r: &MethodRender) -> f64 {
    r.render.stats("", 0.0).sdf_evals_per_pixel_mean
}

/// The most the mean S evaluations per pixel may rise over the tracers without refinement.
const COST_BAR: f64 = 1.2;

/// `nlst` and `nlst-plus` against the ground truth: mismatch and p99 within the bar, and the mean
/// S evaluations within [`COST_BAR`] × `before` (nlst, nlst-plus).
fn check_deformed(name: &str, scene: &Scene, before: (f64, f64)) {
    let diagonal = scene.compile().unwrap().bounds.size().length() as f64;
    let truth = run(scene, Method::GroundTruth);
    let hits = truth.render.depth.iter().filter(|d| d.is_finite()).count();
    assert!(
        hits > 1000,
        "{name}: the ground truth sees only {hits} hits"
    );
    let mut failures = Vec::new();
    for (method, before) in [
        (Method::Nlst(NlstSettings::default()), before.0),
        (Method::Nlst(NlstSettings::plus()), before.1),
    ] {
        let r = run(scene, method);
        let score = accuracy_against(diagonal, &r.render, &truth.render);
        let e = evals(&r);
        eprintln!(
            "{name} {}: mismatch {:.3} %, p99 {:.2e} of the diagonal, {e:.3} S evals/pixel (before {before:.3}, {:+.1} %), {} fold-over pixels",
            method.name(),
            score.mismatch_pct,
            score.depth_p99_rel,
            100.0 * (e / before - 1.0),
            r.fold_over_pixels,
        );
        if score.mismatch_pct > 0.1 {
            failures.push(format!(
                "{}: hit/miss differs on {:.3} % of pixels (limit 0.1 %)",
                method.name(),
                score.mismatch_pct
            ));
        }
        if score.depth_p99_rel > 5e-4 {
            failures.push(format!(
                "{}: p99 depth error {:.2e} of the diagonal (limit 5e-4)",
                method.name(),
                score.depth_p99_rel
            ));
        }
        if e > COST_BAR * before {
            failures.push(format!(
                "{}: {e:.3} S evals/pixel, more than {COST_BAR} × {before:.3}",
                method.name()
            ));
        }
    }
    assert!(failures.is_empty(), "{name}: {}", failures.join("; "));
}

const BAR: &str = "Brush(name: \"bar\", shape: Box(half_size: (2.0, 0.3, 0.3)))";

#[test]
fn twisted_box_720_at_default_settings() {
    let s = scene(
        BAR,
        "Twist(Twist(origin: (0.0, 0.0, 0.0), axis: (1.0, 0.0, 0.0), rate: 3.1415927))",
    );
    check_deformed("box 720°", &s, BEFORE_BOX_720);
}

#[test]
fn twisted_box_1080_at_default_settings() {
    let s = scene(
        BAR,
        "Twist(Twist(origin: (0.0, 0.0, 0.0), axis: (1.0, 0.0, 0.0), rate: 4.712389))",
    );
    check_deformed("box 1080°", &s, BEFORE_BOX_1080);
}

#[test]
fn twisted_capsules_at_default_settings() {
    let s = scene(
        "Brush(shape: Capsule(a: (-1.8, 0.25, 0.0), b: (1.8, 0.25, 0.0), radius: 0.18)), \
         Brush(shape: Capsule(a: (-1.8, -0.2, 0.15), b: (1.8, -0.2, 0.15), radius: 0.15), op: Union, blend: 0.1), \
         Brush(shape: Capsule(a: (-1.5, 0.0, -0.25), b: (1.5, 0.0, -0.25), radius: 0.12), op: Union)",
        "Twist(Twist(origin: (0.0, 0.0, 0.0), axis: (1.0, 0.0, 0.0), rate: 1.5707964))",
    );
    check_deformed("capsules 360°", &s, BEFORE_CAPSULES);
}

#[test]
fn kelvinlet_grabbed_sphere_at_default_settings() {
    let s = scene(
        "Brush(shape: Sphere(radius: 1.0))",
        "Kelvinlet(Kelvinlet(centre: (0.6, 0.6, 0.3), brush: Grab(displacement: (0.4, 0.7, 0.3)), radius: 0.6, poisson_ratio: 0.4))",
    );
    check_deformed("grabbed sphere", &s, BEFORE_GRAB);
}

/// `undeformed` against closed-form depth: mismatch and p99 (of the bounds diagonal) within the
/// bar, and the mean S evaluations within [`COST_BAR`] × `before`.
fn check_undeformed(
    name: &str,
    brushes: &str,
    before: f64,
    oracle: &dyn Fn(Vec3, Vec3) -> Option<f32>,
) {
    let s = scene(brushes, "");
    let diagonal = s.compile().unwrap().bounds.size().length() as f64;
    let r = run(&s, Method::Undeformed);
    let rays = s.camera.rays(SIZE, SIZE);
    let (mut mismatch, mut errors) = (0usize, Vec::new());
    for j in 0..SIZE {
        for i in 0..SIZE {
            let got = r.render.depth[(j * SIZE + i) as usize];
            match (oracle(rays.origin(), rays.direction(i, j)), got.is_finite()) {
                (Some(t), true) => errors.push((got - t).abs() as f64 / diagonal),
                (None, false) => {}
                _ => mismatch += 1,
            }
        }
    }
    assert!(errors.len() > 1000, "{name}: only {} hits", errors.len());
    errors.sort_by(f64::total_cmp);
    let p99 = errors[((errors.len() - 1) as f64 * 0.99) as usize];
    let pct = 100.0 * mismatch as f64 / (SIZE * SIZE) as f64;
    let e = evals(&r);
    eprintln!(
        "{name} undeformed: mismatch {pct:.3} %, p99 {p99:.2e} of the diagonal, {e:.3} S evals/pixel (before {before:.3}, {:+.1} %)",
        100.0 * (e / before - 1.0)
    );
    let failures = [
        (pct > 0.1).then(|| format!("hit/miss differs on {pct:.3} % of pixels (limit 0.1 %)")),
        (p99 > 5e-4).then(|| format!("p99 depth error {p99:.2e} of the diagonal (limit 5e-4)")),
        (e > COST_BAR * before)
            .then(|| format!("{e:.3} S evals/pixel, more than {COST_BAR} × {before:.3}")),
    ];
    let failures: Vec<String> = failures.into_iter().flatten().collect();
    assert!(failures.is_empty(), "{name}: {}", failures.join("; "));
}

#[test]
fn undeformed_sphere_matches_closed_form() {
    let (center, radius) = (Vec3::new(0.2, 0.1, -0.3), 1.1);
    check_undeformed(
        "sphere",
        "Brush(shape: Sphere(radius: 1.1), transform: Transform(translation: (0.2, 0.1, -0.3)))",
        BEFORE_SPHERE,
        &|o, d| {
            let oc = o - center;
            let b = oc.dot(d);
            let disc = b * b - (oc.length_squared() - radius * radius);
            (disc >= 0.0).then(|| -b - disc.sqrt())
        },
    );
}

#[test]
fn undeformed_box_matches_closed_form() {
    let half = Vec3::new(0.8, 0.5, 0.6);
    // The rotation the scene asks for: extrinsic x, then y, then z, in degrees.
    let r = Mat3::from_rotation_z((-10.0f32).to_radians())
        * Mat3::from_rotation_y(35.0f32.to_radians())
        * Mat3::from_rotation_x(20.0f32.to_radians());
    check_undeformed(
        "box",
        "Brush(shape: Box(half_size: (0.8, 0.5, 0.6)), transform: Transform(rotation: (20.0, 35.0, -10.0)))",
        BEFORE_BOX,
        &move |o, d| {
            // Slab test in the box frame.
            let (o, d) = (r.transpose() * o, r.transpose() * d);
            let inv = d.recip();
            let (t0, t1) = ((-half - o) * inv, (half - o) * inv);
            let near = t0.min(t1).max_element();
            let far = t0.max(t1).min_element();
            (near <= far && far > 0.0).then_some(near.max(0.0))
        },
    );
}

// Mean S evaluations per pixel without refinement (commit 81f2501), by this test's renders.
const BEFORE_BOX_720: (f64, f64) = (1.240, 1.240);
const BEFORE_BOX_1080: (f64, f64) = (1.324, 1.324);
const BEFORE_CAPSULES: (f64, f64) = (1.211, 1.211);
const BEFORE_GRAB: (f64, f64) = (1.150, 1.150);
const BEFORE_SPHERE: f64 = 1.707;
const BEFORE_BOX: f64 = 1.403;
