//! Inference with a BatchNorm folded into the convolution before it: in evaluation the norm is
//! y = conv(x) scale + shift per output channel, applied on the convolution's way out (with the
//! ReLU after it where one follows), so inference is convolution, affine and ReLU in one pass
//! and the norm's own pass over the activation (and its output tensor) is gone. The weights
//! stay as they are: no folded copy of them. What the convolution's algorithm needs of its
//! weight (the Winograd transforms, the pixel-order permutation) is made once per model and
//! weights version ([`crate::version`]), not per batch.

use crate::batchnorm::BatchNorm2d;
use crate::conv::{Conv2d, Prepared};
use crate::error::{ModelError, Result};
use candle_core::Tensor;
use rayon::prelude::*;
use std::sync::Arc;

/// A per-output-channel affine map, y scale + shift: a BatchNorm in evaluation.
#[derive(Debug)]
pub struct ChannelAffine {
    pub scale: Vec<f32>,
    pub shift: Vec<f32>,
}

impl ChannelAffine {
    /// Output channels.
    pub fn channels(&self) -> usize {
        self.scale.len()
    }

    /// The map (then the ReLU if `relu`) on rows [*, channels], in place, on the calling
    /// thread.
    pub fn apply_rows(&self, y: &mut [f32], relu: bool) {
        for row in y.chunks_exact_mut(self.channels().max(1)) {
            for ((v, s), b) in row.iter_mut().zip(&self.scale).zip(&self.shift) {
                let t = *v * s + b;
                *v = if relu { t.max(0.0) } else { t };
            }
        }
    }

    /// [`ChannelAffine::apply_rows`] on the pool's threads.
    pub fn apply(&self, y: &mut [f32], relu: bool) {
        let n = self.channels().max(1);
        y.par_chunks_mut(n * 256)
            .for_each(|block| self.apply_rows(block, relu));
    }
}

/// A convolution with the BatchNorm after it folded in.
pub struct FoldedConv {
    affine: Arc<ChannelAffine>,
    /// The weight made ready for the convolution's algorithm.
    prepared: Option<Prepared>,
}

impl FoldedConv {
    /// `bn` (its running statistics) folded into `conv`.
    pub fn new(conv: &Conv2d, bn: &BatchNorm2d) -> Result<FoldedConv> {
        let (scale, shift) = bn.eval_affine()?;
        let out = scale.len();
        if out == 0 || conv.weight.dim(0)? != out {
            return Err(ModelError::Options(format!(
                "fold: a BatchNorm of {out} channels after a convolution of {:?}",
                conv.weight.dims()
            )));
        }
        Ok(FoldedConv {
            prepared: conv.prepare(&conv.weight)?,
            affine: Arc::new(ChannelAffine { scale, shift }),
        })
    }

    /// `conv` with the norm on its way out, then the ReLU if `relu`.
    pub fn forward(&self, conv: &Conv2d, x: &Tensor, relu: bool) -> Result<Tensor> {
        conv.forward_folded(x, &self.affine, relu, self.prepared.clone())
    }
}
