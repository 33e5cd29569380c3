//! A calibration from /tf_static and camera_info.

mod common;

use common::pose;
use irispath_calib::calibration::poses_close;
use irispath_calib::formats::ros::{to_ros, CameraInfoFields, TransformFields};
use irispath_calib::{from_ros, read_yaml, CalibError, Distortion};
use nalgebra::{Point3, Vector3};

fn tf_tree() -> Vec<TransformFields> {
    let optical = [-90.0, 0.0, -90.0];
    vec![
        (
            "base_link".into(),
            "ir_camera_link".into(),
            pose([0.45, -0.18, 0.7], [0.0, 12.0, 0.0]),
        ),
        (
            "ir_camera_link".into(),
            "ir_camera_optical".into(),
            pose([0.0; 3], optical),
        ),
        // ROS1 style leading slashes are dropped.
        (
            "/base_link".into(),
            "/rgb_camera_link".into(),
            pose([0.52, 0.18, 0.57], [0.0, 28.0, 0.0]),
        ),
        (
            "rgb_camera_link".into(),
            "rgb_camera_optical".into(),
            pose([0.0; 3], optical),
        ),
        (
            "base_link".into(),
            "velodyne".into(),
            pose([0.0, 0.0, 1.1], [0.0; 3]),
        ),
    ]
}

fn camera_infos() -> Vec<CameraInfoFields> {
    vec![
        (
            "ir_camera_optical".into(),
            640,
            512,
            "plumb_bob".into(),
            vec![-0.12, 0.09, -0.0008, 0.0005, -0.02],
            [686.3, 0.0, 321.3, 0.0, 686.3, 253.4, 0.0, 0.0, 1.0],
        ),
        (
            "rgb_camera_optical".into(),
            2048,
            1536,
            "plumb_bob".into(),
            vec![-0.085, 0.062, 0.0006, -0.0004, -0.011],
            [1462.4, 0.0, 1031.2, 0.0, 1462.4, 761.9, 0.0, 0.0, 1.0],
        ),
    ]
}

#[test]
fn tf_tree_and_camera_infos_give_the_pose_between_the_cameras() {
    let cal = from_ros(&tf_tree(), &camera_infos()).expect("calibration");
    assert_eq!(cal.cameras.len(), 2);
    let rgb_in_ir = cal
        .graph
        .pose("rgb_camera_optical", "ir_camera_optical")
        .expect("rgb in ir");
    // The RGB camera is pitched 16 degrees further down than the IR camera: about the IR
    // optical x axis (right), its optical axis turns towards +y (down).
    let axis = rgb_in_ir.rotation * Vector3::z();
    let down = 16f64.to_radians();
    assert!(
        (axis - Vector3::new(0.0, down.sin(), down.cos())).norm() < 1e-12,
        "{axis:?}"
    );
    // The RGB camera origin seen from the IR camera: base_link offset (0.07, 0.36, -0.13)
    // rotated into the IR optical frame.
    let ir_in_base =
        pose([0.45, -0.18, 0.7], [0.0, 12.0, 0.0]) * pose([0.0; 3], [-90.0, 0.0, -90.0]);
    let want = ir_in_base.inverse_transform_vector(&Vector3::new(0.07, 0.36, -0.13));
    assert!((rgb_in_ir.translation.vector - want).norm() < 1e-12);
    // The same as the example manifest, which describes the same rig.
    let manifest =
        read_yaml(include_str!("../../manifests/example-calibration.yaml")).expect("manifest");
    let from_manifest = manifest
        .graph
        .pose("rgb_camera_optical", "ir_camera_optical")
        .expect("pose");
    assert!(poses_close(&rgb_in_ir, &from_manifest, 1e-12));
    assert_eq!(manifest.cameras, cal.cameras);
    // A Velodyne point projects into the IR image through the chain.
    let velo_in_ir = cal
        .graph
        .pose("velodyne", "ir_camera_optical")
        .expect("pose");
    let px = cal.cameras["ir_camera_optical"]
        .project(&(velo_in_ir * Point3::new(8.0, 0.0, -1.3)))
        .expect("in front");
    assert!(cal.cameras["ir_camera_optical"].contains(&px), "{px:?}");
}

#[test]
fn repeated_camera_info_must_agree() {
    let mut infos = camera_infos();
    infos.push(infos[0].clone());
    assert!(from_ros(&tf_tree(), &infos).is_ok());
    infos[2].1 = 320;
    assert_eq!(
        from_ros(&tf_tree(), &infos).expect_err("conflict"),
        CalibError::ConflictingCameraInfo {
            frame: "ir_camera_optical".into()
        }
    );
}

#[test]
fn a_bad_camera_info_names_its_frame() {
    let mut infos = camera_infos();
    infos[1].3 = "fisheye".into();
    let e = from_ros(&tf_tree(), &infos)
        .expect_err("bad model")
        .to_string();
    assert!(
        e.starts_with(
            "camera_info of frame `rgb_camera_optical`: unknown distortion model `fisheye`"
        ),
        "{e}"
    );
}

#[test]
fn to_ros_gives_back_what_from_ros_took() {
    let cal = from_ros(&tf_tree(), &camera_infos()).expect("calibration");
    let (transforms, infos) = to_ros(&cal);
    let again = from_ros(&transforms, &infos).expect("again");
    assert!(again.approx_eq(&cal, 0.0));
    assert!(matches!(
        again.cameras["ir_camera_optical"].distortion,
        Distortion::PlumbBob { .. }
    ));
}
