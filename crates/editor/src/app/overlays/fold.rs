//! Fold warnings: the pixels whose traced path met a fold of the deformation (`det J ≤ 0`, from
//! the trace itself: [`Render::fold`]) tinted in the fold-over colour, and which deformers of the
//! stack fold space there, for the status bar.
//!
//! The trace names, per pixel, the first deformer of the drawn stack whose own Jacobian has
//! `det ≤ 0` at the point where the pixel's path met the fold
//! ([`sinew_core::deform::Deform::fold_layer`]); the worker turns those stack indices into
//! deformer identities, so hidden deformers (left out of the drawn stack) do not shift them.

use sinew_core::id::DeformerId;
use sinew_core::image::{Render, Termination, linear_to_srgb8};
use sinew_core::scene::Scene;

/// How much of the fold-over colour a folded pixel takes.
const TINT: f32 = 0.6;

/// One deformer that folds space on the traced paths of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fold {
    /// The deformer.
    pub deformer: DeformerId,
    /// Traced pixels whose path it folds.
    pub pixels: u64,
}

/// Tints the folded pixels of `render` in `rgb` (its sRGB bytes) towards the fold-over colour
/// of `--debug-failures`.
pub fn tint(rgb: &mut [u8], render: &Render) {
    let colour = Termination::FoldOver
        .debug_color()
        .expect("fold-over is a failure with a colour")
        .to_array()
        .map(linear_to_srgb8);
    for (pixel, fold) in rgb.chunks_exact_mut(3).zip(&render.fold) {
        if fold.is_some() {
            for (c, t) in pixel.iter_mut().zip(colour) {
                *c = (f32::from(*c) * (1.0 - TINT) + f32::from(t) * TINT).round() as u8;
            }
        }
    }
}

/// The deformers of `drawn` (the scene `render` traced) that fold space in it, in stack order,
/// with their pixel counts.
pub fn folds(render: &Render, drawn: Option<&Scene>) -> Vec<Fold> {
    let Some(drawn) = drawn else {
        return Vec::new();
    };
    let mut counts = vec![0u64; drawn.deformers.len()];
    for k in render.fold.iter().flatten() {
        if let Some(c) = counts.get_mut(*k as usize) {
            *c += 1;
        }
    }
    counts
        .iter()
        .zip(&drawn.deformers)
        .filter(|(c, _)| **c > 0)
        .map(|(&pixels, d)| Fold {
            deformer: d.id(),
            pixels,
        })
        .collect()
}

/// The status bar's warning for `folds`, naming each deformer as the deformer panel lists it in
/// `scene` (number and summary); `None` without folds.
pub fn warning(folds: &[Fold], scene: &Scene) -> Option<String> {
    let total: u64 = folds.iter().map(|f| f.pixels).sum();
    if total == 0 {
        return None;
    }
    let names: Vec<String> = folds
        .iter()
        .map(
            |f| match scene.deformers.iter().position(|d| d.id() == f.deformer) {
                Some(i) => format!(
                    "{}. {}",
                    i + 1,
                    crate::app::deformer_panel::summary(&scene.deformers[i])
                ),
                None => "a deformer no longer in the stack".to_owned(),
            },
        )
        .collect();
    let who = if names.len() == 1 {
        "deformer"
    } else {
        "deformers"
    };
    Some(format!(
        "{who} {} folds space over (det J ≤ 0) on {total} px",
        names.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use sinew_core::deform::{Deformer, Kelvinlet, Twist};

    #[test]
    fn folded_pixels_are_tinted_and_their_deformer_named() {
        let mut render = Render::new(2, 1);
        render.fold[1] = Some(1);
        let mut scene = Scene::default_scene();
        scene.deformers = vec![
            Deformer::Twist(Twist::default()),
            Deformer::Kelvinlet(Kelvinlet::default()),
        ];
        let mut rgb = vec![100u8; 6];
        tint(&mut rgb, &render);
        assert_eq!(
            &rgb[..3],
            &[100, 100, 100],
            "an unfolded pixel keeps its colour"
        );
        assert!(
            rgb[3] > 150 && rgb[5] < 100,
            "a folded pixel turns orange: {rgb:?}"
        );
        let found = folds(&render, Some(&scene));
        assert_eq!(
            found,
            vec![Fold {
                deformer: scene.deformers[1].id(),
                pixels: 1
            }]
        );
        let text = warning(&found, &scene).unwrap();
        assert!(text.starts_with("deformer 2. Kelvinlet"), "{text}");
        assert!(text.ends_with("on 1 px"), "{text}");
        assert_eq!(
            warning(&folds(&Render::new(2, 1), Some(&scene)), &scene),
            None
        );
    }
}
