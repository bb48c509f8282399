//! Heatmap of per-pixel costs with a legend: a colour bar labelled with its range (`sinew render
//! --heatmap`, `--error-map` and the evaluation's image grids).

/// Width of the legend strip to the right of the map, in pixels.
const LEGEND_WIDTH: u32 = 44;

/// A perceptually ordered colour map (dark blue → teal → yellow), `x` in [0, 1].
pub fn colormap(x: f32) -> [u8; 3] {
    const STOPS: [[f32; 3]; 5] = [
        [0.05, 0.03, 0.25],
        [0.25, 0.15, 0.6],
        [0.1, 0.55, 0.6],
        [0.5, 0.8, 0.3],
        [0.98, 0.9, 0.15],
    ];
    let x = if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        0.0
    } * (STOPS.len() - 1) as f32;
    let i = (x as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    std::array::from_fn(|c| ((STOPS[i][c] * (1.0 - f) + STOPS[i + 1][c] * f) * 255.0 + 0.5) as u8)
}

/// Digits 0–9 as 3×5 bitmaps, one row per 3-bit number (top row first).
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 7, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 1, 1, 1],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

fn draw_number(rgb: &mut [u8], stride: u32, x0: u32, y0: u32, value: u32, scale: u32) {
    for (k, ch) in value.to_string().bytes().enumerate() {
        let glyph = DIGITS[(ch - b'0') as usize];
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..3 {
                if bits & (4 >> col) == 0 {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let x = x0 + (k as u32 * 4 + col) * scale + dx;
                        let y = y0 + row as u32 * scale + dy;
                        let at = ((y * stride + x) * 3) as usize;
                        if at + 2 < rgb.len() {
                            rgb[at..at + 3].copy_from_slice(&[255, 255, 255]);
                        }
                    }
                }
            }
        }
    }
}

/// Draws `values` (row 0 at the top) as a heatmap from 0 to their maximum, with a legend strip on
/// the right whose bar runs from 0 (bottom) to the maximum (top, labelled). Returns the image's
/// width, height and RGB bytes.
pub fn draw(width: u32, height: u32, values: &[u32]) -> (u32, u32, Vec<u8>) {
    let max = values.iter().copied().max().unwrap_or(0).max(1);
    let out_w = width + LEGEND_WIDTH;
    let mut rgb = vec![24u8; (out_w * height * 3) as usize];
    for y in 0..height {
        for x in 0..width {
            let c = colormap(values[(y * width + x) as usize] as f32 / max as f32);
            let at = ((y * out_w + x) * 3) as usize;
            rgb[at..at + 3].copy_from_slice(&c);
        }
    }
    let scale = if height >= 200 { 2 } else { 1 };
    let label_h = 6 * scale;
    let (bar_top, bar_bottom) = (label_h + 2, height.saturating_sub(label_h + 2));
    for y in bar_top..bar_bottom {
        let f = 1.0 - (y - bar_top) as f32 / (bar_bottom - bar_top).max(1) as f32;
        let c = colormap(f);
        for x in width + 4..width + 14 {
            let at = ((y * out_w + x) * 3) as usize;
            rgb[at..at + 3].copy_from_slice(&c);
        }
    }
    draw_number(&mut rgb, out_w, width + 2, 1, max, scale);
    draw_number(
        &mut rgb,
        out_w,
        width + 2,
        height.saturating_sub(label_h),
        0,
        scale,
    );
    (out_w, height, rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colormap_runs_dark_to_bright() {
        let lum = |c: [u8; 3]| c.iter().map(|&v| v as u32).sum::<u32>();
        assert!(lum(colormap(0.0)) < lum(colormap(0.5)));
        assert!(lum(colormap(0.5)) < lum(colormap(1.0)));
    }

    #[test]
    fn legend_is_drawn_beside_the_map() {
        let (w, h, rgb) = draw(4, 40, &[3; 160]);
        assert_eq!((w, h), (4 + LEGEND_WIDTH, 40));
        // Top of the bar has the brightest colour, the bottom the darkest.
        let px = |x: u32, y: u32| {
            let at = ((y * w + x) * 3) as usize;
            [rgb[at], rgb[at + 1], rgb[at + 2]]
        };
        assert_eq!(px(4 + 8, 8), colormap(1.0));
        assert!(
            px(4 + 8, 30)[2] > px(4 + 8, 30)[1],
            "bottom of the bar is blue"
        );
    }
}
