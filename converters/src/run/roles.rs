//! The topic of each sensor role: the manifest's `[topics]` first, else the topic whose type
//! and name look like the role (what `inspect` reports); camera_info topics found beside their
//! images.

use super::manifest::RunManifest;
use irispath_ingest::role::SensorRole;
use irispath_ingest::Recording;
use std::collections::BTreeMap;

/// A role's topic and its connections in the recording.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RoleTopic {
    pub topic: String,
    /// Indices into the recording's connections.
    pub connections: Vec<usize>,
    /// Whether it was guessed (not given in the manifest).
    pub guessed: bool,
}

fn namespace(topic: &str) -> &str {
    topic.rsplit_once('/').map(|(ns, _)| ns).unwrap_or("")
}

/// Resolves every role present; returns notes about ambiguous guesses.
pub fn resolve_roles(
    rec: &Recording,
    manifest: &RunManifest,
) -> (BTreeMap<SensorRole, RoleTopic>, Vec<String>) {
    let mut notes = Vec::new();
    let mut by_topic: BTreeMap<String, (Vec<usize>, Option<SensorRole>)> = BTreeMap::new();
    for (ci, c) in rec.connections().iter().enumerate() {
        let e = by_topic.entry(c.info.topic.clone()).or_insert_with(|| {
            (
                Vec::new(),
                SensorRole::guess(&c.info.topic, &c.info.type_name),
            )
        });
        e.0.push(ci);
    }
    let mut roles = BTreeMap::new();
    for role in SensorRole::ALL {
        if role == SensorRole::CameraInfo {
            continue;
        }
        if let Some(topic) = manifest.topics.get(&role) {
            let connections = by_topic.get(topic).map(|e| e.0.clone()).unwrap_or_default();
            roles.insert(
                role,
                RoleTopic {
                    topic: topic.clone(),
                    connections,
                    guessed: false,
                },
            );
            continue;
        }
        let candidates: Vec<&String> = by_topic
            .iter()
            .filter(|(_, (_, r))| *r == Some(role))
            .map(|(t, _)| t)
            .collect();
        if let Some(first) = candidates.first() {
            if candidates.len() > 1 {
                notes.push(format!("role {}: several topics look like it ({}); using {first} (set [topics] {} to choose)", role.name(), candidates.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", "), role.name()));
            }
            roles.insert(
                role,
                RoleTopic {
                    topic: (*first).clone(),
                    connections: by_topic[*first].0.clone(),
                    guessed: true,
                },
            );
        }
    }
    (roles, notes)
}

/// The camera_info topic of a camera role: the manifest's `[camera_info]`, else the
/// CameraInfo topic in the image topic's namespace (`/camera/rgb/image_raw` ->
/// `/camera/rgb/camera_info`).
pub fn camera_info_topic(
    rec: &Recording,
    manifest: &RunManifest,
    role: SensorRole,
    image_topic: &str,
) -> Option<String> {
    if let Some(t) = manifest.camera_info.get(&role) {
        return Some(t.clone());
    }
    let mut ns = namespace(image_topic);
    // `/camera/rgb/image_raw/compressed` lives one level deeper.
    if image_topic.ends_with("/compressed") {
        ns = namespace(ns);
    }
    rec.connections()
        .iter()
        .filter(|c| c.info.type_name.short() == "CameraInfo" && namespace(&c.info.topic) == ns)
        .map(|c| c.info.topic.clone())
        .next()
}
