//! The calibration files of both KITTI layouts, from the run's calibration.
//!
//! Raw: calib_cam_to_cam / calib_velo_to_cam / calib_imu_to_velo with cam00 = the image_00
//! camera, cam02 = the image_02 camera (the rig's cameras are no rectified pair: P_rect_xx =
//! K_xx [I|0], R_rect_xx = I, each camera's pose in R_xx / T_xx). Odometry: calib.txt with
//! P0..P3 and Tr, where Pi projects points of the cam0 frame into image i (K_i [R_i0 | t_i0],
//! so the pitch between the cameras is kept) and Tr maps velodyne to cam0.

use irispath_calib::{write_kitti, Calibration, KittiCalibFiles, KittiFrameNames};
use nalgebra::{Isometry3, Matrix3x4};
use std::fmt::Write as _;

/// Frame names for the calib writer: the camera frames of image_00 and image_02 (absent
/// cameras get placeholder names), the LiDAR and the IMU.
pub fn kitti_frame_names(
    cam00: &str,
    cam02: Option<&str>,
    velodyne: &str,
    imu: &str,
) -> KittiFrameNames {
    KittiFrameNames {
        cameras: [
            cam00.to_string(),
            "kitti_cam01_absent".into(),
            cam02.unwrap_or("kitti_cam02_absent").to_string(),
            "kitti_cam03_absent".into(),
        ],
        velodyne: velodyne.to_string(),
        imu: imu.to_string(),
    }
}

/// The three calib files of a raw date folder.
pub fn raw_calib_files(
    cal: &Calibration,
    names: &KittiFrameNames,
) -> Result<KittiCalibFiles, irispath_calib::CalibError> {
    write_kitti(cal, names)
}

fn row(m: &Matrix3x4<f64>) -> String {
    let mut s = String::new();
    for r in 0..3 {
        for c in 0..4 {
            if !s.is_empty() {
                s.push(' ');
            }
            let _ = write!(s, "{:e}", m[(r, c)]);
        }
    }
    s
}

fn projection(
    cal: &Calibration,
    cam: &str,
    cam0: &str,
) -> Result<Matrix3x4<f64>, irispath_calib::CalibError> {
    let k = cal
        .cameras
        .get(cam)
        .map(|c| c.k())
        .unwrap_or_else(nalgebra::Matrix3::identity);
    let t: Isometry3<f64> = cal.graph.pose(cam0, cam)?;
    Ok(k * t.to_homogeneous().fixed_view::<3, 4>(0, 0))
}

/// `calib.txt` of an odometry sequence: P0..P3 (absent cameras: P0) and Tr.
pub fn odometry_calib_txt(
    cal: &Calibration,
    cam0: &str,
    cam2: Option<&str>,
    velodyne: &str,
) -> Result<String, irispath_calib::CalibError> {
    let p0 = projection(cal, cam0, cam0)?;
    let p2 = match cam2 {
        Some(c) => projection(cal, c, cam0)?,
        None => p0,
    };
    let tr = cal
        .graph
        .pose(velodyne, cam0)?
        .to_homogeneous()
        .fixed_view::<3, 4>(0, 0)
        .into_owned();
    Ok(format!(
        "P0: {}\nP1: {}\nP2: {}\nP3: {}\nTr: {}\n",
        row(&p0),
        row(&p0),
        row(&p2),
        row(&p0),
        row(&tr)
    ))
}
