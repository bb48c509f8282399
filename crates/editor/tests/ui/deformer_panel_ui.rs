//! The deformer stack panel, driven through the real app with kittest: add from the menu, edit a
//! typed value, the loader's refusals, reorder, duplicate and delete, each one undo step.

use crate::common;

use common::{scene, snapshot};
use eframe::egui::{self, Key, Modifiers, accesskit::Role};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::Vec3;
use sinew_core::brush::{Brush, Shape};
use sinew_core::deform::{Deformer, Falloff, KelvinletBrush, Normalization};
use sinew_core::scene::Scene;
use sinew_editor::app::{Panels, Persisted, Project, SinewApp};
use std::time::Duration;

/// A capsule along x and no deformers: cheap to trace, deformed or not.
fn capsule_scene() -> Scene {
    let mut s = Scene::default_scene();
    s.deformers.clear();
    s.brushes = vec![Brush::new(Shape::Capsule {
        a: Vec3::new(-0.8, 0.0, 0.0),
        b: Vec3::new(0.8, 0.0, 0.0),
        radius: 0.3,
    })];
    s
}

/// Only the deformer panel open, so the viewport stays small.
fn persisted() -> Persisted {
    Persisted {
        panels: Panels {
            outliner: false,
            properties: false,
            history: false,
            deformers: true,
            timeline: false,
        },
        ..Persisted::default()
    }
}

/// A small window: the viewport beside the panel is about 330×390 pixels.
const SIZE: [f32; 2] = [640.0, 440.0];

fn harness() -> Harness<'static, SinewApp> {
    harness_of(capsule_scene())
}

fn harness_of(scene: Scene) -> Harness<'static, SinewApp> {
    let project = Project::new(scene);
    let mut h = Harness::builder()
        .with_size(SIZE)
        .with_max_steps(64)
        .build_eframe(|cc| SinewApp::with_persisted(&cc.egui_ctx, project, persisted()));
    h.run();
    h
}

/// Add → Deformer → `name` in the menu bar.
fn add_deformer(h: &mut Harness<'_, SinewApp>, name: &str) {
    for label in ["Add", "Deformer", name] {
        h.get_by_role_and_label(Role::Button, label).click();
        h.run();
    }
}

/// Types `text` into the field labelled `label` and presses Enter.
fn type_into(h: &mut Harness<'_, SinewApp>, label: &str, text: &str) {
    h.get_by_label(label).focus();
    h.run();
    // The field selects its text when it takes the keyboard; typing replaces it.
    h.event(egui::Event::Text(text.into()));
    h.run();
    h.key_press(Key::Enter);
    h.run();
}

fn undo(h: &mut Harness<'_, SinewApp>) {
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
}

/// The deformers' identities in stack order: what "exactly restored" means beyond equality,
/// which ignores identities.
fn ids(s: &Scene) -> Vec<u64> {
    s.deformers.iter().map(|d| d.id().get()).collect()
}

#[test]
fn a_kelvinlet_added_from_the_menu_has_its_defaults_at_the_scene() {
    let mut h = harness();
    let steps = h.state().history().undo_len();
    add_deformer(&mut h, "Kelvinlet grab");
    let s = scene(&h);
    assert_eq!(s.deformers.len(), 1);
    let Deformer::Kelvinlet(k) = &s.deformers[0] else {
        panic!("a Kelvinlet was added: {:?}", s.deformers[0]);
    };
    // Nothing selected: the grab sits at the centre of the scene's bounds (the capsule's
    // 2.2 × 0.6 × 0.6 box), half its long side in radius, lifting by a quarter radius.
    assert!(k.centre.abs_diff_eq(Vec3::ZERO, 1e-5), "{}", k.centre);
    assert!((k.radius - 1.1).abs() < 1e-5, "{}", k.radius);
    let KelvinletBrush::Grab { displacement } = k.brush else {
        panic!("a grab: {:?}", k.brush);
    };
    assert!(displacement.abs_diff_eq(Vec3::new(0.0, 0.275, 0.0), 1e-5));
    assert_eq!(
        (&k.falloff, k.normalization, k.poisson_ratio),
        (&Falloff::Single, Normalization::Centre, 0.5)
    );
    assert_eq!(
        h.state().state().deformer,
        Some(k.id),
        "the new one is selected"
    );
    assert_eq!(h.state().history().undo_len(), steps + 1, "one undo step");
    h.get_by_label_contains("1. Kelvinlet grab r 1.10");
}

#[test]
fn a_typed_radius_enters_the_project_and_invalid_values_get_the_loaders_message() {
    let mut h = harness();
    add_deformer(&mut h, "Kelvinlet grab");
    type_into(&mut h, "radius", "0.4");
    let Deformer::Kelvinlet(k) = &scene(&h).deformers[0] else {
        panic!("a Kelvinlet");
    };
    assert_eq!(k.radius, 0.4);
    let before = scene(&h);
    for (field, typed, message) in [
        ("radius", "-1", "must be greater than 0, found -1"),
        ("poisson_ratio", "0.6", "must be in (-1, 0.5], found 0.6"),
    ] {
        type_into(&mut h, field, typed);
        assert_eq!(
            scene(&h),
            before,
            "{field} {typed} never entered the project"
        );
        let error = h
            .state()
            .state()
            .deformer_error
            .clone()
            .expect("an error is shown");
        assert_eq!(
            error.to_string(),
            format!("deformers[0].{field}: {message}")
        );
        // The loader says the same of that value in a file.
        let mut bad = before.clone();
        if let Deformer::Kelvinlet(k) = &mut bad.deformers[0] {
            match field {
                "radius" => k.radius = -1.0,
                _ => k.poisson_ratio = 0.6,
            }
        }
        let loaded = Scene::from_ron(&bad.to_ron().unwrap(), "f.ron").unwrap_err();
        assert_eq!(loaded.to_string(), format!("f.ron: {error}"));
        h.get_by_label(message);
    }
}

#[test]
fn reorder_duplicate_and_delete_are_each_one_undo_step_restored_exactly() {
    let mut h = harness();
    add_deformer(&mut h, "Twist");
    add_deformer(&mut h, "Kelvinlet grab");
    let two = scene(&h);
    assert!(matches!(
        two.deformers[..],
        [Deformer::Twist(_), Deformer::Kelvinlet(_)]
    ));
    // The Kelvinlet (selected on adding) moves above the twist.
    h.get_by_role_and_label(Role::Button, "Up").click();
    h.run();
    let moved = scene(&h);
    assert!(matches!(
        moved.deformers[..],
        [Deformer::Kelvinlet(_), Deformer::Twist(_)]
    ));
    undo(&mut h);
    assert_eq!(scene(&h), two);
    assert_eq!(ids(&scene(&h)), ids(&two));

    h.get_by_role_and_label(Role::Button, "Duplicate deformer")
        .click();
    h.run();
    let three = scene(&h);
    assert_eq!(three.deformers.len(), 3);
    assert_eq!(three.deformers[2], three.deformers[1], "the same content");
    assert_ne!(
        three.deformers[2].id(),
        three.deformers[1].id(),
        "a fresh id"
    );
    assert_eq!(h.state().state().deformer, Some(three.deformers[2].id()));

    h.get_by_role_and_label(Role::Button, "Delete deformer")
        .click();
    h.run();
    assert_eq!(scene(&h), two);
    undo(&mut h);
    assert_eq!(ids(&scene(&h)), ids(&three));
}

#[test]
fn the_deformer_panel_looks_right() {
    let project = Project::new(capsule_scene());
    let mut h = Harness::builder()
        .with_size(SIZE)
        .with_max_steps(64)
        .wgpu()
        .with_render_cursor(false)
        .build_eframe(|cc| SinewApp::with_persisted(&cc.egui_ctx, project, persisted()));
    h.run();
    add_deformer(&mut h, "Twist");
    add_deformer(&mut h, "Kelvinlet grab");
    snapshot(&mut h, "deformer_panel");
}

/// The method that drew the viewport's full-resolution image of the current scene.
fn drawn_method(h: &mut Harness<'_, SinewApp>) -> &'static str {
    assert!(h.state_mut().wait_for_full_render(Duration::from_secs(60)));
    h.run();
    h.state().viewport_shown().expect("an image").method
}

#[test]
fn an_unticked_deformer_is_left_out_of_the_viewport_but_not_the_project() {
    let mut h = harness();
    add_deformer(&mut h, "Kelvinlet grab");
    assert_eq!(
        drawn_method(&mut h),
        "nlst",
        "a deformed scene draws with NLST"
    );
    let (before, steps) = (scene(&h), h.state().history().undo_len());
    h.get_by_label("show deformer 1 in the viewport").click();
    h.run();
    assert_ne!(
        drawn_method(&mut h),
        "nlst",
        "nothing deforms the drawn scene"
    );
    assert_eq!(scene(&h), before, "the project keeps the deformer");
    assert_eq!(
        h.state().history().undo_len(),
        steps,
        "not a project change"
    );
    h.get_by_label("show deformer 1 in the viewport").click();
    h.run();
    assert_eq!(drawn_method(&mut h), "nlst");
}

#[test]
fn every_kind_can_be_added_and_shows_its_fields() {
    let mut h = harness();
    for (name, field) in [
        ("Twist", "rate"),
        ("Bend", "towards"),
        ("Kelvinlet grab", "displacement"),
        ("FFD lattice", "offsets[21]"),
    ] {
        add_deformer(&mut h, name);
        // The new deformer is selected and its fields are shown.
        h.get_by_label(field);
    }
    let s = scene(&h);
    assert!(matches!(
        s.deformers[..],
        [
            Deformer::Twist(_),
            Deformer::Bend(_),
            Deformer::Kelvinlet(_),
            Deformer::Ffd(_)
        ]
    ));
    h.get_by_label_contains("4. FFD 4×4×4, 0 points moved");
    h.get_by_label("56 boundary points stay at rest (the format's rule)");
}

#[test]
fn the_creatures_skin_is_listed_read_only() {
    let mut h = harness_of(Scene::default_scene());
    let before = scene(&h);
    h.get_by_label_contains("1. Skin 24 joints, DQS, 2 clips")
        .click();
    h.run();
    h.get_by_label("24");
    h.get_by_label("walk, tail wag");
    h.get_by_label("Skins are read-only here (rigging is not built yet)");
    assert_eq!(scene(&h), before);
}
