//! Calibration file formats: the project's YAML, KITTI raw calib files, and what a ROS
//! recording carries (/tf_static and camera_info).

pub mod convert;
pub mod kalibr;
pub mod kitti;
pub mod ros;
pub mod ros_files;
pub mod urdf;
mod value;
pub mod yaml;
