//! Files, undo history and recovery driven through the editor's real UI with egui_kittest:
//! saving a hand-written file unchanged and changed, the history panel, dropping files on the
//! window, and the recovery offer at start-up.

use crate::common;

use common::{add_from_menu, default_harness, harness, scene};
use eframe::egui::{self, Key, Modifiers, accesskit::Role};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sinew_core::scene::{DEFAULT_SCENE_RON, Scene};
use sinew_editor::app::{Persisted, Project, SinewApp};
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sinew-files-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The hand-written creature file, copied to `dir`.
fn creature_file(dir: &Path) -> PathBuf {
    let path = dir.join("creature.ron");
    std::fs::write(&path, DEFAULT_SCENE_RON).unwrap();
    path
}

#[test]
fn saving_a_hand_written_file_keeps_it_byte_identical_and_a_change_small() {
    let dir = temp_dir("save");
    let path = creature_file(&dir);
    let mut h = harness(Project::open(&path).unwrap());
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        DEFAULT_SCENE_RON,
        "opened and saved unchanged: the same bytes"
    );
    add_from_menu(&mut h, "Sphere");
    h.key_press_modifiers(Modifiers::COMMAND, Key::S);
    h.run();
    let saved = std::fs::read_to_string(&path).unwrap();
    assert!(!h.state().project().is_dirty());
    assert_eq!(Scene::from_ron(&saved, "saved").unwrap(), scene(&h));
    // Every line of the original is still there, in order: the sphere only added lines.
    let mut rest = saved.lines();
    for line in DEFAULT_SCENE_RON.lines() {
        assert!(rest.any(|l| l == line), "line kept: {line}");
    }
    let added = saved.lines().count() - DEFAULT_SCENE_RON.lines().count();
    assert!(added < 30, "the sphere added {added} lines");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The history panel's row labelled `label`.
fn row(h: &Harness<'_, SinewApp>, label: &str) -> egui::Rect {
    h.get_by_label(label).rect()
}

#[test]
fn the_history_panel_lists_the_steps_and_a_click_jumps_there() {
    let mut h = default_harness();
    let start = scene(&h);
    h.get_by_role_and_label(Role::Button, "View").click();
    h.run();
    h.get_by_label("History").click();
    h.run();
    h.key_press(Key::Escape);
    h.run();
    assert!(h.state().state().persisted.panels.history);
    add_from_menu(&mut h, "Sphere");
    let one = scene(&h);
    add_from_menu(&mut h, "Box");
    let two = scene(&h);
    assert_eq!(h.state().history().undo_len(), 2);
    // The rows name each change; clicking the first jumps back two steps at once.
    let _ = row(&h, "add sphere");
    let _ = row(&h, "add box");
    h.get_by_label("start").click();
    h.run();
    assert_eq!(scene(&h), start, "back to the start in one click");
    assert_eq!(h.state().history().redo_len(), 2);
    h.get_by_label("add box").click();
    h.run();
    assert_eq!(scene(&h), two, "forward two steps in one click");
    h.get_by_label("add sphere").click();
    h.run();
    assert_eq!(scene(&h), one);
    let current: Vec<_> = h
        .state()
        .history()
        .entries()
        .into_iter()
        .filter(|e| e.current)
        .map(|e| e.label)
        .collect();
    assert_eq!(
        current,
        ["add sphere"],
        "the current step is the one clicked"
    );
}

/// A file dropped on the window, as winit reports it.
#[derive(Debug)]
struct Dropped(PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

fn drop_file(h: &mut Harness<'_, SinewApp>, path: &Path) {
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(path.to_owned())));
    h.run();
}

#[test]
fn dropping_a_scene_opens_it_asking_first_and_other_files_get_a_message() {
    let dir = temp_dir("drop");
    let path = dir.join("arm.ron");
    let arm = include_str!("../../../../assets/scenes/arm.ron");
    std::fs::write(&path, arm).unwrap();
    let picture = dir.join("picture.png");
    std::fs::write(&picture, b"not a scene").unwrap();

    let mut h = default_harness();
    drop_file(&mut h, &picture);
    let notice = h.state().state().notice.clone().unwrap_or_default();
    assert!(notice.contains("picture.png is not a scene"), "{notice}");
    assert_eq!(scene(&h), Scene::default_scene(), "nothing was opened");

    // With unsaved changes the editor asks first; Discard changes opens the dropped file.
    add_from_menu(&mut h, "Sphere");
    drop_file(&mut h, &path);
    assert_ne!(scene(&h).brushes.len(), 6, "not opened before the answer");
    h.get_by_label("Discard changes").click();
    h.run();
    assert_eq!(scene(&h), Scene::from_ron(arm, "arm").unwrap());
    assert_eq!(h.state().project().path.as_deref(), Some(path.as_path()));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_recovery_file_is_offered_at_start_and_recovers_as_an_unsaved_project() {
    let dir = temp_dir("recover");
    let path = creature_file(&dir);
    let mut edited = Scene::default_scene();
    edited.brushes[0].blend = 0.2;
    let recovery = dir.join("recovery");
    std::fs::create_dir_all(&recovery).unwrap();
    let text = format!(
        "// sinew recovery of {}\n{}\n",
        path.display(),
        edited.to_ron().unwrap()
    );
    std::fs::write(recovery.join("recovery.ron"), text).unwrap();

    let start = |recovery: PathBuf| {
        let mut h = Harness::builder()
            .with_size(common::SIZE)
            .with_max_steps(64)
            .build_eframe(move |cc| {
                let project = Project::new(Scene::default_scene());
                SinewApp::with_persisted(&cc.egui_ctx, project, Persisted::default())
                    .with_recovery_dir(recovery)
            });
        h.run();
        h
    };
    // Discard keeps the start-up project and deletes the file... after a Recover test below.
    let mut h = start(recovery.clone());
    assert!(h.state().recovery_offer().is_some(), "the file is offered");
    let _ = h.get_by_label_contains("An autosave of creature.ron");
    h.get_by_label("Recover").click();
    h.run();
    let project = h.state().project();
    assert_eq!(
        project.scene, edited,
        "the recovered scene is what was autosaved"
    );
    assert!(project.is_dirty(), "recovered work is unsaved");
    assert_eq!(project.path.as_deref(), Some(path.as_path()));
    assert_eq!(project.title(), "creature.ron • — sinew");
    drop(h);

    let mut h = start(recovery.clone());
    h.get_by_label("Discard").click();
    h.run();
    assert_eq!(scene(&h), Scene::default_scene());
    let gone = std::time::Instant::now();
    while recovery.join("recovery.ron").exists() {
        assert!(gone.elapsed().as_secs() < 10, "Discard deletes the file");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn file_export_render_opens_the_export_dialog() {
    let mut h = default_harness();
    h.get_by_role_and_label(Role::Button, "File").click();
    h.run();
    h.get_by_role_and_label(Role::Button, "Export Render…")
        .click();
    h.run();
    h.get_by_label("Export Render");
    h.get_by_role_and_label(Role::Button, "Export");
    h.get_by_label("Width");
    h.get_by_label("Method");
}
