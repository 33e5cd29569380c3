//! nuScenes v1.0, as `NuScenes(version, dataroot)` of nuscenes-devkit 1.2.0 loads and renders it:
//! `<dataroot>/{samples,sweeps,maps,<version>}`, `<version>/<table>.json` each a JSON list.

mod annotations;
mod chains;
mod ego;
mod files;
mod json;
mod keyframes;
mod metadata;
mod records;
mod refs;
mod scenes;
mod schema;
mod sensors;
mod tables;
mod tokens;

use std::path::Path;

use crate::problem::{Findings, ROOT_PATH};
use crate::report::Report;
use crate::tree::{Kind, Tree};
use crate::LAYOUT_NUSCENES;

const CHECK_LAYOUT: &str = "nuScenes layout";
const VERSION_PREFIX: &str = "v1.0-";
/// What the devkit's split helpers expect a version to end with.
const SPLIT_SUFFIXES: [&str; 3] = ["-trainval", "-mini", "-test"];

/// Validates a nuScenes dataroot. `version` None = every `v1.0-*` folder found (there must be
/// at least one).
pub fn validate_nuscenes(root: &Path, version: Option<&str>) -> Report {
    nuscenes_in(&Tree::new(root), version)
}

/// [`validate_nuscenes`] of a folder on disk or inside an archive.
pub(crate) fn nuscenes_in(tree: &Tree, version: Option<&str>) -> Report {
    let tree = tree.clone();
    let mut findings = Findings::default();
    let versions = match version {
        Some(v) => vec![v.to_string()],
        None => find_versions(&tree, &mut findings),
    };
    for version in &versions {
        check_version(&tree, version, &mut findings);
    }
    Report::from_findings(LAYOUT_NUSCENES, tree.shown_root(), findings)
}

fn find_versions(tree: &Tree, findings: &mut Findings) -> Vec<String> {
    let entries = match tree.list("") {
        Ok(entries) => entries,
        Err(e) => {
            findings.add(
                CHECK_LAYOUT,
                ROOT_PATH,
                None,
                "a readable dataroot folder",
                e.to_string(),
            );
            return Vec::new();
        }
    };
    let versions: Vec<String> = entries
        .into_iter()
        .filter(|e| e.kind == Kind::Dir && e.name.starts_with(VERSION_PREFIX))
        .map(|e| e.name)
        .collect();
    if versions.is_empty() {
        findings.add(
            CHECK_LAYOUT,
            ROOT_PATH,
            None,
            format!("at least one {VERSION_PREFIX}* folder holding the tables"),
            "none",
        );
    }
    versions
}

fn check_version(tree: &Tree, version: &str, findings: &mut Findings) {
    if !SPLIT_SUFFIXES
        .iter()
        .any(|suffix| version.ends_with(suffix))
    {
        findings.add(
            CHECK_LAYOUT,
            version,
            None,
            "a version ending in -trainval, -mini or -test (what the split helpers expect)",
            format!("'{version}'"),
        );
    }
    match tree.kind(version) {
        Some(Kind::Dir) => {}
        other => {
            let found = if other.is_none() {
                "missing"
            } else {
                "not a folder"
            };
            findings.add(
                CHECK_LAYOUT,
                version,
                None,
                "the version folder holding the 13 tables",
                found,
            );
            return;
        }
    }
    let tables = tables::load_tables(tree, version, findings);
    refs::check_references(&tables, findings);
    refs::check_maps(&tables, findings);
    sensors::check_sensors(&tables, findings);
    scenes::check_scenes(&tables, findings);
    chains::check_sample_data_chains(&tables, findings);
    annotations::check_instances(&tables, findings);
    keyframes::check_key_frames(&tables, findings);
    ego::check_ego_poses(&tables, findings);
    files::check_files(tree, &tables, findings);
    metadata::check_log_metadata(tree, version, &tables, findings);
}
