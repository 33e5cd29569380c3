//! The ground under the robot at a label's time, and the latest earlier camera frame that saw
//! all of it: the footprint (a square around base_link on the ground plane) is projected into
//! each earlier frame with the odometry and the calibration; a footprint no frame saw whole
//! gets no patch, never a guess.

use super::LabelOptions;
use crate::convert::ConvertError;
use crate::odometry::Trajectory;
use crate::run::Run;
use crate::sync::{collect_streams, Sample};
use irispath_calib::{Calibration, CameraModel};
use irispath_ingest::role::SensorRole;
use nalgebra::{Isometry3, Point3};
use std::collections::BTreeMap;

/// The footprint at a label time, in the world frame.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Footprint {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

/// Where a camera saw a footprint: pixel centres at integer coordinates.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PatchSighting {
    pub image_stamp_ns: i64,
    /// The image's position in its stream (which message to write).
    pub ordinal: usize,
    /// Relative to the table's folder.
    pub image_path: String,
    pub patch_u: f64,
    pub patch_v: f64,
    /// Side of the square patch: the larger extent of the projected footprint, pixels.
    pub patch_size: i32,
}

/// Finds sightings for one camera.
pub(crate) struct Finder<'a> {
    camera: SensorRole,
    model: CameraModel,
    cam_in_vehicle: Isometry3<f64>,
    images: Vec<Sample>,
    primary: &'a Trajectory,
    bounds: (i64, i64),
    half: f64,
    ground_z: f64,
    lookback_ns: i64,
}

impl<'a> Finder<'a> {
    pub(crate) fn new(
        run: &Run,
        cal: &Calibration,
        frames: &BTreeMap<SensorRole, String>,
        camera: SensorRole,
        primary: &'a Trajectory,
        bounds: (i64, i64),
        opts: &LabelOptions,
    ) -> Result<Finder<'a>, ConvertError> {
        let frame = frames
            .get(&camera)
            .ok_or_else(|| ConvertError::Data(format!("no frame for camera {}", camera.name())))?;
        let model = cal
            .cameras
            .get(frame)
            .cloned()
            .ok_or_else(|| ConvertError::Data(format!("no camera model for {frame}")))?;
        let vehicle = &run.manifest.odometry.frames.vehicle;
        let cam_in_vehicle = cal
            .graph
            .pose(frame, vehicle)
            .map_err(|e| ConvertError::Data(format!("camera {}: {e}", camera.name())))?;
        let streams = collect_streams(run, &[camera], run.manifest.sync.stamp)?;
        let images = streams
            .get(&camera)
            .map(|s| s.samples.clone())
            .unwrap_or_default();
        Ok(Finder {
            camera,
            model,
            cam_in_vehicle,
            images,
            primary,
            bounds,
            half: opts.footprint_m / 2.0,
            ground_z: opts.ground_z_m,
            lookback_ns: (opts.max_lookback_s * 1e9) as i64,
        })
    }

    /// Keeps only the frames whose stamps are in `stamps` (all when None).
    pub(crate) fn only_stamps(mut self, stamps: Option<&std::collections::BTreeSet<i64>>) -> Self {
        if let Some(keep) = stamps {
            self.images.retain(|s| keep.contains(&s.stamp_ns));
        }
        self
    }

    /// The footprint at `t` and the latest earlier frame that saw it whole.
    pub(crate) fn find(&self, t: i64) -> (Footprint, Option<PatchSighting>) {
        let (ext, gap) = self.bounds;
        let Ok(base) = self.primary.at(t, ext, gap) else {
            return (
                Footprint {
                    x: f64::NAN,
                    y: f64::NAN,
                    z: f64::NAN,
                },
                None,
            );
        };
        let h = self.half;
        let on_ground = |x: f64, y: f64| base * Point3::new(x, y, self.ground_z);
        let centre = on_ground(0.0, 0.0);
        let corners = [
            on_ground(h, h),
            on_ground(h, -h),
            on_ground(-h, h),
            on_ground(-h, -h),
        ];
        let footprint = Footprint {
            x: centre.x,
            y: centre.y,
            z: centre.z,
        };
        let end = self.images.partition_point(|s| s.stamp_ns < t);
        for s in self.images[..end].iter().rev() {
            if s.stamp_ns < t - self.lookback_ns {
                break;
            }
            let Ok(vehicle) = self.primary.at(s.stamp_ns, ext, gap) else {
                continue;
            };
            let world_to_cam = (vehicle * self.cam_in_vehicle).inverse();
            let project = |p: &Point3<f64>| {
                self.model
                    .project(&(world_to_cam * p))
                    .filter(|px| self.model.contains(px))
            };
            let Some(c) = project(&centre) else { continue };
            let px: Option<Vec<_>> = corners.iter().map(project).collect();
            let Some(px) = px else { continue };
            let (mut lo_u, mut hi_u, mut lo_v, mut hi_v) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for p in &px {
                lo_u = lo_u.min(p.x);
                hi_u = hi_u.max(p.x);
                lo_v = lo_v.min(p.y);
                hi_v = hi_v.max(p.y);
            }
            let side = (hi_u - lo_u).max(hi_v - lo_v).ceil() as i32;
            return (
                footprint,
                Some(PatchSighting {
                    image_stamp_ns: s.stamp_ns,
                    ordinal: s.ordinal,
                    image_path: format!("images/{}/{}.png", self.camera.name(), s.stamp_ns),
                    patch_u: c.x,
                    patch_v: c.y,
                    patch_size: side.max(1),
                }),
            );
        }
        (footprint, None)
    }
}
