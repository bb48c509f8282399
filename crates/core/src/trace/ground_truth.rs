//! The slow, independent reference every tracer of deformed shapes is checked against.
//!
//! [`ground_truth_depth`] works for any deformation `D`: it marches the straight deformed camera
//! ray `x(t) = o + t ω` in small fixed steps, maps every sample back to undeformed space with an
//! inverse of `D` continued from the previous sample, evaluates the authored field `S` there, and
//! bisects the first sign change. [`ground_truth_twist_depth`] is the faster exact variant for
//! Barr's twist: sphere tracing of `S ∘ D⁻¹` with the closed-form inverse and a step divided by a
//! Lipschitz bound of the composition.
//!
//! Neither uses the hull, the BVH or the non-linear ray equations, so they can judge the tracers
//! that do. Hits are shaded like the tracers shade them (normal `normalize(J⁻ᵀ ∇S(x̂))`, albedo
//! `S`'s colour at `x̂`) but without shadows or ambient occlusion, so images compare pixel by pixel.
//!
//! # Where rays start and stop
//!
//! Rays are traced only where they cross the *deformed region*, a box computed by
//! [`deformed_region`] that provably holds the deformed surface `D({S = 0})`:
//!
//! * the undeformed surface lies in `B`, the program's bounds grown by a margin;
//! * `D` is continuous and, where `det J > 0` (no fold-over), open on the inside of `B` (inverse
//!   function theorem), so every boundary point of `D(B)` is the image of a boundary point of `B`:
//!   `D(B)` lies in the box of `D(∂B)`;
//! * `∂B` (six faces) is sampled on a square grid of spacing `s`; every face point is within
//!   `s/√2` of a sample, and `D` moves it at most `‖J‖ · s/√2` from that sample's image, with `‖J‖`
//!   bounded by the largest Frobenius norm of `J` seen at the samples (times a safety factor 2 for
//!   variation between samples). The box of the sampled images grown by that, plus the margin, is
//!   the region.
//!
//! Forward-mapped corners alone would not do: a twisted box bulges past the box of its corners.
//! For an unbounded program (a plane brush), rays run from the eye to `max_distance`.
//!
//! # Error bound of the marching reference
//!
//! A crossing of the surface is found when two consecutive samples, `Δt` apart along the ray, have
//! opposite signs of `S(D⁻¹(x))`. So a surface feature thinner than `Δt` along the ray (a grazing
//! silhouette, a sliver) can be missed entirely, and of several crossings within one step only the
//! first sign change is seen. Once bracketed, the depth after bisection is exact to the bisection
//! tolerance (`relative_tolerance` × scene size) plus the effect of the inverse's residual
//! (`NewtonOptions::default().tolerance` relative, about `1e-5`; zero up to rounding for the closed
//! forms). Where `D` is not injective, the preimage found is the one continued along the ray from
//! the start sample.

use super::shade::{ShadeScale, background};
use crate::bounds::Aabb;
use crate::camera::CameraRays;
use crate::deform::{Deform, Twist};
use crate::eval::Evaluator;
use crate::image::{Render, Termination};
use crate::scene::Light;
use crate::trace::RenderJob;
use glam::{Mat3, Vec3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// An inverse of the deformation: `inverse(x, guess)` returns an undeformed `x̂` with
/// `D(x̂) = x`, preferably the one nearest `guess` (the previous sample's), or `None` if it found
/// none.
pub type InverseFn<'a> = dyn Fn(Vec3, Vec3) -> Option<Vec3> + Sync + 'a;

/// Settings of the ground-truth references.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundTruthSettings {
    /// March step `Δt` as a fraction of the scene size (the diagonal of the program's bounds).
    pub relative_step: f32,
    /// Bisection (and sphere-trace stopping) tolerance on `t`, as a fraction of the scene size.
    pub relative_tolerance: f32,
    /// Margin around the program's bounds and the deformed region, as a fraction of the scene size.
    pub relative_margin: f32,
    /// Samples along each edge of each face of the bounds when sizing the deformed region.
    pub face_samples: u32,
    /// Step budget of [`ground_truth_twist_depth`] per ray.
    pub max_steps: u32,
}

impl Default for GroundTruthSettings {
    fn default() -> Self {
        Self {
            relative_step: 1e-3,
            relative_tolerance: 1e-6,
            relative_margin: 0.02,
            face_samples: 32,
            max_steps: 200_000,
        }
    }
}

/// A ground-truth render with the undeformed hit points it found.
#[derive(Debug, Clone)]
pub struct GroundTruth {
    /// Colour, depth, termination (hit or miss) and cost per pixel. `evals` counts field
    /// evaluations of the march and bisection (or sphere trace); each also inverts `D` once.
    pub render: Render,
    /// The undeformed point `x̂` of each pixel's hit (`D(x̂)` is the hit on the ray); `None` for
    /// misses.
    pub undeformed: Vec<Option<Vec3>>,
    /// Samples where the inverse found no preimage (their sign test was skipped).
    pub inverse_failures: u64,
}

/// The inverse of a general deformation by damped Newton ([`Deform::invert`]) from the guess,
/// retried from `x` itself if that fails.
pub fn newton_inverse<'a>(
    deform: &'a (dyn Deform + Sync),
) -> impl Fn(Vec3, Vec3) -> Option<Vec3> + Sync + 'a {
    move |x, guess| {
        deform
            .invert(x, guess)
            .or_else(|_| deform.invert(x, x))
            .ok()
            .map(|i| i.point)
    }
}

/// A length typical of the program's scene: its bounds' diagonal, or 10 for unbounded scenes
/// (as the sphere tracer's shading uses).
fn scene_size(bounds: &Aabb) -> f32 {
    if bounds.is_finite() {
        bounds.size().length()
    } else {
        10.0
    }
}

/// A box that holds `D(bounds)`: the box of `D` at a grid of `samples × samples` points on each
/// face of `bounds`, grown by twice the largest Frobenius norm of `J` seen times the grid's
/// covering radius, plus `margin`. The argument for why this holds the deformed shape is in the
/// [module documentation](self). Returns [`Aabb::everything`] for unbounded `bounds`.
pub fn deformed_region(
    bounds: &Aabb,
    deform: &(dyn Deform + Sync),
    samples: u32,
    margin: f32,
) -> Aabb {
    if !bounds.is_finite() {
        return Aabb::everything();
    }
    let n = samples.max(1);
    let size = bounds.size();
    let mut region = Aabb::empty();
    let mut jacobian_norm: f32 = 0.0;
    let mut covering: f32 = 0.0;
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let (su, sv) = (size[u] / n as f32, size[v] / n as f32);
        covering = covering.max(0.5 * su.hypot(sv));
        for side in [bounds.min[axis], bounds.max[axis]] {
            for a in 0..=n {
                for b in 0..=n {
                    let mut p = Vec3::ZERO;
                    p[axis] = side;
                    p[u] = bounds.min[u] + su * a as f32;
                    p[v] = bounds.min[v] + sv * b as f32;
                    let e = deform.eval(p);
                    region = region.union(&Aabb::new(e.position, e.position));
                    let j = e.jacobian;
                    let frobenius = (j.x_axis.length_squared()
                        + j.y_axis.length_squared()
                        + j.z_axis.length_squared())
                    .sqrt();
                    jacobian_norm = jacobian_norm.max(frobenius);
                }
            }
        }
    }
    region.expand(2.0 * jacobian_norm * covering + margin)
}

/// Per-render constants shared by the pixel routines.
struct Context<'a> {
    job: &'a RenderJob<'a>,
    deform: &'a (dyn Deform + Sync),
    rays: CameraRays,
    /// The job's light with shadows and ambient occlusion off.
    light: Light,
    scale: ShadeScale,
    size: f32,
    region: Aabb,
}

impl<'a> Context<'a> {
    fn new(
        job: &'a RenderJob<'a>,
        deform: &'a (dyn Deform + Sync),
        settings: &GroundTruthSettings,
    ) -> Self {
        let program = job.program;
        let size = scene_size(&program.bounds);
        let margin = settings.relative_margin * size;
        let region = deformed_region(
            &program.bounds.expand(margin),
            deform,
            settings.face_samples,
            margin,
        );
        let light = job.light.clone();
        Self {
            job,
            deform,
            rays: job.camera.rays(job.settings.width, job.settings.height),
            light,
            scale: ShadeScale {
                size,
                lipschitz: program.lipschitz,
            },
            size,
            region,
        }
    }

    /// The stretch of the ray `origin + t dir` to trace: inside the deformed region, in
    /// `[0, max_distance]`.
    fn interval(&self, dir: Vec3) -> Option<(f32, f32)> {
        let max = self.job.settings.max_distance;
        if !self.region.is_finite() {
            return Some((0.0, max));
        }
        self.region
            .ray_interval(self.rays.origin(), dir)
            .map(|(a, b)| (a.max(0.0), b.min(max)))
            .filter(|(a, b)| a <= b)
    }

    /// Colour of the hit at ray parameter `t` with undeformed point `x̂`, and the shading's field
    /// evaluations.
    fn shade_hit(
        &self,
        e1: &mut Evaluator<'_, 1>,
        e4: &mut Evaluator<'_, 4>,
        x_hat: Vec3,
        t: f32,
        dir: Vec3,
    ) -> (Vec3, u32) {
        let footprint = self.rays.pixel_angle() * t;
        let gradient = e4.gradient(x_hat, (0.5 * footprint).max(1e-5 * self.size));
        let n = deformed_normal(self.deform.jacobian(x_hat), gradient, dir);
        let albedo = e1.distance_color(x_hat).1;
        let p = self.rays.origin() + dir * t;
        let (c, e) = crate::trace::nlst::shade_deformed(
            e1,
            self.deform,
            &self.light,
            &self.scale,
            x_hat,
            p,
            n,
            albedo,
            dir,
        );
        (c, e + 5)
    }
}

/// The deformed-space unit normal `normalize(J⁻ᵀ ∇S)`, or `−dir` where it is not defined.
pub(crate) fn deformed_normal(jacobian: Mat3, gradient: Vec3, dir: Vec3) -> Vec3 {
    (jacobian.inverse().transpose() * gradient).normalize_or(-dir)
}

/// What one pixel's trace found.
struct Trace {
    /// Ray parameter and undeformed point of the hit.
    hit: Option<(f32, Vec3)>,
    termination: Termination,
    evals: u32,
}

/// Runs `trace` for every pixel in parallel (one rayon task per row) and shades the hits.
fn render_with<F>(ctx: &Context<'_>, trace: F) -> GroundTruth
where
    F: Fn(&mut Evaluator<'_, 1>, Vec3, f32, f32) -> Trace + Sync,
{
    let (w, h) = (ctx.job.settings.width, ctx.job.settings.height);
    let mut render = Render::new(w, h);
    let mut undeformed = vec![None; (w * h) as usize];
    let program = ctx.job.program;
    render
        .color
        .par_chunks_mut(w as usize)
        .zip(render.depth.par_chunks_mut(w as usize))
        .zip(render.evals.par_chunks_mut(w as usize))
        .zip(render.shading_evals.par_chunks_mut(w as usize))
        .zip(render.termination.par_chunks_mut(w as usize))
        .zip(undeformed.par_chunks_mut(w as usize))
        .enumerate()
        .for_each(|(j, (((((color, depth), evals), shading), term), hats))| {
            let mut e1 = program.evaluator::<1>();
            let mut e4 = program.evaluator::<4>();
            for i in 0..w as usize {
                let dir = ctx.rays.direction(i as u32, j as u32);
                color[i] = background(&ctx.light, dir);
                let Some((t0, t1)) = ctx.interval(dir) else {
                    continue;
                };
                let r = trace(&mut e1, dir, t0, t1);
                evals[i] = r.evals;
                term[i] = r.termination;
                if let Some((t, x_hat)) = r.hit {
                    depth[i] = t;
                    hats[i] = Some(x_hat);
                    let (c, e) = ctx.shade_hit(&mut e1, &mut e4, x_hat, t, dir);
                    color[i] = c;
                    shading[i] = e;
                }
            }
        });
    GroundTruth {
        render,
        undeformed,
        inverse_failures: 0,
    }
}

/// The marching reference for any deformation `deform` with inverse `inverse` (for example
/// [`newton_inverse`], or a closed form such as `|x, _| Some(twist.inverse(x))`).
///
/// Each pixel's ray is sampled every `Δt = relative_step · size` over its stretch inside the
/// [`deformed_region`]; each sample's `x̂` is `inverse(x(t), x̂ of the previous sample)` (the first
/// sample's guess is `x` itself); the first sample with `S(x̂) ≤ 0` is bisected against the one
/// before to `relative_tolerance · size`, and the hit reported is the inside end of the final
/// bracket. A ray starting inside the shape hits at its start. Error bound: see the
/// [module documentation](self).
pub fn ground_truth_depth(
    job: &RenderJob<'_>,
    deform: &(dyn Deform + Sync),
    inverse: &InverseFn<'_>,
    settings: &GroundTruthSettings,
) -> GroundTruth {
    let ctx = Context::new(job, deform, settings);
    let step = settings.relative_step * ctx.size;
    let tolerance = settings.relative_tolerance * ctx.size;
    let origin = ctx.rays.origin();
    let failures = AtomicU64::new(0);
    let mut out = render_with(&ctx, |e1, dir, t0, t1| {
        let mut evals = 0u32;
        let mut failed = 0u64;
        let mut sample = |t: f32, guess: Vec3| -> Option<(Vec3, f32)> {
            let x = origin + dir * t;
            match inverse(x, guess) {
                Some(x_hat) => {
                    evals += 1;
                    Some((x_hat, e1.distance(x_hat)))
                }
                None => {
                    failed += 1;
                    None
                }
            }
        };
        let start = origin + dir * t0;
        let mut previous = sample(t0, start);
        let mut hit = None;
        if let Some((x_hat, s)) = previous
            && s <= 0.0
        {
            hit = Some((t0, x_hat));
        }
        let mut t = t0;
        while hit.is_none() && t < t1 {
            let next_t = (t + step).min(t1);
            let guess = previous.map_or(origin + dir * next_t, |(x_hat, _)| x_hat);
            let next = sample(next_t, guess);
            if let (Some((mut lo_hat, _)), Some((mut hi_hat, s))) = (previous, next)
                && s <= 0.0
            {
                let (mut lo, mut hi) = (t, next_t);
                for _ in 0..64 {
                    if hi - lo <= tolerance {
                        break;
                    }
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    match sample(mid, lo_hat) {
                        Some((m_hat, m)) if m <= 0.0 => (hi, hi_hat) = (mid, m_hat),
                        Some((m_hat, _)) => (lo, lo_hat) = (mid, m_hat),
                        None => break,
                    }
                }
                hit = Some((hi, hi_hat));
            } else if let (None, Some((x_hat, s))) = (previous, next)
                && s <= 0.0
            {
                // No bracket to bisect after a failed inverse: report the sample itself.
                hit = Some((next_t, x_hat));
            }
            previous = next;
            t = next_t;
        }
        failures.fetch_add(failed, Ordering::Relaxed);
        Trace {
            termination: if hit.is_some() {
                Termination::Hit
            } else if failed > 0 {
                // A miss after failed inversions cannot be trusted as a miss.
                Termination::NewtonFailure
            } else {
                Termination::Miss
            },
            hit,
            evals,
        }
    });
    out.inverse_failures = failures.into_inner();
    out
}

/// The largest singular value of `J_{D⁻¹}` for a twist at `rate` within distance `radius` of its
/// axis: `(a + √(a² + 4)) / 2` with `a = |rate| · radius` (the shear `I + a u e_axisᵀ` times a
/// rotation).
pub fn twist_inverse_lipschitz(rate: f32, radius: f32) -> f32 {
    let a = rate.abs() * radius;
    0.5 * (a + (a * a + 4.0).sqrt())
}

/// The exact reference for Barr's twist: sphere tracing of `S ∘ D⁻¹` with the closed-form inverse
/// ([`Twist::inverse`]) and steps `|S| / (L · σ_max)`, where `L` is the program's Lipschitz bound
/// and `σ_max` is [`twist_inverse_lipschitz`] at `R`, the largest distance from the axis over the
/// traced region (the [`deformed_region`]'s corners; with an unbounded program, the eye's distance
/// plus `max_distance`).
///
/// The step never passes the surface, so no feature is missed, however thin. A ray hits when its
/// step falls below `relative_tolerance · size` (so the hit is that close along the ray to the
/// surface), misses when it leaves the region, and stops with [`Termination::MaxIterations`]
/// after `max_steps`.
pub fn ground_truth_twist_depth(
    job: &RenderJob<'_>,
    twist: &Twist,
    settings: &GroundTruthSettings,
) -> GroundTruth {
    let ctx = Context::new(job, twist, settings);
    let tolerance = settings.relative_tolerance * ctx.size;
    let origin = ctx.rays.origin();
    let axis = twist.axis.normalize();
    let axis_distance = |p: Vec3| {
        let r = p - twist.origin;
        (r - axis * r.dot(axis)).length()
    };
    let radius = if ctx.region.is_finite() {
        let (lo, hi) = (ctx.region.min, ctx.region.max);
        (0..8)
            .map(|c| {
                let pick = |bit: u32, k: usize| if c & bit == 0 { lo[k] } else { hi[k] };
                axis_distance(Vec3::new(pick(1, 0), pick(2, 1), pick(4, 2)))
            })
            .fold(0.0, f32::max)
    } else {
        axis_distance(origin) + job.settings.max_distance
    };
    let lipschitz = job.program.lipschitz * twist_inverse_lipschitz(twist.rate, radius);
    render_with(&ctx, |e1, dir, t0, t1| {
        let mut t = t0;
        for i in 0..settings.max_steps {
            let x_hat = twist.inverse(origin + dir * t);
            let step = e1.distance(x_hat) / lipschitz;
            if step < tolerance {
                return Trace {
                    hit: Some((t, x_hat)),
                    termination: Termination::Hit,
                    evals: i + 1,
                };
            }
            t += step;
            if t > t1 {
                return Trace {
                    hit: None,
                    termination: Termination::Miss,
                    evals: i + 1,
                };
            }
        }
        Trace {
            hit: None,
            termination: Termination::MaxIterations,
            evals: settings.max_steps,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::brush::{Brush, Shape};
    use crate::camera::Camera;
    use crate::deform::{Kelvinlet, KelvinletBrush};
    use crate::ir::{Program, compile_brushes};
    use crate::scene::RenderSettings;
    use crate::validate::FieldPath;

    fn compile(brushes: &[Brush]) -> Program {
        compile_brushes(brushes, &FieldPath::root()).expect("test brushes compile")
    }

    fn job(program: &Program, eye: Vec3, size: u32) -> RenderJob<'_> {
        RenderJob {
            program,
            camera: Camera {
                eye,
                target: Vec3::ZERO,
                up: Vec3::Y,
                fov_y: 40.0,
            },
            light: Light::default(),
            settings: RenderSettings {
                width: size,
                height: size,
                ..RenderSettings::default()
            },
        }
    }

    fn bar() -> Program {
        compile(&[Brush::new(Shape::Box {
            half_size: Vec3::new(0.3, 1.0, 0.3),
        })])
    }

    fn twist() -> Twist {
        Twist {
            id: Default::default(),
            origin: Vec3::ZERO,
            axis: Vec3::Y,
            rate: 1.2,
        }
    }

    /// Every hit's undeformed point is on the surface and maps onto its pixel's ray.
    fn check_consistent(job: &RenderJob<'_>, deform: &dyn Deform, gt: &GroundTruth) -> usize {
        let rays = job.camera.rays(job.settings.width, job.settings.height);
        let mut hits = 0;
        for (k, x_hat) in gt.undeformed.iter().enumerate() {
            let Some(x_hat) = *x_hat else {
                assert_ne!(gt.render.termination[k], Termination::Hit);
                continue;
            };
            assert_eq!(gt.render.termination[k], Termination::Hit);
            let (i, j) = (k as u32 % job.settings.width, k as u32 / job.settings.width);
            let on_ray = rays.origin() + rays.direction(i, j) * gt.render.depth[k];
            let s = job.program.distance(x_hat);
            assert!(s.abs() < 1e-4, "pixel {k}: S(x̂) = {s}");
            let gap = (deform.forward(x_hat) - on_ray).length();
            assert!(gap < 1e-4, "pixel {k}: D(x̂) is {gap} off the ray");
            assert!(gt.render.color[k].is_finite());
            hits += 1;
        }
        hits
    }

    #[test]
    fn identity_twist_gives_the_analytic_sphere_depth() {
        let program = compile(&[Brush::new(Shape::Sphere { radius: 1.0 })]);
        let job = job(&program, Vec3::new(0.5, 0.8, -4.0), 32);
        let identity = Twist::default();
        let inverse = |x: Vec3, _: Vec3| Some(identity.inverse(x));
        let settings = GroundTruthSettings::default();
        let gt = ground_truth_depth(&job, &identity, &inverse, &settings);
        let rays = job.camera.rays(32, 32);
        let step = settings.relative_step * program.bounds.size().length();
        let (mut hits, mut misses) = (0, 0);
        for k in 0..(32 * 32) as usize {
            let dir = rays.direction(k as u32 % 32, k as u32 / 32);
            let o = rays.origin();
            let b = o.dot(dir);
            let disc = b * b - (o.length_squared() - 1.0);
            if disc < 0.0 {
                assert_eq!(gt.render.termination[k], Termination::Miss, "pixel {k}");
                misses += 1;
            } else if 2.0 * disc.sqrt() > 2.0 * step {
                let want = -b - disc.sqrt();
                let got = gt.render.depth[k];
                assert!(
                    (got - want).abs() < 1e-4,
                    "pixel {k}: depth {got} vs {want}"
                );
                hits += 1;
            }
        }
        assert!(hits > 100 && misses > 100, "{hits} hits, {misses} misses");
        assert_eq!(gt.inverse_failures, 0);
    }

    #[test]
    fn twisted_bar_hits_lie_on_the_surface_and_the_ray() {
        let program = bar();
        let job = job(&program, Vec3::new(1.0, 1.5, -4.0), 32);
        let twist = twist();
        let inverse = |x: Vec3, _: Vec3| Some(twist.inverse(x));
        let gt = ground_truth_depth(&job, &twist, &inverse, &GroundTruthSettings::default());
        let hits = check_consistent(&job, &twist, &gt);
        assert!(hits > 60, "only {hits} hits");
    }

    #[test]
    fn twist_sphere_trace_agrees_with_the_march() {
        let program = bar();
        let job = job(&program, Vec3::new(1.0, 1.5, -4.0), 32);
        let twist = twist();
        let settings = GroundTruthSettings::default();
        let traced = ground_truth_twist_depth(&job, &twist, &settings);
        let hits = check_consistent(&job, &twist, &traced);
        assert!(hits > 60, "only {hits} hits");
        let inverse = |x: Vec3, _: Vec3| Some(twist.inverse(x));
        let marched = ground_truth_depth(&job, &twist, &inverse, &settings);
        let mut disagree = 0;
        for k in 0..traced.render.depth.len() {
            let (a, b) = (traced.render.depth[k], marched.render.depth[k]);
            if a.is_finite() != b.is_finite() || (a.is_finite() && (a - b).abs() > 1e-4) {
                disagree += 1;
            }
        }
        // Only grazing silhouette pixels, thinner than a march step, may differ.
        assert!(disagree <= 3, "{disagree} pixels differ");
    }

    #[test]
    fn kelvinlet_grab_hits_lie_on_the_surface_and_the_ray() {
        let program = compile(&[Brush::new(Shape::Sphere { radius: 1.0 })]);
        let job = job(&program, Vec3::new(0.3, 0.6, -4.0), 32);
        let grab = Kelvinlet {
            centre: Vec3::new(0.5, 0.6, 0.0),
            brush: KelvinletBrush::Grab {
                displacement: Vec3::new(0.4, 0.3, -0.2),
            },
            radius: 0.6,
            ..Kelvinlet::default()
        };
        let inverse = newton_inverse(&grab);
        let gt = ground_truth_depth(&job, &grab, &inverse, &GroundTruthSettings::default());
        assert_eq!(gt.inverse_failures, 0);
        let hits = check_consistent(&job, &grab, &gt);
        assert!(hits > 100, "only {hits} hits");
    }

    #[test]
    fn deformed_region_holds_a_twisted_box() {
        let bounds = Aabb::new(Vec3::new(-0.3, -1.0, -0.3), Vec3::new(0.3, 1.0, 0.3));
        let twist = Twist {
            rate: 0.5,
            ..twist()
        };
        let region = deformed_region(&bounds, &twist, 8, 0.0);
        for a in 0..=20 {
            for b in 0..=20 {
                for c in 0..=20 {
                    let f = Vec3::new(a as f32, b as f32, c as f32) / 20.0;
                    let p = bounds.min + bounds.size() * f;
                    assert!(region.contains(twist.forward(p)), "{p}");
                }
            }
        }
    }

    #[test]
    fn twist_bound_exceeds_the_shear_norm() {
        assert!((twist_inverse_lipschitz(0.0, 5.0) - 1.0).abs() < 1e-6);
        let a: f32 = 2.0;
        assert!(twist_inverse_lipschitz(1.0, a) > (1.0 + a * a).sqrt());
    }
}
