//! Tests across the hull module: enclosure of the true surface, watertightness, ray intervals
//! against analytic shapes, and start points on a deformed hull.

use super::*;
use crate::brush::{Brush, CsgOp, Shape, Transform};
use crate::deform::{Evaluation, Support};
use crate::ir::{Program, compile_brushes};
use crate::scene::Scene;
use crate::validate::FieldPath;
use glam::{Mat3, Vec3};
use std::collections::HashMap;

fn compile(brushes: &[Brush]) -> Program {
    compile_brushes(brushes, &FieldPath::root()).expect("test brushes compile")
}

fn sphere(radius: f32) -> Program {
    compile(&[Brush::new(Shape::Sphere { radius })])
}

fn rotated_box() -> Program {
    let mut brush = Brush::new(Shape::Box {
        half_size: Vec3::new(0.8, 0.4, 0.3),
    });
    brush.transform = Transform {
        translation: Vec3::new(0.2, -0.1, 0.3),
        rotation: Vec3::new(30.0, 45.0, 10.0),
        scale: 1.0,
    };
    compile(&[brush])
}

fn capsules() -> Program {
    let capsule = |a: Vec3, b: Vec3, radius: f32| Brush::new(Shape::Capsule { a, b, radius });
    compile(&[
        capsule(Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), 0.25),
        capsule(Vec3::new(0.0, -0.2, 0.0), Vec3::new(0.3, 1.2, 0.2), 0.2).joined(CsgOp::Union, 0.3),
        capsule(Vec3::new(0.8, 0.0, 0.0), Vec3::new(1.0, 0.0, 1.0), 0.15).joined(CsgOp::Union, 0.2),
    ])
}

fn torus() -> Program {
    compile(&[Brush::new(Shape::Torus {
        major_radius: 1.0,
        minor_radius: 0.25,
    })])
}

fn default_scene() -> Program {
    Scene::default_scene()
        .compile()
        .expect("the default scene compiles")
}

fn hull(program: &Program, resolution: u32) -> HullMesh {
    let settings = HullSettings {
        resolution,
        ..HullSettings::default()
    };
    build_hull(program, &settings).expect("bounded test shapes have hulls")
}

/// A small deterministic generator (xorshift), so failures reproduce.
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }

    fn in_box(&mut self, min: Vec3, max: Vec3) -> Vec3 {
        min + (max - min) * Vec3::new(self.next(), self.next(), self.next())
    }

    fn direction(&mut self) -> Vec3 {
        loop {
            let v = self.in_box(Vec3::NEG_ONE, Vec3::ONE);
            if v.length_squared() > 0.01 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

/// Points with |S| < 1e-4, found by Newton projection along the gradient from random points in
/// the bounds; seeds that do not converge in 64 steps are dropped.
pub(crate) fn surface_points(program: &Program, count: usize, rng: &mut Rng) -> Vec<Vec3> {
    let mut eval = program.evaluator::<4>();
    let mut single = program.evaluator::<1>();
    let (min, max) = (program.bounds.min, program.bounds.max);
    let h = 1e-3 * program.bounds.size().max_element();
    let mut points = Vec::new();
    for _ in 0..count * 4 {
        let mut p = rng.in_box(min, max);
        for _ in 0..64 {
            let s = single.distance(p);
            if s.abs() < 1e-4 {
                points.push(p);
                break;
            }
            let g = eval.gradient(p, h);
            if g.length_squared() < 1e-8 {
                break;
            }
            p -= g * (s / g.length_squared());
        }
        if points.len() == count {
            break;
        }
    }
    points
}

#[test]
fn hull_contains_points_of_the_true_surface() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut hits = Vec::new();
    let cases = [
        ("sphere", sphere(1.0), 16),
        ("rotated box", rotated_box(), 16),
        ("smooth capsules", capsules(), 24),
        ("torus", torus(), 16),
        ("default scene", default_scene(), 32),
    ];
    for (name, program, resolution) in cases {
        let mesh = hull(&program, resolution);
        let bvh = HullBvh::build(&mesh);
        let points = surface_points(&program, 300, &mut rng);
        assert!(
            points.len() >= 200,
            "{name}: only {} surface points found",
            points.len()
        );
        for p in points {
            assert!(
                bvh.contains(p, &mut hits),
                "{name}: surface point {p} is outside its hull"
            );
            // A closed surface is crossed an odd number of times by any ray from inside.
            let dir = rng.direction();
            bvh.intersect_all(p, dir, f32::INFINITY, &mut hits);
            assert!(
                hits.len() % 2 == 1 && !hits[0].entering,
                "{name}: ray from surface point {p} along {dir} crosses the hull {} times",
                hits.len()
            );
        }
    }
}

/// Every directed edge (a, b) of the mesh, with how often it occurs.
fn directed_edges(mesh: &HullMesh) -> HashMap<(u32, u32), u32> {
    let mut edges = HashMap::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    edges
}

#[test]
fn hulls_are_watertight_and_outward() {
    for (name, program) in [
        ("sphere", sphere(1.0)),
        ("capsules", capsules()),
        ("torus", torus()),
        ("default scene", default_scene()),
    ] {
        let mesh = hull(&program, 24);
        assert!(!mesh.is_empty(), "{name}: empty hull");
        let edges = directed_edges(&mesh);
        for (&(a, b), &n) in &edges {
            assert_eq!(
                n, 1,
                "{name}: edge {a} → {b} is used {n} times in one direction"
            );
            assert_eq!(
                edges.get(&(b, a)),
                Some(&1),
                "{name}: edge {a} → {b} has no opposite neighbour"
            );
        }
        // Euler characteristic V − E + F is even for closed orientable surfaces.
        let (v, e, f) = (mesh.vertex_count(), edges.len() / 2, mesh.triangle_count());
        assert_eq!(
            (v + f - e) % 2,
            0,
            "{name}: V − E + F = {v} − {e} + {f} is odd"
        );
        assert!(
            mesh.deformed_volume() > 0.0,
            "{name}: triangles wind inward"
        );
    }
}

#[test]
fn sphere_hull_is_the_offset_sphere_within_a_cell() {
    let r = 1.0;
    let mesh = hull(&sphere(r), 16);
    // δ = L h √3 (1 + margin) with L = 1 and h = 2r / 16.
    let h = 2.0 * r / 16.0;
    assert!(
        (mesh.cell_size - h).abs() < 1e-6,
        "cell size {}",
        mesh.cell_size
    );
    assert!(
        mesh.offset > h * 3f32.sqrt(),
        "offset {} not above the cell diagonal",
        mesh.offset
    );
    let big_r = r + mesh.offset;
    // Volume of the offset ball, within the shell of one cell's thickness.
    let volume = mesh.deformed_volume();
    let ball = |radius: f32| 4.0 / 3.0 * std::f32::consts::PI * radius.powi(3);
    assert!(
        volume > ball(big_r - h) && volume < ball(big_r + h),
        "hull volume {volume}, ball of radius {big_r} has {}",
        ball(big_r)
    );
    let bvh = HullBvh::build(&mesh);
    let (mut hits, mut intervals) = (Vec::new(), Vec::new());
    let mut rng = Rng(7);
    for _ in 0..200 {
        let dir = rng.direction();
        // Aim at a point within half the hull radius of the centre, from 5 units away.
        let target = rng.in_box(Vec3::NEG_ONE, Vec3::ONE) * (0.5 * big_r / 3f32.sqrt());
        let origin = target - dir * 5.0;
        bvh.intervals(origin, dir, f32::INFINITY, &mut hits, &mut intervals);
        // Analytic: |origin + t dir| = R at t = b ∓ √(b² − |origin|² + R²), b = −origin · dir.
        let b = -origin.dot(dir);
        let root = (b * b - origin.length_squared() + big_r * big_r).sqrt();
        assert_eq!(intervals.len(), 1, "ray {origin} + t {dir}: {intervals:?}");
        let interval = intervals[0];
        assert!(interval.entry.is_some() && interval.exit.is_some());
        // The hull's vertices lie on the offset sphere up to interpolation error, and its flat
        // triangles cut inside it by at most a cell: allow one cell either way.
        assert!(
            (interval.start - (b - root)).abs() < h && (interval.end - (b + root)).abs() < h,
            "ray {origin} + t {dir}: hull [{}, {}], offset sphere [{}, {}]",
            interval.start,
            interval.end,
            b - root,
            b + root
        );
    }
}

#[test]
fn ray_through_a_torus_gets_two_intervals() {
    let mesh = hull(&torus(), 32);
    let bvh = HullBvh::build(&mesh);
    let (mut hits, mut intervals) = (Vec::new(), Vec::new());
    bvh.intervals(
        Vec3::new(-3.0, 0.0, 0.01),
        Vec3::X,
        f32::INFINITY,
        &mut hits,
        &mut intervals,
    );
    assert_eq!(intervals.len(), 2, "{intervals:?}");
    // The offset tube has radius 0.25 + δ around the circle of radius 1 (x = ±1 at t = 2, 4).
    let tube = 0.25 + mesh.offset;
    let expected = [(2.0 - tube, 2.0 + tube), (4.0 - tube, 4.0 + tube)];
    for (interval, (start, end)) in intervals.iter().zip(expected) {
        assert!(
            (interval.start - start).abs() < mesh.cell_size
                && (interval.end - end).abs() < mesh.cell_size,
            "interval [{}, {}], expected about [{start}, {end}]",
            interval.start,
            interval.end
        );
    }
}

#[test]
fn ray_starting_inside_has_an_interval_without_entry() {
    let mesh = hull(&torus(), 32);
    let bvh = HullBvh::build(&mesh);
    let (mut hits, mut intervals) = (Vec::new(), Vec::new());
    // From inside the tube at x = 1, out through the hole and the far side of the tube.
    bvh.intervals(
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::NEG_X,
        f32::INFINITY,
        &mut hits,
        &mut intervals,
    );
    assert_eq!(intervals.len(), 2, "{intervals:?}");
    assert!(intervals[0].entry.is_none() && intervals[0].start == 0.0);
    assert!(intervals[1].entry.is_some() && intervals[1].exit.is_some());
    // Clipped before the second interval: only the first remains; clipped inside it: no exit.
    bvh.intervals(
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::NEG_X,
        1.0,
        &mut hits,
        &mut intervals,
    );
    assert_eq!(intervals.len(), 1, "{intervals:?}");
    bvh.intervals(
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::NEG_X,
        0.1,
        &mut hits,
        &mut intervals,
    );
    assert_eq!(intervals.len(), 1, "{intervals:?}");
    assert!(intervals[0].exit.is_none() && intervals[0].end == 0.1);
}

/// An affine map, under which barycentric interpolation is exact.
struct Affine(Mat3, Vec3);

impl crate::deform::Deform for Affine {
    fn eval(&self, p: Vec3) -> Evaluation {
        Evaluation {
            position: self.0 * p + self.1,
            jacobian: self.0,
        }
    }

    fn support(&self) -> Support {
        Support::Everywhere
    }
}

#[test]
fn undeformed_point_of_a_hit_maps_to_the_hit() {
    let mut mesh = hull(&capsules(), 24);
    let shear = Mat3::from_cols(
        Vec3::new(1.2, 0.1, 0.0),
        Vec3::new(0.3, 0.9, 0.0),
        Vec3::new(0.0, 0.2, 1.1),
    );
    let cases = [
        ("identity", Affine(Mat3::IDENTITY, Vec3::ZERO)),
        ("affine", Affine(shear, Vec3::new(0.5, -1.0, 2.0))),
    ];
    let mut rng = Rng(11);
    let (mut hits, mut checked) = (Vec::new(), 0);
    for (name, map) in cases {
        mesh.deform(&map);
        for (x, y) in mesh.undeformed.iter().zip(&mesh.deformed) {
            assert_eq!(*y, map.0 * *x + map.1, "{name}: vertex not moved by D");
        }
        let bvh = HullBvh::build(&mesh);
        let center = map.0 * program_center(&capsules()) + map.1;
        for _ in 0..100 {
            let dir = rng.direction();
            let origin = center - dir * 4.0 + rng.in_box(Vec3::NEG_ONE, Vec3::ONE) * 0.3;
            bvh.intersect_all(origin, dir, f32::INFINITY, &mut hits);
            for hit in &hits {
                let p = origin + dir * hit.t;
                let x = hit.undeformed_point(&mesh);
                assert!(
                    (map.0 * x + map.1 - p).length() < 1e-4,
                    "{name}: D(undeformed point {x}) is not the hit {p}"
                );
                assert!((hit.deformed_point(&mesh) - p).length() < 1e-4);
                checked += 1;
            }
        }
    }
    assert!(checked > 100, "only {checked} hits checked");
    mesh.reset_deformation();
    assert_eq!(mesh.deformed, mesh.undeformed);
}

fn program_center(program: &Program) -> Vec3 {
    program.bounds.center()
}

#[test]
fn unbounded_and_bad_settings_are_rejected() {
    let plane = compile(&[Brush::new(Shape::Plane)]);
    let err = build_hull(&plane, &HullSettings::default()).expect_err("a plane has no hull");
    assert!(matches!(err, HullError::Unbounded { .. }), "{err:?}");
    assert!(err.to_string().contains("Plane"), "message: {err}");
    for resolution in [0, MAX_HULL_RESOLUTION + 1] {
        let settings = HullSettings {
            resolution,
            ..HullSettings::default()
        };
        assert_eq!(
            build_hull(&sphere(1.0), &settings),
            Err(HullError::Resolution(resolution))
        );
    }
    let settings = HullSettings {
        margin: f32::NAN,
        ..HullSettings::default()
    };
    assert!(matches!(
        build_hull(&sphere(1.0), &settings),
        Err(HullError::Margin(_))
    ));
}
