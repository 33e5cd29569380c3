//! The products of the Winograd convolution, M[t, e] = V[t, e] U[e] for every tile t and
//! transform element e: per element one multiply [tiles, C] x [C, K], all of them small (16 x
//! 16 maps give 224 tiles of 64 channels per block, 2 x 2 maps 64 tiles of 512). A general
//! matrix multiply packs both operands on every call; here the operands are laid out so that
//! none needs packing on the way: V [tiles, E, C] as the input transform writes it (a tile's C
//! values contiguous), U packed once with the weight as [E, K / 16, C, 16] (each element's
//! right-hand side in panels of 16 output channels, a panel's C rows contiguous, the last
//! panel padded with zeros; see [`u_index`]), and M [tiles, E, K] (a tile's outputs together
//! for the output transform).
//!
//! Every value is the fused multiply-add of its C products in channel order, starting from
//! zero, whichever kernel computes it (the AVX2 one on 6 x 16 blocks, the scalar one on the
//! rest and on processors without FMA): the bytes depend neither on the thread count nor on
//! where a value falls in the blocks.

use rayon::prelude::*;

/// The sizes of one set of products.
#[derive(Clone, Copy, Debug)]
pub struct Products {
    pub tiles: usize,
    /// Transform elements E ((m + 2)^2).
    pub elements: usize,
    /// Input channels C.
    pub channels: usize,
    /// Output channels K.
    pub outputs: usize,
}

/// Output channels per block of the AVX2 kernel (two registers).
pub const PANEL: usize = 16;
/// Tiles per block of the AVX2 kernel.
const ROWS: usize = 6;

/// Output channels per panel of U, padded to a whole panel.
fn panels(outputs: usize) -> usize {
    outputs.div_ceil(PANEL)
}

/// The length of a packed U of `elements` x [channels, outputs].
pub fn u_len(elements: usize, channels: usize, outputs: usize) -> usize {
    elements * panels(outputs) * channels * PANEL
}

/// Where U[xi][c, k] lies in a packed U of [channels, outputs] per element.
#[inline(always)]
pub fn u_index(xi: usize, c: usize, k: usize, channels: usize, outputs: usize) -> usize {
    ((xi * panels(outputs) + k / PANEL) * channels + c) * PANEL + k % PANEL
}

/// A buffer's pointer that parallel tasks share, each writing only places of its own (here
/// an element's rows of M, in the Winograd weight's build a panel of U).
#[derive(Clone, Copy)]
pub(crate) struct Shared(pub(crate) *mut f32);
// SAFETY: only for tasks that write disjoint places, and nothing reads the buffer meanwhile.
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

impl Shared {
    /// The pointer (a method, so that a closure captures the whole `Shared`).
    pub(crate) fn get(self) -> *mut f32 {
        self.0
    }
}

/// M [tiles, E, K] from V [tiles, E, C] and U packed by [`u_index`]: every value of `m`
/// written, none read. One task per transform element, on the pool's threads where
/// `parallel`, else in order on this one.
///
/// # Panics
/// If a buffer's length is not the one its sizes give (a programming error, not user data).
pub fn multiply(p: Products, v: &[f32], u: &[f32], m: &mut [f32], parallel: bool) {
    multiply_by(p, v, u, m, avx2_fma(), parallel)
}

/// [`multiply`] by the AVX2 kernel where `simd` (which the processor must have), else by the
/// scalar one.
fn multiply_by(p: Products, v: &[f32], u: &[f32], m: &mut [f32], simd: bool, parallel: bool) {
    let (t, e, c, k) = (p.tiles, p.elements, p.channels, p.outputs);
    assert_eq!(v.len(), t * e * c, "V's length");
    assert_eq!(u.len(), u_len(e, c, k), "U's length");
    assert_eq!(m.len(), t * e * k, "M's length");
    if t == 0 {
        return;
    }
    let out = Shared(m.as_mut_ptr());
    let task = |xi: usize| {
        // SAFETY: task xi writes M[t, xi, 0..K] for every t and nothing else: the tasks'
        // places are disjoint, all inside `m`, and nothing reads `m` while they run.
        unsafe { element(p, xi, v, u, out.get(), simd) }
    };
    if parallel {
        (0..e).into_par_iter().for_each(task);
    } else {
        (0..e).for_each(task);
    }
}

/// The products of element `xi`: M[t, xi, :] for every tile.
///
/// # Safety
/// `m` points to a buffer of tiles * E * K values of which this call may write M[., xi, .];
/// `simd` only where the processor has AVX2 and FMA.
unsafe fn element(p: Products, xi: usize, v: &[f32], u: &[f32], m: *mut f32, simd: bool) {
    let (c, k) = (p.channels, p.outputs);
    let (v_stride, m_stride) = (p.elements * c, p.elements * k);
    let v0 = &v[xi * c..];
    let u0 = &u[u_index(xi, 0, 0, c, k)..][..panels(k) * c * PANEL];
    let m0 = m.add(xi * k);
    if !simd {
        for t in 0..p.tiles {
            let vt = &v0[t * v_stride..][..c];
            for j in 0..k {
                let uj = &u0[(j / PANEL) * c * PANEL + j % PANEL..];
                let mut acc = 0f32;
                for (i, x) in vt.iter().enumerate() {
                    acc = x.mul_add(uj[i * PANEL], acc);
                }
                *m0.add(t * m_stride + j) = acc;
            }
        }
        return;
    }
    #[cfg(target_arch = "x86_64")]
    for panel in 0..panels(k) {
        let k0 = panel * PANEL;
        let up = u0.as_ptr().add(panel * c * PANEL);
        let width = (k - k0).min(PANEL);
        let mut t = 0;
        while t < p.tiles {
            let rows = (p.tiles - t).min(ROWS);
            let (vt, mt) = (v0.as_ptr().add(t * v_stride), m0.add(t * m_stride + k0));
            if width == PANEL {
                avx2::block(rows, vt, v_stride, up, c, mt, m_stride);
            } else {
                // The last panel is padded: whole rows into a buffer, the real columns out.
                let mut part = [0f32; ROWS * PANEL];
                avx2::block(rows, vt, v_stride, up, c, part.as_mut_ptr(), PANEL);
                for (r, row) in part.chunks_exact(PANEL).take(rows).enumerate() {
                    std::ptr::copy_nonoverlapping(row.as_ptr(), mt.add(r * m_stride), width);
                }
            }
            t += rows;
        }
    }
}

/// Whether this processor runs the AVX2 kernel.
fn avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    /// `rows` (1 to 6) tiles x 16 output channels: `v` that many rows of C values (row stride
    /// `v_stride`), `u` C rows of 16 (contiguous), into `m` rows of 16 (row stride
    /// `m_stride`).
    ///
    /// # Safety
    /// The processor has AVX2 and FMA, and every row named lies inside its buffer.
    pub unsafe fn block(
        rows: usize,
        v: *const f32,
        v_stride: usize,
        u: *const f32,
        c: usize,
        m: *mut f32,
        m_stride: usize,
    ) {
        match rows {
            6 => rows_of::<6>(v, v_stride, u, c, m, m_stride),
            5 => rows_of::<5>(v, v_stride, u, c, m, m_stride),
            4 => rows_of::<4>(v, v_stride, u, c, m, m_stride),
            3 => rows_of::<3>(v, v_stride, u, c, m, m_stride),
            2 => rows_of::<2>(v, v_stride, u, c, m, m_stride),
            _ => rows_of::<1>(v, v_stride, u, c, m, m_stride),
        }
    }

    /// [`block`] for R rows.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn rows_of<const R: usize>(
        v: *const f32,
        v_stride: usize,
        u: *const f32,
        c: usize,
        m: *mut f32,
        m_stride: usize,
    ) {
        let mut acc = [[_mm256_setzero_ps(); 2]; R];
        for i in 0..c {
            let u_row = u.add(i * 16);
            let (u0, u1) = (_mm256_loadu_ps(u_row), _mm256_loadu_ps(u_row.add(8)));
            for (r, a) in acc.iter_mut().enumerate() {
                let x = _mm256_broadcast_ss(&*v.add(r * v_stride + i));
                a[0] = _mm256_fmadd_ps(x, u0, a[0]);
                a[1] = _mm256_fmadd_ps(x, u1, a[1]);
            }
        }
        for (r, a) in acc.iter().enumerate() {
            let row = m.add(r * m_stride);
            _mm256_storeu_ps(row, a[0]);
            _mm256_storeu_ps(row.add(8), a[1]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::random;

    /// The definition: fused multiply-adds in channel order.
    fn definition(p: Products, v: &[f32], u: &[f32]) -> Vec<f32> {
        let (e, c, k) = (p.elements, p.channels, p.outputs);
        let mut m = vec![0f32; p.tiles * e * k];
        for t in 0..p.tiles {
            for xi in 0..e {
                for j in 0..k {
                    let mut acc = 0f32;
                    for i in 0..c {
                        acc = v[(t * e + xi) * c + i].mul_add(u[u_index(xi, i, j, c, k)], acc);
                    }
                    m[(t * e + xi) * k + j] = acc;
                }
            }
        }
        m
    }

    #[test]
    fn every_block_gives_the_definitions_bytes() {
        // Tiles that are not a multiple of 6, outputs that are not a multiple of 16, one
        // channel; thread counts 1 and 3, and the scalar kernel.
        for (i, &(tiles, elements, channels, outputs)) in [
            (13, 16, 9, 37),
            (6, 36, 64, 64),
            (1, 4, 1, 16),
            (7, 2, 3, 5),
            (0, 16, 4, 16),
        ]
        .iter()
        .enumerate()
        {
            let p = Products {
                tiles,
                elements,
                channels,
                outputs,
            };
            let v = random(tiles * elements * channels, 40 + i as u64);
            let u = random(u_len(elements, channels, outputs), 50 + i as u64);
            let want = definition(p, &v, &u);
            for (threads, simd) in [(1, avx2_fma()), (3, avx2_fma()), (2, false)] {
                let mut m = vec![f32::NAN; want.len()];
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .expect("pool")
                    .install(|| multiply_by(p, &v, &u, &mut m, simd, threads > 1));
                assert_eq!(m, want, "{p:?} on {threads} threads, simd {simd}");
            }
        }
    }
}
