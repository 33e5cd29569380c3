//! KITTI raw and odometry: frames are the synced frames on image_00 where every mapped stream
//! has a partner within the tolerance, the primary odometry has a pose and the oxts fields can
//! be computed; everything else is counted by reason.

use super::plan::{Context, FileKind, Output, Plan};
use super::{ConvertError, Target};
use crate::kitti::{
    kitti_frame_names, local_timestamp, odometry_calib_txt, raw_calib_files, KittiOdometryLayout,
    KittiRawLayout, OxtsSource, DATAFORMAT_TXT,
};
use crate::odometry::{gnss_in_enu, role_views, vehicle_in, write_kitti};
use crate::output::write_atomic;
use crate::sync::{collect_streams, synchronise, Frame, SyncOptions};
use chrono::FixedOffset;
use irispath_ingest::role::SensorRole;
use irispath_ingest::views::{ImuView, NavSatFixView};
use std::collections::BTreeMap;

/// The KITTI frames and where they go.
pub(crate) struct KittiPlan {
    pub frames: Vec<Frame>,
    pub left_out: BTreeMap<String, usize>,
    pub oxts: Vec<String>,
    /// (folder, role) of every stream written.
    pub streams: Vec<(String, SensorRole)>,
    pub raw: KittiRawLayout,
    pub odometry: KittiOdometryLayout,
}

fn odometry_folder(raw: &str) -> Option<&'static str> {
    match raw {
        "image_00" => Some("image_0"),
        "image_02" => Some("image_2"),
        "velodyne_points" => Some("velodyne"),
        _ => None,
    }
}

fn oxts_source(ctx: &Context<'_>) -> Result<OxtsSource, ConvertError> {
    let run = ctx.run;
    let mut imu: Vec<ImuView> = role_views(run, SensorRole::Imu)?;
    imu.sort_by_key(|m| m.header.stamp_ns);
    let mut fixes: Vec<NavSatFixView> = role_views(run, SensorRole::Gnss)?;
    fixes.sort_by_key(|f| f.header.stamp_ns);
    let frames = &run.manifest.odometry.frames;
    let (gnss, enu) = gnss_in_enu(run, ctx.cal)?;
    let (ext, gap) = ctx.bounds();
    Ok(OxtsSource {
        imu,
        vehicle_in_imu: vehicle_in(ctx.cal, &frames.vehicle, &frames.imu)?,
        gnss,
        enu,
        fixes,
        primary: ctx.primary.clone(),
        max_extrapolation_ns: ext,
        max_gap_ns: gap,
    })
}

/// Plans the KITTI frames and their files.
pub(crate) fn plan(ctx: &Context<'_>, plan: &mut Plan) -> Result<KittiPlan, ConvertError> {
    let mapping = &ctx.opts.kitti;
    let streams: Vec<(String, SensorRole)> = mapping
        .streams()
        .into_iter()
        .filter(|(f, r)| f == "image_00" || ctx.run.roles.contains_key(r))
        .collect();
    let roles: Vec<SensorRole> = streams.iter().map(|s| s.1).collect();
    let collected = collect_streams(ctx.run, &roles, ctx.run.manifest.sync.stamp)?;
    let opts = SyncOptions {
        reference: mapping.image_00,
        partners: roles[1..].to_vec(),
        tolerance_ns: ctx.sync_tolerance_ns,
    };
    let synced = synchronise(&collected, &opts);
    let oxts = oxts_source(ctx)?;
    let (ext, gap) = ctx.bounds();
    let mut frames = Vec::new();
    let mut lines = Vec::new();
    let mut left_out: BTreeMap<String, usize> = BTreeMap::new();
    for f in synced.frames {
        if let Some((role, _)) = f.partners.iter().find(|(_, s)| s.is_none()) {
            *left_out
                .entry(format!(
                    "no {} sample within {:.1} ms",
                    role.name(),
                    ctx.sync_tolerance_ns as f64 * 1e-6
                ))
                .or_default() += 1;
            continue;
        }
        let t = f.reference.stamp_ns;
        if ctx.primary.at(t, ext, gap).is_err() {
            *left_out
                .entry(format!("no {} pose at the frame", ctx.primary.name))
                .or_default() += 1;
            continue;
        }
        match oxts.line(t) {
            Ok(l) => lines.push(l),
            Err(e) => {
                *left_out.entry(format!("no oxts: {e}")).or_default() += 1;
                continue;
            }
        }
        frames.push(f);
    }
    let date = ctx
        .run
        .manifest
        .metadata
        .start_local
        .format("%Y_%m_%d")
        .to_string();
    let raw = KittiRawLayout {
        root: ctx.root(Target::KittiRaw),
        date,
        drive: ctx.opts.drive,
    };
    let odometry = KittiOdometryLayout {
        root: ctx.root(Target::KittiOdometry),
        sequence: ctx.opts.sequence,
    };
    let want_raw = ctx.opts.targets.contains(&Target::KittiRaw);
    let want_odo = ctx.opts.targets.contains(&Target::KittiOdometry);
    for (i, f) in frames.iter().enumerate() {
        for (folder, role) in &streams {
            let sample = if *role == mapping.image_00 {
                f.reference
            } else {
                f.partners[role].unwrap_or(f.reference)
            };
            let camera = folder.starts_with("image_");
            let (kind, ext) = if camera {
                (FileKind::Png, "png")
            } else {
                (FileKind::KittiBin, "bin")
            };
            if want_raw {
                plan.add(
                    *role,
                    sample.ordinal,
                    Output {
                        target: Target::KittiRaw,
                        kind,
                        path: raw.frame(folder, i, ext),
                    },
                );
            }
            if let (true, Some(o)) = (want_odo, odometry_folder(folder)) {
                plan.add(
                    *role,
                    sample.ordinal,
                    Output {
                        target: Target::KittiOdometry,
                        kind,
                        path: odometry.frame(o, i, ext),
                    },
                );
            }
        }
    }
    Ok(KittiPlan {
        frames,
        left_out,
        oxts: lines,
        streams,
        raw,
        odometry,
    })
}

fn lines(v: impl Iterator<Item = String>) -> String {
    v.map(|l| l + "\n").collect()
}

/// Odometry sources left out of the pose files, each with why.
pub(crate) type SourcesLeftOut = Vec<(String, String)>;

/// Writes timestamps, oxts and calibration (raw) and calib/times/poses (odometry); returns the
/// extra pose files written and the sources left out with why.
pub(crate) fn finish(
    ctx: &Context<'_>,
    k: &KittiPlan,
) -> Result<(Vec<String>, SourcesLeftOut), ConvertError> {
    let ist = FixedOffset::east_opt(crate::run::metadata::IST_OFFSET_S)
        .ok_or_else(|| ConvertError::Data("IST offset".into()))?;
    let image_00 = ctx.opts.kitti.image_00;
    let stamp_of = |f: &Frame, role: SensorRole| {
        if role == image_00 {
            f.reference.stamp_ns
        } else {
            f.partners
                .get(&role)
                .copied()
                .flatten()
                .map(|s| s.stamp_ns)
                .unwrap_or(f.reference.stamp_ns)
        }
    };
    let cam00 = ctx.frame(image_00)?.to_string();
    let cam02 = ctx
        .opts
        .kitti
        .image_02
        .filter(|r| k.streams.iter().any(|s| s.1 == *r))
        .map(|r| ctx.frame(r).map(str::to_string))
        .transpose()?;
    let velodyne = ctx.frame(ctx.opts.kitti.velodyne)?.to_string();
    let imu = ctx.run.manifest.odometry.frames.imu.clone();
    let calib_err =
        |e: irispath_calib::CalibError| ConvertError::Data(format!("KITTI calibration: {e}"));
    if ctx.opts.targets.contains(&Target::KittiRaw) {
        for (folder, role) in &k.streams {
            let text = lines(
                k.frames
                    .iter()
                    .map(|f| local_timestamp(stamp_of(f, *role), &ist)),
            );
            write_atomic(&k.raw.timestamps(folder, "timestamps.txt"), text.as_bytes())?;
        }
        for (i, l) in k.oxts.iter().enumerate() {
            write_atomic(&k.raw.frame("oxts", i, "txt"), format!("{l}\n").as_bytes())?;
        }
        write_atomic(
            &k.raw.timestamps("oxts", "timestamps.txt"),
            lines(
                k.frames
                    .iter()
                    .map(|f| local_timestamp(f.reference.stamp_ns, &ist)),
            )
            .as_bytes(),
        )?;
        write_atomic(
            &k.raw.timestamps("oxts", "dataformat.txt"),
            DATAFORMAT_TXT.as_bytes(),
        )?;
        let names = kitti_frame_names(&cam00, cam02.as_deref(), &velodyne, &imu);
        let files = raw_calib_files(ctx.cal, &names).map_err(calib_err)?;
        write_atomic(
            &k.raw.date_dir().join("calib_cam_to_cam.txt"),
            files.cam_to_cam.as_bytes(),
        )?;
        write_atomic(
            &k.raw.date_dir().join("calib_velo_to_cam.txt"),
            files.velo_to_cam.as_bytes(),
        )?;
        write_atomic(
            &k.raw.date_dir().join("calib_imu_to_velo.txt"),
            files.imu_to_velo.unwrap_or_default().as_bytes(),
        )?;
    }
    let mut extra = Vec::new();
    let mut left = Vec::new();
    if ctx.opts.targets.contains(&Target::KittiOdometry) {
        let dir = k.odometry.sequence_dir();
        write_atomic(
            &dir.join("calib.txt"),
            odometry_calib_txt(ctx.cal, &cam00, cam02.as_deref(), &velodyne)
                .map_err(calib_err)?
                .as_bytes(),
        )?;
        let stamps: Vec<i64> = k.frames.iter().map(|f| f.reference.stamp_ns).collect();
        let t0 = stamps.first().copied().unwrap_or(0);
        write_atomic(
            &dir.join("times.txt"),
            lines(
                stamps
                    .iter()
                    .map(|t| format!("{:e}", (t - t0) as f64 * 1e-9)),
            )
            .as_bytes(),
        )?;
        let vehicle = &ctx.run.manifest.odometry.frames.vehicle;
        let cam_in_vehicle = ctx.cal.graph.pose(&cam00, vehicle).map_err(calib_err)?;
        let (ext, gap) = ctx.bounds();
        for source in ctx.sources {
            let cams: Result<Vec<_>, _> = stamps
                .iter()
                .map(|t| source.at(*t, ext, gap).map(|p| p * cam_in_vehicle))
                .collect();
            let cams = match cams {
                Ok(c) => c,
                Err(e) => {
                    left.push((source.name.clone(), e.to_string()));
                    continue;
                }
            };
            let Some(first_inv) = cams.first().map(|c| c.inverse()) else {
                continue;
            };
            let rel: Vec<_> = cams.iter().map(|c| first_inv * c).collect();
            let (text, _) = write_kitti(&stamps, &rel, t0);
            let primary = source.name == ctx.primary.name;
            write_atomic(
                &k.odometry
                    .poses(if primary { None } else { Some(&source.name) }),
                text.as_bytes(),
            )?;
            if !primary {
                extra.push(source.name.clone());
            }
        }
    }
    Ok((extra, left))
}
