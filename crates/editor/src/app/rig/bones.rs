//! The skeleton drawn over the viewport in edit and pose mode, as Blender draws bones: an
//! octahedral wireframe from each joint to its child (widest a tenth of the way along, a tenth
//! of its length across), a small circle at each joint; the selected chain in a lighter colour,
//! the selected joints' bones in orange.

use super::skeleton::Bone;
use crate::app::overlays::Projection;
use eframe::egui::{self, Color32, Stroke};
use glam::Vec3;

/// A bone of no selected chain.
pub const BONE_COLOUR: Color32 = Color32::from_rgb(150, 150, 160);
/// A bone of the selected chain (a selected joint's ancestors).
pub const CHAIN_COLOUR: Color32 = Color32::from_rgb(120, 190, 255);
/// A selected joint's bone.
pub const SELECTED_COLOUR: Color32 = Color32::from_rgb(255, 160, 40);
/// Where along the bone the octahedron is widest, and its half width there, as fractions of
/// the bone's length (Blender's).
const WAIST: f32 = 0.1;

/// How one bone is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Highlight {
    /// Plain.
    None,
    /// On the selected chain.
    Chain,
    /// Its joint is selected.
    Selected,
}

/// The six corners of `bone`'s octahedron in the world: head, tail, then the four corners of
/// its waist.
pub fn octahedron(bone: &Bone) -> [Vec3; 6] {
    let axis = bone.tail - bone.head;
    let length = axis.length();
    let d = axis / length.max(1e-9);
    let side = if d.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
    let u = d.cross(side).normalize_or_zero() * (WAIST * length);
    let v = d.cross(u).normalize_or_zero() * (WAIST * length);
    let waist = bone.head + axis * WAIST;
    [
        bone.head,
        bone.tail,
        waist + u,
        waist + v,
        waist - u,
        waist - v,
    ]
}

/// Paints `bones`, each with its highlight, through `p`.
pub fn paint(painter: &egui::Painter, p: &Projection, bones: &[(Bone, Highlight)]) {
    // Plain bones first, so the highlighted ones are drawn over them.
    let mut order: Vec<&(Bone, Highlight)> = bones.iter().collect();
    order.sort_by_key(|(_, h)| *h as u8);
    for (bone, highlight) in order {
        let (colour, width) = match highlight {
            Highlight::None => (BONE_COLOUR, 1.2),
            Highlight::Chain => (CHAIN_COLOUR, 1.6),
            Highlight::Selected => (SELECTED_COLOUR, 2.0),
        };
        let stroke = Stroke::new(width, colour);
        let c = octahedron(bone);
        let edge = |a: Vec3, b: Vec3| {
            if let Some(points) = p.segment(a, b) {
                painter.line_segment(points, stroke);
            }
        };
        for k in 0..4 {
            let (w, next) = (c[2 + k], c[2 + (k + 1) % 4]);
            edge(c[0], w);
            edge(c[1], w);
            edge(w, next);
        }
        if let Some(head) = p.point(bone.head) {
            painter.circle_stroke(head, 3.0, stroke);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_octahedron_is_widest_a_tenth_along_and_a_tenth_across() {
        let bone = Bone {
            joint: 0,
            head: Vec3::new(1.0, 0.0, 0.0),
            tail: Vec3::new(1.0, 2.0, 0.0),
        };
        let c = octahedron(&bone);
        assert_eq!((c[0], c[1]), (bone.head, bone.tail));
        for w in &c[2..] {
            assert!((w.y - 0.2).abs() < 1e-6, "{w}");
            let across = (*w - Vec3::new(1.0, 0.2, 0.0)).length();
            assert!((across - 0.2).abs() < 1e-6, "{w}");
        }
        assert!((c[2] - c[4]).length() > 0.39, "opposite corners");
    }
}
