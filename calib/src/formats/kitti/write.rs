//! Writing a [`Calibration`] as the three KITTI raw calibration files.

use std::fmt::Write as _;

use nalgebra::Isometry3;

use super::{camera_suffix, KittiCalibFiles, KittiFrameNames, KITTI_CAMERAS};
use crate::{CalibError, Calibration, CameraModel, Distortion};

/// `calib_time:` value. The calibration carries no date; pykitti skips this line (it is not
/// numeric), so a fixed value keeps the files deterministic.
pub const KITTI_CALIB_TIME: &str = "01-Jan-1970 00:00:00";
/// `corner_dist:` value (KITTI's checkerboard corner spacing; meaningless for a targetless
/// calibration).
pub const KITTI_CORNER_DIST: f64 = 0.0;

/// Writes the three files for the KITTI frames of `cal` named by `names`.
///
/// Every camera gets all the keys pykitti and kitti2bag read (S, K, D, R, T, S_rect, R_rect,
/// P_rect), with `R_rect_xx = I`, `P_rect_xx = K_xx [I | 0]` and the real pose in `R_xx`,
/// `T_xx` (x_cam_xx = R_xx x_cam00 + T_xx). A camera that `cal` has no model for is written
/// as absent: `S_xx = S_rect_xx = 0 0`, cam00's K and D, R = I, T = 0 ([`read_kitti`] skips
/// it). cam00 must have a model and the Velodyne must be linked to it;
/// `calib_imu_to_velo.txt` is written when the IMU frame is in the graph. Numbers are written
/// with `{:e}` (shortest exact form). Fails for an equidistant camera (KITTI's D_xx is
/// plumb_bob) and where a pose cannot be found.
///
/// [`read_kitti`]: super::read_kitti
pub fn write_kitti(
    cal: &Calibration,
    names: &KittiFrameNames,
) -> Result<KittiCalibFiles, CalibError> {
    names.check_distinct()?;
    let cam00_name = &names.cameras[0];
    let cam00 = cal
        .cameras
        .get(cam00_name)
        .ok_or_else(|| CalibError::KittiExport {
            reason: format!(
                "no camera model for cam00 (`{cam00_name}`); known cameras: [{}]",
                cal.cameras.keys().cloned().collect::<Vec<_>>().join(", ")
            ),
        })?;
    let mut cam = header();
    line(&mut cam, "corner_dist", [KITTI_CORNER_DIST]);
    for (i, frame) in names.cameras.iter().enumerate().take(KITTI_CAMERAS) {
        let entry = match cal.cameras.get(frame) {
            Some(model) => {
                let pose = if i == 0 {
                    Isometry3::identity()
                } else {
                    cal.graph.pose(cam00_name, frame)?
                };
                CameraEntry {
                    size: [f64::from(model.width), f64::from(model.height)],
                    model,
                    pose,
                    frame,
                }
            }
            None => CameraEntry {
                size: [0.0, 0.0],
                model: cam00,
                pose: Isometry3::identity(),
                frame,
            },
        };
        write_camera(&mut cam, i, &entry)?;
    }
    let mut velo = header();
    write_pose(&mut velo, &cal.graph.pose(&names.velodyne, cam00_name)?);
    line(&mut velo, "delta_f", [0.0, 0.0]);
    line(&mut velo, "delta_c", [0.0, 0.0]);
    let imu_to_velo = if cal.graph.contains(&names.imu) {
        let mut imu = header();
        write_pose(&mut imu, &cal.graph.pose(&names.imu, &names.velodyne)?);
        Some(imu)
    } else {
        None
    };
    Ok(KittiCalibFiles {
        cam_to_cam: cam,
        velo_to_cam: velo,
        imu_to_velo,
    })
}

/// What one camera's block is written from.
struct CameraEntry<'a> {
    /// Width and height (0 0 for an absent camera).
    size: [f64; 2],
    /// The intrinsics written.
    model: &'a CameraModel,
    /// Pose of cam00 in this camera.
    pose: Isometry3<f64>,
    /// The frame, for messages.
    frame: &'a str,
}

fn write_camera(out: &mut String, i: usize, entry: &CameraEntry<'_>) -> Result<(), CalibError> {
    let xx = camera_suffix(i);
    let model = entry.model;
    let d = match model.distortion {
        Distortion::None => [0.0; 5],
        Distortion::PlumbBob { k1, k2, p1, p2, k3 } => [k1, k2, p1, p2, k3],
        Distortion::Equidistant { .. } => {
            return Err(CalibError::KittiExport {
                reason: format!(
                    "camera `{}` uses the equidistant (fisheye) model, which KITTI's D_{xx} \
                     (plumb_bob k1 k2 p1 p2 k3) cannot express",
                    entry.frame
                ),
            })
        }
    };
    let k = model.k_row_major();
    if k.iter().chain(&d).any(|v| !v.is_finite()) {
        return Err(CalibError::KittiExport {
            reason: format!("camera `{}` has a non-finite intrinsic", entry.frame),
        });
    }
    let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let p_rect = [
        k[0], k[1], k[2], 0.0, k[3], k[4], k[5], 0.0, k[6], k[7], k[8], 0.0,
    ];
    let (r, t) = rotation_translation(&entry.pose);
    line(out, &format!("S_{xx}"), entry.size);
    line(out, &format!("K_{xx}"), k);
    line(out, &format!("D_{xx}"), d);
    line(out, &format!("R_{xx}"), r);
    line(out, &format!("T_{xx}"), t);
    line(out, &format!("S_rect_{xx}"), entry.size);
    line(out, &format!("R_rect_{xx}"), identity);
    line(out, &format!("P_rect_{xx}"), p_rect);
    Ok(())
}

/// The first line of every file.
fn header() -> String {
    format!("calib_time: {KITTI_CALIB_TIME}\n")
}

/// `R:` and `T:` of x_out = R x_in + T for the pose of "in" in "out".
fn write_pose(out: &mut String, pose: &Isometry3<f64>) {
    let (r, t) = rotation_translation(pose);
    line(out, "R", r);
    line(out, "T", t);
}

/// Row-major rotation matrix and translation.
fn rotation_translation(pose: &Isometry3<f64>) -> ([f64; 9], [f64; 3]) {
    let m = pose.rotation.to_rotation_matrix().into_inner();
    let mut r = [0.0; 9];
    for (i, slot) in r.iter_mut().enumerate() {
        *slot = m[(i / 3, i % 3)];
    }
    let t = pose.translation.vector;
    (r, [t.x, t.y, t.z])
}

/// One `key: v v v` line.
fn line(out: &mut String, key: &str, values: impl IntoIterator<Item = f64>) {
    out.push_str(key);
    out.push(':');
    for v in values {
        // Writing to a String cannot fail.
        let _ = write!(out, " {v:e}");
    }
    out.push('\n');
}
