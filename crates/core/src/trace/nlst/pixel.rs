//! One pixel's primary curved trace: the hull intervals along its straight deformed ray, the curve
//! followed through each in turn, and the deformed-space edits sphere-traced in the gaps between
//! them. [`render_curved`](super::render_curved) runs it for every pixel and
//! [`crate::live::pick`] for the one under a click, so a pick sees exactly what the image shows.

use super::curve::{CurveField, CurveRay, newton};
use super::{CurveMethod, NlstResult, NlstSettings, naive_trace, nlst_trace};
use crate::camera::CameraRays;
use crate::deform::Deform;
use crate::eval::Evaluator;
use crate::hull::{HullBvh, HullHit, HullInterval, HullMesh};
use crate::image::Termination;
use crate::ir::Program;
use crate::scene::RenderSettings;
use crate::trace::sphere::{TraceLimits, TraceResult, sphere_trace};
use glam::Vec3;

/// The value standing for "no deformed shape here" in the edits' input: a huge input, not +inf,
/// which smooth joins would turn into inf · 0.
pub(crate) const ABSENT: f32 = 1e30;

/// What every pixel of one curved view shares.
pub(crate) struct CurvedRays<'a> {
    /// The eye.
    origin: Vec3,
    /// The deformer stack.
    deform: &'a (dyn Deform + Sync),
    /// The deformed hull the rays start from, and its BVH.
    hull: &'a HullMesh,
    /// The BVH of `hull`.
    bvh: &'a HullBvh,
    /// The deformed-space edits, if the scene has any.
    edits: Option<&'a Program>,
    /// Limits of the curve traces.
    limits: TraceLimits,
    /// Limits of the edits' straight traces in the gaps.
    gap_limits: TraceLimits,
    /// The curve follower (its Euler threshold already scaled to the scene).
    method: CurveMethod,
    /// Farthest distance along a ray.
    max_distance: f32,
    /// Angle one pixel subtends, for the start error's footprint.
    pixel_angle: f32,
}

/// Scratch space of one thread's pixel traces, kept across pixels.
#[derive(Default)]
pub(crate) struct PixelScratch {
    hits: Vec<HullHit>,
    intervals: Vec<HullInterval>,
    gaps: Vec<(f32, f32)>,
}

/// What one pixel's primary trace found and cost.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PixelTrace {
    /// The hit, if any (on the deformed shape, or on an edit outside the hull).
    pub found: Option<NlstResult>,
    /// Whether `found` lies on a deformed-space edit outside the hull.
    pub on_edit: bool,
    /// Why the pixel's trace stopped.
    pub termination: Termination,
    /// Evaluations of the traced field.
    pub evals: u32,
    /// Evaluations of D and J.
    pub deformer_evals: u64,
    /// The first point of the curve where an interval's trace stopped at a fold-over
    /// (`det J ≤ 0`), if any.
    pub fold_at: Option<Vec3>,
    /// The linearization error of the first interval's start point, in pixels (0 without one).
    pub start_error: f32,
}

impl<'a> CurvedRays<'a> {
    /// The shared part of the pixel traces of `program` deformed by `deform` (joined with the
    /// deformed-space `edits`), started from `hull` and its BVH, through the pixels of `rays`
    /// with the limits of `settings`.
    pub fn new(
        program: &Program,
        edits: Option<&'a Program>,
        deform: &'a (dyn Deform + Sync),
        (hull, bvh): (&'a HullMesh, &'a HullBvh),
        method: CurveMethod,
        rays: &CameraRays,
        settings: &RenderSettings,
    ) -> Self {
        let limits = TraceLimits {
            lipschitz: program.lipschitz,
            hit_per_distance: settings.hit_threshold * rays.pixel_angle(),
            max_iterations: settings.max_iterations,
        };
        let gap_limits = TraceLimits {
            lipschitz: edits.map_or(1.0, |p| p.lipschitz.max(1e-6)),
            ..limits
        };
        // The Euler threshold is relative to the scene, so the integrator behaves alike at any
        // scale; the Runge–Kutta tolerance has its floor.
        let method = match method {
            CurveMethod::Nlst(mut s) => {
                s.euler_below *= program.bounds.size().length();
                s.rk_tolerance = s.rk_tolerance_at(settings.hit_threshold);
                CurveMethod::Nlst(s)
            }
            other => other,
        };
        Self {
            origin: rays.origin(),
            deform,
            hull,
            bvh,
            edits,
            limits,
            gap_limits,
            method,
            max_distance: settings.max_distance,
            pixel_angle: rays.pixel_angle(),
        }
    }

    /// Traces the pixel whose ray leaves the eye along `dir`; `field` and `gap_eval` (the edits
    /// with the shape absent, when there are edits) are the calling thread's evaluators.
    pub fn trace(
        &self,
        field: &mut CurveField<'_, '_>,
        mut gap_eval: Option<&mut Evaluator<'_, 1>>,
        scratch: &mut PixelScratch,
        dir: Vec3,
    ) -> PixelTrace {
        let (origin, deform) = (self.origin, self.deform);
        let mut out = PixelTrace {
            found: None,
            on_edit: false,
            termination: Termination::Miss,
            evals: 0,
            deformer_evals: 0,
            fold_at: None,
            start_error: 0.0,
        };
        let PixelScratch {
            hits,
            intervals,
            gaps,
        } = scratch;
        self.bvh
            .intervals(origin, dir, self.max_distance, hits, intervals);
        // Stretches of the ray outside the hull where the edits may still be hit.
        gaps.clear();
        if let Some((e0, e1)) = self
            .edits
            .and_then(|p| p.bounds.ray_interval(origin, dir))
            .map(|(a, b)| (a, b.min(self.max_distance)))
        {
            edit_gaps(intervals, e0, e1, gaps);
        }
        let mut gap = 0;
        let mut failure = None;
        for (k, iv) in intervals.iter().enumerate() {
            // Gaps before this interval come first along the ray.
            if let Some(hit) = trace_gaps(
                gaps,
                &mut gap,
                iv.start,
                gap_eval.as_deref_mut(),
                &self.gap_limits,
                origin,
                dir,
            ) {
                out.evals += hit.evals;
                if hit.termination == Termination::Hit {
                    out.found = Some(gap_hit(deform, hit, origin, dir));
                    out.on_edit = true;
                    break;
                }
            }
            let start = match iv.entry {
                Some(hit) => hit.undeformed_point(self.hull),
                None => match deform.invert(origin, origin) {
                    Ok(inv) => inv.point,
                    Err(_) => {
                        failure.get_or_insert(Termination::NewtonFailure);
                        continue;
                    }
                },
            };
            let ray = CurveRay {
                origin,
                dir,
                t_start: iv.start,
                t_end: iv.end,
            };
            let r = match self.method {
                CurveMethod::Nlst(settings) => {
                    nlst_trace(field, deform, &ray, start, &self.limits, &settings)
                }
                CurveMethod::Naive {
                    step_scale,
                    newton_start,
                } => naive_trace(
                    field,
                    deform,
                    &ray,
                    start,
                    &self.limits,
                    step_scale,
                    newton_start,
                ),
            };
            if k == 0 {
                // E(p) of the start point actually used (Newton-refined when on).
                let refined = match self.method {
                    CurveMethod::Nlst(NlstSettings {
                        newton_start: true, ..
                    })
                    | CurveMethod::Naive {
                        newton_start: true, ..
                    } if r.sdf_evals > 0 => newton(deform, start, origin + dir * iv.start, 3).0,
                    _ => start,
                };
                let footprint = self.pixel_angle * iv.start.max(1e-6);
                out.start_error =
                    (deform.forward(refined) - (origin + dir * iv.start)).length() / footprint;
            }
            out.evals += r.sdf_evals;
            out.deformer_evals += u64::from(r.deformer_evals);
            if r.fold_over {
                out.fold_at.get_or_insert(r.x_hat);
            }
            out.termination = r.termination;
            if r.termination == Termination::Hit {
                out.found = Some(r);
                break;
            }
            if r.termination.is_failure() {
                failure.get_or_insert(r.termination);
            }
        }
        if out.found.is_none()
            && let Some(hit) = trace_gaps(
                gaps,
                &mut gap,
                f32::INFINITY,
                gap_eval,
                &self.gap_limits,
                origin,
                dir,
            )
        {
            out.evals += hit.evals;
            out.termination = hit.termination;
            if hit.termination == Termination::Hit {
                out.found = Some(gap_hit(deform, hit, origin, dir));
                out.on_edit = true;
            }
        }
        if out.found.is_none()
            && let Some(reason) = failure
        {
            // A later interval's clean miss does not hide an earlier failure.
            out.termination = reason;
        }
        out
    }
}

/// The edits' evaluator for stretches outside the hull, which encloses the deformed shape: the
/// shape's input set to [`ABSENT`].
pub(crate) fn gap_evaluator(edits: &Program) -> Evaluator<'_, 1> {
    let mut e = edits.evaluator::<1>();
    e.set_input([ABSENT], [Vec3::ZERO]);
    e
}

/// The parts of `[e0, e1]` outside every hull interval, in order.
fn edit_gaps(intervals: &[HullInterval], e0: f32, e1: f32, out: &mut Vec<(f32, f32)>) {
    let mut t = e0;
    for iv in intervals {
        if iv.start > t {
            out.push((t, iv.start.min(e1)));
        }
        t = t.max(iv.end);
        if t >= e1 {
            return;
        }
    }
    if t < e1 {
        out.push((t, e1));
    }
}

/// Sphere-traces the edits alone over the gaps that start before `before`, from `*next` on;
/// returns the first hit, or the last miss's cost.
fn trace_gaps(
    gaps: &mut [(f32, f32)],
    next: &mut usize,
    before: f32,
    eval: Option<&mut Evaluator<'_, 1>>,
    limits: &TraceLimits,
    origin: Vec3,
    dir: Vec3,
) -> Option<TraceResult> {
    let eval = eval?;
    let mut cost = 0;
    while *next < gaps.len() && gaps[*next].0 < before {
        let (a, b) = gaps[*next];
        *next += 1;
        if b <= a {
            continue;
        }
        let mut r = sphere_trace(eval, origin, dir, a, b, limits);
        r.evals += cost;
        cost = r.evals;
        if r.termination == Termination::Hit {
            return Some(r);
        }
    }
    (cost > 0).then_some(TraceResult {
        t: before,
        termination: Termination::Miss,
        evals: cost,
    })
}

/// A hit on an edit outside the hull, as a curve-trace result (x̂ = D⁻¹ of the hit by Newton).
fn gap_hit(deform: &dyn Deform, hit: TraceResult, origin: Vec3, dir: Vec3) -> NlstResult {
    let p = origin + dir * hit.t;
    let x_hat = deform.invert(p, p).map_or(p, |inv| inv.point);
    NlstResult {
        t: hit.t,
        x_hat,
        termination: Termination::Hit,
        sdf_evals: 0,
        deformer_evals: 0,
        fold_over: false,
    }
}
