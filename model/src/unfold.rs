//! Convolution as unfold (im2col) + matrix multiply: candle's CPU convolution backward goes
//! through a slow transposed convolution, while its matrix multiply is fast and differentiates.
//! `Im2Col` turns a channels-last image [B, H, W, C] into the patch matrix [B * Ho * Wo, C * k * k]
//! (column index c * k * k + ky * k + kx, the layout of a torchvision [Cout, C, k, k] weight), so
//! the product with the weight is the channels-last output [B, Ho, Wo, Cout] without a transpose;
//! its backward is `Col2Im`, which sums every patch entry back onto the pixel it came from.

use candle_core::{bail, CpuStorage, CustomOp1, Layout, Result, Shape, Tensor};
use rayon::prelude::*;

/// The sizes of one unfold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Unfold {
    pub batch: usize,
    pub channels: usize,
    pub height: usize,
    pub width: usize,
    pub kernel: usize,
    pub stride: usize,
    pub padding: usize,
}

impl Unfold {
    /// Output rows.
    pub fn out_height(&self) -> usize {
        (self.height + 2 * self.padding - self.kernel) / self.stride + 1
    }
    /// Output columns.
    pub fn out_width(&self) -> usize {
        (self.width + 2 * self.padding - self.kernel) / self.stride + 1
    }
    /// Length of one patch (a row of the patch matrix).
    pub fn patch_len(&self) -> usize {
        self.channels * self.kernel * self.kernel
    }
    pub fn check(&self) -> Result<()> {
        if self.kernel == 0
            || self.stride == 0
            || self.height + 2 * self.padding < self.kernel
            || self.width + 2 * self.padding < self.kernel
        {
            bail!("unfold: kernel {self:?} does not fit its input")
        }
        Ok(())
    }
    /// The input row [W * C] that kernel row `ky` of output row `row` (= b * Ho + oy) reads
    /// in the channels-last image `x`, or None in the padding.
    fn tap_row<'a>(&self, x: &'a [f32], row: usize, ky: usize) -> Option<&'a [f32]> {
        let ho = self.out_height();
        let (b, oy) = (row / ho, row % ho);
        let iy = self.source(oy, ky, self.height)?;
        let row_len = self.width * self.channels;
        Some(&x[(b * self.height + iy) * row_len..][..row_len])
    }
    /// The input pixel (or None in the padding) of output position (oy, ox), offset (ky, kx).
    #[inline]
    fn source(&self, o: usize, k: usize, size: usize) -> Option<usize> {
        let i = (o * self.stride + k) as isize - self.padding as isize;
        (i >= 0 && (i as usize) < size).then_some(i as usize)
    }
}

/// The patch matrix [B * Ho * Wo, C * k * k] of a contiguous channels-last image x.
pub fn im2col(g: &Unfold, x: &[f32]) -> Vec<f32> {
    let (ho, wo, pl) = (g.out_height(), g.out_width(), g.patch_len());
    let mut out = vec![0f32; g.batch * ho * wo * pl];
    // One chunk per output row of one image: disjoint writes, any thread count.
    out.par_chunks_mut((wo * pl).max(1))
        .enumerate()
        .for_each(|(row, chunk)| im2col_row(g, x, row, chunk));
    out
}

/// The patch matrix's rows of output row `row` (= b * Ho + oy) into `chunk` [Wo, C * k * k],
/// which is zero where the patches reach into the padding (the caller's zeros are kept).
pub fn im2col_row(g: &Unfold, x: &[f32], row: usize, chunk: &mut [f32]) {
    let (wo, k, pl) = (g.out_width(), g.kernel, g.patch_len());
    let (c, kk) = (g.channels, k * k);
    for ky in 0..k {
        let Some(src_row) = g.tap_row(x, row, ky) else {
            continue;
        };
        for ox in 0..wo {
            let dst = &mut chunk[ox * pl..(ox + 1) * pl];
            for kx in 0..k {
                let Some(ix) = g.source(ox, kx, g.width) else {
                    continue;
                };
                let pixel = &src_row[ix * c..(ix + 1) * c];
                let at = ky * k + kx;
                for (d, v) in dst[at..].iter_mut().step_by(kk).zip(pixel) {
                    *d = *v;
                }
            }
        }
    }
}

/// As [`im2col_row`], with the columns in pixel order ((ky * k + kx) * C + c, a weight
/// permuted to [Cout, k, k, C]): each kernel row's taps are one contiguous copy of the
/// channels-last input.
pub fn im2col_row_hwc(g: &Unfold, x: &[f32], row: usize, chunk: &mut [f32]) {
    let (wo, k, pl, c) = (g.out_width(), g.kernel, g.patch_len(), g.channels);
    for ky in 0..k {
        let Some(src_row) = g.tap_row(x, row, ky) else {
            continue;
        };
        for ox in 0..wo {
            // The taps kx whose input column lies inside the image: one run.
            let left = (ox * g.stride) as isize - g.padding as isize;
            let kx0 = (-left).max(0) as usize;
            let kx1 = ((g.width as isize - left).min(k as isize)).max(0) as usize;
            if kx0 >= kx1 {
                continue;
            }
            let ix0 = (left + kx0 as isize) as usize;
            let src = &src_row[ix0 * c..(ix0 + kx1 - kx0) * c];
            chunk[ox * pl + (ky * k + kx0) * c..][..src.len()].copy_from_slice(src);
        }
    }
}

/// A weight [Cout, C, k, k] permuted to [Cout, k, k, C], the columns of [`im2col_row_hwc`].
pub fn weight_hwc(w: &[f32], cout: usize, c: usize, k: usize) -> Vec<f32> {
    let kk = k * k;
    let mut out = vec![0f32; w.len()];
    for o in 0..cout {
        for i in 0..c {
            for t in 0..kk {
                out[(o * kk + t) * c + i] = w[(o * c + i) * kk + t];
            }
        }
    }
    out
}

fn contiguous_f32<'a>(s: &'a CpuStorage, l: &Layout, what: &str) -> Result<&'a [f32]> {
    let CpuStorage::F32(v) = s else {
        bail!("{what}: float32 input expected")
    };
    let Some((start, end)) = l.contiguous_offsets() else {
        bail!("{what}: contiguous input expected")
    };
    Ok(&v[start..end])
}

/// Image to patch matrix.
pub struct Im2Col(pub Unfold);

impl CustomOp1 for Im2Col {
    fn name(&self) -> &'static str {
        "im2col"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> Result<(CpuStorage, Shape)> {
        let g = self.0;
        g.check()?;
        if l.dims() != [g.batch, g.height, g.width, g.channels] {
            bail!("im2col: input {:?}, expected {g:?}", l.dims())
        }
        let x = contiguous_f32(s, l, "im2col")?;
        let out = im2col(&g, x);
        let (ho, wo, pl) = (g.out_height(), g.out_width(), g.patch_len());
        Ok((CpuStorage::F32(out), Shape::from((g.batch * ho * wo, pl))))
    }

    fn bwd(&self, _arg: &Tensor, _res: &Tensor, grad: &Tensor) -> Result<Option<Tensor>> {
        Ok(Some(grad.contiguous()?.apply_op1_no_bwd(&Col2Im(self.0))?))
    }
}

/// Patch matrix back to the image, summing overlaps (the adjoint of `Im2Col`).
pub struct Col2Im(pub Unfold);

impl CustomOp1 for Col2Im {
    fn name(&self) -> &'static str {
        "col2im"
    }

    fn cpu_fwd(&self, s: &CpuStorage, l: &Layout) -> Result<(CpuStorage, Shape)> {
        let g = self.0;
        g.check()?;
        let (ho, wo, k, pl) = (g.out_height(), g.out_width(), g.kernel, g.patch_len());
        if l.dims() != [g.batch * ho * wo, pl] {
            bail!("col2im: input {:?}, expected {g:?}", l.dims())
        }
        let cols = contiguous_f32(s, l, "col2im")?;
        let (c, kk, row_len) = (g.channels, k * k, g.width * g.channels);
        let mut out = vec![0f32; g.batch * g.height * row_len];
        // One chunk per input row of one image, its sums in a fixed order: any thread count.
        out.par_chunks_mut(row_len)
            .enumerate()
            .for_each(|(row, dst_row)| {
                let (b, iy) = (row / g.height, row % g.height);
                for ky in 0..k {
                    // The output row oy whose tap ky reads input row iy: oy * stride + ky = iy + pad.
                    let Some(t) = (iy + g.padding).checked_sub(ky) else {
                        continue;
                    };
                    if t % g.stride != 0 || t / g.stride >= ho {
                        continue;
                    }
                    let oy = t / g.stride;
                    for ox in 0..wo {
                        let src = &cols[((b * ho + oy) * wo + ox) * pl..][..pl];
                        for kx in 0..k {
                            let Some(ix) = g.source(ox, kx, g.width) else {
                                continue;
                            };
                            let pixel = &mut dst_row[ix * c..(ix + 1) * c];
                            let at = ky * k + kx;
                            for (d, v) in pixel.iter_mut().zip(src[at..].iter().step_by(kk)) {
                                *d += *v;
                            }
                        }
                    }
                }
            });
        Ok((
            CpuStorage::F32(out),
            Shape::from((g.batch, g.height, g.width, g.channels)),
        ))
    }
}
