//! A bias-free 2-D convolution (ResNet's) on channels-last images as one operation. Forward:
//! unfold and matrix multiply, the patch matrix's columns in pixel order (each kernel row's
//! taps one copy of the input), so the product [B * Ho * Wo, Cout] is already the channels-last
//! output; convolutions of at least 1024 output pixels by blocks of 256 whose patch matrix stays
//! in the cache, and 3x3 convolutions of stride 1 and padding 1 by Winograd's F(4x4, 3x3) or,
//! on maps smaller than 4 x 4, F(2x2, 3x3) ([`crate::winograd`], 4 or 2.25 times fewer
//! multiplications); a 1x1 convolution of stride 1 needs
//! no unfold at all. Its backward is its own: the patch matrix and its gradient never enter
//! candle's graph, where every node's gradient costs a zero-filled tensor and an addition, the
//! weight's gradient comes out in torchvision's layout without the transposes of a matmul
//! node, and the input gradient of a Winograd convolution is one too.

use crate::error::{ModelError, Result};
use crate::fold::ChannelAffine;
use crate::params::{Init, Params};
use crate::unfold::{im2col_row_hwc, weight_hwc, Col2Im, Im2Col, Unfold};
use crate::winograd::{self, Geometry, Transformed, Winograd};
use candle_core::{bail, CpuStorage, CustomOp2, Device, Layout, Shape, Storage, Tensor};
use rayon::prelude::*;
use std::sync::Arc;

/// The convolution of one input and weight shape.
struct ConvOp {
    g: Unfold,
    cout: usize,
    /// Whether the backward computes the input's gradient (not for the stem, whose input is data).
    input_grad: bool,
    /// Inference with BatchNorm folded in: a per-output-channel affine map and, if set, a
    /// ReLU, on the product (no backward: `forward_folded` applies it without one).
    epilogue: Option<(Arc<ChannelAffine>, bool)>,
    /// The weight already made ready (inference keeps it with the folded norms); made from
    /// the weight on each call where absent.
    prepared: Option<Prepared>,
}

/// A convolution's weight made ready for its algorithm once (inference), instead of on every
/// call.
#[derive(Clone)]
pub enum Prepared {
    /// Transformed for the Winograd convolution.
    Winograd(Arc<Transformed>),
    /// Permuted to [out, k, k, in], the columns of the pixel-order unfold.
    PixelOrder(Arc<Vec<f32>>),
}

impl ConvOp {
    /// No patch matrix: the input's rows are its patches.
    fn pointwise(&self) -> bool {
        self.g.kernel == 1 && self.g.stride == 1 && self.g.padding == 0
    }
    /// A 3x3 convolution of stride 1 and padding 1 over enough tiles: by Winograd's minimal
    /// filtering.
    fn winograd(&self) -> bool {
        winograd::applies(self.g.kernel, self.g.stride, self.g.padding)
            && self.geometry().enough_tiles()
    }
    fn geometry(&self) -> Geometry {
        Geometry {
            batch: self.g.batch,
            height: self.g.height,
            width: self.g.width,
        }
    }
    fn rows(&self) -> usize {
        self.g.batch * self.g.out_height() * self.g.out_width()
    }
}

impl CustomOp2 for ConvOp {
    fn name(&self) -> &'static str {
        "conv2d-channels-last"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let g = self.g;
        g.check()?;
        if l1.dims() != [g.batch, g.height, g.width, g.channels] {
            bail!("conv: input {:?}, expected {g:?}", l1.dims())
        }
        let (m, k, n) = (self.rows(), g.patch_len(), self.cout);
        if l2.dims().iter().product::<usize>() != n * k || !l2.is_contiguous() {
            bail!(
                "conv: contiguous weight of {n} x {k} expected, found {:?}",
                l2.dims()
            )
        }
        let out_shape = Shape::from((g.batch, g.out_height(), g.out_width(), n));
        let (CpuStorage::F32(xs), CpuStorage::F32(ws)) = (s1, s2) else {
            bail!("conv: float32 input and weight expected")
        };
        let Some((start, end)) = l1.contiguous_offsets() else {
            bail!("conv: contiguous input expected")
        };
        let (x, w) = (&xs[start..end], &ws[l2.start_offset()..][..n * k]);
        let epilogue = self.epilogue.as_ref().map(|(a, relu)| (&**a, *relu));
        if let Some((a, _)) = epilogue.filter(|(a, _)| a.channels() != n || a.shift.len() != n) {
            bail!(
                "conv: an affine map of {} channels for {n} outputs",
                a.channels()
            )
        }
        let y = if self.winograd() {
            let t = match &self.prepared {
                Some(Prepared::Winograd(t)) if t.channels() == g.channels && t.outputs() == n => {
                    t.clone()
                }
                Some(Prepared::Winograd(_)) => {
                    bail!("conv: a transformed weight of another shape than {n} x {k}")
                }
                Some(Prepared::PixelOrder(_)) | None => {
                    let weight = Tensor::from_slice(w, (n, g.channels, 3, 3), &Device::Cpu)?;
                    match Transformed::new(weight) {
                        Some(t) => Arc::new(t),
                        None => bail!("conv: a 3x3 weight of {n} x {k} expected"),
                    }
                }
            };
            winograd::conv3x3(self.geometry(), x, &t, epilogue)
        } else if self.pointwise() {
            // The input's rows are its patches.
            let mut y = vec![0f32; m * n];
            // SAFETY: x is [m, k], w [n, k] and y [m, n].
            unsafe { multiply(m, n, k, &mut y, x, w, all_threads()) };
            if let Some((affine, relu)) = epilogue {
                affine.apply(&mut y, relu);
            }
            y
        } else {
            let permuted;
            let w = match &self.prepared {
                Some(Prepared::PixelOrder(p)) if p.len() == n * k => p.as_slice(),
                Some(Prepared::PixelOrder(_)) => {
                    bail!("conv: a permuted weight of another shape than {n} x {k}")
                }
                // No weight prepared, or a Winograd one's on a map of too few tiles.
                _ => {
                    permuted = weight_hwc(w, n, g.channels, g.kernel);
                    &permuted
                }
            };
            unfolded(&g, x, w, n, epilogue)
        };
        Ok((CpuStorage::F32(y), out_shape))
    }

    fn bwd(
        &self,
        x: &Tensor,
        w: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let g = self.g;
        let (m, k, n) = (self.rows(), g.patch_len(), self.cout);
        let dy = grad.contiguous()?.reshape((m, n))?;
        let x = x.detach();
        let cols = if self.pointwise() {
            x.reshape((m, k))?
        } else {
            x.apply_op1_no_bwd(&Im2Col(g))?
        };
        // dW [out, k] = dY^T cols.
        let dw = dy.t()?.matmul(&cols)?.reshape(w.shape())?;
        let dx = if self.input_grad && self.winograd() {
            // The input gradient of a 3x3 convolution of stride 1 and padding 1 is one too:
            // the output's gradient with every kernel turned by 180 degrees.
            let Some(t) = Transformed::for_input_gradient(w.detach()) else {
                bail!("conv: a 3x3 weight of {n} x {k} expected")
            };
            let dy = dy.reshape((g.batch, g.height, g.width, n))?;
            Some(dy.apply_op1_no_bwd(&Winograd {
                weight: Arc::new(t),
            })?)
        } else if self.input_grad {
            // d cols [m, k] = dY W, summed back onto the pixels.
            let dcols = dy.matmul(&w.detach().reshape((n, k))?)?;
            Some(if self.pointwise() {
                dcols.reshape(x.shape())?
            } else {
                dcols.apply_op1_no_bwd(&Col2Im(g))?
            })
        } else {
            None
        };
        Ok((dx, Some(dw)))
    }
}

/// Output pixels (rows of the patch matrix) per block of the blocked convolution, and the
/// fewest rows a convolution has to be blocked: the block's patch matrix (150 KB for the RGB
/// stem, 590 KB for 64 channels) stays in the cache between its unfold and its multiply, where
/// the whole patch matrix (38 MB for the stem of 64 patches) went through memory (on 2 threads
/// the stem ran at 9 GFLOP/s, the stride-2 convolutions at 12.5). Constants, so the blocks do
/// not depend on the thread count.
const BLOCK_ROWS: usize = 256;
const BLOCKED_MIN_ROWS: usize = 4 * BLOCK_ROWS;

/// The convolution of `x` with `w` [n, patch_len] (permuted to [n, k, k, C], [`weight_hwc`])
/// as unfold and matrix multiply, the patch matrix's columns in pixel order (each kernel row's
/// taps one copy of the channels-last input), the affine map and ReLU of the epilogue applied
/// in place. With at least [`BLOCKED_MIN_ROWS`] output pixels, by blocks of whole output rows,
/// each unfolded into its own patch matrix and multiplied on one thread; else the whole patch
/// matrix at once and one multiply on every thread.
fn unfolded(
    g: &Unfold,
    x: &[f32],
    w: &[f32],
    n: usize,
    epilogue: Option<(&ChannelAffine, bool)>,
) -> Vec<f32> {
    let (wo, pl) = (g.out_width(), g.patch_len());
    let rows = g.batch * g.out_height();
    let mut out = vec![0f32; rows * wo * n];
    if rows * wo < BLOCKED_MIN_ROWS {
        let mut cols = vec![0f32; rows * wo * pl];
        cols.par_chunks_mut((wo * pl).max(1))
            .enumerate()
            .for_each(|(r, chunk)| im2col_row_hwc(g, x, r, chunk));
        // SAFETY: as in the blocked multiply below, for all rows at once.
        unsafe { multiply(rows * wo, n, pl, &mut out, &cols, w, all_threads()) };
        if let Some((affine, relu)) = epilogue {
            affine.apply(&mut out, relu);
        }
        return out;
    }
    let per_block = (BLOCK_ROWS / wo.max(1)).max(1);
    out.par_chunks_mut((per_block * wo * n).max(1))
        .enumerate()
        .for_each_init(Vec::new, |cols: &mut Vec<f32>, (block, dst)| {
            let first = block * per_block;
            let here = dst.len() / (wo * n);
            cols.clear();
            cols.resize(here * wo * pl, 0.0);
            for (r, chunk) in cols.chunks_exact_mut(wo * pl).enumerate() {
                im2col_row_hwc(g, x, first + r, chunk);
            }
            // SAFETY: cols is [here * wo, pl], w [n, pl] and dst [here * wo, n].
            unsafe { multiply(here * wo, n, pl, dst, cols, w, gemm::Parallelism::None) };
            if let Some((affine, relu)) = epilogue {
                affine.apply_rows(dst, relu);
            }
        });
    out
}

/// One multiply on every thread of the pool.
fn all_threads() -> gemm::Parallelism {
    match rayon::current_num_threads() {
        0 | 1 => gemm::Parallelism::None,
        threads => gemm::Parallelism::Rayon(threads),
    }
}

/// dst [m, n] = cols [m, k] w^T, w [n, k] row-major read as its transpose [k, n] (row stride
/// 1, column stride k).
///
/// # Safety
/// The slices hold at least m n, m k and n k values.
unsafe fn multiply(
    m: usize,
    n: usize,
    k: usize,
    dst: &mut [f32],
    cols: &[f32],
    w: &[f32],
    parallelism: gemm::Parallelism,
) {
    debug_assert!(dst.len() >= m * n && cols.len() >= m * k && w.len() >= n * k);
    gemm::gemm(
        m,
        n,
        k,
        dst.as_mut_ptr(),
        1,
        n as isize,
        false,
        cols.as_ptr(),
        1,
        k as isize,
        w.as_ptr(),
        k as isize,
        1,
        0.0,
        1.0,
        false,
        false,
        false,
        parallelism,
    )
}

/// `f` of a float32 CPU tensor's values (in its layout's order, so contiguous ones only),
/// read in place.
pub fn with_values<R>(t: &Tensor, f: impl FnOnce(&[f32]) -> R) -> Result<R> {
    let (storage, layout) = t.storage_and_layout();
    match (&*storage, layout.contiguous_offsets()) {
        (Storage::Cpu(CpuStorage::F32(v)), Some((start, end))) => Ok(f(&v[start..end])),
        _ => Err(ModelError::Options(format!(
            "a contiguous float32 CPU tensor expected, found {:?} {:?}",
            t.dtype(),
            t.dims()
        ))),
    }
}

/// `weight` [out, in, k, k], torchvision's `*.weight`.
pub struct Conv2d {
    pub weight: Tensor,
    pub kernel: usize,
    pub stride: usize,
    pub padding: usize,
    /// Whether training needs the input's gradient (false for a stem on data: none computed).
    pub input_grad: bool,
}

impl Conv2d {
    /// A convolution named `name` (its weight `name.weight`), torchvision's initialisation
    /// (kaiming normal, fan out, ReLU gain).
    pub fn new(
        p: &mut Params,
        name: &str,
        cin: usize,
        cout: usize,
        kernel: usize,
        stride: usize,
        padding: usize,
    ) -> Result<Conv2d> {
        let std = (2.0 / (cout * kernel * kernel) as f32).sqrt();
        let weight = p.get(
            &format!("{name}.weight"),
            &[cout, cin, kernel, kernel],
            Init::Normal(std),
        )?;
        Ok(Conv2d {
            weight,
            kernel,
            stride,
            padding,
            input_grad: true,
        })
    }

    /// This convolution without the input's gradient (a stem whose input is data).
    pub fn on_data(self) -> Conv2d {
        Conv2d {
            input_grad: false,
            ..self
        }
    }

    /// Channels-last [B, H, W, C] -> [B, Ho, Wo, out].
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let op = self.op(x, None)?;
        Ok(x.contiguous()?.apply_op2(&self.weight, op)?)
    }

    /// This convolution, then `affine` per output channel (the BatchNorm after it folded
    /// in) and a ReLU if `relu`: inference only, no gradient. `prepared` is the weight made
    /// ready ([`Conv2d::prepare`]; made on the call where None).
    pub fn forward_folded(
        &self,
        x: &Tensor,
        affine: &Arc<ChannelAffine>,
        relu: bool,
        prepared: Option<Prepared>,
    ) -> Result<Tensor> {
        let mut op = self.op(x, Some((affine.clone(), relu)))?;
        op.prepared = prepared;
        Ok(x.contiguous()?.apply_op2_no_bwd(&self.weight, &op)?)
    }

    /// `weight` (of this convolution's shape) made ready for this convolution's algorithm:
    /// transformed for a Winograd one (a 3x3 of stride 1 and padding 1; used where a map has
    /// enough tiles), permuted to pixel order for an unfolded one; None for a pointwise one
    /// (which reads the weight as it is).
    pub fn prepare(&self, weight: &Tensor) -> Result<Option<Prepared>> {
        let (out, cin) = (weight.dim(0)?, weight.dim(1)?);
        if weight.elem_count() != out * cin * self.kernel * self.kernel {
            return Ok(None);
        }
        Ok(
            if winograd::applies(self.kernel, self.stride, self.padding) {
                // The transforms read the weight itself when first needed: no copy of it.
                Transformed::new(weight.clone()).map(|t| Prepared::Winograd(Arc::new(t)))
            } else if self.kernel == 1 && self.stride == 1 && self.padding == 0 {
                None
            } else {
                let permuted = with_values(weight, |w| weight_hwc(w, out, cin, self.kernel))?;
                Some(Prepared::PixelOrder(Arc::new(permuted)))
            },
        )
    }

    fn op(&self, x: &Tensor, epilogue: Option<(Arc<ChannelAffine>, bool)>) -> Result<ConvOp> {
        let (batch, height, width, channels) = x.dims4()?;
        Ok(ConvOp {
            g: Unfold {
                batch,
                channels,
                height,
                width,
                kernel: self.kernel,
                stride: self.stride,
                padding: self.padding,
            },
            cout: self.weight.dim(0)?,
            input_grad: self.input_grad,
            epilogue,
            prepared: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::{direct_conv, random, worst};
    use candle_core::Device;

    fn values(t: Result<Tensor>) -> Vec<f32> {
        t.and_then(|t| Ok(t.flatten_all()?.to_vec1::<f32>()?))
            .expect("convolution")
    }

    #[test]
    fn every_path_agrees_with_the_convolutions_definition() {
        // (batch, h, w, cin, cout, kernel, stride, padding): the RGB stem blocked (4096 output
        // pixels) and whole, stride-2 3x3 blocked and whole, 1x1 of stride 2 and 1, 3x3 of stride 1
        // by Winograd (>= 64 tiles) and unfolded (fewer), and an odd size.
        let cases = [
            (4, 64, 64, 3, 8, 7, 2, 3),
            (1, 20, 18, 1, 4, 7, 2, 3),
            (16, 16, 16, 8, 16, 3, 2, 1),
            (2, 8, 8, 8, 16, 3, 2, 1),
            (3, 9, 7, 6, 5, 1, 2, 0),
            (2, 5, 4, 6, 7, 1, 1, 0),
            (2, 16, 16, 8, 8, 3, 1, 1),
            (1, 4, 6, 8, 8, 3, 1, 1),
            (1, 5, 3, 2, 3, 3, 1, 1),
        ];
        let mut params = Params::seeded(3);
        for (i, &(b, h, w, cin, cout, k, s, p)) in cases.iter().enumerate() {
            let conv = Conv2d::new(&mut params, &format!("c{i}"), cin, cout, k, s, p).unwrap();
            let wv = values(Ok(conv.weight.clone()));
            let xv = random(b * h * w * cin, i as u64);
            let x = Tensor::from_vec(xv.clone(), (b, h, w, cin), &Device::Cpu).unwrap();
            let want = direct_conv(&xv, (b, h, w, cin), &wv, cout, (k, s, p));
            let err = worst(&values(conv.forward(&x)), &want);
            assert!(err < 1e-4, "case {i}: {err}");
            // Folded: the affine map and ReLU on the way out, with and without the prepared
            // weight.
            let affine = Arc::new(ChannelAffine {
                scale: random(cout, 60 + i as u64),
                shift: random(cout, 50 + i as u64),
            });
            let want: Vec<f32> = want
                .iter()
                .enumerate()
                .map(|(j, e)| (e * affine.scale[j % cout] + affine.shift[j % cout]).max(0.0))
                .collect();
            let prepared = conv.prepare(&conv.weight).unwrap();
            assert_eq!(prepared.is_none(), k == 1 && s == 1, "case {i}");
            for prepared in [prepared, None] {
                let y = values(conv.forward_folded(&x, &affine, true, prepared));
                let err = worst(&y, &want);
                assert!(err < 1e-4, "case {i} folded: {err}");
            }
        }
    }
}
