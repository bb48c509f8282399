//! Brushes inside groups through the real UI with egui_kittest: Add puts the new brush into the
//! selected group at the 3D cursor, a brush dragged into a group keeps its place in the world,
//! Frame selected frames a grouped brush by its own box, undo keeps the selection and the hidden
//! marks on their brushes when it changes the tree, and the outliner lists the deformed-space
//! brushes.

use crate::common;

use common::{add_from_menu, click_at, default_harness, drag_row, harness, scene};
use eframe::egui::{Key, Modifiers, Pos2, accesskit::Role};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::{Mat3, Vec3};
use sinew_core::brush::{Brush, Shape, Transform};
use sinew_core::scene::Scene;
use sinew_editor::app::{BrushPath, Project, SinewApp};

/// A sphere "ball" at (1, 0, 0), and a group "frame" turned 90° about y, doubled and lifted by
/// 2, holding "inner" at (0.5, 0, 0) of its frame, (0, 2, −1) in the world, and "centre" at its
/// origin.
fn grouped_scene() -> Scene {
    let sphere = |name: &str, at: Vec3| {
        let mut b = Brush::new(Shape::Sphere { radius: 0.2 }).at(at);
        b.name = name.to_owned();
        b
    };
    let mut group = Brush::new(Shape::Group {
        brushes: vec![
            sphere("inner", Vec3::new(0.5, 0.0, 0.0)),
            sphere("centre", Vec3::ZERO),
        ],
    });
    group.name = "frame".to_owned();
    group.transform = Transform {
        translation: Vec3::new(0.0, 2.0, 0.0),
        rotation: Vec3::new(0.0, 90.0, 0.0),
        scale: 2.0,
    };
    let mut scene = Scene::default_scene();
    scene.deformers.clear();
    scene.brushes = vec![sphere("ball", Vec3::X), group];
    scene
}

/// The group's frame: `world = (0, 2, 0) + 2 · R_y(90°) · p`.
fn frame_point(p: Vec3) -> Vec3 {
    Vec3::new(0.0, 2.0, 0.0) + Mat3::from_rotation_y(90f32.to_radians()) * p * 2.0
}

/// The group "frame"'s children.
fn children(scene: &Scene) -> Vec<Brush> {
    let group = scene.brushes.iter().find(|b| b.name == "frame").unwrap();
    let Shape::Group { brushes } = &group.shape else {
        panic!("frame is a group")
    };
    brushes.clone()
}

/// Opens the group `name`'s row in the outliner (its disclosure triangle, left of the eye).
fn open_group(h: &mut Harness<'_, SinewApp>, name: &str) {
    let row = h.get_by_role_and_label(Role::Button, name).rect();
    click_at(h, Pos2::new(14.0, row.center().y));
}

/// Within f32 rounding: cos 90° is −4.4e-8 in f32.
fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

/// Asserts that `t` places a brush of the group "frame" at `translation` of its frame, that is
/// at `world` in the world, unturned and at scale 1 there: turned −90° about y and halved in
/// the frame.
fn assert_unturned_in_the_frame(t: Transform, translation: Vec3, world: Vec3) {
    assert!(close(t.translation, translation), "{}", t.translation);
    assert!(
        close(t.rotation, Vec3::new(0.0, -90.0, 0.0)),
        "{}",
        t.rotation
    );
    assert_eq!(t.scale, 0.5);
    assert!(close(frame_point(t.translation), world));
}

#[test]
fn add_puts_the_new_brush_into_the_selected_group_at_the_cursor() {
    let mut h = harness(Project::new(grouped_scene()));
    let cursor = Vec3::new(1.0, 2.0, 0.0);
    h.state_mut().state_mut().cursor = cursor;
    h.get_by_role_and_label(Role::Button, "frame").click();
    h.run();
    add_from_menu(&mut h, "Sphere");
    let inside = children(&scene(&h));
    assert_eq!(inside.len(), 3, "into the group, last");
    // The cursor is (1, 0, 0) from the group's origin: (0, 0, 1) of its turned frame, halved.
    assert_unturned_in_the_frame(inside[2].transform, Vec3::new(0.0, 0.0, 0.5), cursor);
    assert_eq!(
        h.state().state().selection,
        Some(BrushPath::top(1).child(2)),
        "the new brush is selected"
    );

    // With a brush inside the group selected, the new one goes into that brush's group.
    h.state_mut().state_mut().cursor = Vec3::new(0.0, 2.0, -1.0);
    open_group(&mut h, "frame");
    h.get_by_role_and_label(Role::Button, "inner").click();
    h.run();
    add_from_menu(&mut h, "Box");
    let inside = children(&scene(&h));
    assert_eq!(inside.len(), 4);
    assert_eq!(inside[3].name, "box");
    assert!(close(
        inside[3].transform.translation,
        Vec3::new(0.5, 0.0, 0.0)
    ));

    // A top-level brush selected: the new one is top-level, exactly at the cursor.
    h.get_by_role_and_label(Role::Button, "ball").click();
    h.run();
    add_from_menu(&mut h, "Cone");
    let top = scene(&h).brushes;
    assert_eq!(top.len(), 3);
    assert_eq!(top[2].transform.translation, Vec3::new(0.0, 2.0, -1.0));
}

#[test]
fn a_brush_dragged_into_a_group_keeps_its_place_in_the_world() {
    let mut h = harness(Project::new(grouped_scene()));
    let group_row = h.get_by_role_and_label(Role::Button, "frame").rect();
    drag_row(&mut h, "ball", group_row.center());
    let moved = scene(&h);
    assert_eq!(moved.brushes.len(), 1, "the ball left the top level");
    let ball = children(&moved)[2].clone();
    assert_eq!(ball.name, "ball");
    // (1, 0, 0) is (1, −2, 0) from the group's origin: (0, −2, 1) of its frame, halved.
    assert_unturned_in_the_frame(ball.transform, Vec3::new(0.0, -1.0, 0.5), Vec3::X);

    // Dragged out again, before the group: back at (1, 0, 0), unturned, scale 1.
    open_group(&mut h, "frame");
    let group_row = h.get_by_role_and_label(Role::Button, "frame").rect();
    drag_row(
        &mut h,
        "ball",
        group_row.center_top() + eframe::egui::vec2(0.0, 1.0),
    );
    let back = scene(&h).brushes[0].clone();
    assert_eq!(back.name, "ball");
    assert!(
        close(back.transform.translation, Vec3::X),
        "{:?}",
        back.transform
    );
    assert!(close(back.transform.rotation, Vec3::ZERO));
    assert!((back.transform.scale - 1.0).abs() < 1e-6);
}

#[test]
fn frame_selected_frames_a_grouped_brush_by_its_own_box() {
    let mut h = harness(Project::new(grouped_scene()));
    open_group(&mut h, "frame");
    h.get_by_role_and_label(Role::Button, "inner").click();
    h.run();
    h.key_press(Key::F);
    h.run();
    let inner = h.state().state().camera;
    // The inner sphere's box is centred on its origin in the world; the group's would be
    // centred halfway to "centre", at (0, 2, −0.5).
    let target = frame_point(Vec3::new(0.5, 0.0, 0.0));
    assert!((inner.target - target).length() < 1e-4, "{}", inner.target);
    h.get_by_role_and_label(Role::Button, "frame").click();
    h.run();
    h.key_press(Key::F);
    h.run();
    let group = h.state().state().camera;
    assert!(group.distance > inner.distance, "the group's box is larger");
}

#[test]
fn undo_of_a_delete_keeps_the_selection_and_hidden_marks_on_their_brushes() {
    let mut h = default_harness();
    let start = scene(&h);
    let index = |s: &Scene, name: &str| s.brushes.iter().position(|b| b.name == name).unwrap();
    h.get_by_role_and_label(Role::Button, "belly").click();
    h.run();
    h.key_press(Key::Delete);
    h.run();
    // After the delete: hide the head, select the tail tip.
    h.get_by_label("head visible").click();
    h.run();
    h.get_by_role_and_label(Role::Button, "tail tip").click();
    h.run();
    let deleted = scene(&h);
    let marks = |h: &Harness<'_, SinewApp>| {
        let s = h.state().state();
        (s.hidden.clone(), s.selection.clone())
    };
    let at = |s: &Scene, name: &str| BrushPath::top(index(s, name));
    assert_eq!(
        marks(&h),
        (
            [at(&deleted, "head")].into(),
            Some(at(&deleted, "tail tip"))
        )
    );

    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(scene(&h), start, "the belly is back");
    assert_eq!(
        marks(&h),
        ([at(&start, "head")].into(), Some(at(&start, "tail tip"))),
        "the marks follow their brushes, one row down"
    );
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.run();
    assert_eq!(
        marks(&h),
        (
            [at(&deleted, "head")].into(),
            Some(at(&deleted, "tail tip"))
        )
    );
}

#[test]
fn the_outliner_lists_the_deformed_space_brushes_read_only() {
    let mut scene = grouped_scene();
    let mut dent = Brush::new(Shape::Sphere { radius: 0.1 }).at(Vec3::X);
    dent.name = "dent".to_owned();
    dent.op = sinew_core::brush::CsgOp::Subtract;
    scene.deformed_brushes = vec![dent];
    let h = harness(Project::new(scene));
    h.get_by_label("Deformed space (1)");
    h.get_by_label("dent");
    assert!(
        h.query_by_role_and_label(Role::Button, "dent").is_none(),
        "listed, not a selectable row"
    );
}
