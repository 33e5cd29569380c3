//! Per-pixel depth of the IR image from a LiDAR cloud: every point projected into the IR
//! camera (nearest range per pixel), holes filled from the nearest measured pixel within a
//! radius; pixels beyond it have no depth (and so no source).

use crate::encode::CloudPoint;
use irispath_calib::CameraModel;
use nalgebra::{Isometry3, Point3};

/// Range (metres along the pixel's ray) per IR pixel, row-major.
pub fn range_image(
    ir: &CameraModel,
    lidar_in_ir: &Isometry3<f64>,
    points: &[CloudPoint],
    max_hole_px: u32,
) -> Vec<Option<f64>> {
    let (w, h) = (ir.width as usize, ir.height as usize);
    let mut range = vec![None::<f64>; w * h];
    for p in points {
        let q = lidar_in_ir * Point3::new(f64::from(p.x), f64::from(p.y), f64::from(p.z));
        let Some(px) = ir.project(&q) else { continue };
        if !ir.contains(&px) {
            continue;
        }
        let (u, v) = (px.x.round() as usize, px.y.round() as usize);
        if u >= w || v >= h {
            continue;
        }
        let r = q.coords.norm();
        let slot = &mut range[v * w + u];
        if slot.is_none_or(|old| r < old) {
            *slot = Some(r);
        }
    }
    let measured = range.clone();
    let k = max_hole_px as i64;
    for v in 0..h as i64 {
        for u in 0..w as i64 {
            if measured[v as usize * w + u as usize].is_some() {
                continue;
            }
            // Nearest measured pixel by squared distance, ties to the first in scan order.
            let mut best: Option<(i64, f64)> = None;
            for dv in -k..=k {
                for du in -k..=k {
                    let (x, y) = (u + du, v + dv);
                    if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                        continue;
                    }
                    if let Some(r) = measured[y as usize * w + x as usize] {
                        let d2 = du * du + dv * dv;
                        if best.is_none_or(|(b, _)| d2 < b) {
                            best = Some((d2, r));
                        }
                    }
                }
            }
            range[v as usize * w + u as usize] = best.map(|b| b.1);
        }
    }
    range
}
