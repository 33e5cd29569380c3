//! croissant.json (Croissant 1.1, MLCommons): the required dataset fields, each FileObject's
//! sha256 against the bag's bytes, and each RecordSet field's column in its Parquet files.

use std::collections::BTreeMap;

use serde_json::Value;

use super::bagit::Bag;
use super::hashing::{Algorithm, Digests};
use super::report::{check, Problems};
use super::tables::{Summaries, Summary};

/// The dataset card's file name (a tag file).
pub const CROISSANT_JSON: &str = "croissant.json";
/// What `conformsTo` must say.
const CONFORMS_TO: &str = "http://mlcommons.org/croissant/1.1";
const REQUIRED: [&str; 8] = [
    "@context",
    "@type",
    "conformsTo",
    "name",
    "description",
    "license",
    "url",
    "creator",
];
const DATE_PUBLISHED: &str = "datePublished";
const PARQUET: &str = "application/x-parquet";

/// Checks croissant.json; `fast` leaves out the hashes and the Parquet columns, which come from
/// the summaries of the bag's Parquet files.
pub fn check_croissant(bag: &Bag, summaries: &Summaries, fast: bool, p: &mut Problems) {
    let path = CROISSANT_JSON;
    let Some(bytes) = bag.tags.get(path) else {
        p.add(
            check::CROISSANT,
            path,
            "missing (a release carries its Croissant card)",
        );
        return;
    };
    let doc: Value = match serde_json::from_slice(bytes) {
        Ok(doc) => doc,
        Err(e) => return p.add(check::CROISSANT, path, format!("not JSON: {e}")),
    };
    let Some(obj) = doc.as_object() else {
        return p.add(check::CROISSANT, path, "not a JSON object");
    };
    for key in REQUIRED.iter().chain([&DATE_PUBLISHED]) {
        match obj.get(*key) {
            None | Some(Value::Null) => p.add(
                check::CROISSANT,
                path,
                format!("required field {key} missing"),
            ),
            Some(Value::String(s)) if s.trim().is_empty() => p.add(
                check::CROISSANT,
                path,
                format!("required field {key} empty"),
            ),
            _ => {}
        }
    }
    if let Some(t) = obj.get("@type") {
        if !has_string(t, |s| {
            s == "sc:Dataset" || s.ends_with("schema.org/Dataset")
        }) {
            p.add(
                check::CROISSANT,
                path,
                format!("@type must be sc:Dataset, found {t}"),
            );
        }
    }
    if let Some(c) = obj.get("conformsTo") {
        if !has_string(c, |s| s == CONFORMS_TO) {
            p.add(
                check::CROISSANT,
                path,
                format!("conformsTo must be {CONFORMS_TO}, found {c}"),
            );
        }
    }
    if obj.get("@context").is_some_and(|c| !c.is_object()) {
        p.add(check::CROISSANT, path, "@context must be an object");
    }
    let distribution = items(obj.get("distribution"));
    let mut sources: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (i, item) in distribution.iter().enumerate() {
        let at = format!("distribution[{i}]");
        let id = item
            .get("@id")
            .and_then(Value::as_str)
            .unwrap_or_default()
            .to_string();
        if id.is_empty() {
            p.add(check::CROISSANT, path, format!("{at}: no @id"));
        }
        let format = item
            .get("encodingFormat")
            .and_then(Value::as_str)
            .unwrap_or_default();
        if format.is_empty() {
            p.add(
                check::CROISSANT,
                path,
                format!("{at} ({id}): no encodingFormat"),
            );
        }
        let kind = item
            .get("@type")
            .and_then(Value::as_str)
            .unwrap_or_default();
        if kind.ends_with("FileObject") {
            let Some(url) = item.get("contentUrl").and_then(Value::as_str) else {
                p.add(
                    check::CROISSANT,
                    path,
                    format!("{at} ({id}): FileObject without contentUrl"),
                );
                continue;
            };
            if url.contains("://") {
                continue;
            }
            let file = url.trim_start_matches("./").to_string();
            check_file_object(bag, &file, item, &id, fast, p);
            if format == PARQUET {
                sources.insert(id, vec![file]);
            }
        } else if kind.ends_with("FileSet") {
            let includes: Vec<String> = items(item.get("includes"))
                .iter()
                .filter_map(|v| v.as_str().map(|s| s.trim_start_matches("./").to_string()))
                .collect();
            if includes.is_empty() {
                p.add(
                    check::CROISSANT,
                    path,
                    format!("{at} ({id}): FileSet without includes"),
                );
            }
            let matched: Vec<String> = bag
                .files
                .keys()
                .filter(|f| {
                    includes
                        .iter()
                        .any(|g| glob_match(g.as_bytes(), f.as_bytes()))
                })
                .cloned()
                .collect();
            if matched.is_empty() && !includes.is_empty() {
                p.add(
                    check::CROISSANT,
                    path,
                    format!("{at} ({id}): no file of the bag matches {includes:?}"),
                );
            }
            if format == PARQUET {
                sources.insert(id, matched);
            }
        } else {
            p.add(
                check::CROISSANT,
                path,
                format!("{at} ({id}): @type must be cr:FileObject or cr:FileSet, found {kind:?}"),
            );
        }
    }
    if fast {
        return;
    }
    check_record_sets(obj.get("recordSet"), &sources, summaries, p);
}

fn check_file_object(bag: &Bag, file: &str, item: &Value, id: &str, fast: bool, p: &mut Problems) {
    let Some(entry) = bag.files.get(file) else {
        return p.add(
            check::CROISSANT,
            file,
            format!("FileObject {id} names a file not in the bag"),
        );
    };
    let Some(sha) = item.get("sha256").and_then(Value::as_str) else {
        return p.add(
            check::CROISSANT,
            file,
            format!("FileObject {id} has no sha256"),
        );
    };
    if fast {
        return;
    }
    let digests = match (&entry.digests, bag.tags.get(file)) {
        (Some(d), _) => *d,
        (None, Some(bytes)) => Digests::of(bytes),
        (None, None) => {
            return p.add(
                check::CROISSANT,
                file,
                "could not be read to check its sha256",
            )
        }
    };
    let found = digests.hex(Algorithm::Sha256);
    if !found.eq_ignore_ascii_case(sha) {
        p.add(
            check::CROISSANT,
            file,
            format!("sha256 {found} in the bag, {sha} in FileObject {id}"),
        );
    }
}

fn check_record_sets(
    record_sets: Option<&Value>,
    sources: &BTreeMap<String, Vec<String>>,
    summaries: &Summaries,
    p: &mut Problems,
) {
    for set in items(record_sets) {
        let set_name = set
            .get("@id")
            .or_else(|| set.get("name"))
            .and_then(Value::as_str)
            .unwrap_or("?");
        for field in items(set.get("field")) {
            let field_name = field
                .get("@id")
                .or_else(|| field.get("name"))
                .and_then(Value::as_str)
                .unwrap_or("?");
            let Some(source) = field.get("source") else {
                continue;
            };
            let source_id = ["fileObject", "fileSet"]
                .iter()
                .find_map(|k| source.get(*k))
                .and_then(|s| s.get("@id"))
                .and_then(Value::as_str);
            let column = source
                .get("extract")
                .and_then(|e| e.get("column"))
                .and_then(Value::as_str);
            let (Some(source_id), Some(column)) = (source_id, column) else {
                continue;
            };
            let Some(files) = sources.get(source_id) else {
                continue;
            };
            for file in files {
                let found = match summaries.get(file) {
                    Some(Summary::Parquet(Ok(summary))) => Ok(&summary.columns),
                    Some(Summary::Parquet(Err(why))) => Err(why.clone()),
                    _ => Err("not read (too large, or not under data/)".to_string()),
                };
                match found {
                    Ok(names) if names.iter().any(|n| n == column) => {}
                    Ok(names) => p.add(
                        check::CROISSANT,
                        file,
                        format!("RecordSet {set_name} field {field_name}: no column {column:?} (columns: {})", names.join(", ")),
                    ),
                    Err(why) => p.add(check::CROISSANT, file, format!("RecordSet {set_name}: Parquet file unreadable: {why}")),
                }
            }
        }
    }
}

fn items(value: Option<&Value>) -> Vec<&Value> {
    match value {
        Some(Value::Array(items)) => items.iter().collect(),
        Some(Value::Null) | None => Vec::new(),
        Some(other) => vec![other],
    }
}

fn has_string(value: &Value, accept: impl Fn(&str) -> bool) -> bool {
    match value {
        Value::String(s) => accept(s),
        Value::Array(items) => items.iter().any(|v| v.as_str().is_some_and(&accept)),
        _ => false,
    }
}

/// Glob: `**` any run of characters, `*` any run without '/', `?` one character but '/'.
fn glob_match(pattern: &[u8], text: &[u8]) -> bool {
    match pattern.first() {
        None => text.is_empty(),
        Some(b'*') if pattern.get(1) == Some(&b'*') => {
            let rest = &pattern[2..];
            let rest = rest.strip_prefix(b"/").filter(|_| true).unwrap_or(rest);
            (0..=text.len())
                .any(|i| glob_match(rest, &text[i..]) || glob_match(&pattern[2..], &text[i..]))
        }
        Some(b'*') => {
            let rest = &pattern[1..];
            for i in 0..=text.len() {
                if glob_match(rest, &text[i..]) {
                    return true;
                }
                if text.get(i) == Some(&b'/') {
                    break;
                }
            }
            false
        }
        Some(b'?') => {
            text.first().is_some_and(|&c| c != b'/') && glob_match(&pattern[1..], &text[1..])
        }
        Some(&c) => text.first() == Some(&c) && glob_match(&pattern[1..], &text[1..]),
    }
}

#[cfg(test)]
mod tests {
    use super::glob_match;

    #[test]
    fn globs() {
        let m = |p: &str, t: &str| glob_match(p.as_bytes(), t.as_bytes());
        assert!(m(
            "data/labels/*/*.parquet",
            "data/labels/run_id=a/part-0.parquet"
        ));
        assert!(!m(
            "data/labels/*.parquet",
            "data/labels/run_id=a/part-0.parquet"
        ));
        assert!(m("data/**/*.png", "data/pairs/run_id=a/ir/1.png"));
        assert!(m("data/**/*.png", "data/x.png"));
    }
}
