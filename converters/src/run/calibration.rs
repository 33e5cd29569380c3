//! The calibration of a run, from its configured source: `/tf_static` and camera_info of the
//! recordings (default), a calibration YAML, or KITTI calib files; and the frame of each role.

use super::manifest::CalibrationSource;
use super::roles::camera_info_topic;
use super::Run;
use irispath_calib::{Calibration, KittiCalibFiles, KittiFrameNames};
use irispath_ingest::codec::decode;
use irispath_ingest::role::SensorRole;
use irispath_ingest::views::{
    message_header, CameraInfoView, CompressedImageView, ImageView, MessageView, TfMessageView,
};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use std::collections::BTreeMap;

/// Why a calibration could not be had.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error("{source_name}: {message}")]
    Source {
        source_name: String,
        message: String,
    },
    #[error(transparent)]
    Calib(#[from] irispath_calib::CalibError),
}

fn source_err(source_name: &str, message: impl Into<String>) -> CalibrationError {
    CalibrationError::Source {
        source_name: source_name.into(),
        message: message.into(),
    }
}

fn isometry(t: [f64; 3], q: [f64; 4]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2])),
    )
}

/// Decodes the messages of a topic into a view, at most `limit`.
fn topic_views<V: for<'a> MessageView<'a> + Clone + 'static>(
    run: &Run,
    topic: &str,
    limit: usize,
) -> Result<Vec<V>, CalibrationError> {
    let conns = run.recording.topic_connections(topic);
    let mut out = Vec::new();
    for m in run.recording.messages(Some(&conns)).take(limit) {
        let m = m.map_err(|e| source_err(topic, e.to_string()))?;
        let schema = m
            .connection
            .schema
            .as_ref()
            .map_err(|e| source_err(topic, e.clone()))?;
        let value = decode(schema, &m.data, m.connection.info.encoding)
            .map_err(|e| source_err(topic, format!("{}: {e}", m.place)))?;
        out.push(V::from_value(schema, &value).map_err(|e| source_err(topic, e.to_string()))?);
    }
    Ok(out)
}

/// `Calibration::source` of the bundled reference.
pub const REFERENCE_SOURCE: &str =
    "bundled reference calibration (manifests/copernicus/calibration.yaml)";

/// The /tf_static topic of the run: `/tf_static` itself, else the topic of the `tf` role.
fn tf_static_topic(run: &Run) -> Option<String> {
    run.recording
        .connections()
        .iter()
        .find(|c| c.info.topic == "/tf_static")
        .map(|c| c.info.topic.clone())
        .or_else(|| run.roles.get(&SensorRole::Tf).map(|r| r.topic.clone()))
}

/// The calibration source a run uses: `[calibration] source` where given; otherwise the
/// recording where it has /tf_static, else the bundled reference.
pub fn calibration_source(run: &Run) -> CalibrationSource {
    match run.manifest.calibration.source {
        Some(s) => s,
        None if tf_static_topic(run).is_some() => CalibrationSource::Recording,
        None => CalibrationSource::Reference,
    }
}

/// Loads the run's calibration from its configured source.
pub fn load_calibration(run: &Run) -> Result<Calibration, CalibrationError> {
    let section = &run.manifest.calibration;
    let base = run.manifest.base();
    match calibration_source(run) {
        CalibrationSource::Reference => {
            let frames = role_frames(run)?
                .into_iter()
                .map(|(role, frame)| (role.name().to_owned(), frame))
                .collect();
            let mut cal =
                irispath_calib::reference_for(&frames, &run.manifest.odometry.frames.vehicle)?;
            // The reference intrinsics are for the full sensor; a run recorded at another
            // size (binned, resized: the synthetic runs) gets them scaled to its images.
            for role in [SensorRole::Rgb, SensorRole::Ir] {
                let Some(frame) = frames_of_role(&frames, role) else {
                    continue;
                };
                let (Some(camera), Some((w, h))) = (cal.cameras.get(&frame), image_size(run, role))
                else {
                    continue;
                };
                let scaled = irispath_calib::reference::scaled_camera(camera, w, h)?;
                cal.cameras.insert(frame, scaled);
            }
            cal.source = REFERENCE_SOURCE.to_owned();
            Ok(cal)
        }
        CalibrationSource::Yaml => {
            let path = base.join(section.path.as_deref().unwrap_or_default());
            let text = std::fs::read_to_string(&path)
                .map_err(|e| source_err(&path.display().to_string(), e.to_string()))?;
            let mut cal = irispath_calib::load_yaml(&text)
                .map_err(|e| source_err(&path.display().to_string(), e.to_string()))?;
            cal.source = path.display().to_string();
            Ok(cal)
        }
        CalibrationSource::Kitti => {
            let dir = base.join(section.path.as_deref().unwrap_or_default());
            let read = |name: &str| {
                std::fs::read_to_string(dir.join(name))
                    .map_err(|e| source_err(&dir.join(name).display().to_string(), e.to_string()))
            };
            let files = KittiCalibFiles {
                cam_to_cam: read("calib_cam_to_cam.txt")?,
                velo_to_cam: read("calib_velo_to_cam.txt")?,
                imu_to_velo: read("calib_imu_to_velo.txt").ok(),
            };
            let mut cal = irispath_calib::read_kitti(&files, &KittiFrameNames::default())?;
            cal.source = dir.display().to_string();
            Ok(cal)
        }
        CalibrationSource::Recording => {
            let tf_topic = tf_static_topic(run).ok_or_else(|| {
                source_err(
                    &run.manifest.path.display().to_string(),
                    "a /tf_static topic in the recordings (or [calibration] source = \"yaml\" | \"kitti\" | \"reference\")",
                )
            })?;
            let mut transforms = Vec::new();
            for m in topic_views::<TfMessageView>(run, &tf_topic, usize::MAX)? {
                for t in m.transforms {
                    transforms.push((
                        t.header.frame_id,
                        t.child_frame_id,
                        isometry(t.translation, t.rotation),
                    ));
                }
            }
            let mut infos = Vec::new();
            for role in [SensorRole::Rgb, SensorRole::Ir] {
                let Some(rt) = run.roles.get(&role) else {
                    continue;
                };
                let Some(topic) = camera_info_topic(&run.recording, &run.manifest, role, &rt.topic)
                else {
                    continue;
                };
                if let Some(ci) = topic_views::<CameraInfoView>(run, &topic, 1)?
                    .into_iter()
                    .next()
                {
                    infos.push((
                        ci.header.frame_id,
                        ci.width,
                        ci.height,
                        ci.distortion_model,
                        ci.d,
                        ci.k,
                    ));
                }
            }
            let mut cal = irispath_calib::from_ros(&transforms, &infos)?;
            cal.source = format!(
                "{} + camera_info of {}",
                tf_topic,
                run.manifest
                    .recordings
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            Ok(cal)
        }
    }
}

fn frames_of_role(frames: &BTreeMap<String, String>, role: SensorRole) -> Option<String> {
    frames.get(role.name()).cloned().or_else(|| {
        irispath_calib::reference::REFERENCE_ROLE_FRAMES
            .iter()
            .find(|(r, _)| *r == role.name())
            .map(|(_, f)| (*f).to_owned())
    })
}

/// Width and height of the first image of a camera role (raw or compressed), if it can be
/// read.
fn image_size(run: &Run, role: SensorRole) -> Option<(u32, u32)> {
    let rt = run.roles.get(&role)?;
    let m = run.recording.messages(Some(&rt.connections)).next()?.ok()?;
    let schema = m.connection.schema.as_ref().ok()?;
    let value = decode(schema, &m.data, m.connection.info.encoding).ok()?;
    if let Ok(img) = ImageView::from_value(schema, &value) {
        return Some((img.width, img.height));
    }
    let c = CompressedImageView::from_value(schema, &value).ok()?;
    image::ImageReader::new(std::io::Cursor::new(c.data))
        .with_guessed_format()
        .ok()?
        .into_dimensions()
        .ok()
}

/// The frame of each role present: `[calibration.frames]`, else the frame_id of the role's
/// first message.
pub fn role_frames(run: &Run) -> Result<BTreeMap<SensorRole, String>, CalibrationError> {
    let mut out = BTreeMap::new();
    for (role, rt) in &run.roles {
        if let Some(f) = run.manifest.calibration.frames.get(role.name()) {
            out.insert(*role, f.clone());
            continue;
        }
        if matches!(role, SensorRole::Tf) {
            continue;
        }
        let conns = &rt.connections;
        if let Some(m) = run.recording.messages(Some(conns)).next() {
            let m = m.map_err(|e| source_err(&rt.topic, e.to_string()))?;
            let Ok(schema) = m.connection.schema.as_ref() else {
                continue;
            };
            let Ok(value) = decode(schema, &m.data, m.connection.info.encoding) else {
                continue;
            };
            if let Some(h) = message_header(schema, &value) {
                out.insert(*role, h.frame_id);
            }
        }
    }
    Ok(out)
}
