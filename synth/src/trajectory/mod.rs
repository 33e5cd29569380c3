//! The route of base_link over the flat ground: analytic speed and heading, positions
//! integrated finely, so every state is known to far better than a millimetre.

mod path;
mod profile;

pub(crate) use path::PlanarPath;
pub use profile::{RouteProfile, Sinusoid};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::rig::BASE_HEIGHT_M;
use crate::time::{add_seconds, seconds_between};

/// Knot spacing of the position table, seconds.
pub const TABLE_STEP_S: f64 = 0.01;
/// The table starts this long before the run start (for stamps slightly before it).
pub const PRE_ROLL_S: f64 = 1.0;
/// The table ends this long after the run end (LiDAR scans run past the last stamp).
pub const POST_ROLL_S: f64 = 1.5;

/// Kinematic state of base_link in the world at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleState {
    /// Unix nanoseconds.
    pub t_ns: u64,
    /// Pose of base_link in the world (ENU).
    pub pose: Isometry3<f64>,
    /// Velocity of the base_link origin, world frame, m/s.
    pub velocity_world: Vector3<f64>,
    /// Velocity of the base_link origin, base_link frame, m/s.
    pub velocity_body: Vector3<f64>,
    /// Angular velocity, base_link frame, rad/s.
    pub angular_velocity_body: Vector3<f64>,
    /// Angular acceleration, base_link frame, rad/s^2.
    pub angular_acceleration_body: Vector3<f64>,
    /// Acceleration of the base_link origin, world frame, m/s^2 (no gravity).
    pub acceleration_world: Vector3<f64>,
    /// Speed, m/s.
    pub speed: f64,
    /// Heading, radians CCW from east.
    pub yaw: f64,
    /// Distance travelled since the run start, metres.
    pub distance_m: f64,
}

/// The route: base_link 0.3 m above the ground, level, starting at the world origin.
#[derive(Clone, Debug)]
pub struct Trajectory {
    start_unix_ns: u64,
    profile: RouteProfile,
    path: PlanarPath,
}

impl Trajectory {
    /// The route of `seed`, tabulated from before `start_unix_ns` to `seconds` after it.
    pub fn new(seed: u64, start_unix_ns: u64, seconds: f64) -> Self {
        let profile = RouteProfile::new(seed);
        let path = PlanarPath::integrate(
            -PRE_ROLL_S,
            seconds + POST_ROLL_S,
            0.0,
            TABLE_STEP_S,
            |t| profile.speed(t).0,
            |t| profile.yaw(t).0,
        );
        Self {
            start_unix_ns,
            profile,
            path,
        }
    }

    /// Run start, Unix nanoseconds.
    pub fn start_unix_ns(&self) -> u64 {
        self.start_unix_ns
    }

    /// Last instant the table covers, Unix nanoseconds (states later than it are clamped).
    pub fn end_unix_ns(&self) -> u64 {
        add_seconds(self.start_unix_ns, self.path.span().1)
    }

    /// The analytic speed and heading profile.
    pub fn profile(&self) -> &RouteProfile {
        &self.profile
    }

    /// Seconds since the start, clamped to the tabulated range.
    fn tau(&self, t_ns: u64) -> f64 {
        let (a, b) = self.path.span();
        seconds_between(self.start_unix_ns, t_ns).clamp(a, b)
    }

    /// Pose of base_link in the world at `t_ns`.
    pub fn pose_at(&self, t_ns: u64) -> Isometry3<f64> {
        let tau = self.tau(t_ns);
        let [x, y, _] = self.path.at(tau);
        Isometry3::from_parts(
            Translation3::new(x, y, BASE_HEIGHT_M),
            UnitQuaternion::from_euler_angles(0.0, 0.0, self.profile.yaw(tau).0),
        )
    }

    /// Full kinematic state at `t_ns` (clamped to the tabulated range).
    pub fn state_at(&self, t_ns: u64) -> VehicleState {
        let tau = self.tau(t_ns);
        let [x, y, s] = self.path.at(tau);
        let (v, dv) = self.profile.speed(tau);
        let (yaw, yaw_rate, yaw_accel) = self.profile.yaw(tau);
        let (sy, cy) = yaw.sin_cos();
        VehicleState {
            t_ns,
            pose: Isometry3::from_parts(
                Translation3::new(x, y, BASE_HEIGHT_M),
                UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
            ),
            velocity_world: Vector3::new(v * cy, v * sy, 0.0),
            velocity_body: Vector3::new(v, 0.0, 0.0),
            angular_velocity_body: Vector3::new(0.0, 0.0, yaw_rate),
            angular_acceleration_body: Vector3::new(0.0, 0.0, yaw_accel),
            acceleration_world: Vector3::new(
                dv * cy - v * yaw_rate * sy,
                dv * sy + v * yaw_rate * cy,
                0.0,
            ),
            speed: v,
            yaw,
            distance_m: s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn route() -> Trajectory {
        Trajectory::new(42, 1_000_000_000_000, 40.0)
    }

    #[test]
    fn speed_varies_with_a_slow_down() {
        let tr = route();
        let speeds: Vec<f64> = (0..4000)
            .map(|i| tr.state_at(tr.start_unix_ns() + i * 10_000_000).speed)
            .collect();
        let min = speeds.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = speeds.iter().cloned().fold(0.0, f64::max);
        assert!(min >= 0.45 && max <= 3.05, "{min} {max}");
        assert!(max - min > 1.0, "speed is not constant");
        // The slow-down at 2.5 s.
        assert!(
            speeds[250] < 0.9 && speeds[250] < speeds[100] - 0.3,
            "{}",
            speeds[250]
        );
        assert_eq!(
            tr.state_at(tr.start_unix_ns())
                .pose
                .translation
                .vector
                .xy()
                .norm(),
            0.0
        );
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let tr = route();
        let h = 1_000_000u64; // 1 ms
        for k in [5u64, 1234, 7777, 30_001] {
            let t = tr.start_unix_ns() + k * 1_000_000;
            let (a, b, c) = (tr.state_at(t - h), tr.state_at(t), tr.state_at(t + h));
            let hs = 1e-3;
            let v_fd = (c.pose.translation.vector - a.pose.translation.vector) / (2.0 * hs);
            assert!(
                (v_fd - b.velocity_world).norm() < 1e-5,
                "velocity at {k} ms"
            );
            let a_fd = (c.velocity_world - a.velocity_world) / (2.0 * hs);
            assert!(
                (a_fd - b.acceleration_world).norm() < 1e-4,
                "acceleration at {k} ms"
            );
            let w_fd = (c.yaw - a.yaw) / (2.0 * hs);
            assert!((w_fd - b.angular_velocity_body.z).abs() < 1e-6);
            assert!(
                (b.pose.rotation.inverse() * b.velocity_world - b.velocity_body).norm() < 1e-12
            );
        }
    }
}
