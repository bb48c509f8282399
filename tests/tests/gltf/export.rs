//! Exports re-read with the `gltf` crate: the posed surface, the skinned rest surface, Fox's
//! round trip, and what an export refuses.

use super::*;

#[test]
fn the_posed_surface_exports_with_bounds_and_unit_normals() {
    let mut scene = animated_arm();
    sinew_core::rig::pose_scene(&mut scene, Some("wave"), 0.5).unwrap();
    let weights = weights(&scene);
    let options = ExportOptions {
        resolution: 40,
        ..ExportOptions::default()
    };
    let exported = export_scene(&scene, &weights, &options).unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "posed arm at resolution 40: {} vertices, {} triangles, {} bytes",
        exported.vertices,
        exported.triangles,
        exported.bytes.len()
    );
    let reference = Reference::glb(&exported.bytes);
    let (positions, normals, colors, indices) = attributes(&reference);
    // The same mesh the renderer's mesh method makes from the same stack.
    let program = scene.compile().unwrap();
    let stack = DeformerStack::new(&scene.deformers, &weights).unwrap();
    let mesh = deformed_surface_mesh(&RenderJob::from_scene(&scene, &program), &stack, 40).unwrap();
    assert_eq!(positions.len(), mesh.vertex_count());
    assert_eq!(indices.len(), 3 * mesh.triangle_count());
    assert_eq!(
        (exported.vertices, exported.triangles),
        (mesh.vertex_count(), mesh.triangle_count())
    );
    assert_eq!(positions, mesh.deformed);
    let (lo, hi) = mesh
        .deformed
        .iter()
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    assert_eq!((exported.min, exported.max), (lo, hi));
    // Posed, not rest: the bent forearm leaves the rest surface's bounds.
    let rest = deformed_surface_mesh(
        &RenderJob::from_scene(&scene, &program),
        &DeformerStack::default(),
        40,
    )
    .unwrap();
    let rest_hi = rest
        .undeformed
        .iter()
        .fold(Vec3::NEG_INFINITY, |a, p| a.max(*p));
    assert!(
        hi.y > rest_hi.y + 0.5,
        "posed top {} vs rest top {}",
        hi.y,
        rest_hi.y
    );
    check_normals(&positions, &normals, &indices);
    assert!(
        exported.normal_fallbacks < positions.len() / 100,
        "{} fallbacks",
        exported.normal_fallbacks
    );
    // The arm's skin colour, nail lighter: colours in [0, 1] and not all equal.
    assert!(
        colors
            .iter()
            .all(|c| c.min_element() >= 0.0 && c.max_element() <= 1.0)
    );
    assert!(colors.iter().any(|c| (*c - colors[0]).length() > 0.05));
    assert!(reference.doc.skins().next().is_none());
}

#[test]
fn the_skinned_export_holds_weights_joints_and_animations() {
    let scene = animated_arm();
    let weights = weights(&scene);
    let options = ExportOptions {
        resolution: 32,
        skinned: true,
        ..ExportOptions::default()
    };
    let exported = export_scene(&scene, &weights, &options).unwrap_or_else(|e| panic!("{e}"));
    let reference = Reference::glb(&exported.bytes);
    let (positions, normals, _, indices) = attributes(&reference);
    let Deformer::Skin(skin) = &scene.deformers[0] else {
        unreachable!()
    };
    // The rest surface: the undeformed isosurface.
    let program = scene.compile().unwrap();
    let rest = deformed_surface_mesh(
        &RenderJob::from_scene(&scene, &program),
        &DeformerStack::default(),
        32,
    )
    .unwrap();
    assert_eq!(positions, rest.undeformed);
    assert_eq!(indices.len(), 3 * rest.triangle_count());
    check_normals(&positions, &normals, &indices);
    // Weights: four per vertex, summing to 1, joints in range.
    let primitive = reference
        .doc
        .meshes()
        .next()
        .unwrap()
        .primitives()
        .next()
        .unwrap();
    let reader = primitive.reader(reference.data());
    let joints: Vec<[u16; 4]> = reader.read_joints(0).unwrap().into_u16().collect();
    let vertex_weights: Vec<[f32; 4]> = reader.read_weights(0).unwrap().into_f32().collect();
    assert_eq!(joints.len(), positions.len());
    assert_eq!(vertex_weights.len(), positions.len());
    for (j, w) in joints.iter().zip(&vertex_weights) {
        let sum: f32 = w.iter().sum();
        assert!((sum - 1.0).abs() < 1e-5, "weights {w:?} sum to {sum}");
        assert!(w.iter().all(|&x| (0.0..=1.0).contains(&x)));
        assert!(j.iter().all(|&k| usize::from(k) < skin.joints.len()));
    }
    // Near the fingertip the forearm (elbow) dominates; near the shoulder the shoulder does.
    let near = |x: f32| {
        positions
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1.x - x).abs().total_cmp(&(b.1.x - x).abs()))
            .unwrap()
            .0
    };
    let dominant = |v: usize| joints[v][0];
    assert_eq!(dominant(near(2.7)), 1);
    assert_eq!(dominant(near(-0.3)), 0);
    // Skeleton: names, hierarchy, posed node transforms, inverse bind matrices.
    let file_skin = reference.doc.skins().next().unwrap();
    let nodes: Vec<gltf::Node<'_>> = file_skin.joints().collect();
    let names: Vec<&str> = nodes.iter().map(|n| n.name().unwrap()).collect();
    let want: Vec<&str> = skin.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, want);
    assert_eq!(exported.joints, skin.joints.len());
    assert!(nodes[0].children().any(|c| c.index() == nodes[1].index()));
    let (t, r, _) = nodes[1].transform().decomposed();
    assert_eq!(Vec3::from(t), skin.joints[1].posed.translation);
    assert!(
        Quat::from_array(r)
            .dot(skin.joints[1].posed.rotation.normalize())
            .abs()
            > 1.0 - 1e-6
    );
    let ibms: Vec<Mat4> = file_skin
        .reader(reference.data())
        .read_inverse_bind_matrices()
        .unwrap()
        .map(|m| Mat4::from_cols_array_2d(&m))
        .collect();
    let rest_positions = joint_positions(skin, false);
    for (ibm, p) in ibms.iter().zip(&rest_positions) {
        assert!(
            (ibm.transform_point3(*p)).length() < 1e-5,
            "IBM does not take the rest joint to the origin"
        );
    }
    // Animations: one per clip, a channel per keyed property, durations kept.
    assert_eq!(exported.animations, skin.clips.len());
    let animation = reference.doc.animations().next().unwrap();
    assert_eq!(animation.name(), Some("wave"));
    assert_eq!(animation.channels().count(), 2);
    let mut duration = 0.0f32;
    for channel in animation.channels() {
        let times: Vec<f32> = channel
            .reader(reference.data())
            .read_inputs()
            .unwrap()
            .collect();
        duration = duration.max(*times.last().unwrap());
        let interpolation = channel.sampler().interpolation();
        match channel.target().property() {
            gltf::animation::Property::Rotation => {
                assert_eq!(times, [0.0, 0.5, 1.0]);
                assert_eq!(interpolation, gltf::animation::Interpolation::Linear);
            }
            gltf::animation::Property::Translation => {
                assert_eq!(times, [0.0, 0.75]);
                assert_eq!(interpolation, gltf::animation::Interpolation::Step);
            }
            other => panic!("unexpected channel {other:?}"),
        }
    }
    assert_eq!(duration, skin.clips[0].duration());
    // Opened in another tool, the file shows the pose: skinning the rest surface the glTF way
    // (Σ wⱼ · global(jointⱼ) · IBMⱼ) gives the posed export. With two joints the four largest
    // weights are all of them, so this is the scene's own LBS to within f32 rounding (the bound:
    // a few ulps of coordinates ≤ 3 through two matrix products).
    let globals = node_globals(&reference.doc);
    let joint_matrices: Vec<Mat4> = nodes
        .iter()
        .zip(&ibms)
        .map(|(n, ibm)| globals[n.index()] * *ibm)
        .collect();
    let posed = export_scene(
        &scene,
        &weights,
        &ExportOptions {
            resolution: 32,
            ..ExportOptions::default()
        },
    )
    .unwrap();
    let (posed_positions, _, _, _) = attributes(&Reference::glb(&posed.bytes));
    let mut worst = 0.0f32;
    for (v, p) in positions.iter().enumerate() {
        let skinned: Vec3 = (0..4)
            .map(|k| {
                joint_matrices[usize::from(joints[v][k])].transform_point3(*p)
                    * vertex_weights[v][k]
            })
            .sum();
        worst = worst.max((skinned - posed_positions[v]).length());
    }
    assert!(
        worst < 1e-4,
        "glTF skinning of the rest surface misses the posed surface by {worst}"
    );
}

/// Weights that split space between joints by inverse squared distance to their rest positions:
/// smooth, a partition of unity, and enough to export a skeleton that has no shape of its own.
fn distance_weights(skin: &Skin, min: Vec3, max: Vec3) -> SharedWeights {
    let joints = joint_positions(skin, false);
    let grid = GridWeights::from_fn(min, max, [8, 8, 8], joints.len(), |p, out| {
        let raw: Vec<f32> = joints
            .iter()
            .map(|j| 1.0 / (p.distance_squared(*j) + 1.0))
            .collect();
        let sum: f32 = raw.iter().sum();
        for (o, r) in out.iter_mut().zip(raw) {
            *o = r / sum;
        }
    })
    .unwrap();
    Arc::new(grid)
}

#[test]
fn fox_round_trips_through_a_skinned_export() {
    let imported = fox();
    // A body around the fox's skeleton to carry it.
    let mut scene = bar_scene();
    scene.brushes = vec![Brush {
        transform: Transform {
            translation: Vec3::new(0.0, 40.0, -10.0),
            ..Transform::default()
        },
        ..Brush::new(Shape::Ellipsoid {
            radii: Vec3::new(20.0, 45.0, 85.0),
        })
    }];
    scene.deformers = vec![Deformer::Skin(imported.skin.clone())];
    let weights = vec![distance_weights(
        &imported.skin,
        Vec3::new(-25.0, -10.0, -100.0),
        Vec3::new(25.0, 90.0, 80.0),
    )];
    let options = ExportOptions {
        resolution: 24,
        skinned: true,
        ..ExportOptions::default()
    };
    let exported = export_scene(&scene, &weights, &options).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((exported.joints, exported.animations), (24, 3));
    let dir = temp_dir("roundtrip");
    let path = dir.join("fox-again.glb");
    sinew_core::gltf::save_glb(&path, &exported.bytes).unwrap();
    let again = import_skin(&path, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let (a, b) = (&imported.skin, &again.skin);
    let names = |s: &Skin| {
        s.joints
            .iter()
            .map(|j| (j.name.clone(), j.parent))
            .collect::<Vec<_>>()
    };
    assert_eq!(names(a), names(b));
    for (x, y) in a.joints.iter().zip(&b.joints) {
        assert!(
            (x.rest.translation - y.rest.translation).length() < 1e-3,
            "{}",
            x.name
        );
        assert!(
            x.rest
                .rotation
                .normalize()
                .dot(y.rest.rotation.normalize())
                .abs()
                > 1.0 - 1e-6,
            "{}",
            x.name
        );
    }
    assert_eq!(a.clips.len(), b.clips.len());
    for (x, y) in a.clips.iter().zip(&b.clips) {
        assert_eq!(x.name, y.name);
        assert_eq!(x.tracks.len(), y.tracks.len());
        for (s, t) in x.tracks.iter().zip(&y.tracks) {
            assert_eq!(
                (
                    &s.joint,
                    s.times.len(),
                    s.rotations.len(),
                    s.translations.len()
                ),
                (
                    &t.joint,
                    t.times.len(),
                    t.rotations.len(),
                    t.translations.len()
                )
            );
            assert_eq!(s.times, t.times);
            for (q, r) in s.rotations.iter().zip(&t.rotations) {
                assert!(
                    q.normalize().dot(r.normalize()).abs() > 1.0 - 1e-6,
                    "{} {}",
                    x.name,
                    s.joint
                );
            }
            for (p, q) in s.translations.iter().zip(&t.translations) {
                assert!((*p - *q).length() < 1e-3, "{} {}", x.name, s.joint);
            }
        }
    }
    // The round trip itself adds no zero-length bone: the nudge is in the file now.
    assert!(
        !again
            .warnings
            .iter()
            .any(|w| matches!(w, ImportWarning::Nudged { .. })),
        "{:?}",
        again.warnings
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn exports_refuse_what_they_cannot_write() {
    let scene = animated_arm();
    let weights = weights(&scene);
    let small = ExportOptions {
        resolution: 32,
        max_vertices: 100,
        ..ExportOptions::default()
    };
    let e = export_scene(&scene, &weights, &small).unwrap_err();
    assert!(
        matches!(e, ExportError::TooManyVertices { limit: 100, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("lower --resolution"));
    let skinned = ExportOptions {
        skinned: true,
        resolution: 16,
        ..ExportOptions::default()
    };
    let e = export_scene(&bar_scene(), &[], &skinned).unwrap_err();
    assert!(matches!(e, ExportError::NoSkin), "{e}");
    let mut twisted = scene.clone();
    twisted.deformers.push(Deformer::Twist(Default::default()));
    let e = export_scene(&twisted, &weights, &skinned).unwrap_err();
    assert!(matches!(e, ExportError::AfterSkin { index: 1 }), "{e}");
    // The posed surface of the same stack is fine.
    assert!(
        export_scene(
            &twisted,
            &weights,
            &ExportOptions {
                resolution: 16,
                ..ExportOptions::default()
            }
        )
        .is_ok()
    );
    for resolution in [0, 257] {
        let bad = ExportOptions {
            resolution,
            ..ExportOptions::default()
        };
        let e = export_scene(&scene, &weights, &bad).unwrap_err();
        assert!(
            matches!(e, ExportError::Resolution(r) if r == resolution),
            "{e}"
        );
    }
    let e = export_scene(&scene, &[], &ExportOptions::default()).unwrap_err();
    assert!(e.to_string().contains("weight fields"), "{e}");
}

#[test]
fn several_root_joints_share_one_skeleton_node() {
    let mut scene = animated_arm();
    let Deformer::Skin(skin) = &mut scene.deformers[0] else {
        unreachable!()
    };
    skin.joints.push(sinew_core::deform::Joint {
        id: Default::default(),
        name: "loose".into(),
        parent: None,
        rest: sinew_core::deform::Pose {
            translation: Vec3::new(2.0, 0.0, 0.0),
            rotation: Quat::IDENTITY,
        },
        posed: sinew_core::deform::Pose {
            translation: Vec3::new(2.0, 0.3, 0.0),
            rotation: Quat::IDENTITY,
        },
    });
    let skin = skin.clone();
    let weights = vec![distance_weights(
        &skin,
        Vec3::new(-1.0, -1.0, -1.0),
        Vec3::new(3.5, 1.0, 1.0),
    )];
    let options = ExportOptions {
        resolution: 16,
        skinned: true,
        ..ExportOptions::default()
    };
    let exported = export_scene(&scene, &weights, &options).unwrap_or_else(|e| panic!("{e}"));
    let reference = Reference::glb(&exported.bytes);
    let file_skin = reference.doc.skins().next().unwrap();
    let root = file_skin.skeleton().expect("the skin names its root");
    assert_eq!(root.name(), Some("sinew skeleton"));
    let children: Vec<Option<&str>> = root.children().map(|c| c.name()).collect();
    assert_eq!(children, [Some("shoulder"), Some("loose")]);
    let scene_roots: Vec<usize> = reference
        .doc
        .default_scene()
        .unwrap()
        .nodes()
        .map(|n| n.index())
        .collect();
    assert!(scene_roots.contains(&root.index()));
    // Re-imported: the same joints and parents, both roots still roots, poses kept.
    let dir = temp_dir("roots");
    let path = dir.join("roots.glb");
    std::fs::write(&path, &exported.bytes).unwrap();
    let again = import_skin(&path, &ImportOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let shape = |s: &Skin| {
        s.joints
            .iter()
            .map(|j| (j.name.clone(), j.parent))
            .collect::<Vec<_>>()
    };
    assert_eq!(shape(&again.skin), shape(&skin));
    for (a, b) in joint_positions(&again.skin, true)
        .iter()
        .zip(joint_positions(&skin, true))
    {
        assert!((*a - b).length() < 1e-5, "{a} vs {b}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// One JOINTS_n/WEIGHTS_n pair of a file, per vertex.
type InfluenceSet = (Vec<[u16; 4]>, Vec<[f32; 4]>);

/// The first `sets` JOINTS_n/WEIGHTS_n pairs of the file's one primitive.
fn influence_sets(reference: &Reference, sets: usize) -> Vec<InfluenceSet> {
    let primitive = reference.doc.meshes().next().unwrap().primitives().next();
    let reader = primitive.as_ref().unwrap().reader(reference.data());
    (0..sets as u32)
        .map(|set| {
            let joints = reader.read_joints(set).expect("JOINTS_n").into_u16();
            let weights = reader.read_weights(set).expect("WEIGHTS_n").into_f32();
            (joints.collect(), weights.collect())
        })
        .collect()
}

/// Skins `rest` the glTF way, Σ wⱼ · global(jointⱼ) · IBMⱼ · v, over the first `sets` JOINTS_n /
/// WEIGHTS_n sets of the file (weights renormalised over those sets, as a client that reads
/// fewer sets than the file holds does).
fn gltf_skinned(reference: &Reference, rest: &[Vec3], sets: usize) -> Vec<Vec3> {
    let file_skin = reference.doc.skins().next().unwrap();
    let globals = node_globals(&reference.doc);
    let ibms = file_skin
        .reader(reference.data())
        .read_inverse_bind_matrices()
        .unwrap()
        .map(|m| Mat4::from_cols_array_2d(&m));
    let matrices: Vec<Mat4> = file_skin
        .joints()
        .zip(ibms)
        .map(|(n, ibm)| globals[n.index()] * ibm)
        .collect();
    let read = influence_sets(reference, sets);
    rest.iter()
        .enumerate()
        .map(|(v, p)| {
            let (mut sum, mut total) = (Vec3::ZERO, 0.0);
            for (joints, weights) in &read {
                for k in 0..4 {
                    let w = weights[v][k];
                    sum += matrices[usize::from(joints[v][k])].transform_point3(*p) * w;
                    total += w;
                }
            }
            sum / total
        })
        .collect()
}

fn farthest(a: &[Vec3], b: &[Vec3]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.distance(*y))
        .fold(0.0, f32::max)
}

/// The 24-joint creature at walk frame 6: a point between weight-grid nodes mixes the four joints
/// of each of its eight corners, so a vertex can need more than four influences. The export
/// writes them all (JOINTS_0/WEIGHTS_0 the largest four, further sets the rest), and skinning its
/// rest surface the glTF way lands on the posed export.
#[test]
fn the_creatures_skinned_export_lands_on_its_posed_export() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/scenes/creature.ron");
    let mut scene = Scene::load(&path).unwrap();
    let Deformer::Skin(skin) = &mut scene.deformers[0] else {
        panic!("the creature has a skin")
    };
    // glTF skinning is linear blend skinning; the creature's own mode (DQS) is compared below.
    let authored = std::mem::replace(&mut skin.mode, sinew_core::deform::SkinMode::Lbs);
    let time = scene.render.frame_time(6);
    sinew_core::rig::pose_scene(&mut scene, Some("walk"), time).unwrap();
    let weights = weights(&scene);
    let export = |scene: &Scene, skinned: bool| {
        let options = ExportOptions {
            resolution: 48,
            skinned,
            ..ExportOptions::default()
        };
        export_scene(scene, &weights, &options).unwrap_or_else(|e| panic!("{e}"))
    };
    let skinned = export(&scene, true);
    let reference = Reference::glb(&skinned.bytes);
    let (rest, _, _, _) = attributes(&reference);
    let sets = skinned.influence_sets;
    let posed = export(&scene, false);
    let (posed_positions, _, _, _) = attributes(&Reference::glb(&posed.bytes));
    let extent = (posed.max - posed.min).max_element();
    // The file's sets: weights non-negative, summing to 1 over all sets, no joint twice.
    let primitive = reference.doc.meshes().next().unwrap().primitives().next();
    let next = gltf::Semantic::Joints(sets as u32);
    assert!(primitive.unwrap().get(&next).is_none(), "{sets} sets said");
    let all = influence_sets(&reference, sets);
    let mut most = 0;
    for v in 0..rest.len() {
        let mut used: Vec<u16> = Vec::new();
        let mut sum = 0.0;
        for (joints, weights) in &all {
            for k in 0..4 {
                assert!(weights[v][k] >= 0.0);
                if weights[v][k] > 0.0 {
                    assert!(
                        !used.contains(&joints[v][k]),
                        "vertex {v} names a joint twice"
                    );
                    used.push(joints[v][k]);
                }
                sum += weights[v][k];
            }
        }
        assert!((sum - 1.0).abs() < 1e-5, "vertex {v}: weights sum to {sum}");
        most = most.max(used.len());
    }
    let full = farthest(&gltf_skinned(&reference, &rest, sets), &posed_positions);
    let first = farthest(&gltf_skinned(&reference, &rest, 1), &posed_positions);
    eprintln!(
        "creature, walk frame 6, LBS, resolution 48: {} vertices, {sets} influence sets \
         (at most {most} joints at a vertex); \
         glTF skinning misses the posed export by {full:.2e} with every set, {first:.2e} \
         ({:.2} % of the extent {extent:.2}) with JOINTS_0 alone",
        rest.len(),
        100.0 * first / extent
    );
    assert!(
        sets >= 2,
        "no vertex of the creature has more than four joints"
    );
    // Every weight the skin blends is in the file, so the two differ by f32 rounding only: a
    // few ulps of coordinates ≤ 3 through two matrix products and a sum over ≤ 32 joints.
    assert!(
        full < 1e-4,
        "glTF skinning of the creature's rest surface misses its posed export by {full}"
    );
    // The creature's own DQS pose is not what glTF's linear blend skinning draws: the figure
    // for docs/gltf.md.
    let mut dqs = scene.clone();
    if let Deformer::Skin(skin) = &mut dqs.deformers[0] {
        skin.mode = authored;
    }
    let (dqs_positions, _, _, _) = attributes(&Reference::glb(&export(&dqs, false).bytes));
    let gap = farthest(&gltf_skinned(&reference, &rest, sets), &dqs_positions);
    eprintln!(
        "the creature's DQS posed export is {gap:.2e} ({:.2} % of the extent) from the LBS file",
        100.0 * gap / extent
    );
}
