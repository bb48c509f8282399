//! Transforming brushes through the real UI with egui_kittest: a drag of the move gizmo,
//! Blender's keyboard transforms (G, R, S), mirror editing, and snapshots of a brush with its
//! gizmo and of a mirrored edit.
//!
//! Snapshots render on wgpu: run through `scripts/test` (or with lavapipe set up as it does).

use crate::common;

use common::{default_harness, harness, scene, snapshot, snapshot_harness};
use eframe::egui::{self, Key, Modifiers, PointerButton, Pos2, accesskit::Role};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::Vec3;
use sinew_core::brush::{Brush, Shape};
use sinew_core::scene::Scene;
use sinew_editor::app::{Project, SinewApp};

/// The index of the top-level brush `name`.
fn index_of(scene: &Scene, name: &str) -> usize {
    scene.brushes.iter().position(|b| b.name == name).unwrap()
}

/// Selects the top-level brush `name` in the outliner.
fn select(h: &mut Harness<'_, SinewApp>, name: &str) -> usize {
    h.get_by_role_and_label(Role::Button, name).click();
    h.run();
    index_of(&scene(h), name)
}

/// Puts the pointer in the middle of the viewport, where G, R and S are taken.
fn hover_viewport(h: &mut Harness<'_, SinewApp>) {
    let (rect, _) = h.state().sculpt().view().expect("the viewport was drawn");
    h.hover_at(rect.center() + egui::vec2(0.0, 40.0));
    h.run();
}

/// Presses each key in turn, one frame each.
fn keys(h: &mut Harness<'_, SinewApp>, keys: &[Key]) {
    for key in keys {
        h.key_press(*key);
        h.run();
    }
}

fn pointer(h: &mut Harness<'_, SinewApp>, pos: Pos2, pressed: Option<bool>) {
    h.event(match pressed {
        None => egui::Event::PointerMoved(pos),
        Some(pressed) => egui::Event::PointerButton {
            pos,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        },
    });
    h.run();
}

#[test]
fn dragging_the_move_gizmos_x_arrow_moves_along_x_by_the_projected_distance() {
    let mut h = default_harness();
    let body = select(&mut h, "body");
    h.get_by_label("Move").click();
    h.run();
    keys(&mut h, &[Key::Num1]);
    let before = scene(&h);
    let steps = h.state().history().undo_len();
    let start = before.brushes[body].transform.translation;

    // Where the body's origin is drawn, from the camera alone: the front view looks along −z,
    // so the X arrow lies flat on screen, 70 points long. The viewport is taller than wide, so
    // its width spans the camera's field of view (Blender's sensor fit).
    let (rect, _) = h.state().sculpt().view().unwrap();
    assert!(rect.height() > rect.width(), "{rect:?}");
    let camera = h.state().state().camera.camera();
    let depth = camera.eye.z - start.z;
    let world_per_point = 2.0 * depth * (camera.fov_y.to_radians() * 0.5).tan() / rect.width();
    let centre = rect.center()
        + egui::vec2(
            (start.x - camera.target.x) / world_per_point,
            -(start.y - camera.target.y) / world_per_point,
        );
    let grab = centre + egui::vec2(60.0, 0.0);
    pointer(&mut h, grab, None);
    pointer(&mut h, grab, Some(true));
    for i in 1..=4 {
        pointer(&mut h, grab + egui::vec2(10.0 * i as f32, 3.0), None);
    }
    let end = grab + egui::vec2(40.0, 3.0);
    pointer(&mut h, end, Some(false));

    let moved = scene(&h).brushes[body].transform;
    let predicted = 40.0 * world_per_point;
    // The pointer's 3 points off the axis do not count: the closest point of the axis to the
    // pointer's ray is taken. Tolerance: f32 rounding of the ray-axis solution, 1e-4 units
    // (under 0.01 point here).
    assert!(
        (moved.translation.x - start.x - predicted).abs() < 1e-4,
        "moved by {}, predicted {predicted}",
        moved.translation.x - start.x
    );
    assert_eq!(
        (moved.translation.y, moved.translation.z),
        (start.y, start.z)
    );
    assert_eq!(
        (moved.rotation, moved.scale),
        (before.brushes[body].transform.rotation, 1.0)
    );
    assert_eq!(
        h.state().history().undo_len(),
        steps + 1,
        "one drag, one step"
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(scene(&h), before);
}

#[test]
fn g_r_and_s_with_an_axis_and_a_typed_amount_transform_exactly_and_escape_cancels() {
    let mut h = default_harness();
    let head = select(&mut h, "head");
    hover_viewport(&mut h);
    let start = scene(&h);
    let steps = h.state().history().undo_len();
    let t0 = start.brushes[head].transform;

    keys(&mut h, &[Key::G, Key::X, Key::Num0, Key::Period, Key::Num5]);
    assert_eq!(
        h.state().state().notice.as_deref(),
        Some("Move X 0.5"),
        "the status bar shows the transform"
    );
    keys(&mut h, &[Key::Enter]);
    let moved = scene(&h).brushes[head].transform;
    assert_eq!(moved.translation, t0.translation + Vec3::new(0.5, 0.0, 0.0));
    assert_eq!(moved.translation.x, t0.translation.x + 0.5f32);
    assert_eq!(h.state().history().undo_len(), steps + 1);
    assert_eq!(
        h.state().state().notice,
        None,
        "the status bar is given back"
    );

    keys(&mut h, &[Key::R, Key::Z, Key::Num9, Key::Num0, Key::Enter]);
    let turned = scene(&h).brushes[head].transform;
    // The head was turned −8° about z; a turn about the world's z adds 90° to that angle.
    // Tolerance: the Euler angles come back from a rotation matrix in f32.
    let expected = t0.rotation + Vec3::new(0.0, 0.0, 90.0);
    assert!(
        (turned.rotation - expected).abs().max_element() < 1e-4,
        "{}",
        turned.rotation
    );
    assert_eq!(
        turned.translation, moved.translation,
        "turned about its origin"
    );

    keys(&mut h, &[Key::S, Key::Num2, Key::Enter]);
    assert_eq!(scene(&h).brushes[head].transform.scale, t0.scale * 2.0);
    assert_eq!(h.state().history().undo_len(), steps + 3, "one step each");
    let done = scene(&h);

    // Escape takes back everything, typed amount and pointer motion alike, and the X, Escape
    // and digit keys reach no shortcut (no delete, no deselect, no view change).
    let camera = h.state().state().camera;
    keys(&mut h, &[Key::G, Key::Y, Key::Num1]);
    h.hover_at(h.state().sculpt().view().unwrap().0.center());
    h.run();
    assert_ne!(scene(&h), done, "the move shows while it runs");
    keys(&mut h, &[Key::X, Key::Escape]);
    assert_eq!(scene(&h), done, "Escape restores the exact project");
    assert_eq!(
        h.state().history().undo_len(),
        steps + 3,
        "and records nothing"
    );
    assert_eq!(
        h.state().state().selection.as_ref().map(|p| p.last()),
        Some(head)
    );
    assert_eq!(h.state().state().camera, camera);

    for _ in 0..3 {
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        h.run();
    }
    assert_eq!(
        scene(&h),
        start,
        "three undos take back the three transforms"
    );
}

/// A body with two arms mirrored across x = 0, named as Blender pairs them.
fn two_arms() -> Scene {
    let mut scene = Scene::default_scene();
    scene.deformers.clear();
    let arm = |name: &str, x: f32| {
        let mut b = Brush::new(Shape::Capsule {
            a: Vec3::ZERO,
            b: Vec3::new(x.signum() * 0.5, -0.3, 0.0),
            radius: 0.12,
        })
        .at(Vec3::new(x, 1.2, 0.0));
        b.name = name.into();
        b
    };
    let mut body = Brush::new(Shape::Ellipsoid {
        radii: Vec3::new(0.5, 0.7, 0.4),
    })
    .at(Vec3::new(0.0, 1.0, 0.0));
    body.name = "body".into();
    scene.brushes = vec![body, arm("arm.L", 0.45), arm("arm.R", -0.45)];
    scene
}

#[test]
fn with_mirror_x_on_moving_the_left_arm_moves_the_right_one_the_other_way() {
    let mut h = harness(Project::new(two_arms()));
    let left = select(&mut h, "arm.L");
    let right = index_of(&scene(&h), "arm.R");
    h.get_by_label("X").click();
    h.run();
    hover_viewport(&mut h);
    let before = scene(&h);
    let steps = h.state().history().undo_len();
    keys(
        &mut h,
        &[
            Key::G,
            Key::X,
            Key::Num0,
            Key::Period,
            Key::Num3,
            Key::Enter,
        ],
    );
    let after = scene(&h);
    let (l0, r0) = (
        before.brushes[left].transform.translation,
        before.brushes[right].transform.translation,
    );
    let (l1, r1) = (
        after.brushes[left].transform.translation,
        after.brushes[right].transform.translation,
    );
    assert_eq!(l1, l0 + Vec3::new(0.3, 0.0, 0.0));
    // The pair was exact, and stays exact: the right arm's x is the left's, negated.
    assert_eq!(r1, Vec3::new(-l1.x, r0.y, r0.z));
    assert!((r1.x - r0.x + 0.3).abs() < 1e-6, "moved by {}", r1.x - r0.x);
    assert_eq!(after.brushes[right].shape, before.brushes[right].shape);
    assert_eq!(
        h.state().history().undo_len(),
        steps + 1,
        "both in one step"
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(scene(&h), before);

    // Off again, the right arm stays put.
    h.get_by_label("X").click();
    h.run();
    keys(&mut h, &[Key::G, Key::X, Key::Num1, Key::Enter]);
    assert_eq!(scene(&h).brushes[right], before.brushes[right]);
}

/// The rotate gizmo's rings cover some 3000 pixels, well over the snapshot's 504-pixel budget
/// (the move gizmo's thin arrows, about 600, would be too near it to be told from none).
#[test]
fn snapshot_of_a_selected_brush_with_its_gizmo() {
    let mut h = snapshot_harness();
    select(&mut h, "body");
    h.get_by_label("Rotate").click();
    h.run();
    snapshot(&mut h, "selected_brush_gizmo");
}

#[test]
fn snapshot_of_a_mirrored_edit() {
    // The creature faces +x, so its left and right are across z = 0: with Mirror Z, scaling
    // its left eye scales its right eye too; the right view looks it in the face.
    let mut h = snapshot_harness();
    select(&mut h, "head");
    keys(&mut h, &[Key::Num3, Key::F]);
    let eye = select(&mut h, "eye left");
    h.get_by_label("Z").click();
    h.run();
    hover_viewport(&mut h);
    keys(&mut h, &[Key::S, Key::Num2, Key::Enter]);
    let edited = scene(&h);
    let right = index_of(&edited, "eye right");
    assert_eq!(edited.brushes[eye].transform.scale, 2.0);
    assert_eq!(edited.brushes[right].transform.scale, 2.0);
    snapshot(&mut h, "mirrored_edit");
}

/// Shift+clicks the top-level brush `name` in the outliner: adds it to the selection, active.
fn shift_select(h: &mut Harness<'_, SinewApp>, name: &str) -> usize {
    common::shift_click_row(h, name);
    index_of(&scene(h), name)
}

#[test]
fn g_x_moves_every_selected_brush_exactly_in_one_step_and_escape_restores_them() {
    let mut h = harness(Project::new(two_arms()));
    let body = select(&mut h, "body");
    let arm = shift_select(&mut h, "arm.L");
    assert_eq!(h.state().state().selected().count(), 2);
    hover_viewport(&mut h);
    let before = scene(&h);
    let steps = h.state().history().undo_len();
    keys(
        &mut h,
        &[
            Key::G,
            Key::X,
            Key::Num0,
            Key::Period,
            Key::Num5,
            Key::Enter,
        ],
    );
    let after = scene(&h);
    for i in [body, arm] {
        let (t0, t1) = (before.brushes[i].transform, after.brushes[i].transform);
        assert_eq!(t1.translation, t0.translation + Vec3::new(0.5, 0.0, 0.0));
        assert_eq!(t1.translation.x, t0.translation.x + 0.5f32);
        assert_eq!((t1.rotation, t1.scale), (t0.rotation, t0.scale));
    }
    assert_eq!(after.brushes[2], before.brushes[2], "arm.R is not selected");
    assert_eq!(h.state().history().undo_len(), steps + 1, "one step");

    // A turn about their median point moves both origins; Escape puts both back exactly.
    keys(&mut h, &[Key::R, Key::Z, Key::Num9, Key::Num0]);
    let turning = scene(&h);
    for i in [body, arm] {
        assert_ne!(
            turning.brushes[i].transform.translation, after.brushes[i].transform.translation,
            "turned about the pivot, not in place"
        );
    }
    keys(&mut h, &[Key::Escape]);
    assert_eq!(scene(&h), after);
    assert_eq!(h.state().history().undo_len(), steps + 1);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(scene(&h), before);
}

#[test]
fn dragging_the_move_gizmo_with_two_selected_moves_both_along_x() {
    let mut h = harness(Project::new(two_arms()));
    let body = select(&mut h, "body");
    let arm = shift_select(&mut h, "arm.R");
    h.get_by_label("Move").click();
    h.run();
    keys(&mut h, &[Key::Num1]);
    let before = scene(&h);
    let steps = h.state().history().undo_len();
    // The gizmo sits on the median point of the two origins; the front view draws its X arrow
    // flat on screen.
    let pivot = (before.brushes[body].transform.translation
        + before.brushes[arm].transform.translation)
        / 2.0;
    let (_, view) = h.state().sculpt().view().unwrap();
    let centre = view.project(pivot).unwrap();
    let grab = Pos2::new(centre.x + 60.0, centre.y);
    pointer(&mut h, grab, None);
    pointer(&mut h, grab, Some(true));
    for i in 1..=4 {
        pointer(&mut h, grab + egui::vec2(10.0 * i as f32, 3.0), None);
    }
    // It ends on the arrow's line: the X axis lies parallel to the image, so the point of it
    // under the pointer is 40 points' worth of world units along.
    pointer(&mut h, grab + egui::vec2(40.0, 0.0), None);
    pointer(&mut h, grab + egui::vec2(40.0, 0.0), Some(false));

    let after = scene(&h);
    let predicted = 40.0 * view.world_per_point(pivot);
    let step =
        |i: usize| after.brushes[i].transform.translation - before.brushes[i].transform.translation;
    // Tolerance: f32 rounding of the ray-axis solution, 1e-4 units.
    assert!(
        (step(body).x - predicted).abs() < 1e-4,
        "{} vs {predicted}",
        step(body)
    );
    assert_eq!(step(body), step(arm), "both by the same amount");
    assert_eq!((step(body).y, step(body).z), (0.0, 0.0));
    assert_eq!(after.brushes[1], before.brushes[1], "arm.L is not selected");
    assert_eq!(
        h.state().history().undo_len(),
        steps + 1,
        "one drag, one step"
    );

    // Escape, or a right click, in the middle of a drag puts both back exactly, records
    // nothing and keeps the selection.
    let centre = view.project(pivot + Vec3::X * step(body).x).unwrap();
    let grab = Pos2::new(centre.x + 60.0, centre.y);
    for cancel in [None, Some(PointerButton::Secondary)] {
        pointer(&mut h, grab, None);
        pointer(&mut h, grab, Some(true));
        for i in 1..=3 {
            pointer(&mut h, grab + egui::vec2(10.0 * i as f32, 0.0), None);
        }
        assert_ne!(scene(&h), after, "the drag shows while it runs");
        match cancel {
            None => h.key_press(Key::Escape),
            Some(button) => h.event(egui::Event::PointerButton {
                pos: grab + egui::vec2(30.0, 0.0),
                button,
                pressed: true,
                modifiers: Modifiers::NONE,
            }),
        }
        h.run();
        pointer(&mut h, grab + egui::vec2(40.0, 0.0), None);
        assert_eq!(
            scene(&h),
            after,
            "cancelled: the project as before the drag"
        );
        pointer(&mut h, grab + egui::vec2(40.0, 0.0), Some(false));
        if cancel.is_some() {
            h.event(egui::Event::PointerButton {
                pos: grab + egui::vec2(40.0, 0.0),
                button: PointerButton::Secondary,
                pressed: false,
                modifiers: Modifiers::NONE,
            });
            h.run();
        }
        assert_eq!(scene(&h), after);
        assert_eq!(
            h.state().history().undo_len(),
            steps + 1,
            "and records nothing"
        );
        assert_eq!(
            h.state().state().selected().count(),
            2,
            "Escape did not deselect"
        );
    }
}

#[test]
fn mirror_follows_each_selected_brush_once_and_skips_selected_partners() {
    let mut h = harness(Project::new(two_arms()));
    select(&mut h, "body");
    let left = shift_select(&mut h, "arm.L");
    let (body, right) = (0, 2);
    h.get_by_label("X").click();
    h.run();
    hover_viewport(&mut h);
    let before = scene(&h);
    let x = |s: &Scene, i: usize| s.brushes[i].transform.translation.x;
    keys(
        &mut h,
        &[
            Key::G,
            Key::X,
            Key::Num0,
            Key::Period,
            Key::Num3,
            Key::Enter,
        ],
    );
    let after = scene(&h);
    assert_eq!(x(&after, body), x(&before, body) + 0.3f32);
    assert_eq!(x(&after, left), x(&before, left) + 0.3f32);
    assert_eq!(x(&after, right), -x(&after, left), "arm.R follows arm.L");

    // With both arms selected each moves by the typed amount once: the mirror does not also
    // move either as the other's partner.
    select(&mut h, "arm.L");
    shift_select(&mut h, "arm.R");
    hover_viewport(&mut h);
    keys(
        &mut h,
        &[
            Key::G,
            Key::X,
            Key::Num0,
            Key::Period,
            Key::Num3,
            Key::Enter,
        ],
    );
    let last = scene(&h);
    assert_eq!(x(&last, left), x(&after, left) + 0.3f32);
    assert_eq!(x(&last, right), x(&after, right) + 0.3f32);
    assert_eq!(last.brushes[body], after.brushes[body]);
}
