//! Antialiased stills by supersampling where it shows: the image is traced once at its own size
//! (every pixel centre: that render's depth, termination and evaluation counts are kept as they
//! are), and once more at `k` times the size along each axis, but only for the **edge pixels**
//! ([`edge_pixels`]: those whose 3 × 3 neighbourhood in the image has both hits and misses, the
//! silhouette and a pixel's width around it). Wherever an edge pixel's `k × k` samples disagree
//! on hit or miss with each other or with the pixel centre, the pixel's colour becomes the
//! box-filtered mean of its samples; every other pixel keeps its centre colour exactly. A feature
//! narrower than a pixel that no pixel centre sees is not recovered (its samples are not traced). Edges inside the shape (a part in front of another, a shadow's edge) are not
//! resolved: a colour-contrast rule would catch them, but it also fires on the shading's own
//! variation across a pixel and changed hundreds of interior pixels of a plain sphere.
//!
//! Supersampling rather than analytic coverage: every tracer (plain, curved, volume, mesh, ground
//! truth; CPU and GPU) already draws an image of any size, so one sample render serves them all,
//! and it stays right where two surfaces share a pixel. Coverage from the distance at the
//! closest approach would need each tracer (and each WGSL kernel) to report it, and it is wrong
//! where two surfaces overlap a pixel. The price is the sample render: `k²` times the
//! evaluations of the edge pixels. The CPU's plain, curved and volume tracers trace only those
//! ([`RenderControl::trace_only`](crate::trace::RenderControl::trace_only)); the others and the
//! GPU trace every sample, and [`resolve`] reads only the edge pixels' samples either way, so
//! every backend gives the same image (see docs/nlst.md, "Antialiased stills").

use crate::image::Render;
use crate::scene::{MAX_RESOLUTION, Scene};
use crate::trace::control::PixelMask;
use crate::trace::method::MethodRender;
use glam::Vec3;
use std::sync::Arc;

/// Samples along each axis of a pixel that antialiased PNG output takes by default (3 × 3).
pub const DEFAULT_SAMPLES: u32 = 3;

/// The most samples along each axis of a pixel (`--antialias` refuses more).
pub const MAX_SAMPLES: u32 = 4;

/// Why a scene cannot be supersampled.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AntialiasError {
    /// The sample count is outside 1..=[`MAX_SAMPLES`].
    #[error("antialiasing takes 1 to {MAX_SAMPLES} samples along each axis, found {0}")]
    Samples(u32),
}

/// The samples along each axis a `width × height` image takes when `samples` are asked for:
/// fewer where the sample render would pass [`MAX_RESOLUTION`] a side (1: none fit).
pub fn samples_that_fit(width: u32, height: u32, samples: u32) -> u32 {
    samples
        .min(MAX_RESOLUTION / width.max(height).max(1))
        .max(1)
}

/// The scene whose render gives the samples of `scene`'s pixels, and the samples along each axis
/// it takes ([`samples_that_fit`]): that many times the size along each axis, the hit threshold
/// that many times as many (smaller) pixel footprints, so a sample ray stops as far from the
/// surface as a pixel-centre ray does. `None` when that is 1 sample (no antialiasing).
pub fn sample_scene(scene: &Scene, samples: u32) -> Result<Option<(Scene, u32)>, AntialiasError> {
    if !(1..=MAX_SAMPLES).contains(&samples) {
        return Err(AntialiasError::Samples(samples));
    }
    let (width, height) = (scene.render.width, scene.render.height);
    let k = samples_that_fit(width, height, samples);
    if k == 1 {
        return Ok(None);
    }
    let mut sampled = scene.clone();
    sampled.render.width = width * k;
    sampled.render.height = height * k;
    sampled.render.hit_threshold *= k as f32;
    Ok(Some((sampled, k)))
}

/// The pixels of `image` whose samples [`resolve`] reads, as the mask of its `samples`-times
/// sample render: a pixel whose 3 × 3 neighbourhood (clipped at the border) holds both a hit and
/// a miss.
pub fn edge_pixels(image: &Render, samples: u32) -> PixelMask {
    let (w, h) = (image.width as usize, image.height as usize);
    let hit = |x: usize, y: usize| image.depth[y * w + x].is_finite();
    let mut wanted = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let centre = hit(x, y);
            wanted[y * w + x] = (y.saturating_sub(1)..(y + 2).min(h))
                .any(|ny| (x.saturating_sub(1)..(x + 2).min(w)).any(|nx| hit(nx, ny) != centre));
        }
    }
    PixelMask::new(image.width, samples, wanted)
}

/// Replaces the colour of `image`'s edge pixels ([`edge_pixels`], `edges`) that need it by the
/// box-filtered mean of their `samples × samples` block in `sampled` (a render of
/// [`sample_scene`], traced at least where `edges` wants); depth, terminations and counts stay
/// those of the pixel centres. Returns how many pixels were resolved.
pub fn resolve(image: &mut Render, sampled: &Render, samples: u32, edges: &PixelMask) -> usize {
    let k = samples as usize;
    let (w, h) = (image.width as usize, image.height as usize);
    assert_eq!(
        (sampled.width as usize, sampled.height as usize),
        (w * k, h * k),
        "the sample render is {samples} times the image's size"
    );
    let mut resolved = 0;
    for y in 0..h {
        for x in 0..w {
            if !edges.wants(x as u32, y as u32) {
                continue;
            }
            let centre_hit = image.depth[y * w + x].is_finite();
            let mut sum = Vec3::ZERO;
            let mut mixed = false;
            for sy in 0..k {
                for sx in 0..k {
                    let s = (y * k + sy) * w * k + x * k + sx;
                    sum += sampled.color[s];
                    mixed |= sampled.depth[s].is_finite() != centre_hit;
                }
            }
            if mixed {
                image.color[y * w + x] = sum / (k * k) as f32;
                resolved += 1;
            }
        }
    }
    resolved
}

/// An antialiased render and what its samples cost.
#[derive(Debug, Clone)]
pub struct Antialiased {
    /// The image: pixel-centre depth, terminations and counts; resolved colours.
    pub render: MethodRender,
    /// Samples along each axis of a pixel that were taken (1: not antialiased; fewer than asked
    /// for where the sample render would pass [`MAX_RESOLUTION`]).
    pub samples: u32,
    /// Pixels whose colour came from their samples.
    pub resolved_pixels: usize,
    /// SDF evaluations of the sample render (visibility and shading), beyond the image's own.
    pub sample_evals_total: u64,
    /// Why the samples were not taken although asked for: the sample render passed the still's
    /// tracing work budget, and the image is the pixel centres' alone.
    pub skipped: Option<String>,
}

/// Renders `scene` with `render` (any backend) at its size, then, with `samples` above 1, its
/// [`sample_scene`] too, and [`resolve`]s the image's colours from the samples. `render` gets the
/// pixels it needs trace ([`edge_pixels`] for the samples, `None` for the image): a backend that
/// can leave the rest out passes them to its tracer
/// ([`RenderControl::trace_only`](crate::trace::RenderControl::trace_only)); one that traces
/// everything is as right. A sample render
/// that fails with an error `over_budget` recognises (the still's tracing work budget, see
/// [`crate::trace::control`]) leaves the image as traced at its pixel centres, with the reason in
/// [`Antialiased::skipped`]: the samples cost up to `samples²` times the image, and a still that
/// could be drawn is not refused for its antialiasing.
pub fn antialiased<E: From<AntialiasError>>(
    scene: &Scene,
    samples: u32,
    mut render: impl FnMut(&Scene, Option<&Arc<PixelMask>>) -> Result<MethodRender, E>,
    over_budget: impl Fn(&E) -> bool,
) -> Result<Antialiased, E> {
    let sampled_scene = sample_scene(scene, samples)?;
    let mut image = render(scene, None)?;
    let Some(sampled_scene) = sampled_scene else {
        return Ok(Antialiased {
            render: image,
            samples: 1,
            resolved_pixels: 0,
            sample_evals_total: 0,
            skipped: None,
        });
    };
    let (sampled_scene, samples) = sampled_scene;
    let edges = Arc::new(edge_pixels(&image.render, samples));
    let sampled = match render(&sampled_scene, Some(&edges)) {
        Ok(sampled) => sampled.render,
        Err(e) if over_budget(&e) => {
            return Ok(Antialiased {
                render: image,
                samples: 1,
                resolved_pixels: 0,
                sample_evals_total: 0,
                skipped: Some(format!(
                    "its {samples}×{samples} samples passed the tracing work budget the image \
                     shares with them"
                )),
            });
        }
        Err(e) => return Err(e),
    };
    let resolved_pixels = resolve(&mut image.render, &sampled, samples, &edges);
    let sample_evals_total = sampled
        .evals
        .iter()
        .chain(&sampled.shading_evals)
        .map(|&e| u64::from(e))
        .sum();
    Ok(Antialiased {
        render: image,
        samples,
        resolved_pixels,
        sample_evals_total,
        skipped: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trace::RenderControl;
    use crate::trace::method::{CurveOptions, Method, render_scene, render_scene_controlled};

    type AnyError = Box<dyn std::error::Error>;

    fn sphere_scene(size: u32) -> Scene {
        let text = format!(
            "Scene(version: 1, \
             camera: Camera(eye: (0.0, 0.3, 4.0), target: (0.0, 0.0, 0.0), up: (0.0, 1.0, 0.0), \
             fov_y: 40.0), \
             render: RenderSettings(width: {size}, height: {size}, max_iterations: 256, \
             hit_threshold: 0.5, max_distance: 40.0), \
             brushes: [Brush(name: \"ball\", shape: Sphere(radius: 1.0), color: (0.8, 0.5, 0.4))])"
        );
        Scene::from_ron(&text, "<sphere>").unwrap()
    }

    /// The undeformed render of `scene`, tracing only the pixels of `mask`.
    fn plain(scene: &Scene, mask: Option<&Arc<PixelMask>>) -> Result<MethodRender, AnyError> {
        let curve = CurveOptions::for_scene(scene);
        let control = RenderControl::silent();
        control.trace_only(mask.cloned());
        Ok(render_scene_controlled(
            scene,
            Method::Undeformed,
            &curve,
            &[],
            &control,
        )?)
    }

    /// The undeformed render of `scene`, every pixel traced.
    fn every_pixel(scene: &Scene, _: Option<&Arc<PixelMask>>) -> Result<MethodRender, AnyError> {
        Ok(render_scene(
            scene,
            Method::Undeformed,
            &CurveOptions::for_scene(scene),
            &[],
            &|_| {},
        )?)
    }

    fn luminance(c: Vec3) -> f32 {
        c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
    }

    #[test]
    fn samples_that_pass_the_budget_leave_the_image_as_traced_and_say_so() {
        let scene = sphere_scene(16);
        let reference = plain(&scene, None).unwrap().render;
        let mut calls = 0;
        let aa = antialiased(
            &scene,
            3,
            |s, mask| {
                calls += 1;
                if calls == 2 {
                    Err("over budget".into())
                } else {
                    plain(s, mask)
                }
            },
            |e: &AnyError| e.to_string() == "over budget",
        )
        .unwrap();
        assert_eq!(aa.samples, 1);
        assert_eq!(aa.render.render.color, reference.color);
        assert!(aa.skipped.unwrap().contains("3×3 samples"));
        // Any other failure of the samples is the still's failure.
        let failed = antialiased(&scene, 3, plain_then_fail(), |_| false);
        assert!(failed.is_err());
    }

    fn plain_then_fail()
    -> impl FnMut(&Scene, Option<&Arc<PixelMask>>) -> Result<MethodRender, AnyError> {
        let mut first = true;
        move |s, mask| {
            if std::mem::take(&mut first) {
                plain(s, mask)
            } else {
                Err("the GPU was lost".into())
            }
        }
    }

    #[test]
    fn an_antialiased_sphere_has_soft_edges_and_the_plain_interior_depth_and_counts() {
        let size = 40;
        let scene = sphere_scene(size);
        let reference = plain(&scene, None).unwrap().render;
        let aa = antialiased(&scene, 3, plain, |_| false).unwrap();
        let image = &aa.render.render;
        // Depth, terminations and counts are the pixel centres', bit for bit.
        assert_eq!(image.depth, reference.depth);
        assert_eq!(image.termination, reference.termination);
        assert_eq!(image.evals, reference.evals);
        assert_eq!(image.shading_evals, reference.shading_evals);

        let n = size as usize;
        let hit = |x: usize, y: usize| reference.depth[y * n + x].is_finite();
        let (mut edge, mut soft, mut changed_inside) = (0, 0, 0);
        for y in 1..n - 1 {
            for x in 1..n - 1 {
                let i = y * n + x;
                let around: Vec<(usize, usize)> = (y - 1..=y + 1)
                    .flat_map(|j| (x - 1..=x + 1).map(move |i| (i, j)))
                    .collect();
                let on_silhouette = around.iter().any(|&(i, j)| hit(i, j) != hit(x, y));
                if !on_silhouette {
                    // Inside the ball or in the background, away from its outline: untouched.
                    changed_inside += usize::from(image.color[i] != reference.color[i]);
                    continue;
                }
                edge += 1;
                let lums: Vec<f32> = around
                    .iter()
                    .map(|&(i, j)| luminance(reference.color[j * n + i]))
                    .collect();
                let (lo, hi) = lums
                    .iter()
                    .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &l| {
                        (a.min(l), b.max(l))
                    });
                let l = luminance(image.color[i]);
                if image.color[i] != reference.color[i] && l > lo && l < hi {
                    soft += 1;
                }
            }
        }
        assert_eq!(changed_inside, 0, "pixels away from the outline changed");
        // Outline pixels (both sides of it) that are partly covered take a value strictly between
        // those around them (the ball's and the background's); without antialiasing none changes.
        assert!(
            soft * 4 > edge,
            "{soft} of {edge} outline pixels have intermediate values"
        );
        assert!(aa.resolved_pixels >= soft);
        let plain_evals: u64 = reference
            .evals
            .iter()
            .chain(&reference.shading_evals)
            .map(|&e| u64::from(e))
            .sum();
        eprintln!(
            "3×3 antialiasing: {} of {} pixels resolved; S evaluations {:.2}× the plain render's",
            aa.resolved_pixels,
            n * n,
            (plain_evals + aa.sample_evals_total) as f64 / plain_evals as f64
        );
    }

    #[test]
    fn tracing_only_the_edge_pixels_samples_gives_the_same_image_for_a_fraction_of_the_cost() {
        let size = 40;
        let scene = sphere_scene(size);
        let masked = antialiased(&scene, 3, plain, |_| false).unwrap();
        let full = antialiased(&scene, 3, every_pixel, |_| false).unwrap();
        assert_eq!(masked.render.render.color, full.render.render.color);
        assert_eq!(masked.resolved_pixels, full.resolved_pixels);
        assert!(masked.resolved_pixels > 0);
        // The edge pixels: the outline and a pixel on each side of it.
        let edges = edge_pixels(&full.render.render, 3);
        let plain_evals: u64 = full
            .render
            .render
            .evals
            .iter()
            .chain(&full.render.render.shading_evals)
            .map(|&e| u64::from(e))
            .sum();
        let ratio =
            |aa: &Antialiased| (plain_evals + aa.sample_evals_total) as f64 / plain_evals as f64;
        eprintln!(
            "3×3 on a {size}² sphere: {} edge pixels of {}; S evaluations {:.2}× the plain render's \
             (every sample traced: {:.2}×)",
            edges.wanted_cells(),
            size * size,
            ratio(&masked),
            ratio(&full)
        );
        assert!(edges.wanted_cells() < (size * size / 4) as usize);
        assert!(
            ratio(&masked) < 0.4 * ratio(&full),
            "{} vs {}",
            ratio(&masked),
            ratio(&full)
        );
    }

    #[test]
    fn edge_pixels_are_those_with_both_a_hit_and_a_miss_around_them() {
        // A 4 × 3 image with one hit at (1, 1).
        let mut image = Render::new(4, 3);
        image.depth[4 + 1] = 2.0;
        let edges = edge_pixels(&image, 2);
        let wanted: Vec<bool> = (0..3)
            .flat_map(|y| (0..4).map(move |x| (x, y)))
            .map(|(x, y)| edges.wants(x, y))
            .collect();
        #[rustfmt::skip]
        let expected = [
            true, true, true, false,
            true, true, true, false,
            true, true, true, false,
        ];
        assert_eq!(wanted, expected);
        // Cells of 2 × 2 sample pixels.
        assert!(edges.traces(5, 5) && !edges.traces(6, 0));
    }

    #[test]
    fn one_sample_is_the_plain_render_and_too_many_are_refused() {
        let scene = sphere_scene(12);
        let one = antialiased(&scene, 1, plain, |_| false).unwrap();
        assert_eq!(
            one.render.render.color,
            plain(&scene, None).unwrap().render.color
        );
        assert_eq!(one.sample_evals_total, 0);
        let e = antialiased(&scene, MAX_SAMPLES + 1, plain, |_| false).unwrap_err();
        assert!(e.to_string().contains("1 to 4 samples"), "{e}");
        // A sample render over the size limit takes fewer samples, down to none.
        assert_eq!(samples_that_fit(3000, 100, 3), 2);
        assert_eq!(samples_that_fit(MAX_RESOLUTION, 100, 3), 1);
        let mut huge = scene.clone();
        huge.render.width = MAX_RESOLUTION;
        assert!(sample_scene(&huge, 2).unwrap().is_none());
    }
}
