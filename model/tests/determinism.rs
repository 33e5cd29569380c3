//! Same seed, data and thread count: the same bytes; the weights file reads back into the same
//! model; its keys are torchvision's and sorted.

use irispath_model::checkpoint::{load, save, CONFIG_FILE, WEIGHTS_FILE};
use irispath_model::sample::{batch, Sample};
use irispath_model::train::{train, Silent};
use irispath_model::{ArchOptions, FusionNet, TrainOptions, Variant};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn samples(n: usize, px: usize) -> Vec<Sample> {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    (0..n)
        .map(|i| {
            let cost = rng.random_range(0.0..3.0f32);
            Sample {
                // The cost is visible in the patches, so training has something to find.
                rgb: (0..3 * px * px)
                    .map(|_| cost * 60.0 + rng.random_range(0.0..40.0))
                    .collect(),
                ir: (0..px * px)
                    .map(|_| 1000.0 + cost * 100.0 + rng.random_range(0.0..50.0))
                    .collect(),
                speed_mps: rng.random_range(0.2..2.0),
                cost,
                stamp_ns: i as i64,
            }
        })
        .collect()
}

fn train_into(dir: &std::path::Path, seed: u64, variant: Variant) -> (Vec<u8>, Vec<u8>) {
    let data = samples(8, 32);
    let arch = ArchOptions {
        variant,
        patch_px: 32,
        fourier_m: 4,
        seed,
        ..ArchOptions::default()
    };
    let opts = TrainOptions {
        epochs: 2,
        batch: 4,
        ..TrainOptions::default()
    };
    let t = train(&arch, &opts, &data[..6], &data[6..], None, &Silent).unwrap();
    save(dir, &t.net.config, &t.params).unwrap();
    (
        std::fs::read(dir.join(WEIGHTS_FILE)).unwrap(),
        std::fs::read(dir.join(CONFIG_FILE)).unwrap(),
    )
}

#[test]
fn two_trainings_with_one_seed_write_the_same_bytes_and_another_seed_does_not() {
    let tmp = tempfile::tempdir().unwrap();
    let a = train_into(&tmp.path().join("a"), 1, Variant::Fusion);
    let b = train_into(&tmp.path().join("b"), 1, Variant::Fusion);
    assert!(
        a.0 == b.0,
        "model.safetensors differs between two trainings"
    );
    assert_eq!(a.1, b.1);
    let c = train_into(&tmp.path().join("c"), 2, Variant::Fusion);
    assert!(a.0 != c.0);
}

#[test]
fn the_weights_file_has_sorted_torchvision_keys_and_loads_back_into_the_same_model() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("m");
    let (bytes, _) = train_into(&dir, 3, Variant::Ir);
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let text = std::str::from_utf8(&bytes[8..8 + n]).unwrap();
    let keys: Vec<&String> = header.as_object().unwrap().keys().collect();
    let mut positions: Vec<usize> = keys
        .iter()
        .map(|k| text.find(&format!("\"{k}\"")).unwrap())
        .collect();
    let written = positions.clone();
    positions.sort();
    assert_eq!(written, positions, "keys not written in sorted order");
    for k in [
        "ir.conv1.weight",
        "ir.bn1.running_mean",
        "ir.layer1.0.conv1.weight",
        "ir.layer2.0.downsample.1.running_var",
        "fusion.2.bias",
    ] {
        assert!(header.get(k).is_some(), "no {k}");
    }
    assert!(
        header.get("rgb.conv1.weight").is_none(),
        "the IR variant has no RGB encoder"
    );
    assert_eq!(
        header["ir.conv1.weight"]["shape"],
        serde_json::json!([64, 1, 7, 7])
    );
    // Training moved the running statistics away from their initial values.
    let loaded = load(&dir).unwrap();
    let rv = loaded.params.named()["ir.bn1.running_var"]
        .as_tensor()
        .to_vec1::<f32>()
        .unwrap();
    assert!(rv.iter().any(|v| (v - 1.0).abs() > 1e-3));
    // Inference of the loaded model equals that of a second load (and is finite).
    let data = samples(4, 32);
    let refs: Vec<&Sample> = data.iter().collect();
    let b = batch(&refs, &loaded.net.config.normalisation, 32).unwrap();
    let infer = |net: &FusionNet| {
        net.forward(&b.rgb, &b.ir, &b.speed)
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1::<f32>()
            .unwrap()
    };
    let y1 = infer(&loaded.net);
    let again = load(&dir).unwrap();
    let y2 = infer(&again.net);
    assert_eq!(y1, y2);
    assert!(y1.iter().all(|v| v.is_finite()));
    assert_eq!(
        loaded.weights_sha256,
        irispath_model::checkpoint::sha256_hex(&bytes)
    );
}

#[test]
fn a_weights_file_missing_a_tensor_is_an_error_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("m");
    train_into(&dir, 4, Variant::Ir);
    let src = irispath_model::checkpoint::read_safetensors(&dir.join(WEIGHTS_FILE)).unwrap();
    let mut kept: std::collections::BTreeMap<String, candle_core::Tensor> =
        src.tensors.into_iter().collect();
    kept.remove("ir.layer3.1.bn2.running_mean");
    let bytes = irispath_model::checkpoint::safetensors_bytes(&kept).unwrap();
    std::fs::write(dir.join(WEIGHTS_FILE), bytes).unwrap();
    let err = load(&dir).err().unwrap().to_string();
    assert!(
        err.contains("ir.layer3.1.bn2.running_mean") && err.contains(WEIGHTS_FILE),
        "{err}"
    );
}
