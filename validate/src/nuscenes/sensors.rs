//! Sensors and their calibrations: one sensor per channel, camera_intrinsic by modality.

use std::collections::BTreeMap;

use crate::problem::{rec, Findings};

use super::records::Modality;
use super::schema::Intrinsic;
use super::tables::Tables;

const CHECK_SENSOR: &str = "nuScenes sensors";

/// Checks channel uniqueness and camera_intrinsic shapes.
pub(crate) fn check_sensors(t: &Tables, f: &mut Findings) {
    let mut channels: BTreeMap<&str, usize> = BTreeMap::new();
    for sensor in &t.sensor.records {
        let Some(channel) = sensor.channel.as_deref() else {
            continue;
        };
        if let Some(first) = channels.insert(channel, sensor.index) {
            f.add(
                CHECK_SENSOR,
                &t.sensor.path,
                rec(format!("channel {channel}")),
                "one sensor per channel",
                format!("sensor[{first}] and sensor[{}]", sensor.index),
            );
        }
    }
    for cs in &t.calibrated_sensor.records {
        let Some(sensor) = cs.sensor_token.as_deref().and_then(|tok| t.sensor.get(tok)) else {
            continue;
        };
        let (Some(modality), Some(intrinsic)) = (sensor.modality, cs.intrinsic) else {
            continue;
        };
        let wanted = if modality == Modality::Camera {
            Intrinsic::Matrix
        } else {
            Intrinsic::Empty
        };
        if intrinsic != wanted {
            let expected = match wanted {
                Intrinsic::Matrix => "a 3x3 camera_intrinsic (the sensor is a camera)",
                Intrinsic::Empty => "camera_intrinsic [] (the sensor is no camera)",
            };
            let found = match intrinsic {
                Intrinsic::Matrix => "a 3x3 matrix",
                Intrinsic::Empty => "[]",
            };
            f.add(
                CHECK_SENSOR,
                &t.calibrated_sensor.path,
                t.calibrated_sensor.field(cs, "camera_intrinsic"),
                expected,
                found,
            );
        }
    }
}
