//! Livox Mid360 (non-repeating 360 degree pattern, CustomMsg) and HAP (forward solid-state,
//! PointCloud2 with absolute timestamps).

use std::f64::consts::TAU;

use super::lidar::{cast_ground, direction, ScanContext};
use crate::data::{
    field, CloudData, CloudWriter, LivoxPoint, LivoxScan, POINT_FIELD_FLOAT32, POINT_FIELD_FLOAT64,
    POINT_FIELD_UINT8,
};
use crate::noise::{gaussian, hash3};
use crate::rig::{Frame, LivoxSpec};
use crate::time::seconds_between;

/// Mid360 azimuth turn rate of each line, revolutions per second.
const MID360_AZIMUTH_HZ: f64 = 17.3;
/// Mid360 elevation oscillation, Hz (incommensurate with the azimuth rate).
const MID360_ELEVATION_HZ: f64 = 1372.9;
/// Mid360 elevation phase step between lines, radians.
const MID360_LINE_PHASE: f64 = 0.9;
/// HAP horizontal sweep (triangle wave), Hz.
const HAP_SWEEP_HZ: f64 = 40.0;
/// HAP vertical stepping of the line stack, cycles per second (slightly off the scan rate
/// so that consecutive scans interleave).
const HAP_STACK_HZ: f64 = 10.137;
/// Bytes per HAP point: x y z intensity (f32), tag line (u8), timestamp (f64).
pub const HAP_POINT_STEP: u32 = 26;
/// Reflectivity noise (1 sigma) of both Livox sensors.
const REFLECTIVITY_NOISE: f64 = 2.0;

/// The Mid360 scan pattern, in words (for the truth).
pub(crate) fn mid360_pattern() -> String {
    format!(
        "non-repeating rosette: 4 lines 90 deg apart in azimuth, azimuth turning at \
         {MID360_AZIMUTH_HZ} rev/s, elevation oscillating over the FOV at {MID360_ELEVATION_HZ} \
         Hz (line phase step {MID360_LINE_PHASE} rad); phases run on with time since the run \
         start"
    )
}

/// The HAP scan pattern, in words (for the truth).
pub(crate) fn hap_pattern() -> String {
    format!(
        "6 lines stacked in elevation, each sweeping the horizontal FOV as a triangle wave at \
         {HAP_SWEEP_HZ} Hz while the stack steps through the vertical FOV at {HAP_STACK_HZ} Hz"
    )
}

/// One fired ray: time offset in the scan (ns), line, direction angles (rad).
struct Ray {
    offset_ns: u64,
    line: u8,
    azimuth: f64,
    elevation: f64,
}

/// Fires the rays of one scan, calling `emit` with each ground return (sensor frame).
fn scan(
    ctx: &ScanContext,
    spec: &LivoxSpec,
    pattern: impl Fn(u32, f64) -> Ray,
    mut emit: impl FnMut(&Ray, [f32; 3], u8),
) {
    let n = spec.rays_per_scan.max(1);
    let scan_ns = (1e9 / spec.rate_hz).round() as u64;
    let start = ctx.trajectory.start_unix_ns();
    for i in 0..n {
        let offset = u64::from(i) * scan_ns / u64::from(n);
        let t_abs = ctx.stamp_ns + offset;
        let ray = Ray {
            offset_ns: offset,
            ..pattern(i, seconds_between(start, t_abs))
        };
        let dir = direction(ray.azimuth, ray.elevation);
        let pose = ctx.sensor_pose(t_abs);
        let Some(hit) = cast_ground(
            ctx.world,
            &pose,
            &dir,
            (spec.min_range_m, spec.max_range_m),
            spec.beam_divergence_rad,
        ) else {
            continue;
        };
        let h = hash3(ctx.noise_seed, u64::from(i), 0);
        let p = dir * (hit.range + spec.range_noise_m * gaussian(h));
        let refl = (hit.reflectivity + REFLECTIVITY_NOISE * gaussian(h ^ 1)).clamp(0.0, 255.0);
        emit(
            &ray,
            [p.x as f32, p.y as f32, p.z as f32],
            refl.round() as u8,
        );
    }
}

/// Line, azimuth and elevation (radians, sensor frame) of ray `i` of a Mid360 scan fired `t`
/// seconds after the run start.
pub(crate) fn mid360_ray(spec: &LivoxSpec, i: u32, t: f64) -> (u8, f64, f64) {
    let lines = u32::from(spec.lines.max(1));
    let (e_lo, e_hi) = (
        spec.elevation_deg.0.to_radians(),
        spec.elevation_deg.1.to_radians(),
    );
    let (e_mid, e_amp) = ((e_lo + e_hi) / 2.0, (e_hi - e_lo) / 2.0);
    let line = i % lines;
    (
        line as u8,
        TAU * MID360_AZIMUTH_HZ * t + TAU * f64::from(line) / f64::from(lines),
        e_mid + e_amp * (TAU * MID360_ELEVATION_HZ * t + MID360_LINE_PHASE * f64::from(line)).sin(),
    )
}

/// One Mid360 scan starting at the context's stamp (the CustomMsg timebase).
pub(crate) fn mid360_scan(ctx: &ScanContext, spec: &LivoxSpec) -> LivoxScan {
    let pattern = |i: u32, t: f64| {
        let (line, azimuth, elevation) = mid360_ray(spec, i, t);
        Ray {
            offset_ns: 0,
            line,
            azimuth,
            elevation,
        }
    };
    let mut points = Vec::with_capacity(spec.rays_per_scan as usize / 2);
    scan(ctx, spec, pattern, |ray, p, refl| {
        points.push(LivoxPoint {
            offset_time: ray.offset_ns as u32,
            x: p[0],
            y: p[1],
            z: p[2],
            reflectivity: refl,
            tag: 0,
            line: ray.line,
        })
    });
    LivoxScan {
        frame_id: Frame::LivoxMid360.name().to_owned(),
        timebase_ns: ctx.stamp_ns,
        lidar_id: 0,
        points,
    }
}

/// Triangle wave of period 1 in [-1, 1].
fn triangle(x: f64) -> f64 {
    let f = x - x.floor();
    if f < 0.5 {
        4.0 * f - 1.0
    } else {
        3.0 - 4.0 * f
    }
}

/// One HAP scan starting at the context's stamp.
pub(crate) fn hap_scan(ctx: &ScanContext, spec: &LivoxSpec) -> CloudData {
    let lines = u32::from(spec.lines.max(1));
    let (a_lo, a_hi) = (
        spec.azimuth_deg.0.to_radians(),
        spec.azimuth_deg.1.to_radians(),
    );
    let (e_lo, e_hi) = (
        spec.elevation_deg.0.to_radians(),
        spec.elevation_deg.1.to_radians(),
    );
    let band = (e_hi - e_lo) / f64::from(lines);
    let pattern = |i: u32, t: f64| {
        let line = i % lines;
        let sweep = triangle(HAP_SWEEP_HZ * t + f64::from(line) / f64::from(lines));
        let stack = HAP_STACK_HZ * t;
        Ray {
            offset_ns: 0,
            line: line as u8,
            azimuth: (a_lo + a_hi) / 2.0 + (a_hi - a_lo) / 2.0 * sweep,
            elevation: e_lo + band * (f64::from(line) + (stack - stack.floor())),
        }
    };
    let mut out = CloudWriter::with_capacity(spec.rays_per_scan as usize, HAP_POINT_STEP);
    scan(ctx, spec, pattern, |ray, p, refl| {
        out.f32(p[0])
            .f32(p[1])
            .f32(p[2])
            .f32(f32::from(refl))
            .u8(0)
            .u8(ray.line)
            .f64((ctx.stamp_ns + ray.offset_ns) as f64 * 1e-9);
        out.end_point();
    });
    out.finish(
        Frame::LivoxHap.name(),
        vec![
            field("x", 0, POINT_FIELD_FLOAT32),
            field("y", 4, POINT_FIELD_FLOAT32),
            field("z", 8, POINT_FIELD_FLOAT32),
            field("intensity", 12, POINT_FIELD_FLOAT32),
            field("tag", 16, POINT_FIELD_UINT8),
            field("line", 17, POINT_FIELD_UINT8),
            field("timestamp", 18, POINT_FIELD_FLOAT64),
        ],
        HAP_POINT_STEP,
    )
}
