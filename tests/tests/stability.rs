//! Stability suite (issue 5): named stress scenes in `assets/stress/`, each rendered by every
//! method. For every case and method it requires no panic, no NaN or infinite colour, every pixel
//! counted under exactly one termination reason, and every failing pixel (and only those) painted
//! in its `--debug-failures` colour by `Render::mark_failures`; then each case's documented
//! expected behaviour (see `assets/stress/README.md` and `docs/stability.md`) where it is crisp.
//!
//! Run with `--nocapture` to print the table of termination fractions that `docs/stability.md`
//! records.

use sinew_core::image::{Render, Termination};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method, render_scene};
use sinew_core::trace::nlst::NlstSettings;
use sinew_core::trace::volume::VolumeSettings;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Image size of every method.
const SIZE: u32 = 48;

/// Every method, in the order the table lists them. The volume's settings are absolute lengths
/// (edge 0.2, density 4 per unit, noise frequency 4 per unit), tuned for scenes about 4 units
/// across, so they are scaled with the scene's diagonal here, as an author would; at the default,
/// the tiny-scale case makes the volume hull's grid overflow (a panic in `Grid::index`).
fn methods(diagonal: f32) -> [Method; 8] {
    let s = diagonal / 4.0;
    [
        Method::Undeformed,
        Method::Naive,
        Method::SmallStep { step_scale: 0.5 },
        Method::Mesh { resolution: 48 },
        Method::Nlst(NlstSettings::default()),
        Method::Nlst(NlstSettings::plus()),
        Method::GroundTruth,
        Method::Volume(VolumeSettings {
            edge: 0.2 * s,
            density: 4.0 / s,
            noise_frequency: 4.0 / s,
            ..VolumeSettings::default()
        }),
    ]
}

fn load(name: &str, size: u32) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/stress")
        .join(format!("{name}.ron"));
    let mut scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    // The same hit tolerance in world units as the authored full-size render.
    scene.render.hit_threshold *= size as f32 / scene.render.width.max(scene.render.height) as f32;
    scene.render.width = size;
    scene.render.height = size;
    scene
}

/// Fraction of pixels per termination reason, in [`Termination::ALL`] order.
#[derive(Debug, Clone, Copy)]
struct Fractions([f64; 5]);

impl Fractions {
    fn of(render: &Render) -> Self {
        let n = render.termination.len().max(1) as f64;
        Self(
            Termination::ALL
                .map(|t| render.termination.iter().filter(|&&x| x == t).count() as f64 / n),
        )
    }
    fn get(&self, t: Termination) -> f64 {
        self.0[Termination::ALL.iter().position(|&x| x == t).unwrap()]
    }
    fn failed(&self) -> f64 {
        Termination::ALL
            .iter()
            .filter(|t| t.is_failure())
            .map(|&t| self.get(t))
            .sum()
    }
}

/// The checks every case and method must pass.
fn check_render(case: &str, method: &str, render: &Render) {
    let n = (render.width * render.height) as usize;
    let what = format!("{case} with {method}");
    assert_eq!(render.color.len(), n, "{what}: colour buffer size");
    assert_eq!(render.depth.len(), n, "{what}: depth buffer size");
    assert_eq!(
        render.termination.len(),
        n,
        "{what}: termination buffer size"
    );
    let bad = render.color.iter().filter(|c| !c.is_finite()).count();
    assert_eq!(bad, 0, "{what}: {bad} pixels with NaN or infinite colour");
    let nan_depth = render.depth.iter().filter(|d| d.is_nan()).count();
    assert_eq!(nan_depth, 0, "{what}: {nan_depth} pixels with NaN depth");
    let stats = render.stats(method, 0.0);
    assert_eq!(stats.nan, 0, "{what}: NaN pixels");
    let counted =
        stats.hits + stats.misses + stats.max_iter + stats.fold_over + stats.newton_failure;
    assert_eq!(
        counted, n as u64,
        "{what}: termination counts do not sum to the pixels"
    );
    let mut marked = render.clone();
    marked.mark_failures();
    let debug: Vec<_> = Termination::ALL
        .iter()
        .filter_map(|t| t.debug_color())
        .collect();
    for (i, (c, t)) in marked.color.iter().zip(&render.termination).enumerate() {
        match t.debug_color() {
            Some(d) => assert_eq!(*c, d, "{what}: failed pixel {i} ({t:?}) not marked"),
            None => assert!(
                !debug.contains(c),
                "{what}: pixel {i} ({t:?}) has a failure colour without failing"
            ),
        }
    }
}

/// One case's renders, by method name.
type Results = BTreeMap<&'static str, (Render, Fractions)>;

fn run_case(case: &str) -> Results {
    let mut out = Results::new();
    for method in methods(diagonal(case)) {
        let start = std::time::Instant::now();
        let scene = load(case, SIZE);
        let r = render_scene(
            &scene,
            method,
            &CurveOptions::for_scene(&scene),
            &[],
            &|_| {},
        )
        .unwrap_or_else(|e| panic!("{case} with {}: {e}", method.name()));
        eprintln!(
            "{case} with {}: {:.2} s",
            method.name(),
            start.elapsed().as_secs_f64()
        );
        check_render(case, method.name(), &r.render);
        let f = Fractions::of(&r.render);
        out.insert(method.name(), (r.render, f));
    }
    out
}

/// The diagonal of the scene's undeformed bounds.
fn diagonal(case: &str) -> f32 {
    load(case, 1).compile().unwrap().bounds.size().length()
}

fn pct(x: f64) -> String {
    format!("{:.1}", 100.0 * x)
}

fn table(case: &str, results: &Results) -> String {
    let mut s = format!(
        "### {case}\n\n| method | hit % | miss % | out of iterations % | fold-over % | Newton failure % | folded % | hit ≠ ground truth % |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n"
    );
    for method in methods(1.0) {
        let (_, f) = &results[method.name()];
        let mut cells: Vec<_> = f.0.iter().map(|&x| pct(x)).collect();
        cells.push(pct(folded(results, method.name())));
        cells.push(pct(disagreement(results, method.name())));
        writeln!(s, "| {} | {} |", method.name(), cells.join(" | ")).unwrap();
    }
    let (nlst, plus) = (results["nlst"].1.failed(), results["nlst-plus"].1.failed());
    if plus < nlst {
        writeln!(
            s,
            "\nnlst-plus fails on {} % of pixels, nlst on {} %: {} points fewer.",
            pct(plus),
            pct(nlst),
            pct(nlst - plus)
        )
        .unwrap();
    }
    s
}

/// Fraction of pixels where `method` and the ground truth disagree on hit or not.
fn disagreement(results: &Results, method: &str) -> f64 {
    disagree(&results[method].0, &results["ground-truth"].0)
}

/// Fraction of pixels where two renders disagree on hit or not.
fn disagree(a: &Render, b: &Render) -> f64 {
    let differ = a
        .termination
        .iter()
        .zip(&b.termination)
        .filter(|&(&x, &y)| (x == Termination::Hit) != (y == Termination::Hit))
        .count();
    differ as f64 / a.termination.len() as f64
}

/// Asserts that nlst agrees with the ground truth on hit or miss on all but `limit` of the pixels.
fn assert_nlst_matches_truth(case: &str, results: &Results, limit: f64) {
    let d = disagreement(results, "nlst");
    assert!(
        d <= limit,
        "{case}: nlst and the ground truth disagree on {} % of pixels (limit {} %)",
        pct(d),
        pct(limit)
    );
}

/// Asserts that `method` reports some pixels with termination `t`.
fn assert_some(case: &str, results: &Results, method: &str, t: Termination) {
    assert!(
        frac(results, method, t) > 0.0,
        "{case}: {method} reports no {t:?} pixels"
    );
}

/// Asserts that nlst hits about the same fraction of pixels as in the unscaled copy.
fn assert_scale_invariant(case: &str, results: &Results) {
    let reference = run_case("scale-1");
    let (a, b) = (
        frac(results, "nlst", Termination::Hit),
        frac(&reference, "nlst", Termination::Hit),
    );
    assert!(
        (a - b).abs() <= 0.01,
        "{case}: nlst hits {} % of pixels, {} % at scale 1",
        pct(a),
        pct(b)
    );
}

fn frac(results: &Results, method: &str, t: Termination) -> f64 {
    results[method].1.get(t)
}

/// Fraction of pixels whose traced path met a fold of the deformation (`Render::fold`).
fn folded(results: &Results, method: &str) -> f64 {
    let r = &results[method].0;
    r.folded_pixels() as f64 / r.fold.len().max(1) as f64
}

/// Asserts that every curved-ray method flags some pixels as folded.
fn assert_folds_flagged(case: &str, results: &Results) {
    for method in ["naive", "small-step", "nlst", "nlst-plus"] {
        let f = folded(results, method);
        assert!(f > 0.0, "{case}: {method} flags no folded pixel");
        println!("{case}: {method} flags {} % of pixels as folded", pct(f));
    }
}

/// Asserts that no method flags a folded pixel.
fn assert_no_fold(case: &str, results: &Results) {
    for method in results.keys() {
        assert_eq!(
            folded(results, method),
            0.0,
            "{case}: {method} flags a fold"
        );
        assert_eq!(
            frac(results, method, Termination::FoldOver),
            0.0,
            "{case}: {method}"
        );
    }
}

#[test]
fn failure_colours_are_distinct() {
    let debug: Vec<_> = Termination::ALL
        .iter()
        .filter_map(|t| t.debug_color())
        .collect();
    assert_eq!(debug.len(), 3);
    for (i, a) in debug.iter().enumerate() {
        assert!(!debug[i + 1..].contains(a), "two failure colours coincide");
    }
}

/// Runs a case under every method, prints its table and returns the renders.
fn case(name: &str) -> Results {
    let results = run_case(name);
    println!("{}", table(name, &results));
    results
}

#[test]
fn twist_720() {
    let r = case("twist-720");
    assert_nlst_matches_truth("twist-720", &r, 0.01);
    assert!(disagreement(&r, "naive") > disagreement(&r, "nlst"));
}

#[test]
fn twist_1080() {
    let r = case("twist-1080");
    assert_nlst_matches_truth("twist-1080", &r, 0.01);
    assert!(disagreement(&r, "naive") > disagreement(&r, "nlst"));
}

#[test]
fn comb() {
    let r = case("comb");
    assert_some("comb", &r, "undeformed", Termination::MaxIterations);
    assert_some("comb", &r, "nlst", Termination::MaxIterations);
    assert_eq!(frac(&r, "ground-truth", Termination::MaxIterations), 0.0);
}

#[test]
fn cup() {
    let r = case("cup");
    assert_some("cup", &r, "undeformed", Termination::MaxIterations);
    assert_some("cup", &r, "nlst", Termination::MaxIterations);
    // The twist about the cup's axis leaves its surface where it was.
    let d = disagree(&r["nlst"].0, &r["undeformed"].0);
    assert!(d <= 0.02, "cup: nlst and undeformed differ on {} %", pct(d));
    assert_nlst_matches_truth("cup", &r, 0.02);
}

#[test]
fn kelvinlet_fold() {
    let r = case("kelvinlet-fold");
    assert_some("kelvinlet-fold", &r, "nlst", Termination::FoldOver);
    assert_folds_flagged("kelvinlet-fold", &r);
    assert_nlst_matches_truth("kelvinlet-fold", &r, 0.02);
}

#[test]
fn tail_touches_head() {
    let r = case("tail-touches-head");
    // The forward-deformed mesh needs no inverse, so it is the reference where D is not
    // one-to-one; the ground truth's Newton inverse fails on the overlap (see docs/stability.md).
    // The mesh, at 48 cells along the ring's bounds, is coarse on the thin body.
    let d = disagree(&r["nlst"].0, &r["mesh"].0);
    assert!(
        d <= 0.03,
        "tail-touches-head: nlst and mesh differ on {} %",
        pct(d)
    );
    assert_eq!(
        r["nlst"].1.failed(),
        0.0,
        "tail-touches-head: nlst failures"
    );
    assert_some(
        "tail-touches-head",
        &r,
        "ground-truth",
        Termination::NewtonFailure,
    );
}

#[test]
fn grazing() {
    let r = case("grazing");
    assert_nlst_matches_truth("grazing", &r, 0.01);
}

#[test]
fn near_singular() {
    let r = case("near-singular");
    // det J > 0 everywhere: no fold is flagged.
    assert_no_fold("near-singular", &r);
    assert_nlst_matches_truth("near-singular", &r, 0.01);
}

#[test]
fn scale_fold() {
    let r = case("scale-fold");
    assert_folds_flagged("scale-fold", &r);
}

#[test]
fn ffd_fold() {
    let r = case("ffd-fold");
    assert_folds_flagged("ffd-fold", &r);
}

#[test]
fn ffd_shear() {
    let r = case("ffd-shear");
    assert_no_fold("ffd-shear", &r);
    assert_nlst_matches_truth("ffd-shear", &r, 0.01);
}

#[test]
fn scale_1() {
    let r = case("scale-1");
    assert_nlst_matches_truth("scale-1", &r, 0.01);
}

#[test]
fn tiny_scale() {
    let r = case("tiny-scale");
    assert_scale_invariant("tiny-scale", &r);
    // Since nlst's Euler threshold became relative to the scene size, tiny scale is held to the
    // same bar as the other scales (it was 1.6 % off before; now 0.4 %).
    assert_nlst_matches_truth("tiny-scale", &r, 0.01);
}

#[test]
fn huge_scale() {
    let r = case("huge-scale");
    assert_scale_invariant("huge-scale", &r);
    assert_nlst_matches_truth("huge-scale", &r, 0.01);
}

#[test]
fn outside_bounds() {
    let r = case("outside-bounds");
    assert_nlst_matches_truth("outside-bounds", &r, 0.01);
    // The lifted end is drawn where the undeformed shape is not.
    let (nlst, flat) = (&r["nlst"].0, &r["undeformed"].0);
    let outside = nlst
        .termination
        .iter()
        .zip(&flat.termination)
        .filter(|&(&a, &b)| a == Termination::Hit && b != Termination::Hit)
        .count();
    assert!(
        outside as f64 >= 0.01 * nlst.termination.len() as f64,
        "outside-bounds: only {outside} pixels hit outside the undeformed silhouette"
    );
}
