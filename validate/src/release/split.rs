//! A split release: its parts share one Bag-Group-Identifier and their Bag-Counts "K of N"
//! number them 1..N, each once. Missing parts are reported when several parts are given.

use std::collections::BTreeMap;

use super::bagit::{BagInfo, BAG_INFO};
use super::report::{check, Problems, ReleaseProblem};

/// Compares the parts given; `parts` is (part, its bag-info).
pub fn check_split(parts: &[(&str, &BagInfo)]) -> Vec<ReleaseProblem> {
    let mut out = Vec::new();
    let split = parts.len() > 1 || parts.iter().any(|(_, i)| i.group.is_some());
    if !split {
        return out;
    }
    let first = parts[0].0;
    let mut p = Problems::new(first);
    let groups: BTreeMap<Option<&str>, Vec<&str>> =
        parts.iter().fold(BTreeMap::new(), |mut m, (part, info)| {
            m.entry(info.group.as_deref())
                .or_insert_with(Vec::new)
                .push(*part);
            m
        });
    let mut numbers: BTreeMap<u64, &str> = BTreeMap::new();
    let mut totals: BTreeMap<Option<u64>, Vec<&str>> = BTreeMap::new();
    for (part, info) in parts {
        let mut own = Problems::new(part);
        if parts.len() > 1 && info.group.is_none() {
            own.add(
                check::SPLIT,
                BAG_INFO,
                "no Bag-Group-Identifier in a part of a split release",
            );
        }
        match info.count {
            None if parts.len() > 1 => own.add(
                check::SPLIT,
                BAG_INFO,
                "no Bag-Count in a part of a split release",
            ),
            None => {}
            Some((k, n)) => {
                totals.entry(n).or_default().push(part);
                if let Some(other) = numbers.insert(k, part) {
                    own.add(
                        check::SPLIT,
                        BAG_INFO,
                        format!("Bag-Count {k} also claimed by {other}"),
                    );
                }
            }
        }
        out.extend(own.into_vec());
    }
    if groups.len() > 1 {
        p.add(
            check::SPLIT,
            BAG_INFO,
            format!(
                "the parts name {} different Bag-Group-Identifiers: {:?}",
                groups.len(),
                groups
            ),
        );
    }
    if totals.len() > 1 {
        p.add(
            check::SPLIT,
            BAG_INFO,
            format!("the parts disagree on N in Bag-Count: {totals:?}"),
        );
    }
    if parts.len() > 1 {
        if let Some(Some(n)) = totals.keys().next().copied() {
            let missing: Vec<u64> = (1..=n).filter(|k| !numbers.contains_key(k)).collect();
            if !missing.is_empty() {
                p.add(
                    check::SPLIT,
                    BAG_INFO,
                    format!("parts {missing:?} of {n} not given"),
                );
            }
        }
    }
    out.extend(p.into_vec());
    out
}
