//! Spike: one training step of two ResNet-18 encoders (RGB 3ch, IR 1ch) on 64x64 patches, CPU.
use candle_core::{DType, Device, Module, Result, Tensor, D};
use candle_nn::{
    batch_norm, conv2d_no_bias, linear, BatchNormConfig, Conv2dConfig, ModuleT, Optimizer,
    VarBuilder, VarMap,
};

fn conv(
    vb: VarBuilder,
    cin: usize,
    cout: usize,
    k: usize,
    stride: usize,
    pad: usize,
) -> Result<candle_nn::Conv2d> {
    conv2d_no_bias(
        cin,
        cout,
        k,
        Conv2dConfig {
            stride,
            padding: pad,
            ..Default::default()
        },
        vb,
    )
}

/// Max pool 3/2/1 as the max over nine shifted strided views (differentiable).
fn maxpool_3_2_1(x: &Tensor) -> Result<Tensor> {
    let (_b, _c, h, w) = x.dims4()?;
    let xp = x.pad_with_same(2, 1, 1)?.pad_with_same(3, 1, 1)?;
    let ho = (h + 2 - 3) / 2 + 1;
    let wo = (w + 2 - 3) / 2 + 1;
    let mut out: Option<Tensor> = None;
    for dy in 0..3 {
        for dx in 0..3 {
            // rows dy, dy+2, ..., take ho of them
            let v = xp.narrow(2, dy, 2 * ho - 1)?.narrow(3, dx, 2 * wo - 1)?;
            // stride-2 subsample via reshape trick: pad to even then reshape
            let v = v.pad_with_zeros(2, 0, 1)?.pad_with_zeros(3, 0, 1)?;
            let (b, c, hh, ww) = v.dims4()?;
            let v = v
                .reshape((b, c, hh / 2, 2, ww / 2, 2))?
                .narrow(3, 0, 1)?
                .narrow(5, 0, 1)?
                .reshape((b, c, hh / 2, ww / 2))?;
            out = Some(match out {
                None => v,
                Some(o) => o.maximum(&v)?,
            });
        }
    }
    Ok(out.unwrap())
}

struct Block {
    c1: candle_nn::Conv2d,
    b1: candle_nn::BatchNorm,
    c2: candle_nn::Conv2d,
    b2: candle_nn::BatchNorm,
    down: Option<(candle_nn::Conv2d, candle_nn::BatchNorm)>,
}
impl Block {
    fn new(vb: VarBuilder, cin: usize, cout: usize, stride: usize) -> Result<Self> {
        let down = if stride != 1 || cin != cout {
            Some((
                conv(vb.pp("downsample.0"), cin, cout, 1, stride, 0)?,
                batch_norm(cout, BatchNormConfig::default(), vb.pp("downsample.1"))?,
            ))
        } else {
            None
        };
        Ok(Block {
            c1: conv(vb.pp("conv1"), cin, cout, 3, stride, 1)?,
            b1: batch_norm(cout, BatchNormConfig::default(), vb.pp("bn1"))?,
            c2: conv(vb.pp("conv2"), cout, cout, 3, 1, 1)?,
            b2: batch_norm(cout, BatchNormConfig::default(), vb.pp("bn2"))?,
            down,
        })
    }
    fn fwd(&self, x: &Tensor, train: bool) -> Result<Tensor> {
        let y = self.b1.forward_t(&self.c1.forward(x)?, train)?.relu()?;
        let y = self.b2.forward_t(&self.c2.forward(&y)?, train)?;
        let s = match &self.down {
            Some((c, b)) => b.forward_t(&c.forward(x)?, train)?,
            None => x.clone(),
        };
        (y + s)?.relu()
    }
}
struct ResNet18 {
    conv1: candle_nn::Conv2d,
    bn1: candle_nn::BatchNorm,
    blocks: Vec<Block>,
}
impl ResNet18 {
    fn new(vb: VarBuilder, cin: usize) -> Result<Self> {
        let mut blocks = Vec::new();
        let mut c = 64;
        for (l, (cout, stride)) in [(64, 1), (128, 2), (256, 2), (512, 2)]
            .into_iter()
            .enumerate()
        {
            blocks.push(Block::new(
                vb.pp(format!("layer{}.0", l + 1)),
                c,
                cout,
                stride,
            )?);
            blocks.push(Block::new(
                vb.pp(format!("layer{}.1", l + 1)),
                cout,
                cout,
                1,
            )?);
            c = cout;
        }
        Ok(ResNet18 {
            conv1: conv(vb.pp("conv1"), cin, 64, 7, 2, 3)?,
            bn1: batch_norm(64, BatchNormConfig::default(), vb.pp("bn1"))?,
            blocks,
        })
    }
    fn fwd(&self, x: &Tensor, train: bool) -> Result<Tensor> {
        let mut y = self.bn1.forward_t(&self.conv1.forward(x)?, train)?.relu()?;
        y = maxpool_3_2_1(&y)?;
        for b in &self.blocks {
            y = b.fwd(&y, train)?;
        }
        y.mean(D::Minus1)?.mean(D::Minus1)
    }
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let batch: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(16);
    let px: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(64);
    let steps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(3);
    let dev = Device::Cpu;
    let vm = VarMap::new();
    let vb = VarBuilder::from_varmap(&vm, DType::F32, &dev);
    let rgb = ResNet18::new(vb.pp("rgb"), 3)?;
    let ir = ResNet18::new(vb.pp("ir"), 1)?;
    let head = linear(1024, 1, vb.pp("head"))?;
    let mut opt = candle_nn::AdamW::new(
        vm.all_vars(),
        candle_nn::ParamsAdamW {
            lr: 1e-3,
            ..Default::default()
        },
    )?;
    let xr = Tensor::randn(0f32, 1., (batch, 3, px, px), &dev)?;
    let xi = Tensor::randn(0f32, 1., (batch, 1, px, px), &dev)?;
    let y = Tensor::randn(0f32, 1., (batch, 1), &dev)?;
    for s in 0..steps {
        let t0 = std::time::Instant::now();
        let f = Tensor::cat(&[rgb.fwd(&xr, true)?, ir.fwd(&xi, true)?], 1)?;
        let p = head.forward(&f)?;
        let loss = (p - &y)?.sqr()?.mean_all()?;
        let t1 = t0.elapsed();
        opt.backward_step(&loss)?;
        println!("step {s}: loss {:.4}, forward {:.3} s, step total {:.3} s (batch {batch}, {px}px, threads {})", loss.to_scalar::<f32>()?, t1.as_secs_f64(), t0.elapsed().as_secs_f64(), candle_core::utils::get_num_threads());
    }
    Ok(())
}
