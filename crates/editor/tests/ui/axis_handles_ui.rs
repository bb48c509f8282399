//! The twist and bend handles through the real app with kittest: the twist's angle handle is
//! dragged around its dial and sets the rate, a bend's range end is dragged along the axis, each
//! drag one undo step that undo takes back exactly; a range end dragged past the other is
//! refused with the loader's message; Escape and a right click cancel; and a snapshot of the
//! twist's handles on the twisted bar.
//!
//! Snapshots render on wgpu: run through `scripts/test` (or with lavapipe set up as it does).

use crate::common;

use common::{pointer, press, scene, snapshot};
use eframe::egui::{self, Key, Modifiers, PointerButton, Pos2};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::Vec3;
use sinew_core::brush::{Brush, Shape};
use sinew_core::camera::Camera;
use sinew_core::deform::{Bend, Deformer, Twist};
use sinew_core::scene::Scene;
use sinew_editor::app::axis_handles::{UNIT, dial};
use sinew_editor::app::{Project, SinewApp};

/// Where the viewport draws the world point `p`.
fn on_screen(h: &Harness<'_, SinewApp>, p: Vec3) -> Pos2 {
    let (_, view) = h.state().sculpt().view().expect("the viewport was drawn");
    let at = view.project(p).expect("in front of the eye");
    egui::pos2(at.x, at.y)
}

/// Presses at the world point `from`, moves through `path` (world points), and releases
/// (`release`) at its end.
fn drag_through(h: &mut Harness<'_, SinewApp>, from: Vec3, path: &[Vec3], release: bool) {
    let start = on_screen(h, from);
    pointer(h, start, None);
    press(h, start, true);
    for p in path {
        let at = on_screen(h, *p);
        pointer(h, at, None);
    }
    if release {
        let end = path.last().map_or(start, |p| on_screen(h, *p));
        press(h, end, false);
    }
}

/// `deformer` on a small ball, seen from above and in front (no dial edge-on), with only the
/// deformer panel open and the deformer selected in it.
fn selected(deformer: Deformer, label: &str) -> Harness<'static, SinewApp> {
    let mut scene = Scene::default_scene();
    scene.brushes = vec![Brush::new(Shape::Sphere { radius: 0.5 })];
    scene.deformers = vec![deformer];
    scene.camera = Camera {
        eye: Vec3::new(2.2, 2.4, 5.2),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y: 38.0,
    };
    selected_in(scene, label, false)
}

fn selected_in(scene: Scene, label: &str, wgpu: bool) -> Harness<'static, SinewApp> {
    let mut h = common::harness_with(Project::new(scene), common::deformers_only(), wgpu);
    h.get_by_label_contains(label).click();
    h.run();
    h
}

fn only(h: &Harness<'_, SinewApp>) -> Deformer {
    scene(h).deformers[0].clone()
}

fn undo(h: &mut Harness<'_, SinewApp>) {
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
}

fn twist() -> Deformer {
    Deformer::Twist(Twist {
        origin: Vec3::new(-0.5, 0.0, 0.0),
        axis: Vec3::X,
        rate: 30f32.to_radians(),
        ..Twist::default()
    })
}

#[test]
fn dragging_the_twist_angle_handle_around_its_dial_sets_the_rate() {
    let mut h = selected(twist(), "1. Twist");
    let before = scene(&h);
    let steps = h.state().history().undo_len();
    let d = dial(&only(&h)).unwrap();
    // From 30° to 120° around the dial, in 15° steps, the pointer on the dial's own points.
    let path: Vec<Vec3> = (1..=6)
        .map(|i| d.point((30.0 + 15.0 * i as f32).to_radians()))
        .collect();
    drag_through(&mut h, d.handle(), &path, true);
    let Deformer::Twist(t) = only(&h) else {
        panic!("not a twist")
    };
    // The pointer ray through each drawn dial point meets the dial's plane at that point, so
    // the angle is exact up to f32 rounding of points some 100 points from the eye's axis
    // (about 1e-5 rad a step): 120° over one unit.
    let want = 120f32.to_radians() / UNIT;
    assert!(
        (t.rate - want).abs() < 1e-3,
        "rate {}°/unit, want 120",
        t.rate.to_degrees()
    );
    assert_eq!(t.origin, Vec3::new(-0.5, 0.0, 0.0));
    assert_eq!(t.axis, Vec3::X);
    assert_eq!(h.state().history().undo_len(), steps + 1, "one undo step");
    undo(&mut h);
    assert_eq!(scene(&h), before, "undo restores the exact twist");

    // Dragging the tip re-aims the axis; a right click while held puts it back exactly.
    let tip = Vec3::new(-0.5 + UNIT, 0.0, 0.0);
    drag_through(
        &mut h,
        tip,
        &[tip + Vec3::Y * 0.3, tip + Vec3::Y * 0.6],
        false,
    );
    let Deformer::Twist(aimed) = only(&h) else {
        panic!("not a twist")
    };
    assert!(
        aimed.axis.y > 0.2,
        "the drag turns the axis up: {}",
        aimed.axis
    );
    let end = on_screen(&h, tip + Vec3::Y * 0.6);
    pointer(&mut h, end, Some((PointerButton::Secondary, true)));
    pointer(&mut h, end, Some((PointerButton::Secondary, false)));
    press(&mut h, end, false);
    assert_eq!(scene(&h), before, "a right click cancels");
    assert_eq!(h.state().history().undo_len(), steps, "and records nothing");
}

fn bend() -> Deformer {
    Deformer::Bend(Bend {
        origin: Vec3::new(-1.0, 0.0, 0.0),
        axis: Vec3::X,
        towards: Vec3::Y,
        rate: 20f32.to_radians(),
        range: [0.25, 1.6],
        ..Bend::default()
    })
}

#[test]
fn dragging_a_bend_range_end_along_the_axis_sets_it_and_the_loader_refuses_crossing_ends() {
    let mut h = selected(bend(), "1. Bend");
    let before = scene(&h);
    let steps = h.state().history().undo_len();
    let at = |s: f32| Vec3::new(-1.0 + s, 0.0, 0.0);
    drag_through(&mut h, at(1.6), &[at(1.7), at(1.8), at(1.9), at(2.0)], true);
    let Deformer::Bend(b) = only(&h) else {
        panic!("not a bend")
    };
    // The pointer ray through each drawn axis point passes through that point: exact up to
    // f32 rounding of the closest-point solve (about 1e-5 units).
    assert!((b.range[1] - 2.0).abs() < 1e-3, "range {:?}", b.range);
    assert_eq!(
        (b.range[0], b.rate, b.origin),
        (0.25, 20f32.to_radians(), at(0.0))
    );
    assert_eq!(h.state().history().undo_len(), steps + 1, "one undo step");
    let bent = scene(&h);

    // The start dragged past the end: the loader refuses it, says why, and the last start it
    // took stays; Escape then puts the bend back exactly as the drag found it.
    drag_through(&mut h, at(0.25), &[at(1.0), at(1.9), at(2.3)], false);
    let Deformer::Bend(b) = only(&h) else {
        panic!("not a bend")
    };
    assert!(
        (b.range[0] - 1.9).abs() < 1e-3 && b.range[1] == bent_end(&bent),
        "{:?}",
        b.range
    );
    let notice = h.state().state().notice.clone().unwrap_or_default();
    assert!(
        notice.contains("deformers[0].range: start must not exceed end"),
        "{notice}"
    );
    h.key_press(Key::Escape);
    h.run();
    let end = on_screen(&h, at(2.3));
    press(&mut h, end, false);
    assert_eq!(scene(&h), bent, "Escape cancels the drag");
    assert_eq!(h.state().history().undo_len(), steps + 1);
    undo(&mut h);
    assert_eq!(scene(&h), before, "undo restores the exact bend");
}

fn bent_end(scene: &Scene) -> f32 {
    match &scene.deformers[0] {
        Deformer::Bend(b) => b.range[1],
        other => panic!("not a bend: {other:?}"),
    }
}

#[test]
fn snapshot_twist_handles() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/deformed/twisted-bar.ron"
    );
    let bar = Scene::load(std::path::Path::new(path)).unwrap();
    let mut h = selected_in(bar, "1. Twist", true);
    // The pointer below the bar, on no handle.
    let below = on_screen(&h, Vec3::new(-1.0, -1.2, 0.0));
    pointer(&mut h, below, None);
    snapshot(&mut h, "twist_handles");
}
