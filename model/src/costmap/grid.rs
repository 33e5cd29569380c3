//! The image-space grid of the paper: patches of `patch_px` every `stride` pixels, cell (r, c)
//! the patch whose top-left IR pixel is (c * stride, r * stride).

/// Rows and columns of the grid over a `width` x `height` image: floor((h - i) / s + 1) and
/// floor((w - i) / s + 1); none when the patch is larger than the image.
pub fn grid_shape(width: usize, height: usize, patch_px: usize, stride: usize) -> (usize, usize) {
    if patch_px > width || patch_px > height || stride == 0 {
        return (0, 0);
    }
    (
        (height - patch_px) / stride + 1,
        (width - patch_px) / stride + 1,
    )
}

/// The cells whose patches hold pixel `x` along one axis: c with c * s <= x < c * s + i.
pub fn covering(x: usize, patch_px: usize, stride: usize, cells: usize) -> std::ops::Range<usize> {
    if cells == 0 || stride == 0 {
        return 0..0;
    }
    let first = (x + 1).saturating_sub(patch_px).div_ceil(stride);
    let last = (x / stride).min(cells - 1);
    if first > last {
        0..0
    } else {
        first..last + 1
    }
}

/// The cost at every pixel of the image: the mean of the finite costs of the patches that
/// hold it, NaN where none does.
pub fn pixel_costs(
    costs: &[f32],
    (rows, cols): (usize, usize),
    (width, height): (usize, usize),
    patch_px: usize,
    stride: usize,
) -> Vec<f32> {
    let mut out = vec![f32::NAN; width * height];
    for y in 0..height {
        let rs = covering(y, patch_px, stride, rows);
        for x in 0..width {
            let (mut sum, mut n) = (0f64, 0usize);
            for r in rs.clone() {
                for c in covering(x, patch_px, stride, cols) {
                    let v = costs[r * cols + c];
                    if v.is_finite() {
                        sum += v as f64;
                        n += 1;
                    }
                }
            }
            if n > 0 {
                out[y * width + x] = (sum / n as f64) as f32;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_follows_the_papers_formula() {
        // 120 x 96, i = 32, s = 16: rows floor(64 / 16 + 1) = 5, cols floor(88 / 16 + 1) = 6.
        assert_eq!(grid_shape(120, 96, 32, 16), (5, 6));
        assert_eq!(grid_shape(64, 64, 64, 32), (1, 1));
        assert_eq!(grid_shape(63, 64, 64, 32), (0, 0));
        assert_eq!(grid_shape(95, 64, 64, 32), (1, 1));
    }

    #[test]
    fn a_pixel_is_covered_by_the_patches_that_hold_it() {
        // i = 4, s = 2, 3 cells: patches [0, 4), [2, 6), [4, 8).
        assert_eq!(covering(0, 4, 2, 3), 0..1);
        assert_eq!(covering(3, 4, 2, 3), 0..2);
        assert_eq!(covering(4, 4, 2, 3), 1..3);
        assert_eq!(covering(7, 4, 2, 3), 2..3);
        assert_eq!(covering(8, 4, 2, 3), 0..0);
        // Stride larger than the patch leaves gaps.
        assert_eq!(covering(2, 2, 3, 3), 0..0);
        let px = pixel_costs(&[1.0, f32::NAN, 3.0], (1, 3), (8, 4), 4, 2);
        assert_eq!(px[0], 1.0);
        assert_eq!(px[3], 1.0); // cells 0 and 1, 1 is NaN
        assert_eq!(px[5], 3.0);
        assert_eq!(px[4], 3.0);
    }
}
