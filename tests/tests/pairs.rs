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
use irispath_testdirs::SharedDir;
use serde_json::Value;
use std::path::PathBuf;
use std::sync::OnceLock;

struct Fixture {
    dir: SharedDir,
    manifest: PathBuf,
    scenario: Scenario,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let dir = SharedDir::new().expect("tmp");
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

/// Height of the synthetic world's ground in the vehicle frame.
const GROUND_Z_M: f64 = -0.3;

/// IR pixels whose ground point lies within CLASS_CHECK_RANGE_M of the IR camera.
fn near_ground(manifest: &std::path::Path) -> Vec<bool> {
    use irispath_converters::pairs::Plane;
    use irispath_converters::run::{load_calibration, role_frames};
    let run = Run::open(manifest, &OpenOptions::default()).expect("open");
    let cal = load_calibration(&run).expect("cal");
    let frames = role_frames(&run).expect("frames");
    let ir_frame = &frames[&irispath_ingest::role::SensorRole::Ir];
    let ir = &cal.cameras[ir_frame];
    let plane = Plane::ground(
        &cal.graph.pose("base_link", ir_frame).expect("pose"),
        GROUND_Z_M,
    );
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
    let (rows, out) = pairs(WarpModel::Ground { z_m: GROUND_Z_M }, "ground");
    assert!(rows.len() >= 15, "{}", rows.len());
    let run = Run::open(&f.manifest, &OpenOptions::default()).expect("open");
    let map = ground_map(&run, GROUND_Z_M).expect("map");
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
            "lighting",
            "speed_mps"
        ]
    );
    // The speed pyarrow reads is the row's, from the primary odometry (the synthetic route
    // drives at walking to running pace).
    // Only pairs within the central difference's half window of the odometry's ends have none.
    let (first, last) = (rows[0].ir_stamp_ns, rows[rows.len() - 1].ir_stamp_ns);
    for (p, r) in v["pairs"].as_array().expect("pairs").iter().zip(&rows) {
        match r.speed_mps {
            Some(speed) => {
                assert!((0.1..5.0).contains(&speed), "speed {speed}");
                assert_eq!(p["speed_mps"].as_f64(), Some(speed));
            }
            None => {
                assert!(
                    (r.ir_stamp_ns - first).min(last - r.ir_stamp_ns) <= 100_000_000,
                    "no speed at {} ({first} .. {last})",
                    r.ir_stamp_ns
                );
                assert!(p["speed_mps"].is_null());
            }
        }
    }
    assert!(rows.iter().filter(|r| r.speed_mps.is_some()).count() * 10 >= rows.len() * 8);
    // It is the vehicle's speed: the ground truth's central difference agrees.
    let truth = |t: i64| {
        let at = |t: i64| f.scenario.trajectory().pose_at(t as u64).translation.vector;
        let d = at(t + 50_000_000) - at(t - 50_000_000);
        d.x.hypot(d.y) / 0.1
    };
    let mut errors: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.speed_mps.map(|s| (s - truth(r.ir_stamp_ns)).abs()))
        .collect();
    errors.sort_by(f64::total_cmp);
    let median = errors[errors.len() / 2];
    eprintln!(
        "pairs speed vs truth: median error {median} m/s, worst {:?}",
        errors.last()
    );
    assert!(median < 0.1, "median speed error {median} m/s");
    // The calibration beside the table describes the IR images of the pairs.
    let cal: Value = serde_json::from_slice(
        &std::fs::read(out.join(irispath_converters::pairs::CALIBRATION_FILE))
            .expect("calibration.json"),
    )
    .expect("json");
    let shape = &v["pairs"][0]["ir_shape"];
    assert_eq!(cal["ir_camera"]["width"], shape[1]);
    assert_eq!(cal["ir_camera"]["height"], shape[0]);
    assert_eq!(cal["ground_z_m"].as_f64(), Some(GROUND_Z_M));
    assert_eq!(
        cal["ir_in_vehicle"]["rotation_xyzw"]
            .as_array()
            .map(Vec::len),
        Some(4)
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
    use md5::{Digest, Md5};
    let mut out = std::collections::HashMap::new();
    source_images(manifest, Scenario::topic(SensorId::Ir), |stamp, img| {
        out.insert(
            stamp,
            Md5::digest(img.data)
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect(),
        );
    });
    out
}

/// Calls `f` with the header stamp and view of every image on `topic` of the run.
fn source_images(
    manifest: &std::path::Path,
    topic: &str,
    mut f: impl FnMut(i64, &irispath_ingest::views::ImageView<'_>),
) {
    use irispath_ingest::views::{ImageView, MessageView};
    let run = Run::open(manifest, &OpenOptions::default()).expect("open");
    let conns = run.recording.topic_connections(topic);
    for m in run.recording.messages(Some(&conns)) {
        let m = m.expect("message");
        let s = m.connection.schema.as_ref().expect("schema");
        let v =
            irispath_ingest::codec::decode(s, &m.data, m.connection.info.encoding).expect("decode");
        let img = ImageView::from_value(s, &v).expect("image");
        f(img.header.stamp_ns, &img);
    }
}

/// Row-major 3x3 of a JSON array of 9 numbers.
fn matrix3(v: &Value) -> nalgebra::Matrix3<f64> {
    let e: Vec<f64> = v
        .as_array()
        .expect("9 numbers")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect();
    assert_eq!(e.len(), 9, "{v}");
    nalgebra::Matrix3::from_row_slice(&e)
}

/// The recorded homography is the mapping the images were warped with: against the exact
/// ground mapping of the synthetic rig's true cameras (x_rgb ~ H x_ir between undistorted
/// pixels) it lands within a fraction of a pixel, and OpenCV re-warping the source RGB with
/// the table's H (undistort IR, H, distort RGB, bilinear) reproduces the written image. The
/// rig's lenses are distorted (plumb_bob on both cameras), so both models take part.
#[test]
fn recorded_homography_is_the_warp() {
    use nalgebra::{Point3, Vector3};
    let f = fixture();
    let (rows, out) = pairs(WarpModel::Ground { z_m: GROUND_Z_M }, "homography");
    let v: Value = serde_json::from_str(&peer("pairs_check.py", &[out.as_os_str()])).expect("json");
    let rig = f.scenario.rig();
    let (ir, rgb) = (&rig.ir_camera, &rig.rgb_camera);
    assert!(ir
        .distortion
        .iter()
        .chain(&rgb.distortion)
        .any(|d| *d != 0.0));
    let ir_in_rgb = rig.rgb_in_ir().inverse();
    // The ground plane n . X = d in the IR frame.
    let vehicle_in_ir = rig.ir_camera_optical.inverse();
    let normal = vehicle_in_ir.rotation * Vector3::z();
    let d = normal.dot(&(vehicle_in_ir * Point3::new(0.0, 0.0, GROUND_Z_M)).coords);
    let mut errors = Vec::new();
    for p in v["pairs"].as_array().expect("pairs") {
        let h = matrix3(&p["warp"]);
        for vpx in (0..ir.height).step_by(4) {
            for upx in (0..ir.width).step_by(4) {
                let ray = ir.ray(f64::from(upx), f64::from(vpx));
                let t = d / normal.dot(&ray);
                if !t.is_finite() || t <= 0.0 || (ray * t).norm() > CLASS_CHECK_RANGE_M {
                    continue;
                }
                let x_rgb = ir_in_rgb * Point3::from(ray * t);
                let exact = (
                    rgb.fx * x_rgb.x / x_rgb.z + rgb.cx,
                    rgb.fy * x_rgb.y / x_rgb.z + rgb.cy,
                );
                let x = h * Vector3::new(ir.fx * ray.x + ir.cx, ir.fy * ray.y + ir.cy, 1.0);
                errors.push((x.x / x.z - exact.0).hypot(x.y / x.z - exact.1));
            }
        }
    }
    assert!(errors.len() > 1_000, "{} ground pixels", errors.len());
    errors.sort_by(f64::total_cmp);
    let (median, p90) = (errors[errors.len() / 2], errors[errors.len() * 9 / 10]);
    eprintln!(
        "recorded H against the exact ground mapping: median {median:.2e} px, p90 {p90:.2e} px"
    );
    assert!(
        median <= 0.5 && p90 <= 0.5,
        "median {median} px, p90 {p90} px"
    );

    // Re-warp the sources with the recorded H (OpenCV) and compare with the written images.
    let sources = f.dir.path().join("homography-sources");
    std::fs::create_dir_all(&sources).expect("dir");
    let wanted: std::collections::HashMap<i64, i64> = rows
        .iter()
        .map(|r| (r.rgb_stamp_ns, r.ir_stamp_ns))
        .collect();
    let mut paths = serde_json::Map::new();
    source_images(&f.manifest, Scenario::topic(SensorId::Rgb), |stamp, img| {
        let Some(ir_stamp) = wanted.get(&stamp) else {
            return;
        };
        let decoded = irispath_converters::encode::decode_image(img).expect("rgb");
        let path = sources.join(format!("{stamp}.png"));
        std::fs::write(
            &path,
            irispath_converters::encode::png(&decoded).expect("png"),
        )
        .expect("write");
        paths.insert(
            ir_stamp.to_string(),
            Value::from(path.display().to_string()),
        );
    });
    assert_eq!(paths.len(), rows.len(), "a source RGB for every pair");
    let cams = serde_json::json!({
        "ir": {"K": ir.k(), "D": ir.distortion},
        "rgb": {"K": rgb.k(), "D": rgb.distortion},
        "sources": paths,
    });
    let cams_path = f.dir.path().join("homography-cameras.json");
    std::fs::write(&cams_path, cams.to_string()).expect("write");
    let r: Value = serde_json::from_str(&peer(
        "pairs_rewarp.py",
        &[out.as_os_str(), cams_path.as_os_str()],
    ))
    .expect("json");
    let checked = r["pairs"].as_array().expect("pairs");
    assert_eq!(checked.len(), rows.len());
    let mut worst = 0.0f64;
    for p in checked {
        let compared = p["compared"].as_u64().expect("count");
        let opaque = p["written_opaque"].as_u64().expect("count");
        assert!(
            compared * 100 >= opaque * 95,
            "pair {}: the recorded H reaches {compared} of the {opaque} written pixels",
            p["ir_stamp_ns"]
        );
        for (c, m) in p["mean_abs_diff"]
            .as_array()
            .expect("diff")
            .iter()
            .enumerate()
        {
            let m = m.as_f64().expect("mean");
            worst = worst.max(m);
            assert!(
                m < 1.0,
                "pair {} channel {c}: re-warped with the recorded H differs by {m:.2} grey levels",
                p["ir_stamp_ns"]
            );
        }
    }
    eprintln!("OpenCV re-warp with the recorded H against the written images: worst mean {worst:.3} grey levels");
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
    let ground = ground_map(&run, GROUND_Z_M).expect("map");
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
    pairs(WarpModel::Ground { z_m: GROUND_Z_M }, "ground-h")
        .0
        .first()
        .and_then(|r| r.warp)
}

#[test]
fn pairs_are_deterministic() {
    let (_, a) = pairs(WarpModel::Ground { z_m: GROUND_Z_M }, "det-a");
    let (_, b) = pairs(WarpModel::Ground { z_m: GROUND_Z_M }, "det-b");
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
