//! Brush bounds and the selection highlight: each brush's world-space box (the bounds its own
//! compiled field reports, placed by the groups above it), drawn as a wire box; the selected
//! brushes' boxes in the selection colour, the active one brighter.

use super::projection::Projection;
use crate::app::brush_path::BrushPath;
use crate::app::editor_state::EditorState;
use eframe::egui;
use glam::Vec3;
use sinew_core::bounds::Aabb;
use sinew_core::brush::{Brush, CsgOp, Shape};
use sinew_core::ir::compile_brushes;
use sinew_core::scene::Scene;
use sinew_core::validate::FieldPath;

/// The colour of the brush-bounds overlay.
pub const BOUNDS_COLOUR: egui::Color32 = egui::Color32::from_rgba_premultiplied(150, 150, 170, 150);
/// The active brush's highlight (Blender's active orange).
pub const ACTIVE_COLOUR: egui::Color32 = egui::Color32::from_rgb(255, 170, 50);
/// The highlight of the other selected brushes.
pub const SELECTED_COLOUR: egui::Color32 = egui::Color32::from_rgb(220, 110, 20);

/// Every brush's box, recomputed only when the scene changed.
#[derive(Debug, Default)]
pub struct BoundsCache {
    scene: Option<Scene>,
    boxes: Vec<(BrushPath, Aabb)>,
}

impl BoundsCache {
    /// The finite boxes of every brush of `scene` (groups and their children), by path.
    pub fn boxes(&mut self, scene: &Scene) -> &[(BrushPath, Aabb)] {
        if self.scene.as_ref() != Some(scene) {
            self.boxes.clear();
            collect(scene, &scene.brushes, None, &mut self.boxes);
            self.scene = Some(scene.clone());
        }
        &self.boxes
    }
}

fn collect(
    scene: &Scene,
    list: &[Brush],
    parent: Option<&BrushPath>,
    out: &mut Vec<(BrushPath, Aabb)>,
) {
    for (i, b) in list.iter().enumerate() {
        let path = parent.map_or_else(|| BrushPath::top(i), |p| p.child(i));
        if let Some(aabb) = world_bounds(scene, &path) {
            out.push((path.clone(), aabb));
        }
        if let Shape::Group { brushes } = &b.shape {
            collect(scene, brushes, Some(&path), out);
        }
    }
}

/// The world box of the brush at `path`: its field alone, a union, inside copies of the groups
/// above it that hold nothing else; `None` for an unbounded brush (a plane).
pub fn world_bounds(scene: &Scene, path: &BrushPath) -> Option<Aabb> {
    let (&first, rest) = path.indices().split_first()?;
    let mut top = scene.brushes.get(first)?.clone();
    let mut slot = &mut top;
    for &i in rest {
        let Shape::Group { brushes } = &mut slot.shape else {
            return None;
        };
        let child = brushes.get(i)?.clone();
        *brushes = vec![child];
        slot = &mut brushes[0];
    }
    slot.op = CsgOp::Union;
    top.op = CsgOp::Union;
    let program = compile_brushes(std::slice::from_ref(&top), &FieldPath::root()).ok()?;
    let b = program.bounds;
    (b.is_finite() && !b.is_empty()).then_some(b)
}

/// Paints `aabb`'s twelve edges.
pub fn paint_box(
    painter: &egui::Painter,
    projection: &Projection,
    aabb: &Aabb,
    colour: egui::Color32,
    width: f32,
) {
    let corner = |k: usize| {
        Vec3::new(
            if k & 1 == 0 { aabb.min.x } else { aabb.max.x },
            if k & 2 == 0 { aabb.min.y } else { aabb.max.y },
            if k & 4 == 0 { aabb.min.z } else { aabb.max.z },
        )
    };
    let stroke = egui::Stroke::new(width, colour);
    for a in 0..8 {
        for bit in [1, 2, 4] {
            if a & bit == 0
                && let Some(segment) = projection.segment(corner(a), corner(a | bit))
            {
                painter.line_segment(segment, stroke);
            }
        }
    }
}

/// Paints the selected brushes' boxes, the active one last and brightest.
pub fn paint_selection(
    painter: &egui::Painter,
    projection: &Projection,
    boxes: &[(BrushPath, Aabb)],
    state: &EditorState,
) {
    let find = |path: &BrushPath| boxes.iter().find(|(p, _)| p == path).map(|(_, b)| b);
    for path in &state.also_selected {
        if let Some(aabb) = find(path) {
            paint_box(painter, projection, aabb, SELECTED_COLOUR, 1.5);
        }
    }
    if let Some(aabb) = state.selection.as_ref().and_then(find) {
        paint_box(painter, projection, aabb, ACTIVE_COLOUR, 2.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_brush_in_a_group_is_boxed_where_the_group_puts_it() {
        let mut scene = Scene::default_scene();
        let ball = Brush::new(Shape::Sphere { radius: 0.5 }).at(Vec3::new(1.0, 0.0, 0.0));
        let mut group = Brush::new(Shape::Group {
            brushes: vec![Brush::new(Shape::Sphere { radius: 0.1 }), ball],
        })
        .at(Vec3::new(0.0, 2.0, 0.0));
        group.op = CsgOp::Subtract;
        scene.brushes.push(group);
        let path = BrushPath::top(scene.brushes.len() - 1).child(1);
        let b = world_bounds(&scene, &path).unwrap();
        assert!(
            (b.center() - Vec3::new(1.0, 2.0, 0.0)).length() < 0.05,
            "{b:?}"
        );
        assert!(b.max.x - b.min.x >= 1.0 && b.max.x - b.min.x < 1.3, "{b:?}");
        let mut cache = BoundsCache::default();
        assert!(cache.boxes(&scene).iter().any(|(p, _)| *p == path));
    }
}
