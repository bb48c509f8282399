//! Non-linear sphere tracing against the independent ground truth on five deformed scenes, and
//! the failure of the naive baseline that the method exists to fix.
//!
//! Bar (from the NLST issue): at 128×128, hit/miss disagreement on at most 0.5 % of pixels and a
//! 99th-percentile depth error on common hits of at most 0.1 % of the scene's bounding diagonal.
//! The renders use a hit threshold of 0.005 pixel footprints: sphere tracing stops short of the
//! surface by up to that footprint divided by the cosine of the incidence angle, and at the scenes'
//! default of 0.5 that bias alone would exceed 0.1 % of the bar's diagonal. The ground truth
//! bisects to 1e-6 of the scene size, so its own error is far below the bar.

use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, MethodRender, render_scene};
use sinew_core::trace::nlst::NlstSettings;
use std::path::Path;

const SIZE: u32 = 128;

fn load(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/deformed")
        .join(format!("{name}.ron"));
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    scene.render.width = SIZE;
    scene.render.height = SIZE;
    scene.render.hit_threshold = 0.005;
    scene.render.max_iterations = 1024;
    scene
}

fn run(scene: &Scene, name: &str, method: Method) -> MethodRender {
    render_scene(
        scene,
        method,
        &CurveOptions::default(),
        &sinew_eval::weights_for(name),
        &|_| {},
    )
    .unwrap_or_else(|e| panic!("{name} with {}: {e}", method.name()))
}

/// Hit/miss disagreement as a fraction of pixels, and the 99th-percentile depth error on common
/// hits as a fraction of the scene diagonal.
fn compare(scene: &Scene, a: &MethodRender, truth: &MethodRender) -> (f64, f64) {
    let diagonal = scene.compile().unwrap().bounds.size().length() as f64;
    let score = sinew_core::image::metrics::accuracy_against(diagonal, &a.render, &truth.render);
    (score.mismatch_pct / 100.0, score.depth_p99_rel)
}

fn check_scene(name: &str) {
    let scene = load(name);
    let truth = run(&scene, name, Method::GroundTruth);
    let hits = truth.render.depth.iter().filter(|d| d.is_finite()).count();
    assert!(
        hits > 500,
        "{name}: the ground truth sees only {hits} hit pixels"
    );
    let nlst = run(&scene, name, Method::Nlst(NlstSettings::default()));
    let (mismatch, p99) = compare(&scene, &nlst, &truth);
    let evals = nlst.render.stats("nlst", 0.0).sdf_evals_per_pixel_mean;
    eprintln!(
        "{name}: mismatch {:.3} %, p99 depth error {:.4} % of diagonal, {evals:.2} S evals/pixel, {} hull triangles, {} fold-over pixels",
        mismatch * 100.0,
        p99 * 100.0,
        nlst.triangles,
        nlst.fold_over_pixels
    );
    assert!(
        mismatch <= 0.005,
        "{name}: hit/miss differs on {:.3} % of pixels (limit 0.5 %)",
        mismatch * 100.0
    );
    assert!(
        p99 <= 0.001,
        "{name}: p99 depth error {:.4} % of the diagonal (limit 0.1 %)",
        p99 * 100.0
    );
    assert_eq!(nlst.render.stats("nlst", 0.0).nan, 0, "{name}: NaN pixels");
    check_default_settings(name, &truth);
}

/// Issue 16's bar at the **default** settings (hit threshold 0.5 footprints, 256 iterations),
/// against the same ground truth (which does not depend on them): hit/miss disagreement on at
/// most 0.1 % of pixels and a p99 depth error of at most 0.05 % of the diagonal, for `nlst` and
/// `nlst-plus`, and a mean of S evaluations per pixel at most 1.2 × that of the tracers without
/// hit refinement ([`before_refinement`]). The held-out-style scenes of the same bar are in
/// `default_accuracy.rs`.
fn check_default_settings(name: &str, truth: &MethodRender) {
    let mut scene = load(name);
    let defaults = sinew_core::scene::RenderSettings::default();
    scene.render.hit_threshold = defaults.hit_threshold;
    scene.render.max_iterations = defaults.max_iterations;
    let mut failures = Vec::new();
    let before = before_refinement(name);
    for (method, before) in [
        (Method::Nlst(NlstSettings::default()), before.0),
        (Method::Nlst(NlstSettings::plus()), before.1),
    ] {
        let r = run(&scene, name, method);
        let (mismatch, p99) = compare(&scene, &r, truth);
        let evals = r.render.stats("", 0.0).sdf_evals_per_pixel_mean;
        eprintln!(
            "{name} at the default settings, {}: mismatch {:.3} %, p99 {:.2e} of the diagonal, {evals:.3} S evals/pixel (before {before:.3}, {:+.1} %), {} fold-over pixels",
            method.name(),
            mismatch * 100.0,
            p99,
            100.0 * (evals / before - 1.0),
            r.fold_over_pixels
        );
        if evals > 1.2 * before {
            failures.push(format!(
                "{}: {evals:.3} S evals/pixel, more than 1.2 × {before:.3}",
                method.name()
            ));
        }
        if mismatch > 0.001 {
            failures.push(format!(
                "{}: hit/miss differs on {:.3} % of pixels (limit 0.1 %)",
                method.name(),
                mismatch * 100.0,
            ));
        }
        if p99 > 5e-4 {
            failures.push(format!(
                "{}: p99 depth error {p99:.2e} of the diagonal (limit 5e-4)",
                method.name()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{name} at the default settings: {}",
        failures.join("; ")
    );
}

/// Mean S evaluations per pixel of `nlst` and `nlst-plus` at the default settings without hit
/// refinement: commit 81f2501 (the last one without it), same scenes, size and settings.
fn before_refinement(name: &str) -> (f64, f64) {
    match name {
        "twisted-bar" => (1.210, 1.210),
        "bent-bar" => (0.599, 0.599),
        "creature-grab" => (2.044, 2.044),
        "creature-ffd" => (2.018, 2.018),
        "arm-skin" => (0.731, 0.733),
        other => panic!("no figures before refinement for {other}"),
    }
}

#[test]
fn twisted_bar_matches_ground_truth() {
    check_scene("twisted-bar");
}

#[test]
fn bent_bar_matches_ground_truth() {
    check_scene("bent-bar");
}

#[test]
fn kelvinlet_creature_matches_ground_truth() {
    check_scene("creature-grab");
}

#[test]
fn ffd_creature_matches_ground_truth() {
    check_scene("creature-ffd");
}

#[test]
fn skinned_arm_matches_ground_truth() {
    check_scene("arm-skin");
}

/// The failure the method exists to fix: on the 360° twisted bar, one Euler step per evaluation
/// leaves the curve and misses the bar; smaller steps reach the accuracy bar (which NLST meets)
/// only at several times NLST's cost. All start from the same Newton-refined hull points.
#[test]
fn naive_fails_on_the_twisted_bar_and_small_steps_cost_more() {
    let name = "twisted-bar";
    let scene = load(name);
    let truth = run(&scene, name, Method::GroundTruth);
    let nlst = run(&scene, name, Method::Nlst(NlstSettings::default()));
    let (nlst_mismatch, nlst_p99) = compare(&scene, &nlst, &truth);
    let naive = run(&scene, name, Method::Naive);
    let (naive_mismatch, naive_p99) = compare(&scene, &naive, &truth);
    eprintln!(
        "naive: mismatch {:.2} %, p99 {:.3} %; nlst: mismatch {:.3} %, p99 {:.4} %",
        naive_mismatch * 100.0,
        naive_p99 * 100.0,
        nlst_mismatch * 100.0,
        nlst_p99 * 100.0
    );
    assert!(
        naive_mismatch > 10.0 * nlst_mismatch.max(0.001) || naive_p99 > 10.0 * nlst_p99,
        "naive should miss the bar by a clear margin: mismatch {naive_mismatch}, p99 {naive_p99}"
    );
    let evals = |r: &MethodRender| r.render.stats("", 0.0).sdf_evals_per_pixel_mean;
    let nlst_evals = evals(&nlst);
    let mut reached = None;
    for scale in [0.5f32, 0.25, 0.125, 0.0625, 0.03125] {
        let small = run(&scene, name, Method::SmallStep { step_scale: scale });
        let (m, p) = compare(&scene, &small, &truth);
        eprintln!(
            "small-step {scale}: mismatch {:.3} %, p99 {:.4} %, {:.2} evals/pixel",
            m * 100.0,
            p * 100.0,
            evals(&small)
        );
        if m <= nlst_mismatch.max(0.005) && p <= nlst_p99.max(0.001) {
            reached = Some((scale, evals(&small)));
            break;
        }
    }
    let (scale, small_evals) =
        reached.expect("some small-step setting should reach nlst's accuracy");
    eprintln!(
        "small-step {scale} reaches nlst's accuracy at {small_evals:.2} vs nlst {nlst_evals:.2} S evals/pixel"
    );
    assert!(
        small_evals >= 2.0 * nlst_evals,
        "small-step reached the accuracy bar at {small_evals} evals/pixel, nlst needs {nlst_evals}"
    );
}

/// Every method on every asset scene (undeformed and deformed) at 40×40: no panic, no NaN or
/// infinite colour.
#[test]
fn no_method_writes_nan_on_any_asset() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets");
    let mut files: Vec<_> = ["scenes", "deformed"]
        .iter()
        .flat_map(|dir| std::fs::read_dir(root.join(dir)).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    let methods = [
        Method::Undeformed,
        Method::Naive,
        Method::SmallStep { step_scale: 0.5 },
        Method::Mesh { resolution: 48 },
        Method::Nlst(NlstSettings::default()),
        Method::Nlst(NlstSettings::plus()),
        Method::GroundTruth,
        Method::Volume(sinew_core::trace::volume::VolumeSettings::default()),
    ];
    for path in &files {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let mut scene = Scene::load(path).unwrap_or_else(|e| panic!("{e}"));
        scene.render.width = 40;
        scene.render.height = 40;
        for method in methods {
            let r = run(&scene, &name, method);
            let bad = r.render.color.iter().filter(|c| !c.is_finite()).count();
            assert_eq!(
                bad,
                0,
                "{name} with {}: {bad} non-finite pixels",
                method.name()
            );
            assert_eq!(
                r.render.stats("", 0.0).nan,
                0,
                "{name} with {}: NaN depth",
                method.name()
            );
        }
    }
}
