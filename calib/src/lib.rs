//! Calibration of the Copernicus rig and its kin: camera models (pinhole with plumb_bob or
//! equidistant distortion), the extrinsic graph (a tf tree: "pose of frame A in frame B"
//! through any chain of transforms), and the file formats a calibration travels in: the
//! project's YAML ([`read_yaml`], [`write_yaml`]), KITTI raw calib files ([`read_kitti`],
//! [`write_kitti`]), what a ROS recording carries ([`from_ros`]), ROS calibration files,
//! Kalibr camchains and URDF ([`formats::convert`] between any of them), and the bundled
//! reference calibration of the rig ([`reference()`]).
//!
//! Conventions: poses are `Isometry3<f64>`, "pose of child in parent" maps child coordinates
//! to parent coordinates (x_parent = T x_child); camera frames are optical frames (z forward,
//! x right, y down); pixel centres are at integer coordinates.
//!
//! ```
//! use irispath_calib::read_yaml;
//! use nalgebra::Point3;
//!
//! let yaml = "rig: demo
//! transforms:
//!   - {parent: base_link, child: cam, translation: [0.5, 0, 1], rpy_deg: [-90, 0, -90]}
//! cameras:
//!   cam: {width: 640, height: 480, model: none, K: [500, 0, 319.5, 0, 500, 239.5, 0, 0, 1]}
//! ";
//! let cal = read_yaml(yaml)?;
//! let base_in_cam = cal.graph.pose("base_link", "cam")?;
//! // A point 5 m ahead of the camera, at its height, lands in the image centre.
//! let px = cal.cameras["cam"].project(&(base_in_cam * Point3::new(5.5, 0.0, 1.0)));
//! assert!(px.is_some_and(|px| (px.x - 319.5).abs() < 1e-9 && (px.y - 239.5).abs() < 1e-9));
//! # Ok::<(), irispath_calib::CalibError>(())
//! ```
#![deny(missing_docs)]

pub mod calibration;
pub mod camera;
mod error;
pub mod formats;
pub mod graph;
pub mod reference;

pub use calibration::{Calibration, Provenance};
pub use camera::{CameraModel, Distortion};
pub use error::CalibError;
pub use formats::convert::Format;
pub use formats::kitti::{read_kitti, write_kitti, KittiCalibFiles, KittiFrameNames};
pub use formats::ros::from_ros;
pub use formats::yaml::{check_yaml, load_yaml, read_yaml, write_yaml};
pub use graph::{Edge, ExtrinsicGraph};
pub use reference::{reference, reference_for};
