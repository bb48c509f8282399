//! A real window under Xvfb: `sinew edit` starts, draws the default scene at full resolution
//! through eframe's wgpu renderer (lavapipe here), and exits cleanly on a scripted quit.
//!
//! Needs `Xvfb` (scripts/test installs `xvfb xauth`) and lavapipe, as scripts/test sets up.

use crate::xvfb;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Longest a start, first full image and quit may take in a test build on 2 cores.
const LIMIT: Duration = Duration::from_secs(180);

#[test]
fn the_editor_opens_a_window_draws_the_default_scene_and_quits_cleanly() {
    let xvfb = xvfb::Xvfb::start();
    let display = xvfb.display.clone();

    // eframe keeps its state under XDG_DATA_HOME: a fresh folder, so the run starts clean.
    let data = std::env::temp_dir().join(format!("sinew-window-{}", std::process::id()));
    std::fs::create_dir_all(&data).unwrap();
    let mut editor = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args(["edit", "--exit-after-render"])
        .env("DISPLAY", &display)
        .env_remove("WAYLAND_DISPLAY")
        .env("XDG_DATA_HOME", &data)
        // Autosave every second while it draws, so the clean quit has a recovery file to remove.
        .env("SINEW_AUTOSAVE_SECS", "1")
        .env_remove("SINEW_RECOVERY_DIR")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the sinew binary starts");
    let deadline = Instant::now() + LIMIT;
    let status = loop {
        if let Some(status) = editor.try_wait().unwrap() {
            break Some(status);
        }
        if Instant::now() > deadline {
            editor.kill().ok();
            break None;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let output = editor.wait_with_output().unwrap();
    drop(xvfb);
    let recovery = data.join("sinew/recovery/recovery.ron");
    let left_behind = recovery.exists();
    std::fs::remove_dir_all(&data).ok();
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    let status = status.unwrap_or_else(|| {
        panic!("the editor did not quit within {LIMIT:?}\nstdout: {stdout}\nstderr: {stderr}")
    });
    assert!(
        status.success(),
        "the editor exited with {status}\nstdout: {stdout}\nstderr: {stderr}"
    );
    assert!(
        stdout.contains("sinew: drew untitled (undeformed) at full resolution"),
        "the editor did not report its full-resolution image\nstdout: {stdout}\nstderr: {stderr}"
    );
    assert!(!left_behind, "a clean quit removes the recovery file");
}
