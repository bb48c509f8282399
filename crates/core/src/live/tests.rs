use super::*;
use crate::deform::{Deformer, Twist};
use crate::image::Render;
use crate::scene::Scene;
use crate::trace::method::{CurveOptions, Method, render_scene};
use crate::trace::nlst::NlstSettings;
use crate::trace::{CancelToken, RenderControl};
use glam::Vec3;
use std::sync::{Arc, mpsc};
use std::time::{Duration, Instant};

/// The default creature twisted about its long axis, at `size`².
pub(super) fn twisted_creature(size: u32) -> Scene {
    let mut scene = Scene::default_scene();
    scene.deformers = vec![Deformer::Twist(Twist {
        id: Default::default(),
        origin: Vec3::new(0.0, 0.8, 0.0),
        axis: Vec3::X,
        rate: 0.35,
    })];
    scene.render.width = size;
    scene.render.height = size;
    scene
}

fn nlst() -> Method {
    Method::Nlst(NlstSettings::default())
}

fn same_pixels(a: &Render, b: &Render) -> bool {
    a.color == b.color
        && a.depth
            .iter()
            .map(|d| d.to_bits())
            .eq(b.depth.iter().map(|d| d.to_bits()))
        && a.evals == b.evals
        && a.termination == b.termination
}

/// A frame of the live path after `edit`, against a one-shot render of the edited scene: the
/// cached stages must give the same pixels, bit for bit.
fn frame_after(
    scene: &Scene,
    hulls: &mut HullStages,
    view: &Viewport,
) -> crate::trace::method::MethodRender {
    let compiled = CompiledScene::new(scene, &[]).unwrap();
    CpuTracer
        .trace(&compiled, hulls, view, &RenderControl::silent())
        .unwrap()
}

#[test]
fn a_camera_orbit_rebuilds_no_hull_but_the_view_stage() {
    let mut scene = twisted_creature(48);
    // Subdivision for the view is off by default; on, it is the one stage an orbit rebuilds.
    let curve = CurveOptions {
        subdivision_px: 1.0,
        ..CurveOptions::default()
    };
    let mut hulls = HullStages::new(curve.clone());
    let mut view = Viewport::of_scene(&scene, nlst());
    frame_after(&scene, &mut hulls, &view);
    assert_eq!(
        hulls.builds(),
        HullBuilds {
            undeformed: 1,
            deformed: 1,
            subdivided: 1,
            in_background: 0,
            measured: 1,
        }
    );
    // Orbit: the eye turns 20° about the target.
    let turn = glam::Quat::from_rotation_y(20f32.to_radians());
    view.camera.eye = view.camera.target + turn * (view.camera.eye - view.camera.target);
    let live = frame_after(&scene, &mut hulls, &view);
    assert_eq!(
        hulls.builds(),
        HullBuilds {
            undeformed: 1,
            deformed: 1,
            subdivided: 2,
            in_background: 0,
            measured: 1,
        },
        "an orbit rebuilds only the view's subdivision"
    );
    scene.camera = view.camera;
    let fresh = render_scene(&scene, nlst(), &curve, &[], &|_| {}).unwrap();
    assert!(
        same_pixels(&live.render, &fresh.render),
        "cached stages changed the frame"
    );
}

#[test]
fn by_default_an_orbit_builds_nothing() {
    let scene = twisted_creature(32);
    let mut hulls = HullStages::new(CurveOptions::default());
    let mut view = Viewport::of_scene(&scene, nlst());
    frame_after(&scene, &mut hulls, &view);
    view.camera.eye += Vec3::new(0.5, 0.2, 0.0);
    frame_after(&scene, &mut hulls, &view);
    assert_eq!(
        hulls.builds(),
        HullBuilds {
            undeformed: 1,
            deformed: 1,
            subdivided: 0,
            in_background: 0,
            measured: 1,
        }
    );
}

#[test]
fn a_deformer_edit_keeps_the_undeformed_hull_and_a_brush_edit_does_not() {
    let mut scene = twisted_creature(40);
    let mut hulls = HullStages::new(CurveOptions::default());
    let view = Viewport::of_scene(&scene, nlst());
    frame_after(&scene, &mut hulls, &view);
    let Deformer::Twist(twist) = &mut scene.deformers[0] else {
        unreachable!()
    };
    twist.rate = 0.5;
    let live = frame_after(&scene, &mut hulls, &view);
    assert_eq!((hulls.builds().undeformed, hulls.builds().deformed), (1, 2));
    let fresh = render_scene(&scene, nlst(), &CurveOptions::default(), &[], &|_| {}).unwrap();
    assert!(same_pixels(&live.render, &fresh.render));
    scene.brushes[0].transform.scale *= 1.1;
    let live = frame_after(&scene, &mut hulls, &view);
    assert_eq!((hulls.builds().undeformed, hulls.builds().deformed), (2, 3));
    let fresh = render_scene(&scene, nlst(), &CurveOptions::default(), &[], &|_| {}).unwrap();
    assert!(same_pixels(&live.render, &fresh.render));
}

#[test]
fn a_preview_traces_fewer_pixels() {
    let scene = twisted_creature(64);
    let mut hulls = HullStages::new(CurveOptions::default());
    let mut view = Viewport::of_scene(&scene, Method::Undeformed);
    view.quality = Quality::preview(4);
    let frame = frame_after(&scene, &mut hulls, &view);
    assert_eq!((frame.render.width, frame.render.height), (16, 16));
}

/// A 512² nlst render cancelled from another thread once its first rows are done returns
/// `Cancelled` early: far fewer rows than the image has, and soon after the cancel.
#[test]
fn a_render_cancelled_from_another_thread_returns_early_without_an_image() {
    let scene = twisted_creature(512);
    let compiled = CompiledScene::new(&scene, &[]).unwrap();
    let mut hulls = HullStages::new(CurveOptions::default());
    let view = Viewport::of_scene(&scene, nlst());
    // Build the hull first, so the cancel lands in the trace.
    hulls.curved(&compiled, &view).unwrap();
    let token = CancelToken::new();
    let (rows_tx, rows_rx) = mpsc::channel::<u32>();
    let rows_tx = std::sync::Mutex::new(rows_tx);
    let on_rows = move |done: u32| {
        rows_tx.lock().unwrap().send(done).ok();
    };
    let canceller = {
        let token = token.clone();
        std::thread::spawn(move || {
            // Cancel once a few rows are done.
            while rows_rx
                .recv_timeout(Duration::from_secs(60))
                .is_ok_and(|d| d < 4)
            {}
            token.cancel();
            Instant::now()
        })
    };
    let control = RenderControl::new(&on_rows).cancelled_by(&token);
    let result = CpuTracer.trace(&compiled, &mut hulls, &view, &control);
    let returned = Instant::now();
    let cancelled_at = canceller.join().unwrap();
    assert!(
        matches!(result, Err(TraceError::Cancelled)),
        "a cancelled render returned {:?}",
        result.map(|r| r.render.width)
    );
    let rows = control.rows_done();
    let latency = returned.saturating_duration_since(cancelled_at);
    println!("cancelled after {rows} of 512 rows; returned {latency:?} after the cancel");
    assert!(
        rows < 256,
        "{rows} of 512 rows were traced after the cancel"
    );
}

#[test]
fn a_drag_keeps_the_undeformed_hull_while_it_provably_encloses_the_shape() {
    use crate::hull::HullBvh;
    use crate::hull::tests::{Rng, surface_points};
    let mut scene = Scene::default_scene();
    scene.deformers.clear(); // the deformed hull is then the undeformed one, to check directly
    scene.render.width = 24;
    scene.render.height = 24;
    let curve = CurveOptions {
        subdivision_px: 0.0,
        ..CurveOptions::default()
    };
    let mut hulls = HullStages::new(curve);
    hulls.set_reuse_enclosing(true);
    let view = Viewport::of_scene(&scene, nlst());
    frame_after(&scene, &mut hulls, &view);
    let first = hulls
        .curved(&CompiledScene::new(&scene, &[]).unwrap(), &view)
        .unwrap()
        .0;
    let mut rng = Rng(0x2545_f491_4f6c_dd1d);
    let mut hits = Vec::new();
    // Small steps of a drag: the belly moves 1 mm a frame; the hull is kept while it encloses.
    let mut kept = 0;
    for step in 1..=40 {
        let belly = scene
            .brushes
            .iter_mut()
            .find(|b| b.name == "belly")
            .unwrap();
        belly.transform.translation.y -= 0.001;
        let compiled = CompiledScene::new(&scene, &[]).unwrap();
        let (hull, _) = hulls.curved(&compiled, &view).unwrap();
        if hulls.builds().undeformed > 1 {
            break;
        }
        kept = step;
        assert!(
            Arc::ptr_eq(&hull, &first),
            "step {step}: a kept hull is the same hull"
        );
        let bvh = HullBvh::build(&hull);
        for p in surface_points(&compiled.program, 60, &mut rng) {
            assert!(
                bvh.contains(p, &mut hits),
                "step {step}: {p} of the new surface is outside the kept hull"
            );
        }
    }
    assert!(kept >= 3, "the hull was kept for {kept} steps only");
    assert!(
        kept < 40,
        "the hull was kept after moving 4 cm: the slack must run out"
    );
    assert_eq!(hulls.reuses(), kept as u32);
    // The rebuilt hull serves the field it was built for, so reuse starts over: one more step
    // is kept, and turning reuse off then rebuilds for the current field, as a fresh render does.
    let rebuilt = hulls.builds().undeformed;
    let belly = scene
        .brushes
        .iter_mut()
        .find(|b| b.name == "belly")
        .unwrap();
    belly.transform.translation.y -= 0.001;
    let compiled = CompiledScene::new(&scene, &[]).unwrap();
    hulls.curved(&compiled, &view).unwrap();
    assert_eq!(hulls.builds().undeformed, rebuilt, "kept after the rebuild");
    hulls.set_reuse_enclosing(false);
    hulls.curved(&compiled, &view).unwrap();
    assert_eq!(
        hulls.builds().undeformed,
        rebuilt + 1,
        "rebuilt once reuse is off"
    );
}

#[test]
fn a_cancelled_hull_build_stops_early_and_caches_nothing() {
    let mut scene = twisted_creature(16);
    // A fine hull: its build dominates the frame.
    scene.render.hull_resolution = Some(160);
    let compiled = CompiledScene::new(&scene, &[]).unwrap();
    let view = Viewport::of_scene(&scene, nlst());
    let mut hulls = HullStages::new(CurveOptions::for_scene(&scene));
    // Cancelled while the grid is sampled: after its third question.
    let asked = std::sync::atomic::AtomicU32::new(0);
    let cancel_mid_build = || asked.fetch_add(1, std::sync::atomic::Ordering::Relaxed) >= 3;
    let started = Instant::now();
    let result = hulls.curved_cancellable(&compiled, &view, &cancel_mid_build);
    let cancelled_in = started.elapsed();
    assert!(
        matches!(result, Err(crate::hull::HullError::Cancelled)),
        "{result:?}"
    );
    assert_eq!(
        hulls.builds(),
        HullBuilds::default(),
        "nothing was built or cached"
    );
    let started = Instant::now();
    hulls.curved(&compiled, &view).unwrap();
    let built_in = started.elapsed();
    assert_eq!(hulls.builds().undeformed, 1);
    assert!(
        cancelled_in * 4 < built_in,
        "the cancelled build took {cancelled_in:?}, a full one {built_in:?}"
    );
    // Through the tracer, a cancelled frame's hull error is a cancellation.
    let mut fresh = HullStages::new(CurveOptions::for_scene(&scene));
    let token = CancelToken::new();
    token.cancel();
    let control = RenderControl::silent().cancelled_by(&token);
    let result = CpuTracer.trace(&compiled, &mut fresh, &view, &control);
    assert!(matches!(result, Err(TraceError::Cancelled)), "{result:?}");
}

/// Polls `hulls.curved_in_background` until it serves a hull, at most `limit`.
fn poll_until_ready(
    hulls: &mut HullStages,
    compiled: &CompiledScene,
    view: &Viewport,
    limit: Duration,
) -> Arc<crate::hull::HullMesh> {
    let started = Instant::now();
    loop {
        if let Some((hull, _)) = hulls.curved_in_background(compiled, view).unwrap() {
            return hull;
        }
        assert!(
            started.elapsed() < limit,
            "no background hull after {limit:?}"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn same_hull(a: &crate::hull::HullMesh, b: &crate::hull::HullMesh) -> bool {
    a.triangles == b.triangles && a.undeformed == b.undeformed && a.deformed == b.deformed
}

#[test]
fn a_background_build_answers_at_once_and_serves_a_later_frame() {
    let scene = twisted_creature(24);
    let compiled = CompiledScene::new(&scene, &[]).unwrap();
    let view = Viewport::of_scene(&scene, nlst());
    let mut hulls = HullStages::new(CurveOptions::default());
    assert!(
        hulls
            .curved_in_background(&compiled, &view)
            .unwrap()
            .is_none()
    );
    assert!(hulls.building_in_background());
    assert_eq!(
        hulls.builds().undeformed,
        0,
        "the caller's thread built a hull"
    );
    let hull = poll_until_ready(&mut hulls, &compiled, &view, Duration::from_secs(120));
    assert!(!hulls.building_in_background());
    let builds = hulls.builds();
    assert_eq!((builds.undeformed, builds.in_background), (1, 1));
    // The same hull a build on the calling thread makes; a second ask is served from the cache.
    let mut here = HullStages::new(CurveOptions::default());
    let (expected, _) = here.curved(&compiled, &view).unwrap();
    assert!(same_hull(&hull, &expected));
    let (again, _) = hulls
        .curved_in_background(&compiled, &view)
        .unwrap()
        .unwrap();
    assert!(Arc::ptr_eq(&hull, &again));
    assert_eq!(hulls.builds().undeformed, 1);
}

#[test]
fn a_newer_field_replaces_an_older_background_build() {
    let mut scene = twisted_creature(24);
    let view = Viewport::of_scene(&scene, nlst());
    let mut hulls = HullStages::new(CurveOptions::default());
    let old = CompiledScene::new(&scene, &[]).unwrap();
    assert!(hulls.curved_in_background(&old, &view).unwrap().is_none());
    scene.brushes[1].transform.translation.y += 0.4;
    let new = CompiledScene::new(&scene, &[]).unwrap();
    let hull = poll_until_ready(&mut hulls, &new, &view, Duration::from_secs(120));
    assert_eq!(
        hulls.builds().in_background,
        1,
        "only the newer field's build was installed"
    );
    let (expected, _) = HullStages::new(CurveOptions::default())
        .curved(&new, &view)
        .unwrap();
    assert!(same_hull(&hull, &expected), "the hull is the newer field's");
}

#[test]
fn a_drag_past_what_the_kept_hull_encloses_rebuilds_in_the_background() {
    let mut scene = Scene::default_scene();
    scene.deformers.clear(); // reuse is proven for the undeformed field; a skin needs weights
    scene.render.width = 24;
    scene.render.height = 24;
    let view = Viewport::of_scene(&scene, nlst());
    let mut hulls = HullStages::new(CurveOptions::default());
    hulls.set_reuse_enclosing(true);
    let first = poll_until_ready(
        &mut hulls,
        &CompiledScene::new(&scene, &[]).unwrap(),
        &view,
        Duration::from_secs(120),
    );
    let belly = |s: &mut Scene| {
        s.brushes
            .iter_mut()
            .find(|b| b.name == "belly")
            .expect("the creature has a belly")
            .transform
            .translation
            .y -= 0.001
    };
    // A small step is served at once by the kept hull.
    belly(&mut scene);
    let small = CompiledScene::new(&scene, &[]).unwrap();
    let kept = hulls.curved_in_background(&small, &view).unwrap();
    assert!(kept.is_some_and(|(h, _)| Arc::ptr_eq(&h, &first)));
    assert_eq!(hulls.reuses(), 1);
    // A long jump is not: a rebuild starts in the background and the frame waits for it.
    for _ in 0..200 {
        belly(&mut scene);
    }
    let far = CompiledScene::new(&scene, &[]).unwrap();
    assert!(hulls.curved_in_background(&far, &view).unwrap().is_none());
    assert!(hulls.building_in_background());
    let rebuilt = poll_until_ready(&mut hulls, &far, &view, Duration::from_secs(120));
    assert!(!Arc::ptr_eq(&rebuilt, &first));
    assert_eq!(hulls.builds().in_background, 2);
}
