//! Which camera is calibrated against which LiDAR: `--pair ir:mid360`.

use crate::CalibrateError;
use irispath_ingest::role::SensorRole;

/// A camera role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum CameraRole {
    /// The BlackFly S.
    Rgb,
    /// The Hadron thermal camera.
    Ir,
}

/// A LiDAR role.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LidarRole {
    /// Livox Mid360.
    Mid360,
    /// Livox HAP.
    Hap,
    /// Velodyne VLP-32C.
    Velodyne,
}

impl CameraRole {
    /// The role name.
    pub fn name(self) -> &'static str {
        self.role().name()
    }

    /// The sensor role.
    pub fn role(self) -> SensorRole {
        match self {
            CameraRole::Rgb => SensorRole::Rgb,
            CameraRole::Ir => SensorRole::Ir,
        }
    }
}

impl LidarRole {
    /// The role name.
    pub fn name(self) -> &'static str {
        self.role().name()
    }

    /// The sensor role.
    pub fn role(self) -> SensorRole {
        match self {
            LidarRole::Mid360 => SensorRole::Mid360,
            LidarRole::Hap => SensorRole::Hap,
            LidarRole::Velodyne => SensorRole::Velodyne,
        }
    }
}

/// A camera-LiDAR pair to calibrate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Pair {
    /// The camera.
    pub camera: CameraRole,
    /// The LiDAR.
    pub lidar: LidarRole,
}

/// What `--pair` may name: camera-LiDAR pairs, or `rgb:ir` (the two cameras, composed
/// through the LiDAR).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PairSpec {
    /// A camera and a LiDAR.
    CameraLidar(Pair),
    /// RGB from IR through the LiDAR.
    RgbIr,
}

impl PairSpec {
    /// Parses `camera:lidar` or `rgb:ir`.
    pub fn parse(s: &str) -> Result<PairSpec, CalibrateError> {
        let bad = || CalibrateError::BadPair {
            given: s.to_owned(),
        };
        let (a, b) = s.split_once(':').ok_or_else(bad)?;
        let camera = match a {
            "rgb" => CameraRole::Rgb,
            "ir" => CameraRole::Ir,
            _ => return Err(bad()),
        };
        let lidar = match b {
            "mid360" => LidarRole::Mid360,
            "hap" => LidarRole::Hap,
            "velodyne" => LidarRole::Velodyne,
            "ir" if camera == CameraRole::Rgb => return Ok(PairSpec::RgbIr),
            _ => return Err(bad()),
        };
        Ok(PairSpec::CameraLidar(Pair { camera, lidar }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_parse_and_refuse() {
        assert_eq!(
            PairSpec::parse("ir:mid360").ok(),
            Some(PairSpec::CameraLidar(Pair {
                camera: CameraRole::Ir,
                lidar: LidarRole::Mid360
            }))
        );
        assert_eq!(PairSpec::parse("rgb:ir").ok(), Some(PairSpec::RgbIr));
        for bad in [
            "ir",
            "ir:rgb",
            "mid360:ir",
            "rgb:",
            ":mid360",
            "rgb:mid360:x",
            "IR:mid360",
        ] {
            assert!(
                matches!(PairSpec::parse(bad), Err(CalibrateError::BadPair { .. })),
                "{bad}"
            );
        }
    }
}
