//! 3x3 convolutions of stride 1 and padding 1 (13 of the 16 3x3 convolutions of a ResNet-18
//! encoder, and the input gradient of each) by Winograd's minimal filtering (Lavin and Gray,
//! "Fast Algorithms for Convolutional Neural Networks", CVPR 2016). Each m x m block of outputs
//! comes from its (m + 2) x (m + 2) input tile d as A^T [(G g G^T) . (B^T d B)] A, so the sums
//! over the input channels become (m + 2)^2 matrix multiplies [tiles, C] x [C, K], and there is
//! no patch matrix 9 times the size of the input. F(4x4, 3x3) (36 multiplications per 16
//! outputs and channel pair, 4 times fewer than the patch-matrix convolution's 144) on maps of
//! at least 4 x 4; F(2x2, 3x3) (16 per 4 outputs, 2.25 times fewer) on smaller ones, where a
//! 6 x 6 tile would be mostly padding. F(4x4, 3x3)'s transforms (points 0, +-1, +-2) lose a
//! few more bits in float32: about 1e-6 relative on ResNet's maps, checked in the tests.
//!
//! Channels-last throughout ([B, H, W, C] in, [B, H, W, K] out): the transforms run along
//! contiguous channel vectors, eight lanes at a time; the multiplies are [`tile_products`]'. No
//! value's arithmetic depends on the thread count, so neither do the bytes.

use crate::conv::with_values;
use crate::fold::ChannelAffine;
use crate::tile_products::{self, Products};
use candle_core::{bail, CpuStorage, CustomOp1, Layout, Shape, Tensor};
use rayon::prelude::*;
use std::cell::RefCell;
use std::ops::{Add, Mul, Sub};
use std::sync::{Arc, OnceLock};

/// Whether a convolution's geometry is the one this module computes.
pub fn applies(kernel: usize, stride: usize, padding: usize) -> bool {
    kernel == 3 && stride == 1 && padding == 1
}

/// Fewer 2x2 output blocks than this and the multiplies are too thin: each reads its whole
/// [C, K] weight for a few rows. Measured with `examples/conv_speed` on 2 threads, the last
/// stage's 3x3 convolution (2 x 2 maps of 512 channels) took 4.7-6.1 ms by Winograd against
/// 11-14 ms unfolded on 56 maps, 1.3-1.9 against 6.6-7.5 ms on 16 (with the products of
/// [`tile_products`]; the general multiply it replaced was slower on thin ones).
pub const MIN_TILES: usize = 16;

/// The Winograd tile: F(m x m, 3x3) on input tiles of (m + 2) x (m + 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tile {
    /// F(2x2, 3x3), 4x4 input tiles.
    F2,
    /// F(4x4, 3x3), 6x6 input tiles.
    F4,
}

impl Tile {
    /// The tile for an H x W map: F(4x4) once both sides have at least 4 pixels.
    pub fn for_map(height: usize, width: usize) -> Tile {
        if height >= 4 && width >= 4 {
            Tile::F4
        } else {
            Tile::F2
        }
    }
    /// Outputs per tile side.
    pub fn m(self) -> usize {
        match self {
            Tile::F2 => 2,
            Tile::F4 => 4,
        }
    }
    /// Transform elements per tile ((m + 2)^2): the number of multiplies.
    pub fn elements(self) -> usize {
        (self.m() + 2) * (self.m() + 2)
    }
}

/// Channel lanes the transforms work on together (one AVX register of float32).
const LANES: usize = 8;

/// Eight channels' values of one transform element.
#[derive(Clone, Copy)]
struct Lanes([f32; LANES]);

impl Lanes {
    const ZERO: Lanes = Lanes([0.0; LANES]);
    /// `n` values from `s` (the rest zero). A whole register's worth is a fixed-size copy
    /// (one vector load); only a partial one needs a copy of variable length.
    #[inline(always)]
    fn load(s: &[f32], n: usize) -> Lanes {
        if n == LANES {
            if let Some(l) = s.first_chunk::<LANES>() {
                return Lanes(*l);
            }
        }
        let mut l = [0f32; LANES];
        l[..n].copy_from_slice(&s[..n]);
        Lanes(l)
    }
    #[inline(always)]
    fn store(self, d: &mut [f32], n: usize) {
        if n == LANES {
            if let Some(l) = d.first_chunk_mut::<LANES>() {
                *l = self.0;
                return;
            }
        }
        d[..n].copy_from_slice(&self.0[..n]);
    }
}

impl Add for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn add(self, o: Lanes) -> Lanes {
        Lanes(std::array::from_fn(|i| self.0[i] + o.0[i]))
    }
}

impl Sub for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn sub(self, o: Lanes) -> Lanes {
        Lanes(std::array::from_fn(|i| self.0[i] - o.0[i]))
    }
}

impl Mul for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn mul(self, o: Lanes) -> Lanes {
        Lanes(std::array::from_fn(|i| self.0[i] * o.0[i]))
    }
}

impl Mul<f32> for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn mul(self, s: f32) -> Lanes {
        Lanes(std::array::from_fn(|i| self.0[i] * s))
    }
}

/// What the one-dimensional transforms compute on: a float, or eight.
trait Value: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<f32, Output = Self> {}
impl<T: Copy + Add<Output = T> + Sub<Output = T> + Mul<f32, Output = T>> Value for T {}

// The one-dimensional transforms; each two-dimensional one applies its matrix along the tile's
// columns, then along its rows.

/// B^T d, B^T = [1 0 -1 0; 0 1 1 0; 0 -1 1 0; 0 1 0 -1].
#[inline(always)]
fn input_f2<T: Value>([d0, d1, d2, d3]: [T; 4]) -> [T; 4] {
    [d0 - d2, d1 + d2, d2 - d1, d1 - d3]
}

/// B^T d, B^T = [4 0 -5 0 1 0; 0 -4 -4 1 1 0; 0 4 -4 -1 1 0; 0 -2 -1 2 1 0; 0 2 -1 -2 1 0;
/// 0 4 0 -5 0 1].
#[inline(always)]
fn input_f4<T: Value>([d0, d1, d2, d3, d4, d5]: [T; 6]) -> [T; 6] {
    let (a, b) = (d4 - d2 * 4.0, d3 - d1 * 4.0);
    let (c, e) = (d4 - d2, (d3 - d1) * 2.0);
    [
        d0 * 4.0 - d2 * 5.0 + d4,
        a + b,
        a - b,
        c + e,
        c - e,
        d1 * 4.0 - d3 * 5.0 + d5,
    ]
}

/// G g, G = [1 0 0; .5 .5 .5; .5 -.5 .5; 0 0 1].
#[inline(always)]
fn kernel_f2<T: Value>([g0, g1, g2]: [T; 3]) -> [T; 4] {
    [g0, (g0 + g1 + g2) * 0.5, (g0 - g1 + g2) * 0.5, g2]
}

/// G g, G = [1/4 0 0; -1/6 -1/6 -1/6; -1/6 1/6 -1/6; 1/24 1/12 1/6; 1/24 -1/12 1/6; 0 0 1].
#[inline(always)]
fn kernel_f4<T: Value>([g0, g1, g2]: [T; 3]) -> [T; 6] {
    let (s, t) = (g0 + g2, g0 * (1.0 / 24.0) + g2 * (1.0 / 6.0));
    [
        g0 * 0.25,
        (s + g1) * (-1.0 / 6.0),
        (s - g1) * (-1.0 / 6.0),
        t + g1 * (1.0 / 12.0),
        t - g1 * (1.0 / 12.0),
        g2,
    ]
}

/// A^T m, A^T = [1 1 1 0; 0 1 -1 -1].
#[inline(always)]
fn output_f2<T: Value>([m0, m1, m2, m3]: [T; 4]) -> [T; 2] {
    [m0 + m1 + m2, m1 - m2 - m3]
}

/// A^T m, A^T = [1 1 1 1 1 0; 0 1 -1 2 -2 0; 0 1 1 4 4 0; 0 1 -1 8 -8 1].
#[inline(always)]
fn output_f4<T: Value>([m0, m1, m2, m3, m4, m5]: [T; 6]) -> [T; 4] {
    let (a, b) = (m1 + m2, m1 - m2);
    let (c, e) = (m3 + m4, m3 - m4);
    [m0 + a + c, b + e * 2.0, a + c * 4.0, b + e * 8.0 + m5]
}

/// A 3x3 weight made ready for the Winograd convolution: per tile size, made on first use
/// from the weight itself, G g G^T of every kernel g: the right-hand sides U[xi] [C, K] of the
/// multiplies (element xi = (m + 2) * row + column), packed for [`tile_products`].
pub struct Transformed {
    /// [K, C, 3, 3], torchvision's layout (for an input gradient: of the convolution whose
    /// input gradient this is, [C, K, 3, 3]). Read in place: no copy of it is kept.
    weight: Tensor,
    /// Whether this is the input gradient's weight: each kernel of `weight` transposed (input
    /// and output channels swapped) and turned by 180 degrees.
    gradient: bool,
    channels: usize,
    outputs: usize,
    f2: OnceLock<Vec<f32>>,
    f4: OnceLock<Vec<f32>>,
}

impl Transformed {
    /// `weight` [K, C, 3, 3] (torchvision's layout, float32 on the CPU, contiguous) for the
    /// convolution itself; None for another shape or storage.
    pub fn new(weight: Tensor) -> Option<Transformed> {
        let &[outputs, channels, 3, 3] = weight.dims() else {
            return None;
        };
        Self::of(weight, false, channels, outputs)
    }

    /// The weight of the input gradient of `weight` [K, C, 3, 3]'s convolution: the gradient
    /// of the output (K channels) correlated with each kernel turned by 180 degrees, C outputs.
    pub fn for_input_gradient(weight: Tensor) -> Option<Transformed> {
        let &[k, c, 3, 3] = weight.dims() else {
            return None;
        };
        Self::of(weight, true, k, c)
    }

    fn of(weight: Tensor, gradient: bool, channels: usize, outputs: usize) -> Option<Self> {
        // Checked once: a tensor keeps its dtype, device and layout.
        with_values(&weight, |_| ()).ok()?;
        Some(Transformed {
            weight,
            gradient,
            channels,
            outputs,
            f2: OnceLock::new(),
            f4: OnceLock::new(),
        })
    }

    /// The right-hand sides for `tile`, made on first use.
    pub fn u(&self, tile: Tile) -> &[f32] {
        let made = |u: Vec<f32>, t0: std::time::Instant| {
            tracing::trace!(
                ?tile,
                channels = self.channels,
                outputs = self.outputs,
                seconds = t0.elapsed().as_secs_f64(),
                "winograd weight transformed"
            );
            u
        };
        match tile {
            Tile::F2 => self.f2.get_or_init(|| {
                let t0 = std::time::Instant::now();
                made(self.build(kernel_f2::<Lanes>), t0)
            }),
            Tile::F4 => self.f4.get_or_init(|| {
                let t0 = std::time::Instant::now();
                made(self.build(kernel_f4::<Lanes>), t0)
            }),
        }
    }

    /// G g G^T of every kernel, `g1` the one-dimensional G, packed by
    /// [`tile_products::u_index`] (padding zero).
    fn build<const A: usize>(&self, g1: impl Fn([Lanes; 3]) -> [Lanes; A] + Sync) -> Vec<f32> {
        const PANEL: usize = tile_products::PANEL;
        const HALVES: usize = PANEL / LANES;
        const _: () = assert!(PANEL.is_multiple_of(LANES), "a panel is whole registers");
        let (channels, outputs, aa) = (self.channels, self.outputs, A * A);
        let mut u = vec![0f32; tile_products::u_len(aa, channels, outputs)];
        let shared = tile_products::Shared(u.as_mut_ptr());
        let built = with_values(&self.weight, |w| {
            // One task per panel of 16 output channels, the panel's kernels of one input
            // channel at a time as lanes (16 runs of the weight read along the channels; for
            // the gradient, one run of 16 neighbouring kernels), each element's 16 values one
            // row of the panel.
            (0..outputs.div_ceil(PANEL)).into_par_iter().for_each(|p| {
                let k0 = p * PANEL;
                for c in 0..channels {
                    // g[tap][half] the 3x3 kernels of output channels k0.. (zeros past K).
                    let mut g = [[Lanes::ZERO; HALVES]; 9];
                    for kk in 0..(outputs - k0).min(PANEL) {
                        let (k, (h, lane)) = (k0 + kk, (kk / LANES, kk % LANES));
                        if self.gradient {
                            let src = &w[(c * outputs + k) * 9..][..9];
                            for (tap, v) in src.iter().rev().enumerate() {
                                g[tap][h].0[lane] = *v;
                            }
                        } else {
                            let src = &w[(k * channels + c) * 9..][..9];
                            for (tap, v) in src.iter().enumerate() {
                                g[tap][h].0[lane] = *v;
                            }
                        }
                    }
                    for h in 0..HALVES {
                        // Columns of G g, then its rows times G^T.
                        let cols: [[Lanes; A]; 3] =
                            std::array::from_fn(|j| g1([g[j][h], g[3 + j][h], g[6 + j][h]]));
                        let [c0, c1, c2] = &cols;
                        for (i, ((a, b), d)) in c0.iter().zip(c1).zip(c2).enumerate() {
                            for (j, value) in g1([*a, *b, *d]).iter().enumerate() {
                                let at =
                                    tile_products::u_index(A * i + j, c, k0, channels, outputs);
                                // SAFETY: the panel's row of element A i + j and channel c
                                // lies inside `u` (whole panels, padded), and only task p
                                // writes its panel's rows; nothing reads `u` until all ran.
                                let row = unsafe {
                                    std::slice::from_raw_parts_mut(shared.get().add(at), PANEL)
                                };
                                value.store(&mut row[h * LANES..], LANES);
                            }
                        }
                    }
                }
            })
        });
        debug_assert!(built.is_ok(), "checked when made");
        u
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
    pub fn tile(&self) -> Tile {
        Tile::for_map(self.height, self.width)
    }
    fn tile_rows(&self) -> usize {
        self.height.div_ceil(self.tile().m())
    }
    fn tile_cols(&self) -> usize {
        self.width.div_ceil(self.tile().m())
    }
    pub fn tiles(&self) -> usize {
        self.batch * self.tile_rows() * self.tile_cols()
    }
    /// Whether the convolution has enough outputs for the Winograd multiplies to pay
    /// ([`MIN_TILES`] blocks of 2x2).
    pub fn enough_tiles(&self) -> bool {
        self.batch * self.height.div_ceil(2) * self.width.div_ceil(2) >= MIN_TILES
    }
}

/// Transform elements (tiles times (m + 2)^2) per block of whole images, where a convolution
/// has at least [`BLOCKED_MIN_ELEMENTS`]: the block's transformed input and products (about 2
/// MB each at 64 channels) stay in the caches between the transforms and the multiplies (on 2
/// threads, the 16 x 16 maps of 64 channels of a batch of 64 patches ran at 13 GFLOP/s
/// direct-equivalent unblocked by F(2x2), 24-27 in blocks of 4096 elements; by F(4x4) at 45-48
/// unblocked, 56-59 in blocks of 4096, 65 in blocks of 8192 and 48-49 in blocks of 16384).
/// The most a block holds: a convolution takes as many blocks as that needs, rounded up to a
/// multiple of the thread count so that each thread has as many (each block is one task).
/// No value's arithmetic depends on the block it falls in, so neither do the bytes.
pub const BLOCK_ELEMENTS: usize = 8192;
pub const BLOCKED_MIN_ELEMENTS: usize = 4 * BLOCK_ELEMENTS;

/// The convolution of `x` [B, H, W, C] (contiguous) with `w`, stride 1, padding 1: [B, H, W, K],
/// plus `bias` per output channel and then a ReLU if asked.
pub fn conv3x3(
    g: Geometry,
    x: &[f32],
    w: &Transformed,
    epilogue: Option<(&ChannelAffine, bool)>,
) -> Vec<f32> {
    let (c, k) = (w.channels, w.outputs);
    // The transforms made here if this is their first use, by every thread: a block of a
    // blocked convolution asking for them would make them on one while the others wait.
    w.u(g.tile());
    let pixels = g.height * g.width;
    let mut out = vec![0f32; g.batch * pixels * k];
    let elements = g.tile().elements();
    if g.tiles() * elements < BLOCKED_MIN_ELEMENTS || pixels == 0 {
        conv3x3_into(g, x, w, epilogue, &mut out, true);
        return out;
    }
    let per_image = g.tile_rows() * g.tile_cols() * elements;
    let most = (BLOCK_ELEMENTS / per_image).max(1);
    let threads = rayon::current_num_threads().max(1);
    let blocks = g.batch.div_ceil(most).next_multiple_of(threads);
    let images = g.batch.div_ceil(blocks).max(1);
    out.par_chunks_mut(images * pixels * k)
        .zip(x.par_chunks(images * pixels * c))
        .for_each(|(dst, xb)| {
            let gb = Geometry {
                batch: xb.len() / (pixels * c),
                ..g
            };
            conv3x3_into(gb, xb, w, epilogue, dst, false);
        });
    out
}

/// [`conv3x3`] over all of `x` at once, into `out` [B, H, W, K]; on the pool's threads where
/// `parallel`, else on this one (a block of a blocked convolution is one task: tasks inside it
/// only cost the pool's scheduling).
fn conv3x3_into(
    g: Geometry,
    x: &[f32],
    w: &Transformed,
    epilogue: Option<(&ChannelAffine, bool)>,
    out: &mut [f32],
    parallel: bool,
) {
    let elements = g.tile().elements();
    let mut v = scratch(g.tiles() * elements * w.channels);
    let mut m = scratch(elements * g.tiles() * w.outputs);
    match g.tile() {
        Tile::F2 => {
            input_transform::<4>(g, x, w.channels, input_f2::<Lanes>, &mut v, parallel);
            multiply(g, &v, w, &mut m, parallel);
            output_transform::<4, 2>(g, &m, w.outputs, epilogue, out, output_f2, parallel)
        }
        Tile::F4 => {
            input_transform::<6>(g, x, w.channels, input_f4::<Lanes>, &mut v, parallel);
            multiply(g, &v, w, &mut m, parallel);
            output_transform::<6, 4>(g, &m, w.outputs, epilogue, out, output_f4, parallel)
        }
    }
    give_back(v);
    give_back(m);
}

thread_local! {
    /// Buffers of earlier convolutions on this thread (at most [`SCRATCH_KEPT`]).
    static SCRATCH: RefCell<Vec<Vec<f32>>> = const { RefCell::new(Vec::new()) };
}
/// Buffers kept per thread: a convolution's transformed input and products.
const SCRATCH_KEPT: usize = 2;

/// A buffer of `n` values, from an earlier call where one is kept: the transformed input and
/// the products are written whole before they are read, so a call needs neither zeros nor
/// fresh pages (memset fell from 5.1 to 2.8 % of a `costmap` run's cycles). Its values are
/// those of whatever used it last.
fn scratch(n: usize) -> Vec<f32> {
    let mut v = SCRATCH.with(|s| s.borrow_mut().pop()).unwrap_or_default();
    v.resize(n, 0.0);
    v
}

/// Keeps `v` for a later [`scratch`] on this thread.
fn give_back(v: Vec<f32>) {
    SCRATCH.with(|s| {
        let mut kept = s.borrow_mut();
        if kept.len() < SCRATCH_KEPT {
            kept.push(v);
        }
    });
}

/// M[t, xi] = V[t, xi] U[xi] for every tile and transform element, into `m` [tiles, (m + 2)^2,
/// K] (every value written, none read).
fn multiply(g: Geometry, v: &[f32], w: &Transformed, m: &mut [f32], parallel: bool) {
    let p = Products {
        tiles: g.tiles(),
        elements: g.tile().elements(),
        channels: w.channels,
        outputs: w.outputs,
    };
    tile_products::multiply(p, v, w.u(g.tile()), m, parallel);
}

/// `f(i, chunk)` for every chunk of `size` values of `s`: on the pool's threads where
/// `parallel`, else in order on this one.
fn each_chunk(
    parallel: bool,
    s: &mut [f32],
    size: usize,
    f: impl Fn(usize, &mut [f32]) + Sync + Send,
) {
    let size = size.max(1);
    if parallel {
        s.par_chunks_mut(size)
            .enumerate()
            .for_each(|(i, c)| f(i, c));
    } else {
        s.chunks_mut(size).enumerate().for_each(|(i, c)| f(i, c));
    }
}

/// V [tiles, A^2, C] into `v` (every value written): B^T d B of every A x A tile d (zeros
/// outside the image, the padding), `b1` the one-dimensional B^T.
fn input_transform<const A: usize>(
    g: Geometry,
    x: &[f32],
    c: usize,
    b1: impl Fn([Lanes; A]) -> [Lanes; A] + Sync + Send,
    v: &mut [f32],
    parallel: bool,
) {
    let (th, tw, m) = (g.tile_rows(), g.tile_cols(), g.tile().m());
    let aa = A * A;
    let zero = vec![0f32; c];
    // One task per row of tiles of one image.
    each_chunk(parallel, v, tw * aa * c, |row, dst_row| {
        let (b, ty) = (row / th, row % th);
        let pixel = |iy: isize, ix: isize| -> &[f32] {
            if iy < 0 || ix < 0 || iy as usize >= g.height || ix as usize >= g.width {
                &zero
            } else {
                &x[((b * g.height + iy as usize) * g.width + ix as usize) * c..][..c]
            }
        };
        for (tx, dst) in dst_row.chunks_exact_mut(aa * c).enumerate() {
            let (y0, x0) = ((m * ty) as isize - 1, (m * tx) as isize - 1);
            let mut d: [[&[f32]; A]; A] = [[&zero[..]; A]; A];
            for (i, d_row) in d.iter_mut().enumerate() {
                for (j, p) in d_row.iter_mut().enumerate() {
                    *p = pixel(y0 + i as isize, x0 + j as isize);
                }
            }
            for ch in (0..c).step_by(LANES) {
                let n = (c - ch).min(LANES);
                // Columns of B^T d, then its rows times B.
                let mut t = [[Lanes::ZERO; A]; A];
                for j in 0..A {
                    let mut col = [Lanes::ZERO; A];
                    for i in 0..A {
                        col[i] = Lanes::load(&d[i][j][ch..], n);
                    }
                    let col = b1(col);
                    for i in 0..A {
                        t[i][j] = col[i];
                    }
                }
                for (i, t_row) in t.iter().enumerate() {
                    let row = b1(*t_row);
                    for (j, value) in row.iter().enumerate() {
                        value.store(&mut dst[(A * i + j) * c + ch..], n);
                    }
                }
            }
        }
    });
}

/// The outputs A^T M A of every tile (`mm` [tiles, A^2, K]) into [B, H, W, K] (`a1` the
/// one-dimensional A^T, A x A elements to M x M outputs); the bias and ReLU applied on the way.
fn output_transform<const A: usize, const M: usize>(
    g: Geometry,
    mm: &[f32],
    k: usize,
    epilogue: Option<(&ChannelAffine, bool)>,
    out: &mut [f32],
    a1: fn([Lanes; A]) -> [Lanes; M],
    parallel: bool,
) {
    let (th, tw) = (g.tile_rows(), g.tile_cols());
    let row_len = g.width * k;
    // One task per image; its rows of tiles in turn, M output rows each (fewer at the bottom).
    each_chunk(parallel, out, g.height * row_len, |b, image| {
        for (ty, rows) in image.chunks_mut((M * row_len).max(1)).enumerate() {
            let rows_here = (rows.len() / row_len.max(1)).min(M);
            for tx in 0..tw {
                let t = (b * th + ty) * tw + tx;
                let tile_m = &mm[t * A * A * k..][..A * A * k];
                let ox = M * tx;
                let cols_here = (g.width - ox).min(M);
                for ch in (0..k).step_by(LANES) {
                    let n = (k - ch).min(LANES);
                    // Columns of A^T M, then its rows times A.
                    let mut cols = [[Lanes::ZERO; A]; M];
                    for j in 0..A {
                        let mut col = [Lanes::ZERO; A];
                        for i in 0..A {
                            col[i] = Lanes::load(&tile_m[(A * i + j) * k + ch..], n);
                        }
                        let col = a1(col);
                        for r in 0..M {
                            cols[r][j] = col[r];
                        }
                    }
                    let affine = epilogue.map(|(a, relu)| {
                        let scale = Lanes::load(&a.scale[ch..], n);
                        (scale, Lanes::load(&a.shift[ch..], n), relu)
                    });
                    for (r, cols_r) in cols.iter().enumerate().take(rows_here) {
                        let y = a1(*cols_r);
                        for (s, value) in y.iter().enumerate().take(cols_here) {
                            let mut value = *value;
                            if let Some((scale, shift, relu)) = affine {
                                value = value * scale + shift;
                                if relu {
                                    value = Lanes(value.0.map(|v| v.max(0.0)));
                                }
                            }
                            value.store(&mut rows[r * row_len + (ox + s) * k + ch..], n);
                        }
                    }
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
    use candle_core::Device;

    /// The weight [K, C, 3, 3] of values `w`.
    fn tensor(w: &[f32], k: usize, c: usize) -> Tensor {
        Tensor::from_slice(w, (k, c, 3, 3), &Device::Cpu).expect("weight")
    }

    fn direct(g: Geometry, x: &[f32], w: &[f32], c: usize, k: usize) -> Vec<f32> {
        direct_conv(x, (g.batch, g.height, g.width, c), w, k, (3, 1, 1))
    }

    const SHAPES: [(usize, usize, usize, usize, usize); 10] = [
        // batch, height, width, channels, outputs: odd sizes (a half tile at the edge), a
        // single pixel, ResNet's smallest maps and a wider one.
        (2, 5, 3, 3, 4),
        (1, 1, 1, 2, 3),
        (3, 2, 2, 5, 7),
        (1, 4, 4, 16, 8),
        (2, 7, 8, 9, 6),
        (1, 16, 16, 64, 64),
        // F(4x4), blocked: 60 images of 16 tiles, blocks of 14 images and a last one of 4.
        (60, 15, 16, 3, 5),
        // F(2x2), blocked: 600 images of 4 tiles, blocks of 128 images and a last one of 88.
        (600, 3, 3, 2, 3),
        // F(4x4) beside F(2x2): a map of 4 x 3.
        (2, 4, 3, 6, 5),
        (2, 6, 9, 10, 12),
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
            let t = Transformed::new(tensor(&w, k, c)).expect("weight size");
            let y = conv3x3(g, &x, &t, None);
            let want = direct(g, &x, &w, c, k);
            let err = worst(&y, &want);
            assert!(err < 1e-4 * (c as f32).sqrt(), "{g:?} c {c} k {k}: {err}");
            // The bias and ReLU on the way out.
            let affine = ChannelAffine {
                scale: random(k, 98),
                shift: random(k, 99),
            };
            let y = conv3x3(g, &x, &t, Some((&affine, true)));
            let want: Vec<f32> = want
                .iter()
                .enumerate()
                .map(|(j, v)| (v * affine.scale[j % k] + affine.shift[j % k]).max(0.0))
                .collect();
            assert!(
                worst(&y, &want) < 1e-4 * (c as f32).sqrt(),
                "{g:?} with the affine map"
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
            let t = Transformed::for_input_gradient(tensor(&w, k, c)).expect("weight size");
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
        let t = Transformed::new(tensor(&random(k * c * 9, 8), k, c)).expect("weight size");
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
    fn a_weight_of_another_shape_or_dtype_is_refused() {
        let w = |dims: &[usize]| Tensor::zeros(dims, candle_core::DType::F32, &Device::Cpu);
        assert!(Transformed::new(w(&[1, 2, 3, 2]).expect("zeros")).is_none());
        assert!(Transformed::for_input_gradient(w(&[2, 1, 5]).expect("zeros")).is_none());
        let f64s = Tensor::zeros((1, 2, 3, 3), candle_core::DType::F64, &Device::Cpu);
        assert!(Transformed::new(f64s.expect("zeros")).is_none());
    }
}
