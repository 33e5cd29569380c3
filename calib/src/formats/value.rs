//! Reading the exchange formats' YAML (ROS camera_info and static transforms, Kalibr) with
//! errors that name the format, the file's key path and what was expected.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use serde_yaml::Value;

use crate::CalibError;

/// A YAML value of an exchange-format file and its key path.
pub(crate) struct At<'a> {
    pub format: &'static str,
    pub value: &'a Value,
    pub path: String,
}

pub(crate) fn parse(format: &'static str, text: &str) -> Result<Value, CalibError> {
    serde_yaml::from_str(text).map_err(|e| CalibError::Format {
        format,
        line: e.location().map(|l| l.line()),
        key: "(document)".to_owned(),
        message: format!("not YAML: {e}"),
    })
}

impl<'a> At<'a> {
    pub fn root(format: &'static str, value: &'a Value) -> At<'a> {
        At {
            format,
            value,
            path: String::new(),
        }
    }

    pub fn error(&self, message: impl Into<String>) -> CalibError {
        CalibError::Format {
            format: self.format,
            line: None,
            key: if self.path.is_empty() {
                "(document)".to_owned()
            } else {
                self.path.clone()
            },
            message: message.into(),
        }
    }

    fn child_path(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_owned()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    pub fn get(&self, key: &str) -> Option<At<'a>> {
        self.value.get(key).map(|value| At {
            format: self.format,
            value,
            path: self.child_path(key),
        })
    }

    pub fn required(&self, key: &str, what: &str) -> Result<At<'a>, CalibError> {
        if !self.value.is_mapping() {
            return Err(self.error(format!("expected a mapping with `{key}` ({what})")));
        }
        self.get(key).ok_or_else(|| {
            At {
                format: self.format,
                value: self.value,
                path: self.child_path(key),
            }
            .error(format!("missing; expected {what}"))
        })
    }

    pub fn string(&self, what: &str) -> Result<&'a str, CalibError> {
        self.value
            .as_str()
            .ok_or_else(|| self.error(format!("expected {what} (a string)")))
    }

    pub fn u32(&self, what: &str) -> Result<u32, CalibError> {
        self.value
            .as_u64()
            .and_then(|n| u32::try_from(n).ok())
            .filter(|&n| n > 0)
            .ok_or_else(|| self.error(format!("expected {what} (a whole number >= 1)")))
    }

    pub fn f64(&self, what: &str) -> Result<f64, CalibError> {
        self.value
            .as_f64()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.error(format!("expected {what} (a finite number)")))
    }

    /// A flat list of finite numbers; `count` says how many (None: any).
    pub fn numbers(&self, count: Option<usize>, what: &str) -> Result<Vec<f64>, CalibError> {
        let expected = match count {
            Some(n) => format!("{n} numbers ({what})"),
            None => format!("a list of numbers ({what})"),
        };
        let Some(items) = self.value.as_sequence() else {
            return Err(self.error(format!("expected {expected}")));
        };
        if count.is_some_and(|n| n != items.len()) {
            return Err(self.error(format!("expected {expected}, found {}", items.len())));
        }
        items
            .iter()
            .enumerate()
            .map(|(i, v)| {
                v.as_f64()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| self.error(format!("expected {expected}; item {i} is not")))
            })
            .collect()
    }

    /// A 4x4 homogeneous matrix as a list of 4 rows; the rotation part is snapped to the
    /// nearest rotation (refused further than 1e-5 from orthonormal).
    pub fn matrix4(&self, what: &str) -> Result<Isometry3<f64>, CalibError> {
        let expected = format!("a 4x4 matrix ({what}) as 4 rows of 4 numbers");
        let Some(rows) = self.value.as_sequence().filter(|r| r.len() == 4) else {
            return Err(self.error(format!("expected {expected}")));
        };
        let mut m = [[0.0; 4]; 4];
        for (i, row) in rows.iter().enumerate() {
            let at = At {
                format: self.format,
                value: row,
                path: format!("{}[{i}]", self.path),
            };
            let r = at.numbers(Some(4), &format!("row {i} of {what}"))?;
            m[i].copy_from_slice(&r);
        }
        if m[3] != [0.0, 0.0, 0.0, 1.0] {
            return Err(self.error(format!(
                "expected {expected} with last row 0 0 0 1, found {:?}",
                m[3]
            )));
        }
        let r = Matrix3::new(
            m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
        );
        let rotation = rotation_of(&r).map_err(|e| self.error(e))?;
        Ok(Isometry3::from_parts(
            Translation3::new(m[0][3], m[1][3], m[2][3]),
            rotation,
        ))
    }
}

/// The rotation of a 3x3 matrix that is one within 1e-5.
pub(crate) fn rotation_of(r: &Matrix3<f64>) -> Result<UnitQuaternion<f64>, String> {
    let off = (r.transpose() * r - Matrix3::identity()).amax();
    if off > 1e-5 || r.determinant() < 0.0 {
        return Err(format!(
            "the rotation part is not a rotation (|R^T R - I| = {off:e}, det = {})",
            r.determinant()
        ));
    }
    Ok(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_eps(r, 1e-15, 100, Rotation3::identity()),
    ))
}

/// A 4x4 matrix as YAML block rows (`  - [a, b, c, d]`), each line prefixed by `indent`.
pub(crate) fn matrix4_rows(t: &Isometry3<f64>, indent: &str) -> String {
    let m = t.to_homogeneous();
    (0..4)
        .map(|i| {
            let row: Vec<String> = (0..4)
                .map(|j| crate::formats::yaml::write::number(m[(i, j)]))
                .collect();
            format!("{indent}- [{}]\n", row.join(", "))
        })
        .collect()
}

/// A flow list of numbers in their shortest exact form.
pub(crate) fn list(values: impl IntoIterator<Item = f64>) -> String {
    let v: Vec<String> = values
        .into_iter()
        .map(crate::formats::yaml::write::number)
        .collect();
    format!("[{}]", v.join(", "))
}
