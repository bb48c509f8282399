//! Short descriptions of what changed between two scenes, for the history panel: "move head",
//! "add sphere", "delete brow", "edit camera". Derived from a diff of the scenes, so every way
//! of changing the project gets a label without each having to name itself.

use sinew_core::brush::{Brush, Shape};
use sinew_core::scene::Scene;

/// What changed from `old` to `new`, in a few words.
pub fn describe(old: &Scene, new: &Scene) -> String {
    let mut parts = Vec::new();
    if let Some(list) = list_change(&old.brushes, &new.brushes) {
        parts.push(list);
    }
    if let Some(list) = list_change(&old.deformed_brushes, &new.deformed_brushes) {
        parts.push(format!("{list} (deformed space)"));
    }
    for (changed, what) in [
        (old.camera != new.camera, "edit camera"),
        (old.light != new.light, "edit light"),
        (old.render != new.render, "edit render settings"),
        (old.deformers != new.deformers, "edit deformers"),
        (old.version != new.version, "change version"),
    ] {
        if changed {
            parts.push(what.to_owned());
        }
    }
    if parts.is_empty() {
        "edit".to_owned()
    } else {
        parts.join(", ")
    }
}

/// The change to one brush list: brushes added, deleted or edited (looking into groups).
fn list_change(old: &[Brush], new: &[Brush]) -> Option<String> {
    if old == new {
        return None;
    }
    let names = |list: &[Brush]| -> Vec<String> { list.iter().map(name).collect() };
    let (old_names, new_names) = (names(old), names(new));
    if new.len() != old.len() {
        let (verb, more, fewer) = if new.len() > old.len() {
            ("add", &new_names, &old_names)
        } else {
            ("delete", &old_names, &new_names)
        };
        let named: Vec<&String> = more.iter().filter(|n| !fewer.contains(n)).collect();
        return Some(match named.as_slice() {
            [one] => format!("{verb} {one}"),
            _ => format!("{verb} {} brushes", more.len() - fewer.len()),
        });
    }
    let changed: Vec<usize> = (0..old.len()).filter(|&i| old[i] != new[i]).collect();
    if changed.len() > 1 {
        let mut sorted_old = old_names.clone();
        let mut sorted_new = new_names.clone();
        sorted_old.sort();
        sorted_new.sort();
        if sorted_old == sorted_new && old_names != new_names {
            return Some("reorder brushes".to_owned());
        }
        return Some(format!("edit {} brushes", changed.len()));
    }
    let i = *changed.first()?;
    Some(brush_change(&old[i], &new[i]))
}

/// The change to one brush: which of its fields, named as the properties panel names them.
fn brush_change(old: &Brush, new: &Brush) -> String {
    if let (Shape::Group { brushes: a }, Shape::Group { brushes: b }) = (&old.shape, &new.shape)
        && a != b
        && old.transform == new.transform
        && let Some(inner) = list_change(a, b)
    {
        return inner;
    }
    let who = name(new);
    if old.name != new.name {
        return format!("rename {} to {who}", name(old));
    }
    let t = (&old.transform, &new.transform);
    let what = if t.0.translation != t.1.translation {
        "move"
    } else if t.0.rotation != t.1.rotation {
        "rotate"
    } else if t.0.scale != t.1.scale {
        "scale"
    } else if old.shape != new.shape {
        "reshape"
    } else if old.color != new.color {
        "colour"
    } else if old.op != new.op {
        "set op of"
    } else if old.blend != new.blend {
        "blend"
    } else {
        "edit"
    };
    format!("{what} {who}")
}

/// A brush's name, or "unnamed brush".
fn name(brush: &Brush) -> String {
    if brush.name.is_empty() {
        "unnamed brush".to_owned()
    } else {
        brush.name.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_name_the_change_and_the_brush() {
        let old = Scene::default_scene();
        let head = old.brushes.iter().position(|b| b.name == "head").unwrap();
        let mut moved = old.clone();
        moved.brushes[head].transform.translation.y += 0.1;
        assert_eq!(describe(&old, &moved), "move head");
        let mut added = old.clone();
        let mut ball = Brush::new(Shape::Sphere { radius: 0.5 });
        ball.name = "sphere".into();
        added.brushes.push(ball);
        assert_eq!(describe(&old, &added), "add sphere");
        assert_eq!(describe(&added, &old), "delete sphere");
        let mut coloured = old.clone();
        coloured.brushes[head].color.x = 1.0;
        coloured.camera.fov_y = 50.0;
        assert_eq!(describe(&old, &coloured), "colour head, edit camera");
        let mut swapped = old.clone();
        swapped.brushes.swap(0, 1);
        assert_eq!(describe(&old, &swapped), "reorder brushes");
    }
}
