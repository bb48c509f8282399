//! The lattice cage over the viewport image: every control point where it is now (rest plus
//! offset), joined to its neighbours along each axis. Interior points are round handles (filled
//! when selected); boundary points are grey squares, locked at rest by the format's rule.
//! Drawn and hit-tested through the transform gizmo's [`View`], so it sits on the traced image.

use crate::app::transform::math::View;
use crate::app::viewport_handles::{HIT_POINTS, HOT};
use eframe::egui::{self, Color32, Pos2, Stroke};
use glam::Vec2;
use sinew_core::deform::Ffd;
use std::collections::BTreeSet;

/// Radius of an interior point's handle, in points.
const POINT_RADIUS: f32 = 4.0;
/// Half the side of a boundary point's square, in points.
const LOCKED_HALF: f32 = 2.5;

const EDGE: Color32 = Color32::from_rgba_premultiplied(200, 150, 60, 170);
const POINT: Color32 = Color32::from_rgb(240, 240, 240);
const SELECTED: Color32 = Color32::from_rgb(255, 150, 40);
const LOCKED: Color32 = Color32::from_gray(120);

fn pos(v: Vec2) -> Pos2 {
    Pos2::new(v.x, v.y)
}

/// One lattice's cage in one view.
#[derive(Debug, Clone)]
pub struct Cage {
    resolution: [usize; 3],
    /// Each control point on screen, in the order of the offsets; `None` behind the eye.
    points: Vec<Option<Vec2>>,
    /// Each control point's depth along the view (nearer is smaller).
    depth: Vec<f32>,
    /// Whether each control point is on the boundary (locked at rest).
    locked: Vec<bool>,
}

impl Cage {
    /// The cage of `ffd` in `view`.
    pub fn new(view: &View, ffd: &Ffd) -> Self {
        let resolution = ffd.resolution.map(|n| n as usize);
        let [nx, ny, nz] = resolution;
        let count = nx * ny * nz;
        let (mut points, mut depth, mut locked) = (
            Vec::with_capacity(count),
            Vec::with_capacity(count),
            Vec::with_capacity(count),
        );
        let eye = view.ray(Vec2::ZERO).0;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let p = ffd.control_point(i, j, k);
                    points.push(view.project(p));
                    depth.push((p - eye).dot(view.forward()));
                    locked.push(ffd.is_boundary(i, j, k));
                }
            }
        }
        Self {
            resolution,
            points,
            depth,
            locked,
        }
    }

    /// Whether control point `index` is locked at rest (on the boundary).
    pub fn is_locked(&self, index: usize) -> bool {
        self.locked.get(index).copied().unwrap_or(true)
    }

    /// The control point under the pointer at `p`, if any: of the points within
    /// [`HIT_POINTS`], the interior ones before the locked ones, then the nearest on screen,
    /// then the nearest the eye.
    pub fn hit(&self, p: Vec2) -> Option<usize> {
        self.points
            .iter()
            .enumerate()
            .filter_map(|(i, at)| Some((i, at.as_ref()?.distance(p))))
            .filter(|(_, d)| *d <= HIT_POINTS)
            .min_by(|a, b| {
                let key = |(i, d): (usize, f32)| (self.locked[i], d, self.depth[i]);
                let (ka, kb) = (key(*a), key(*b));
                ka.0.cmp(&kb.0)
                    .then(ka.1.total_cmp(&kb.1))
                    .then(ka.2.total_cmp(&kb.2))
            })
            .map(|(i, _)| i)
    }

    /// The interior (movable) control points drawn inside the box with corners `a` and `b`.
    pub fn in_box(&self, a: Vec2, b: Vec2) -> BTreeSet<usize> {
        let (lo, hi) = (a.min(b), a.max(b));
        self.points
            .iter()
            .enumerate()
            .filter(|(i, _)| !self.locked[*i])
            .filter_map(|(i, at)| Some((i, (*at)?)))
            .filter(|(_, at)| at.cmpge(lo).all() && at.cmple(hi).all())
            .map(|(i, _)| i)
            .collect()
    }

    /// Where control point `index` is drawn.
    pub fn point(&self, index: usize) -> Option<Vec2> {
        self.points.get(index).copied().flatten()
    }

    /// Draws the cage: its edges, then the locked points, then the movable ones (`selected`
    /// filled, `hot` highlighted).
    pub fn paint(&self, painter: &egui::Painter, selected: &BTreeSet<usize>, hot: Option<usize>) {
        let [nx, ny, nz] = self.resolution;
        let strides = [1, nx, nx * ny];
        let stroke = Stroke::new(1.0, EDGE);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let at = i + nx * (j + ny * k);
                    for (axis, last) in [(0, i + 1 == nx), (1, j + 1 == ny), (2, k + 1 == nz)] {
                        if last {
                            continue;
                        }
                        if let (Some(a), Some(b)) = (self.point(at), self.point(at + strides[axis]))
                        {
                            painter.line_segment([pos(a), pos(b)], stroke);
                        }
                    }
                }
            }
        }
        for (i, at) in self.points.iter().enumerate() {
            let (Some(at), true) = (at, self.locked[i]) else {
                continue;
            };
            let c = if hot == Some(i) { HOT } else { LOCKED };
            let square =
                egui::Rect::from_center_size(pos(*at), egui::Vec2::splat(2.0 * LOCKED_HALF));
            painter.rect_filled(square, 0.0, c);
        }
        for (i, at) in self.points.iter().enumerate() {
            let (Some(at), false) = (at, self.locked[i]) else {
                continue;
            };
            let centre = pos(*at);
            let ring = if hot == Some(i) { HOT } else { Color32::BLACK };
            let fill = if selected.contains(&i) {
                SELECTED
            } else {
                POINT
            };
            painter.circle_filled(centre, POINT_RADIUS, fill);
            painter.circle_stroke(centre, POINT_RADIUS, Stroke::new(1.0, ring));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;
    use sinew_core::camera::Camera;

    /// Looking down −z from 5 units away with a 90° field of view over 400 points: at the
    /// origin's depth one point is 0.025 units.
    fn view() -> View {
        let camera = Camera {
            eye: Vec3::new(0.0, 0.0, 5.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y: 90.0,
        };
        View::new(&camera, [400, 400], Vec2::ZERO, Vec2::new(400.0, 400.0))
    }

    fn lattice() -> Ffd {
        Ffd::at_rest(Vec3::splat(-1.5), Vec3::splat(1.5), [4, 4, 4])
    }

    #[test]
    fn a_hit_takes_the_movable_point_before_a_locked_one_and_then_the_nearer() {
        let ffd = lattice();
        let cage = Cage::new(&view(), &ffd);
        // (1, 1, 2) is nearer the eye than (1, 1, 1), so drawn farther from the centre.
        let near = ffd.index(1, 1, 2);
        let at = cage.point(near).unwrap();
        assert_eq!(cage.hit(at), Some(near));
        assert!(!cage.is_locked(near));
        let corner = ffd.index(0, 0, 3);
        assert!(cage.is_locked(corner));
        assert_eq!(cage.hit(cage.point(corner).unwrap()), Some(corner));
        assert_eq!(cage.hit(Vec2::new(200.0, 200.0)), None);
    }

    #[test]
    fn a_box_takes_the_movable_points_drawn_inside_it() {
        let ffd = lattice();
        let cage = Cage::new(&view(), &ffd);
        // The left half of the screen holds the lattice's two left columns of points; of them
        // only those with x index 1 are movable.
        let picked = cage.in_box(Vec2::ZERO, Vec2::new(199.0, 400.0));
        let want: BTreeSet<usize> = (1..3)
            .flat_map(|k| (1..3).map(move |j| (j, k)))
            .map(|(j, k)| ffd.index(1, j, k))
            .collect();
        assert_eq!(picked, want);
    }
}
