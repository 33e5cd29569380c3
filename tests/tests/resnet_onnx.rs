//! The model's ResNet-18 encoders and the `--init` loader against a ResNet-18 graph built
//! independently after torchvision's definition (the onnx package's helpers, run by ONNX
//! Runtime: tests/peers/resnet_judge.py), from the same safetensors files: a torchvision-layout
//! file written with Python's safetensors (random weights and running statistics, fc.* and
//! num_batches_tracked included) loaded as `--init` does, and the model's own weights file.

use candle_core::{Device, Tensor};
use irispath_e2e::peer;
use irispath_model::costmap::npy::npy_f32;
use irispath_model::{ArchOptions, Sample, Variant};
use rand::{Rng, SeedableRng};
use serde_json::Value;
use std::path::Path;

const PATCH_PX: usize = 64;
const N: usize = 3;

fn samples() -> Vec<Sample> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    (0..N)
        .map(|i| Sample {
            rgb: (0..3 * PATCH_PX * PATCH_PX)
                .map(|_| rng.random_range(0.0..255.0))
                .collect(),
            ir: (0..PATCH_PX * PATCH_PX)
                .map(|_| rng.random_range(21000.0..26000.0))
                .collect(),
            speed_mps: 1.0,
            cost: i as f32,
            stamp_ns: i as i64,
        })
        .collect()
}

fn write_npy(path: &Path, t: &Tensor) {
    let shape = t.dims().to_vec();
    let values = t
        .flatten_all()
        .and_then(|t| t.to_vec1::<f32>())
        .expect("values");
    std::fs::write(path, npy_f32(&shape, &values)).expect("npy");
}

/// What the judge says of the encoder under `prefix` in `weights` on `input`.
fn judge(weights: &Path, prefix: &str, channels: usize, input: &Path, features: &Path) -> Value {
    let text = peer(
        "resnet_judge.py",
        &[
            "check".as_ref(),
            weights.as_os_str(),
            prefix.as_ref(),
            channels.to_string().as_ref(),
            input.as_os_str(),
            features.as_os_str(),
        ],
    );
    serde_json::from_str(&text).expect("json")
}

fn assert_agrees(what: &str, v: &Value) {
    let diff = v["max_abs_diff"].as_f64().expect("diff");
    let scale = v["max_abs_feature"].as_f64().expect("scale");
    assert_eq!(v["shape"], v["expected_shape"], "{what}: {v}");
    assert!(
        v["mean_abs_feature"].as_f64().expect("mean") > 1e-3,
        "{what}: features of some size: {v}"
    );
    assert!(diff <= 1e-4 * scale.max(1.0), "{what}: {v}");
}

/// The normalised inputs and the features of both encoders of `net`, written as .npy.
fn features(net: &irispath_model::FusionNet, samples: &[Sample], dir: &Path) {
    let refs: Vec<&Sample> = samples.iter().collect();
    let b =
        irispath_model::sample::batch(&refs, &net.config.normalisation, PATCH_PX).expect("batch");
    let n = &net.config.normalisation;
    let dev = Device::Cpu;
    let mean = Tensor::from_slice(&n.rgb_mean, (1, 3, 1, 1), &dev).expect("mean");
    let std = Tensor::from_slice(&n.rgb_std, (1, 3, 1, 1), &dev).expect("std");
    let rgb = b
        .rgb
        .broadcast_sub(&mean)
        .and_then(|x| x.broadcast_div(&std))
        .expect("rgb");
    // The model's IR normalisation, written out here: each patch less its own mean when the
    // model centres (the default), then the training split's constants.
    let ir = if net.config.ir_centred {
        let m =
            b.ir.mean_keepdim(3)
                .and_then(|m| m.mean_keepdim(2))
                .expect("mean");
        b.ir.broadcast_sub(&m).expect("centred")
    } else {
        b.ir.clone()
    };
    let ir = ((&ir - f64::from(n.ir_mean)).expect("ir") / f64::from(n.ir_std)).expect("ir");
    write_npy(&dir.join("rgb_in.npy"), &rgb);
    write_npy(&dir.join("ir_in.npy"), &ir);
    let (f_rgb, f_ir) = net.encoder_features(&b.rgb, &b.ir).expect("features");
    write_npy(&dir.join("rgb_features.npy"), &f_rgb.expect("rgb encoder"));
    write_npy(&dir.join("ir_features.npy"), &f_ir.expect("ir encoder"));
}

#[test]
fn the_encoders_and_init_agree_with_an_independent_resnet18_graph_in_onnx_runtime() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let tv = d.join("resnet18.safetensors");
    peer(
        "resnet_judge.py",
        &["torchvision".as_ref(), tv.as_os_str(), "5".as_ref()],
    );
    let source = irispath_model::init::torchvision_source(&tv, Variant::Fusion).expect("init");
    let arch = ArchOptions {
        variant: Variant::Fusion,
        patch_px: PATCH_PX,
        ..ArchOptions::default()
    };
    let patches = samples();
    let (net, params) =
        irispath_model::train::build(&arch, &patches, Some(source)).expect("network");
    features(&net, &patches, d);
    // --init: the torchvision file itself, the IR conv1 the mean of the RGB channels.
    for (prefix, channels, input, feats) in [
        ("", 3, "rgb_in.npy", "rgb_features.npy"),
        ("", 1, "ir_in.npy", "ir_features.npy"),
    ] {
        let v = judge(&tv, prefix, channels, &d.join(input), &d.join(feats));
        eprintln!("--init, {channels} channels: {v}");
        assert_agrees(&format!("--init, {channels} channels"), &v);
        assert_eq!(v["keys"], 122, "every key of resnet18().state_dict(): {v}");
    }
    // The model's own weights file: torchvision key names under rgb. and ir.
    let model = d.join("model");
    irispath_model::checkpoint::save(&model, &net.config, &params).expect("save");
    let weights = model.join("model.safetensors");
    for (prefix, channels, input, feats) in [
        ("rgb.", 3, "rgb_in.npy", "rgb_features.npy"),
        ("ir.", 1, "ir_in.npy", "ir_features.npy"),
    ] {
        let v = judge(&weights, prefix, channels, &d.join(input), &d.join(feats));
        eprintln!("model.safetensors {prefix}: {v}");
        assert_agrees(&format!("model.safetensors {prefix}"), &v);
    }
    // A wrong --init (a layer missing) is refused with the file's name.
    let broken = irispath_model::init::torchvision_source(&weights, Variant::Fusion);
    let e = broken.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(
        e.contains("model.safetensors") && e.contains("torchvision ResNet-18"),
        "{e}"
    );
}
