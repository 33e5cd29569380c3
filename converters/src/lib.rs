//! Runs and the dataset writers: a run is one drive (its recordings, metadata, calibration);
//! it is time-synchronised on a reference sensor and given poses from its odometry sources,
//! and every converter works on runs.

pub mod assemble;
pub mod convert;
pub mod encode;
pub mod kitti;
pub mod labels;
pub mod nuscenes;
pub mod odometry;
pub mod output;
pub mod pairs;
pub mod problem;
pub mod run;
pub mod sync;
pub mod table;

pub use problem::Problem;
pub use run::{Run, RunError};
