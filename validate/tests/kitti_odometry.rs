//! KITTI odometry: a valid layout passes; each mutation is reported at the right path and record.

mod common;

use std::fs;

use common::*;
use irispath_validate::validate_kitti_odometry;

#[test]
fn valid_layout_is_ok() {
    let dir = kitti_odometry();
    assert_ok(&validate_kitti_odometry(dir.path()));
}

#[test]
fn calib_without_tr() {
    let dir = kitti_odometry();
    let rel = format!("{SEQ}/calib.txt");
    let text: String = odometry_calib_text()
        .lines()
        .filter(|l| !l.starts_with("Tr:"))
        .map(|l| format!("{l}\n"))
        .collect();
    write(&dir.path().join(&rel), text);
    assert_problem(&validate_kitti_odometry(dir.path()), &rel, Some("Tr"));
}

#[test]
fn missing_frame_file() {
    let dir = kitti_odometry();
    let rel = format!("{SEQ}/velodyne/000001.bin");
    fs::remove_file(dir.path().join(&rel)).unwrap();
    let report = validate_kitti_odometry(dir.path());
    assert_problem(&report, &rel, None);
    assert_problem(&report, &format!("{SEQ}/velodyne"), None);
}

#[test]
fn pose_count_differs_from_frames() {
    let dir = kitti_odometry();
    write(&dir.path().join("poses/00.txt"), poses_text(FRAMES + 1));
    assert_problem(&validate_kitti_odometry(dir.path()), "poses/00.txt", None);
}

#[test]
fn first_pose_not_identity() {
    let dir = kitti_odometry();
    let text = pose_line(&IDENTITY, [1.0, 0.0, 0.0])
        + &poses_text(FRAMES)[..]
            .lines()
            .skip(1)
            .map(|l| format!("{l}\n"))
            .collect::<String>();
    write(&dir.path().join("poses/00.txt"), text);
    assert_problem(
        &validate_kitti_odometry(dir.path()),
        "poses/00.txt",
        Some("line 1"),
    );
}

#[test]
fn non_orthonormal_pose_in_a_source_file() {
    let dir = kitti_odometry();
    let mut r = IDENTITY;
    r[4] = 0.9;
    let text =
        pose_line(&IDENTITY, [0.0; 3]) + &pose_line(&r, [0.0; 3]) + &pose_line(&IDENTITY, [0.0; 3]);
    write(&dir.path().join("poses/00_fastlio2.txt"), text);
    assert_problem(
        &validate_kitti_odometry(dir.path()),
        "poses/00_fastlio2.txt",
        Some("line 2"),
    );
}

#[test]
fn decreasing_times() {
    let dir = kitti_odometry();
    let rel = format!("{SEQ}/times.txt");
    write(&dir.path().join(&rel), "0.0\n0.2\n0.1\n");
    assert_problem(&validate_kitti_odometry(dir.path()), &rel, Some("line 3"));
}

#[test]
fn image_folder_with_data_subfolder() {
    let dir = kitti_odometry();
    png_rgb8(
        &dir.path().join(format!("{SEQ}/image_2/data/000000.png")),
        WIDTH,
        HEIGHT,
    );
    assert_problem(
        &validate_kitti_odometry(dir.path()),
        &format!("{SEQ}/image_2/data"),
        None,
    );
}

#[test]
fn pose_file_without_sequence() {
    let dir = kitti_odometry();
    write(&dir.path().join("poses/07.txt"), poses_text(FRAMES));
    assert_problem(&validate_kitti_odometry(dir.path()), "poses/07.txt", None);
}

#[test]
fn missing_poses_folder() {
    let dir = kitti_odometry();
    fs::remove_dir_all(dir.path().join("poses")).unwrap();
    assert_problem(&validate_kitti_odometry(dir.path()), "poses", None);
}
