//! BatchNorm2d as one fused operation (forward and backward each one or two passes), PyTorch's
//! semantics: in training the batch statistics normalise (biased variance) and the running
//! statistics move by `momentum` towards them (unbiased variance); in evaluation the running
//! statistics normalise. candle-nn's BatchNorm builds a dozen tensor passes and their backward,
//! which cost more than the convolutions here.

use crate::error::Result;
use crate::params::{Init, Params};
use candle_core::{bail, CpuStorage, CustomOp3, Layout, Shape, Tensor};
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// PyTorch's defaults.
pub const EPS: f64 = 1e-5;
const MOMENTUM: f64 = 0.1;

/// Per-channel statistics a training forward measured.
type Measured = Arc<Mutex<Option<(Vec<f64>, Vec<f64>)>>>;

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

/// The per-channel (mean, 1 / sqrt(var + eps)) of x [B, C, HW] and the biased variances.
fn batch_stats(x: &[f32], b: usize, c: usize, hw: usize) -> Vec<(f64, f64, f64)> {
    (0..c)
        .into_par_iter()
        .map(|ch| {
            let n = (b * hw) as f64;
            let mut s = 0f64;
            for bi in 0..b {
                s += x[(bi * c + ch) * hw..][..hw]
                    .iter()
                    .map(|v| *v as f64)
                    .sum::<f64>();
            }
            let mean = s / n;
            let mut s2 = 0f64;
            for bi in 0..b {
                s2 += x[(bi * c + ch) * hw..][..hw]
                    .iter()
                    .map(|v| (*v as f64 - mean) * (*v as f64 - mean))
                    .sum::<f64>();
            }
            let var = s2 / n;
            (mean, 1.0 / (var + EPS).sqrt(), var)
        })
        .collect()
}

impl BatchNormOp {
    fn stats_of(&self, x: &[f32], b: usize, c: usize, hw: usize) -> Vec<(f64, f64)> {
        match &self.stats {
            Stats::Batch(_) => batch_stats(x, b, c, hw)
                .into_iter()
                .map(|(m, i, _)| (m, i))
                .collect(),
            Stats::Fixed(m, v) => m
                .iter()
                .zip(v)
                .map(|(m, v)| (*m as f64, 1.0 / (*v as f64 + EPS).sqrt()))
                .collect(),
        }
    }
}

fn dims(l: &Layout) -> candle_core::Result<(usize, usize, usize)> {
    match l.dims() {
        [b, c, h, w] => Ok((*b, *c, h * w)),
        d => bail!("batch norm: [B, C, H, W] expected, found {d:?}"),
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
        let (b, c, hw) = dims(l1)?;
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
        let full = if let Stats::Batch(slot) = &self.stats {
            let s = batch_stats(x, b, c, hw);
            let n = (b * hw) as f64;
            let unbiased = if n > 1.0 { n / (n - 1.0) } else { 1.0 };
            if let Ok(mut g) = slot.lock() {
                *g = Some((
                    s.iter().map(|t| t.0).collect(),
                    s.iter().map(|t| t.2 * unbiased).collect(),
                ));
            }
            s.into_iter().map(|(m, i, _)| (m, i)).collect()
        } else {
            self.stats_of(x, b, c, hw)
        };
        let mut y = vec![0f32; x.len()];
        y.par_chunks_mut(hw).enumerate().for_each(|(p, out)| {
            let ch = p % c;
            let (m, inv) = full[ch];
            let scale = (w[ch] as f64 * inv) as f32;
            let shift = (bias[ch] as f64 - m * inv * w[ch] as f64) as f32;
            for (o, v) in out.iter_mut().zip(&x[p * hw..(p + 1) * hw]) {
                *o = v * scale + shift;
            }
        });
        Ok((CpuStorage::F32(y), l1.shape().clone()))
    }

    fn bwd(
        &self,
        x: &Tensor,
        w: &Tensor,
        _bias: &Tensor,
        _res: &Tensor,
        grad: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let (b, c, h, wd) = x.dims4()?;
        let hw = h * wd;
        let xs = x.flatten_all()?.to_vec1::<f32>()?;
        let gs = grad.flatten_all()?.to_vec1::<f32>()?;
        let ws = w.to_vec1::<f32>()?;
        let stats = self.stats_of(&xs, b, c, hw);
        let n = (b * hw) as f64;
        // Per channel: sum(dy), sum(dy * xhat).
        let sums: Vec<(f64, f64)> = (0..c)
            .into_par_iter()
            .map(|ch| {
                let (m, inv) = stats[ch];
                let (mut s, mut sx) = (0f64, 0f64);
                for bi in 0..b {
                    let o = (bi * c + ch) * hw;
                    for (g, v) in gs[o..o + hw].iter().zip(&xs[o..o + hw]) {
                        s += *g as f64;
                        sx += *g as f64 * (*v as f64 - m) * inv;
                    }
                }
                (s, sx)
            })
            .collect();
        let train = matches!(self.stats, Stats::Batch(_));
        let mut dx = vec![0f32; xs.len()];
        dx.par_chunks_mut(hw).enumerate().for_each(|(p, out)| {
            let ch = p % c;
            let (m, inv) = stats[ch];
            let k = ws[ch] as f64 * inv;
            let (s, sx) = sums[ch];
            let o = p * hw;
            for ((d, g), v) in out.iter_mut().zip(&gs[o..o + hw]).zip(&xs[o..o + hw]) {
                *d = if train {
                    let xhat = (*v as f64 - m) * inv;
                    (k * (*g as f64 - s / n - xhat * sx / n)) as f32
                } else {
                    (k * *g as f64) as f32
                };
            }
        });
        let dev = x.device();
        let dx = Tensor::from_vec(dx, (b, c, h, wd), dev)?;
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

    /// [B, C, H, W] -> same; `train` normalises with the batch and updates the running statistics.
    pub fn forward(&self, x: &Tensor, train: bool) -> Result<Tensor> {
        let x = x.contiguous()?;
        if !train {
            let op = BatchNormOp {
                stats: Stats::Fixed(
                    self.running_mean.as_tensor().to_vec1::<f32>()?,
                    self.running_var.as_tensor().to_vec1::<f32>()?,
                ),
            };
            return Ok(x.apply_op3(&self.weight, &self.bias, op)?);
        }
        let slot: Measured = Arc::new(Mutex::new(None));
        let y = x.apply_op3(
            &self.weight,
            &self.bias,
            BatchNormOp {
                stats: Stats::Batch(slot.clone()),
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
        }
        Ok(y)
    }
}
