//! The FFD tool through the real app with kittest: a click takes a control point, G with a typed
//! distance and a drag of the move gizmo's arrow move it (one undo step each, undone exactly), a
//! boundary point is refused, a box selects the points inside it, a new lattice fits the
//! selection, and a snapshot of the cage.
//!
//! Snapshots render on wgpu: run through `scripts/test` (or with lavapipe set up as it does).

use crate::common;

use common::{harness, scene, snapshot};
use eframe::egui::{self, Key, Modifiers, PointerButton, Pos2, accesskit::Role};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::Vec3;
use sinew_core::brush::{Brush, Shape};
use sinew_core::deform::{Deformer, Ffd};
use sinew_core::ir::compile_brushes;
use sinew_core::scene::Scene;
use sinew_core::validate::FieldPath;
use sinew_editor::app::{Project, SinewApp};
use std::collections::BTreeSet;

/// A ball of radius 0.8 in a 4×4×4 lattice from −1.2 to 1.2.
fn ball_in_a_lattice() -> Scene {
    let mut scene = Scene::default_scene();
    scene.brushes = vec![Brush::new(Shape::Sphere { radius: 0.8 })];
    scene.deformers = vec![Deformer::Ffd(Ffd::at_rest(
        Vec3::splat(-1.2),
        Vec3::splat(1.2),
        [4, 4, 4],
    ))];
    scene
}

/// The editor on `scene` with only the deformer panel open, the FFD tool on, seen from the
/// front.
fn ffd_harness(scene: Scene) -> Harness<'static, SinewApp> {
    let mut h = common::harness_with(Project::new(scene), common::deformers_only(), false);
    ffd_tool(&mut h);
    h
}

/// Picks the FFD tool in the toolbar and looks from the front (along −z).
fn ffd_tool(h: &mut Harness<'_, SinewApp>) {
    h.get_by_role_and_label(Role::Button, "FFD").click();
    h.run();
    h.key_press(Key::Num1);
    h.run();
}

/// The lattice at the end of the stack.
fn last_ffd(scene: &Scene) -> Ffd {
    match scene.deformers.last() {
        Some(Deformer::Ffd(f)) => f.clone(),
        other => panic!("no FFD at the end of the stack: {other:?}"),
    }
}

/// Where the viewport draws control point `(i, j, k)` of the stack's last lattice.
fn drawn(h: &Harness<'_, SinewApp>, (i, j, k): (usize, usize, usize)) -> Pos2 {
    let (_, view) = h.state().sculpt().view().unwrap();
    let at = view
        .project(last_ffd(&scene(h)).control_point(i, j, k))
        .unwrap();
    Pos2::new(at.x, at.y)
}

fn pointer(h: &mut Harness<'_, SinewApp>, pos: Pos2, pressed: Option<bool>, modifiers: Modifiers) {
    h.event(match pressed {
        None => egui::Event::PointerMoved(pos),
        Some(pressed) => egui::Event::PointerButton {
            pos,
            button: PointerButton::Primary,
            pressed,
            modifiers,
        },
    });
    h.run();
}

/// A drag from `from` to `to` in four steps, `modifiers` held.
fn drag(h: &mut Harness<'_, SinewApp>, from: Pos2, to: Pos2, modifiers: Modifiers) {
    h.event(egui::Event::ModifiersChanged(modifiers));
    pointer(h, from, None, modifiers);
    pointer(h, from, Some(true), modifiers);
    for i in 1..=4 {
        pointer(h, from + (to - from) * (i as f32 / 4.0), None, modifiers);
    }
    pointer(h, to, Some(false), modifiers);
    h.event(egui::Event::ModifiersChanged(Modifiers::NONE));
    h.run();
}

fn keys(h: &mut Harness<'_, SinewApp>, keys: &[Key]) {
    for key in keys {
        h.key_press(*key);
        h.run();
    }
}

fn undo(h: &mut Harness<'_, SinewApp>) {
    h.key_press_modifiers(Modifiers::COMMAND, Key::Z);
    h.run();
}

fn selected(h: &Harness<'_, SinewApp>) -> BTreeSet<usize> {
    h.state().ffd_selected().clone()
}

#[test]
fn g_with_a_typed_distance_moves_the_clicked_point_exactly_and_undo_puts_it_back() {
    let mut h = ffd_harness(ball_in_a_lattice());
    let before = scene(&h);
    let ffd = last_ffd(&before);
    let steps = h.state().history().undo_len();
    let point = ffd.index(1, 2, 2);
    let at = drawn(&h, (1, 2, 2));
    common::click_at(&mut h, at);
    assert_eq!(selected(&h), BTreeSet::from([point]));
    assert_eq!(scene(&h), before, "a click selects, it does not edit");

    keys(&mut h, &[Key::G, Key::X, Key::Num0, Key::Period, Key::Num5]);
    let status = h.state().state().notice.clone();
    assert_eq!(status.as_deref(), Some("Move points X 0.5"));
    keys(&mut h, &[Key::Enter]);
    let after = last_ffd(&scene(&h));
    assert_eq!(after.offsets[point], Vec3::new(0.5, 0.0, 0.0));
    for (i, (a, b)) in after.offsets.iter().zip(&ffd.offsets).enumerate() {
        if i != point {
            assert_eq!(a, b, "point {i} stayed");
        }
    }
    assert_eq!(scene(&h).brushes, before.brushes);
    assert_eq!(
        h.state().history().undo_len(),
        steps + 1,
        "one move, one step"
    );

    undo(&mut h);
    assert_eq!(scene(&h), before);
}

#[test]
fn a_drag_of_the_gizmos_x_arrow_moves_the_selected_points_along_x_in_one_step() {
    let mut h = ffd_harness(ball_in_a_lattice());
    let before = scene(&h);
    let ffd = last_ffd(&before);
    let steps = h.state().history().undo_len();
    // Diagonal from each other, so the second is clear of the first one's gizmo arrows.
    let points = [ffd.index(1, 1, 1), ffd.index(2, 2, 1)];
    let at = drawn(&h, (1, 1, 1));
    common::click_at(&mut h, at);
    let at = drawn(&h, (2, 2, 1));
    common::click_with(&mut h, at, PointerButton::Primary, Modifiers::SHIFT);
    assert_eq!(selected(&h), BTreeSet::from(points));

    // The gizmo sits on the points' mean; the front view draws its X arrow flat on screen,
    // 70 points long.
    let pivot = (ffd.control_point(1, 1, 1) + ffd.control_point(2, 2, 1)) / 2.0;
    let (_, view) = h.state().sculpt().view().unwrap();
    let centre = view.project(pivot).unwrap();
    let grab = Pos2::new(centre.x + 55.0, centre.y);
    drag(&mut h, grab, grab + egui::vec2(30.0, 0.0), Modifiers::NONE);

    let after = last_ffd(&scene(&h));
    let predicted = 30.0 * view.world_per_point(pivot);
    for p in points {
        let moved = after.offsets[p];
        // Tolerance: f32 rounding of the ray-axis solution, 1e-4 units (under 0.01 point).
        assert!((moved.x - predicted).abs() < 1e-4, "{moved} vs {predicted}");
        assert_eq!((moved.y, moved.z), (0.0, 0.0), "held to the X arrow");
    }
    assert_eq!(
        h.state().history().undo_len(),
        steps + 1,
        "one drag, one step"
    );
    undo(&mut h);
    assert_eq!(scene(&h), before);
}

#[test]
fn a_boundary_point_is_refused_and_cannot_be_moved() {
    let mut h = ffd_harness(ball_in_a_lattice());
    let before = scene(&h);
    let steps = h.state().history().undo_len();
    let inner = last_ffd(&before).index(1, 1, 2);
    let at = drawn(&h, (1, 1, 2));
    common::click_at(&mut h, at);
    // A corner, alone on screen; a Shift-click on it adds nothing.
    let corner = drawn(&h, (0, 3, 3));
    common::click_with(&mut h, corner, PointerButton::Primary, Modifiers::SHIFT);
    assert_eq!(selected(&h), BTreeSet::from([inner]));
    let notice = h.state().state().notice.clone().unwrap_or_default();
    assert!(notice.contains("boundary points stay at rest"), "{notice}");
    common::click_at(&mut h, corner);
    assert!(
        selected(&h).is_empty(),
        "a plain click on it selects nothing"
    );

    // With nothing selected, G moves nothing, and a box over boundary points only takes none.
    h.hover_at(corner);
    keys(&mut h, &[Key::G, Key::Num1, Key::Enter]);
    let [a, b] = [(0, 3, 3), (3, 3, 3)].map(|p| drawn(&h, p));
    drag(
        &mut h,
        a + egui::vec2(-6.0, -6.0),
        b + egui::vec2(6.0, 6.0),
        Modifiers::NONE,
    );
    assert!(selected(&h).is_empty());
    assert_eq!(scene(&h), before);
    assert_eq!(h.state().history().undo_len(), steps);
}

#[test]
fn a_box_selects_the_movable_points_inside_it_and_shift_adds() {
    let mut h = ffd_harness(ball_in_a_lattice());
    let ffd = last_ffd(&scene(&h));
    let (rect, _) = h.state().sculpt().view().unwrap();
    // The lattice's x = 0 plane is drawn on the viewport's middle column; a box over the left
    // half takes the movable points of x index 1 (x = −0.4), none of index 2.
    let left = drawn(&h, (0, 0, 3)).x.min(drawn(&h, (0, 3, 3)).x) - 10.0;
    let top = drawn(&h, (0, 3, 3)).y - 10.0;
    let bottom = drawn(&h, (0, 0, 3)).y + 10.0;
    let middle = rect.center().x;
    assert!(
        left > rect.left() && top > rect.top() + 30.0,
        "room for the box"
    );
    drag(
        &mut h,
        Pos2::new(left, top),
        Pos2::new(middle - 1.0, bottom),
        Modifiers::NONE,
    );
    let column = |i: usize| -> BTreeSet<usize> {
        (1..3)
            .flat_map(|k| (1..3).map(move |j| (j, k)))
            .map(|(j, k)| ffd.index(i, j, k))
            .collect()
    };
    assert_eq!(selected(&h), column(1));
    let right = drawn(&h, (3, 0, 3)).x + 10.0;
    drag(
        &mut h,
        Pos2::new(right, top),
        Pos2::new(middle + 1.0, bottom),
        Modifiers::SHIFT,
    );
    let both: BTreeSet<usize> = column(1).union(&column(2)).copied().collect();
    assert_eq!(selected(&h), both, "Shift adds the right half's");
    // A click on nothing clears.
    common::click_at(&mut h, Pos2::new(left, bottom + 20.0));
    assert!(selected(&h).is_empty());
}

/// Add → Deformer → FFD lattice in the menu bar.
fn add_lattice(h: &mut Harness<'_, SinewApp>) {
    for label in ["Add", "Deformer", "FFD lattice"] {
        h.get_by_role_and_label(Role::Button, label).click();
        h.run();
    }
}

#[test]
fn a_new_lattice_fits_the_selected_brush() {
    let mut h = harness(Project::new(Scene::default_scene()));
    h.get_by_role_and_label(Role::Button, "head").click();
    h.run();
    let s = scene(&h);
    let head = s.brushes.iter().position(|b| b.name == "head").unwrap();
    let program = compile_brushes(std::slice::from_ref(&s.brushes[head]), &FieldPath::root());
    let bounds = program.unwrap().bounds;
    add_lattice(&mut h);
    let ffd = last_ffd(&scene(&h));
    // The head's box, 5 % of its largest side out from it on every side: not the creature's.
    let margin = Vec3::splat(0.05 * bounds.size().max_element());
    assert!(
        ffd.min.abs_diff_eq(bounds.min - margin, 1e-5),
        "{}",
        ffd.min
    );
    assert!(
        ffd.max.abs_diff_eq(bounds.max + margin, 1e-5),
        "{}",
        ffd.max
    );
    let creature = s.compile().unwrap().bounds;
    assert!(creature.size().max_element() > 1.5 * bounds.size().max_element());
}

#[test]
fn snapshot_ffd_cage() {
    // The creature's body in a lattice fitted to it, the deformer panel the only one open.
    let mut creature = Scene::default_scene();
    let body = creature
        .brushes
        .iter()
        .position(|b| b.name == "body")
        .unwrap();
    let program = compile_brushes(
        std::slice::from_ref(&creature.brushes[body]),
        &FieldPath::root(),
    );
    let bounds = program.unwrap().bounds.expand(0.1);
    creature.deformers.push(Deformer::Ffd(Ffd::at_rest(
        bounds.min,
        bounds.max,
        [4, 4, 4],
    )));
    let mut h = common::harness_with(Project::new(creature), common::deformers_only(), true);
    ffd_tool(&mut h);
    // The top layer's four movable points, boxed (the boundary points in the box are locked,
    // so left out), lifted with G so the body bulges up, and left selected.
    let row: Vec<Pos2> = [(0, 2, 3), (3, 2, 3), (0, 2, 0), (3, 2, 0)]
        .map(|p| drawn(&h, p))
        .to_vec();
    let lo = row.iter().fold(row[0], |a, b| a.min(*b)) - egui::vec2(10.0, 6.0);
    let hi = row.iter().fold(row[0], |a, b| a.max(*b)) + egui::vec2(10.0, 6.0);
    drag(&mut h, lo, hi, Modifiers::NONE);
    assert_eq!(selected(&h).len(), 4, "the top layer's movable points");
    keys(
        &mut h,
        &[
            Key::G,
            Key::Y,
            Key::Num0,
            Key::Period,
            Key::Num3,
            Key::Enter,
        ],
    );
    // The pointer rests on a corner: "locked at rest".
    let corner = drawn(&h, (0, 3, 3));
    h.hover_at(corner);
    h.run();
    snapshot(&mut h, "ffd_cage");
}
