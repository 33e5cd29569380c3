//! `irispath costmap` on a tiny synthetic run with a tiny trained model: numpy, Pillow and
//! pyarrow read every file, which follow the grid formula, the NaN rule, the PNG scale and
//! the index table's columns; the same inputs give the same bytes.

mod common;

use common::{data_folder, irispath, ok};
use irispath_testdirs::SharedDir;
use serde_json::Value;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

struct Fixture {
    dir: SharedDir,
}

impl Fixture {
    fn data(&self) -> PathBuf {
        self.dir.path().join("data")
    }
    fn model(&self) -> PathBuf {
        self.dir.path().join("model")
    }
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let f = Fixture {
            dir: SharedDir::new().expect("tmp"),
        };
        data_folder(&f.data(), 4.0, false);
        train(&f.data(), &f.model(), &[]);
        f
    })
}

/// `train` on `data` into `model`: one epoch at 32 px, every sample training; `extra` appended.
fn train(data: &Path, model: &Path, extra: &[&str]) {
    let mut args: Vec<&OsStr> = vec![
        "train".as_ref(),
        data.as_os_str(),
        "-o".as_ref(),
        model.as_os_str(),
        "--patch-px".as_ref(),
        "32".as_ref(),
        "--fourier-m".as_ref(),
        "4".as_ref(),
        "--epochs".as_ref(),
        "1".as_ref(),
        "--batch".as_ref(),
        "4".as_ref(),
        "--val-fraction".as_ref(),
        "0".as_ref(),
    ];
    args.extend(extra.iter().map(OsStr::new));
    ok(&args);
}

fn costmap(out: &Path, extra: &[&str]) -> String {
    costmap_with(&fixture().model(), out, extra)
}

/// `costmap` of the fixture's data with `model` into `out` (stride 16), `extra` appended.
fn costmap_with(model: &Path, out: &Path, extra: &[&str]) -> String {
    costmap_of(&fixture().data(), model, out, extra)
}

/// `costmap` of `data` with `model` into `out` (stride 16), `extra` appended.
fn costmap_of(data: &Path, model: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args: Vec<&OsStr> = vec![
        "costmap".as_ref(),
        data.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--model".as_ref(),
        model.as_os_str(),
        "--stride".as_ref(),
        "16".as_ref(),
    ];
    args.extend(extra.iter().map(OsStr::new));
    ok(&args)
}

fn check(out: &Path) -> Value {
    let f = fixture();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/peers/costmap_check.py");
    let o = Command::new(common::python())
        .arg(script)
        .arg(f.data().join("pairs"))
        .arg(out)
        .arg(f.model())
        .output()
        .expect("python");
    assert!(
        o.status.success(),
        "costmap_check.py: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("json")
}

#[test]
fn costmaps_follow_the_grid_the_nan_rule_and_the_png_scale() {
    let f = fixture();
    let out = f.dir.path().join("costmaps");
    costmap(&out, &[]);
    let v = check(&out);
    eprintln!("{v}");
    let rows = v["rows"].as_u64().expect("rows");
    let pairs = v["pairs"].as_u64().expect("pairs");
    // Pairs without a speed (within 50 ms of the odometry's ends) are left out, no others.
    assert!(
        rows >= 1 && rows <= pairs && rows + 4 >= pairs,
        "{rows} of {pairs}"
    );
    assert!(v["finite_cells"].as_u64().expect("finite") > 0);
    // The synthetic IR camera sees some ground the RGB does not: the bottom corners have no
    // warped RGB, and some cells are NaN.
    assert!(v["nan_cells"].as_u64().expect("nan") > 0, "{v}");
    assert!(v["bev_finite"].as_u64().expect("bev") > 0, "{v}");
    assert!(v["bev_nan"].as_u64().expect("bev") > 0, "{v}");
    assert_eq!(v["speeds"], v["pair_speeds"]);
    for k in [
        "bev_definition",
        "grid_definition",
        "model_config",
        "nan_rule",
        "png_definition",
    ] {
        assert!(
            v["metadata"]
                .as_array()
                .expect("meta")
                .iter()
                .any(|m| m == k),
            "metadata {k}"
        );
    }
    // The same inputs give the same bytes.
    let again = f.dir.path().join("costmaps-again");
    costmap(&again, &[]);
    let mut files = 0;
    for sub in ["", "bev"] {
        for e in std::fs::read_dir(out.join(sub)).expect("dir") {
            let p = e.expect("entry").path();
            if p.is_file() {
                let name = p.file_name().expect("name");
                assert!(
                    std::fs::read(&p).expect("a")
                        == std::fs::read(again.join(sub).join(name)).expect("b"),
                    "{} differs",
                    p.display()
                );
                files += 1;
            }
        }
    }
    // The table, and four files per costmap.
    assert_eq!(files as u64, 1 + 4 * rows);
}

#[test]
fn one_speed_for_every_pair_changes_the_costs_and_is_recorded() {
    let f = fixture();
    let out = f.dir.path().join("costmaps-speed");
    costmap(&out, &["--speed", "3.5"]);
    let v = check(&out);
    let speeds = v["speeds"].as_array().expect("speeds");
    assert!(!speeds.is_empty());
    assert!(speeds.iter().all(|s| s.as_f64() == Some(3.5)));
    assert!(v["rows"].as_u64() == v["pairs"].as_u64(), "every pair kept");
}

#[test]
fn costmap_names_what_is_missing() {
    let f = fixture();
    let dir = tempfile::tempdir().expect("tmp");
    let o = irispath(&[
        "costmap".as_ref(),
        f.data().as_os_str(),
        "-o".as_ref(),
        dir.path().join("out").as_os_str(),
        "--model".as_ref(),
        dir.path().as_os_str(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("config.json"), "{err}");
}

/// `costmap` with `model` into `out`, the model exported and run by ONNX Runtime on the patches
/// of every costmap (tests/peers/onnx_check.py): its report.
fn onnx_against_costmap(model: &Path, out: &Path) -> Value {
    let f = fixture();
    costmap_with(model, out, &[]);
    let onnx = out.with_extension("onnx");
    ok(&[
        "model".as_ref(),
        "export".as_ref(),
        model.as_os_str(),
        "-o".as_ref(),
        onnx.as_os_str(),
    ]);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/peers/onnx_check.py");
    let o = Command::new(common::python())
        .arg(script)
        .arg(&onnx)
        .arg(f.data().join("pairs"))
        .arg(out)
        .output()
        .expect("python");
    assert!(
        o.status.success(),
        "onnx_check.py: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: Value = serde_json::from_slice(&o.stdout).expect("json");
    eprintln!(
        "{}: onnxruntime vs costmap: {} patches, max abs diff {}, max rel diff {}",
        model.display(),
        v["compared"],
        v["max_abs_diff"],
        v["max_rel_diff"]
    );
    assert!(v["compared"].as_u64().expect("compared") > 0);
    let worst = v["max_abs_diff"].as_f64().expect("diff");
    assert!(worst <= 1e-4, "max abs difference {worst}");
    v
}

/// ONNX Runtime runs the exported graph on the patches of every costmap: the costs agree with
/// `costmap` within 1e-4.
#[test]
fn the_onnx_export_gives_the_costmaps_costs_in_onnx_runtime() {
    let f = fixture();
    let v = onnx_against_costmap(&f.model(), &f.dir.path().join("costmaps-onnx"));
    assert_eq!(v["inputs"]["rgb"], serde_json::json!(["N", 3, 32, 32]));
    assert_eq!(v["inputs"]["ir"], serde_json::json!(["N", 1, 32, 32]));
    assert_eq!(v["inputs"]["speed"], serde_json::json!(["N", 1]));
    assert_eq!(v["outputs"]["cost"], serde_json::json!(["N", 1]));
    let names = v["initializers"].as_array().expect("names");
    assert!(names.iter().any(|n| n == "rgb.layer1.0.conv1.weight"));
    assert!(names.iter().any(|n| n == "ir.bn1.running_var"));
}

/// The fixture's model centres each IR patch (the default), inside the ONNX graph too; one
/// trained with `--ir-norm absolute` keeps the counts' level, and its graph agrees as well.
#[test]
fn both_ir_normalisations_export_what_costmap_computes() {
    let f = fixture();
    let config: Value =
        serde_json::from_slice(&std::fs::read(f.model().join("config.json")).expect("config"))
            .expect("json");
    assert_eq!(config["ir_centred"], true, "the default");
    let model = f.dir.path().join("model-ir-absolute");
    train(
        &f.data(),
        &model,
        &[
            "--variant",
            "ir",
            "--ir-norm",
            "absolute",
            "--encoder-width",
            "8",
        ],
    );
    let config: Value =
        serde_json::from_slice(&std::fs::read(model.join("config.json")).expect("config"))
            .expect("json");
    assert_eq!(config["ir_centred"], false);
    assert!(
        config["normalisation"]["ir_mean"].as_f64() > Some(100.0),
        "{config}"
    );
    onnx_against_costmap(&model, &f.dir.path().join("costmaps-ir-absolute"));
}

/// A release (its bag and its data/) gives each run's costmaps in OUT/run_id=<id>/, the same
/// bytes as `costmap` on the run's own pairs folder.
#[test]
fn costmap_over_a_release_writes_each_runs_costmaps_in_its_partition() {
    let f = fixture();
    let toml = f.dir.path().join("release.toml");
    let run = f.data().join("run.run.toml");
    std::fs::write(
        &toml,
        format!(
            "runs = [{run:?}]\n\n[release]\nname = \"cm\"\nversion = \"1.0.0\"\ndescription = \"one synthetic run\"\nlicense = \"CC-BY-4.0\"\nurl = \"https://example.org/irispath\"\ncreators = [{{ name = \"A. Maintainer\" }}]\ndate_published = 2026-12-17\n\n[layouts]\ninclude = [\"pairs\"]\n"
        ),
    )
    .expect("release.toml");
    let dist = f.dir.path().join("dist");
    ok(&[
        "release".as_ref(),
        "build".as_ref(),
        toml.as_os_str(),
        "-o".as_ref(),
        dist.as_os_str(),
    ]);
    let plain = f.dir.path().join("costmaps-plain");
    costmap(&plain, &[]);
    let bag = dist.join("cm-1.0.0");
    let model = f.model();
    for data in [bag.clone(), bag.join("data")] {
        let out = f.dir.path().join("costmaps-release");
        let text = costmap_of(&data, &model, &out, &[]);
        let partitions: Vec<String> = std::fs::read_dir(&out)
            .expect("out")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(partitions.len(), 1, "{partitions:?}");
        assert!(partitions[0].starts_with("run_id="), "{partitions:?}");
        assert!(text.starts_with("run "), "{text}");
        let run_out = out.join(&partitions[0]);
        let mut grids = 0;
        for e in std::fs::read_dir(&plain).expect("plain") {
            let name = e.expect("entry").file_name();
            if name.to_string_lossy().ends_with(".npy") {
                let a = std::fs::read(plain.join(&name)).expect("plain npy");
                let b = std::fs::read(run_out.join(&name)).expect("release npy");
                assert!(a == b, "{name:?} differs");
                grids += 1;
            }
        }
        assert!(grids > 0);
        assert!(run_out.join("costmaps.parquet").is_file());
        std::fs::remove_dir_all(&out).expect("rm");
    }
}
