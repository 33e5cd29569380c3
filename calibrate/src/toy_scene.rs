//! A toy scene for the unit tests: a box face in front of a wall with a painted square, seen
//! by a thermal and a visible camera (of opposite polarity) and by a LiDAR at the origin.

use crate::image::Gray;
use crate::input::LidarPoint;
use irispath_calib::{CameraModel, Distortion};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// A box face 1.5 m ahead in front of a wall 2 m ahead with a painted square: the
/// surface a ray from `origin` along `dir` meets first, and its look in the two images
/// (of opposite polarity, as thermal and visible often are).
pub(crate) fn hit(origin: &Point3<f64>, dir: &Vector3<f64>) -> (Point3<f64>, f32, f32) {
    let at = |z: f64| origin + dir * ((z - origin.z) / dir.z);
    let p = at(1.5);
    if (-0.3..0.2).contains(&p.x) && (-0.2..0.25).contains(&p.y) {
        return (p, 0.8, 0.2);
    }
    let p = at(2.0);
    if (0.4..0.8).contains(&p.x) && (-0.5..0.1).contains(&p.y) {
        (p, 0.6, 0.1)
    } else {
        (p, 0.3, 0.7)
    }
}

/// A pinhole camera of `w` x `h` pixels, focal length `f` pixels, centred.
pub(crate) fn camera(w: u32, h: u32, f: f64) -> CameraModel {
    let k = [
        f,
        0.0,
        f64::from(w) / 2.0,
        0.0,
        f,
        f64::from(h) / 2.0,
        0.0,
        0.0,
        1.0,
    ];
    CameraModel::from_k(w, h, &k, Distortion::None).expect("camera")
}

/// Samples per pixel along each axis: the edges land between pixel centres as a lens and a
/// sensor's area put them (a straight edge sampled at the centres alone steps at a half pixel
/// wherever it truly lies, the same error all along it).
const SUPERSAMPLE: usize = 4;

/// The image of the scene in `camera` at x_camera = pose x_world; `ir` picks the look.
pub(crate) fn image(camera: &CameraModel, pose: &Isometry3<f64>, ir: bool) -> Gray {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let mut img = Gray::zeros(w, h);
    let inv = pose.inverse();
    let origin = inv * Point3::origin();
    let n = SUPERSAMPLE as f64;
    for y in 0..h {
        for x in 0..w {
            let mut sum = 0.0;
            for (i, j) in (0..SUPERSAMPLE).flat_map(|i| (0..SUPERSAMPLE).map(move |j| (i, j))) {
                let (u, v) = (
                    x as f64 + (i as f64 + 0.5) / n - 0.5,
                    y as f64 + (j as f64 + 0.5) / n - 0.5,
                );
                let d = Vector3::new(
                    (u - camera.cx) / camera.fx,
                    (v - camera.cy) / camera.fy,
                    1.0,
                );
                let (_, a, b) = hit(&origin, &(inv * d));
                sum += if ir { a } else { b };
            }
            img.data[y * w + x] = sum / (n * n) as f32;
        }
    }
    img
}

/// The LiDAR's points: the surfaces seen from the origin on a 1 cm grid of the wall.
pub(crate) fn points() -> Vec<LidarPoint> {
    let mut out = Vec::new();
    for i in -150..150 {
        for j in -120..120 {
            let dir = Vector3::new(f64::from(i) * 0.005, f64::from(j) * 0.005, 1.0);
            let (p, _, _) = hit(&Point3::origin(), &dir);
            out.push(LidarPoint {
                p,
                reflectivity: 50.0,
            });
        }
    }
    out
}

pub(crate) struct Scene {
    pub(crate) ir_cam: CameraModel,
    pub(crate) rgb_cam: CameraModel,
    pub(crate) ir_img: Gray,
    pub(crate) rgb_img: Gray,
    pub(crate) t_ir: Isometry3<f64>,
    pub(crate) t_rgb: Isometry3<f64>,
    pub(crate) points: Vec<LidarPoint>,
}

pub(crate) fn scene() -> Scene {
    let (ir_cam, rgb_cam) = (camera(160, 128, 150.0), camera(320, 256, 300.0));
    let t_ir = Isometry3::identity();
    let t_rgb = Isometry3::from_parts(
        Translation3::new(-0.1, 0.02, 0.0),
        UnitQuaternion::from_euler_angles(0.02, -0.03, 0.01),
    );
    Scene {
        ir_img: image(&ir_cam, &t_ir, true),
        rgb_img: image(&rgb_cam, &t_rgb, false),
        ir_cam,
        rgb_cam,
        t_ir,
        t_rgb,
        points: points(),
    }
}

pub(crate) fn turned(t: &Isometry3<f64>, deg: (f64, f64, f64)) -> Isometry3<f64> {
    let r = UnitQuaternion::from_euler_angles(
        deg.0.to_radians(),
        deg.1.to_radians(),
        deg.2.to_radians(),
    );
    Isometry3::from_parts(Default::default(), r) * t
}
