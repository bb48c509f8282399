//! The `sinew` binary as a process: exit codes and messages on stderr.

use std::process::Command;

fn sinew() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sinew"))
}

#[test]
fn missing_scene_fails_with_the_file_named() {
    let out = sinew()
        .args(["render", "no-such-scene.ron", "--out", "/dev/null"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no-such-scene.ron"), "stderr: {err}");
}

#[test]
fn default_render_writes_a_png() {
    let dir = std::env::temp_dir().join(format!("sinew-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out_png = dir.join("default.png");
    let out = sinew()
        .args(["render", "--width", "48", "--height", "32", "--out"])
        .arg(&out_png)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&out_png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn oversized_resolution_is_refused() {
    let out = sinew()
        .args(["render", "--width", "100000", "--out", "/dev/null"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("width") && err.contains("8192"),
        "stderr: {err}"
    );
}

/// `sinew eval` names no folder of the build machine (its benchmark scenes are built in): the help
/// shows no path under this workspace, and run from an empty folder an unknown scene name is
/// refused with the built-in names listed.
#[test]
fn eval_needs_no_folder_of_the_build_machine() {
    let workspace = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap();
    let help = sinew().args(["eval", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(help.contains("--assets <DIR>"), "help: {help}");
    assert!(
        !help.contains(&*workspace.to_string_lossy()),
        "the help names a folder of the build machine: {help}"
    );

    let dir = std::env::temp_dir().join(format!("sinew-cli-eval-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = sinew()
        .current_dir(&dir)
        .args(["eval", "--scenes", "no-such-scene", "--out", "out"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("no-such-scene") && err.contains("twisted-bar"),
        "stderr: {err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
