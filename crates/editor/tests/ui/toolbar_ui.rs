//! The viewport's transform toolbar through the real UI with egui_kittest: every button stays
//! in view in a narrow viewport, and the pivot it picks decides what R turns the selected
//! brushes about.

use crate::common;

use common::{harness, scene};
use eframe::egui::{self, Key, Modifiers, accesskit::Role};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::Vec3;
use sinew_core::brush::{Brush, Shape};
use sinew_core::scene::Scene;
use sinew_editor::app::{Panels, Persisted, Project, SinewApp};

/// The toolbar's buttons and labels, each of which must be in view.
const TOOLBAR: [&str; 11] = [
    "Select",
    "Move",
    "Rotate",
    "Scale",
    "Kelvinlet",
    "FFD",
    "Local",
    "Mirror",
    "X",
    "Y",
    "Z",
];

/// Asserts that every toolbar button (and the pivot chooser) lies inside the viewport.
fn assert_toolbar_in_view(h: &Harness<'_, SinewApp>) {
    let (viewport, _) = h.state().sculpt().view().expect("the viewport was drawn");
    for label in TOOLBAR {
        let rects: Vec<egui::Rect> = h.get_all_by_label(label).map(|n| n.rect()).collect();
        assert!(
            rects.iter().any(|r| viewport.contains_rect(*r)),
            "{label} at {rects:?} is not inside the viewport {viewport:?}"
        );
    }
    let pivot = h.get_by_role_and_label(Role::ComboBox, "Pivot").rect();
    assert!(viewport.contains_rect(pivot), "{pivot:?} in {viewport:?}");
}

#[test]
fn every_toolbar_button_is_in_view_in_a_narrow_viewport() {
    // Both panels open, the body selected: its properties widen the right panel, and the
    // viewport between the two is 250 points wide (the selected_brush snapshots).
    let mut h = common::default_harness();
    h.get_by_role_and_label(Role::Button, "body").click();
    h.run();
    assert!(h.state().sculpt().view().unwrap().0.width() < 260.0);
    assert_toolbar_in_view(&h);
    // The deformer panel's window (the deformer_panel snapshot): 640 × 440, that panel only,
    // a Kelvinlet's long name widening it.
    let persisted = Persisted {
        panels: Panels {
            outliner: false,
            properties: false,
            deformers: true,
            ..Panels::default()
        },
        ..Persisted::default()
    };
    h = Harness::builder()
        .with_size([640.0, 440.0])
        .with_max_steps(64)
        .build_eframe(|cc| {
            SinewApp::with_persisted(
                &cc.egui_ctx,
                Project::new(Scene::default_scene()),
                persisted,
            )
        });
    h.run();
    for label in ["Add", "Deformer", "Kelvinlet grab"] {
        h.get_by_role_and_label(Role::Button, label).click();
        h.run();
    }
    assert!(h.state().sculpt().view().unwrap().0.width() < 300.0);
    assert_toolbar_in_view(&h);
}

/// Two spheres on the x axis, "a" at x = 1 and "b" at x = 3, and nothing else.
fn two_spheres() -> Scene {
    let mut scene = Scene::default_scene();
    scene.deformers.clear();
    let sphere = |name: &str, x: f32| {
        let mut b = Brush::new(Shape::Sphere { radius: 0.3 }).at(Vec3::new(x, 0.0, 0.0));
        b.name = name.to_owned();
        b
    };
    scene.brushes = vec![sphere("a", 1.0), sphere("b", 3.0)];
    scene
}

#[test]
fn r_turns_two_brushes_about_each_pivot() {
    let mut h = harness(Project::new(two_spheres()));
    h.get_by_role_and_label(Role::Button, "a").click();
    h.run();
    common::shift_click_row(&mut h, "b");
    assert_eq!(
        h.state().state().selected().count(),
        2,
        "b active, a selected"
    );
    h.state_mut().state_mut().cursor = Vec3::new(0.0, 2.0, 0.0);
    let start = scene(&h);

    // R Z 90: a quarter turn about the world's z, (x, y) about the pivot going to (−y, x).
    let cases = [
        (
            "Median point",
            [Vec3::new(2.0, -1.0, 0.0), Vec3::new(2.0, 1.0, 0.0)],
        ),
        ("Individual origins", [Vec3::X, Vec3::new(3.0, 0.0, 0.0)]),
        (
            "3D cursor",
            [Vec3::new(2.0, 3.0, 0.0), Vec3::new(2.0, 5.0, 0.0)],
        ),
        (
            "Active element",
            [Vec3::new(3.0, -2.0, 0.0), Vec3::new(3.0, 0.0, 0.0)],
        ),
    ];
    for (pivot, expected) in cases {
        h.get_by_role_and_label(Role::ComboBox, "Pivot").click();
        h.run();
        h.get_by_label(pivot).click();
        h.run();
        let (rect, _) = h.state().sculpt().view().unwrap();
        h.hover_at(rect.center() + egui::vec2(0.0, 40.0));
        h.run();
        for key in [Key::R, Key::Z, Key::Num9, Key::Num0, Key::Enter] {
            h.key_press(key);
            h.run();
        }
        let turned = scene(&h);
        for (brush, want) in turned.brushes.iter().zip(expected) {
            let t = brush.transform;
            // Tolerance: cos 90° is −4.4e-8 in f32, times arms of at most 3.6 units.
            assert!(
                (t.translation - want).length() < 1e-5,
                "{pivot}: {} at {}, expected {want}",
                brush.name,
                t.translation
            );
            assert!(
                (t.rotation - Vec3::new(0.0, 0.0, 90.0)).length() < 1e-4,
                "{pivot}: {} turned {}",
                brush.name,
                t.rotation
            );
        }
        h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
        h.run();
        assert_eq!(scene(&h), start, "{pivot}: undo restores");
    }
}
