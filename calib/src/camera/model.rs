//! The camera model: image size, pinhole intrinsics and a distortion model.

use nalgebra::{Matrix3, Point2, Point3, Unit, Vector3};
use serde::{Deserialize, Serialize};

use super::Distortion;
use crate::CalibError;

/// Largest residual (normalised image coordinates) an undistortion may end with.
pub const UNPROJECT_TOLERANCE: f64 = 1.0e-10;
/// How far the fixed entries of K (K[3], K[6], K[7] = 0, K[8] = 1) may be off.
const K_LAYOUT_TOLERANCE: f64 = 1.0e-9;
/// Offset of the image border from the pixel centres (pixel centres at integers).
const HALF_PIXEL: f64 = 0.5;

/// A calibrated camera. Pixel centres are at integer coordinates; the camera frame is the
/// optical frame (z forward, x right, y down).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CameraModel {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Focal length along x, pixels.
    pub fx: f64,
    /// Focal length along y, pixels.
    pub fy: f64,
    /// Principal point x, pixels.
    pub cx: f64,
    /// Principal point y, pixels.
    pub cy: f64,
    /// Skew, K(0, 1) (pixels; 0 for every real camera).
    pub skew: f64,
    /// Lens distortion.
    pub distortion: Distortion,
}

impl CameraModel {
    /// A model from an image size, a row-major K `[fx s cx 0 fy cy 0 0 1]` and a distortion.
    /// Checks that the size is non-zero, the entries are finite, fx and fy are positive and
    /// the last row and K(1, 0) are as written.
    pub fn from_k(
        width: u32,
        height: u32,
        k: &[f64; 9],
        distortion: Distortion,
    ) -> Result<CameraModel, CalibError> {
        let bad = |reason: String| Err(CalibError::BadIntrinsics { reason });
        if width == 0 || height == 0 {
            return bad(format!("image size {width}x{height} is empty"));
        }
        if let Some(i) = k.iter().position(|v| !v.is_finite()) {
            return bad(format!("K[{i}] = {} is not finite", k[i]));
        }
        if k.iter().all(|&v| v == 0.0) {
            return bad("K is all zeros (the camera is not calibrated)".to_owned());
        }
        for (i, expected) in [(3, 0.0), (6, 0.0), (7, 0.0), (8, 1.0)] {
            if (k[i] - expected).abs() > K_LAYOUT_TOLERANCE {
                return bad(format!(
                    "K[{i}] must be {expected} (K is row-major [fx s cx 0 fy cy 0 0 1]), found {}",
                    k[i]
                ));
            }
        }
        if !(k[0] > 0.0 && k[4] > 0.0) {
            return bad(format!(
                "focal lengths must be positive, found fx = {}, fy = {}",
                k[0], k[4]
            ));
        }
        Ok(CameraModel {
            width,
            height,
            fx: k[0],
            fy: k[4],
            cx: k[2],
            cy: k[5],
            skew: k[1],
            distortion,
        })
    }

    /// A model from camera_info fields; see [`Distortion::from_ros`] for the accepted
    /// `distortion_model` names and D lengths.
    pub fn from_ros(
        width: u32,
        height: u32,
        distortion_model: &str,
        d: &[f64],
        k: &[f64; 9],
    ) -> Result<CameraModel, CalibError> {
        let distortion = Distortion::from_ros(distortion_model, d)?;
        CameraModel::from_k(width, height, k, distortion)
    }

    /// The camera matrix K.
    pub fn k(&self) -> Matrix3<f64> {
        Matrix3::new(
            self.fx, self.skew, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0,
        )
    }

    /// K row-major, as camera_info and the calibration files write it.
    pub fn k_row_major(&self) -> [f64; 9] {
        [
            self.fx, self.skew, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0,
        ]
    }

    /// The camera_info spelling of the distortion: (`distortion_model`, `D`).
    pub fn ros_distortion(&self) -> (&'static str, Vec<f64>) {
        self.distortion.ros()
    }

    /// Camera-frame point (optical: z forward, x right, y down) to distorted pixel; None
    /// behind the camera or outside the model's valid domain.
    pub fn project(&self, p: &Point3<f64>) -> Option<Point2<f64>> {
        let (xd, yd) = self.distortion.distort_point(p)?;
        Some(self.to_pixel(xd, yd))
    }

    /// Pixel (pixel centres at integer coordinates) to the unit ray in the camera frame,
    /// undistorting iteratively to [`UNPROJECT_TOLERANCE`] in normalised coordinates; None
    /// if it does not converge or the pixel lies outside the model's valid domain.
    pub fn unproject(&self, px: &Point2<f64>) -> Option<Unit<Vector3<f64>>> {
        let (xd, yd) = self.to_normalised(px);
        let ray = self.distortion.undistort_ray(xd, yd, UNPROJECT_TOLERANCE)?;
        Unit::try_new(ray, 0.0)
    }

    /// Undistorted (pinhole) projection with the same K; None behind the camera.
    pub fn project_pinhole(&self, p: &Point3<f64>) -> Option<Point2<f64>> {
        Distortion::None
            .distort_point(p)
            .map(|(x, y)| self.to_pixel(x, y))
    }

    /// Whether a pixel position lies on the image: inside [-0.5, w-0.5) x [-0.5, h-0.5).
    pub fn contains(&self, px: &Point2<f64>) -> bool {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        px.x >= -HALF_PIXEL && px.x < w - HALF_PIXEL && px.y >= -HALF_PIXEL && px.y < h - HALF_PIXEL
    }

    fn to_pixel(&self, x: f64, y: f64) -> Point2<f64> {
        Point2::new(self.fx * x + self.skew * y + self.cx, self.fy * y + self.cy)
    }

    fn to_normalised(&self, px: &Point2<f64>) -> (f64, f64) {
        let y = (px.y - self.cy) / self.fy;
        let x = (px.x - self.cx - self.skew * y) / self.fx;
        (x, y)
    }
}
