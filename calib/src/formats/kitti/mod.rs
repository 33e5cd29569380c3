//! KITTI raw calibration files: `calib_cam_to_cam.txt`, `calib_velo_to_cam.txt` and
//! `calib_imu_to_velo.txt` (layout in `shared/SPEC-LAYOUTS.md`).
//!
//! Each line is `key: v v v`, matrices row-major. Conventions:
//! - `R_xx`, `T_xx` (cam_to_cam): x_cam_xx = R_xx x_cam00 + T_xx (unrectified cameras).
//! - `R`, `T` (velo_to_cam): x_cam00 = R x_velodyne + T.
//! - `R`, `T` (imu_to_velo): x_velodyne = R x_imu + T.
//!
//! Our cameras are no rectified stereo pair, so the writer sets `R_rect_xx = I` and
//! `P_rect_xx = K_xx [I | 0]` and puts each camera's real pose in `R_xx` / `T_xx`. The reader
//! reads the unrectified model (`S_xx`, `K_xx`, `D_xx`, `R_xx`, `T_xx`) and ignores the
//! rectification entries.

mod lines;
mod read;
mod write;

pub use read::read_kitti;
pub use write::{write_kitti, KITTI_CALIB_TIME, KITTI_CORNER_DIST};

/// File name of the camera intrinsics and camera-to-camera poses.
pub const CAM_TO_CAM_FILE: &str = "calib_cam_to_cam.txt";
/// File name of the Velodyne-to-cam00 pose.
pub const VELO_TO_CAM_FILE: &str = "calib_velo_to_cam.txt";
/// File name of the IMU-to-Velodyne pose.
pub const IMU_TO_VELO_FILE: &str = "calib_imu_to_velo.txt";
/// `Calibration::source` of a calibration read from KITTI files.
pub const KITTI_SOURCE: &str = "KITTI calib files";
/// Number of cameras a KITTI calib_cam_to_cam file describes.
pub const KITTI_CAMERAS: usize = 4;

/// The contents of the three KITTI calibration files.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KittiCalibFiles {
    /// `calib_cam_to_cam.txt`.
    pub cam_to_cam: String,
    /// `calib_velo_to_cam.txt`.
    pub velo_to_cam: String,
    /// `calib_imu_to_velo.txt`, where there is an IMU.
    pub imu_to_velo: Option<String>,
}

/// Our frame names for the KITTI sensors.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KittiFrameNames {
    /// Optical frames of cameras 00..03.
    pub cameras: [String; KITTI_CAMERAS],
    /// The Velodyne frame.
    pub velodyne: String,
    /// The IMU (OXTS) frame.
    pub imu: String,
}

impl Default for KittiFrameNames {
    /// `cam00`..`cam03`, `velodyne`, `imu`.
    fn default() -> Self {
        KittiFrameNames {
            cameras: ["cam00", "cam01", "cam02", "cam03"].map(str::to_owned),
            velodyne: "velodyne".to_owned(),
            imu: "imu".to_owned(),
        }
    }
}

impl KittiFrameNames {
    /// Refuses a name used twice (the files would join a frame to itself).
    pub(crate) fn check_distinct(&self) -> Result<(), crate::CalibError> {
        let mut all: Vec<&str> = self.cameras.iter().map(String::as_str).collect();
        all.push(&self.velodyne);
        all.push(&self.imu);
        for (i, a) in all.iter().enumerate() {
            if all[..i].contains(a) {
                return Err(crate::CalibError::KittiNames {
                    reason: format!("frame name `{a}` is given to two KITTI sensors"),
                });
            }
        }
        Ok(())
    }
}

/// The two-digit camera suffix of KITTI keys (`00`..`03`).
pub(crate) fn camera_suffix(i: usize) -> String {
    format!("{i:02}")
}
