//! KITTI raw calib files: write then read back, the keys the readers need, real-format input,
//! errors that name the file, line and key.

use std::collections::BTreeSet;

use irispath_calib::calibration::poses_close;
use irispath_calib::{
    read_kitti, read_yaml, write_kitti, CalibError, Calibration, CameraModel, Distortion,
    KittiCalibFiles, KittiFrameNames,
};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

const EXAMPLE: &str = include_str!("../../manifests/example-calibration.yaml");

/// The Copernicus names: IR is cam00, RGB cam01, no cam02 / cam03.
fn copernicus_names() -> KittiFrameNames {
    KittiFrameNames {
        cameras: [
            "ir_camera_optical",
            "rgb_camera_optical",
            "spare_left",
            "spare_right",
        ]
        .map(str::to_owned),
        velodyne: "velodyne".to_owned(),
        imu: "imu_link".to_owned(),
    }
}

fn example() -> Calibration {
    read_yaml(EXAMPLE).expect("example calibration")
}

#[test]
fn write_then_read_gives_the_calibration_back() {
    let cal = example();
    let names = copernicus_names();
    let files = write_kitti(&cal, &names).expect("write");
    let back = read_kitti(&files, &names).expect("read back");
    assert_eq!(
        back.graph.frames(),
        [
            "imu_link",
            "ir_camera_optical",
            "rgb_camera_optical",
            "velodyne"
        ]
    );
    for a in back.graph.frames() {
        for b in back.graph.frames() {
            let want = cal.graph.pose(&a, &b).expect("input pose");
            let got = back.graph.pose(&a, &b).expect("read pose");
            assert!(
                poses_close(&got, &want, 1e-9),
                "{a} in {b}: {got:?} vs {want:?}"
            );
        }
    }
    assert_eq!(back.cameras, cal.cameras, "K and D read back exactly");
    // Deterministic.
    assert_eq!(write_kitti(&cal, &names).expect("again"), files);
}

#[test]
fn a_distortion_free_camera_and_default_names_round_trip() {
    let mut cal = Calibration::new("t");
    let k = [500.0, 0.0, 320.0, 0.0, 501.0, 240.0, 0.0, 0.0, 1.0];
    for (i, frame) in ["cam00", "cam01", "cam02", "cam03"].iter().enumerate() {
        let camera = CameraModel::from_k(640, 480, &k, Distortion::None).expect("camera");
        cal.cameras.insert((*frame).to_owned(), camera);
        if i > 0 {
            let pose = Isometry3::from_parts(
                Translation3::new(0.54 * i as f64, 0.01, -0.02),
                UnitQuaternion::from_euler_angles(0.01, -0.02 * i as f64, 0.005),
            );
            cal.graph.insert("cam00", frame, pose);
        }
    }
    cal.graph.insert(
        "velodyne",
        "cam00",
        Isometry3::translation(0.2, -0.08, -0.27),
    );
    let names = KittiFrameNames::default();
    let files = write_kitti(&cal, &names).expect("write");
    assert_eq!(files.imu_to_velo, None, "no imu frame, no imu file");
    let back = read_kitti(&files, &names).expect("read");
    assert_eq!(back.cameras, cal.cameras);
    for frame in ["cam01", "cam02", "cam03", "velodyne"] {
        let want = cal.graph.pose(frame, "cam00").expect("pose");
        let got = back.graph.pose(frame, "cam00").expect("pose");
        assert!(poses_close(&got, &want, 1e-12), "{frame}");
    }
}

/// Parses a file the way pykitti 0.3.1's read_calib_file does: `key, value = line.split(':',
/// 1)` (a line without `:` or a blank line raises), numeric values kept.
fn pykitti_keys(text: &str) -> BTreeSet<String> {
    assert!(text.ends_with('\n'));
    let mut keys = BTreeSet::new();
    for line in text.split_terminator('\n') {
        assert!(!line.trim().is_empty(), "blank line");
        let (key, value) = line.split_once(':').expect("key: value");
        let numbers: Result<Vec<f64>, _> = value.split_whitespace().map(str::parse).collect();
        if numbers.is_ok() {
            keys.insert(key.to_owned());
        }
    }
    keys
}

#[test]
fn cam_to_cam_has_every_key_pykitti_and_kitti2bag_need() {
    let files = write_kitti(&example(), &copernicus_names()).expect("write");
    let keys = pykitti_keys(&files.cam_to_cam);
    let lines: Vec<&str> = files.cam_to_cam.lines().collect();
    assert!(lines[0].starts_with("calib_time: "));
    assert!(lines[1].starts_with("corner_dist: "));
    for xx in ["00", "01", "02", "03"] {
        for (key, count) in [
            ("S", 2),
            ("K", 9),
            ("D", 5),
            ("R", 9),
            ("T", 3),
            ("S_rect", 2),
            ("R_rect", 9),
            ("P_rect", 12),
        ] {
            let key = format!("{key}_{xx}");
            assert!(keys.contains(&key), "missing {key}");
            let line = lines
                .iter()
                .find(|l| l.starts_with(&format!("{key}: ")))
                .expect("line");
            assert_eq!(line.split_whitespace().count(), count + 1, "{line}");
        }
    }
    assert!(keys.contains("corner_dist"));
    assert_eq!(
        pykitti_keys(&files.velo_to_cam)
            .into_iter()
            .collect::<Vec<_>>(),
        ["R", "T", "delta_c", "delta_f"]
    );
    let imu = files.imu_to_velo.as_deref().expect("imu file");
    assert_eq!(
        pykitti_keys(imu).into_iter().collect::<Vec<_>>(),
        ["R", "T"]
    );
}

/// The numbers of `key` in `text`.
fn values(text: &str, key: &str) -> Vec<f64> {
    let line = text
        .lines()
        .find(|l| l.starts_with(&format!("{key}: ")))
        .expect("key");
    line[key.len() + 1..]
        .split_whitespace()
        .map(|v| v.parse().expect("number"))
        .collect()
}

#[test]
fn cameras_are_written_unrectified_with_their_real_pose() {
    let cal = example();
    let files = write_kitti(&cal, &copernicus_names()).expect("write");
    let text = &files.cam_to_cam;
    let rgb = &cal.cameras["rgb_camera_optical"];
    let k = rgb.k_row_major();
    assert_eq!(values(text, "K_01"), k);
    assert_eq!(
        values(text, "P_rect_01"),
        [k[0], k[1], k[2], 0.0, k[3], k[4], k[5], 0.0, k[6], k[7], k[8], 0.0]
    );
    assert_eq!(
        values(text, "R_rect_01"),
        Matrix3::<f64>::identity().transpose().as_slice()
    );
    // x_cam01 = R_01 x_cam00 + T_01 for a point given in cam00 (IR) coordinates.
    let r = Matrix3::from_row_slice(&values(text, "R_01"));
    let t = Vector3::from_row_slice(&values(text, "T_01"));
    let p_ir = Vector3::new(0.3, -0.2, 4.0);
    let rgb_in_ir = cal
        .graph
        .pose("rgb_camera_optical", "ir_camera_optical")
        .expect("pose");
    let want = rgb_in_ir.inverse_transform_vector(&(p_ir - rgb_in_ir.translation.vector));
    assert!((r * p_ir + t - want).norm() < 1e-12);
    // Absent cameras: size 0 0, cam00's K.
    assert_eq!(values(text, "S_02"), [0.0, 0.0]);
    assert_eq!(
        values(text, "K_03"),
        cal.cameras["ir_camera_optical"].k_row_major()
    );
}

/// calib files in the real KITTI raw layout and number style (2011_09_26 values for cam00,
/// cam01, the Velodyne and the IMU; cam02 and cam03 repeat cam01's values).
fn real_kitti_files() -> KittiCalibFiles {
    let cam01 = "S_XX: 1.392000e+03 5.120000e+02
K_XX: 9.895267e+02 0.000000e+00 7.020000e+02 0.000000e+00 9.878386e+02 2.455590e+02 0.000000e+00 0.000000e+00 1.000000e+00
D_XX: -3.644661e-01 1.790019e-01 1.148107e-03 -6.298563e-04 -5.314062e-02
R_XX: 9.993513e-01 1.860866e-02 -3.083487e-02 -1.887662e-02 9.997863e-01 -8.421873e-03 3.067156e-02 8.998467e-03 9.994890e-01
T_XX: -5.370000e-01 4.822061e-03 -1.252488e-02
S_rect_XX: 1.242000e+03 3.750000e+02
R_rect_XX: 9.996878e-01 -8.976826e-03 2.331651e-02 8.876121e-03 9.999508e-01 4.418952e-03 -2.335503e-02 -4.210612e-03 9.997184e-01
P_rect_XX: 7.215377e+02 0.000000e+00 6.095593e+02 -3.875744e+02 0.000000e+00 7.215377e+02 1.728540e+02 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00
";
    let mut cam_to_cam = "calib_time: 09-Jan-2012 13:57:47
corner_dist: 9.950000e-02
S_00: 1.392000e+03 5.120000e+02
K_00: 9.842439e+02 0.000000e+00 6.900000e+02 0.000000e+00 9.808141e+02 2.331966e+02 0.000000e+00 0.000000e+00 1.000000e+00
D_00: -3.728755e-01 2.037299e-01 2.219027e-03 1.383707e-03 -7.233722e-02
R_00: 1.000000e+00 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00
T_00: 2.573699e-16 -1.059758e-16 1.614870e-16
S_rect_00: 1.242000e+03 3.750000e+02
R_rect_00: 9.999239e-01 9.837760e-03 -7.445048e-03 -9.869795e-03 9.999421e-01 -4.278459e-03 7.402527e-03 4.351614e-03 9.999631e-01
P_rect_00: 7.215377e+02 0.000000e+00 6.095593e+02 0.000000e+00 0.000000e+00 7.215377e+02 1.728540e+02 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00
"
    .to_owned();
    for xx in ["01", "02", "03"] {
        cam_to_cam.push_str(&cam01.replace("XX", xx));
    }
    KittiCalibFiles {
        cam_to_cam,
        velo_to_cam: "calib_time: 15-Mar-2012 11:37:16
R: 7.533745e-03 -9.999714e-01 -6.166020e-04 1.480249e-02 7.280733e-04 -9.998902e-01 9.998621e-01 7.523790e-03 1.480755e-02
T: -4.069766e-03 -7.631618e-02 -2.717806e-01
delta_f: 0.000000e+00 0.000000e+00
delta_c: 0.000000e+00 0.000000e+00
"
        .to_owned(),
        imu_to_velo: Some(
            "calib_time: 25-May-2012 16:47:16
R: 9.999976e-01 7.553071e-04 -2.035826e-03 -7.854027e-04 9.998898e-01 -1.482298e-02 2.024406e-03 1.482454e-02 9.998881e-01
T: -8.086759e-01 3.195559e-01 -7.997231e-01
"
            .to_owned(),
        ),
    }
}

#[test]
fn real_kitti_files_are_read() {
    let names = KittiFrameNames::default();
    let cal = read_kitti(&real_kitti_files(), &names).expect("read");
    assert_eq!(cal.cameras.len(), 4);
    let cam00 = &cal.cameras["cam00"];
    assert_eq!((cam00.width, cam00.height), (1392, 512));
    assert_eq!(
        (cam00.fx, cam00.fy, cam00.cx, cam00.cy),
        (984.2439, 980.8141, 690.0, 233.1966)
    );
    assert_eq!(
        cam00.distortion,
        Distortion::PlumbBob {
            k1: -0.3728755,
            k2: 0.2037299,
            p1: 0.002219027,
            p2: 0.001383707,
            k3: -0.07233722
        }
    );
    // x_cam00 = R x_velo + T: a point 10 m ahead of the Velodyne is 10 m along cam00's z.
    let velo = cal
        .graph
        .pose("velodyne", "cam00")
        .expect("velodyne in cam00");
    let p = velo * nalgebra::Point3::new(10.0, 0.0, 0.0);
    assert!((p.z - 9.727).abs() < 1e-3 && p.x.abs() < 0.1, "{p:?}");
    // cam01 is 0.537 m to the right of cam00 (x_cam01 = R_01 x_cam00 + T_01).
    let cam00_in_cam01 = cal.graph.pose("cam00", "cam01").expect("pose");
    assert!(
        (cam00_in_cam01.translation.x + 0.537).abs() < 1e-12,
        "{cam00_in_cam01:?}"
    );
    let r01 = Rotation3::from_matrix_unchecked(Matrix3::new(
        9.993513e-01,
        1.860866e-02,
        -3.083487e-02,
        -1.887662e-02,
        9.997863e-01,
        -8.421873e-03,
        3.067156e-02,
        8.998467e-03,
        9.994890e-01,
    ));
    assert!((cam00_in_cam01.rotation.to_rotation_matrix().matrix() - r01.matrix()).amax() < 1e-6);
    // imu -> velodyne -> cam00.
    let imu = cal.graph.pose("imu", "cam00").expect("imu in cam00");
    assert!(imu.translation.vector.norm() > 0.5);
}

fn kitti_error(files: &KittiCalibFiles) -> String {
    match read_kitti(files, &KittiFrameNames::default()) {
        Err(e @ CalibError::Kitti { .. }) => e.to_string(),
        other => panic!("expected a KITTI error, got {other:?}"),
    }
}

#[test]
fn bad_files_give_the_file_line_and_key() {
    let good = real_kitti_files();
    let edit = |f: &dyn Fn(&mut KittiCalibFiles)| {
        let mut files = good.clone();
        f(&mut files);
        kitti_error(&files)
    };
    let e = edit(&|f| f.cam_to_cam = f.cam_to_cam.replace("K_01: 9.895267e+02 ", "K_01: "));
    assert_eq!(
        e,
        "calib_cam_to_cam.txt line 12 (K_01): expected 9 numbers (3x3 camera matrix, row-major), found 8"
    );
    let e = edit(&|f| f.cam_to_cam = f.cam_to_cam.replace("D_02", "X_02"));
    assert_eq!(
        e,
        "calib_cam_to_cam.txt (D_02): missing; expected 5 numbers (k1 k2 p1 p2 k3)"
    );
    let e = edit(&|f| f.cam_to_cam = f.cam_to_cam.replacen("corner_dist:", "corner_dist", 1));
    assert_eq!(
        e,
        "calib_cam_to_cam.txt line 2: expected `key: values`, found no `:`"
    );
    let e = edit(&|f| f.velo_to_cam = f.velo_to_cam.replace("R: 7.533745e-03", "R: 7.9e-01"));
    assert!(
        e.starts_with("calib_velo_to_cam.txt line 2 (R): not a rotation matrix"),
        "{e}"
    );
    let e = edit(&|f| {
        f.imu_to_velo = f
            .imu_to_velo
            .as_ref()
            .map(|t| t.replace("-8.086759e-01", "-8.O86759e-01"))
    });
    assert_eq!(
        e,
        "calib_imu_to_velo.txt line 3 (T): value 1 `-8.O86759e-01` is not a number"
    );
    let e = edit(&|f| f.cam_to_cam.push_str("K_00: 1 2 3\n"));
    assert!(
        e.starts_with("calib_cam_to_cam.txt line 35 (K_00): key given twice (first on line 4)"),
        "{e}"
    );
    let e = edit(&|f| {
        f.cam_to_cam = f
            .cam_to_cam
            .replace("S_01: 1.392000e+03", "S_01: 1.3925e+03")
    });
    assert!(
        e.starts_with("calib_cam_to_cam.txt line 11 (S_01): expected a whole image size"),
        "{e}"
    );
}

#[test]
fn what_kitti_cannot_express_is_refused() {
    let mut cal = example();
    let names = copernicus_names();
    if let Some(rgb) = cal.cameras.get_mut("rgb_camera_optical") {
        rgb.distortion = Distortion::Equidistant {
            k1: 0.1,
            k2: 0.0,
            k3: 0.0,
            k4: 0.0,
        };
    }
    let e = write_kitti(&cal, &names).expect_err("fisheye").to_string();
    assert!(
        e.contains("`rgb_camera_optical` uses the equidistant"),
        "{e}"
    );
    let mut no_cam00 = example();
    no_cam00.cameras.remove("ir_camera_optical");
    let e = write_kitti(&no_cam00, &names)
        .expect_err("no cam00")
        .to_string();
    assert!(
        e.contains("no camera model for cam00 (`ir_camera_optical`)"),
        "{e}"
    );
    let mut names_without_velodyne = copernicus_names();
    names_without_velodyne.velodyne = "lidar".to_owned();
    let e = write_kitti(&example(), &names_without_velodyne).expect_err("no velodyne");
    assert!(
        matches!(e, CalibError::UnknownFrame { ref frame, .. } if frame == "lidar"),
        "{e}"
    );
    let mut twice = copernicus_names();
    twice.imu = "velodyne".to_owned();
    assert!(matches!(
        write_kitti(&example(), &twice),
        Err(CalibError::KittiNames { .. })
    ));
}

#[test]
fn truncated_files_give_errors_not_panics() {
    let good = real_kitti_files();
    let names = KittiFrameNames::default();
    // Past the last entry the reader needs (T_03), only ignored rectification entries are cut.
    let needed = good.cam_to_cam.find("S_rect_03").expect("S_rect_03");
    for end in 0..good.cam_to_cam.len() {
        let mut files = good.clone();
        files.cam_to_cam.truncate(end);
        let result = read_kitti(&files, &names);
        // A cut inside a number can leave another valid number; a cut at a line start
        // always loses an entry.
        let line_start = end == 0 || good.cam_to_cam.as_bytes()[end - 1] == b'\n';
        if line_start {
            assert_eq!(result.is_err(), end < needed, "cut at {end}");
        }
    }
    for end in 0..good.velo_to_cam.len() {
        let mut files = good.clone();
        files.velo_to_cam.truncate(end);
        let _ = read_kitti(&files, &names);
    }
}
