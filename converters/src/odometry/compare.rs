//! Comparing two trajectories as `evo` does: absolute trajectory error after a rigid
//! (rotation + translation, no scale) Umeyama alignment, and the relative error over
//! consecutive segments of a fixed travelled distance, per metre.

use super::trajectory::Trajectory;
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Summary statistics of errors, as evo reports them (population std, median of the middle
/// two for an even count).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ErrorStats {
    pub count: usize,
    pub rmse: f64,
    pub mean: f64,
    pub median: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
}

impl ErrorStats {
    /// Statistics of `errors` (None when empty).
    pub fn of(errors: &[f64]) -> Option<ErrorStats> {
        if errors.is_empty() {
            return None;
        }
        let n = errors.len() as f64;
        let mean = errors.iter().sum::<f64>() / n;
        let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
        let std = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
        let mut s = errors.to_vec();
        s.sort_by(f64::total_cmp);
        let median = if s.len() % 2 == 1 {
            s[s.len() / 2]
        } else {
            0.5 * (s[s.len() / 2 - 1] + s[s.len() / 2])
        };
        Some(ErrorStats {
            count: errors.len(),
            rmse,
            mean,
            median,
            std,
            min: s[0],
            max: s[s.len() - 1],
        })
    }
}

/// The rigid transform `T` minimising sum |reference_i - T estimate_i|^2 (Umeyama 1991, no
/// scale); None for fewer than 3 points or a degenerate (collinear) set.
pub fn umeyama_rigid(
    estimate: &[Vector3<f64>],
    reference: &[Vector3<f64>],
) -> Option<Isometry3<f64>> {
    if estimate.len() != reference.len() || estimate.len() < 3 {
        return None;
    }
    let n = estimate.len() as f64;
    let mx = estimate.iter().sum::<Vector3<f64>>() / n;
    let my = reference.iter().sum::<Vector3<f64>>() / n;
    let mut cov = Matrix3::zeros();
    for (x, y) in estimate.iter().zip(reference) {
        cov += (y - my) * (x - mx).transpose();
    }
    cov /= n;
    let svd = cov.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    if svd
        .singular_values
        .iter()
        .filter(|&&d| d > f64::EPSILON)
        .count()
        < 2
    {
        return None;
    }
    let mut s = Matrix3::identity();
    if u.determinant() * v_t.determinant() < 0.0 {
        s[(2, 2)] = -1.0;
    }
    let r = u * s * v_t;
    let t = my - r * mx;
    Some(Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    ))
}

/// Poses of `estimate` at the stamps of `reference` where both have one.
fn associate(
    reference: &Trajectory,
    estimate: &Trajectory,
    max_extrapolation_ns: i64,
    max_gap_ns: i64,
) -> (Vec<Isometry3<f64>>, Vec<Isometry3<f64>>) {
    let mut r = Vec::new();
    let mut e = Vec::new();
    for (t, p) in reference.stamps.iter().zip(&reference.poses) {
        if let Ok(q) = estimate.at(*t, max_extrapolation_ns, max_gap_ns) {
            r.push(*p);
            e.push(q);
        }
    }
    (r, e)
}

/// Absolute translation error of `estimate` against `reference` after rigid alignment.
pub fn absolute_error(
    reference: &[Isometry3<f64>],
    estimate: &[Isometry3<f64>],
) -> Option<ErrorStats> {
    let x: Vec<Vector3<f64>> = estimate.iter().map(|p| p.translation.vector).collect();
    let y: Vec<Vector3<f64>> = reference.iter().map(|p| p.translation.vector).collect();
    let align = umeyama_rigid(&x, &y)?;
    let errors: Vec<f64> = x
        .iter()
        .zip(&y)
        .map(|(a, b)| (align.transform_vector(a) + align.translation.vector - b).norm())
        .collect();
    ErrorStats::of(&errors)
}

/// Relative translation error over consecutive segments of `delta_m` metres travelled on the
/// reference (evo's RPE with `--delta delta_m --delta_unit m`), divided by `delta_m`.
pub fn relative_error_per_metre(
    reference: &[Isometry3<f64>],
    estimate: &[Isometry3<f64>],
    delta_m: f64,
) -> Option<ErrorStats> {
    if reference.len() != estimate.len() || reference.is_empty() || delta_m <= 0.0 {
        return None;
    }
    let mut ids = vec![0usize];
    let mut path = 0.0;
    for i in 1..reference.len() {
        path += (reference[i].translation.vector - reference[i - 1].translation.vector).norm();
        if path >= delta_m {
            ids.push(i);
            path = 0.0;
        }
    }
    let errors: Vec<f64> = ids
        .windows(2)
        .map(|w| {
            let q = reference[w[0]].inverse() * reference[w[1]];
            let p = estimate[w[0]].inverse() * estimate[w[1]];
            (q.inverse() * p).translation.vector.norm() / delta_m
        })
        .collect();
    ErrorStats::of(&errors)
}

/// How two odometry sources agree on a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct SourceComparison {
    pub reference: String,
    pub estimate: String,
    /// Poses compared (reference stamps where the estimate has a pose).
    pub pairs: usize,
    pub reference_length_m: f64,
    /// Absolute trajectory error (m) after rigid alignment.
    pub ate_m: Option<ErrorStats>,
    /// Relative translation error per metre travelled (segments of 1 m).
    pub rpe_per_m: Option<ErrorStats>,
}

impl SourceComparison {
    /// Compares `estimate` with `reference` at the reference's stamps.
    pub fn new(
        reference: &Trajectory,
        estimate: &Trajectory,
        max_extrapolation_ns: i64,
        max_gap_ns: i64,
    ) -> SourceComparison {
        let (r, e) = associate(reference, estimate, max_extrapolation_ns, max_gap_ns);
        SourceComparison {
            reference: reference.name.clone(),
            estimate: estimate.name.clone(),
            pairs: r.len(),
            reference_length_m: reference.length_m(),
            ate_m: absolute_error(&r, &e),
            rpe_per_m: relative_error_per_metre(&r, &e, 1.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn umeyama_recovers_a_rigid_motion() {
        let pts: Vec<Vector3<f64>> = (0..20)
            .map(|i| {
                Vector3::new(
                    i as f64,
                    (i as f64 * 0.7).sin() * 3.0,
                    0.1 * (i * i) as f64 % 5.0,
                )
            })
            .collect();
        let t = Isometry3::from_parts(
            Translation3::new(1.0, -2.0, 0.5),
            UnitQuaternion::from_euler_angles(0.1, -0.2, 1.3),
        );
        let moved: Vec<Vector3<f64>> = pts
            .iter()
            .map(|p| t.transform_vector(p) + t.translation.vector)
            .collect();
        let a = umeyama_rigid(&pts, &moved).expect("aligned");
        assert!((a.translation.vector - t.translation.vector).norm() < 1e-9);
        assert!(a.rotation.angle_to(&t.rotation) < 1e-9);
        let line: Vec<Vector3<f64>> = (0..5).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
        assert!(
            umeyama_rigid(&line, &line).is_none(),
            "collinear points are degenerate"
        );
    }
}
