//! A split release: its parts share one Bag-Group-Identifier and their Bag-Counts "K of N"
//! number them 1..N, each once. Parts not given are problems, also when one part is given
//! alone, unless the user validates one part on purpose (`part_only`: then they are notes).

use std::collections::BTreeMap;

use super::bagit::{BagInfo, BAG_INFO};
use super::report::{check, Problems, ReleaseProblem};

/// Compares the parts given; `parts` is (part, its bag-info). Returns the problems and the
/// notes (the parts not given, with `part_only`).
pub fn check_split(
    parts: &[(&str, &BagInfo)],
    part_only: bool,
) -> (Vec<ReleaseProblem>, Vec<ReleaseProblem>) {
    let mut out = Vec::new();
    let split = parts.len() > 1
        || parts
            .iter()
            .any(|(_, i)| i.group.is_some() || i.count.is_some_and(|(_, n)| n != Some(1)));
    let Some(&(first, _)) = parts.first().filter(|_| split) else {
        return (out, Vec::new());
    };
    let mut p = Problems::new(first);
    let mut groups: BTreeMap<Option<&str>, Vec<&str>> = BTreeMap::new();
    let mut numbers: BTreeMap<u64, &str> = BTreeMap::new();
    let mut totals: BTreeMap<Option<u64>, Vec<&str>> = BTreeMap::new();
    for (part, info) in parts {
        groups.entry(info.group.as_deref()).or_default().push(part);
        let mut own = Problems::new(part);
        if info.group.is_none() {
            own.add(
                check::SPLIT,
                BAG_INFO,
                "no Bag-Group-Identifier in a part of a split release",
            );
        }
        match info.count {
            None => own.add(
                check::SPLIT,
                BAG_INFO,
                "no Bag-Count in a part of a split release",
            ),
            Some((k, n)) => {
                totals.entry(n).or_default().push(part);
                if let Some(other) = numbers.insert(k, part) {
                    let what = if other == *part {
                        "given twice".to_string()
                    } else {
                        format!("also given as {other}")
                    };
                    own.add(
                        check::SPLIT,
                        BAG_INFO,
                        format!(
                            "part {k} of the release is duplicated: {what} (Bag-Count {k} in both)"
                        ),
                    );
                }
            }
        }
        out.extend(own.into_vec());
    }
    if groups.len() > 1 {
        let named: Vec<String> = groups
            .iter()
            .map(|(g, parts)| format!("{} ({})", g.unwrap_or("none"), parts.join(", ")))
            .collect();
        p.add(
            check::SPLIT,
            BAG_INFO,
            format!(
                "the parts are of {} different groups (Bag-Group-Identifier): {}",
                groups.len(),
                named.join("; ")
            ),
        );
    }
    if totals.len() > 1 {
        let named: Vec<String> = totals
            .iter()
            .map(|(n, parts)| {
                let n = n.map_or_else(|| "?".to_string(), |n| n.to_string());
                format!("of {n} in {}", parts.join(", "))
            })
            .collect();
        p.add(
            check::SPLIT,
            BAG_INFO,
            format!(
                "inconsistent Bag-Count: the parts disagree on the number of parts ({})",
                named.join("; ")
            ),
        );
    }
    let mut notes = Problems::new(first);
    if let (1, Some(Some(n))) = (totals.len(), totals.keys().next().copied()) {
        let group = groups
            .keys()
            .find_map(|g| *g)
            .unwrap_or("the release")
            .to_string();
        for k in (1..=n).filter(|k| !numbers.contains_key(k)) {
            let message = format!("part {k} of {n} of {group} not given");
            if part_only {
                notes.add(
                    check::SPLIT,
                    BAG_INFO,
                    format!("{message} (--part-only: one part validated on purpose)"),
                );
            } else {
                p.add(check::SPLIT, BAG_INFO, message);
            }
        }
    }
    out.extend(p.into_vec());
    (out, notes.into_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(group: Option<&str>, k: u64, n: u64) -> BagInfo {
        BagInfo {
            oxum: None,
            group: group.map(String::from),
            count: Some((k, Some(n))),
        }
    }

    fn messages(found: &[ReleaseProblem]) -> Vec<String> {
        found
            .iter()
            .map(|p| format!("{}: {}", p.part, p.message))
            .collect()
    }

    #[test]
    fn missing_duplicated_foreign_and_inconsistent_parts() {
        let one = info(Some("g"), 1, 3);
        let (problems, notes) = check_split(&[("a", &one)], false);
        assert_eq!(
            messages(&problems),
            [
                "a: part 2 of 3 of g not given",
                "a: part 3 of 3 of g not given"
            ]
        );
        assert!(notes.is_empty());
        let (problems, notes) = check_split(&[("a", &one)], true);
        assert!(problems.is_empty(), "{problems:?}");
        assert_eq!(notes.len(), 2);
        let (problems, _) = check_split(&[("a", &one), ("b", &one)], false);
        assert!(messages(&problems)
            .iter()
            .any(|m| m.starts_with("b: part 1 of the release is duplicated")));
        let other = info(Some("h"), 2, 3);
        let (problems, _) = check_split(&[("a", &one), ("b", &other)], false);
        assert!(messages(&problems)
            .iter()
            .any(|m| m.contains("2 different groups") && m.contains("g (a); h (b)")));
        let four = info(Some("g"), 2, 4);
        let (problems, _) = check_split(&[("a", &one), ("b", &four)], false);
        assert!(messages(&problems)
            .iter()
            .any(|m| m.contains("inconsistent Bag-Count")));
        let whole = info(None, 1, 1);
        assert!(check_split(&[("a", &whole)], false).0.is_empty());
        let plain = BagInfo::default();
        assert!(check_split(&[("a", &plain)], false).0.is_empty());
    }
}
