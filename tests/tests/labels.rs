//! Pseudo-labels: the PSD agrees with scipy.signal.welch, the cost follows the formula row by
//! row, costs rank the synthetic terrain classes by their true vibration strength, and each
//! patch centre lies on the terrain class of its footprint. pyarrow and DuckDB read the table.

use irispath_converters::convert::Silent;
use irispath_converters::labels::{write_labels, LabelOptions, LabelRow};
use irispath_converters::Run;
use irispath_e2e::{peer, synth_run};
use irispath_ingest::role::SensorRole;
use irispath_ingest::writer::OutputFormat;
use irispath_ingest::OpenOptions;
use irispath_synth::{Scenario, SensorId};
use irispath_testdirs::SharedDir;
use serde_json::Value;
use std::collections::BTreeMap;
use std::sync::OnceLock;

struct Labelled {
    _dir: SharedDir,
    recording: std::path::PathBuf,
    table: std::path::PathBuf,
    rows: Vec<LabelRow>,
    scenario: Scenario,
}

fn labelled() -> &'static Labelled {
    static L: OnceLock<Labelled> = OnceLock::new();
    L.get_or_init(|| {
        let dir = SharedDir::new().expect("tmp");
        // 20 s: the synthetic route crosses every terrain class in that time.
        let (scenario, w) = synth_run(dir.path(), 20.0, (96, 72), OutputFormat::Ros1Lz4);
        let run = Run::open(&w.manifest, &OpenOptions::default()).expect("open");
        let opts = LabelOptions {
            ground_z_m: run.manifest.ground_z_m,
            ..LabelOptions::default()
        };
        let table = dir.path().join("labels/labels.parquet");
        let (rows, _) = write_labels(&run, &table, &opts, &Silent).expect("labels");
        Labelled {
            _dir: dir,
            recording: w.recording,
            table,
            rows,
            scenario,
        }
    })
}

fn check() -> &'static Value {
    static V: OnceLock<Value> = OnceLock::new();
    V.get_or_init(|| {
        let l = labelled();
        serde_json::from_str(&peer(
            "labels_check.py",
            &[l.recording.as_os_str(), l.table.as_os_str()],
        ))
        .expect("json")
    })
}

#[test]
fn psd_matches_scipy_and_cost_follows_the_formula() {
    let l = labelled();
    let v = check();
    assert_eq!(v["rows"].as_u64(), Some(l.rows.len() as u64));
    let meta = &v["metadata"];
    for key in [
        "psd_method",
        "psd_nperseg",
        "psd_noverlap",
        "psd_window",
        "psd_detrend",
        "psd_band_lo_hz",
        "psd_band_hi_hz",
        "psd_integration",
        "window_s",
        "cost_offset",
    ] {
        assert!(meta.get(key).is_some(), "metadata key {key}: {meta}");
    }
    assert_eq!(meta["psd_method"], "welch");
    assert_eq!(meta["lighting"], "day");
    let offset: f64 = meta["cost_offset"].as_str().expect("s").parse().expect("f");
    let mut compared = 0;
    let mut worst = 0.0f64;
    for r in &l.rows {
        let s = &v["scipy"][r.window.stamp_ns.to_string()];
        let theirs = s["area"].as_f64().expect("scipy area");
        let rel = (r.window.psd_area - theirs).abs() / theirs.abs().max(1e-300);
        worst = worst.max(rel);
        assert!(
            rel < 1e-6,
            "window {}: irispath {} vs scipy {theirs} (rel {rel:e})",
            r.window.stamp_ns,
            r.window.psd_area
        );
        assert_eq!(s["samples"].as_u64(), Some(r.window.samples as u64));
        assert_eq!(r.window.speed_mps, r.window.vx_mps.hypot(r.window.vy_mps));
        assert_eq!(
            r.window.cost,
            r.window.psd_area / (r.window.speed_mps + offset)
        );
        compared += 1;
    }
    eprintln!("{compared} rows, worst relative PSD-area difference to scipy {worst:e}");
    assert!(compared >= 70, "{compared}");
    let duck = v["duckdb"].as_array().expect("duckdb");
    assert_eq!(duck.len(), 2, "rgb and ir rows: {duck:?}");
}

/// The true class under the robot over a whole window, when it does not change.
fn window_class(s: &Scenario, start: i64, end: i64) -> Option<u8> {
    let class = |t: i64| {
        let p = s.trajectory().pose_at(t as u64).translation.vector;
        s.world().class_at(p.x, p.y).0
    };
    let c = class(start);
    (0..=10)
        .all(|k| class(start + (end - start) * k / 10) == c)
        .then_some(c)
}

#[test]
fn costs_rank_the_terrain_classes_by_vibration() {
    let l = labelled();
    let mut by_class: BTreeMap<u8, Vec<f64>> = BTreeMap::new();
    for r in l.rows.iter().filter(|r| r.camera == SensorRole::Rgb) {
        if let Some(c) = window_class(
            &l.scenario,
            r.window.window_start_ns,
            r.window.window_end_ns,
        ) {
            by_class.entry(c).or_default().push(r.window.cost);
        }
    }
    assert!(
        by_class.len() >= 4,
        "windows entirely on at least four classes: {by_class:?}"
    );
    let classes = l.scenario.world().classes();
    let mut measured: Vec<(u8, f64)> = by_class
        .iter()
        .map(|(c, v)| (*c, v.iter().sum::<f64>() / v.len() as f64))
        .collect();
    measured.sort_by(|a, b| a.1.total_cmp(&b.1));
    let by_cost: Vec<u8> = measured.iter().map(|m| m.0).collect();
    let mut by_truth = by_cost.clone();
    by_truth.sort_by(|a, b| {
        classes[*a as usize]
            .vibration_rms
            .total_cmp(&classes[*b as usize].vibration_rms)
    });
    eprintln!("mean cost per class (class id, cost), ascending: {measured:?}");
    assert_eq!(by_cost, by_truth, "mean cost per class {measured:?}");
}

#[test]
fn patch_centres_lie_on_the_footprint_class() {
    let l = labelled();
    let mut agree = 0;
    let mut total = 0;
    for r in &l.rows {
        let Some(s) = &r.sighting else { continue };
        assert!(s.image_stamp_ns < r.window.stamp_ns, "an earlier frame");
        let p = l
            .scenario
            .trajectory()
            .pose_at(r.window.stamp_ns as u64)
            .translation
            .vector;
        let truth = l.scenario.world().class_at(p.x, p.y).0;
        let sensor = if r.camera == SensorRole::Rgb {
            SensorId::Rgb
        } else {
            SensorId::Ir
        };
        let img = l
            .scenario
            .class_image(sensor, s.image_stamp_ns as u64)
            .expect("class image");
        let (u, v) = (s.patch_u.round() as u32, s.patch_v.round() as u32);
        if img.get(u, v) == Some(truth) {
            agree += 1;
        }
        total += 1;
    }
    eprintln!("{agree} of {total} patch centres on the footprint's class");
    assert!(total >= 40, "{total} patches");
    assert!(
        agree as f64 >= 0.9 * total as f64,
        "{agree} of {total} patch centres on the footprint's class"
    );
}

#[test]
fn labels_are_deterministic() {
    let l = labelled();
    let manifest = irispath_synth::recording::manifest_path(&l.recording);
    let run = Run::open(&manifest, &OpenOptions::default()).expect("open");
    let opts = LabelOptions {
        ground_z_m: run.manifest.ground_z_m,
        ..LabelOptions::default()
    };
    let dir = tempfile::tempdir().expect("tmp");
    let again = dir.path().join("labels.parquet");
    let (rows, _) = write_labels(&run, &again, &opts, &Silent).expect("labels");
    assert_eq!(rows, l.rows);
    assert!(
        std::fs::read(&again).expect("read") == std::fs::read(&l.table).expect("read"),
        "same bytes"
    );
}

/// By default the IR rows name only frames with an RGB partner (the frames `pairs` writes,
/// each a training sample of the fusion model); the metadata says so, and with every IR frame
/// the latest earlier frame is never older.
#[test]
fn ir_rows_name_paired_frames_unless_every_frame_is_asked_for() {
    let l = labelled();
    let meta = &check()["metadata"];
    assert!(
        meta["ir_frames"]
            .as_str()
            .is_some_and(|s| s.starts_with("IR frames with an RGB partner")),
        "ir_frames metadata: {meta}"
    );
    let manifest = irispath_synth::recording::manifest_path(&l.recording);
    let run = Run::open(&manifest, &OpenOptions::default()).expect("open");
    let paired = irispath_converters::labels::paired_ir_stamps(&run).expect("pairs");
    assert!(!paired.is_empty());
    let ir_rows: Vec<&LabelRow> = l
        .rows
        .iter()
        .filter(|r| r.camera == SensorRole::Ir)
        .collect();
    let seen: Vec<i64> = ir_rows
        .iter()
        .filter_map(|r| r.sighting.as_ref().map(|s| s.image_stamp_ns))
        .collect();
    assert!(seen.len() >= 20, "{} IR sightings", seen.len());
    assert!(
        seen.iter().all(|s| paired.contains(s)),
        "every IR row names a paired frame"
    );
    let dir = tempfile::tempdir().expect("tmp");
    let opts = LabelOptions {
        ground_z_m: run.manifest.ground_z_m,
        paired_ir: false,
        ..LabelOptions::default()
    };
    let (all, _) =
        write_labels(&run, &dir.path().join("labels.parquet"), &opts, &Silent).expect("labels");
    let all_ir: BTreeMap<i64, Option<i64>> = all
        .iter()
        .filter(|r| r.camera == SensorRole::Ir)
        .map(|r| {
            (
                r.window.stamp_ns,
                r.sighting.as_ref().map(|s| s.image_stamp_ns),
            )
        })
        .collect();
    let mut newer = 0;
    for r in &ir_rows {
        let Some(s) = &r.sighting else { continue };
        let any = all_ir[&r.window.stamp_ns].expect("a frame among all frames too");
        assert!(any >= s.image_stamp_ns, "{any} < {}", s.image_stamp_ns);
        newer += usize::from(any > s.image_stamp_ns);
    }
    eprintln!(
        "{} paired IR frames; {newer} of {} windows see their footprint in a newer unpaired frame",
        paired.len(),
        seen.len()
    );
    // The RGB rows do not change.
    let rgb = |rows: &[LabelRow]| -> Vec<LabelRow> {
        rows.iter()
            .filter(|r| r.camera == SensorRole::Rgb)
            .cloned()
            .collect()
    };
    assert_eq!(rgb(&all), rgb(&l.rows));
}
