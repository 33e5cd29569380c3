//! nuScenes v1.0: the 13 tables (plus irispath's `log_metadata.json`), key frames at about
//! 2 Hz with every other message a sweep, tokens derived from content, a drivable-area map mask
//! per log.

mod map;
mod tables;
mod tokens;

pub use map::{map_png, MapFrame, MAP_RESOLUTION_M};
pub use tables::*;
pub use tokens::token;

use irispath_ingest::role::SensorRole;

/// A nuScenes channel of the rig: name, role, modality.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Channel {
    pub name: &'static str,
    pub role: SensorRole,
    pub camera: bool,
}

/// The rig's channels: CAM_FRONT (RGB), CAM_FRONT_THERMAL (IR), LIDAR_TOP (the 360 degree
/// VLP-32C: the devkit renders the map under LIDAR_TOP), LIDAR_FRONT_MID360, LIDAR_FRONT_HAP.
pub const CHANNELS: [Channel; 5] = [
    Channel {
        name: "CAM_FRONT",
        role: SensorRole::Rgb,
        camera: true,
    },
    Channel {
        name: "CAM_FRONT_THERMAL",
        role: SensorRole::Ir,
        camera: true,
    },
    Channel {
        name: "LIDAR_TOP",
        role: SensorRole::Velodyne,
        camera: false,
    },
    Channel {
        name: "LIDAR_FRONT_MID360",
        role: SensorRole::Mid360,
        camera: false,
    },
    Channel {
        name: "LIDAR_FRONT_HAP",
        role: SensorRole::Hap,
        camera: false,
    },
];
