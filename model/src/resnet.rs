//! ResNet-18 (torchvision layout and key names: conv1, bn1, layer1.0.conv1, ...,
//! layer2.0.downsample.0/1) up to the global average pool: [B, C, H, W] -> [B, 8 w], w the
//! width of the stem (64 in the published network, [`RESNET18_WIDTH`]; the stages have w, 2w,
//! 4w and 8w channels). Inside, the images are channels-last [B, H, W, C], the layout in which
//! a convolution is one matrix multiply without transposes.

use crate::batchnorm::BatchNorm2d as BatchNorm;
use crate::conv::Conv2d;
use crate::error::Result;
use crate::fold::FoldedConv;
use crate::maxpool::{max_pool_3_2_1, max_pool_3_2_1_eval};
use crate::params::Params;
use crate::residual::add_relu;
use candle_core::Tensor;
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// The stem's width of the published ResNet-18.
pub const RESNET18_WIDTH: usize = 64;

/// The width of the output of an encoder whose stem has `width` channels.
pub fn features(width: usize) -> usize {
    8 * width
}

fn batch_norm(p: &mut Params, name: &str, c: usize) -> Result<BatchNorm> {
    BatchNorm::new(p, name, c)
}

struct BasicBlock {
    conv1: Conv2d,
    bn1: BatchNorm,
    conv2: Conv2d,
    bn2: BatchNorm,
    downsample: Option<(Conv2d, BatchNorm)>,
}

impl BasicBlock {
    fn new(p: &mut Params, name: &str, cin: usize, cout: usize, stride: usize) -> Result<Self> {
        let conv1 = Conv2d::new(p, &format!("{name}.conv1"), cin, cout, 3, stride, 1)?;
        let bn1 = batch_norm(p, &format!("{name}.bn1"), cout)?;
        let conv2 = Conv2d::new(p, &format!("{name}.conv2"), cout, cout, 3, 1, 1)?;
        let bn2 = batch_norm(p, &format!("{name}.bn2"), cout)?;
        let downsample = if stride != 1 || cin != cout {
            Some((
                Conv2d::new(p, &format!("{name}.downsample.0"), cin, cout, 1, stride, 0)?,
                batch_norm(p, &format!("{name}.downsample.1"), cout)?,
            ))
        } else {
            None
        };
        Ok(BasicBlock {
            conv1,
            bn1,
            conv2,
            bn2,
            downsample,
        })
    }

    fn forward(&self, x: &Tensor, train: bool) -> Result<Tensor> {
        let y = self.bn1.forward_relu(&self.conv1.forward(x)?, train)?;
        let y = self.bn2.forward(&self.conv2.forward(&y)?, train)?;
        let skip = match &self.downsample {
            Some((c, b)) => b.forward(&c.forward(x)?, train)?,
            None => x.clone(),
        };
        add_relu(&y, &skip)
    }

    fn fold(&self) -> Result<FoldedBlock> {
        Ok(FoldedBlock {
            conv1: FoldedConv::new(&self.conv1, &self.bn1)?,
            conv2: FoldedConv::new(&self.conv2, &self.bn2)?,
            downsample: self
                .downsample
                .as_ref()
                .map(|(c, b)| FoldedConv::new(c, b))
                .transpose()?,
        })
    }

    /// Inference with the norms folded into `f`.
    fn forward_folded(&self, f: &FoldedBlock, x: &Tensor) -> Result<Tensor> {
        let y = f.conv1.forward(&self.conv1, x, true)?;
        let y = f.conv2.forward(&self.conv2, &y, false)?;
        let skip = match (&self.downsample, &f.downsample) {
            (Some((c, _)), Some(fc)) => fc.forward(c, x, false)?,
            _ => x.clone(),
        };
        add_relu(&y, &skip)
    }
}

/// A block's convolutions with their norms folded in (inference).
struct FoldedBlock {
    conv1: FoldedConv,
    conv2: FoldedConv,
    downsample: Option<FoldedConv>,
}

/// An encoder's convolutions with their norms folded in, and the weights version they are of.
struct Folded {
    version: u64,
    stem: FoldedConv,
    blocks: Vec<FoldedBlock>,
}

/// One encoder.
pub struct ResNet18 {
    conv1: Conv2d,
    bn1: BatchNorm,
    blocks: Vec<BasicBlock>,
    /// Inference's folded convolutions, made on the first evaluation forward after the weights
    /// changed.
    folded: Mutex<Option<Arc<Folded>>>,
}

impl ResNet18 {
    /// An encoder of `channels` input channels and a stem of `width` channels whose keys
    /// start with `name.`.
    pub fn new(p: &mut Params, name: &str, channels: usize, width: usize) -> Result<ResNet18> {
        let conv1 = Conv2d::new(p, &format!("{name}.conv1"), channels, width, 7, 2, 3)?.on_data();
        let bn1 = batch_norm(p, &format!("{name}.bn1"), width)?;
        let mut blocks = Vec::new();
        let mut cin = width;
        for (layer, (cout, stride)) in [(width, 1), (2 * width, 2), (4 * width, 2), (8 * width, 2)]
            .into_iter()
            .enumerate()
        {
            let l = format!("{name}.layer{}", layer + 1);
            blocks.push(BasicBlock::new(p, &format!("{l}.0"), cin, cout, stride)?);
            blocks.push(BasicBlock::new(p, &format!("{l}.1"), cout, cout, 1)?);
            cin = cout;
        }
        Ok(ResNet18 {
            conv1,
            bn1,
            blocks,
            folded: Mutex::new(None),
        })
    }

    /// [B, C, H, W] -> [B, 8 w]; `train` selects batch statistics (and updates the running ones).
    /// Evaluation runs with the norms folded into the convolutions.
    pub fn forward(&self, x: &Tensor, train: bool) -> Result<Tensor> {
        if train {
            return self.forward_layers(x, true);
        }
        let f = self.folded()?;
        let x = x.permute((0, 2, 3, 1))?.contiguous()?;
        let mut y = f.stem.forward(&self.conv1, &x, true)?;
        y = max_pool_3_2_1_eval(&y)?;
        for (b, fb) in self.blocks.iter().zip(&f.blocks) {
            y = b.forward_folded(fb, &y)?;
        }
        global_average(&y)
    }

    /// The forward through every layer as it is, norms included (training; and the reference
    /// the folded evaluation is checked against).
    fn forward_layers(&self, x: &Tensor, train: bool) -> Result<Tensor> {
        let x = x.permute((0, 2, 3, 1))?.contiguous()?;
        let mut y = self.bn1.forward_relu(&self.conv1.forward(&x)?, train)?;
        y = max_pool_3_2_1(&y)?;
        for b in &self.blocks {
            y = b.forward(&y, train)?;
        }
        global_average(&y)
    }

    /// The folded convolutions of the current weights (made now if the weights changed).
    fn folded(&self) -> Result<Arc<Folded>> {
        let version = crate::version::current();
        let mut slot = self
            .folded
            .lock()
            .map_err(|_| crate::error::ModelError::Options("fold cache poisoned".into()))?;
        if let Some(f) = slot.as_ref().filter(|f| f.version == version) {
            return Ok(f.clone());
        }
        let t0 = std::time::Instant::now();
        let f = Arc::new(Folded {
            version,
            stem: FoldedConv::new(&self.conv1, &self.bn1)?,
            // Each block's copies and scaling on its own core (about 0.1 s an encoder, serial).
            blocks: self
                .blocks
                .par_iter()
                .map(BasicBlock::fold)
                .collect::<Result<_>>()?,
        });
        tracing::trace!(seconds = t0.elapsed().as_secs_f64(), "norms folded");
        *slot = Some(f.clone());
        Ok(f)
    }
}

/// Channels-last [B, H, W, C] -> [B, C], the mean over the pixels.
fn global_average(y: &Tensor) -> Result<Tensor> {
    let (b, h, w, c) = y.dims4()?;
    Ok(y.reshape((b, h * w, c))?.mean(1)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;
    use rand::{Rng, SeedableRng};

    #[test]
    fn folded_inference_equals_the_norms_applied_in_turn() {
        let mut p = Params::seeded(5);
        let net = ResNet18::new(&mut p, "enc", 3, 8).unwrap();
        // Norms that do something: random weights, biases and running statistics.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for (name, var) in p.named() {
            let (lo, hi) = if name.ends_with("running_var") {
                (0.2, 3.0)
            } else if name.contains("bn") || name.contains("downsample.1") {
                (-1.5, 1.5)
            } else {
                continue;
            };
            let v: Vec<f32> = (0..var.elem_count())
                .map(|_| rng.random_range(lo..hi))
                .collect();
            var.set(&Tensor::from_vec(v, var.shape(), &Device::Cpu).unwrap())
                .unwrap();
        }
        crate::version::bump();
        let x: Vec<f32> = (0..2 * 3 * 21 * 19)
            .map(|_| rng.random_range(-2.0..2.0))
            .collect();
        let x = Tensor::from_vec(x, (2, 3, 21, 19), &Device::Cpu).unwrap();
        let values = |t: Tensor| t.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let plain = values(net.forward_layers(&x, false).unwrap());
        let folded = values(net.forward(&x, false).unwrap());
        assert_eq!(plain.len(), folded.len());
        let scale = plain.iter().fold(0f32, |m, v| m.max(v.abs()));
        assert!(scale > 1e-3, "features all but zero: {scale}");
        for (i, (a, b)) in plain.iter().zip(&folded).enumerate() {
            assert!(
                (a - b).abs() <= 1e-4 * (1.0 + scale),
                "feature {i}: norms applied {a}, folded {b}"
            );
        }
        // Changed weights are seen: a new version refolds.
        let stem = &p.named()["enc.bn1.bias"];
        let shifted = (stem.as_tensor() + 0.5).unwrap();
        stem.set(&shifted).unwrap();
        crate::version::bump();
        let plain = values(net.forward_layers(&x, false).unwrap());
        let folded = values(net.forward(&x, false).unwrap());
        for (a, b) in plain.iter().zip(&folded) {
            assert!((a - b).abs() <= 1e-4 * (1.0 + scale));
        }
    }
}
