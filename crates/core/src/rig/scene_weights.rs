//! Weights for every skin of a scene, from the cache when it holds them.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::cache::{cache_path, read, write};
use super::{RigError, solve_bbw_cancellable, weights_key};
use crate::deform::{Deformer, GridWeights, SharedWeights, Skin};
use crate::hull::Cancelled;
use crate::ir::Program;
use crate::scene::Scene;

/// Where one skin's weights came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightsSource {
    /// Read from the cache.
    Cache,
    /// Computed now (and stored in the cache when one was given and writable).
    Computed,
}

/// One skin's weights with their cache key and origin.
#[derive(Debug, Clone)]
pub struct SkinWeights {
    /// Index of the skin in the scene's deformer list.
    pub deformer: usize,
    /// The weights.
    pub weights: Arc<GridWeights>,
    /// Their cache key ([`weights_key`]).
    pub key: u128,
    /// Where they came from.
    pub source: WeightsSource,
    /// The cache file, when a cache folder was given.
    pub path: Option<PathBuf>,
}

/// One bounded biharmonic weight field per skin deformer of `scene`, in deformer order: each
/// computed over the scene's compiled brushes and that skin's rest joints with its
/// [`WeightSettings`](super::WeightSettings). With a `cache_dir`, a field whose key matches a
/// valid cache file is read from it; the others are computed and stored there. `progress` gets the
/// fraction done, from 0 to 1.
pub fn scene_weights(
    scene: &Scene,
    cache_dir: Option<&Path>,
    progress: &mut dyn FnMut(f32),
) -> Result<Vec<SharedWeights>, RigError> {
    Ok(skin_weights(scene, cache_dir, progress)?
        .into_iter()
        .map(|s| s.weights as SharedWeights)
        .collect())
}

/// [`scene_weights`] with each field's key and origin.
///
/// A cache file that cannot be written is not an error: the weights are right either way, and
/// the next run computes them again.
pub fn skin_weights(
    scene: &Scene,
    cache_dir: Option<&Path>,
    progress: &mut dyn FnMut(f32),
) -> Result<Vec<SkinWeights>, RigError> {
    progress(0.0);
    let skins: Vec<_> = scene
        .deformers
        .iter()
        .enumerate()
        .filter_map(|(i, d)| match d {
            Deformer::Skin(skin) => Some((i, skin)),
            _ => None,
        })
        .collect();
    if skins.is_empty() {
        progress(1.0);
        return Ok(Vec::new());
    }
    let program = scene.compile()?;
    let n = skins.len() as f32;
    let mut out = Vec::with_capacity(skins.len());
    for (s, (index, skin)) in skins.into_iter().enumerate() {
        let (key, path) = key_and_path(&program, skin, cache_dir);
        if let Some(weights) = path.as_deref().and_then(|p| read(p, key)) {
            out.push(SkinWeights {
                deformer: index,
                weights: Arc::new(weights),
                key,
                source: WeightsSource::Cache,
                path,
            });
            progress((s + 1) as f32 / n);
            continue;
        }
        let mut part = |f: f32| progress((s as f32 + f.clamp(0.0, 1.0)) / n);
        out.push(compute(
            &program,
            (index, skin),
            cache_dir,
            &mut part,
            &|| false,
        )?);
    }
    progress(1.0);
    Ok(out)
}

/// The weights of the skin at `scene.deformers[index]`, computed now whatever the cache holds
/// (a person asked for them), and stored in `cache_dir` when one is given, where
/// [`skin_weights`] and [`scene_weights`] then find them: the same weights every consumer skins
/// with. `progress` gets the fraction done, from 0 to 1, driven by the solver's iterations;
/// once `cancelled` returns true the solve stops within one iteration with
/// [`BbwError::Cancelled`](super::BbwError::Cancelled) and nothing is stored.
///
/// [`RigError::NoSkin`] when that deformer is not a skin.
pub fn compute_skin_weights(
    scene: &Scene,
    index: usize,
    cache_dir: Option<&Path>,
    progress: &mut dyn FnMut(f32),
    cancelled: Cancelled<'_>,
) -> Result<SkinWeights, RigError> {
    let Some(Deformer::Skin(skin)) = scene.deformers.get(index) else {
        return Err(RigError::NoSkin);
    };
    let program = scene.compile()?;
    compute(&program, (index, skin), cache_dir, progress, cancelled)
}

/// Computes one skin's weights over `program` and stores them in the cache (not fatal when it
/// cannot: a read-only or full disk only costs time).
fn compute(
    program: &Program,
    (index, skin): (usize, &Skin),
    cache_dir: Option<&Path>,
    progress: &mut dyn FnMut(f32),
    cancelled: Cancelled<'_>,
) -> Result<SkinWeights, RigError> {
    let (key, path) = key_and_path(program, skin, cache_dir);
    let weights = solve_bbw_cancellable(program, skin, &skin.weights.bbw(), progress, cancelled)
        .map_err(|error| RigError::Weights { index, error })?
        .weights;
    if let Some(p) = &path {
        let _ = write(p, key, &weights);
    }
    Ok(SkinWeights {
        deformer: index,
        weights: Arc::new(weights),
        key,
        source: WeightsSource::Computed,
        path,
    })
}

/// The cache key of `skin`'s weights over `program` and its file in `cache_dir`.
fn key_and_path(
    program: &Program,
    skin: &Skin,
    cache_dir: Option<&Path>,
) -> (u128, Option<PathBuf>) {
    let key = weights_key(program, skin, &skin.weights.bbw());
    (key, cache_dir.map(|d| cache_path(d, key)))
}
