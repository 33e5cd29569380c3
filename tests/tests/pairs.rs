//! RGB-IR pairs: the warped RGB lands on the IR view (terrain classes agree pixel for pixel on
//! the synthetic ground), the IR is kept exactly, the 8-bit rendering is the documented
//! normalisation, pixels without a source are transparent, and pyarrow reads the table.

use irispath_converters::convert::Silent;
use irispath_converters::pairs::{
    ground_map, write_pairs, PairRow, PairsOptions, WarpMap, WarpModel, HIGH_PERCENTILE,
    LOW_PERCENTILE,
};
use irispath_converters::Run;
use irispath_e2e::{peer, synth_run};
use irispath_ingest::writer::OutputFormat;
use irispath_ingest::OpenOptions;
use irispath_synth::{Scenario, SensorId};
use serde_json::Value;
use std::path::PathBuf;
use std::sync::OnceLock;

struct Fixture {
    dir: tempfile::TempDir,
    manifest: PathBuf,
    scenario: Scenario,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = tempfile::tempdir().expect("tmp");
        let (scenario, w) = synth_run(dir.path(), 2.0, (384, 288), OutputFormat::Ros1);
        Fixture {
            manifest: w.manifest,
            dir,
            scenario,
        }
    })
}

fn pairs(warp: WarpModel, name: &str) -> (Vec<PairRow>, PathBuf) {
    let f = fixture();
    let run = Run::open(&f.manifest, &OpenOptions::default()).expect("open");
    let out = f.dir.path().join(name);
    let opts = PairsOptions {
        out: out.clone(),
        warp,
        ir8_low_percentile: LOW_PERCENTILE,
        ir8_high_percentile: HIGH_PERCENTILE,
    };
    let (rows, _) = write_pairs(&run, &opts, &Silent).expect("pairs");
    (rows, out)
}

/// Ground points farther than this from the IR camera are left out of the class comparison:
/// near the horizon one IR pixel spans metres of ground and 4 m terrain patches are a pixel
/// or two wide, so a class there says nothing about the warp.
const CLASS_CHECK_RANGE_M: f64 = 15.0;

/// IR pixels whose ground point lies within CLASS_CHECK_RANGE_M of the IR camera.
fn near_ground(manifest: &std::path::Path) -> Vec<bool> {
    use irispath_converters::pairs::Plane;
    use irispath_converters::run::{load_calibration, role_frames};
    let run = Run::open(manifest, &OpenOptions::default()).expect("open");
    let cal = load_calibration(&run).expect("cal");
    let frames = role_frames(&run).expect("frames");
    let ir_frame = &frames[&irispath_ingest::role::SensorRole::Ir];
    let ir = &cal.cameras[ir_frame];
    let plane = Plane::ground(&cal.graph.pose("base_link", ir_frame).expect("pose"), -0.3);
    (0..ir.height)
        .flat_map(|v| (0..ir.width).map(move |u| (u, v)))
        .map(|(u, v)| {
            ir.unproject(&nalgebra::Point2::new(u as f64, v as f64))
                .and_then(|ray| plane.intersect(&ray))
                .is_some_and(|p| p.coords.norm() < CLASS_CHECK_RANGE_M)
        })
        .collect()
}

/// Fraction of mapped near IR ground pixels whose RGB source pixel shows the same class.
fn class_agreement(map: &WarpMap, near: &[bool], s: &Scenario, row: &PairRow) -> (f64, usize) {
    let ir = s
        .class_image(SensorId::Ir, row.ir_stamp_ns as u64)
        .expect("ir classes");
    let rgb = s
        .class_image(SensorId::Rgb, row.rgb_stamp_ns as u64)
        .expect("rgb classes");
    let (mut agree, mut total) = (0usize, 0usize);
    for (i, c) in map.coords.iter().enumerate() {
        let (Some([x, y]), Some(k)) = (c, ir.get(i as u32 % map.width, i as u32 / map.width))
        else {
            continue;
        };
        if k == 255 || !near[i] {
            continue;
        }
        total += 1;
        if rgb.get(x.round() as u32, y.round() as u32) == Some(k) {
            agree += 1;
        }
    }
    (agree as f64 / total.max(1) as f64, total)
}

#[test]
fn ground_warp_puts_rgb_on_the_ir_view() {
    let f = fixture();
    let (rows, out) = pairs(WarpModel::Ground { z_m: -0.3 }, "ground");
    assert!(rows.len() >= 15, "{}", rows.len());
    let run = Run::open(&f.manifest, &OpenOptions::default()).expect("open");
    let map = ground_map(&run, -0.3).expect("map");
    let near = near_ground(&f.manifest);
    let mut worst = 1.0f64;
    for r in &rows {
        let (a, n) = class_agreement(&map, &near, &f.scenario, r);
        worst = worst.min(a);
        assert!(
            n > 4_000 && a > 0.98,
            "pair {}: {a:.4} of {n} ground pixels agree",
            r.ir_stamp_ns
        );
        assert!(r.warp.is_some());
    }
    eprintln!("worst class agreement of a pair within {CLASS_CHECK_RANGE_M} m: {worst:.4}");
    let v: Value = serde_json::from_str(&peer("pairs_check.py", &[out.as_os_str()])).expect("json");
    assert_eq!(v["rows"].as_u64(), Some(rows.len() as u64));
    let cols: Vec<&str> = v["columns"]
        .as_array()
        .expect("cols")
        .iter()
        .filter_map(|c| c.as_str())
        .collect();
    assert_eq!(
        cols,
        [
            "run_id",
            "ir_stamp_ns",
            "rgb_stamp_ns",
            "dt_ns",
            "ir_path",
            "ir8_path",
            "rgb_path",
            "warp",
            "warp_model",
            "lighting"
        ]
    );
    assert_eq!(v["metadata"]["warp_model"], "ground_plane");
    assert_eq!(v["metadata"]["lighting"], "day");
    let ir_sums = irispath_source_ir_md5(&f.manifest);
    for (p, r) in v["pairs"].as_array().expect("pairs").iter().zip(&rows) {
        assert_eq!(p["warp"].as_array().map(Vec::len), Some(9));
        assert_eq!(p["warp_model"], "ground_plane");
        assert_eq!(p["dt_ns"].as_i64(), Some(r.rgb_stamp_ns - r.ir_stamp_ns));
        assert!(p["dt_ns"].as_i64().expect("dt").abs() <= 25_000_000);
        assert_eq!(p["ir8_equal"], true, "8-bit rendering as documented");
        assert_eq!(p["clear_is_black"], true);
        assert_eq!(
            p["rgba_shape"],
            serde_json::json!([96, 120, 4]),
            "RGB in the IR grid"
        );
        assert_eq!(
            p["ir_md5"].as_str(),
            ir_sums.get(&r.ir_stamp_ns).map(String::as_str),
            "IR counts kept exactly"
        );
        // Transparent exactly where the map has no source (sky above the horizon, RGB edges).
        let none = map.coords.iter().filter(|c| c.is_none()).count() as u64;
        assert!(p["alpha_clear"].as_u64().expect("clear") >= none);
        assert!(p["alpha_clear"].as_u64().expect("clear") > 0);
    }
}

fn irispath_source_ir_md5(manifest: &std::path::Path) -> std::collections::HashMap<i64, String> {
    use irispath_ingest::views::{ImageView, MessageView};
    use md5::{Digest, Md5};
    let run = Run::open(manifest, &OpenOptions::default()).expect("open");
    let conns = run.recording.topic_connections("/thermal/image_raw");
    let mut out = std::collections::HashMap::new();
    for m in run.recording.messages(Some(&conns)) {
        let m = m.expect("message");
        let s = m.connection.schema.as_ref().expect("schema");
        let v =
            irispath_ingest::codec::decode(s, &m.data, m.connection.info.encoding).expect("decode");
        let img = ImageView::from_value(s, &v).expect("image");
        out.insert(
            img.header.stamp_ns,
            Md5::digest(img.data)
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect(),
        );
    }
    out
}

#[test]
fn depth_and_lidar_warps() {
    let f = fixture();
    let (rows, out) = pairs(WarpModel::Lidar { max_hole_px: 4 }, "lidar");
    assert!(
        rows.iter().all(|r| r.warp.is_none()),
        "no homography for the LiDAR warp"
    );
    let v: Value = serde_json::from_str(&peer("pairs_check.py", &[out.as_os_str()])).expect("json");
    assert!(v["pairs"]
        .as_array()
        .expect("pairs")
        .iter()
        .all(|p| p["warp"].is_null() && p["warp_model"] == "lidar_depth"));
    // On flat ground the LiDAR depth reproduces the ground warp where it has returns.
    let run = Run::open(&f.manifest, &OpenOptions::default()).expect("open");
    let ground = ground_map(&run, -0.3).expect("map");
    assert!(
        rows.iter()
            .all(|r| r.coverage > 0.2 && r.coverage <= ground.coverage() + 1e-9),
        "{:?}",
        rows.iter().map(|r| r.coverage).collect::<Vec<_>>()
    );
    let (depth_rows, _) = pairs(WarpModel::Depth { depth_m: 6.0 }, "depth");
    let h = depth_rows[0].warp.expect("homography");
    assert!((h[8] - 1.0).abs() < 1e-12, "normalised");
    assert_ne!(
        Some(h),
        rows_ground_h(),
        "a different plane gives a different homography"
    );
}

fn rows_ground_h() -> Option<[f64; 9]> {
    pairs(WarpModel::Ground { z_m: -0.3 }, "ground-h")
        .0
        .first()
        .and_then(|r| r.warp)
}

#[test]
fn pairs_are_deterministic() {
    let (_, a) = pairs(WarpModel::Ground { z_m: -0.3 }, "det-a");
    let (_, b) = pairs(WarpModel::Ground { z_m: -0.3 }, "det-b");
    assert_eq!(
        std::fs::read(a.join("pairs.parquet")).expect("a"),
        std::fs::read(b.join("pairs.parquet")).expect("b")
    );
    let first = |d: &std::path::Path| {
        let mut v: Vec<_> = std::fs::read_dir(d.join("rgb"))
            .expect("dir")
            .map(|e| e.expect("e").path())
            .collect();
        v.sort();
        std::fs::read(&v[0]).expect("png")
    };
    assert_eq!(first(&a), first(&b));
}
