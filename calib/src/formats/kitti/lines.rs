//! The `key: v v v` line format shared by the KITTI calib files, with line numbers kept for
//! errors.

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

use crate::CalibError;

/// How far R^T R may be from I for a matrix read as a rotation (KITTI prints 7 digits).
const ORTHONORMAL_TOLERANCE: f64 = 1.0e-5;
/// Iterations at most when snapping a read matrix to the nearest rotation.
const NEAREST_ROTATION_ITERATIONS: usize = 100;

/// One parsed file: each key with its 1-based line and its raw value text.
pub(super) struct KeyValues<'a> {
    file: &'a str,
    entries: BTreeMap<&'a str, (usize, &'a str)>,
}

impl<'a> KeyValues<'a> {
    /// Splits `text` (the contents of `file`) into keys and values. Blank lines are skipped
    /// (KITTI files have none, but a reader need not be strict about them).
    pub fn parse(file: &'a str, text: &'a str) -> Result<KeyValues<'a>, CalibError> {
        let mut entries = BTreeMap::new();
        for (i, line) in text.lines().enumerate() {
            let number = i + 1;
            if line.trim().is_empty() {
                continue;
            }
            let error = |key: &str, message: String| CalibError::Kitti {
                file: file.to_owned(),
                line: Some(number),
                key: key.to_owned(),
                message,
            };
            let Some((key, value)) = line.split_once(':') else {
                return Err(error("", "expected `key: values`, found no `:`".to_owned()));
            };
            let key = key.trim();
            if key.is_empty() {
                return Err(error("", "empty key before `:`".to_owned()));
            }
            if let Some((first, _)) = entries.insert(key, (number, value)) {
                return Err(error(
                    key,
                    format!("key given twice (first on line {first})"),
                ));
            }
        }
        Ok(KeyValues { file, entries })
    }

    /// An error about `key`, on its line where it has one.
    pub fn error(&self, key: &str, message: impl Into<String>) -> CalibError {
        CalibError::Kitti {
            file: self.file.to_owned(),
            line: self.entries.get(key).map(|&(line, _)| line),
            key: key.to_owned(),
            message: message.into(),
        }
    }

    /// The `N` finite numbers of `key`; `what` describes them for messages.
    pub fn numbers<const N: usize>(&self, key: &str, what: &str) -> Result<[f64; N], CalibError> {
        let Some(&(_, value)) = self.entries.get(key) else {
            return Err(self.error(key, format!("missing; expected {N} numbers ({what})")));
        };
        let mut out = [0.0; N];
        let mut count = 0;
        for (i, token) in value.split_whitespace().enumerate() {
            let v: f64 = token.parse().map_err(|_| {
                self.error(key, format!("value {} `{token}` is not a number", i + 1))
            })?;
            if !v.is_finite() {
                return Err(self.error(key, format!("value {} `{token}` is not finite", i + 1)));
            }
            if let Some(slot) = out.get_mut(i) {
                *slot = v;
            }
            count += 1;
        }
        if count != N {
            return Err(self.error(key, format!("expected {N} numbers ({what}), found {count}")));
        }
        Ok(out)
    }

    /// The rotation of a row-major 3x3 `key`, snapped to the nearest rotation; refused when it
    /// is not a rotation within [`ORTHONORMAL_TOLERANCE`].
    pub fn rotation(&self, key: &str) -> Result<UnitQuaternion<f64>, CalibError> {
        let r = self.numbers::<9>(key, "3x3 rotation, row-major")?;
        let m = Matrix3::from_row_slice(&r);
        let off = (m.transpose() * m - Matrix3::identity()).amax();
        let is_rotation = off <= ORTHONORMAL_TOLERANCE && m.determinant() > 0.0;
        if !is_rotation {
            return Err(self.error(
                key,
                format!(
                    "not a rotation matrix (R^T R differs from I by {off:e}, det {:e})",
                    m.determinant()
                ),
            ));
        }
        let guess = Rotation3::from_matrix_unchecked(m);
        let guess = UnitQuaternion::from_rotation_matrix(&guess).to_rotation_matrix();
        let nearest =
            Rotation3::from_matrix_eps(&m, f64::EPSILON, NEAREST_ROTATION_ITERATIONS, guess);
        // from_rotation_matrix trusts its input; renormalise what the iteration left.
        let q = UnitQuaternion::from_rotation_matrix(&nearest);
        Ok(UnitQuaternion::new_normalize(q.into_inner()))
    }
}
