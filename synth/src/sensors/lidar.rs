//! LiDAR ray casting shared by all three scanners, and the Velodyne VLP-32C.

use nalgebra::{Isometry3, Vector3};

use crate::data::{field, CloudData, CloudWriter, POINT_FIELD_FLOAT32, POINT_FIELD_UINT16};
use crate::noise::{gaussian, hash3};
use crate::rig::{Frame, VelodyneSpec};
use crate::trajectory::Trajectory;
use crate::world::World;

/// Bytes per Velodyne point: x y z intensity (f32), ring (u16), time (f32).
pub const VELODYNE_POINT_STEP: u32 = 22;

/// Where a LiDAR beam meets the ground.
#[derive(Clone, Copy, Debug)]
pub(crate) struct GroundReturn {
    /// True range, metres.
    pub range: f64,
    /// Reflectivity of the spot, 0..255.
    pub reflectivity: f64,
}

/// Casts a beam with unit direction `dir` (sensor frame) from a sensor at `pose` (world):
/// the ground return within `min..=max` metres, if any.
pub(crate) fn cast_ground(
    world: &World,
    pose: &Isometry3<f64>,
    dir: &Vector3<f64>,
    range_limits: (f64, f64),
    beam_divergence: f64,
) -> Option<GroundReturn> {
    let d = pose.rotation * dir;
    if d.z >= -1e-9 {
        return None;
    }
    let c = pose.translation.vector;
    let range = -c.z / d.z;
    if range < range_limits.0 || range > range_limits.1 {
        return None;
    }
    let (x, y) = (c.x + range * d.x, c.y + range * d.y);
    let s = world.surface(x as f32, y as f32, (range * beam_divergence) as f32);
    Some(GroundReturn {
        range,
        reflectivity: f64::from(world.reflectivity(&s)),
    })
}

/// Unit direction from azimuth (CCW from x) and elevation, radians.
pub(crate) fn direction(azimuth: f64, elevation: f64) -> Vector3<f64> {
    let (se, ce) = elevation.sin_cos();
    let (sa, ca) = azimuth.sin_cos();
    Vector3::new(ce * ca, ce * sa, se)
}

/// What every scan needs: the world, the route, where the sensor sits, when the scan starts.
pub(crate) struct ScanContext<'a> {
    /// The world.
    pub world: &'a World,
    /// The route.
    pub trajectory: &'a Trajectory,
    /// Pose of the sensor in base_link.
    pub mount: Isometry3<f64>,
    /// Scan start, Unix ns.
    pub stamp_ns: u64,
    /// Seed of this scan's noise.
    pub noise_seed: u64,
}

impl ScanContext<'_> {
    /// Pose of the sensor in the world at `t_ns`.
    pub fn sensor_pose(&self, t_ns: u64) -> Isometry3<f64> {
        self.trajectory.pose_at(t_ns) * self.mount
    }
}

/// One Velodyne revolution starting at the context's stamp, in the sensor frame at each
/// firing time (motion-distorted like the real driver output).
pub(crate) fn velodyne_scan(ctx: &ScanContext, spec: &VelodyneSpec) -> CloudData {
    let columns = spec.columns.max(1);
    let column_dt = 1.0 / (spec.rate_hz * f64::from(columns));
    let elevations: Vec<(f64, f64)> = spec
        .elevations_deg
        .iter()
        .map(|e| e.to_radians().sin_cos())
        .collect();
    let mut out = CloudWriter::with_capacity(columns as usize * 20, VELODYNE_POINT_STEP);
    for c in 0..columns {
        let t = f64::from(c) * column_dt;
        let pose = ctx.sensor_pose(ctx.stamp_ns + (t * 1e9).round() as u64);
        let azimuth =
            spec.start_azimuth_rad - std::f64::consts::TAU * f64::from(c) / f64::from(columns);
        let (sa, ca) = azimuth.sin_cos();
        for (ring, &(se, ce)) in elevations.iter().enumerate() {
            let dir = Vector3::new(ce * ca, ce * sa, se);
            let Some(hit) = cast_ground(
                ctx.world,
                &pose,
                &dir,
                (spec.min_range_m, spec.max_range_m),
                spec.beam_divergence_rad,
            ) else {
                continue;
            };
            let h = hash3(ctx.noise_seed, u64::from(c), ring as u64);
            let r = hit.range + spec.range_noise_m * gaussian(h);
            let intensity =
                (hit.reflectivity + spec.intensity_noise * gaussian(h ^ 0x1)).clamp(0.0, 255.0);
            let p = dir * r;
            out.f32(p.x as f32)
                .f32(p.y as f32)
                .f32(p.z as f32)
                .f32(intensity as f32)
                .u16(ring as u16)
                .f32(t as f32);
            out.end_point();
        }
    }
    out.finish(
        Frame::Velodyne.name(),
        vec![
            field("x", 0, POINT_FIELD_FLOAT32),
            field("y", 4, POINT_FIELD_FLOAT32),
            field("z", 8, POINT_FIELD_FLOAT32),
            field("intensity", 12, POINT_FIELD_FLOAT32),
            field("ring", 16, POINT_FIELD_UINT16),
            field("time", 18, POINT_FIELD_FLOAT32),
        ],
        VELODYNE_POINT_STEP,
    )
}
