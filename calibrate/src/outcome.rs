//! What the stage found: per pair the estimate, its uncertainty, residual and change from the
//! guess; RGB from IR through the LiDAR; the JSON the CLI prints and the calibration YAML.

use crate::pair::{CameraRole, LidarRole};
use crate::still::Segment;
use irispath_calib::{Calibration, Provenance};
use nalgebra::{Isometry3, Matrix3, Matrix6};
use serde::Serialize;

/// One calibrated pair.
#[derive(Clone, Debug)]
pub struct PairEstimate {
    /// The camera.
    pub camera: CameraRole,
    /// The LiDAR.
    pub lidar: LidarRole,
    /// The camera's frame in the run.
    pub camera_frame: String,
    /// The LiDAR's frame in the run.
    pub lidar_frame: String,
    /// x_camera = T x_lidar, estimated.
    pub estimate: Isometry3<f64>,
    /// The same from the run's calibration (the guess).
    pub guess: Isometry3<f64>,
    /// Covariance of the estimate (translation m, rotation rad), camera axes.
    pub covariance: Matrix6<f64>,
    /// Weighted RMS point-to-edge residual, pixels.
    pub residual_px: f64,
    /// Model edges associated at the end.
    pub correspondences: usize,
    /// Frames averaged.
    pub frames: usize,
    /// LiDAR scans accumulated.
    pub scans: usize,
    /// LiDAR points accumulated.
    pub points: usize,
}

/// The stage's result.
#[derive(Clone, Debug)]
pub struct CalibrationOutcome {
    /// The pairs, in the order asked.
    pub pairs: Vec<PairEstimate>,
    /// x_rgb = T x_ir through the LiDAR, where both cameras were calibrated against one.
    pub rgb_from_ir: Option<Isometry3<f64>>,
    /// The still segment used.
    pub segment: Segment,
    /// The run's calibration with the estimates in place.
    pub calibration: Calibration,
}

/// Rows of a 4x4 transform.
pub fn rows(t: &Isometry3<f64>) -> [[f64; 4]; 4] {
    let m = t.to_homogeneous();
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
}

/// How far apart two poses are.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Change {
    /// Translation, metres.
    pub t_m: f64,
    /// Rotation, degrees.
    pub r_deg: f64,
}

/// The change from `a` to `b` (of b a^-1).
pub fn change(a: &Isometry3<f64>, b: &Isometry3<f64>) -> Change {
    let d = b * a.inverse();
    Change {
        t_m: d.translation.vector.norm(),
        r_deg: d.rotation.angle().to_degrees(),
    }
}

#[derive(Serialize)]
struct PairJson<'a> {
    camera: &'static str,
    lidar: &'static str,
    camera_frame: &'a str,
    lidar_frame: &'a str,
    #[serde(rename = "T")]
    t: [[f64; 4]; 4],
    sigma_t_m: [f64; 3],
    sigma_r_deg: [f64; 3],
    residual_px: f64,
    change_from_guess: Change,
    correspondences: usize,
}

#[derive(Serialize)]
struct OutcomeJson<'a> {
    pairs: Vec<PairJson<'a>>,
    #[serde(rename = "T_rgb_ir")]
    t_rgb_ir: Option<[[f64; 4]; 4]>,
}

impl PairEstimate {
    /// One-sigma translation per camera axis, metres.
    pub fn sigma_t_m(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.covariance[(i, i)].max(0.0).sqrt())
    }

    /// One-sigma rotation per camera axis, degrees.
    pub fn sigma_r_deg(&self) -> [f64; 3] {
        std::array::from_fn(|i| self.covariance[(i + 3, i + 3)].max(0.0).sqrt().to_degrees())
    }
}

impl CalibrationOutcome {
    /// The `--json` document.
    pub fn json(&self) -> serde_json::Value {
        let doc = OutcomeJson {
            pairs: self
                .pairs
                .iter()
                .map(|p| PairJson {
                    camera: p.camera.name(),
                    lidar: p.lidar.name(),
                    camera_frame: &p.camera_frame,
                    lidar_frame: &p.lidar_frame,
                    t: rows(&p.estimate),
                    sigma_t_m: p.sigma_t_m(),
                    sigma_r_deg: p.sigma_r_deg(),
                    residual_px: p.residual_px,
                    change_from_guess: change(&p.guess, &p.estimate),
                    correspondences: p.correspondences,
                })
                .collect(),
            t_rgb_ir: self.rgb_from_ir.as_ref().map(rows),
        };
        serde_json::to_value(doc).unwrap_or(serde_json::Value::Null)
    }
}

/// The provenance of an estimated camera transform: sigmas turned into the parent's axes.
pub fn provenance(p: &PairEstimate, camera_in_parent: &Isometry3<f64>, date: &str) -> Provenance {
    let r: Matrix3<f64> = camera_in_parent.rotation.to_rotation_matrix().into_inner();
    let ct = p.covariance.fixed_view::<3, 3>(0, 0).into_owned();
    let cr = p.covariance.fixed_view::<3, 3>(3, 3).into_owned();
    // The translation of the camera in its parent is -R^T t of the LiDAR-in-camera; its
    // uncertainty is the camera-axes one turned by R.
    let tp = r * ct * r.transpose();
    let rp = r * cr * r.transpose();
    Provenance {
        method: format!(
            "targetless calibration against {} (irispath calibrate)",
            p.lidar_frame
        ),
        date: date.to_owned(),
        sigma_translation_m: std::array::from_fn(|i| tp[(i, i)].max(0.0).sqrt()),
        sigma_rotation_deg: std::array::from_fn(|i| rp[(i, i)].max(0.0).sqrt().to_degrees()),
    }
}
