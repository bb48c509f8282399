//! The Kelvinlet tool through the real app with kittest: a press-drag on the creature grabs the
//! surface under the press with a new Kelvinlet whose displacement is the drag, one undo step;
//! Escape and a right click cancel; in a deformed scene the grab starts when the picker's
//! answer comes; the gizmo's radius circle is dragged; and a snapshot of the gizmo.
//!
//! Snapshots render on wgpu: run through `scripts/test` (or with lavapipe set up as it does).

use crate::common;

use common::{default_harness, harness, pointer, press, scene, snapshot, snapshot_harness};
use eframe::egui::{self, Key, Modifiers, PointerButton, Pos2, accesskit::Role};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::Vec3;
use sinew_core::brush::{Brush, Shape};
use sinew_core::deform::{Deformer, Falloff, Kelvinlet, KelvinletBrush, Twist};
use sinew_core::scene::Scene;
use sinew_editor::app::{Project, SinewApp};
use std::time::Duration;

/// The tool's radius on screen, in points (`kelvinlet_tool::GRAB_RADIUS_POINTS`).
const GRAB_RADIUS_POINTS: f32 = 50.0;

/// Moves the pointer from `from` by `by` in four steps.
fn drag_by(h: &mut Harness<'_, SinewApp>, from: Pos2, by: egui::Vec2) -> Pos2 {
    for i in 1..=4 {
        pointer(h, from + by * (i as f32 / 4.0), None);
    }
    from + by
}

/// Picks the Kelvinlet tool in the toolbar and looks from the front (along −z).
fn kelvinlet_tool(h: &mut Harness<'_, SinewApp>) {
    h.get_by_role_and_label(Role::Button, "Kelvinlet").click();
    h.run();
    h.key_press(Key::Num1);
    h.run();
}

/// The front view's scale: world units per viewport point at the depth of `p`. The camera's
/// field of view spans the viewport's shorter side (a tall view is widened to span its width,
/// Blender's sensor fit).
fn world_per_point(h: &Harness<'_, SinewApp>, p: Vec3) -> f32 {
    let (rect, _) = h.state().sculpt().view().unwrap();
    let camera = h.state().state().camera.camera();
    assert!(
        (camera.eye - camera.target).normalize().z > 0.9999,
        "a front view"
    );
    let span = rect.width().min(rect.height());
    2.0 * (camera.eye.z - p.z) * (camera.fov_y.to_radians() * 0.5).tan() / span
}

/// Where the front view draws `p`.
fn on_screen(h: &Harness<'_, SinewApp>, p: Vec3) -> Pos2 {
    let (rect, _) = h.state().sculpt().view().unwrap();
    let camera = h.state().state().camera.camera();
    let per_point = world_per_point(h, p);
    rect.center()
        + egui::vec2(
            (p.x - camera.target.x) / per_point,
            -(p.y - camera.target.y) / per_point,
        )
}

/// The Kelvinlet at the end of the stack.
fn last_kelvinlet(scene: &Scene) -> Kelvinlet {
    match scene.deformers.last() {
        Some(Deformer::Kelvinlet(k)) => k.clone(),
        other => panic!("no Kelvinlet at the end of the stack: {other:?}"),
    }
}

fn displacement(k: &Kelvinlet) -> Vec3 {
    match k.brush {
        KelvinletBrush::Grab { displacement } => displacement,
        ref other => panic!("not a grab: {other:?}"),
    }
}

fn undo(h: &mut Harness<'_, SinewApp>) {
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
}

/// Checks that `k` is centred on what the pointer pressed at `at` and was dragged by `by`
/// (points) in the front view's plane.
fn assert_grabbed(h: &Harness<'_, SinewApp>, k: &Kelvinlet, at: Pos2, by: egui::Vec2) {
    // The press is picked at the centre of its pixel: at most half a pixel (one pixel per
    // point here) off along each axis.
    let drawn = on_screen(h, k.centre);
    assert!(
        (drawn - at).abs().max_elem() <= 0.5 + 1e-3,
        "the centre {} is drawn at {drawn:?}, the press was at {at:?}",
        k.centre
    );
    // On the plane facing the view, screen points map linearly to world units.
    let per_point = world_per_point(h, k.centre);
    let want = Vec3::new(by.x * per_point, -by.y * per_point, 0.0);
    // Tolerance: f32 rounding of four ray-plane intersections of about 1 unit, 1e-5 each.
    assert!(
        (displacement(k) - want).length() < 1e-4,
        "displacement {}, the drag was {want}",
        displacement(k)
    );
    let radius = GRAB_RADIUS_POINTS * per_point;
    assert!(
        (k.radius - radius).abs() < 1e-4 * radius,
        "radius {}, want {radius}",
        k.radius
    );
    assert_eq!(
        h.state().state().deformer,
        Some(k.id),
        "the grab is selected"
    );
}

#[test]
fn a_drag_with_the_kelvinlet_tool_grabs_the_creature_under_the_press_and_undo_takes_it_back() {
    let mut h = default_harness();
    kelvinlet_tool(&mut h);
    let before = scene(&h);
    let steps = h.state().history().undo_len();
    let body = before
        .brushes
        .iter()
        .position(|b| b.name == "body")
        .unwrap();
    // The body's origin, seen from the front, is on the creature.
    let at = on_screen(&h, before.brushes[body].transform.translation);

    pointer(&mut h, at, None);
    press(&mut h, at, true);
    let by = egui::vec2(40.0, -12.0);
    let end = drag_by(&mut h, at, by);
    // The viewport follows the drag: the grab is in the project while the button is held.
    assert_eq!(scene(&h).deformers.len(), before.deformers.len() + 1);
    press(&mut h, end, false);

    let after = scene(&h);
    assert_eq!(after.deformers.len(), before.deformers.len() + 1);
    let k = last_kelvinlet(&after);
    assert_grabbed(&h, &k, at, by);
    // The centre is on the creature's (undeformed: its skin is at rest) surface. Tolerance:
    // the sphere tracer stops within its hit threshold of the surface, under 1e-3 units at
    // this distance.
    let field = before.compile().unwrap();
    let d = field.distance(k.centre);
    assert!(d.abs() < 1e-3, "the centre is {d} from the surface");
    assert_eq!(after.brushes, before.brushes);
    assert_eq!(
        h.state().state().selection,
        None,
        "the press did not select"
    );
    assert_eq!(
        h.state().history().undo_len(),
        steps + 1,
        "one drag, one step"
    );

    undo(&mut h);
    assert_eq!(scene(&h), before);
}

#[test]
fn escape_or_a_right_click_cancels_the_grab_and_a_click_adds_nothing() {
    let mut h = default_harness();
    h.get_by_role_and_label(Role::Button, "body").click();
    h.run();
    let selection = h.state().state().selection.clone();
    assert!(selection.is_some());
    kelvinlet_tool(&mut h);
    let before = scene(&h);
    let steps = h.state().history().undo_len();
    let body = before
        .brushes
        .iter()
        .position(|b| b.name == "body")
        .unwrap();
    let at = on_screen(&h, before.brushes[body].transform.translation);

    pointer(&mut h, at, None);
    press(&mut h, at, true);
    let end = drag_by(&mut h, at, egui::vec2(30.0, 0.0));
    assert_eq!(scene(&h).deformers.len(), 1 + before.deformers.len());
    h.key_press(Key::Escape);
    h.run();
    assert_eq!(scene(&h), before, "Escape put the stack back");
    press(&mut h, end, false);
    assert_eq!(
        h.state().state().selection,
        selection,
        "the tool took Escape: the brush stays selected"
    );

    press(&mut h, at, true);
    drag_by(&mut h, at, egui::vec2(0.0, 30.0));
    pointer(&mut h, end, Some((PointerButton::Secondary, true)));
    assert_eq!(scene(&h), before, "a right click put the stack back");
    pointer(&mut h, end, Some((PointerButton::Secondary, false)));
    press(&mut h, end, false);

    press(&mut h, at, true);
    press(&mut h, at, false);
    assert_eq!(scene(&h), before, "a click without a drag adds nothing");
    assert_eq!(h.state().history().undo_len(), steps);
}

/// A ball, twisted: a deformed scene, cheap to pick.
fn twisted_ball() -> Scene {
    let mut s = Scene::default_scene();
    s.brushes = vec![Brush::new(Shape::Sphere { radius: 0.8 })];
    s.deformers = vec![Deformer::Twist(Twist {
        id: Default::default(),
        origin: Vec3::ZERO,
        axis: Vec3::Y,
        rate: 0.3,
    })];
    s
}

#[test]
fn in_a_deformed_scene_the_grab_starts_when_the_pick_arrives() {
    let mut h = harness(Project::new(twisted_ball()));
    kelvinlet_tool(&mut h);
    let before = scene(&h);
    let at = on_screen(&h, Vec3::new(0.2, 0.3, 0.0));
    pointer(&mut h, at, None);
    press(&mut h, at, true);
    assert!(
        h.state_mut().wait_for_picks(Duration::from_secs(120)),
        "the pick did not come"
    );
    h.run();
    assert_eq!(scene(&h).deformers.len(), 2, "the answer started the grab");
    let by = egui::vec2(-30.0, 20.0);
    let end = drag_by(&mut h, at, by);
    press(&mut h, end, false);
    let after = scene(&h);
    assert_eq!(after.deformers[0], before.deformers[0]);
    assert_grabbed(&h, &last_kelvinlet(&after), at, by);
    // On the front of the ball (the twist about its own axis keeps it a ball of radius 0.8).
    // Tolerance: the curved ray stops within its hit threshold, far under 0.01 units here.
    let centre = last_kelvinlet(&after).centre;
    assert!(
        centre.z > 0.3 && (centre.length() - 0.8).abs() < 0.01,
        "{centre}"
    );
}

#[test]
fn dragging_the_gizmos_radius_circle_sets_the_radius_in_one_step() {
    let mut h = default_harness();
    kelvinlet_tool(&mut h);
    let creature = scene(&h);
    let body = creature
        .brushes
        .iter()
        .position(|b| b.name == "body")
        .unwrap();
    let at = on_screen(&h, creature.brushes[body].transform.translation);
    pointer(&mut h, at, None);
    press(&mut h, at, true);
    let end = drag_by(&mut h, at, egui::vec2(40.0, 0.0));
    press(&mut h, end, false);
    let before = scene(&h);
    let k = last_kelvinlet(&before);
    let steps = h.state().history().undo_len();

    // The radius circle's top, GRAB_RADIUS_POINTS above the centre.
    let centre = on_screen(&h, k.centre);
    let top = centre - egui::vec2(0.0, GRAB_RADIUS_POINTS);
    pointer(&mut h, top, None);
    press(&mut h, top, true);
    let end = drag_by(&mut h, top, egui::vec2(0.0, -20.0));
    press(&mut h, end, false);
    let after = last_kelvinlet(&scene(&h));
    let want = (GRAB_RADIUS_POINTS + 20.0) * world_per_point(&h, k.centre);
    // Tolerance: the centre is drawn within f32 rounding of where `on_screen` puts it.
    assert!(
        (after.radius - want).abs() < 1e-3 * want,
        "radius {}, want {want}",
        after.radius
    );
    assert_eq!((after.centre, after.brush), (k.centre, k.brush.clone()));
    assert_eq!(
        scene(&h).deformers.len(),
        before.deformers.len(),
        "no new grab"
    );
    assert_eq!(h.state().history().undo_len(), steps + 1);
    undo(&mut h);
    assert_eq!(scene(&h), before);
}

#[test]
fn snapshot_kelvinlet_gizmo() {
    let mut h = snapshot_harness();
    kelvinlet_tool(&mut h);
    let creature = scene(&h);
    let head = creature
        .brushes
        .iter()
        .position(|b| b.name == "head")
        .unwrap();
    let at = on_screen(&h, creature.brushes[head].transform.translation);
    pointer(&mut h, at, None);
    press(&mut h, at, true);
    let end = drag_by(&mut h, at, egui::vec2(30.0, -25.0));
    press(&mut h, end, false);
    // Tri-scale falloff, to show the outer radii.
    let radius = last_kelvinlet(&scene(&h)).radius;
    if let Some(Deformer::Kelvinlet(k)) = h.state_mut().project_mut().scene.deformers.last_mut() {
        k.falloff = Falloff::TriScale {
            middle_radius: 1.4 * radius,
            outer_radius: 2.0 * radius,
        };
    }
    h.run();
    pointer(&mut h, at + egui::vec2(0.0, 150.0), None);
    snapshot(&mut h, "kelvinlet_gizmo");
}

/// A ball and one Kelvinlet, with only the deformer panel open and the Kelvinlet selected in
/// it, seen from the front.
fn selected_kelvinlet(k: Kelvinlet) -> Harness<'static, SinewApp> {
    let mut scene = Scene::default_scene();
    scene.brushes = vec![Brush::new(Shape::Sphere { radius: 0.8 })];
    scene.deformers = vec![Deformer::Kelvinlet(k)];
    let mut h = common::harness_with(Project::new(scene), common::deformers_only(), false);
    h.get_by_label_contains("1. Kelvinlet").click();
    h.run();
    h.key_press(Key::Num1);
    h.run();
    h
}

#[test]
fn dragging_the_twist_ring_a_quarter_turn_about_the_centre_adds_a_quarter_turn() {
    let centre = Vec3::new(-0.3, 0.9, 0.3);
    let mut h = selected_kelvinlet(Kelvinlet {
        centre,
        brush: KelvinletBrush::Twist {
            rotation: Vec3::Z * 0.5,
        },
        radius: 0.4,
        ..Kelvinlet::default()
    });
    let steps = h.state().history().undo_len();
    let c = on_screen(&h, centre);
    // The twist axis faces the eye: the ring is a circle of 1.25 radii on screen.
    let ring = 1.25 * 0.4 / world_per_point(&h, centre);
    let on_ring = |a: f32| c + egui::vec2(-a.sin(), -a.cos()) * ring;
    pointer(&mut h, on_ring(0.0), None);
    press(&mut h, on_ring(0.0), true);
    // From the top to the left: a quarter turn, counter-clockwise on screen.
    let quarter = std::f32::consts::FRAC_PI_2;
    for i in 1..=6 {
        pointer(&mut h, on_ring(quarter * i as f32 / 6.0), None);
    }
    press(&mut h, on_ring(quarter), false);
    let k = last_kelvinlet(&scene(&h));
    let KelvinletBrush::Twist { rotation } = k.brush else {
        panic!("{:?}", k.brush)
    };
    // Tolerance: the angles between pointer positions are exact up to f32 rounding of points
    // some 60 points from the centre, about 1e-6 radians a step.
    let want = Vec3::Z * (0.5 + quarter);
    assert!(
        (rotation - want).length() < 1e-3,
        "rotation {rotation}, want {want}"
    );
    assert_eq!((k.centre, k.radius), (centre, 0.4));
    assert_eq!(h.state().history().undo_len(), steps + 1);
}

#[test]
fn an_outer_radius_dragged_inside_the_radius_is_refused_with_the_loaders_message() {
    let centre = Vec3::new(-0.3, 0.9, 0.3);
    let mut h = selected_kelvinlet(Kelvinlet {
        centre,
        brush: KelvinletBrush::Grab {
            displacement: Vec3::new(0.0, 0.2, 0.0),
        },
        radius: 0.3,
        falloff: Falloff::BiScale { outer_radius: 0.6 },
        ..Kelvinlet::default()
    });
    let c = on_screen(&h, centre);
    let per_point = world_per_point(&h, centre);
    // The outer circle's bottom, dragged up in four steps to 0.4875, 0.375, then 0.2625 and
    // 0.15 units from the centre: the loader refuses the last two (not above the radius 0.3).
    let outer = c + egui::vec2(0.0, 0.6 / per_point);
    pointer(&mut h, outer, None);
    press(&mut h, outer, true);
    let end = drag_by(&mut h, outer, egui::vec2(0.0, -0.45 / per_point));
    press(&mut h, end, false);
    let after = scene(&h);
    after
        .check()
        .expect("only valid values entered the project");
    let k = last_kelvinlet(&after);
    let Falloff::BiScale { outer_radius } = k.falloff else {
        panic!("{:?}", k.falloff)
    };
    assert!(
        (outer_radius - 0.375).abs() < 1e-3,
        "outer radius {outer_radius}"
    );
    let notice = h.state().state().notice.clone().unwrap_or_default();
    assert!(
        notice.contains("deformers[0].falloff.outer_radius: must be greater than radius 0.3"),
        "{notice}"
    );
}

#[test]
fn dragging_the_scale_and_pinch_handles_sets_the_rate_and_the_stretch() {
    let centre = Vec3::new(-0.3, 0.9, 0.3);
    let scale = Kelvinlet {
        centre,
        brush: KelvinletBrush::Scale { rate: 0.5 },
        radius: 0.3,
        ..Kelvinlet::default()
    };
    let mut h = selected_kelvinlet(scale);
    let c = on_screen(&h, centre);
    let per_point = world_per_point(&h, centre);
    // The scale handle sits (1 + rate) radii up and to the right of the centre.
    let up_right = egui::vec2(1.0, -1.0).normalized();
    let handle = c + up_right * (1.5 * 0.3 / per_point);
    pointer(&mut h, handle, None);
    press(&mut h, handle, true);
    let end = drag_by(&mut h, handle, up_right * 20.0);
    press(&mut h, end, false);
    let KelvinletBrush::Scale { rate } = last_kelvinlet(&scene(&h)).brush else {
        panic!("a scale")
    };
    // 20 points further out is 20 × per_point / radius more rate. Tolerance: f32 rounding.
    let want = 0.5 + 20.0 * per_point / 0.3;
    assert!((rate - want).abs() < 1e-3, "rate {rate}, want {want}");

    let pinch = Kelvinlet {
        centre,
        brush: KelvinletBrush::Pinch {
            matrix: glam::Mat3::from_diagonal(Vec3::new(0.2, -0.1, -0.1)),
        },
        radius: 0.3,
        ..Kelvinlet::default()
    };
    let mut h = selected_kelvinlet(pinch);
    // The x handle sits (1 + m_xx) radii along +x: flat on screen in the front view.
    let handle = c + egui::vec2(1.2 * 0.3 / per_point, 0.0);
    pointer(&mut h, handle, None);
    press(&mut h, handle, true);
    let end = drag_by(&mut h, handle, egui::vec2(-15.0, 4.0));
    press(&mut h, end, false);
    let k = last_kelvinlet(&scene(&h));
    let KelvinletBrush::Pinch { matrix } = k.brush else {
        panic!("a pinch")
    };
    // The point of the x axis nearest the pointer's ray is 15 points nearer the centre (the
    // 4 points off the axis do not count); half the change leaves each other diagonal entry.
    let change = -15.0 * per_point / 0.3;
    let want = glam::Mat3::from_diagonal(Vec3::new(
        0.2 + change,
        -0.1 - change / 2.0,
        -0.1 - change / 2.0,
    ));
    assert!(matrix.abs_diff_eq(want, 1e-3), "{matrix} vs {want}");
    scene(&h).check().expect("still symmetric and traceless");
}
