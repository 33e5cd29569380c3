//! A scenario written as a recording in any output format, with its ground truth beside it:
//! samples rendered and serialised in parallel, written in record-time order.

mod manifest;
pub(crate) mod messages;

pub use manifest::{manifest_path, manifest_text, write_run_manifest};

use crate::data::SensorData;
use crate::scenario::Scenario;
use crate::schedule::{ScheduledSample, SensorId};
use irispath_ingest::codec::Value;
use irispath_ingest::msgdef::{Dialect, TypeName};
use irispath_ingest::writer::{OutputFormat, RecordingWriter, Topic};
use irispath_ingest::IngestError;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How to write a synthetic run.
#[derive(Clone, Copy, Debug)]
pub struct RecordingOptions {
    /// The recording format.
    pub format: OutputFormat,
    /// RGB as `sensor_msgs/CompressedImage` (JPEG) on `<topic>/compressed` instead of raw rgb8.
    pub rgb_jpeg: bool,
}

/// What was written.
#[derive(Clone, Debug)]
pub struct WrittenRun {
    /// The recording (file or folder).
    pub recording: PathBuf,
    /// The ground-truth sidecar.
    pub truth: PathBuf,
    /// Messages written.
    pub messages: usize,
    /// Serialised payload bytes.
    pub bytes: u64,
    /// The run manifest written beside it.
    pub manifest: PathBuf,
}

/// A failure while writing.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// Writing the recording failed.
    #[error(transparent)]
    Ingest(#[from] IngestError),
    /// Writing the truth failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// JPEG encoding failed.
    #[error("JPEG encoding of the RGB image: {0}")]
    Jpeg(String),
    /// The truth could not be serialised.
    #[error("ground truth: {0}")]
    Truth(String),
}

/// JPEG quality of compressed RGB (fixed, so output is deterministic).
const JPEG_QUALITY: u8 = 90;
/// Samples rendered per parallel batch (bounds memory: a full-size RGB frame is 9 MB).
const BATCH: usize = 16;

/// A file beside a recording: `run.bag` -> `run.<suffix>`, folder `run` -> `run.<suffix>`.
pub(crate) fn sidecar(recording: &Path, suffix: &str) -> PathBuf {
    let name = if recording.extension().is_some() {
        recording.file_stem()
    } else {
        recording.file_name()
    };
    let stem = name.and_then(|s| s.to_str()).unwrap_or("run");
    recording.with_file_name(format!("{stem}.{suffix}"))
}

/// The ground-truth sidecar of a recording path: `run.bag` -> `run.truth.json`,
/// folder `run` -> `run.truth.json` beside it.
pub fn truth_path(recording: &Path) -> PathBuf {
    sidecar(recording, "truth.json")
}

fn topic_type(sensor: SensorId, opts: &RecordingOptions) -> (&'static str, bool) {
    match sensor {
        SensorId::Rgb if opts.rgb_jpeg => ("sensor_msgs/msg/CompressedImage", false),
        SensorId::Rgb | SensorId::Ir => ("sensor_msgs/msg/Image", false),
        SensorId::RgbInfo | SensorId::IrInfo => ("sensor_msgs/msg/CameraInfo", false),
        SensorId::Velodyne | SensorId::Hap => ("sensor_msgs/msg/PointCloud2", false),
        SensorId::Mid360 => ("livox_ros_driver2/msg/CustomMsg", false),
        SensorId::Imu => ("sensor_msgs/msg/Imu", false),
        SensorId::Gnss => ("sensor_msgs/msg/NavSatFix", false),
        SensorId::Wheel | SensorId::FastLio2 | SensorId::LioSam => ("nav_msgs/msg/Odometry", false),
        SensorId::TfStatic => ("tf2_msgs/msg/TFMessage", true),
    }
}

/// The topic a sensor is written on with these options.
pub fn topic_name(sensor: SensorId, opts: &RecordingOptions) -> String {
    let base = Scenario::topic(sensor);
    if sensor == SensorId::Rgb && opts.rgb_jpeg {
        format!("{base}/compressed")
    } else {
        base.to_string()
    }
}

fn serialise(
    d: Dialect,
    topic: &Topic,
    scenario: &Scenario,
    s: &ScheduledSample,
    jpeg: bool,
) -> Result<Vec<u8>, RecordingError> {
    let data = scenario.render(s);
    let value: Value<'_> = match &data {
        SensorData::Image(img) if jpeg && s.sensor == SensorId::Rgb && img.encoding == "rgb8" => {
            let mut out = Vec::new();
            let mut enc =
                image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, JPEG_QUALITY);
            enc.encode(
                &img.data,
                img.width,
                img.height,
                image::ExtendedColorType::Rgb8,
            )
            .map_err(|e| RecordingError::Jpeg(e.to_string()))?;
            let v = messages::compressed_image(d, s.seq, s.stamp_ns, &img.frame_id, "jpeg", &out);
            return Ok(topic.serialise(&v)?);
        }
        SensorData::Image(img) => messages::image(d, s.seq, s.stamp_ns, img),
        SensorData::CameraInfo(c) => messages::camera_info(d, s.seq, s.stamp_ns, c),
        SensorData::Cloud(c) => messages::point_cloud2(d, s.seq, s.stamp_ns, c),
        SensorData::Livox(l) => messages::livox_custom(d, s.seq, s.stamp_ns, l),
        SensorData::Imu(m) => messages::imu(d, s.seq, s.stamp_ns, m),
        SensorData::Fix(f) => messages::nav_sat_fix(d, s.seq, s.stamp_ns, f),
        SensorData::Odometry(o) => messages::odometry(d, s.seq, s.stamp_ns, o),
        SensorData::TfStatic(t) => messages::tf_message(d, s.stamp_ns, t),
    };
    Ok(topic.serialise(&value)?)
}

/// Writes `scenario` to `out` and its truth to [`truth_path`]; `progress(done, total)` is
/// called after each batch.
pub fn write_recording(
    scenario: &Scenario,
    out: &Path,
    opts: &RecordingOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<WrittenRun, RecordingError> {
    let schedule = scenario.schedule();
    let mut writer = RecordingWriter::create(out, opts.format)?;
    let mut topics: BTreeMap<SensorId, Topic> = BTreeMap::new();
    for sensor in SensorId::ALL {
        let (ty, latched) = topic_type(sensor, opts);
        let type_name =
            TypeName::parse(ty).ok_or_else(|| RecordingError::Truth(format!("bad type {ty}")))?;
        let t = writer.add_topic(&topic_name(sensor, opts), &type_name, latched)?;
        topics.insert(sensor, t);
    }
    let dialect = opts.format.dialect();
    let mut bytes = 0u64;
    for (i, batch) in schedule.chunks(BATCH).enumerate() {
        let encoded: Vec<Result<Vec<u8>, RecordingError>> = batch
            .par_iter()
            .map(|s| serialise(dialect, &topics[&s.sensor], scenario, s, opts.rgb_jpeg))
            .collect();
        for (s, data) in batch.iter().zip(encoded) {
            let data = data?;
            bytes += data.len() as u64;
            writer.write_raw(&topics[&s.sensor], s.log_time_ns, &data)?;
        }
        progress(((i + 1) * BATCH).min(schedule.len()), schedule.len());
    }
    let recording = writer.finish()?;
    let truth = truth_path(out);
    let text = serde_json::to_vec_pretty(&scenario.truth())
        .map_err(|e| RecordingError::Truth(e.to_string()))?;
    let tmp = truth.with_extension("json.partial");
    std::fs::write(&tmp, text).map_err(|e| RecordingError::Io {
        path: tmp.clone(),
        source: e,
    })?;
    std::fs::rename(&tmp, &truth).map_err(|e| RecordingError::Io {
        path: truth.clone(),
        source: e,
    })?;
    let id = format!(
        "synth-{}",
        if scenario.config().night {
            "night"
        } else {
            "day"
        }
    );
    let manifest = write_run_manifest(scenario, &recording, &id)?;
    Ok(WrittenRun {
        recording,
        truth,
        messages: schedule.len(),
        bytes,
        manifest,
    })
}
