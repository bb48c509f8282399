//! Tests of adaptive hull subdivision: identity and huge thresholds split nothing, a twisted bar
//! splits until its error is below the threshold, and the result stays watertight.

use super::*;
use crate::brush::{Brush, Shape};
use crate::deform::{Evaluation, Support, Twist};
use crate::hull::{HullSettings, build_hull};
use crate::ir::compile_brushes;
use crate::validate::FieldPath;

struct Identity;

impl Deform for Identity {
    fn eval(&self, p: Vec3) -> Evaluation {
        Evaluation::identity(p)
    }

    fn support(&self) -> Support {
        Support::Bounded(crate::bounds::Aabb::empty())
    }
}

/// The hull of a 4 × 0.6 × 0.6 box bar along x.
fn bar() -> HullMesh {
    let brushes = vec![Brush::new(Shape::Box {
        half_size: Vec3::new(2.0, 0.3, 0.3),
    })];
    let program = compile_brushes(&brushes, &FieldPath::root()).expect("the bar compiles");
    build_hull(&program, &HullSettings::default()).expect("the bar has a hull")
}

/// A twist of `degrees` over the bar's length of 4, about its axis.
fn twist(degrees: f32) -> Twist {
    Twist {
        id: Default::default(),
        origin: Vec3::ZERO,
        axis: Vec3::X,
        rate: degrees.to_radians() / 4.0,
    }
}

/// A 40° camera 6 units in front of the bar, for an image `height` pixels high.
fn criterion(height: u32, max_error_px: f32, max_level: u32) -> SubdivisionCriterion {
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, 6.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y: 40.0,
    };
    SubdivisionCriterion::for_camera(&camera, height, height, max_error_px, max_level)
}

/// Asserts every directed edge occurs once and its reverse once (closed, consistently wound).
fn assert_watertight(mesh: &HullMesh, name: &str) {
    let mut edges = HashMap::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0u32) += 1;
        }
    }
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
    assert!(
        mesh.deformed_volume() > 0.0,
        "{name}: triangles wind inward"
    );
}

#[test]
fn identity_splits_nothing() {
    let mesh = bar();
    let (out, report) = subdivide(&mesh, &Identity, &criterion(512, 0.01, 4));
    assert_eq!(out.triangles, mesh.triangles);
    assert_eq!(out.undeformed, mesh.undeformed);
    assert_eq!(out.deformed, mesh.undeformed);
    assert_eq!(report.triangles_before, report.triangles_after);
    assert_eq!(report.levels_used, 0);
    assert!(!report.max_level_reached);
    assert_eq!(report.max_error_before, 0.0);
    assert_eq!(report.max_error_after, 0.0);
}

#[test]
fn twisted_bar_splits_below_the_threshold_and_stays_watertight() {
    let mesh = bar();
    // 720° over the bar: strong enough that the default hull is visibly off at 1 px.
    let deform = twist(720.0);
    let criterion = criterion(512, 1.0, 6);
    let (out, report) = subdivide(&mesh, &deform, &criterion);
    println!("{report:#?}");
    assert!(
        report.max_error_px_before > criterion.max_error_px,
        "{report:?}"
    );
    assert!(
        report.triangles_after > report.triangles_before,
        "{report:?}"
    );
    assert!(report.levels_used >= 1, "{report:?}");
    assert!(
        report.max_error_after < report.max_error_before,
        "{report:?}"
    );
    assert!(
        report.max_error_px_after <= criterion.max_error_px || report.max_level_reached,
        "{report:?}"
    );
    assert!(!report.max_level_reached, "{report:?}");
    assert_eq!(out.triangle_count(), report.triangles_after);
    assert_eq!(out.undeformed.len(), out.deformed.len());
    for (x, y) in out.undeformed.iter().zip(&out.deformed) {
        assert!((deform.forward(*x) - *y).length() < 1e-5);
    }
    assert_watertight(&out, "twisted bar");

    // The error map agrees with the report at an edge midpoint and is zero at vertices.
    let max_mid = (0..out.triangle_count())
        .flat_map(|t| {
            [
                [0.5, 0.5, 0.0],
                [0.0, 0.5, 0.5],
                [0.5, 0.0, 0.5],
                [1.0 / 3.0; 3],
            ]
            .map(|b| linearization_error(&out, &deform, t, b))
        })
        .fold(0.0f32, f32::max);
    assert!((max_mid - report.max_error_after).abs() <= 1e-4 * (1.0 + max_mid));
    assert!(linearization_error(&out, &deform, 0, [1.0, 0.0, 0.0]) < 1e-5);
}

#[test]
fn max_level_is_reported_when_reached() {
    let mesh = bar();
    let deform = twist(720.0);
    let (out, report) = subdivide(&mesh, &deform, &criterion(512, 0.01, 1));
    assert_eq!(report.levels_used, 1);
    assert!(report.max_level_reached, "{report:?}");
    assert!(report.max_error_px_after > 0.01);
    assert_watertight(&out, "one level");
}

#[test]
fn a_huge_threshold_splits_nothing() {
    let mesh = bar();
    let deform = twist(720.0);
    let (out, report) = subdivide(&mesh, &deform, &criterion(512, 1e6, 4));
    assert_eq!(out.triangles, mesh.triangles);
    assert_eq!(report.triangles_after, report.triangles_before);
    assert_eq!(report.levels_used, 0);
    assert_eq!(report.max_error_after, report.max_error_before);
    assert!(report.max_error_before > 0.0);
}

/// The numbers for the NLST issue: 180° over the bar, 1 px at 512 pixels high (and a stronger
/// twist and finer threshold for comparison). Run with `--nocapture` to see them.
#[test]
fn report_for_the_twisted_bar() {
    let mesh = bar();
    for (degrees, px) in [(180.0, 1.0), (180.0, 0.1), (720.0, 1.0), (720.0, 0.25)] {
        let (out, report) = subdivide(&mesh, &twist(degrees), &criterion(512, px, 6));
        println!(
            "twist {degrees}° at {px} px: {} → {} triangles, {} levels{}, max error {:.3} px \
             ({:.2e}) → {:.3} px ({:.2e})",
            report.triangles_before,
            report.triangles_after,
            report.levels_used,
            if report.max_level_reached {
                " (max level reached)"
            } else {
                ""
            },
            report.max_error_px_before,
            report.max_error_before,
            report.max_error_px_after,
            report.max_error_after,
        );
        assert_watertight(&out, "report");
        assert!(report.max_error_px_after <= px || report.max_level_reached);
    }
}
