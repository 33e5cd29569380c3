//! `irispath train` on a tiny synthetic run: the model folder holds the weights (sorted
//! torchvision keys), the configuration, the training report and the loss plot, with contents
//! that follow from the data; the same seed gives the same bytes.

mod common;

use common::{data_folder, irispath, ok};
use irispath_testdirs::SharedDir;
use serde_json::Value;
use sha2::{Digest, Sha256};
use std::ffi::OsStr;
use std::path::Path;
use std::sync::OnceLock;

struct Data {
    dir: SharedDir,
}

fn data() -> &'static Data {
    static D: OnceLock<Data> = OnceLock::new();
    D.get_or_init(|| {
        let dir = SharedDir::new().expect("tmp");
        data_folder(&dir.path().join("data"), 8.0, false);
        Data { dir }
    })
}

/// Trains a tiny fusion model (32 px patches, 2 epochs) into `name`.
fn train(name: &str, seed: u64) -> std::path::PathBuf {
    let d = data();
    let out = d.dir.path().join(name);
    let seed = seed.to_string();
    ok(&[
        "train".as_ref(),
        d.dir.path().join("data").as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--patch-px".as_ref(),
        "32".as_ref(),
        "--fourier-m".as_ref(),
        "4".as_ref(),
        "--epochs".as_ref(),
        "2".as_ref(),
        "--batch".as_ref(),
        "4".as_ref(),
        "--val-block-s".as_ref(),
        "2.5".as_ref(),
        "--val-fraction".as_ref(),
        "0.4".as_ref(),
        "--seed".as_ref(),
        seed.as_ref(),
    ]);
    out
}

fn json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).expect("read")).expect("json")
}

/// training.json without what depends on the clock.
fn timeless(mut v: Value) -> Value {
    if let Some(o) = v.as_object_mut() {
        o.remove("seconds");
        o.remove("samples_per_second");
    }
    if let Some(epochs) = v["epochs"].as_array_mut() {
        for e in epochs {
            if let Some(o) = e.as_object_mut() {
                o.remove("seconds");
            }
        }
    }
    v
}

#[test]
fn train_writes_a_complete_model_folder_and_the_same_seed_gives_the_same_bytes() {
    let a = train("model-a", 1);
    let weights = std::fs::read(a.join("model.safetensors")).expect("weights");
    // The safetensors header: torchvision names under rgb. and ir., sorted, float32.
    let n = u64::from_le_bytes(weights[..8].try_into().expect("8 bytes")) as usize;
    let header: Value = serde_json::from_slice(&weights[8..8 + n]).expect("header");
    let text = std::str::from_utf8(&weights[8..8 + n]).expect("utf8");
    let keys: Vec<&String> = header.as_object().expect("object").keys().collect();
    for k in [
        "rgb.conv1.weight",
        "ir.conv1.weight",
        "ir.bn1.running_mean",
        "rgb.layer4.1.bn2.weight",
    ] {
        assert!(header.get(k).is_some(), "{k} in the weights");
    }
    assert_eq!(
        header["ir.conv1.weight"]["shape"],
        serde_json::json!([64, 1, 7, 7])
    );
    assert_eq!(
        header["rgb.conv1.weight"]["shape"],
        serde_json::json!([64, 3, 7, 7])
    );
    let positions: Vec<usize> = keys
        .iter()
        .map(|k| text.find(&format!("\"{k}\"")).expect("key"))
        .collect();
    assert!(positions.windows(2).all(|w| w[0] < w[1]), "keys in order");

    let config = json(&a.join("config.json"));
    assert_eq!(config["variant"], "fusion");
    assert_eq!(config["patch_px"], 32);
    assert_eq!(config["rgb_channels"], 3);
    assert_eq!(config["ir_channels"], 1);
    assert_eq!(config["fourier_b"].as_array().map(Vec::len), Some(4));
    let norm = &config["normalisation"];
    // The default centres each IR patch: the constant mean is 0 and the std that of the
    // patches' contrast, far below the raw counts' level (about 24000 at 25 C). RGB in 0..255;
    // costs are positive.
    assert_eq!(config["ir_centred"], true);
    assert_eq!(norm["ir_mean"], 0.0);
    let ir_std = norm["ir_std"].as_f64().expect("ir_std");
    assert!((1.0..5_000.0).contains(&ir_std), "ir_std {ir_std}");
    for c in 0..3 {
        let m = norm["rgb_mean"][c].as_f64().expect("rgb_mean");
        assert!((1.0..254.0).contains(&m), "rgb_mean {m}");
    }
    assert!(norm["cost_mean"].as_f64().expect("cost_mean") > 0.0);
    assert!(norm["cost_std"].as_f64().expect("cost_std") > 0.0);

    let report = json(&a.join("training.json"));
    assert_eq!(report["seed"], 1);
    assert_eq!(report["variant"], "fusion");
    let epochs = report["epochs"].as_array().expect("epochs");
    assert!(!epochs.is_empty() && epochs.len() <= 2, "{epochs:?}");
    for e in epochs {
        assert!(e["train_loss"].as_f64().expect("loss").is_finite());
    }
    let (tr, va) = (
        report["train_samples"].as_u64().expect("train"),
        report["val_samples"].as_u64().expect("val"),
    );
    assert!(tr >= 4, "{tr} training samples");
    assert!(va >= 1, "{va} validation samples");
    assert_eq!(
        report["load"]["samples"].as_u64(),
        Some(tr + va + report["left_out_by_split"].as_u64().expect("left"))
    );
    let sha: String = Sha256::digest(&weights)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert_eq!(report["model_sha256"].as_str(), Some(sha.as_str()));
    let inputs = report["load"]["inputs"].as_object().expect("inputs");
    assert_eq!(inputs.len(), 2, "pairs.parquet and labels.parquet");
    assert!(inputs
        .values()
        .all(|h| h.as_str().map(str::len) == Some(64)));

    let plot = image::open(a.join("loss.png")).expect("loss.png").to_rgb8();
    assert_eq!(plot.dimensions(), (480, 320));
    // The training loss is drawn (its blue).
    assert!(
        plot.pixels().any(|p| p.0 == [31, 119, 180]),
        "a training line"
    );

    let b = train("model-b", 1);
    for f in ["model.safetensors", "config.json", "loss.png"] {
        assert!(
            std::fs::read(a.join(f)).expect("a") == std::fs::read(b.join(f)).expect("b"),
            "{f} differs between two trainings with one seed"
        );
    }
    assert_eq!(
        timeless(report),
        timeless(json(&b.join("training.json"))),
        "training.json apart from the times"
    );
}

#[test]
fn train_names_the_missing_table() {
    let dir = tempfile::tempdir().expect("tmp");
    let o = irispath(&[
        "train".as_ref(),
        dir.path().as_os_str(),
        "-o".as_ref(),
        dir.path().join("m").as_os_str(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("pairs.parquet"), "{err}");
}

#[test]
fn a_narrow_encoder_has_the_resnet18_keys_at_its_width_and_refuses_torchvision_weights() {
    let d = data();
    let out = d.dir.path().join("model-narrow");
    let args = |extra: &[&str]| -> Vec<std::ffi::OsString> {
        let mut v: Vec<std::ffi::OsString> = vec![
            "train".into(),
            d.dir.path().join("data").into(),
            "-o".into(),
            out.clone().into(),
            "--patch-px".into(),
            "32".into(),
            "--epochs".into(),
            "1".into(),
            "--encoder-width".into(),
            "8".into(),
        ];
        v.extend(extra.iter().map(std::ffi::OsString::from));
        v
    };
    let plain = args(&[]);
    ok(&refs(&plain));
    let weights = std::fs::read(out.join("model.safetensors")).expect("weights");
    let n = u64::from_le_bytes(weights[..8].try_into().expect("8 bytes")) as usize;
    let header: Value = serde_json::from_slice(&weights[8..8 + n]).expect("header");
    assert_eq!(
        header["rgb.conv1.weight"]["shape"],
        serde_json::json!([8, 3, 7, 7])
    );
    assert_eq!(
        header["ir.layer4.1.conv2.weight"]["shape"],
        serde_json::json!([64, 64, 3, 3])
    );
    assert_eq!(header["rgb_mlp.0.weight"]["shape"][1], 64, "8 w features");
    assert_eq!(json(&out.join("config.json"))["encoder_width"], 8);
    assert_eq!(json(&out.join("training.json"))["encoder_width"], 8);
    let init = args(&["--init", "resnet18.safetensors"]);
    let o = irispath(&refs(&init));
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--init") && err.contains("width of 8"),
        "{err}"
    );
}

fn refs(v: &[std::ffi::OsString]) -> Vec<&std::ffi::OsStr> {
    v.iter().map(|s| s.as_os_str()).collect()
}

/// A release of the data folder's run holding `layouts`, built by `release build`: its bag.
fn release_of_the_run(name: &str, layouts: &str) -> std::path::PathBuf {
    release_with(name, layouts, &[])
}

/// The release.toml of the data's run as `name` with `layouts`.
fn release_toml_of_the_run(name: &str, layouts: &str) -> std::path::PathBuf {
    let d = data();
    let toml = d.dir.path().join(format!("{name}.toml"));
    let run = d.dir.path().join("data/run.run.toml");
    let body = format!(
        "runs = [{run:?}]\n\n[release]\nname = \"{name}\"\nversion = \"1.0.0\"\ndescription = \"one synthetic run\"\nlicense = \"CC-BY-4.0\"\nurl = \"https://example.org/irispath\"\ncreators = [{{ name = \"A. Maintainer\", affiliation = \"Some Lab\" }}]\ndate_published = 2026-12-17\ncitation = \"test\"\n\n[layouts]\ninclude = [{layouts}]\n\n[archive]\nsplit = \"none\"\ncompression = \"none\"\n"
    );
    std::fs::write(&toml, body).expect("release.toml");
    toml
}

/// The data's run built as the release `name` with `layouts` (`extra`: more arguments of
/// `release build`); its bag.
fn release_with(name: &str, layouts: &str, extra: &[&OsStr]) -> std::path::PathBuf {
    let toml = release_toml_of_the_run(name, layouts);
    let dist = data().dir.path().join(format!("dist-{name}"));
    let mut args: Vec<&OsStr> = vec![
        "release".as_ref(),
        "build".as_ref(),
        toml.as_os_str(),
        "-o".as_ref(),
        dist.as_os_str(),
    ];
    args.extend_from_slice(extra);
    ok(&args);
    dist.join(format!("{name}-1.0.0"))
}

/// `train` on `data` into `out`: one epoch of a narrow model on 32 px patches.
fn train_small(data: &Path, out: &Path) {
    ok(&[
        "train".as_ref(),
        data.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--patch-px".as_ref(),
        "32".as_ref(),
        "--epochs".as_ref(),
        "1".as_ref(),
        "--encoder-width".as_ref(),
        "8".as_ref(),
    ]);
}

#[test]
fn release_build_takes_a_model_for_its_costmaps_and_refuses_to_train_without_labels() {
    let bag = release_of_the_run("for-costmaps", "\"pairs\", \"labels\"");
    let model = data().dir.path().join("model-for-costmaps");
    train_small(&bag, &model);
    // Pairs and costmaps, no labels: the model given is carried as it is.
    let with = release_with(
        "costmaps-given",
        "\"pairs\", \"costmaps\"",
        &["--model".as_ref(), model.as_os_str()],
    );
    for f in [
        "model.safetensors",
        "config.json",
        "training.json",
        "loss.png",
    ] {
        let carried = std::fs::read(with.join("data/costmaps/model").join(f)).expect(f);
        assert!(
            carried == std::fs::read(model.join(f)).expect(f),
            "{f} differs"
        );
    }
    let partitions: Vec<_> = std::fs::read_dir(with.join("data/costmaps"))
        .expect("costmaps")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        partitions.iter().any(|p| p.starts_with("run_id=")) && partitions.len() == 2,
        "{partitions:?}"
    );
    assert!(!with.join("data/labels").exists());
    // The same without a model: nothing to train on.
    let toml = release_toml_of_the_run("costmaps-untrained", "\"pairs\", \"costmaps\"");
    let dist = data().dir.path().join("dist-costmaps-untrained");
    let o = irispath(&[
        "release".as_ref(),
        "build".as_ref(),
        toml.as_os_str(),
        "-o".as_ref(),
        dist.as_os_str(),
    ]);
    assert_eq!(o.status.code(), Some(4), "refused");
    let err = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        err.contains("layouts.include") && err.contains("`labels` beside `costmaps`"),
        "{err}"
    );
    assert!(!dist.join("SHA256SUMS").exists());
}

#[test]
fn train_reads_a_releases_partitioned_tables() {
    let bag = release_of_the_run("with-labels", "\"pairs\", \"labels\"");
    let out = data().dir.path().join("model-from-release");
    for data_dir in [bag.clone(), bag.join("data")] {
        train_small(&data_dir, &out);
        let report = json(&out.join("training.json"));
        let inputs: Vec<&String> = report["load"]["inputs"]
            .as_object()
            .expect("inputs")
            .keys()
            .collect();
        assert_eq!(inputs.len(), 2, "{inputs:?}");
        assert!(
            inputs
                .iter()
                .any(|k| k.contains("data/pairs/run_id=") && k.ends_with("/part-0.parquet"))
                && inputs
                    .iter()
                    .any(|k| k.contains("data/labels/run_id=") && k.ends_with("/part-0.parquet")),
            "{inputs:?}"
        );
        assert!(report["load"]["samples"].as_u64().expect("samples") > 4);
        assert_eq!(report["load"]["unpaired"], 0);
    }
    let pairs_only = release_of_the_run("pairs-only", "\"pairs\"");
    let o = irispath(&[
        "train".as_ref(),
        pairs_only.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("data/labels/run_id=") && err.contains("the labels of run"),
        "{err}"
    );
}
