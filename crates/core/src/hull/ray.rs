//! Ray crossings of hull triangles: the watertight ray–triangle test of Woop, Benthin and Wald
//! (JCGT 2013), a tie rule so a ray through a shared edge or vertex counts one crossing, and the
//! pairing of crossings into inside intervals.

use super::HullMesh;
use glam::{Vec2, Vec3};

/// One crossing of a ray with a hull triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullHit {
    /// Ray parameter of the crossing: the point is `origin + t · dir` (a distance for unit `dir`).
    pub t: f32,
    /// Index of the triangle in [`HullMesh::triangles`].
    pub triangle: u32,
    /// Weights of the triangle's three vertices at the crossing; they sum to 1.
    pub barycentric: [f32; 3],
    /// Whether the ray goes into the hull here (`dir · normal < 0`) rather than out of it.
    pub entering: bool,
}

impl HullHit {
    /// The undeformed point of the crossing: the barycentric interpolation of the triangle's
    /// undeformed vertices, the start (`D̃⁻¹(p)`) of a non-linear ray.
    pub fn undeformed_point(&self, mesh: &HullMesh) -> Vec3 {
        self.interpolate(&mesh.undeformed, mesh)
    }

    /// The deformed point of the crossing, interpolated like [`HullHit::undeformed_point`]; equals
    /// `origin + t · dir` up to rounding.
    pub fn deformed_point(&self, mesh: &HullMesh) -> Vec3 {
        self.interpolate(&mesh.deformed, mesh)
    }

    fn interpolate(&self, positions: &[Vec3], mesh: &HullMesh) -> Vec3 {
        let tri = mesh.triangles[self.triangle as usize];
        (0..3).fold(Vec3::ZERO, |p, k| {
            p + positions[tri[k] as usize] * self.barycentric[k]
        })
    }
}

/// A stretch of a ray inside the hull, from `start` to `end` (ray parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullInterval {
    /// Where the ray enters. `None` when the ray starts inside the hull: the interval then starts
    /// at t = 0 at the ray origin, which lies on no triangle, so its undeformed point must be found
    /// another way (for example by inverting D at the origin with Newton's method).
    pub entry: Option<HullHit>,
    /// Where the ray leaves. `None` when it is still inside at the caller's `t_max`.
    pub exit: Option<HullHit>,
    /// Ray parameter where the interval starts (the entry's `t`, or 0).
    pub start: f32,
    /// Ray parameter where the interval ends (the exit's `t`, or `t_max`).
    pub end: f32,
}

/// Pairs `hits` (every crossing of the whole ray, sorted by t) into inside intervals clipped to
/// [0, `t_max`], written into `out` (cleared first).
///
/// The hull is the boundary of a solid, so crossings alternate; when the first is an exit, the
/// ray started inside. A crossing that breaks the alternation (only possible for a ray grazing
/// the hull at a rounding-level tie) is skipped.
pub fn intervals_from_hits(hits: &[HullHit], t_max: f32, out: &mut Vec<HullInterval>) {
    out.clear();
    let mut open: Option<(Option<HullHit>, f32)> = match hits.first() {
        Some(first) if !first.entering => Some((None, 0.0)),
        _ => None,
    };
    for hit in hits {
        if hit.t > t_max {
            break;
        }
        match (open, hit.entering) {
            (None, true) => open = Some((Some(*hit), hit.t)),
            (Some((entry, start)), false) => {
                out.push(HullInterval {
                    entry,
                    exit: Some(*hit),
                    start,
                    end: hit.t,
                });
                open = None;
            }
            _ => {}
        }
    }
    if let Some((entry, start)) = open {
        out.push(HullInterval {
            entry,
            exit: None,
            start,
            end: t_max,
        });
    }
}

/// A ray prepared for the watertight test: the axis order and shear that map it to +z.
pub(super) struct ShearedRay {
    origin: Vec3,
    /// Axes: `kz` is the dominant direction axis, `kx`, `ky` the others (winding-preserving).
    k: [usize; 3],
    shear: Vec3,
}

impl ShearedRay {
    /// Prepares `origin + t · dir`; `dir` must be nonzero and finite.
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        let a = dir.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        if dir[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        Self {
            origin,
            k: [kx, ky, kz],
            shear: Vec3::new(dir[kx] / dir[kz], dir[ky] / dir[kz], 1.0 / dir[kz]),
        }
    }

    /// The crossing with triangle `v` in `(0 ≤ t ≤ t_max)`, if any: `(t, barycentric, entering)`.
    ///
    /// Each edge function depends only on its two (transformed) vertices and flips sign exactly
    /// when the edge is used the other way round, so two triangles sharing an edge agree on which
    /// side of it a ray passes. A ray exactly on an edge counts for the triangle on a canonical
    /// side of it (like a rasterizer's top-left rule); one exactly on a silhouette edge counts for
    /// both triangles or neither, an entry and an exit at the same t.
    pub fn intersect(&self, v: [Vec3; 3], t_max: f32) -> Option<(f32, [f32; 3], bool)> {
        let [kx, ky, kz] = self.k;
        let s = self.shear;
        let local = v.map(|p| p - self.origin);
        // Vertices in the sheared frame where the ray runs along +z from the origin.
        let p2 = local.map(|p| Vec2::new(p[kx] - s.x * p[kz], p[ky] - s.y * p[kz]));
        let [a, b, c] = p2;
        let mut e = [
            c.x * b.y - c.y * b.x,
            a.x * c.y - a.y * c.x,
            b.x * a.y - b.y * a.x,
        ];
        if e.contains(&0.0) {
            // Products of f32 are exact in f64, so the signs of these are exact.
            let cross = |p: Vec2, q: Vec2| {
                let (p, q) = (p.as_dvec2(), q.as_dvec2());
                let x = p.x * q.y - p.y * q.x;
                let rounded = x as f32;
                if rounded == 0.0 && x != 0.0 {
                    x.signum() as f32 * f32::MIN_POSITIVE
                } else {
                    rounded
                }
            };
            e = [cross(c, b), cross(a, c), cross(b, a)];
        }
        let negative = e.iter().any(|&x| x < 0.0);
        let positive = e.iter().any(|&x| x > 0.0);
        if negative && positive {
            return None;
        }
        let det = e[0] + e[1] + e[2];
        if det == 0.0 {
            return None;
        }
        // Ties: the edge opposite vertex i joins vertices i + 1 → i + 2 (triangle winding).
        for i in 0..3 {
            if e[i] == 0.0 && !owns_edge(p2[(i + 1) % 3], p2[(i + 2) % 3], det > 0.0) {
                return None;
            }
        }
        let z = local.map(|p| s.z * p[kz]);
        let t = (e[0] * z[0] + e[1] * z[1] + e[2] * z[2]) / det;
        if !(t >= 0.0 && t <= t_max) {
            return None;
        }
        // With outward winding, a triangle seen counter-clockwise along the ray faces it: entry.
        Some((t, e.map(|x| x / det), det > 0.0))
    }
}

/// Whether a triangle owns a ray passing exactly through its edge `from → to`: the triangle on
/// one fixed side of the edge does. `counter_clockwise` is the triangle's winding seen along the
/// ray (the sign of its determinant).
fn owns_edge(from: Vec2, to: Vec2, counter_clockwise: bool) -> bool {
    let d = to - from;
    // The edge's canonical direction; the neighbour uses it the other way round.
    let flipped = d.y < 0.0 || (d.y == 0.0 && d.x < 0.0);
    counter_clockwise != flipped
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Crossings of the ray `origin + t dir` with each of `triangles`.
    fn crossings(origin: Vec3, dir: Vec3, triangles: &[[Vec3; 3]]) -> Vec<bool> {
        let ray = ShearedRay::new(origin, dir);
        triangles
            .iter()
            .filter_map(|&v| ray.intersect(v, f32::INFINITY).map(|h| h.2))
            .collect()
    }

    #[test]
    fn winding_tells_entries_from_exits() {
        // Normal (v1 − v0) × (v2 − v0) = +z.
        let tri = [
            Vec3::new(-1.0, -1.0, 1.0),
            Vec3::new(1.0, -1.0, 1.0),
            Vec3::new(0.0, 1.0, 1.0),
        ];
        let ray = ShearedRay::new(Vec3::new(0.1, 0.0, 0.0), Vec3::Z);
        let (t, b, entering) = ray.intersect(tri, 10.0).expect("the ray hits");
        assert!(
            (t - 1.0).abs() < 1e-6 && !entering,
            "t {t}, entering {entering}"
        );
        let p = tri[0] * b[0] + tri[1] * b[1] + tri[2] * b[2];
        assert!(
            (p - Vec3::new(0.1, 0.0, 1.0)).length() < 1e-6,
            "barycentric point {p}"
        );
        let ray = ShearedRay::new(Vec3::new(0.1, 0.0, 2.0), Vec3::NEG_Z);
        assert!(
            ray.intersect(tri, 10.0).expect("the ray hits").2,
            "going against the normal"
        );
        assert!(ray.intersect(tri, 0.5).is_none(), "beyond t_max");
    }

    #[test]
    fn a_ray_through_a_shared_edge_or_vertex_crosses_once() {
        // A square at z = 1 cut into four triangles around its centre, all facing +z.
        let c = Vec3::new(0.0, 0.0, 1.0);
        let corners =
            [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(x, y)| Vec3::new(x, y, 1.0));
        let fan: Vec<[Vec3; 3]> = (0..4)
            .map(|i| [c, corners[i], corners[(i + 1) % 4]])
            .collect();
        for origin in [
            Vec3::ZERO,                  // the shared centre vertex
            Vec3::new(0.5, 0.5, 0.0),    // a shared diagonal edge
            Vec3::new(-0.25, 0.25, 0.0), // another edge
            Vec3::new(0.3, -0.1, 0.0),   // inside one triangle
        ] {
            for dir in [Vec3::Z, Vec3::NEG_Z] {
                let o = if dir.z > 0.0 {
                    origin
                } else {
                    origin + Vec3::Z * 2.0
                };
                let hits = crossings(o, dir, &fan);
                assert_eq!(hits.len(), 1, "ray from {o} along {dir}: {hits:?}");
            }
        }
    }

    #[test]
    fn a_ray_grazing_a_fold_crosses_zero_or_two_times() {
        // Two triangles sharing the edge x = 0 on the same side of it in projection, wound
        // oppositely: a ridge seen edge-on along z, like a silhouette.
        let a = Vec3::new(0.0, -1.0, 1.0);
        let b = Vec3::new(0.0, 1.0, 1.0);
        let ridge = [
            [a, b, Vec3::new(1.0, 0.0, 0.5)],
            [b, a, Vec3::new(1.0, 0.0, 1.5)],
        ];
        let hits = crossings(Vec3::new(0.0, 0.2, 0.0), Vec3::Z, &ridge);
        assert!(
            hits.is_empty() || (hits.len() == 2 && hits[0] != hits[1]),
            "grazing ray: {hits:?}"
        );
    }

    fn hit(t: f32, entering: bool) -> HullHit {
        HullHit {
            t,
            triangle: 0,
            barycentric: [1.0, 0.0, 0.0],
            entering,
        }
    }

    #[test]
    fn hits_pair_into_intervals() {
        let mut out = Vec::new();
        let hits = [
            hit(1.0, true),
            hit(2.0, false),
            hit(3.0, true),
            hit(4.0, false),
        ];
        intervals_from_hits(&hits, f32::INFINITY, &mut out);
        let spans: Vec<_> = out.iter().map(|i| (i.start, i.end)).collect();
        assert_eq!(spans, [(1.0, 2.0), (3.0, 4.0)]);
        intervals_from_hits(&hits[1..], 3.5, &mut out);
        let spans: Vec<_> = out
            .iter()
            .map(|i| (i.entry.is_some(), i.start, i.end))
            .collect();
        assert_eq!(spans, [(false, 0.0, 2.0), (true, 3.0, 3.5)]);
        intervals_from_hits(&[], 3.5, &mut out);
        assert!(out.is_empty());
    }
}
