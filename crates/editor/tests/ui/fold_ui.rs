//! Fold warnings: where the deformer stack folds space on the traced paths (det J ≤ 0), the
//! viewport tints those pixels and the status bar names the deformer; and the snapshot of one.
//!
//! Snapshots render on wgpu: run through `scripts/test` (or with lavapipe set up as it does).

use crate::common;

use common::{scene, snapshot, snapshot_harness_of};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sinew_core::scene::Scene;
use sinew_editor::app::{Project, SinewApp};
use std::time::Duration;

/// A blue ball with a Kelvinlet scale brush of `rate` centred on its surface, seen from close by
/// (the stress scene `scale-fold` for a rate of −1.5: det J = (1 + rate)³ at the centre).
fn scaled_ball(rate: f32) -> Project {
    let text = format!(
        r#"Scene(
  version: 1,
  camera: Camera(eye: (3.0, 0.6, 1.2), target: (1.0, 0.0, 0.0), up: (0.0, 1.0, 0.0), fov_y: 30.0),
  brushes: [ Brush(name: "ball", shape: Sphere(radius: 1.0), color: (0.35, 0.45, 0.7)) ],
  deformers: [
    Kelvinlet(Kelvinlet(centre: (1.0, 0.0, 0.0), brush: Scale(rate: {rate}), radius: 1.0)),
  ],
)"#
    );
    Project::new(Scene::from_ron(&text, "scaled ball").unwrap_or_else(|e| panic!("{e}")))
}

/// The window after the full-resolution image, and how many viewport pixels are tinted
/// orange: red well above blue and green above it too, which the blue ball, the sky and the
/// red x axis and cursor (green as low as blue) never are.
fn tinted(h: &mut Harness<'_, SinewApp>) -> usize {
    assert!(
        h.state_mut().wait_for_full_render(Duration::from_secs(120)),
        "the viewport image did not arrive"
    );
    h.run();
    let image = h.render().expect("the window renders");
    // The viewport lies between the outliner (250 points) and the properties (280 points).
    (260..610)
        .flat_map(|x| (40..520).map(move |y| (x, y)))
        .filter(|&(x, y)| {
            let [r, g, b, _] = image.get_pixel(x, y).0;
            i32::from(r) > i32::from(b) + 80 && i32::from(g) > i32::from(b) + 40
        })
        .count()
}

#[test]
fn a_folding_kelvinlet_is_tinted_and_named_in_the_status_bar() {
    let mut h = snapshot_harness_of(scaled_ball(-1.5));
    let count = tinted(&mut h);
    assert!(count > 20, "only {count} tinted pixels");
    let warning = h.get_by_label_contains("folds space over");
    let text = format!("{warning:?}");
    assert!(
        text.contains("deformer 1. Kelvinlet scale"),
        "the warning names the Kelvinlet: {text}"
    );
    assert_eq!(scene(&h).deformers.len(), 1);
    snapshot(&mut h, "fold_warning");
}

#[test]
fn a_scale_that_does_not_fold_shows_no_warning() {
    // Rate −0.9: det J = 0.001 at the centre, small but positive.
    let mut h = snapshot_harness_of(scaled_ball(-0.9));
    assert_eq!(tinted(&mut h), 0);
    assert!(h.query_by_label_contains("folds space over").is_none());
}
