//! The animation timeline: which clip of the skin poses the viewport and at what time, playback,
//! and key edits (insert, move, delete; a new clip), each one undo step through the loader's
//! validation.
//!
//! The skin is the deformer panel's selected deformer when that is a skin, else the scene's
//! first skin. The chosen clip and the time are editor state (never saved); with no clip chosen
//! the viewport draws the authored pose, as before the timeline existed. The drawn scene is the
//! scene with that skin posed by the clip at the current time ([`Timeline::pose`], called from
//! [`EditorState::drawn_scene`]), so the viewport, the GPU viewport and picking all see the
//! frame shown.

mod bar;
mod keyframes;
mod panel;
mod playback;

pub use bar::TimeAxis;
pub use keyframes::{KeyError, SAME_TIME, key_times};
pub use panel::timeline_ui;
pub use playback::Playback;

use super::check;
use super::editor_state::EditorState;
use bar::BarDrag;
use eframe::egui::{self, Key, Modifiers};
use playback::frame_of;
use sinew_core::deform::{Deformer, Skin};
use sinew_core::id::DeformerId;
use sinew_core::rig::Clip;
use sinew_core::scene::Scene;
use sinew_core::validate::ValidationError;
use std::time::Duration;

/// Seconds the bar spans, and playback loops over, for a clip without keys.
pub const EMPTY_CLIP_SPAN: f32 = 1.0;

/// The timeline's state: the chosen clip, the current time, playback, the selected key.
#[derive(Debug, Clone, Default)]
pub struct Timeline {
    /// The clip that poses the drawn scene, by name; `None`: the authored pose.
    pub clip: Option<String>,
    /// The current time, in seconds.
    pub time: f32,
    /// Play/pause, loop, and the count of images drawn while playing.
    pub playback: Playback,
    /// The selected key's time (X/Delete over the timeline deletes the keys there).
    pub selected_key: Option<f32>,
    /// The last frame rate the loader refused, with its message.
    pub rate_error: Option<ValidationError>,
    /// The scrub bar's axis as last drawn.
    axis: Option<TimeAxis>,
    /// The panel's area as last drawn, for X/Delete while it is hovered.
    rect: Option<egui::Rect>,
    /// A press on the scrub bar in progress.
    drag: Option<BarDrag>,
}

impl Timeline {
    /// Where times lie on the scrub bar as last drawn (`None` before the panel was shown).
    pub fn axis(&self) -> Option<TimeAxis> {
        self.axis
    }

    /// Goes to `time` (at least 0), playing on from there when playing.
    pub fn set_time(&mut self, time: f32) {
        self.time = time.max(0.0);
        self.playback.seek(self.time);
    }

    /// The chosen clip's index in `skin`, when it has a clip of that name.
    pub fn clip_index(&self, skin: &Skin) -> Option<usize> {
        self.clip.as_deref().and_then(|name| skin.clip_index(name))
    }

    /// Poses, in `drawn` (the scene the viewport draws, made from `scene`), the timeline's skin
    /// by the chosen clip at the current time; `selected` is the deformer panel's selection.
    pub fn pose(&self, scene: &Scene, selected: Option<DeformerId>, drawn: &mut Scene) {
        let Some(index) = skin_index(scene, selected) else {
            return;
        };
        let id = scene.deformers[index].id();
        if let Some(Deformer::Skin(skin)) = drawn.deformers.iter_mut().find(|d| d.id() == id)
            && let Some(clip) = self.clip_index(skin)
        {
            *skin = skin.posed_at(clip, self.time);
        }
    }
}

/// The index in `scene.deformers` of the skin the timeline works on: `selected` when it is a
/// skin, else the first skin.
pub fn skin_index(scene: &Scene, selected: Option<DeformerId>) -> Option<usize> {
    let is_skin = |d: &Deformer| matches!(d, Deformer::Skin(_));
    selected
        .and_then(|id| {
            scene
                .deformers
                .iter()
                .position(|d| d.id() == id && is_skin(d))
        })
        .or_else(|| scene.deformers.iter().position(is_skin))
}

/// The skin at `index`.
fn skin_at(scene: &Scene, index: usize) -> &Skin {
    match &scene.deformers[index] {
        Deformer::Skin(skin) => skin,
        _ => unreachable!("skin_index only returns skins"),
    }
}

/// The time the bar spans and playback loops over: the clip's last key, or
/// [`EMPTY_CLIP_SPAN`] for a clip without keys.
pub fn span(clip: &Clip) -> f32 {
    let d = clip.duration();
    if d > 0.0 { d } else { EMPTY_CLIP_SPAN }
}

/// The timeline's skin, its index and the chosen clip's index, with a message saying what is
/// missing otherwise.
fn target(scene: &Scene, state: &EditorState) -> Result<(usize, usize), String> {
    let index = skin_index(scene, state.deformer)
        .ok_or("the scene has no skin: nothing to animate (import a rigged glTF file)")?;
    let clip = state
        .timeline
        .clip_index(skin_at(scene, index))
        .ok_or("choose a clip in the timeline (or make one with New clip)")?;
    Ok((index, clip))
}

/// Puts `skin` at `index` when the scene with it passes the loader's validation.
fn commit_skin(scene: &mut Scene, index: usize, skin: Skin) -> Result<(), ValidationError> {
    check::commit(scene, |s| s.deformers[index] = Deformer::Skin(skin))
}

/// Space: plays or pauses. With no clip chosen, plays the skin's first clip.
pub fn toggle_play(scene: &Scene, state: &mut EditorState) {
    if state.timeline.playback.playing {
        state.timeline.playback.pause();
        return;
    }
    let Some(index) = skin_index(scene, state.deformer) else {
        state.notice = Some("nothing to play: the scene has no skin".to_owned());
        return;
    };
    let skin = skin_at(scene, index);
    if state.timeline.clip_index(skin).is_none() {
        match skin.clips.first() {
            Some(first) => state.timeline.clip = Some(first.name.clone()),
            None => {
                state.notice = Some("nothing to play: the skin has no clips".to_owned());
                return;
            }
        }
    }
    let clip = state.timeline.clip_index(skin).expect("chosen above");
    let end = span(&skin.clips[clip]);
    let time = state.timeline.time;
    state.timeline.playback.play(time, end);
}

/// I: keys the selected joints (every joint of the skin when none is selected) at the current
/// time in the chosen clip, holding the pose they are drawn in. One undo step.
pub fn insert_key(scene: &mut Scene, state: &mut EditorState) {
    let (index, clip) = match target(scene, state) {
        Ok(t) => t,
        Err(message) => {
            state.notice = Some(format!("cannot insert a key: {message}"));
            return;
        }
    };
    let skin = skin_at(scene, index);
    let joints: Vec<usize> = (0..skin.joints.len())
        .filter(|&j| {
            state.selected_joints.is_empty() || state.selected_joints.contains(&skin.joints[j].id)
        })
        .collect();
    if joints.is_empty() {
        state.notice = Some("cannot insert a key: no selected joint is in this skin".to_owned());
        return;
    }
    let time = state.timeline.time;
    let keyed = keyframes::insert_key(skin, clip, &joints, time);
    let rate = scene.render.frame_rate;
    state.notice = Some(match commit_skin(scene, index, keyed) {
        Ok(()) => {
            state.timeline.selected_key = Some(time);
            let n = joints.len();
            format!(
                "keyed {n} joint{} at frame {}",
                if n == 1 { "" } else { "s" },
                frame_of(time, rate)
            )
        }
        Err(e) => format!("cannot insert a key: {e}"),
    });
}

/// Applies `edit` to a copy of the chosen clip and commits it; `what` names the edit in a
/// refusal.
fn edit_clip(
    scene: &mut Scene,
    state: &mut EditorState,
    what: &str,
    edit: impl FnOnce(&mut Clip) -> Result<(), KeyError>,
) -> bool {
    let result = target(scene, state).and_then(|(index, clip)| {
        let mut skin = skin_at(scene, index).clone();
        edit(&mut skin.clips[clip]).map_err(|e| e.to_string())?;
        commit_skin(scene, index, skin).map_err(|e| e.to_string())
    });
    if let Err(message) = &result {
        state.notice = Some(format!("cannot {what}: {message}"));
    }
    result.is_ok()
}

/// X/Delete over the timeline, or Delete key: deletes the keys at the selected key's time. One
/// undo step.
pub fn delete_selected_key(scene: &mut Scene, state: &mut EditorState) {
    let Some(at) = state.timeline.selected_key else {
        state.notice = Some("cannot delete a key: no key is selected".to_owned());
        return;
    };
    let deleted = edit_clip(scene, state, "delete the key", |clip| {
        keyframes::delete_keys(clip, at).map(|_| ())
    });
    if deleted {
        state.timeline.selected_key = None;
    }
}

/// A dragged key released: moves the keys at `from` to `to`. One undo step.
pub fn move_key(scene: &mut Scene, state: &mut EditorState, from: f32, to: f32) {
    if edit_clip(scene, state, "move the key", |clip| {
        keyframes::move_keys(clip, from, to)
    }) {
        state.timeline.selected_key = Some(to);
    }
}

/// New clip: adds an empty clip to the skin and chooses it. One undo step.
pub fn new_clip(scene: &mut Scene, state: &mut EditorState) {
    let Some(index) = skin_index(scene, state.deformer) else {
        state.notice = Some("cannot add a clip: the scene has no skin".to_owned());
        return;
    };
    let mut skin = skin_at(scene, index).clone();
    let name = keyframes::new_clip_name(&skin);
    skin.clips.push(Clip {
        name: name.clone(),
        tracks: Vec::new(),
    });
    match commit_skin(scene, index, skin) {
        Ok(()) => {
            state.timeline.clip = Some(name);
            state.timeline.selected_key = None;
            state.timeline.set_time(0.0);
        }
        Err(e) => state.notice = Some(format!("cannot add a clip: {e}")),
    }
}

/// The frame rate typed or dragged in the timeline, through the loader's validation.
pub fn set_frame_rate(scene: &mut Scene, state: &mut EditorState, rate: f32) {
    state.timeline.rate_error = check::commit(scene, |s| s.render.frame_rate = rate).err();
}

/// The timeline's keys, taken before the other shortcuts: Space plays or pauses, I inserts a
/// key, X and Delete delete the selected key while the pointer is over the timeline (elsewhere
/// they stay the brush shortcuts). Nothing is taken while a text field has the keyboard.
pub fn keys(ctx: &egui::Context, scene: &mut Scene, state: &mut EditorState) {
    // The panel sets its area again when it is drawn this frame.
    let rect = state.timeline.rect.take();
    if ctx.egui_wants_keyboard_input() {
        return;
    }
    let pressed = |key| ctx.input_mut(|i| i.consume_key(Modifiers::NONE, key));
    if pressed(Key::Space) {
        toggle_play(scene, state);
    }
    if pressed(Key::I) {
        insert_key(scene, state);
    }
    let hovered = rect.is_some_and(|r| ctx.pointer_hover_pos().is_some_and(|p| r.contains(p)));
    if hovered && (pressed(Key::X) || pressed(Key::Delete)) {
        delete_selected_key(scene, state);
    }
}

/// Once a frame, before the panels: advances playback with the UI's clock (asking for the next
/// frame in time) and counts the viewport's images (`shown`: request and downscale of the one
/// shown now) for the status bar.
pub fn tick(
    ctx: &egui::Context,
    scene: &Scene,
    state: &mut EditorState,
    shown: Option<(u64, u32)>,
) {
    let now = ctx.input(|i| i.time);
    let rate = scene.render.frame_rate;
    let end = skin_index(scene, state.deformer).and_then(|index| {
        let skin = skin_at(scene, index);
        state
            .timeline
            .clip_index(skin)
            .map(|c| span(&skin.clips[c]))
    });
    let timeline = &mut state.timeline;
    match end {
        Some(end) => {
            if let Some(time) = timeline.playback.advance(now, end, rate) {
                timeline.time = time;
                ctx.request_repaint_after(Duration::from_secs_f32(1.0 / rate.max(1.0)));
            }
        }
        // The clip went (an undo): nothing plays.
        None => timeline.playback.pause(),
    }
    timeline.playback.observe(now, shown);
}

/// The status bar's words while playing.
pub fn status(state: &EditorState) -> Option<String> {
    state.timeline.playback.status()
}

#[cfg(test)]
mod tests;
