//! The steps of `sinew render` that the editor's File → Export menu runs too, so both write the
//! same file for the same scene: pose, then choose the method on the posed scene, then draw it
//! ([`posed`]); write a still ([`write_still`]); write a numbered frame sequence
//! ([`write_frames`]).

use super::animation::{FrameRange, frame_file_name, pose};
use anyhow::{Context, Result};
use sinew_core::scene::Scene;
use sinew_core::trace::antialias::Antialiased;
use sinew_core::trace::method::Method;
use std::path::Path;

/// `scene` (loaded from `file`) posed by `clip` at `time` seconds when a time is given, the
/// method `choose` picks for the posed scene, and the scene that method draws
/// ([`crate::drawn::scene_for`]).
pub fn posed(
    scene: &Scene,
    file: &str,
    clip: Option<&str>,
    time: Option<f32>,
    choose: &dyn Fn(&Scene) -> Result<Method>,
) -> Result<(Scene, Method)> {
    let mut posed = scene.clone();
    if let Some(time) = time {
        pose(&mut posed, file, clip, time)?;
    }
    let method = choose(&posed)?;
    Ok((crate::drawn::scene_for(&posed, method), method))
}

/// Writes `still`'s colours to `path` as an sRGB PNG.
pub fn write_still(path: &Path, still: &Antialiased) -> Result<()> {
    let image = &still.render.render;
    crate::outputs::write_png(path, image.width, image.height, &image.to_srgb8())
}

/// Renders frames `range` of `scene` (loaded from `file`) posed by `clip` into `dir` as
/// numbered PNGs (`frame_0000.png`, …): `choose` picks each frame's method from its posed scene
/// and `render` draws it; `written` hears of each frame written and returns `false` to stop
/// there. Returns how many frames were written.
#[allow(clippy::too_many_arguments)]
pub fn write_frames(
    scene: &Scene,
    file: &str,
    clip: Option<&str>,
    range: FrameRange,
    dir: &Path,
    choose: &dyn Fn(&Scene) -> Result<Method>,
    render: &mut dyn FnMut(&Scene, Method) -> Result<Antialiased>,
    written: &mut dyn FnMut(u32) -> bool,
) -> Result<u32> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("could not create the folder {}", dir.display()))?;
    let mut count = 0;
    for frame in range.frames() {
        let mut posed = scene.clone();
        pose(&mut posed, file, clip, scene.render.frame_time(frame))?;
        let method = choose(&posed)?;
        let still = render(&posed, method).with_context(|| {
            format!(
                "{file}: could not render frame {frame} with method {}",
                method.name()
            )
        })?;
        write_still(&dir.join(frame_file_name(frame, range.last)), &still)?;
        count += 1;
        if !written(frame) {
            break;
        }
    }
    Ok(count)
}
