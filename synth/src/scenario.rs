//! A whole synthetic run: world, rig, route, schedule, and the renderer of every sample.

use std::sync::OnceLock;

use nalgebra::Isometry3;

use crate::config::{SynthConfig, SynthError};
use crate::data::{SensorData, TransformData};
use crate::noise::hash3;
use crate::rig::{Frame, Rig};
use crate::schedule::{self, ScheduledSample, SensorId, SensorTiming};
use crate::sensors::camera::{ClassImage, RayTable, Shot};
use crate::sensors::gnss::{self, GnssNoise};
use crate::sensors::imu::{ImuModel, ImuNoise};
use crate::sensors::lidar::{velodyne_scan, ScanContext};
use crate::sensors::livox::{hap_scan, mid360_scan};
use crate::sensors::odometry::{OdometryModel, OdometryNoiseSet, WheelPath};
use crate::time;
use crate::trajectory::Trajectory;
use crate::truth::Truth;
use crate::vibration::VibrationModel;
use crate::world::World;

/// The route must cross every terrain class within this many seconds from the start.
pub const COVERAGE_SECONDS: f64 = 20.0;
/// ... spending at least this long on each class.
pub const MIN_CLASS_DWELL_S: f64 = 1.0;
/// Layout variants tried before giving up.
const MAX_LAYOUT_VARIANTS: u32 = 512;
/// Sampling step of the coverage check, seconds.
const COVERAGE_STEP_S: f64 = 0.01;

/// Pseudo sequence number whose noise seed fixes the IR column pattern for the whole run.
const IR_FPN_SEQ: u32 = u32::MAX;

/// The two cameras.
#[derive(Clone, Copy, Debug)]
enum Camera {
    Rgb,
    Ir,
}

/// A deterministic synthetic Copernicus run.
#[derive(Debug)]
pub struct Scenario {
    config: SynthConfig,
    start_ns: u64,
    world: World,
    rig: Rig,
    trajectory: Trajectory,
    vibration: VibrationModel,
    imu_noise: ImuNoise,
    gnss_noise: GnssNoise,
    odometry_noise: OdometryNoiseSet,
    wheel: WheelPath,
    rgb_rays: OnceLock<RayTable>,
    ir_rays: OnceLock<RayTable>,
}

/// The first layout variant of `seed` whose route crosses every class long enough.
fn choose_world(seed: u64, trajectory: &Trajectory) -> Result<World, SynthError> {
    let steps = (COVERAGE_SECONDS / COVERAGE_STEP_S).round() as u64;
    let positions: Vec<(f64, f64)> = (0..steps)
        .map(|i| {
            let t = time::add_seconds(trajectory.start_unix_ns(), i as f64 * COVERAGE_STEP_S);
            let p = trajectory.pose_at(t).translation.vector;
            (p.x, p.y)
        })
        .collect();
    let need = (MIN_CLASS_DWELL_S / COVERAGE_STEP_S).round() as usize;
    let base = World::new(seed);
    for variant in 0..MAX_LAYOUT_VARIANTS {
        let world = base.with_variant(variant);
        let mut dwell = vec![0usize; world.classes().len()];
        for &(x, y) in &positions {
            if let Some(d) = dwell.get_mut(usize::from(world.class_at(x, y).0)) {
                *d += 1;
            }
        }
        if dwell.iter().all(|&d| d >= need) {
            return Ok(world);
        }
    }
    Err(SynthError::LayoutUnsatisfiable {
        attempts: MAX_LAYOUT_VARIANTS,
    })
}

impl Scenario {
    /// Validates `cfg` and builds the run.
    pub fn new(cfg: &SynthConfig) -> Result<Scenario, SynthError> {
        cfg.validate()?;
        let start_ns = time::start_unix_ns(cfg.night);
        let trajectory = Trajectory::new(cfg.seed, start_ns, cfg.seconds.max(COVERAGE_SECONDS));
        let world = choose_world(cfg.seed, &trajectory)?;
        let odometry_noise = OdometryNoiseSet::new(cfg.seed);
        let wheel = WheelPath::new(&trajectory, cfg.seconds, &odometry_noise.wheel);
        Ok(Scenario {
            config: cfg.clone(),
            start_ns,
            world,
            rig: Rig::new(cfg),
            vibration: VibrationModel::new(cfg.seed),
            imu_noise: ImuNoise::default(),
            gnss_noise: GnssNoise::default(),
            odometry_noise,
            wheel,
            trajectory,
            rgb_rays: OnceLock::new(),
            ir_rays: OnceLock::new(),
        })
    }

    /// Rebuilds the scenario a truth file describes (and checks it is the same one).
    pub fn from_truth(truth: &Truth) -> Result<Scenario, SynthError> {
        let s = Scenario::new(&truth.config)?;
        let variant = s.world.layout_params().variant;
        if variant != truth.terrain.layout.variant {
            return Err(SynthError::TruthMismatch {
                what: format!(
                    "layout variant {} here, {} in the truth",
                    variant, truth.terrain.layout.variant
                ),
            });
        }
        if s.start_ns != truth.start_unix_ns {
            return Err(SynthError::TruthMismatch {
                what: "start time".to_owned(),
            });
        }
        Ok(s)
    }

    /// The config this run was built from.
    pub fn config(&self) -> &SynthConfig {
        &self.config
    }

    /// Run start, Unix nanoseconds.
    pub fn start_unix_ns(&self) -> u64 {
        self.start_ns
    }

    /// End of the run (start + duration), Unix nanoseconds; every stamp is before it.
    pub fn end_unix_ns(&self) -> u64 {
        self.start_ns + self.config.duration_ns()
    }

    /// The sensor rig.
    pub fn rig(&self) -> &Rig {
        &self.rig
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The route.
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// The IMU vibration model.
    pub fn vibration(&self) -> &VibrationModel {
        &self.vibration
    }

    /// IMU error model.
    pub fn imu_noise(&self) -> &ImuNoise {
        &self.imu_noise
    }

    /// GNSS error model.
    pub fn gnss_noise(&self) -> &GnssNoise {
        &self.gnss_noise
    }

    /// Odometry error models.
    pub fn odometry_noise(&self) -> &OdometryNoiseSet {
        &self.odometry_noise
    }

    /// The topic of a stream on the real rig.
    pub fn topic(sensor: SensorId) -> &'static str {
        sensor.topic()
    }

    /// Rate, phase and latency model of a stream.
    pub fn timing(sensor: SensorId) -> SensorTiming {
        sensor.timing()
    }

    /// Every sample of every sensor over the run, sorted by (log_time_ns, sensor, seq).
    pub fn schedule(&self) -> Vec<ScheduledSample> {
        schedule::build(self.start_ns, self.config.duration_ns())
    }

    /// Pose of a rig frame in the world at `t_ns`.
    pub fn frame_pose_world(&self, frame: Frame, t_ns: u64) -> Isometry3<f64> {
        self.trajectory.pose_at(t_ns) * self.rig.extrinsic(frame)
    }

    /// RMS (m/s^2) of the vertical vibration the IMU feels at `t_ns`.
    pub fn vibration_amplitude_at(&self, t_ns: u64) -> f64 {
        self.imu_model().vibration_amplitude(t_ns)
    }

    fn noise_seed(&self, sensor: SensorId, seq: u32) -> u64 {
        hash3(
            self.config.seed,
            0x5e45_0000 + sensor as u64,
            u64::from(seq),
        )
    }

    fn shot(&self, camera: Camera, stamp_ns: u64, noise_seed: u64) -> Shot<'_> {
        let (model, rays, frame) = match camera {
            Camera::Rgb => (
                &self.rig.rgb_camera,
                self.rgb_rays
                    .get_or_init(|| RayTable::new(&self.rig.rgb_camera)),
                Frame::RgbCameraOptical,
            ),
            Camera::Ir => (
                &self.rig.ir_camera,
                self.ir_rays
                    .get_or_init(|| RayTable::new(&self.rig.ir_camera)),
                Frame::IrCameraOptical,
            ),
        };
        Shot {
            world: &self.world,
            model,
            rays,
            pose: self.frame_pose_world(frame, stamp_ns),
            night: self.config.night,
            noise_seed,
        }
    }

    /// Ground-truth terrain class of every pixel of the RGB or IR camera at `stamp_ns`
    /// (`None` for a sensor that is neither camera nor camera_info).
    pub fn class_image(&self, camera: SensorId, stamp_ns: u64) -> Option<ClassImage> {
        let camera = match camera {
            SensorId::Rgb | SensorId::RgbInfo => Camera::Rgb,
            SensorId::Ir | SensorId::IrInfo => Camera::Ir,
            _ => return None,
        };
        Some(self.shot(camera, stamp_ns, 0).render_classes())
    }

    fn scan_context(&self, frame: Frame, s: &ScheduledSample) -> ScanContext<'_> {
        ScanContext {
            world: &self.world,
            trajectory: &self.trajectory,
            mount: self.rig.extrinsic(frame),
            stamp_ns: s.stamp_ns,
            noise_seed: self.noise_seed(s.sensor, s.seq),
        }
    }

    fn imu_model(&self) -> ImuModel<'_> {
        ImuModel {
            world: &self.world,
            trajectory: &self.trajectory,
            vibration: &self.vibration,
            mount: self.rig.imu_link,
            noise: &self.imu_noise,
            seed: self.noise_seed(SensorId::Imu, 0),
        }
    }

    fn odometry_model(&self) -> OdometryModel<'_> {
        OdometryModel {
            trajectory: &self.trajectory,
            noise: &self.odometry_noise,
            wheel: &self.wheel,
            imu_mount: self.rig.imu_link,
            velodyne_mount: self.rig.velodyne,
            seed: self.noise_seed(SensorId::Wheel, 0),
        }
    }

    /// Every static transform: base_link -> each rig frame.
    pub fn static_transforms(&self) -> Vec<TransformData> {
        Frame::ALL[1..]
            .iter()
            .map(|&f| TransformData {
                parent: Frame::BaseLink.name().to_owned(),
                child: f.name().to_owned(),
                transform: self.rig.extrinsic(f),
            })
            .collect()
    }

    /// The content of one sample: a pure function of the scenario and the sample.
    pub fn render(&self, s: &ScheduledSample) -> SensorData {
        let seed = self.noise_seed(s.sensor, s.seq);
        match s.sensor {
            SensorId::Rgb => {
                SensorData::Image(self.shot(Camera::Rgb, s.stamp_ns, seed).render_rgb())
            }
            SensorId::Ir => SensorData::Image(
                self.shot(Camera::Ir, s.stamp_ns, seed)
                    .render_ir(self.noise_seed(SensorId::Ir, IR_FPN_SEQ)),
            ),
            SensorId::RgbInfo => SensorData::CameraInfo(self.rig.rgb_camera.camera_info()),
            SensorId::IrInfo => SensorData::CameraInfo(self.rig.ir_camera.camera_info()),
            SensorId::Velodyne => SensorData::Cloud(velodyne_scan(
                &self.scan_context(Frame::Velodyne, s),
                &self.rig.velodyne_spec,
            )),
            SensorId::Mid360 => SensorData::Livox(mid360_scan(
                &self.scan_context(Frame::LivoxMid360, s),
                &self.rig.mid360_spec,
            )),
            SensorId::Hap => SensorData::Cloud(hap_scan(
                &self.scan_context(Frame::LivoxHap, s),
                &self.rig.hap_spec,
            )),
            SensorId::Imu => SensorData::Imu(self.imu_model().sample(s.stamp_ns, s.seq)),
            SensorId::Gnss => SensorData::Fix(gnss::fix(
                &self.trajectory,
                &self.rig.gnss_link,
                &self.world.origin(),
                &self.gnss_noise,
                s.stamp_ns,
                seed,
            )),
            SensorId::Wheel => SensorData::Odometry(self.odometry_model().wheel(s.stamp_ns, s.seq)),
            SensorId::FastLio2 => {
                SensorData::Odometry(self.odometry_model().fastlio2(s.stamp_ns, s.seq))
            }
            SensorId::LioSam => {
                SensorData::Odometry(self.odometry_model().liosam(s.stamp_ns, s.seq))
            }
            SensorId::TfStatic => SensorData::TfStatic(self.static_transforms()),
        }
    }

    /// The ground truth of the run.
    pub fn truth(&self) -> Truth {
        Truth::build(self)
    }
}
