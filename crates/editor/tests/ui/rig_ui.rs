//! Rigging through the real UI with egui_kittest: edit mode (Tab) adds joints inside the shape by
//! clicks on its surface, pose mode (Ctrl+Tab) turns a joint with R, each one undo step; and a
//! snapshot of the posed creature with its bones.
//!
//! Snapshots render on wgpu: run through `scripts/test` (or with lavapipe set up as it does).

use crate::common;

use common::{click_at, harness, scene, snapshot, snapshot_harness_of};
use eframe::egui::{self, Key, Modifiers};
use egui_kittest::Harness;
use glam::{Quat, Vec3};
use sinew_core::brush::{Brush, Shape};
use sinew_core::deform::{Deformer, Joint, Pose, Skin};
use sinew_core::rig::WeightSettings;
use sinew_core::scene::Scene;
use sinew_editor::app::rig::RigMode;
use sinew_editor::app::rig::skeleton::{self, Space};
use sinew_editor::app::{Project, SinewApp};

/// A capsule along x at height 1 with a skin of one joint at its left end, at rest; the weights
/// coarse, so that posing it is cheap.
fn capsule_with_a_root() -> Scene {
    let mut scene = Scene::default_scene();
    let template = scene.brushes[0].clone();
    scene.brushes = vec![Brush {
        name: "body".to_owned(),
        shape: Shape::Capsule {
            a: Vec3::new(-1.0, 0.0, 0.0),
            b: Vec3::new(1.0, 0.0, 0.0),
            radius: 0.4,
        },
        transform: sinew_core::brush::Transform {
            translation: Vec3::new(0.0, 1.0, 0.0),
            ..Default::default()
        },
        displace: None,
        ..template
    }];
    let rest = Pose {
        translation: Vec3::new(-1.0, 1.0, 0.0),
        rotation: Quat::IDENTITY,
    };
    scene.deformers = vec![Deformer::Skin(Skin {
        joints: vec![Joint {
            name: "root".to_owned(),
            parent: None,
            rest,
            posed: rest,
            ..Default::default()
        }],
        weights: WeightSettings { resolution: 8 },
        ..Default::default()
    })];
    scene
}

fn the_skin(h: &Harness<'_, SinewApp>) -> Skin {
    match &scene(h).deformers[0] {
        Deformer::Skin(s) => s.clone(),
        other => panic!("not a skin: {other:?}"),
    }
}

/// Where the world point `p` is drawn in the viewport.
fn screen(h: &Harness<'_, SinewApp>, p: Vec3) -> egui::Pos2 {
    let (_, view) = h.state().sculpt().view().expect("the viewport was drawn");
    let at = view.project(p).expect("in front of the camera");
    egui::pos2(at.x, at.y)
}

/// A click where the world point `p` is drawn.
fn click_on(h: &mut Harness<'_, SinewApp>, p: Vec3) {
    let at = screen(h, p);
    click_at(h, at);
}

fn keys(h: &mut Harness<'_, SinewApp>, keys: &[Key]) {
    for key in keys {
        h.key_press(*key);
        h.run();
    }
}

#[test]
fn add_two_joints_rotate_one_in_pose_mode_and_undo_each_step() {
    let mut h = harness(Project::new(capsule_with_a_root()));
    keys(&mut h, &[Key::Num1]);
    keys(&mut h, &[Key::Tab]);
    assert!(
        matches!(h.state().state().rig_mode, RigMode::Edit(_)),
        "Tab enters edit mode: {:?}",
        h.state().state().rig_mode
    );
    let root = the_skin(&h).joints[0].id;
    click_on(&mut h, Vec3::new(-1.0, 1.0, 0.0));
    assert_eq!(h.state().state().selected_joints, [root].into());

    // A click on the surface in front of the middle of the capsule: the ray enters at z = 0.4
    // and leaves at z = -0.4, so the joint lands on the axis.
    let steps = h.state().history().undo_len();
    click_on(&mut h, Vec3::new(0.0, 1.0, 0.0));
    let skin = the_skin(&h);
    assert_eq!(skin.joints.len(), 2, "a click on the surface adds a joint");
    assert_eq!(
        skin.joints[1].parent,
        Some(0),
        "parented to the selected joint"
    );
    let placed = skeleton::world_frames(&skin, Space::Rest)[1].1;
    assert!(
        (placed - Vec3::new(0.0, 1.0, 0.0)).length() < 0.02,
        "inside the shape, halfway between entry and exit: {placed}"
    );
    assert_eq!(h.state().history().undo_len(), steps + 1, "one undo step");
    let first = skin.joints[1].id;
    assert_eq!(h.state().state().selected_joints, [first].into());

    click_on(&mut h, Vec3::new(0.85, 1.0, 0.0));
    let skin = the_skin(&h);
    assert_eq!(skin.joints.len(), 3);
    assert_eq!(skin.joints[2].parent, Some(1), "parented to the new joint");
    assert_eq!(h.state().history().undo_len(), steps + 2);

    // Pose mode: select the first new joint on its bone's head, turn it a quarter about z.
    h.key_press_modifiers(Modifiers::COMMAND, Key::Tab);
    h.run();
    assert!(matches!(h.state().state().rig_mode, RigMode::Pose(_)));
    click_on(&mut h, Vec3::new(0.0, 1.0, 0.0));
    let ids: Vec<_> = the_skin(&h).joints.iter().map(|j| j.id).collect();
    assert_eq!(h.state().state().selected_joints, [first].into(), "{ids:?}");
    let aside = screen(&h, Vec3::new(0.4, 0.5, 0.0));
    h.hover_at(aside);
    h.run();
    let before = the_skin(&h);
    keys(&mut h, &[Key::R, Key::Z, Key::Num9, Key::Num0, Key::Enter]);
    let skin = the_skin(&h);
    let rest = skeleton::world_frames(&skin, Space::Rest);
    let posed = skeleton::world_frames(&skin, Space::Posed);
    let quarter = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    let want = rest[1].1 + quarter * (rest[2].1 - rest[1].1);
    assert!(
        (posed[2].1 - want).length() < 1e-4 && (posed[1].1 - rest[1].1).length() < 1e-6,
        "the child swings up about the turned joint: {} vs {want}",
        posed[2].1
    );
    assert!(
        skin.joints
            .iter()
            .zip(&before.joints)
            .all(|(a, b)| a.rest == b.rest),
        "pose mode leaves the rest pose alone"
    );
    assert_eq!(
        h.state().history().undo_len(),
        steps + 3,
        "the turn is one step"
    );

    let undo = |h: &mut Harness<'_, SinewApp>| {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        h.run();
    };
    undo(&mut h);
    let skin = the_skin(&h);
    assert_eq!(skin.joints.len(), 3);
    assert!(skin.is_at_rest(), "undo takes the turn back");
    undo(&mut h);
    assert_eq!(the_skin(&h).joints.len(), 2, "then the second joint");
    undo(&mut h);
    assert_eq!(the_skin(&h).joints.len(), 1, "then the first");
    assert_eq!(the_skin(&h), skin_of(&capsule_with_a_root()));
}

fn skin_of(scene: &Scene) -> Skin {
    match &scene.deformers[0] {
        Deformer::Skin(s) => s.clone(),
        _ => unreachable!(),
    }
}

/// Selects the joint `name` by a click on its circle in the viewport.
fn select_joint(h: &mut Harness<'_, SinewApp>, name: &str) {
    let skin = the_skin(h);
    let j = skin.joints.iter().position(|j| j.name == name).unwrap();
    click_on(h, skeleton::world_frames(&skin, Space::Posed)[j].1);
    assert_eq!(
        h.state().state().selected_joints,
        [skin.joints[j].id].into(),
        "{name} selected at {:?}",
        screen(h, skeleton::world_frames(&skin, Space::Posed)[j].1)
    );
}

#[test]
fn snapshot_of_a_posed_creature_with_its_bones() {
    let mut creature = Scene::default_scene();
    for d in &mut creature.deformers {
        if let Deformer::Skin(skin) = d {
            // Coarse weights: the snapshot is of the posing and the bones, and a 40-cell solve
            // costs this 2-core machine most of a minute.
            skin.weights = WeightSettings { resolution: 16 };
        }
    }
    let mut h = snapshot_harness_of(Project::new(creature));
    // From the side (the creature faces +x), framed.
    keys(&mut h, &[Key::Num1, Key::Home]);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Tab);
    h.run();
    let (rect, _) = h.state().sculpt().view().expect("the viewport was drawn");
    h.hover_at(rect.center());
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, 150.0),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Unknown,
        modifiers: Modifiers::NONE,
    });
    h.run();
    let poses: [(&str, &[Key]); 3] = [
        ("neck", &[Key::Num3, Key::Num0]),
        ("front hip left", &[Key::Num3, Key::Num5]),
        ("tail 3", &[Key::Minus, Key::Num3, Key::Num0]),
    ];
    for (joint, degrees) in poses {
        select_joint(&mut h, joint);
        h.hover_at(rect.center());
        h.run();
        keys(&mut h, &[Key::R, Key::Z]);
        keys(&mut h, degrees);
        keys(&mut h, &[Key::Enter]);
    }
    let skin = the_skin(&h);
    assert!(!skin.is_at_rest(), "posed");
    assert_eq!(h.state().state().selected_joints.len(), 1);
    snapshot(&mut h, "posed_creature_bones");
}

fn pointer(h: &mut Harness<'_, SinewApp>, pos: egui::Pos2, pressed: Option<bool>) {
    h.event(match pressed {
        None => egui::Event::PointerMoved(pos),
        Some(pressed) => egui::Event::PointerButton {
            pos,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        },
    });
    h.run();
}

/// Drags the pointer from `from` to `to` degrees along the screen circle of `radius` points
/// about `centre` (counter-clockwise as seen, y down), in 15° steps.
fn drag_around(
    h: &mut Harness<'_, SinewApp>,
    centre: egui::Pos2,
    radius: f32,
    (from, to): (f32, f32),
    release: bool,
) {
    let at = |deg: f32| {
        let a = deg.to_radians();
        centre + egui::vec2(a.cos(), -a.sin()) * radius
    };
    pointer(h, at(from), None);
    pointer(h, at(from), Some(true));
    let steps = ((to - from) / 15.0).abs().ceil() as usize;
    for k in 1..=steps {
        pointer(h, at(from + (to - from) * k as f32 / steps as f32), None);
    }
    if release {
        pointer(h, at(to), Some(false));
    }
}

#[test]
fn dragging_the_joint_rotation_gizmos_z_ring_turns_the_joint_and_escape_cancels() {
    use egui_kittest::kittest::Queryable;
    let mut h = harness(Project::new(capsule_with_a_root()));
    keys(&mut h, &[Key::Num1]);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Tab);
    h.run();
    h.get_by_label("Rotate").click();
    h.run();
    let root = Vec3::new(-1.0, 1.0, 0.0);
    click_on(&mut h, root);
    let centre = screen(&h, root);
    let steps = h.state().history().undo_len();
    // From 45° to 135° on the Z ring (the X and Y rings are seen edge-on, as lines through
    // the centre, so the diagonal is the Z ring's alone).
    let radius = sinew_editor::app::transform::ARROW_POINTS;
    drag_around(&mut h, centre, radius, (45.0, 135.0), true);
    let turned = the_skin(&h).joints[0].posed.rotation;
    let quarter = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
    assert!(
        turned.angle_between(quarter) < 1e-3,
        "a quarter turn about z: {turned}"
    );
    assert_eq!(h.state().history().undo_len(), steps + 1, "one undo step");

    // A second drag, cancelled with Escape while the button is held.
    let before = scene(&h);
    drag_around(&mut h, centre, radius, (45.0, 100.0), false);
    assert_ne!(scene(&h), before, "the drag turns the joint while it lasts");
    keys(&mut h, &[Key::Escape]);
    pointer(&mut h, centre + egui::vec2(0.0, -radius), Some(false));
    assert_eq!(scene(&h), before, "Escape puts the pose back");
    assert_eq!(
        h.state().history().undo_len(),
        steps + 1,
        "and records no step"
    );
}

#[test]
fn in_edit_mode_g_moves_a_joint_the_properties_panel_renames_it_and_x_deletes_it() {
    use egui_kittest::kittest::Queryable;
    let mut h = harness(Project::new(capsule_with_a_root()));
    keys(&mut h, &[Key::Num1, Key::Tab]);
    click_on(&mut h, Vec3::new(-1.0, 1.0, 0.0));
    click_on(&mut h, Vec3::new(0.0, 1.0, 0.0));
    let added = the_skin(&h);
    assert_eq!(added.joints.len(), 2);
    let start = skeleton::world_frames(&added, Space::Rest)[1].1;

    let aside = screen(&h, Vec3::new(0.4, 0.5, 0.0));
    h.hover_at(aside);
    h.run();
    keys(
        &mut h,
        &[
            Key::G,
            Key::Y,
            Key::Num0,
            Key::Period,
            Key::Num1,
            Key::Enter,
        ],
    );
    let moved = the_skin(&h);
    let at = skeleton::world_frames(&moved, Space::Rest)[1].1;
    assert!(
        (at - (start + Vec3::new(0.0, 0.1, 0.0))).length() < 1e-5,
        "G Y 0.1 moves the joint up by 0.1: {at}"
    );
    assert_eq!(
        moved.joints[1].posed, moved.joints[1].rest,
        "posed follows rest"
    );

    // The properties panel lists the skeleton and names the selected joint.
    assert!(h.query_by_label("root").is_some(), "the joints are listed");
    h.get_by_label("joint name").focus();
    h.run();
    h.key_press_modifiers(Modifiers::COMMAND, Key::A);
    h.get_by_label("joint name").type_text("tip");
    h.run();
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(the_skin(&h).joints[1].name, "tip");

    let (rect, _) = h.state().sculpt().view().unwrap();
    h.hover_at(rect.center());
    h.run();
    let steps = h.state().history().undo_len();
    keys(&mut h, &[Key::X]);
    assert_eq!(the_skin(&h).joints.len(), 1, "X deletes the selected joint");
    assert!(h.state().state().selected_joints.is_empty());
    assert_eq!(h.state().history().undo_len(), steps + 1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(the_skin(&h).joints[1].name, "tip", "undo brings it back");
}

/// [`capsule_with_a_root`] with a child joint "tip" 1.5 along x from the root.
fn capsule_with_a_chain() -> Scene {
    let mut scene = capsule_with_a_root();
    if let Deformer::Skin(skin) = &mut scene.deformers[0] {
        let rest = Pose {
            translation: Vec3::new(1.5, 0.0, 0.0),
            rotation: Quat::IDENTITY,
        };
        skin.joints.push(Joint {
            name: "tip".to_owned(),
            parent: Some(0),
            rest,
            posed: rest,
            ..Default::default()
        });
    }
    scene
}

#[test]
fn in_pose_mode_g_moves_the_posed_root_with_its_child_then_the_child_alone() {
    let mut h = harness(Project::new(capsule_with_a_chain()));
    keys(&mut h, &[Key::Num1]);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Tab);
    h.run();
    assert!(matches!(h.state().state().rig_mode, RigMode::Pose(_)));
    let start = the_skin(&h);
    select_joint(&mut h, "root");
    let aside = screen(&h, Vec3::new(0.4, 0.5, 0.0));
    h.hover_at(aside);
    h.run();
    let steps = h.state().history().undo_len();

    // G X 0.5: the root's posed translation, to the bit; the tip goes with it.
    let typed = [Key::Num0, Key::Period, Key::Num5];
    keys(&mut h, &[Key::G, Key::X]);
    keys(&mut h, &typed);
    let status = h.state().state().notice.clone().unwrap_or_default();
    assert_eq!(status, "Move posed joints X 0.5");
    keys(&mut h, &[Key::Enter]);
    let moved = the_skin(&h);
    assert_eq!(moved.joints[0].posed.translation, Vec3::new(-0.5, 1.0, 0.0));
    assert_eq!(
        moved.joints[1].posed, start.joints[1].posed,
        "the tip rides along"
    );
    let tip = skeleton::world_frames(&moved, Space::Posed)[1].1;
    assert_eq!(tip, Vec3::new(1.0, 1.0, 0.0));
    assert!(
        moved
            .joints
            .iter()
            .zip(&start.joints)
            .all(|(a, b)| a.rest == b.rest),
        "the rest pose is left alone"
    );
    assert_eq!(h.state().history().undo_len(), steps + 1, "one undo step");

    // G Y 0.25, then Escape: the pose is put back exactly, no step.
    let before = scene(&h);
    keys(
        &mut h,
        &[Key::G, Key::Y, Key::Num0, Key::Period, Key::Num2, Key::Num5],
    );
    assert_ne!(scene(&h), before);
    keys(&mut h, &[Key::Escape]);
    assert_eq!(scene(&h), before, "Escape cancels");
    assert_eq!(h.state().history().undo_len(), steps + 1);

    // The tip alone (a disconnected bone in Blender's terms): G Z 0.25 moves it in its
    // parent's posed frame, the root stays.
    select_joint(&mut h, "tip");
    h.hover_at(aside);
    h.run();
    keys(
        &mut h,
        &[
            Key::G,
            Key::Z,
            Key::Num0,
            Key::Period,
            Key::Num2,
            Key::Num5,
            Key::Enter,
        ],
    );
    let skin = the_skin(&h);
    assert_eq!(skin.joints[1].posed.translation, Vec3::new(1.5, 0.0, 0.25));
    assert_eq!(skin.joints[0].posed, moved.joints[0].posed);
    assert_eq!(h.state().history().undo_len(), steps + 2);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(the_skin(&h), moved, "undo takes the tip's move back");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(the_skin(&h), start, "then the root's");
}
