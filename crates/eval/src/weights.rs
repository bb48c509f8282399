//! Skinning weights for the evaluation's and the tests' scenes: bounded biharmonic weights from
//! `sinew_core::rig`, through the default on-disk cache.

use crate::assets;
use anyhow::Result;
use sinew_core::deform::SharedWeights;
use sinew_core::rig::{default_cache_dir, scene_weights};
use sinew_core::scene::Scene;

/// The weight fields `scene` needs, one per skin (none without skins).
pub fn weights_for_scene(scene: &Scene) -> Result<Vec<SharedWeights>> {
    scene_weights(scene, default_cache_dir().as_deref(), &mut |_| {}).map_err(anyhow::Error::from)
}

/// The skin weight fields an asset scene needs, by its name (`arm-skin`, `creature`, …): bounded
/// biharmonic weights of the built-in asset's skins (see [`assets::find`]), from the cache when
/// it holds them. Empty for a name that is no asset or a scene without skins.
///
/// # Panics
/// When an asset's weights cannot be computed (the asset tests load and weigh every asset).
pub fn weights_for(name: &str) -> Vec<SharedWeights> {
    let Some(asset) = assets::find(name) else {
        return Vec::new();
    };
    let scene = asset.scene().unwrap_or_else(|e| panic!("{e}"));
    weights_for_scene(&scene).unwrap_or_else(|e| panic!("{}: {e:#}", asset.path()))
}
