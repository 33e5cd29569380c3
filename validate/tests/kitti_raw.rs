//! KITTI raw: a valid layout passes; each mutation is reported at the right path and record.

mod common;

use std::fs;

use common::*;
use irispath_validate::validate_kitti_raw;

fn frame(stream: &str, i: usize, ext: &str) -> String {
    format!("{DRIVE}/{stream}/data/{i:010}.{ext}")
}

#[test]
fn valid_layout_is_ok() {
    let dir = kitti_raw();
    let report = validate_kitti_raw(dir.path());
    assert_ok(&report);
    assert!(report.files_checked > 20);
    assert!(serde_json::to_string(&report)
        .unwrap()
        .contains("\"layout\":\"kitti-raw\""));
}

#[test]
fn deleted_frame_file() {
    let dir = kitti_raw();
    let rel = frame("image_02", 1, "png");
    fs::remove_file(dir.path().join(&rel)).unwrap();
    assert_problem(&validate_kitti_raw(dir.path()), &rel, None);
}

#[test]
fn bin_size_not_a_multiple_of_16() {
    let dir = kitti_raw();
    let rel = frame("velodyne_points", 2, "bin");
    write(&dir.path().join(&rel), &points(5, 4)[..70]);
    assert_problem(&validate_kitti_raw(dir.path()), &rel, None);
}

#[test]
fn nan_in_bin() {
    let dir = kitti_raw();
    let rel = frame("mid360_points", 0, "bin");
    let mut values: Vec<f32> = points(4, 4)
        .chunks(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    values[5] = f32::NAN;
    write(&dir.path().join(&rel), floats(&values));
    assert_problem(&validate_kitti_raw(dir.path()), &rel, Some("point 1"));
}

#[test]
fn reflectance_out_of_range() {
    let dir = kitti_raw();
    let rel = frame("velodyne_points", 0, "bin");
    write(
        &dir.path().join(&rel),
        floats(&[1.0, 2.0, 3.0, 0.5, 1.0, 2.0, 3.0, 255.0]),
    );
    assert_problem(&validate_kitti_raw(dir.path()), &rel, Some("point 1"));
}

#[test]
fn timestamp_with_8_fractional_digits() {
    let dir = kitti_raw();
    let rel = format!("{DRIVE}/velodyne_points/timestamps.txt");
    let text = kitti_timestamps(FRAMES, 100).replacen("01.100000000", "01.10000000", 1);
    write(&dir.path().join(&rel), text);
    assert_problem(&validate_kitti_raw(dir.path()), &rel, Some("line 2"));
}

#[test]
fn timestamps_without_final_newline() {
    let dir = kitti_raw();
    let rel = format!("{DRIVE}/oxts/timestamps.txt");
    write(
        &dir.path().join(&rel),
        kitti_timestamps(FRAMES, 100).trim_end(),
    );
    assert_problem(&validate_kitti_raw(dir.path()), &rel, Some("line 3"));
}

#[test]
fn blank_line_in_calib() {
    let dir = kitti_raw();
    let rel = format!("{DATE}/calib_cam_to_cam.txt");
    write(
        &dir.path().join(&rel),
        cam_to_cam_text().replacen('\n', "\n\n", 1),
    );
    assert_problem(&validate_kitti_raw(dir.path()), &rel, Some("line 2"));
}

#[test]
fn missing_calib_key() {
    let dir = kitti_raw();
    let rel = format!("{DATE}/calib_cam_to_cam.txt");
    let text: String = cam_to_cam_text()
        .lines()
        .filter(|l| !l.starts_with("R_rect_03"))
        .map(|l| format!("{l}\n"))
        .collect();
    write(&dir.path().join(&rel), text);
    assert_problem(&validate_kitti_raw(dir.path()), &rel, Some("R_rect_03"));
}

#[test]
fn non_orthonormal_rotation() {
    let dir = kitti_raw();
    let rel = format!("{DATE}/calib_velo_to_cam.txt");
    let mut r = VELO_TO_CAM;
    r[6] = 1.1;
    write(&dir.path().join(&rel), rigid_text(&r, [0.0, 0.0, 0.0]));
    assert_problem(&validate_kitti_raw(dir.path()), &rel, Some("R"));
}

#[test]
fn p_rect_not_k_for_a_present_camera() {
    let dir = kitti_raw();
    let rel = format!("{DATE}/calib_cam_to_cam.txt");
    let text: String = cam_to_cam_text()
        .lines()
        .map(|l| {
            if l.starts_with("P_rect_02") {
                "P_rect_02: 6 0 4 -0.3 0 4.5 3 0 0 0 1 0\n".to_string()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    write(&dir.path().join(&rel), text);
    let report = validate_kitti_raw(dir.path());
    assert_problem(&report, &rel, Some("P_rect_02"));
    // image_03 is absent: its P_rect is not compared with K.
    assert!(!has_problem(&report, &rel, Some("P_rect_03")));
}

#[test]
fn wrong_png_bit_depth() {
    let dir = kitti_raw();
    let rel = frame("image_00", 1, "png");
    png_gray8(&dir.path().join(&rel), WIDTH, HEIGHT);
    assert_problem(&validate_kitti_raw(dir.path()), &rel, None);
}

#[test]
fn different_image_sizes_within_a_stream() {
    let dir = kitti_raw();
    let rel = frame("image_02", 2, "png");
    png_rgb8(&dir.path().join(&rel), WIDTH + 1, HEIGHT);
    assert_problem(&validate_kitti_raw(dir.path()), &rel, None);
}

#[test]
fn undecodable_png() {
    let dir = kitti_raw();
    let rel = frame("image_02", 0, "png");
    let bytes = fs::read(dir.path().join(&rel)).unwrap();
    write(&dir.path().join(&rel), &bytes[..bytes.len() / 2]);
    assert_problem(&validate_kitti_raw(dir.path()), &rel, None);
}

#[test]
fn frame_count_mismatch_between_streams() {
    let dir = kitti_raw();
    let drive = dir.path().join(DRIVE);
    write(
        &drive.join("mid360_points/timestamps.txt"),
        kitti_timestamps(FRAMES - 1, 100),
    );
    fs::remove_file(
        drive.join(
            frame("mid360_points", FRAMES - 1, "bin").trim_start_matches(&format!("{DRIVE}/")),
        ),
    )
    .unwrap();
    let report = validate_kitti_raw(dir.path());
    assert_problem(&report, &format!("{DRIVE}/mid360_points"), None);
    assert!(!has_problem(&report, &format!("{DRIVE}/image_02"), None));
}

#[test]
fn oxts_line_with_29_values() {
    let dir = kitti_raw();
    let rel = frame("oxts", 1, "txt");
    let line = oxts_line();
    let shorter = line.trim_end().rsplit_once(' ').unwrap().0.to_string() + "\n";
    write(&dir.path().join(&rel), shorter);
    assert_problem(&validate_kitti_raw(dir.path()), &rel, Some("line 1"));
}

#[test]
fn oxts_latitude_out_of_range() {
    let dir = kitti_raw();
    let rel = frame("oxts", 0, "txt");
    write(
        &dir.path().join(&rel),
        oxts_line().replacen("13.018167", "113.0", 1),
    );
    assert_problem(&validate_kitti_raw(dir.path()), &rel, Some("value 1 (lat)"));
}

#[test]
fn extra_frame_beyond_timestamps() {
    let dir = kitti_raw();
    let rel = frame("velodyne_points", FRAMES, "bin");
    write(&dir.path().join(&rel), points(5, 4));
    assert_problem(&validate_kitti_raw(dir.path()), &rel, None);
}

#[test]
fn scan_timestamps_count_mismatch() {
    let dir = kitti_raw();
    let rel = format!("{DRIVE}/velodyne_points/timestamps_end.txt");
    write(&dir.path().join(&rel), kitti_timestamps(FRAMES + 1, 150));
    assert_problem(&validate_kitti_raw(dir.path()), &rel, None);
}

#[test]
fn missing_oxts_stream() {
    let dir = kitti_raw();
    fs::remove_dir_all(dir.path().join(DRIVE).join("oxts")).unwrap();
    assert_problem(
        &validate_kitti_raw(dir.path()),
        &format!("{DRIVE}/oxts"),
        None,
    );
}
