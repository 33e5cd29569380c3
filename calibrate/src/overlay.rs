//! Report images: LiDAR points coloured by depth on each camera's image at the estimate, and
//! an RGB-IR edge blend (RGB edges carried into the IR view by LiDAR depth).

use crate::edges::edge_map;
use crate::image::Gray;
use crate::input::LidarPoint;
use crate::projector::Projector;
use crate::render::render;
use crate::CalibrateError;
use image::{Rgb, RgbImage};
use irispath_calib::CameraModel;
use nalgebra::{Isometry3, Point2};
use std::path::Path;

/// Depth of the colour scale's ends, metres.
const DEPTH_SCALE_M: (f64, f64) = (1.0, 7.0);

fn turbo(t: f64) -> [u8; 3] {
    // A short blue-cyan-yellow-red ramp.
    let t = t.clamp(0.0, 1.0);
    let stops = [
        [48.0, 18.0, 160.0],
        [30.0, 200.0, 220.0],
        [250.0, 220.0, 40.0],
        [200.0, 30.0, 20.0],
    ];
    let x = t * 3.0;
    let i = (x.floor() as usize).min(2);
    let f = x - i as f64;
    std::array::from_fn(|c| (stops[i][c] + (stops[i + 1][c] - stops[i][c]) * f) as u8)
}

fn grey_canvas(img: &Gray) -> RgbImage {
    let n = img.normalised(0.01, 0.99);
    RgbImage::from_fn(n.width as u32, n.height as u32, |x, y| {
        let v = (n.data[y as usize * n.width + x as usize] * 200.0) as u8;
        Rgb([v, v, v])
    })
}

/// Writes `img` as PNG to `path` through a temporary name.
pub fn save(img: &RgbImage, path: &Path) -> Result<(), CalibrateError> {
    let tmp = path.with_extension("png.partial");
    let err = |e: String| CalibrateError::Write {
        path: path.to_path_buf(),
        message: e,
    };
    img.save_with_format(&tmp, image::ImageFormat::Png)
        .map_err(|e| err(e.to_string()))?;
    std::fs::rename(&tmp, path).map_err(|e| err(e.to_string()))
}

/// The camera image with the visible LiDAR points at `pose` coloured by depth.
pub fn points_overlay(
    img: &Gray,
    camera: &CameraModel,
    points: &[LidarPoint],
    pose: &Isometry3<f64>,
) -> RgbImage {
    let mut canvas = grey_canvas(img);
    let r = render(points, &Projector::new(camera), pose, 1.0);
    for &i in r.index.iter().filter(|&&i| i != crate::render::EMPTY) {
        let pc = pose * points[i as usize].p;
        let Some(px) = camera.project(&pc) else {
            continue;
        };
        if !camera.contains(&px) {
            continue;
        }
        let t = (pc.z - DEPTH_SCALE_M.0) / (DEPTH_SCALE_M.1 - DEPTH_SCALE_M.0);
        let (x, y) = (px.x.round() as u32, px.y.round() as u32);
        if x < canvas.width() && y < canvas.height() {
            canvas.put_pixel(x, y, Rgb(turbo(t)));
        }
    }
    canvas
}

/// IR (red and blue) blended with the RGB edges seen from the IR camera (green): every IR
/// pixel with LiDAR depth looks up the RGB edge strength where its 3D point lands in RGB.
pub fn rgb_ir_blend(
    ir: &Gray,
    ir_camera: &CameraModel,
    rgb: &Gray,
    rgb_camera: &CameraModel,
    points: &[LidarPoint],
    ir_from_lidar: &Isometry3<f64>,
    rgb_from_ir: &Isometry3<f64>,
) -> RgbImage {
    let base = ir.normalised(0.01, 0.99);
    let edges = edge_map(&rgb.normalised(0.01, 0.99), 1.0, 1);
    let (_, top) = Gray {
        width: edges.width,
        height: edges.height,
        data: edges.magnitude.clone(),
    }
    .quantiles(0.0, 0.98);
    let r = render(points, &Projector::new(ir_camera), ir_from_lidar, 0.5);
    RgbImage::from_fn(base.width as u32, base.height as u32, |x, y| {
        let v = base.data[y as usize * base.width + x as usize];
        let cx = ((f64::from(x) + 0.5) * r.scale).floor() as usize;
        let cy = ((f64::from(y) + 0.5) * r.scale).floor() as usize;
        let z = r
            .depth
            .get(cy * r.width + cx.min(r.width - 1))
            .copied()
            .unwrap_or(f32::INFINITY);
        let mut g = 0.0;
        if z.is_finite() {
            if let Some(ray) = ir_camera.unproject(&Point2::new(f64::from(x), f64::from(y))) {
                let p_ir = ray.into_inner() * (f64::from(z) / ray.z.max(1e-6));
                if let Some(px) = rgb_camera.project(&(rgb_from_ir * nalgebra::Point3::from(p_ir)))
                {
                    if rgb_camera.contains(&px) {
                        let (ex, ey) = (px.x.round() as usize, px.y.round() as usize);
                        let m = edges.magnitude
                            [ey.min(edges.height - 1) * edges.width + ex.min(edges.width - 1)];
                        g = (m / top.max(1e-6)).min(1.0);
                    }
                }
            }
        }
        Rgb([(v * 220.0) as u8, (g * 255.0) as u8, (v * 120.0) as u8])
    })
}
