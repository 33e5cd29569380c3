//! The JSON Schemas of schemas/ (run manifest, run metadata), compiled once and used to
//! report every problem of a document at once; [`BundledSchema`] and [`toml_document`] serve
//! every TOML file checked this way (run.toml, release.toml).

use crate::problem::Problem;
use serde_json::Value;
use std::sync::OnceLock;

/// The run manifest schema (schemas/run-manifest.schema.json).
pub const RUN_MANIFEST_SCHEMA: &str = include_str!("../../../schemas/run-manifest.schema.json");
/// The run metadata schema (schemas/run-metadata.schema.json).
pub const RUN_METADATA_SCHEMA: &str = include_str!("../../../schemas/run-metadata.schema.json");

/// A JSON Schema bundled with the binary, compiled on first use; checking a document reports
/// every problem at once, each with its key path (`release.version`, `runs[1]`).
pub struct BundledSchema {
    text: &'static str,
    compiled: OnceLock<Option<jsonschema::Validator>>,
}

impl BundledSchema {
    /// The schema of `text` (compiled when first used).
    pub const fn new(text: &'static str) -> BundledSchema {
        BundledSchema {
            text,
            compiled: OnceLock::new(),
        }
    }

    fn validator(&self) -> Option<&jsonschema::Validator> {
        self.compiled
            .get_or_init(|| {
                let schema: Value = serde_json::from_str(self.text).ok()?;
                jsonschema::validator_for(&schema).ok()
            })
            .as_ref()
    }

    /// Whether the schema text compiles (the bundled schemas are tested to).
    pub fn compiles(&self) -> bool {
        self.validator().is_some()
    }

    /// Every problem of `doc`, sorted; `prefix` is prepended to every key path.
    pub fn check(&self, doc: &Value, prefix: &str) -> Vec<Problem> {
        let Some(v) = self.validator() else {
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
}

/// Parses TOML text into JSON for schema checking (datetimes become RFC 3339 strings, TOML
/// dates `YYYY-MM-DD`); a syntax error is one problem naming its line.
pub fn toml_document(text: &str) -> Result<Value, Vec<Problem>> {
    let value: toml::Value = toml::from_str(text).map_err(|e| {
        let at = e
            .span()
            .map(|s| {
                format!(
                    "line {}",
                    text[..s.start.min(text.len())].lines().count().max(1)
                )
            })
            .unwrap_or_else(|| "(document)".into());
        vec![Problem::new(at, format!("valid TOML ({})", e.message()))]
    })?;
    Ok(toml_to_json(&value))
}

/// Converts TOML to JSON (datetimes become RFC 3339 strings).
pub fn toml_to_json(v: &toml::Value) -> Value {
    match v {
        toml::Value::String(s) => Value::String(s.clone()),
        toml::Value::Integer(i) => Value::from(*i),
        toml::Value::Float(f) => serde_json::Number::from_f64(*f)
            .map(Value::Number)
            .unwrap_or(Value::Null),
        toml::Value::Boolean(b) => Value::Bool(*b),
        toml::Value::Datetime(d) => Value::String(d.to_string()),
        toml::Value::Array(a) => Value::Array(a.iter().map(toml_to_json).collect()),
        toml::Value::Table(t) => Value::Object(
            t.iter()
                .map(|(k, v)| (k.clone(), toml_to_json(v)))
                .collect(),
        ),
    }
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

static MANIFEST: BundledSchema = BundledSchema::new(RUN_MANIFEST_SCHEMA);
static METADATA: BundledSchema = BundledSchema::new(RUN_METADATA_SCHEMA);

/// Problems of a manifest document.
pub fn check_manifest(doc: &Value) -> Vec<Problem> {
    MANIFEST.check(doc, "")
}

/// Problems of a metadata document (keys prefixed `metadata.`).
pub fn check_metadata(doc: &Value) -> Vec<Problem> {
    METADATA.check(doc, "metadata")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_compile() {
        assert!(MANIFEST.compiles());
        assert!(METADATA.compiles());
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
