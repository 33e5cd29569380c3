//! Point clouds (`PointCloud2` with x y z and an intensity field, Livox `CustomMsg`) as
//! points in the sensor frame, and their dataset files: KITTI `.bin` (x y z reflectance in
//! 0..1, float32) and nuScenes `.pcd.bin` (x y z intensity ring, float32).

use super::EncodeError;
use irispath_ingest::views::{LivoxCustomView, PointCloud2View};

/// Intensity of the Velodyne and Livox drivers runs 0..255; KITTI reflectance 0..1.
pub const INTENSITY_FULL_SCALE: f32 = 255.0;

/// One point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CloudPoint {
    pub x: f32,
    pub y: f32,
    pub z: f32,
    /// As the sensor reports it (0..255 for the rig's LiDARs).
    pub intensity: f32,
    /// Ring / line number.
    pub ring: f32,
}

/// The finite points of a PointCloud2 or a Livox CustomMsg.
pub enum CloudSource<'a, 'b> {
    PointCloud2(&'b PointCloud2View<'a>),
    Livox(&'b LivoxCustomView<'a>),
}

/// Points of a cloud (non-finite points dropped: organised clouds mark misses with NaN).
pub fn cloud_points(src: CloudSource<'_, '_>) -> Result<Vec<CloudPoint>, EncodeError> {
    match src {
        CloudSource::Livox(l) => Ok(l
            .points()
            .filter(|p| p.x.is_finite() && p.y.is_finite() && p.z.is_finite())
            .map(|p| CloudPoint {
                x: p.x,
                y: p.y,
                z: p.z,
                intensity: f32::from(p.reflectivity),
                ring: f32::from(p.line),
            })
            .collect()),
        CloudSource::PointCloud2(c) => {
            let need = |n: &str| {
                c.read_f64(n).ok_or_else(|| {
                    EncodeError::Unsupported(format!("a PointCloud2 with field `{n}`"))
                })
            };
            let (x, y, z) = (need("x")?, need("y")?, need("z")?);
            let zeros = || vec![0.0; x.len()];
            let intensity = c
                .read_f64("intensity")
                .or_else(|| c.read_f64("reflectivity"))
                .unwrap_or_else(zeros);
            let ring = c
                .read_f64("ring")
                .or_else(|| c.read_f64("line"))
                .unwrap_or_else(zeros);
            Ok((0..x.len())
                .filter(|&i| x[i].is_finite() && y[i].is_finite() && z[i].is_finite())
                .map(|i| CloudPoint {
                    x: x[i] as f32,
                    y: y[i] as f32,
                    z: z[i] as f32,
                    intensity: intensity[i] as f32,
                    ring: ring[i] as f32,
                })
                .collect())
        }
    }
}

/// KITTI velodyne `.bin`: N x 4 float32 little-endian, x y z reflectance (0..1).
pub fn kitti_bin(points: &[CloudPoint]) -> Vec<u8> {
    let mut out = Vec::with_capacity(points.len() * 16);
    for p in points {
        let r = (p.intensity / INTENSITY_FULL_SCALE).clamp(0.0, 1.0);
        for v in [p.x, p.y, p.z, r] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

/// nuScenes `.pcd.bin`: N x 5 float32 little-endian, x y z intensity ring.
pub fn nuscenes_pcd_bin(points: &[CloudPoint]) -> Vec<u8> {
    let mut out = Vec::with_capacity(points.len() * 20);
    for p in points {
        for v in [p.x, p.y, p.z, p.intensity, p.ring] {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}
