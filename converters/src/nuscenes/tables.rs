//! The nuScenes v1.0 records, field for field as the devkit reads them.

use serde::Serialize;

/// `sensor`.
#[derive(Clone, Debug, Serialize)]
pub struct Sensor {
    pub token: String,
    pub channel: String,
    pub modality: String,
}

/// `calibrated_sensor`: the sensor's pose in the ego (vehicle) frame.
#[derive(Clone, Debug, Serialize)]
pub struct CalibratedSensor {
    pub token: String,
    pub sensor_token: String,
    pub translation: [f64; 3],
    /// w x y z.
    pub rotation: [f64; 4],
    /// 3x3 for cameras, empty otherwise.
    pub camera_intrinsic: Vec<[f64; 3]>,
}

/// `ego_pose`: the vehicle in the global (map) frame.
#[derive(Clone, Debug, Serialize)]
pub struct EgoPose {
    pub token: String,
    pub timestamp: i64,
    pub rotation: [f64; 4],
    pub translation: [f64; 3],
}

/// `log`.
#[derive(Clone, Debug, Serialize)]
pub struct Log {
    pub token: String,
    pub logfile: String,
    pub vehicle: String,
    pub date_captured: String,
    pub location: String,
}

/// `map`.
#[derive(Clone, Debug, Serialize)]
pub struct Map {
    pub token: String,
    pub log_tokens: Vec<String>,
    pub category: String,
    pub filename: String,
}

/// `scene`.
#[derive(Clone, Debug, Serialize)]
pub struct Scene {
    pub token: String,
    pub log_token: String,
    pub nbr_samples: usize,
    pub first_sample_token: String,
    pub last_sample_token: String,
    pub name: String,
    pub description: String,
}

/// `sample`: a key frame.
#[derive(Clone, Debug, Serialize)]
pub struct Sample {
    pub token: String,
    pub timestamp: i64,
    pub prev: String,
    pub next: String,
    pub scene_token: String,
}

/// `sample_data`: one file of one channel.
#[derive(Clone, Debug, Serialize)]
pub struct SampleData {
    pub token: String,
    pub sample_token: String,
    pub ego_pose_token: String,
    pub calibrated_sensor_token: String,
    pub timestamp: i64,
    pub fileformat: String,
    pub is_key_frame: bool,
    pub height: u32,
    pub width: u32,
    pub filename: String,
    pub prev: String,
    pub next: String,
}

/// Every table of a version folder.
#[derive(Clone, Debug, Default)]
pub struct Tables {
    pub sensor: Vec<Sensor>,
    pub calibrated_sensor: Vec<CalibratedSensor>,
    pub ego_pose: Vec<EgoPose>,
    pub log: Vec<Log>,
    pub map: Vec<Map>,
    pub scene: Vec<Scene>,
    pub sample: Vec<Sample>,
    pub sample_data: Vec<SampleData>,
    /// irispath's extra table: the full run metadata per log (`token` = the log's token).
    pub log_metadata: Vec<serde_json::Value>,
}

impl Tables {
    /// (file name, JSON text) of every table, the five annotation tables as empty lists.
    pub fn files(&self) -> Result<Vec<(&'static str, String)>, serde_json::Error> {
        let empty = "[]".to_string();
        Ok(vec![
            ("attribute.json", empty.clone()),
            (
                "calibrated_sensor.json",
                serde_json::to_string_pretty(&self.calibrated_sensor)?,
            ),
            ("category.json", empty.clone()),
            (
                "ego_pose.json",
                serde_json::to_string_pretty(&self.ego_pose)?,
            ),
            ("instance.json", empty.clone()),
            ("log.json", serde_json::to_string_pretty(&self.log)?),
            (
                "log_metadata.json",
                serde_json::to_string_pretty(&self.log_metadata)?,
            ),
            ("map.json", serde_json::to_string_pretty(&self.map)?),
            ("sample.json", serde_json::to_string_pretty(&self.sample)?),
            ("sample_annotation.json", empty.clone()),
            (
                "sample_data.json",
                serde_json::to_string_pretty(&self.sample_data)?,
            ),
            ("scene.json", serde_json::to_string_pretty(&self.scene)?),
            ("sensor.json", serde_json::to_string_pretty(&self.sensor)?),
            ("visibility.json", empty),
        ])
    }
}
