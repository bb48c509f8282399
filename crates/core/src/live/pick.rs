//! The surface under one pixel of a view, found by the very trace that draws that pixel: plain
//! sphere tracing for an undeformed view, the curved ray through the deformed hull for the
//! curved-ray methods. An editor selects with it (the undeformed point says whose field decides
//! the surface there) and places its 3D cursor on the deformed point.

use super::compiled::CompiledScene;
use super::hulls::HullStages;
use super::tracer::TraceError;
use super::viewport::Viewport;
use crate::hull::{Cancelled, HullBvh};
use crate::image::Termination;
use crate::trace::method::Method;
use crate::trace::nlst::{CurveField, CurveMethod, CurvedRays, NlstSettings, PixelScratch};
use crate::trace::render::trace_pixel;
use crate::trace::sphere::TraceLimits;
use glam::Vec3;

/// Where a pixel's ray meets the drawn surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePick {
    /// Distance along the pixel's straight (deformed-space) ray.
    pub t: f32,
    /// The hit in deformed (world) space, on the straight ray.
    pub point: Vec3,
    /// The hit in undeformed space: where the curved ray met S. `None` when the surface there
    /// is a deformed-space edit outside the hull (no undeformed brush decides it).
    pub undeformed: Option<Vec3>,
}

/// The surface under pixel `(i, j)` of `view` (in the view's full-resolution pixels, whatever its
/// quality), or `None` where the pixel shows the background.
///
/// An undeformed view is sphere-traced along the straight ray; every other method is picked by
/// the curved ray of `nlst` (the view's own settings for `naive`, `small-step` and `nlst`, the
/// defaults for the rest) through the deformed hull of `hulls`, built here if it is not cached:
/// a caller that must not wait calls this off its UI thread. `cancelled` is asked while a hull
/// is built.
pub fn pick_on_cpu(
    scene: &CompiledScene,
    hulls: &mut HullStages,
    view: &Viewport,
    (i, j): (u32, u32),
    cancelled: Cancelled<'_>,
) -> Result<Option<SurfacePick>, TraceError> {
    let (width, height) = (view.width.max(1), view.height.max(1));
    let (i, j) = (i.min(width - 1), j.min(height - 1));
    let rays = view.camera.rays(width, height);
    let settings = &scene.scene.render;
    let origin = rays.origin();
    let dir = rays.direction(i, j);
    let program = &scene.program;
    let curve_method = match view.method {
        Method::Undeformed => {
            let limits = TraceLimits {
                lipschitz: program.lipschitz,
                hit_per_distance: settings.hit_threshold * rays.pixel_angle(),
                max_iterations: settings.max_iterations,
            };
            let mut eval = program.evaluator::<1>();
            let hit = trace_pixel(
                program,
                &mut eval,
                origin,
                dir,
                settings.max_distance,
                &limits,
            )
            .filter(|r| r.termination == Termination::Hit);
            return Ok(hit.map(|r| {
                let point = origin + dir * r.t;
                SurfacePick {
                    t: r.t,
                    point,
                    undeformed: Some(point),
                }
            }));
        }
        Method::Naive => CurveMethod::Naive {
            step_scale: 1.0,
            newton_start: true,
        },
        Method::SmallStep { step_scale } => CurveMethod::Naive {
            step_scale,
            newton_start: true,
        },
        Method::Nlst(settings) => CurveMethod::Nlst(settings),
        Method::Volume(_) | Method::Mesh { .. } | Method::GroundTruth => {
            CurveMethod::Nlst(NlstSettings::default())
        }
    };
    let full = Viewport {
        quality: super::Quality::FULL,
        ..*view
    };
    let (hull, _) = hulls
        .curved_cancellable(scene, &full, cancelled)
        .map_err(crate::trace::method::hull_error)?;
    let bvh = HullBvh::build(&hull);
    let edits = scene.edits.as_ref();
    let curved = CurvedRays::new(
        program,
        edits,
        &scene.stack,
        (&hull, &bvh),
        curve_method,
        &rays,
        settings,
    );
    let mut base = program.evaluator::<1>();
    let mut edits_eval = edits.map(|p| p.evaluator::<1>());
    let mut field = CurveField {
        base: &mut base,
        edits: edits_eval.as_mut(),
        edits_lipschitz: edits.map_or(0.0, |p| p.lipschitz),
    };
    let mut gap_eval = edits.map(crate::trace::nlst::gap_evaluator);
    let traced = curved.trace(
        &mut field,
        gap_eval.as_mut(),
        &mut PixelScratch::default(),
        dir,
    );
    Ok(traced.found.map(|r| SurfacePick {
        t: r.t,
        point: origin + dir * r.t,
        undeformed: (!traced.on_edit).then_some(r.x_hat),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deform::{Deform, Deformer};
    use crate::live::{CpuTracer, Tracer};
    use crate::scene::Scene;
    use crate::trace::RenderControl;
    use crate::trace::method::CurveOptions;

    const SIZE: u32 = 48;

    fn twisted_creature() -> Scene {
        super::super::tests::twisted_creature(SIZE)
    }

    /// Every pixel of the view picked, against the rendered image of the same view.
    fn picks_match_the_render(scene: &Scene, method: Method) {
        let compiled = CompiledScene::new(scene, &[]).unwrap();
        let mut hulls = HullStages::new(CurveOptions::for_scene(scene));
        let view = Viewport::of_scene(scene, method);
        let frame = CpuTracer
            .trace(&compiled, &mut hulls, &view, &RenderControl::silent())
            .unwrap()
            .render;
        let rays = view.camera.rays(SIZE, SIZE);
        let pixel_angle = rays.pixel_angle();
        let mut hits = 0;
        for j in 0..SIZE {
            for i in 0..SIZE {
                let k = (j * SIZE + i) as usize;
                let pick = pick_on_cpu(&compiled, &mut hulls, &view, (i, j), &|| false).unwrap();
                let drawn = frame.termination[k] == Termination::Hit;
                assert_eq!(pick.is_some(), drawn, "pixel ({i}, {j})");
                let Some(pick) = pick else { continue };
                hits += 1;
                assert_eq!(pick.t.to_bits(), frame.depth[k].to_bits(), "({i}, {j})");
                // The undeformed point maps forward onto the deformed one (D, not the traced
                // inverse curve), within a pixel's footprint, and lies on S's surface.
                let x_hat = pick.undeformed.unwrap();
                let footprint = pixel_angle * pick.t;
                let moved = compiled.stack.forward(x_hat);
                assert!(
                    (moved - pick.point).length() < 2.0 * footprint,
                    "({i}, {j}): D(x̂) = {moved}, p = {}",
                    pick.point
                );
                let s = compiled.program.distance(x_hat);
                assert!(s.abs() < 2.0 * footprint, "({i}, {j}): S(x̂) = {s}");
            }
        }
        assert!(hits > 200, "only {hits} pixels hit");
    }

    #[test]
    fn a_pick_of_a_twisted_view_finds_what_its_curved_render_draws() {
        picks_match_the_render(&twisted_creature(), Method::Nlst(NlstSettings::default()));
    }

    #[test]
    fn a_pick_of_an_undeformed_view_finds_what_its_render_draws() {
        let mut scene = twisted_creature();
        scene.deformers.clear();
        picks_match_the_render(&scene, Method::Undeformed);
    }

    #[test]
    fn a_pick_follows_the_curved_ray_where_the_straight_ray_sees_something_else() {
        // Twisted strongly enough that the straight ray, traced through the undeformed field,
        // meets no surface or another one at many pixels.
        let mut scene = twisted_creature();
        if let Deformer::Twist(t) = &mut scene.deformers[0] {
            t.rate = 1.2;
        }
        let compiled = CompiledScene::new(&scene, &[]).unwrap();
        let mut hulls = HullStages::new(CurveOptions::for_scene(&scene));
        let curved = Viewport::of_scene(&scene, Method::Nlst(NlstSettings::default()));
        let straight = Viewport {
            method: Method::Undeformed,
            ..curved
        };
        let mut differ = 0;
        for j in (0..SIZE).step_by(3) {
            for i in (0..SIZE).step_by(3) {
                let bent = pick_on_cpu(&compiled, &mut hulls, &curved, (i, j), &|| false).unwrap();
                let flat =
                    pick_on_cpu(&compiled, &mut hulls, &straight, (i, j), &|| false).unwrap();
                if bent.map(|p| p.t.round()) != flat.map(|p| p.t.round()) {
                    differ += 1;
                }
            }
        }
        assert!(differ > 10, "only {differ} of 256 pixels differ");
    }
}
