//! The JSON Schema of the calibration YAML (schemas/calibration.schema.json), checked on
//! load so that every problem of a file is reported at once, each with its key path.

use std::sync::OnceLock;

use serde_json::Value as Json;
use serde_yaml::Value;

use crate::{CalibError, Calibration};

/// schemas/calibration.schema.json, bundled.
pub const CALIBRATION_SCHEMA: &str = include_str!("../../../../schemas/calibration.schema.json");

fn validator() -> Option<&'static jsonschema::Validator> {
    static COMPILED: OnceLock<Option<jsonschema::Validator>> = OnceLock::new();
    COMPILED
        .get_or_init(|| {
            let schema: Json = serde_json::from_str(CALIBRATION_SCHEMA).ok()?;
            jsonschema::validator_for(&schema).ok()
        })
        .as_ref()
}

/// Every schema problem of a calibration YAML text, sorted, as `key: message` (`(top
/// level)` for the document itself). A text that is not YAML is an error.
pub fn check_yaml(text: &str) -> Result<Vec<String>, CalibError> {
    let value: Value = serde_yaml::from_str(text).map_err(|e| CalibError::YamlSyntax {
        message: e.to_string(),
    })?;
    let doc = serde_json::to_value(&value).map_err(|e| CalibError::Yaml {
        path: "(top level)".to_owned(),
        message: format!("not representable as JSON ({e}); keys must be strings"),
    })?;
    let Some(v) = validator() else {
        return Ok(vec![
            "(schema): the bundled schema does not compile (internal error)".to_owned(),
        ]);
    };
    let mut out: Vec<String> = v
        .iter_errors(&doc)
        .map(|e| {
            let key = pointer_to_key(&e.instance_path().to_string());
            format!("{key}: {e}")
        })
        .collect();
    out.sort();
    out.dedup();
    Ok(out)
}

/// Reads a calibration YAML as [`read_yaml`](super::read_yaml) does, after checking it
/// against the schema: a text that breaks the schema fails with every problem at once
/// ([`CalibError::Schema`]); one that passes it gets the reader's own checks.
pub fn load_yaml(text: &str) -> Result<Calibration, CalibError> {
    let problems = check_yaml(text)?;
    if !problems.is_empty() {
        return Err(CalibError::Schema { problems });
    }
    super::read_yaml(text)
}

/// `/transforms/2/rotation` as `transforms[2].rotation`.
fn pointer_to_key(pointer: &str) -> String {
    let mut key = String::new();
    for part in pointer.split('/').filter(|p| !p.is_empty()) {
        let part = part.replace("~1", "/").replace("~0", "~");
        if part.chars().all(|c| c.is_ascii_digit()) {
            key.push_str(&format!("[{part}]"));
        } else {
            if !key.is_empty() {
                key.push('.');
            }
            key.push_str(&part);
        }
    }
    if key.is_empty() {
        "(top level)".to_owned()
    } else {
        key
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_schema_compiles() {
        assert!(super::validator().is_some());
    }
}
