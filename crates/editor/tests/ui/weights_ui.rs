//! Skinning weights through the real UI with egui_kittest: the skeleton panel computes a skin's
//! bounded biharmonic weights off the UI thread (progress, Cancel), the weights view colours the
//! surface by the selected bone's weight, and a bone outside the shape is explained once; and a
//! snapshot of the weights view.
//!
//! Snapshots render on wgpu: run through `scripts/test` (or with lavapipe set up as it does).

use crate::common;

use common::{harness, snapshot, snapshot_harness_of};
use eframe::egui::{self, Key};
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};
use glam::{Quat, Vec3};
use sinew_core::brush::{Brush, Shape};
use sinew_core::deform::{Deformer, Joint, Pose, Skin, WeightField};
use sinew_core::rig::WeightSettings;
use sinew_core::scene::Scene;
use sinew_editor::app::{Project, SinewApp};
use std::time::{Duration, Instant};

/// Where the two bones' joints sit: the root near the capsule's left end, the tip right of its
/// middle (its leaf bone runs on to x = 1.05).
const ROOT: Vec3 = Vec3::new(-0.9, 1.0, 0.0);
const TIP: Vec3 = Vec3::new(0.4, 1.0, 0.0);

/// A capsule along x at height 1 (x from -1.4 to 1.4 with its caps) with a skin of `joints`
/// (name, parent, world position) at rest, weighed on a grid of `resolution` cells.
fn capsule_with(joints: &[(&str, Option<u32>, Vec3)], resolution: u32) -> Scene {
    let mut scene = Scene::default_scene();
    let template = scene.brushes[0].clone();
    scene.brushes = vec![Brush {
        name: "body".to_owned(),
        shape: Shape::Capsule {
            a: Vec3::new(-1.0, 0.0, 0.0),
            b: Vec3::new(1.0, 0.0, 0.0),
            radius: 0.4,
        },
        transform: sinew_core::brush::Transform {
            translation: Vec3::new(0.0, 1.0, 0.0),
            ..Default::default()
        },
        displace: None,
        ..template
    }];
    let joints = joints
        .iter()
        .map(|&(name, parent, at)| {
            let from = parent.map_or(Vec3::ZERO, |p| joints[p as usize].2);
            let rest = Pose {
                translation: at - from,
                rotation: Quat::IDENTITY,
            };
            Joint {
                name: name.to_owned(),
                parent,
                rest,
                posed: rest,
                ..Default::default()
            }
        })
        .collect();
    scene.deformers = vec![Deformer::Skin(Skin {
        joints,
        weights: WeightSettings { resolution },
        ..Default::default()
    })];
    scene
}

/// Two bones, root and tip, on a coarse grid.
fn two_bones() -> Scene {
    capsule_with(&[("root", None, ROOT), ("tip", Some(0), TIP)], 8)
}

/// Front view, edit mode.
fn edit_mode(h: &mut Harness<'_, SinewApp>) {
    for key in [Key::Num1, Key::Tab] {
        h.key_press(key);
        h.run();
    }
}

/// Clicks the panel's button `label`.
fn press(h: &mut Harness<'_, SinewApp>, label: &str) {
    h.get_by_label(label).click();
    h.run();
}

/// Runs frames until `done` holds or `timeout` passed; whether it held.
fn frames_until(
    h: &mut Harness<'_, SinewApp>,
    timeout: Duration,
    done: impl Fn(&Harness<'_, SinewApp>) -> bool,
) -> bool {
    let deadline = Instant::now() + timeout;
    while !done(h) {
        if Instant::now() > deadline {
            return false;
        }
        std::thread::sleep(Duration::from_millis(20));
        h.run();
    }
    true
}

/// Where the world point `p` is drawn in the viewport.
fn screen(h: &Harness<'_, SinewApp>, p: Vec3) -> egui::Pos2 {
    let (_, view) = h.state().sculpt().view().expect("the viewport was drawn");
    let at = view.project(p).expect("in front of the camera");
    egui::pos2(at.x, at.y)
}

/// The window's colour where the world point `p` is drawn, once the viewport's image is full.
fn colour_at(h: &mut Harness<'_, SinewApp>, p: Vec3) -> [u8; 3] {
    assert!(
        h.state_mut().wait_for_full_render(Duration::from_secs(120)),
        "the viewport image did not arrive"
    );
    h.run();
    let at = screen(h, p);
    let image = h.render().expect("the window renders");
    let ppp = h.ctx.pixels_per_point();
    let px = image.get_pixel((at.x * ppp) as u32, (at.y * ppp) as u32);
    [px[0], px[1], px[2]]
}

/// Whether `c` is the warm (high-weight) end of the ramp: the colour map runs from dark blue at
/// 0 to yellow at 1, shading only darkens it.
fn warm(c: [u8; 3]) -> bool {
    i32::from(c[0]) > i32::from(c[2]) + 40
}

/// Whether `c` is the cold (low-weight) end of the ramp.
fn cold(c: [u8; 3]) -> bool {
    c[2] > c[0]
}

#[test]
fn weights_computed_from_the_panel_colour_the_surface_by_the_selected_bone() {
    let mut h = snapshot_harness_of(Project::new(two_bones()));
    edit_mode(&mut h);
    let authored = h.state().project().scene.clone();
    press(&mut h, "root");
    // Points on the front of the two caps, clear of the bones drawn over the image: the root's
    // bone runs to the tip's joint, the tip's on to x = 1.05.
    let (root_end, tip_end) = (Vec3::new(-1.1, 1.25, 0.0), Vec3::new(1.1, 1.25, 0.0));
    let shaded = colour_at(&mut h, root_end);
    press(&mut h, "Compute weights");
    assert!(
        frames_until(&mut h, Duration::from_secs(60), |h| {
            h.query_by_label_contains("Weights computed").is_some()
        }),
        "the computation did not finish"
    );
    assert!(
        !h.state().rig().weights().is_running(),
        "the progress ended"
    );
    assert!(
        h.query_by_label("Cancel").is_none(),
        "no Cancel once it is done"
    );

    // The field the skin deforms with: each bone's weight is one on its own bone and falls off
    // away from it.
    let computed = h
        .state()
        .rig()
        .weights()
        .computed()
        .expect("weights")
        .clone();
    let w = |joint: usize, p: Vec3| {
        let mut found = 0.0;
        computed.weights.weights(p, &mut |w| {
            if w.joint as usize == joint {
                found = w.weight;
            }
        });
        found
    };
    let on_tip_bone = Vec3::new(0.8, 1.0, 0.0);
    eprintln!(
        "root {} at its joint, tip {} on its bone",
        w(0, ROOT),
        w(1, on_tip_bone)
    );
    assert!(w(0, ROOT) > 0.9 && w(1, ROOT) < 0.1, "{}", w(0, ROOT));
    assert!(w(1, on_tip_bone) > 0.9 && w(0, on_tip_bone) < 0.1);

    assert!(h.query_by_label("weight of").is_none(), "no legend yet");
    press(&mut h, "Show weights");
    h.get_by_label("weight of");
    // The root's end is warm and the far end cold for the root's weight...
    let at_root = colour_at(&mut h, root_end);
    let at_far = colour_at(&mut h, tip_end);
    assert!(warm(at_root), "{at_root:?} (shaded {shaded:?})");
    assert!(cold(at_far), "{at_far:?}");
    assert_ne!(at_root, shaded, "the view replaced the shading");
    // ... and the other way round for the tip's.
    press(&mut h, "tip");
    let (at_root, at_far) = (colour_at(&mut h, root_end), colour_at(&mut h, tip_end));
    assert!(cold(at_root) && warm(at_far), "{at_root:?} {at_far:?}");
    snapshot(&mut h, "weights_view");

    // Weights are a runtime resource: the scene (and so its file) holds only what was authored.
    assert_eq!(h.state().project().scene, authored);
    assert!(!h.state().project().is_dirty(), "nothing to save");
}

#[test]
fn cancel_stops_a_long_computation_and_leaves_the_editor_usable() {
    // A fine grid of three bones: seconds of solves, each iteration a fraction of one.
    let bones = [
        ("root", None, ROOT),
        ("mid", Some(0), Vec3::new(0.0, 1.0, 0.0)),
        ("tip", Some(1), Vec3::new(0.9, 1.0, 0.0)),
    ];
    let mut h = harness(Project::new(capsule_with(&bones, 64)));
    edit_mode(&mut h);
    let steps = h.state().history().undo_len();
    press(&mut h, "Compute weights");
    assert!(h.state().rig().weights().is_running());
    h.get_by_label("Cancel");
    press(&mut h, "Cancel");
    h.get_by_label("Weights cancelled");
    assert!(
        frames_until(&mut h, Duration::from_secs(20), |h| {
            !h.state().rig().weights().is_running()
        }),
        "the computation's thread did not stop"
    );
    assert!(
        h.state().rig().weights().stop_confirmed(),
        "the thread stopped before finishing the solve"
    );
    assert!(h.state().rig().weights().computed().is_none());
    assert_eq!(h.state().history().undo_len(), steps, "nothing was edited");
    // Still usable: a joint is selected from the panel, and Compute is offered again.
    press(&mut h, "mid");
    assert_eq!(h.state().state().selected_joints.len(), 1);
    h.get_by_label("Compute weights again");
}

#[test]
fn a_bone_outside_the_shape_is_explained_once() {
    let stray = Vec3::new(0.0, 3.0, 0.0);
    let scene = capsule_with(&[("root", None, ROOT), ("stray", Some(0), stray)], 8);
    let mut h = harness(Project::new(scene));
    edit_mode(&mut h);
    press(&mut h, "Compute weights");
    assert!(
        frames_until(&mut h, Duration::from_secs(60), |h| {
            !h.state().rig().weights().is_running()
        }),
        "the computation did not end"
    );
    let messages: Vec<String> = h
        .get_all_by_label_contains("outside the shape")
        .map(|n| {
            let node = n.accesskit_node();
            node.label().or_else(|| node.value()).unwrap_or_default()
        })
        .collect();
    assert_eq!(messages.len(), 1, "said once: {messages:?}");
    let message = &messages[0];
    for part in [
        "\"stray\"",
        "Move the joint inside the shape",
        "raise the grid resolution",
    ] {
        assert!(message.contains(part), "{message:?} lacks {part:?}");
    }
    assert_eq!(
        message.matches("no node of the weight grid").count(),
        1,
        "{message:?}"
    );
    assert!(h.state().rig().weights().computed().is_none());
}
