//! Checks that need no GPU: the assembled kernel validates, names every kind tag, declares the
//! structs the Rust side uploads, and the encoding lays parameters out as `deform.wgsl` reads
//! them. Parity with the CPU runs on a device in `tests/deform_parity.rs`.

use super::{DEFORM_LIB_WGSL, DeformEncoding, DeformKind, DeformParams, GpuLayer, prelude, source};
use crate::kernels::testing::{RustLayout, assert_layouts_match, has_identifier};
use crate::kernels::validate_wgsl;
use glam::Vec3;
use sinew_core::deform::{Deformer, Ffd, Skin, Twist};
use std::mem::{offset_of, size_of};

#[test]
fn assembled_kernel_parses_and_validates() {
    if let Err(error) = validate_wgsl(&source()) {
        panic!("deform kernel fails naga validation:\n{error}");
    }
}

#[test]
fn prelude_defines_every_kind_once_with_distinct_values() {
    let prelude = prelude();
    let mut values: Vec<u32> = Vec::new();
    for (name, kind) in DeformKind::ALL {
        let line = format!("const DEFORM_{name}: u32 = {}u;", kind as u32);
        assert!(prelude.contains(&line), "prelude lacks `{line}`");
        assert!(
            !values.contains(&(kind as u32)),
            "tag {} used twice",
            kind as u32
        );
        values.push(kind as u32);
    }
}

#[test]
fn kernel_body_handles_every_kind() {
    let missing: Vec<String> = DeformKind::ALL
        .iter()
        .map(|(name, _)| format!("DEFORM_{name}"))
        .filter(|tag| !has_identifier(DEFORM_LIB_WGSL, tag))
        .collect();
    assert!(
        missing.is_empty(),
        "deform_lib.wgsl never names {missing:?}"
    );
    assert!(!has_identifier(DEFORM_LIB_WGSL, "DEFORM_TWISTS"));
}

#[test]
fn rust_structs_match_the_wgsl_layout() {
    let module = validate_wgsl(&source()).expect("kernel validates");
    let cases: Vec<RustLayout> = vec![
        (
            "Layer",
            size_of::<GpuLayer>(),
            vec![
                ("kind", offset_of!(GpuLayer, kind)),
                ("offset", offset_of!(GpuLayer, offset)),
            ],
        ),
        (
            "DeformParams",
            size_of::<DeformParams>(),
            vec![
                ("point_count", offset_of!(DeformParams, point_count)),
                ("layer_count", offset_of!(DeformParams, layer_count)),
                ("pad0", offset_of!(DeformParams, pad0)),
                ("pad1", offset_of!(DeformParams, pad1)),
            ],
        ),
    ];
    assert_layouts_match(&module, cases);
}

#[test]
fn encoding_lays_out_headers_and_parameters() {
    let twist = Twist {
        id: Default::default(),
        origin: Vec3::new(1.0, 2.0, 3.0),
        axis: Vec3::new(0.0, 2.0, 0.0),
        rate: 0.5,
    };
    let ffd = Ffd::at_rest(Vec3::splat(-1.0), Vec3::splat(1.0), [4, 5, 6]);
    let encoding =
        DeformEncoding::new(&[Deformer::Twist(twist), Deformer::Ffd(ffd)]).expect("valid list");
    assert_eq!(
        encoding.layers,
        [
            GpuLayer {
                kind: DeformKind::Twist as u32,
                offset: 0,
            },
            GpuLayer {
                kind: DeformKind::Ffd as u32,
                offset: 7,
            },
        ]
    );
    // Twist: origin, unit axis, rate.
    assert_eq!(encoding.data[..7], [1.0, 2.0, 3.0, 0.0, 1.0, 0.0, 0.5]);
    // FFD: min, size, resolution as bits, then 3 floats per control point.
    assert_eq!(encoding.data[7..13], [-1.0, -1.0, -1.0, 2.0, 2.0, 2.0]);
    let resolution: Vec<u32> = encoding.data[13..16].iter().map(|f| f.to_bits()).collect();
    assert_eq!(resolution, [4, 5, 6]);
    assert_eq!(encoding.data.len(), 16 + 3 * 4 * 5 * 6);
}

#[test]
fn encoding_refuses_skins_without_weights_and_invalid_deformers() {
    let error = DeformEncoding::new(&[
        Deformer::Twist(Twist::default()),
        Deformer::Skin(Skin::default()),
    ])
    .unwrap_err();
    assert!(error.to_string().contains("weight field"), "{error}");
    let bad = Twist {
        axis: Vec3::ZERO,
        ..Twist::default()
    };
    let error = DeformEncoding::new(&[Deformer::Twist(bad)]).unwrap_err();
    assert!(error.to_string().contains("deformers[0].axis"), "{error}");
}
