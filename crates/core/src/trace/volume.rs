//! Volume mode: a soft density derived from the SDF, deformed with the shape and integrated
//! (emission–absorption) along the same curved rays non-linear sphere tracing follows.
//!
//! The undeformed density is `ρ(x̂) = density · clamp(0.5 − S(x̂)/edge, 0, 1) · max(0, 1 + a·n(x̂))`
//! with `n` bounded noise ([`crate::noise::octaves`], values in [−1, 1]). Deforming by D carries
//! mass with it, so the deformed density is `ρ_D(x) = ρ(x̂) / det J_D(x̂)` at `x = D(x̂)`: compressed
//! regions (`det J < 1`) get denser and darker, stretched ones thinner (`docs/nlst.md`, "Shading and
//! volumes"). Along the straight deformed ray `p + tω`, followed as the curve x̂(σ) in undeformed
//! space (`dx̂/dσ = v/|v|`, `dt/dσ = 1/|v|`, `v = J⁻¹ω`), the optical depth is
//! `τ = ∫ ρ_D dt = ∫ ρ(x̂(σ)) / det J(x̂(σ)) · (dt/dσ) dσ`.
//!
//! The march takes fixed σ-steps with the explicit midpoint rule (RK2) for the curve and the
//! trapezoid rule for the optical depth, one evaluation of S per step; where `S > edge/2` (no
//! density) it skips ahead by the safe distance `(S − edge/2)/L` instead.
//!
//! The density lives where `S < edge/2`, and rays march only inside the deformed hull, which
//! encloses `S < δ` (`hull.offset`): with `edge/2 > δ` the density is clipped to the hull, so keep
//! `edge ≤ 2δ` ([`VolumeSettings::fits_hull`]).

use crate::deform::Deform;
use crate::eval::Evaluator;
use crate::hull::{HullBvh, HullMesh};
use crate::image::{Render, Termination};
use crate::noise::{Octave, octaves};
use crate::trace::control::STEP_OVERHEAD;
use crate::trace::nlst::velocity_det;
use crate::trace::shade::background;
use crate::trace::{RenderControl, RenderJob};
use glam::Vec3;
use rayon::prelude::*;

/// How the SDF becomes a density, and how finely it is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumeSettings {
    /// Peak extinction per unit length (inside the shape, before noise), in 1 / scene units.
    pub density: f32,
    /// Width of the soft edge in scene units: `ρ = density · clamp(0.5 − S/edge, 0, 1)`, so the
    /// density ramps from 0 at `S = edge/2` to full at `S = −edge/2`. Must be positive.
    pub edge: f32,
    /// Relative strength of the noise: the density is multiplied by `max(0, 1 + a · n(x̂))`,
    /// with `n ∈ [−1, 1]`; 0 turns noise off.
    pub noise_amplitude: f32,
    /// Base frequency of the noise (radians per scene unit).
    pub noise_frequency: f32,
    /// Octaves of noise (amplitudes halve, frequencies double).
    pub noise_octaves: u32,
    /// Seed of the noise's rotations and phases.
    pub noise_seed: u32,
    /// σ-step (undeformed arc length) of the march, as a fraction of the scene size (the program
    /// bounds' diagonal).
    pub step: f32,
    /// Most march steps per hull interval; the march stops there (a safety net, not a tuning).
    pub max_steps: u32,
    /// Weight of the key light in the emitted colour `albedo · (sky + key_weight · key)`. The
    /// volume casts no shadows on itself: the light term is the same at every point.
    pub key_weight: f32,
}

impl Default for VolumeSettings {
    fn default() -> Self {
        Self {
            density: 4.0,
            edge: 0.2,
            noise_amplitude: 0.5,
            noise_frequency: 4.0,
            noise_octaves: 3,
            noise_seed: 1,
            step: 0.004,
            max_steps: 4096,
            key_weight: 0.5,
        }
    }
}

impl VolumeSettings {
    /// Whether the density's support `S < edge/2` lies inside the hull `S < hull.offset`, so no
    /// density is clipped by marching only inside the hull.
    pub fn fits_hull(&self, hull: &HullMesh) -> bool {
        0.5 * self.edge <= hull.offset
    }
}

/// The undeformed density field of one set of [`VolumeSettings`], with its noise octaves drawn
/// once (build one per thread or share it: it is immutable).
#[derive(Debug, Clone)]
pub struct DensityField {
    settings: VolumeSettings,
    octaves: Vec<Octave>,
}

impl DensityField {
    /// The field of `settings`.
    pub fn new(settings: &VolumeSettings) -> Self {
        let octaves = if settings.noise_amplitude != 0.0 && settings.noise_octaves > 0 {
            octaves(
                1.0,
                settings.noise_frequency,
                settings.noise_octaves,
                settings.noise_seed,
            )
        } else {
            Vec::new()
        };
        Self {
            settings: *settings,
            octaves,
        }
    }

    /// The density given the SDF value `s` at `x_hat` (no evaluation of S).
    pub fn from_distance(&self, s: f32, x_hat: Vec3) -> f32 {
        let ramp = (0.5 - s / self.settings.edge).clamp(0.0, 1.0);
        if ramp == 0.0 {
            return 0.0;
        }
        let noise: f32 = self.octaves.iter().map(|o| o.value(x_hat)).sum();
        self.settings.density * ramp * (1.0 + self.settings.noise_amplitude * noise).max(0.0)
    }

    /// The undeformed density at `x_hat` (one evaluation of S).
    pub fn density(&self, eval: &mut Evaluator<'_, 1>, x_hat: Vec3) -> f32 {
        let s = eval.distance(x_hat);
        self.from_distance(s, x_hat)
    }

    /// The noise octaves the density is modulated by (empty without noise).
    pub fn octaves(&self) -> &[Octave] {
        &self.octaves
    }

    /// The SDF value where the density starts (`edge/2`): none where `S` is larger.
    pub fn support_distance(&self) -> f32 {
        0.5 * self.settings.edge
    }
}

/// The undeformed density `ρ(x̂)` of `settings` at `x_hat` (one evaluation of S). Draws the noise
/// octaves on every call: in loops, keep a [`DensityField`].
pub fn density(eval: &mut Evaluator<'_, 1>, settings: &VolumeSettings, x_hat: Vec3) -> f32 {
    DensityField::new(settings).density(eval, x_hat)
}

/// What one ray's march through the volume gathered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumeSample {
    /// Emitted colour reaching the eye (not yet blended with the background).
    pub color: Vec3,
    /// Transmittance `T = exp(−τ)` left at the end of the ray.
    pub transmittance: f32,
    /// Optical depth `τ = ∫ ρ_D dt` along the ray.
    pub optical_depth: f32,
    /// t where T first dropped below 0.5, or +inf.
    pub depth: f32,
    /// Evaluations of S.
    pub evals: u32,
    /// Whether some interval's march stopped at a fold-over (`det J ≤ 0`).
    pub fold_over: bool,
}

/// Marches one stretch `[t_start, t_end]` of the ray `origin + t·dir` from the undeformed point
/// `start` (≈ D⁻¹ of the ray's point at `t_start`, refined here by Newton), adding its optical depth
/// and emitted colour to `out`.
fn march_interval(
    eval: &mut Evaluator<'_, 1>,
    deform: &dyn Deform,
    march: &VolumeMarch<'_>,
    (origin, dir): (Vec3, Vec3),
    (t_start, t_end): (f32, f32),
    start: Vec3,
    out: &mut VolumeSample,
) {
    let (field, step, lipschitz, emit) = (march.field, march.step, march.lipschitz, march.emit);
    let mut x = match deform.invert(origin + dir * t_start, start) {
        Ok(inv) => inv.point,
        Err(_) => start,
    };
    let mut t = t_start;
    let support = field.support_distance();
    // S, albedo and velocity at the current point when already known (first-same-as-last: the
    // end sample of one step starts the next, so a step inside the support costs one S).
    let mut here: Option<Point> = None;
    for _ in 0..march.max_steps {
        if t >= t_end || out.transmittance < 1e-4 {
            return;
        }
        let p = match here.take() {
            Some(p) => p,
            None => match Point::sample(eval, deform, x, dir) {
                Some(p) => {
                    out.evals += 1;
                    p
                }
                None => {
                    out.fold_over = true;
                    return;
                }
            },
        };
        // No density within `skip` of x̂ (S is L-Lipschitz and the curve's chord is at most its
        // arc length): a long step gathers nothing.
        let skip = (p.s - support) / lipschitz;
        let h = if skip > step { skip } else { step };
        let Some((u2, dt2, _)) = velocity_det(deform, x + p.u * (0.5 * h), dir) else {
            out.fold_over = true;
            return;
        };
        let x_next = x + u2 * h;
        let dt = (dt2 * h).min((t_end - t).max(0.0));
        if skip > step {
            x = x_next;
            t += dt;
            continue;
        }
        let Some(next) = Point::sample(eval, deform, x_next, dir) else {
            out.fold_over = true;
            return;
        };
        out.evals += 1;
        let a = (field.from_distance(p.s, x) / p.det, p.albedo * emit);
        let b = (
            field.from_distance(next.s, x_next) / next.det,
            next.albedo * emit,
        );
        accumulate(out, t, dt, a, b);
        x = x_next;
        t += dt;
        here = Some(next);
    }
}

/// What the march knows at one point of the curve.
struct Point {
    s: f32,
    albedo: Vec3,
    u: Vec3,
    det: f32,
}

impl Point {
    /// S and albedo (one evaluation) and the velocity at `x`; `None` on fold-over.
    fn sample(
        eval: &mut Evaluator<'_, 1>,
        deform: &dyn Deform,
        x: Vec3,
        dir: Vec3,
    ) -> Option<Self> {
        let (u, _, det) = velocity_det(deform, x, dir)?;
        let (s, albedo) = eval.distance_color(x);
        Some(Self { s, albedo, u, det })
    }
}

/// Adds one step of length `dt` starting at `t`, with trapezoid-averaged density and colour.
fn accumulate(out: &mut VolumeSample, t: f32, dt: f32, a: (f32, Vec3), b: (f32, Vec3)) {
    let tau = 0.5 * (a.0 + b.0) * dt;
    if tau <= 0.0 {
        return;
    }
    let weight = if a.0 + b.0 > 0.0 {
        b.0 / (a.0 + b.0)
    } else {
        0.5
    };
    let c = a.1.lerp(b.1, weight);
    let t0 = out.transmittance;
    let t1 = t0 * (-tau).exp();
    out.color += c * (t0 - t1);
    if out.depth.is_infinite() && t1 < 0.5 {
        // T(s) = t0 · exp(−τ s) over the step: it crosses 0.5 at s = ln(2 t0) / τ.
        let s = ((2.0 * t0).ln() / tau).clamp(0.0, 1.0);
        out.depth = t + s * dt;
    }
    out.optical_depth += tau;
    out.transmittance = t1;
}

/// The scene-wide constants of a volume march.
#[derive(Debug, Clone, Copy)]
pub struct VolumeMarch<'a> {
    /// The deformed hull the rays march inside (its `deformed` positions must be set).
    pub hull: &'a HullMesh,
    /// The density field.
    pub field: &'a DensityField,
    /// σ-step in scene units.
    pub step: f32,
    /// Lipschitz bound of S.
    pub lipschitz: f32,
    /// Most steps per hull interval.
    pub max_steps: u32,
    /// Light term the albedo is multiplied by.
    pub emit: Vec3,
}

/// Marches the deformed ray `origin + t·dir` (unit `dir`) through the volume, over every interval
/// of `intervals` (from [`HullBvh::intervals`] on `march.hull`) in order. An interval the ray starts
/// inside begins at `deform.invert(origin, origin)` and is skipped if Newton fails.
pub fn march_ray(
    eval: &mut Evaluator<'_, 1>,
    deform: &dyn Deform,
    march: &VolumeMarch<'_>,
    origin: Vec3,
    dir: Vec3,
    intervals: &[crate::hull::HullInterval],
) -> VolumeSample {
    let mut out = VolumeSample {
        color: Vec3::ZERO,
        transmittance: 1.0,
        optical_depth: 0.0,
        depth: f32::INFINITY,
        evals: 0,
        fold_over: false,
    };
    for iv in intervals {
        let start = match iv.entry {
            Some(hit) => hit.undeformed_point(march.hull),
            None => match deform.invert(origin, origin) {
                Ok(inv) => inv.point,
                Err(_) => continue,
            },
        };
        march_interval(
            eval,
            deform,
            march,
            (origin, dir),
            (iv.start, iv.end),
            start,
            &mut out,
        );
        if out.transmittance < 1e-4 {
            break;
        }
    }
    out
}

/// Renders `job.program` as a volume deformed by `deform`, marching curved rays through the
/// intervals of `hull` (whose `deformed` positions must be set; see [`VolumeSettings::fits_hull`]).
///
/// Per pixel: colour `Σ T · (1 − exp(−Δτ)) · albedo · (sky + key_weight · key)` plus the background
/// times the final transmittance; depth where T first drops below 0.5 (+inf if never), and then
/// [`Termination::Hit`], else [`Termination::Miss`]; `evals` counts evaluations of S. `progress`
/// is called with the number of rows finished.
pub fn render_volume(
    job: &RenderJob<'_>,
    deform: &(dyn Deform + Sync),
    hull: &HullMesh,
    settings: &VolumeSettings,
    control: &RenderControl<'_>,
) -> Render {
    let program = job.program;
    let bvh = HullBvh::build(hull);
    let (w, h) = (job.settings.width, job.settings.height);
    let rays = job.camera.rays(w, h);
    let size = if program.bounds.is_finite() {
        program.bounds.size().length()
    } else {
        10.0
    };
    let field = DensityField::new(settings);
    let light = &job.light;
    let march = VolumeMarch {
        hull,
        field: &field,
        step: (settings.step * size).max(1e-6),
        lipschitz: program.lipschitz.max(1e-6),
        max_steps: settings.max_steps,
        emit: light.sky_color + light.color * (light.intensity * settings.key_weight),
    };
    let mut out = Render::new(w, h);
    let origin = rays.origin();
    control.meter_pixels(u64::from(w) * u64::from(h));
    let mask = control.pixel_mask();
    out.color
        .par_chunks_mut(w as usize)
        .zip(out.depth.par_chunks_mut(w as usize))
        .zip(out.evals.par_chunks_mut(w as usize))
        .zip(out.termination.par_chunks_mut(w as usize))
        .enumerate()
        .for_each(|(j, (((color, depth), evals), term))| {
            if control.cancelled() {
                return;
            }
            // Each step evaluates S and D once (the curve's velocity).
            let mut e1 = program
                .evaluator::<1>()
                .metered(control, STEP_OVERHEAD + deform.eval_cost());
            let (mut hits, mut intervals) = (Vec::new(), Vec::new());
            for i in 0..w as usize {
                if control.cancelled() {
                    return;
                }
                if mask.as_ref().is_some_and(|m| !m.traces(i as u32, j as u32)) {
                    continue;
                }
                let dir = rays.direction(i as u32, j as u32);
                bvh.intervals(
                    origin,
                    dir,
                    job.settings.max_distance,
                    &mut hits,
                    &mut intervals,
                );
                let r = march_ray(&mut e1, deform, &march, origin, dir, &intervals);
                color[i] = r.color + background(light, dir) * r.transmittance;
                depth[i] = r.depth;
                evals[i] = r.evals;
                term[i] = if r.depth.is_finite() {
                    Termination::Hit
                } else {
                    Termination::Miss
                };
            }
            e1.charge_rest();
            control.row_done();
        });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bounds::Aabb;
    use crate::brush::{Brush, Shape};
    use crate::camera::Camera;
    use crate::deform::{Kelvinlet, KelvinletBrush};
    use crate::hull::{HullSettings, build_hull};
    use crate::ir::{Program, compile_brushes};
    use crate::scene::{Light, RenderSettings};
    use crate::validate::FieldPath;

    fn sphere() -> Program {
        let brushes = vec![Brush::new(Shape::Sphere { radius: 1.0 })];
        compile_brushes(&brushes, &FieldPath::root()).unwrap()
    }

    fn scale_brush(centre: Vec3, radius: f32, rate: f32) -> Kelvinlet {
        Kelvinlet {
            centre,
            radius,
            brush: KelvinletBrush::Scale { rate },
            ..Kelvinlet::default()
        }
    }

    /// Cell-centre grid of `n` cells per axis over `b`: the points' z-slices, and the cell volume.
    fn grid(b: &Aabb, n: usize) -> (Vec3, f64) {
        let h = b.size() / n as f32;
        (h, f64::from(h.x) * f64::from(h.y) * f64::from(h.z))
    }

    fn cell(b: &Aabb, h: Vec3, i: usize, j: usize, k: usize) -> Vec3 {
        b.min + h * Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5)
    }

    /// ∫ ρ dx̂ over undeformed space by a midpoint sum.
    fn undeformed_mass(program: &Program, field: &DensityField, b: &Aabb, n: usize) -> f64 {
        let (h, dv) = grid(b, n);
        (0..n)
            .into_par_iter()
            .map(|k| {
                let mut e = program.evaluator::<1>();
                let mut sum = 0.0f64;
                for j in 0..n {
                    for i in 0..n {
                        sum += f64::from(field.density(&mut e, cell(b, h, i, j, k)));
                    }
                }
                sum * dv
            })
            .sum()
    }

    /// ∫ ρ_D dx over deformed space by a midpoint sum, each grid point pulled back by Newton:
    /// returns (mass, mass without the 1/det J factor, Newton failures inside the support).
    fn deformed_mass(
        program: &Program,
        field: &DensityField,
        deform: &(dyn Deform + Sync),
        b: &Aabb,
        n: usize,
    ) -> (f64, f64, u32) {
        let (h, dv) = grid(b, n);
        (0..n)
            .into_par_iter()
            .map(|k| {
                let mut e = program.evaluator::<1>();
                let (mut sum, mut naive, mut failures) = (0.0f64, 0.0f64, 0u32);
                for j in 0..n {
                    let mut guess = cell(b, h, 0, j, k);
                    for i in 0..n {
                        let x = cell(b, h, i, j, k);
                        let inv = deform.invert(x, guess).or_else(|_| deform.invert(x, x));
                        let Ok(inv) = inv else {
                            failures += 1;
                            continue;
                        };
                        guess = inv.point;
                        let rho = field.density(&mut e, inv.point);
                        if rho > 0.0 {
                            let det = deform.eval(inv.point).det();
                            sum += f64::from(rho / det);
                            naive += f64::from(rho);
                        }
                    }
                }
                (sum * dv, naive * dv, failures)
            })
            .reduce(|| (0.0, 0.0, 0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2))
    }

    fn settings() -> VolumeSettings {
        VolumeSettings {
            density: 2.0,
            edge: 0.2,
            noise_amplitude: 0.5,
            noise_frequency: 3.0,
            ..VolumeSettings::default()
        }
    }

    #[test]
    fn mass_is_the_same_in_deformed_and_undeformed_space() {
        let program = sphere();
        let settings = settings();
        let field = DensityField::new(&settings);
        // Shrinks space about a point off the sphere's centre: det J ≈ 0.34 there.
        let brush = scale_brush(Vec3::new(0.3, 0.1, -0.2), 0.7, -0.3);
        let mut hull = build_hull(&program, &HullSettings::default()).unwrap();
        assert!(settings.fits_hull(&hull));
        hull.deform(&brush);
        let n = 160;
        let undeformed_box = program.bounds.expand(settings.edge);
        let mass = undeformed_mass(&program, &field, &undeformed_box, n);
        let deformed_box = hull
            .deformed
            .iter()
            .fold(Aabb::empty(), |b, &p| b.union(&Aabb::new(p, p)))
            .expand(2.0 * hull.cell_size);
        let (deformed, naive, failures) = deformed_mass(&program, &field, &brush, &deformed_box, n);
        let rel = (deformed - mass).abs() / mass;
        let naive_rel = (naive - mass).abs() / mass;
        eprintln!(
            "volume mass: undeformed {mass:.5}, deformed {deformed:.5} (relative difference \
             {rel:.2e}); without 1/det J {naive:.5} ({naive_rel:.2e}); Newton failures {failures}"
        );
        assert_eq!(failures, 0);
        // The brush changes volume a lot, so the 1/det J factor matters ...
        assert!(naive_rel > 0.05, "{naive_rel}");
        // ... and with it mass is conserved. Both are midpoint sums (h ≈ 0.015 undeformed, about
        // the same deformed) of a density that is smooth but for the clamp's kinks at
        // S = ±edge/2 (edge/h ≈ 13 cells), so each errs by O(h²) relative to the mass: the
        // differences seen are 1.7e-5 at n = 80 and 4.8e-6 at n = 160. 0.1 % leaves room for
        // rounding elsewhere while staying 90 times below the effect of dropping 1/det J.
        assert!(rel < 1e-3, "relative mass difference {rel}");
    }

    fn centre_ray(
        program: &Program,
        deform: &(dyn Deform + Sync),
        settings: &VolumeSettings,
    ) -> VolumeSample {
        let mut hull = build_hull(program, &HullSettings::default()).unwrap();
        hull.deform(deform);
        let bvh = HullBvh::build(&hull);
        let field = DensityField::new(settings);
        let march = VolumeMarch {
            hull: &hull,
            field: &field,
            step: settings.step * program.bounds.size().length(),
            lipschitz: program.lipschitz,
            max_steps: settings.max_steps,
            emit: Vec3::ONE,
        };
        let (origin, dir) = (Vec3::new(0.0, 0.0, 5.0), -Vec3::Z);
        let (mut hits, mut intervals) = (Vec::new(), Vec::new());
        bvh.intervals(origin, dir, 100.0, &mut hits, &mut intervals);
        let mut e = program.evaluator::<1>();
        march_ray(&mut e, deform, &march, origin, dir, &intervals)
    }

    #[test]
    fn compressed_centre_is_denser() {
        let program = sphere();
        let settings = VolumeSettings {
            noise_amplitude: 0.0,
            ..settings()
        };
        let identity = scale_brush(Vec3::ZERO, 0.7, 0.0);
        let plain = centre_ray(&program, &identity, &settings);
        // Without noise the centre line holds ∫ ρ dt = density · 2 (full over 1.8, two ramps
        // each worth 0.1).
        let want = settings.density * 2.0;
        assert!(
            (plain.optical_depth - want).abs() < 0.01 * want,
            "{} vs {want}",
            plain.optical_depth
        );
        let squeeze = scale_brush(Vec3::ZERO, 0.7, -0.4);
        let squeezed = centre_ray(&program, &squeeze, &settings);
        eprintln!(
            "volume centre ray: optical depth {:.4} undeformed, {:.4} compressed; evals {} / {}",
            plain.optical_depth, squeezed.optical_depth, plain.evals, squeezed.evals
        );
        assert!(!squeezed.fold_over);
        assert!(
            squeezed.optical_depth > 1.1 * plain.optical_depth,
            "{} vs {}",
            squeezed.optical_depth,
            plain.optical_depth
        );
        assert!(squeezed.transmittance < plain.transmittance);
    }

    #[test]
    fn render_is_finite_and_blends_the_background() {
        let program = sphere();
        let settings = settings();
        let brush = scale_brush(Vec3::ZERO, 0.7, -0.4);
        let mut hull = build_hull(&program, &HullSettings::default()).unwrap();
        hull.deform(&brush);
        let job = RenderJob {
            program: &program,
            camera: Camera {
                eye: Vec3::new(0.0, 0.0, 5.0),
                target: Vec3::ZERO,
                up: Vec3::Y,
                fov_y: 40.0,
            },
            light: Light::default(),
            settings: RenderSettings {
                width: 32,
                height: 32,
                ..RenderSettings::default()
            },
        };
        let r = render_volume(&job, &brush, &hull, &settings, &RenderControl::silent());
        assert_eq!(r.stats("volume", 0.0).nan, 0);
        let centre = 16 * 32 + 16;
        assert_eq!(r.termination[centre], Termination::Hit);
        assert!(
            r.depth[centre] > 3.5 && r.depth[centre] < 5.0,
            "{}",
            r.depth[centre]
        );
        assert!(r.evals[centre] > 10);
        // A corner ray misses the hull: pure background, no evaluations.
        let rays = job.camera.rays(32, 32);
        assert_eq!(r.evals[0], 0);
        assert!((r.color[0] - background(&job.light, rays.direction(0, 0))).length() < 1e-6);
    }
}
