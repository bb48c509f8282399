//! Where a brush sits in the scene's brush tree: a list of indices from `Scene::brushes` down
//! through groups, and the tree edits the outliner makes through it.

use serde::{Deserialize, Serialize};
use sinew_core::brush::{Brush, BrushId, Shape};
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

    /// The group holding this brush; `None` at the top level.
    pub fn parent(&self) -> Option<BrushPath> {
        (self.0.len() > 1).then(|| Self(self.0[..self.0.len() - 1].to_vec()))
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

/// The brushes of `paths` that no other of them lies inside: a brush in a selected group moves,
/// copies and goes with the group. In `paths`' order, without repeats.
pub fn outermost<'a>(paths: impl IntoIterator<Item = &'a BrushPath>) -> Vec<BrushPath> {
    let paths: Vec<&BrushPath> = paths.into_iter().collect();
    let mut out: Vec<BrushPath> = Vec::with_capacity(paths.len());
    for (i, p) in paths.iter().enumerate() {
        let covered = paths
            .iter()
            .enumerate()
            .any(|(j, q)| p.starts_with(q) && (p != q || j < i));
        if !covered {
            out.push((*p).clone());
        }
    }
    out
}

/// `paths` from last to first in the tree: removing or inserting after one of them moves no
/// path that comes later in this order.
fn last_first(paths: &[BrushPath]) -> Vec<BrushPath> {
    let mut sorted = paths.to_vec();
    sorted.sort_unstable_by(|a, b| b.cmp(a));
    sorted
}

/// Removes the brushes at `paths` (none inside another: see [`outermost`]) as one edit, last
/// in the tree first so no removal moves a path still to come; returns the paths in the order
/// they were removed. A refused removal (a list left empty) leaves `scene` as it was.
pub fn remove_all(scene: &mut Scene, paths: &[BrushPath]) -> Result<Vec<BrushPath>, TreeError> {
    let order = last_first(paths);
    let mut trial = scene.clone();
    for path in &order {
        remove(&mut trial, path)?;
    }
    *scene = trial;
    Ok(order)
}

/// One copy [`duplicate_all`] made.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Copied {
    /// The original's path before the edit.
    pub original: BrushPath,
    /// The copy's path when it was inserted (later insertions can move it further).
    pub at: BrushPath,
    /// The copy's identity, to find it once every copy is in.
    pub id: BrushId,
}

/// Duplicates the brushes at `paths` (none inside another) as one edit, each copy right after
/// its original, last in the tree first; returns the copies in the order they were inserted.
/// A refused copy leaves `scene` as it was.
pub fn duplicate_all(scene: &mut Scene, paths: &[BrushPath]) -> Result<Vec<Copied>, TreeError> {
    let mut trial = scene.clone();
    let mut out = Vec::with_capacity(paths.len());
    for original in last_first(paths) {
        let at = duplicate(&mut trial, &original)?;
        let id = brush(&trial, &at)
            .ok_or_else(|| TreeError::Missing(at.field_path()))?
            .id;
        out.push(Copied { original, at, id });
    }
    *scene = trial;
    Ok(out)
}

/// Every brush path of `scene`, parents before their children.
pub fn all_paths(scene: &Scene) -> Vec<BrushPath> {
    fn walk(list: &[Brush], parent: Option<&BrushPath>, out: &mut Vec<BrushPath>) {
        for (i, b) in list.iter().enumerate() {
            let path = parent.map_or_else(|| BrushPath::top(i), |p| p.child(i));
            out.push(path.clone());
            if let Shape::Group { brushes } = &b.shape {
                walk(brushes, Some(&path), out);
            }
        }
    }
    let mut out = Vec::new();
    walk(&scene.brushes, None, &mut out);
    out
}

/// The path of the brush with identity `id`, if `scene` has it.
pub fn path_of_id(scene: &Scene, id: BrushId) -> Option<BrushPath> {
    all_paths(scene)
        .into_iter()
        .find(|p| brush(scene, p).is_some_and(|b| b.id == id))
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
    fn several_brushes_are_removed_and_copied_in_one_edit_last_first() {
        let start = Scene::default_scene();
        let group = claws();
        let picked = [
            BrushPath::top(1),
            group.child(1),
            group.clone(),
            BrushPath::top(0),
        ];
        let outer = outermost(&picked);
        assert_eq!(outer, [BrushPath::top(1), group.clone(), BrushPath::top(0)]);
        let names: Vec<String> = outer
            .iter()
            .map(|p| brush(&start, p).unwrap().name.clone())
            .collect();

        let mut scene = start.clone();
        let removed = remove_all(&mut scene, &outer).unwrap();
        assert_eq!(
            removed,
            [group.clone(), BrushPath::top(1), BrushPath::top(0)]
        );
        assert_eq!(scene.brushes.len(), start.brushes.len() - 3);
        assert!(scene.brushes.iter().all(|b| !names.contains(&b.name)));
        let kept: Vec<&Brush> = start
            .brushes
            .iter()
            .filter(|b| !names.contains(&b.name))
            .collect();
        assert_eq!(scene.brushes.iter().collect::<Vec<_>>(), kept);

        let mut scene = start.clone();
        let copied = duplicate_all(&mut scene, &outer).unwrap();
        assert_eq!(scene.brushes.len(), start.brushes.len() + 3);
        for (c, name) in copied.iter().zip([&names[1], &names[0], &names[2]]) {
            let copy = brush(&scene, &path_of_id(&scene, c.id).unwrap()).unwrap();
            assert_eq!(copy.name, format!("{name} copy"));
        }
        // Each copy sits right after its original.
        let body = scene
            .brushes
            .iter()
            .position(|b| b.name == names[2])
            .unwrap();
        assert_eq!(scene.brushes[body + 1].name, format!("{} copy", names[2]));

        // Emptying the scene is refused, and changes nothing.
        let mut scene = start.clone();
        let every: Vec<_> = (0..scene.brushes.len()).map(BrushPath::top).collect();
        assert!(matches!(
            remove_all(&mut scene, &every),
            Err(TreeError::LastBrush(_))
        ));
        assert_eq!(scene, start);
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
