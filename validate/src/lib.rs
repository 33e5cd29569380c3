//! Validators for the dataset layouts irispath writes: KITTI raw, KITTI odometry and nuScenes v1.0.
//!
//! The checks are written from the format descriptions (`shared/SPEC-LAYOUTS.md`: what pykitti
//! 0.3.1, kitti2bag and nuscenes-devkit 1.2.0 rely on) plus irispath's own conventions, never from
//! the writers, so a writer's mistake cannot hide in its check. They share nothing with the
//! writers beyond basic decoding (PNG and JPEG through `image`, JSON through `serde_json`).
//!
//! Every validator walks the whole layout, collects every problem (at most
//! [`MAX_PROBLEMS_PER_CHECK`] per kind of check, then one "… and N more"), and returns a
//! [`Report`] whose problems are sorted and deduplicated. Nothing in the directory (missing files,
//! garbage bytes, huge files) makes it panic; point files are read in bounded chunks and images
//! are decoded one at a time under a memory limit.
#![deny(missing_docs)]

mod contents;
mod dates;
mod error;
mod frames;
mod geometry;
mod image_stream;
mod images;
mod kitti_odometry;
mod kitti_raw;
mod kitti_text;
mod nuscenes;
mod points;
mod problem;
pub mod release;
mod report;
mod text;
mod tree;

pub use kitti_odometry::validate_kitti_odometry;
pub use kitti_raw::validate_kitti_raw;
pub use nuscenes::validate_nuscenes;
pub use problem::{Problem, MAX_PROBLEMS_PER_CHECK};
pub use report::Report;

/// `Report::layout` of [`validate_kitti_raw`].
pub const LAYOUT_KITTI_RAW: &str = "kitti-raw";
/// `Report::layout` of [`validate_kitti_odometry`].
pub const LAYOUT_KITTI_ODOMETRY: &str = "kitti-odometry";
/// `Report::layout` of [`validate_nuscenes`].
pub const LAYOUT_NUSCENES: &str = "nuscenes";
