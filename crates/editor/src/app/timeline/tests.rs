use super::*;
use crate::app::editor_state::Persisted;
use glam::Quat;
use sinew_core::rig::Track;

/// The arm with its elbow at rest and a clip "bend" turning it a quarter turn about z in 1 s.
fn arm() -> Scene {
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

fn skin(scene: &Scene) -> &Skin {
    skin_at(scene, 0)
}

#[test]
fn the_drawn_scene_is_posed_only_once_a_clip_is_chosen() {
    let scene = arm();
    let mut state = EditorState::for_scene(&scene, Persisted::default());
    state.timeline.set_time(0.5);
    assert_eq!(
        state.drawn_scene(&scene).as_ref(),
        Some(&scene),
        "no clip: the authored pose"
    );
    state.timeline.clip = Some("bend".into());
    let drawn = state.drawn_scene(&scene).unwrap();
    let mut expected = scene.clone();
    sinew_core::rig::pose_scene(&mut expected, Some("bend"), 0.5).unwrap();
    assert_eq!(drawn, expected, "as `sinew render --clip bend --time 0.5`");
    let elbow = skin(&drawn).joints[1].posed.rotation;
    let eighth = Quat::from_rotation_z(std::f32::consts::FRAC_PI_4);
    assert!(elbow.angle_between(eighth) < 1e-5, "{elbow}");
}

#[test]
fn i_keys_the_selected_joints_or_every_joint_when_none_is() {
    let mut scene = arm();
    let mut state = EditorState::for_scene(&scene, Persisted::default());
    insert_key(&mut scene, &mut state);
    assert!(
        state.notice.as_deref().unwrap().contains("choose a clip"),
        "{:?}",
        state.notice
    );
    assert_eq!(scene, arm(), "nothing keyed without a clip");
    state.timeline.clip = Some("bend".into());
    state.timeline.set_time(0.25);
    state.selected_joints.insert(skin(&scene).joints[0].id);
    insert_key(&mut scene, &mut state);
    let tracks = &skin(&scene).clips[0].tracks;
    assert_eq!(tracks.len(), 2);
    assert_eq!(tracks[1].joint, "shoulder");
    assert_eq!(tracks[0].times, vec![0.0, 1.0], "the elbow is not selected");
    state.selected_joints.clear();
    state.timeline.set_time(0.5);
    insert_key(&mut scene, &mut state);
    let tracks = &skin(&scene).clips[0].tracks;
    assert_eq!(tracks[0].times, vec![0.0, 0.5, 1.0]);
    assert_eq!(tracks[1].times, vec![0.25, 0.5]);
    assert_eq!(state.notice.as_deref(), Some("keyed 2 joints at frame 12"));
}

#[test]
fn space_plays_the_first_clip_when_none_is_chosen() {
    let scene = arm();
    let mut state = EditorState::for_scene(&scene, Persisted::default());
    toggle_play(&scene, &mut state);
    assert!(state.timeline.playback.playing);
    assert_eq!(state.timeline.clip.as_deref(), Some("bend"));
    toggle_play(&scene, &mut state);
    assert!(!state.timeline.playback.playing);
    let mut bare = scene;
    bare.deformers.clear();
    toggle_play(&bare, &mut state);
    assert!(!state.timeline.playback.playing);
    assert!(state.notice.as_deref().unwrap().contains("no skin"));
}
