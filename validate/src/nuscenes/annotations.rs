//! Instances and their annotation chains (empty tables when a release has no annotations).

use std::collections::BTreeMap;

use crate::problem::Findings;

use super::chains::{check_chain, Chain, Link};
use super::tables::Tables;

const CHECK_INSTANCE: &str = "nuScenes instances";

/// Checks each instance's chain of sample_annotation records.
pub(crate) fn check_instances(t: &Tables, f: &mut Findings) {
    let mut by_instance: BTreeMap<&str, Vec<Link<'_>>> = BTreeMap::new();
    for a in &t.sample_annotation.records {
        let (Some(token), Some(instance), Some(prev), Some(next)) = (
            a.token.as_deref(),
            a.instance_token.as_deref(),
            a.prev.as_deref(),
            a.next.as_deref(),
        ) else {
            continue;
        };
        by_instance.entry(instance).or_default().push(Link {
            index: a.index,
            token,
            prev,
            next,
            timestamp: None,
        });
    }
    let in_table = |token: &str| t.sample_annotation.has(token);
    for instance in &t.instance.records {
        let Some(token) = instance.token.as_deref() else {
            continue;
        };
        let members = by_instance
            .get(token)
            .map(Vec::as_slice)
            .unwrap_or_default();
        let chain = Chain {
            table: t.sample_annotation.name,
            path: &t.sample_annotation.path,
            label: format!("annotation chain of instance {token}"),
            in_table: &in_table,
        };
        let order = if members.is_empty() {
            Vec::new()
        } else {
            check_chain(&chain, members, f)
        };
        let ends = [
            (
                "first_annotation_token",
                order.first(),
                &instance.first_annotation_token,
            ),
            (
                "last_annotation_token",
                order.last(),
                &instance.last_annotation_token,
            ),
        ];
        for (name, end, stated) in ends {
            if let (Some(end), Some(stated)) = (end, stated.as_deref()) {
                if stated != *end {
                    f.add(
                        CHECK_INSTANCE,
                        &t.instance.path,
                        t.instance.field(instance, name),
                        format!("an end of its annotation chain ({end})"),
                        format!("'{stated}'"),
                    );
                }
            }
        }
        if let Some(n) = instance
            .nbr_annotations
            .filter(|n| usize::try_from(*n).ok() != Some(members.len()))
        {
            f.add(
                CHECK_INSTANCE,
                &t.instance.path,
                t.instance.field(instance, "nbr_annotations"),
                format!("{} (the annotations of this instance)", members.len()),
                n.to_string(),
            );
        }
    }
}
