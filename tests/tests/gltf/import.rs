//! Importing the sample models: skeletons, clips, errors, external buffers, merging by name.

use super::*;

#[test]
fn fox_imports_its_skeleton_and_three_clips() {
    let start = std::time::Instant::now();
    let fox = fox();
    eprintln!("Fox.glb imported in {:?}", start.elapsed());
    let reference = Reference::glb(&std::fs::read(data("Fox.glb")).unwrap());
    let file_skin = reference.doc.skins().next().unwrap();
    let file_joints: Vec<gltf::Node<'_>> = file_skin.joints().collect();
    let skin = &fox.skin;
    assert_eq!(skin.joints.len(), 24);
    assert_eq!(skin.joints.len(), file_joints.len());
    skin.validate(&FieldPath::root())
        .unwrap_or_else(|e| panic!("the imported skin is invalid: {e}"));
    // Names and hierarchy: every joint's parent is its parent node in the file, one root.
    let roots: Vec<&str> = skin
        .joints
        .iter()
        .filter(|j| j.parent.is_none())
        .map(|j| j.name.as_str())
        .collect();
    assert_eq!(roots, ["_rootJoint"]);
    let name_of_node = |i: usize| {
        reference
            .doc
            .nodes()
            .nth(i)
            .unwrap()
            .name()
            .unwrap()
            .to_owned()
    };
    for (j, joint) in skin.joints.iter().enumerate() {
        let node = fox.nodes[j];
        assert_eq!(joint.name, name_of_node(node));
        let file_parent = reference
            .doc
            .nodes()
            .find(|n| n.children().any(|c| c.index() == node))
            .map(|n| n.index());
        let parent_node = joint.parent.map(|p| fox.nodes[p as usize]);
        match parent_node {
            Some(p) => assert_eq!(Some(p), file_parent, "{}", joint.name),
            None => assert!(file_joints.iter().all(|n| Some(n.index()) != file_parent)),
        }
    }
    // Zero-length bone: b_Root_00 sits at _rootJoint's origin in the file; it was nudged by
    // 1e-4 of the skeleton's size, and every joint stays within that of the file's position.
    let globals = node_globals(&reference.doc);
    let positions = joint_positions(skin, false);
    let nudged: Vec<(&str, f32)> = fox
        .warnings
        .iter()
        .filter_map(|w| match w {
            ImportWarning::Nudged { joint, by, .. } => Some((joint.as_str(), *by)),
            _ => None,
        })
        .collect();
    assert_eq!(nudged.len(), 1, "{:?}", fox.warnings);
    let (joint, by) = nudged[0];
    assert_eq!(joint, "b_Root_00");
    let root00 = skin
        .joints
        .iter()
        .position(|j| j.name == "b_Root_00")
        .unwrap();
    let file_offset = Vec3::from(
        reference
            .doc
            .nodes()
            .nth(fox.nodes[root00])
            .unwrap()
            .transform()
            .decomposed()
            .0,
    );
    assert!(
        file_offset.length() < MIN_BONE_LENGTH,
        "the file's bone is not zero-length"
    );
    let bone = skin.joints[root00].rest.translation.length();
    assert!(
        (bone - by).abs() < 1e-6 * by.max(1.0) && bone >= MIN_BONE_LENGTH,
        "{bone} vs {by}"
    );
    let (lo, hi) = positions
        .iter()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    assert!(
        (by - 1e-4 * (hi - lo).length()).abs() < 1e-3 * by,
        "nudge {by} is not 1e-4 of the extent"
    );
    for (j, p) in positions.iter().enumerate() {
        let want = globals[fox.nodes[j]].w_axis.truncate();
        assert!(
            (*p - want).length() <= by * 1.01 + 1e-4,
            "{}: {p} vs {want}",
            skin.joints[j].name
        );
    }
    // Clips: names, durations and key counts as the file's channels give them.
    let names: Vec<&str> = skin.clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["Survey", "Walk", "Run"]);
    for (clip, animation) in skin.clips.iter().zip(reference.doc.animations()) {
        let duration = animation
            .channels()
            .map(|c| {
                c.reader(reference.data())
                    .read_inputs()
                    .unwrap()
                    .fold(0.0f32, f32::max)
            })
            .fold(0.0, f32::max);
        assert!(
            (clip.duration() - duration).abs() < 1e-6,
            "{}: {} vs {duration}",
            clip.name,
            clip.duration()
        );
        // One track per animated joint; rotation and translation channels of the hip merge.
        let mut animated: Vec<usize> = animation
            .channels()
            .map(|c| c.target().node().index())
            .collect();
        animated.sort();
        animated.dedup();
        assert_eq!(clip.tracks.len(), animated.len(), "{}", clip.name);
        for channel in animation.channels() {
            let joint = name_of_node(channel.target().node().index());
            let track = clip.tracks.iter().find(|t| t.joint == joint).unwrap();
            let keys = channel
                .reader(reference.data())
                .read_inputs()
                .unwrap()
                .count();
            assert_eq!(track.times.len(), keys, "{} {joint}", clip.name);
            match channel.target().property() {
                gltf::animation::Property::Rotation => assert_eq!(track.rotations.len(), keys),
                gltf::animation::Property::Translation => {
                    assert_eq!(track.translations.len(), keys)
                }
                other => panic!("unexpected channel {other:?}"),
            }
        }
    }
    // Fox's bind pose agrees with its nodes: the rest pose is the nodes' own transforms.
    assert!(
        !fox.warnings
            .iter()
            .any(|w| matches!(w, ImportWarning::BindPoseDiffers { .. }))
    );
    assert!(skin.joints.iter().all(|j| j.rest == j.posed));
}

#[test]
fn simple_skin_takes_its_rest_pose_from_the_inverse_bind_matrices() {
    let path = data("SimpleSkin.gltf");
    let imported = import_skin(&path, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let skin = &imported.skin;
    assert_eq!(skin.joints.len(), 2);
    assert_eq!(imported.nodes, [1, 2]);
    assert_eq!(skin.joints[0].name, "node 1");
    assert_eq!(
        (skin.joints[1].name.as_str(), skin.joints[1].parent),
        ("node 2", Some(0))
    );
    // The file's inverse bind matrices, read with the reference reader (its base64 buffers
    // decoded by sinew's loader, whose decoder has its own RFC 4648 tests).
    let GltfFile {
        document: doc,
        buffers,
        ..
    } = GltfFile::open(&path, u64::MAX).unwrap();
    let file_skin = doc.skins().next().unwrap();
    let ibms: Vec<Mat4> = file_skin
        .reader(|b| buffers.get(b.index()).map(|d| &d[..]))
        .read_inverse_bind_matrices()
        .unwrap()
        .map(|m| Mat4::from_cols_array_2d(&m))
        .collect();
    // This copy's second matrix translates by (−0.5, −1, 0) (see tests/data/gltf/README.md).
    assert_eq!(ibms[1].w_axis.truncate(), Vec3::new(-0.5, -1.0, 0.0));
    let rest = joint_positions(skin, false);
    let nudge = imported
        .warnings
        .iter()
        .find_map(|w| match w {
            ImportWarning::Nudged { joint, by, .. } if joint == "node 2" => Some(*by),
            _ => None,
        })
        .expect("node 2 sits at node 1's origin and is nudged");
    for (j, ibm) in ibms.iter().enumerate() {
        let bind = ibm.inverse().w_axis.truncate();
        assert!(
            (rest[j] - bind).length() <= nudge * 1.01,
            "joint {j}: {} vs {bind}",
            rest[j]
        );
    }
    // The nodes place the joints elsewhere: they become the authored pose.
    assert!(
        imported
            .warnings
            .iter()
            .any(|w| matches!(w, ImportWarning::BindPoseDiffers { joints: 2, .. }))
    );
    let posed = joint_positions(skin, true);
    let node_global = node_globals(&doc);
    for j in 0..2 {
        let want = node_global[imported.nodes[j]].w_axis.truncate();
        assert!(
            (posed[j] - want).length() <= nudge * 1.01,
            "joint {j}: {} vs {want}",
            posed[j]
        );
    }
    // One rotation clip over 5.5 s, keyed as the file keys it.
    assert_eq!(skin.clips.len(), 1);
    let clip = &skin.clips[0];
    assert!((clip.duration() - 5.5).abs() < 1e-6);
    let channel = doc.animations().next().unwrap().channels().next().unwrap();
    let reader = channel.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
    let times: Vec<f32> = reader.read_inputs().unwrap().collect();
    let rotations: Vec<[f32; 4]> = match reader.read_outputs().unwrap() {
        gltf::animation::util::ReadOutputs::Rotations(r) => r.into_f32().collect(),
        _ => panic!("a rotation channel"),
    };
    let track = &clip.tracks[0];
    assert_eq!(track.joint, "node 2");
    assert_eq!(track.interpolation, Interpolation::Linear);
    assert_eq!(track.times, times);
    assert!(track.translations.is_empty());
    for (got, want) in track.rotations.iter().zip(&rotations) {
        assert!(
            got.dot(Quat::from_array(*want).normalize()).abs() > 1.0 - 1e-6,
            "{got} vs {want:?}"
        );
    }
    // Posing at a key time gives that key's rotation.
    let posed = skin.posed_at(0, times[4]);
    assert!(
        posed.joints[1]
            .posed
            .rotation
            .dot(Quat::from_array(rotations[4]).normalize())
            .abs()
            > 1.0 - 1e-6
    );
}

/// Writes `name` in `dir` as the JSON of SimpleSkin with `edit` applied.
fn edited_simple_skin(
    dir: &Path,
    name: &str,
    edit: impl FnOnce(&mut serde_json::Value),
) -> PathBuf {
    let mut json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(data("SimpleSkin.gltf")).unwrap()).unwrap();
    edit(&mut json);
    let path = dir.join(name);
    std::fs::write(&path, json.to_string()).unwrap();
    path
}

#[test]
fn errors_name_the_file_and_what_it_lacks() {
    let dir = temp_dir("errors");
    let message = |path: &Path, options: &ImportOptions| {
        let e = import_skin(path, options).expect_err("the import should fail");
        let text = e.to_string();
        assert!(text.starts_with(&path.display().to_string()), "{text}");
        text
    };
    let defaults = ImportOptions::default();
    let missing = dir.join("missing.glb");
    assert!(message(&missing, &defaults).contains("No such file"));
    let garbage = dir.join("garbage.gltf");
    std::fs::write(&garbage, "not json").unwrap();
    assert!(message(&garbage, &defaults).contains("not a valid glTF 2.0 file"));
    let no_skins = edited_simple_skin(&dir, "no-skins.gltf", |j| {
        j.as_object_mut().unwrap().remove("skins");
        j["nodes"][0].as_object_mut().unwrap().remove("skin");
    });
    assert!(message(&no_skins, &defaults).contains("has no skins"));
    let fox = data("Fox.glb");
    let text = message(
        &fox,
        &ImportOptions {
            skin: 1,
            ..defaults.clone()
        },
    );
    assert!(
        text.contains("skin 1 was asked for, but the file has 1 skins"),
        "{text}"
    );
    let no_animations = edited_simple_skin(&dir, "still.gltf", |j| {
        j.as_object_mut().unwrap().remove("animations");
    });
    let required = ImportOptions {
        require_animations: true,
        ..defaults.clone()
    };
    assert!(message(&no_animations, &required).contains("has no animations of skin 0"));
    assert!(
        import_skin(&no_animations, &defaults)
            .unwrap()
            .skin
            .clips
            .is_empty()
    );
    let text = message(
        &fox,
        &ImportOptions {
            max_bytes: 1000,
            ..defaults.clone()
        },
    );
    assert!(text.contains("imports read at most 1000"), "{text}");
    let outside = edited_simple_skin(&dir, "outside.gltf", |j| {
        j["buffers"][0]["uri"] = "../elsewhere.bin".into();
    });
    assert!(message(&outside, &defaults).contains("must stay inside the file's folder"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_gltf_with_an_external_bin_imports_like_the_glb() {
    // Split Fox.glb into its JSON (pointing at "Fox data.bin") and its BIN chunk.
    let dir = temp_dir("external");
    let bytes = std::fs::read(data("Fox.glb")).unwrap();
    let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    let json_len = word(12);
    let mut json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    let bin = &bytes[bin_at + 8..bin_at + 8 + word(bin_at)];
    json["buffers"][0]["uri"] = "Fox%20data.bin".into();
    std::fs::write(dir.join("Fox data.bin"), bin).unwrap();
    let gltf = dir.join("Fox.gltf");
    std::fs::write(&gltf, json.to_string()).unwrap();
    let external = import_skin(&gltf, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(external, fox());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn clips_map_onto_a_scene_skeleton_by_joint_name() {
    let imported = fox();
    // A scene whose skeleton is Fox's with the tail tip renamed and no clips.
    let mut target = imported.skin.clone();
    target.clips.clear();
    let tip = target
        .joints
        .iter()
        .position(|j| j.name == "b_Tail03_014")
        .unwrap();
    target.joints[tip].name = "tail tip".into();
    let report = merge_clips(&mut target, &imported);
    assert_eq!(report.clips, ["Survey", "Walk", "Run"]);
    assert!(report.warnings.contains(&ImportWarning::MissingJoint {
        joint: "b_Tail03_014".into()
    }));
    let dropped = report
        .warnings
        .iter()
        .filter(
            |w| matches!(w, ImportWarning::TrackDropped { joint, .. } if joint == "b_Tail03_014"),
        )
        .count();
    assert_eq!(dropped, 3);
    for (clip, original) in target.clips.iter().zip(&imported.skin.clips) {
        assert_eq!(clip.tracks.len(), original.tracks.len() - 1);
    }
    target.validate(&FieldPath::root()).unwrap();
    // A second merge replaces the clips instead of adding copies.
    let again = merge_clips(&mut target, &imported);
    assert_eq!(target.clips.len(), 3);
    assert_eq!(
        again
            .warnings
            .iter()
            .filter(|w| matches!(w, ImportWarning::ClipReplaced { .. }))
            .count(),
        3
    );

    // Into a scene without a skin: a new skin deformer is appended.
    let mut scene = bar_scene();
    let before = scene.deformers.len();
    let report =
        import_into_scene(&mut scene, &data("Fox.glb"), &ImportOptions::default()).unwrap();
    assert!(report.created);
    assert_eq!(report.deformer, before);
    assert_eq!(scene.deformers.len(), before + 1);
    let Deformer::Skin(skin) = &scene.deformers[before] else {
        panic!("not a skin")
    };
    assert_eq!(skin, &imported.skin);
    assert_eq!(report.clips.len(), 3);
    assert!((report.clips[0].1 - imported.skin.clips[0].duration()).abs() < 1e-6);

    // Into a skin that shares no joint name: refused, and the scene is left alone.
    let mut arm = animated_arm();
    let before = arm.clone();
    let e = import_into_scene(
        &mut arm,
        &data("SimpleSkin.gltf"),
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("none of the file's clips animate a joint"),
        "{e}"
    );
    assert_eq!(arm, before);
}
