//! The fusion network: RGB and IR ResNet-18 encoders, each through an embedding MLP; the speed
//! through Fourier features and an MLP; the concatenation through the fusion MLP to one cost.

use crate::config::ModelConfig;
use crate::error::Result;
use crate::mlp::Mlp;
use crate::params::Params;
use crate::resnet::{features, ResNet18};
use candle_core::{Device, Tensor};

struct Branch {
    encoder: ResNet18,
    embedding: Mlp,
    mean: Tensor,
    std: Tensor,
    /// Each patch less its own mean (per channel) first.
    centred: bool,
}

impl Branch {
    fn features(&self, x: &Tensor, train: bool) -> Result<Tensor> {
        let x = if self.centred {
            x.broadcast_sub(&x.mean_keepdim(3)?.mean_keepdim(2)?)?
        } else {
            x.clone()
        };
        let x = x.broadcast_sub(&self.mean)?.broadcast_div(&self.std)?;
        self.encoder.forward(&x, train)
    }

    fn forward(&self, x: &Tensor, train: bool) -> Result<Tensor> {
        self.embedding.forward(&self.features(x, train)?)
    }
}

/// One model.
pub struct FusionNet {
    pub config: ModelConfig,
    rgb: Option<Branch>,
    ir: Option<Branch>,
    fourier_b: Option<Tensor>,
    speed_scale: f64,
    speed: Mlp,
    fusion: Mlp,
}

impl FusionNet {
    /// Builds the network of `config`, its parameters from `p`.
    pub fn new(config: &ModelConfig, p: &mut Params) -> Result<FusionNet> {
        let dev = Device::Cpu;
        let n = &config.normalisation;
        let hidden = [features(config.encoder_width), 256, config.embedding];
        let rgb = if config.variant.uses_rgb() {
            Some(Branch {
                encoder: ResNet18::new(p, "rgb", config.rgb_channels, config.encoder_width)?,
                embedding: Mlp::new(p, "rgb_mlp", &hidden, true)?,
                mean: Tensor::from_slice(&n.rgb_mean, (1, 3, 1, 1), &dev)?,
                std: Tensor::from_slice(&n.rgb_std, (1, 3, 1, 1), &dev)?,
                centred: false,
            })
        } else {
            None
        };
        let ir = if config.variant.uses_ir() {
            Some(Branch {
                encoder: ResNet18::new(p, "ir", config.ir_channels, config.encoder_width)?,
                embedding: Mlp::new(p, "ir_mlp", &hidden, true)?,
                mean: Tensor::from_slice(&[n.ir_mean], (1, 1, 1, 1), &dev)?,
                std: Tensor::from_slice(&[n.ir_std], (1, 1, 1, 1), &dev)?,
                centred: config.ir_centred,
            })
        } else {
            None
        };
        let speed = Mlp::new(
            p,
            "speed_mlp",
            &[
                config.speed_features(),
                config.speed_embedding,
                config.speed_embedding,
            ],
            true,
        )?;
        let branches = usize::from(rgb.is_some()) + usize::from(ir.is_some());
        let fusion = Mlp::new(
            p,
            "fusion",
            &[
                branches * config.embedding + config.speed_embedding,
                config.fusion_hidden,
                1,
            ],
            false,
        )?;
        let fourier_b = if config.fourier {
            Some(Tensor::from_slice(
                &config.fourier_b,
                (1, config.fourier_b.len()),
                &dev,
            )?)
        } else {
            None
        };
        Ok(FusionNet {
            config: config.clone(),
            rgb,
            ir,
            fourier_b,
            speed_scale: n.speed_scale as f64,
            speed,
            fusion,
        })
    }

    /// The speed's features: [N, 1] m/s -> [N, 2m] (or [N, 1] without Fourier features).
    pub fn speed_features(&self, speed: &Tensor) -> Result<Tensor> {
        let v = (speed / self.speed_scale)?;
        Ok(match &self.fourier_b {
            Some(b) => {
                let a = (v.broadcast_mul(b)? * (2.0 * std::f64::consts::PI))?;
                Tensor::cat(&[a.sin()?, a.cos()?], 1)?
            }
            None => v,
        })
    }

    /// The normalised cost [N, 1] of patches rgb [N, 3, i, i] (0..255), ir [N, 1, i, i] (raw
    /// counts), speed [N, 1] (m/s); an input the variant does not read may be any tensor.
    pub fn forward_normalised(
        &self,
        rgb: &Tensor,
        ir: &Tensor,
        speed: &Tensor,
        train: bool,
    ) -> Result<Tensor> {
        // The two encoders side by side: each convolution's parallel parts are short (a few
        // milliseconds, with a wait for the slowest thread at each end), two encoders at once
        // keep both cores busy between them, and a core that runs out of its own encoder's
        // work takes some of the other's. No value depends on which thread computes it.
        let (rgb, ir) = rayon::join(
            || self.rgb.as_ref().map(|b| b.forward(rgb, train)).transpose(),
            || self.ir.as_ref().map(|b| b.forward(ir, train)).transpose(),
        );
        let mut parts: Vec<Tensor> = [rgb?, ir?].into_iter().flatten().collect();
        parts.push(self.speed.forward(&self.speed_features(speed)?)?);
        self.fusion.forward(&Tensor::cat(&parts, 1)?)
    }

    /// Each encoder's features [N, 8 w] (its global average pool) of patches given as to
    /// [`FusionNet::forward`], normalised as the model does (inference: running statistics);
    /// None for an encoder the variant lacks.
    pub fn encoder_features(
        &self,
        rgb: &Tensor,
        ir: &Tensor,
    ) -> Result<(Option<Tensor>, Option<Tensor>)> {
        let rgb = self
            .rgb
            .as_ref()
            .map(|b| b.features(rgb, false))
            .transpose()?;
        let ir = self
            .ir
            .as_ref()
            .map(|b| b.features(ir, false))
            .transpose()?;
        Ok((rgb, ir))
    }

    /// The cost [N, 1] (inference: running statistics).
    pub fn forward(&self, rgb: &Tensor, ir: &Tensor, speed: &Tensor) -> Result<Tensor> {
        let n = &self.config.normalisation;
        let y = self.forward_normalised(rgb, ir, speed, false)?;
        Ok(((y * n.cost_std as f64)? + n.cost_mean as f64)?)
    }
}
