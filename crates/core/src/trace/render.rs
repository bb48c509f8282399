//! The parallel image loop of the CPU sphere tracer: one rayon task per row.

use super::control::{RenderControl, STEP_OVERHEAD};
use super::shade::{ShadeScale, background, shade};
use super::sphere::{TraceLimits, sphere_trace};
use crate::camera::Camera;
use crate::image::{Render, Termination};
use crate::ir::Program;
use crate::scene::{Light, RenderSettings, Scene};
use rayon::prelude::*;

/// Everything a render needs: the compiled field and how to look at it.
#[derive(Debug, Clone)]
pub struct RenderJob<'a> {
    /// The compiled field.
    pub program: &'a Program,
    /// The camera.
    pub camera: Camera,
    /// Key light and background.
    pub light: Light,
    /// Image size and tracing limits.
    pub settings: RenderSettings,
}

impl<'a> RenderJob<'a> {
    /// The job that renders `scene` (compiled into `program`) with the scene's own settings.
    pub fn from_scene(scene: &Scene, program: &'a Program) -> Self {
        Self {
            program,
            camera: scene.camera,
            light: scene.light.clone(),
            settings: scene.render.clone(),
        }
    }
}

/// Renders by plain sphere tracing, reporting rows to `control` and skipping the rows left once
/// it is cancelled.
pub fn render(job: &RenderJob<'_>, control: &RenderControl<'_>) -> Render {
    let (w, h) = (job.settings.width, job.settings.height);
    let rays = job.camera.rays(w, h);
    let program = job.program;
    let limits = TraceLimits {
        lipschitz: program.lipschitz,
        hit_per_distance: job.settings.hit_threshold * rays.pixel_angle(),
        max_iterations: job.settings.max_iterations,
    };
    let size = if program.bounds.is_finite() {
        program.bounds.size().length()
    } else {
        10.0
    };
    let scale = ShadeScale {
        size,
        lipschitz: program.lipschitz,
    };
    let mut out = Render::new(w, h);
    let origin = rays.origin();
    control.meter_pixels(u64::from(w) * u64::from(h));
    let mask = control.pixel_mask();
    out.color
        .par_chunks_mut(w as usize)
        .zip(out.depth.par_chunks_mut(w as usize))
        .zip(out.evals.par_chunks_mut(w as usize))
        .zip(out.shading_evals.par_chunks_mut(w as usize))
        .zip(out.termination.par_chunks_mut(w as usize))
        .enumerate()
        .for_each(|(j, ((((color, depth), evals), shading), term))| {
            if control.cancelled() {
                return;
            }
            let mut e1 = program.evaluator::<1>().metered(control, STEP_OVERHEAD);
            let mut e4 = program.evaluator::<4>().metered(control, STEP_OVERHEAD);
            for i in 0..w as usize {
                if control.cancelled() {
                    return;
                }
                if mask.as_ref().is_some_and(|m| !m.traces(i as u32, j as u32)) {
                    continue;
                }
                let dir = rays.direction(i as u32, j as u32);
                let traced = trace_pixel(
                    program,
                    &mut e1,
                    origin,
                    dir,
                    job.settings.max_distance,
                    &limits,
                );
                let Some(r) = traced else {
                    color[i] = background(&job.light, dir);
                    continue;
                };
                evals[i] = r.evals;
                term[i] = r.termination;
                if r.termination != Termination::Hit {
                    color[i] = background(&job.light, dir);
                    continue;
                }
                depth[i] = r.t;
                let p = origin + dir * r.t;
                // Gradient step: a fraction of the pixel footprint, so normals resolve what
                // the pixel can show and no more.
                let footprint = rays.pixel_angle() * r.t;
                let n = e4
                    .gradient(p, (0.5 * footprint).max(1e-5 * size))
                    .normalize_or(-dir);
                let albedo = e1.distance_color(p).1;
                let (c, se) = shade(&mut e1, &job.light, &scale, p, n, albedo, dir);
                color[i] = c;
                shading[i] = se + 5;
            }
            e1.charge_rest();
            e4.charge_rest();
            control.row_done();
        });
    out
}

/// Sphere-traces one pixel's ray `origin + t·dir` through `program` within its bounds and
/// `max_distance`; `None` where the ray misses the bounds. [`render`] runs it for every pixel and
/// [`crate::live::pick`] for the one under a click.
pub(crate) fn trace_pixel(
    program: &Program,
    eval: &mut crate::eval::Evaluator<'_, 1>,
    origin: glam::Vec3,
    dir: glam::Vec3,
    max_distance: f32,
    limits: &TraceLimits,
) -> Option<super::sphere::TraceResult> {
    let (t0, t1) = program
        .bounds
        .ray_interval(origin, dir)
        .map(|(a, b)| (a, b.min(max_distance)))
        .filter(|(a, b)| a <= b)?;
    Some(sphere_trace(eval, origin, dir, t0, t1, limits))
}
