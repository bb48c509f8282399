//! Where a brush sits in the scene's brush tree: a list of indices from `Scene::brushes` down
//! through groups, and the tree edits the outliner makes through it.

use serde::{Deserialize, Serialize};
use sinew_core::brush::{Brush, Shape};
use sinew_core::scene::Scene;
use std::collections::BTreeSet;

/// The indices from `Scene::brushes` down through nested groups to one brush; never empty.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct BrushPath(Vec<usize>);

impl BrushPath {
    /// The top-level brush at `index`.
    pub fn top(index: usize) -> Self {
        Self(vec![index])
    }

    /// The child at `index` of the group at this path.
    pub fn child(&self, index: usize) -> Self {
        let mut path = self.0.clone();
        path.push(index);
        Self(path)
    }

    /// The indices, outermost first.
    pub fn indices(&self) -> &[usize] {
        &self.0
    }

    /// The index of the brush in its own list.
    pub fn last(&self) -> usize {
        *self.0.last().expect("a brush path is never empty")
    }

    /// The path of the same list's brush at `index`.
    pub fn sibling(&self, index: usize) -> Self {
        let mut path = self.0.clone();
        *path.last_mut().expect("a brush path is never empty") = index;
        Self(path)
    }

    /// The field path the loader names this brush by, e.g. `brushes[3].shape.brushes[1]`.
    pub fn field_path(&self) -> String {
        let mut out = String::from("brushes");
        for (depth, i) in self.0.iter().enumerate() {
            if depth > 0 {
                out.push_str(".shape.brushes");
            }
            out.push_str(&format!("[{i}]"));
        }
        out
    }

    /// Whether `self` is `other` or lies inside it.
    pub fn starts_with(&self, other: &BrushPath) -> bool {
        self.0.starts_with(&other.0)
    }
}

/// The brush at `path`, if there is one.
pub fn brush<'a>(scene: &'a Scene, path: &BrushPath) -> Option<&'a Brush> {
    let (first, rest) = path.0.split_first()?;
    let mut brush = scene.brushes.get(*first)?;
    for &i in rest {
        match &brush.shape {
            Shape::Group { brushes } => brush = brushes.get(i)?,
            _ => return None,
        }
    }
    Some(brush)
}

/// The brush at `path`, mutably, if there is one.
pub fn brush_mut<'a>(scene: &'a mut Scene, path: &BrushPath) -> Option<&'a mut Brush> {
    let (list, index) = list_mut(scene, path)?;
    list.get_mut(index)
}

/// The list that holds the brush at `path`, and its index in it.
fn list_mut<'a>(scene: &'a mut Scene, path: &BrushPath) -> Option<(&'a mut Vec<Brush>, usize)> {
    let (last, parents) = path.0.split_last()?;
    let mut list = &mut scene.brushes;
    for &i in parents {
        match &mut list.get_mut(i)?.shape {
            Shape::Group { brushes } => list = brushes,
            _ => return None,
        }
    }
    Some((list, *last))
}

/// Why a tree edit was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TreeError {
    /// The path names no brush (the tree changed under it).
    #[error("there is no brush at {0}")]
    Missing(String),
    /// Removing the brush would leave its list empty, which the loader refuses.
    #[error("{0}: a scene (and every group) needs at least one brush")]
    LastBrush(String),
}

/// Removes the brush at `path` and returns it; refuses to empty a list.
pub fn remove(scene: &mut Scene, path: &BrushPath) -> Result<Brush, TreeError> {
    let (list, index) =
        list_mut(scene, path).ok_or_else(|| TreeError::Missing(path.field_path()))?;
    if index >= list.len() {
        return Err(TreeError::Missing(path.field_path()));
    }
    if list.len() == 1 {
        return Err(TreeError::LastBrush(path.field_path()));
    }
    Ok(list.remove(index))
}

/// Inserts a copy of the brush at `path` right after it, named "… copy"; returns the copy's path.
pub fn duplicate(scene: &mut Scene, path: &BrushPath) -> Result<BrushPath, TreeError> {
    let (list, index) =
        list_mut(scene, path).ok_or_else(|| TreeError::Missing(path.field_path()))?;
    let original = list
        .get(index)
        .ok_or_else(|| TreeError::Missing(path.field_path()))?;
    // Fresh identities: the copy is a new brush to selections, undo and compiled spans.
    let mut copy = original.clone().with_fresh_ids();
    copy.name = if copy.name.is_empty() {
        "copy".to_owned()
    } else {
        format!("{} copy", copy.name)
    };
    list.insert(index + 1, copy);
    Ok(path.sibling(index + 1))
}

/// The scene without the brushes at `hidden` (and without groups left empty by that); `None`
/// when nothing is left to draw.
pub fn visible_scene(scene: &Scene, hidden: &BTreeSet<BrushPath>) -> Option<Scene> {
    fn keep(
        list: &[Brush],
        parent: Option<&BrushPath>,
        hidden: &BTreeSet<BrushPath>,
    ) -> Vec<Brush> {
        let mut out = Vec::with_capacity(list.len());
        for (i, b) in list.iter().enumerate() {
            let path = match parent {
                Some(p) => p.child(i),
                None => BrushPath::top(i),
            };
            if hidden.contains(&path) {
                continue;
            }
            let mut b = b.clone();
            if let Shape::Group { brushes } = &b.shape {
                let kept = keep(brushes, Some(&path), hidden);
                if kept.is_empty() {
                    continue;
                }
                b.shape = Shape::Group { brushes: kept };
            }
            out.push(b);
        }
        out
    }
    if hidden.is_empty() {
        return Some(scene.clone());
    }
    let brushes = keep(&scene.brushes, None, hidden);
    if brushes.is_empty() {
        return None;
    }
    Some(Scene {
        brushes,
        ..scene.clone()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn claws() -> BrushPath {
        let scene = Scene::default_scene();
        let i = scene
            .brushes
            .iter()
            .position(|b| b.name == "claws")
            .expect("the creature has a claws group");
        BrushPath::top(i)
    }

    #[test]
    fn paths_reach_into_groups_and_name_the_loader_field() {
        let scene = Scene::default_scene();
        let child = claws().child(1);
        assert_eq!(brush(&scene, &child).unwrap().name, "front claws right");
        assert_eq!(
            child.field_path(),
            format!("brushes[{}].shape.brushes[1]", claws().last())
        );
        assert!(brush(&scene, &claws().child(99)).is_none());
        assert!(
            brush(&scene, &BrushPath::top(0).child(0)).is_none(),
            "body is no group"
        );
    }

    #[test]
    fn duplicate_inserts_after_and_remove_refuses_the_last_brush() {
        let mut scene = Scene::default_scene();
        let n = scene.brushes.len();
        let copy = duplicate(&mut scene, &BrushPath::top(0)).unwrap();
        assert_eq!(copy, BrushPath::top(1));
        assert_eq!(scene.brushes.len(), n + 1);
        assert_eq!(scene.brushes[1].name, "body copy");
        assert_eq!(scene.brushes[1].shape, scene.brushes[0].shape);
        let removed = remove(&mut scene, &copy).unwrap();
        assert_eq!(removed.name, "body copy");
        assert_eq!(scene, Scene::default_scene());

        scene.brushes.truncate(1);
        assert_eq!(
            remove(&mut scene, &BrushPath::top(0)),
            Err(TreeError::LastBrush("brushes[0]".into()))
        );
    }

    #[test]
    fn hidden_brushes_and_emptied_groups_leave_the_drawn_scene() {
        let scene = Scene::default_scene();
        let group = claws();
        let Shape::Group { brushes } = &brush(&scene, &group).unwrap().shape else {
            panic!("claws is a group")
        };
        let hidden: BTreeSet<_> = (0..brushes.len()).map(|i| group.child(i)).collect();
        let drawn = visible_scene(&scene, &hidden).unwrap();
        assert_eq!(drawn.brushes.len(), scene.brushes.len() - 1);
        assert!(drawn.brushes.iter().all(|b| b.name != "claws"));
        let all: BTreeSet<_> = (0..scene.brushes.len()).map(BrushPath::top).collect();
        assert!(visible_scene(&scene, &all).is_none());
    }
}
