//! Volume mode's constants for the `trace_volume` pass, in the order `nlst.wgsl` reads its
//! `volume` buffer.

use glam::Vec3;
use sinew_core::ir::Program;
use sinew_core::scene::Light;
use sinew_core::trace::volume::{DensityField, VolumeSettings};

/// The `volume` buffer of `settings` for `program` lit by `light`, with the CPU renderer's
/// derived numbers: the σ-step in scene units, the Lipschitz bound, the emitted light and the
/// noise octaves of [`DensityField::new`].
pub fn encode_volume(settings: &VolumeSettings, program: &Program, light: &Light) -> Vec<f32> {
    let size = super::frame::scene_size(program);
    let emit: Vec3 = light.sky_color + light.color * (light.intensity * settings.key_weight);
    let field = DensityField::new(settings);
    let mut data = vec![
        settings.density,
        settings.edge,
        (settings.step * size).max(1e-6),
        f32::from_bits(settings.max_steps),
        program.lipschitz.max(1e-6),
        emit.x,
        emit.y,
        emit.z,
        settings.noise_amplitude,
        f32::from_bits(field.octaves().len() as u32),
    ];
    for octave in field.octaves() {
        data.push(octave.amplitude);
        data.push(octave.frequency);
        data.extend_from_slice(&octave.rotation.to_cols_array());
        data.extend_from_slice(&octave.phase.to_array());
    }
    data
}
