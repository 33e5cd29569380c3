//! A bias-free 2-D convolution (ResNet's) on channels-last images as unfold + one matrix
//! multiply over the whole batch: the product [B * Ho * Wo, Cout] is already the channels-last
//! output, and a 1x1 convolution of stride 1 needs no unfold at all.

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

    /// Channels-last [B, H, W, C] -> [B, Ho, Wo, out].
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let (batch, height, width, channels) = x.dims4()?;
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
        let cols = if self.kernel == 1 && self.stride == 1 && self.padding == 0 {
            x.reshape((batch * height * width, channels))?
        } else {
            x.contiguous()?.apply_op1(Im2Col(g))?
        };
        let w = self.weight.reshape((cout, g.patch_len()))?;
        let y = cols.matmul(&w.t()?)?; // [B * Ho * Wo, out]
        Ok(y.reshape((batch, g.out_height(), g.out_width(), cout))?)
    }
}
