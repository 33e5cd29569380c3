//! Helpers shared by the calibration tests.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

/// The pose with translation `t` (metres) and roll, pitch, yaw `rpy_deg` (degrees).
pub fn pose(t: [f64; 3], rpy_deg: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_euler_angles(
            rpy_deg[0].to_radians(),
            rpy_deg[1].to_radians(),
            rpy_deg[2].to_radians(),
        ),
    )
}
