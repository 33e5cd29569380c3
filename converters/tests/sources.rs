//! Calibration from a YAML file or KITTI calib files instead of the recording, trajectory
//! files as odometry sources, and header stamps that fall back to record time.

mod common;

use common::{base_manifest, dir, fixture, manifest};
use irispath_calib::{write_kitti, write_yaml, KittiFrameNames};
use irispath_converters::assemble::{odometry_report, synchronise_run};
use irispath_converters::odometry::write_tum;
use irispath_converters::run::manifest::CalibrationSource;
use irispath_converters::run::{calibration_source, load_calibration, REFERENCE_SOURCE};
use irispath_converters::Run;
use irispath_ingest::writer::{OutputFormat, RecordingWriter};
use irispath_ingest::OpenOptions;

fn open(name: &str, text: &str) -> Run {
    Run::open(&manifest(name, text), &OpenOptions::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn yaml_calibration_gives_the_recording_graph() {
    let recording =
        load_calibration(&open("rec.toml", &base_manifest())).expect("from the recording");
    std::fs::write(dir().join("cal.yaml"), write_yaml(&recording)).expect("write");
    let run = open(
        "yaml.toml",
        &(base_manifest() + "\n[calibration]\nsource = \"yaml\"\npath = \"cal.yaml\"\n"),
    );
    let yaml = load_calibration(&run).expect("from yaml");
    assert!(yaml.source.ends_with("cal.yaml"), "{}", yaml.source);
    for a in recording.graph.frames() {
        for b in recording.graph.frames() {
            let p = recording.graph.pose(&a, &b).expect("pose");
            let q = yaml.graph.pose(&a, &b).expect("pose");
            assert!(
                (p.translation.vector - q.translation.vector).norm() < 1e-9
                    && p.rotation.angle_to(&q.rotation) < 1e-9,
                "{a} in {b}"
            );
        }
    }
    assert_eq!(yaml.cameras.len(), 2);
    // A missing link is named.
    std::fs::write(
        dir().join("broken.yaml"),
        write_yaml(&recording).replace("child: velodyne", "child: velodyne_other"),
    )
    .expect("write");
    let run = open(
        "broken.toml",
        &(base_manifest() + "\n[calibration]\nsource = \"yaml\"\npath = \"broken.yaml\"\n"),
    );
    let cal = load_calibration(&run).expect("loads");
    let err = cal
        .graph
        .pose("velodyne", "base_link")
        .expect_err("no link")
        .to_string();
    assert!(err.contains("velodyne"), "{err}");
}

#[test]
fn kitti_calibration_with_mapped_frames() {
    let recording = load_calibration(&open("rec2.toml", &base_manifest())).expect("recording");
    let names = KittiFrameNames {
        cameras: [
            "ir_camera_optical".into(),
            "cam01".into(),
            "rgb_camera_optical".into(),
            "cam03".into(),
        ],
        velodyne: "velodyne".into(),
        imu: "imu_link".into(),
    };
    let files = write_kitti(&recording, &names).expect("kitti");
    let k = dir().join("kitti");
    std::fs::create_dir_all(&k).expect("mkdir");
    std::fs::write(k.join("calib_cam_to_cam.txt"), &files.cam_to_cam).expect("w");
    std::fs::write(k.join("calib_velo_to_cam.txt"), &files.velo_to_cam).expect("w");
    std::fs::write(
        k.join("calib_imu_to_velo.txt"),
        files.imu_to_velo.as_deref().unwrap_or_default(),
    )
    .expect("w");
    let text = base_manifest()
        + "\n[calibration]\nsource = \"kitti\"\npath = \"kitti\"\n[calibration.frames]\nir = \"cam00\"\nrgb = \"cam02\"\nvelodyne = \"velodyne\"\nimu = \"imu\"\n";
    let run = open("kitti.toml", &text);
    let cal = load_calibration(&run).expect("kitti");
    // The same geometry under KITTI's frame names.
    for (a, b, ka, kb) in [
        ("rgb_camera_optical", "ir_camera_optical", "cam02", "cam00"),
        ("velodyne", "ir_camera_optical", "velodyne", "cam00"),
        ("imu_link", "velodyne", "imu", "velodyne"),
    ] {
        let p = recording.graph.pose(a, b).expect("recording pose");
        let q = cal.graph.pose(ka, kb).expect("kitti pose");
        assert!(
            (p.translation.vector - q.translation.vector).norm() < 1e-9
                && p.rotation.angle_to(&q.rotation) < 1e-9,
            "{a} in {b}"
        );
    }
    assert_eq!(
        cal.cameras["cam00"].width,
        recording.cameras["ir_camera_optical"].width
    );
}

#[test]
fn a_trajectory_file_as_the_primary_source() {
    let f = fixture();
    let truth = f.scenario.trajectory();
    let stamps: Vec<i64> = (0..=290)
        .map(|i| 1_710_391_330_000_000_000 + i * 10_000_000)
        .collect();
    let poses: Vec<_> = stamps.iter().map(|&t| truth.pose_at(t as u64)).collect();
    std::fs::write(dir().join("truth.tum"), write_tum(&stamps, &poses)).expect("write");
    let text = base_manifest() + "\n[odometry]\nprimary = \"truth\"\n[[odometry.files]]\nname = \"truth\"\npath = \"truth.tum\"\nformat = \"tum\"\n";
    let run = open("truth.toml", &text);
    let cal = load_calibration(&run).expect("calibration");
    let synced = synchronise_run(&run).expect("sync");
    let (report, _, _) = odometry_report(&run, &cal, &synced).expect("report");
    assert_eq!(report.primary, "truth");
    let lio = report
        .comparisons
        .iter()
        .find(|c| c.estimate == "liosam")
        .expect("liosam vs truth");
    let ate = lio.ate_m.as_ref().expect("ate");
    // LIO-SAM's synthetic noise is 1.5 cm per axis.
    assert!(ate.rmse < 0.05 && ate.rmse > 0.005, "{ate:?}");
    let bad = base_manifest() + "\n[odometry]\nprimary = \"truth\"\n[[odometry.files]]\nname = \"truth\"\npath = \"nope.tum\"\nformat = \"tum\"\n";
    match Run::open(&manifest("badfile.toml", &bad), &OpenOptions::default()) {
        Err(irispath_converters::RunError::Manifest { problems, .. }) => {
            assert!(
                problems
                    .iter()
                    .any(|p| p.key == "odometry.files[0].path" && p.message.contains("nope.tum")),
                "{problems:?}"
            )
        }
        other => panic!("expected manifest problems, got {:?}", other.err()),
    }
}

#[test]
fn zero_header_stamps_fall_back_to_record_time() {
    use irispath_converters::assemble::synchronise_run;
    use irispath_ingest::codec::{PrimSlice, Value};
    use irispath_ingest::msgdef::TypeName;
    use irispath_ingest::role::SensorRole;
    use irispath_ingest::writer::{OutputFormat, RecordingWriter};
    let path = dir().join("zero-stamps.bag");
    let mut w = RecordingWriter::create(&path, OutputFormat::Ros1).expect("create");
    let image = TypeName::parse("sensor_msgs/Image").expect("type");
    let ir = w
        .add_topic("/thermal/image_raw", &image, false)
        .expect("topic");
    let rgb = w
        .add_topic("/camera/rgb/image_raw", &image, false)
        .expect("topic");
    let msg = |sec: u32, nsec: u32| {
        Value::Struct(vec![
            Value::Struct(vec![
                Value::U32(0),
                Value::Time { sec, nsec },
                Value::String("cam".into()),
            ]),
            Value::U32(1),
            Value::U32(1),
            Value::String("mono8".into()),
            Value::U8(0),
            Value::U32(1),
            Value::Prims(PrimSlice::from_u8_vec(vec![7])),
        ])
    };
    let t0 = 1_710_391_330_000_000_000u64;
    for i in 0..10u64 {
        let t = t0 + i * 100_000_000;
        // IR: header stamp zero (a driver that never set it); RGB: real stamps 10 ms after.
        w.write(&ir, t, &msg(0, 0)).expect("write");
        let rt = t + 10_000_000;
        w.write(
            &rgb,
            rt,
            &msg((rt / 1_000_000_000) as u32, (rt % 1_000_000_000) as u32),
        )
        .expect("write");
    }
    w.finish().expect("finish");
    let text = "[run]\nid = \"zero\"\nrecordings = [\"zero-stamps.bag\"]\n[metadata]\nstart_local = 2024-03-14T10:12:10+05:30\ndriver_id = \"D00\"\nroute_id = \"R0\"\ntemperature_c = 30.0\nweather = \"clear\"\nlighting = \"day\"\n[sync]\npartners = [\"rgb\"]\n";
    let run = open("zero.toml", text);
    let synced = synchronise_run(&run).expect("sync");
    let ir_stats = synced
        .report
        .streams
        .iter()
        .find(|s| s.role == SensorRole::Ir)
        .expect("ir");
    assert_eq!(ir_stats.header_fallbacks, 10);
    let rgb = &synced.report.partners[0];
    assert_eq!(rgb.kept, 10);
    assert!(
        (rgb.offset_mean_ms.expect("mean") - 10.0).abs() < 1e-6,
        "{rgb:?}"
    );
}

/// The role frames of the shared run in base_link: (role frame, pose) for every sensor the
/// reference and the synthetic rig share.
const SHARED_FRAMES: &[&str] = &[
    "imu_link",
    "gnss_link",
    "velodyne",
    "livox_mid360",
    "livox_hap",
    "rgb_camera_optical",
    "ir_camera_optical",
];

fn assert_same_rig(a: &irispath_calib::Calibration, b: &irispath_calib::Calibration) {
    for f in SHARED_FRAMES {
        let p = a.graph.pose(f, "base_link").expect("pose a");
        let q = b.graph.pose(f, "base_link").expect("pose b");
        assert!(
            (p.translation.vector - q.translation.vector).norm() < 1e-9
                && p.rotation.angle_to(&q.rotation) < 1e-9,
            "{f}: {p} vs {q}"
        );
    }
    for f in ["rgb_camera_optical", "ir_camera_optical"] {
        assert!(
            irispath_calib::calibration::cameras_close(&a.cameras[f], &b.cameras[f], 1e-9),
            "{f}: {:?} vs {:?}",
            a.cameras[f],
            b.cameras[f]
        );
    }
}

#[test]
fn the_reference_is_the_synthetic_rig_and_is_chosen_explicitly() {
    let recording = load_calibration(&open("rec3.toml", &base_manifest())).expect("recording");
    let run = open(
        "reference.toml",
        &(base_manifest() + "\n[calibration]\nsource = \"reference\"\n"),
    );
    assert_eq!(calibration_source(&run), CalibrationSource::Reference);
    let reference = load_calibration(&run).expect("reference");
    assert_eq!(reference.source, REFERENCE_SOURCE);
    // The synthetic rig's /tf_static and camera_info (at 128x96) are the reference's.
    assert_same_rig(&recording, &reference);
    assert_eq!(reference.cameras["rgb_camera_optical"].width, 128);
    assert!(reference.graph.contains("zed_left_camera_optical"));
    assert!(reference.provenance.contains_key("velodyne"));
    // Where /tf_static exists and no source is given, the recording is used.
    let default = open("default.toml", &base_manifest());
    assert_eq!(calibration_source(&default), CalibrationSource::Recording);
}

#[test]
fn a_run_without_tf_static_gets_the_reference_named_as_the_run() {
    // The shared run copied without /tf_static.
    let f = fixture();
    let rec = irispath_ingest::Recording::open(
        std::slice::from_ref(&f.written.recording),
        &OpenOptions::default(),
    )
    .expect("open");
    let out = dir().join("no-tf.bag");
    let mut w = RecordingWriter::create(&out, OutputFormat::Ros1).expect("writer");
    let mut topics = std::collections::BTreeMap::new();
    for c in rec.connections() {
        if c.info.topic != "/tf_static" && !topics.contains_key(&c.info.topic) {
            let t = w
                .add_topic(&c.info.topic, &c.info.type_name, false)
                .expect("topic");
            topics.insert(c.info.topic.clone(), t);
        }
    }
    for m in rec.messages(None) {
        let m = m.expect("message");
        if let Some(t) = topics.get(&m.connection.info.topic) {
            w.write_raw(t, m.log_time_ns, &m.data).expect("write");
        }
    }
    w.finish().expect("finish");
    let text = base_manifest().replace(
        &f.written
            .recording
            .file_name()
            .expect("name")
            .to_string_lossy()
            .to_string(),
        "no-tf.bag",
    );
    assert!(text.contains("no-tf.bag"), "{text}");
    // The velodyne role's frame renamed in the run: the reference follows the run.
    let run = open(
        "no-tf.toml",
        &(text + "\n[calibration.frames]\nvelodyne = \"vlp32c\"\n"),
    );
    assert_eq!(calibration_source(&run), CalibrationSource::Reference);
    assert_eq!(
        irispath_converters::run::check(&run)
            .iter()
            .filter(|p| p.key.starts_with("calibration") || p.key.starts_with("camera_info"))
            .count(),
        0
    );
    let cal = load_calibration(&run).expect("reference");
    assert_eq!(cal.source, REFERENCE_SOURCE);
    assert!(cal.graph.contains("vlp32c") && !cal.graph.contains("velodyne"));
    let recording = load_calibration(&open("rec4.toml", &base_manifest())).expect("recording");
    let p = cal
        .graph
        .pose("vlp32c", "rgb_camera_optical")
        .expect("pose");
    let q = recording
        .graph
        .pose("velodyne", "rgb_camera_optical")
        .expect("pose");
    assert!((p.translation.vector - q.translation.vector).norm() < 1e-9);
    // Asked for explicitly, the recording's /tf_static is still required.
    let run = open(
        "no-tf-recording.toml",
        &(base_manifest().replace(
            &f.written
                .recording
                .file_name()
                .expect("n")
                .to_string_lossy()
                .to_string(),
            "no-tf.bag",
        ) + "\n[calibration]\nsource = \"recording\"\n"),
    );
    let err = load_calibration(&run).expect_err("no tf").to_string();
    assert!(
        err.contains("a /tf_static topic in the recordings"),
        "{err}"
    );
}
