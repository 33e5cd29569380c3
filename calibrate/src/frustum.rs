//! The points a camera may see while its pose is searched: the cloud's share inside the
//! image's angular bounds at the guess, widened by a margin for the search's turns and
//! shifts. Each rendering projects every point it is given, and a camera sees a fraction of
//! a 360-degree LiDAR's points (a fifth in a lab scene: 322 k and 289 k of 1.6 M for the
//! thermal and the RGB camera), so the alignment renders this share only.

use crate::input::LidarPoint;
use irispath_calib::CameraModel;
use nalgebra::{Isometry3, Point2};

/// Border pixels probed for the image's angular bounds, per side.
const BORDER_PROBES: u32 = 64;
/// Beyond this angle from the optical axis (degrees) on any side nothing is culled: a fisheye
/// sees behind its image plane's bounds.
const MAX_BOUND_DEG: f64 = 80.0;

/// The angular bounds of an image: (min, max) of atan(x/z) and of atan(y/z) over its border
/// rays, radians; None where a border pixel does not unproject.
fn angular_bounds(camera: &CameraModel) -> Option<[(f64, f64); 2]> {
    let (w, h) = (f64::from(camera.width), f64::from(camera.height));
    let mut bounds = [(f64::INFINITY, f64::NEG_INFINITY); 2];
    for k in 0..=BORDER_PROBES {
        let s = f64::from(k) / f64::from(BORDER_PROBES);
        let (x, y) = (-0.5 + s * w, -0.5 + s * h);
        for px in [
            Point2::new(x, -0.5),
            Point2::new(x, h - 0.5),
            Point2::new(-0.5, y),
            Point2::new(w - 0.5, y),
        ] {
            let ray = camera.unproject(&px)?;
            if ray.z <= 0.0 {
                return None;
            }
            for (axis, b) in bounds.iter_mut().enumerate() {
                let a = ray[axis].atan2(ray.z);
                *b = (b.0.min(a), b.1.max(a));
            }
        }
    }
    Some(bounds)
}

/// The points of `points` (LiDAR frame) that `camera` at `guess` (x_camera = guess x_lidar)
/// sees, or would see turned by up to `margin_deg` about any axis; all of them where the
/// image's bounds reach [`MAX_BOUND_DEG`] with the margin, or cannot be found.
pub fn in_view(
    points: &[LidarPoint],
    camera: &CameraModel,
    guess: &Isometry3<f64>,
    margin_deg: f64,
) -> Vec<LidarPoint> {
    let margin = margin_deg.to_radians();
    let Some(bounds) = angular_bounds(camera) else {
        return points.to_vec();
    };
    let limit = MAX_BOUND_DEG.to_radians();
    let widened = bounds.map(|(lo, hi)| (lo - margin, hi + margin));
    if widened.iter().any(|&(lo, hi)| lo <= -limit || hi >= limit) {
        return points.to_vec();
    }
    let tangents = widened.map(|(lo, hi)| (lo.tan(), hi.tan()));
    points
        .iter()
        .filter(|lp| {
            let p = guess * lp.p;
            p.z > 0.0
                && tangents.iter().enumerate().all(|(axis, &(lo, hi))| {
                    let t = p[axis] / p.z;
                    lo <= t && t <= hi
                })
        })
        .copied()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use irispath_calib::Distortion;
    use nalgebra::{Point3, UnitQuaternion, Vector3};

    fn camera(distortion: Distortion) -> CameraModel {
        let k = [400.0, 0.0, 320.0, 0.0, 400.0, 240.0, 0.0, 0.0, 1.0];
        CameraModel::from_k(640, 480, &k, distortion).expect("camera")
    }

    /// Points on a sphere of 3 m about the origin, every 2 degrees.
    fn sphere() -> Vec<LidarPoint> {
        let mut out = Vec::new();
        for i in 0..180 {
            for j in 1..90 {
                let (az, el) = (
                    f64::from(i) * 2.0_f64.to_radians(),
                    f64::from(j) * 2.0_f64.to_radians(),
                );
                out.push(LidarPoint {
                    p: Point3::new(el.sin() * az.cos(), el.sin() * az.sin(), el.cos()) * 3.0,
                    reflectivity: 1.0,
                });
            }
        }
        out
    }

    #[test]
    fn every_point_seen_after_a_turn_within_the_margin_is_kept_and_most_others_go() {
        let points = sphere();
        for d in [
            Distortion::None,
            Distortion::PlumbBob {
                k1: -0.3,
                k2: 0.1,
                p1: 0.001,
                p2: -0.001,
                k3: 0.0,
            },
        ] {
            let cam = camera(d);
            let guess = Isometry3::rotation(Vector3::new(0.1, -0.2, 0.05));
            let kept = in_view(&points, &cam, &guess, 8.0);
            assert!(
                kept.len() < points.len() / 3,
                "{} of {}",
                kept.len(),
                points.len()
            );
            for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
                for deg in [-7.5, 0.0, 7.5] {
                    let turned =
                        UnitQuaternion::from_scaled_axis(axis * f64::to_radians(deg)) * guess;
                    let sees = |lp: &LidarPoint| {
                        cam.project(&(turned * lp.p))
                            .is_some_and(|px| cam.contains(&px))
                    };
                    let seen = points.iter().filter(|lp| sees(lp)).count();
                    assert!(seen > 100);
                    assert_eq!(
                        kept.iter().filter(|lp| sees(lp)).count(),
                        seen,
                        "{axis:?} {deg}"
                    );
                }
            }
        }
    }
}
