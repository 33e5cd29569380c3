//! Odometry streams: wheel odometry (scale error, heading drift), FastLIO2 (imu_link in
//! camera_init, slow drift) and LIO-SAM (velodyne in odom, GNSS-bounded noise).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::data::OdometryData;
use crate::noise::{gaussian3, hash3, unit_f64};
use crate::rig::Frame;
use crate::time::seconds_between;
use crate::trajectory::{PlanarPath, Trajectory, POST_ROLL_S, TABLE_STEP_S};

/// Wheel odometry: relative error of the travelled distance.
const WHEEL_SCALE_ERROR: f64 = 0.015;
/// Wheel odometry: heading drift, rad/s (0.1 deg/s).
const WHEEL_YAW_DRIFT: f64 = 0.0017;
/// Wheel odometry twist noise: linear (m/s) and angular (rad/s), 1 sigma.
const WHEEL_TWIST_SIGMA: (f64, f64) = (0.02, 0.005);
/// FastLIO2: translation drift per metre travelled.
const FASTLIO_DRIFT_PER_M: f64 = 0.002;
/// FastLIO2: yaw drift, rad/s.
const FASTLIO_YAW_DRIFT: f64 = 0.00005;
/// FastLIO2: pose noise, metres and radians (1 sigma per axis).
const FASTLIO_POSE_SIGMA: (f64, f64) = (0.01, 0.0009);
/// LIO-SAM: pose noise, metres and radians (1 sigma per axis).
const LIOSAM_POSE_SIGMA: (f64, f64) = (0.015, 0.0005);
/// LiDAR-inertial twist noise: linear (m/s) and angular (rad/s), 1 sigma.
const LIO_TWIST_SIGMA: (f64, f64) = (0.02, 0.002);

/// Error model of one odometry source (recorded in the truth).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OdometryNoise {
    /// Fixed frame.
    pub frame_id: String,
    /// Moving frame.
    pub child_frame_id: String,
    /// What the fixed frame is.
    pub fixed_frame_is: String,
    /// Relative scale error of travelled distance.
    pub scale_error: f64,
    /// Yaw drift, rad/s (the estimate's heading minus the truth grows by this per second).
    pub yaw_drift_rad_per_s: f64,
    /// Translation drift per metre travelled, along `drift_direction`.
    pub drift_per_m: f64,
    /// Unit direction of the translation drift in the fixed frame.
    pub drift_direction: [f64; 3],
    /// White pose noise, metres (1 sigma per axis).
    pub position_sigma_m: f64,
    /// White rotation noise, rad (1 sigma per axis, small-angle).
    pub rotation_sigma_rad: f64,
    /// White twist noise, m/s (1 sigma per axis).
    pub linear_velocity_sigma: f64,
    /// White twist noise, rad/s (1 sigma per axis).
    pub angular_velocity_sigma: f64,
    /// How the estimate is formed, in words.
    pub model: String,
}

/// The error models of all three sources.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OdometryNoiseSet {
    /// `/wheel/odometry`.
    pub wheel: OdometryNoise,
    /// `/Odometry`.
    pub fastlio2: OdometryNoise,
    /// `/lio_sam/mapping/odometry`.
    pub liosam: OdometryNoise,
}

impl OdometryNoiseSet {
    /// The models of `seed` (the FastLIO2 drift direction is drawn from it).
    pub fn new(seed: u64) -> Self {
        let angle = std::f64::consts::TAU * unit_f64(hash3(seed, 0xd1f7, 0));
        let dir = Vector3::new(angle.cos(), angle.sin(), 0.15).normalize();
        let none = [0.0; 3];
        Self {
            wheel: OdometryNoise {
                frame_id: "odom".to_owned(),
                child_frame_id: Frame::BaseLink.name().to_owned(),
                fixed_frame_is: "base_link at the run start, z = 0 (planar)".to_owned(),
                scale_error: WHEEL_SCALE_ERROR,
                yaw_drift_rad_per_s: WHEEL_YAW_DRIFT,
                drift_per_m: 0.0,
                drift_direction: none,
                position_sigma_m: 0.0,
                rotation_sigma_rad: 0.0,
                linear_velocity_sigma: WHEEL_TWIST_SIGMA.0,
                angular_velocity_sigma: WHEEL_TWIST_SIGMA.1,
                model: "pose integrates (1 + scale_error) * true speed along heading \
                        (true yaw - yaw0 + yaw_drift * t); twist = biased true twist + white noise"
                    .to_owned(),
            },
            fastlio2: OdometryNoise {
                frame_id: "camera_init".to_owned(),
                child_frame_id: "body".to_owned(),
                fixed_frame_is: "imu_link at the run start".to_owned(),
                scale_error: 0.0,
                yaw_drift_rad_per_s: FASTLIO_YAW_DRIFT,
                drift_per_m: FASTLIO_DRIFT_PER_M,
                drift_direction: [dir.x, dir.y, dir.z],
                position_sigma_m: FASTLIO_POSE_SIGMA.0,
                rotation_sigma_rad: FASTLIO_POSE_SIGMA.1,
                linear_velocity_sigma: LIO_TWIST_SIGMA.0,
                angular_velocity_sigma: LIO_TWIST_SIGMA.1,
                model: "pose = Drift(t) * truth * Noise (noise in the child frame), Drift = (drift_per_m * distance * \
                        drift_direction, yaw_drift * t about z)"
                    .to_owned(),
            },
            liosam: OdometryNoise {
                frame_id: "odom".to_owned(),
                child_frame_id: "lidar_link".to_owned(),
                fixed_frame_is: "velodyne at the run start".to_owned(),
                scale_error: 0.0,
                yaw_drift_rad_per_s: 0.0,
                drift_per_m: 0.0,
                drift_direction: none,
                position_sigma_m: LIOSAM_POSE_SIGMA.0,
                rotation_sigma_rad: LIOSAM_POSE_SIGMA.1,
                linear_velocity_sigma: LIO_TWIST_SIGMA.0,
                angular_velocity_sigma: LIO_TWIST_SIGMA.1,
                model: "pose = truth * Noise (noise in the child frame; GNSS-coupled: no drift)".to_owned(),
            },
        }
    }
}

/// The wheel-odometry path (integrated once per scenario).
#[derive(Clone, Debug)]
pub(crate) struct WheelPath {
    path: PlanarPath,
}

impl WheelPath {
    /// Integrates the biased speed and heading over the run.
    pub fn new(trajectory: &Trajectory, seconds: f64, noise: &OdometryNoise) -> Self {
        let profile = trajectory.profile();
        let yaw0 = profile.yaw(0.0).0;
        let path = PlanarPath::integrate(
            0.0,
            seconds + POST_ROLL_S,
            0.0,
            TABLE_STEP_S,
            |t| (1.0 + noise.scale_error) * profile.speed(t).0,
            |t| profile.yaw(t).0 - yaw0 + noise.yaw_drift_rad_per_s * t,
        );
        Self { path }
    }
}

/// Covariance with `a` on the first three diagonal entries and `b` on the last three.
fn cov6(a: f64, b: f64) -> [f64; 36] {
    let mut c = [0.0; 36];
    for i in 0..6 {
        c[i * 7] = if i < 3 { a } else { b };
    }
    c
}

/// Small rotation from a scaled axis.
fn small_rotation(v: Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(v)
}

/// Everything the odometry streams need.
pub(crate) struct OdometryModel<'a> {
    /// The route.
    pub trajectory: &'a Trajectory,
    /// Error models.
    pub noise: &'a OdometryNoiseSet,
    /// Wheel path.
    pub wheel: &'a WheelPath,
    /// imu_link in base_link.
    pub imu_mount: Isometry3<f64>,
    /// velodyne in base_link.
    pub velodyne_mount: Isometry3<f64>,
    /// Noise seed.
    pub seed: u64,
}

impl OdometryModel<'_> {
    /// `/wheel/odometry` at `t_ns`.
    pub fn wheel(&self, t_ns: u64, seq: u32) -> OdometryData {
        let n = &self.noise.wheel;
        let tau = seconds_between(self.trajectory.start_unix_ns(), t_ns).max(0.0);
        let profile = self.trajectory.profile();
        let [x, y, s] = self.wheel.path.at(tau);
        let (_, yaw_rate, _) = profile.yaw(tau);
        let yaw = profile.yaw(tau).0 - profile.yaw(0.0).0 + n.yaw_drift_rad_per_s * tau;
        let g = gaussian3(hash3(self.seed, u64::from(seq), 0x3e));
        let v = (1.0 + n.scale_error) * profile.speed(tau).0;
        let pos_sigma = 0.01 + n.scale_error * s;
        let yaw_sigma = 0.001 + n.yaw_drift_rad_per_s * tau;
        let mut pose_cov = cov6(pos_sigma * pos_sigma, yaw_sigma * yaw_sigma);
        pose_cov[14] = 1e-6; // z is fixed by the planar model
        pose_cov[21] = 1e-6;
        pose_cov[28] = 1e-6;
        let (lv, av) = (n.linear_velocity_sigma, n.angular_velocity_sigma);
        OdometryData {
            frame_id: n.frame_id.clone(),
            child_frame_id: n.child_frame_id.clone(),
            pose: Isometry3::from_parts(
                Translation3::new(x, y, 0.0),
                UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
            ),
            pose_covariance: pose_cov,
            linear_velocity: Vector3::new(v + lv * g[0], lv * g[1], 0.0),
            angular_velocity: Vector3::new(0.0, 0.0, yaw_rate + n.yaw_drift_rad_per_s + av * g[2]),
            twist_covariance: cov6(lv * lv, av * av),
        }
    }

    /// True pose of `mount` at `t_ns` relative to its pose at the run start, and its twist in
    /// its own frame.
    fn relative(
        &self,
        mount: &Isometry3<f64>,
        t_ns: u64,
    ) -> (Isometry3<f64>, Vector3<f64>, Vector3<f64>) {
        let start = self.trajectory.pose_at(self.trajectory.start_unix_ns()) * mount;
        let st = self.trajectory.state_at(t_ns);
        let now = st.pose * mount;
        let r = mount.translation.vector;
        let v_world = st.velocity_world + st.pose.rotation * st.angular_velocity_body.cross(&r);
        let lin = now.rotation.inverse() * v_world;
        let ang = mount.rotation.inverse() * st.angular_velocity_body;
        (start.inverse() * now, lin, ang)
    }

    /// A LiDAR-inertial estimate of `mount`'s pose with the drift and noise of `n`.
    fn lio(
        &self,
        n: &OdometryNoise,
        mount: &Isometry3<f64>,
        t_ns: u64,
        seq: u32,
        salt: u64,
    ) -> OdometryData {
        let (truth, lin, ang) = self.relative(mount, t_ns);
        let tau = seconds_between(self.trajectory.start_unix_ns(), t_ns).max(0.0);
        let distance = self.trajectory.state_at(t_ns).distance_m;
        let drift = Isometry3::from_parts(
            Translation3::from(Vector3::from(n.drift_direction) * (n.drift_per_m * distance)),
            UnitQuaternion::from_euler_angles(0.0, 0.0, n.yaw_drift_rad_per_s * tau),
        );
        let h = hash3(self.seed, u64::from(seq), salt);
        let (gp, gr) = (
            Vector3::from(gaussian3(h)),
            Vector3::from(gaussian3(h ^ 0x55)),
        );
        let (gv, gw) = (
            Vector3::from(gaussian3(h ^ 0xaa)),
            Vector3::from(gaussian3(h ^ 0xcc)),
        );
        let noise = Isometry3::from_parts(
            Translation3::from(gp * n.position_sigma_m),
            small_rotation(gr * n.rotation_sigma_rad),
        );
        let (ps, rs) = (n.position_sigma_m, n.rotation_sigma_rad);
        let (lv, av) = (n.linear_velocity_sigma, n.angular_velocity_sigma);
        OdometryData {
            frame_id: n.frame_id.clone(),
            child_frame_id: n.child_frame_id.clone(),
            pose: drift * truth * noise,
            pose_covariance: cov6(ps * ps, rs * rs),
            linear_velocity: lin + gv * lv,
            angular_velocity: ang + gw * av,
            twist_covariance: cov6(lv * lv, av * av),
        }
    }

    /// `/Odometry` (FastLIO2, imu_link "body" in "camera_init") at `t_ns`.
    pub fn fastlio2(&self, t_ns: u64, seq: u32) -> OdometryData {
        self.lio(&self.noise.fastlio2, &self.imu_mount, t_ns, seq, 0xfa57)
    }

    /// `/lio_sam/mapping/odometry` (velodyne "lidar_link" in "odom") at `t_ns`.
    pub fn liosam(&self, t_ns: u64, seq: u32) -> OdometryData {
        self.lio(&self.noise.liosam, &self.velodyne_mount, t_ns, seq, 0x1105)
    }
}
