//! The files the tables name: sample_data files (names, folders, contents) and map masks.

use crate::images::describe_color;
use crate::points::{check_point_file, NUSCENES_LIDAR};
use crate::problem::Findings;
use crate::tree::{Kind, Tree};
use image::{ColorType, ImageFormat};

use super::records::{Modality, SampleData};
use super::tables::Tables;

const CHECK_FILE: &str = "nuScenes files";
const CHECK_NAME: &str = "nuScenes file names";
const CHECK_FIELDS: &str = "nuScenes sample_data fields";
const LIDAR_EXTENSION: &str = ".pcd.bin";
const RADAR_EXTENSION: &str = ".pcd";
const CAMERA_EXTENSIONS: [(&str, &str, ImageFormat); 2] = [
    (".jpg", "jpg", ImageFormat::Jpeg),
    (".png", "png", ImageFormat::Png),
];
const POINTS_FILEFORMAT: &str = "pcd";
const KEY_FRAME_DIR: &str = "samples";
const SWEEP_DIR: &str = "sweeps";
const NAME_SEPARATOR: &str = "__";

/// Checks every file the tables name (sample_data files in parallel).
pub(crate) fn check_files(tree: &Tree, t: &Tables, f: &mut Findings) {
    f.check_each(&t.sample_data.records, |sd, part| {
        check_sample_data(tree, t, sd, part)
    });
    for map in &t.map.records {
        let Some(filename) = map.filename.as_deref() else {
            continue;
        };
        if let Err(why) = safe_relative(filename) {
            f.add(
                CHECK_FILE,
                &t.map.path,
                t.map.field(map, "filename"),
                "a path relative to the dataroot",
                why,
            );
            continue;
        }
        f.files_checked += 1;
        match tree.decode_image(filename, ImageFormat::Png) {
            Ok(info) if info.color == ColorType::L8 => {}
            Ok(info) => f.add(
                CHECK_FILE,
                filename,
                None,
                "an 8-bit grayscale PNG map mask (255 drivable, 0 not)",
                describe_color(info.color),
            ),
            Err(e) => f.add(
                CHECK_FILE,
                filename,
                None,
                "the map's PNG mask",
                e.to_string(),
            ),
        }
    }
}

/// A path inside the dataroot: relative, '/'-separated, no empty, "." or ".." part.
fn safe_relative(path: &str) -> Result<(), String> {
    if path.starts_with('/')
        || path.contains('\\')
        || path
            .split('/')
            .any(|p| p.is_empty() || p == "." || p == "..")
    {
        return Err(format!("'{path}'"));
    }
    Ok(())
}

/// The extension and fileformat a file of `modality` named `filename` must have.
fn expected_kind(
    modality: Modality,
    filename: &str,
) -> Result<(&'static str, &'static str, Option<ImageFormat>), String> {
    match modality {
        Modality::Lidar if filename.ends_with(LIDAR_EXTENSION) => {
            Ok((LIDAR_EXTENSION, POINTS_FILEFORMAT, None))
        }
        Modality::Lidar => Err(format!(
            "a lidar file ending in {LIDAR_EXTENSION} (N x 5 float32)"
        )),
        Modality::Radar if filename.ends_with(RADAR_EXTENSION) => {
            Ok((RADAR_EXTENSION, POINTS_FILEFORMAT, None))
        }
        Modality::Radar => Err(format!("a radar file ending in {RADAR_EXTENSION}")),
        Modality::Camera => CAMERA_EXTENSIONS
            .iter()
            .find(|(ext, _, _)| filename.ends_with(ext))
            .map(|(ext, format, image)| (*ext, *format, Some(*image)))
            .ok_or_else(|| "a camera file ending in .jpg or .png".to_string()),
    }
}

fn check_sample_data(tree: &Tree, t: &Tables, sd: &SampleData, f: &mut Findings) {
    let Some(filename) = sd.filename.as_deref() else {
        return;
    };
    let table = &t.sample_data;
    if let Err(why) = safe_relative(filename) {
        f.add(
            CHECK_FILE,
            &table.path,
            table.field(sd, "filename"),
            "a path relative to the dataroot",
            why,
        );
        return;
    }
    let sensor = t.sensor_of(sd);
    let channel = sensor.and_then(|s| s.channel.as_deref());
    let modality = sensor.and_then(|s| s.modality);
    let mut image_format = None;
    if let Some(modality) = modality {
        match expected_kind(modality, filename) {
            Ok((extension, fileformat, image)) => {
                image_format = image;
                if let Some(found) = sd
                    .fileformat
                    .as_deref()
                    .filter(|found| *found != fileformat)
                {
                    f.add(
                        CHECK_FIELDS,
                        &table.path,
                        table.field(sd, "fileformat"),
                        format!("'{fileformat}'"),
                        format!("'{found}'"),
                    );
                }
                check_name(t, sd, filename, channel, extension, f);
            }
            Err(expected) => f.add(
                CHECK_NAME,
                &table.path,
                table.field(sd, "filename"),
                expected,
                format!("'{filename}'"),
            ),
        }
        if modality != Modality::Camera {
            for (name, value) in [("width", sd.width), ("height", sd.height)] {
                if let Some(v) = value.filter(|v| *v != 0) {
                    f.add(
                        CHECK_FIELDS,
                        &table.path,
                        table.field(sd, name),
                        "0 (the sensor is no camera)",
                        v.to_string(),
                    );
                }
            }
        }
    }
    let record = sd
        .token
        .as_ref()
        .map(|tok| format!("sample_data token {tok}"));
    match tree.kind(filename) {
        Some(Kind::File) => {}
        Some(_) => {
            return f.add(
                CHECK_FILE,
                filename,
                record,
                "the file this sample_data names",
                "not a file",
            )
        }
        None => {
            return f.add(
                CHECK_FILE,
                filename,
                record,
                "the file this sample_data names",
                "missing",
            )
        }
    }
    match (modality, image_format) {
        (Some(Modality::Lidar), _) => check_point_file(tree, filename, &NUSCENES_LIDAR, f),
        (Some(Modality::Camera), Some(format)) => {
            f.files_checked += 1;
            match tree.decode_image(filename, format) {
                Ok(info) => {
                    let said = (sd.width, sd.height);
                    if let (Some(w), Some(h)) = said {
                        if (i64::from(info.width), i64::from(info.height)) != (w, h) {
                            f.add(
                                CHECK_FILE,
                                filename,
                                record,
                                format!("{w}x{h}, as its sample_data says"),
                                format!("{}x{}", info.width, info.height),
                            );
                        }
                    }
                }
                Err(e) => f.add(
                    CHECK_FILE,
                    filename,
                    record,
                    format!("a decodable {format:?} image"),
                    e.to_string(),
                ),
            }
        }
        _ => {
            f.files_checked += 1;
            if tree.size(filename).is_ok_and(|size| size == 0) {
                f.add(CHECK_FILE, filename, record, "a non-empty file", "0 bytes");
            }
        }
    }
}

/// `samples|sweeps/<CHANNEL>/<logfile>__<CHANNEL>__<timestamp_us><extension>`.
fn check_name(
    t: &Tables,
    sd: &SampleData,
    filename: &str,
    channel: Option<&str>,
    extension: &str,
    f: &mut Findings,
) {
    let table = &t.sample_data;
    let (Some(channel), Some(key)) = (channel, sd.is_key_frame) else {
        return;
    };
    let dir = if key { KEY_FRAME_DIR } else { SWEEP_DIR };
    let prefix = format!("{dir}/{channel}/");
    if !filename.starts_with(&prefix) {
        let what = if key { "a key frame" } else { "a sweep" };
        f.add(
            CHECK_NAME,
            &table.path,
            table.field(sd, "filename"),
            format!("{what} in {prefix}"),
            format!("'{filename}'"),
        );
    }
    let (Some(logfile), Some(ts)) = (
        t.log_of(sd).and_then(|l| l.logfile.as_deref()),
        sd.timestamp,
    ) else {
        return;
    };
    let base = filename.rsplit('/').next().unwrap_or(filename);
    let expected = format!("{logfile}{NAME_SEPARATOR}{channel}{NAME_SEPARATOR}{ts}{extension}");
    if base != expected {
        f.add(
            CHECK_NAME,
            &table.path,
            table.field(sd, "filename"),
            format!("a name like {expected} (<logfile>__<CHANNEL>__<timestamp_us>{extension})"),
            format!("'{base}'"),
        );
    }
}
