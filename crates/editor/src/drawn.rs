//! What a method draws of a scene and the skin weights that needs: the one rule `sinew render`,
//! `sinew export-mesh` and the editor's exports share. The method is chosen first, on the posed
//! scene; the weights are then computed for the scene that method draws.

use sinew_core::deform::{Deformer, SharedWeights};
use sinew_core::rig::{RigError, default_cache_dir, scene_weights};
use sinew_core::scene::Scene;
use sinew_core::trace::method::Method;
use sinew_core::trace::nlst::NlstSettings;

/// Whether the scene's deformers leave every point in place: there are none, or all are skins at
/// their rest pose (the plain sphere tracer then draws it exactly).
pub fn moves_nothing(scene: &Scene) -> bool {
    scene.deformers.iter().all(|d| match d {
        Deformer::Skin(skin) => skin.is_at_rest(),
        _ => false,
    })
}

/// The method "automatic" chooses: `undeformed` when the deformers move nothing, else `nlst`
/// with `nlst` settings.
pub fn automatic(scene: &Scene, nlst: NlstSettings) -> Method {
    if moves_nothing(scene) {
        Method::Undeformed
    } else {
        Method::Nlst(nlst)
    }
}

/// The scene `method` draws: `undeformed` ignores the deformers, so they are dropped (and skins
/// need no weights); every other method draws them all, skins at rest included.
pub fn scene_for(scene: &Scene, method: Method) -> Scene {
    let mut drawn = scene.clone();
    if method == Method::Undeformed {
        drawn.deformers.clear();
    }
    drawn
}

/// The weight fields of `scene`'s skins, in order (none without skins), from the on-disk cache or
/// computed; `progress` gets the fraction done.
pub fn weights(
    scene: &Scene,
    progress: &mut dyn FnMut(f32),
) -> Result<Vec<SharedWeights>, RigError> {
    if !scene
        .deformers
        .iter()
        .any(|d| matches!(d, Deformer::Skin(_)))
    {
        return Ok(Vec::new());
    }
    scene_weights(scene, default_cache_dir().as_deref(), progress)
}

/// [`scene_for`] `method` and its skins' [`weights`].
pub fn prepare(
    scene: &Scene,
    method: Method,
    progress: &mut dyn FnMut(f32),
) -> Result<(Scene, Vec<SharedWeights>), RigError> {
    let drawn = scene_for(scene, method);
    let weights = weights(&drawn, progress)?;
    Ok((drawn, weights))
}
