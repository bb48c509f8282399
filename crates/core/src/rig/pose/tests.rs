use glam::{Quat, Vec3};

use super::*;
use crate::deform::Skin;

fn scene(skin: &str) -> Scene {
    let text = format!(
        "Scene(version: 1, brushes: [Brush(shape: Capsule(a: (0.0, 0.0, 0.0), b: (2.0, 0.0, 0.0), radius: 0.2))],
         deformers: [Twist(Twist(rate: 0.1)), Skin(Skin({skin}))])"
    );
    Scene::from_ron(&text, "arm.ron").unwrap_or_else(|e| panic!("{e}"))
}

const JOINTS: &str = "joints: [Joint(name: \"root\"), Joint(name: \"elbow\", parent: Some(0), rest: Pose(translation: (1.0, 0.0, 0.0)))]";

fn clips() -> String {
    let half = std::f32::consts::FRAC_1_SQRT_2;
    format!(
        "{JOINTS}, clips: [
          Clip(name: \"bend\", tracks: [Track(joint: \"elbow\", times: [0.0, 1.0],
            rotations: [(0.0, 0.0, 0.0, 1.0), (0.0, 0.0, {half}, {half})])]),
          Clip(name: \"lift\", tracks: [Track(joint: \"root\", times: [0.0, 2.0],
            translations: [(0.0, 0.0, 0.0), (0.0, 1.0, 0.0)])]),
        ]"
    )
}

fn skin(scene: &Scene) -> &Skin {
    match &scene.deformers[1] {
        Deformer::Skin(s) => s,
        other => panic!("expected the skin, found {other:?}"),
    }
}

#[test]
fn poses_by_the_named_or_first_clip() {
    let mut s = scene(&clips());
    pose_scene(&mut s, None, 0.5).unwrap();
    let elbow = skin(&s).joints[1].posed;
    let want = Quat::from_rotation_z(std::f32::consts::FRAC_PI_4);
    assert!(elbow.rotation.angle_between(want) < 1e-4, "{elbow:?}");
    // Translation stays the rest's: the track has only rotations.
    assert_eq!(elbow.translation, Vec3::X);
    // The other deformer is untouched.
    assert_eq!(s.deformers[0], scene(&clips()).deformers[0]);

    let mut s = scene(&clips());
    pose_scene(&mut s, Some("lift"), 1.0).unwrap();
    assert!((skin(&s).joints[0].posed.translation - Vec3::new(0.0, 0.5, 0.0)).length() < 1e-6);
    assert_eq!(skin(&s).joints[1].posed, skin(&s).joints[1].rest);
    // Times past the end clamp to the last key.
    pose_scene(&mut s, Some("lift"), 9.0).unwrap();
    assert_eq!(skin(&s).joints[0].posed.translation, Vec3::Y);
}

#[test]
fn errors_say_what_is_missing() {
    let mut s = scene(&clips());
    let e = pose_scene(&mut s, Some("wave"), 0.0)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no clip named \"wave\"") && e.contains("\"bend\", \"lift\""),
        "{e}"
    );
    assert_eq!(s, scene(&clips()), "a failed pose changed the scene");
    let e = pose_scene(&mut s, None, f32::NAN).unwrap_err().to_string();
    assert!(e.contains("finite number of seconds"), "{e}");

    let mut bare = scene(JOINTS);
    let e = pose_scene(&mut bare, None, 0.0).unwrap_err().to_string();
    assert!(
        e.contains("deformers[1] is a skin without animation clips"),
        "{e}"
    );

    let mut none = Scene::from_ron(
        "Scene(version: 1, brushes: [Brush(shape: Sphere(radius: 1.0))])",
        "s.ron",
    )
    .unwrap();
    let e = pose_scene(&mut none, None, 0.0).unwrap_err().to_string();
    assert!(e.contains("no skeleton to pose"), "{e}");
}
