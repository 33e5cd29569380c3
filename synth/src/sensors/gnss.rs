//! GNSS fixes of the antenna (lever arm applied) with RTK-like noise, in WGS84.

use nalgebra::{Isometry3, Vector3};
use serde::{Deserialize, Serialize};

use crate::data::FixData;
use crate::geodesy::{enu_to_geodetic, GeoPoint};
use crate::noise::{gaussian3, hash3};
use crate::rig::Frame;
use crate::trajectory::Trajectory;

/// Horizontal noise of an RTK fix (1 sigma per axis), metres.
const HORIZONTAL_SIGMA_M: f64 = 0.02;
/// Vertical noise (1 sigma), metres.
const VERTICAL_SIGMA_M: f64 = 0.03;
/// `NavSatStatus.STATUS_GBAS_FIX` (ground-based augmentation: RTK).
const STATUS_GBAS_FIX: i8 = 2;
/// GPS | GLONASS | COMPASS | GALILEO.
const SERVICE_ALL: u16 = 1 | 2 | 4 | 8;
/// `NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN`.
const COVARIANCE_TYPE_DIAGONAL_KNOWN: u8 = 2;

/// Error model of the GNSS fixes (recorded in the truth).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GnssNoise {
    /// East and north noise, metres (1 sigma, white).
    pub horizontal_sigma_m: f64,
    /// Up noise, metres (1 sigma, white).
    pub vertical_sigma_m: f64,
    /// How ENU maps to WGS84.
    pub conversion: String,
}

impl Default for GnssNoise {
    fn default() -> Self {
        Self {
            horizontal_sigma_m: HORIZONTAL_SIGMA_M,
            vertical_sigma_m: VERTICAL_SIGMA_M,
            conversion:
                "exact WGS84: ENU about the origin -> ECEF -> geodetic (ellipsoidal height)"
                    .to_owned(),
        }
    }
}

/// The fix at `t_ns`: antenna position (pose * lever arm) plus noise, converted to WGS84.
pub(crate) fn fix(
    trajectory: &Trajectory,
    mount: &Isometry3<f64>,
    origin: &GeoPoint,
    noise: &GnssNoise,
    t_ns: u64,
    seed: u64,
) -> FixData {
    let antenna = (trajectory.pose_at(t_ns) * mount).translation.vector;
    let g = gaussian3(hash3(seed, t_ns, 0x6a55));
    let err = Vector3::new(
        g[0] * noise.horizontal_sigma_m,
        g[1] * noise.horizontal_sigma_m,
        g[2] * noise.vertical_sigma_m,
    );
    let p = enu_to_geodetic(origin, &(antenna + err));
    let (h2, v2) = (
        noise.horizontal_sigma_m.powi(2),
        noise.vertical_sigma_m.powi(2),
    );
    FixData {
        frame_id: Frame::GnssLink.name().to_owned(),
        latitude: p.latitude_deg,
        longitude: p.longitude_deg,
        altitude: p.altitude_m,
        position_covariance: [h2, 0.0, 0.0, 0.0, h2, 0.0, 0.0, 0.0, v2],
        position_covariance_type: COVARIANCE_TYPE_DIAGONAL_KNOWN,
        status: STATUS_GBAS_FIX,
        service: SERVICE_ALL,
    }
}
