//! The hand-written pieces of the backward pass against finite differences: the stem max pool,
//! the unfold convolution, the fused BatchNorm (with and without its ReLU), and a whole training
//! step. The pieces take channels-last images; the tests build channels-first ones and permute.

mod common;

use candle_core::{Device, Tensor, Var, D};
use common::samples;
use irispath_model::batchnorm::BatchNorm2d;
use irispath_model::conv::Conv2d;
use irispath_model::maxpool::max_pool_3_2_1;
use irispath_model::params::Params;
use irispath_model::sample::Sample;
use irispath_model::train::build;
use irispath_model::{ArchOptions, Variant};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random(shape: &[usize], seed: u64) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..shape.iter().product::<usize>())
        .map(|_| rng.random_range(-1.0..1.0))
        .collect()
}

/// d(loss)/dx by central differences, element by element.
fn numeric(x: &[f32], shape: &[usize], eps: f32, loss: &dyn Fn(&Tensor) -> f32) -> Vec<f32> {
    (0..x.len())
        .map(|i| {
            let mut p = x.to_vec();
            p[i] += eps;
            let lp = loss(&Tensor::from_vec(p.clone(), shape, &Device::Cpu).unwrap());
            p[i] -= 2.0 * eps;
            let lm = loss(&Tensor::from_vec(p, shape, &Device::Cpu).unwrap());
            (lp - lm) / (2.0 * eps)
        })
        .collect()
}

fn analytic(x: &[f32], shape: &[usize], loss: &dyn Fn(&Tensor) -> Tensor) -> Vec<f32> {
    let v = Var::from_tensor(&Tensor::from_vec(x.to_vec(), shape, &Device::Cpu).unwrap()).unwrap();
    let l = loss(v.as_tensor());
    let g = l.backward().unwrap();
    g.get(v.as_tensor())
        .unwrap()
        .flatten_all()
        .unwrap()
        .to_vec1()
        .unwrap()
}

/// Channels-first [B, C, H, W] to channels-last [B, H, W, C] and back.
fn to_nhwc(t: &Tensor) -> Tensor {
    t.permute((0, 2, 3, 1)).unwrap().contiguous().unwrap()
}
fn to_nchw(t: &Tensor) -> Tensor {
    t.permute((0, 3, 1, 2)).unwrap().contiguous().unwrap()
}

fn assert_close(a: &[f32], b: &[f32], tol: f32, what: &str) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol * (1.0 + x.abs().max(y.abs())),
            "{what}: element {i}: analytic {x}, numeric {y}"
        );
    }
}

/// A plain max pool 3/2/1 (padding never wins).
fn reference_pool(x: &[f32], c: usize, h: usize, w: usize) -> Vec<f32> {
    let (ho, wo) = ((h - 1) / 2 + 1, (w - 1) / 2 + 1);
    let mut out = Vec::new();
    for ch in 0..c {
        for oy in 0..ho {
            for ox in 0..wo {
                let mut m = f32::NEG_INFINITY;
                for ky in 0..3 {
                    for kx in 0..3 {
                        let (y, xx) = ((2 * oy + ky) as isize - 1, (2 * ox + kx) as isize - 1);
                        if y >= 0 && xx >= 0 && (y as usize) < h && (xx as usize) < w {
                            m = m.max(x[(ch * h + y as usize) * w + xx as usize]);
                        }
                    }
                }
                out.push(m);
            }
        }
    }
    out
}

#[test]
fn max_pool_matches_a_plain_pool_and_its_gradient_matches_finite_differences() {
    for (h, w) in [(8, 8), (7, 6), (5, 9)] {
        let shape = [1, 2, h, w];
        // Distinct values 0.1 apart: a step of 0.02 never changes which element wins.
        let mut x: Vec<f32> = (0..2 * h * w).map(|i| i as f32 * 0.1 - 3.0).collect();
        x.shuffle(&mut ChaCha8Rng::seed_from_u64(h as u64 * 31 + w as u64));
        let pool = |t: &Tensor| to_nchw(&max_pool_3_2_1(&to_nhwc(t)).unwrap());
        let pooled = pool(&Tensor::from_vec(x.clone(), &shape[..], &Device::Cpu).unwrap());
        let (ho, wo) = ((h - 1) / 2 + 1, (w - 1) / 2 + 1);
        assert_eq!(pooled.dims(), [1, 2, ho, wo]);
        assert_eq!(
            pooled.flatten_all().unwrap().to_vec1::<f32>().unwrap(),
            reference_pool(&x, 2, h, w),
            "{h}x{w}"
        );
        let r = Tensor::from_vec(random(&[1, 2, ho, wo], 7), (1, 2, ho, wo), &Device::Cpu).unwrap();
        let loss = |t: &Tensor| (pool(t) * &r).unwrap().sum_all().unwrap();
        let a = analytic(&x, &shape, &loss);
        let n = numeric(&x, &shape, 0.02, &|t| loss(t).to_scalar::<f32>().unwrap());
        assert_close(&a, &n, 1e-3, &format!("max pool {h}x{w}"));
        // Every output's gradient lands on exactly one input.
        let total: f32 = a.iter().sum();
        let expected: f32 = r
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap()
            .iter()
            .sum();
        assert!((total - expected).abs() < 1e-4, "{total} vs {expected}");
    }
}

#[test]
fn unfold_convolution_matches_candle_and_finite_differences() {
    // (1, 1, 0): the 1x1 convolution without an unfold.
    for (k, stride, pad, h) in [
        (3, 1, 1, 6),
        (3, 2, 1, 7),
        (7, 2, 3, 9),
        (1, 2, 0, 6),
        (1, 1, 0, 5),
    ] {
        let mut p = Params::seeded(k as u64 + stride as u64);
        let conv = Conv2d::new(&mut p, "c", 2, 3, k, stride, pad).unwrap();
        let shape = [2, 2, h, h];
        let x = random(&shape, 11);
        let xt = Tensor::from_vec(x.clone(), &shape[..], &Device::Cpu).unwrap();
        let conv_nchw = |t: &Tensor| to_nchw(&conv.forward(&to_nhwc(t)).unwrap());
        let ours = conv_nchw(&xt);
        let theirs = xt.conv2d(&conv.weight, pad, stride, 1, 1).unwrap();
        assert_eq!(ours.dims(), theirs.dims());
        let diff = (ours.clone() - theirs)
            .unwrap()
            .abs()
            .unwrap()
            .max_all()
            .unwrap();
        assert!(
            diff.to_scalar::<f32>().unwrap() < 1e-4,
            "k {k} stride {stride}"
        );
        let r = Tensor::from_vec(random(ours.dims(), 5), ours.dims(), &Device::Cpu).unwrap();
        let loss = |t: &Tensor| (conv_nchw(t) * &r).unwrap().sum_all().unwrap();
        let a = analytic(&x, &shape, &loss);
        let n = numeric(&x, &shape, 1e-2, &|t| loss(t).to_scalar::<f32>().unwrap());
        assert_close(&a, &n, 2e-3, &format!("conv k {k} stride {stride}"));
        // The weight's gradient, from the convolution's own backward.
        let w = conv.weight.flatten_all().unwrap().to_vec1::<f32>().unwrap();
        let w_shape = conv.weight.dims().to_vec();
        let with_weight = |wt: &Tensor| {
            let c = Conv2d {
                weight: wt.clone(),
                kernel: k,
                stride,
                padding: pad,
                input_grad: true,
            };
            (to_nchw(&c.forward(&to_nhwc(&xt)).unwrap()) * &r)
                .unwrap()
                .sum_all()
                .unwrap()
        };
        let a = analytic(&w, &w_shape, &with_weight);
        let n = numeric(&w, &w_shape, 1e-2, &|t| {
            with_weight(t).to_scalar::<f32>().unwrap()
        });
        assert_close(&a, &n, 2e-3, &format!("conv weight k {k} stride {stride}"));
    }
    // A stem on data computes no input gradient, the same weight gradient.
    let mut p = Params::seeded(9);
    let conv = Conv2d::new(&mut p, "c", 2, 3, 3, 2, 1).unwrap();
    let x = Tensor::from_vec(random(&[2, 7, 7, 2], 4), (2, 7, 7, 2), &Device::Cpu).unwrap();
    let stem = Conv2d::new(&mut Params::seeded(9), "c", 2, 3, 3, 2, 1)
        .unwrap()
        .on_data();
    let xv = Var::from_tensor(&x).unwrap();
    let g_full = conv
        .forward(xv.as_tensor())
        .unwrap()
        .sum_all()
        .unwrap()
        .backward()
        .unwrap();
    let g_stem = stem
        .forward(xv.as_tensor())
        .unwrap()
        .sum_all()
        .unwrap()
        .backward()
        .unwrap();
    assert!(g_full.get(xv.as_tensor()).is_some());
    assert!(g_stem.get(xv.as_tensor()).is_none());
    assert_eq!(
        g_full
            .get(&conv.weight)
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap(),
        g_stem
            .get(&stem.weight)
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap()
    );
}

#[test]
fn batch_norm_gradient_matches_finite_differences_and_updates_running_statistics() {
    let mut p = Params::seeded(3);
    let bn = BatchNorm2d::new(&mut p, "bn", 3).unwrap();
    // Channels-last: 4 images of 3x2 pixels, 3 channels.
    let shape = [4, 3, 2, 3];
    let x: Vec<f32> = random(&shape, 2).iter().map(|v| v * 2.0 + 0.5).collect();
    let r = Tensor::from_vec(random(&shape, 9), &shape[..], &Device::Cpu).unwrap();
    // The loss is nonlinear in the output, so the mean and variance terms of the backward count.
    for relu in [false, true] {
        let loss = |t: &Tensor| {
            let y = if relu {
                bn.forward_relu(t, true).unwrap()
            } else {
                bn.forward(t, true).unwrap()
            };
            (y * &r).unwrap().sqr().unwrap().sum_all().unwrap()
        };
        let a = analytic(&x, &shape, &loss);
        let n = numeric(&x, &shape, 1e-2, &|t| loss(t).to_scalar::<f32>().unwrap());
        assert_close(&a, &n, 5e-3, &format!("batch norm, relu {relu}"));
    }
    // The fused ReLU is the ReLU of the plain output.
    let xt = Tensor::from_vec(x.clone(), &shape[..], &Device::Cpu).unwrap();
    let plain = bn.forward(&xt, true).unwrap().relu().unwrap();
    let fused = bn.forward_relu(&xt, true).unwrap();
    assert_eq!(
        plain.flatten_all().unwrap().to_vec1::<f32>().unwrap(),
        fused.flatten_all().unwrap().to_vec1::<f32>().unwrap()
    );
    // Running statistics moved by 0.1 towards the batch's (unbiased variance), per call.
    let mut q = Params::seeded(4);
    let bn2 = BatchNorm2d::new(&mut q, "bn", 3).unwrap();
    bn2.forward(&xt, true).unwrap();
    let per_channel = xt
        .reshape((24, 3))
        .unwrap()
        .t()
        .unwrap()
        .contiguous()
        .unwrap();
    let mean = per_channel
        .mean(D::Minus1)
        .unwrap()
        .to_vec1::<f32>()
        .unwrap();
    let named = q.named();
    let rm = named["bn.running_mean"]
        .as_tensor()
        .to_vec1::<f32>()
        .unwrap();
    let rv = named["bn.running_var"]
        .as_tensor()
        .to_vec1::<f32>()
        .unwrap();
    let vals = per_channel.to_vec2::<f32>().unwrap();
    for c in 0..3 {
        assert!((rm[c] - 0.1 * mean[c]).abs() < 1e-5);
        let n = vals[c].len() as f32;
        let var = vals[c].iter().map(|v| (v - mean[c]).powi(2)).sum::<f32>() / (n - 1.0);
        assert!(
            (rv[c] - (0.9 + 0.1 * var)).abs() < 1e-4,
            "{} vs {}",
            rv[c],
            0.9 + 0.1 * var
        );
    }
}

#[test]
fn a_training_step_follows_the_finite_difference_gradient() {
    // 64 px and 8 samples: at 32 px layer4's BatchNorm normalises one value per sample, and the
    // loss is too ill-conditioned for float32 differences.
    let px = 64;
    let data = samples(8, px, 1);
    // The IR counts' level kept (not the default centring): with centred patches the largest
    // gradient of fusion.0.weight lies next to a ReLU kink, where the central difference moves
    // with the step (0.0366 at 1e-2, 0.0299 at 2e-2 against 0.0378); the centring itself is a
    // mean subtraction with candle's own differentiable ops (tests/ir_centred.rs checks its values).
    let arch = ArchOptions {
        variant: Variant::Fusion,
        patch_px: px,
        fourier_m: 4,
        ir_centred: false,
        ..ArchOptions::default()
    };
    let (net, params) = build(&arch, &data, None).unwrap();
    let refs: Vec<&Sample> = data.iter().collect();
    let b = irispath_model::sample::batch(&refs, &net.config.normalisation, px).unwrap();
    // Batch statistics normalise, but the running ones must not drift between evaluations.
    let loss = || {
        let snap = params.snapshot().unwrap();
        let y = net
            .forward_normalised(&b.rgb, &b.ir, &b.speed, true)
            .unwrap();
        let l = (y - &b.target).unwrap().sqr().unwrap().mean_all().unwrap();
        params.restore(&snap).unwrap();
        l
    };
    let grads = loss().backward().unwrap();
    let named = params.named();
    // One entry per tensor, the one of largest gradient. The stem convolutions are left to the
    // unfold test: a step in them flips enough ReLUs and pool winners that float32 differences
    // scatter by 10-20%.
    let probes = [
        "fusion.2.bias",
        "fusion.0.weight",
        "speed_mlp.0.bias",
        "rgb_mlp.2.weight",
        "ir_mlp.0.bias",
        "ir.layer4.1.bn2.bias",
        "rgb.layer3.0.downsample.1.weight",
        "ir.bn1.weight",
        "rgb.layer2.1.bn2.weight",
    ];
    let mut checked = Vec::new();
    for name in probes {
        let var = &named[name];
        let all = grads
            .get(var.as_tensor())
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        let (i, g) = all
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, 0f32),
                |b, (i, g)| if g.abs() > b.1.abs() { (i, g) } else { b },
            );
        assert!(g != 0.0, "{name}: no gradient");
        let base = var
            .as_tensor()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap();
        let eps = 1e-2f32;
        let at = |d: f32| {
            let mut v = base.clone();
            v[i] += d;
            var.set(&Tensor::from_vec(v, var.shape(), &Device::Cpu).unwrap())
                .unwrap();
            let l = loss().to_scalar::<f32>().unwrap() as f64;
            var.set(&Tensor::from_vec(base.clone(), var.shape(), &Device::Cpu).unwrap())
                .unwrap();
            l
        };
        let numeric = ((at(eps) - at(-eps)) / (2.0 * eps as f64)) as f32;

        assert!(
            (g - numeric).abs() <= 0.03 * g.abs().max(numeric.abs()) + 3e-5,
            "{name}[{i}]: analytic {g}, numeric {numeric}"
        );
        checked.push((name, i, g));
    }
    // The first AdamW step moves each parameter by lr * sign(gradient) (plus the decay).
    let lr = 1e-3;
    let before: Vec<Vec<f32>> = checked
        .iter()
        .map(|(n, _, _)| {
            named[*n]
                .as_tensor()
                .flatten_all()
                .unwrap()
                .to_vec1()
                .unwrap()
        })
        .collect();
    let mut opt = irispath_model::adamw::AdamW::new(
        params.trainable(),
        irispath_model::adamw::AdamWConfig {
            lr,
            ..Default::default()
        },
    );
    opt.step(&grads).unwrap();
    for ((name, i, g), old) in checked.iter().zip(before) {
        let new = named[*name]
            .as_tensor()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap()[*i];
        let expected = old[*i] * (1.0 - lr as f32 * 0.01) - lr as f32 * g.signum();
        assert!(
            (new - expected).abs() < 1e-5,
            "{name}[{i}]: {new} vs {expected}"
        );
    }
}
