//! The lab's ground truth: the true camera-LiDAR transforms, the perturbed guess written to
//! /tf_static, the still segment and the layout.

use super::layout::SolidRecord;
use crate::noise::{gaussian3, hash3};
use nalgebra::{Isometry3, Matrix4, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// A 4x4 row-major homogeneous transform.
pub type Matrix4Rows = [[f64; 4]; 4];

/// Rows of an isometry's matrix.
pub fn rows(t: &Isometry3<f64>) -> Matrix4Rows {
    let m: Matrix4<f64> = t.to_homogeneous();
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
}

/// The frame ids of the lab run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabFrames {
    /// The vehicle frame.
    pub base: String,
    /// RGB optical frame.
    pub rgb: String,
    /// Thermal optical frame.
    pub ir: String,
    /// Mid360 frame.
    pub mid360: String,
}

/// Ground truth of a lab run (`<run>.truth.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LabTruth {
    /// Always `lab`.
    pub scene: String,
    /// The seed.
    pub seed: u64,
    /// RGB size.
    pub rgb_size: (u32, u32),
    /// IR size.
    pub ir_size: (u32, u32),
    /// Rotation of each camera's guess away from the truth, degrees.
    pub perturb_deg: f64,
    /// Translation of each camera's guess away from the truth, centimetres.
    pub perturb_cm: f64,
    /// Frame ids.
    pub frames: LabFrames,
    /// x_rgb = T x_mid360, true.
    pub rgb_from_mid360: Matrix4Rows,
    /// x_ir = T x_mid360, true.
    pub ir_from_mid360: Matrix4Rows,
    /// x_rgb = T x_ir, true.
    pub rgb_from_ir: Matrix4Rows,
    /// x_rgb = T x_mid360 as /tf_static has it.
    pub guess_rgb_from_mid360: Matrix4Rows,
    /// x_ir = T x_mid360 as /tf_static has it.
    pub guess_ir_from_mid360: Matrix4Rows,
    /// The rig stands still over [start, end) (Unix ns, stamps).
    pub still_ns: (u64, u64),
    /// What stands in the room.
    pub layout: Vec<SolidRecord>,
}

/// A perturbation of `deg` degrees about, and `cm` centimetres along, directions drawn from
/// `seed` and `salt`.
pub fn perturbation(seed: u64, salt: u64, deg: f64, cm: f64) -> Isometry3<f64> {
    let unit = |k: u64| {
        let g = gaussian3(hash3(seed, salt, k));
        Vector3::new(g[0], g[1], g[2])
            .try_normalize(1e-12)
            .unwrap_or(Vector3::x())
    };
    let axis = Unit::new_normalize(unit(0));
    let t = unit(1) * cm / 100.0;
    Isometry3::from_parts(
        Translation3::from(t),
        UnitQuaternion::from_axis_angle(&axis, deg.to_radians()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perturbation_has_the_asked_size() {
        let p = perturbation(7, 1, 3.0, 10.0);
        assert!((p.rotation.angle().to_degrees() - 3.0).abs() < 1e-9);
        assert!((p.translation.vector.norm() - 0.1).abs() < 1e-12);
        assert_ne!(p, perturbation(7, 2, 3.0, 10.0));
    }
}
