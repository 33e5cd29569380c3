//! Deterministic synthetic "Copernicus" robot runs with ground truth.
//!
//! A [`Scenario`] is built from a [`SynthConfig`]: a flat textured world (terrain classes laid
//! out as warped Voronoi patches around the IISc off-road area), the Copernicus sensor rig, a
//! smooth route with a varying speed profile, and the schedule of every sensor sample over the
//! run. [`Scenario::render`] turns one [`ScheduledSample`] into its [`SensorData`] (images,
//! point clouds, IMU, GNSS, odometry, static transforms), and [`Scenario::truth`] gathers the
//! ground truth that later stages are checked against.
//!
//! Everything is a pure function of the configuration: the same config gives the same bytes,
//! whatever the thread count or the order samples are rendered in.
#![deny(missing_docs)]

mod config;
mod data;
pub mod geodesy;
pub mod lab;
mod noise;
mod rig;
mod scenario;
mod schedule;
pub mod sensors;
mod time;
pub mod trajectory;
pub mod truth;
mod vibration;
pub mod world;

pub use config::{
    SynthConfig, SynthError, DEFAULT_SEED, MAX_IMAGE_SIDE, MAX_SECONDS, MIN_IMAGE_SIDE,
    REFERENCE_IR_SIZE, REFERENCE_RGB_SIZE,
};
pub use data::{
    CameraInfoData, CloudData, FixData, ImageData, ImuData, LivoxPoint, LivoxScan, OdometryData,
    PointFieldData, SensorData, TransformData, POINT_FIELD_FLOAT32, POINT_FIELD_FLOAT64,
    POINT_FIELD_UINT16, POINT_FIELD_UINT8,
};
pub use rig::{CameraModel, Frame, LivoxSpec, Rig, VelodyneSpec};
pub use scenario::Scenario;
pub use schedule::{LatencyModel, ScheduledSample, SensorId, SensorTiming};
pub use sensors::camera::ClassImage;
pub use trajectory::{Trajectory, VehicleState};
pub use truth::Truth;
pub use vibration::VibrationModel;
pub use world::{TerrainClass, TerrainClassId, World};
pub mod recording;
