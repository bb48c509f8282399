//! Rigging: animation clips that pose a skeleton, and skinning weights computed from the shape
//! and its skeleton.
//!
//! The skeleton itself is the [`Skin`](crate::deform::Skin) deformer's joint list; [`Clip`]s
//! (in `animation`) pose it over time.
//!
//! [`bounded_biharmonic_weights`] computes bounded biharmonic weights (Jacobson et al. 2011)
//! volumetrically on a regular grid over the shape and returns them as a [`GridWeights`]
//! field, ready for [`SkinDeformer`](crate::deform::SkinDeformer).
//!
//! The grid covers the program's bounds (padded by two cells) with cubic cells,
//! [`BbwSettings::resolution`] of them along the longest axis. The *active* nodes are those where
//! the field is below one cell diagonal times the program's Lipschitz bound: the shape's interior
//! plus a shell about a cell thick, so that trilinear sampling at the surface only mixes solved
//! nodes. Each joint is a bone: the segments from its rest position to its children's, or, for a
//! leaf, a short segment continuing its parent's direction. An active node is a *handle* of the
//! bone nearest to it when that bone is within half a cell diagonal (so every point of a bone
//! inside the shape has a handle node).
//!
//! For each bone `j` the weight `w_j` minimises the discrete biharmonic energy `½ wᵀ Q w`,
//! `Q = LᵀL`, with `L` the 7-point graph Laplacian of the active nodes (Neumann at the boundary of
//! the active set: only active neighbours count, the diagonal is the degree). On a regular grid
//! the lumped mass matrix is a multiple of the identity, so it is left out (it scales the energy
//! only). Constraints: `w_j = 1` on bone `j`'s handles, `0` on the other bones' handles, and
//! `0 ≤ w_j ≤ 1` everywhere. The bounds are enforced by a primal active-set method: solve the
//! equality-constrained problem on the free nodes with a sparse Cholesky factorization (faer),
//! move nodes that leave `[0, 1]` onto their bound, release bound nodes whose multiplier (the
//! energy gradient) has the wrong sign, and repeat until neither happens. Nothing is clamped
//! after an unconstrained solve. Finally each node's weights are divided by their sum, and the
//! grid keeps each node's four largest, renormalised ([`GridWeights`]): the one weight field the
//! CPU skin, the GPU and the glTF export all use. [`BbwReport`] counts the pruned nodes.
//!
//! [`scene_weights`] gives a scene's skins their weights through an on-disk cache keyed by
//! [`weights_key`]; [`pose_scene`] poses a scene's skins from their clips.
//!
//! [`GridWeights`]: crate::deform::GridWeights

mod animation;
mod bbw;
mod cache;
mod error;
mod key;
mod pose;
mod scene_weights;
mod settings;

pub use animation::{Clip, Interpolation, MAX_TRACK_KEYS, Track};
pub use bbw::{
    BbwError, BbwReport, BbwSettings, BbwSolution, MAX_SOLVE_BYTES, MAX_SOLVE_WORK,
    bounded_biharmonic_weights, factorization_work, solve_bbw, solve_bbw_cancellable, solve_bytes,
};
pub use cache::{cache_path, default_cache_dir};
pub use error::RigError;
pub use key::{WEIGHTS_FORMAT_VERSION, weights_key};
pub use pose::pose_scene;
pub use scene_weights::{
    SkinWeights, WeightsSource, compute_skin_weights, scene_weights, skin_weights,
};
pub use settings::{MAX_WEIGHT_RESOLUTION, MIN_WEIGHT_RESOLUTION, WeightSettings};

#[cfg(test)]
mod tests;
