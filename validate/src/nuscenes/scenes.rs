//! Scenes and their sample chains: from first_sample_token to last_sample_token, nbr_samples long.

use std::collections::BTreeMap;

use crate::problem::Findings;

use super::chains::{check_chain, Chain, Link};
use super::tables::Tables;

const CHECK_SCENE: &str = "nuScenes scenes";

/// Checks the sample chain of every scene against the scene record.
pub(crate) fn check_scenes(t: &Tables, f: &mut Findings) {
    let mut by_scene: BTreeMap<&str, Vec<Link<'_>>> = BTreeMap::new();
    for s in &t.sample.records {
        let (Some(token), Some(scene), Some(prev), Some(next)) = (
            s.token.as_deref(),
            s.scene_token.as_deref(),
            s.prev.as_deref(),
            s.next.as_deref(),
        ) else {
            continue;
        };
        by_scene.entry(scene).or_default().push(Link {
            index: s.index,
            token,
            prev,
            next,
            timestamp: s.timestamp,
        });
    }
    let in_table = |token: &str| t.sample.has(token);
    for scene in &t.scene.records {
        let Some(token) = scene.token.as_deref() else {
            continue;
        };
        let members = by_scene.get(token).map(Vec::as_slice).unwrap_or_default();
        if members.is_empty() {
            if t.sample.loaded {
                f.add(
                    CHECK_SCENE,
                    &t.scene.path,
                    t.scene.field(scene, "token"),
                    "samples whose scene_token is this scene",
                    "none",
                );
            }
            continue;
        }
        let chain = Chain {
            table: t.sample.name,
            path: &t.sample.path,
            label: format!("sample chain of scene {token}"),
            in_table: &in_table,
        };
        let order = check_chain(&chain, members, f);
        let ends = [
            (
                "first_sample_token",
                order.first(),
                &scene.first_sample_token,
            ),
            ("last_sample_token", order.last(), &scene.last_sample_token),
        ];
        for (name, end, stated) in ends {
            if let (Some(end), Some(stated)) = (end, stated.as_deref()) {
                if stated != *end {
                    let which = if name == "first_sample_token" {
                        "start"
                    } else {
                        "end"
                    };
                    f.add(
                        CHECK_SCENE,
                        &t.scene.path,
                        t.scene.field(scene, name),
                        format!("the {which} of its sample chain ({end})"),
                        format!("'{stated}'"),
                    );
                }
            }
        }
        if let Some(n) = scene
            .nbr_samples
            .filter(|n| usize::try_from(*n).ok() != Some(members.len()))
        {
            f.add(
                CHECK_SCENE,
                &t.scene.path,
                t.scene.field(scene, "nbr_samples"),
                format!("{} (the samples of this scene)", members.len()),
                n.to_string(),
            );
        }
    }
}
