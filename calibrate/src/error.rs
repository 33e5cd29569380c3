//! Why a calibration could not be made.

use std::path::PathBuf;

/// A failure of the calibration stage.
#[derive(Debug, thiserror::Error)]
pub enum CalibrateError {
    /// A `--pair` that is not `CAMERA:LIDAR` with known roles.
    #[error("pair `{given}`: expected CAMERA:LIDAR with CAMERA one of rgb, ir and LIDAR one of mid360, hap, velodyne")]
    BadPair {
        /// What was given.
        given: String,
    },
    /// A `--segment` that is not `START..END` in seconds from the run start.
    #[error("segment `{given}`: expected START..END, seconds from the run start, START < END")]
    BadSegment {
        /// What was given.
        given: String,
    },
    /// A role the pairs need has no topic in the run.
    #[error("{run}: no {role} topic (give it in [topics] as {role} = \"/topic\")")]
    MissingTopic {
        /// The run manifest.
        run: PathBuf,
        /// The role.
        role: &'static str,
    },
    /// The run's calibration lacks a frame or camera the pairs need.
    #[error("{run}: the calibration ({source_name}) has {what}")]
    MissingCalibration {
        /// The run manifest.
        run: PathBuf,
        /// Where the calibration came from.
        source_name: String,
        /// What is missing.
        what: String,
    },
    /// No still segment with enough frames and scans.
    #[error("{run}: {what}")]
    NotStill {
        /// The run manifest.
        run: PathBuf,
        /// What was found.
        what: String,
    },
    /// A message could not be read.
    #[error("{topic}: {place}: {message}")]
    Message {
        /// Its topic.
        topic: String,
        /// Where it is.
        place: String,
        /// What is wrong.
        message: String,
    },
    /// Too little structure in view to calibrate a pair.
    #[error("{camera}:{lidar}: {what}")]
    Degenerate {
        /// Camera role.
        camera: &'static str,
        /// LiDAR role.
        lidar: &'static str,
        /// What is missing.
        what: String,
    },
    /// The run could not be opened or its calibration loaded.
    #[error(transparent)]
    Run(#[from] irispath_converters::RunError),
    /// The run's calibration could not be loaded.
    #[error(transparent)]
    RunCalibration(#[from] irispath_converters::run::CalibrationError),
    /// A calibration graph operation failed.
    #[error(transparent)]
    Calib(#[from] irispath_calib::CalibError),
    /// Writing an output failed.
    #[error("{path}: {message}")]
    Write {
        /// The file.
        path: PathBuf,
        /// What happened.
        message: String,
    },
}
