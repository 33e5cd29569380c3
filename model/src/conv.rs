//! A bias-free 2-D convolution (ResNet's) as unfold + one matrix multiply over the whole batch.

use crate::error::Result;
use crate::params::{Init, Params};
use crate::unfold::{Im2Col, Unfold};
use candle_core::Tensor;

/// `weight` [out, in, k, k], torchvision's `*.weight`.
pub struct Conv2d {
    pub weight: Tensor,
    pub kernel: usize,
    pub stride: usize,
    pub padding: usize,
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
        })
    }

    /// [B, C, H, W] -> [B, out, Ho, Wo].
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let (batch, channels, height, width) = x.dims4()?;
        let cout = self.weight.dim(0)?;
        let g = Unfold {
            batch,
            channels,
            height,
            width,
            kernel: self.kernel,
            stride: self.stride,
            padding: self.padding,
        };
        let cols = x.contiguous()?.apply_op1(Im2Col(g))?;
        let w = self.weight.reshape((cout, g.patch_len()))?;
        let y = cols.matmul(&w.t()?)?; // [B * Ho * Wo, out]
        let (ho, wo) = (g.out_height(), g.out_width());
        Ok(y.reshape((batch, ho * wo, cout))?
            .transpose(1, 2)?
            .contiguous()?
            .reshape((batch, cout, ho, wo))?)
    }
}
