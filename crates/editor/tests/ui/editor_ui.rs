//! The editor driven through its real UI with egui_kittest: menus, the outliner, the properties
//! panel, shortcuts, undo, files; and snapshots of the window with the viewport's CPU image.
//!
//! Snapshots render on wgpu: run through `scripts/test` (or with lavapipe set up as it does).

use crate::common;

use common::{
    add_from_menu, click_at, default_harness, harness, scene, snapshot, snapshot_harness,
};
use eframe::egui::{self, Key, Modifiers, PointerButton, Pos2, accesskit::Role};
use egui_kittest::kittest::Queryable;
use sinew_core::brush::Shape;
use sinew_core::deform::{Deformer, Twist};
use sinew_core::scene::Scene;
use sinew_editor::app::{BrushPath, Project};
use std::path::PathBuf;
use std::time::Duration;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sinew-editor-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn add_a_sphere_from_the_menu_then_undo_and_redo_restore_the_exact_project() {
    let mut h = default_harness();
    let before = scene(&h);
    add_from_menu(&mut h, "Sphere");
    let after = scene(&h);
    assert_eq!(after.brushes.len(), before.brushes.len() + 1);
    let added = after.brushes.last().unwrap();
    assert_eq!(added.shape, Shape::Sphere { radius: 0.5 });
    assert_eq!(added.name, "sphere");
    assert_eq!(
        h.state().state().selection,
        Some(BrushPath::top(after.brushes.len() - 1)),
        "the new brush is selected"
    );
    assert!(h.state().project().is_dirty());
    assert_eq!(h.state().history().undo_len(), 1);

    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(scene(&h), before, "undo restores the project exactly");
    assert!(!h.state().project().is_dirty());
    h.key_press_modifiers(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
    h.run();
    assert_eq!(scene(&h), after, "redo restores the added sphere exactly");
}

#[test]
fn one_slider_drag_is_one_undo_step() {
    let mut h = default_harness();
    add_from_menu(&mut h, "Sphere");
    let added = scene(&h);
    let steps = h.state().history().undo_len();
    let field = h.get_by_label("radius").rect().center();
    h.event(egui::Event::PointerMoved(field));
    h.run();
    h.event(egui::Event::PointerButton {
        pos: field,
        button: PointerButton::Primary,
        pressed: true,
        modifiers: Modifiers::NONE,
    });
    h.run();
    // Five frames of dragging to the right, each changing the radius.
    for i in 1..=5 {
        h.event(egui::Event::PointerMoved(
            field + egui::vec2(8.0 * i as f32, 0.0),
        ));
        h.run();
    }
    let end = field + egui::vec2(40.0, 0.0);
    h.event(egui::Event::PointerButton {
        pos: end,
        button: PointerButton::Primary,
        pressed: false,
        modifiers: Modifiers::NONE,
    });
    h.run();
    let Shape::Sphere { radius } = scene(&h).brushes.last().unwrap().shape else {
        panic!("still a sphere")
    };
    assert!(radius > 0.5, "the drag grew the radius: {radius}");
    assert_eq!(
        h.state().history().undo_len(),
        steps + 1,
        "the whole drag is one step"
    );
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(scene(&h), added, "one undo takes back the whole drag");
}

#[test]
fn an_invalid_typed_radius_is_refused_with_the_loaders_message() {
    let mut h = default_harness();
    add_from_menu(&mut h, "Sphere");
    let before = scene(&h);
    let index = before.brushes.len() - 1;
    h.get_by_label("radius").focus();
    h.run();
    // The field selects its text when it takes the keyboard; typing replaces it.
    h.event(egui::Event::Text("-1".into()));
    h.run();
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(
        scene(&h),
        before,
        "the refused value never entered the project"
    );
    let error = h
        .state()
        .state()
        .field_error
        .clone()
        .expect("an error is shown");
    assert_eq!(
        error.to_string(),
        format!("brushes[{index}].shape.radius: must be greater than 0, found -1")
    );
    // The loader says the same of that value in a file.
    let mut bad = before.clone();
    bad.brushes[index].shape = Shape::Sphere { radius: -1.0 };
    let loaded = Scene::from_ron(&bad.to_ron().unwrap(), "f.ron").unwrap_err();
    assert_eq!(loaded.to_string(), format!("f.ron: {error}"));
    h.get_by_label("must be greater than 0, found -1");
    // A valid value typed next is taken, and clears the message.
    h.get_by_label("radius").focus();
    h.run();
    h.event(egui::Event::Text("0.75".into()));
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(
        scene(&h).brushes[index].shape,
        Shape::Sphere { radius: 0.75 }
    );
    assert!(h.state().state().field_error.is_none());
}

#[test]
fn save_to_a_temporary_path_and_reload_gives_the_same_project() {
    let dir = temp_dir("save");
    let path = dir.join("edited.ron");
    let mut h = default_harness();
    add_from_menu(&mut h, "Torus");
    h.state_mut().save_as(&path).unwrap();
    h.run();
    assert!(!h.state().project().is_dirty());
    assert_eq!(h.state().project().title(), "edited.ron — sinew");
    let reloaded = Project::open(&path).unwrap();
    assert_eq!(reloaded.scene, scene(&h));

    // Ctrl+S saves later changes to the same file.
    add_from_menu(&mut h, "Cone");
    assert_eq!(h.state().project().title(), "edited.ron • — sinew");
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    assert!(!h.state().project().is_dirty());
    assert_eq!(Scene::load(&path).unwrap(), scene(&h));

    // Opening it in a fresh editor shows the same scene.
    let mut other = harness(Project::open(&path).unwrap());
    other.run();
    assert_eq!(scene(&other), scene(&h));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_outliner_selects_hides_duplicates_and_deletes() {
    let mut h = default_harness();
    let start = scene(&h);
    let head = start.brushes.iter().position(|b| b.name == "head").unwrap();
    h.get_by_role_and_label(Role::Button, "head").click();
    h.run();
    assert_eq!(h.state().state().selection, Some(BrushPath::top(head)));

    h.get_by_label("head visible").click();
    h.run();
    assert!(h.state().state().hidden.contains(&BrushPath::top(head)));
    assert_eq!(scene(&h), start, "hiding is not a project change");
    h.get_by_label("head visible").click();
    h.run();
    assert!(h.state().state().hidden.is_empty());

    h.key_press_modifiers(Modifiers::SHIFT, Key::D);
    h.run();
    let duplicated = scene(&h);
    assert_eq!(duplicated.brushes.len(), start.brushes.len() + 1);
    assert_eq!(duplicated.brushes[head + 1].name, "head copy");
    assert_eq!(h.state().state().selection, Some(BrushPath::top(head + 1)));

    h.key_press(Key::X);
    h.run();
    assert_eq!(scene(&h), start, "deleting the copy gives the start back");
    assert_eq!(
        h.state().state().selection,
        None,
        "the deleted brush is no longer selected"
    );
    h.get_by_role_and_label(Role::Button, "head").click();
    h.run();
    h.key_press(Key::Delete);
    h.run();
    assert_eq!(scene(&h).brushes.len(), start.brushes.len() - 1);
    assert!(scene(&h).brushes.iter().all(|b| b.name != "head"));
}

#[test]
fn the_outliner_sets_a_brushs_op_and_a_refused_blend_stays_out() {
    let mut h = default_harness();
    let start = scene(&h);
    let neck = start.brushes.iter().position(|b| b.name == "neck").unwrap();
    h.get_by_label("op of neck").click();
    h.run();
    h.get_by_role_and_label(Role::Button, "- Subtract").click();
    h.run();
    assert_eq!(
        scene(&h).brushes[neck].op,
        sinew_core::brush::CsgOp::Subtract
    );

    h.get_by_label("blend of neck").focus();
    h.run();
    h.event(egui::Event::Text("-0.2".into()));
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(scene(&h).brushes[neck].blend, start.brushes[neck].blend);
    let error = h.state().state().field_error.clone().unwrap();
    assert_eq!(error.path, format!("brushes[{neck}].blend"));
    assert_eq!(error.message, "must not be negative, found -0.2");
}

#[test]
fn every_primitive_can_be_added_with_shift_a() {
    let mut h = default_harness();
    let n = scene(&h).brushes.len();
    let names = [
        "Sphere",
        "Box",
        "Rounded box",
        "Capsule",
        "Cylinder",
        "Cone",
        "Torus",
        "Ellipsoid",
        "Plane",
        "Group",
    ];
    for name in names {
        h.hover_at(Pos2::new(450.0, 300.0));
        h.key_press_modifiers(Modifiers::SHIFT, Key::A);
        h.run();
        h.get_by_role_and_label(Role::Button, name).click();
        h.run();
    }
    let scene = scene(&h);
    assert_eq!(scene.brushes.len(), n + names.len());
    let kinds: Vec<_> = scene.brushes[n..].iter().map(|b| b.name.as_str()).collect();
    assert_eq!(
        kinds,
        [
            "sphere",
            "box",
            "rounded box",
            "capsule",
            "cylinder",
            "cone",
            "torus",
            "ellipsoid",
            "plane",
            "group"
        ]
    );
}

#[test]
fn numpad_views_and_frame_move_the_camera() {
    let mut h = default_harness();
    h.key_press(Key::Num7);
    h.run();
    let top = h.state().state().camera.camera();
    assert!(
        (top.eye - top.target).normalize().y > 0.999,
        "top view looks down"
    );
    h.key_press(Key::Num1);
    h.run();
    let front = h.state().state().camera.camera();
    assert!(
        (front.eye - front.target).normalize().z > 0.999,
        "front view looks along -Z"
    );
    let before = h.state().state().camera;
    h.key_press(Key::F);
    h.run();
    let framed = h.state().state().camera;
    assert_ne!(framed.target, before.target, "F centres the scene");
    let bounds = scene(&h).compile().unwrap().bounds;
    assert!((framed.target - bounds.center()).length() < 1e-5);
}

#[test]
fn snapshot_of_the_default_scene() {
    let mut h = snapshot_harness();
    snapshot(&mut h, "default_scene");
}

#[test]
fn snapshot_of_a_selected_brush() {
    let mut h = snapshot_harness();
    h.get_by_role_and_label(Role::Button, "head").click();
    h.run();
    snapshot(&mut h, "selected_brush");
}

#[test]
fn a_click_in_the_viewport_selects_the_brush_under_it() {
    let mut h = default_harness();
    // The viewport spans the window between the panels; the creature's body and near hind
    // thigh sit at its centre (see the selected_brush snapshot), sky near its top. The unit
    // tests of app::pick check the geometry exactly; this checks the click reaches it.
    h.get_by_role_and_label(Role::Button, "head").click();
    h.run();
    click_at(&mut h, Pos2::new(420.0, 290.0));
    let picked = h
        .state()
        .state()
        .selection
        .clone()
        .expect("a brush was picked");
    let name = &scene(&h).brushes[picked.indices()[0]].name;
    assert!(
        ["body", "belly", "hind thigh left"].contains(&name.as_str()),
        "the click picked {name}"
    );
    click_at(&mut h, Pos2::new(420.0, 60.0));
    assert_eq!(
        h.state().state().selection,
        None,
        "a click on the sky deselects"
    );
}

#[test]
fn a_click_in_a_deformed_view_selects_along_the_curved_ray() {
    // The creature twisted about its long axis: the picker thread traces the curved ray. The
    // unit tests of app::pick and sinew_core::live::pick check the geometry; this checks that a
    // click reaches the picker and its answer selects.
    let mut creature = Scene::default_scene();
    creature.deformers = vec![Deformer::Twist(Twist {
        id: Default::default(),
        origin: glam::Vec3::new(0.0, 0.8, 0.0),
        axis: glam::Vec3::X,
        rate: 0.35,
    })];
    let mut h = harness(Project::new(creature));
    click_at(&mut h, Pos2::new(420.0, 290.0));
    assert!(h.state_mut().wait_for_picks(Duration::from_secs(120)));
    h.run();
    let picked = h.state().state().selection.clone();
    assert!(picked.is_some(), "the click picked nothing");
    click_at(&mut h, Pos2::new(420.0, 60.0));
    assert!(h.state_mut().wait_for_picks(Duration::from_secs(120)));
    h.run();
    assert_eq!(
        h.state().state().selection,
        None,
        "a click on the sky deselects"
    );
}

#[test]
fn delete_duplicate_and_hide_act_on_every_selected_brush_in_one_step() {
    let mut h = default_harness();
    let start = scene(&h);
    let index = |s: &Scene, name: &str| s.brushes.iter().position(|b| b.name == name);
    let (head, body) = (
        index(&start, "head").unwrap(),
        index(&start, "body").unwrap(),
    );
    h.get_by_role_and_label(Role::Button, "head").click();
    h.run();
    common::shift_click_row(&mut h, "body");
    let steps = h.state().history().undo_len();

    // H hides both, H again shows both; neither is a project change.
    h.key_press(Key::H);
    h.run();
    let both = [BrushPath::top(head), BrushPath::top(body)];
    assert_eq!(h.state().state().hidden, both.clone().into());
    h.key_press(Key::H);
    h.run();
    assert!(h.state().state().hidden.is_empty());
    // The outliner eye of a selected brush takes the selection with it; another brush's eye
    // hides that brush only.
    h.get_by_label("head visible").click();
    h.run();
    assert_eq!(h.state().state().hidden, both.clone().into());
    h.get_by_label("body visible").click();
    h.run();
    assert!(h.state().state().hidden.is_empty());
    let neck = index(&start, "neck").unwrap();
    h.get_by_label("neck visible").click();
    h.run();
    assert_eq!(h.state().state().hidden, [BrushPath::top(neck)].into());
    h.key_press_modifiers(Modifiers::ALT, Key::H);
    h.run();

    // Shift+D copies both, each after its original, in one step; the copies are selected, the
    // active brush's copy active.
    h.key_press_modifiers(Modifiers::SHIFT, Key::D);
    h.run();
    let copied = scene(&h);
    assert_eq!(copied.brushes.len(), start.brushes.len() + 2);
    let body_copy = index(&copied, "body copy").unwrap();
    let head_copy = index(&copied, "head copy").unwrap();
    assert_eq!(body_copy, index(&copied, "body").unwrap() + 1);
    assert_eq!(head_copy, index(&copied, "head").unwrap() + 1);
    assert_eq!(copied.brushes[body_copy].shape, start.brushes[body].shape);
    let state = h.state().state();
    assert_eq!(state.selection, Some(BrushPath::top(body_copy)));
    assert_eq!(state.also_selected, [BrushPath::top(head_copy)].into());
    assert_eq!(h.state().history().undo_len(), steps + 1);

    // X deletes both copies in one step: the start again.
    h.key_press(Key::X);
    h.run();
    assert_eq!(scene(&h), start);
    assert_eq!(h.state().state().selected().count(), 0);
    assert_eq!(h.state().history().undo_len(), steps + 2);

    // Delete with the two originals selected removes both in one step; one undo brings both
    // back exactly.
    h.get_by_role_and_label(Role::Button, "body").click();
    h.run();
    common::shift_click_row(&mut h, "head");
    h.key_press(Key::Delete);
    h.run();
    let deleted = scene(&h);
    assert_eq!(deleted.brushes.len(), start.brushes.len() - 2);
    assert!(index(&deleted, "head").is_none() && index(&deleted, "body").is_none());
    assert_eq!(h.state().history().undo_len(), steps + 3, "one step");
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(scene(&h), start, "one undo restores the exact project");
}

#[test]
fn frame_selected_frames_every_selected_brush() {
    use sinew_core::ir::compile_brushes;
    use sinew_core::validate::FieldPath;
    let mut h = default_harness();
    let start = scene(&h);
    let bounds = |name: &str| {
        let b = start.brushes.iter().find(|b| b.name == name).unwrap();
        compile_brushes(std::slice::from_ref(b), &FieldPath::root())
            .unwrap()
            .bounds
    };
    h.get_by_role_and_label(Role::Button, "head").click();
    h.run();
    h.key_press(Key::F);
    h.run();
    let head = h.state().state().camera;
    assert!((head.target - bounds("head").center()).length() < 1e-5);
    common::shift_click_row(&mut h, "tail tip");
    h.key_press(Key::F);
    h.run();
    let both = h.state().state().camera;
    let union = bounds("head").union(&bounds("tail tip"));
    assert!(
        (both.target - union.center()).length() < 1e-5,
        "{}",
        both.target
    );
    assert!(both.distance > head.distance, "the view holds both");
}

#[test]
fn a_long_notice_is_cut_to_the_status_bar_with_an_ellipsis() {
    let mut h = snapshot_harness();
    let long = format!("a long notice:{}", " and more".repeat(60));
    h.state_mut().state_mut().notice = Some(long.clone());
    h.run();
    let window = h.ctx.content_rect();
    let label = h.get_by_label_contains("a long notice:");
    assert!(
        label.rect().max.x <= window.max.x + 1.0,
        "the notice ends at x = {} in a window {} wide",
        label.rect().max.x,
        window.width()
    );
    snapshot(&mut h, "long_notice");
}
