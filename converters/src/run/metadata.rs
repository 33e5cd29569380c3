//! Run metadata, typed: the local start time in IST, driver, route, temperature, weather and
//! lighting (validated against schemas/run-metadata.schema.json before it gets here).

use crate::problem::Problem;
use chrono::{DateTime, FixedOffset};
use serde::{Deserialize, Serialize};

/// The offset of Indian Standard Time.
pub const IST_OFFSET_S: i32 = 5 * 3600 + 30 * 60;

/// Weather during the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Weather {
    Clear,
    Cloudy,
    Rain,
    Fog,
    Dust,
}

/// Lighting during the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Lighting {
    Day,
    Dusk,
    Night,
    Dawn,
}

impl Lighting {
    /// The name as written.
    pub fn name(self) -> &'static str {
        match self {
            Lighting::Day => "day",
            Lighting::Dusk => "dusk",
            Lighting::Night => "night",
            Lighting::Dawn => "dawn",
        }
    }
}

#[derive(Deserialize)]
struct Raw {
    start_local: String,
    driver_id: String,
    route_id: String,
    temperature_c: f64,
    weather: Weather,
    lighting: Lighting,
    vehicle: Option<String>,
    location: Option<String>,
    notes: Option<String>,
}

/// The metadata of one run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunMetadata {
    /// Local start time, with its +05:30 offset.
    pub start_local: DateTime<FixedOffset>,
    pub driver_id: String,
    pub route_id: String,
    pub temperature_c: f64,
    pub weather: Weather,
    pub lighting: Lighting,
    pub vehicle: String,
    pub location: String,
    pub notes: Option<String>,
}

impl RunMetadata {
    /// From the (schema-valid) `[metadata]` table.
    pub fn from_json(v: &serde_json::Value) -> Result<RunMetadata, Problem> {
        let raw: Raw = serde_json::from_value(v.clone())
            .map_err(|e| Problem::new("metadata", format!("run metadata ({e})")))?;
        let start_local = DateTime::parse_from_rfc3339(&raw.start_local.replacen(' ', "T", 1))
            .map_err(|e| {
                Problem::new(
                    "metadata.start_local",
                    format!("an RFC 3339 time with offset +05:30 ({e})"),
                )
            })?;
        if start_local.offset().local_minus_utc() != IST_OFFSET_S {
            return Err(Problem::new(
                "metadata.start_local",
                "the Indian Standard Time offset +05:30",
            ));
        }
        // Every stamp of the pipeline is nanoseconds since 1970 in an i64.
        if start_local.timestamp_nanos_opt().is_none() {
            return Err(Problem::new(
                "metadata.start_local",
                format!(
                    "a time from 1677-09-21 to 2262-04-11 (nanoseconds since 1970 in 64 bits), found {}",
                    raw.start_local
                ),
            ));
        }
        Ok(RunMetadata {
            start_local,
            driver_id: raw.driver_id,
            route_id: raw.route_id,
            temperature_c: raw.temperature_c,
            weather: raw.weather,
            lighting: raw.lighting,
            vehicle: raw.vehicle.unwrap_or_else(|| "copernicus".into()),
            location: raw.location.unwrap_or_else(|| "iisc-offroad".into()),
            notes: raw.notes,
        })
    }

    /// The start as nanoseconds since the Unix epoch (`from_json` refuses starts beyond i64).
    pub fn start_unix_ns(&self) -> i64 {
        self.start_local.timestamp_nanos_opt().unwrap_or(i64::MAX)
    }

    /// The metadata as the JSON object outputs carry (schema-valid).
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::json!({
            "start_local": self.start_local.to_rfc3339_opts(chrono::SecondsFormat::AutoSi, false),
            "driver_id": self.driver_id,
            "route_id": self.route_id,
            "temperature_c": self.temperature_c,
            "weather": self.weather,
            "lighting": self.lighting,
            "vehicle": self.vehicle,
            "location": self.location,
        });
        if let (Some(n), Some(obj)) = (&self.notes, v.as_object_mut()) {
            obj.insert("notes".into(), serde_json::Value::String(n.clone()));
        }
        v
    }
}
