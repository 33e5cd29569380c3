//! `convert`: a run to KITTI raw, KITTI odometry and nuScenes in one pass over its recordings:
//! plan which message goes to which files, stream the recordings once (in parallel batches:
//! decode, encode, write each file atomically), then write the tables, timestamps, calibration
//! and poses.

mod kitti_out;
mod nuscenes_out;
pub(crate) mod pass;
pub(crate) mod plan;

use crate::assemble::{anchored_sources, sync_options, synchronise_run};
use crate::kitti::KittiMapping;
use crate::output::remove_partials;
use crate::run::{load_calibration, role_frames, Run, RunError};
use std::collections::BTreeMap;
use std::path::PathBuf;

/// The layouts `convert` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Target {
    KittiRaw,
    KittiOdometry,
    Nuscenes,
    /// The images pseudo-labels refer to (`irispath labels`).
    Labels,
    /// RGB-IR pairs (`irispath pairs`).
    Pairs,
}

impl Target {
    /// The command-line name, also the output sub-folder.
    pub fn name(self) -> &'static str {
        match self {
            Target::KittiRaw => "kitti-raw",
            Target::KittiOdometry => "kitti-odometry",
            Target::Nuscenes => "nuscenes",
            Target::Labels => "labels",
            Target::Pairs => "pairs",
        }
    }

    /// Parses a `convert --to` name (the dataset layouts; labels and pairs have their own commands).
    pub fn parse(s: &str) -> Option<Target> {
        [Target::KittiRaw, Target::KittiOdometry, Target::Nuscenes]
            .into_iter()
            .find(|t| t.name() == s)
    }
}

/// Options of a conversion.
#[derive(Clone, Debug)]
pub struct ConvertOptions {
    /// The output root: each target goes to `<out>/<target name>/`.
    pub out: PathBuf,
    pub targets: Vec<Target>,
    pub kitti: KittiMapping,
    /// KITTI raw drive number (`_drive_NNNN_`).
    pub drive: u32,
    /// KITTI odometry sequence number (`sequences/NN`).
    pub sequence: u32,
    /// nuScenes version folder (`v1.0-trainval`).
    pub nuscenes_version: String,
    /// Split the run into scenes of this many seconds (None: one scene per run).
    pub scene_seconds: Option<f64>,
    /// Key frames per second.
    pub keyframe_hz: f64,
}

impl ConvertOptions {
    /// Defaults for `out` and `targets`.
    pub fn new(out: PathBuf, targets: Vec<Target>) -> ConvertOptions {
        ConvertOptions {
            out,
            targets,
            kitti: KittiMapping::default(),
            drive: 1,
            sequence: 0,
            nuscenes_version: "v1.0-trainval".into(),
            scene_seconds: None,
            keyframe_hz: 2.0,
        }
    }
}

/// Progress of each target, in files.
pub trait Progress: Sync {
    /// `total` files of `target` are planned.
    fn planned(&self, target: Target, total: u64);
    /// `n` more files of `target` are written.
    fn advance(&self, target: Target, n: u64);
    /// `target` is complete.
    fn finished(&self, target: Target);
}

/// A progress that reports nothing.
pub struct Silent;

impl Progress for Silent {
    fn planned(&self, _: Target, _: u64) {}
    fn advance(&self, _: Target, _: u64) {}
    fn finished(&self, _: Target) {}
}

/// What was written.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ConvertSummary {
    /// KITTI frames written (raw and odometry share them).
    pub kitti_frames: usize,
    /// Reference frames left out of KITTI, by reason.
    pub kitti_left_out: BTreeMap<String, usize>,
    /// Other odometry sources written as poses/NN_<source>.txt, and those left out (why).
    pub kitti_extra_poses: Vec<String>,
    pub kitti_extra_poses_left_out: Vec<(String, String)>,
    pub nuscenes_scenes: usize,
    pub nuscenes_samples: usize,
    pub nuscenes_sample_data: usize,
    /// Messages not written to nuScenes, by reason (no ego pose, after the last key frame).
    pub nuscenes_left_out: BTreeMap<String, usize>,
    /// Files written, per target.
    pub files: BTreeMap<String, u64>,
    /// Leftovers of a killed run that were removed first.
    pub partials_removed: usize,
}

/// Why a conversion failed.
#[derive(Debug, thiserror::Error)]
pub enum ConvertError {
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    #[error("{0}")]
    Data(String),
}

impl ConvertError {
    /// The decoded definition of `m`'s connection, or why it has none (naming the topic).
    pub(crate) fn schema_of(
        m: &irispath_ingest::Message<'_>,
    ) -> Result<std::sync::Arc<irispath_ingest::msgdef::Schema>, ConvertError> {
        let c = &m.connection;
        c.schema
            .clone()
            .map_err(|e| ConvertError::Data(format!("{}: {e}", c.info.topic)))
    }
}

/// Converts `run` to every target of `opts`.
pub fn convert(
    run: &Run,
    opts: &ConvertOptions,
    progress: &dyn Progress,
) -> Result<ConvertSummary, ConvertError> {
    let mut summary = ConvertSummary {
        partials_removed: remove_partials(&opts.out)?,
        ..Default::default()
    };
    let cal = load_calibration(run).map_err(RunError::from)?;
    let frames = role_frames(run).map_err(RunError::from)?;
    let synced = synchronise_run(run)?;
    let anchored = anchored_sources(run, &cal, &synced)?;
    let ctx = plan::Context {
        run,
        cal: &cal,
        frames: &frames,
        primary: anchored.primary(run)?,
        sources: &anchored.loaded,
        opts,
        sync_tolerance_ns: sync_options(run)?.tolerance_ns,
    };
    let mut plan = plan::Plan::default();
    let kitti = if opts
        .targets
        .iter()
        .any(|t| matches!(t, Target::KittiRaw | Target::KittiOdometry))
    {
        let k = kitti_out::plan(&ctx, &mut plan)?;
        summary.kitti_frames = k.frames.len();
        summary.kitti_left_out = k.left_out.clone();
        Some(k)
    } else {
        None
    };
    let nuscenes = if opts.targets.contains(&Target::Nuscenes) {
        let n = nuscenes_out::plan(&ctx, &mut plan)?;
        summary.nuscenes_scenes = n.tables.scene.len();
        summary.nuscenes_samples = n.tables.sample.len();
        summary.nuscenes_sample_data = n.tables.sample_data.len();
        summary.nuscenes_left_out = n.left_out.clone();
        Some(n)
    } else {
        None
    };
    for t in &opts.targets {
        progress.planned(*t, plan.files_of(*t));
    }
    let written = pass::run(run, &plan, progress)?;
    for (t, n) in written {
        summary.files.insert(t.name().into(), n);
    }
    if let Some(k) = &kitti {
        let (extra, left) = kitti_out::finish(&ctx, k)?;
        summary.kitti_extra_poses = extra;
        summary.kitti_extra_poses_left_out = left;
    }
    if let Some(n) = &nuscenes {
        nuscenes_out::finish(&ctx, n)?;
    }
    for t in &opts.targets {
        progress.finished(*t);
    }
    Ok(summary)
}
