//! Posing a whole scene from its animation clips.

use super::RigError;
use crate::deform::Deformer;
use crate::scene::Scene;

/// Poses every skin deformer of `scene` by its clip `clip` (`None`: each skin's first clip) at
/// `time` seconds, writing the joints' `posed` transforms.
///
/// Joints the clip does not animate keep their authored posed transform; times outside the clip
/// clamp to its first or last key. Errors when the scene has no skin, a skin has no clips, a skin
/// has no clip of that name (the error names it and lists the skin's clips), or the time is not
/// finite; the scene is left unchanged then.
pub fn pose_scene(scene: &mut Scene, clip: Option<&str>, time: f32) -> Result<(), RigError> {
    if !time.is_finite() {
        return Err(RigError::BadTime(time));
    }
    let mut chosen = Vec::new();
    for (index, deformer) in scene.deformers.iter().enumerate() {
        let Deformer::Skin(skin) = deformer else {
            continue;
        };
        if skin.clips.is_empty() {
            return Err(RigError::NoClips { index });
        }
        let c = match clip {
            None => 0,
            Some(name) => skin.clip_index(name).ok_or_else(|| RigError::UnknownClip {
                name: name.to_owned(),
                index,
                available: skin
                    .clips
                    .iter()
                    .map(|c| format!("{:?}", c.name))
                    .collect::<Vec<_>>()
                    .join(", "),
            })?,
        };
        chosen.push((index, c));
    }
    if chosen.is_empty() {
        return Err(RigError::NoSkin);
    }
    for (index, c) in chosen {
        if let Deformer::Skin(skin) = &mut scene.deformers[index] {
            *skin = skin.posed_at(c, time);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
