//! Co-registered patches cut (not resized) from a pair's images.

use super::images::{IrImage, RgbaImage};

/// The top-left pixel of the `size` window centred on (u, v) (pixel centres at integers),
/// moved inside the image where it would leave it (the footprint seen last before the robot
/// drives onto it lies near the bottom edge); None when the image is smaller than the window
/// or the point lies off the image.
pub fn centred_window(
    u: f64,
    v: f64,
    size: usize,
    width: usize,
    height: usize,
) -> Option<(usize, usize)> {
    if size > width || size > height || !u.is_finite() || !v.is_finite() {
        return None;
    }
    if u < -0.5 || v < -0.5 || u >= width as f64 - 0.5 || v >= height as f64 - 0.5 {
        return None;
    }
    let half = size as f64 / 2.0;
    // The window [x0, x0 + size) whose centre x0 + (size - 1) / 2 is nearest to u.
    let x0 = (u - (half - 0.5)).round().clamp(0.0, (width - size) as f64);
    let y0 = (v - (half - 0.5))
        .round()
        .clamp(0.0, (height - size) as f64);
    Some((x0 as usize, y0 as usize))
}

/// The IR counts of the window at (x0, y0), row-major.
pub fn ir_patch(ir: &IrImage, x0: usize, y0: usize, size: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(size * size);
    for y in y0..y0 + size {
        out.extend(
            ir.counts[y * ir.width + x0..y * ir.width + x0 + size]
                .iter()
                .map(|c| *c as f32),
        );
    }
    out
}

/// The RGB of the window, channel-major (3 x size x size), NaN where alpha is 0.
pub fn rgb_patch(rgb: &RgbaImage, x0: usize, y0: usize, size: usize) -> Vec<f32> {
    let plane = size * size;
    let mut out = vec![0f32; 3 * plane];
    for dy in 0..size {
        for dx in 0..size {
            let p = ((y0 + dy) * rgb.width + x0 + dx) * 4;
            let px = &rgb.rgba[p..p + 4];
            for c in 0..3 {
                out[c * plane + dy * size + dx] = if px[3] == 0 { f32::NAN } else { px[c] as f32 };
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_is_centred_on_the_point_and_moved_inside_the_image() {
        // Size 4: pixels 8..12 have their centre at 9.5.
        assert_eq!(centred_window(9.5, 9.5, 4, 20, 20), Some((8, 8)));
        assert_eq!(centred_window(10.0, 3.0, 5, 20, 20), Some((8, 1)));
        assert_eq!(centred_window(17.0, 17.0, 5, 20, 20), Some((15, 15)));
        // Near the edges the window keeps its size and holds the point.
        assert_eq!(centred_window(1.0, 10.0, 5, 20, 20), Some((0, 8)));
        assert_eq!(centred_window(10.0, 18.0, 5, 20, 20), Some((8, 15)));
        // Off the image, or an image smaller than the window: none.
        assert_eq!(centred_window(10.0, 20.0, 5, 20, 20), None);
        assert_eq!(centred_window(2.0, 2.0, 5, 4, 20), None);
    }

    #[test]
    fn patches_copy_the_window_and_mark_pixels_without_rgb() {
        let ir = IrImage {
            width: 3,
            height: 2,
            counts: vec![1, 2, 3, 4, 5, 6],
        };
        assert_eq!(ir_patch(&ir, 1, 0, 2), vec![2.0, 3.0, 5.0, 6.0]);
        let mut rgba = vec![0u8; 3 * 2 * 4];
        rgba[4..8].copy_from_slice(&[10, 20, 30, 255]);
        let rgb = RgbaImage {
            width: 3,
            height: 2,
            rgba,
        };
        let p = rgb_patch(&rgb, 1, 0, 1);
        assert_eq!(p, vec![10.0, 20.0, 30.0]);
        assert!(rgb_patch(&rgb, 0, 0, 1).iter().all(|v| v.is_nan()));
    }
}
