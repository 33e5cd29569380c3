//! `irispath validate kitti-raw|kitti-odometry|nuscenes DIR [--json]`: every problem a reader
//! would trip on (path, record, expected vs found); exit code 4 when there are any.

use crate::exit;
use irispath_validate::{validate_kitti_odometry, validate_kitti_raw, validate_nuscenes, Report};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Layout {
    KittiRaw,
    KittiOdometry,
    Nuscenes,
}

#[derive(clap::Args)]
pub struct Args {
    /// The layout to check.
    #[arg(value_enum)]
    pub layout: Layout,
    /// kitti-raw: the folder holding <date>/; kitti-odometry: the folder holding sequences/ and poses/; nuscenes: the dataroot.
    pub dir: PathBuf,
    /// nuScenes version folder (default: every v1.0-* folder).
    #[arg(long)]
    pub version: Option<String>,
    /// One JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs one validator.
pub fn validate(layout: Layout, dir: &Path, version: Option<&str>) -> Report {
    match layout {
        Layout::KittiRaw => validate_kitti_raw(dir),
        Layout::KittiOdometry => validate_kitti_odometry(dir),
        Layout::Nuscenes => validate_nuscenes(dir, version),
    }
}

pub fn run(a: Args) -> anyhow::Result<u8> {
    let report = validate(a.layout, &a.dir, a.version.as_deref());
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("{report}");
    }
    Ok(if report.ok() {
        exit::SUCCESS
    } else {
        exit::VERIFY_FAILED
    })
}
