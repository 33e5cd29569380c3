//! The JSON Schemas of schemas/ (run manifest, run metadata), compiled once and used to
//! report every problem of a document at once.

use crate::problem::Problem;
use serde_json::Value;
use std::sync::OnceLock;

/// The run manifest schema (schemas/run-manifest.schema.json).
pub const RUN_MANIFEST_SCHEMA: &str = include_str!("../../../schemas/run-manifest.schema.json");
/// The run metadata schema (schemas/run-metadata.schema.json).
pub const RUN_METADATA_SCHEMA: &str = include_str!("../../../schemas/run-metadata.schema.json");

fn compiled(
    text: &'static str,
    cell: &'static OnceLock<Option<jsonschema::Validator>>,
) -> Option<&'static jsonschema::Validator> {
    cell.get_or_init(|| {
        let schema: Value = serde_json::from_str(text).ok()?;
        jsonschema::validator_for(&schema).ok()
    })
    .as_ref()
}

/// Validates `doc` against a schema; `prefix` is prepended to every key path.
fn validate(
    text: &'static str,
    cell: &'static OnceLock<Option<jsonschema::Validator>>,
    doc: &Value,
    prefix: &str,
) -> Vec<Problem> {
    let Some(v) = compiled(text, cell) else {
        // The bundled schemas are tested to compile (tests::schemas_compile).
        return vec![Problem::new(
            prefix,
            "a valid bundled schema (internal error)",
        )];
    };
    let mut out: Vec<Problem> = v
        .iter_errors(doc)
        .map(|e| {
            let path = e.instance_path().to_string();
            let key = json_pointer_to_key(prefix, &path);
            Problem::new(key, format!("expected {}", describe(&e.to_string())))
        })
        .collect();
    out.sort();
    out.dedup();
    out
}

fn describe(message: &str) -> String {
    // jsonschema's messages read "<value> is not one of ..."; keep them, they name both sides.
    message.to_string()
}

fn json_pointer_to_key(prefix: &str, pointer: &str) -> String {
    let mut key = prefix.to_string();
    for part in pointer.split('/').filter(|p| !p.is_empty()) {
        if part.chars().all(|c| c.is_ascii_digit()) {
            key.push_str(&format!("[{part}]"));
        } else {
            if !key.is_empty() {
                key.push('.');
            }
            key.push_str(&part.replace("~1", "/").replace("~0", "~"));
        }
    }
    if key.is_empty() {
        "(document)".into()
    } else {
        key
    }
}

static MANIFEST: OnceLock<Option<jsonschema::Validator>> = OnceLock::new();
static METADATA: OnceLock<Option<jsonschema::Validator>> = OnceLock::new();

/// Problems of a manifest document.
pub fn check_manifest(doc: &Value) -> Vec<Problem> {
    validate(RUN_MANIFEST_SCHEMA, &MANIFEST, doc, "")
}

/// Problems of a metadata document (keys prefixed `metadata.`).
pub fn check_metadata(doc: &Value) -> Vec<Problem> {
    validate(RUN_METADATA_SCHEMA, &METADATA, doc, "metadata")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_compile() {
        assert!(compiled(RUN_MANIFEST_SCHEMA, &MANIFEST).is_some());
        assert!(compiled(RUN_METADATA_SCHEMA, &METADATA).is_some());
    }

    #[test]
    fn every_problem_is_reported_with_its_key() {
        let doc = serde_json::json!({"start_local": "2024-03-14T19:42:10Z", "driver_id": "D02", "temperature_c": 99, "weather": "sunny", "lighting": "night"});
        let p = check_metadata(&doc);
        let keys: Vec<&str> = p.iter().map(|p| p.key.as_str()).collect();
        assert!(keys.contains(&"metadata.start_local"), "{p:?}");
        assert!(keys.contains(&"metadata.weather"), "{p:?}");
        assert!(keys.contains(&"metadata.temperature_c"), "{p:?}");
        assert!(
            p.iter()
                .any(|x| x.key == "metadata" && x.message.contains("route_id")),
            "{p:?}"
        );
        assert!(p.iter().any(|x| x.message.contains("\"sunny\"")), "{p:?}");
    }
}
