//! The kittest harness the editor's UI tests share: the app on a project, clicks, and snapshots
//! of the window with the viewport's CPU image.

// Each test binary uses its own part of these helpers.
#![allow(dead_code)]

use eframe::egui::{self, Modifiers, PointerButton, Pos2, accesskit::Role};
use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use sinew_core::scene::Scene;
use sinew_editor::app::{Persisted, Project, SinewApp};
use std::time::Duration;

/// A window wide enough for both panels, small enough that the viewport renders fast.
pub const SIZE: [f32; 2] = [900.0, 560.0];

/// The editor on `project`, without a GPU (nothing is rendered to pixels).
pub fn harness(project: Project) -> Harness<'static, SinewApp> {
    harness_with(project, Persisted::default(), false)
}

/// The editor on the default creature, without a GPU.
pub fn default_harness() -> Harness<'static, SinewApp> {
    harness(Project::new(Scene::default_scene()))
}

/// The project's scene.
pub fn scene(h: &Harness<'_, SinewApp>) -> Scene {
    h.state().project().scene.clone()
}

/// Clicks Add, then the primitive `name`, in the menu bar.
pub fn add_from_menu(h: &mut Harness<'_, SinewApp>, name: &str) {
    h.get_by_role_and_label(Role::Button, "Add").click();
    h.run();
    h.get_by_role_and_label(Role::Button, name).click();
    h.run();
}

/// A click of `button` at `pos` with `modifiers` held: move, press, release.
pub fn click_with(
    h: &mut Harness<'_, SinewApp>,
    pos: Pos2,
    button: PointerButton,
    modifiers: Modifiers,
) {
    h.event(egui::Event::PointerMoved(pos));
    h.event(egui::Event::ModifiersChanged(modifiers));
    h.run();
    // One frame between press and release: a press held longer than egui's click time (while
    // frames keep coming for a refining image) would not be a click.
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos,
            button,
            pressed,
            modifiers,
        });
        h.step();
    }
    h.run();
    h.event(egui::Event::ModifiersChanged(Modifiers::NONE));
    h.run();
}

/// Drags the outliner row named `from` by its name and drops it at `to`.
pub fn drag_row(h: &mut Harness<'_, SinewApp>, from: &str, to: Pos2) {
    let start = h.get_by_role_and_label(Role::Button, from).rect().center();
    h.event(egui::Event::PointerMoved(start));
    h.run();
    h.event(egui::Event::PointerButton {
        pos: start,
        button: PointerButton::Primary,
        pressed: true,
        modifiers: Modifiers::NONE,
    });
    h.run();
    for k in 1..=8 {
        h.event(egui::Event::PointerMoved(
            start + (to - start) * (k as f32 / 8.0),
        ));
        h.run();
    }
    h.event(egui::Event::PointerButton {
        pos: to,
        button: PointerButton::Primary,
        pressed: false,
        modifiers: Modifiers::NONE,
    });
    h.run();
}

/// Shift+clicks the outliner row `name`: adds it to the selection as the active brush.
pub fn shift_click_row(h: &mut Harness<'_, SinewApp>, name: &str) {
    let at = h.get_by_role_and_label(Role::Button, name).rect().center();
    click_with(h, at, PointerButton::Primary, Modifiers::SHIFT);
}

/// A pointer event at `pos`: a move, or `button` pressed (`true`) or released.
pub fn pointer(h: &mut Harness<'_, SinewApp>, pos: Pos2, button: Option<(PointerButton, bool)>) {
    h.event(match button {
        None => egui::Event::PointerMoved(pos),
        Some((button, pressed)) => egui::Event::PointerButton {
            pos,
            button,
            pressed,
            modifiers: Modifiers::NONE,
        },
    });
    h.run();
}

/// The primary button pressed (`true`) or released at `pos`.
pub fn press(h: &mut Harness<'_, SinewApp>, pos: Pos2, pressed: bool) {
    pointer(h, pos, Some((PointerButton::Primary, pressed)));
}

/// The persisted state with only the deformer panel open (the viewport wider, the deformer's
/// handles shown).
pub fn deformers_only() -> Persisted {
    Persisted {
        panels: sinew_editor::app::Panels {
            outliner: false,
            properties: false,
            deformers: true,
            ..Default::default()
        },
        ..Persisted::default()
    }
}

/// The editor on `project` with `persisted`'s panels, rendered on wgpu for snapshots when
/// `wgpu` is set.
pub fn harness_with(
    project: Project,
    persisted: Persisted,
    wgpu: bool,
) -> Harness<'static, SinewApp> {
    let builder = Harness::builder().with_size(SIZE).with_max_steps(64);
    let builder = if wgpu {
        builder.wgpu().with_render_cursor(false)
    } else {
        builder
    };
    let mut h =
        builder.build_eframe(|cc| SinewApp::with_persisted(&cc.egui_ctx, project, persisted));
    h.run();
    h
}

/// A primary click at `pos`: move, press, release.
pub fn click_at(h: &mut Harness<'_, SinewApp>, pos: Pos2) {
    click_with(h, pos, PointerButton::Primary, Modifiers::NONE);
}

/// Snapshot tolerance: the image is the CPU tracer's (bit-exact from run to run) drawn by egui
/// on lavapipe. kittest's default per-pixel threshold (0.6 in squared YIQ distance) absorbs
/// rounding of text anti-aliasing between Mesa builds; at most 0.1 % of the pixels (504 of
/// 900×560) may exceed it, enough for a glyph edge or two, far too few to hide a changed panel
/// or shape. The frame-time and thread-count labels vary by run and machine, so they are masked.
pub fn snapshot(h: &mut Harness<'_, SinewApp>, name: &str) {
    assert!(
        h.state_mut().wait_for_full_render(Duration::from_secs(120)),
        "the viewport image did not arrive"
    );
    h.run();
    let masks: Vec<_> = ["ms", "thread"]
        .iter()
        .flat_map(|text| {
            h.get_all_by_label_contains(text)
                .map(|n| n.rect())
                .collect::<Vec<_>>()
        })
        .collect();
    for rect in masks {
        h.mask(rect);
    }
    let options = SnapshotOptions::new().max_failed_pixels(504);
    h.snapshot_options(name, &options);
}

/// The editor on `project`, rendered on wgpu for snapshots.
pub fn snapshot_harness_of(project: Project) -> Harness<'static, SinewApp> {
    harness_with(project, Persisted::default(), true)
}

/// The editor on the default creature, rendered on wgpu for snapshots.
pub fn snapshot_harness() -> Harness<'static, SinewApp> {
    snapshot_harness_of(Project::new(Scene::default_scene()))
}
