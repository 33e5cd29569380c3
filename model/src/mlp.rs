//! Multi-layer perceptrons with PyTorch nn.Sequential key names (`name.0.weight`, `name.2.bias`:
//! linear layers at even indices, ReLU between them).

use crate::error::Result;
use crate::params::{Init, Params};
use candle_core::Tensor;
use candle_nn::{Linear, Module};

/// Linear layers with ReLU after every one but (unless `relu_last`) the last.
pub struct Mlp {
    layers: Vec<Linear>,
    relu_last: bool,
}

impl Mlp {
    /// Widths `sizes[0] -> sizes[1] -> ...`, PyTorch's default initialisation.
    pub fn new(p: &mut Params, name: &str, sizes: &[usize], relu_last: bool) -> Result<Mlp> {
        let mut layers = Vec::new();
        for (i, w) in sizes.windows(2).enumerate() {
            let bound = 1.0 / (w[0] as f32).sqrt();
            let weight = p.get(
                &format!("{name}.{}.weight", 2 * i),
                &[w[1], w[0]],
                Init::Uniform(bound),
            )?;
            let bias = p.get(
                &format!("{name}.{}.bias", 2 * i),
                &[w[1]],
                Init::Uniform(bound),
            )?;
            layers.push(Linear::new(weight, Some(bias)));
        }
        Ok(Mlp { layers, relu_last })
    }

    /// [N, in] -> [N, out].
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let mut y = x.clone();
        let n = self.layers.len();
        for (i, l) in self.layers.iter().enumerate() {
            y = l.forward(&y)?;
            if i + 1 < n || self.relu_last {
                y = y.relu()?;
            }
        }
        Ok(y)
    }
}
