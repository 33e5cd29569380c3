//! Xsens MTi-680G IMU: orientation, angular velocity and specific force in imu_link, with the
//! terrain vibration of the ground under the robot and small sensor errors.

use std::f64::consts::TAU;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::data::ImuData;
use crate::noise::{gaussian3, hash3, unit_f64};
use crate::rig::Frame;
use crate::time::seconds_between;
use crate::trajectory::Trajectory;
use crate::vibration::VibrationModel;
use crate::world::World;

/// Gravity magnitude, m/s^2 (specific force reads +GRAVITY up when level and still).
pub const GRAVITY: f64 = 9.81;
/// Accelerometer white noise (1 sigma per sample at 400 Hz), m/s^2.
const ACCEL_NOISE: f64 = 0.008;
/// Gyroscope white noise (1 sigma per sample), rad/s.
const GYRO_NOISE: f64 = 0.0015;
/// Constant accelerometer bias, m/s^2.
const ACCEL_BIAS: [f64; 3] = [0.012, -0.008, 0.015];
/// Constant gyroscope bias, rad/s.
const GYRO_BIAS: [f64; 3] = [0.0004, -0.0003, 0.0002];
/// Slowly varying orientation-estimate error amplitude, roll/pitch, rad (0.2 deg).
const ORIENTATION_ERROR_RP: f64 = 0.0035;
/// Slowly varying orientation-estimate error amplitude, yaw, rad (0.5 deg).
const ORIENTATION_ERROR_YAW: f64 = 0.0087;
/// Frequencies of the orientation-estimate error, Hz.
const ORIENTATION_ERROR_HZ: [f64; 2] = [0.07, 0.23];
/// Half step of the central difference that gives the angular velocity, seconds.
const RATE_HALF_STEP_S: f64 = 0.0005;

/// Error model of the IMU (recorded in the truth).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImuNoise {
    /// Accelerometer white noise, m/s^2 (1 sigma per sample).
    pub accel_sigma: f64,
    /// Gyroscope white noise, rad/s (1 sigma per sample).
    pub gyro_sigma: f64,
    /// Accelerometer bias, m/s^2, imu_link.
    pub accel_bias: [f64; 3],
    /// Gyroscope bias, rad/s, imu_link.
    pub gyro_bias: [f64; 3],
    /// Bound of the slowly varying roll/pitch error of the orientation output, rad.
    pub orientation_error_roll_pitch: f64,
    /// Bound of the slowly varying yaw error of the orientation output, rad.
    pub orientation_error_yaw: f64,
    /// Gravity used, m/s^2.
    pub gravity: f64,
}

impl Default for ImuNoise {
    fn default() -> Self {
        Self {
            accel_sigma: ACCEL_NOISE,
            gyro_sigma: GYRO_NOISE,
            accel_bias: ACCEL_BIAS,
            gyro_bias: GYRO_BIAS,
            orientation_error_roll_pitch: ORIENTATION_ERROR_RP,
            orientation_error_yaw: ORIENTATION_ERROR_YAW,
            gravity: GRAVITY,
        }
    }
}

/// Everything the IMU needs.
pub(crate) struct ImuModel<'a> {
    /// The world (vibration strength under the robot).
    pub world: &'a World,
    /// The route.
    pub trajectory: &'a Trajectory,
    /// The vibration signal.
    pub vibration: &'a VibrationModel,
    /// imu_link in base_link.
    pub mount: Isometry3<f64>,
    /// Error model.
    pub noise: &'a ImuNoise,
    /// Seed of the sensor noise.
    pub seed: u64,
}

impl ImuModel<'_> {
    /// Vertical-vibration RMS the IMU feels at `t_ns` (ground under base_link, speed).
    pub fn vibration_amplitude(&self, t_ns: u64) -> f64 {
        let st = self.trajectory.state_at(t_ns);
        let p = st.pose.translation.vector;
        self.vibration
            .amplitude(self.world.vibration_rms_at(p.x, p.y), st.speed)
    }

    /// True orientation of imu_link in the world at `t_ns` (route yaw, vibration jitter).
    fn attitude(&self, t_ns: u64) -> UnitQuaternion<f64> {
        let tau = seconds_between(self.trajectory.start_unix_ns(), t_ns);
        let v = self.vibration.sample(tau, self.vibration_amplitude(t_ns));
        let route = self.trajectory.pose_at(t_ns).rotation;
        route * UnitQuaternion::from_euler_angles(v.roll, v.pitch, 0.0) * self.mount.rotation
    }

    /// Slowly varying error of the orientation output (roll, pitch, yaw), rad.
    fn orientation_error(&self, tau: f64) -> Vector3<f64> {
        let axis = |k: u64, amplitude: f64| {
            ORIENTATION_ERROR_HZ
                .iter()
                .enumerate()
                .map(|(j, f)| {
                    let phase = TAU * unit_f64(hash3(self.seed, k, j as u64 + 7));
                    (TAU * f * tau + phase).sin() / ORIENTATION_ERROR_HZ.len() as f64
                })
                .sum::<f64>()
                * amplitude
        };
        Vector3::new(
            axis(0, self.noise.orientation_error_roll_pitch),
            axis(1, self.noise.orientation_error_roll_pitch),
            axis(2, self.noise.orientation_error_yaw),
        )
    }

    /// The IMU sample at `t_ns`.
    pub fn sample(&self, t_ns: u64, seq: u32) -> ImuData {
        let tau = seconds_between(self.trajectory.start_unix_ns(), t_ns);
        let st = self.trajectory.state_at(t_ns);
        let q = self.attitude(t_ns);
        let h_ns = (RATE_HALF_STEP_S * 1e9) as u64;
        let (qa, qb) = (
            self.attitude(t_ns.saturating_sub(h_ns)),
            self.attitude(t_ns + h_ns),
        );
        let omega = ((q.inverse() * qb).scaled_axis() + (qa.inverse() * q).scaled_axis())
            / (2.0 * RATE_HALF_STEP_S);

        // Acceleration of the IMU point: base acceleration plus lever-arm terms, plus the
        // vertical vibration.
        let r = self.mount.translation.vector;
        let (w, alpha) = (st.angular_velocity_body, st.angular_acceleration_body);
        let lever = st.pose.rotation * (alpha.cross(&r) + w.cross(&w.cross(&r)));
        let vib = self.vibration.sample(tau, self.vibration_amplitude(t_ns));
        let a_world = st.acceleration_world + lever + Vector3::new(0.0, 0.0, vib.accel_z);
        let specific_force = q.inverse() * (a_world + Vector3::new(0.0, 0.0, self.noise.gravity));

        let h = hash3(self.seed, u64::from(seq), 0x1e);
        let na = Vector3::from(gaussian3(h));
        let ng = Vector3::from(gaussian3(h ^ 0xff));
        let e = self.orientation_error(tau);
        let reported = q * UnitQuaternion::from_euler_angles(e.x, e.y, e.z);
        let diag = |s: f64| [s * s, 0.0, 0.0, 0.0, s * s, 0.0, 0.0, 0.0, s * s];
        let n = self.noise;
        let (rp, yw) = (n.orientation_error_roll_pitch, n.orientation_error_yaw);
        ImuData {
            frame_id: Frame::ImuLink.name().to_owned(),
            orientation: reported,
            angular_velocity: omega + Vector3::from(n.gyro_bias) + ng * n.gyro_sigma,
            linear_acceleration: specific_force + Vector3::from(n.accel_bias) + na * n.accel_sigma,
            orientation_covariance: [rp * rp, 0.0, 0.0, 0.0, rp * rp, 0.0, 0.0, 0.0, yw * yw],
            angular_velocity_covariance: diag(n.gyro_sigma),
            linear_acceleration_covariance: diag(n.accel_sigma),
        }
    }
}
