//! The timeline panel (View → Timeline): play/pause, loop, the clip chooser, the current frame,
//! the frame rate, Insert key, Delete key, New clip, and the scrub bar with the clip's keys.

use super::bar::{BarInput, bar_ui};
use super::keyframes::key_times;
use super::playback::frame_of;
use super::{
    EditorState, delete_selected_key, insert_key, move_key, new_clip, set_frame_rate, skin_at,
    skin_index, span, toggle_play,
};
use eframe::egui;
use sinew_core::scene::Scene;

/// The highest frame the frame field takes.
const MAX_FRAME: u32 = 1_000_000;

/// Draws the timeline; edits go into `scene` through the loader's validation.
pub fn timeline_ui(ui: &mut egui::Ui, scene: &mut Scene, state: &mut EditorState) {
    state.timeline.rect = Some(ui.max_rect());
    let Some(index) = skin_index(scene, state.deformer) else {
        state.timeline.axis = None;
        ui.horizontal(|ui| {
            ui.strong("Timeline");
            ui.label("This scene has no skin to animate (import a rigged glTF file).");
        });
        return;
    };
    let skin = skin_at(scene, index);
    let clip = state.timeline.clip_index(skin);
    if clip.is_none() {
        // A clip undone away, or none chosen: the authored pose.
        state.timeline.clip = None;
    }
    let rate = scene.render.frame_rate;
    let keys = clip.map(|c| key_times(&skin.clips[c])).unwrap_or_default();
    let end = clip.map_or(super::EMPTY_CLIP_SPAN, |c| span(&skin.clips[c]));
    let clip_names: Vec<String> = skin.clips.iter().map(|c| c.name.clone()).collect();
    let joints = skin.joints.len();
    let selected_joints = skin
        .joints
        .iter()
        .filter(|j| state.selected_joints.contains(&j.id))
        .count();

    ui.horizontal_wrapped(|ui| {
        let playing = state.timeline.playback.playing;
        if ui
            .button(if playing { "Pause" } else { "Play" })
            .on_hover_text("Space")
            .clicked()
        {
            toggle_play(scene, state);
        }
        ui.checkbox(&mut state.timeline.playback.looping, "Loop");
        clip_chooser_ui(ui, state, &clip_names);
        if ui.button("New clip").clicked() {
            new_clip(scene, state);
        }
        ui.separator();
        frame_field_ui(ui, state, rate);
        ui.label(format!(
            "{:.3} s of {:.3} s",
            state.timeline.time,
            clip.map_or(0.0, |_| end)
        ));
        ui.separator();
        let mut new_rate = rate;
        let label = ui.label("Frame rate");
        ui.add(
            egui::DragValue::new(&mut new_rate)
                .speed(0.1)
                .max_decimals(3)
                .suffix(" fps"),
        )
        .labelled_by(label.id)
        .on_hover_text("render.frame_rate: frames per second, greater than 0 (saved)");
        if new_rate != rate {
            set_frame_rate(scene, state, new_rate);
        }
        ui.separator();
        let keyed = if selected_joints == 0 {
            format!("every joint ({joints}): no joint is selected")
        } else {
            format!("the {selected_joints} selected joints")
        };
        if ui
            .add_enabled(clip.is_some(), egui::Button::new("Insert key"))
            .on_hover_text(format!("I: keys {keyed} at this frame"))
            .clicked()
        {
            insert_key(scene, state);
        }
        let selected = state.timeline.selected_key.is_some() && clip.is_some();
        if ui
            .add_enabled(selected, egui::Button::new("Delete key"))
            .on_hover_text("X or Delete over the timeline: deletes the keys at the selected tick")
            .clicked()
        {
            delete_selected_key(scene, state);
        }
    });
    let input = BarInput {
        keys: &keys,
        selected: state.timeline.selected_key,
        time: state.timeline.time,
        end: end.max(state.timeline.time),
        rate,
    };
    let (axis, out) = bar_ui(ui, &input, &mut state.timeline.drag);
    state.timeline.axis = Some(axis);
    if let Some(select) = out.select {
        state.timeline.selected_key = select;
    }
    if let Some(time) = out.seek {
        state.timeline.set_time(time);
    }
    if let Some((from, to)) = out.move_keys {
        move_key(scene, state, from, to);
    }
    if let Some(e) = &state.timeline.rate_error {
        ui.colored_label(ui.visuals().error_fg_color, e.to_string());
    }
}

/// The clip chooser: "(authored pose)" or one of the skin's clips.
fn clip_chooser_ui(ui: &mut egui::Ui, state: &mut EditorState, names: &[String]) {
    let shown = state
        .timeline
        .clip
        .clone()
        .unwrap_or_else(|| "(authored pose)".to_owned());
    let mut chosen = state.timeline.clip.clone();
    egui::ComboBox::from_label("Clip")
        .width(110.0)
        .selected_text(shown)
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut chosen, None, "(authored pose)");
            for name in names {
                ui.selectable_value(&mut chosen, Some(name.clone()), name);
            }
        });
    if chosen != state.timeline.clip {
        state.timeline.clip = chosen;
        state.timeline.selected_key = None;
        if state.timeline.clip.is_none() {
            state.timeline.playback.pause();
        }
    }
}

/// The current frame, typed or dragged (whole frames).
fn frame_field_ui(ui: &mut egui::Ui, state: &mut EditorState, rate: f32) {
    let frame = frame_of(state.timeline.time, rate).clamp(0, i64::from(MAX_FRAME)) as u32;
    let mut typed = frame;
    let label = ui.label("Frame");
    ui.add(egui::DragValue::new(&mut typed).range(0..=MAX_FRAME))
        .labelled_by(label.id)
        .on_hover_text("the current frame: time × frame rate");
    if typed != frame {
        state
            .timeline
            .set_time((f64::from(typed) / f64::from(rate)) as f32);
    }
}
