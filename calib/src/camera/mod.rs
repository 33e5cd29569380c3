//! Camera models: pinhole intrinsics with plumb_bob or equidistant (Kannala-Brandt) lens
//! distortion, projection and unprojection.

mod distortion;
mod equidistant;
mod model;
mod plumb_bob;
mod poly;

pub use distortion::{Distortion, ROS_EQUIDISTANT, ROS_PLUMB_BOB, ROS_RATIONAL_POLYNOMIAL};
pub use model::{CameraModel, UNPROJECT_TOLERANCE};
