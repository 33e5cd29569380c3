//! `run.toml`: one drive's recordings, metadata, topic roles, calibration source, sync and
//! odometry options. Loading reports every problem at once (schema and meaning), each with
//! its key and what was expected.

use super::metadata::RunMetadata;
use super::schema::{check_manifest, check_metadata, toml_document};
use crate::problem::Problem;
use irispath_ingest::role::SensorRole;
use serde::Deserialize;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The `[run]` table.
#[derive(Clone, Debug, Deserialize)]
pub struct RunSection {
    pub id: String,
    pub recordings: Vec<String>,
}

/// Where the calibration comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CalibrationSource {
    /// `/tf_static` and camera_info of the recordings.
    Recording,
    /// A calibration YAML (manifests/ format).
    Yaml,
    /// KITTI calib files.
    Kitti,
    /// The bundled Copernicus reference calibration, frames matched to the run's roles.
    Reference,
}

/// The `[calibration]` table.
#[derive(Clone, Debug, Default, Deserialize)]
pub struct CalibrationSection {
    /// As given; `None` (not given): the recording where it has /tf_static, else the
    /// reference (see [`crate::run::calibration_source`]).
    #[serde(default)]
    pub source: Option<CalibrationSource>,
    pub path: Option<String>,
    #[serde(default)]
    pub frames: BTreeMap<String, String>,
}

/// Which time of a message sync uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StampSource {
    /// Header stamps, record time where those are zero or absurd.
    #[default]
    Header,
    /// Record (log) times.
    Record,
}

/// The `[sync]` table.
#[derive(Clone, Debug, Deserialize)]
pub struct SyncSection {
    #[serde(default = "default_reference")]
    pub reference: String,
    #[serde(default = "default_tolerance")]
    pub tolerance_ms: f64,
    pub partners: Option<Vec<String>>,
    #[serde(default)]
    pub stamp: StampSource,
}

fn default_reference() -> String {
    "ir".into()
}

fn default_tolerance() -> f64 {
    25.0
}

impl Default for SyncSection {
    fn default() -> Self {
        SyncSection {
            reference: default_reference(),
            tolerance_ms: default_tolerance(),
            partners: None,
            stamp: StampSource::Header,
        }
    }
}

/// `[odometry.frames]`: the body frame each source reports, when /tf_static does not name it.
#[derive(Clone, Debug, Deserialize)]
pub struct OdometryFrames {
    #[serde(default = "default_vehicle")]
    pub vehicle: String,
    /// FastLIO2 reports its IMU frame.
    #[serde(default = "default_imu")]
    pub fastlio2_body: String,
    /// LIO-SAM reports its LiDAR frame (the VLP-32C).
    #[serde(default = "default_velodyne")]
    pub liosam_body: String,
    #[serde(default = "default_vehicle")]
    pub wheel_body: String,
    #[serde(default = "default_imu")]
    pub imu: String,
    #[serde(default = "default_gnss")]
    pub gnss_antenna: String,
}

fn default_vehicle() -> String {
    "base_link".into()
}
fn default_imu() -> String {
    "imu_link".into()
}
fn default_velodyne() -> String {
    "velodyne".into()
}
fn default_gnss() -> String {
    "gnss_link".into()
}

impl Default for OdometryFrames {
    fn default() -> Self {
        OdometryFrames {
            vehicle: default_vehicle(),
            fastlio2_body: default_imu(),
            liosam_body: default_velodyne(),
            wheel_body: default_vehicle(),
            imu: default_imu(),
            gnss_antenna: default_gnss(),
        }
    }
}

/// A trajectory file users bring.
#[derive(Clone, Debug, Deserialize)]
pub struct TrajectoryFile {
    pub name: String,
    pub path: String,
    pub format: TrajectoryFormat,
    pub times: Option<String>,
    pub start_ns: Option<i64>,
    pub body: Option<String>,
}

/// Text formats of trajectory files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrajectoryFormat {
    /// `timestamp tx ty tz qx qy qz qw`.
    Tum,
    /// 12 floats a line (row-major 3x4), times in a separate file.
    Kitti,
}

/// The `[odometry]` table.
#[derive(Clone, Debug, Deserialize)]
pub struct OdometrySection {
    #[serde(default = "default_primary")]
    pub primary: String,
    #[serde(default = "default_extrapolation")]
    pub max_extrapolation_ms: f64,
    #[serde(default = "default_gap")]
    pub max_gap_ms: f64,
    #[serde(default)]
    pub frames: OdometryFrames,
    #[serde(default)]
    pub files: Vec<TrajectoryFile>,
}

fn default_primary() -> String {
    "fastlio2".into()
}
fn default_extrapolation() -> f64 {
    50.0
}
fn default_gap() -> f64 {
    500.0
}

impl OdometrySection {
    /// The interpolation bounds in nanoseconds: (longest extrapolation, longest gap).
    pub fn bounds_ns(&self) -> (i64, i64) {
        (
            (self.max_extrapolation_ms * 1e6) as i64,
            (self.max_gap_ms * 1e6) as i64,
        )
    }
}

impl Default for OdometrySection {
    fn default() -> Self {
        OdometrySection {
            primary: default_primary(),
            max_extrapolation_ms: default_extrapolation(),
            max_gap_ms: default_gap(),
            frames: OdometryFrames::default(),
            files: Vec::new(),
        }
    }
}

/// `[ground]`: the ground plane in the vehicle frame.
#[derive(Clone, Debug, Default, Deserialize)]
pub struct GroundSection {
    /// Height of the ground in the vehicle frame, metres (base_link above ground: negative).
    #[serde(default)]
    pub z_m: f64,
}

#[derive(Deserialize)]
struct Document {
    run: RunSection,
    #[serde(default)]
    topics: BTreeMap<String, String>,
    #[serde(default)]
    camera_info: BTreeMap<String, String>,
    #[serde(default)]
    calibration: CalibrationSection,
    #[serde(default)]
    sync: SyncSection,
    #[serde(default)]
    odometry: OdometrySection,
    #[serde(default)]
    ground: GroundSection,
    #[serde(default)]
    pairs: serde_json::Value,
}

/// A loaded, validated run manifest.
#[derive(Clone, Debug)]
pub struct RunManifest {
    /// The manifest file.
    pub path: PathBuf,
    pub id: String,
    /// Recordings, resolved against the manifest's folder.
    pub recordings: Vec<PathBuf>,
    pub metadata: RunMetadata,
    pub topics: BTreeMap<SensorRole, String>,
    pub camera_info: BTreeMap<SensorRole, String>,
    pub calibration: CalibrationSection,
    pub sync: SyncSection,
    pub odometry: OdometrySection,
    /// Height of the ground plane in the vehicle frame.
    pub ground_z_m: f64,
    /// The `[pairs]` table as written (read by the pairs stage).
    pub pairs: serde_json::Value,
}

fn role_map(
    table: &BTreeMap<String, String>,
    key: &str,
    problems: &mut Vec<Problem>,
) -> BTreeMap<SensorRole, String> {
    let mut out = BTreeMap::new();
    for (k, v) in table {
        match SensorRole::parse(k) {
            Some(r) => {
                out.insert(r, v.clone());
            }
            None => problems.push(Problem::new(format!("{key}.{k}"), "a sensor role")),
        }
    }
    out
}

impl RunManifest {
    /// Reads and validates `path`; on failure, every problem found.
    pub fn load(path: &Path) -> Result<RunManifest, Vec<Problem>> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            vec![Problem::new(
                path.display().to_string(),
                format!("a readable run manifest ({e})"),
            )]
        })?;
        RunManifest::parse(&text, path)
    }

    /// Parses manifest text; `path` locates it (recordings are relative to its folder).
    pub fn parse(text: &str, path: &Path) -> Result<RunManifest, Vec<Problem>> {
        let json = toml_document(text)?;
        let mut problems = check_manifest(&json);
        let metadata_json = json.get("metadata").cloned().unwrap_or(Value::Null);
        if metadata_json.is_object() {
            problems.extend(check_metadata(&metadata_json));
        }
        if !problems.is_empty() {
            problems.sort();
            return Err(problems);
        }
        let doc: Document = serde_json::from_value(json)
            .map_err(|e| vec![Problem::new("(document)", format!("a run manifest ({e})"))])?;
        let metadata = RunMetadata::from_json(&metadata_json).map_err(|p| vec![p])?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut recordings = Vec::new();
        for (i, r) in doc.run.recordings.iter().enumerate() {
            let p = base.join(r);
            if !p.exists() {
                problems.push(Problem::new(
                    format!("run.recordings[{i}]"),
                    format!("an existing recording, `{}` not found", p.display()),
                ));
            }
            recordings.push(p);
        }
        let topics = role_map(&doc.topics, "topics", &mut problems);
        let camera_info = role_map(&doc.camera_info, "camera_info", &mut problems);
        for (key, role) in [("sync.reference", Some(&doc.sync.reference))] {
            if let Some(r) = role {
                if SensorRole::parse(r).is_none() {
                    problems.push(Problem::new(key, format!("a sensor role, found `{r}`")));
                }
            }
        }
        if let Some(path) = &doc.calibration.path {
            let p = base.join(path);
            if !p.exists() {
                problems.push(Problem::new(
                    "calibration.path",
                    format!("an existing file or folder, `{}` not found", p.display()),
                ));
            }
        }
        let known_sources = ["fastlio2", "liosam", "wheel", "gnss"];
        if !known_sources.contains(&doc.odometry.primary.as_str())
            && !doc
                .odometry
                .files
                .iter()
                .any(|f| f.name == doc.odometry.primary)
        {
            problems.push(Problem::new("odometry.primary", format!("fastlio2, liosam, wheel, gnss or the name of an [[odometry.files]] entry, found `{}`", doc.odometry.primary)));
        }
        for (i, f) in doc.odometry.files.iter().enumerate() {
            if !base.join(&f.path).exists() {
                problems.push(Problem::new(
                    format!("odometry.files[{i}].path"),
                    format!("an existing file, `{}` not found", f.path),
                ));
            }
            if f.format == TrajectoryFormat::Kitti && (f.times.is_none() || f.start_ns.is_none()) {
                problems.push(Problem::new(
                    format!("odometry.files[{i}]"),
                    "`times` and `start_ns` for a kitti trajectory",
                ));
            }
        }
        if !problems.is_empty() {
            problems.sort();
            return Err(problems);
        }
        Ok(RunManifest {
            path: path.to_path_buf(),
            id: doc.run.id,
            recordings,
            metadata,
            topics,
            camera_info,
            calibration: doc.calibration,
            sync: doc.sync,
            odometry: doc.odometry,
            ground_z_m: doc.ground.z_m,
            pairs: doc.pairs,
        })
    }

    /// The folder of the manifest (relative paths resolve against it).
    pub fn base(&self) -> PathBuf {
        self.path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }
}
