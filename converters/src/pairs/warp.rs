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
    /// x_rgb ~ H x_ir with H = K_rgb (R + t n^T / d) K_ir^-1 (R, t: the IR frame in the RGB
    /// frame): a point X of the plane has n^T X / d = 1, so R X + t = (R + t n^T / d) X.
    /// Normalised so H[2][2] = 1.
    pub fn homography(
        &self,
        ir: &CameraModel,
        rgb: &CameraModel,
        ir_in_rgb: &Isometry3<f64>,
    ) -> Option<Matrix3<f64>> {
        let r = ir_in_rgb.rotation.to_rotation_matrix().into_inner();
        let t = ir_in_rgb.translation.vector;
        let h = rgb.k() * (r + t * self.normal.transpose() / self.d) * ir.k().try_inverse()?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use irispath_calib::Distortion;
    use nalgebra::{Translation3, UnitQuaternion};

    fn camera(w: u32, h: u32, f: f64) -> CameraModel {
        let k = [
            f,
            0.0,
            (w as f64 - 1.0) / 2.0,
            0.0,
            f,
            6.0 + h as f64 / 2.0,
            0.0,
            0.0,
            1.0,
        ];
        CameraModel::from_k(w, h, &k, Distortion::None).expect("camera")
    }

    /// The recorded homography is the mapping of the plane: for pixels whose ray meets the
    /// plane, H x_ir lands where the plane point projects in the RGB camera.
    #[test]
    fn homography_maps_plane_points() {
        let (ir, rgb) = (camera(64, 48, 50.0), camera(160, 120, 120.0));
        // RGB 12 cm left of, 5 cm above and pitched 4 deg against the IR camera.
        let ir_in_rgb = Isometry3::from_parts(
            Translation3::new(0.12, -0.05, 0.02),
            UnitQuaternion::from_euler_angles(0.07, 0.01, -0.02),
        );
        // Ground 1.2 m below a camera pitched 15 deg down (optical frame: y down).
        let vehicle_in_ir = Isometry3::from_parts(
            Translation3::new(0.0, 0.4, 0.1),
            UnitQuaternion::from_euler_angles(-std::f64::consts::FRAC_PI_2 - 0.26, 0.0, 0.0),
        );
        for plane in [
            Plane::ground(&vehicle_in_ir, -1.2),
            Plane::fronto_parallel(4.0),
        ] {
            let h = plane.homography(&ir, &rgb, &ir_in_rgb).expect("homography");
            let mut checked = 0;
            for (u, v) in [(3.0, 40.0), (32.0, 47.0), (60.0, 30.0), (20.0, 10.0)] {
                let ray = ir.unproject(&Point2::new(u, v)).expect("ray");
                let Some(p) = plane.intersect(&ray) else {
                    continue;
                };
                let exact = rgb.project_pinhole(&(ir_in_rgb * p)).expect("in front");
                let x = h * Vector3::new(u, v, 1.0);
                let err = ((x.x / x.z - exact.x).powi(2) + (x.y / x.z - exact.y).powi(2)).sqrt();
                assert!(err < 1e-9, "{plane:?} ({u}, {v}): {err} px");
                checked += 1;
            }
            assert!(checked >= 2, "{plane:?}: {checked} pixels see the plane");
        }
    }
}
