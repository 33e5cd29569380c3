//! Empty folders, missing roots and garbage give problems, never a panic.

mod common;

use std::fs;
use std::path::Path;

use common::*;
use irispath_validate::{validate_kitti_odometry, validate_kitti_raw, validate_nuscenes, Report};
use tempfile::TempDir;

fn all(root: &Path) -> [Report; 3] {
    [
        validate_kitti_raw(root),
        validate_kitti_odometry(root),
        validate_nuscenes(root, None),
    ]
}

#[test]
fn empty_directory() {
    let dir = TempDir::new().unwrap();
    for report in all(dir.path()) {
        assert!(!report.ok(), "{report}");
    }
    assert!(!validate_nuscenes(dir.path(), Some("v1.0-mini")).ok());
}

#[test]
fn missing_root() {
    let dir = TempDir::new().unwrap();
    for report in all(&dir.path().join("nothing-here")) {
        assert!(!report.ok(), "{report}");
    }
}

/// Overwrites every file under `root` with deterministic garbage of varied sizes.
fn garble(root: &Path, seed: u64) {
    let mut state = seed;
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            let len = (state % 97) as usize;
            let bytes: Vec<u8> = (0..len)
                .map(|_| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (state >> 33) as u8
                })
                .collect();
            fs::write(&path, bytes).unwrap();
        }
    }
}

#[test]
fn garbage_everywhere() {
    for (seed, build) in [
        (1u64, kitti_raw as fn() -> TempDir),
        (2, kitti_odometry),
        (3, nuscenes),
    ] {
        let dir = build();
        garble(dir.path(), seed);
        for report in all(dir.path()) {
            assert!(!report.ok(), "{report}");
        }
    }
}

#[test]
fn folders_where_files_belong_and_the_reverse() {
    let dir = kitti_raw();
    let stamps = dir.path().join(DRIVE).join("image_00/timestamps.txt");
    fs::remove_file(&stamps).unwrap();
    fs::create_dir(&stamps).unwrap();
    let data = dir.path().join(DRIVE).join("image_02/data");
    fs::remove_dir_all(&data).unwrap();
    fs::write(&data, b"not a folder").unwrap();
    let report = validate_kitti_raw(dir.path());
    assert_problem(&report, &format!("{DRIVE}/image_00/timestamps.txt"), None);
    assert_problem(&report, &format!("{DRIVE}/image_02/data"), None);

    let dir = nuscenes();
    let table = table_path(dir.path(), "sample");
    fs::remove_file(&table).unwrap();
    fs::create_dir(&table).unwrap();
    assert!(!validate_nuscenes(dir.path(), None).ok());
}

#[test]
fn deeply_nested_json_and_non_utf8() {
    let dir = nuscenes();
    write(&table_path(dir.path(), "scene"), "[".repeat(100_000));
    write(&table_path(dir.path(), "log"), [0xff, 0xfe, b'[', b']']);
    let report = validate_nuscenes(dir.path(), None);
    assert_problem(&report, &format!("{VERSION}/scene.json"), None);
    assert_problem(&report, &format!("{VERSION}/log.json"), None);
}

#[test]
fn problems_are_capped_per_check() {
    let dir = kitti_raw();
    // 1500 frames announced, 3 present: 1497 missing files of image_00 alone.
    write(
        &dir.path().join(DRIVE).join("image_00/timestamps.txt"),
        kitti_timestamps(1, 0).repeat(1500),
    );
    let report = validate_kitti_raw(dir.path());
    assert!(
        report
            .problems
            .iter()
            .any(|p| p.found.starts_with("… and ")),
        "{}",
        report.problems.len()
    );
    assert!(report.problems.len() < 1200);
    let mut sorted = report.problems.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted, report.problems);
}
