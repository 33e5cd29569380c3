//! Where each IR pixel's ground (or plane, or LiDAR-measured) point falls in the RGB image:
//! the IR pixel is undistorted to its ray (IR camera model), intersected with the surface,
//! moved into the RGB camera (extrinsics) and projected with the RGB camera model (its
//! distortion included). The IR image is never resampled.

use irispath_calib::CameraModel;
use nalgebra::{Isometry3, Matrix3, Point2, Point3, Vector3};

/// A plane `n . X = d` in the IR camera frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub normal: Vector3<f64>,
    pub d: f64,
}

impl Plane {
    /// The plane z = `z_m` of the vehicle frame, seen from the IR camera (`vehicle_in_ir`:
    /// pose of the vehicle frame in the IR frame).
    pub fn ground(vehicle_in_ir: &Isometry3<f64>, z_m: f64) -> Plane {
        let normal = vehicle_in_ir.rotation * Vector3::z();
        let point = vehicle_in_ir * Point3::new(0.0, 0.0, z_m);
        Plane {
            normal,
            d: normal.dot(&point.coords),
        }
    }

    /// The fronto-parallel plane at `depth_m` in front of the IR camera.
    pub fn fronto_parallel(depth_m: f64) -> Plane {
        Plane {
            normal: Vector3::z(),
            d: depth_m,
        }
    }

    /// The point where a ray from the camera centre meets the plane, in front of the camera.
    pub fn intersect(&self, ray: &Vector3<f64>) -> Option<Point3<f64>> {
        let denom = self.normal.dot(ray);
        if denom.abs() < 1e-12 {
            return None;
        }
        let t = self.d / denom;
        (t > 0.0).then(|| Point3::from(ray * t))
    }

    /// The homography induced by the plane between undistorted pixel coordinates:
    /// x_rgb ~ H x_ir with H = K_rgb (R - t n^T / d) K_ir^-1 (R, t: the IR frame in the RGB
    /// frame), normalised so H[2][2] = 1.
    pub fn homography(
        &self,
        ir: &CameraModel,
        rgb: &CameraModel,
        ir_in_rgb: &Isometry3<f64>,
    ) -> Option<Matrix3<f64>> {
        let r = ir_in_rgb.rotation.to_rotation_matrix().into_inner();
        let t = ir_in_rgb.translation.vector;
        let h = rgb.k() * (r - t * self.normal.transpose() / self.d) * ir.k().try_inverse()?;
        let s = h[(2, 2)];
        (s.abs() > 1e-12).then(|| h / s)
    }
}

/// For every IR pixel (row-major), the RGB pixel its point projects to, or None.
#[derive(Clone, Debug, PartialEq)]
pub struct WarpMap {
    pub width: u32,
    pub height: u32,
    pub coords: Vec<Option<[f32; 2]>>,
}

impl WarpMap {
    /// The map of a surface given per IR pixel as a function of its ray.
    pub fn new(
        ir: &CameraModel,
        rgb: &CameraModel,
        ir_in_rgb: &Isometry3<f64>,
        surface: impl Fn(usize, &Vector3<f64>) -> Option<Point3<f64>>,
    ) -> WarpMap {
        let (w, h) = (ir.width as usize, ir.height as usize);
        let mut coords = Vec::with_capacity(w * h);
        for v in 0..h {
            for u in 0..w {
                let c = ir
                    .unproject(&Point2::new(u as f64, v as f64))
                    .and_then(|ray| surface(v * w + u, &ray))
                    .and_then(|p| rgb.project(&(ir_in_rgb * p)))
                    .filter(|px| rgb.contains(px))
                    .map(|px| [px.x as f32, px.y as f32]);
                coords.push(c);
            }
        }
        WarpMap {
            width: ir.width,
            height: ir.height,
            coords,
        }
    }

    /// The map of a plane.
    pub fn plane(
        ir: &CameraModel,
        rgb: &CameraModel,
        ir_in_rgb: &Isometry3<f64>,
        plane: &Plane,
    ) -> WarpMap {
        WarpMap::new(ir, rgb, ir_in_rgb, |_, ray| plane.intersect(ray))
    }

    /// Fraction of IR pixels with a source pixel.
    pub fn coverage(&self) -> f64 {
        self.coords.iter().filter(|c| c.is_some()).count() as f64 / self.coords.len().max(1) as f64
    }
}
