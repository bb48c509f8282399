//! The tracing work budget (`sinew_core::trace::control::MAX_TRACE_WORK_PER_PIXEL`): every CPU
//! tracer charges its rays' work to the render's control, a render that passes the budget is
//! stopped with an error naming what to lower, and the charge is the real work, so a budget of
//! exactly what a render spent lets it through and one unit less refuses it.

use sinew_core::live::TraceError;
use sinew_core::scene::Scene;
use sinew_core::trace::RenderControl;
use sinew_core::trace::control::{MAX_TRACE_WORK_PER_PIXEL, calibration_scene};
use sinew_core::trace::method::{
    CurveOptions, Method, RenderError, render_scene, render_scene_controlled,
};
use sinew_core::trace::nlst::NlstSettings;
use sinew_core::trace::volume::VolumeSettings;
use std::time::Instant;

/// A sphere twisted about x, `size` × `size` pixels.
fn twisted_sphere(size: u32) -> Scene {
    let text = format!(
        "Scene(version: 1, render: RenderSettings(width: {size}, height: {size}), brushes: \
         [Brush(shape: Sphere(radius: 1.0)), Brush(shape: Box(half_size: (0.4, 0.4, 0.4)), \
         transform: Transform(translation: (1.0, 0.0, 0.0)))], deformers: [Twist(Twist(origin: \
         (0.0, 0.0, 0.0), axis: (1.0, 0.0, 0.0), rate: 0.5))])"
    );
    Scene::from_ron(&text, "twisted-sphere.ron").expect("the twisted sphere is valid")
}

/// [`calibration_scene`] at `size × size`.
fn costly_cluster(size: u32) -> Scene {
    Scene::from_ron(&calibration_scene(size), "costly-cluster.ron").expect("the cluster is valid")
}

fn methods() -> [Method; 3] {
    [
        Method::Undeformed,
        Method::Nlst(NlstSettings::default()),
        Method::Volume(VolumeSettings::default()),
    ]
}

#[test]
fn a_budget_of_exactly_the_work_spent_renders_and_one_unit_less_is_refused() {
    let scene = twisted_sphere(12);
    let curve = CurveOptions::for_scene(&scene);
    for method in methods() {
        let unlimited = RenderControl::silent().with_work_budget(u64::MAX);
        let first = render_scene_controlled(&scene, method, &curve, &[], &unlimited)
            .unwrap_or_else(|e| panic!("{method:?}: {e}"));
        let spent = unlimited.work_done();
        let pixels = 144;
        assert!(
            spent > 100 * pixels && spent < pixels * MAX_TRACE_WORK_PER_PIXEL / 100,
            "{method:?}: {spent} units for {pixels} pixels"
        );

        let exact = RenderControl::silent().with_work_budget(spent);
        let again = render_scene_controlled(&scene, method, &curve, &[], &exact)
            .unwrap_or_else(|e| panic!("{method:?} within its budget: {e}"));
        assert_eq!(exact.work_done(), spent, "{method:?}: the same work twice");
        assert_eq!(again.render.depth, first.render.depth, "{method:?}");

        let short = RenderControl::silent().with_work_budget(spent - 1);
        match render_scene_controlled(&scene, method, &curve, &[], &short) {
            Err(TraceError::Render(RenderError::TraceWork { budget, .. })) => {
                assert_eq!(budget, spent - 1, "{method:?}")
            }
            other => panic!("{method:?}: one unit short gave {:?}", other.map(|_| ())),
        }
    }
}

#[test]
fn a_render_whose_rays_pass_the_default_budget_is_stopped_with_an_error() {
    // 2 × 2 pixels: a budget of 80 M units, about a tenth of a second of tracing.
    let scene = costly_cluster(2);
    let start = Instant::now();
    let control = RenderControl::silent();
    let result = render_scene_controlled(
        &scene,
        Method::Undeformed,
        &CurveOptions::default(),
        &[],
        &control,
    );
    let seconds = start.elapsed().as_secs_f64();
    let Err(TraceError::Render(error @ RenderError::TraceWork { .. })) = result else {
        panic!("{:?}", result.map(|_| ()));
    };
    let message = error.to_string();
    assert!(
        message.contains("render.max_iterations")
            && message.contains("100000")
            && message.contains("80.0 M"),
        "{message}"
    );
    // Stopped within a few charges of the budget, in the middle of the first pixels.
    let budget = 4 * MAX_TRACE_WORK_PER_PIXEL;
    assert!(
        control.work_done() < budget + budget / 10,
        "{} units charged against {budget}",
        control.work_done()
    );
    eprintln!("refused after {seconds:.2} s");
    // The one-shot path reports it too.
    let refused = render_scene(
        &scene,
        Method::Undeformed,
        &CurveOptions::default(),
        &[],
        &|_| {},
    );
    assert!(matches!(refused, Err(RenderError::TraceWork { .. })));
}

#[test]
fn the_curved_tracers_stop_soon_after_their_budget_is_spent() {
    // A quarter of what the render needs: it stops well before its end, not after.
    let scene = twisted_sphere(48);
    let curve = CurveOptions::for_scene(&scene);
    for method in methods() {
        let unlimited = RenderControl::silent().with_work_budget(u64::MAX);
        render_scene_controlled(&scene, method, &curve, &[], &unlimited)
            .unwrap_or_else(|e| panic!("{method:?}: {e}"));
        let spent = unlimited.work_done();
        let quarter = RenderControl::silent().with_work_budget(spent / 4);
        let result = render_scene_controlled(&scene, method, &curve, &[], &quarter);
        assert!(
            matches!(
                result,
                Err(TraceError::Render(RenderError::TraceWork { .. }))
            ),
            "{method:?}"
        );
        assert!(
            quarter.work_done() < spent / 2,
            "{method:?}: {} of {spent} charged on a budget of a quarter",
            quarter.work_done()
        );
        eprintln!(
            "{method:?}: {spent} units for 48 x 48, stopped at {} on a quarter",
            quarter.work_done()
        );
    }
}
