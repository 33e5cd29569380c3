//! Reading the fields of one table record, with a problem for each missing or mistyped one.

use serde_json::{Map, Value};

use crate::dates::parse_date;
use crate::geometry::{norm, ROTATION_TOLERANCE};
use crate::problem::Findings;
use crate::text::quote;

use super::tokens::is_token;

const CHECK_FIELD: &str = "nuScenes fields";
/// Plausible Unix microseconds: 2000-01-01 .. 2100-01-01 (catches seconds and nanoseconds).
const MIN_TIMESTAMP_US: i64 = 946_684_800_000_000;
const MAX_TIMESTAMP_US: i64 = 4_102_444_800_000_000;
const QUATERNION_LEN: usize = 4;
const INTRINSIC_SIZE: usize = 3;

/// The shape of a calibrated_sensor's camera_intrinsic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Intrinsic {
    /// `[]`, as for lidar and radar.
    Empty,
    /// A 3x3 matrix.
    Matrix,
}

/// One record of a table, for reading its fields.
pub(crate) struct Rec<'a> {
    /// Table name.
    pub table: &'static str,
    /// Table file.
    pub path: &'a str,
    /// Position in the JSON list.
    pub index: usize,
    /// The record.
    pub obj: &'a Map<String, Value>,
}

/// The record naming field `name` of record `index` of `table`.
pub(crate) fn field_record(table: &str, index: usize, name: &str) -> Option<String> {
    Some(format!("{table}[{index}].{name}"))
}

/// A JSON value in a few words.
pub(crate) fn describe(value: &Value) -> String {
    match value {
        Value::Null => "null".to_string(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => format!("number {n}"),
        Value::String(s) => format!("string {}", quote(s)),
        Value::Array(a) => format!("a list of {}", a.len()),
        Value::Object(_) => "an object".to_string(),
    }
}

impl<'a> Rec<'a> {
    /// Reports a problem about field `name`.
    pub fn complain(
        &self,
        findings: &mut Findings,
        name: &str,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) {
        findings.add(
            CHECK_FIELD,
            self.path,
            field_record(self.table, self.index, name),
            expected,
            found,
        );
    }

    fn value(&self, findings: &mut Findings, name: &str, expected: &str) -> Option<&'a Value> {
        let value = self.obj.get(name);
        if value.is_none() {
            self.complain(findings, name, expected, "missing");
        }
        value
    }

    /// A string field.
    pub fn string(&self, findings: &mut Findings, name: &str) -> Option<String> {
        let value = self.value(findings, name, "a string")?;
        match value.as_str() {
            Some(s) => Some(s.to_string()),
            None => {
                self.complain(findings, name, "a string", describe(value));
                None
            }
        }
    }

    /// A non-empty string field.
    pub fn text(&self, findings: &mut Findings, name: &str) -> Option<String> {
        let s = self.string(findings, name)?;
        if s.is_empty() {
            self.complain(findings, name, "a non-empty string", "\"\"");
            return None;
        }
        Some(s)
    }

    /// A token field: 32 lowercase hex, or "" when `may_be_empty`.
    pub fn token(&self, findings: &mut Findings, name: &str, may_be_empty: bool) -> Option<String> {
        let s = self.string(findings, name)?;
        if (s.is_empty() && may_be_empty) || is_token(&s) {
            return Some(s);
        }
        let expected = if may_be_empty {
            "a token (32 lowercase hex) or \"\""
        } else {
            "a token (32 lowercase hex)"
        };
        self.complain(findings, name, expected, quote(&s));
        None
    }

    /// A list of tokens.
    pub fn tokens(&self, findings: &mut Findings, name: &str) -> Option<Vec<String>> {
        let expected = "a list of tokens (32 lowercase hex)";
        let value = self.value(findings, name, expected)?;
        let list: Option<Vec<String>> = value.as_array().and_then(|items| {
            items
                .iter()
                .map(|v| v.as_str().filter(|s| is_token(s)).map(str::to_string))
                .collect()
        });
        if list.is_none() {
            self.complain(findings, name, expected, describe(value));
        }
        list
    }

    /// An integer field no smaller than `min`.
    pub fn integer(&self, findings: &mut Findings, name: &str, min: i64) -> Option<i64> {
        let expected = format!("an integer >= {min}");
        let value = self.value(findings, name, &expected)?;
        match value.as_i64() {
            Some(n) if n >= min => Some(n),
            _ => {
                self.complain(findings, name, expected, describe(value));
                None
            }
        }
    }

    /// An integer Unix time in microseconds.
    pub fn timestamp(&self, findings: &mut Findings, name: &str) -> Option<i64> {
        let expected = "integer Unix microseconds (between 2000 and 2100)";
        let value = self.value(findings, name, expected)?;
        match value.as_i64() {
            Some(t) if (MIN_TIMESTAMP_US..MAX_TIMESTAMP_US).contains(&t) => Some(t),
            _ => {
                self.complain(findings, name, expected, describe(value));
                None
            }
        }
    }

    /// A boolean field.
    pub fn boolean(&self, findings: &mut Findings, name: &str) -> Option<bool> {
        let value = self.value(findings, name, "true or false")?;
        let b = value.as_bool();
        if b.is_none() {
            self.complain(findings, name, "true or false", describe(value));
        }
        b
    }

    /// A `YYYY-MM-DD` date.
    pub fn date(&self, findings: &mut Findings, name: &str) -> Option<String> {
        let s = self.string(findings, name)?;
        match parse_date(&s, b'-') {
            Ok(_) => Some(s),
            Err(why) => {
                self.complain(
                    findings,
                    name,
                    "a date YYYY-MM-DD",
                    format!("{} ({why})", quote(&s)),
                );
                None
            }
        }
    }

    /// A list of `len` numbers, written as floats ("1.0", not "1").
    pub fn floats(&self, findings: &mut Findings, name: &str, len: usize) -> Option<Vec<f64>> {
        let expected = format!("a list of {len} numbers");
        let value = self.value(findings, name, &expected)?;
        let items = match value.as_array() {
            Some(items) if items.len() == len => items,
            _ => {
                self.complain(findings, name, expected, describe(value));
                return None;
            }
        };
        float_list(items).or_else(|| {
            self.complain(
                findings,
                name,
                format!("{len} numbers written as floats (1.0, not 1)"),
                value.to_string(),
            );
            None
        })
    }

    /// A quaternion [w, x, y, z] of unit norm.
    pub fn quaternion(&self, findings: &mut Findings, name: &str) -> Option<Vec<f64>> {
        let q = self.floats(findings, name, QUATERNION_LEN)?;
        let n = norm(&q);
        if (n - 1.0).abs() > ROTATION_TOLERANCE {
            self.complain(
                findings,
                name,
                "a unit quaternion [w, x, y, z] (norm 1 within 1e-6)",
                format!("norm {n:.9}"),
            );
            return None;
        }
        Some(q)
    }

    /// camera_intrinsic: `[]` or a 3x3 matrix of floats with last row [0, 0, 1].
    pub fn intrinsic(&self, findings: &mut Findings, name: &str) -> Option<Intrinsic> {
        let expected = "[] or a 3x3 matrix of floats [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]";
        let value = self.value(findings, name, expected)?;
        let Some(rows) = value.as_array() else {
            self.complain(findings, name, expected, describe(value));
            return None;
        };
        if rows.is_empty() {
            return Some(Intrinsic::Empty);
        }
        let matrix: Option<Vec<Vec<f64>>> = (rows.len() == INTRINSIC_SIZE)
            .then(|| {
                rows.iter()
                    .map(|row| {
                        row.as_array()
                            .filter(|r| r.len() == INTRINSIC_SIZE)
                            .and_then(|r| float_list(r))
                    })
                    .collect()
            })
            .flatten();
        match matrix {
            Some(m)
                if m.get(2).is_some_and(|row| row == &[0.0, 0.0, 1.0])
                    && m.first()
                        .and_then(|row| row.first())
                        .is_some_and(|fx| *fx > 0.0)
                    && m.get(1)
                        .and_then(|row| row.get(1))
                        .is_some_and(|fy| *fy > 0.0) =>
            {
                Some(Intrinsic::Matrix)
            }
            _ => {
                self.complain(findings, name, expected, value.to_string());
                None
            }
        }
    }
}

/// The values of `items` when every one is a number written as a float.
fn float_list(items: &[Value]) -> Option<Vec<f64>> {
    items
        .iter()
        .map(|v| {
            v.as_number()
                .filter(|n| n.is_f64())
                .and_then(|n| n.as_f64())
        })
        .collect()
}
