//! Calibrated RGB-IR pairs: for each IR frame with an RGB partner, the IR image as recorded
//! (16-bit), its 8-bit rendering, and the RGB image warped into the IR camera (RGBA: alpha 0
//! where no RGB pixel maps), by the ground-plane homography (default), a fixed-depth plane, or
//! per-pixel LiDAR depth; `pairs.parquet` lists them.

mod ir8;
mod lidar_depth;
mod resample;
mod table;
mod warp;

pub use ir8::{render_ir8, HIGH_PERCENTILE, LOW_PERCENTILE};
pub use lidar_depth::range_image;
pub use resample::warp_rgb;
pub use table::PAIR_COLUMNS;
pub use warp::{Plane, WarpMap};

use crate::convert::{ConvertError, Progress, Target};
use crate::encode::{
    cloud_points, decode_compressed, decode_image, png, CloudSource, DecodedImage,
};
use crate::output::write_atomic;
use crate::run::{load_calibration, role_frames, Run, RunError};
use crate::sync::{collect_streams, role_messages, synchronise, Frame, SyncOptions};
use irispath_calib::CameraModel;
use irispath_ingest::codec::{decode, Encoding};
use irispath_ingest::container::Payload;
use irispath_ingest::msgdef::Schema;
use irispath_ingest::role::SensorRole;
use irispath_ingest::views::{
    CompressedImageView, ImageView, LivoxCustomView, MessageView, PointCloud2View,
};
use nalgebra::{Isometry3, Matrix3, Point3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// How RGB is brought into the IR camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WarpModel {
    /// The homography of the ground plane z = `z_m` of the vehicle frame (exact on the ground).
    Ground { z_m: f64 },
    /// A plane at `depth_m` in front of the IR camera.
    Depth { depth_m: f64 },
    /// Per-pixel depth from the LiDAR (the velodyne role), holes filled within `max_hole_px`.
    Lidar { max_hole_px: u32 },
}

impl WarpModel {
    /// The name written in `warp_model`.
    pub fn name(&self) -> &'static str {
        match self {
            WarpModel::Ground { .. } => "ground_plane",
            WarpModel::Depth { .. } => "fixed_depth",
            WarpModel::Lidar { .. } => "lidar_depth",
        }
    }
}

/// Options of `pairs`.
#[derive(Clone, Debug)]
pub struct PairsOptions {
    pub out: PathBuf,
    pub warp: WarpModel,
    pub ir8_low_percentile: f64,
    pub ir8_high_percentile: f64,
}

/// One pair.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PairRow {
    pub ir_stamp_ns: i64,
    pub rgb_stamp_ns: i64,
    pub ir_path: String,
    pub ir8_path: String,
    pub rgb_path: String,
    /// Row-major homography between undistorted pixels (None for the LiDAR warp).
    pub warp: Option<[f64; 9]>,
    /// The counts the 8-bit rendering clipped to.
    pub ir8_low: u16,
    pub ir8_high: u16,
    /// Fraction of IR pixels with an RGB source.
    pub coverage: f64,
    /// Vehicle speed at the IR stamp from the primary odometry (None where it has no pose).
    pub speed_mps: Option<f64>,
}

/// What `pairs` wrote.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PairsSummary {
    pub pairs: usize,
    /// IR frames without an RGB partner within the tolerance (or a LiDAR cloud).
    pub left_out: usize,
    pub table: PathBuf,
    pub mean_coverage: f64,
}

struct Geometry {
    ir: CameraModel,
    ir_frame: String,
    vehicle_frame: String,
    ir_in_vehicle: Isometry3<f64>,
    rgb: CameraModel,
    ir_in_rgb: Isometry3<f64>,
    lidar_in_ir: Option<Isometry3<f64>>,
    /// The fixed map and homography of the plane models.
    fixed: Option<(WarpMap, Matrix3<f64>)>,
}

struct Message {
    schema: Arc<Schema>,
    encoding: Encoding,
    data: Payload,
}

fn decode_camera(m: &Message) -> Result<DecodedImage, String> {
    let value = decode(&m.schema, &m.data, m.encoding).map_err(|e| e.to_string())?;
    match m.schema.root_name().short() {
        "Image" => {
            decode_image(&ImageView::from_value(&m.schema, &value).map_err(|e| e.to_string())?)
                .map_err(|e| e.to_string())
        }
        "CompressedImage" => decode_compressed(
            &CompressedImageView::from_value(&m.schema, &value).map_err(|e| e.to_string())?,
        )
        .map_err(|e| e.to_string()),
        other => Err(format!("a camera message, found {other}")),
    }
}

fn decode_cloud(m: &Message) -> Result<Vec<crate::encode::CloudPoint>, String> {
    let value = decode(&m.schema, &m.data, m.encoding).map_err(|e| e.to_string())?;
    match m.schema.root_name().short() {
        "PointCloud2" => cloud_points(CloudSource::PointCloud2(
            &PointCloud2View::from_value(&m.schema, &value).map_err(|e| e.to_string())?,
        ))
        .map_err(|e| e.to_string()),
        "CustomMsg" => cloud_points(CloudSource::Livox(
            &LivoxCustomView::from_value(&m.schema, &value).map_err(|e| e.to_string())?,
        ))
        .map_err(|e| e.to_string()),
        other => Err(format!("a point cloud, found {other}")),
    }
}

/// Builds one pair and writes its three images.
fn make_pair(
    g: &Geometry,
    opts: &PairsOptions,
    f: &Frame,
    ir: &Message,
    rgb: &Message,
    cloud: Option<&Message>,
) -> Result<PairRow, String> {
    let ir_img = decode_camera(ir)?;
    let rgb_img = decode_camera(rgb)?;
    if ir_img.width != g.ir.width || ir_img.height != g.ir.height {
        return Err(format!(
            "an IR image of {}x{} (its camera_info), found {}x{}",
            g.ir.width, g.ir.height, ir_img.width, ir_img.height
        ));
    }
    let (map, warp) = match (&g.fixed, cloud, g.lidar_in_ir) {
        (Some((map, h)), _, _) => (map.clone(), Some(*h)),
        (None, Some(c), Some(lidar_in_ir)) => {
            let WarpModel::Lidar { max_hole_px } = opts.warp else {
                return Err("a LiDAR warp".into());
            };
            let ranges = range_image(&g.ir, &lidar_in_ir, &decode_cloud(c)?, max_hole_px);
            (
                WarpMap::new(&g.ir, &g.rgb, &g.ir_in_rgb, |i, ray| {
                    ranges[i].map(|r| Point3::from(ray * r))
                }),
                None,
            )
        }
        _ => return Err("a LiDAR cloud for the LiDAR warp".into()),
    };
    let warped = warp_rgb(&map, &rgb_img)?;
    let (ir8, lo, hi) = render_ir8(&ir_img, opts.ir8_low_percentile, opts.ir8_high_percentile)?;
    let t = f.reference.stamp_ns;
    let rgb_t = f
        .partners
        .get(&SensorRole::Rgb)
        .copied()
        .flatten()
        .map(|s| s.stamp_ns)
        .unwrap_or(t);
    let row = PairRow {
        ir_stamp_ns: t,
        rgb_stamp_ns: rgb_t,
        ir_path: format!("ir/{t}.png"),
        ir8_path: format!("ir8/{t}.png"),
        rgb_path: format!("rgb/{t}.png"),
        warp: warp.map(|h| {
            let mut v = [0.0; 9];
            for r in 0..3 {
                for c in 0..3 {
                    v[r * 3 + c] = h[(r, c)];
                }
            }
            v
        }),
        ir8_low: lo,
        ir8_high: hi,
        coverage: map.coverage(),
        speed_mps: None,
    };
    let write = |rel: &str, img: &DecodedImage| -> Result<(), String> {
        let bytes = png(img).map_err(|e| e.to_string())?;
        write_atomic(&opts.out.join(rel), &bytes).map_err(|e| e.to_string())
    };
    write(&row.ir_path, &ir_img)?;
    write(&row.ir8_path, &ir8)?;
    write(&row.rgb_path, &warped)?;
    Ok(row)
}

fn geometry(run: &Run, opts: &PairsOptions) -> Result<Geometry, ConvertError> {
    let cal = load_calibration(run).map_err(RunError::from)?;
    let frames = role_frames(run).map_err(RunError::from)?;
    let frame = |r: SensorRole| {
        frames
            .get(&r)
            .cloned()
            .ok_or_else(|| ConvertError::Data(format!("no frame for role {}", r.name())))
    };
    let (ir_f, rgb_f) = (frame(SensorRole::Ir)?, frame(SensorRole::Rgb)?);
    let model = |f: &str| {
        cal.cameras
            .get(f)
            .cloned()
            .ok_or_else(|| ConvertError::Data(format!("no camera model for {f}")))
    };
    let (ir, rgb) = (model(&ir_f)?, model(&rgb_f)?);
    let calib = |e: irispath_calib::CalibError| ConvertError::Data(format!("pairs: {e}"));
    let ir_in_rgb = cal.graph.pose(&ir_f, &rgb_f).map_err(calib)?;
    let vehicle = &run.manifest.odometry.frames.vehicle;
    let ir_in_vehicle = cal.graph.pose(&ir_f, vehicle).map_err(calib)?;
    let (plane, lidar_in_ir) = match opts.warp {
        WarpModel::Ground { z_m } => (
            Some(Plane::ground(
                &cal.graph.pose(vehicle, &ir_f).map_err(calib)?,
                z_m,
            )),
            None,
        ),
        WarpModel::Depth { depth_m } => (Some(Plane::fronto_parallel(depth_m)), None),
        WarpModel::Lidar { .. } => (
            None,
            Some(
                cal.graph
                    .pose(&frame(SensorRole::Velodyne)?, &ir_f)
                    .map_err(calib)?,
            ),
        ),
    };
    let fixed = match plane {
        Some(p) => {
            let h = p.homography(&ir, &rgb, &ir_in_rgb).ok_or_else(|| {
                ConvertError::Data("a plane that does not pass through the IR camera".into())
            })?;
            Some((WarpMap::plane(&ir, &rgb, &ir_in_rgb, &p), h))
        }
        None => None,
    };
    Ok(Geometry {
        ir,
        ir_frame: ir_f.clone(),
        vehicle_frame: vehicle.clone(),
        ir_in_vehicle,
        rgb,
        ir_in_rgb,
        lidar_in_ir,
        fixed,
    })
}

/// The calibration written beside pairs.parquet: enough, with the table, to map IR pixels to
/// the ground (the bird's-eye costmaps).
pub const CALIBRATION_FILE: &str = "calibration.json";

fn calibration_json(g: &Geometry, run: &Run, opts: &PairsOptions) -> Vec<u8> {
    let t = g.ir_in_vehicle.translation.vector;
    let q = g.ir_in_vehicle.rotation.coords; // x, y, z, w
    let ground_z_m = match opts.warp {
        WarpModel::Ground { z_m } => z_m,
        _ => run.manifest.ground_z_m,
    };
    let v = serde_json::json!({
        "format": "irispath-pairs-calibration/1",
        "ir_frame": g.ir_frame,
        "vehicle_frame": g.vehicle_frame,
        "ir_camera": g.ir,
        "ir_in_vehicle": {
            "definition": "p_vehicle = R p_ir + t (the IR optical frame: z forward, x right, y down)",
            "translation_m": [t.x, t.y, t.z],
            "rotation_xyzw": [q.x, q.y, q.z, q.w],
        },
        "ground_z_m": ground_z_m,
    });
    let mut bytes = serde_json::to_vec_pretty(&v).unwrap_or_default();
    bytes.push(b'\n');
    bytes
}

/// The speed of the primary odometry at every pair's IR stamp.
fn attach_speeds(run: &Run, rows: &mut [PairRow]) -> Result<(), ConvertError> {
    let cal = load_calibration(run).map_err(RunError::from)?;
    let synced = crate::assemble::synchronise_run(run)?;
    let anchored = crate::assemble::anchored_sources(run, &cal, &synced)?;
    let primary = anchored.primary(run)?;
    let bounds = run.manifest.odometry.bounds_ns();
    for r in rows {
        r.speed_mps =
            crate::labels::vehicle_velocity(primary, r.ir_stamp_ns, bounds).map(|v| v.x.hypot(v.y));
    }
    Ok(())
}

/// Writes every pair of `run` and `pairs.parquet` under `opts.out`.
pub fn write_pairs(
    run: &Run,
    opts: &PairsOptions,
    progress: &dyn Progress,
) -> Result<(Vec<PairRow>, PairsSummary), ConvertError> {
    crate::output::remove_partials(&opts.out)?;
    let g = geometry(run, opts)?;
    let mut roles = vec![SensorRole::Ir, SensorRole::Rgb];
    if matches!(opts.warp, WarpModel::Lidar { .. }) {
        roles.push(SensorRole::Velodyne);
    }
    let streams = collect_streams(run, &roles, run.manifest.sync.stamp)?;
    let tolerance = crate::assemble::sync_options(run)?.tolerance_ns;
    let synced = synchronise(
        &streams,
        &SyncOptions {
            reference: SensorRole::Ir,
            partners: roles[1..].to_vec(),
            tolerance_ns: tolerance,
        },
    );
    let (frames, incomplete): (Vec<Frame>, Vec<Frame>) =
        synced.frames.into_iter().partition(|f| f.complete());
    // Which messages each frame needs, and how many frames need each message.
    let key = |f: &Frame, r: SensorRole| {
        if r == SensorRole::Ir {
            f.reference.ordinal
        } else {
            f.partners[&r].map(|s| s.ordinal).unwrap_or(usize::MAX)
        }
    };
    let mut uses: HashMap<(SensorRole, usize), usize> = HashMap::new();
    for f in &frames {
        for &r in &roles {
            *uses.entry((r, key(f, r))).or_default() += 1;
        }
    }
    progress.planned(Target::Pairs, frames.len() as u64 * 3);
    let mut held: HashMap<(SensorRole, usize), Arc<Message>> = HashMap::new();
    let mut next_frame = 0usize;
    let mut rows = Vec::new();
    let mut ready: Vec<(usize, Vec<Arc<Message>>)> = Vec::new();
    let flush = |ready: &mut Vec<(usize, Vec<Arc<Message>>)>,
                 rows: &mut Vec<PairRow>|
     -> Result<(), ConvertError> {
        let done: Vec<Result<PairRow, String>> = ready
            .par_iter()
            .map(|(i, m)| {
                make_pair(
                    &g,
                    opts,
                    &frames[*i],
                    &m[0],
                    &m[1],
                    m.get(2).map(|a| a.as_ref()),
                )
            })
            .collect();
        for (r, (i, _)) in done.into_iter().zip(ready.iter()) {
            rows.push(r.map_err(|e| {
                ConvertError::Data(format!(
                    "pair at IR stamp {}: {e}",
                    frames[*i].reference.stamp_ns
                ))
            })?);
            progress.advance(Target::Pairs, 3);
        }
        ready.clear();
        Ok(())
    };
    for item in role_messages(run, &roles)? {
        let (role, ordinal, m) = item?;
        if !uses.contains_key(&(role, ordinal)) {
            continue;
        }
        let schema = ConvertError::schema_of(&m)?;
        held.insert(
            (role, ordinal),
            Arc::new(Message {
                schema,
                encoding: m.connection.info.encoding,
                data: m.data,
            }),
        );
        // Frames complete in order of their reference; start every frame whose messages are held.
        while next_frame < frames.len() {
            let f = &frames[next_frame];
            let needed: Option<Vec<Arc<Message>>> = roles
                .iter()
                .map(|&r| held.get(&(r, key(f, r))).cloned())
                .collect();
            let Some(msgs) = needed else { break };
            for &r in &roles {
                let k = (r, key(f, r));
                if let Some(n) = uses.get_mut(&k) {
                    *n -= 1;
                    if *n == 0 {
                        held.remove(&k);
                    }
                }
            }
            ready.push((next_frame, msgs));
            next_frame += 1;
        }
        if ready.len() >= 2 * rayon::current_num_threads().max(1) {
            flush(&mut ready, &mut rows)?;
        }
    }
    flush(&mut ready, &mut rows)?;
    attach_speeds(run, &mut rows)?;
    write_atomic(
        &opts.out.join(CALIBRATION_FILE),
        &calibration_json(&g, run, opts),
    )?;
    let table = opts.out.join("pairs.parquet");
    table::write(&table, run, &rows, opts).map_err(|e| ConvertError::Data(e.to_string()))?;
    progress.finished(Target::Pairs);
    let mean_coverage = rows.iter().map(|r| r.coverage).sum::<f64>() / rows.len().max(1) as f64;
    let summary = PairsSummary {
        pairs: rows.len(),
        left_out: incomplete.len(),
        table,
        mean_coverage,
    };
    Ok((rows, summary))
}

/// The ground-plane warp map of a run (for checks and tools).
pub fn ground_map(run: &Run, z_m: f64) -> Result<WarpMap, ConvertError> {
    let opts = PairsOptions {
        out: Path::new(".").to_path_buf(),
        warp: WarpModel::Ground { z_m },
        ir8_low_percentile: LOW_PERCENTILE,
        ir8_high_percentile: HIGH_PERCENTILE,
    };
    geometry(run, &opts)?
        .fixed
        .map(|f| f.0)
        .ok_or_else(|| ConvertError::Data("no plane".into()))
}
