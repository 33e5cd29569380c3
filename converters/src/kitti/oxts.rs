//! The 30 OXTS fields of a KITTI raw frame, from the run's IMU (attitude, accelerations, rates),
//! GNSS (position of the vehicle, lever arm removed) and primary odometry (velocities).
//!
//! Conventions (KITTI's dataformat.txt): roll positive = left side up, pitch positive = front
//! down, yaw 0 = east, positive counter-clockwise; x y z are the vehicle axes, f l u the axes of
//! the level (earth-parallel) heading frame. Not measured on the rig, written as documented
//! constants: vel_accuracy 0, numsats 0, orimode 0; navstat 4 with a fix; posmode/velmode from
//! the NavSatFix status (GBAS 5, SBAS 4, fix 3, no fix 0).

use crate::odometry::{EnuFrame, Trajectory};
use irispath_ingest::views::{ImuView, NavSatFixView};
use nalgebra::{Isometry3, Quaternion, Rotation3, UnitQuaternion, Vector3};

/// The dataformat.txt KITTI ships with every oxts folder.
pub const DATAFORMAT_TXT: &str = "lat:   latitude of the oxts-unit (deg)
lon:   longitude of the oxts-unit (deg)
alt:   altitude of the oxts-unit (m)
roll:  roll angle (rad),  0 = level, positive = left side up (-pi..pi)
pitch: pitch angle (rad), 0 = level, positive = front down (-pi/2..pi/2)
yaw:   heading (rad),     0 = east,  positive = counter clockwise (-pi..pi)
vn:    velocity towards north (m/s)
ve:    velocity towards east (m/s)
vf:    forward velocity, i.e. parallel to earth-surface (m/s)
vl:    leftward velocity, i.e. parallel to earth-surface (m/s)
vu:    upward velocity, i.e. perpendicular to earth-surface (m/s)
ax:    acceleration in x, i.e. in direction of vehicle front (m/s^2)
ay:    acceleration in y, i.e. in direction of vehicle left (m/s^2)
az:    acceleration in z, i.e. in direction of vehicle top (m/s^2)
af:    forward acceleration (m/s^2)
al:    leftward acceleration (m/s^2)
au:    upward acceleration (m/s^2)
wx:    angular rate around x (rad/s)
wy:    angular rate around y (rad/s)
wz:    angular rate around z (rad/s)
wf:    angular rate around forward axis (rad/s)
wl:    angular rate around leftward axis (rad/s)
wu:    angular rate around upward axis (rad/s)
pos_accuracy:  velocity accuracy (north/east in m)
vel_accuracy:  velocity accuracy (north/east in m/s)
navstat:       navigation status (see navstat_to_string)
numsats:       number of satellites tracked by primary GPS receiver
posmode:       position mode of primary GPS receiver (see gps_mode_to_string)
velmode:       velocity mode of primary GPS receiver (see gps_mode_to_string)
orimode:       orientation mode of primary GPS receiver (see gps_mode_to_string)
";

/// IMU samples farther than this from a frame are not used for it.
pub const MAX_IMU_OFFSET_NS: i64 = 10_000_000;
/// Half the window of the central difference giving velocities.
pub const VELOCITY_HALF_WINDOW_NS: i64 = 50_000_000;

/// Everything the oxts lines are computed from.
pub struct OxtsSource {
    /// Sorted by stamp.
    pub imu: Vec<ImuView>,
    /// Pose of the vehicle in the IMU frame.
    pub vehicle_in_imu: Isometry3<f64>,
    /// Vehicle poses from GNSS in `enu`.
    pub gnss: Trajectory,
    pub enu: EnuFrame,
    /// Sorted by stamp.
    pub fixes: Vec<NavSatFixView>,
    /// The primary odometry (vehicle poses, world frame).
    pub primary: Trajectory,
    pub max_extrapolation_ns: i64,
    pub max_gap_ns: i64,
}

fn nearest<T>(items: &[T], t: i64, stamp: impl Fn(&T) -> i64) -> Option<&T> {
    let i = items.partition_point(|x| stamp(x) < t);
    [i.checked_sub(1), Some(i)]
        .into_iter()
        .flatten()
        .filter_map(|j| items.get(j))
        .min_by_key(|x| (stamp(x) - t).abs())
}

fn gps_mode(status: i8) -> i32 {
    match status {
        2 => 5,
        1 => 4,
        0 => 3,
        _ => 0,
    }
}

impl OxtsSource {
    /// The oxts line of a frame at `t` (ns), or why it has none.
    pub fn line(&self, t: i64) -> Result<String, String> {
        let imu = nearest(&self.imu, t, |m| m.header.stamp_ns)
            .filter(|m| (m.header.stamp_ns - t).abs() <= MAX_IMU_OFFSET_NS)
            .ok_or_else(|| format!("no IMU sample within {} ms", MAX_IMU_OFFSET_NS / 1_000_000))?;
        let q = imu.orientation;
        let enu_imu = UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]));
        let enu_base = enu_imu * self.vehicle_in_imu.rotation;
        let (roll, pitch, yaw) = enu_base.euler_angles();
        // Vehicle vectors from IMU vectors; level-frame vectors remove roll and pitch.
        let to_base = self.vehicle_in_imu.rotation.inverse();
        let level = Rotation3::from_euler_angles(roll, pitch, 0.0);
        let a = to_base * Vector3::from(imu.linear_acceleration);
        let w = to_base * Vector3::from(imu.angular_velocity);
        let (a_l, w_l) = (level * a, level * w);
        let gnss = self
            .gnss
            .at(t, self.max_extrapolation_ns, self.max_gap_ns)
            .map_err(|e| e.to_string())?;
        let (lat, lon, alt) = self.enu.to_geodetic(&gnss.translation.vector);
        let before = self.primary.at(
            t - VELOCITY_HALF_WINDOW_NS,
            self.max_extrapolation_ns,
            self.max_gap_ns,
        );
        let after = self.primary.at(
            t + VELOCITY_HALF_WINDOW_NS,
            self.max_extrapolation_ns,
            self.max_gap_ns,
        );
        let here = self
            .primary
            .at(t, self.max_extrapolation_ns, self.max_gap_ns)
            .map_err(|e| e.to_string())?;
        let v_world = match (before, after) {
            (Ok(b), Ok(f)) => {
                (f.translation.vector - b.translation.vector)
                    / (2.0 * VELOCITY_HALF_WINDOW_NS as f64 * 1e-9)
            }
            _ => return Err("no primary odometry around the frame for its velocity".into()),
        };
        let v_body = here.rotation.inverse() * v_world;
        let v_level = level * v_body;
        let v_enu = Rotation3::from_euler_angles(0.0, 0.0, yaw) * v_level;
        let fix = nearest(&self.fixes, t, |f| f.header.stamp_ns);
        let pos_acc = fix
            .map(|f| {
                ((f.position_covariance[0] + f.position_covariance[4]) / 2.0)
                    .max(0.0)
                    .sqrt()
            })
            .unwrap_or(0.0);
        let status = fix.map(|f| f.status).unwrap_or(-1);
        let navstat = if status >= 0 { 4 } else { 0 };
        let mode = gps_mode(status);
        let floats = [
            lat, lon, alt, roll, pitch, yaw, v_enu.y, v_enu.x, v_level.x, v_level.y, v_level.z,
            a.x, a.y, a.z, a_l.x, a_l.y, a_l.z, w.x, w.y, w.z, w_l.x, w_l.y, w_l.z, pos_acc, 0.0,
        ];
        let mut s = floats
            .iter()
            .map(|v| format!("{v}"))
            .collect::<Vec<_>>()
            .join(" ");
        s.push_str(&format!(" {navstat} 0 {mode} {mode} 0"));
        Ok(s)
    }
}
