//! The bundled reference, the schema check and the conversions between formats: round trips
//! of what each format carries, on the reference and on randomised calibrations, and the
//! exact errors of damaged inputs.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use irispath_calib::calibration::cameras_close;
use irispath_calib::formats::convert::{detect, read, save, write};
use irispath_calib::reference::REFERENCE_YAML;
use irispath_calib::{
    check_yaml, load_yaml, reference, reference_for, write_yaml, Calibration, CameraModel,
    Distortion, Format, Provenance,
};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("calib-convert")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch");
    d
}

/// Writes `cal` in `format` under `dir`, reads it back (format detected); returns what was
/// read and the renames.
fn through(
    cal: &Calibration,
    format: Format,
    dir: &Path,
) -> (Calibration, BTreeMap<String, String>) {
    let w = write(cal, format).unwrap_or_else(|e| panic!("write {}: {e}", format.name()));
    let out = if format.is_folder() {
        dir.join(format.name())
    } else {
        dir.join(format!("calib.{}", format.name()))
    };
    save(&w, &out).expect("save");
    assert_eq!(detect(&out).expect("detect"), format, "{}", out.display());
    let back = read(&out, format).unwrap_or_else(|e| panic!("read {}: {e}", format.name()));
    (back, w.renamed)
}

/// Every pose between frames `b` carries equals `a`'s (names mapped by `map`) within 1e-9,
/// and so does every camera (`drop_k3`: Kalibr's radtan has none); returns the frames
/// compared.
fn same_geometry(
    a: &Calibration,
    b: &Calibration,
    map: &BTreeMap<String, String>,
    drop_k3: bool,
) -> usize {
    let name = |f: &str| map.get(f).cloned().unwrap_or_else(|| f.to_owned());
    let frames: Vec<String> = a
        .graph
        .frames()
        .into_iter()
        .filter(|f| b.graph.contains(&name(f)))
        .collect();
    for x in &frames {
        for y in &frames {
            let (Ok(p), Ok(q)) = (a.graph.pose(x, y), b.graph.pose(&name(x), &name(y))) else {
                continue;
            };
            let dt = (p.translation.vector - q.translation.vector).amax();
            let dr = p.rotation.angle_to(&q.rotation);
            assert!(dt < 1e-9 && dr < 1e-9, "{x} in {y}: dt {dt:e} dr {dr:e}");
        }
    }
    for (f, c) in &a.cameras {
        let Some(d) = b.cameras.get(&name(f)) else {
            continue;
        };
        let mut c = c.clone();
        if drop_k3 {
            if let Distortion::PlumbBob { ref mut k3, .. } = c.distortion {
                *k3 = 0.0;
            }
        }
        assert!(cameras_close(&c, d, 1e-9), "camera {f}: {c:?} vs {d:?}");
    }
    frames.len()
}

#[test]
fn the_reference_is_complete_and_schema_valid() {
    assert_eq!(
        check_yaml(REFERENCE_YAML).expect("yaml"),
        Vec::<String>::new()
    );
    let cal = reference().expect("reference");
    assert_eq!(cal.graph.edges().len(), 12);
    for e in cal.graph.edges() {
        assert!(cal.provenance.contains_key(&e.child), "{}", e.child);
    }
    let sizes: Vec<(String, u32, u32)> = cal
        .cameras
        .iter()
        .map(|(f, c)| (f.clone(), c.width, c.height))
        .collect();
    assert_eq!(
        sizes,
        [
            ("ir_camera_optical".to_string(), 640, 512),
            ("rgb_camera_optical".to_string(), 2048, 1536),
            ("zed_left_camera_optical".to_string(), 1280, 720),
            ("zed_right_camera_optical".to_string(), 1280, 720),
        ]
    );
    for f in [
        "imu_link",
        "gnss_link",
        "velodyne",
        "livox_mid360",
        "livox_hap",
        "rgb_camera_optical",
        "ir_camera_optical",
        "zed_left_camera_optical",
    ] {
        cal.graph
            .pose(f, "base_link")
            .unwrap_or_else(|e| panic!("{f}: {e}"));
    }
    // The ZED-2 baseline is 120 mm along the left camera's x.
    let right_in_left = cal
        .graph
        .pose("zed_right_camera_optical", "zed_left_camera_optical")
        .expect("zed");
    assert!(
        (right_in_left.translation.vector - nalgebra::Vector3::new(0.12, 0.0, 0.0)).norm() < 1e-12
    );
    // Our YAML carries everything, provenance included, to the last bit.
    let again = load_yaml(&write_yaml(&cal)).expect("again");
    assert!(again.approx_eq(&cal, 1e-15));
    assert_eq!(again.provenance, cal.provenance);
}

#[test]
fn the_reference_takes_the_run_frames() {
    let roles = BTreeMap::from([
        ("rgb".to_string(), "camera/rgb".to_string()),
        ("velodyne".to_string(), "vlp32".to_string()),
        ("wheel".to_string(), "odom".to_string()),
    ]);
    let cal = reference_for(&roles, "chassis").expect("renamed");
    let base = reference().expect("reference");
    let p = cal.graph.pose("camera/rgb", "vlp32").expect("pose");
    let q = base
        .graph
        .pose("rgb_camera_optical", "velodyne")
        .expect("pose");
    assert!((p.translation.vector - q.translation.vector).norm() < 1e-15);
    assert!(cal.cameras.contains_key("camera/rgb") && cal.provenance.contains_key("vlp32"));
    assert!(cal.graph.contains("chassis") && !cal.graph.contains("base_link"));
    assert!(cal.graph.contains("ir_camera_optical"));
    // Two frames cannot get one name.
    let clash = BTreeMap::from([("rgb".to_string(), "velodyne".to_string())]);
    assert_eq!(
        reference_for(&clash, "base_link")
            .expect_err("clash")
            .to_string(),
        "renaming frames: `rgb_camera_optical` and `velodyne` would both be named `velodyne`"
    );
}

#[test]
fn every_format_round_trips_the_reference() {
    let cal = reference().expect("reference");
    let dir = scratch("reference");
    let mut read_back = Vec::new();
    for format in Format::ALL {
        let (back, renamed) = through(&cal, format, &dir);
        let n = same_geometry(&cal, &back, &renamed, format == Format::Kalibr);
        let expected = match format {
            Format::Yaml | Format::Ros | Format::Urdf => 13,
            Format::Kitti => 6,  // four cameras, the Velodyne, the IMU
            Format::Kalibr => 8, // four cameras, the IMU, three LiDARs
        };
        assert_eq!(n, expected, "{}", format.name());
        let cameras = if format == Format::Urdf { 0 } else { 4 };
        assert_eq!(back.cameras.len(), cameras, "{}", format.name());
        read_back.push((format, back));
    }
    // Every pair: what the first format kept survives the second.
    for (f, a) in &read_back {
        for g in Format::ALL {
            if a.cameras.is_empty() && matches!(g, Format::Kitti | Format::Kalibr) {
                continue; // URDF kept no camera; KITTI and Kalibr need one
            }
            let (b, renamed) = through(a, g, &dir.join(format!("{}-{}", f.name(), g.name())));
            let n = same_geometry(a, &b, &renamed, g == Format::Kalibr);
            assert!(n >= 2, "{} -> {}: {n} frames", f.name(), g.name());
        }
    }
}

#[test]
fn what_a_format_cannot_carry_is_said() {
    let cal = reference().expect("reference");
    let lost = |f: Format| write(&cal, f).expect("write").lost.join("\n");
    assert_eq!(lost(Format::Yaml), "");
    assert!(
        lost(Format::Urdf).contains("urdf: the intrinsics of 4 cameras"),
        "{}",
        lost(Format::Urdf)
    );
    let kitti = lost(Format::Kitti);
    assert!(kitti.contains("kitti: frame names are not carried (imu_link -> imu, ir_camera_optical -> cam00, rgb_camera_optical -> cam01"), "{kitti}");
    assert!(kitti.contains("base_link, gnss_link"), "{kitti}");
    assert!(kitti.contains("provenance of 12 transforms"), "{kitti}");
    let kalibr = lost(Format::Kalibr);
    assert!(
        kalibr.contains("kalibr: k3 = -0.011 of `rgb_camera_optical` is not carried"),
        "{kalibr}"
    );
}

/// A small deterministic generator.
struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
}

/// A random tree: base_link, an IMU, a Velodyne, a Livox and three cameras hung at random,
/// random poses, random plumb_bob (k3 = 0 on the last camera so that Kalibr carries it).
fn random_calibration(seed: u64) -> Calibration {
    let mut r = Lcg(seed);
    let mut cal = Calibration::new(format!("random-{seed}"));
    let frames = ["imu", "velodyne", "livox_front", "cam_a", "cam_b", "cam_c"];
    let mut placed = vec!["base_link".to_string()];
    for f in frames {
        let parent = placed[(r.unit() * placed.len() as f64) as usize % placed.len()].clone();
        let q = Quaternion::new(
            r.range(-1.0, 1.0),
            r.range(-1.0, 1.0),
            r.range(-1.0, 1.0),
            r.range(-1.0, 1.0),
        );
        let pose = Isometry3::from_parts(
            Translation3::new(r.range(-2.0, 2.0), r.range(-2.0, 2.0), r.range(-2.0, 2.0)),
            UnitQuaternion::from_quaternion(q),
        );
        cal.graph.insert(&parent, f, pose);
        cal.provenance.insert(
            f.to_string(),
            Provenance {
                method: "random".into(),
                date: "2025-01-01".into(),
                sigma_translation_m: [r.unit(), r.unit(), r.unit()],
                sigma_rotation_deg: [r.unit(), r.unit(), r.unit()],
            },
        );
        placed.push(f.to_string());
    }
    for (i, f) in ["cam_a", "cam_b", "cam_c"].iter().enumerate() {
        let (w, h) = (
            320 + (r.unit() * 2000.0) as u32,
            240 + (r.unit() * 1500.0) as u32,
        );
        let fx = r.range(200.0, 3000.0);
        let k = [
            fx,
            0.0,
            f64::from(w) / 2.0 + r.range(-20.0, 20.0),
            0.0,
            fx * r.range(0.98, 1.02),
            f64::from(h) / 2.0 + r.range(-20.0, 20.0),
            0.0,
            0.0,
            1.0,
        ];
        let d = Distortion::PlumbBob {
            k1: r.range(-0.3, 0.3),
            k2: r.range(-0.1, 0.1),
            p1: r.range(-0.001, 0.001),
            p2: r.range(-0.001, 0.001),
            k3: if i == 2 { 0.0 } else { r.range(-0.02, 0.02) },
        };
        cal.cameras.insert(
            f.to_string(),
            CameraModel::from_k(w, h, &k, d).expect("camera"),
        );
    }
    cal
}

#[test]
fn random_calibrations_round_trip_in_every_format() {
    for seed in 1..=20 {
        let cal = random_calibration(seed);
        let dir = scratch(&format!("random-{seed}"));
        let (yaml, _) = through(&cal, Format::Yaml, &dir);
        assert!(yaml.approx_eq(&cal, 1e-15), "seed {seed}");
        for format in Format::ALL {
            let (back, renamed) = through(&cal, format, &dir);
            let n = same_geometry(&cal, &back, &renamed, format == Format::Kalibr);
            let expected = match format {
                Format::Yaml | Format::Ros | Format::Urdf => 7,
                Format::Kitti => 5,  // 3 cameras, Velodyne, IMU
                Format::Kalibr => 6, // 3 cameras, IMU, 2 LiDARs
            };
            assert_eq!(n, expected, "seed {seed} {}", format.name());
        }
    }
}

fn error_of(format: Format, name: &str, text: &str) -> String {
    let dir = scratch(&format!("damaged-{}-{name}", format.name()));
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    read(&path, format).expect_err("damaged").to_string()
}

#[test]
fn damaged_inputs_are_named_precisely() {
    let dir = scratch("damaged");
    // The schema reports every problem at once, with its key.
    let yaml = REFERENCE_YAML
        .replace("model: none", "model: fisheye")
        .replace("translation: [0.0, 0.0, 1.1]", "translation: [0.0, 1.1]")
        .replace("date: \"2024-03-01\"\n      sigma_translation_m: [0.01, 0.01, 0.01]\n      sigma_rotation_deg: [0.3, 0.3, 0.5]", "date: March\n      sigma_translation_m: [0.01, 0.01, 0.01]\n      sigma_rotation_deg: [0.3, 0.3, 0.5]");
    let p = dir.join("calibration.yaml");
    std::fs::write(&p, yaml).expect("write");
    let err = read(&p, Format::Yaml).expect_err("damaged").to_string();
    let expected = format!(
        "{}: calibration YAML: 4 problems:\n  cameras.zed_left_camera_optical.model: \"fisheye\" is not one of \"plumb_bob\", \"equidistant\" or \"none\"\n  cameras.zed_right_camera_optical.model: \"fisheye\" is not one of \"plumb_bob\", \"equidistant\" or \"none\"\n  transforms[2].provenance.date: \"March\" does not match \"^[0-9]{{4}}-[0-9]{{2}}-[0-9]{{2}}$\"\n  transforms[2].translation: [0.0,1.1] has less than 3 items",
        p.display()
    );
    assert_eq!(err, expected);
    // Past the schema, the reader's own checks.
    let twice = REFERENCE_YAML.replace("child: gnss_link", "child: imu_link");
    assert_eq!(
        error_of(Format::Yaml, "twice.yaml", &twice).split_once(": ").map(|x| x.1.to_string()).unwrap_or_default(),
        "calibration YAML: transforms[1]: a transform between `base_link` and `imu_link` is already given at transforms[0]"
    );
    // Not YAML at all: the line.
    let e = error_of(Format::Yaml, "syntax.yaml", "rig: [unclosed\n");
    assert!(
        e.contains("syntax.yaml: calibration YAML: ") && e.contains("line"),
        "{e}"
    );
    // Kalibr, ROS, URDF.
    let e = error_of(
        Format::Kalibr,
        "camchain.yaml",
        "cam0:\n  camera_model: pinhole\n  intrinsics: [1, 2, 3]\n",
    );
    assert!(e.ends_with("camchain.yaml: Kalibr camchain: cam0.intrinsics: expected 4 numbers (fu fv pu pv), found 3"), "{e}");
    let e = error_of(
        Format::Ros,
        "cam.yaml",
        "image_width: 640\nimage_height: 0\ncamera_name: cam\n",
    );
    assert!(e.ends_with("cam.yaml: ROS camera_info: image_height: expected the image height (a whole number >= 1)"), "{e}");
    let e = error_of(
        Format::Urdf,
        "rig.urdf",
        "<robot name=\"r\">\n  <joint name=\"j\" type=\"fixed\">\n    <parent link=\"a\"/>\n    <child link=\"b\"/>\n    <origin xyz=\"0 0\" rpy=\"0 0 0\"/>\n  </joint>\n</robot>\n",
    );
    assert!(
        e.ends_with("rig.urdf: URDF line 5: origin xyz: expected 3 numbers, found 2"),
        "{e}"
    );
    let e = error_of(Format::Urdf, "moving.urdf", "<robot name=\"r\">\n<joint name=\"wheel\" type=\"continuous\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>");
    assert!(e.ends_with("moving.urdf: URDF line 2: joint `wheel`: expected type=\"fixed\" (a calibration has no moving joints), found Some(\"continuous\")"), "{e}");
    // A missing KITTI file is named.
    let k = scratch("damaged-kitti");
    std::fs::write(k.join("calib_cam_to_cam.txt"), "calib_time: x\n").expect("write");
    let e = read(&k, Format::Kitti)
        .expect_err("no velo file")
        .to_string();
    assert!(e.contains("calib_velo_to_cam.txt: "), "{e}");
}
