//! The vertical acceleration series: the IMU's specific force rotated into the gravity-aligned
//! world frame by its orientation (z up), or the raw sensor z when the IMU reports no
//! orientation (covariance[0] = -1, as sensor_msgs/Imu specifies).

use crate::odometry::role_views;
use crate::run::{Run, RunError};
use irispath_ingest::role::SensorRole;
use irispath_ingest::views::ImuView;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// One sample of the series.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VerticalSample {
    pub stamp_ns: i64,
    /// m/s^2, gravity included (detrending removes it).
    pub accel: f64,
    /// Whether the orientation was used (false: raw sensor z).
    pub gravity_aligned: bool,
}

/// The vertical acceleration of every IMU message, sorted by stamp.
pub fn vertical_acceleration(run: &Run) -> Result<Vec<VerticalSample>, RunError> {
    let mut imu: Vec<ImuView> = role_views(run, SensorRole::Imu)?;
    imu.sort_by_key(|m| m.header.stamp_ns);
    Ok(imu
        .iter()
        .map(|m| {
            let a = Vector3::from(m.linear_acceleration);
            let q = m.orientation;
            let known = m.orientation_covariance[0] != -1.0
                && (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) > 0.5;
            let accel = if known {
                (UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2])) * a).z
            } else {
                a.z
            };
            VerticalSample {
                stamp_ns: m.header.stamp_ns,
                accel,
                gravity_aligned: known,
            }
        })
        .collect())
}
