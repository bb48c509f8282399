//! The on-disk weight cache: one file per key, written atomically, read with checks.
//!
//! Layout (little-endian): magic `SINEWWTS`, format version (u32), key (u128), nodes per axis
//! (3 × u32), joints (u32), grid box min and cell size (6 × f32), a 128-bit FNV-1a checksum of the data
//! (u128), then the weights (`nodes × joints` f32, node x fastest, joint fastest of all). A file
//! that is short, long, of another version or key, fails its checksum or does not hold a
//! partition of unity reads as absent, so the weights are computed again.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use glam::Vec3;

use super::key::{Fnv128, WEIGHTS_FORMAT_VERSION};
use crate::deform::GridWeights;

const MAGIC: &[u8; 8] = b"SINEWWTS";
const HEADER_BYTES: usize = 8 + 4 + 16 + 12 + 4 + 24 + 16;
/// Larger files are not weights this build wrote (a 128-cell grid of 64 joints is ~600 MB).
const MAX_VALUES: usize = 1 << 28;

/// The cache directory: `$SINEW_CACHE_DIR`, else `$XDG_CACHE_HOME/sinew`, else
/// `$HOME/.cache/sinew`; `None` when none of these is set.
pub fn default_cache_dir() -> Option<PathBuf> {
    let var = |name: &str| {
        std::env::var_os(name)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    var("SINEW_CACHE_DIR")
        .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("sinew")))
        .or_else(|| var("HOME").map(|d| d.join(".cache").join("sinew")))
}

/// The file that holds the weights of `key` in `dir`.
pub fn cache_path(dir: &Path, key: u128) -> PathBuf {
    dir.join(format!("weights-{key:032x}.bin"))
}

fn checksum(values: &[f32]) -> u128 {
    let mut h = Fnv128::new();
    for &v in values {
        h.f32(v);
    }
    h.finish()
}

/// The weights stored for `key` at `path`, or `None` when the file is absent or not valid.
pub(crate) fn read(path: &Path, key: u128) -> Option<GridWeights> {
    let bytes = std::fs::read(path).ok()?;
    let (header, data) = bytes.split_at_checked(HEADER_BYTES)?;
    if &header[..8] != MAGIC {
        return None;
    }
    let mut at = 8;
    let mut take = |n: usize| {
        let s = &header[at..at + n];
        at += n;
        s
    };
    let u32_at = |s: &[u8]| u32::from_le_bytes(s.try_into().expect("4 bytes"));
    if u32_at(take(4)) != WEIGHTS_FORMAT_VERSION {
        return None;
    }
    if u128::from_le_bytes(take(16).try_into().expect("16 bytes")) != key {
        return None;
    }
    let dims = [u32_at(take(4)), u32_at(take(4)), u32_at(take(4))];
    let joints = u32_at(take(4)) as usize;
    let mut vec3 = || {
        let v = [0, 1, 2].map(|_| f32::from_bits(u32_at(take(4))));
        Vec3::from_array(v)
    };
    let (min, cell) = (vec3(), vec3());
    let sum = u128::from_le_bytes(take(16).try_into().expect("16 bytes"));
    let count = dims
        .iter()
        .try_fold(joints, |acc, &n| acc.checked_mul(n as usize))?;
    if count > MAX_VALUES || data.len() != count.checked_mul(4)? {
        return None;
    }
    let values: Vec<f32> = data
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")))
        .collect();
    if checksum(&values) != sum {
        return None;
    }
    GridWeights::new_exact(min, cell, dims, joints, values).ok()
}

/// Stores `weights` for `key` at `path`: written to a temporary file in the same folder, then
/// renamed over `path`, so a reader never sees half a file.
pub(crate) fn write(path: &Path, key: u128, weights: &GridWeights) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let values = weights.values();
    let mut bytes = Vec::with_capacity(HEADER_BYTES + values.len() * 4);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&WEIGHTS_FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&key.to_le_bytes());
    for n in weights.dims() {
        bytes.extend_from_slice(&n.to_le_bytes());
    }
    bytes.extend_from_slice(&(weights.joint_count() as u32).to_le_bytes());
    for v in [weights.min(), weights.cell_size()] {
        for c in v.to_array() {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    bytes.extend_from_slice(&checksum(values).to_le_bytes());
    for &v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    // Unique per process and call, so concurrent writers of one key never share a file.
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let tmp = path.with_extension(format!("tmp{}-{n}", std::process::id()));
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(&bytes)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        // Best effort: the temporary file is ours and useless now.
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests;
