//! Which sensor produces a sample when: rates, phases and the transport-latency model.

use serde::{Deserialize, Serialize};

use crate::noise::hash3;

/// Every sensor stream of a run (the order breaks ties when sorting the schedule).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum SensorId {
    /// FLIR BlackFly S images.
    Rgb,
    /// RGB camera calibration.
    RgbInfo,
    /// FLIR Hadron raw thermal images.
    Ir,
    /// IR camera calibration.
    IrInfo,
    /// Velodyne VLP-32C clouds.
    Velodyne,
    /// Livox Mid360 scans.
    Mid360,
    /// Livox HAP clouds.
    Hap,
    /// Xsens IMU.
    Imu,
    /// Xsens GNSS fixes.
    Gnss,
    /// Wheel odometry.
    Wheel,
    /// FastLIO2 odometry (post-processed).
    FastLio2,
    /// LIO-SAM odometry (post-processed).
    LioSam,
    /// Static transforms.
    TfStatic,
}

impl SensorId {
    /// Every sensor, in tie-break order.
    pub const ALL: [SensorId; 13] = [
        SensorId::Rgb,
        SensorId::RgbInfo,
        SensorId::Ir,
        SensorId::IrInfo,
        SensorId::Velodyne,
        SensorId::Mid360,
        SensorId::Hap,
        SensorId::Imu,
        SensorId::Gnss,
        SensorId::Wheel,
        SensorId::FastLio2,
        SensorId::LioSam,
        SensorId::TfStatic,
    ];

    /// The topic the real rig publishes this stream on.
    pub fn topic(self) -> &'static str {
        match self {
            SensorId::Rgb => "/camera/rgb/image_raw",
            SensorId::RgbInfo => "/camera/rgb/camera_info",
            SensorId::Ir => "/thermal/image_raw",
            SensorId::IrInfo => "/thermal/camera_info",
            SensorId::Velodyne => "/velodyne_points",
            SensorId::Mid360 => "/livox/lidar",
            SensorId::Hap => "/livox/hap/points",
            SensorId::Imu => "/imu/data",
            SensorId::Gnss => "/gnss/fix",
            SensorId::Wheel => "/wheel/odometry",
            SensorId::FastLio2 => "/Odometry",
            SensorId::LioSam => "/lio_sam/mapping/odometry",
            SensorId::TfStatic => "/tf_static",
        }
    }

    /// Timing of this stream.
    pub fn timing(self) -> SensorTiming {
        const MS: u64 = 1_000_000;
        const SCAN: u64 = 100 * MS;
        let t = |rate_hz: u64, phase_ns: u64, fixed_ns: u64, jitter_ns: u64, key: SensorId| {
            SensorTiming {
                sensor: self,
                rate_hz,
                phase_ns,
                latency: LatencyModel {
                    fixed_ns,
                    jitter_ns,
                    jitter_key: key,
                },
            }
        };
        // (rate Hz, first stamp after the start, fixed latency, latency jitter, jitter key).
        // IR stamps sit 3.7 ms off the RGB ones; LiDAR scans are recorded after they end;
        // FastLIO2 stamps its odometry at the end of the Mid360 scan, LIO-SAM at the start of
        // the Velodyne scan; GNSS fixes fall on whole 100 ms epochs.
        match self {
            SensorId::Rgb => t(10, 5 * MS, 10 * MS, 8 * MS, self),
            SensorId::RgbInfo => t(10, 5 * MS, 10 * MS + 50_000, 8 * MS, SensorId::Rgb),
            SensorId::Ir => t(30, 8_700_000, 8 * MS, 6 * MS, self),
            SensorId::IrInfo => t(30, 8_700_000, 8 * MS + 50_000, 6 * MS, SensorId::Ir),
            SensorId::Velodyne => t(10, 2 * MS, SCAN + 5 * MS, 8 * MS, self),
            SensorId::Mid360 => t(10, 7 * MS, SCAN + 4 * MS, 6 * MS, self),
            SensorId::Hap => t(10, 11 * MS, SCAN + 6 * MS, 6 * MS, self),
            SensorId::Imu => t(400, 900_000, MS, 2 * MS, self),
            SensorId::Gnss => t(10, 0, 8 * MS, 12 * MS, self),
            SensorId::Wheel => t(50, 1_300_000, 2 * MS, 3 * MS, self),
            SensorId::FastLio2 => t(10, 7 * MS + SCAN, 20 * MS, 25 * MS, self),
            SensorId::LioSam => t(10, 2 * MS, SCAN + 40 * MS, 40 * MS, self),
            SensorId::TfStatic => t(0, 0, 500_000, 0, self),
        }
    }
}

/// Time from capture (header stamp) to recording: `fixed_ns` plus a deterministic jitter in
/// `0..=jitter_ns` drawn from a hash of (`jitter_key`, seq).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LatencyModel {
    /// Fixed part, ns (for LiDARs it includes the 100 ms scan: a scan is recorded after it ends).
    pub fixed_ns: u64,
    /// Jitter range, ns.
    pub jitter_ns: u64,
    /// Stream whose jitter draw is used (camera_info shares its image's draw).
    pub jitter_key: SensorId,
}

/// Seed of the latency jitter hash.
const LATENCY_SEED: u64 = 0x1a7e_4c79;

impl LatencyModel {
    /// Latency of sample `seq`, ns.
    pub fn latency_ns(&self, seq: u32) -> u64 {
        let jitter = if self.jitter_ns == 0 {
            0
        } else {
            hash3(LATENCY_SEED, self.jitter_key as u64, u64::from(seq)) % (self.jitter_ns + 1)
        };
        self.fixed_ns + jitter
    }
}

/// Rate, phase and latency of one stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SensorTiming {
    /// The stream.
    pub sensor: SensorId,
    /// Samples per second (0: one sample at the start).
    pub rate_hz: u64,
    /// First stamp after the run start, ns.
    pub phase_ns: u64,
    /// Record-time latency.
    pub latency: LatencyModel,
}

impl SensorTiming {
    /// Header stamp of sample `seq`: start + phase + seq * 1e9 / rate (integer ns).
    pub fn stamp_ns(&self, start_ns: u64, seq: u32) -> u64 {
        let offset = (u64::from(seq) * 1_000_000_000)
            .checked_div(self.rate_hz)
            .unwrap_or(0);
        start_ns + self.phase_ns + offset
    }

    /// Every sample of this stream with a stamp before `start_ns + duration_ns`.
    pub fn samples(&self, start_ns: u64, duration_ns: u64) -> Vec<ScheduledSample> {
        let end = start_ns + duration_ns;
        let mut out = Vec::new();
        for seq in 0u32.. {
            let stamp_ns = self.stamp_ns(start_ns, seq);
            if stamp_ns >= end || (self.rate_hz == 0 && seq > 0) {
                break;
            }
            out.push(ScheduledSample {
                sensor: self.sensor,
                seq,
                stamp_ns,
                log_time_ns: stamp_ns + self.latency.latency_ns(seq),
            });
        }
        out
    }
}

/// One sample of one stream: its header stamp and its record time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ScheduledSample {
    /// The stream.
    pub sensor: SensorId,
    /// Index within the stream, from 0.
    pub seq: u32,
    /// Header stamp (capture time; scan start for LiDARs), Unix ns.
    pub stamp_ns: u64,
    /// Record time = stamp + the stream's latency, Unix ns.
    pub log_time_ns: u64,
}

/// Every sample of every stream over the run, sorted by (log time, sensor, seq).
pub fn build(start_ns: u64, duration_ns: u64) -> Vec<ScheduledSample> {
    let mut all: Vec<ScheduledSample> = SensorId::ALL
        .iter()
        .flat_map(|s| s.timing().samples(start_ns, duration_ns))
        .collect();
    all.sort_unstable_by_key(|s| (s.log_time_ns, s.sensor, s.seq));
    all
}
