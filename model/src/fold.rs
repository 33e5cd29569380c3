//! Inference with a BatchNorm folded into the convolution before it: in evaluation the norm is
//! y = conv(x) scale + shift per output channel, which is the convolution with each output
//! channel's weights times its scale, plus the shift as a bias, so inference is convolution,
//! bias and ReLU in one pass and the norm's own pass over the activation (and its output
//! tensor) is gone. The folded weights (and their Winograd transforms or pixel-order
//! permutations) are made once per model and weights version ([`crate::version`]), not per
//! batch.

use crate::batchnorm::BatchNorm2d;
use crate::conv::{Conv2d, Prepared};
use crate::error::{ModelError, Result};
use candle_core::Tensor;

/// A convolution with the BatchNorm after it folded in.
pub struct FoldedConv {
    weight: Tensor,
    bias: Vec<f32>,
    /// The folded weight made ready for the convolution's algorithm.
    prepared: Option<Prepared>,
}

impl FoldedConv {
    /// `bn` (its running statistics) folded into `conv`.
    pub fn new(conv: &Conv2d, bn: &BatchNorm2d) -> Result<FoldedConv> {
        let (scale, shift) = bn.eval_affine()?;
        let mut w = conv.weight.flatten_all()?.to_vec1::<f32>()?;
        let out = scale.len();
        if out == 0 || w.len() % out != 0 || conv.weight.dim(0)? != out {
            return Err(ModelError::Options(format!(
                "fold: a BatchNorm of {out} channels after a convolution of {:?}",
                conv.weight.dims()
            )));
        }
        // The weight [out, in, k, k]: one contiguous row of in * k * k per output channel.
        let per = w.len() / out;
        for (row, s) in w.chunks_exact_mut(per).zip(&scale) {
            row.iter_mut().for_each(|v| *v *= s);
        }
        let prepared = conv.prepare_values(&w, out, conv.weight.dim(1)?);
        let weight = Tensor::from_vec(w, conv.weight.shape(), conv.weight.device())?;
        Ok(FoldedConv {
            prepared,
            weight,
            bias: shift,
        })
    }

    /// `conv`'s geometry with the folded weights, then the ReLU if `relu`.
    pub fn forward(&self, conv: &Conv2d, x: &Tensor, relu: bool) -> Result<Tensor> {
        conv.forward_folded(x, &self.weight, &self.bias, relu, self.prepared.clone())
    }
}
