use super::*;
use std::time::Duration;

fn wait(export: &mut ExportRender) -> String {
    let started = Instant::now();
    while export.is_running() {
        export.poll();
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "the export hangs"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    export.outcome().unwrap_or_default().to_owned()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sinew-export-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn creature_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/scenes/creature.ron")
}

/// Runs the `sinew` command line in-process.
fn cli(args: &[&str]) {
    let mut argv = vec!["sinew"];
    argv.extend(args);
    crate::run(argv).unwrap_or_else(|e| panic!("sinew {args:?}: {e:#}"));
}

fn export(scene: &Scene, settings: ExportSettings, pose: Option<TimelinePose>) -> String {
    let mut export = ExportRender::default();
    export.start(scene, settings, pose, || {});
    wait(&mut export)
}

fn bytes(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn a_posed_render_is_the_file_sinew_render_writes_and_a_cancel_stops_it() {
    let dir = temp_dir("render");
    let file = creature_file();
    let scene = Scene::load(&file).unwrap();
    let path = dir.join("out/creature.png");
    let settings = ExportSettings {
        width: 24,
        height: 20,
        method: ExportMethod::Nlst,
        antialias: 2,
        png: path.display().to_string(),
        ..ExportSettings::default()
    };
    let pose = TimelinePose {
        clip: "walk".into(),
        time: 0.25,
    };
    let outcome = export(&scene, settings.clone(), Some(pose));
    assert!(outcome.starts_with("exported"), "{outcome}");
    let cli_png = dir.join("cli.png");
    cli(&[
        "render",
        file.to_str().unwrap(),
        "--clip",
        "walk",
        "--time",
        "0.25",
        "--width",
        "24",
        "--height",
        "20",
        "--method",
        "nlst",
        "--antialias",
        "2",
        "--backend",
        "cpu",
        "--out",
        cli_png.to_str().unwrap(),
    ]);
    assert_eq!(bytes(&path), bytes(&cli_png), "the editor's PNG differs");

    // A large export cancelled at once ends early and writes nothing.
    let big = dir.join("big.png");
    let mut running = ExportRender::default();
    running.start(
        &scene,
        ExportSettings {
            width: 2048,
            height: 2048,
            method: ExportMethod::Undeformed,
            png: big.display().to_string(),
            ..settings
        },
        None,
        || {},
    );
    let started = Instant::now();
    running.cancel();
    let outcome = wait(&mut running);
    assert!(outcome.contains("cancelled"), "{outcome}");
    assert!(started.elapsed() < Duration::from_secs(20));
    assert!(!big.exists(), "a cancelled export wrote its file");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn frames_and_meshes_are_the_files_the_command_line_writes() {
    let dir = temp_dir("sequence");
    let file = creature_file();
    let scene = Scene::load(&file).unwrap();
    let walk = || {
        Some(TimelinePose {
            clip: "walk".into(),
            time: 0.5,
        })
    };
    // Frames 1 and 2 of the walk, 16×12, antialiased 2×2, the automatic method.
    let frames = dir.join("frames");
    let outcome = export(
        &scene,
        ExportSettings {
            kind: ExportKind::Frames,
            width: 16,
            height: 12,
            antialias: 2,
            folder: frames.display().to_string(),
            first_frame: 1,
            last_frame: 2,
            ..ExportSettings::default()
        },
        walk(),
    );
    assert!(outcome.starts_with("exported 2 frames"), "{outcome}");
    let cli_frames = dir.join("cli-frames");
    cli(&[
        "render",
        file.to_str().unwrap(),
        "--clip",
        "walk",
        "--frames",
        "1..2",
        "--width",
        "16",
        "--height",
        "12",
        "--antialias",
        "2",
        "--backend",
        "cpu",
        "--out",
        cli_frames.to_str().unwrap(),
    ]);
    for name in ["frame_0001.png", "frame_0002.png"] {
        assert_eq!(
            bytes(&frames.join(name)),
            bytes(&cli_frames.join(name)),
            "{name}"
        );
    }
    assert!(!frames.join("frame_0000.png").exists());

    // The posed mesh at the timeline's time, and the skinned mesh with its clips.
    for (kind, extra) in [
        (
            ExportKind::PosedMesh,
            &["--clip", "walk", "--time", "0.5"][..],
        ),
        (ExportKind::SkinnedMesh, &["--skinned"][..]),
    ] {
        let glb = dir.join(format!("{kind:?}.glb"));
        let settings = ExportSettings {
            kind,
            glb: glb.display().to_string(),
            mesh_resolution: 24,
            ..ExportSettings::default()
        };
        let mut timeline = Timeline::default();
        timeline.clip = Some("walk".into());
        timeline.time = 0.5;
        let pose = settings.pose(&timeline);
        let outcome = export(&scene, settings, pose);
        assert!(outcome.starts_with("exported"), "{kind:?}: {outcome}");
        let cli_glb = dir.join(format!("cli-{kind:?}.glb"));
        let mut args = vec![
            "export-mesh",
            file.to_str().unwrap(),
            "--resolution",
            "24",
            "--out",
            cli_glb.to_str().unwrap(),
        ];
        args.extend(extra);
        cli(&args);
        assert_eq!(bytes(&glb), bytes(&cli_glb), "{kind:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_curved_export_of_skins_at_rest_computes_their_weights() {
    // The arm's skin with the elbow back at rest: nothing moves, so "automatic" draws it
    // undeformed; nlst and nlst-plus must still be given the skin's weights.
    let arm = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/deformed/arm-skin.ron");
    let mut scene = Scene::load(&arm).unwrap();
    let Some(sinew_core::deform::Deformer::Skin(skin)) = scene.deformers.first_mut() else {
        panic!("arm-skin has a skin");
    };
    for joint in &mut skin.joints {
        joint.posed = joint.rest;
    }
    assert!(crate::drawn::moves_nothing(&scene));
    let dir = temp_dir("rest");
    for method in [ExportMethod::Nlst, ExportMethod::NlstPlus] {
        let path = dir.join(format!("{}.png", method.label()));
        let settings = ExportSettings {
            width: 16,
            height: 16,
            method,
            antialias: 1,
            png: path.display().to_string(),
            ..ExportSettings::default()
        };
        let outcome = export(&scene, settings, None);
        assert!(
            outcome.starts_with("exported"),
            "{}: {outcome}",
            method.label()
        );
        assert!(path.exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
