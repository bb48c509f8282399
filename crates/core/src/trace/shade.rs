//! Shading of a surface point, shared by every tracer: key light with soft shadows, sky light with
//! ambient occlusion, a specular highlight, and a background gradient.
//!
//! Shading works in the space where the point's field is evaluated; a tracer of deformed shapes
//! passes the deformed-space normal and looks up shadows with its own field.

use crate::eval::Evaluator;
use crate::scene::Light;
use glam::Vec3;

/// A field shading can march: the undeformed program, or a deformed one sampled through D⁻¹.
pub trait ShadingField {
    /// A value whose magnitude divided by [`ShadeScale::lipschitz`] is a safe distance at `p`.
    fn distance(&mut self, p: Vec3) -> f32;

    /// Safe distances along the shadow ray from `p` towards `to_light`: calls `visit(t, d)` at
    /// successive distances t with the safe distance d there, and advances by what `visit`
    /// returns until it returns `None`. The default marches the straight ray with
    /// [`ShadingField::distance`]; a deformed field may follow the ray's curved image instead.
    fn march_shadow(
        &mut self,
        scale: &ShadeScale,
        p: Vec3,
        to_light: Vec3,
        t_start: f32,
        visit: &mut dyn FnMut(f32, f32) -> Option<f32>,
    ) -> u32 {
        let mut t = t_start;
        let mut evals = 0;
        loop {
            let d = self.distance(p + to_light * t) / scale.lipschitz;
            evals += 1;
            match visit(t, d) {
                Some(step) => t += step,
                None => return evals,
            }
        }
    }
}

impl ShadingField for Evaluator<'_, 1> {
    fn distance(&mut self, p: Vec3) -> f32 {
        Evaluator::distance(self, p)
    }
}

/// Colour of the background seen along `dir`.
pub fn background(light: &Light, dir: Vec3) -> Vec3 {
    let up = dir.y.clamp(0.0, 1.0).powf(0.6);
    light.background_horizon.lerp(light.background_zenith, up)
}

/// Scene-size constants the shading lengths scale with.
#[derive(Debug, Clone, Copy)]
pub struct ShadeScale {
    /// A length typical of the scene (its bounds' diagonal, or a default for unbounded scenes).
    pub size: f32,
    /// Lipschitz bound of the field.
    pub lipschitz: f32,
}

/// Colour of the surface point `p` with unit normal `n`, albedo `albedo`, seen along `view_dir`.
/// Returns the colour and the SDF evaluations shading used.
pub fn shade(
    eval: &mut impl ShadingField,
    light: &Light,
    scale: &ShadeScale,
    p: Vec3,
    n: Vec3,
    albedo: Vec3,
    view_dir: Vec3,
) -> (Vec3, u32) {
    let mut evals = 0;
    let to_light = light.direction.normalize();
    let lambert = n.dot(to_light).max(0.0);
    let shadow = if lambert > 0.0 && light.shadow_hardness > 0.0 {
        let (s, e) = soft_shadow(
            eval,
            light.shadow_hardness,
            scale,
            p + n * (2e-3 * scale.size),
            to_light,
        );
        evals += e;
        s
    } else {
        1.0
    };
    let ao = if light.ambient_occlusion {
        let (a, e) = occlusion(eval, scale, p, n);
        evals += e;
        a
    } else {
        1.0
    };
    let half = (to_light - view_dir).normalize();
    let specular = n.dot(half).max(0.0).powf(40.0) * 0.25 * shadow * lambert.min(1.0).sqrt();
    let fresnel = (1.0 + n.dot(view_dir)).clamp(0.0, 1.0).powi(4);
    let sky = light.sky_color * (0.55 + 0.45 * n.y) * ao;
    let bounce = Vec3::new(0.35, 0.3, 0.25) * (0.5 - 0.5 * n.y).max(0.0) * 0.4 * ao;
    let key = light.color * light.intensity * lambert * shadow;
    let color = albedo * (key + sky + bounce)
        + light.color * specular
        + light.sky_color * fresnel * 0.2 * ao;
    (color, evals)
}

/// Soft shadow factor in [0, 1] from `p` towards `to_light`: the smallest penumbra ratio
/// `hardness · d / t` seen along the shadow ray, with d the safe distance at t.
fn soft_shadow(
    eval: &mut impl ShadingField,
    hardness: f32,
    scale: &ShadeScale,
    p: Vec3,
    to_light: Vec3,
) -> (f32, u32) {
    let mut res: f32 = 1.0;
    let t_max = 2.0 * scale.size;
    let mut steps = 0;
    let evals = eval.march_shadow(scale, p, to_light, 1e-3 * scale.size, &mut |t, d| {
        steps += 1;
        res = res.min(hardness * d / t);
        let next = t + d.clamp(2e-3 * scale.size, 0.04 * scale.size);
        (res >= 1e-3 && next <= t_max && steps < 96).then_some(next - t)
    });
    let r = res.clamp(0.0, 1.0);
    (r * r * (3.0 - 2.0 * r), evals)
}

/// Ambient occlusion in [0, 1] from five samples along the normal: how much nearer the surface is
/// than the sample distance.
fn occlusion(eval: &mut impl ShadingField, scale: &ShadeScale, p: Vec3, n: Vec3) -> (f32, u32) {
    let mut occ = 0.0;
    let mut weight = 1.0;
    let step = 0.02 * scale.size;
    for i in 1..=5 {
        let h = step * i as f32;
        let d = eval.distance(p + n * h) / scale.lipschitz;
        occ += (h - d).max(0.0) * weight;
        weight *= 0.75;
    }
    ((1.0 - 2.5 * occ / (step * 5.0)).clamp(0.0, 1.0), 5)
}
