//! A YAML value together with its key path, so that every error can say where it is.

use serde_yaml::{Mapping, Value};

use crate::CalibError;

/// A value and the key path that leads to it (`transforms[2].rotation`).
pub(super) struct Node<'a> {
    pub value: &'a Value,
    pub path: String,
}

/// A mapping whose keys have been checked against the allowed ones.
pub(super) struct Map<'a> {
    mapping: &'a Mapping,
    path: String,
}

/// Joins a key path and a key.
pub(super) fn child_path(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

/// An error at `path`.
pub(super) fn error_at(path: &str, message: impl Into<String>) -> CalibError {
    CalibError::Yaml {
        path: if path.is_empty() {
            "(top level)".to_owned()
        } else {
            path.to_owned()
        },
        message: message.into(),
    }
}

/// What a YAML value is, in words.
fn kind(value: &Value) -> &'static str {
    match value {
        Value::Null => "nothing (null)",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Sequence(_) => "a list",
        Value::Mapping(_) => "a mapping",
        Value::Tagged(_) => "a tagged value",
    }
}

impl<'a> Node<'a> {
    /// An error at this node.
    pub fn error(&self, message: impl Into<String>) -> CalibError {
        error_at(&self.path, message)
    }

    /// The mapping at this node; every key must be a string among `allowed`.
    pub fn mapping(&self, allowed: &[&str]) -> Result<Map<'a>, CalibError> {
        let Value::Mapping(mapping) = self.value else {
            return Err(self.error(format!(
                "expected a mapping with keys {}, found {}",
                allowed.join(", "),
                kind(self.value)
            )));
        };
        for key in mapping.keys() {
            let Value::String(key) = key else {
                return Err(self.error(format!("keys must be strings, found {}", kind(key))));
            };
            if !allowed.contains(&key.as_str()) {
                return Err(error_at(
                    &child_path(&self.path, key),
                    format!("unknown key; expected one of {}", allowed.join(", ")),
                ));
            }
        }
        Ok(Map {
            mapping,
            path: self.path.clone(),
        })
    }

    /// The string at this node.
    pub fn string(&self, what: &str) -> Result<&'a str, CalibError> {
        match self.value {
            Value::String(s) => Ok(s),
            other => Err(self.error(format!("expected {what}, found {}", kind(other)))),
        }
    }

    /// The whole number at this node, in 1..=u32::MAX.
    pub fn positive_u32(&self, what: &str) -> Result<u32, CalibError> {
        let n = match self.value {
            Value::Number(n) => n.as_u64(),
            _ => None,
        };
        n.and_then(|n| u32::try_from(n).ok())
            .filter(|&n| n > 0)
            .ok_or_else(|| {
                self.error(format!(
                    "expected {what} (a whole number from 1 to {}), found {}",
                    u32::MAX,
                    describe(self.value)
                ))
            })
    }

    /// The list of finite numbers at this node; `expected` says how many (None: any count)
    /// and `what` what they are, for messages.
    pub fn numbers(&self, expected: Option<usize>, what: &str) -> Result<Vec<f64>, CalibError> {
        let describe_count = || match expected {
            Some(n) => format!("{n} numbers ({what})"),
            None => format!("a list of numbers ({what})"),
        };
        let Value::Sequence(items) = self.value else {
            return Err(self.error(format!(
                "expected {}, found {}",
                describe_count(),
                kind(self.value)
            )));
        };
        if let Some(n) = expected {
            if items.len() != n {
                return Err(self.error(format!(
                    "expected {}, found {}",
                    describe_count(),
                    items.len()
                )));
            }
        }
        items
            .iter()
            .enumerate()
            .map(|(i, item)| match item {
                Value::Number(n) => match n.as_f64() {
                    Some(v) if v.is_finite() => Ok(v),
                    _ => Err(self.error(format!("item {i} is not a finite number"))),
                },
                other => Err(self.error(format!(
                    "expected {}, item {i} is {}",
                    describe_count(),
                    kind(other)
                ))),
            })
            .collect()
    }

    /// The list at this node.
    pub fn sequence(&self, what: &str) -> Result<&'a [Value], CalibError> {
        match self.value {
            Value::Sequence(items) => Ok(items),
            other => Err(self.error(format!("expected {what}, found {}", kind(other)))),
        }
    }
}

/// A value described for a message: its kind, and the value itself where short.
fn describe(value: &Value) -> String {
    match value {
        Value::Number(n) => format!("{n}"),
        Value::String(s) => format!("the string {s:?}"),
        other => kind(other).to_owned(),
    }
}

impl<'a> Map<'a> {
    /// The node of `key`, if present.
    pub fn get(&self, key: &str) -> Option<Node<'a>> {
        self.mapping.get(key).map(|value| Node {
            value,
            path: child_path(&self.path, key),
        })
    }

    /// The node of `key`, or an error naming it and `what` was expected there.
    pub fn required(&self, key: &str, what: &str) -> Result<Node<'a>, CalibError> {
        self.get(key).ok_or_else(|| self.missing(key, what))
    }

    /// The error for a missing `key` where `what` was expected.
    pub fn missing(&self, key: &str, what: &str) -> CalibError {
        error_at(
            &child_path(&self.path, key),
            format!("missing; expected {what}"),
        )
    }

    /// The key path of this mapping.
    pub fn path(&self) -> &str {
        &self.path
    }
}
