//! The ground truth of a run, as one serde document (written as JSON next to the bag).

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use crate::config::SynthConfig;
use crate::geodesy::GeoPoint;
use crate::rig::{Frame, LivoxSpec, VelodyneSpec};
use crate::scenario::Scenario;
use crate::schedule::{LatencyModel, SensorId};
use crate::sensors::camera::{
    IR_COLUMN_FPN_COUNTS, IR_COUNTS_AT_REFERENCE, IR_COUNTS_PER_K, IR_NOISE_COUNTS, IR_REFERENCE_C,
};
use crate::sensors::{GnssNoise, ImuNoise, OdometryNoiseSet, HAP_POINT_STEP, VELODYNE_POINT_STEP};
use crate::time;
use crate::trajectory::RouteProfile;
use crate::vibration::VibrationModel;
use crate::world::{LayoutParams, TerrainClass};

/// Rate of the trajectory samples in the truth, Hz.
pub const TRAJECTORY_RATE_HZ: u64 = 100;
/// Preferred class-grid cell, metres.
const GRID_CELL_M: f64 = 1.0;
/// Margin of the class grid around the driven area, metres.
const GRID_MARGIN_M: f64 = 10.0;
/// Most cells in the class grid (the cell grows for long runs).
const GRID_MAX_CELLS: f64 = 250_000.0;

/// A pose as plain numbers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseTruth {
    /// Translation, metres.
    pub translation: [f64; 3],
    /// Rotation quaternion x y z w.
    pub rotation_xyzw: [f64; 4],
}

impl PoseTruth {
    /// Plain numbers of an isometry (rounded to 1e-9).
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        let t = iso.translation.vector;
        let q = iso.rotation.coords;
        Self {
            translation: [round(t.x, 1e9), round(t.y, 1e9), round(t.z, 1e9)],
            rotation_xyzw: [
                round(q.x, 1e12),
                round(q.y, 1e12),
                round(q.z, 1e12),
                round(q.w, 1e12),
            ],
        }
    }
}

/// A static frame of the rig.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameTruth {
    /// Parent (always base_link).
    pub parent: String,
    /// The frame.
    pub child: String,
    /// Pose of the frame in the parent.
    pub pose: PoseTruth,
}

/// A camera model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraTruth {
    /// Image stream.
    pub sensor: SensorId,
    /// Optical frame.
    pub frame_id: String,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `"plumb_bob"`.
    pub distortion_model: String,
    /// Row-major K.
    pub k: [f64; 9],
    /// k1 k2 p1 p2 k3.
    pub d: Vec<f64>,
    /// Horizontal FOV of the pinhole, degrees.
    pub hfov_deg: f64,
    /// Image encoding.
    pub encoding: String,
}

/// The LiDAR specs and point layouts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LidarTruth {
    /// Velodyne VLP-32C.
    pub velodyne: VelodyneSpec,
    /// Livox Mid360.
    pub mid360: LivoxSpec,
    /// Livox HAP.
    pub hap: LivoxSpec,
    /// Velodyne point layout.
    pub velodyne_layout: String,
    /// HAP point layout.
    pub hap_layout: String,
    /// Conventions shared by all three.
    pub conventions: String,
}

/// Radiometric model of the raw thermal output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThermalTruth {
    /// counts = counts_at_reference + counts_per_k * (T - reference_c) + column FPN + noise.
    pub model: String,
    /// Counts at the reference temperature.
    pub counts_at_reference: f32,
    /// Reference temperature, Celsius.
    pub reference_c: f32,
    /// Counts per kelvin.
    pub counts_per_k: f32,
    /// Temporal noise, counts (1 sigma).
    pub noise_counts: f32,
    /// Column fixed-pattern noise, counts (1 sigma).
    pub column_fpn_counts: f64,
}

/// Terrain class of every cell of a grid over the driven area.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassGrid {
    /// World (x, y) of the south-west corner of cell (0, 0).
    pub origin: [f64; 2],
    /// Cell side, metres.
    pub cell_m: f64,
    /// Cells per row (west to east).
    pub columns: usize,
    /// One string per row, south to north; character c is the class index of the cell centre
    /// (as a decimal digit).
    pub rows: Vec<String>,
}

/// Terrain classes, layout and grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TerrainTruth {
    /// Classes with all their properties.
    pub classes: Vec<TerrainClass>,
    /// Layout parameters (with this code, enough to recompute `World::class_at`).
    pub layout: LayoutParams,
    /// Coarse class grid over the driven area.
    pub grid: ClassGrid,
}

/// One trajectory sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectorySample {
    /// Unix ns.
    pub t_ns: u64,
    /// base_link position in the world, metres.
    pub position: [f64; 3],
    /// base_link orientation in the world, x y z w.
    pub rotation_xyzw: [f64; 4],
    /// Velocity in base_link, m/s.
    pub velocity_body: [f64; 3],
    /// Speed, m/s.
    pub speed: f64,
    /// Yaw rate, rad/s.
    pub yaw_rate: f64,
    /// Terrain class under base_link.
    pub class: u8,
    /// Vertical-vibration RMS the IMU feels, m/s^2.
    pub vibration_rms: f64,
}

/// The route.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryTruth {
    /// What the samples describe.
    pub frame: String,
    /// Sample rate, Hz.
    pub rate_hz: u64,
    /// Analytic speed and heading profile.
    pub profile: RouteProfile,
    /// Samples from the start to the end of the run.
    pub samples: Vec<TrajectorySample>,
}

/// Timing of one stream.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StreamTruth {
    /// Stream.
    pub sensor: SensorId,
    /// Topic.
    pub topic: String,
    /// Samples per second (0: once).
    pub rate_hz: u64,
    /// First stamp after the run start, ns.
    pub phase_ns: u64,
    /// Record-time latency model.
    pub latency: LatencyModel,
    /// Samples in the run.
    pub count: usize,
    /// What the header stamp means.
    pub stamp_is: String,
}

/// Everything later stages are checked against.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Generator name and version.
    pub generator: String,
    /// The config (rebuild with `Scenario::from_truth`).
    pub config: SynthConfig,
    /// Run start, Unix ns.
    pub start_unix_ns: u64,
    /// Run start, local time (IST).
    pub start_local_time: String,
    /// Run end, Unix ns (every stamp is before it).
    pub end_unix_ns: u64,
    /// World frame conventions.
    pub world_frame: String,
    /// Geodetic position of the world origin.
    pub gnss_origin: GeoPoint,
    /// Every rig frame's pose in base_link.
    pub frames: Vec<FrameTruth>,
    /// Pose of the RGB optical frame in the IR optical frame.
    pub rgb_in_ir: PoseTruth,
    /// Both camera models.
    pub cameras: Vec<CameraTruth>,
    /// Thermal radiometry.
    pub thermal: ThermalTruth,
    /// LiDARs.
    pub lidars: LidarTruth,
    /// Terrain.
    pub terrain: TerrainTruth,
    /// IMU vibration signal model.
    pub vibration: VibrationModel,
    /// The route.
    pub trajectory: TrajectoryTruth,
    /// Stream timing and latency.
    pub streams: Vec<StreamTruth>,
    /// IMU errors.
    pub imu_noise: ImuNoise,
    /// GNSS errors.
    pub gnss_noise: GnssNoise,
    /// Odometry errors.
    pub odometry_noise: OdometryNoiseSet,
}

/// `x` rounded to a multiple of `1 / scale`.
fn round(x: f64, scale: f64) -> f64 {
    (x * scale).round() / scale
}

fn stamp_meaning(sensor: SensorId) -> &'static str {
    match sensor {
        SensorId::Velodyne | SensorId::Mid360 | SensorId::Hap => "scan start",
        SensorId::FastLio2 => "end of the Mid360 scan it was computed from",
        SensorId::LioSam => "start of the Velodyne scan it was computed from",
        SensorId::TfStatic => "run start",
        _ => "capture time",
    }
}

impl Truth {
    /// Gathers the truth of a scenario.
    pub fn build(s: &Scenario) -> Truth {
        let rig = s.rig();
        let world = s.world();
        let (start, end) = (s.start_unix_ns(), s.end_unix_ns());
        let samples = trajectory_samples(s);
        let cameras = [
            (SensorId::Rgb, &rig.rgb_camera, "rgb8"),
            (SensorId::Ir, &rig.ir_camera, "mono16"),
        ]
        .into_iter()
        .map(|(sensor, m, encoding)| CameraTruth {
            sensor,
            frame_id: m.frame_id.clone(),
            width: m.width,
            height: m.height,
            distortion_model: "plumb_bob".to_owned(),
            k: m.k(),
            d: m.distortion.to_vec(),
            hfov_deg: m.hfov_deg(),
            encoding: encoding.to_owned(),
        })
        .collect();
        Truth {
            generator: format!("irispath-synth {}", env!("CARGO_PKG_VERSION")),
            config: s.config().clone(),
            start_unix_ns: start,
            start_local_time: time::start_iso_ist(s.config().night).to_owned(),
            end_unix_ns: end,
            world_frame: "ENU at gnss_origin: x east, y north, z up; flat ground at z = 0; \
                          base_link x forward, y left, z up, 0.3 m above the ground"
                .to_owned(),
            gnss_origin: world.origin(),
            frames: Frame::ALL[1..]
                .iter()
                .map(|&f| FrameTruth {
                    parent: Frame::BaseLink.name().to_owned(),
                    child: f.name().to_owned(),
                    pose: PoseTruth::from_isometry(&rig.extrinsic(f)),
                })
                .collect(),
            rgb_in_ir: PoseTruth::from_isometry(&rig.rgb_in_ir()),
            cameras,
            thermal: ThermalTruth {
                model: "counts = counts_at_reference + counts_per_k * (T_celsius - reference_c) \
                        + column_fpn + noise; mono16 little-endian"
                    .to_owned(),
                counts_at_reference: IR_COUNTS_AT_REFERENCE,
                reference_c: IR_REFERENCE_C,
                counts_per_k: IR_COUNTS_PER_K,
                noise_counts: IR_NOISE_COUNTS,
                column_fpn_counts: IR_COLUMN_FPN_COUNTS,
            },
            lidars: LidarTruth {
                velodyne: rig.velodyne_spec.clone(),
                mid360: rig.mid360_spec.clone(),
                hap: rig.hap_spec.clone(),
                velodyne_layout: format!(
                    "x@0 y@4 z@8 intensity@12 float32, ring@16 uint16, time@18 float32 \
                     (s since scan start); point_step {VELODYNE_POINT_STEP}"
                ),
                hap_layout: format!(
                    "x@0 y@4 z@8 intensity@12 float32, tag@16 line@17 uint8, timestamp@18 \
                     float64 (absolute s); point_step {HAP_POINT_STEP}"
                ),
                conventions: "points in the sensor frame at each ray's firing time (motion \
                              distorted); only ground returns within range; header stamp = \
                              scan start; scans last 1 / rate_hz"
                    .to_owned(),
            },
            terrain: TerrainTruth {
                classes: world.classes().to_vec(),
                layout: world.layout_params().clone(),
                grid: class_grid(s, &samples),
            },
            vibration: s.vibration().clone(),
            trajectory: TrajectoryTruth {
                frame: "base_link in the world (ENU)".to_owned(),
                rate_hz: TRAJECTORY_RATE_HZ,
                profile: s.trajectory().profile().clone(),
                samples,
            },
            streams: SensorId::ALL
                .iter()
                .map(|&sensor| {
                    let t = sensor.timing();
                    StreamTruth {
                        sensor,
                        topic: sensor.topic().to_owned(),
                        rate_hz: t.rate_hz,
                        phase_ns: t.phase_ns,
                        latency: t.latency,
                        count: t.samples(start, end - start).len(),
                        stamp_is: stamp_meaning(sensor).to_owned(),
                    }
                })
                .collect(),
            imu_noise: s.imu_noise().clone(),
            gnss_noise: s.gnss_noise().clone(),
            odometry_noise: s.odometry_noise().clone(),
        }
    }
}

fn trajectory_samples(s: &Scenario) -> Vec<TrajectorySample> {
    let step = 1_000_000_000 / TRAJECTORY_RATE_HZ;
    let (start, end) = (s.start_unix_ns(), s.end_unix_ns());
    (0..)
        .map(|i| start + i * step)
        .take_while(|&t| t <= end)
        .map(|t_ns| {
            let st = s.trajectory().state_at(t_ns);
            let p = st.pose.translation.vector;
            let q = st.pose.rotation.coords;
            let v = st.velocity_body;
            TrajectorySample {
                t_ns,
                position: [round(p.x, 1e6), round(p.y, 1e6), round(p.z, 1e6)],
                rotation_xyzw: [
                    round(q.x, 1e9),
                    round(q.y, 1e9),
                    round(q.z, 1e9),
                    round(q.w, 1e9),
                ],
                velocity_body: [round(v.x, 1e6), round(v.y, 1e6), round(v.z, 1e6)],
                speed: round(st.speed, 1e6),
                yaw_rate: round(st.angular_velocity_body.z, 1e6),
                class: s.world().class_at(p.x, p.y).0,
                vibration_rms: round(s.vibration_amplitude_at(t_ns), 1e4),
            }
        })
        .collect()
}

fn class_grid(s: &Scenario, samples: &[TrajectorySample]) -> ClassGrid {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in samples {
        for k in 0..2 {
            lo[k] = lo[k].min(p.position[k] - GRID_MARGIN_M);
            hi[k] = hi[k].max(p.position[k] + GRID_MARGIN_M);
        }
    }
    let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
    let cell = GRID_CELL_M.max((area / GRID_MAX_CELLS).sqrt().ceil());
    let origin = [(lo[0] / cell).floor() * cell, (lo[1] / cell).floor() * cell];
    let columns = ((hi[0] - origin[0]) / cell).ceil() as usize;
    let row_count = ((hi[1] - origin[1]) / cell).ceil() as usize;
    let rows = (0..row_count)
        .map(|r| {
            (0..columns)
                .map(|c| {
                    let x = origin[0] + (c as f64 + 0.5) * cell;
                    let y = origin[1] + (r as f64 + 0.5) * cell;
                    char::from(b'0' + s.world().class_at(x, y).0)
                })
                .collect()
        })
        .collect();
    ClassGrid {
        origin,
        cell_m: cell,
        columns,
        rows,
    }
}
