//! Marching tetrahedra on the Kuhn (Freudenthal) split of each grid cube into six tetrahedra.
//!
//! The extracted surface is exactly the zero set of the piecewise-linear interpolant of the grid
//! values over the tetrahedra, so it bounds the solid {interpolant < 0}. The split is the same in
//! every cube (each face is cut along the diagonal through its lowest corner), so neighbouring
//! cubes agree on every shared face and the surface is closed with no table ambiguities.

use super::grid::Grid;
use glam::{UVec3, Vec3};
use std::collections::HashMap;

/// Corner `c` of a cube as an offset: bit 0 is x, bit 1 is y, bit 2 is z.
fn corner_offset(c: u8) -> UVec3 {
    UVec3::new((c & 1) as u32, ((c >> 1) & 1) as u32, ((c >> 2) & 1) as u32)
}

/// The six Kuhn tetrahedra of the unit cube, one per order of the axes (corner 0 → one axis →
/// two axes → corner 7), each listed with positive orientation (checked by a test).
pub(super) const KUHN_TETS: [[u8; 4]; 6] = [
    [0, 1, 3, 7], // x, y, z
    [0, 1, 7, 5], // x, z, y (odd order: last two swapped)
    [0, 2, 7, 3], // y, x, z (odd)
    [0, 2, 6, 7], // y, z, x
    [0, 4, 5, 7], // z, x, y
    [0, 4, 7, 6], // z, y, x (odd)
];

/// Vertices and outward-wound triangles of the surface {value = 0} of `grid`, where negative
/// values are inside.
///
/// Values must be nonzero: the caller pushes them away from zero so no surface vertex lands on a
/// grid vertex, which would make triangles degenerate. `None` as soon as the surface has more
/// than `max_triangles` triangles: extraction stops there, so the memory it took stays bounded.
pub(super) fn extract(grid: &Grid, max_triangles: usize) -> Option<(Vec<Vec3>, Vec<[u32; 3]>)> {
    let mut out = Extractor {
        grid,
        vertices: Vec::new(),
        triangles: Vec::new(),
        edge_vertex: HashMap::new(),
    };
    let cells = grid.dims - 1;
    for z in 0..cells.z {
        for y in 0..cells.y {
            for x in 0..cells.x {
                out.cube(UVec3::new(x, y, z));
            }
            // A cube adds at most 12 triangles, so checking once a row passes the cap by at
            // most a row's worth.
            if out.triangles.len() > max_triangles {
                return None;
            }
        }
    }
    Some((out.vertices, out.triangles))
}

struct Extractor<'a> {
    grid: &'a Grid,
    vertices: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    /// Surface vertex on each crossed lattice edge, keyed by (lower vertex index, offset bits).
    edge_vertex: HashMap<u64, u32>,
}

impl Extractor<'_> {
    fn cube(&mut self, base: UVec3) {
        let corners: [UVec3; 8] = std::array::from_fn(|c| base + corner_offset(c as u8));
        let inside: [bool; 8] = corners.map(|v| self.grid.value(v) < 0.0);
        if inside.iter().all(|&b| b) || inside.iter().all(|&b| !b) {
            return;
        }
        for tet in KUHN_TETS {
            self.tetrahedron(
                tet.map(|c| corners[c as usize]),
                tet.map(|c| inside[c as usize]),
            );
        }
    }

    /// Emits the surface inside one positively oriented tetrahedron.
    fn tetrahedron(&mut self, v: [UVec3; 4], inside: [bool; 4]) {
        let n_inside = inside.iter().filter(|&&b| b).count();
        if n_inside == 0 || n_inside == 4 {
            return;
        }
        // Reorder so the lone vertex (or the inside pair) comes first, keeping the orientation
        // positive: an odd reordering is made even by swapping the last two, which lie on the
        // same side.
        let lone_inside = n_inside != 3;
        let mut order = [0usize; 4];
        let mut n = 0;
        for pass_inside in [lone_inside, !lone_inside] {
            for (i, &b) in inside.iter().enumerate() {
                if b == pass_inside {
                    order[n] = i;
                    n += 1;
                }
            }
        }
        if is_odd(order) {
            order.swap(2, 3);
        }
        let [a, b, c, d] = order.map(|i| v[i]);
        match n_inside {
            // Facing away from the lone inside vertex `a`, i.e. outward.
            1 => {
                let t = [self.edge(a, b), self.edge(a, c), self.edge(a, d)];
                self.triangles.push(t);
            }
            // Facing away from the lone outside vertex `a` would face inward: reverse.
            3 => {
                let t = [self.edge(a, b), self.edge(a, d), self.edge(a, c)];
                self.triangles.push(t);
            }
            // Inside pair (a, b), outside pair (c, d): the planar quad ac → ad → bd → bc.
            _ => {
                let (ac, ad, bd, bc) = (
                    self.edge(a, c),
                    self.edge(a, d),
                    self.edge(b, d),
                    self.edge(b, c),
                );
                self.triangles.push([ac, ad, bd]);
                self.triangles.push([ac, bd, bc]);
            }
        }
    }

    /// The surface vertex on the lattice edge from `p` to `q` (one inside, one outside), made
    /// once and shared by every tetrahedron around the edge.
    fn edge(&mut self, p: UVec3, q: UVec3) -> u32 {
        // Kuhn edges join comparable vertices: one is below the other on every axis.
        let (lo, hi) = if p.cmple(q).all() { (p, q) } else { (q, p) };
        let d = hi - lo;
        let key = ((self.grid.index(lo) as u64) << 3) | (d.x | d.y << 1 | d.z << 2) as u64;
        if let Some(&i) = self.edge_vertex.get(&key) {
            return i;
        }
        let (f_lo, f_hi) = (self.grid.value(lo), self.grid.value(hi));
        let (x_lo, x_hi) = (self.grid.point(lo), self.grid.point(hi));
        // Where the linear interpolant along the edge is zero; the values have opposite signs.
        let s = f_lo / (f_lo - f_hi);
        let i = self.vertices.len() as u32;
        self.vertices.push(x_lo + (x_hi - x_lo) * s);
        self.edge_vertex.insert(key, i);
        i
    }
}

/// Whether a permutation of 0..4 is odd (an odd number of inversions).
fn is_odd(order: [usize; 4]) -> bool {
    let mut inversions = 0;
    for i in 0..4 {
        for j in i + 1..4 {
            inversions += usize::from(order[i] > order[j]);
        }
    }
    inversions % 2 == 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kuhn_tetrahedra_are_positive_and_fill_the_cube() {
        let mut volume = 0.0;
        for tet in KUHN_TETS {
            let [a, b, c, d] = tet.map(|c| corner_offset(c).as_vec3());
            let det = (b - a).dot((c - a).cross(d - a));
            assert!(det > 0.0, "tetrahedron {tet:?} has orientation {det}");
            volume += det / 6.0;
        }
        assert!(
            (volume - 1.0).abs() < 1e-6,
            "the six tetrahedra fill {volume}, not 1"
        );
    }

    #[test]
    fn permutation_parity() {
        assert!(!is_odd([0, 1, 2, 3]));
        assert!(is_odd([1, 0, 2, 3]));
        assert!(!is_odd([2, 3, 0, 1]));
        assert!(!is_odd([1, 2, 0, 3]));
    }
}
