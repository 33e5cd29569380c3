//! The 13 tables the devkit loads, read into compact records (fields that are missing or
//! mistyped are None, and reported).

use std::collections::BTreeMap;

use crate::problem::Findings;
use crate::tree::Tree;

use super::json::for_each_record;
use super::records::*;
use super::schema::{describe, field_record, Rec};
use super::tokens::{index_tokens, Keyed};

const CHECK_TABLE: &str = "nuScenes tables";

/// One table as loaded.
#[derive(Debug)]
pub(crate) struct Table<T> {
    /// Table name ("sample_data").
    pub name: &'static str,
    /// Its file ("v1.0-mini/sample_data.json").
    pub path: String,
    /// The records that were JSON objects.
    pub records: Vec<T>,
    /// Whether the whole file was read as a JSON list (references into it are checked only then).
    pub loaded: bool,
    by_token: BTreeMap<String, usize>,
}

impl<T: Keyed> Table<T> {
    /// The record with `token`.
    pub fn get(&self, token: &str) -> Option<&T> {
        self.by_token.get(token).and_then(|&i| self.records.get(i))
    }

    /// Whether a record has `token`.
    pub fn has(&self, token: &str) -> bool {
        self.by_token.contains_key(token)
    }

    /// The problem record naming field `name` of `record`.
    pub fn field(&self, record: &T, name: &str) -> Option<String> {
        field_record(self.name, record.index(), name)
    }
}

/// Every table of one version.
#[derive(Debug)]
pub(crate) struct Tables {
    pub attribute: Table<Named>,
    pub calibrated_sensor: Table<CalibratedSensor>,
    pub category: Table<Named>,
    pub ego_pose: Table<EgoPose>,
    pub instance: Table<Instance>,
    pub log: Table<Log>,
    pub map: Table<MapRecord>,
    pub sample: Table<Sample>,
    pub sample_annotation: Table<Annotation>,
    pub sample_data: Table<SampleData>,
    pub scene: Table<Scene>,
    pub sensor: Table<Sensor>,
    pub visibility: Table<Named>,
}

/// Loads the tables of `version`.
pub(crate) fn load_tables(tree: &Tree, version: &str, findings: &mut Findings) -> Tables {
    Tables {
        attribute: load(tree, version, "attribute", parse_attribute, findings),
        calibrated_sensor: load(
            tree,
            version,
            "calibrated_sensor",
            parse_calibrated_sensor,
            findings,
        ),
        category: load(tree, version, "category", parse_category, findings),
        ego_pose: load(tree, version, "ego_pose", parse_ego_pose, findings),
        instance: load(tree, version, "instance", parse_instance, findings),
        log: load(tree, version, "log", parse_log, findings),
        map: load(tree, version, "map", parse_map, findings),
        sample: load(tree, version, "sample", parse_sample, findings),
        sample_annotation: load(
            tree,
            version,
            "sample_annotation",
            parse_annotation,
            findings,
        ),
        sample_data: load(tree, version, "sample_data", parse_sample_data, findings),
        scene: load(tree, version, "scene", parse_scene, findings),
        sensor: load(tree, version, "sensor", parse_sensor, findings),
        visibility: load(tree, version, "visibility", parse_visibility, findings),
    }
}

fn load<T: Keyed>(
    tree: &Tree,
    version: &str,
    name: &'static str,
    parse: fn(&Rec<'_>, &mut Findings) -> T,
    findings: &mut Findings,
) -> Table<T> {
    let path = format!("{version}/{name}.json");
    let mut records = Vec::new();
    let result = for_each_record(tree, &path, |index, value| {
        findings.records_checked += 1;
        match value.as_object() {
            Some(obj) => records.push(parse(
                &Rec {
                    table: name,
                    path: &path,
                    index,
                    obj,
                },
                findings,
            )),
            None => findings.add(
                CHECK_TABLE,
                &path,
                Some(format!("{name}[{index}]")),
                "a JSON object",
                describe(&value),
            ),
        }
    });
    let loaded = match result {
        Ok(_) => {
            findings.files_checked += 1;
            true
        }
        Err(e) => {
            let expected =
                format!("a JSON list of {name} records (the devkit loads all 13 tables)");
            findings.add(CHECK_TABLE, &path, None, expected, e.to_string());
            false
        }
    };
    let by_token = index_tokens(name, &path, &records, findings);
    Table {
        name,
        path,
        records,
        loaded,
        by_token,
    }
}

impl Tables {
    /// The sensor of a sample_data, through its calibrated_sensor.
    pub fn sensor_of(&self, sd: &SampleData) -> Option<&Sensor> {
        let cs = self
            .calibrated_sensor
            .get(sd.calibrated_sensor_token.as_deref()?)?;
        self.sensor.get(cs.sensor_token.as_deref()?)
    }

    /// The sample of a sample_data.
    pub fn sample_of(&self, sd: &SampleData) -> Option<&Sample> {
        self.sample.get(sd.sample_token.as_deref()?)
    }

    /// The scene token of a sample_data, through its sample.
    pub fn scene_of(&self, sd: &SampleData) -> Option<&str> {
        self.sample_of(sd)?.scene_token.as_deref()
    }

    /// The log of a sample_data, through its sample and scene.
    pub fn log_of(&self, sd: &SampleData) -> Option<&Log> {
        let scene = self.scene.get(self.scene_of(sd)?)?;
        self.log.get(scene.log_token.as_deref()?)
    }
}
