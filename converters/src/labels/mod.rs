//! Pseudo-labels: the paper's IMU-based traversability cost of the terrain under the robot,
//! y = PSD area of the vertical acceleration over a window / (speed + offset), each tied to the
//! image patch where an earlier camera frame saw that ground.

mod footprint;
mod imu;
pub mod psd;
mod table;
mod windows;

pub use footprint::{Footprint, PatchSighting};
pub use imu::{vertical_acceleration, VerticalSample};
pub use table::LABEL_COLUMNS;
pub use windows::{label_windows, vehicle_velocity, CostWindow};

use crate::convert::pass;
use crate::convert::plan::{FileKind, Output, Plan};
use crate::convert::{ConvertError, Progress, Target};
use crate::run::{load_calibration, role_frames, Run, RunError};
use irispath_ingest::role::SensorRole;
use psd::{Detrend, Integration, Window};
use std::path::PathBuf;

/// Options of the labels (every PSD option is written into the file's metadata).
#[derive(Clone, Debug)]
pub struct LabelOptions {
    /// Length of a label window, seconds.
    pub window_s: f64,
    /// Step between window starts, seconds.
    pub hop_s: f64,
    pub nperseg: usize,
    pub noverlap: usize,
    pub window: Window,
    pub detrend: Detrend,
    pub band_lo_hz: f64,
    pub band_hi_hz: f64,
    pub integration: Integration,
    /// The +10 of the paper's cost.
    pub cost_offset: f64,
    /// Side of the square footprint around base_link, metres.
    pub footprint_m: f64,
    /// Height of the ground plane in the vehicle frame, metres.
    pub ground_z_m: f64,
    /// How far back a camera frame may be to see the footprint, seconds.
    pub max_lookback_s: f64,
    pub cameras: Vec<SensorRole>,
    /// The IR camera's patches only from IR frames with an RGB partner within the sync
    /// tolerance (the frames `pairs` writes), so every IR row is a training sample of the
    /// fusion model.
    pub paired_ir: bool,
}

impl Default for LabelOptions {
    fn default() -> Self {
        LabelOptions {
            window_s: 1.0,
            hop_s: 0.5,
            nperseg: 128,
            noverlap: 64,
            window: Window::Hann,
            detrend: Detrend::Constant,
            band_lo_hz: 1.0,
            band_hi_hz: 100.0,
            integration: Integration::Trapezoid,
            cost_offset: 10.0,
            footprint_m: 0.6,
            ground_z_m: 0.0,
            max_lookback_s: 10.0,
            cameras: vec![SensorRole::Rgb, SensorRole::Ir],
            paired_ir: true,
        }
    }
}

/// One row of labels.parquet: a window seen (or not) by one camera.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LabelRow {
    pub window: CostWindow,
    pub camera: SensorRole,
    pub footprint: Footprint,
    /// Where the footprint was seen, when it was.
    pub sighting: Option<PatchSighting>,
}

/// What `labels` wrote.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LabelSummary {
    pub table: PathBuf,
    pub windows: usize,
    pub rows: usize,
    /// Rows with a patch, per camera.
    pub seen: Vec<(String, usize)>,
    /// Windows left out and why (no pose, too few IMU samples).
    pub left_out: Vec<(String, usize)>,
    pub images: u64,
}

/// The IR frames `pairs` pairs with an RGB frame: IR as reference, RGB its partner within the
/// run's sync tolerance.
pub fn paired_ir_stamps(run: &Run) -> Result<std::collections::BTreeSet<i64>, ConvertError> {
    if !run.roles.contains_key(&SensorRole::Rgb) {
        return Ok(Default::default());
    }
    let roles = [SensorRole::Ir, SensorRole::Rgb];
    let streams = crate::sync::collect_streams(run, &roles, run.manifest.sync.stamp)?;
    let tolerance = crate::assemble::sync_options(run)?.tolerance_ns;
    let synced = crate::sync::synchronise(
        &streams,
        &crate::sync::SyncOptions {
            reference: SensorRole::Ir,
            partners: vec![SensorRole::Rgb],
            tolerance_ns: tolerance,
        },
    );
    Ok(synced
        .frames
        .iter()
        .filter(|f| f.complete())
        .map(|f| f.reference.stamp_ns)
        .collect())
}

/// Computes the labels of `run` and writes `table` (Parquet) and the images its rows name
/// (`images/<camera>/<stamp_ns>.png` beside it).
pub fn write_labels(
    run: &Run,
    table_path: &std::path::Path,
    opts: &LabelOptions,
    progress: &dyn Progress,
) -> Result<(Vec<LabelRow>, LabelSummary), ConvertError> {
    let base = table_path.parent().map(PathBuf::from).unwrap_or_default();
    // Leftovers of a killed run (only ours: the table may sit in any folder).
    crate::output::remove_partials(&base.join("images"))?;
    crate::output::remove_partial_of(table_path)?;
    let cal = load_calibration(run).map_err(RunError::from)?;
    let frames = role_frames(run).map_err(RunError::from)?;
    let synced = crate::assemble::synchronise_run(run)?;
    let anchored = crate::assemble::anchored_sources(run, &cal, &synced)?;
    let primary = anchored.primary(run)?;
    let bounds = run.manifest.odometry.bounds_ns();
    let vertical = vertical_acceleration(run)?;
    let (windows, left_out) = label_windows(&vertical, primary, bounds, opts)?;
    let mut plan = Plan::default();
    let mut rows = Vec::new();
    for &camera in &opts.cameras {
        if !run.roles.contains_key(&camera) {
            continue;
        }
        let only = if camera == SensorRole::Ir && opts.paired_ir {
            Some(paired_ir_stamps(run)?)
        } else {
            None
        };
        let fp = footprint::Finder::new(run, &cal, &frames, camera, primary, bounds, opts)?
            .only_stamps(only.as_ref());
        for w in &windows {
            let (f, sighting) = fp.find(w.stamp_ns);
            if let Some(s) = &sighting {
                plan.add(
                    camera,
                    s.ordinal,
                    Output {
                        target: Target::Labels,
                        kind: FileKind::Png,
                        path: base.join(&s.image_path),
                    },
                );
            }
            rows.push(LabelRow {
                window: w.clone(),
                camera,
                footprint: f,
                sighting,
            });
        }
    }
    rows.sort_by_key(|r| (r.window.stamp_ns, r.camera));
    progress.planned(Target::Labels, plan.files_of(Target::Labels));
    let written = pass::run(run, &plan, progress)?;
    table::write(table_path, run, &rows, opts).map_err(|e| ConvertError::Data(e.to_string()))?;
    progress.finished(Target::Labels);
    let seen = opts
        .cameras
        .iter()
        .map(|c| {
            (
                c.name().to_string(),
                rows.iter()
                    .filter(|r| r.camera == *c && r.sighting.is_some())
                    .count(),
            )
        })
        .collect();
    let summary = LabelSummary {
        table: table_path.to_path_buf(),
        windows: windows.len(),
        rows: rows.len(),
        seen,
        left_out,
        images: written.get(&Target::Labels).copied().unwrap_or(0),
    };
    Ok((rows, summary))
}
