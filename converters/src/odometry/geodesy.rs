//! WGS84 geodetic coordinates to a local East-North-Up frame (exact, through ECEF).

use nalgebra::{Matrix3, Vector3};

const A: f64 = 6_378_137.0;
const F: f64 = 1.0 / 298.257_223_563;

/// Geodetic (degrees, metres) to Earth-centred, Earth-fixed coordinates.
pub fn geodetic_to_ecef(lat_deg: f64, lon_deg: f64, alt_m: f64) -> Vector3<f64> {
    let e2 = F * (2.0 - F);
    let (lat, lon) = (lat_deg.to_radians(), lon_deg.to_radians());
    let n = A / (1.0 - e2 * lat.sin().powi(2)).sqrt();
    Vector3::new(
        (n + alt_m) * lat.cos() * lon.cos(),
        (n + alt_m) * lat.cos() * lon.sin(),
        (n * (1.0 - e2) + alt_m) * lat.sin(),
    )
}

/// Earth-centred, Earth-fixed coordinates to geodetic (degrees, metres): Bowring's
/// iteration, converged to well below a millimetre after a few steps.
pub fn ecef_to_geodetic(p: &Vector3<f64>) -> (f64, f64, f64) {
    let e2 = F * (2.0 - F);
    let lon = p.y.atan2(p.x);
    let rho = (p.x * p.x + p.y * p.y).sqrt();
    let mut lat = p.z.atan2(rho * (1.0 - e2));
    let mut alt = 0.0;
    for _ in 0..8 {
        let n = A / (1.0 - e2 * lat.sin().powi(2)).sqrt();
        alt = rho / lat.cos() - n;
        lat = p.z.atan2(rho * (1.0 - e2 * n / (n + alt)));
    }
    (lat.to_degrees(), lon.to_degrees(), alt)
}

/// A local tangent frame (x east, y north, z up) at an origin.
#[derive(Clone, Debug, PartialEq)]
pub struct EnuFrame {
    origin: Vector3<f64>,
    rot: Matrix3<f64>,
}

impl EnuFrame {
    /// The ENU frame at a geodetic origin.
    pub fn new(lat_deg: f64, lon_deg: f64, alt_m: f64) -> EnuFrame {
        let (lat, lon) = (lat_deg.to_radians(), lon_deg.to_radians());
        let rot = Matrix3::new(
            -lon.sin(),
            lon.cos(),
            0.0,
            -lat.sin() * lon.cos(),
            -lat.sin() * lon.sin(),
            lat.cos(),
            lat.cos() * lon.cos(),
            lat.cos() * lon.sin(),
            lat.sin(),
        );
        EnuFrame {
            origin: geodetic_to_ecef(lat_deg, lon_deg, alt_m),
            rot,
        }
    }

    /// A point of this frame in geodetic coordinates (degrees, metres).
    pub fn to_geodetic(&self, enu: &Vector3<f64>) -> (f64, f64, f64) {
        ecef_to_geodetic(&(self.rot.transpose() * enu + self.origin))
    }

    /// A geodetic point in this frame.
    pub fn to_enu(&self, lat_deg: f64, lon_deg: f64, alt_m: f64) -> Vector3<f64> {
        self.rot * (geodetic_to_ecef(lat_deg, lon_deg, alt_m) - self.origin)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enu_distances_near_the_origin() {
        let f = EnuFrame::new(13.018_166, 77.567_222, 920.0);
        let p = f.to_enu(13.018_166, 77.567_222, 920.0);
        assert!(p.norm() < 1e-9);
        // One arc-second of latitude is about 30.7 m north here; altitude is up.
        let n = f.to_enu(13.018_166 + 1.0 / 3600.0, 77.567_222, 925.0);
        assert!(
            (n.y - 30.72).abs() < 0.05 && n.x.abs() < 1e-3 && (n.z - 5.0).abs() < 1e-3,
            "{n:?}"
        );
    }
}
