//! The parallel image loop of the curved-ray tracers: hull intervals, tracing, shading.

use super::NlstSettings;
use super::curve::{CurveField, newton, velocity};
use super::pixel::{CurvedRays, PixelScratch, gap_evaluator};
use crate::deform::Deform;
use crate::hull::{HullBvh, HullError, HullMesh, HullSettings, build_hull};
use crate::image::Render;
use crate::ir::Program;
use crate::trace::control::{CountedDeform, STEP_OVERHEAD};
use crate::trace::shade::{ShadeScale, background, shade};
use crate::trace::{RenderControl, RenderJob};
use glam::Vec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

/// Which curve follower traces each hull interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CurveMethod {
    /// The hybrid integrator ([`super::nlst_trace`]).
    Nlst(NlstSettings),
    /// One Euler step per evaluation, scaled by `step_scale` ([`super::naive_trace`]); 1 is `naive`.
    Naive {
        /// Fraction of the safe step taken.
        step_scale: f32,
        /// Refine the start point by Newton as `nlst` does.
        newton_start: bool,
    },
}

/// Totals of a curved render beyond what [`Render`] holds.
#[derive(Debug, Clone, PartialEq)]
pub struct NlstStats {
    /// Triangles of the hull the rays started from.
    pub hull_triangles: u32,
    /// Evaluations of D and J by the primary traces, all pixels.
    pub deformer_evals_total: u64,
    /// Pixels whose traced path met a fold of the deformation (`det J ≤ 0`): the traces that
    /// stopped at a fold-over (counted as fold-over failures) and the hits on folded space
    /// (counted as hits); [`Render::fold`] says which pixels and which deformer.
    pub fold_over_pixels: u32,
    /// Per pixel, the linearization error E(p) = |D(D̃⁻¹(p)) − p| of the first hull entry's start
    /// point (after Newton refinement when that is on), in pixels (the pixel footprint at the
    /// hull entry); 0 where the ray missed the hull.
    pub start_error: Vec<f32>,
}

/// Renders `job.program` deformed by `deform`, joined with the deformed-space `edits`, by tracing
/// curved rays from the intervals of `hull` (whose `deformed` positions must be set).
///
/// Inside hull intervals the traced value joins the edits onto S(x̂); outside them the shape is
/// absent and the edits alone are sphere-traced along the straight ray. That is exact when the
/// hull lies far enough out that no smooth union of an edit with the shape reaches past it —
/// [`crate::trace::method::render_scene`] builds such a hull.
///
/// Each pixel traces its hull intervals in order; the first hit wins. A ray that starts inside
/// the hull starts at `deform.invert(origin, origin)` and skips that interval if Newton fails.
/// Shading uses the deformed-space normal `normalize(J⁻ᵀ ∇S(x̂))` (by central differences of the
/// combined field in deformed space when there are edits), the albedo at the hit, and the same
/// lights as the undeformed renderer, its soft shadows and occlusion marching the deformed field
/// through D⁻¹ (see `DeformedShadingField`).
pub fn render_curved(
    job: &RenderJob<'_>,
    edits: Option<&Program>,
    deform: &(dyn Deform + Sync),
    hull: &HullMesh,
    method: CurveMethod,
    control: &RenderControl<'_>,
) -> (Render, NlstStats) {
    let program = job.program;
    let bvh = HullBvh::build(hull);
    let (w, h) = (job.settings.width, job.settings.height);
    let rays = job.camera.rays(w, h);
    let size = program.bounds.size().length();
    let scale = ShadeScale {
        size,
        lipschitz: program.lipschitz.max(edits.map_or(0.0, |p| p.lipschitz)),
    };
    let light = job.light.clone();
    let mut out = Render::new(w, h);
    let mut start_error = vec![0.0f32; (w * h) as usize];
    let deformer_total = AtomicU64::new(0);
    let folds = AtomicU32::new(0);
    let origin = rays.origin();
    control.meter_pixels(u64::from(w) * u64::from(h));
    let mask = control.pixel_mask();
    let deform_cost = deform.eval_cost();
    let curved = CurvedRays::new(
        program,
        edits,
        deform,
        (hull, &bvh),
        method,
        &rays,
        &job.settings,
    );
    out.color
        .par_chunks_mut(w as usize)
        .zip(out.depth.par_chunks_mut(w as usize))
        .zip(out.evals.par_chunks_mut(w as usize))
        .zip(out.shading_evals.par_chunks_mut(w as usize))
        .zip(out.termination.par_chunks_mut(w as usize))
        .zip(out.fold.par_chunks_mut(w as usize))
        .zip(start_error.par_chunks_mut(w as usize))
        .enumerate()
        .for_each(
            |(j, ((((((color, depth), evals), shading), term), fold), err))| {
                if control.cancelled() {
                    return;
                }
                // A step along a curve evaluates S and D once each (D for the velocity), so the
                // field's runs are charged D's cost as well.
                let per_step = STEP_OVERHEAD + deform_cost;
                let mut e1 = program.evaluator::<1>().metered(control, per_step);
                let mut e4 = program.evaluator::<4>().metered(control, STEP_OVERHEAD);
                let mut edits_eval = edits.map(|p| p.evaluator::<1>().metered(control, per_step));
                let mut field = CurveField {
                    base: &mut e1,
                    edits: edits_eval.as_mut(),
                    edits_lipschitz: edits.map_or(0.0, |p| p.lipschitz),
                };
                let mut gap_eval = edits.map(|p| gap_evaluator(p).metered(control, STEP_OVERHEAD));
                let mut scratch = PixelScratch::default();
                let mut row_deformer = 0u64;
                // Shading's Newton inverses take several D for each S: counted, and charged
                // after each pixel.
                let shading_deform = CountedDeform::new(deform);
                let mut shading_charged = 0;
                for i in 0..w as usize {
                    let shading_work = shading_deform.work();
                    if !control.charge(shading_work - shading_charged) {
                        return;
                    }
                    shading_charged = shading_work;
                    if mask.as_ref().is_some_and(|m| !m.traces(i as u32, j as u32)) {
                        continue;
                    }
                    let dir = rays.direction(i as u32, j as u32);
                    let traced = curved.trace(&mut field, gap_eval.as_mut(), &mut scratch, dir);
                    evals[i] += traced.evals;
                    row_deformer += traced.deformer_evals;
                    term[i] = traced.termination;
                    err[i] = traced.start_error;
                    let mut fold_at = traced.fold_at;
                    let found = traced.found;
                    let e = found.map(|r| {
                        row_deformer += 1;
                        deform.eval(r.x_hat)
                    });
                    if let (Some(r), Some(e)) = (found, e)
                        && e.is_fold_over()
                    {
                        // The hit lies in folded space: the J evaluated for its normal says so.
                        fold_at.get_or_insert(r.x_hat);
                    }
                    if let Some(at) = fold_at {
                        row_deformer += 1;
                        fold[i] = Some(deform.fold_layer(at) as u32);
                        folds.fetch_add(1, Ordering::Relaxed);
                    }
                    let (Some(r), Some(e)) = (found, e) else {
                        color[i] = background(&light, dir);
                        continue;
                    };
                    depth[i] = r.t;
                    let p = origin + dir * r.t;
                    let footprint = rays.pixel_angle() * r.t;
                    let step = (0.5 * footprint).max(1e-5 * size);
                    let n = if field.edits.is_some() {
                        edited_normal(&mut field, deform, r.x_hat, p, step, &mut row_deformer)
                    } else {
                        let g = e4.gradient(r.x_hat, step);
                        e.jacobian.inverse().transpose() * g
                    }
                    .normalize_or(-dir);
                    let albedo = field.value_color(r.x_hat, p).1;
                    let mut shading_field = DeformedShadingField {
                        field: &mut field,
                        deform: &shading_deform,
                        guess: r.x_hat,
                        last: f32::MAX,
                        hull: Some((hull, &bvh)),
                    };
                    let (c, se) = shade(&mut shading_field, &light, &scale, p, n, albedo, dir);
                    color[i] = c;
                    shading[i] = se + 5;
                }
                deformer_total.fetch_add(row_deformer, Ordering::Relaxed);
                control.charge(shading_deform.work() - shading_charged);
                field.base.charge_rest();
                if let Some(e) = field.edits.as_mut() {
                    e.charge_rest();
                }
                if let Some(e) = gap_eval.as_mut() {
                    e.charge_rest();
                }
                e4.charge_rest();
                control.row_done();
            },
        );
    let stats = NlstStats {
        hull_triangles: hull.triangle_count() as u32,
        deformer_evals_total: deformer_total.into_inner(),
        fold_over_pixels: folds.into_inner(),
        start_error,
    };
    (out, stats)
}

/// The largest singular value of `m`, by power iteration on mᵀm (eight steps: shading needs a
/// few digits, and the identity gives exactly 1).
fn spectral_norm(m: glam::Mat3) -> f32 {
    let mtm = m.transpose() * m;
    let mut v = Vec3::ONE.normalize();
    for _ in 0..8 {
        v = (mtm * v).normalize_or(Vec3::X);
    }
    (m * v).length()
}

/// The deformed field as shading samples it: at a deformed point p, x̂ = D⁻¹(p) by Newton
/// continued from the previous sample (shadow and occlusion samples move a little at a time),
/// and the value `S(x̂) / ‖J⁻¹‖₂` (the largest singular value), a local bound on the deformed-space distance (moving δ in
/// deformed space moves x̂ by at most ‖J⁻¹‖·δ), joined with the edits when there are any.
/// Where Newton fails the last good value is kept (none yet: unoccluded). Shadows and occlusion are approximations
/// in any renderer; this one errs towards lighter shadows where the local bound is loose.
struct DeformedShadingField<'f, 'a, 'p> {
    field: &'f mut CurveField<'a, 'p>,
    deform: &'f dyn Deform,
    guess: Vec3,
    last: f32,
    /// The deformed hull and its BVH: shadow rays are followed only inside it, where the shape is.
    hull: Option<(&'f HullMesh, &'f HullBvh)>,
}

impl crate::trace::shade::ShadingField for DeformedShadingField<'_, '_, '_> {
    fn distance(&mut self, p: Vec3) -> f32 {
        let tolerance = 1e-3 * (1.0 + p.length());
        // Newton from the previous sample, else from p itself (as the ground truth does).
        let solve = |guess: Vec3| {
            let (x, _) = newton(self.deform, guess, p, 6);
            let e = self.deform.eval(x);
            ((e.position - p).length() <= tolerance && !e.is_fold_over()).then_some((x, e))
        };
        let Some((x, e)) = solve(self.guess).or_else(|| solve(p)) else {
            return self.last;
        };
        self.guess = x;
        let stretch = spectral_norm(e.jacobian.inverse());
        let s = self.field.base.distance(x) / stretch.max(1e-6);
        let value = match self.field.edits.as_deref_mut() {
            None => s,
            Some(edits) => {
                edits.set_input([s], [Vec3::ZERO]);
                edits.distance(p)
            }
        };
        self.last = value;
        value
    }

    /// Follows the shadow ray's curved image through undeformed space inside each interval of the
    /// deformed hull, as the primary rays do, starting at the interval's interpolated undeformed
    /// entry point (or at x̂ of the ray's start by a short Newton hop when it starts inside), so no
    /// global inverse of D is needed and empty space outside the hull — where a skin's blend of
    /// transforms can fold over and show ghosts — is skipped. The undeformed safe distance S/L
    /// converts to deformed length by dt/dσ = 1/|v|. With edits, or without a hull, it marches
    /// the straight ray through Newton inverses instead.
    fn march_shadow(
        &mut self,
        scale: &ShadeScale,
        p: Vec3,
        to_light: Vec3,
        t_start: f32,
        visit: &mut dyn FnMut(f32, f32) -> Option<f32>,
    ) -> u32 {
        let Some((hull, bvh)) = self.hull.filter(|_| self.field.edits.is_none()) else {
            let mut t = t_start;
            let mut evals = 0;
            loop {
                let d = crate::trace::shade::ShadingField::distance(self, p + to_light * t)
                    / scale.lipschitz;
                evals += 1;
                match visit(t, d) {
                    Some(step) => t += step,
                    None => return evals,
                }
            }
        };
        let origin = p + to_light * t_start;
        let (mut hits, mut intervals) = (Vec::new(), Vec::new());
        bvh.intervals(
            origin,
            to_light,
            4.0 * scale.size,
            &mut hits,
            &mut intervals,
        );
        let mut evals = 0;
        for iv in &intervals {
            let mut x = match iv.entry {
                Some(hit) => hit.undeformed_point(hull),
                None => newton(self.deform, self.guess, origin + to_light * iv.start, 6).0,
            };
            let mut t = iv.start;
            while t < iv.end {
                let Some((u, dt)) = velocity(self.deform, x, to_light) else {
                    return evals;
                };
                let d_hat = self.field.base.distance(x) / scale.lipschitz;
                evals += 1;
                let Some(step) = visit(t + t_start, d_hat * dt) else {
                    return evals;
                };
                // Advance the deformed distance `step`: σ = step / (dt/dσ), by the midpoint rule.
                let sigma = step / dt;
                let Some((um, dtm)) = velocity(self.deform, x + u * (0.5 * sigma), to_light) else {
                    return evals;
                };
                x += um * sigma;
                t += dtm * sigma;
            }
        }
        evals
    }
}

/// Shades a hit of the field of `base` deformed by `deform` at deformed `p` (undeformed `x_hat`)
/// with the same lights, soft shadows and occlusion as the curved tracers, so every method that
/// draws a deformed shape shades it alike (their images are then comparable pixel by pixel).
#[allow(clippy::too_many_arguments)]
pub(crate) fn shade_deformed(
    base: &mut crate::eval::Evaluator<'_, 1>,
    deform: &dyn Deform,
    light: &crate::scene::Light,
    scale: &ShadeScale,
    x_hat: Vec3,
    p: Vec3,
    n: Vec3,
    albedo: Vec3,
    dir: Vec3,
) -> (Vec3, u32) {
    let mut field = CurveField {
        base,
        edits: None,
        edits_lipschitz: 0.0,
    };
    let mut shading_field = DeformedShadingField {
        field: &mut field,
        deform,
        guess: x_hat,
        last: f32::MAX,
        hull: None,
    };
    shade(&mut shading_field, light, scale, p, n, albedo, dir)
}

/// Gradient of the combined field in deformed space by central differences on a tetrahedron,
/// each sample's undeformed point found by Newton from the hit's.
fn edited_normal(
    field: &mut CurveField<'_, '_>,
    deform: &dyn Deform,
    x_hat: Vec3,
    p: Vec3,
    h: f32,
    deformer_evals: &mut u64,
) -> Vec3 {
    const TETRAHEDRON: [Vec3; 4] = [
        Vec3::new(1.0, -1.0, -1.0),
        Vec3::new(-1.0, -1.0, 1.0),
        Vec3::new(-1.0, 1.0, -1.0),
        Vec3::new(1.0, 1.0, 1.0),
    ];
    let mut g = Vec3::ZERO;
    for e in TETRAHEDRON {
        let q = p + e * h;
        let mut x = x_hat;
        for _ in 0..4 {
            let ev = deform.eval(x);
            *deformer_evals += 1;
            let step = ev.jacobian.inverse() * (ev.position - q);
            if !step.is_finite() {
                break;
            }
            x -= step;
        }
        g += e * field.value(x, q);
    }
    g / (4.0 * h)
}

/// Renders with [`render_curved`] and [`CurveMethod::Nlst`], building the (unsubdivided) hull of
/// `job.program` with `hull_settings` and deforming it first.
pub fn render_nlst(
    job: &RenderJob<'_>,
    deform: &(dyn Deform + Sync),
    hull_settings: &HullSettings,
    settings: &NlstSettings,
    control: &RenderControl<'_>,
) -> Result<(Render, NlstStats), HullError> {
    let mut hull = build_hull(job.program, hull_settings)?;
    hull.deform(deform);
    Ok(render_curved(
        job,
        None,
        deform,
        &hull,
        CurveMethod::Nlst(*settings),
        control,
    ))
}
