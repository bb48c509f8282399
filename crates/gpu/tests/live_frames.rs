//! The long-lived GPU renderer: frames reuse its buffers, a recorded frame paints into a
//! caller's render pass exactly what the readback returns, and a lost device is a typed error.

use glam::Vec3;
use sinew_core::deform::{Deformer, Twist};
use sinew_core::live::{CompiledScene, HullStages, Viewport};
use sinew_core::scene::Scene;
use sinew_core::trace::method::{CurveOptions, Method};
use sinew_core::trace::nlst::NlstSettings;
use sinew_gpu::{GpuContext, GpuError, GpuRenderer, wgpu};
use std::sync::{Mutex, MutexGuard, OnceLock};

/// One context and renderer for the tests that share them, and a lock so their frames (and the
/// allocation counts they read) do not interleave.
fn shared() -> (&'static GpuRenderer<'static>, MutexGuard<'static, ()>) {
    static CONTEXT: OnceLock<GpuContext> = OnceLock::new();
    static RENDERER: OnceLock<GpuRenderer<'static>> = OnceLock::new();
    static LOCK: Mutex<()> = Mutex::new(());
    let guard = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let context = CONTEXT.get_or_init(|| GpuContext::new().unwrap_or_else(|e| panic!("{e}")));
    let renderer =
        RENDERER.get_or_init(|| GpuRenderer::new(context).unwrap_or_else(|e| panic!("{e}")));
    (renderer, guard)
}

/// The default creature twisted about its long axis, at `size`².
fn twisted(size: u32) -> Scene {
    let mut scene = Scene::default_scene();
    scene.deformers = vec![Deformer::Twist(Twist {
        id: Default::default(),
        origin: Vec3::new(0.0, 0.8, 0.0),
        axis: Vec3::X,
        rate: 0.3,
    })];
    scene.render.width = size;
    scene.render.height = size;
    scene
}

fn nlst() -> Method {
    Method::Nlst(NlstSettings::default())
}

#[test]
fn parameter_changes_and_orbits_allocate_nothing() {
    let (renderer, _lock) = shared();
    let mut scene = twisted(24);
    let mut live = CompiledScene::new(&scene, &[]).unwrap();
    let mut view = Viewport::of_scene(&scene, nlst());
    let mut hulls = HullStages::new(CurveOptions::default());
    renderer.render_view(&live, &mut hulls, &view).unwrap();
    let first = renderer.allocations();
    assert!(first > 0, "the first frame allocates its buffers");
    for step in 0..4 {
        let Deformer::Twist(twist) = &mut scene.deformers[0] else {
            unreachable!()
        };
        twist.rate += 0.01;
        scene.brushes[1].transform.translation.y -= 0.005;
        live.update(&scene, &[]).unwrap();
        view.camera.eye += Vec3::new(0.05, 0.0, 0.0);
        renderer.render_view(&live, &mut hulls, &view).unwrap();
        assert_eq!(renderer.allocations(), first, "step {step} allocated");
    }
    // A larger frame grows what it must.
    let big = Viewport {
        width: 48,
        height: 48,
        ..view
    };
    renderer.render_view(&live, &mut hulls, &big).unwrap();
    assert!(
        renderer.allocations() > first,
        "a 4× frame needs larger pixel buffers"
    );
}

/// Records a frame into our own encoder, paints it into a `format` texture the size of the
/// frame, and reads the texture back as RGBA bytes.
fn painted(
    renderer: &GpuRenderer<'_>,
    context_of: &GpuContext,
    view: &Viewport,
    live: &CompiledScene,
    hulls: &mut HullStages,
    format: wgpu::TextureFormat,
) -> Vec<u8> {
    let device = &context_of.device;
    let (w, h) = (view.width, view.height);
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("test target"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let target_view = target.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    renderer
        .record_view(live, hulls, view, &mut encoder)
        .unwrap();
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("test paint"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::RED),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        renderer.draw_recorded(&mut pass, format).unwrap();
    }
    let row = (4 * w).div_ceil(256) * 256;
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test readback"),
        size: u64::from(row * h),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        target.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: None,
            },
        },
        target.size(),
    );
    context_of.queue.submit([encoder.finish()]);
    readback.map_async(wgpu::MapMode::Read, .., |r| r.unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let data = readback.get_mapped_range(..).unwrap();
    (0..h as usize)
        .flat_map(|y| data[y * row as usize..][..4 * w as usize].to_vec())
        .collect()
}

#[test]
fn a_recorded_frame_paints_what_the_readback_returns() {
    let (renderer, _lock) = shared();
    let context = renderer.context();
    let scene = twisted(40);
    let live = CompiledScene::new(&scene, &[]).unwrap();
    let view = Viewport {
        width: 40,
        height: 32,
        ..Viewport::of_scene(&scene, nlst())
    };
    let mut hulls = HullStages::new(CurveOptions::default());
    let read = renderer.render_view(&live, &mut hulls, &view).unwrap();
    let expected = read.render.to_srgb8();
    assert!(
        read.render.depth.iter().any(|d| d.is_finite()),
        "the creature is in view"
    );
    for format in [
        wgpu::TextureFormat::Rgba8UnormSrgb,
        wgpu::TextureFormat::Rgba8Unorm,
    ] {
        let rgba = painted(renderer, context, &view, &live, &mut hulls, format);
        let mut worst = 0;
        for (k, rgb) in expected.chunks(3).enumerate() {
            for c in 0..3 {
                worst = worst.max(rgb[c].abs_diff(rgba[4 * k + c]));
            }
            assert_eq!(rgba[4 * k + 3], 255, "{format:?}: pixel {k} not painted");
        }
        // One level of 8-bit rounding: the hardware (or the shader) encodes sRGB in f32 and
        // rounds on its own; the CPU rounds half up.
        assert!(
            worst <= 1,
            "{format:?}: painted colours differ from the readback by {worst}"
        );
    }
}

#[test]
fn frames_on_a_lost_device_fail_with_device_lost() {
    // Its own context: destroying the shared one would end the other tests.
    let context = GpuContext::new().unwrap_or_else(|e| panic!("{e}"));
    let renderer = GpuRenderer::new(&context).unwrap_or_else(|e| panic!("{e}"));
    let scene = twisted(16);
    let compiled = CompiledScene::new(&scene, &[]).unwrap();
    let view = Viewport::of_scene(&scene, Method::Undeformed);
    let mut hulls = HullStages::new(CurveOptions::default());
    renderer
        .render_view(&compiled, &mut hulls, &view)
        .expect("a frame on a live device");
    assert!(context.check_alive().is_ok());
    context.device.destroy();
    let error = renderer
        .render_view(&compiled, &mut hulls, &view)
        .expect_err("a frame on a destroyed device");
    assert!(matches!(error, GpuError::DeviceLost(_)), "{error:?}");
    let message = error.to_string();
    assert!(
        message.contains("Destroyed") && message.contains("--backend cpu"),
        "{message}"
    );
}

/// Largest distance between the GPU's deformed hull vertices and the CPU's `HullMesh::deform`
/// of the same undeformed hull, relative to `1 + |x|`.
fn hull_deformation_error(
    renderer: &GpuRenderer<'_>,
    hulls: &mut HullStages,
    live: &CompiledScene,
) -> f32 {
    let undeformed = hulls
        .undeformed_curved_cancellable(live, &|| false)
        .unwrap();
    let mut cpu = (*undeformed).clone();
    cpu.deform(&live.stack);
    let gpu = renderer.hull_vertices().unwrap();
    assert_eq!(
        gpu.len(),
        cpu.deformed.len(),
        "one GPU vertex per hull vertex"
    );
    gpu.iter()
        .zip(cpu.deformed.iter().zip(&cpu.undeformed))
        .map(|((gd, gu), (cd, cu))| {
            assert_eq!(gu, cu, "the undeformed positions are uploaded as they are");
            (*gd - *cd).length() / (1.0 + cd.length())
        })
        .fold(0.0, f32::max)
}

/// The tolerance of `deform_parity.rs` (f32 evaluation of the same formulas on both sides;
/// justified there): a wrong layer, parameter or formula moves vertices by 1e-2 or more.
const DEFORM_TOLERANCE: f32 = 1e-4;

#[test]
fn the_gpu_deforms_the_hull_the_cpu_builds_once_and_matches_the_cpu() {
    let (renderer, _lock) = shared();
    let mut scene = twisted(24);
    let mut live = CompiledScene::new(&scene, &[]).unwrap();
    let mut view = Viewport::of_scene(&scene, nlst());
    let mut hulls = HullStages::new(CurveOptions::default());
    let passes = renderer.hull_deformations();
    renderer.render_view(&live, &mut hulls, &view).unwrap();
    assert_eq!(
        renderer.hull_deformations(),
        passes + 1,
        "the first frame deforms"
    );
    assert_eq!(hulls.builds().undeformed, 1);
    assert_eq!(hulls.builds().deformed, 0, "the CPU deformed no hull");
    let error = hull_deformation_error(renderer, &mut hulls, &live);
    assert!(error <= DEFORM_TOLERANCE, "first frame: error {error}");

    // An orbit deforms nothing again.
    view.camera.eye += Vec3::new(0.3, 0.1, 0.0);
    renderer.render_view(&live, &mut hulls, &view).unwrap();
    assert_eq!(
        renderer.hull_deformations(),
        passes + 1,
        "an orbit deformed"
    );

    // A deformer edit deforms the kept undeformed hull on the GPU.
    let Deformer::Twist(twist) = &mut scene.deformers[0] else {
        unreachable!()
    };
    twist.rate += 0.2;
    live.update(&scene, &[]).unwrap();
    renderer.render_view(&live, &mut hulls, &view).unwrap();
    assert_eq!(renderer.hull_deformations(), passes + 2);
    assert_eq!(hulls.builds().undeformed, 1, "a deformer edit built a hull");
    assert_eq!(hulls.builds().deformed, 0, "the CPU deformed a hull");
    let error = hull_deformation_error(renderer, &mut hulls, &live);
    assert!(error <= DEFORM_TOLERANCE, "after the edit: error {error}");
    let moved = renderer
        .hull_vertices()
        .unwrap()
        .iter()
        .map(|(d, u)| (*d - *u).length())
        .fold(0.0, f32::max);
    assert!(moved > 0.1, "the twist moves the hull (by at most {moved})");
}

#[test]
fn a_frame_that_must_not_wait_records_once_its_hull_is_built_in_the_background() {
    let (renderer, _lock) = shared();
    let scene = twisted(16);
    let live = CompiledScene::new(&scene, &[]).unwrap();
    let view = Viewport::of_scene(&scene, nlst());
    let mut hulls = HullStages::new(CurveOptions::default());
    let device = &renderer.context().device;
    let encoder = || device.create_command_encoder(&Default::default());
    let mut first = encoder();
    let recorded = renderer
        .record_view_when_ready(&live, &mut hulls, &view, &mut first)
        .unwrap();
    assert!(recorded.is_none(), "the first ask has no hull yet");
    assert_eq!(
        hulls.builds().undeformed,
        0,
        "the caller's thread built a hull"
    );
    let started = std::time::Instant::now();
    let frame = loop {
        let mut encoder = encoder();
        if let Some(frame) = renderer
            .record_view_when_ready(&live, &mut hulls, &view, &mut encoder)
            .unwrap()
        {
            renderer.context().queue.submit([encoder.finish()]);
            break frame;
        }
        assert!(started.elapsed().as_secs() < 120, "no hull after 2 minutes");
        std::thread::sleep(std::time::Duration::from_millis(5));
    };
    assert!(frame.triangles > 0);
    assert_eq!(hulls.builds().in_background, 1);
    assert_eq!(hulls.builds().deformed, 0, "the GPU deforms the hull");
}
