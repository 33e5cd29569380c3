//! Rotations and quaternions as the layouts store them.

/// How far a stored rotation may be from orthonormal with det +1, and a quaternion from unit norm.
pub(crate) const ROTATION_TOLERANCE: f64 = 1e-6;

/// A 3x3 matrix, row-major.
pub(crate) type Mat3 = [[f64; 3]; 3];

/// What a problem says it expected of a rotation.
pub(crate) const EXPECTED_ROTATION: &str = "a rotation: orthonormal with det +1 (within 1e-6)";

/// The 3x3 block of a row-major matrix whose rows are `stride` values apart (3 or 4).
pub(crate) fn rows3(values: &[f64], stride: usize) -> Option<Mat3> {
    if stride < 3 || values.len() < 2 * stride + 3 {
        return None;
    }
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            *cell = values[i * stride + j];
        }
    }
    Some(m)
}

fn det3(m: &Mat3) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// None when `m` is a rotation within [`ROTATION_TOLERANCE`], else what is wrong with it.
pub(crate) fn rotation_defect(m: &Mat3) -> Option<String> {
    if m.iter().flatten().any(|v| !v.is_finite()) {
        return Some("values that are not finite".to_string());
    }
    let mut worst: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let dot: f64 = (0..3).map(|k| m[i][k] * m[j][k]).sum();
            let target = if i == j { 1.0 } else { 0.0 };
            worst = worst.max((dot - target).abs());
        }
    }
    let det = det3(m);
    if worst <= ROTATION_TOLERANCE && (det - 1.0).abs() <= ROTATION_TOLERANCE {
        None
    } else {
        Some(format!("max |R Rᵀ - I| = {worst:.3e}, det = {det:.9}"))
    }
}

/// The largest difference between `m` and the identity.
pub(crate) fn distance_from_identity(m: &Mat3) -> f64 {
    let mut worst: f64 = 0.0;
    for (i, row) in m.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let target = if i == j { 1.0 } else { 0.0 };
            worst = worst.max((v - target).abs());
        }
    }
    worst
}

/// The Euclidean norm of `values`.
pub(crate) fn norm(values: &[f64]) -> f64 {
    values.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Whether `a` and `b` agree to a relative 1e-6 (absolute below 1).
pub(crate) fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= ROTATION_TOLERANCE * 1f64.max(a.abs()).max(b.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotations() {
        let r = rows3(&[0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0], 3);
        assert_eq!(r.and_then(|r| rotation_defect(&r)), None);
        let mirror = rows3(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0], 3);
        assert!(mirror.and_then(|r| rotation_defect(&r)).is_some());
        let stretched = rows3(
            &[1.0, 0.0, 0.0, 7.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.1, 0.0],
            4,
        );
        assert!(stretched.and_then(|r| rotation_defect(&r)).is_some());
        assert!(rows3(&[1.0; 8], 3).is_none());
    }
}
