//! Foreign tokens: every one resolves in the table it names; every log is in some map.

use std::collections::BTreeSet;

use crate::problem::{rec, Findings};

use super::tables::{Table, Tables};
use super::tokens::Keyed;

const CHECK_REF: &str = "nuScenes token references";
const CHECK_MAP: &str = "nuScenes maps";

/// Reports `token` (field `field` of `record` in `from`) when it is in no record of `to`.
fn resolve<S: Keyed, T: Keyed>(
    findings: &mut Findings,
    from: &Table<S>,
    record: &S,
    field: &str,
    token: Option<&str>,
    to: &Table<T>,
) {
    let Some(token) = token.filter(|t| !t.is_empty()) else {
        return;
    };
    if to.loaded && !to.has(token) {
        findings.add(
            CHECK_REF,
            &from.path,
            from.field(record, field),
            format!("a token of {}.json", to.name),
            format!("'{token}', in no {} record", to.name),
        );
    }
}

/// Checks every foreign token of every table.
pub(crate) fn check_references(t: &Tables, f: &mut Findings) {
    for r in &t.calibrated_sensor.records {
        resolve(
            f,
            &t.calibrated_sensor,
            r,
            "sensor_token",
            r.sensor_token.as_deref(),
            &t.sensor,
        );
    }
    let sd = &t.sample_data;
    for r in &sd.records {
        resolve(
            f,
            sd,
            r,
            "sample_token",
            r.sample_token.as_deref(),
            &t.sample,
        );
        resolve(
            f,
            sd,
            r,
            "ego_pose_token",
            r.ego_pose_token.as_deref(),
            &t.ego_pose,
        );
        resolve(
            f,
            sd,
            r,
            "calibrated_sensor_token",
            r.calibrated_sensor_token.as_deref(),
            &t.calibrated_sensor,
        );
        resolve(f, sd, r, "prev", r.prev.as_deref(), sd);
        resolve(f, sd, r, "next", r.next.as_deref(), sd);
    }
    for r in &t.sample.records {
        resolve(
            f,
            &t.sample,
            r,
            "scene_token",
            r.scene_token.as_deref(),
            &t.scene,
        );
        resolve(f, &t.sample, r, "prev", r.prev.as_deref(), &t.sample);
        resolve(f, &t.sample, r, "next", r.next.as_deref(), &t.sample);
    }
    for r in &t.scene.records {
        resolve(f, &t.scene, r, "log_token", r.log_token.as_deref(), &t.log);
        resolve(
            f,
            &t.scene,
            r,
            "first_sample_token",
            r.first_sample_token.as_deref(),
            &t.sample,
        );
        resolve(
            f,
            &t.scene,
            r,
            "last_sample_token",
            r.last_sample_token.as_deref(),
            &t.sample,
        );
    }
    for r in &t.map.records {
        for token in r.log_tokens.iter().flatten() {
            resolve(f, &t.map, r, "log_tokens", Some(token), &t.log);
        }
    }
    for r in &t.instance.records {
        resolve(
            f,
            &t.instance,
            r,
            "category_token",
            r.category_token.as_deref(),
            &t.category,
        );
        resolve(
            f,
            &t.instance,
            r,
            "first_annotation_token",
            r.first_annotation_token.as_deref(),
            &t.sample_annotation,
        );
        resolve(
            f,
            &t.instance,
            r,
            "last_annotation_token",
            r.last_annotation_token.as_deref(),
            &t.sample_annotation,
        );
    }
    let ann = &t.sample_annotation;
    for r in &ann.records {
        resolve(
            f,
            ann,
            r,
            "sample_token",
            r.sample_token.as_deref(),
            &t.sample,
        );
        resolve(
            f,
            ann,
            r,
            "instance_token",
            r.instance_token.as_deref(),
            &t.instance,
        );
        for token in r.attribute_tokens.iter().flatten() {
            resolve(f, ann, r, "attribute_tokens", Some(token), &t.attribute);
        }
        resolve(
            f,
            ann,
            r,
            "visibility_token",
            r.visibility_token.as_deref(),
            &t.visibility,
        );
        resolve(f, ann, r, "prev", r.prev.as_deref(), ann);
        resolve(f, ann, r, "next", r.next.as_deref(), ann);
    }
}

/// An empty map table fails the devkit; every log must be in some map's log_tokens.
pub(crate) fn check_maps(t: &Tables, f: &mut Findings) {
    if !t.map.loaded {
        return;
    }
    if t.map.records.is_empty() {
        f.add(
            CHECK_MAP,
            &t.map.path,
            None,
            "at least one map (the devkit fails on an empty map table)",
            "no records",
        );
    }
    let mapped: BTreeSet<&str> = t
        .map
        .records
        .iter()
        .flat_map(|m| m.log_tokens.iter().flatten())
        .map(String::as_str)
        .collect();
    for log in &t.log.records {
        if let Some(token) = log.token.as_deref().filter(|tok| !mapped.contains(tok)) {
            f.add(
                CHECK_MAP,
                &t.log.path,
                rec(format!("token {token}")),
                "a log listed in some map's log_tokens",
                "in no map",
            );
        }
    }
}
