//! 3x3 convolutions of stride 1 and padding 1 (13 of the 16 3x3 convolutions of a ResNet-18
//! encoder, and the input gradient of each) by Winograd's minimal filtering F(2x2, 3x3) (Lavin
//! and Gray, "Fast Algorithms for Convolutional Neural Networks", CVPR 2016). Each 2x2 block of
//! outputs comes from its 4x4 input tile d as A^T [(G g G^T) . (B^T d B)] A, so the sums over
//! the input channels become 16 matrix multiplies [tiles, C] x [C, K]: 16 multiplications per
//! block and channel pair where the patch-matrix convolution needs 36 (2.25 times fewer), and no
//! patch matrix 9 times the size of the input.
//!
//! Channels-last throughout ([B, H, W, C] in, [B, H, W, K] out): the transforms run along
//! contiguous channel vectors. Each of the 16 multiplies runs on one thread and the threads
//! share them out, so the bytes do not depend on the thread count.

use candle_core::{bail, CpuStorage, CustomOp1, Layout, Shape};
use rayon::prelude::*;
use std::sync::Arc;

/// Whether a convolution's geometry is the one this module computes.
pub fn applies(kernel: usize, stride: usize, padding: usize) -> bool {
    kernel == 3 && stride == 1 && padding == 1
}

/// Fewer 2x2 tiles than this and the 16 multiplies are too thin: each reads its whole [C, K]
/// weight for a few rows (measured on one core: 16 tiles of 512 channels ran at 5 GFLOP/s, 12
/// effective, against 17 for the patch matrix's multiply; 64 tiles of 256 at 18, 40 effective,
/// against 20).
pub const MIN_TILES: usize = 64;

/// A 3x3 weight transformed, G g G^T per (input, output) channel pair, stored as [C, 16, K]
/// (xi = 4 * row + column of the 4x4 transform): the right-hand sides U[xi] [C, K] of the 16
/// multiplies, each a strided view.
pub struct Transformed {
    u: Vec<f32>,
    channels: usize,
    outputs: usize,
}

impl Transformed {
    /// `w` [K, C, 3, 3], torchvision's layout, for the convolution itself.
    pub fn new(w: &[f32], outputs: usize, channels: usize) -> Option<Transformed> {
        (w.len() == outputs * channels * 9).then(|| {
            Self::build(channels, outputs, |c, k| {
                let g = &w[(k * channels + c) * 9..][..9];
                std::array::from_fn(|i| g[i])
            })
        })
    }

    /// The weight of the input gradient of `w` [K, C, 3, 3]'s convolution: the gradient of the
    /// output (K channels) correlated with each kernel turned by 180 degrees, C outputs.
    pub fn for_input_gradient(w: &[f32], outputs: usize, channels: usize) -> Option<Transformed> {
        (w.len() == outputs * channels * 9).then(|| {
            Self::build(outputs, channels, |k, c| {
                let g = &w[(k * channels + c) * 9..][..9];
                std::array::from_fn(|i| g[8 - i])
            })
        })
    }

    /// `kernel(c, k)` the 3x3 kernel (row-major) from input channel c to output channel k.
    fn build(
        channels: usize,
        outputs: usize,
        kernel: impl Fn(usize, usize) -> [f32; 9] + Sync,
    ) -> Self {
        let mut u = vec![0f32; 16 * channels * outputs];
        // One task per input channel: its [16, K] block.
        u.par_chunks_mut((16 * outputs).max(1))
            .enumerate()
            .for_each(|(c, block)| {
                for k in 0..outputs {
                    let g = kernel(c, k);
                    // t = G g (4 x 3), then t G^T (4 x 4); G = [1 0 0; .5 .5 .5; .5 -.5 .5; 0 0 1].
                    let mut t = [[0f32; 3]; 4];
                    for j in 0..3 {
                        let (g0, g1, g2) = (g[j], g[3 + j], g[6 + j]);
                        t[0][j] = g0;
                        t[1][j] = 0.5 * (g0 + g1 + g2);
                        t[2][j] = 0.5 * (g0 - g1 + g2);
                        t[3][j] = g2;
                    }
                    for (i, row) in t.iter().enumerate() {
                        let v = [
                            row[0],
                            0.5 * (row[0] + row[1] + row[2]),
                            0.5 * (row[0] - row[1] + row[2]),
                            row[2],
                        ];
                        for (j, value) in v.into_iter().enumerate() {
                            block[(4 * i + j) * outputs + k] = value;
                        }
                    }
                }
            });
        Transformed {
            u,
            channels,
            outputs,
        }
    }

    pub fn channels(&self) -> usize {
        self.channels
    }

    pub fn outputs(&self) -> usize {
        self.outputs
    }
}

/// The sizes of one convolution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Geometry {
    pub batch: usize,
    pub height: usize,
    pub width: usize,
}

impl Geometry {
    fn tile_rows(&self) -> usize {
        self.height.div_ceil(2)
    }
    fn tile_cols(&self) -> usize {
        self.width.div_ceil(2)
    }
    pub fn tiles(&self) -> usize {
        self.batch * self.tile_rows() * self.tile_cols()
    }
}

/// Tiles per block of whole images, where a convolution has at least [`BLOCKED_MIN_TILES`]:
/// the block's transformed input and products (about 1 MB each at 64 channels) stay in the
/// caches between the transforms and the multiplies (on 2 threads, the 16 x 16 maps of 64
/// channels of a batch of 64 patches ran at 13 GFLOP/s direct-equivalent unblocked, the smaller
/// maps of more channels at 24-27). Constants, so the blocks do not depend on the thread count.
pub const TILE_BLOCK: usize = 256;
pub const BLOCKED_MIN_TILES: usize = 4 * TILE_BLOCK;

/// The convolution of `x` [B, H, W, C] (contiguous) with `w`, stride 1, padding 1: [B, H, W, K],
/// plus `bias` per output channel and then a ReLU if asked.
pub fn conv3x3(
    g: Geometry,
    x: &[f32],
    w: &Transformed,
    epilogue: Option<(&[f32], bool)>,
) -> Vec<f32> {
    let (c, k) = (w.channels, w.outputs);
    let pixels = g.height * g.width;
    let mut out = vec![0f32; g.batch * pixels * k];
    if g.tiles() < BLOCKED_MIN_TILES || pixels == 0 {
        conv3x3_into(g, x, w, epilogue, &mut out);
        return out;
    }
    let per_image = g.tile_rows() * g.tile_cols();
    let images = (TILE_BLOCK / per_image).max(1);
    out.par_chunks_mut(images * pixels * k)
        .zip(x.par_chunks(images * pixels * c))
        .for_each(|(dst, xb)| {
            let gb = Geometry {
                batch: xb.len() / (pixels * c),
                ..g
            };
            conv3x3_into(gb, xb, w, epilogue, dst);
        });
    out
}

/// [`conv3x3`] over all of `x` at once, into `out` [B, H, W, K].
fn conv3x3_into(
    g: Geometry,
    x: &[f32],
    w: &Transformed,
    epilogue: Option<(&[f32], bool)>,
    out: &mut [f32],
) {
    let (c, k) = (w.channels, w.outputs);
    let tiles = g.tiles();
    let v = input_transform(g, x, c);
    // M[xi] = V[xi] U[xi]: [tiles, C] x [C, K], one multiply per task.
    let mut m = vec![0f32; 16 * tiles * k];
    m.par_chunks_mut((tiles * k).max(1))
        .enumerate()
        .for_each(|(xi, dst)| {
            // SAFETY: V holds `tiles` rows of 16 C (row stride 16 C, this xi's C values at
            // offset xi C), U holds C rows of 16 K (row stride 16 K, this xi's K values at
            // offset xi K) and dst is [tiles, K]: every index the multiply touches lies inside
            // the three buffers, and dst is this task's own.
            unsafe {
                gemm::gemm(
                    tiles,
                    k,
                    c,
                    dst.as_mut_ptr(),
                    1,
                    k as isize,
                    false,
                    v.as_ptr().add(xi * c),
                    1,
                    (16 * c) as isize,
                    w.u.as_ptr().add(xi * k),
                    1,
                    (16 * k) as isize,
                    0.0,
                    1.0,
                    false,
                    false,
                    false,
                    gemm::Parallelism::None,
                )
            }
        });
    output_transform(g, &m, k, epilogue, out)
}

/// V [tiles, 16, C]: B^T d B of every tile d (zeros outside the image, the padding),
/// B^T = [1 0 -1 0; 0 1 1 0; 0 -1 1 0; 0 1 0 -1].
fn input_transform(g: Geometry, x: &[f32], c: usize) -> Vec<f32> {
    let (th, tw) = (g.tile_rows(), g.tile_cols());
    let mut v = vec![0f32; g.tiles() * 16 * c];
    let zero = vec![0f32; c];
    // One task per row of tiles of one image.
    v.par_chunks_mut((tw * 16 * c).max(1))
        .enumerate()
        .for_each(|(row, dst_row)| {
            let (b, ty) = (row / th, row % th);
            let pixel = |iy: isize, ix: isize| -> &[f32] {
                if iy < 0 || ix < 0 || iy as usize >= g.height || ix as usize >= g.width {
                    &zero
                } else {
                    &x[((b * g.height + iy as usize) * g.width + ix as usize) * c..][..c]
                }
            };
            for (tx, dst) in dst_row.chunks_exact_mut(16 * c).enumerate() {
                let (y0, x0) = (2 * ty as isize - 1, 2 * tx as isize - 1);
                let d: [&[f32]; 16] =
                    std::array::from_fn(|i| pixel(y0 + (i / 4) as isize, x0 + (i % 4) as isize));
                for ch in 0..c {
                    let mut s = [0f32; 16];
                    for j in 0..4 {
                        let (d0, d1, d2, d3) =
                            (d[j][ch], d[4 + j][ch], d[8 + j][ch], d[12 + j][ch]);
                        s[j] = d0 - d2;
                        s[4 + j] = d1 + d2;
                        s[8 + j] = d2 - d1;
                        s[12 + j] = d1 - d3;
                    }
                    for i in 0..4 {
                        let (s0, s1, s2, s3) = (s[4 * i], s[4 * i + 1], s[4 * i + 2], s[4 * i + 3]);
                        dst[(4 * i) * c + ch] = s0 - s2;
                        dst[(4 * i + 1) * c + ch] = s1 + s2;
                        dst[(4 * i + 2) * c + ch] = s2 - s1;
                        dst[(4 * i + 3) * c + ch] = s1 - s3;
                    }
                }
            }
        });
    v
}

/// The outputs A^T M A of every tile, A^T = [1 1 1 0; 0 1 -1 -1], into [B, H, W, K]; the
/// bias and ReLU applied on the way.
fn output_transform(
    g: Geometry,
    m: &[f32],
    k: usize,
    epilogue: Option<(&[f32], bool)>,
    out: &mut [f32],
) {
    let (th, tw, tiles) = (g.tile_rows(), g.tile_cols(), g.tiles());
    // One task per output row: its tile row's two A^T rows, the one of this row's parity.
    out.par_chunks_mut((g.width * k).max(1))
        .enumerate()
        .for_each(|(row, dst_row)| {
            let (b, oy) = (row / g.height, row % g.height);
            let (ty, r) = (oy / 2, oy % 2);
            for tx in 0..tw {
                let t = (b * th + ty) * tw + tx;
                let mt: [&[f32]; 16] = std::array::from_fn(|xi| &m[(xi * tiles + t) * k..][..k]);
                let ox = 2 * tx;
                let pair = (g.width - ox).min(2);
                let dst = &mut dst_row[ox * k..(ox + pair) * k];
                for ch in 0..k {
                    // This output row of A^T M (4 values), then its two columns.
                    let q: [f32; 4] = std::array::from_fn(|j| {
                        let (m0, m1, m2, m3) =
                            (mt[j][ch], mt[4 + j][ch], mt[8 + j][ch], mt[12 + j][ch]);
                        if r == 0 {
                            m0 + m1 + m2
                        } else {
                            m1 - m2 - m3
                        }
                    });
                    let y = [q[0] + q[1] + q[2], q[1] - q[2] - q[3]];
                    for (s, value) in y.into_iter().take(pair).enumerate() {
                        let value = match epilogue {
                            Some((bias, relu)) => {
                                let t = value + bias[ch];
                                if relu {
                                    t.max(0.0)
                                } else {
                                    t
                                }
                            }
                            None => value,
                        };
                        dst[s * k + ch] = value;
                    }
                }
            }
        });
}

/// The convolution (or an input gradient) as a candle operation on a channels-last image,
/// without a backward of its own: the convolution operation it serves has the backward.
pub struct Winograd {
    pub weight: Arc<Transformed>,
}

impl CustomOp1 for Winograd {
    fn name(&self) -> &'static str {
        "conv3x3-winograd"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> candle_core::Result<(CpuStorage, Shape)> {
        let CpuStorage::F32(v) = s else {
            bail!("winograd: float32 input expected")
        };
        let Some((start, end)) = l.contiguous_offsets() else {
            bail!("winograd: contiguous input expected")
        };
        let &[batch, height, width, c] = l.dims() else {
            bail!(
                "winograd: [B, H, W, C] input expected, found {:?}",
                l.dims()
            )
        };
        if c != self.weight.channels {
            bail!(
                "winograd: {c} input channels for a weight of {}",
                self.weight.channels
            )
        }
        let g = Geometry {
            batch,
            height,
            width,
        };
        let y = conv3x3(g, &v[start..end], &self.weight, None);
        Ok((
            CpuStorage::F32(y),
            Shape::from((batch, height, width, self.weight.outputs)),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::{direct_conv, random, worst};

    fn direct(g: Geometry, x: &[f32], w: &[f32], c: usize, k: usize) -> Vec<f32> {
        direct_conv(x, (g.batch, g.height, g.width, c), w, k, (3, 1, 1))
    }

    const SHAPES: [(usize, usize, usize, usize, usize); 7] = [
        // batch, height, width, channels, outputs: odd sizes (a half tile at the edge), a
        // single pixel, ResNet's smallest maps and a wider one.
        (2, 5, 3, 3, 4),
        (1, 1, 1, 2, 3),
        (3, 2, 2, 5, 7),
        (1, 4, 4, 16, 8),
        (2, 7, 8, 9, 6),
        (1, 16, 16, 64, 64),
        // Blocked: 17 images of 64 tiles, blocks of 4 images and a last one of 1.
        (17, 15, 16, 3, 5),
    ];

    #[test]
    fn agrees_with_the_convolutions_definition() {
        for (i, &(batch, height, width, c, k)) in SHAPES.iter().enumerate() {
            let g = Geometry {
                batch,
                height,
                width,
            };
            let x = random(batch * height * width * c, 2 * i as u64);
            let w = random(k * c * 9, 2 * i as u64 + 1);
            let t = Transformed::new(&w, k, c).expect("weight size");
            let y = conv3x3(g, &x, &t, None);
            let want = direct(g, &x, &w, c, k);
            let err = worst(&y, &want);
            assert!(err < 1e-4 * (c as f32).sqrt(), "{g:?} c {c} k {k}: {err}");
            // The bias and ReLU on the way out.
            let bias = random(k, 99);
            let y = conv3x3(g, &x, &t, Some((&bias, true)));
            let want: Vec<f32> = want
                .iter()
                .enumerate()
                .map(|(j, v)| (v + bias[j % k]).max(0.0))
                .collect();
            assert!(
                worst(&y, &want) < 1e-4 * (c as f32).sqrt(),
                "{g:?} with bias"
            );
        }
    }

    #[test]
    fn input_gradient_is_the_adjoint_of_the_convolution() {
        // <conv(x), dy> = <x, conv^T(dy)> for every x and dy: the transposed kernel is right.
        for (i, &(batch, height, width, c, k)) in SHAPES.iter().enumerate() {
            let g = Geometry {
                batch,
                height,
                width,
            };
            let x = random(batch * height * width * c, 10 + i as u64);
            let dy = random(batch * height * width * k, 20 + i as u64);
            let w = random(k * c * 9, 30 + i as u64);
            let y = direct(g, &x, &w, c, k);
            let t = Transformed::for_input_gradient(&w, k, c).expect("weight size");
            assert_eq!(t.outputs(), c);
            let dx = conv3x3(g, &dy, &t, None);
            let dot = |a: &[f32], b: &[f32]| {
                a.iter()
                    .zip(b)
                    .map(|(p, q)| *p as f64 * *q as f64)
                    .sum::<f64>()
            };
            let (lhs, rhs) = (dot(&y, &dy), dot(&x, &dx));
            assert!(
                (lhs - rhs).abs() < 1e-3 * (1.0 + lhs.abs()),
                "{g:?}: {lhs} vs {rhs}"
            );
        }
    }

    #[test]
    fn same_bytes_with_any_thread_count() {
        let g = Geometry {
            batch: 2,
            height: 9,
            width: 6,
        };
        let (c, k) = (24, 40);
        let x = random(2 * 9 * 6 * c, 7);
        let t = Transformed::new(&random(k * c * 9, 8), k, c).expect("weight size");
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool")
                .install(|| conv3x3(g, &x, &t, None))
        };
        let one = run(1);
        assert!(one.iter().any(|v| *v != 0.0));
        assert_eq!(one, run(2));
        assert_eq!(one, run(3));
    }

    #[test]
    fn a_weight_of_the_wrong_size_is_refused() {
        assert!(Transformed::new(&[0.0; 17], 1, 2).is_none());
        assert!(Transformed::for_input_gradient(&[0.0; 19], 2, 1).is_none());
    }
}
