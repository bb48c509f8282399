//! `sinew import-gltf` and `sinew export-mesh` through `sinew_editor::run`.

use super::*;

#[test]
fn import_gltf_adds_then_merges_a_skeleton_into_a_scene_file() {
    let dir = temp_dir("cli-import");
    let scene_path = dir.join("scene.ron");
    bar_scene().save(&scene_path).unwrap();
    let fox = data("Fox.glb");
    run(&[
        "import-gltf".as_ref(),
        fox.as_os_str(),
        "--into".as_ref(),
        scene_path.as_os_str(),
    ])
    .unwrap();
    let scene = Scene::load(&scene_path).unwrap();
    let skins: Vec<&Skin> = scene
        .deformers
        .iter()
        .filter_map(|d| match d {
            Deformer::Skin(s) => Some(s),
            _ => None,
        })
        .collect();
    assert_eq!(skins.len(), 1);
    assert_eq!(skins[0].joints.len(), 24);
    assert_eq!(skins[0].clips.len(), 3);
    // Again: merged into the same skin by name, the clips replaced, not doubled.
    run(&[
        "import-gltf".as_ref(),
        fox.as_os_str(),
        "--into".as_ref(),
        scene_path.as_os_str(),
    ])
    .unwrap();
    let again = Scene::load(&scene_path).unwrap();
    assert_eq!(again, scene);
    // Errors name the files.
    let e = run(&[
        "import-gltf".as_ref(),
        fox.as_os_str(),
        "--into".as_ref(),
        scene_path.as_os_str(),
        "--skin".as_ref(),
        "3".as_ref(),
    ])
    .unwrap_err();
    let text = e;
    assert!(
        text.contains(&fox.display().to_string()) && text.contains("skin 3"),
        "{text}"
    );
    assert!(text.contains(&scene_path.display().to_string()), "{text}");
    assert_eq!(
        Scene::load(&scene_path).unwrap(),
        scene,
        "a failed import changed the scene"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn export_mesh_writes_posed_and_skinned_files() {
    let dir = temp_dir("cli-export");
    let scene_path = dir.join("arm.ron");
    animated_arm().save(&scene_path).unwrap();
    let posed = dir.join("posed.glb");
    run(&[
        "export-mesh".as_ref(),
        scene_path.as_os_str(),
        "--out".as_ref(),
        posed.as_os_str(),
        "--resolution".as_ref(),
        "24".as_ref(),
        "--clip".as_ref(),
        "wave".as_ref(),
        "--time".as_ref(),
        "0.5".as_ref(),
    ])
    .unwrap();
    let reference = Reference::glb(&std::fs::read(&posed).unwrap());
    let (positions, normals, _, indices) = attributes(&reference);
    check_normals(&positions, &normals, &indices);
    // --frame 12 at the scene's 24 frames per second is --time 0.5.
    let framed = dir.join("framed.glb");
    run(&[
        "export-mesh".as_ref(),
        scene_path.as_os_str(),
        "--out".as_ref(),
        framed.as_os_str(),
        "--resolution".as_ref(),
        "24".as_ref(),
        "--frame".as_ref(),
        "12".as_ref(),
    ])
    .unwrap();
    let scene = Scene::load(&scene_path).unwrap();
    assert_eq!(scene.render.frame_time(12), 0.5);
    assert_eq!(
        std::fs::read(&framed).unwrap(),
        std::fs::read(&posed).unwrap()
    );
    let skinned = dir.join("skinned.glb");
    run(&[
        "export-mesh".as_ref(),
        scene_path.as_os_str(),
        "--out".as_ref(),
        skinned.as_os_str(),
        "--resolution".as_ref(),
        "24".as_ref(),
        "--skinned".as_ref(),
    ])
    .unwrap();
    let reference = Reference::glb(&std::fs::read(&skinned).unwrap());
    assert_eq!(reference.doc.skins().count(), 1);
    assert_eq!(reference.doc.animations().count(), 1);
    let e = run(&[
        "export-mesh".as_ref(),
        scene_path.as_os_str(),
        "--out".as_ref(),
        posed.as_os_str(),
        "--clip".as_ref(),
        "nope".as_ref(),
    ])
    .unwrap_err();
    let text = e;
    assert!(
        text.contains(&scene_path.display().to_string()) && text.contains("\"nope\""),
        "{text}"
    );
    let e = run(&[
        "export-mesh".as_ref(),
        scene_path.as_os_str(),
        "--out".as_ref(),
        dir.join("no/such/dir.glb").as_os_str(),
        "--resolution".as_ref(),
        "8".as_ref(),
    ])
    .unwrap_err();
    assert!(e.contains("no/such/dir.glb"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
