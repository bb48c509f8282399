//! The animation timeline through the real app with kittest: choose a clip, scrub and check the
//! pose drawn at that frame, play and pause with Space, insert a key with I, drag a key, delete
//! it with X over the timeline, add a clip, edit the frame rate through the loader's check; each
//! project change one undo step. And a snapshot of the timeline on the posed arm.

use crate::common;

use common::{click_at, scene, snapshot};
use eframe::egui::{self, Key, Modifiers, PointerButton, Pos2, accesskit::Role};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::Quat;
use sinew_core::deform::{Deformer, Skin};
use sinew_core::rig::{Clip, Track};
use sinew_core::scene::Scene;
use sinew_editor::app::timeline::TimeAxis;
use sinew_editor::app::{Panels, Persisted, Project, SinewApp};

/// The arm with its elbow at rest (drawn undeformed, fast) and a clip "bend" that turns the
/// elbow a quarter turn about z over one second (24 frames).
fn arm_scene() -> Scene {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/deformed/arm-skin.ron"
    );
    let mut scene = Scene::load(std::path::Path::new(path)).expect("the arm loads");
    let Deformer::Skin(skin) = &mut scene.deformers[0] else {
        panic!("the arm's deformer is its skin")
    };
    skin.joints[1].posed = skin.joints[1].rest;
    skin.clips.push(Clip {
        name: "bend".into(),
        tracks: vec![Track {
            joint: "elbow".into(),
            times: vec![0.0, 1.0],
            rotations: vec![
                Quat::IDENTITY,
                Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
            ],
            ..Track::default()
        }],
    });
    scene
}

/// Only the timeline open.
fn persisted() -> Persisted {
    Persisted {
        panels: Panels {
            outliner: false,
            properties: false,
            history: false,
            deformers: false,
            timeline: true,
        },
        ..Persisted::default()
    }
}

/// Wide enough for the timeline's row of controls; the viewport is small.
const SIZE: [f32; 2] = [960.0, 380.0];

fn harness() -> Harness<'static, SinewApp> {
    let project = Project::new(arm_scene());
    let mut h = Harness::builder()
        .with_size(SIZE)
        .with_max_steps(64)
        .build_eframe(|cc| SinewApp::with_persisted(&cc.egui_ctx, project, persisted()));
    h.run();
    h
}

fn skin(s: &Scene) -> &Skin {
    match &s.deformers[0] {
        Deformer::Skin(skin) => skin,
        other => panic!("the arm's skin: {other:?}"),
    }
}

fn axis(h: &Harness<'_, SinewApp>) -> TimeAxis {
    h.state()
        .state()
        .timeline
        .axis()
        .expect("the timeline was drawn")
}

/// Picks `clip` in the timeline's clip chooser.
fn choose_clip(h: &mut Harness<'_, SinewApp>, clip: &str) {
    h.get_by_role_and_label(Role::ComboBox, "Clip").click();
    h.run();
    h.get_by_label(clip).click();
    h.run();
}

/// A press at `from`, a drag to `to` in steps, a release.
fn drag(h: &mut Harness<'_, SinewApp>, from: Pos2, to: Pos2) {
    h.event(egui::Event::PointerMoved(from));
    h.run();
    for (pressed, at) in [(true, from), (false, to)] {
        if !pressed {
            for k in 1..=6 {
                h.event(egui::Event::PointerMoved(
                    from + (to - from) * (k as f32 / 6.0),
                ));
                h.run();
            }
        }
        h.event(egui::Event::PointerButton {
            pos: at,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        });
        h.run();
    }
}

fn undo(h: &mut Harness<'_, SinewApp>) {
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
}

fn steps(h: &Harness<'_, SinewApp>) -> usize {
    h.state().history().undo_len()
}

/// The drawn elbow's rotation (the scene the viewport is asked to draw).
fn drawn_elbow(h: &Harness<'_, SinewApp>) -> Quat {
    let app = h.state();
    let drawn = app
        .state()
        .drawn_scene(&app.project().scene)
        .expect("something is drawn");
    skin(&drawn).joints[1].posed.rotation
}

#[test]
fn scrubbing_draws_the_clip_posed_at_that_frame() {
    let mut h = harness();
    assert_eq!(
        drawn_elbow(&h),
        Quat::IDENTITY,
        "no clip: the authored pose"
    );
    choose_clip(&mut h, "bend");
    let at = axis(&h).key_pos(0.5);
    click_at(&mut h, at);
    let app = h.state();
    assert_eq!(app.state().timeline.time, 0.5, "frame 12 at 24 fps");
    h.get_by_label("0.500 s of 1.000 s");
    // The pose `sinew render --clip bend --frame 12` draws.
    let mut expected = scene(&h);
    let time = expected.render.frame_time(12);
    sinew_core::rig::pose_scene(&mut expected, Some("bend"), time).unwrap();
    let drawn = app.state().drawn_scene(&app.project().scene).unwrap();
    assert_eq!(drawn, expected);
    let eighth = Quat::from_rotation_z(std::f32::consts::FRAC_PI_4);
    assert!(drawn_elbow(&h).angle_between(eighth) < 1e-5);
    assert_eq!(steps(&h), 0, "scrubbing is not a project change");
    assert_eq!(scene(&h), arm_scene());
}

#[test]
fn space_plays_with_the_clock_and_pauses() {
    let mut h = harness();
    h.key_press(Key::Space);
    h.step();
    let timeline = &h.state().state().timeline;
    assert!(timeline.playback.playing);
    assert_eq!(timeline.clip.as_deref(), Some("bend"), "the first clip");
    // kittest's clock advances 1/60 s a frame; the first frame starts the clock, so 30 frames
    // later playback is 29/60 s in: frame 11 (floor of 11.6).
    h.run_steps(30);
    let time = h.state().state().timeline.time;
    assert!((0.4..=0.55).contains(&time), "{time}");
    let frames = time * 24.0;
    assert!(
        (frames - frames.round()).abs() < 1e-3,
        "a whole frame: {frames}"
    );
    h.get_by_label_contains("fps drawn");
    h.key_press(Key::Space);
    h.step();
    let timeline = &h.state().state().timeline;
    assert!(!timeline.playback.playing);
    let paused = timeline.time;
    h.run_steps(10);
    assert_eq!(
        h.state().state().timeline.time,
        paused,
        "paused: time stays"
    );
    assert!(h.query_by_label_contains("fps drawn").is_none());
}

#[test]
fn i_keys_every_joint_when_none_is_selected_and_undo_takes_it_back() {
    let mut h = harness();
    choose_clip(&mut h, "bend");
    let at = axis(&h).key_pos(0.25);
    click_at(&mut h, at);
    let before = scene(&h);
    h.key_press(Key::I);
    h.run();
    let keyed = scene(&h);
    let tracks = &skin(&keyed).clips[0].tracks;
    assert_eq!(tracks[0].times, vec![0.0, 0.25, 1.0], "the elbow");
    assert_eq!(
        (tracks[1].joint.as_str(), &tracks[1].times),
        ("shoulder", &vec![0.25])
    );
    assert_eq!(steps(&h), 1, "one undo step");
    h.get_by_label_contains("keyed 2 joints at frame 6");
    undo(&mut h);
    assert_eq!(scene(&h), before);
}

#[test]
fn a_dragged_key_moves_and_x_over_the_timeline_deletes_it_each_one_undo_step() {
    let mut h = harness();
    choose_clip(&mut h, "bend");
    let a = axis(&h);
    let brushes = scene(&h).brushes.len();
    drag(&mut h, a.key_pos(1.0), a.key_pos(0.75));
    assert_eq!(skin(&scene(&h)).clips[0].tracks[0].times, vec![0.0, 0.75]);
    assert_eq!(steps(&h), 1, "a drag is one step");
    assert_eq!(h.state().state().timeline.selected_key, Some(0.75));
    undo(&mut h);
    assert_eq!(skin(&scene(&h)).clips[0].tracks[0].times, vec![0.0, 1.0]);

    // Select the key at 1 s, then X with the pointer over the timeline.
    click_at(&mut h, a.key_pos(1.0));
    assert_eq!(h.state().state().timeline.selected_key, Some(1.0));
    h.key_press(Key::X);
    h.run();
    let s = scene(&h);
    assert_eq!(skin(&s).clips[0].tracks[0].times, vec![0.0]);
    assert_eq!(
        s.brushes.len(),
        brushes,
        "X over the timeline deletes no brush"
    );
    undo(&mut h);
    assert_eq!(scene(&h), arm_scene());
    // The button does the same.
    click_at(&mut h, a.key_pos(0.0));
    h.get_by_role_and_label(Role::Button, "Delete key").click();
    h.run();
    assert_eq!(skin(&scene(&h)).clips[0].tracks[0].times, vec![1.0]);
    undo(&mut h);
    assert_eq!(scene(&h), arm_scene());
}

#[test]
fn new_clip_and_the_frame_rate_are_undo_steps_and_the_rate_is_checked() {
    let mut h = harness();
    h.get_by_role_and_label(Role::Button, "New clip").click();
    h.run();
    let clips: Vec<String> = skin(&scene(&h))
        .clips
        .iter()
        .map(|c| c.name.clone())
        .collect();
    assert_eq!(clips, ["bend", "clip"]);
    assert_eq!(h.state().state().timeline.clip.as_deref(), Some("clip"));
    assert_eq!(steps(&h), 1);
    undo(&mut h);
    assert_eq!(scene(&h), arm_scene());
    assert_eq!(h.state().state().timeline.clip, None, "the clip went");

    for (typed, rate) in [("30", 30.0), ("0", 30.0)] {
        h.get_by_label("Frame rate").focus();
        h.run();
        h.event(egui::Event::Text(typed.into()));
        h.run();
        h.key_press(Key::Enter);
        h.run();
        assert_eq!(scene(&h).render.frame_rate, rate, "typed {typed}");
    }
    h.get_by_label("render.frame_rate: must be greater than 0, found 0");
    undo(&mut h);
    assert_eq!(scene(&h), arm_scene());
}

#[test]
fn snapshot_of_the_timeline() {
    let mut h = Harness::builder()
        .with_size(common::SIZE)
        .with_max_steps(64)
        .wgpu()
        .with_render_cursor(false)
        .build_eframe(|cc| {
            let mut persisted = persisted();
            persisted.panels.outliner = true;
            SinewApp::with_persisted(&cc.egui_ctx, Project::new(arm_scene()), persisted)
        });
    h.run();
    choose_clip(&mut h, "bend");
    // Scrub to frame 12, then select the key at 1 s (a click on a key does not move the time).
    let a = axis(&h);
    click_at(&mut h, a.key_pos(0.5));
    click_at(&mut h, a.key_pos(1.0));
    // Off the bar, so no hover highlight is in the picture.
    h.event(egui::Event::PointerMoved(Pos2::new(450.0, 150.0)));
    h.run();
    snapshot(&mut h, "timeline");
}
