//! A run put together: its frames synchronised on the reference sensor, its odometry sources
//! loaded as vehicle poses and compared with the primary one.

use crate::odometry::{load_source, OdometrySource, SourceComparison, Trajectory};
use crate::run::{default_partners, load_calibration, Run, RunError};
use crate::sync::{collect_streams, synchronise, SyncOptions, Synced};
use irispath_calib::Calibration;
use irispath_ingest::role::SensorRole;

/// The sync options the manifest asks for.
pub fn sync_options(run: &Run) -> Result<SyncOptions, RunError> {
    let s = &run.manifest.sync;
    let reference = SensorRole::parse(&s.reference)
        .ok_or_else(|| RunError::Data(format!("sync.reference: not a role: {}", s.reference)))?;
    let partners = match &s.partners {
        Some(p) => p.iter().filter_map(|r| SensorRole::parse(r)).collect(),
        None => default_partners(run, reference),
    };
    Ok(SyncOptions {
        reference,
        partners,
        tolerance_ns: (s.tolerance_ms * 1e6).round() as i64,
    })
}

/// Frames of the run and the sync report.
pub fn synchronise_run(run: &Run) -> Result<Synced, RunError> {
    let opts = sync_options(run)?;
    let mut roles = vec![opts.reference];
    roles.extend(opts.partners.iter().copied());
    let streams = collect_streams(run, &roles, run.manifest.sync.stamp)?;
    Ok(synchronise(&streams, &opts))
}

/// One source's poses in the run.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SourceSummary {
    pub name: String,
    pub poses: usize,
    pub length_m: f64,
    pub first_ns: Option<i64>,
    pub last_ns: Option<i64>,
}

/// The odometry part of the run report.
#[derive(Clone, Debug, serde::Serialize)]
pub struct OdometryReport {
    pub primary: String,
    pub sources: Vec<SourceSummary>,
    /// Every other source against the primary.
    pub comparisons: Vec<SourceComparison>,
    /// Sources that could not be loaded, and why.
    pub unavailable: Vec<(String, String)>,
}

/// The sources a run can offer: the odometry roles present, GNSS with an IMU, and its files.
pub fn available_sources(run: &Run) -> Vec<OdometrySource> {
    let mut out = Vec::new();
    for (role, src) in [
        (SensorRole::Fastlio2, OdometrySource::Fastlio2),
        (SensorRole::Liosam, OdometrySource::Liosam),
        (SensorRole::Wheel, OdometrySource::Wheel),
    ] {
        if run.roles.contains_key(&role) {
            out.push(src);
        }
    }
    if run.roles.contains_key(&SensorRole::Gnss) && run.roles.contains_key(&SensorRole::Imu) {
        out.push(OdometrySource::Gnss);
    }
    out.extend(
        run.manifest
            .odometry
            .files
            .iter()
            .map(|f| OdometrySource::File(f.name.clone())),
    );
    out
}

/// The run start the world frame is anchored at: the first reference stamp, or the first
/// instant every loaded source has a pose, whichever is later (so every source is anchored at
/// the same instant and their poses share one world frame).
pub fn anchor_ns(synced: &Synced, sources: &[Trajectory]) -> Option<i64> {
    let reference = synced.frames.first().map(|f| f.reference.stamp_ns)?;
    Some(
        sources
            .iter()
            .filter_map(|t| t.stamps.first().copied())
            .fold(reference, i64::max),
    )
}

/// Every source the run offers, loaded (unanchored), and those that could not be, with why.
pub fn load_sources(run: &Run, cal: &Calibration) -> (Vec<Trajectory>, Vec<(String, String)>) {
    let mut loaded = Vec::new();
    let mut unavailable = Vec::new();
    for s in available_sources(run) {
        match load_source(run, cal, &s) {
            Ok(t) => loaded.push(t),
            Err(e) => unavailable.push((s.name(), e.to_string())),
        }
    }
    (loaded, unavailable)
}

/// Anchors every trajectory at `anchor` (each source's vehicle pose there is the identity).
pub fn anchor_all(
    run: &Run,
    sources: Vec<Trajectory>,
    anchor: i64,
) -> Result<Vec<Trajectory>, RunError> {
    let (ext, _) = run.manifest.odometry.bounds_ns();
    sources
        .into_iter()
        .map(|t| {
            t.anchored(anchor, "world", ext, i64::MAX / 4)
                .map_err(|e| RunError::Data(e.to_string()))
        })
        .collect()
}

/// The odometry sources of a run, loaded and anchored at the common run start.
#[derive(Clone, Debug)]
pub struct AnchoredSources {
    /// Every source that could be loaded, anchored.
    pub loaded: Vec<Trajectory>,
    /// Sources that could not be loaded, and why.
    pub unavailable: Vec<(String, String)>,
    /// The run start they are anchored at.
    pub anchor_ns: i64,
}

impl AnchoredSources {
    /// The primary source the manifest names.
    pub fn primary(&self, run: &Run) -> Result<&Trajectory, RunError> {
        let name = &run.manifest.odometry.primary;
        self.loaded.iter().find(|t| &t.name == name).ok_or_else(|| {
            RunError::Data(format!("the primary odometry `{name}` could not be loaded"))
        })
    }
}

/// Loads every source the run offers and anchors them at the common run start.
pub fn anchored_sources(
    run: &Run,
    cal: &Calibration,
    synced: &Synced,
) -> Result<AnchoredSources, RunError> {
    let (loaded, unavailable) = load_sources(run, cal);
    let anchor = anchor_ns(synced, &loaded)
        .ok_or_else(|| RunError::Data("the sync reference has no samples".into()))?;
    Ok(AnchoredSources {
        loaded: anchor_all(run, loaded, anchor)?,
        unavailable,
        anchor_ns: anchor,
    })
}

/// Loads every source, anchors them at the common run start and compares each with the
/// primary; returns the anchored trajectories and the anchor too.
pub fn odometry_report(
    run: &Run,
    cal: &Calibration,
    synced: &Synced,
) -> Result<(OdometryReport, Vec<Trajectory>, i64), RunError> {
    let (ext, gap) = run.manifest.odometry.bounds_ns();
    let primary = run.manifest.odometry.primary.clone();
    let AnchoredSources {
        loaded,
        unavailable,
        anchor_ns: anchor,
    } = anchored_sources(run, cal, synced)?;
    let sources = loaded
        .iter()
        .map(|t| SourceSummary {
            name: t.name.clone(),
            poses: t.len(),
            length_m: t.length_m(),
            first_ns: t.stamps.first().copied(),
            last_ns: t.stamps.last().copied(),
        })
        .collect();
    let comparisons = match loaded.iter().find(|t| t.name == primary) {
        Some(p) => loaded
            .iter()
            .filter(|t| t.name != primary)
            .map(|t| SourceComparison::new(p, t, ext, gap))
            .collect(),
        None => Vec::new(),
    };
    Ok((
        OdometryReport {
            primary,
            sources,
            comparisons,
            unavailable,
        },
        loaded,
        anchor,
    ))
}

/// A stamp and the vehicle pose there, or why there is none.
pub type StampedPose = (i64, Result<nalgebra::Isometry3<f64>, String>);

/// Poses of the vehicle from `source` at every stamp of `role`, in the run's world frame
/// (stamps it cannot cover are returned as errors, in order).
pub fn poses_at(
    run: &Run,
    source: &OdometrySource,
    role: SensorRole,
) -> Result<Vec<StampedPose>, RunError> {
    let cal = load_calibration(run)?;
    let synced = synchronise_run(run)?;
    let (loaded, _) = load_sources(run, &cal);
    let anchor = anchor_ns(&synced, &loaded)
        .ok_or_else(|| RunError::Data("the sync reference has no samples".into()))?;
    let unanchored = match loaded.into_iter().find(|t| t.name == source.name()) {
        Some(t) => t,
        None => load_source(run, &cal, source)?,
    };
    let t = anchor_all(run, vec![unanchored], anchor)?.remove(0);
    let (ext, gap) = run.manifest.odometry.bounds_ns();
    let streams = collect_streams(run, &[role], run.manifest.sync.stamp)?;
    let samples = streams
        .get(&role)
        .map(|s| s.samples.clone())
        .unwrap_or_default();
    Ok(samples
        .into_iter()
        .map(|s| {
            (
                s.stamp_ns,
                t.at(s.stamp_ns, ext, gap).map_err(|e| e.to_string()),
            )
        })
        .collect())
}
