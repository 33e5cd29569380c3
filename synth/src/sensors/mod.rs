//! Sensor models: each turns the world, the rig and the route into one stream's samples.

pub mod camera;
pub mod gnss;
pub mod imu;
pub(crate) mod lidar;
pub(crate) mod livox;
pub mod odometry;

pub use camera::{
    IR_COUNTS_AT_REFERENCE, IR_COUNTS_PER_K, IR_NOISE_COUNTS, IR_REFERENCE_C, SKY_CLASS,
};
pub use gnss::GnssNoise;
pub use imu::{ImuNoise, GRAVITY};
pub use lidar::VELODYNE_POINT_STEP;
pub use livox::HAP_POINT_STEP;
pub use odometry::{OdometryNoise, OdometryNoiseSet};
