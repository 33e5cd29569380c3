//! `irispath costmap` on a tiny synthetic run with a tiny trained model: numpy, Pillow and
//! pyarrow read every file, which follow the grid formula, the NaN rule, the PNG scale and
//! the index table's columns; the same inputs give the same bytes.

mod common;

use common::{data_folder, irispath, ok};
use serde_json::Value;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

struct Fixture {
    dir: tempfile::TempDir,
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
            dir: tempfile::tempdir().expect("tmp"),
        };
        data_folder(&f.data(), 4.0, false);
        ok(&[
            "train".as_ref(),
            f.data().as_os_str(),
            "-o".as_ref(),
            f.model().as_os_str(),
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
        ]);
        f
    })
}

fn costmap(out: &Path, extra: &[&str]) -> String {
    let f = fixture();
    let (data, model) = (f.data(), f.model());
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

/// ONNX Runtime runs the exported graph on the patches of every costmap: the costs agree with
/// `costmap` within 1e-4.
#[test]
fn the_onnx_export_gives_the_costmaps_costs_in_onnx_runtime() {
    let f = fixture();
    let out = f.dir.path().join("costmaps-onnx");
    costmap(&out, &[]);
    let onnx = f.dir.path().join("model.onnx");
    ok(&[
        "model".as_ref(),
        "export".as_ref(),
        f.model().as_os_str(),
        "-o".as_ref(),
        onnx.as_os_str(),
    ]);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/peers/onnx_check.py");
    let o = Command::new(common::python())
        .arg(script)
        .arg(&onnx)
        .arg(f.data().join("pairs"))
        .arg(&out)
        .output()
        .expect("python");
    assert!(
        o.status.success(),
        "onnx_check.py: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: Value = serde_json::from_slice(&o.stdout).expect("json");
    eprintln!(
        "onnxruntime vs costmap: {} patches, max abs diff {}, max rel diff {}",
        v["compared"], v["max_abs_diff"], v["max_rel_diff"]
    );
    assert_eq!(v["inputs"]["rgb"], serde_json::json!(["N", 3, 32, 32]));
    assert_eq!(v["inputs"]["ir"], serde_json::json!(["N", 1, 32, 32]));
    assert_eq!(v["inputs"]["speed"], serde_json::json!(["N", 1]));
    assert_eq!(v["outputs"]["cost"], serde_json::json!(["N", 1]));
    assert!(v["compared"].as_u64().expect("compared") > 0);
    let worst = v["max_abs_diff"].as_f64().expect("diff");
    assert!(worst <= 1e-4, "max abs difference {worst}");
    let names = v["initializers"].as_array().expect("names");
    assert!(names.iter().any(|n| n == "rgb.layer1.0.conv1.weight"));
    assert!(names.iter().any(|n| n == "ir.bn1.running_var"));
}
