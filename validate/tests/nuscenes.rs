//! nuScenes: a valid dataroot passes; each mutation is reported at the right path and record.

mod common;

use std::fs;

use common::*;
use irispath_validate::validate_nuscenes;
use serde_json::json;

fn sd_table() -> String {
    format!("{VERSION}/sample_data.json")
}

#[test]
fn valid_dataroot_is_ok() {
    let dir = nuscenes();
    let report = validate_nuscenes(dir.path(), None);
    assert_ok(&report);
    assert_ok(&validate_nuscenes(dir.path(), Some(VERSION)));
    assert!(report.records_checked >= 20);
}

#[test]
fn broken_token_reference() {
    let dir = nuscenes();
    edit_table(dir.path(), "sample_data", |r| {
        r[0]["ego_pose_token"] = json!(tok(EGO, 99))
    });
    let report = validate_nuscenes(dir.path(), None);
    assert_problem(&report, &sd_table(), Some("sample_data[0].ego_pose_token"));
    assert_problem(
        &report,
        &format!("{VERSION}/ego_pose.json"),
        Some(&format!("token {}", tok(EGO, 0))),
    );
}

#[test]
fn duplicate_token() {
    let dir = nuscenes();
    edit_table(dir.path(), "ego_pose", |r| {
        r[1]["token"] = json!(tok(EGO, 0))
    });
    let report = validate_nuscenes(dir.path(), None);
    assert_problem(
        &report,
        &format!("{VERSION}/ego_pose.json"),
        Some(&format!("token {}", tok(EGO, 0))),
    );
}

#[test]
fn swapped_next_pointers() {
    let dir = nuscenes();
    edit_table(dir.path(), "sample_data", |r| {
        let a = r[1]["next"].clone();
        r[1]["next"] = r[3]["next"].clone();
        r[3]["next"] = a;
    });
    let report = validate_nuscenes(dir.path(), None);
    assert_problem(&report, &sd_table(), Some("sample_data[1].next"));
    assert_problem(&report, &sd_table(), Some("sample_data[3].next"));
}

#[test]
fn wrong_nbr_samples() {
    let dir = nuscenes();
    edit_table(dir.path(), "scene", |r| {
        r[0]["nbr_samples"] = json!(FRAMES + 1)
    });
    let report = validate_nuscenes(dir.path(), None);
    assert_problem(
        &report,
        &format!("{VERSION}/scene.json"),
        Some("scene[0].nbr_samples"),
    );
}

#[test]
fn sweep_pointing_at_an_earlier_sample() {
    let dir = nuscenes();
    edit_table(dir.path(), "sample_data", |r| {
        r[3]["sample_token"] = json!(tok(SAMPLE, 1))
    });
    assert_problem(
        &validate_nuscenes(dir.path(), None),
        &sd_table(),
        Some("sample_data[3].sample_token"),
    );
}

#[test]
fn sample_missing_a_key_frame() {
    let dir = nuscenes();
    edit_table(dir.path(), "sample_data", |r| {
        r[6]["sample_token"] = json!(tok(SAMPLE, 0))
    });
    let report = validate_nuscenes(dir.path(), None);
    let sample = format!("{VERSION}/sample.json");
    assert_problem(&report, &sample, Some(&format!("token {}", tok(SAMPLE, 1))));
    assert_problem(&report, &sample, Some(&format!("token {}", tok(SAMPLE, 0))));
}

#[test]
fn missing_table() {
    let dir = nuscenes();
    fs::remove_file(table_path(dir.path(), "visibility")).unwrap();
    assert_problem(
        &validate_nuscenes(dir.path(), None),
        &format!("{VERSION}/visibility.json"),
        None,
    );
}

#[test]
fn table_that_is_not_a_list() {
    let dir = nuscenes();
    write(&table_path(dir.path(), "attribute"), "{\"token\": 1}");
    assert_problem(
        &validate_nuscenes(dir.path(), None),
        &format!("{VERSION}/attribute.json"),
        None,
    );
}

#[test]
fn empty_map_table() {
    let dir = nuscenes();
    write_table(dir.path(), "map", &[]);
    let report = validate_nuscenes(dir.path(), None);
    assert_problem(&report, &format!("{VERSION}/map.json"), None);
    assert_problem(
        &report,
        &format!("{VERSION}/log.json"),
        Some(&format!("token {}", tok(LOG, 0))),
    );
}

#[test]
fn missing_file() {
    let dir = nuscenes();
    let filename = sd_filename(dir.path(), 6);
    fs::remove_file(dir.path().join(&filename)).unwrap();
    assert_problem(
        &validate_nuscenes(dir.path(), None),
        &filename,
        Some(&format!("sample_data token {}", tok(SD, 6))),
    );
}

#[test]
fn non_unit_quaternion() {
    let dir = nuscenes();
    edit_table(dir.path(), "ego_pose", |r| {
        r[0]["rotation"] = json!([1.0, 0.1, 0.0, 0.0])
    });
    assert_problem(
        &validate_nuscenes(dir.path(), None),
        &format!("{VERSION}/ego_pose.json"),
        Some("ego_pose[0].rotation"),
    );
}

#[test]
fn translation_written_as_integers() {
    let dir = nuscenes();
    edit_table(dir.path(), "calibrated_sensor", |r| {
        r[0]["translation"] = json!([1, 0, 2])
    });
    let path = format!("{VERSION}/calibrated_sensor.json");
    assert_problem(
        &validate_nuscenes(dir.path(), None),
        &path,
        Some("calibrated_sensor[0].translation"),
    );
}

#[test]
fn lidar_file_of_4_floats_per_point() {
    let dir = nuscenes();
    let filename = sd_filename(dir.path(), 0);
    write(&dir.path().join(&filename), points(3, 4));
    assert_problem(&validate_nuscenes(dir.path(), None), &filename, None);
    // 5 points of 4 floats are 80 bytes, a multiple of 20: the ring column gives it away.
    write(&dir.path().join(&filename), points(5, 4));
    assert_problem(
        &validate_nuscenes(dir.path(), None),
        &filename,
        Some("point 0"),
    );
}

#[test]
fn lidar_file_size_not_a_multiple_of_20() {
    let dir = nuscenes();
    let filename = sd_filename(dir.path(), 1);
    write(&dir.path().join(&filename), &points(5, 5)[..90]);
    assert_problem(&validate_nuscenes(dir.path(), None), &filename, None);
}

#[test]
fn camera_size_differs_from_record() {
    let dir = nuscenes();
    let filename = sd_filename(dir.path(), 5);
    jpeg_rgb8(&dir.path().join(&filename), WIDTH * 2, HEIGHT);
    assert_problem(
        &validate_nuscenes(dir.path(), None),
        &filename,
        Some(&format!("sample_data token {}", tok(SD, 5))),
    );
}

#[test]
fn sweep_stored_under_samples() {
    let dir = nuscenes();
    let old = sd_filename(dir.path(), 1);
    let new = old.replacen("sweeps/", "samples/", 1);
    fs::rename(dir.path().join(&old), dir.path().join(&new)).unwrap();
    edit_table(dir.path(), "sample_data", |r| r[1]["filename"] = json!(new));
    assert_problem(
        &validate_nuscenes(dir.path(), None),
        &sd_table(),
        Some("sample_data[1].filename"),
    );
}

#[test]
fn file_name_of_another_pattern() {
    let dir = nuscenes();
    let old = sd_filename(dir.path(), 0);
    let new = "samples/LIDAR_TOP/frame0.pcd.bin".to_string();
    fs::rename(dir.path().join(&old), dir.path().join(&new)).unwrap();
    edit_table(dir.path(), "sample_data", |r| r[0]["filename"] = json!(new));
    assert_problem(
        &validate_nuscenes(dir.path(), None),
        &sd_table(),
        Some("sample_data[0].filename"),
    );
}

#[test]
fn version_without_split_suffix() {
    let dir = nuscenes();
    fs::rename(dir.path().join(VERSION), dir.path().join("v1.0-irispath")).unwrap();
    assert_problem(&validate_nuscenes(dir.path(), None), "v1.0-irispath", None);
}

#[test]
fn log_metadata_with_unknown_token() {
    let dir = nuscenes();
    write_table(dir.path(), "log_metadata", &[json!({"token": tok(LOG, 5)})]);
    let path = format!("{VERSION}/log_metadata.json");
    assert_problem(
        &validate_nuscenes(dir.path(), None),
        &path,
        Some("log_metadata[0].token"),
    );
}

#[test]
fn camera_without_intrinsic() {
    let dir = nuscenes();
    edit_table(dir.path(), "calibrated_sensor", |r| {
        r[1]["camera_intrinsic"] = json!([])
    });
    let path = format!("{VERSION}/calibrated_sensor.json");
    assert_problem(
        &validate_nuscenes(dir.path(), None),
        &path,
        Some("calibrated_sensor[1].camera_intrinsic"),
    );
}

#[test]
fn bad_modality_and_token_format() {
    let dir = nuscenes();
    edit_table(dir.path(), "sensor", |r| {
        r[0]["modality"] = json!("thermal");
        r[1]["token"] = json!("NOT-A-TOKEN");
    });
    let report = validate_nuscenes(dir.path(), None);
    let path = format!("{VERSION}/sensor.json");
    assert_problem(&report, &path, Some("sensor[0].modality"));
    assert_problem(&report, &path, Some("sensor[1].token"));
}
