//! `sinew render --depth` against closed-form ray intersections for a sphere and a rotated box.
//!
//! Tolerance (loose, from before hit refinement; `default_accuracy.rs` holds the tracer to the
//! strict bar): the tracer's hit lies within ε = hit_threshold · pixel_angle · t of the surface,
//! which along a ray meeting the surface at angle θ to its normal is at most ε / cos θ in depth. Pixels whose ray grazes (cos θ < 0.05) are skipped,
//! and a hit/miss disagreement is allowed only on the silhouette (one of the 8 neighbours has the
//! other closed-form answer): a ray that passes within ε (half a pixel footprint) of the surface
//! counts as a hit.

use glam::{Mat3, Vec3};
use sinew_core::camera::Camera;
use sinew_core::image::parse_pfm;

const SIZE: u32 = 64;

fn render_depth(scene_text: &str, name: &str) -> Vec<f32> {
    let dir = std::env::temp_dir().join(format!("sinew-depth-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("scene.ron");
    std::fs::write(&scene, scene_text).unwrap();
    let pfm = dir.join("depth.pfm");
    let size = SIZE.to_string();
    sinew_editor::run([
        "sinew".as_ref(),
        "render".as_ref(),
        scene.as_os_str(),
        "--out".as_ref(),
        dir.join("img.png").as_os_str(),
        "--width".as_ref(),
        size.as_ref(),
        "--height".as_ref(),
        size.as_ref(),
        "--depth".as_ref(),
        pfm.as_os_str(),
    ] as [&std::ffi::OsStr; 11])
    .unwrap();
    let (w, h, depth) = parse_pfm(&std::fs::read(&pfm).unwrap()).expect("a valid PFM");
    assert_eq!((w, h), (SIZE, SIZE));
    std::fs::remove_dir_all(&dir).unwrap();
    depth
}

/// Closed-form hit distance and unit normal, or `None` for a miss.
type Oracle<'a> = dyn Fn(Vec3, Vec3) -> Option<(f32, Vec3)> + 'a;

fn check(depth: &[f32], camera: &Camera, hit_threshold: f32, oracle: &Oracle<'_>) {
    let rays = camera.rays(SIZE, SIZE);
    let truth: Vec<Option<(f32, Vec3)>> = (0..SIZE * SIZE)
        .map(|k| oracle(rays.origin(), rays.direction(k % SIZE, k / SIZE)))
        .collect();
    let mut worst = 0.0f32;
    let mut hits = 0;
    for j in 0..SIZE {
        for i in 0..SIZE {
            let k = (j * SIZE + i) as usize;
            let got = depth[k];
            let dir = rays.direction(i, j);
            match truth[k] {
                Some((t, n)) => {
                    let cos = dir.dot(n).abs();
                    if got.is_finite() && cos >= 0.05 {
                        let eps = hit_threshold * rays.pixel_angle() * t;
                        let err = (got - t).abs() / (eps / cos + 1e-5);
                        worst = worst.max(err);
                        hits += 1;
                    }
                    if !got.is_finite() || cos < 0.05 {
                        assert!(
                            on_silhouette(&truth, i, j),
                            "pixel ({i}, {j}) should hit at {t}"
                        );
                    }
                }
                None => assert!(
                    !got.is_finite() || on_silhouette(&truth, i, j),
                    "pixel ({i}, {j}) should miss, got depth {got}"
                ),
            }
        }
    }
    assert!(hits > 200, "too few hits to judge: {hits}");
    assert!(
        worst <= 1.0,
        "depth error up to {worst:.3} of the tolerance"
    );
}

fn on_silhouette(truth: &[Option<(f32, Vec3)>], i: u32, j: u32) -> bool {
    let here = truth[(j * SIZE + i) as usize].is_some();
    (-1i32..=1)
        .flat_map(|dy| (-1i32..=1).map(move |dx| (i as i32 + dx, j as i32 + dy)))
        .filter(|&(x, y)| x >= 0 && y >= 0 && x < SIZE as i32 && y < SIZE as i32)
        .any(|(x, y)| truth[(y as u32 * SIZE + x as u32) as usize].is_some() != here)
}

#[test]
fn sphere_depth_matches_closed_form() {
    let camera = Camera {
        eye: Vec3::new(0.5, 1.0, 4.0),
        target: Vec3::new(0.2, 0.0, 0.0),
        up: Vec3::Y,
        fov_y: 40.0,
    };
    let (center, radius) = (Vec3::new(0.2, 0.1, -0.3), 1.1);
    let text = format!(
        "Scene(version: 1, camera: Camera(eye: (0.5, 1.0, 4.0), target: (0.2, 0.0, 0.0), fov_y: 40.0), \
         render: RenderSettings(hit_threshold: 0.5), \
         brushes: [Brush(shape: Sphere(radius: {radius}), transform: Transform(translation: (0.2, 0.1, -0.3)))])"
    );
    let depth = render_depth(&text, "sphere");
    check(&depth, &camera, 0.5, &move |o, d| {
        let oc = o - center;
        let b = oc.dot(d);
        let c = oc.length_squared() - radius * radius;
        let disc = b * b - c;
        (disc >= 0.0).then(|| {
            let t = -b - disc.sqrt();
            (t, (o + d * t - center).normalize())
        })
    });
}

#[test]
fn rotated_box_depth_matches_closed_form() {
    let camera = Camera {
        eye: Vec3::new(2.0, 1.5, 3.5),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y: 45.0,
    };
    let half = Vec3::new(0.8, 0.5, 0.6);
    let text = "Scene(version: 1, camera: Camera(eye: (2.0, 1.5, 3.5), target: (0.0, 0.0, 0.0), fov_y: 45.0), \
         brushes: [Brush(shape: Box(half_size: (0.8, 0.5, 0.6)), transform: Transform(rotation: (20.0, 35.0, -10.0)))])";
    let depth = render_depth(text, "box");
    // The same rotation the scene file asks for: extrinsic x, then y, then z, in degrees.
    let r = Mat3::from_rotation_z((-10.0f32).to_radians())
        * Mat3::from_rotation_y(35.0f32.to_radians())
        * Mat3::from_rotation_x(20.0f32.to_radians());
    check(&depth, &camera, 0.5, &move |o, d| {
        // Slab test in the box frame.
        let (lo, ld) = (r.transpose() * o, r.transpose() * d);
        let t0 = (-half - lo) / ld;
        let t1 = (half - lo) / ld;
        let near = t0.min(t1);
        let far = t0.max(t1);
        let t_in = near.max_element();
        (t_in <= far.min_element() && t_in > 0.0).then(|| {
            let axis = if near.x == t_in {
                0
            } else if near.y == t_in {
                1
            } else {
                2
            };
            let mut n = Vec3::ZERO;
            n[axis] = -ld[axis].signum();
            (t_in, r * n)
        })
    });
}
