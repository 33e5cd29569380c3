//! Ego poses: one per sample_data, at its timestamp.

use std::collections::BTreeMap;

use crate::problem::{rec, Findings};

use super::tables::Tables;

const CHECK_EGO: &str = "nuScenes ego poses";

/// Each ego_pose is referenced by exactly one sample_data, with the same timestamp.
pub(crate) fn check_ego_poses(t: &Tables, f: &mut Findings) {
    if !t.sample_data.loaded {
        return;
    }
    let mut uses: BTreeMap<&str, usize> = BTreeMap::new();
    for sd in &t.sample_data.records {
        let Some(token) = sd.ego_pose_token.as_deref() else {
            continue;
        };
        *uses.entry(token).or_default() += 1;
        let Some(pose) = t.ego_pose.get(token) else {
            continue;
        };
        if let (Some(a), Some(b)) = (sd.timestamp, pose.timestamp) {
            if a != b {
                f.add(
                    CHECK_EGO,
                    &t.sample_data.path,
                    t.sample_data.field(sd, "ego_pose_token"),
                    format!("an ego_pose at the sample_data's timestamp {a}"),
                    format!("ego_pose timestamp {b}"),
                );
            }
        }
    }
    for pose in &t.ego_pose.records {
        let Some(token) = pose.token.as_deref() else {
            continue;
        };
        let count = uses.get(token).copied().unwrap_or(0);
        if count != 1 {
            f.add(
                CHECK_EGO,
                &t.ego_pose.path,
                rec(format!("token {token}")),
                "referenced by exactly one sample_data",
                format!("referenced by {count}"),
            );
        }
    }
}
