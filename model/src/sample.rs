//! One training or inference sample: co-registered patches, the speed and (for training) the
//! label's cost; and the batches the network takes.

use crate::config::Normalisation;
use crate::error::Result;
use candle_core::{Device, Tensor};

/// A patch pair of side `patch_px`, channel-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// 3 x i x i, 0..255; NaN where the warped RGB has no source.
    pub rgb: Vec<f32>,
    /// i x i raw IR counts.
    pub ir: Vec<f32>,
    pub speed_mps: f32,
    pub cost: f32,
    /// When the label's window was centred (the validation split's clock).
    pub stamp_ns: i64,
}

impl Sample {
    /// Fraction of RGB pixels without a source.
    pub fn rgb_missing(&self) -> f64 {
        let n = self.rgb.len() / 3;
        let missing = self.rgb[..n].iter().filter(|v| v.is_nan()).count();
        missing as f64 / n.max(1) as f64
    }
}

/// Normalisation constants of a training split: RGB (ignoring pixels without a source), IR
/// (with `ir_centred`, of each patch less its own mean), the speed's scale (its largest value)
/// and the cost.
pub fn normalisation_of(samples: &[Sample], ir_centred: bool) -> Normalisation {
    fn stats(values: impl Iterator<Item = f32>) -> (f32, f32) {
        let (mut n, mut s, mut s2) = (0f64, 0f64, 0f64);
        for v in values.filter(|v| v.is_finite()) {
            n += 1.0;
            s += v as f64;
            s2 += (v as f64) * (v as f64);
        }
        if n == 0.0 {
            return (0.0, 1.0);
        }
        let mean = s / n;
        let var = (s2 / n - mean * mean).max(0.0);
        (mean as f32, (var.sqrt() as f32).max(1e-3))
    }
    let mut n = Normalisation::default();
    for c in 0..3 {
        let (m, s) = stats(samples.iter().flat_map(|x| {
            let len = x.rgb.len() / 3;
            x.rgb[c * len..(c + 1) * len].iter().copied()
        }));
        n.rgb_mean[c] = m;
        n.rgb_std[c] = s;
    }
    (n.ir_mean, n.ir_std) = if ir_centred {
        let (_, std) = stats(samples.iter().flat_map(|x| {
            let mean = x.ir.iter().map(|v| f64::from(*v)).sum::<f64>() / x.ir.len().max(1) as f64;
            x.ir.iter().map(move |v| (f64::from(*v) - mean) as f32)
        }));
        (0.0, std)
    } else {
        stats(samples.iter().flat_map(|x| x.ir.iter().copied()))
    };
    let vmax = samples
        .iter()
        .map(|x| x.speed_mps.abs())
        .fold(0f32, f32::max);
    n.speed_scale = if vmax > 1e-3 { vmax } else { 1.0 };
    (n.cost_mean, n.cost_std) = stats(samples.iter().map(|x| x.cost));
    n
}

/// Batched inputs.
pub struct Batch {
    pub rgb: Tensor,
    pub ir: Tensor,
    pub speed: Tensor,
    /// Normalised costs [N, 1].
    pub target: Tensor,
}

/// The batch of `samples[idx]`; RGB pixels without a source take the channel mean (zero after
/// normalisation).
pub fn batch(samples: &[&Sample], norm: &Normalisation, patch_px: usize) -> Result<Batch> {
    let n = samples.len();
    let plane = patch_px * patch_px;
    let mut rgb = Vec::with_capacity(n * 3 * plane);
    let mut ir = Vec::with_capacity(n * plane);
    let mut speed = Vec::with_capacity(n);
    let mut target = Vec::with_capacity(n);
    for s in samples {
        for (i, v) in s.rgb.iter().enumerate() {
            rgb.push(if v.is_nan() {
                norm.rgb_mean[i / plane]
            } else {
                *v
            });
        }
        ir.extend_from_slice(&s.ir);
        speed.push(s.speed_mps);
        target.push((s.cost - norm.cost_mean) / norm.cost_std);
    }
    let dev = Device::Cpu;
    Ok(Batch {
        rgb: Tensor::from_vec(rgb, (n, 3, patch_px, patch_px), &dev)?,
        ir: Tensor::from_vec(ir, (n, 1, patch_px, patch_px), &dev)?,
        speed: Tensor::from_vec(speed, (n, 1), &dev)?,
        target: Tensor::from_vec(target, (n, 1), &dev)?,
    })
}
