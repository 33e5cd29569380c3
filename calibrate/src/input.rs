//! What the stage reads from a run: the frames of each camera in the still segment (their
//! mean), the LiDAR scans in it (accumulated), camera models and the initial guess.

use crate::image::Gray;
use crate::still::{find_still, Segment};
use crate::CalibrateError;
use irispath_converters::encode::{cloud_points, decode_compressed, decode_image, CloudSource};
use irispath_converters::Run;
use irispath_ingest::codec::{decode, Value};
use irispath_ingest::msgdef::Schema;
use irispath_ingest::role::SensorRole;
use irispath_ingest::views::{
    message_header, CompressedImageView, ImageView, LivoxCustomView, MessageView, PointCloud2View,
};
use nalgebra::Point3;

/// Most camera frames looked at to find the still segment.
pub const MAX_SCANNED_FRAMES: usize = 2000;
/// Most frames averaged per camera.
pub const MAX_MEAN_FRAMES: usize = 16;
/// Most LiDAR points accumulated.
pub const MAX_POINTS: usize = 4_000_000;

/// One LiDAR return, sensor frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LidarPoint {
    /// Position, metres.
    pub p: Point3<f64>,
    /// Reflectivity as reported (0..255).
    pub reflectivity: f32,
}

fn message_err(rt_topic: &str, place: &str, message: impl Into<String>) -> CalibrateError {
    CalibrateError::Message {
        topic: rt_topic.to_owned(),
        place: place.to_owned(),
        message: message.into(),
    }
}

/// Connections and topic of a role, or the refusal naming it.
pub fn role_connections(
    run: &Run,
    role: SensorRole,
) -> Result<(String, Vec<usize>), CalibrateError> {
    let rt = run
        .roles
        .get(&role)
        .ok_or_else(|| CalibrateError::MissingTopic {
            run: run.manifest.path.clone(),
            role: role.name(),
        })?;
    Ok((rt.topic.clone(), rt.connections.clone()))
}

/// One decoded message of a role, with what its errors name.
struct Decoded<'m> {
    topic: &'m str,
    place: String,
    schema: &'m Schema,
    value: Value<'m>,
    /// Header stamp (the log time where the message has no header), ns.
    stamp: u64,
}

impl Decoded<'_> {
    fn err(&self, message: impl Into<String>) -> CalibrateError {
        message_err(self.topic, &self.place, message)
    }
}

/// Decodes the messages of a role in order until `visit` returns false.
fn each_message(
    run: &Run,
    role: SensorRole,
    mut visit: impl FnMut(Decoded<'_>) -> Result<bool, CalibrateError>,
) -> Result<(), CalibrateError> {
    let (topic, conns) = role_connections(run, role)?;
    for m in run.recording.messages(Some(&conns)) {
        let m = m.map_err(|e| message_err(&topic, "", e.to_string()))?;
        let place = m.place.to_string();
        let schema = m
            .connection
            .schema
            .as_ref()
            .map_err(|e| message_err(&topic, &place, e.clone()))?;
        let value = decode(schema, &m.data, m.connection.info.encoding)
            .map_err(|e| message_err(&topic, &place, e.to_string()))?;
        let stamp = message_header(schema, &value)
            .map(|h| h.stamp_ns.max(0) as u64)
            .unwrap_or(m.log_time_ns);
        let decoded = Decoded {
            topic: &topic,
            place,
            schema,
            value,
            stamp,
        };
        if !visit(decoded)? {
            break;
        }
    }
    Ok(())
}

/// Visits the decoded camera frames of a role (stamp, grey image) until `visit` returns false.
fn each_frame(
    run: &Run,
    role: SensorRole,
    mut visit: impl FnMut(u64, Gray) -> bool,
) -> Result<(), CalibrateError> {
    each_message(run, role, |m| {
        let img = match m.schema.root_name().short() {
            "Image" => {
                let v =
                    ImageView::from_value(m.schema, &m.value).map_err(|e| m.err(e.to_string()))?;
                decode_image(&v).map_err(|e| m.err(e.to_string()))?
            }
            "CompressedImage" => {
                let v = CompressedImageView::from_value(m.schema, &m.value)
                    .map_err(|e| m.err(e.to_string()))?;
                decode_compressed(&v).map_err(|e| m.err(e.to_string()))?
            }
            other => {
                return Err(m.err(format!(
                    "a sensor_msgs/Image or CompressedImage, found {other}"
                )))
            }
        };
        Ok(visit(m.stamp, Gray::from_decoded(&img)))
    })
}

/// The still segment of the run from the frames of `role`: the one asked for, or the
/// longest stretch whose frames differ from its first by no more than noise.
pub fn still_segment(
    run: &Run,
    role: SensorRole,
    asked: Option<(f64, f64)>,
) -> Result<Segment, CalibrateError> {
    let mut thumbs = Vec::new();
    each_frame(run, role, |stamp, img| {
        thumbs.push((stamp, img.thumbnail()));
        thumbs.len() < MAX_SCANNED_FRAMES
    })?;
    find_still(&thumbs, asked).map_err(|what| CalibrateError::NotStill {
        run: run.manifest.path.clone(),
        what,
    })
}

/// The mean of at most [`MAX_MEAN_FRAMES`] frames of `role` within `segment`, and how many
/// were averaged.
pub fn mean_frame(
    run: &Run,
    role: SensorRole,
    segment: &Segment,
) -> Result<(Gray, usize), CalibrateError> {
    let mut sum: Option<Gray> = None;
    let mut n = 0usize;
    let mut mismatch = None;
    each_frame(run, role, |stamp, img| {
        if stamp > segment.end_ns {
            return false;
        }
        if stamp < segment.start_ns {
            return true;
        }
        let acc = sum.get_or_insert_with(|| Gray::zeros(img.width, img.height));
        if acc.width != img.width || acc.height != img.height {
            mismatch = Some((img.width, img.height, acc.width, acc.height));
            return false;
        }
        for (a, v) in acc.data.iter_mut().zip(&img.data) {
            *a += v;
        }
        n += 1;
        n < MAX_MEAN_FRAMES
    })?;
    if let Some((w, h, aw, ah)) = mismatch {
        return Err(CalibrateError::NotStill {
            run: run.manifest.path.clone(),
            what: format!(
                "{} frames change size in the segment ({aw}x{ah}, then {w}x{h})",
                role.name()
            ),
        });
    }
    let mut mean = sum.ok_or_else(|| CalibrateError::NotStill {
        run: run.manifest.path.clone(),
        what: format!("no {} frame in the still segment", role.name()),
    })?;
    for a in &mut mean.data {
        *a /= n as f32;
    }
    Ok((mean, n))
}

/// The LiDAR points of `role` stamped within `segment` (at most [`MAX_POINTS`]), and the
/// number of scans.
pub fn accumulate_scans(
    run: &Run,
    role: SensorRole,
    segment: &Segment,
) -> Result<(Vec<LidarPoint>, usize), CalibrateError> {
    let mut points = Vec::new();
    let mut scans = 0usize;
    each_message(run, role, |m| {
        if m.stamp > segment.end_ns {
            return Ok(false);
        }
        if m.stamp < segment.start_ns {
            return Ok(true);
        }
        let cloud = match m.schema.root_name().short() {
            "CustomMsg" => {
                let v = LivoxCustomView::from_value(m.schema, &m.value)
                    .map_err(|e| m.err(e.to_string()))?;
                cloud_points(CloudSource::Livox(&v))
            }
            "PointCloud2" => {
                let v = PointCloud2View::from_value(m.schema, &m.value)
                    .map_err(|e| m.err(e.to_string()))?;
                cloud_points(CloudSource::PointCloud2(&v))
            }
            other => return Err(m.err(format!("a PointCloud2 or livox CustomMsg, found {other}"))),
        }
        .map_err(|e| m.err(e.to_string()))?;
        scans += 1;
        for c in cloud {
            if points.len() >= MAX_POINTS {
                break;
            }
            let p = Point3::new(f64::from(c.x), f64::from(c.y), f64::from(c.z));
            if p.coords.norm() > 0.05 {
                points.push(LidarPoint {
                    p,
                    reflectivity: c.intensity,
                });
            }
        }
        Ok(true)
    })?;
    Ok((points, scans))
}
