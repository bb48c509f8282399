//! Checks that need no GPU: both shaders validate with naga, the NLST kernel names every
//! termination reason and every method, and the Rust structs match the WGSL layouts. Parity
//! with the CPU runs on a device in `tests/render_parity.rs`.

use super::{Frame, Hit, NLST_WGSL, Pixel, RasterParams, hull_pass, nlst_source, termination_name};
use crate::kernels::testing::{RustLayout, assert_layouts_match, has_identifier};
use crate::kernels::validate_wgsl;
use sinew_core::image::Termination;
use std::mem::{offset_of, size_of};

#[test]
fn nlst_kernel_parses_and_validates() {
    if let Err(error) = validate_wgsl(&nlst_source()) {
        panic!("NLST kernel fails naga validation:\n{error}");
    }
}

#[test]
fn raster_shader_parses_and_validates() {
    if let Err(error) = validate_wgsl(&hull_pass::source()) {
        panic!("hull raster shader fails naga validation:\n{error}");
    }
}

#[test]
fn nlst_kernel_reports_every_termination_reason() {
    let source = nlst_source();
    for (index, termination) in Termination::ALL.iter().enumerate() {
        let name = format!("TERM_{}", termination_name(*termination));
        assert!(
            source.contains(&format!("const {name}: u32 = {index}u;")),
            "the prelude lacks {name}"
        );
        assert!(
            has_identifier(NLST_WGSL, &name),
            "nlst.wgsl never sets {name}"
        );
    }
}

#[test]
fn rust_structs_match_the_wgsl_layout() {
    let module = validate_wgsl(&nlst_source()).expect("kernel validates");
    let cases: Vec<RustLayout> = vec![
        (
            "Frame",
            size_of::<Frame>(),
            vec![
                ("eye", offset_of!(Frame, eye)),
                ("forward", offset_of!(Frame, forward)),
                ("right", offset_of!(Frame, right)),
                ("up", offset_of!(Frame, up)),
                ("size", offset_of!(Frame, size)),
                ("trace", offset_of!(Frame, trace)),
                ("integrator", offset_of!(Frame, integrator)),
                ("flags", offset_of!(Frame, flags)),
                ("programs", offset_of!(Frame, programs)),
                ("deform", offset_of!(Frame, deform)),
                ("edits", offset_of!(Frame, edits)),
                ("edit_min", offset_of!(Frame, edit_min)),
                ("edit_max", offset_of!(Frame, edit_max)),
                ("bounds_min", offset_of!(Frame, bounds_min)),
                ("bounds_max", offset_of!(Frame, bounds_max)),
                ("light_dir", offset_of!(Frame, light_dir)),
                ("light_color", offset_of!(Frame, light_color)),
                ("sky", offset_of!(Frame, sky)),
                ("horizon", offset_of!(Frame, horizon)),
                ("zenith", offset_of!(Frame, zenith)),
            ],
        ),
        (
            "Pixel",
            size_of::<Pixel>(),
            vec![
                ("color", offset_of!(Pixel, color)),
                ("counts", offset_of!(Pixel, counts)),
            ],
        ),
        (
            "Hit",
            size_of::<Hit>(),
            vec![
                ("point", offset_of!(Hit, point)),
                ("state", offset_of!(Hit, state)),
            ],
        ),
    ];
    assert_layouts_match(&module, cases);
    let raster = validate_wgsl(&hull_pass::source()).expect("raster shader validates");
    assert_layouts_match(
        &raster,
        vec![(
            "RasterParams",
            size_of::<RasterParams>(),
            vec![
                ("clip_x", offset_of!(RasterParams, clip_x)),
                ("clip_y", offset_of!(RasterParams, clip_y)),
                ("clip_z", offset_of!(RasterParams, clip_z)),
                ("clip_w", offset_of!(RasterParams, clip_w)),
                ("eye", offset_of!(RasterParams, eye)),
                ("peel", offset_of!(RasterParams, peel)),
            ],
        )],
    );
}
