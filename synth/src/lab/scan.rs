//! Livox Mid360 scans of the lab: the non-repetitive rosette of the real sensor, ranges with
//! noise, reflectivity from each face's own LiDAR response and the incidence angle, and mixed
//! returns where the beam footprint straddles a silhouette.

use super::layout::LabLayout;
use crate::data::{LivoxPoint, LivoxScan};
use crate::noise::{gaussian, hash3, unit_f64};
use crate::rig::{Frame, LivoxSpec};
use crate::sensors::lidar::direction;
use crate::sensors::livox::mid360_ray;
use nalgebra::{Isometry3, Point3, Vector3};

/// Reflectivity noise (1 sigma), reflectivity units.
const REFLECTIVITY_NOISE: f64 = 2.5;
/// Range gap between the two halves of a footprint above which the return is mixed, metres.
const MIXED_GAP_M: f64 = 0.04;
/// Chance that a straddling footprint gives a point between the two surfaces.
const MIXED_GHOST_CHANCE: f64 = 0.45;

/// One Mid360 scan starting at `stamp_ns`; `t0_s` is the time of the scan start since the
/// run start (phase of the pattern).
pub fn lab_scan(
    layout: &LabLayout,
    spec: &LivoxSpec,
    mount: &Isometry3<f64>,
    stamp_ns: u64,
    t0_s: f64,
    noise_seed: u64,
) -> LivoxScan {
    let n = spec.rays_per_scan.max(1);
    let scan_ns = (1e9 / spec.rate_hz).round() as u64;
    let origin = Point3::from(mount.translation.vector);
    let mut points = Vec::with_capacity(n as usize / 2);
    for i in 0..n {
        let offset = u64::from(i) * scan_ns / u64::from(n);
        let (line, az, el) = mid360_ray(spec, i, t0_s + offset as f64 * 1e-9);
        let dir_s = direction(az, el);
        let dir = mount.rotation * dir_s;
        let h = hash3(noise_seed, u64::from(i), 0);
        let Some(hit) = layout.scene.cast(&origin, &dir) else {
            continue;
        };
        // The other half of the footprint.
        let perp = dir
            .cross(&Vector3::z())
            .try_normalize(1e-9)
            .unwrap_or(Vector3::x());
        let up = dir.cross(&perp);
        let phi = std::f64::consts::TAU * unit_f64(hash3(noise_seed, u64::from(i), 1));
        let tilt = (perp * phi.cos() + up * phi.sin()) * spec.beam_divergence_rad * 0.5;
        let dir2 = (dir + tilt).normalize();
        let hit2 = layout.scene.cast(&origin, &dir2);
        let refl = |hh: &super::geometry::Hit, d: &Vector3<f64>| {
            let cos = (-hh.normal.dot(d)).clamp(0.0, 1.0);
            layout
                .appearance(hh.surface)
                .reflectivity(hh.face_uv.0, hh.face_uv.1, cos)
        };
        let (mut range, mut r) = (hit.t, refl(&hit, &dir));
        if let Some(h2) = hit2.filter(|h2| (h2.t - hit.t).abs() > MIXED_GAP_M) {
            let u = unit_f64(hash3(noise_seed, u64::from(i), 2));
            if u < MIXED_GHOST_CHANCE {
                let w = unit_f64(hash3(noise_seed, u64::from(i), 3));
                range = w * hit.t + (1.0 - w) * h2.t;
                r = w * r + (1.0 - w) * refl(&h2, &dir2);
            } else if u < MIXED_GHOST_CHANCE + (1.0 - MIXED_GHOST_CHANCE) / 2.0 {
                range = h2.t;
                r = refl(&h2, &dir2);
            }
        }
        if range < spec.min_range_m || range > spec.max_range_m {
            continue;
        }
        let p = dir_s * (range + spec.range_noise_m * gaussian(h));
        let r = (r + REFLECTIVITY_NOISE * gaussian(h ^ 1)).clamp(0.0, 255.0);
        points.push(LivoxPoint {
            offset_time: offset as u32,
            x: p.x as f32,
            y: p.y as f32,
            z: p.z as f32,
            reflectivity: r.round() as u8,
            tag: 0,
            line,
        });
    }
    LivoxScan {
        frame_id: Frame::LivoxMid360.name().to_owned(),
        timebase_ns: stamp_ns,
        lidar_id: 0,
        points,
    }
}
