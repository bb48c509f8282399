//! Image metrics: how far a render is from a reference render of the same view (hit/miss
//! mismatch, depth error relative to the scene's size, PSNR), and the accuracy bar they are
//! judged by. `sinew eval` and the accuracy and parity tests all score renders with
//! [`accuracy_against`].

use super::Render;
use serde::Serialize;

/// The accuracy bar of the NLST issue: hit/miss disagreement on at most this fraction of pixels…
pub const BAR_MISMATCH: f64 = 0.005;
/// …and a 99th-percentile depth error on common hits of at most this fraction of the diagonal.
pub const BAR_P99: f64 = 0.001;

/// Error of a render against a reference (usually the ground truth).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Accuracy {
    /// Pixels where one hits and the other misses, in percent.
    pub mismatch_pct: f64,
    /// Root mean square depth error on common hits, as a fraction of the bounds diagonal.
    pub depth_rmse_rel: f64,
    /// 99th-percentile depth error on common hits, as a fraction of the bounds diagonal.
    pub depth_p99_rel: f64,
    /// Peak signal-to-noise ratio of the 8-bit sRGB image, in dB (capped at 99 for identical
    /// images).
    pub psnr_db: f64,
    /// Whether the render meets the accuracy bar.
    pub meets_bar: bool,
}

/// Scores `a` against `truth`: hit/miss mismatch, depth RMSE and 99th percentile relative to
/// `diagonal`, and image PSNR. The evaluation and the accuracy tests both judge by it.
pub fn accuracy_against(diagonal: f64, a: &Render, truth: &Render) -> Accuracy {
    let mut mismatch = 0usize;
    let mut errors = Vec::new();
    for (x, y) in a.depth.iter().zip(&truth.depth) {
        match (x.is_finite(), y.is_finite()) {
            (true, true) => errors.push(((x - y).abs() as f64) / diagonal),
            (false, false) => {}
            _ => mismatch += 1,
        }
    }
    errors.sort_by(f64::total_cmp);
    let p99 = errors
        .get(((errors.len().max(1) - 1) as f64 * 0.99) as usize)
        .copied()
        .unwrap_or(0.0);
    let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64).sqrt();
    let (ia, ib) = (a.to_srgb8(), truth.to_srgb8());
    let mse = ia
        .iter()
        .zip(&ib)
        .map(|(&p, &q)| (p as f64 - q as f64).powi(2))
        .sum::<f64>()
        / ia.len().max(1) as f64;
    let psnr = if mse > 0.0 {
        (10.0 * (255.0f64 * 255.0 / mse).log10()).min(99.0)
    } else {
        99.0
    };
    let fraction = mismatch as f64 / a.depth.len().max(1) as f64;
    Accuracy {
        mismatch_pct: fraction * 100.0,
        depth_rmse_rel: rmse,
        depth_p99_rel: p99,
        psnr_db: psnr,
        meets_bar: fraction <= BAR_MISMATCH && p99 <= BAR_P99,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_renders_meet_the_bar_and_a_missed_pixel_counts() {
        let mut truth = Render::new(10, 10);
        for (i, d) in truth.depth.iter_mut().enumerate() {
            *d = 1.0 + i as f32 * 0.01;
        }
        let same = accuracy_against(2.0, &truth, &truth);
        assert_eq!(
            (same.mismatch_pct, same.depth_p99_rel, same.psnr_db),
            (0.0, 0.0, 99.0)
        );
        assert!(same.meets_bar);
        let mut a = truth.clone();
        a.depth[0] = f32::INFINITY;
        for d in &mut a.depth[1..] {
            *d += 0.001;
        }
        let score = accuracy_against(2.0, &a, &truth);
        assert_eq!(score.mismatch_pct, 1.0);
        assert!((score.depth_p99_rel - 0.0005).abs() < 1e-5, "{score:?}");
        assert!(!score.meets_bar, "1 % of the pixels is over the 0.5 % bar");
    }
}
