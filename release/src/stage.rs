//! Building one run of a release into its own staging folder with the existing stages:
//! `convert` (KITTI raw with the run's drive number, KITTI odometry with its sequence number,
//! nuScenes), `pairs`, `labels`, the run's `run.json` and the digests of its recordings; the
//! stages of a run run in parallel with each other (and with the other runs). The costmaps,
//! which may need a model trained on every run, come after (see [`crate::costmaps`]).

use crate::error::ReleaseError;
use crate::hash::digest_file;
use crate::manifest::Layout;
use crate::progress::{BuildProgress, Files};
use crate::resolve::{relative_name, ReleaseRun};
use irispath_converters::assemble::{odometry_report, synchronise_run};
use irispath_converters::convert::{convert, ConvertError, ConvertOptions, ConvertSummary, Target};
use irispath_converters::labels::{write_labels, LabelOptions, LabelSummary};
use irispath_converters::pairs::{
    write_pairs, PairsOptions, PairsSummary, WarpModel, HIGH_PERCENTILE, LOW_PERCENTILE,
};
use irispath_converters::run::load_calibration;
use irispath_converters::{Run, RunError};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Where each stage of a run writes, under its staging folder.
pub const CONVERT_DIR: &str = "convert";
pub const PAIRS_DIR: &str = "pairs";
pub const LABELS_DIR: &str = "labels";
/// The labels table in the staging folder (its images go beside it).
pub const LABELS_TABLE: &str = "labels/part-0.parquet";

/// One input recording file: its name relative to release.toml, size and SHA-256.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordingDigest {
    pub path: String,
    pub bytes: u64,
    pub sha256: String,
}

/// What each stage of a run wrote.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct RunCounts {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub convert: Option<ConvertSummary>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pairs: Option<PairsCounts>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub labels: Option<LabelCounts>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub costmaps: Option<crate::costmaps::CostmapCounts>,
}

/// The counts of `pairs` (its summary without the machine's paths).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PairsCounts {
    pub pairs: usize,
    pub left_out: usize,
    pub mean_coverage: f64,
}

/// The counts of `labels` (its summary without the machine's paths).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LabelCounts {
    pub windows: usize,
    pub rows: usize,
    pub seen: Vec<(String, usize)>,
    pub left_out: Vec<(String, usize)>,
    pub images: u64,
}

impl From<PairsSummary> for PairsCounts {
    fn from(s: PairsSummary) -> Self {
        PairsCounts {
            pairs: s.pairs,
            left_out: s.left_out,
            mean_coverage: s.mean_coverage,
        }
    }
}

impl From<LabelSummary> for LabelCounts {
    fn from(s: LabelSummary) -> Self {
        LabelCounts {
            windows: s.windows,
            rows: s.rows,
            seen: s.seen,
            left_out: s.left_out,
            images: s.images,
        }
    }
}

/// A run built into its staging folder.
#[derive(Clone, Debug)]
pub struct StagedRun {
    pub run: ReleaseRun,
    /// The run.toml relative to release.toml (`/`-separated): how release.json names it.
    pub manifest_name: String,
    pub id: String,
    /// The staging folder (CONVERT_DIR, PAIRS_DIR, LABELS_DIR under it).
    pub dir: PathBuf,
    /// The KITTI date folder name (`YYYY_MM_DD` of the local start).
    pub date: String,
    /// The run's metadata (as in run.toml, typed).
    pub metadata: Value,
    pub counts: RunCounts,
    /// `data/runs/<id>/run.json`.
    pub run_json: Vec<u8>,
    pub recordings: Vec<RecordingDigest>,
}

/// The options of each stage a release runs (recorded in release.json's options hash).
pub fn stage_options() -> Value {
    json!({
        "convert": {"kitti_mapping": "default", "nuscenes_version": "v1.0-trainval", "keyframe_hz": 2.0, "scene_seconds": null},
        "pairs": {"warp": "ground_plane (the run's [ground] z_m)", "ir8_low_percentile": LOW_PERCENTILE, "ir8_high_percentile": HIGH_PERCENTILE},
        "labels": "defaults (the run's [ground] z_m)",
        "costmaps": "irispath costmap with [costmaps] stride and the model [costmaps] model or --model names (its SHA-256 in each run's counts), or one trained on the release's pairs and labels with [costmaps]'s options (training.json in data/costmaps/model/)",
    })
}

fn run_error(run: &Run) -> impl Fn(ConvertError) -> ReleaseError + '_ {
    move |source| ReleaseError::Run {
        run: run.id().to_string(),
        source: Box::new(source),
    }
}

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) -> Result<(), ReleaseError> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .map_err(ReleaseError::io(dir))?
        .collect::<Result<_, _>>()
        .map_err(ReleaseError::io(dir))?;
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let p = e.path();
        if p.is_dir() {
            files_under(&p, out)?;
        } else {
            out.push(p);
        }
    }
    Ok(())
}

/// Size and SHA-256 of every file of the run's recordings (a ROS2 bag folder: each file in it).
fn recording_digests(run: &Run, base: &Path) -> Result<Vec<RecordingDigest>, ReleaseError> {
    let mut files = Vec::new();
    for r in &run.manifest.recordings {
        if r.is_dir() {
            files_under(r, &mut files)?;
        } else {
            files.push(r.clone());
        }
    }
    use rayon::prelude::*;
    files
        .par_iter()
        .map(|p| {
            let d = digest_file(p, false)?;
            Ok(RecordingDigest {
                path: relative_name(base, p),
                bytes: d.bytes,
                sha256: d.sha256,
            })
        })
        .collect()
}

/// The run's `run.json`: metadata, calibration, sync and odometry reports.
fn run_json(run: &Run, r: &ReleaseRun, base: &Path) -> Result<Vec<u8>, ReleaseError> {
    let err = |e: RunError| ReleaseError::Run {
        run: run.id().to_string(),
        source: Box::new(ConvertError::Run(e)),
    };
    let mut cal = load_calibration(run).map_err(|e| err(e.into()))?;
    let section = &run.manifest.calibration;
    // The calibration's source as run.toml names it, not the machine's absolute path.
    cal.source = match &section.path {
        Some(p) => format!("{:?}: {p}", section.source).to_lowercase(),
        None => "recording".into(),
    };
    let synced = synchronise_run(run).map_err(err)?;
    let (odometry, _, _) = odometry_report(run, &cal, &synced).map_err(err)?;
    let doc = json!({
        "run_id": run.id(),
        "manifest": relative_name(base, &run.manifest.path),
        "release_index": r.index,
        "kitti_drive": r.drive(),
        "kitti_sequence": r.sequence(),
        "metadata": run.manifest.metadata.to_json(),
        "roles": run.roles.iter().map(|(k, v)| (k.name().to_string(), v.topic.clone())).collect::<std::collections::BTreeMap<_, _>>(),
        "calibration": cal,
        "sync": synced.report,
        "odometry": odometry,
    });
    let mut text = serde_json::to_vec_pretty(&doc).map_err(|e| ReleaseError::Data {
        path: PathBuf::from(format!("data/runs/{}/run.json", run.id())),
        message: e.to_string(),
    })?;
    text.push(b'\n');
    Ok(text)
}

/// Builds `run` (release position `r`) into `dir`: every stage its layouts need, in parallel.
pub fn stage_run(
    r: &ReleaseRun,
    run: &Run,
    layouts: &[Layout],
    base: &Path,
    dir: &Path,
    progress: &dyn BuildProgress,
) -> Result<StagedRun, ReleaseError> {
    let files = Files(progress);
    let targets: Vec<Target> = [
        (Layout::KittiRaw, Target::KittiRaw),
        (Layout::KittiOdometry, Target::KittiOdometry),
        (Layout::Nuscenes, Target::Nuscenes),
    ]
    .into_iter()
    .filter(|(l, _)| layouts.contains(l))
    .map(|(_, t)| t)
    .collect();
    let do_convert = || -> Result<Option<ConvertSummary>, ReleaseError> {
        if targets.is_empty() {
            return Ok(None);
        }
        let mut o = ConvertOptions::new(dir.join(CONVERT_DIR), targets.clone());
        o.drive = r.drive();
        o.sequence = r.sequence();
        convert(run, &o, &files).map(Some).map_err(run_error(run))
    };
    let do_pairs = || -> Result<Option<PairsCounts>, ReleaseError> {
        if !layouts.contains(&Layout::Pairs) {
            return Ok(None);
        }
        let o = PairsOptions {
            out: dir.join(PAIRS_DIR),
            warp: WarpModel::Ground {
                z_m: run.manifest.ground_z_m,
            },
            ir8_low_percentile: LOW_PERCENTILE,
            ir8_high_percentile: HIGH_PERCENTILE,
        };
        write_pairs(run, &o, &files)
            .map(|(_, s)| Some(s.into()))
            .map_err(run_error(run))
    };
    let do_labels = || -> Result<Option<LabelCounts>, ReleaseError> {
        if !layouts.contains(&Layout::Labels) {
            return Ok(None);
        }
        let o = LabelOptions {
            ground_z_m: run.manifest.ground_z_m,
            ..LabelOptions::default()
        };
        write_labels(run, &dir.join(LABELS_TABLE), &o, &files)
            .map(|(_, s)| Some(s.into()))
            .map_err(run_error(run))
    };
    let ((c, p), (l, (j, d))) = rayon::join(
        || rayon::join(do_convert, do_pairs),
        || {
            rayon::join(do_labels, || {
                rayon::join(|| run_json(run, r, base), || recording_digests(run, base))
            })
        },
    );
    let counts = RunCounts {
        convert: c?,
        pairs: p?,
        labels: l?,
        costmaps: None,
    };
    Ok(StagedRun {
        run: r.clone(),
        manifest_name: relative_name(base, &r.manifest),
        id: run.id().to_string(),
        dir: dir.to_path_buf(),
        date: run
            .manifest
            .metadata
            .start_local
            .format("%Y_%m_%d")
            .to_string(),
        metadata: run.manifest.metadata.to_json(),
        counts,
        run_json: j?,
        recordings: d?,
    })
}
