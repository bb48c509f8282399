//! What can go wrong while posing a scene or computing its weights.

use super::BbwError;
use crate::ir::CompileError;

/// Why a scene could not be posed or given weights.
#[derive(Debug, thiserror::Error)]
pub enum RigError {
    /// Posing needs a skeleton.
    #[error(
        "the scene has no skeleton to pose: add a Skin deformer with joints and clips under `deformers`"
    )]
    NoSkin,
    /// A skin has no animation clips, so there is nothing to play.
    #[error(
        "deformers[{index}] is a skin without animation clips: add one under `clips` (or import one from glTF), or render without --clip, --frame and --time"
    )]
    NoClips {
        /// Index of the skin in the deformer list.
        index: usize,
    },
    /// A skin has no clip by the name asked for.
    #[error("deformers[{index}] has no clip named {name:?}; its clips are: {available}")]
    UnknownClip {
        /// The name asked for.
        name: String,
        /// Index of the skin in the deformer list.
        index: usize,
        /// The skin's clip names, quoted and comma-separated.
        available: String,
    },
    /// The time is not a finite number.
    #[error("the animation time must be a finite number of seconds, found {0}")]
    BadTime(f32),
    /// The brushes did not compile, so there is no shape to weigh.
    #[error(transparent)]
    Compile(#[from] CompileError),
    /// The weights of one skin could not be computed.
    #[error("could not compute the skinning weights of deformers[{index}]: {error}")]
    Weights {
        /// Index of the skin in the deformer list.
        index: usize,
        /// What the solver said (part of this error's message, not a separate source, so a
        /// printed error chain says it once).
        error: BbwError,
    },
}
