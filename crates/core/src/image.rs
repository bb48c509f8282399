//! Render output shared by every tracer: per-pixel colour, depth, cost and termination, plus
//! the summary statistics and the PFM depth writer; [`metrics`] scores a render against a
//! reference and [`heatmap`] draws per-pixel costs.

pub mod heatmap;
pub mod metrics;

use glam::Vec3;
use serde::Serialize;

/// Why the trace of one pixel stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// The ray reached the surface.
    Hit,
    /// The ray left the scene bounds or passed the maximum distance.
    Miss,
    /// The iteration budget ran out before either.
    MaxIterations,
    /// The curve reached a point where det J_D ≤ 0 (space folds over), so J⁻¹ω does not exist.
    FoldOver,
    /// A start point could not be found: Newton inversion of D failed (a ray starting inside
    /// the hull, or the ground truth's inverse).
    NewtonFailure,
}

impl Termination {
    /// Every reason, in the order statistics list them.
    pub const ALL: [Termination; 5] = [
        Termination::Hit,
        Termination::Miss,
        Termination::MaxIterations,
        Termination::FoldOver,
        Termination::NewtonFailure,
    ];

    /// Whether the pixel's trace failed (neither hit nor clean miss).
    pub fn is_failure(self) -> bool {
        !matches!(self, Termination::Hit | Termination::Miss)
    }

    /// The colour `--debug-failures` paints a failed pixel: magenta for out of iterations,
    /// orange for fold-over, cyan for Newton failure.
    pub fn debug_color(self) -> Option<Vec3> {
        match self {
            Termination::Hit | Termination::Miss => None,
            Termination::MaxIterations => Some(Vec3::new(1.0, 0.0, 1.0)),
            Termination::FoldOver => Some(Vec3::new(1.0, 0.45, 0.0)),
            Termination::NewtonFailure => Some(Vec3::new(0.0, 1.0, 1.0)),
        }
    }
}

/// A rendered image with the per-pixel data tests and charts need.
#[derive(Debug, Clone)]
pub struct Render {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear RGB per pixel, row 0 at the top.
    pub color: Vec<Vec3>,
    /// Distance from the eye to the hit, `f32::INFINITY` for pixels that did not hit.
    pub depth: Vec<f32>,
    /// Evaluations of the SDF by the primary (visibility) trace, per pixel.
    pub evals: Vec<u32>,
    /// Evaluations of the SDF by shading (normals, shadows, occlusion), per pixel.
    pub shading_evals: Vec<u32>,
    /// Why each pixel's trace stopped.
    pub termination: Vec<Termination>,
    /// Per pixel, where the deformation folds space on its traced path (`det J ≤ 0` at a point
    /// the trace evaluated J, the hit included, whatever the termination): the index in the
    /// deformer stack of the deformer that folds it ([`crate::deform::Deform::fold_layer`]);
    /// `None` where the map does not fold on the path, and for tracers that do not check.
    pub fold: Vec<Option<u32>>,
}

/// Summary of a render, written by `sinew render --stats`.
#[derive(Debug, Clone, Serialize)]
pub struct RenderStats {
    /// Which tracer made the render.
    pub method: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Wall-clock time of the render in milliseconds.
    pub wall_ms: f64,
    /// SDF evaluations by the primary trace, all pixels.
    pub sdf_evals_total: u64,
    /// Mean primary SDF evaluations per pixel.
    pub sdf_evals_per_pixel_mean: f64,
    /// Most primary SDF evaluations of any pixel.
    pub sdf_evals_per_pixel_max: u32,
    /// SDF evaluations by shading, all pixels.
    pub shading_evals_total: u64,
    /// Pixels whose ray hit the surface.
    pub hits: u64,
    /// Pixels whose ray missed.
    pub misses: u64,
    /// Pixels whose trace ran out of iterations.
    pub max_iter: u64,
    /// Pixels whose curve met a fold-over (det J ≤ 0).
    pub fold_over: u64,
    /// Pixels whose start point could not be found by Newton inversion.
    pub newton_failure: u64,
    /// Pixels whose traced path met a fold of the deformation (`det J ≤ 0`), whatever their
    /// termination: the fold-overs and the hits on folded space ([`Render::fold`]).
    pub folded: u64,
    /// Pixels whose colour or depth is NaN.
    pub nan: u64,
}

impl Render {
    /// A render of `width` × `height` pixels with every pixel unset (background, missed).
    pub fn new(width: u32, height: u32) -> Self {
        let n = (width * height) as usize;
        Self {
            width,
            height,
            color: vec![Vec3::ZERO; n],
            depth: vec![f32::INFINITY; n],
            evals: vec![0; n],
            shading_evals: vec![0; n],
            termination: vec![Termination::Miss; n],
            fold: vec![None; n],
        }
    }

    /// Summary statistics of this render.
    pub fn stats(&self, method: &str, wall_ms: f64) -> RenderStats {
        let count = |t| self.termination.iter().filter(|&&x| x == t).count() as u64;
        let total: u64 = self.evals.iter().map(|&e| e as u64).sum();
        RenderStats {
            method: method.to_owned(),
            width: self.width,
            height: self.height,
            wall_ms,
            sdf_evals_total: total,
            sdf_evals_per_pixel_mean: total as f64 / self.evals.len().max(1) as f64,
            sdf_evals_per_pixel_max: self.evals.iter().copied().max().unwrap_or(0),
            shading_evals_total: self.shading_evals.iter().map(|&e| e as u64).sum(),
            hits: count(Termination::Hit),
            misses: count(Termination::Miss),
            max_iter: count(Termination::MaxIterations),
            fold_over: count(Termination::FoldOver),
            newton_failure: count(Termination::NewtonFailure),
            folded: self.folded_pixels(),
            nan: self
                .color
                .iter()
                .zip(&self.depth)
                .filter(|(c, d)| c.is_nan() || d.is_nan())
                .count() as u64,
        }
    }

    /// Pixels whose traced path met a fold of the deformation ([`Render::fold`]).
    pub fn folded_pixels(&self) -> u64 {
        self.fold.iter().filter(|f| f.is_some()).count() as u64
    }

    /// Paints every failed pixel in its [`Termination::debug_color`].
    pub fn mark_failures(&mut self) {
        for (c, t) in self.color.iter_mut().zip(&self.termination) {
            if let Some(debug) = t.debug_color() {
                *c = debug;
            }
        }
    }

    /// The colours as 8-bit sRGB RGB bytes, row 0 at the top.
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.color
            .iter()
            .flat_map(|c| c.to_array().map(linear_to_srgb8))
            .collect()
    }

    /// The depth as a grayscale PFM file: header `Pf`, size, scale −1 (little endian), then f32
    /// rows from the bottom of the image to the top; misses are +inf.
    pub fn depth_pfm(&self) -> Vec<u8> {
        let mut out = format!("Pf\n{} {}\n-1.0\n", self.width, self.height).into_bytes();
        for row in (0..self.height as usize).rev() {
            let w = self.width as usize;
            for d in &self.depth[row * w..(row + 1) * w] {
                out.extend_from_slice(&d.to_le_bytes());
            }
        }
        out
    }
}

/// Encodes one linear channel as 8-bit sRGB.
pub fn linear_to_srgb8(c: f32) -> u8 {
    let c = if c.is_finite() {
        c.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// Parses a grayscale PFM (as written by [`Render::depth_pfm`]) into width, height and values
/// with row 0 at the top.
pub fn parse_pfm(bytes: &[u8]) -> Option<(u32, u32, Vec<f32>)> {
    let mut fields = Vec::new();
    let mut start = 0;
    let mut i = 0;
    while fields.len() < 4 && i < bytes.len() {
        if bytes[i].is_ascii_whitespace() {
            if i > start {
                fields.push(std::str::from_utf8(&bytes[start..i]).ok()?);
            }
            start = i + 1;
        }
        i += 1;
    }
    if fields.len() < 4 || fields[0] != "Pf" {
        return None;
    }
    let w: u32 = fields[1].parse().ok()?;
    let h: u32 = fields[2].parse().ok()?;
    let scale: f32 = fields[3].parse().ok()?;
    let data = &bytes[start..];
    if data.len() != (w * h * 4) as usize {
        return None;
    }
    let value = |c: &[u8]| {
        let b = [c[0], c[1], c[2], c[3]];
        if scale < 0.0 {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        }
    };
    let mut out = vec![0.0; (w * h) as usize];
    for (k, c) in data.chunks_exact(4).enumerate() {
        let (row_from_bottom, col) = (k / w as usize, k % w as usize);
        out[(h as usize - 1 - row_from_bottom) * w as usize + col] = value(c);
    }
    Some((w, h, out))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pfm_round_trips_with_rows_flipped() {
        let mut r = Render::new(2, 3);
        r.depth = vec![1.0, 2.0, 3.0, 4.0, 5.0, f32::INFINITY];
        let bytes = r.depth_pfm();
        assert!(bytes.starts_with(b"Pf\n2 3\n-1.0\n"));
        // The first row written is the bottom row of the image.
        let first = f32::from_le_bytes(bytes[12..16].try_into().unwrap());
        assert_eq!(first, 5.0);
        let (w, h, d) = parse_pfm(&bytes).unwrap();
        assert_eq!((w, h), (2, 3));
        assert_eq!(d, r.depth);
    }
}
