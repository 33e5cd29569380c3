//! The Copernicus sensor rig: frames, extrinsics, camera models and LiDAR specs.
//!
//! Conventions: base_link x forward, y left, z up, origin 0.3 m above the ground; camera
//! optical frames z forward, x right, y down. Every extrinsic is the pose of the frame in
//! base_link (maps frame coordinates to base_link coordinates).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::config::{SynthConfig, REFERENCE_IR_SIZE, REFERENCE_RGB_SIZE};
use crate::data::CameraInfoData;
use crate::sensors::livox;

/// Height of the base_link origin above the ground, metres.
pub const BASE_HEIGHT_M: f64 = 0.3;

/// IR camera position in base_link (about 1.0 m above the ground).
const IR_POSITION: [f64; 3] = [0.45, -0.18, 0.70];
/// IR camera pitch below the horizon, degrees.
const IR_PITCH_DEG: f64 = 12.0;
/// RGB camera position relative to the IR camera, in base_link axes (the paper's measured
/// RGB-IR offset: x 7 cm, y 36 cm, z -13 cm).
const RGB_FROM_IR_OFFSET: [f64; 3] = [0.07, 0.36, -0.13];
/// Extra pitch of the RGB camera below the IR camera, degrees (the paper's -16 deg).
const RGB_EXTRA_PITCH_DEG: f64 = 16.0;
/// IMU position in base_link.
const IMU_POSITION: [f64; 3] = [0.05, 0.0, 0.12];
/// GNSS antenna lever arm in base_link.
const GNSS_POSITION: [f64; 3] = [-0.2, 0.0, 1.2];
/// Velodyne position in base_link (1.4 m above the ground), mounted level.
const VELODYNE_POSITION: [f64; 3] = [0.0, 0.0, 1.1];
/// Mid360 position in base_link.
const MID360_POSITION: [f64; 3] = [0.32, 0.0, 0.52];
/// Mid360 forward-down tilt, degrees.
const MID360_PITCH_DEG: f64 = 30.0;
/// HAP position in base_link.
const HAP_POSITION: [f64; 3] = [0.58, 0.0, 0.30];
/// HAP downward tilt, degrees.
const HAP_PITCH_DEG: f64 = 6.0;

/// RGB intrinsics at 2048x1536: focal length (70 deg horizontal FOV), principal point,
/// plumb_bob k1 k2 p1 p2 k3.
const RGB_REF_F: f64 = 1462.4;
const RGB_REF_C: (f64, f64) = (1031.2, 761.9);
const RGB_REF_D: [f64; 5] = [-0.085, 0.062, 0.0006, -0.0004, -0.011];
/// IR intrinsics at 640x512 (50 deg horizontal FOV).
const IR_REF_F: f64 = 686.3;
const IR_REF_C: (f64, f64) = (321.3, 253.4);
const IR_REF_D: [f64; 5] = [-0.12, 0.09, -0.0008, 0.0005, -0.02];
/// Most fixed-point iterations of the plumb_bob undistortion.
const UNDISTORT_ITERATIONS: usize = 50;
/// The undistortion stops once an iteration moves the point by less than this (normalised
/// units; 1e-13 is far below a millionth of a pixel).
const UNDISTORT_TOLERANCE: f64 = 1e-13;

/// Real VLP-32C laser elevations, degrees, sorted ascending (ring 0 lowest).
pub const VLP32C_ELEVATIONS_DEG: [f64; 32] = [
    -25.0, -15.639, -11.31, -8.843, -7.254, -6.148, -5.333, -4.667, -4.0, -3.667, -3.333, -3.0,
    -2.667, -2.333, -2.0, -1.667, -1.333, -1.0, -0.667, -0.333, 0.0, 0.333, 0.667, 1.0, 1.333,
    1.667, 2.333, 3.333, 4.667, 7.0, 10.333, 15.0,
];
/// Velodyne azimuth columns per revolution at full density (0.2 deg steps).
const VELODYNE_FULL_COLUMNS: f64 = 1800.0;
/// Fewest Velodyne columns at any density.
const VELODYNE_MIN_COLUMNS: u32 = 90;
/// Mid360 rays per 100 ms scan at full density: about a quarter of them meet the ground
/// within range (the tilted dome looks at the sky behind and above), which leaves about
/// 20 000 points per scan.
const MID360_FULL_RAYS: f64 = 84_000.0;
/// HAP rays per 100 ms scan at full density (about 16 500 ground returns).
const HAP_FULL_RAYS: f64 = 24_000.0;
/// Fewest rays per Livox scan at any density.
const LIVOX_MIN_RAYS: u32 = 1000;

/// A frame of the rig.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Frame {
    /// The vehicle frame.
    BaseLink,
    /// Xsens MTi-680G.
    ImuLink,
    /// GNSS antenna phase centre.
    GnssLink,
    /// Velodyne VLP-32C.
    Velodyne,
    /// Livox Mid360.
    LivoxMid360,
    /// Livox HAP.
    LivoxHap,
    /// FLIR BlackFly S optical frame.
    RgbCameraOptical,
    /// FLIR Hadron optical frame.
    IrCameraOptical,
}

impl Frame {
    /// Every frame, base_link first.
    pub const ALL: [Frame; 8] = [
        Frame::BaseLink,
        Frame::ImuLink,
        Frame::GnssLink,
        Frame::Velodyne,
        Frame::LivoxMid360,
        Frame::LivoxHap,
        Frame::RgbCameraOptical,
        Frame::IrCameraOptical,
    ];

    /// The frame id used in headers and transforms.
    pub fn name(self) -> &'static str {
        match self {
            Frame::BaseLink => "base_link",
            Frame::ImuLink => "imu_link",
            Frame::GnssLink => "gnss_link",
            Frame::Velodyne => "velodyne",
            Frame::LivoxMid360 => "livox_mid360",
            Frame::LivoxHap => "livox_hap",
            Frame::RgbCameraOptical => "rgb_camera_optical",
            Frame::IrCameraOptical => "ir_camera_optical",
        }
    }

    /// The frame with this id.
    pub fn from_name(name: &str) -> Option<Frame> {
        Frame::ALL.into_iter().find(|f| f.name() == name)
    }
}

/// Pinhole camera with plumb_bob (Brown-Conrady) distortion, pixel centres at integers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraModel {
    /// Optical frame id.
    pub frame_id: String,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length x, pixels.
    pub fx: f64,
    /// Focal length y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// plumb_bob coefficients k1 k2 p1 p2 k3.
    pub distortion: [f64; 5],
}

impl CameraModel {
    /// Model at `size` scaled from reference intrinsics at `ref_size`: same horizontal FOV,
    /// square pixels, principal-point offset from the centre scaled with the width.
    fn scaled(
        frame: Frame,
        ref_size: (u32, u32),
        f: f64,
        c: (f64, f64),
        d: [f64; 5],
        size: (u32, u32),
    ) -> Self {
        let s = f64::from(size.0) / f64::from(ref_size.0);
        let centre = |n: u32| (f64::from(n) - 1.0) / 2.0;
        Self {
            frame_id: frame.name().to_owned(),
            width: size.0,
            height: size.1,
            fx: f * s,
            fy: f * s,
            cx: centre(size.0) + (c.0 - centre(ref_size.0)) * s,
            cy: centre(size.1) + (c.1 - centre(ref_size.1)) * s,
            distortion: d,
        }
    }

    /// Row-major camera matrix K.
    pub fn k(&self) -> [f64; 9] {
        [self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0]
    }

    /// Row-major projection matrix P = [K | 0] (unrectified monocular camera).
    pub fn p(&self) -> [f64; 12] {
        [
            self.fx, 0.0, self.cx, 0.0, 0.0, self.fy, self.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
        ]
    }

    /// Horizontal field of view of the undistorted pinhole, degrees.
    pub fn hfov_deg(&self) -> f64 {
        2.0 * (f64::from(self.width) / 2.0 / self.fx).atan().to_degrees()
    }

    /// Applies plumb_bob distortion to normalised coordinates.
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.distortion;
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        (
            x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
        )
    }

    /// Inverts [`CameraModel::distort`] by fixed-point iteration.
    pub fn undistort(&self, xd: f64, yd: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.distortion;
        let (mut x, mut y) = (xd, yd);
        for _ in 0..UNDISTORT_ITERATIONS {
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
            let dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
            let dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
            let (nx, ny) = ((xd - dx) / radial, (yd - dy) / radial);
            let step = (nx - x).abs().max((ny - y).abs());
            (x, y) = (nx, ny);
            if step < UNDISTORT_TOLERANCE {
                break;
            }
        }
        (x, y)
    }

    /// Largest squared normalised radius up to which the radial distortion r (1 + k1 r^2 +
    /// k2 r^4 + k3 r^6) still grows with r (capped at r = 3). Beyond it the polynomial folds
    /// back and points far outside the field of view would land on the image.
    pub fn max_radius2(&self) -> f64 {
        const CAP: f64 = 9.0;
        const STEP: f64 = 0.01;
        let [k1, k2, _, _, k3] = self.distortion;
        let slope = |s: f64| 1.0 + s * (3.0 * k1 + s * (5.0 * k2 + s * 7.0 * k3));
        let mut s = 0.0;
        while s < CAP {
            if slope(s + STEP) <= 0.0 {
                return s;
            }
            s += STEP;
        }
        CAP
    }

    /// Pixel (u, v) of a point in the optical frame; `None` behind the camera or beyond the
    /// radius where the distortion model stops being one-to-one.
    pub fn project(&self, p: &Vector3<f64>) -> Option<(f64, f64)> {
        if p.z <= 1e-9 {
            return None;
        }
        let (x, y) = (p.x / p.z, p.y / p.z);
        if x * x + y * y > self.max_radius2() {
            return None;
        }
        let (xd, yd) = self.distort(x, y);
        Some((self.fx * xd + self.cx, self.fy * yd + self.cy))
    }

    /// Ray (x, y, 1) in the optical frame through pixel position (u, v).
    pub fn ray(&self, u: f64, v: f64) -> Vector3<f64> {
        let (x, y) = self.undistort((u - self.cx) / self.fx, (v - self.cy) / self.fy);
        Vector3::new(x, y, 1.0)
    }

    /// Whether a pixel position lies on the image (pixel centres at integers).
    pub fn contains(&self, u: f64, v: f64) -> bool {
        u >= -0.5
            && v >= -0.5
            && u < f64::from(self.width) - 0.5
            && v < f64::from(self.height) - 0.5
    }

    /// The sensor_msgs/CameraInfo content of this model.
    pub fn camera_info(&self) -> CameraInfoData {
        CameraInfoData {
            frame_id: self.frame_id.clone(),
            width: self.width,
            height: self.height,
            distortion_model: "plumb_bob".to_owned(),
            d: self.distortion.to_vec(),
            k: self.k(),
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: self.p(),
        }
    }
}

/// Velodyne VLP-32C scan geometry and noise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VelodyneSpec {
    /// Laser elevations, degrees, ascending; the index is the ring number.
    pub elevations_deg: Vec<f64>,
    /// Azimuth columns per revolution (1800 at full density).
    pub columns: u32,
    /// Azimuth of column 0, radians, CCW from x; the head turns clockwise seen from above.
    pub start_azimuth_rad: f64,
    /// Revolutions per second (= scans per second).
    pub rate_hz: f64,
    /// Closest return, metres.
    pub min_range_m: f64,
    /// Farthest return, metres.
    pub max_range_m: f64,
    /// Range noise (1 sigma), metres.
    pub range_noise_m: f64,
    /// Beam divergence (footprint per metre of range), radians.
    pub beam_divergence_rad: f64,
    /// Intensity noise (1 sigma), intensity units.
    pub intensity_noise: f64,
}

/// Livox (Mid360 or HAP) scan geometry and noise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LivoxSpec {
    /// Model name.
    pub model: String,
    /// Scan pattern, in words.
    pub pattern: String,
    /// Rays fired per scan (returns are those that hit the ground in range).
    pub rays_per_scan: u32,
    /// Laser lines.
    pub lines: u8,
    /// Horizontal field of view (min, max), degrees, CCW from x.
    pub azimuth_deg: (f64, f64),
    /// Vertical field of view (min, max), degrees, in the sensor frame.
    pub elevation_deg: (f64, f64),
    /// Scans per second.
    pub rate_hz: f64,
    /// Closest return, metres.
    pub min_range_m: f64,
    /// Farthest return, metres.
    pub max_range_m: f64,
    /// Range noise (1 sigma), metres.
    pub range_noise_m: f64,
    /// Beam divergence, radians.
    pub beam_divergence_rad: f64,
}

/// Poses of the rig frames in base_link, camera models and LiDAR specs.
#[derive(Clone, Debug, PartialEq)]
pub struct Rig {
    /// IMU frame in base_link.
    pub imu_link: Isometry3<f64>,
    /// GNSS antenna in base_link (the lever arm).
    pub gnss_link: Isometry3<f64>,
    /// Velodyne in base_link.
    pub velodyne: Isometry3<f64>,
    /// Mid360 in base_link.
    pub livox_mid360: Isometry3<f64>,
    /// HAP in base_link.
    pub livox_hap: Isometry3<f64>,
    /// RGB optical frame in base_link.
    pub rgb_camera_optical: Isometry3<f64>,
    /// IR optical frame in base_link.
    pub ir_camera_optical: Isometry3<f64>,
    /// RGB camera model.
    pub rgb_camera: CameraModel,
    /// IR camera model.
    pub ir_camera: CameraModel,
    /// Velodyne spec.
    pub velodyne_spec: VelodyneSpec,
    /// Mid360 spec.
    pub mid360_spec: LivoxSpec,
    /// HAP spec.
    pub hap_spec: LivoxSpec,
}

/// Rotation of a body-aligned mount pitched down by `pitch_deg` (positive about +y).
fn pitched(pitch_deg: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch_deg.to_radians())
}

/// Rotation from optical axes (z forward, x right, y down) to body axes (x fwd, y left, z up).
fn optical_in_body() -> UnitQuaternion<f64> {
    let m = Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

fn pose(t: [f64; 3], r: UnitQuaternion<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(t[0], t[1], t[2]), r)
}

impl Rig {
    /// The rig for a config (camera sizes and LiDAR densities follow the RGB size).
    pub fn new(cfg: &SynthConfig) -> Self {
        let rgb_position = [
            IR_POSITION[0] + RGB_FROM_IR_OFFSET[0],
            IR_POSITION[1] + RGB_FROM_IR_OFFSET[1],
            IR_POSITION[2] + RGB_FROM_IR_OFFSET[2],
        ];
        let density = cfg.density_scale();
        let scaled_count = |full: f64, min: u32| ((full * density).round() as u32).max(min);
        Self {
            imu_link: pose(IMU_POSITION, UnitQuaternion::identity()),
            gnss_link: pose(GNSS_POSITION, UnitQuaternion::identity()),
            velodyne: pose(VELODYNE_POSITION, UnitQuaternion::identity()),
            livox_mid360: pose(MID360_POSITION, pitched(MID360_PITCH_DEG)),
            livox_hap: pose(HAP_POSITION, pitched(HAP_PITCH_DEG)),
            ir_camera_optical: pose(IR_POSITION, pitched(IR_PITCH_DEG) * optical_in_body()),
            rgb_camera_optical: pose(
                rgb_position,
                pitched(IR_PITCH_DEG + RGB_EXTRA_PITCH_DEG) * optical_in_body(),
            ),
            rgb_camera: CameraModel::scaled(
                Frame::RgbCameraOptical,
                REFERENCE_RGB_SIZE,
                RGB_REF_F,
                RGB_REF_C,
                RGB_REF_D,
                cfg.rgb_size,
            ),
            ir_camera: CameraModel::scaled(
                Frame::IrCameraOptical,
                REFERENCE_IR_SIZE,
                IR_REF_F,
                IR_REF_C,
                IR_REF_D,
                cfg.ir_size(),
            ),
            velodyne_spec: VelodyneSpec {
                elevations_deg: VLP32C_ELEVATIONS_DEG.to_vec(),
                columns: scaled_count(VELODYNE_FULL_COLUMNS, VELODYNE_MIN_COLUMNS),
                start_azimuth_rad: std::f64::consts::PI,
                rate_hz: 10.0,
                min_range_m: 1.0,
                max_range_m: 100.0,
                range_noise_m: 0.01,
                beam_divergence_rad: 0.003,
                intensity_noise: 2.0,
            },
            mid360_spec: LivoxSpec {
                model: "Livox Mid-360".to_owned(),
                pattern: livox::mid360_pattern(),
                rays_per_scan: scaled_count(MID360_FULL_RAYS, LIVOX_MIN_RAYS),
                lines: 4,
                azimuth_deg: (-180.0, 180.0),
                elevation_deg: (-7.0, 52.0),
                rate_hz: 10.0,
                min_range_m: 0.1,
                max_range_m: 70.0,
                range_noise_m: 0.02,
                beam_divergence_rad: 0.0047,
            },
            hap_spec: LivoxSpec {
                model: "Livox HAP (TX)".to_owned(),
                pattern: livox::hap_pattern(),
                rays_per_scan: scaled_count(HAP_FULL_RAYS, LIVOX_MIN_RAYS),
                lines: 6,
                azimuth_deg: (-60.0, 60.0),
                elevation_deg: (-12.5, 12.5),
                rate_hz: 10.0,
                min_range_m: 0.5,
                max_range_m: 150.0,
                range_noise_m: 0.02,
                beam_divergence_rad: 0.002,
            },
        }
    }

    /// Pose of `frame` in base_link (identity for base_link itself).
    pub fn extrinsic(&self, frame: Frame) -> Isometry3<f64> {
        match frame {
            Frame::BaseLink => Isometry3::identity(),
            Frame::ImuLink => self.imu_link,
            Frame::GnssLink => self.gnss_link,
            Frame::Velodyne => self.velodyne,
            Frame::LivoxMid360 => self.livox_mid360,
            Frame::LivoxHap => self.livox_hap,
            Frame::RgbCameraOptical => self.rgb_camera_optical,
            Frame::IrCameraOptical => self.ir_camera_optical,
        }
    }

    /// Pose of the RGB optical frame in the IR optical frame (what the calibration estimates).
    pub fn rgb_in_ir(&self) -> Isometry3<f64> {
        self.ir_camera_optical.inverse() * self.rgb_camera_optical
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rig() -> Rig {
        Rig::new(&SynthConfig::new(1.0, false, (2048, 1536)))
    }

    #[test]
    fn cameras_look_forward_and_down() {
        let rig = rig();
        let fwd = |iso: &Isometry3<f64>| iso.rotation * Vector3::z();
        let ir = fwd(&rig.ir_camera_optical);
        let rgb = fwd(&rig.rgb_camera_optical);
        assert!((ir.z.asin().to_degrees() + 12.0).abs() < 1e-9);
        assert!((rgb.z.asin().to_degrees() + 28.0).abs() < 1e-9);
        assert!((rig.ir_camera_optical.translation.z + BASE_HEIGHT_M - 1.0).abs() < 1e-9);
        // Optical x is the vehicle's right.
        assert!(((rig.ir_camera_optical.rotation * Vector3::x()) + Vector3::y()).norm() < 1e-9);
        let d =
            rig.rgb_camera_optical.translation.vector - rig.ir_camera_optical.translation.vector;
        assert!((d - Vector3::new(0.07, 0.36, -0.13)).norm() < 1e-12);
        let angle = rig.rgb_in_ir().rotation.angle().to_degrees();
        assert!((angle - 16.0).abs() < 1e-9);
    }

    #[test]
    fn intrinsics_scale_and_distortion_inverts() {
        let rig = rig();
        assert!((rig.rgb_camera.hfov_deg() - 70.0).abs() < 0.1);
        assert!((rig.ir_camera.hfov_deg() - 50.0).abs() < 0.1);
        let small = Rig::new(&SynthConfig::new(1.0, false, (512, 384)));
        assert!((small.rgb_camera.hfov_deg() - 70.0).abs() < 0.1);
        assert_eq!((small.ir_camera.width, small.ir_camera.height), (160, 128));
        // The image corners lie well inside the one-to-one region of the distortion.
        for cam in [&rig.rgb_camera, &rig.ir_camera] {
            let corner = cam.ray(0.0, 0.0);
            assert!(corner.x.powi(2) + corner.y.powi(2) < 0.5 * cam.max_radius2());
        }
        // A point 80 deg off the axis folds back onto the image without the check.
        let side = Vector3::new(80f64.to_radians().tan(), 0.0, 1.0);
        assert!(rig.rgb_camera.project(&side).is_none());
        for cam in [&rig.rgb_camera, &rig.ir_camera, &small.ir_camera] {
            for (u, v) in [
                (0.0, 0.0),
                (cam.cx, cam.cy),
                (f64::from(cam.width) - 1.0, 17.0),
            ] {
                let ray = cam.ray(u, v);
                let (pu, pv) = cam.project(&(ray * 3.7)).unwrap_or((f64::NAN, f64::NAN));
                assert!(
                    (pu - u).abs() < 1e-6 && (pv - v).abs() < 1e-6,
                    "{u} {v}: {pu} {pv}"
                );
            }
        }
    }

    #[test]
    fn frames_round_trip_by_name() {
        for f in Frame::ALL {
            assert_eq!(Frame::from_name(f.name()), Some(f));
        }
        assert_eq!(rig().extrinsic(Frame::BaseLink), Isometry3::identity());
    }
}
