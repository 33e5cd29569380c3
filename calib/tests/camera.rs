//! Camera models: hand computations, independent formulas, round trips, domains.

use irispath_calib::{CalibError, CameraModel, Distortion};
use nalgebra::{Point2, Point3, Vector3};

/// KITTI 2011_09_26 cam00 (1392x512), a strongly barrel-distorted real lens.
fn kitti_cam00() -> CameraModel {
    CameraModel::from_ros(
        1392,
        512,
        "plumb_bob",
        &[
            -3.728755e-01,
            2.037299e-01,
            2.219027e-03,
            1.383707e-03,
            -7.233722e-02,
        ],
        &[
            9.842439e+02,
            0.0,
            6.9e+02,
            0.0,
            9.808141e+02,
            2.331966e+02,
            0.0,
            0.0,
            1.0,
        ],
    )
    .expect("kitti cam00")
}

/// The Copernicus RGB camera as the synthetic rig has it (2048x1536, mild distortion).
fn rgb_camera() -> CameraModel {
    CameraModel::from_ros(
        2048,
        1536,
        "plumb_bob",
        &[-0.085, 0.062, 0.0006, -0.0004, -0.011],
        &[1462.4, 0.0, 1031.2, 0.0, 1462.4, 761.9, 0.0, 0.0, 1.0],
    )
    .expect("rgb camera")
}

/// A 1280x1024 fisheye of about 168 degrees diagonal, Kannala-Brandt coefficients of the
/// size a real calibration gives.
fn fisheye() -> CameraModel {
    CameraModel::from_ros(
        1280,
        1024,
        "equidistant",
        &[0.0155, -0.0049, 0.0021, -0.0005],
        &[560.2, 0.0, 639.5, 0.0, 559.8, 511.5, 0.0, 0.0, 1.0],
    )
    .expect("fisheye")
}

/// OpenCV's projectPoints for the 5-coefficient model, written out from its documentation.
fn opencv_plumb_bob(p: [f64; 3], k: [f64; 4], d: [f64; 5]) -> [f64; 2] {
    let [fx, fy, cx, cy] = k;
    let [k1, k2, p1, p2, k3] = d;
    let x1 = p[0] / p[2];
    let y1 = p[1] / p[2];
    let r2 = x1 * x1 + y1 * y1;
    let r4 = r2 * r2;
    let r6 = r4 * r2;
    let cdist = 1.0 + k1 * r2 + k2 * r4 + k3 * r6;
    let a1 = 2.0 * x1 * y1;
    let a2 = r2 + 2.0 * x1 * x1;
    let a3 = r2 + 2.0 * y1 * y1;
    let xd = x1 * cdist + p1 * a1 + p2 * a2;
    let yd = y1 * cdist + p1 * a3 + p2 * a1;
    [xd * fx + cx, yd * fy + cy]
}

/// OpenCV's fisheye::projectPoints (Kannala-Brandt), written out from its documentation.
fn kannala_brandt(p: [f64; 3], k: [f64; 4], d: [f64; 4]) -> [f64; 2] {
    let [fx, fy, cx, cy] = k;
    let a = p[0] / p[2];
    let b = p[1] / p[2];
    let r = (a * a + b * b).sqrt();
    let theta = r.atan();
    let t2 = theta * theta;
    let theta_d =
        theta * (1.0 + d[0] * t2 + d[1] * t2 * t2 + d[2] * t2.powi(3) + d[3] * t2.powi(4));
    let (x, y) = if r == 0.0 {
        (0.0, 0.0)
    } else {
        (theta_d / r * a, theta_d / r * b)
    };
    [fx * x + cx, fy * y + cy]
}

fn assert_px(got: Option<Point2<f64>>, want: [f64; 2], tolerance: f64) {
    let got = got.expect("projects");
    let err = (got.x - want[0]).abs().max((got.y - want[1]).abs());
    assert!(err < tolerance, "got {got:?}, want {want:?}, error {err:e}");
}

#[test]
fn plumb_bob_projection_matches_a_hand_computation() {
    // x = 0.5, r2 = 0.25, radial = 1 + 0.1 * 0.25 = 1.025: u = 320 + 500 * 0.5125.
    let cam = CameraModel::from_ros(
        640,
        480,
        "plumb_bob",
        &[0.1, 0.0, 0.0, 0.0, 0.0],
        &[500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0],
    )
    .expect("camera");
    assert_px(
        cam.project(&Point3::new(1.0, 0.0, 2.0)),
        [576.25, 240.0],
        1e-12,
    );
    // With p1 = 0.01 at x = y = 0.5: r2 = 0.5, radial = 1.05,
    // xd = 0.525 + 2 * 0.01 * 0.25 = 0.53, yd = 0.525 + 0.01 * (0.5 + 0.5) = 0.535.
    let cam = CameraModel::from_ros(
        640,
        480,
        "plumb_bob",
        &[0.1, 0.0, 0.01, 0.0, 0.0],
        &[500.0, 0.0, 320.0, 0.0, 500.0, 240.0, 0.0, 0.0, 1.0],
    )
    .expect("camera");
    assert_px(
        cam.project(&Point3::new(1.0, 1.0, 2.0)),
        [585.0, 507.5],
        1e-12,
    );
}

#[test]
fn equidistant_projection_matches_a_hand_computation() {
    // theta = pi/4, theta_d = pi/4 (1 + 0.1 pi^2/16) = 0.8338454707104168, r = 1.
    let cam = CameraModel::from_ros(
        640,
        480,
        "equidistant",
        &[0.1, 0.0, 0.0, 0.0],
        &[400.0, 0.0, 320.0, 0.0, 400.0, 240.0, 0.0, 0.0, 1.0],
    )
    .expect("camera");
    assert_px(
        cam.project(&Point3::new(1.0, 0.0, 1.0)),
        [653.5381882841667, 240.0],
        1e-9,
    );
}

#[test]
fn plumb_bob_matches_the_opencv_formula() {
    let cam = kitti_cam00();
    let k = [cam.fx, cam.fy, cam.cx, cam.cy];
    let d = [
        -3.728755e-01,
        2.037299e-01,
        2.219027e-03,
        1.383707e-03,
        -7.233722e-02,
    ];
    for p in [
        [0.3, -0.1, 1.0],
        [-2.0, 0.7, 5.0],
        [4.0, 1.5, 7.0],
        [-0.05, -0.3, 0.9],
        [0.0, 0.0, 3.0],
    ] {
        assert_px(
            cam.project(&Point3::from(p)),
            opencv_plumb_bob(p, k, d),
            1e-9,
        );
    }
}

#[test]
fn equidistant_matches_the_kannala_brandt_formula() {
    let cam = fisheye();
    let k = [cam.fx, cam.fy, cam.cx, cam.cy];
    let d = [0.0155, -0.0049, 0.0021, -0.0005];
    for p in [
        [0.3, -0.1, 1.0],
        [-2.0, 0.7, 1.0],
        [4.0, 1.5, 0.5],
        [-0.05, -0.3, 0.9],
        [0.0, 0.0, 3.0],
    ] {
        assert_px(cam.project(&Point3::from(p)), kannala_brandt(p, k, d), 1e-9);
    }
}

/// Max pixel error of unproject then project over a grid covering the image, border included.
fn round_trip_error(cam: &CameraModel, step: usize) -> f64 {
    let (w, h) = (cam.width as usize, cam.height as usize);
    let xs: Vec<f64> = (0..w)
        .step_by(step)
        .chain([w - 1])
        .map(|x| x as f64)
        .collect();
    let ys: Vec<f64> = (0..h)
        .step_by(step)
        .chain([h - 1])
        .map(|y| y as f64)
        .collect();
    let mut worst = 0.0_f64;
    for &y in &ys {
        for &x in &xs {
            // Also the outer edges of the border pixels.
            for (px, py) in [(x, y), (x - 0.49, y - 0.49), (x + 0.49, y + 0.49)] {
                let px = Point2::new(px, py);
                let ray = cam
                    .unproject(&px)
                    .unwrap_or_else(|| panic!("unproject {px:?}"));
                assert!((ray.norm() - 1.0).abs() < 1e-12 && ray.z > 0.0);
                let back = cam
                    .project(&Point3::from(ray.into_inner() * 3.0))
                    .unwrap_or_else(|| panic!("project back {px:?}"));
                worst = worst.max((back - px).norm());
            }
        }
    }
    worst
}

#[test]
fn plumb_bob_round_trip_over_the_whole_image() {
    for cam in [kitti_cam00(), rgb_camera()] {
        let err = round_trip_error(&cam, 3);
        assert!(err < 1e-6, "{}x{}: {err:e}", cam.width, cam.height);
    }
}

#[test]
fn equidistant_round_trip_over_the_whole_image() {
    let err = round_trip_error(&fisheye(), 3);
    assert!(err < 1e-6, "{err:e}");
}

#[test]
fn project_then_unproject_gives_the_ray_back() {
    for cam in [kitti_cam00(), fisheye()] {
        for p in [[0.3, -0.1, 1.0], [-0.5, 0.2, 1.0], [0.01, 0.02, 4.0]] {
            let p = Point3::from(p);
            let px = cam.project(&p).expect("project");
            let ray = cam.unproject(&px).expect("unproject");
            let want = p.coords.normalize();
            assert!((ray.into_inner() - want).norm() < 1e-9, "{p:?}");
        }
    }
}

#[test]
fn points_behind_the_camera_give_none() {
    let behind = [
        Point3::new(0.0, 0.0, -1.0),
        Point3::new(0.5, 0.2, -2.0),
        Point3::new(1.0, 1.0, 0.0),
        Point3::new(f64::NAN, 0.0, 1.0),
    ];
    let pinhole = CameraModel {
        distortion: Distortion::None,
        ..kitti_cam00()
    };
    for cam in [kitti_cam00(), fisheye(), pinhole] {
        for p in &behind {
            assert_eq!(cam.project(p), None, "{p:?}");
            assert_eq!(cam.project_pinhole(p), None, "{p:?}");
        }
    }
}

#[test]
fn points_beyond_the_valid_domain_give_none() {
    // KITTI cam00's radial map stops increasing near r = 1.2 (50 degrees off axis).
    let cam = kitti_cam00();
    assert!(cam.project(&Point3::new(1.0, 0.0, 1.0)).is_some());
    assert_eq!(cam.project(&Point3::new(3.0, 0.0, 1.0)), None);
    // A pixel far outside the image has no ray in the domain.
    assert_eq!(cam.unproject(&Point2::new(-5000.0, 200.0)), None);
    assert_eq!(cam.unproject(&Point2::new(f64::NAN, 200.0)), None);
    // A fisheye whose theta_d turns over before 90 degrees.
    let folded = CameraModel::from_ros(
        640,
        480,
        "equidistant",
        &[-0.3, 0.0, 0.0, 0.0],
        &[300.0, 0.0, 320.0, 0.0, 300.0, 240.0, 0.0, 0.0, 1.0],
    )
    .expect("camera");
    // d theta_d / d theta = 1 - 0.9 theta^2 = 0 at theta = 1.054 (60 degrees).
    assert!(folded.project(&Point3::new(1.0, 0.0, 1.0)).is_some());
    assert_eq!(folded.project(&Point3::new(2.0, 0.0, 1.0)), None);
}

#[test]
fn pinhole_projection_uses_k_only() {
    let cam = kitti_cam00();
    let p = Point3::new(0.4, -0.2, 2.0);
    let px = cam.project_pinhole(&p).expect("in front");
    let h = cam.k() * p.coords;
    assert!((px.x - h.x / h.z).abs() < 1e-12 && (px.y - h.y / h.z).abs() < 1e-12);
    assert!((cam.project(&p).expect("in front") - px).norm() > 1.0);
}

#[test]
fn skew_survives_a_round_trip() {
    let cam = CameraModel::from_ros(
        800,
        600,
        "plumb_bob",
        &[-0.2, 0.05, 0.001, -0.001, 0.0],
        &[700.0, 2.5, 400.0, 0.0, 710.0, 300.0, 0.0, 0.0, 1.0],
    )
    .expect("camera");
    assert_eq!(cam.skew, 2.5);
    assert!(round_trip_error(&cam, 23) < 1e-6);
    assert_eq!(cam.k()[(0, 1)], 2.5);
}

#[test]
fn contains_uses_half_pixel_borders() {
    let cam = rgb_camera();
    assert!(cam.contains(&Point2::new(-0.5, -0.5)));
    assert!(cam.contains(&Point2::new(2047.49, 1535.49)));
    assert!(!cam.contains(&Point2::new(2047.5, 10.0)));
    assert!(!cam.contains(&Point2::new(10.0, 1535.5)));
    assert!(!cam.contains(&Point2::new(-0.5000001, 10.0)));
    assert!(!cam.contains(&Point2::new(f64::NAN, 10.0)));
}

#[test]
fn ros_distortion_spellings() {
    let d4 = CameraModel::from_ros(10, 10, "plumb_bob", &[0.1, 0.2, 0.3, 0.4], &k10()).expect("4");
    assert_eq!(
        d4.ros_distortion(),
        ("plumb_bob", vec![0.1, 0.2, 0.3, 0.4, 0.0])
    );
    let d8 = [0.1, 0.2, 0.3, 0.4, 0.5, 0.0, 0.0, 0.0];
    for model in ["plumb_bob", "rational_polynomial"] {
        let c = CameraModel::from_ros(10, 10, model, &d8, &k10()).expect("8 with zero tail");
        assert_eq!(
            c.ros_distortion(),
            ("plumb_bob", vec![0.1, 0.2, 0.3, 0.4, 0.5])
        );
    }
    let fish = fisheye();
    assert_eq!(
        fish.ros_distortion(),
        ("equidistant", vec![0.0155, -0.0049, 0.0021, -0.0005])
    );
    for model in ["", "none"] {
        let c = CameraModel::from_ros(10, 10, model, &[], &k10()).expect("none");
        assert_eq!(c.distortion, Distortion::None);
        assert_eq!(c.ros_distortion(), ("plumb_bob", vec![0.0; 5]));
    }
}

#[test]
fn bad_camera_info_is_refused_with_a_reason() {
    let err = |model: &str, d: &[f64], k: &[f64; 9]| {
        CameraModel::from_ros(10, 10, model, d, k)
            .expect_err("refused")
            .to_string()
    };
    let e = err(
        "rational_polynomial",
        &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.0, 0.0],
        &k10(),
    );
    assert!(e.contains("k4 k5 k6"), "{e}");
    let e = err("plumb_bob", &[0.1, 0.2, 0.3], &k10());
    assert!(e.contains("found 3 coefficients"), "{e}");
    let e = err("equidistant", &[0.1, 0.2, 0.3, 0.4, 0.5], &k10());
    assert!(e.contains("4 coefficients (k1 k2 k3 k4)"), "{e}");
    let e = err("kannala_brandt", &[], &k10());
    assert!(
        e.contains("unknown distortion model `kannala_brandt`"),
        "{e}"
    );
    let e = err("none", &[0.1], &k10());
    assert!(e.contains("only zero"), "{e}");
    let e = err("plumb_bob", &[], &[0.0; 9]);
    assert!(e.contains("not calibrated"), "{e}");
    let e = err(
        "plumb_bob",
        &[],
        &[10.0, 0.0, 5.0, 0.0, 10.0, 5.0, 0.0, 0.0, 2.0],
    );
    assert!(e.contains("K[8] must be 1"), "{e}");
    assert!(matches!(
        CameraModel::from_ros(0, 10, "plumb_bob", &[], &k10()),
        Err(CalibError::BadIntrinsics { .. })
    ));
}

#[test]
fn unprojected_rays_point_into_the_scene() {
    let cam = fisheye();
    let centre = cam.unproject(&Point2::new(cam.cx, cam.cy)).expect("centre");
    assert!((centre.into_inner() - Vector3::z()).norm() < 1e-15);
}

fn k10() -> [f64; 9] {
    [10.0, 0.0, 5.0, 0.0, 10.0, 5.0, 0.0, 0.0, 1.0]
}
