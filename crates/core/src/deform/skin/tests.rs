use glam::{Mat3, Quat, Vec3};

use super::*;
use crate::deform::GridWeights;
use crate::deform::testing::{Rng, STEP, TOLERANCE, check_jacobian};

/// A chain of three joints up the y axis: a root at the origin, an elbow at y = 1, a wrist at
/// y = 2 (rest transforms are relative to the parent).
fn arm(mode: SkinMode) -> Skin {
    let joint = |name: &str, parent: Option<u32>, y: f32| Joint {
        id: Default::default(),
        name: name.to_owned(),
        parent,
        rest: Pose {
            translation: Vec3::new(0.0, y, 0.0),
            rotation: Quat::IDENTITY,
        },
        posed: Pose {
            translation: Vec3::new(0.0, y, 0.0),
            rotation: Quat::IDENTITY,
        },
    };
    Skin {
        joints: vec![
            joint("root", None, 0.0),
            joint("elbow", Some(0), 1.0),
            joint("wrist", Some(1), 1.0),
        ],
        mode,
        ..Skin::default()
    }
}

/// Weights along y: the elbow owns `1 ≤ y ≤ 2` outright, blending over half a unit either side
/// with the root below and the wrist above. Grid spacing 0.1 along y puts nodes on the ramp ends.
fn arm_weights() -> GridWeights {
    GridWeights::from_fn(
        Vec3::new(-1.0, -0.5, -1.0),
        Vec3::new(1.0, 3.5, 1.0),
        [9, 41, 9],
        3,
        |p, w| {
            let elbow = ((p.y - 0.5) / 0.5).clamp(0.0, 1.0) * ((2.5 - p.y) / 0.5).clamp(0.0, 1.0);
            w[1] = elbow;
            if p.y < 1.5 {
                w[0] = 1.0 - elbow;
            } else {
                w[2] = 1.0 - elbow;
            }
        },
    )
    .unwrap()
}

/// Random weights at each node (positive, normalized), for Jacobian checks of the blending terms.
fn random_weights(seed: u64) -> GridWeights {
    let mut rng = Rng::new(seed);
    GridWeights::from_fn(Vec3::splat(-1.5), Vec3::splat(1.5), [5, 5, 5], 3, |_, w| {
        let raw = [
            rng.range(0.1, 1.0),
            rng.range(0.1, 1.0),
            rng.range(0.1, 1.0),
        ];
        let sum: f32 = raw.iter().sum();
        for (out, r) in w.iter_mut().zip(raw) {
            *out = r / sum;
        }
    })
    .unwrap()
}

/// A posed arm whose joints all turn and move.
fn posed_arm(mode: SkinMode) -> Skin {
    let mut skin = arm(mode);
    skin.joints[0].posed.rotation =
        Quat::from_axis_angle(Vec3::new(0.2, 1.0, 0.1).normalize(), 0.4);
    skin.joints[0].posed.translation = Vec3::new(0.1, -0.2, 0.05);
    skin.joints[1].posed.rotation = Quat::from_axis_angle(Vec3::Z, 0.9);
    skin.joints[2].posed.rotation =
        Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.3).normalize(), -0.7);
    skin.joints[2].posed.translation = Vec3::new(0.0, 1.2, 0.1);
    skin
}

#[test]
fn rest_pose_is_the_identity() {
    for mode in [SkinMode::Lbs, SkinMode::Dqs] {
        let skin = SkinDeformer::new(&arm(mode), random_weights(30)).unwrap();
        let mut rng = Rng::new(31);
        for _ in 0..1000 {
            let p = rng.cube(2.0);
            let e = skin.eval(p);
            assert!(
                (e.position - p).length() < 1e-6,
                "{mode:?}: {p} ↦ {}",
                e.position
            );
            assert!(
                e.jacobian.abs_diff_eq(Mat3::IDENTITY, 1e-5),
                "{mode:?}: J = {}",
                e.jacobian
            );
        }
    }
}

#[test]
fn one_turned_joint_moves_its_region_rigidly() {
    let turn = Quat::from_axis_angle(Vec3::new(0.3, 0.1, 1.0).normalize(), 1.1);
    let elbow = Vec3::new(0.0, 1.0, 0.0);
    for mode in [SkinMode::Lbs, SkinMode::Dqs] {
        let mut skeleton = arm(mode);
        skeleton.joints[1].posed.rotation = turn;
        let skin = SkinDeformer::new(&skeleton, arm_weights()).unwrap();
        let mut rng = Rng::new(32);
        let rotation = Mat3::from_quat(turn);
        for _ in 0..500 {
            // Cells with every node at elbow weight 1: y in [1.0, 2.0].
            let p = rng.vec(Vec3::new(-1.0, 1.0, -1.0), Vec3::new(1.0, 2.0, 1.0));
            let e = skin.eval(p);
            let want = elbow + rotation * (p - elbow);
            assert!(
                (e.position - want).length() < 1e-5,
                "{mode:?}: {} vs {want}",
                e.position
            );
            assert!(
                e.jacobian.abs_diff_eq(rotation, 1e-5),
                "{mode:?}: J = {}",
                e.jacobian
            );
        }
        // Below the blend the root, which did not move, keeps space still.
        let below = Vec3::new(0.4, 0.2, -0.3);
        assert!((skin.forward(below) - below).length() < 1e-6);
    }
}

#[test]
fn jacobian_matches_central_differences() {
    for (mode, seed) in [(SkinMode::Lbs, 33), (SkinMode::Dqs, 34)] {
        let weights = random_weights(seed);
        let cell = weights.cell_size();
        let skin = SkinDeformer::new(&posed_arm(mode), &weights).unwrap();
        // Trilinear weights have gradients that jump across cell faces: keep the stencil inside
        // one cell.
        let mut rng = Rng::new(seed);
        let mut points = Vec::new();
        while points.len() < 3000 {
            let p = rng.cube(1.5);
            let g = (p - weights.min()) / cell;
            let margin = 2.5 * STEP / cell.min_element();
            if (0..3).all(|a| (g[a] - g[a].round()).abs() > margin) {
                points.push(p);
            }
        }
        check_jacobian(&format!("skin {mode:?}"), &skin, points, STEP, TOLERANCE);
    }
}

#[test]
fn dqs_keeps_the_blend_rigid_where_lbs_shrinks_it() {
    // Halfway between a still root and an elbow turned by 180°, LBS averages the two points and
    // collapses space; DQS turns it by 90° and keeps det J near 1.
    let mut skeleton = arm(SkinMode::Lbs);
    // A second root at the first one's place (a bone of zero length is not allowed).
    skeleton.joints[1].parent = None;
    skeleton.joints[1].rest.translation = Vec3::ZERO;
    skeleton.joints[1].posed.translation = Vec3::ZERO;
    skeleton.joints[1].posed.rotation =
        Quat::from_axis_angle(Vec3::Y, std::f32::consts::PI * 0.999);
    let half = GridWeights::from_fn(Vec3::splat(-2.0), Vec3::splat(2.0), [2, 2, 2], 3, |_, w| {
        w[0] = 0.5;
        w[1] = 0.5;
    })
    .unwrap();
    let lbs = SkinDeformer::new(&skeleton, &half).unwrap();
    skeleton.mode = SkinMode::Dqs;
    let dqs = SkinDeformer::new(&skeleton, &half).unwrap();
    let p = Vec3::new(1.0, 0.3, 0.0);
    assert!(
        lbs.eval(p).det() < 0.01,
        "LBS det J = {}",
        lbs.eval(p).det()
    );
    assert!(
        (dqs.eval(p).det() - 1.0).abs() < 1e-4,
        "DQS det J = {}",
        dqs.eval(p).det()
    );
    assert!((dqs.forward(p).length() - p.length()).abs() < 1e-5);
}

#[test]
fn validation_and_pairing_errors_name_the_problem() {
    let mut skeleton = arm(SkinMode::Lbs);
    skeleton.joints[1].parent = Some(2);
    let error = skeleton
        .validate(&FieldPath::root().field("deformers").index(4))
        .unwrap_err();
    assert_eq!(error.path, "deformers[4].joints[1].parent");
    let mut zero = arm(SkinMode::Dqs);
    zero.joints[2].posed.rotation = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    assert_eq!(
        zero.validate(&FieldPath::root()).unwrap_err().path,
        "joints[2].posed.rotation"
    );
    let mut nan = arm(SkinMode::Lbs);
    nan.joints[0].rest.translation.x = f32::NAN;
    assert!(matches!(
        SkinDeformer::new(&nan, arm_weights()),
        Err(SkinError::Invalid(e)) if e.path == "joints[0].rest.translation"
    ));
    let two = GridWeights::from_fn(Vec3::ZERO, Vec3::ONE, [2, 2, 2], 2, |_, w| w[0] = 1.0).unwrap();
    assert!(matches!(
        SkinDeformer::new(&arm(SkinMode::Lbs), two),
        Err(SkinError::JointCount {
            skin: 3,
            weights: 2
        })
    ));
}

#[test]
fn round_trips_through_ron() {
    let skin = posed_arm(SkinMode::Dqs);
    let text = ron::to_string(&skin).unwrap();
    let back: Skin = ron::from_str(&text).unwrap();
    assert_eq!(back, skin);
}
