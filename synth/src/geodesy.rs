//! WGS84 conversions between the world's local ENU frame and geodetic coordinates.
//!
//! The conversion is exact (through Earth-centred, Earth-fixed coordinates), not a flat-Earth
//! approximation: ENU -> ECEF by the tangent-plane rotation at the origin, ECEF -> geodetic by
//! fixed-point iteration on the latitude (converged far below a millimetre after 8 rounds).

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// WGS84 semi-major axis, metres.
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// Latitude iterations of the ECEF -> geodetic conversion.
const LATITUDE_ITERATIONS: usize = 8;

/// A geodetic position (WGS84, height above the ellipsoid).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GeoPoint {
    /// Latitude, degrees north.
    pub latitude_deg: f64,
    /// Longitude, degrees east.
    pub longitude_deg: f64,
    /// Height above the WGS84 ellipsoid, metres.
    pub altitude_m: f64,
}

fn e2() -> f64 {
    WGS84_F * (2.0 - WGS84_F)
}

/// ECEF coordinates of a geodetic point.
pub fn geodetic_to_ecef(p: &GeoPoint) -> Vector3<f64> {
    let (lat, lon) = (p.latitude_deg.to_radians(), p.longitude_deg.to_radians());
    let n = WGS84_A / (1.0 - e2() * lat.sin().powi(2)).sqrt();
    Vector3::new(
        (n + p.altitude_m) * lat.cos() * lon.cos(),
        (n + p.altitude_m) * lat.cos() * lon.sin(),
        (n * (1.0 - e2()) + p.altitude_m) * lat.sin(),
    )
}

/// Geodetic point of ECEF coordinates.
pub fn ecef_to_geodetic(x: &Vector3<f64>) -> GeoPoint {
    let lon = x.y.atan2(x.x);
    let p = (x.x * x.x + x.y * x.y).sqrt();
    let mut lat = x.z.atan2(p * (1.0 - e2()));
    let mut h = 0.0;
    for _ in 0..LATITUDE_ITERATIONS {
        let n = WGS84_A / (1.0 - e2() * lat.sin().powi(2)).sqrt();
        h = p / lat.cos() - n;
        lat = x.z.atan2(p * (1.0 - e2() * n / (n + h)));
    }
    GeoPoint {
        latitude_deg: lat.to_degrees(),
        longitude_deg: lon.to_degrees(),
        altitude_m: h,
    }
}

/// Rotation taking ENU vectors at `origin` to ECEF vectors (columns: east, north, up).
fn enu_to_ecef_rotation(origin: &GeoPoint) -> Matrix3<f64> {
    let (lat, lon) = (
        origin.latitude_deg.to_radians(),
        origin.longitude_deg.to_radians(),
    );
    let (sl, cl, so, co) = (lat.sin(), lat.cos(), lon.sin(), lon.cos());
    Matrix3::new(-so, -sl * co, cl * co, co, -sl * so, cl * so, 0.0, cl, sl)
}

/// Geodetic position of point `enu` (metres east, north, up of `origin`).
pub fn enu_to_geodetic(origin: &GeoPoint, enu: &Vector3<f64>) -> GeoPoint {
    ecef_to_geodetic(&(geodetic_to_ecef(origin) + enu_to_ecef_rotation(origin) * enu))
}

/// ENU coordinates (about `origin`) of a geodetic point.
pub fn geodetic_to_enu(origin: &GeoPoint, p: &GeoPoint) -> Vector3<f64> {
    enu_to_ecef_rotation(origin).transpose() * (geodetic_to_ecef(p) - geodetic_to_ecef(origin))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enu_round_trip_is_sub_millimetre() {
        let origin = GeoPoint {
            latitude_deg: 13.018_166,
            longitude_deg: 77.567_222,
            altitude_m: 920.0,
        };
        for enu in [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(35.0, -12.0, 1.5),
            Vector3::new(-800.0, 1200.0, -3.0),
        ] {
            let g = enu_to_geodetic(&origin, &enu);
            assert!((geodetic_to_enu(&origin, &g) - enu).norm() < 1e-6);
        }
        // One arc-second of latitude is about 30.7 m here.
        let north = enu_to_geodetic(&origin, &Vector3::new(0.0, 30.7, 0.0));
        let arcsec = (north.latitude_deg - origin.latitude_deg) * 3600.0;
        assert!((arcsec - 1.0).abs() < 0.01, "{arcsec}");
        assert!((north.altitude_m - 920.0).abs() < 1e-3);
    }
}
