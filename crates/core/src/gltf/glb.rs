//! Packing typed arrays into one binary buffer with their buffer views and accessors, and writing
//! the document and buffer as a `.glb` (JSON chunk + BIN chunk, each padded to 4 bytes).

use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};

/// `componentType` codes of glTF accessors.
const FLOAT: u32 = 5126;
const UNSIGNED_SHORT: u32 = 5123;
const UNSIGNED_INT: u32 = 5125;
/// `target` codes of glTF buffer views.
const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// Whether vertex data or indices live in a view (views of animation and skin data have no target).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Target {
    Vertices,
    Indices,
    Other,
}

/// One binary buffer being filled, with the views and accessors that describe it.
#[derive(Debug, Default)]
pub(super) struct BufferBuilder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl BufferBuilder {
    /// Appends `bytes` as a new buffer view (4-byte aligned); returns the view index.
    fn view(&mut self, bytes: Vec<u8>, target: Target) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let mut view = json!({
            "buffer": 0,
            "byteOffset": self.bin.len(),
            "byteLength": bytes.len(),
        });
        let code = match target {
            Target::Vertices => Some(ARRAY_BUFFER),
            Target::Indices => Some(ELEMENT_ARRAY_BUFFER),
            Target::Other => None,
        };
        if let Some(code) = code {
            view["target"] = json!(code);
        }
        self.bin.extend_from_slice(&bytes);
        self.views.push(view);
        self.views.len() - 1
    }

    fn accessor(&mut self, view: usize, component: u32, count: usize, kind: &str) -> usize {
        self.accessors.push(json!({
            "bufferView": view,
            "componentType": component,
            "count": count,
            "type": kind,
        }));
        self.accessors.len() - 1
    }

    fn set_bounds(&mut self, accessor: usize, min: &[f32], max: &[f32]) {
        self.accessors[accessor]["min"] = json!(min);
        self.accessors[accessor]["max"] = json!(max);
    }

    /// A `VEC3` float accessor, with `min`/`max` when `bounds` (glTF requires them on POSITION).
    pub fn vec3(&mut self, data: &[Vec3], target: Target, bounds: bool) -> usize {
        let bytes = data
            .iter()
            .flat_map(|v| v.to_array())
            .flat_map(f32::to_le_bytes);
        let view = self.view(bytes.collect(), target);
        let a = self.accessor(view, FLOAT, data.len(), "VEC3");
        if bounds && !data.is_empty() {
            let (lo, hi) = min_max(data);
            self.set_bounds(a, &lo.to_array(), &hi.to_array());
        }
        a
    }

    /// A `VEC4` float accessor of `[f32; 4]` rows.
    pub fn vec4(&mut self, data: &[[f32; 4]], target: Target) -> usize {
        let bytes = data.iter().flatten().flat_map(|x| x.to_le_bytes());
        let view = self.view(bytes.collect(), target);
        self.accessor(view, FLOAT, data.len(), "VEC4")
    }

    /// A `VEC4` float accessor of unit quaternions `[x, y, z, w]`.
    pub fn quats(&mut self, data: &[Quat]) -> usize {
        let rows: Vec<[f32; 4]> = data.iter().map(|q| q.normalize().to_array()).collect();
        self.vec4(&rows, Target::Other)
    }

    /// A `VEC4` unsigned-short accessor (JOINTS_0).
    pub fn joints(&mut self, data: &[[u16; 4]]) -> usize {
        let bytes = data.iter().flatten().flat_map(|x| x.to_le_bytes());
        let view = self.view(bytes.collect(), Target::Vertices);
        self.accessor(view, UNSIGNED_SHORT, data.len(), "VEC4")
    }

    /// A `SCALAR` unsigned-int index accessor.
    pub fn indices(&mut self, triangles: &[[u32; 3]]) -> usize {
        let bytes = triangles.iter().flatten().flat_map(|x| x.to_le_bytes());
        let view = self.view(bytes.collect(), Target::Indices);
        self.accessor(view, UNSIGNED_INT, triangles.len() * 3, "SCALAR")
    }

    /// A `SCALAR` float accessor with `min`/`max` (glTF requires them on animation inputs).
    pub fn times(&mut self, data: &[f32]) -> usize {
        let bytes = data.iter().flat_map(|x| x.to_le_bytes());
        let view = self.view(bytes.collect(), Target::Other);
        let a = self.accessor(view, FLOAT, data.len(), "SCALAR");
        let lo = data.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = data.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        if !data.is_empty() {
            self.set_bounds(a, &[lo], &[hi]);
        }
        a
    }

    /// A `MAT4` float accessor (column-major, as glTF stores matrices).
    pub fn mat4(&mut self, data: &[Mat4]) -> usize {
        let bytes = data
            .iter()
            .flat_map(|m| m.to_cols_array())
            .flat_map(f32::to_le_bytes);
        let view = self.view(bytes.collect(), Target::Other);
        self.accessor(view, FLOAT, data.len(), "MAT4")
    }

    /// Adds `buffers`, `bufferViews` and `accessors` to `root` and writes both chunks as GLB bytes.
    pub fn finish(mut self, mut root: Value) -> Vec<u8> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        // glTF buffers hold at least one byte: an empty builder writes no buffer at all.
        if !self.bin.is_empty() {
            root["buffers"] = json!([{ "byteLength": self.bin.len() }]);
            root["bufferViews"] = Value::Array(self.views);
            root["accessors"] = Value::Array(self.accessors);
        }
        let text = root.to_string();
        glb_bytes(text.as_bytes(), &self.bin)
    }
}

/// Componentwise bounds of a non-empty list.
pub(super) fn min_max(data: &[Vec3]) -> (Vec3, Vec3) {
    data.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    )
}

/// A GLB container: 12-byte header, the JSON chunk padded with spaces, the BIN chunk padded with
/// zeros (each chunk's length a multiple of 4, as the format requires).
fn glb_bytes(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |n: usize| n.div_ceil(4) * 4;
    let (json_len, bin_len) = (pad(json.len()), pad(bin.len()));
    let total = 12 + 8 + json_len + if bin.is_empty() { 0 } else { 8 + bin_len };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_len as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(json);
    out.resize(20 + json_len, b' ');
    if !bin.is_empty() {
        out.extend_from_slice(&(bin_len as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
        out.resize(total, 0);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_are_padded_to_four_bytes() {
        let bytes = glb_bytes(b"{}", &[1, 2, 3, 4, 5]);
        assert_eq!(bytes.len() % 4, 0);
        assert_eq!(&bytes[0..4], b"glTF");
        assert_eq!(
            u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
            bytes.len()
        );
        assert_eq!(u32::from_le_bytes(bytes[12..16].try_into().unwrap()), 4);
        assert_eq!(&bytes[20..24], b"{}  ");
        assert_eq!(u32::from_le_bytes(bytes[24..28].try_into().unwrap()), 8);
        assert_eq!(&bytes[28..32], b"BIN\0");
        assert_eq!(&bytes[32..40], &[1, 2, 3, 4, 5, 0, 0, 0]);
    }
}
