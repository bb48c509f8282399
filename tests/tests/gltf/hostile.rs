//! Malformed and hostile glTF files: each is refused with an error that names what is wrong,
//! never a panic inside the `gltf` crate's readers, an unbounded read or a wait on a FIFO.

use super::*;
use serde_json::{Value, json};

/// `SimpleSkin.gltf` (one skin, one rotation channel on node 2) with `edit` applied, written to
/// a fresh folder; imports it and returns the error's message.
fn refused(name: &str, edit: impl FnOnce(&mut Value)) -> String {
    let mut doc: Value =
        serde_json::from_slice(&std::fs::read(data("SimpleSkin.gltf")).unwrap()).unwrap();
    edit(&mut doc);
    let dir = temp_dir(name);
    let path = dir.join("model.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let message = match import_skin(&path, &ImportOptions::default()) {
        Ok(_) => panic!("{name}: the malformed file was imported"),
        Err(e) => e.to_string(),
    };
    let _ = std::fs::remove_dir_all(&dir);
    message
}

fn assert_says(message: &str, words: &[&str]) {
    for w in words {
        assert!(message.contains(w), "{message:?} does not say {w:?}");
    }
    assert!(
        message.len() < 400,
        "an overlong message: {} bytes",
        message.len()
    );
}

#[test]
fn a_channel_on_a_missing_node_or_property_is_refused() {
    let m = refused("missing-node", |d| {
        d["animations"][0]["channels"][0]["target"]["node"] = json!(99)
    });
    assert_says(&m, &["animation 0 channel 0", "targets node 99", "3 nodes"]);
    let m = refused("unknown-path", |d| {
        d["animations"][0]["channels"][0]["target"]["path"] = json!("colour")
    });
    assert_says(&m, &["animation 0 channel 0", "unknown property"]);
}

#[test]
fn an_output_accessor_of_an_unreadable_type_is_refused() {
    // Accessor 6 holds the rotation keys; U32 components are not a glTF rotation encoding.
    let m = refused("u32-rotations", |d| {
        d["accessors"][6]["componentType"] = json!(5125)
    });
    assert_says(&m, &["accessor 6", "U32", "F32 or I8"]);
    let m = refused("vec3-rotations", |d| {
        d["accessors"][6]["type"] = json!("VEC3")
    });
    assert_says(&m, &["accessor 6", "Vec3", "Vec4"]);
    let m = refused("no-times", |d| d["accessors"][5]["count"] = json!(0));
    assert_says(&m, &["accessor 5 has no elements"]);
    let m = refused("sparse", |d| {
        d["accessors"][5]["sparse"] = json!({
            "count": 1,
            "indices": {"bufferView": 4, "componentType": 5125},
            "values": {"bufferView": 4}
        })
    });
    assert_says(&m, &["accessor 5 is sparse"]);
}

#[test]
fn a_primitive_naming_a_missing_position_accessor_is_refused() {
    // Found by the fuzzer (crates/core/tests/fuzz_inputs.rs): the gltf crate's own validation
    // indexed the accessor list with it and panicked.
    let m = refused("position-accessor", |d| {
        d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(100001)
    });
    assert_says(
        &m,
        &[
            "mesh 0 primitive 0",
            "\"POSITION\" names accessor 100001",
            "7 accessors",
        ],
    );
}

#[test]
fn node_graphs_that_are_not_trees_are_refused() {
    let m = refused("own-child", |d| d["nodes"][2]["children"] = json!([2]));
    assert_says(&m, &["node 2 is its own child"]);
    let m = refused("two-parents", |d| d["nodes"][2]["children"] = json!([1]));
    assert_says(&m, &["node 1 is a child of both node 0 and node 2"]);
    let m = refused("cycle", |d| {
        d["nodes"][0]["children"] = json!([]);
        d["nodes"][2]["children"] = json!([1]);
    });
    assert_says(&m, &["cycle through node 1"]);
}

#[test]
fn a_million_joints_get_a_short_error_at_once() {
    let started = std::time::Instant::now();
    let m = refused("million-joints", |d| {
        d["skins"][0]["joints"] = Value::Array(vec![json!(1); 1_000_000])
    });
    assert_says(&m, &["skin 0 has 1000000 joints", "at most 256"]);
    assert!(started.elapsed().as_secs() < 30, "{:?}", started.elapsed());
}

#[cfg(unix)]
#[test]
fn an_external_buffer_may_not_leave_the_folder_through_a_symlink() {
    let dir = temp_dir("symlink");
    let folder = dir.join("model");
    std::fs::create_dir_all(&folder).unwrap();
    std::fs::write(dir.join("secret.bin"), vec![0u8; 64]).unwrap();
    std::os::unix::fs::symlink("../secret.bin", folder.join("link.bin")).unwrap();
    let mut doc: Value =
        serde_json::from_slice(&std::fs::read(data("SimpleSkin.gltf")).unwrap()).unwrap();
    doc["buffers"][0]["uri"] = json!("link.bin");
    let path = folder.join("model.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let m = import_skin(&path, &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert_says(
        &m,
        &["link.bin", "through a symlink", "outside the file's folder"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(unix)]
#[test]
fn devices_and_fifos_are_refused_without_reading_or_waiting() {
    let m = import_skin(Path::new("/dev/zero"), &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert_says(&m, &["/dev/zero", "a device is not read"]);
    let dir = temp_dir("fifo");
    let fifo = dir.join("model.glb");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let m = import_skin(&fifo, &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert_says(&m, &["a FIFO (named pipe) is not read"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_glb_header_shorter_than_itself_is_refused() {
    // Found by fuzzing: the gltf crate subtracts the 12-byte header from the header's total
    // length unchecked.
    let dir = temp_dir("short-glb");
    let path = dir.join("model.glb");
    let mut glb = std::fs::read(data("Fox.glb")).unwrap();
    glb[8..12].copy_from_slice(&4u32.to_le_bytes());
    std::fs::write(&path, &glb).unwrap();
    let m = import_skin(&path, &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert_says(
        &m,
        &["model.glb", "total length of 4 bytes", "12-byte header"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}
