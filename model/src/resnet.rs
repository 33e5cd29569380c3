//! ResNet-18 (torchvision layout and key names: conv1, bn1, layer1.0.conv1, ...,
//! layer2.0.downsample.0/1) up to the global average pool: [B, C, H, W] -> [B, 8 w], w the
//! width of the stem (64 in the published network, [`RESNET18_WIDTH`]; the stages have w, 2w,
//! 4w and 8w channels). Inside, the images are channels-last [B, H, W, C], the layout in which
//! a convolution is one matrix multiply without transposes.

use crate::batchnorm::BatchNorm2d as BatchNorm;
use crate::conv::Conv2d;
use crate::error::Result;
use crate::maxpool::max_pool_3_2_1;
use crate::params::Params;
use candle_core::Tensor;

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
        Ok((y + skip)?.relu()?)
    }
}

/// One encoder.
pub struct ResNet18 {
    conv1: Conv2d,
    bn1: BatchNorm,
    blocks: Vec<BasicBlock>,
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
        Ok(ResNet18 { conv1, bn1, blocks })
    }

    /// [B, C, H, W] -> [B, 8 w]; `train` selects batch statistics (and updates the running ones).
    pub fn forward(&self, x: &Tensor, train: bool) -> Result<Tensor> {
        let x = x.permute((0, 2, 3, 1))?.contiguous()?;
        let mut y = self.bn1.forward_relu(&self.conv1.forward(&x)?, train)?;
        y = max_pool_3_2_1(&y)?;
        for b in &self.blocks {
            y = b.forward(&y, train)?;
        }
        let (b, h, w, c) = y.dims4()?;
        Ok(y.reshape((b, h * w, c))?.mean(1)?)
    }
}
