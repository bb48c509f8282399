//! The hull wireframe: the edges of the deformed hull the curved rays start from (nlst), built
//! from the `HullStages` of whatever draws the viewport (the render worker, or the GPU
//! viewport's callback) and projected with the viewport camera here.
//!
//! Undeformed scenes are drawn by plain sphere tracing, which needs no hull; with the overlay
//! on, the hull that curved rays would start from (the offset hull of the field) is built for
//! it, and the note says it is unused by the image.

use super::projection::Projection;
use eframe::egui;
use glam::Vec3;
use sinew_core::hull::HullMesh;
use std::collections::HashSet;
use std::sync::Arc;

/// Most edges drawn; a larger hull shows every n-th edge (the note says which).
pub const MAX_EDGES: usize = 40_000;

/// The hull's unique edges in world (deformed) space.
#[derive(Debug, Clone, PartialEq)]
pub struct HullWire {
    /// The edges drawn.
    pub edges: Vec<[Vec3; 2]>,
    /// Every how many edges of the hull one is drawn (1: all).
    pub every: usize,
    /// The hull's triangles.
    pub triangles: usize,
}

impl HullWire {
    /// The edges of `hull`'s deformed vertices, each once.
    pub fn of(hull: &HullMesh) -> Self {
        let mut seen = HashSet::with_capacity(hull.triangles.len() * 3 / 2);
        let mut all = Vec::with_capacity(hull.triangles.len() * 3 / 2);
        for t in &hull.triangles {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                if seen.insert((a.min(b), a.max(b))) {
                    all.push([hull.deformed[a as usize], hull.deformed[b as usize]]);
                }
            }
        }
        let every = all.len().div_ceil(MAX_EDGES).max(1);
        Self {
            edges: all.into_iter().step_by(every).collect(),
            every,
            triangles: hull.triangles.len(),
        }
    }
}

/// The hull's wireframe, rebuilt only when the hull changed.
#[derive(Debug, Default)]
pub struct WireCache {
    hull: Option<Arc<HullMesh>>,
    wire: Option<Arc<HullWire>>,
}

impl WireCache {
    /// The wireframe of `hull`: the kept one when `hull` is the hull it was made from.
    pub fn wire(&mut self, hull: &Arc<HullMesh>) -> Arc<HullWire> {
        match (&self.hull, &self.wire) {
            (Some(h), Some(w)) if Arc::ptr_eq(h, hull) => w.clone(),
            _ => {
                let wire = Arc::new(HullWire::of(hull));
                self.hull = Some(hull.clone());
                self.wire = Some(wire.clone());
                wire
            }
        }
    }
}

/// Paints `wire` over the viewport.
pub fn paint(painter: &egui::Painter, projection: &Projection, wire: &HullWire) {
    let stroke = egui::Stroke::new(
        0.6,
        egui::Color32::from_rgba_unmultiplied(120, 255, 200, 110),
    );
    let clip = painter.clip_rect().expand(50.0);
    for [a, b] in &wire.edges {
        if let Some(segment) = projection.segment(*a, *b)
            && (clip.contains(segment[0]) || clip.contains(segment[1]))
        {
            painter.line_segment(segment, stroke);
        }
    }
}

/// The note the viewport shows with the wireframe.
pub fn summary(wire: &HullWire) -> String {
    if wire.every == 1 {
        format!("hull: {} triangles", wire.triangles)
    } else {
        format!(
            "hull: {} triangles, 1 edge in {} drawn",
            wire.triangles, wire.every
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_edges_are_listed_once() {
        let v = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE];
        let hull = HullMesh {
            undeformed: v.clone(),
            deformed: v,
            triangles: vec![[0, 1, 2], [2, 1, 3]],
            offset: 0.1,
            cell_size: 0.1,
        };
        let wire = HullWire::of(&hull);
        assert_eq!((wire.edges.len(), wire.every, wire.triangles), (5, 1, 2));
    }
}
