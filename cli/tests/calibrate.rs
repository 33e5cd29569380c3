//! `irispath calibrate`: the JSON document, the overlays, the YAML used as a run's
//! calibration, and the refusals (bad pairs and segments, a moving rig, missing topics).

use std::path::{Path, PathBuf};

mod common;

use common::{irispath_in as irispath, text};

fn scratch(name: &str) -> PathBuf {
    common::scratch_in("cli-calibrate", name)
}

fn lab(dir: &Path) {
    let o = irispath(
        &[
            "synth",
            "lab.mcap",
            "--scene",
            "lab",
            "--seed",
            "4",
            "--rgb-size",
            "512x384",
            "--seconds",
            "1",
        ],
        dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

fn matrix(v: &serde_json::Value) -> [[f64; 4]; 4] {
    let rows = v.as_array().expect("rows");
    assert_eq!(rows.len(), 4);
    std::array::from_fn(|r| {
        let row = rows[r].as_array().expect("row");
        assert_eq!(row.len(), 4);
        std::array::from_fn(|c| row[c].as_f64().expect("number"))
    })
}

fn mul(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    std::array::from_fn(|r| std::array::from_fn(|c| (0..4).map(|k| a[r][k] * b[k][c]).sum()))
}

/// The inverse of a rigid 4x4.
fn inverse(a: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut out = [[0.0; 4]; 4];
    for r in 0..3 {
        for c in 0..3 {
            out[r][c] = a[c][r];
        }
        out[r][3] = -(0..3).map(|k| a[k][r] * a[k][3]).sum::<f64>();
    }
    out[3][3] = 1.0;
    out
}

#[test]
fn json_overlays_and_a_yaml_the_run_can_use() {
    let dir = scratch("json");
    lab(&dir);
    let o = irispath(
        &[
            "calibrate",
            "lab.run.toml",
            "--pair",
            "ir:mid360",
            "--pair",
            "rgb:mid360",
            "--pair",
            "rgb:ir",
            "-o",
            "calib.yaml",
            "--report",
            "report",
            "--json",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let doc: serde_json::Value = serde_json::from_slice(&o.stdout).expect("one JSON document");
    let keys: Vec<&String> = doc.as_object().expect("object").keys().collect();
    assert_eq!(keys, ["T_rgb_ir", "pairs"]);
    let pairs = doc["pairs"].as_array().expect("pairs");
    assert_eq!(pairs.len(), 2);
    let mut by_camera = std::collections::BTreeMap::new();
    for p in pairs {
        assert_eq!(p["lidar"], "mid360");
        let t = matrix(&p["T"]);
        assert_eq!(t[3], [0.0, 0.0, 0.0, 1.0]);
        // A sigma carries the distance of rival basins the edges support nearly as well: at
        // most the extent of the search (rotation +-6 deg about x and y, +-3 about z; the
        // translation moves with it), far below these bounds.
        for (key, most) in [("sigma_t_m", 0.5), ("sigma_r_deg", 20.0)] {
            let s = p[key].as_array().expect("sigmas");
            assert_eq!(s.len(), 3);
            assert!(
                s.iter()
                    .all(|v| v.as_f64().is_some_and(|x| x > 0.0 && x < most)),
                "{key}: {s:?}"
            );
        }
        assert!(p["residual_px"]
            .as_f64()
            .is_some_and(|r| r > 0.0 && r < 2.0));
        // Each guess was 10 cm and 3 deg off: the stage moved that order of magnitude (this
        // small run, IR 160x128, is no accuracy test: calibrate/tests/lab_accuracy.rs is).
        let moved = &p["change_from_guess"];
        assert!(
            moved["t_m"]
                .as_f64()
                .is_some_and(|m| (0.03..0.2).contains(&m)),
            "{moved}"
        );
        assert!(
            moved["r_deg"]
                .as_f64()
                .is_some_and(|m| (1.0..5.0).contains(&m)),
            "{moved}"
        );
        by_camera.insert(p["camera"].as_str().expect("camera").to_owned(), t);
    }
    let composed = mul(&by_camera["rgb"], &inverse(&by_camera["ir"]));
    let t_rgb_ir = matrix(&doc["T_rgb_ir"]);
    for r in 0..4 {
        for c in 0..4 {
            assert!((composed[r][c] - t_rgb_ir[r][c]).abs() < 1e-9);
        }
    }
    for (name, size) in [
        ("ir_mid360_overlay.png", (160, 128)),
        ("rgb_mid360_overlay.png", (512, 384)),
        ("rgb_ir_overlay.png", (160, 128)),
    ] {
        let img = image::open(dir.join("report").join(name)).expect(name);
        assert_eq!((img.width(), img.height()), size, "{name}");
    }

    // The YAML holds the estimates with their provenance.
    let o = irispath(&["calib", "show", "calib.yaml"], &dir);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let shown = text(&o.stdout);
    assert!(
        shown.starts_with("calibration: irispath calibrate (targetless)"),
        "{shown}"
    );
    assert_eq!(
        shown
            .matches("targetless calibration against livox_mid360")
            .count(),
        2,
        "{shown}"
    );

    // The YAML as the run's calibration: the run check finds nothing wrong with it, and
    // calibrating again starts from it.
    let manifest = std::fs::read_to_string(dir.join("lab.run.toml")).expect("manifest");
    std::fs::write(
        dir.join("again.run.toml"),
        format!("{manifest}\n[calibration]\nsource = \"yaml\"\npath = \"calib.yaml\"\n"),
    )
    .expect("write");
    let o = irispath(&["run", "check", "again.run.toml", "--json"], &dir);
    let check: serde_json::Value = serde_json::from_slice(&o.stdout).expect("check json");
    let problems = check["problems"].as_array().expect("problems");
    assert!(
        problems.iter().all(|p| !p["key"]
            .as_str()
            .is_some_and(|k| k.starts_with("calibration"))),
        "{problems:?}"
    );
    let o = irispath(
        &[
            "calibrate",
            "again.run.toml",
            "--pair",
            "ir:mid360",
            "-o",
            "calib2.yaml",
            "--json",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let again: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert!(again["T_rgb_ir"].is_null());
    let first =
        pairs.iter().find(|p| p["camera"] == "ir").expect("ir pair")["change_from_guess"].clone();
    // From /tf_static the (deterministic) stage would move exactly as before.
    let moved = &again["pairs"][0]["change_from_guess"];
    assert_ne!(moved, &first, "the guess did not come from calib.yaml");
    assert!(dir.join("calib2.yaml").exists());
}

#[test]
fn bad_pairs_and_segments_are_refused_with_usage_errors() {
    let dir = scratch("usage");
    for (args, expected) in [
        (
            vec!["--pair", "ir:lidar"],
            "pair `ir:lidar`: expected CAMERA:LIDAR",
        ),
        (
            vec!["--pair", "thermal:mid360"],
            "pair `thermal:mid360`: expected CAMERA:LIDAR",
        ),
        (
            vec!["--pair", "ir:mid360", "--segment", "5..1"],
            "segment `5..1`: expected START..END",
        ),
    ] {
        let mut all = vec!["calibrate", "missing.run.toml", "-o", "c.yaml"];
        all.extend(args);
        let o = irispath(&all, &dir);
        assert_eq!(o.status.code(), Some(2), "{all:?}");
        assert!(text(&o.stderr).contains(expected), "{}", text(&o.stderr));
    }
}

#[test]
fn a_moving_rig_and_missing_topics_are_refused() {
    let dir = scratch("refusals");
    let o = irispath(
        &[
            "synth",
            "drive.mcap",
            "--seconds",
            "2",
            "--rgb-size",
            "256x192",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = irispath(
        &[
            "calibrate",
            "drive.run.toml",
            "--pair",
            "ir:mid360",
            "-o",
            "c.yaml",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(err.contains("drive.run.toml: no still segment"), "{err}");
    assert!(!dir.join("c.yaml").exists());

    lab(&dir);
    let o = irispath(
        &[
            "calibrate",
            "lab.run.toml",
            "--pair",
            "ir:hap",
            "-o",
            "c.yaml",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(
        err.contains("lab.run.toml: no hap topic (give it in [topics] as hap = \"/topic\")"),
        "{err}"
    );
    let o = irispath(
        &[
            "calibrate",
            "lab.run.toml",
            "--pair",
            "rgb:ir",
            "-o",
            "c.yaml",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stderr).contains("rgb:ir (it is composed through a LiDAR"),
        "{}",
        text(&o.stderr)
    );
}
