//! KITTI raw, KITTI odometry and nuScenes written by `convert` load in pykitti and the
//! nuscenes-devkit, and decode to exactly the source data; reruns are byte-identical and a
//! rerun after an interrupted conversion ends with the same bytes.

use irispath_converters::convert::{convert, ConvertOptions, ConvertSummary, Silent, Target};
use irispath_converters::Run;
use irispath_e2e::{peer, synth_run};
use irispath_ingest::codec::decode;
use irispath_ingest::views::{ImageView, MessageView, PointCloud2View};
use irispath_ingest::writer::OutputFormat;
use irispath_ingest::OpenOptions;
use irispath_synth::Scenario;
use irispath_testdirs::SharedDir;
use md5::{Digest, Md5};
use serde_json::Value;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

struct Converted {
    _dir: SharedDir,
    manifest: PathBuf,
    out: PathBuf,
    summary: ConvertSummary,
    scenario: Scenario,
}

const TARGETS: [Target; 3] = [Target::KittiRaw, Target::KittiOdometry, Target::Nuscenes];

fn converted() -> &'static Converted {
    static C: OnceLock<Converted> = OnceLock::new();
    C.get_or_init(|| {
        let dir = SharedDir::new().expect("tmp");
        let (scenario, w) = synth_run(dir.path(), 3.0, (128, 96), OutputFormat::Ros1);
        let out = dir.path().join("out");
        let run = Run::open(&w.manifest, &OpenOptions::default()).expect("open");
        let summary = convert(
            &run,
            &ConvertOptions::new(out.clone(), TARGETS.to_vec()),
            &Silent,
        )
        .expect("convert");
        Converted {
            _dir: dir,
            manifest: w.manifest,
            out,
            summary,
            scenario,
        }
    })
}

fn md5(bytes: &[u8]) -> String {
    Md5::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Parses a KITTI timestamp line (IST, +05:30) into Unix nanoseconds.
fn kitti_time_ns(line: &str) -> i64 {
    let (date, time) = line.split_once(' ').expect("date time");
    let d: Vec<i64> = date.split('-').map(|x| x.parse().expect("date")).collect();
    let (hms, frac) = time.split_once('.').expect("fraction");
    assert_eq!(frac.len(), 9, "nine fractional digits: {line}");
    let t: Vec<i64> = hms.split(':').map(|x| x.parse().expect("time")).collect();
    // Days from the civil date (Howard Hinnant's algorithm).
    let (y, m) = if d[1] <= 2 {
        (d[0] - 1, d[1] + 9)
    } else {
        (d[0], d[1] - 3)
    };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let doy = (153 * m + 2) / 5 + d[2] - 1;
    let days = era * 146_097 + yoe * 365 + yoe / 4 - yoe / 100 + doy - 719_468;
    let local = days * 86_400 + t[0] * 3600 + t[1] * 60 + t[2];
    (local - 19_800) * 1_000_000_000 + frac.parse::<i64>().expect("ns")
}

/// MD5 of every source message of a topic, by header stamp, computed from the recording.
fn source_sums(
    topic: &str,
    f: impl Fn(&irispath_ingest::msgdef::Schema, &irispath_ingest::codec::Value<'_>) -> (i64, Vec<u8>),
) -> HashMap<i64, String> {
    let run = Run::open(&converted().manifest, &OpenOptions::default()).expect("open");
    let conns = run.recording.topic_connections(topic);
    let mut out = HashMap::new();
    for m in run.recording.messages(Some(&conns)) {
        let m = m.expect("message");
        let schema = m.connection.schema.as_ref().expect("schema");
        let v = decode(schema, &m.data, m.connection.info.encoding).expect("decodes");
        let (stamp, bytes) = f(schema, &v);
        out.insert(stamp, md5(&bytes));
    }
    out
}

fn image_rows(
    schema: &irispath_ingest::msgdef::Schema,
    v: &irispath_ingest::codec::Value<'_>,
) -> (i64, Vec<u8>) {
    let img = ImageView::from_value(schema, v).expect("image");
    let bpp = if img.encoding == "mono16" { 2 } else { 3 };
    let rows: Vec<u8> = (0..img.height)
        .flat_map(|y| {
            img.data[(y * img.step) as usize..(y * img.step) as usize + (img.width * bpp) as usize]
                .to_vec()
        })
        .collect();
    (img.header.stamp_ns, rows)
}

fn velodyne_points(
    schema: &irispath_ingest::msgdef::Schema,
    v: &irispath_ingest::codec::Value<'_>,
    five: bool,
) -> (i64, Vec<u8>) {
    let c = PointCloud2View::from_value(schema, v).expect("cloud");
    let f = |n: &str| c.read_f64(n).expect(n);
    let (x, y, z, i, ring) = (f("x"), f("y"), f("z"), f("intensity"), f("ring"));
    let mut bytes = Vec::new();
    for k in 0..x.len() {
        let intensity = if five {
            i[k] as f32
        } else {
            (i[k] as f32 / 255.0).clamp(0.0, 1.0)
        };
        for val in [x[k] as f32, y[k] as f32, z[k] as f32, intensity] {
            bytes.extend_from_slice(&val.to_le_bytes());
        }
        let _ = ring[k];
    }
    (c.header.stamp_ns, bytes)
}

/// x y z intensity of any PointCloud2 (no ring field needed).
fn velodyne_points_xyz_i(
    schema: &irispath_ingest::msgdef::Schema,
    v: &irispath_ingest::codec::Value<'_>,
) -> (i64, Vec<u8>) {
    let c = PointCloud2View::from_value(schema, v).expect("cloud");
    let f = |n: &str| c.read_f64(n).expect(n);
    let (x, y, z, i) = (f("x"), f("y"), f("z"), f("intensity"));
    let bytes = (0..x.len())
        .flat_map(|k| [x[k] as f32, y[k] as f32, z[k] as f32, i[k] as f32])
        .flat_map(f32::to_le_bytes)
        .collect();
    (c.header.stamp_ns, bytes)
}

fn timestamps(p: &Path) -> Vec<i64> {
    std::fs::read_to_string(p)
        .expect("timestamps")
        .lines()
        .map(kitti_time_ns)
        .collect()
}

#[test]
fn pykitti_raw_loads_exactly_the_source_data() {
    let c = converted();
    let base = c.out.join("kitti-raw");
    let v: Value = serde_json::from_str(&peer(
        "kitti_check.py",
        &[
            "raw".as_ref(),
            base.as_os_str(),
            "2024_03_14".as_ref(),
            "0001".as_ref(),
        ],
    ))
    .expect("json");
    let frames = c.summary.kitti_frames;
    assert!(frames >= 25, "{frames}");
    assert_eq!(v["frames"].as_u64(), Some(frames as u64));
    assert_eq!(v["oxts"].as_u64(), Some(frames as u64));
    let drive = base.join("2024_03_14/2024_03_14_drive_0001_sync");
    let ir = source_sums("/thermal/image_raw", image_rows);
    let rgb = source_sums("/camera/rgb/image_raw", image_rows);
    let velo = source_sums("/velodyne_points", |s, v| velodyne_points(s, v, false));
    let (t0, t2, tv) = (
        timestamps(&drive.join("image_00/timestamps.txt")),
        timestamps(&drive.join("image_02/timestamps.txt")),
        timestamps(&drive.join("velodyne_points/timestamps.txt")),
    );
    for i in 0..frames {
        assert_eq!(v["cam0"][i]["mode"], "I;16", "image_00 is 16-bit");
        assert_eq!(
            v["cam0"][i]["md5"].as_str(),
            ir.get(&t0[i]).map(String::as_str),
            "frame {i}: IR counts kept exactly"
        );
        assert_eq!(
            v["cam2"][i]["md5"].as_str(),
            rgb.get(&t2[i]).map(String::as_str),
            "frame {i}: RGB exact"
        );
        assert_eq!(
            v["velo"][i].as_str(),
            velo.get(&tv[i]).map(String::as_str),
            "frame {i}: velodyne exact"
        );
        // Frame i of every stream is one synced frame.
        assert!(
            (t2[i] - t0[i]).abs() <= 25_000_000 && (tv[i] - t0[i]).abs() <= 25_000_000,
            "frame {i}"
        );
    }
    assert_eq!(v["cam0"][0]["shape"], serde_json::json!([32, 40]));
    let packet = v["first_oxts_packet"].as_array().expect("packet");
    assert_eq!(packet.len(), 30);
    assert!(
        (packet[0].as_f64().expect("lat") - 13.018).abs() < 0.01,
        "{packet:?}"
    );
    // pykitti's T_cam0_velo_unrect equals the calibration's velodyne pose in the IR camera.
    let truth_rig = c.scenario.rig();
    let velo_in_ir = truth_rig
        .extrinsic(irispath_synth::Frame::IrCameraOptical)
        .inverse()
        * truth_rig.extrinsic(irispath_synth::Frame::Velodyne);
    let m = &v["calib"]["T_cam0_velo_unrect"];
    let want = velo_in_ir.to_homogeneous();
    for r in 0..3 {
        for col in 0..4 {
            let got = m[r][col].as_f64().expect("number");
            assert!(
                (got - want[(r, col)]).abs() < 1e-6,
                "T_cam0_velo_unrect[{r}][{col}] {got} vs {}",
                want[(r, col)]
            );
        }
    }
    let left: usize = c.summary.kitti_left_out.values().sum();
    assert!(
        left > 0
            && c.summary
                .kitti_left_out
                .keys()
                .any(|k| k.contains("no rgb sample")),
        "{:?}",
        c.summary.kitti_left_out
    );
}

#[test]
fn pykitti_odometry_loads_with_poses_and_tr() {
    let c = converted();
    let base = c.out.join("kitti-odometry");
    let v: Value = serde_json::from_str(&peer(
        "kitti_check.py",
        &["odometry".as_ref(), base.as_os_str(), "00".as_ref()],
    ))
    .expect("json");
    let frames = c.summary.kitti_frames;
    assert_eq!(v["frames"].as_u64(), Some(frames as u64));
    let poses = v["poses"].as_array().expect("poses");
    assert_eq!(poses.len(), frames);
    let first = poses[0].as_array().expect("rows");
    assert_eq!(first.len(), 4, "a 4x4 pose");
    for (r, row) in first.iter().enumerate() {
        let row = row.as_array().expect("columns");
        assert_eq!(row.len(), 4, "a 4x4 pose");
        for (col, value) in row.iter().enumerate() {
            let want = if r == col { 1.0 } else { 0.0 };
            assert!(
                (value.as_f64().expect("n") - want).abs() < 1e-9,
                "first pose is the identity"
            );
        }
    }
    // The camera moves forward (+z of the optical frame) by roughly speed x time.
    let last = &poses[frames - 1];
    let z = last[2][3].as_f64().expect("z");
    assert!(z > 1.0, "cam0 moved {z} m forward");
    let times = v["times"].as_array().expect("times");
    assert_eq!(times[0].as_f64(), Some(0.0));
    assert_eq!(
        v["cam0"][0]["md5"],
        serde_json::from_str::<Value>(&peer(
            "kitti_check.py",
            &[
                "raw".as_ref(),
                c.out.join("kitti-raw").as_os_str(),
                "2024_03_14".as_ref(),
                "0001".as_ref()
            ]
        ))
        .expect("json")["cam0"][0]["md5"]
    );
    for other in ["liosam", "wheel", "gnss"] {
        assert!(
            base.join(format!("poses/00_{other}.txt")).is_file()
                || c.summary
                    .kitti_extra_poses_left_out
                    .iter()
                    .any(|(s, _)| s == other),
            "{other}"
        );
    }
}

#[test]
fn nuscenes_devkit_loads_renders_and_reads_the_clouds() {
    let c = converted();
    let root = c.out.join("nuscenes");
    let renders = tempfile::tempdir().expect("tmp");
    let v: Value = serde_json::from_str(&peer(
        "nuscenes_check.py",
        &[
            root.as_os_str(),
            "v1.0-trainval".as_ref(),
            renders.path().as_os_str(),
        ],
    ))
    .expect("json");
    assert_eq!(
        v["samples"].as_u64(),
        Some(c.summary.nuscenes_samples as u64)
    );
    assert_eq!(
        v["sample_data"].as_u64(),
        Some(c.summary.nuscenes_sample_data as u64)
    );
    assert!(c.summary.nuscenes_samples >= 5, "about 2 Hz over 3 s");
    for ch in [
        "CAM_FRONT",
        "CAM_FRONT_THERMAL",
        "LIDAR_TOP",
        "LIDAR_FRONT_MID360",
        "LIDAR_FRONT_HAP",
    ] {
        assert!(
            v["renders"][ch].as_u64().is_some_and(|n| n > 10_000),
            "{ch} rendered: {}",
            v["renders"]
        );
    }
    let velo = source_sums("/velodyne_points", |s, v| velodyne_points(s, v, true));
    let clouds = v["clouds"].as_object().expect("clouds");
    let mut checked = 0;
    for (file, sum) in clouds {
        if let Some(us) = file
            .strip_prefix("samples/LIDAR_TOP/synth-day__LIDAR_TOP__")
            .and_then(|f| f.strip_suffix(".pcd.bin"))
        {
            let us: i64 = us.parse().expect("timestamp");
            let want = velo
                .iter()
                .find(|(t, _)| t.div_euclid(1000) == us)
                .map(|(_, s)| s.as_str());
            assert_eq!(Some(sum.as_str().expect("md5")), want, "{file}");
            checked += 1;
        }
    }
    assert_eq!(checked, c.summary.nuscenes_samples);
    // The Livox clouds too: Mid360 CustomMsg (reflectivity as intensity) and HAP PointCloud2.
    let mid360 = source_sums("/livox/lidar", |s, v| {
        let l = irispath_ingest::views::LivoxCustomView::from_value(s, v).expect("livox");
        let bytes = l
            .points()
            .flat_map(|p| [p.x, p.y, p.z, f32::from(p.reflectivity)])
            .flat_map(f32::to_le_bytes)
            .collect();
        (l.header.stamp_ns, bytes)
    });
    let hap = source_sums("/livox/hap/points", velodyne_points_xyz_i);
    for (prefix, sums) in [
        (
            "samples/LIDAR_FRONT_MID360/synth-day__LIDAR_FRONT_MID360__",
            &mid360,
        ),
        ("samples/LIDAR_FRONT_HAP/synth-day__LIDAR_FRONT_HAP__", &hap),
    ] {
        let mut n = 0;
        for (file, sum) in clouds {
            if let Some(us) = file
                .strip_prefix(prefix)
                .and_then(|f| f.strip_suffix(".pcd.bin"))
            {
                let us: i64 = us.parse().expect("timestamp");
                let want = sums
                    .iter()
                    .find(|(t, _)| t.div_euclid(1000) == us)
                    .map(|(_, s)| s.as_str());
                assert_eq!(Some(sum.as_str().expect("md5")), want, "{file}");
                n += 1;
            }
        }
        assert_eq!(n, c.summary.nuscenes_samples, "{prefix}");
    }
    let sizes: BTreeMap<String, Value> =
        serde_json::from_value(v["camera_sizes"].clone()).expect("sizes");
    assert!(
        sizes
            .iter()
            .any(|(f, s)| f.contains("CAM_FRONT_THERMAL") && *s == serde_json::json!([40, 32])),
        "{sizes:?}"
    );
}

fn tree(root: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("dir").flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(root).expect("prefix").display().to_string(),
                    std::fs::read(&p).expect("read"),
                );
            }
        }
    }
    out
}

#[test]
fn reruns_are_byte_identical_and_an_interrupted_run_finishes() {
    let c = converted();
    let run = Run::open(&c.manifest, &OpenOptions::default()).expect("open");
    let dir = tempfile::tempdir().expect("tmp");
    let again = dir.path().join("again");
    convert(
        &run,
        &ConvertOptions::new(again.clone(), TARGETS.to_vec()),
        &Silent,
    )
    .expect("rerun");
    let (a, b) = (tree(&c.out), tree(&again));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (k, v) in &a {
        assert!(b[k] == *v, "{k} differs between two conversions");
    }
    // Leftovers of a killed run: half the files gone, the tables gone, stale partial files.
    let killed = dir.path().join("killed");
    for (i, (k, v)) in a.iter().enumerate() {
        let p = killed.join(k);
        std::fs::create_dir_all(p.parent().expect("parent")).expect("mkdir");
        if i % 2 == 0 && !k.ends_with(".json") {
            std::fs::write(&p, v).expect("write");
        } else if i % 5 == 1 {
            std::fs::write(format!("{}.partial", p.display()), b"half a file").expect("write");
        }
    }
    let summary = convert(
        &run,
        &ConvertOptions::new(killed.clone(), TARGETS.to_vec()),
        &Silent,
    )
    .expect("resumed");
    assert!(summary.partials_removed > 0);
    let k = tree(&killed);
    assert_eq!(k.len(), a.len(), "no partial file is left");
    assert!(
        k.iter().all(|(name, v)| a.get(name) == Some(v)),
        "the rerun ends with the same bytes"
    );
}

fn copy_tree(from: &Path, to: &Path) {
    for (k, v) in tree(from) {
        let p = to.join(k);
        std::fs::create_dir_all(p.parent().expect("parent")).expect("mkdir");
        std::fs::write(p, v).expect("write");
    }
}

#[test]
fn validators_pass_on_the_outputs_and_catch_mutations() {
    use irispath_validate::{validate_kitti_odometry, validate_kitti_raw, validate_nuscenes};
    let c = converted();
    let raw = validate_kitti_raw(&c.out.join("kitti-raw"));
    assert!(raw.ok(), "{raw}");
    let odo = validate_kitti_odometry(&c.out.join("kitti-odometry"));
    assert!(odo.ok(), "{odo}");
    let nu = validate_nuscenes(&c.out.join("nuscenes"), Some("v1.0-trainval"));
    assert!(nu.ok(), "{nu}");
    let dir = tempfile::tempdir().expect("tmp");
    let m = dir.path();
    copy_tree(&c.out, m);
    let drive = m.join("kitti-raw/2024_03_14/2024_03_14_drive_0001_sync");
    // Delete a frame file; truncate a cloud.
    std::fs::remove_file(drive.join("image_02/data/0000000003.png")).expect("rm");
    let bin = drive.join("velodyne_points/data/0000000005.bin");
    let len = std::fs::metadata(&bin).expect("meta").len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&bin)
        .expect("open")
        .set_len(len - 6)
        .expect("truncate");
    let r = validate_kitti_raw(&m.join("kitti-raw"));
    let has = |path: &str| r.problems.iter().any(|p| p.path.ends_with(path));
    assert!(has("image_02/data/0000000003.png"), "{r}");
    assert!(has("velodyne_points/data/0000000005.bin"), "{r}");
    // Break a token; reorder a chain.
    let sd_path = m.join("nuscenes/v1.0-trainval/sample_data.json");
    let mut sd: Vec<Value> =
        serde_json::from_slice(&std::fs::read(&sd_path).expect("read")).expect("json");
    sd[3]["sample_token"] = Value::String("0".repeat(32));
    let (a, b) = (sd[10]["next"].clone(), sd[11]["next"].clone());
    sd[10]["next"] = b;
    sd[11]["next"] = a;
    std::fs::write(&sd_path, serde_json::to_vec(&sd).expect("json")).expect("write");
    let r = validate_nuscenes(&m.join("nuscenes"), None);
    let t3 = sd[3]["token"].as_str().expect("token").to_string();
    assert!(
        r.problems
            .iter()
            .any(|p| p.path.ends_with("sample_data.json")
                && p.record
                    .as_deref()
                    .is_some_and(|x| x.contains(&t3) || x.contains("sample_data[3]"))),
        "{r}"
    );
    let t10 = sd[10]["token"].as_str().expect("token").to_string();
    assert!(
        r.problems.iter().any(|p| p
            .record
            .as_deref()
            .is_some_and(|x| x.contains(&t10) || x.contains("sample_data[10]"))),
        "{r}"
    );
    // KITTI odometry: a pose line removed.
    let poses = m.join("kitti-odometry/poses/00.txt");
    let text = std::fs::read_to_string(&poses).expect("read");
    std::fs::write(
        &poses,
        text.lines()
            .skip(1)
            .map(|l| format!("{l}\n"))
            .collect::<String>(),
    )
    .expect("write");
    let r = validate_kitti_odometry(&m.join("kitti-odometry"));
    assert!(
        r.problems.iter().any(|p| p.path.ends_with("poses/00.txt")),
        "{r}"
    );
}
