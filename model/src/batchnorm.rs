//! BatchNorm2d on channels-last images as one fused operation (forward and backward each one or
//! two passes), optionally with the ReLU that follows it, PyTorch's semantics: in training the
//! batch statistics normalise (biased variance) and the running statistics move by `momentum`
//! towards them (unbiased variance); in evaluation the running statistics normalise.
//! candle-nn's BatchNorm builds a dozen tensor passes and their backward, which cost more than
//! the convolutions here. Per-channel sums go over fixed blocks of rows added in order, so the
//! bytes do not depend on the thread count.

use crate::error::Result;
use crate::params::{Init, Params};
use candle_core::{bail, CpuStorage, CustomOp3, Layout, Shape, Storage, Tensor};
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// PyTorch's defaults.
pub const EPS: f64 = 1e-5;
const MOMENTUM: f64 = 0.1;
/// Rows (pixels) per block of a per-channel sum.
const BLOCK_ROWS: usize = 128;

/// Per-channel statistics a training forward measured.
type Measured = Arc<Mutex<Option<(Vec<f64>, Vec<f64>)>>>;

/// The per-channel (mean, 1 / sqrt(var + eps)) a forward normalised with.
type Used = Arc<Mutex<Option<Vec<(f64, f64)>>>>;

/// Which statistics normalise.
#[derive(Clone)]
enum Stats {
    /// The batch's (measured into the slot).
    Batch(Measured),
    /// Fixed mean and variance (the running ones).
    Fixed(Vec<f32>, Vec<f32>),
}

struct BatchNormOp {
    stats: Stats,
    relu: bool,
    /// The per-channel (mean, 1 / sqrt(var + eps)) the forward normalised with, kept for the
    /// backward, which otherwise measures the batch again (two more passes over the input).
    used: Used,
}

fn f32s<'a>(s: &'a CpuStorage, l: &Layout, what: &str) -> candle_core::Result<&'a [f32]> {
    let CpuStorage::F32(v) = s else {
        bail!("batch norm: float32 {what} expected")
    };
    let Some((a, b)) = l.contiguous_offsets() else {
        bail!("batch norm: contiguous {what} expected")
    };
    Ok(&v[a..b])
}

/// The float32 elements of a contiguous CPU tensor's storage.
fn cpu_f32s<'a>(s: &'a Storage, l: &Layout, what: &str) -> candle_core::Result<&'a [f32]> {
    let Storage::Cpu(s) = s else {
        bail!("batch norm: CPU {what} expected")
    };
    f32s(s, l, what)
}

/// Per-channel sums of the two terms `term(channel, element index, value)` over the rows of
/// x [N, C].
fn channel_sums(
    x: &[f32],
    c: usize,
    term: impl Fn(usize, usize, f32) -> (f64, f64) + Sync,
) -> Vec<(f64, f64)> {
    let blocks: Vec<Vec<(f64, f64)>> = x
        .par_chunks(BLOCK_ROWS * c)
        .enumerate()
        .map(|(bi, block)| {
            let mut s = vec![(0f64, 0f64); c];
            for (r, row) in block.chunks_exact(c).enumerate() {
                let at = (bi * BLOCK_ROWS + r) * c;
                for (ch, (acc, v)) in s.iter_mut().zip(row).enumerate() {
                    let (t0, t1) = term(ch, at + ch, *v);
                    acc.0 += t0;
                    acc.1 += t1;
                }
            }
            s
        })
        .collect();
    let mut total = vec![(0f64, 0f64); c];
    for b in blocks {
        for (t, v) in total.iter_mut().zip(b) {
            t.0 += v.0;
            t.1 += v.1;
        }
    }
    total
}

/// The per-channel (mean, 1 / sqrt(var + eps), biased var) of x [N, C].
fn batch_stats(x: &[f32], c: usize) -> Vec<(f64, f64, f64)> {
    let n = (x.len() / c.max(1)) as f64;
    let mean: Vec<f64> = channel_sums(x, c, |_, _, v| (v as f64, 0.0))
        .into_iter()
        .map(|s| s.0 / n)
        .collect();
    let sq = channel_sums(x, c, |ch, _, v| {
        let d = v as f64 - mean[ch];
        (d * d, 0.0)
    });
    mean.iter()
        .zip(sq)
        .map(|(m, s)| {
            let var = s.0 / n;
            (*m, 1.0 / (var + EPS).sqrt(), var)
        })
        .collect()
}

impl BatchNormOp {
    fn stats_of(&self, x: &[f32], c: usize) -> Vec<(f64, f64)> {
        match &self.stats {
            Stats::Batch(_) => batch_stats(x, c)
                .into_iter()
                .map(|(m, i, _)| (m, i))
                .collect(),
            Stats::Fixed(m, v) => m.iter().zip(v).map(|(m, v)| fixed(*m, *v)).collect(),
        }
    }
}

/// The (mean, 1 / sqrt(var + eps)) of fixed statistics.
fn fixed(mean: f32, var: f32) -> (f64, f64) {
    (mean as f64, 1.0 / (var as f64 + EPS).sqrt())
}

/// The per-channel (scale, shift) of weight `w`, bias `b` and (mean, 1 / std) statistics.
fn affine(w: &[f32], b: &[f32], stats: impl Iterator<Item = (f64, f64)>) -> (Vec<f32>, Vec<f32>) {
    w.iter()
        .zip(b)
        .zip(stats)
        .map(|((w, b), (m, inv))| {
            let k = *w as f64 * inv;
            (k as f32, (*b as f64 - m * k) as f32)
        })
        .unzip()
}

/// (pixels, channels) of a channels-last [B, H, W, C].
fn dims(l: &Layout) -> candle_core::Result<(usize, usize)> {
    match l.dims() {
        [b, h, w, c] => Ok((b * h * w, *c)),
        d => bail!("batch norm: [B, H, W, C] expected, found {d:?}"),
    }
}

impl CustomOp3 for BatchNormOp {
    fn name(&self) -> &'static str {
        "batch-norm-2d"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let (n, c) = dims(l1)?;
        let (x, w, bias) = (
            f32s(s1, l1, "input")?,
            f32s(s2, l2, "weight")?,
            f32s(s3, l3, "bias")?,
        );
        if w.len() != c || bias.len() != c {
            bail!(
                "batch norm: {c} channels, weight {} and bias {}",
                w.len(),
                bias.len()
            )
        }
        let full: Vec<(f64, f64)> = if let Stats::Batch(slot) = &self.stats {
            let s = batch_stats(x, c);
            let unbiased = if n > 1 {
                n as f64 / (n as f64 - 1.0)
            } else {
                1.0
            };
            if let Ok(mut g) = slot.lock() {
                *g = Some((
                    s.iter().map(|t| t.0).collect(),
                    s.iter().map(|t| t.2 * unbiased).collect(),
                ));
            }
            s.into_iter().map(|(m, i, _)| (m, i)).collect()
        } else {
            self.stats_of(x, c)
        };
        if let Ok(mut g) = self.used.lock() {
            *g = Some(full.clone());
        }
        let (scale, shift) = affine(w, bias, full.iter().copied());
        let relu = self.relu;
        let mut y = vec![0f32; x.len()];
        y.par_chunks_mut(BLOCK_ROWS * c)
            .zip(x.par_chunks(BLOCK_ROWS * c))
            .for_each(|(out, inp)| {
                for (orow, irow) in out.chunks_exact_mut(c).zip(inp.chunks_exact(c)) {
                    for (((o, v), a), b) in orow.iter_mut().zip(irow).zip(&scale).zip(&shift) {
                        let t = v * a + b;
                        *o = if relu { t.max(0.0) } else { t };
                    }
                }
            });
        Ok((CpuStorage::F32(y), l1.shape().clone()))
    }

    fn bwd(
        &self,
        x: &Tensor,
        w: &Tensor,
        _bias: &Tensor,
        res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let c = w.elem_count();
        let grad = grad.contiguous()?;
        let ws = w.to_vec1::<f32>()?;
        let (xg, xl) = x.storage_and_layout();
        let (gg, gl) = grad.storage_and_layout();
        let (yg, yl) = res.storage_and_layout();
        let (xs, gs, ys) = (
            cpu_f32s(&xg, xl, "input")?,
            cpu_f32s(&gg, gl, "gradient")?,
            cpu_f32s(&yg, yl, "output")?,
        );
        let train = matches!(self.stats, Stats::Batch(_));
        let relu = self.relu;
        // The gradient past the ReLU: none where the output was clamped to 0.
        let g_at = |i: usize| if relu && ys[i] <= 0.0 { 0.0 } else { gs[i] };
        let kept = self.used.lock().ok().and_then(|g| g.clone());
        let stats = match kept {
            Some(s) if s.len() == c => s,
            _ => self.stats_of(xs, c),
        };
        let n = (xs.len() / c.max(1)) as f64;
        // Per channel: sum(dy), sum(dy * xhat).
        let sums = channel_sums(xs, c, |ch, i, v| {
            let (m, inv) = stats[ch];
            let g = g_at(i) as f64;
            (g, g * (v as f64 - m) * inv)
        });
        // dx = k (g - s / n - xhat sx / n) per channel, k = w inv, xhat = (x - m) inv: a row at
        // a time, so the channel is the position in the row.
        let coef: Vec<(f64, f64, f64, f64, f64)> = (0..c)
            .map(|ch| {
                let (m, inv) = stats[ch];
                let (s, sx) = sums[ch];
                (ws[ch] as f64 * inv, m, inv, s / n, sx)
            })
            .collect();
        let mut dx = vec![0f32; xs.len()];
        dx.par_chunks_mut(BLOCK_ROWS * c)
            .enumerate()
            .for_each(|(bi, out)| {
                let base = bi * BLOCK_ROWS * c;
                for (r, row) in out.chunks_exact_mut(c).enumerate() {
                    let at = base + r * c;
                    for (ch, (d, (k, m, inv, sn, sx))) in row.iter_mut().zip(&coef).enumerate() {
                        let g = g_at(at + ch) as f64;
                        *d = if train {
                            let xhat = (xs[at + ch] as f64 - m) * inv;
                            (k * (g - sn - xhat * sx / n)) as f32
                        } else {
                            (k * g) as f32
                        };
                    }
                }
            });
        let dev = x.device();
        let dx = Tensor::from_vec(dx, x.shape(), dev)?;
        let dw = Tensor::from_vec(sums.iter().map(|t| t.1 as f32).collect::<Vec<_>>(), c, dev)?;
        let db = Tensor::from_vec(sums.iter().map(|t| t.0 as f32).collect::<Vec<_>>(), c, dev)?;
        Ok((Some(dx), Some(dw), Some(db)))
    }
}

/// One BatchNorm2d: `name.weight`, `name.bias`, `name.running_mean`, `name.running_var`.
pub struct BatchNorm2d {
    weight: Tensor,
    bias: Tensor,
    running_mean: candle_core::Var,
    running_var: candle_core::Var,
}

impl BatchNorm2d {
    pub fn new(p: &mut Params, name: &str, c: usize) -> Result<BatchNorm2d> {
        let weight = p.get(&format!("{name}.weight"), &[c], Init::Const(1.0))?;
        let bias = p.get(&format!("{name}.bias"), &[c], Init::Const(0.0))?;
        let mean = p.buffer(&format!("{name}.running_mean"), &[c], Init::Const(0.0))?;
        let var = p.buffer(&format!("{name}.running_var"), &[c], Init::Const(1.0))?;
        Ok(BatchNorm2d {
            weight,
            bias,
            running_mean: candle_core::Var::from_tensor(&mean)?,
            running_var: candle_core::Var::from_tensor(&var)?,
        })
    }

    /// The per-channel (scale, shift) of evaluation, y = x scale + shift, as the evaluation
    /// forward computes them (from the running statistics): what folds into a convolution.
    pub fn eval_affine(&self) -> Result<(Vec<f32>, Vec<f32>)> {
        let w = self.weight.to_vec1::<f32>()?;
        let b = self.bias.to_vec1::<f32>()?;
        let m = self.running_mean.as_tensor().to_vec1::<f32>()?;
        let v = self.running_var.as_tensor().to_vec1::<f32>()?;
        Ok(affine(&w, &b, m.iter().zip(&v).map(|(m, v)| fixed(*m, *v))))
    }

    /// Channels-last [B, H, W, C] -> same; `train` normalises with the batch and updates the
    /// running statistics.
    pub fn forward(&self, x: &Tensor, train: bool) -> Result<Tensor> {
        self.apply(x, train, false)
    }

    /// `forward` followed by a ReLU, in the same pass.
    pub fn forward_relu(&self, x: &Tensor, train: bool) -> Result<Tensor> {
        self.apply(x, train, true)
    }

    fn apply(&self, x: &Tensor, train: bool, relu: bool) -> Result<Tensor> {
        let x = x.contiguous()?;
        if !train {
            let op = BatchNormOp {
                stats: Stats::Fixed(
                    self.running_mean.as_tensor().to_vec1::<f32>()?,
                    self.running_var.as_tensor().to_vec1::<f32>()?,
                ),
                relu,
                used: Default::default(),
            };
            return Ok(x.apply_op3(&self.weight, &self.bias, op)?);
        }
        let slot: Measured = Arc::new(Mutex::new(None));
        let y = x.apply_op3(
            &self.weight,
            &self.bias,
            BatchNormOp {
                stats: Stats::Batch(slot.clone()),
                relu,
                used: Default::default(),
            },
        )?;
        let measured = slot.lock().ok().and_then(|mut g| g.take());
        if let Some((mean, var)) = measured {
            let update = |v: &candle_core::Var, batch: Vec<f64>| -> Result<()> {
                let old = v.as_tensor().to_vec1::<f32>()?;
                let new: Vec<f32> = old
                    .iter()
                    .zip(batch)
                    .map(|(o, b)| ((1.0 - MOMENTUM) * *o as f64 + MOMENTUM * b) as f32)
                    .collect();
                v.set(&Tensor::from_vec(new, old.len(), v.device())?)?;
                Ok(())
            };
            update(&self.running_mean, mean)?;
            update(&self.running_var, var)?;
            crate::version::bump();
        }
        Ok(y)
    }
}
