//! Crash recovery with the real binary: `sinew edit` under Xvfb autosaves (every second here)
//! to the recovery folder, is killed with SIGKILL, and the next start offers the recovery file,
//! which loads as an unsaved project named after the original file, equal to what was autosaved.
//!
//! Needs `Xvfb` and lavapipe, as scripts/test sets up.

use crate::xvfb;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sinew_core::scene::Scene;
use sinew_editor::app::{Persisted, Project, SinewApp};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Longest a start and the first autosave may take in a test build on 2 cores.
const LIMIT: Duration = Duration::from_secs(180);

#[test]
fn a_killed_editor_leaves_a_recovery_file_that_the_next_start_offers_and_loads() {
    let xvfb = xvfb::Xvfb::start();
    let dir = std::env::temp_dir().join(format!("sinew-kill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene_file = dir.join("arm.ron");
    let written = include_str!("../../../../assets/scenes/arm.ron");
    std::fs::write(&scene_file, written).unwrap();
    let recovery_dir = dir.join("recovery");
    let recovery_file = recovery_dir.join("recovery.ron");

    let mut editor = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .arg("edit")
        .arg(&scene_file)
        .env("DISPLAY", &xvfb.display)
        .env_remove("WAYLAND_DISPLAY")
        .env("XDG_DATA_HOME", dir.join("data"))
        .env("SINEW_RECOVERY_DIR", &recovery_dir)
        .env("SINEW_AUTOSAVE_SECS", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the sinew binary starts");
    let started = Instant::now();
    while !recovery_file.exists() {
        if let Some(status) = editor.try_wait().unwrap() {
            let output = editor.wait_with_output().unwrap();
            panic!(
                "the editor exited ({status}) before autosaving: {}",
                String::from_utf8_lossy(&output.stderr)
            );
        }
        assert!(started.elapsed() < LIMIT, "no autosave within {LIMIT:?}");
        std::thread::sleep(Duration::from_millis(50));
    }
    // SIGKILL: no clean quit, nothing gets to remove the file.
    editor.kill().unwrap();
    editor.wait().unwrap();
    drop(xvfb);
    let autosaved = std::fs::read_to_string(&recovery_file).expect("the file outlives the kill");
    assert!(
        autosaved.starts_with(&format!("// sinew recovery of {}\n", scene_file.display())),
        "{autosaved}"
    );
    assert!(
        autosaved.ends_with(written),
        "the autosave keeps the file's own text"
    );

    // The next start: the editor finds the file and offers it.
    let folder = recovery_dir.clone();
    let mut h = Harness::builder()
        .with_size([900.0, 560.0])
        .with_max_steps(64)
        .build_eframe(move |cc| {
            let project = Project::new(Scene::default_scene());
            SinewApp::with_persisted(&cc.egui_ctx, project, Persisted::default())
                .with_recovery_dir(folder)
        });
    h.run();
    assert!(
        h.state().recovery_offer().is_some(),
        "the recovery file is offered"
    );
    let _ = h.get_by_label_contains("An autosave of arm.ron");
    h.get_by_label("Recover").click();
    h.run();
    let project = h.state().project();
    assert_eq!(
        project.scene,
        Scene::from_ron(&autosaved, "recovery").unwrap(),
        "the recovered project is what was autosaved"
    );
    assert_eq!(project.scene, Scene::load(&scene_file).unwrap());
    assert_eq!(project.title(), "arm.ron • — sinew");
    assert_eq!(project.path.as_deref(), Some(scene_file.as_path()));
    drop(h);
    std::fs::remove_dir_all(&dir).unwrap();
}
