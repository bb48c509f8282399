//! Viewport overlays, multi-selection, the 3D cursor and outliner drags, driven through the real
//! UI with egui_kittest; and snapshots of the heatmap, the hull wireframe and an open group.
//!
//! Snapshots render on wgpu: run through `scripts/test` (or with lavapipe set up as it does).

use crate::common;

use common::{
    add_from_menu, click_at, click_with, default_harness, drag_row, harness, scene, snapshot,
    snapshot_harness, snapshot_harness_of,
};
use eframe::egui::{self, Key, Modifiers, PointerButton, Pos2, accesskit::Role};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sinew_core::brush::Shape;
use sinew_core::scene::Scene;
use sinew_editor::app::{BrushPath, Persisted, Project, SinewApp};
use std::time::Duration;

/// A point of the viewport on the creature's body (see the default_scene snapshot).
const ON_BODY: Pos2 = Pos2::new(420.0, 290.0);

/// Turns an overlay on or off through the popover in the viewport's corner.
fn toggle_overlay(h: &mut Harness<'_, SinewApp>, name: &str) {
    h.get_by_role_and_label(Role::Button, "Overlays").click();
    h.run();
    h.get_by_label(name).click();
    h.run();
    // Close the popover again.
    h.key_press(Key::Escape);
    h.run();
}

fn wait_for_image(h: &mut Harness<'_, SinewApp>) -> image::RgbaImage {
    assert!(
        h.state_mut().wait_for_full_render(Duration::from_secs(120)),
        "the viewport image did not arrive"
    );
    h.run();
    h.render().expect("the window renders")
}

#[test]
fn the_heatmap_replaces_the_shaded_image_and_shows_its_legend() {
    let mut h = snapshot_harness();
    let shaded = wait_for_image(&mut h);
    assert!(h.query_by_label("S evals / px").is_none(), "no legend yet");
    toggle_overlay(&mut h, "S-evaluation heatmap");
    assert!(h.state().state().persisted.overlays.heatmap);
    let heat = wait_for_image(&mut h);
    // The viewport lies between the outliner (250 points) and the properties (280 points).
    let changed = (300..600)
        .flat_map(|x| (60..500).map(move |y| (x, y)))
        .filter(|&(x, y)| shaded.get_pixel(x, y) != heat.get_pixel(x, y))
        .count();
    assert!(changed > 300 * 440 / 2, "only {changed} pixels changed");
    h.get_by_label("S evals / px");
    // The legend's top label is the image's costliest pixel, and its bottom 0.
    h.get_by_label("0");
    snapshot(&mut h, "heatmap_overlay");
}

#[test]
fn the_termination_overlay_names_each_reason() {
    let mut h = default_harness();
    toggle_overlay(&mut h, "Termination reasons");
    assert!(h.state_mut().wait_for_full_render(Duration::from_secs(120)));
    h.run();
    for reason in ["hit (grey)", "miss", "out of iterations", "Newton failure"] {
        h.get_by_label_contains(reason);
    }
}

#[test]
fn shift_click_adds_a_second_brush_to_the_selection() {
    let mut h = default_harness();
    let head = scene(&h)
        .brushes
        .iter()
        .position(|b| b.name == "head")
        .unwrap();
    h.get_by_role_and_label(Role::Button, "head").click();
    h.run();
    click_with(&mut h, ON_BODY, PointerButton::Primary, Modifiers::SHIFT);
    let state = h.state().state();
    let active = state
        .selection
        .clone()
        .expect("the clicked brush is active");
    assert_ne!(active, BrushPath::top(head));
    assert_eq!(
        state.also_selected,
        [BrushPath::top(head)].into(),
        "the head stays selected"
    );
    // Shift+click on it again takes it out; the head is active again.
    click_with(&mut h, ON_BODY, PointerButton::Primary, Modifiers::SHIFT);
    let state = h.state().state();
    assert_eq!(state.selection, Some(BrushPath::top(head)));
    assert!(state.also_selected.is_empty());
    // A plain click selects one brush only.
    click_at(&mut h, ON_BODY);
    assert!(h.state().state().also_selected.is_empty());
}

#[test]
fn shift_right_click_places_the_cursor_on_the_surface_and_add_puts_a_sphere_there() {
    let mut h = default_harness();
    assert_eq!(h.state().state().cursor, glam::Vec3::ZERO);
    click_with(&mut h, ON_BODY, PointerButton::Secondary, Modifiers::SHIFT);
    let cursor = h.state().state().cursor;
    // The pick ray stops within a pixel's footprint of the surface (t · pixel angle, about
    // 0.01 at the creature's distance); 0.02 leaves room for the step that crossed it.
    let program = scene(&h).compile().unwrap();
    assert!(
        program.distance(cursor).abs() < 0.02,
        "the cursor {cursor} is on the surface"
    );
    let camera = h.state().state().camera.camera();
    assert!(
        (cursor - camera.eye).dot(camera.target - camera.eye) > 0.0,
        "in front"
    );
    add_from_menu(&mut h, "Sphere");
    let added = scene(&h).brushes.last().unwrap().clone();
    assert_eq!(added.shape, Shape::Sphere { radius: 0.5 });
    assert!(
        (added.transform.translation - cursor).length() < 1e-6,
        "the sphere is at the cursor: {} vs {cursor}",
        added.transform.translation
    );
}

/// The brushes of the creature's claws group.
fn claws_children(scene: &Scene) -> Vec<sinew_core::brush::Brush> {
    let claws = scene.brushes.iter().find(|b| b.name == "claws").unwrap();
    let Shape::Group { brushes } = &claws.shape else {
        panic!("claws is a group")
    };
    brushes.clone()
}

#[test]
fn a_drag_in_the_outliner_reorders_and_re_parents_and_undo_restores() {
    // The creature with its claws group moved up, so that every row dragged over is in view.
    let mut creature = Scene::default_scene();
    let claws = creature
        .brushes
        .iter()
        .position(|b| b.name == "claws")
        .unwrap();
    let group = creature.brushes.remove(claws);
    creature.brushes.insert(1, group);
    let mut h = harness(Project::new(creature));
    let start = scene(&h);
    assert_eq!(start.brushes[0].name, "body");
    let head = start.brushes.iter().position(|b| b.name == "head").unwrap();
    let body_row = h.get_by_role_and_label(Role::Button, "body").rect();
    // Onto the top edge of the first row: before it.
    drag_row(&mut h, "head", body_row.center_top() + egui::vec2(0.0, 2.0));
    let moved = scene(&h);
    assert_eq!(moved.brushes[0].name, "head");
    assert_eq!(moved.brushes[1].name, "body");
    assert_eq!(moved.brushes.len(), start.brushes.len());
    assert_eq!(h.state().state().selection, Some(BrushPath::top(0)));
    let steps = h.state().history().undo_len();
    assert_eq!(steps, 1, "the drag is one undo step");

    // Onto the middle of the claws group's row: into the group, last.
    let children = claws_children(&moved).len();
    let claws_row = h.get_by_role_and_label(Role::Button, "claws").rect();
    drag_row(&mut h, "head", claws_row.center());
    let inside = scene(&h);
    assert!(inside.brushes.iter().all(|b| b.name != "head"));
    let brushes = claws_children(&inside);
    assert_eq!(brushes.len(), children + 1);
    assert_eq!(brushes[children].name, "head");
    assert_eq!(h.state().history().undo_len(), 2);

    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(scene(&h), moved);
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(scene(&h), start, "undo restores the project exactly");
    assert_eq!(scene(&h).brushes[head].name, "head");
}

#[test]
fn double_click_renames_through_the_loaders_check() {
    // Steps of 1/20 s, so that two clicks a few steps apart make a double-click (within 0.3 s).
    let mut h = Harness::builder()
        .with_size(common::SIZE)
        .with_step_dt(0.05)
        .with_max_steps(64)
        .build_eframe(|cc| {
            SinewApp::with_persisted(
                &cc.egui_ctx,
                Project::new(Scene::default_scene()),
                Persisted::default(),
            )
        });
    h.run();
    let neck = scene(&h)
        .brushes
        .iter()
        .position(|b| b.name == "neck")
        .unwrap();
    let row = h
        .get_by_role_and_label(Role::Button, "neck")
        .rect()
        .center();
    h.event(egui::Event::PointerMoved(row));
    h.run();
    for pressed in [true, false, true, false] {
        h.event(egui::Event::PointerButton {
            pos: row,
            button: PointerButton::Primary,
            pressed,
            modifiers: Modifiers::NONE,
        });
        h.step();
    }
    h.run();
    h.get_by_label("rename brush");
    h.event(egui::Event::Text("throat".into()));
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(scene(&h).brushes[neck].name, "throat");
    assert!(
        h.query_by_label("rename brush").is_none(),
        "the field closed"
    );
}

#[test]
fn the_hull_overlay_of_an_undeformed_scene_shows_the_hull_curved_rays_would_start_from() {
    let mut h = default_harness();
    assert!(h.state_mut().wait_for_full_render(Duration::from_secs(120)));
    h.run();
    assert!(h.state().viewport_shown().unwrap().overlay.hull.is_none());
    // Turned on after the full image: the worker recolours it and builds the hull for it.
    toggle_overlay(&mut h, "Hull wireframe");
    let start = std::time::Instant::now();
    loop {
        h.state_mut().wait_for_full_render(Duration::from_secs(1));
        h.run();
        let shown = h.state().viewport_shown().unwrap();
        if let Some(wire) = &shown.overlay.hull {
            assert_eq!(shown.method, "undeformed");
            assert!(wire.triangles > 1000, "{} triangles", wire.triangles);
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no hull wireframe"
        );
    }
}

#[test]
fn snapshot_of_the_hull_wireframe_on_a_deformed_scene() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/deformed/twisted-bar.ron"
    );
    let project = Project::new(Scene::load(std::path::Path::new(path)).unwrap());
    let mut h = snapshot_harness_of(project);
    toggle_overlay(&mut h, "Hull wireframe");
    snapshot(&mut h, "hull_wireframe");
}

#[test]
fn snapshot_of_the_outliner_with_a_group_open() {
    let mut h = snapshot_harness();
    // Scroll the outliner to its end, where the claws group is.
    h.event(egui::Event::PointerMoved(Pos2::new(120.0, 300.0)));
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Point,
        delta: egui::vec2(0.0, -2000.0),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Unknown,
        modifiers: Modifiers::NONE,
    });
    h.run();
    let claws = h.get_by_role_and_label(Role::Button, "claws").rect();
    // The disclosure triangle sits at the row's left, before the eye checkbox.
    click_at(&mut h, Pos2::new(14.0, claws.center().y));
    h.get_by_role_and_label(Role::Button, "front claws right");
    snapshot(&mut h, "outliner_group_open");
}
