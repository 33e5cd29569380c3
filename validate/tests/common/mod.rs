//! Tiny layouts built straight from the format descriptions (no irispath writer), and helpers to
//! break them.
#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};

use image::{GrayImage, ImageBuffer, ImageFormat, Luma, RgbImage};
use irispath_validate::Report;
use serde_json::{json, Value};
use tempfile::TempDir;

pub const FRAMES: usize = 3;
pub const WIDTH: u32 = 8;
pub const HEIGHT: u32 = 6;

pub fn write(path: &Path, bytes: impl AsRef<[u8]>) {
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    fs::write(path, bytes).unwrap();
}

pub fn png_gray16(path: &Path, w: u32, h: u32) {
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    let img: ImageBuffer<Luma<u16>, Vec<u16>> =
        ImageBuffer::from_fn(w, h, |x, y| Luma([(x * 1000 + y) as u16]));
    img.save_with_format(path, ImageFormat::Png).unwrap();
}

pub fn png_gray8(path: &Path, w: u32, h: u32) {
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    GrayImage::from_fn(w, h, |x, _| Luma([if x % 2 == 0 { 255 } else { 0 }]))
        .save_with_format(path, ImageFormat::Png)
        .unwrap();
}

pub fn png_rgb8(path: &Path, w: u32, h: u32) {
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    RgbImage::from_fn(w, h, |x, y| {
        image::Rgb([(x * 20 % 256) as u8, (y * 30 % 256) as u8, 7])
    })
    .save_with_format(path, ImageFormat::Png)
    .unwrap();
}

pub fn jpeg_rgb8(path: &Path, w: u32, h: u32) {
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    RgbImage::from_fn(w, h, |x, y| {
        image::Rgb([(x * 20 % 256) as u8, (y * 30 % 256) as u8, 7])
    })
    .save_with_format(path, ImageFormat::Jpeg)
    .unwrap();
}

pub fn floats(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// `points` rows of `width` floats: x y z, reflectance/intensity 0.25, ring = row index.
pub fn points(rows: usize, width: usize) -> Vec<u8> {
    let mut values = Vec::new();
    for i in 0..rows {
        let row = [1.5 + i as f32, -2.25, 0.5, 0.25, i as f32];
        values.extend_from_slice(&row[..width]);
    }
    floats(&values)
}

pub fn has_problem(report: &Report, path: &str, record: Option<&str>) -> bool {
    report
        .problems
        .iter()
        .any(|p| p.path == path && p.record.as_deref() == record)
}

#[track_caller]
pub fn assert_problem(report: &Report, path: &str, record: Option<&str>) {
    assert!(
        has_problem(report, path, record),
        "no problem at {path} [{record:?}]; report:\n{report}"
    );
}

#[track_caller]
pub fn assert_ok(report: &Report) {
    assert!(report.ok(), "expected no problem; report:\n{report}");
}

// ---------------------------------------------------------------- KITTI raw

pub const DATE: &str = "2024_03_14";
pub const DRIVE: &str = "2024_03_14/2024_03_14_drive_0001_sync";

fn join_numbers(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!("{v:.12e}"))
        .collect::<Vec<_>>()
        .join(" ")
}

pub const IDENTITY: [f64; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
/// velodyne (x fwd, y left, z up) -> camera (x right, y down, z fwd).
pub const VELO_TO_CAM: [f64; 9] = [0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0];

pub fn cam_to_cam_text() -> String {
    let mut text = String::from("calib_time: 14-Mar-2024 09:00:00\ncorner_dist: 9.950000e-02\n");
    for cam in 0..4 {
        let (fx, fy, cx, cy) = (4.0 + cam as f64, 4.5, 4.0, 3.0);
        let k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0];
        let p = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0];
        text += &format!("S_{cam:02}: {}\n", join_numbers(&[8.0, 6.0]));
        text += &format!("K_{cam:02}: {}\n", join_numbers(&k));
        text += &format!(
            "D_{cam:02}: {}\n",
            join_numbers(&[0.01, -0.02, 0.0, 0.0, 0.0])
        );
        text += &format!("R_{cam:02}: {}\n", join_numbers(&IDENTITY));
        text += &format!(
            "T_{cam:02}: {}\n",
            join_numbers(&[0.07 * cam as f64, 0.36, -0.13])
        );
        text += &format!("S_rect_{cam:02}: {}\n", join_numbers(&[8.0, 6.0]));
        text += &format!("R_rect_{cam:02}: {}\n", join_numbers(&IDENTITY));
        text += &format!("P_rect_{cam:02}: {}\n", join_numbers(&p));
    }
    text
}

pub fn rigid_text(r: &[f64; 9], t: [f64; 3]) -> String {
    format!(
        "calib_time: 14-Mar-2024 09:00:00\nR: {}\nT: {}\n",
        join_numbers(r),
        join_numbers(&t)
    )
}

pub fn kitti_timestamps(frames: usize, offset_ms: u64) -> String {
    (0..frames)
        .map(|i| format!("2024-03-14 10:00:{:02}.{:09}\n", i, offset_ms * 1_000_000))
        .collect()
}

pub fn oxts_line() -> String {
    let mut values: Vec<String> = vec!["13.018167".into(), "77.567222".into(), "912.5".into()];
    values.extend((3..25).map(|i| format!("{}.125", i)));
    values.extend(["4", "10", "5", "5", "5"].map(String::from));
    values.join(" ") + "\n"
}

pub fn kitti_raw() -> TempDir {
    let dir = TempDir::new().unwrap();
    let root = dir.path();
    let date = root.join(DATE);
    write(&date.join("calib_cam_to_cam.txt"), cam_to_cam_text());
    write(
        &date.join("calib_velo_to_cam.txt"),
        rigid_text(&VELO_TO_CAM, [0.0, -0.08, -0.27]),
    );
    write(
        &date.join("calib_imu_to_velo.txt"),
        rigid_text(&IDENTITY, [-0.8, 0.3, -0.9]),
    );
    let drive = root.join(DRIVE);
    for i in 0..FRAMES {
        let name = format!("{i:010}");
        png_gray16(
            &drive.join(format!("image_00/data/{name}.png")),
            WIDTH,
            HEIGHT,
        );
        png_rgb8(
            &drive.join(format!("image_02/data/{name}.png")),
            WIDTH,
            HEIGHT,
        );
        write(
            &drive.join(format!("velodyne_points/data/{name}.bin")),
            points(5, 4),
        );
        write(
            &drive.join(format!("mid360_points/data/{name}.bin")),
            points(4, 4),
        );
        write(&drive.join(format!("oxts/data/{name}.txt")), oxts_line());
    }
    for stream in [
        "image_00",
        "image_02",
        "velodyne_points",
        "mid360_points",
        "oxts",
    ] {
        write(
            &drive.join(stream).join("timestamps.txt"),
            kitti_timestamps(FRAMES, 100),
        );
    }
    write(
        &drive.join("velodyne_points/timestamps_start.txt"),
        kitti_timestamps(FRAMES, 50),
    );
    write(
        &drive.join("velodyne_points/timestamps_end.txt"),
        kitti_timestamps(FRAMES, 150),
    );
    write(
        &drive.join("oxts/dataformat.txt"),
        "lat:   latitude of the oxts-unit (deg)\n",
    );
    dir
}

// ---------------------------------------------------------------- KITTI odometry

pub const SEQ: &str = "sequences/00";

pub fn pose_line(r: &[f64; 9], t: [f64; 3]) -> String {
    let v = [
        r[0], r[1], r[2], t[0], r[3], r[4], r[5], t[1], r[6], r[7], r[8], t[2],
    ];
    join_numbers(&v) + "\n"
}

pub fn odometry_calib_text() -> String {
    let p = join_numbers(&[4.0, 0.0, 4.0, 0.0, 0.0, 4.5, 3.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    let tr = pose_line(&VELO_TO_CAM, [0.0, -0.08, -0.27]);
    format!("P0: {p}\nP1: {p}\nP2: {p}\nP3: {p}\nTr: {tr}")
}

pub fn poses_text(frames: usize) -> String {
    (0..frames)
        .map(|i| pose_line(&IDENTITY, [0.0, 0.0, i as f64 * 0.5]))
        .collect()
}

pub fn kitti_odometry() -> TempDir {
    let dir = TempDir::new().unwrap();
    let seq = dir.path().join(SEQ);
    for i in 0..FRAMES {
        png_gray16(&seq.join(format!("image_0/{i:06}.png")), WIDTH, HEIGHT);
        png_rgb8(&seq.join(format!("image_2/{i:06}.png")), WIDTH, HEIGHT);
        write(&seq.join(format!("velodyne/{i:06}.bin")), points(5, 4));
    }
    write(&seq.join("calib.txt"), odometry_calib_text());
    write(
        &seq.join("times.txt"),
        (0..FRAMES)
            .map(|i| format!("{:.6e}\n", i as f64 * 0.1))
            .collect::<String>(),
    );
    write(&dir.path().join("poses/00.txt"), poses_text(FRAMES));
    write(
        &dir.path().join("poses/00_fastlio2.txt"),
        poses_text(FRAMES),
    );
    dir
}

// ---------------------------------------------------------------- nuScenes

pub const VERSION: &str = "v1.0-mini";
pub const LOGFILE: &str = "copernicus-2024-03-14-10-00-00";
pub const T0: i64 = 1_710_410_400_000_000;
pub const SAMPLE_PERIOD_US: i64 = 500_000;

/// A token: kind byte + counter, 32 lowercase hex.
pub fn tok(kind: u8, i: usize) -> String {
    format!("{kind:02x}{i:030x}")
}

pub const LOG: u8 = 1;
pub const MAP: u8 = 2;
pub const SCENE: u8 = 3;
pub const SAMPLE: u8 = 4;
pub const SENSOR: u8 = 5;
pub const CALIB: u8 = 6;
pub const SD: u8 = 7;
pub const EGO: u8 = 8;

pub fn table_path(root: &Path, table: &str) -> PathBuf {
    root.join(VERSION).join(format!("{table}.json"))
}

pub fn read_table(root: &Path, table: &str) -> Vec<Value> {
    serde_json::from_slice(&fs::read(table_path(root, table)).unwrap()).unwrap()
}

pub fn write_table(root: &Path, table: &str, records: &[Value]) {
    write(
        &table_path(root, table),
        serde_json::to_vec_pretty(records).unwrap(),
    );
}

pub fn edit_table(root: &Path, table: &str, edit: impl FnOnce(&mut Vec<Value>)) {
    let mut records = read_table(root, table);
    edit(&mut records);
    write_table(root, table, &records);
}

/// One scene of 3 samples 0.5 s apart. sample_data: indices 0..5 the LIDAR_TOP chain
/// (key, sweep, key, sweep, key), 5..8 the CAM_FRONT key frames.
pub fn nuscenes() -> TempDir {
    let dir = TempDir::new().unwrap();
    let root = dir.path();
    let log = tok(LOG, 0);
    let scene = tok(SCENE, 0);
    let samples: Vec<String> = (0..FRAMES).map(|i| tok(SAMPLE, i)).collect();
    let sample_ts = |i: usize| T0 + i as i64 * SAMPLE_PERIOD_US;
    let link = |list: &[String], i: usize, step: isize| -> String {
        let j = i as isize + step;
        if j < 0 || j as usize >= list.len() {
            String::new()
        } else {
            list[j as usize].clone()
        }
    };
    let sample_records: Vec<Value> = (0..FRAMES)
        .map(|i| {
            json!({"token": samples[i], "timestamp": sample_ts(i), "scene_token": scene,
                        "prev": link(&samples, i, -1), "next": link(&samples, i, 1)})
        })
        .collect();
    let sensors = [("LIDAR_TOP", "lidar"), ("CAM_FRONT", "camera")];
    let sensor_records: Vec<Value> = sensors
        .iter()
        .enumerate()
        .map(|(i, (channel, modality))| json!({"token": tok(SENSOR, i), "channel": channel, "modality": modality}))
        .collect();
    let calib_records = vec![
        json!({"token": tok(CALIB, 0), "sensor_token": tok(SENSOR, 0), "translation": [0.9, 0.0, 1.8],
               "rotation": [1.0, 0.0, 0.0, 0.0], "camera_intrinsic": []}),
        json!({"token": tok(CALIB, 1), "sensor_token": tok(SENSOR, 1), "translation": [1.0, 0.0, 1.5],
               "rotation": [0.5, -0.5, 0.5, -0.5],
               "camera_intrinsic": [[4.0, 0.0, 4.0], [0.0, 4.0, 3.0], [0.0, 0.0, 1.0]]}),
    ];
    // (channel index, key frame, sample index, timestamp)
    let mut frames = Vec::new();
    for i in 0..FRAMES {
        frames.push((0usize, true, i, sample_ts(i)));
        if i + 1 < FRAMES {
            frames.push((0, false, i + 1, sample_ts(i) + SAMPLE_PERIOD_US / 2));
        }
    }
    for i in 0..FRAMES {
        frames.push((1, true, i, sample_ts(i) + 10_000));
    }
    let sd_tokens: Vec<String> = (0..frames.len()).map(|i| tok(SD, i)).collect();
    let mut sd_records = Vec::new();
    let mut ego_records = Vec::new();
    for (i, &(sensor, key, sample, ts)) in frames.iter().enumerate() {
        let channel = sensors[sensor].0;
        let same: Vec<usize> = (0..frames.len())
            .filter(|&j| frames[j].0 == sensor)
            .collect();
        let pos = same.iter().position(|&j| j == i).unwrap();
        let prev = if pos == 0 {
            String::new()
        } else {
            sd_tokens[same[pos - 1]].clone()
        };
        let next = if pos + 1 == same.len() {
            String::new()
        } else {
            sd_tokens[same[pos + 1]].clone()
        };
        let folder = if key { "samples" } else { "sweeps" };
        let (ext, format, w, h) = if sensor == 0 {
            ("pcd.bin", "pcd", 0, 0)
        } else {
            ("jpg", "jpg", WIDTH, HEIGHT)
        };
        let filename = format!("{folder}/{channel}/{LOGFILE}__{channel}__{ts}.{ext}");
        if sensor == 0 {
            write(&root.join(&filename), points(5, 5));
        } else {
            jpeg_rgb8(&root.join(&filename), WIDTH, HEIGHT);
        }
        sd_records.push(json!({"token": sd_tokens[i], "sample_token": samples[sample], "ego_pose_token": tok(EGO, i),
            "calibrated_sensor_token": tok(CALIB, sensor), "filename": filename, "fileformat": format,
            "width": w, "height": h, "timestamp": ts, "is_key_frame": key, "prev": prev, "next": next}));
        ego_records.push(
            json!({"token": tok(EGO, i), "translation": [i as f64, 0.5, 0.0],
            "rotation": [1.0, 0.0, 0.0, 0.0], "timestamp": ts}),
        );
    }
    let map_file = format!("maps/{}.png", tok(MAP, 0));
    png_gray8(&root.join(&map_file), 8, 8);
    write_table(
        root,
        "log",
        &[
            json!({"token": log, "logfile": LOGFILE, "vehicle": "copernicus",
        "date_captured": "2024-03-14", "location": "iisc-offroad"}),
        ],
    );
    write_table(
        root,
        "map",
        &[
            json!({"token": tok(MAP, 0), "log_tokens": [log], "category": "semantic_prior", "filename": map_file}),
        ],
    );
    write_table(
        root,
        "scene",
        &[
            json!({"token": scene, "name": "scene-0001", "description": "morning run",
        "log_token": log, "nbr_samples": FRAMES, "first_sample_token": samples[0], "last_sample_token": samples[FRAMES - 1]}),
        ],
    );
    write_table(root, "sample", &sample_records);
    write_table(root, "sensor", &sensor_records);
    write_table(root, "calibrated_sensor", &calib_records);
    write_table(root, "sample_data", &sd_records);
    write_table(root, "ego_pose", &ego_records);
    for table in [
        "attribute",
        "category",
        "instance",
        "sample_annotation",
        "visibility",
    ] {
        write_table(root, table, &[]);
    }
    write_table(
        root,
        "log_metadata",
        &[json!({"token": log, "weather": "clear", "driver": "d1", "route": "r2"})],
    );
    dir
}

/// The filename field of sample_data record `index`.
pub fn sd_filename(root: &Path, index: usize) -> String {
    read_table(root, "sample_data")[index]["filename"]
        .as_str()
        .unwrap()
        .to_string()
}
