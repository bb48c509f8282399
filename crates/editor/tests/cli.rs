//! The `sinew` binary as a process: exit codes and messages on stderr.

use sinew_core::trace::control::calibration_scene;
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

fn temp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("sinew-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr_of(args: &[&std::ffi::OsStr]) -> (bool, String) {
    let out = sinew().args(args).output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn outputs_may_not_overwrite_inputs_or_each_other() {
    let dir = temp("clobber");
    let scene = dir.join("s.ron");
    std::fs::write(&scene, sinew_core::scene::DEFAULT_SCENE_RON).unwrap();
    let (ok, err) = stderr_of(&[
        "export-mesh".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        scene.as_os_str(),
    ]);
    assert!(!ok && err.contains("an input it would overwrite"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&scene).unwrap(),
        sinew_core::scene::DEFAULT_SCENE_RON,
        "the scene was changed"
    );
    let a = dir.join("a.png");
    let (ok, err) = stderr_of(&[
        "render".as_ref(),
        "--out".as_ref(),
        a.as_os_str(),
        "--depth".as_ref(),
        a.as_os_str(),
    ]);
    assert!(!ok && err.contains("same file as --out"), "{err}");
    assert!(!a.exists());
}

#[test]
fn output_names_folders_and_formats_are_handled_or_named() {
    let dir = temp("outputs");
    let jpg = dir.join("x.jpg");
    let small: [&std::ffi::OsStr; 5] = [
        "render".as_ref(),
        "--width".as_ref(),
        "16".as_ref(),
        "--height".as_ref(),
        "16".as_ref(),
    ];
    let with = |extra: &[&std::ffi::OsStr]| {
        let mut args = small.to_vec();
        args.extend_from_slice(extra);
        stderr_of(&args)
    };
    let (ok, err) = with(&["--out".as_ref(), jpg.as_os_str()]);
    assert!(!ok && err.contains("give a name ending in .png"), "{err}");
    assert!(!jpg.exists(), "a refused image left a file");
    let nested = dir.join("new/x.png");
    let (ok, err) = with(&["--out".as_ref(), nested.as_os_str()]);
    assert!(ok && nested.exists(), "{err}");
    let (ok, err) = with(&["--out".as_ref(), dir.as_os_str()]);
    assert!(!ok && err.contains("is a folder"), "{err}");
    let (ok, err) = with(&["--subdiv-levels".as_ref(), "100".as_ref()]);
    assert!(!ok && err.contains("--subdiv-levels"), "{err}");
    assert!(!err.contains("error: error:"), "{err}");
    // Zero grid cells name the flag and its range, not the hull.
    let (ok, err) = with(&["--mesh-res".as_ref(), "0".as_ref()]);
    assert!(
        !ok && err.contains("--mesh-res") && err.contains("1..=256"),
        "{err}"
    );
    let (ok, err) = with(&["--hull-res".as_ref(), "2".as_ref()]);
    assert!(
        !ok && err.contains("--hull-res") && err.contains("4..=256"),
        "{err}"
    );
}

#[test]
fn a_folder_or_device_as_the_scene_is_named_once() {
    let dir = temp("scene-folder");
    let (ok, err) = stderr_of(&["render".as_ref(), dir.as_os_str()]);
    assert!(!ok && err.contains("a folder is not read"), "{err}");
    let (ok, err) = stderr_of(&["render".as_ref(), "/dev/zero".as_ref()]);
    assert!(!ok && err.contains("a device is not read"), "{err}");
    assert_eq!(err.matches("not read").count(), 1, "said twice: {err}");
}

/// `sinew render --backend gpu` of the default creature at 16×16 into a fresh folder named
/// `name`, with `env` changing the environment: whether it succeeded, its stderr, and whether
/// the PNG was written.
fn gpu_render(name: &str, env: impl FnOnce(&mut Command) -> &mut Command) -> (bool, String, bool) {
    let png = temp(name).join("x.png");
    let mut command = sinew();
    command.args([
        "render",
        "--backend",
        "gpu",
        "--width",
        "16",
        "--height",
        "16",
        "--out",
    ]);
    command.arg(&png);
    let out = env(&mut command).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    (out.status.success(), err, png.exists())
}

#[test]
fn a_lost_gpu_device_falls_back_to_the_cpu_with_a_message() {
    let (ok, err, written) =
        gpu_render("device-lost", |c| c.env("SINEW_TEST_LOSE_GPU_DEVICE", "1"));
    assert!(ok, "{err}");
    assert!(
        err.contains("the GPU failed")
            && err.contains("device was lost")
            && err.contains("on the CPU instead"),
        "{err}"
    );
    assert!(written);
}

/// A GPU render on a machine without a display session (no `XDG_RUNTIME_DIR`, as in CI) prints
/// no warning from Mesa's display probe, only sinew's own lines.
#[test]
fn a_headless_gpu_render_prints_no_display_warning() {
    let (ok, err, written) = gpu_render("headless", |c| {
        c.env_remove("XDG_RUNTIME_DIR")
            .env_remove("NODEVICE_SELECT")
    });
    assert!(ok, "{err}");
    assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
    assert!(written);
}

/// A skin whose weight solve would pass the weight budget (the walking creature's 24 joints on
/// a 128-cell grid) is refused, with the skin and the setting to lower named once.
#[test]
fn a_weight_solve_over_its_budget_is_refused_naming_the_resolution() {
    let dir = temp("weight-budget");
    let asset =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/creature.ron");
    let text = std::fs::read_to_string(asset).unwrap();
    assert!(text.contains("WeightSettings(resolution: 40)"));
    let scene = dir.join("fine-weights.ron");
    std::fs::write(
        &scene,
        text.replace(
            "WeightSettings(resolution: 40)",
            "WeightSettings(resolution: 128)",
        ),
    )
    .unwrap();
    let out = sinew()
        .args([
            "render", "--width", "16", "--height", "16", "--clip", "walk", "--time",
        ])
        .args(["0.3", "--out"])
        .arg(dir.join("x.png"))
        .arg(&scene)
        .env("SINEW_CACHE_DIR", dir.join("cache"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    for part in [
        "fine-weights.ron",
        "deformers[",
        "24 joints",
        "weight budget",
        "weights.resolution (now 128)",
    ] {
        assert!(err.contains(part), "{part:?} missing: {err}");
    }
    assert_eq!(err.matches("weight budget").count(), 1, "said once: {err}");
}

#[test]
fn tracing_past_its_work_budget_is_refused_and_antialiasing_gives_way_to_it() {
    let dir = temp("trace-work");
    // At 2 × 2 the costliest rays pass the image's 80 M units: refused, naming what to lower.
    let small = dir.join("cluster2.ron");
    std::fs::write(&small, calibration_scene(2)).unwrap();
    let (ok, err) = stderr_of(&[
        "render".as_ref(),
        small.as_os_str(),
        "--out".as_ref(),
        dir.join("a.png").as_os_str(),
    ]);
    assert!(!ok, "{err}");
    for part in [
        "cluster2.ron",
        "work budget of 80.0 M",
        "render.max_iterations` (now 100000)",
    ] {
        assert!(err.contains(part), "{part:?} missing: {err}");
    }
    assert!(!dir.join("a.png").exists(), "no image is written");
    // At 4 × 4 the image fits its 320 M, its 3 × 3 samples (9 times the work) do not: the
    // image is written at its pixel centres, and the samples are said to be left out.
    let medium = dir.join("cluster4.ron");
    std::fs::write(&medium, calibration_scene(4)).unwrap();
    let png = dir.join("b.png");
    let (ok, err) = stderr_of(&[
        "render".as_ref(),
        medium.as_os_str(),
        "--out".as_ref(),
        png.as_os_str(),
    ]);
    assert!(ok, "{err}");
    assert!(
        err.contains("not antialiased") && err.contains("--antialias 1"),
        "{err}"
    );
    assert!(png.exists());
}
