//! Test references: the convolution by its definition, and seeded random values.

use rand::{Rng, SeedableRng};

/// `n` values uniform in (-1, 1) from `seed`.
pub fn random(n: usize, seed: u64) -> Vec<f32> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}

/// The convolution by its definition (sums in f64), channels-last in ([B, H, W, C] = `dims`) and
/// out, `w` [out, in, k, k]: y[b, oy, ox, o] = sum x[b, oy s + ky - p, ox s + kx - p, c] w[o, c, ky, kx].
pub fn direct_conv(
    x: &[f32],
    dims: (usize, usize, usize, usize),
    w: &[f32],
    cout: usize,
    (k, s, p): (usize, usize, usize),
) -> Vec<f32> {
    let (b, h, wd, c) = dims;
    let (ho, wo) = ((h + 2 * p - k) / s + 1, (wd + 2 * p - k) / s + 1);
    let mut y = vec![0f32; b * ho * wo * cout];
    for n in 0..b {
        for oy in 0..ho {
            for ox in 0..wo {
                for o in 0..cout {
                    let mut sum = 0f64;
                    for ky in 0..k {
                        for kx in 0..k {
                            let iy = (oy * s + ky) as isize - p as isize;
                            let ix = (ox * s + kx) as isize - p as isize;
                            if iy < 0 || ix < 0 || iy as usize >= h || ix as usize >= wd {
                                continue;
                            }
                            for i in 0..c {
                                let xv = x[((n * h + iy as usize) * wd + ix as usize) * c + i];
                                sum += xv as f64 * w[((o * c + i) * k + ky) * k + kx] as f64;
                            }
                        }
                    }
                    y[((n * ho + oy) * wo + ox) * cout + o] = sum as f32;
                }
            }
        }
    }
    y
}

/// The largest absolute difference.
pub fn worst(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}
