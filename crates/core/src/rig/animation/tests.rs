use glam::{Quat, Vec3};

use super::*;

fn track(interpolation: Interpolation) -> Track {
    Track {
        joint: "elbow".into(),
        interpolation,
        times: vec![1.0, 2.0, 4.0],
        rotations: vec![
            Quat::IDENTITY,
            Quat::from_rotation_z(1.0),
            // Not unit length: sampling normalizes.
            Quat::from_rotation_x(0.5) * 3.0,
        ],
        translations: vec![
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 4.0, 0.0),
        ],
    }
}

fn close(a: Quat, b: Quat) -> bool {
    a.angle_between(b) < 1e-5
}

#[test]
fn linear_tracks_slerp_rotations_and_lerp_translations() {
    let t = track(Interpolation::Linear);
    // The slerp midpoint turns half the angle.
    assert!(close(
        t.rotation_at(1.5).unwrap(),
        Quat::from_rotation_z(0.5)
    ));
    assert!(close(
        t.rotation_at(1.25).unwrap(),
        Quat::from_rotation_z(0.25)
    ));
    assert_eq!(t.translation_at(1.5), Some(Vec3::new(1.0, 0.0, 0.0)));
    assert_eq!(t.translation_at(3.0), Some(Vec3::new(2.0, 2.0, 0.0)));
    // On a key, exactly its value (normalized).
    assert!(close(
        t.rotation_at(4.0).unwrap(),
        Quat::from_rotation_x(0.5)
    ));
    let q = t.rotation_at(3.3).unwrap();
    assert!((q.length() - 1.0).abs() < 1e-6);
}

#[test]
fn slerp_takes_the_short_way_round() {
    let mut t = track(Interpolation::Linear);
    // −q is the same rotation as q; the blend must not swing through a full turn.
    t.rotations[1] = -Quat::from_rotation_z(1.0);
    assert!(close(
        t.rotation_at(1.5).unwrap(),
        Quat::from_rotation_z(0.5)
    ));
}

#[test]
fn step_tracks_hold_the_earlier_key() {
    let t = track(Interpolation::Step);
    assert!(close(t.rotation_at(1.99).unwrap(), Quat::IDENTITY));
    assert!(close(
        t.rotation_at(2.0).unwrap(),
        Quat::from_rotation_z(1.0)
    ));
    assert_eq!(t.translation_at(3.9), Some(Vec3::new(2.0, 0.0, 0.0)));
}

#[test]
fn times_outside_the_keys_clamp() {
    for interpolation in [Interpolation::Linear, Interpolation::Step] {
        let t = track(interpolation);
        assert!(close(t.rotation_at(-10.0).unwrap(), Quat::IDENTITY));
        assert_eq!(t.translation_at(0.0), Some(Vec3::ZERO));
        assert!(close(
            t.rotation_at(99.0).unwrap(),
            Quat::from_rotation_x(0.5)
        ));
        assert_eq!(t.translation_at(4.5), Some(Vec3::new(2.0, 4.0, 0.0)));
    }
}

#[test]
fn tracks_without_values_leave_them_alone() {
    let mut t = track(Interpolation::Linear);
    t.translations.clear();
    assert_eq!(t.translation_at(1.5), None);
    t.rotations.clear();
    assert_eq!(t.rotation_at(1.5), None);
    let clip = Clip {
        name: "c".into(),
        tracks: vec![track(Interpolation::Linear)],
    };
    assert_eq!(clip.duration(), 4.0);
}

#[test]
fn a_track_with_more_keys_than_the_limit_is_refused_and_the_limit_itself_passes() {
    let keys = |n: usize| Track {
        joint: "elbow".into(),
        interpolation: Interpolation::Linear,
        times: (0..n).map(|i| i as f32 * 1e-3).collect(),
        rotations: vec![Quat::IDENTITY; n],
        translations: Vec::new(),
    };
    let path = FieldPath::root().field("track");
    assert!(keys(MAX_TRACK_KEYS).validate_keys(&path).is_ok());
    let error = keys(MAX_TRACK_KEYS + 1).validate_keys(&path).unwrap_err();
    assert_eq!(
        error.to_string(),
        format!("track.times: at most {MAX_TRACK_KEYS} keys are allowed, found 100001")
    );
}
