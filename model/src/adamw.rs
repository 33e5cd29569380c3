//! AdamW as PyTorch's (decoupled weight decay, bias-corrected moments), one fused pass per
//! parameter: candle-nn's builds about a dozen whole-tensor operations per parameter and step,
//! which cost as much as a forward pass of the two encoders.

use crate::error::Result;
use candle_core::backprop::GradStore;
use candle_core::{bail, CpuStorage, InplaceOp2, Layout, Tensor, Var};
use rayon::prelude::*;
use std::sync::Mutex;

/// The optimiser's settings.
#[derive(Clone, Copy, Debug)]
pub struct AdamWConfig {
    pub lr: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    pub weight_decay: f64,
}

impl Default for AdamWConfig {
    fn default() -> Self {
        AdamWConfig {
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay: 0.01,
        }
    }
}

struct Slot {
    var: Var,
    m: Vec<f32>,
    v: Vec<f32>,
}

/// The optimiser state of a list of parameters.
pub struct AdamW {
    slots: Vec<Slot>,
    config: AdamWConfig,
    step: i32,
}

/// Elements per parallel work item.
const CHUNK: usize = 1 << 14;

/// One step's constants.
#[derive(Clone, Copy)]
struct Constants {
    decay: f32,
    b1: f32,
    b2: f32,
    lr: f64,
    eps: f64,
    bc1: f64,
    bc2: f64,
}

/// One parameter's update, applied in place: the parameter is the destination, its gradient
/// the source, the moments held here.
struct Update<'a> {
    k: Constants,
    moments: Mutex<(&'a mut [f32], &'a mut [f32])>,
}

fn contiguous<'a>(v: &'a [f32], l: &Layout) -> candle_core::Result<&'a [f32]> {
    match l.contiguous_offsets() {
        Some((a, b)) => Ok(&v[a..b]),
        None => bail!("adamw: contiguous tensors expected"),
    }
}

impl InplaceOp2 for Update<'_> {
    fn name(&self) -> &'static str {
        "adamw-update"
    }

    fn cpu_fwd(
        &self,
        s1: &mut CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
    ) -> candle_core::Result<()> {
        let (CpuStorage::F32(theta), CpuStorage::F32(g)) = (s1, s2) else {
            bail!("adamw: float32 parameters and gradients expected")
        };
        let g = contiguous(g, l2)?;
        let Some((a, b)) = l1.contiguous_offsets() else {
            bail!("adamw: contiguous parameters expected")
        };
        let theta = &mut theta[a..b];
        let Ok(mut moments) = self.moments.lock() else {
            bail!("adamw: moments unreadable")
        };
        let (m, v) = &mut *moments;
        if g.len() != theta.len() || m.len() != theta.len() || v.len() != theta.len() {
            bail!(
                "adamw: {} parameters, {} gradients, {} moments",
                theta.len(),
                g.len(),
                m.len()
            )
        }
        let k = self.k;
        theta
            .par_chunks_mut(CHUNK)
            .zip(m.par_chunks_mut(CHUNK))
            .zip(v.par_chunks_mut(CHUNK))
            .zip(g.par_chunks(CHUNK))
            .for_each(|(((t, m), v), g)| {
                for i in 0..t.len() {
                    m[i] = k.b1 * m[i] + (1.0 - k.b1) * g[i];
                    v[i] = k.b2 * v[i] + (1.0 - k.b2) * g[i] * g[i];
                    let mh = m[i] as f64 / k.bc1;
                    let vh = v[i] as f64 / k.bc2;
                    t[i] = t[i] * k.decay - (k.lr * mh / (vh.sqrt() + k.eps)) as f32;
                }
            });
        Ok(())
    }
}

impl AdamW {
    pub fn new(vars: Vec<Var>, config: AdamWConfig) -> AdamW {
        let slots = vars
            .into_iter()
            .map(|var| {
                let n = var.elem_count();
                Slot {
                    var,
                    m: vec![0.0; n],
                    v: vec![0.0; n],
                }
            })
            .collect();
        AdamW {
            slots,
            config,
            step: 0,
        }
    }

    /// One update from `grads` (parameters without a gradient are left alone).
    pub fn step(&mut self, grads: &GradStore) -> Result<()> {
        self.step += 1;
        let c = self.config;
        let k = Constants {
            decay: (1.0 - c.lr * c.weight_decay) as f32,
            b1: c.beta1 as f32,
            b2: c.beta2 as f32,
            lr: c.lr,
            eps: c.eps,
            bc1: 1.0 - c.beta1.powi(self.step),
            bc2: 1.0 - c.beta2.powi(self.step),
        };
        for s in &mut self.slots {
            let Some(g) = grads.get(s.var.as_tensor()) else {
                continue;
            };
            let g = g.contiguous()?;
            // In place on the parameter's own storage: no copies of the parameter and its
            // gradient out of their tensors and none back (three passes over every weight).
            let update = Update {
                k,
                moments: Mutex::new((&mut s.m, &mut s.v)),
            };
            s.var.as_tensor().inplace_op2(&g, &update)?;
        }
        crate::version::bump();
        Ok(())
    }

    /// Backward from `loss`, then one update.
    pub fn backward_step(&mut self, loss: &Tensor) -> Result<()> {
        let grads = loss.backward()?;
        self.step(&grads)
    }
}
