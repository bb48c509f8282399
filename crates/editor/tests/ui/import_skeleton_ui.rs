//! File → Import glTF skeleton… through the real UI: the Fox sample read on the worker, fitted
//! in its window (scale, axis conversion, quarter turns, translation, Fit to shape), accepted as
//! one undo step or cancelled; merged into an existing skin through the joint-name mapping; and a
//! snapshot of the fitting window with its preview over the creature.

use crate::common;

use common::{harness, scene, snapshot, snapshot_harness_of};
use eframe::egui::accesskit::Role;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use glam::{Quat, Vec3};
use sinew_core::bounds::Aabb;
use sinew_core::brush::{Shape, Transform};
use sinew_core::deform::{Deformer, Skin};
use sinew_core::gltf::{ImportOptions, import_skin};
use sinew_core::rig::WeightSettings;
use sinew_core::scene::Scene;
use sinew_editor::app::import_skeleton::Fitting;
use sinew_editor::app::import_skeleton::fitting::{UpAxis, rest_positions};
use sinew_editor::app::{Action, Project, SinewApp};
use std::path::PathBuf;
use std::time::Duration;

/// The repository's Fox sample (24 joints, three clips; see tests/data/gltf/README.md).
fn fox() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/gltf/Fox.glb")
}

/// The creature's brushes without its skin (or any deformer).
fn creature_without_deformers() -> Scene {
    let mut scene = Scene::default_scene();
    scene.deformers.clear();
    scene
}

/// Reads the Fox as the dialog's pick would, and waits for the fitting window.
fn import_fox(h: &mut Harness<'_, SinewApp>) {
    let ctx = h.ctx.clone();
    let import = h.state_mut().skeleton_import_mut();
    import.read(fox(), &ctx);
    assert!(
        import.wait(Duration::from_secs(30)),
        "the read did not finish"
    );
    h.run();
    assert!(h.state_mut().skeleton_import_mut().fitting().is_some());
}

fn skins(scene: &Scene) -> Vec<Skin> {
    scene
        .deformers
        .iter()
        .filter_map(|d| match d {
            Deformer::Skin(s) => Some(s.clone()),
            _ => None,
        })
        .collect()
}

#[test]
fn a_fitted_import_adds_one_skin_at_the_fitted_rest_pose_and_undo_restores_the_project() {
    let mut h = harness(Project::new(creature_without_deformers()));
    h.run();
    let before = scene(&h);
    let steps = h.state().history().undo_len();
    import_fox(&mut h);
    let (scale, translation) = (0.01, Vec3::new(0.1, 0.5, -0.2));
    {
        let fitting = h.state_mut().skeleton_import_mut().fitting_mut().unwrap();
        fitting.controls.scale = scale;
        fitting.controls.up = UpAxis::YToZ;
        fitting.controls.quarter_turns = 1;
        fitting.controls.translation = translation;
    }
    h.run();
    assert_eq!(scene(&h), before, "the preview changes nothing");
    h.get_by_label("Accept").click();
    h.run();
    assert!(h.state_mut().skeleton_import_mut().fitting().is_none());
    let after = scene(&h);
    let added = skins(&after);
    assert_eq!(added.len(), 1);
    // The expected rest pose, from the file read again: a root takes the whole fit (a quarter
    // turn about y after +y → +z, the scale, the move), every other joint its translation scaled.
    let file = import_skin(&fox(), &ImportOptions::default()).unwrap().skin;
    let turn = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2)
        * Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    assert_eq!(added[0].joints.len(), 24);
    for (got, file) in added[0].joints.iter().zip(&file.joints) {
        let t = file.rest.translation;
        let want = match file.parent {
            None => turn * (t * scale) + translation,
            Some(_) => t * scale,
        };
        let turned = match file.parent {
            None => turn * file.rest.rotation,
            Some(_) => file.rest.rotation,
        };
        assert!(
            got.rest.rotation.dot(turned).abs() > 1.0 - 1e-5,
            "{}: rotation {} is not {turned}",
            file.name,
            got.rest.rotation
        );
        let got = got.rest.translation;
        assert!(
            (got - want).length() < 1e-5 * (1.0 + want.length()),
            "{}: {got} is not {want}",
            file.name
        );
    }
    assert_eq!(added[0].clips.len(), 3);
    assert_eq!(h.state().history().undo_len(), steps + 1, "one undo step");
    let ctx = h.ctx.clone();
    h.state_mut().apply(&ctx, Action::Undo);
    h.run();
    assert_eq!(scene(&h), before, "undo restores the project");
}

/// One box brush, 4 long, 2 tall, 1.5 deep, standing on the ground.
fn a_box() -> Scene {
    let mut scene = creature_without_deformers();
    let mut brush = scene.brushes[0].clone();
    brush.name = "block".to_owned();
    brush.shape = Shape::Box {
        half_size: Vec3::new(2.0, 1.0, 0.75),
    };
    brush.transform = Transform {
        translation: Vec3::new(0.0, 1.0, 0.0),
        ..Transform::default()
    };
    brush.displace = None;
    scene.brushes = vec![brush];
    scene
}

#[test]
fn fit_to_shape_puts_every_joint_inside_a_box_and_cancel_changes_nothing() {
    let mut h = harness(Project::new(a_box()));
    h.run();
    let before = scene(&h);
    let steps = h.state().history().undo_len();
    import_fox(&mut h);
    // As the file has it (centimetres), the Fox stands 60 units tall: hardly a joint inside.
    let (inside, all) = fitting(&mut h).inside_count();
    assert_eq!(all, 24);
    assert!(inside < 4, "{inside} inside before the fit");
    h.get_by_label(&format!("{inside} of 24 joints inside the shape"));
    // The Fox walks along +z; a quarter turn about up lays it along the box's length.
    fitting(&mut h).controls.quarter_turns = 1;
    h.get_by_label("Fit to shape").click();
    h.run();
    let fitting = fitting(&mut h);
    let (inside, _) = fitting.inside_count();
    let scale = fitting.controls.scale;
    let points = rest_positions(&fitting.fitted_joints());
    eprintln!("Fox fitted to a 4 × 2 × 1.5 box: scale {scale}, {inside} of 24 joints inside");
    // Its bounds (0.8 of the box on the tightest axis) sit inside the box.
    let inner = Aabb::new(Vec3::new(-2.0, 0.0, -0.75), Vec3::new(2.0, 2.0, 0.75));
    assert!(points.iter().all(|p| inner.contains(*p)), "{points:?}");
    assert_eq!(inside, 24);
    h.get_by_label("24 of 24 joints inside the shape");
    h.get_by_label("Cancel").click();
    h.run();
    assert!(h.state_mut().skeleton_import_mut().fitting().is_none());
    assert_eq!(scene(&h), before);
    assert_eq!(h.state().history().undo_len(), steps);
}

#[test]
fn fit_to_shape_on_the_creature_keeps_the_skeleton_in_its_brushes_box() {
    let mut h = harness(Project::new(creature_without_deformers()));
    h.run();
    import_fox(&mut h);
    let mut counts = Vec::new();
    for turns in 0..4u8 {
        fitting(&mut h).controls.quarter_turns = turns;
        h.get_by_label("Fit to shape").click();
        h.run();
        let fitting = fitting(&mut h);
        counts.push(fitting.inside_count().0);
        let points = rest_positions(&fitting.fitted_joints());
        // The brushes' box: x from the tail tip to the snout, y from the feet to the head.
        let tight = Aabb::new(Vec3::new(-3.0, -0.1, -0.7), Vec3::new(2.4, 2.3, 0.7));
        assert!(
            points.iter().all(|p| tight.contains(*p)),
            "{turns}: {points:?}"
        );
    }
    eprintln!("Fox fitted to the creature, joints inside for 0 to 3 quarter turns: {counts:?}");
}

fn fitting<'a>(h: &'a mut Harness<'_, SinewApp>) -> &'a mut Fitting {
    h.state_mut()
        .skeleton_import_mut()
        .fitting_mut()
        .expect("the fitting window is open")
}

#[test]
fn merging_maps_joints_by_case_insensitive_name_and_drops_the_unmapped_ones_tracks() {
    // The scene's skin: the Fox's own joints under upper-case names, no clips.
    let file = import_skin(&fox(), &ImportOptions::default()).unwrap().skin;
    let mut existing = Skin {
        clips: Vec::new(),
        weights: WeightSettings { resolution: 8 },
        ..file.clone()
    };
    for joint in &mut existing.joints {
        joint.name = joint.name.to_uppercase();
    }
    let mut start = creature_without_deformers();
    start.deformers.push(Deformer::Skin(existing.clone()));
    let mut h = harness(Project::new(start));
    h.run();
    import_fox(&mut h);
    let dropped = file.joints[3].name.clone();
    {
        let fitting = h.state_mut().skeleton_import_mut().fitting_mut().unwrap();
        let (index, mapping) = fitting.merge.as_mut().expect("the scene has a skin");
        assert_eq!(*index, 0);
        assert!(
            mapping
                .targets
                .iter()
                .enumerate()
                .all(|(i, t)| *t == Some(i))
        );
    }
    h.get_by_label("Every imported joint is mapped.");
    // The row's combo, as a person would: open it and pick "(none)".
    h.get_by_role_and_label(Role::ComboBox, &dropped).click();
    h.run();
    h.get_by_label("(none)").click();
    h.run();
    h.get_by_label(&format!("1 unmapped (their tracks are dropped): {dropped}"));
    h.get_by_label("Accept").click();
    h.run();
    let skin = &skins(&scene(&h))[0];
    assert_eq!(skin.joints, existing.joints, "the skin's joints stay");
    let names: Vec<&str> = skin.clips.iter().map(|c| c.name.as_str()).collect();
    let file_names: Vec<&str> = file.clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, file_names);
    for (clip, from) in skin.clips.iter().zip(&file.clips) {
        let tracks: Vec<String> = clip.tracks.iter().map(|t| t.joint.clone()).collect();
        let want: Vec<String> = from
            .tracks
            .iter()
            .filter(|t| t.joint != dropped)
            .map(|t| t.joint.to_uppercase())
            .collect();
        assert_eq!(tracks, want, "{}", clip.name);
    }
}

#[test]
fn snapshot_of_the_fitting_window_with_its_preview() {
    let mut h = snapshot_harness_of(Project::new(creature_without_deformers()));
    h.run();
    import_fox(&mut h);
    // Along the creature, head to head.
    fitting(&mut h).controls.quarter_turns = 1;
    h.get_by_label("Fit to shape").click();
    h.run();
    snapshot(&mut h, "import_skeleton_fit");
}

#[test]
fn the_file_menu_offers_the_import() {
    let mut h = harness(Project::new(creature_without_deformers()));
    h.run();
    assert!(h.query_by_label("Import glTF skeleton…").is_none());
    h.get_by_label("File").click();
    h.run();
    // Clicking it opens the system's file dialog, which a test cannot answer; the entry is there.
    assert!(h.query_by_label("Import glTF skeleton…").is_some());
}
