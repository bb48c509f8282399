//! What an import could not carry over exactly, for the person to read.

/// Something an import changed, approximated or left out; the import still succeeded.
#[derive(Debug, Clone, PartialEq)]
pub enum ImportWarning {
    /// A joint node had no name (or a blank one), or the same name as an earlier joint.
    Renamed {
        /// The node index.
        node: usize,
        /// The name given to it.
        name: String,
    },
    /// A joint's transform carries a scale other than 1. sinew joints have no scale: positions are
    /// kept (the scale is baked into bone lengths and translation keys), the scale itself dropped.
    Scale {
        /// The joint.
        joint: String,
        /// The scale along each axis of its global transform.
        scale: [f32; 3],
        /// Whether the axes differ (a non-uniform scale, which cannot be baked exactly).
        non_uniform: bool,
    },
    /// The skin has no inverse bind matrices, so the rest pose is the nodes' own transforms.
    NoInverseBindMatrices,
    /// The bind pose (inverse bind matrices) differs from the nodes' transforms: the rest pose is
    /// the bind pose and the nodes' transforms become the authored pose.
    BindPoseDiffers {
        /// Joints that differ.
        joints: usize,
        /// The first of them.
        first: String,
        /// Largest distance between a joint's bind and node position.
        distance: f32,
    },
    /// A joint sat at its parent's origin (a zero-length bone, which sinew refuses); it was moved
    /// by `by` towards its children (or along the parent's +Y), and its subtree with it.
    Nudged {
        /// The joint that was moved.
        joint: String,
        /// Its parent.
        parent: String,
        /// How far it was moved, in scene units.
        by: f32,
    },
    /// Scale keys are not supported; the channel was skipped.
    ScaleChannel {
        /// The clip.
        clip: String,
        /// The joint the channel animates.
        joint: String,
    },
    /// Morph-target weight channels are not supported; they were skipped.
    MorphWeights {
        /// The clip.
        clip: String,
        /// How many channels.
        channels: usize,
    },
    /// Channels that animate nodes outside the skin were skipped.
    NonJointChannels {
        /// The clip.
        clip: String,
        /// How many channels.
        channels: usize,
    },
    /// A cubic-spline channel: its key values were kept and its tangents dropped, so it plays
    /// linearly between keys.
    CubicSpline {
        /// The clip.
        clip: String,
        /// The joint.
        joint: String,
    },
    /// A joint's rotation and translation channels differ in interpolation or key times: both were
    /// sampled at the union of their key times; a step channel mixed with a linear one plays
    /// linearly.
    Resampled {
        /// The clip.
        clip: String,
        /// The joint.
        joint: String,
        /// Whether a step channel now plays linearly.
        step_as_linear: bool,
    },
    /// A second channel for the same joint and property; only the first was kept.
    DuplicateChannel {
        /// The clip.
        clip: String,
        /// The joint.
        joint: String,
    },
    /// An animation had nothing sinew can play on this skin, so no clip was made from it.
    EmptyClip {
        /// The clip.
        clip: String,
    },
    /// An animation's name was missing or already taken.
    ClipRenamed {
        /// The animation index.
        animation: usize,
        /// The name given to it.
        name: String,
    },
    /// Merging by name: the file has a joint the scene's skeleton lacks.
    MissingJoint {
        /// The file's joint.
        joint: String,
    },
    /// Merging by name: a track of a joint the scene's skeleton lacks was dropped.
    TrackDropped {
        /// The clip.
        clip: String,
        /// The joint.
        joint: String,
    },
    /// Merging: the scene's skin already had a clip of this name; it was replaced.
    ClipReplaced {
        /// The clip.
        clip: String,
    },
}

impl std::fmt::Display for ImportWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Renamed { node, name } => {
                write!(
                    f,
                    "joint node {node} has no name, or one an earlier joint took; named it {name:?}"
                )
            }
            Self::Scale {
                joint,
                scale,
                non_uniform,
            } => write!(
                f,
                "joint {joint:?} has {} scale {scale:?}; sinew joints have no scale, so positions were kept and the scale dropped{}",
                if *non_uniform {
                    "non-uniform"
                } else {
                    "uniform"
                },
                if *non_uniform {
                    " (a non-uniform scale under rotation shears, which cannot be kept)"
                } else {
                    ""
                }
            ),
            Self::NoInverseBindMatrices => write!(
                f,
                "the skin has no inverse bind matrices; the rest pose is the nodes' transforms"
            ),
            Self::BindPoseDiffers {
                joints,
                first,
                distance,
            } => write!(
                f,
                "{joints} joints (first {first:?}) are placed differently by the inverse bind matrices than by the nodes (up to {distance} apart); the rest pose is the bind pose, the nodes' transforms the authored pose"
            ),
            Self::Nudged { joint, parent, by } => write!(
                f,
                "joint {joint:?} sits at its parent {parent:?}'s origin (a zero-length bone); moved it (and its subtree) by {by} towards its children, or along the parent's +Y"
            ),
            Self::ScaleChannel { clip, joint } => write!(
                f,
                "clip {clip:?}: the scale channel of {joint:?} was skipped (joints have no scale)"
            ),
            Self::MorphWeights { clip, channels } => write!(
                f,
                "clip {clip:?}: {channels} morph-target weight channels were skipped"
            ),
            Self::NonJointChannels { clip, channels } => write!(
                f,
                "clip {clip:?}: {channels} channels animate nodes outside the skin and were skipped"
            ),
            Self::CubicSpline { clip, joint } => write!(
                f,
                "clip {clip:?}: {joint:?} is a cubic spline; kept its key values, dropped the tangents (plays linearly)"
            ),
            Self::Resampled {
                clip,
                joint,
                step_as_linear,
            } => write!(
                f,
                "clip {clip:?}: the rotation and translation channels of {joint:?} have different keys; sampled both at the union of their times{}",
                if *step_as_linear {
                    " (its step channel now plays linearly)"
                } else {
                    ""
                }
            ),
            Self::DuplicateChannel { clip, joint } => write!(
                f,
                "clip {clip:?}: {joint:?} has two channels for the same property; kept the first"
            ),
            Self::EmptyClip { clip } => write!(
                f,
                "animation {clip:?} animates no joint rotation or translation of this skin; skipped"
            ),
            Self::ClipRenamed { animation, name } => {
                write!(
                    f,
                    "animation {animation} has no name, or one an earlier animation took; named it {name:?}"
                )
            }
            Self::MissingJoint { joint } => write!(
                f,
                "the file's joint {joint:?} is not in the scene's skeleton"
            ),
            Self::TrackDropped { clip, joint } => write!(
                f,
                "clip {clip:?}: dropped the track of {joint:?}, which the scene's skeleton lacks"
            ),
            Self::ClipReplaced { clip } => {
                write!(f, "replaced the scene's clip {clip:?} with the file's")
            }
        }
    }
}
