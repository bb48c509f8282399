//! The weight cache's key: a hash of everything a skin's weights depend on.
//!
//! The hash is 128-bit FNV-1a over a canonical little-endian byte serialization. It is written
//! here rather than taken from a crate because it needs no adversarial strength (a cache key,
//! not a signature), must never change between builds, platforms or Rust versions (unlike
//! `std`'s `DefaultHasher`), and 128 bits make an accidental collision negligible.

use super::BbwSettings;
use crate::deform::Skin;
use crate::ir::Program;

/// Version of what the key covers and of the cache file layout; bump it when either, or the
/// solver's results, change. Version 3: every node holds at most its four largest weights,
/// renormalised (earlier files hold every joint's weight, and are recomputed).
pub const WEIGHTS_FORMAT_VERSION: u32 = 3;

/// 128-bit FNV-1a.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fnv128(u128);

impl Fnv128 {
    const OFFSET: u128 = 0x6c62_272e_07bb_0142_62b8_2175_6295_c58d;
    const PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013b;

    pub(crate) fn new() -> Self {
        Self(Self::OFFSET)
    }

    pub(crate) fn bytes(&mut self, bytes: &[u8]) -> &mut Self {
        for &b in bytes {
            self.0 ^= u128::from(b);
            self.0 = self.0.wrapping_mul(Self::PRIME);
        }
        self
    }

    pub(crate) fn u32(&mut self, v: u32) -> &mut Self {
        self.bytes(&v.to_le_bytes())
    }

    pub(crate) fn f32(&mut self, v: f32) -> &mut Self {
        self.u32(v.to_bits())
    }

    pub(crate) fn finish(&self) -> u128 {
        self.0
    }
}

/// The cache key of `skin`'s weights over `program` with `settings`: covers the program's
/// instructions, constants, Lipschitz bound and bounds, the joints' parents and rest transforms,
/// the solver settings and [`WEIGHTS_FORMAT_VERSION`]. Joint names, posed transforms, clips and
/// the blend mode do not change the weights and are left out.
pub fn weights_key(program: &Program, skin: &Skin, settings: &BbwSettings) -> u128 {
    let mut h = Fnv128::new();
    h.bytes(b"sinew-weights").u32(WEIGHTS_FORMAT_VERSION);
    h.u32(program.instrs.len() as u32);
    for instr in &program.instrs {
        h.u32(instr.op as u32).u32(instr.offset);
    }
    h.u32(program.consts.len() as u32);
    for &c in &program.consts {
        h.f32(c);
    }
    h.f32(program.lipschitz);
    for v in [program.bounds.min, program.bounds.max] {
        h.f32(v.x).f32(v.y).f32(v.z);
    }
    h.u32(skin.joints.len() as u32);
    for joint in &skin.joints {
        h.u32(joint.parent.unwrap_or(u32::MAX));
        let (t, r) = (joint.rest.translation, joint.rest.rotation);
        h.f32(t.x).f32(t.y).f32(t.z);
        h.f32(r.x).f32(r.y).f32(r.z).f32(r.w);
    }
    h.u32(settings.resolution)
        .u32(settings.max_iterations)
        .f32(settings.leaf_length)
        .u32(u32::from(settings.enforce_bounds));
    h.finish()
}
