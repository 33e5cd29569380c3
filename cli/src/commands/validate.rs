//! `irispath validate kitti-raw|kitti-odometry|nuscenes DIR [--json]`: every problem a reader
//! would trip on (path, record, expected vs found); exit code 4 when there are any.
//!
//! `irispath validate release PATH... [--json] [--junit FILE] [--fast] [--part-only]`: a release
//! (bag folder, `.tar`, `.tar.zst`, or the parts of a split release) against BagIt, Croissant,
//! the tables beside the layouts and the layouts inside; exit 0 valid, 4 problems found, 1 could
//! not run. A part of a split release given alone reports the others missing unless
//! `--part-only` says it is validated on purpose.

use crate::exit;
use anyhow::Context;
use irispath_validate::release::{to_junit, validate_release, ReleaseOptions};
use irispath_validate::{validate_kitti_odometry, validate_kitti_raw, validate_nuscenes, Report};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Layout {
    KittiRaw,
    KittiOdometry,
    Nuscenes,
    /// A dataset release: bag folder, .tar, .tar.zst, or several parts of a split release.
    Release,
}

#[derive(clap::Args)]
pub struct Args {
    /// The layout to check.
    #[arg(value_enum)]
    pub layout: Layout,
    /// kitti-raw: the folder holding <date>/; kitti-odometry: the folder holding sequences/ and poses/; nuscenes: the dataroot; release: the bag folder(s) or archive(s).
    #[arg(required = true, num_args = 1..)]
    pub paths: Vec<PathBuf>,
    /// nuScenes version folder (default: every v1.0-* folder).
    #[arg(long)]
    pub version: Option<String>,
    /// One JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// release: also write a JUnit XML report (one testsuite per part, one testcase per check).
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// release: completeness and sizes only (no checksums, no layouts).
    #[arg(long)]
    pub fast: bool,
    /// release: one part of a split release validated on purpose (the parts not given are a
    /// note, not a problem).
    #[arg(long)]
    pub part_only: bool,
}

/// Runs one layout validator.
pub fn validate(layout: Layout, dir: &Path, version: Option<&str>) -> Report {
    match layout {
        Layout::KittiRaw => validate_kitti_raw(dir),
        Layout::KittiOdometry => validate_kitti_odometry(dir),
        Layout::Nuscenes | Layout::Release => validate_nuscenes(dir, version),
    }
}

pub fn run(a: Args) -> anyhow::Result<u8> {
    if let Layout::Release = a.layout {
        return run_release(&a);
    }
    let [dir] = a.paths.as_slice() else {
        anyhow::bail!("one folder to validate, {} given", a.paths.len());
    };
    let report = validate(a.layout, dir, a.version.as_deref());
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

fn run_release(a: &Args) -> anyhow::Result<u8> {
    let options = ReleaseOptions {
        fast: a.fast,
        part_only: a.part_only,
        ..ReleaseOptions::default()
    };
    let report = validate_release(&a.paths, &options)?;
    if let Some(file) = &a.junit {
        std::fs::write(file, to_junit(&report))
            .with_context(|| format!("cannot write {}", file.display()))?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{report}");
    }
    Ok(if report.valid {
        exit::SUCCESS
    } else {
        exit::VERIFY_FAILED
    })
}
