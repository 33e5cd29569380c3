//! Fast projection for the inner loops: the camera model's plumb_bob distortion with its
//! valid radius found once (the model itself finds it on every call), falling back to the
//! model for other distortions.

use irispath_calib::{CameraModel, Distortion};
use nalgebra::{Point2, Point3};

/// Largest squared normalised radius probed for the valid domain.
const MAX_R2: f64 = 9.0;
/// Probe step of the squared radius.
const R2_STEP: f64 = 1e-3;

/// A camera model ready to project many points.
#[derive(Clone, Debug)]
pub struct Projector<'a> {
    /// The model.
    pub camera: &'a CameraModel,
    plumb_bob: Option<[f64; 5]>,
    r2_limit: f64,
}

impl<'a> Projector<'a> {
    /// The projector of `camera`.
    pub fn new(camera: &'a CameraModel) -> Projector<'a> {
        let plumb_bob = match camera.distortion {
            Distortion::PlumbBob { k1, k2, p1, p2, k3 } => Some([k1, k2, p1, p2, k3]),
            Distortion::None => Some([0.0; 5]),
            Distortion::Equidistant { .. } => None,
        };
        // The model's own domain along the x axis (radial limit), probed once.
        let mut r2 = 0.0;
        while r2 + R2_STEP < MAX_R2
            && camera
                .project(&Point3::new((r2 + R2_STEP).sqrt(), 0.0, 1.0))
                .is_some()
        {
            r2 += R2_STEP;
        }
        Projector {
            camera,
            plumb_bob,
            r2_limit: r2,
        }
    }

    /// Distorted pixel of a camera-frame point; None behind the camera or outside the
    /// distortion's one-to-one domain.
    pub fn project(&self, p: &Point3<f64>) -> Option<Point2<f64>> {
        let Some([k1, k2, p1, p2, k3]) = self.plumb_bob else {
            return self.camera.project(p);
        };
        if p.z <= 0.0 {
            return None;
        }
        let (x, y) = (p.x / p.z, p.y / p.z);
        let r2 = x * x + y * y;
        if r2 >= self.r2_limit {
            return None;
        }
        let radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let d_radial = k1 + 2.0 * k2 * r2 + 3.0 * k3 * r2 * r2;
        let cross = 2.0 * x * y * d_radial + 2.0 * p1 * x + 2.0 * p2 * y;
        let j00 = radial + 2.0 * x * x * d_radial + 2.0 * p1 * y + 6.0 * p2 * x;
        let j11 = radial + 2.0 * y * y * d_radial + 6.0 * p1 * y + 2.0 * p2 * x;
        if j00 * j11 - cross * cross <= 0.0 {
            return None;
        }
        let xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        let c = self.camera;
        Some(Point2::new(
            c.fx * xd + c.skew * yd + c.cx,
            c.fy * yd + c.cy,
        ))
    }

    /// Whether a pixel lies on the image.
    pub fn contains(&self, px: &Point2<f64>) -> bool {
        self.camera.contains(px)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_camera_model() {
        let k = [700.0, 0.0, 320.5, 0.0, 705.0, 250.2, 0.0, 0.0, 1.0];
        let d =
            Distortion::from_ros("plumb_bob", &[-0.12, 0.09, -0.0008, 0.0005, -0.02]).expect("d");
        let camera = CameraModel::from_k(640, 512, &k, d).expect("camera");
        let fast = Projector::new(&camera);
        for i in 0..400 {
            let p = Point3::new(
                f64::from(i % 20) * 0.11 - 1.1,
                f64::from(i / 20) * 0.09 - 0.9,
                1.0,
            );
            match (camera.project(&p), fast.project(&p)) {
                (Some(a), Some(b)) => assert!((a - b).norm() < 1e-9, "{p}"),
                (None, None) => {}
                (a, b) => {
                    // Only at the very edge of the probed domain may they differ.
                    let r2 = p.x * p.x + p.y * p.y;
                    assert!(
                        (r2 - fast.r2_limit).abs() < 2.0 * R2_STEP,
                        "{p}: {a:?} {b:?}"
                    );
                }
            }
        }
    }
}
