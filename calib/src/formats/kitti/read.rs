//! Reading the three KITTI raw calibration files into a [`Calibration`].

use nalgebra::{Isometry3, Translation3};

use super::lines::KeyValues;
use super::{
    camera_suffix, KittiCalibFiles, KittiFrameNames, CAM_TO_CAM_FILE, IMU_TO_VELO_FILE,
    KITTI_CAMERAS, KITTI_SOURCE, VELO_TO_CAM_FILE,
};
use crate::{CalibError, Calibration, CameraModel, Distortion};

/// How far R_00 / T_00 may be from I / 0 (cam00 is the reference of every R_xx, T_xx).
const CAM00_IDENTITY_TOLERANCE: f64 = 1.0e-6;

/// Reads `calib_cam_to_cam` (S_xx, K_xx, D_xx, R_xx, T_xx of cameras 00..03),
/// `calib_velo_to_cam` (R, T: velodyne -> cam00, unrectified) and `calib_imu_to_velo` (R, T:
/// imu -> velodyne). Frames and camera keys are named by `names`. A camera written with size
/// `S_xx: 0 0` is absent and skipped (cam00 must be present); a D_xx of zeros reads as
/// [`Distortion::None`]. The rectification entries are not read. Errors name the file, the
/// line and the key.
pub fn read_kitti(
    files: &KittiCalibFiles,
    names: &KittiFrameNames,
) -> Result<Calibration, CalibError> {
    names.check_distinct()?;
    let mut cal = Calibration::new(KITTI_SOURCE);
    let cam = KeyValues::parse(CAM_TO_CAM_FILE, &files.cam_to_cam)?;
    let cam00 = &names.cameras[0];
    for (i, frame) in names.cameras.iter().enumerate().take(KITTI_CAMERAS) {
        let Some(camera) = read_camera(&cam, i)? else {
            continue;
        };
        let xx = camera_suffix(i);
        let (r_key, t_key) = (format!("R_{xx}"), format!("T_{xx}"));
        // x_cam_xx = R_xx x_cam00 + T_xx: the pose of cam00 in cam xx.
        let cam00_in_cam = pose(&cam, &r_key, &t_key)?;
        if i == 0 {
            let off = cam00_in_cam
                .translation
                .vector
                .amax()
                .max(cam00_in_cam.rotation.angle());
            if off > CAM00_IDENTITY_TOLERANCE {
                return Err(cam.error(
                    &r_key,
                    "R_00 / T_00 must be the identity (cam00 is the reference camera)",
                ));
            }
        } else {
            cal.graph.try_insert(cam00, frame, cam00_in_cam.inverse())?;
        }
        cal.cameras.insert(frame.clone(), camera);
    }
    let velo = KeyValues::parse(VELO_TO_CAM_FILE, &files.velo_to_cam)?;
    cal.graph
        .try_insert(cam00, &names.velodyne, pose(&velo, "R", "T")?)?;
    if let Some(text) = &files.imu_to_velo {
        let imu = KeyValues::parse(IMU_TO_VELO_FILE, text)?;
        cal.graph
            .try_insert(&names.velodyne, &names.imu, pose(&imu, "R", "T")?)?;
    }
    Ok(cal)
}

/// The camera model of camera `i`, or None when its size is 0 0 (absent).
fn read_camera(cam: &KeyValues<'_>, i: usize) -> Result<Option<CameraModel>, CalibError> {
    let xx = camera_suffix(i);
    let s_key = format!("S_{xx}");
    let s = cam.numbers::<2>(&s_key, "width height")?;
    if s == [0.0, 0.0] {
        if i == 0 {
            return Err(cam.error(&s_key, "cam00 is the reference camera and cannot be absent"));
        }
        return Ok(None);
    }
    let size =
        |v: f64| (v.fract() == 0.0 && v >= 1.0 && v <= f64::from(u32::MAX)).then_some(v as u32);
    let (Some(width), Some(height)) = (size(s[0]), size(s[1])) else {
        return Err(cam.error(
            &s_key,
            format!(
                "expected a whole image size (or 0 0 for an absent camera), found {} {}",
                s[0], s[1]
            ),
        ));
    };
    let k_key = format!("K_{xx}");
    let k = cam.numbers::<9>(&k_key, "3x3 camera matrix, row-major")?;
    let d_key = format!("D_{xx}");
    let d = cam.numbers::<5>(&d_key, "k1 k2 p1 p2 k3")?;
    let distortion = if d.iter().all(|&v| v == 0.0) {
        Distortion::None
    } else {
        Distortion::PlumbBob {
            k1: d[0],
            k2: d[1],
            p1: d[2],
            p2: d[3],
            k3: d[4],
        }
    };
    CameraModel::from_k(width, height, &k, distortion)
        .map(Some)
        .map_err(|e| cam.error(&k_key, e.to_string()))
}

/// The rigid transform x_out = R x_in + T of keys `r_key`, `t_key`.
fn pose(file: &KeyValues<'_>, r_key: &str, t_key: &str) -> Result<Isometry3<f64>, CalibError> {
    let rotation = file.rotation(r_key)?;
    let t = file.numbers::<3>(t_key, "translation, metres")?;
    Ok(Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        rotation,
    ))
}
