//! The compact record of each table, and how it is read from its JSON object (fields and types
//! as nuscenes-devkit 1.2.0's schema has them).

use crate::problem::Findings;

use super::schema::{Intrinsic, Rec};
use super::tokens::Keyed;

/// What a sensor is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Modality {
    /// "camera"
    Camera,
    /// "lidar"
    Lidar,
    /// "radar"
    Radar,
}

/// The category every map has.
const MAP_CATEGORY: &str = "semantic_prior";

macro_rules! keyed {
    ($($t:ty),*) => {$(
        impl Keyed for $t {
            fn token(&self) -> Option<&str> {
                self.token.as_deref()
            }
            fn index(&self) -> usize {
                self.index
            }
        }
    )*};
}

/// attribute, category, visibility: only their tokens matter to other tables.
#[derive(Debug)]
pub(crate) struct Named {
    pub index: usize,
    pub token: Option<String>,
}

#[derive(Debug)]
pub(crate) struct Sensor {
    pub index: usize,
    pub token: Option<String>,
    pub channel: Option<String>,
    pub modality: Option<Modality>,
}

#[derive(Debug)]
pub(crate) struct CalibratedSensor {
    pub index: usize,
    pub token: Option<String>,
    pub sensor_token: Option<String>,
    pub intrinsic: Option<Intrinsic>,
}

#[derive(Debug)]
pub(crate) struct EgoPose {
    pub index: usize,
    pub token: Option<String>,
    pub timestamp: Option<i64>,
}

#[derive(Debug)]
pub(crate) struct Log {
    pub index: usize,
    pub token: Option<String>,
    pub logfile: Option<String>,
}

#[derive(Debug)]
pub(crate) struct MapRecord {
    pub index: usize,
    pub token: Option<String>,
    pub log_tokens: Option<Vec<String>>,
    pub filename: Option<String>,
}

#[derive(Debug)]
pub(crate) struct Scene {
    pub index: usize,
    pub token: Option<String>,
    pub log_token: Option<String>,
    pub nbr_samples: Option<i64>,
    pub first_sample_token: Option<String>,
    pub last_sample_token: Option<String>,
}

#[derive(Debug)]
pub(crate) struct Sample {
    pub index: usize,
    pub token: Option<String>,
    pub timestamp: Option<i64>,
    pub scene_token: Option<String>,
    pub prev: Option<String>,
    pub next: Option<String>,
}

#[derive(Debug)]
pub(crate) struct SampleData {
    pub index: usize,
    pub token: Option<String>,
    pub sample_token: Option<String>,
    pub ego_pose_token: Option<String>,
    pub calibrated_sensor_token: Option<String>,
    pub filename: Option<String>,
    pub fileformat: Option<String>,
    pub width: Option<i64>,
    pub height: Option<i64>,
    pub timestamp: Option<i64>,
    pub is_key_frame: Option<bool>,
    pub prev: Option<String>,
    pub next: Option<String>,
}

#[derive(Debug)]
pub(crate) struct Instance {
    pub index: usize,
    pub token: Option<String>,
    pub category_token: Option<String>,
    pub nbr_annotations: Option<i64>,
    pub first_annotation_token: Option<String>,
    pub last_annotation_token: Option<String>,
}

#[derive(Debug)]
pub(crate) struct Annotation {
    pub index: usize,
    pub token: Option<String>,
    pub sample_token: Option<String>,
    pub instance_token: Option<String>,
    pub attribute_tokens: Option<Vec<String>>,
    pub visibility_token: Option<String>,
    pub prev: Option<String>,
    pub next: Option<String>,
}

keyed!(
    Named,
    Sensor,
    CalibratedSensor,
    EgoPose,
    Log,
    MapRecord,
    Scene,
    Sample,
    SampleData,
    Instance,
    Annotation
);

fn own_token(r: &Rec<'_>, f: &mut Findings) -> Option<String> {
    r.token(f, "token", false)
}

pub(crate) fn parse_attribute(r: &Rec<'_>, f: &mut Findings) -> Named {
    r.string(f, "name");
    r.string(f, "description");
    Named {
        index: r.index,
        token: own_token(r, f),
    }
}

pub(crate) fn parse_category(r: &Rec<'_>, f: &mut Findings) -> Named {
    r.text(f, "name");
    r.string(f, "description");
    Named {
        index: r.index,
        token: own_token(r, f),
    }
}

/// Real nuScenes visibility tokens are "1".."4": any non-empty string is accepted.
pub(crate) fn parse_visibility(r: &Rec<'_>, f: &mut Findings) -> Named {
    r.string(f, "level");
    r.string(f, "description");
    Named {
        index: r.index,
        token: r.text(f, "token"),
    }
}

pub(crate) fn parse_sensor(r: &Rec<'_>, f: &mut Findings) -> Sensor {
    let modality = r.string(f, "modality").and_then(|m| match m.as_str() {
        "camera" => Some(Modality::Camera),
        "lidar" => Some(Modality::Lidar),
        "radar" => Some(Modality::Radar),
        other => {
            r.complain(
                f,
                "modality",
                "camera, lidar or radar",
                format!("'{other}'"),
            );
            None
        }
    });
    Sensor {
        index: r.index,
        token: own_token(r, f),
        channel: r.text(f, "channel"),
        modality,
    }
}

pub(crate) fn parse_calibrated_sensor(r: &Rec<'_>, f: &mut Findings) -> CalibratedSensor {
    r.floats(f, "translation", 3);
    r.quaternion(f, "rotation");
    CalibratedSensor {
        index: r.index,
        token: own_token(r, f),
        sensor_token: r.token(f, "sensor_token", false),
        intrinsic: r.intrinsic(f, "camera_intrinsic"),
    }
}

pub(crate) fn parse_ego_pose(r: &Rec<'_>, f: &mut Findings) -> EgoPose {
    r.floats(f, "translation", 3);
    r.quaternion(f, "rotation");
    EgoPose {
        index: r.index,
        token: own_token(r, f),
        timestamp: r.timestamp(f, "timestamp"),
    }
}

pub(crate) fn parse_log(r: &Rec<'_>, f: &mut Findings) -> Log {
    r.string(f, "vehicle");
    r.string(f, "location");
    r.date(f, "date_captured");
    Log {
        index: r.index,
        token: own_token(r, f),
        logfile: r.text(f, "logfile"),
    }
}

pub(crate) fn parse_map(r: &Rec<'_>, f: &mut Findings) -> MapRecord {
    if let Some(category) = r.string(f, "category").filter(|c| c != MAP_CATEGORY) {
        r.complain(
            f,
            "category",
            format!("'{MAP_CATEGORY}'"),
            format!("'{category}'"),
        );
    }
    MapRecord {
        index: r.index,
        token: own_token(r, f),
        log_tokens: r.tokens(f, "log_tokens"),
        filename: r.text(f, "filename"),
    }
}

pub(crate) fn parse_scene(r: &Rec<'_>, f: &mut Findings) -> Scene {
    r.string(f, "name");
    r.string(f, "description");
    Scene {
        index: r.index,
        token: own_token(r, f),
        log_token: r.token(f, "log_token", false),
        nbr_samples: r.integer(f, "nbr_samples", 1),
        first_sample_token: r.token(f, "first_sample_token", false),
        last_sample_token: r.token(f, "last_sample_token", false),
    }
}

pub(crate) fn parse_sample(r: &Rec<'_>, f: &mut Findings) -> Sample {
    Sample {
        index: r.index,
        token: own_token(r, f),
        timestamp: r.timestamp(f, "timestamp"),
        scene_token: r.token(f, "scene_token", false),
        prev: r.token(f, "prev", true),
        next: r.token(f, "next", true),
    }
}

pub(crate) fn parse_sample_data(r: &Rec<'_>, f: &mut Findings) -> SampleData {
    SampleData {
        index: r.index,
        token: own_token(r, f),
        sample_token: r.token(f, "sample_token", false),
        ego_pose_token: r.token(f, "ego_pose_token", false),
        calibrated_sensor_token: r.token(f, "calibrated_sensor_token", false),
        filename: r.text(f, "filename"),
        fileformat: r.text(f, "fileformat"),
        width: r.integer(f, "width", 0),
        height: r.integer(f, "height", 0),
        timestamp: r.timestamp(f, "timestamp"),
        is_key_frame: r.boolean(f, "is_key_frame"),
        prev: r.token(f, "prev", true),
        next: r.token(f, "next", true),
    }
}

pub(crate) fn parse_instance(r: &Rec<'_>, f: &mut Findings) -> Instance {
    Instance {
        index: r.index,
        token: own_token(r, f),
        category_token: r.token(f, "category_token", false),
        nbr_annotations: r.integer(f, "nbr_annotations", 0),
        first_annotation_token: r.token(f, "first_annotation_token", false),
        last_annotation_token: r.token(f, "last_annotation_token", false),
    }
}

pub(crate) fn parse_annotation(r: &Rec<'_>, f: &mut Findings) -> Annotation {
    r.floats(f, "translation", 3);
    r.floats(f, "size", 3);
    r.quaternion(f, "rotation");
    r.integer(f, "num_lidar_pts", 0);
    r.integer(f, "num_radar_pts", 0);
    Annotation {
        index: r.index,
        token: own_token(r, f),
        sample_token: r.token(f, "sample_token", false),
        instance_token: r.token(f, "instance_token", false),
        attribute_tokens: r.tokens(f, "attribute_tokens"),
        visibility_token: r.text(f, "visibility_token"),
        prev: r.token(f, "prev", true),
        next: r.token(f, "next", true),
    }
}
