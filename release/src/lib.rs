//! Dataset releases: the runs a `release.toml` names, each built with the existing stages
//! (KITTI raw drives and KITTI odometry sequences numbered in release order, nuScenes, pairs,
//! labels), merged into one BagIt 1.0 bag `DIST/<name>-<version>/` (or one per part of a split
//! release) with a Croissant 1.1 card and a `release.json`, archived as deterministic pax tars
//! (optionally zstd) listed in `DIST/SHA256SUMS`. With the `costmaps` layout, every run's
//! baseline costmaps follow, from a model given or trained on the release's runs.
//!
//! Everything is written under a staging folder in DIST and renamed into place when complete,
//! `SHA256SUMS` last: a killed build never leaves a DIST that looks complete, and a rerun
//! starts from a clean staging folder. The same inputs and options give the same bytes with
//! any number of threads.
//!
//! A release too large for one machine is built as shards ([`plan`], [`build_shard`]: each
//! shard's runs staged into a part, see [`part`]) and merged ([`merge`]) by the same code that
//! finishes a one-machine build, so the merged bags and archives are byte-identical to it.

pub mod archive;
pub mod bagit;
pub mod costmaps;
pub mod croissant;
/// Why a build stopped.
pub mod error;
pub mod hash;
pub mod manifest;
pub mod names;
pub mod part;
pub mod payload;
pub mod plan;
pub mod progress;
mod release_json;
pub mod resolve;
pub mod stage;
pub mod tar;

pub use error::ReleaseError;
pub use manifest::{Compression, Layout, ReleaseManifest, Split};
pub use progress::{BuildProgress, Quiet};

use irispath_converters::{Problem, Run, RunError};
use irispath_ingest::OpenOptions;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Options of a release build.
#[derive(Clone, Debug)]
pub struct BuildOptions {
    /// The release manifest (release.toml).
    pub manifest: PathBuf,
    /// The output folder (DIST): bags, archives and SHA256SUMS go there.
    pub out: PathBuf,
    /// The costmaps' model folder (`--model`): overrides `[costmaps] model`.
    pub model: Option<PathBuf>,
}

impl BuildOptions {
    /// A build of `manifest` into `out` with the model (if any) release.toml names.
    pub fn new(manifest: impl Into<PathBuf>, out: impl Into<PathBuf>) -> BuildOptions {
        BuildOptions {
            manifest: manifest.into(),
            out: out.into(),
            model: None,
        }
    }
}

/// One bag and archive written.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PartSummary {
    pub name: String,
    pub bag: PathBuf,
    pub archive: PathBuf,
    pub archive_sha256: String,
    pub archive_bytes: u64,
    /// Payload files and bytes.
    pub files: usize,
    pub bytes: u64,
}

/// What a build wrote.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BuildSummary {
    pub parts: Vec<PartSummary>,
    pub sha256sums: PathBuf,
    /// Per run (release order): id and counts.
    pub runs: Vec<(String, stage::RunCounts)>,
}

fn refused(path: &Path) -> impl FnOnce(Vec<Problem>) -> ReleaseError + '_ {
    move |problems| ReleaseError::Refused {
        path: path.to_path_buf(),
        problems,
    }
}

/// Opens every run; manifest problems of all runs at once (keyed by the `runs` entry).
fn open_runs(m: &ReleaseManifest, runs: &[resolve::ReleaseRun]) -> Result<Vec<Run>, ReleaseError> {
    let opened: Vec<Result<Run, Box<RunError>>> = runs
        .par_iter()
        .map(|r| Run::open(&r.manifest, &OpenOptions::default()).map_err(Box::new))
        .collect();
    let mut problems = Vec::new();
    let mut out = Vec::new();
    for (r, o) in runs.iter().zip(opened) {
        let o = o.map_err(|e| *e);
        let name = resolve::relative_name(&m.base(), &r.manifest);
        match o {
            Ok(run) => out.push(run),
            Err(RunError::Manifest { problems: p, .. }) => {
                problems.extend(
                    p.into_iter()
                        .map(|p| Problem::new(format!("{} ({name}) {}", r.key, p.key), p.message)),
                );
            }
            Err(e) => {
                return Err(ReleaseError::Run {
                    run: name,
                    source: Box::new(e.into()),
                })
            }
        }
    }
    let mut ids: Vec<(&str, &str)> = Vec::new();
    for (r, run) in runs.iter().zip(&out) {
        if let Some((_, key)) = ids.iter().find(|(id, _)| *id == run.id()) {
            problems.push(Problem::new(
                r.key.as_str(),
                format!(
                    "run ids unique in the release, `{}` is also the id of a run of {key}",
                    run.id()
                ),
            ));
        }
        ids.push((run.id(), r.key.as_str()));
    }
    let run_paths: Vec<String> = out
        .iter()
        .map(|r| format!("data/runs/{}", r.id()))
        .collect();
    problems.extend(names::check_paths(run_paths.iter().map(String::as_str)));
    if problems.is_empty() {
        Ok(out)
    } else {
        problems.sort();
        Err(refused(&m.path)(problems))
    }
}

/// `dir` empty: what an earlier, killed build left there removed first.
fn fresh_dir(dir: &Path) -> Result<(), ReleaseError> {
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(ReleaseError::io(dir))?;
    }
    std::fs::create_dir_all(dir).map_err(ReleaseError::io(dir))
}

/// A fresh staging folder in `out` for the bag named `bag`.
fn fresh_staging(out: &Path, bag: &str) -> Result<PathBuf, ReleaseError> {
    let staging = out.join(format!(".{bag}.building"));
    fresh_dir(&staging)?;
    Ok(staging)
}

/// Stages every run of `release_runs` (opened as `runs`) under `dir/run-NNNN`, in parallel.
fn stage_runs(
    m: &ReleaseManifest,
    release_runs: &[resolve::ReleaseRun],
    runs: &[Run],
    dir: &Path,
    progress: &dyn BuildProgress,
) -> Result<Vec<stage::StagedRun>, ReleaseError> {
    progress.step(&format!("building {} runs", runs.len()));
    let base = m.base();
    release_runs
        .par_iter()
        .zip(runs.par_iter())
        .map(|(r, run)| {
            let dir = part::run_dir_in(dir, r.index);
            stage::stage_run(r, run, &m.layouts, &base, &dir, progress)
        })
        .collect()
}

/// Builds the release `opts.manifest` into `opts.out`.
pub fn build(
    opts: &BuildOptions,
    progress: &dyn BuildProgress,
) -> Result<BuildSummary, ReleaseError> {
    let m = ReleaseManifest::load(&opts.manifest).map_err(refused(&opts.manifest))?;
    let release_runs = resolve::resolve_runs(&m).map_err(refused(&m.path))?;
    let model = costmaps::given_model(&m, opts.model.as_deref());
    let problems = costmaps::problems(&m, model.as_deref(), false);
    if !problems.is_empty() {
        return Err(refused(&m.path)(problems));
    }
    let runs = open_runs(&m, &release_runs)?;
    let staging = fresh_staging(&opts.out, &m.bag_name())?;
    let mut staged = stage_runs(&m, &release_runs, &runs, &staging, progress)?;
    drop(runs);
    costmaps::add_costmaps(&m, &mut staged, model.as_deref(), &staging, progress)?;
    assemble(
        &m,
        &staged,
        &opts.out,
        &staging,
        payload::Placement::Move,
        progress,
    )
}

/// What `build_shard` wrote.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ShardSummary {
    pub part: PathBuf,
    pub shard: usize,
    pub shards: usize,
    /// The runs built (release position and id).
    pub runs: Vec<(usize, String)>,
    /// Bytes of their recordings.
    pub recording_bytes: u64,
}

/// Builds shard `shard` of `shards` of the release `opts.manifest` into the part `opts.out`
/// (written beside it under a temporary name, renamed when complete; an older part there is
/// replaced). Every run's manifest is read (the plan needs their ids and sizes) but only the
/// shard's runs are opened.
pub fn build_shard(
    opts: &BuildOptions,
    shard: usize,
    shards: usize,
    progress: &dyn BuildProgress,
) -> Result<ShardSummary, ReleaseError> {
    let planned = plan::plan(&opts.manifest, shards)?;
    if shard >= shards {
        return Err(refused(&opts.manifest)(vec![Problem::new(
            "--shard",
            format!(
                "a shard index from 0 to {} of {shards}, found {shard}",
                shards - 1
            ),
        )]));
    }
    let m = &planned.manifest;
    let model = costmaps::given_model(m, opts.model.as_deref());
    let problems = costmaps::problems(m, model.as_deref(), true);
    if !problems.is_empty() {
        return Err(refused(&m.path)(problems));
    }
    let release_toml = std::fs::read(&m.path).map_err(ReleaseError::io(&m.path))?;
    let release_runs = plan::shard_runs(&planned, shard);
    let runs = open_runs(m, &release_runs)?;
    let building = part::building_path(&opts.out);
    fresh_dir(&building)?;
    let mut staged = stage_runs(m, &release_runs, &runs, &building.join("runs"), progress)?;
    drop(runs);
    costmaps::add_costmaps(m, &mut staged, model.as_deref(), &building, progress)?;
    let part_runs = staged
        .par_iter()
        .map(part::part_run)
        .collect::<Result<Vec<_>, _>>()?;
    let record = part::PartRecord {
        format: part::FORMAT.into(),
        format_version: part::FORMAT_VERSION,
        tool_version: env!("CARGO_PKG_VERSION").into(),
        release: part::identity(&planned, &release_toml),
        shard,
        shards,
        runs: part_runs,
    };
    part::write_record(&building, &record, &release_toml)?;
    let out = &opts.out;
    if out.exists() {
        let aside = part::building_path(out).with_extension("replaced");
        if aside.exists() {
            std::fs::remove_dir_all(&aside).map_err(ReleaseError::io(&aside))?;
        }
        std::fs::rename(out, &aside).map_err(ReleaseError::io(out))?;
        std::fs::rename(&building, out).map_err(ReleaseError::io(&building))?;
        std::fs::remove_dir_all(&aside).map_err(ReleaseError::io(&aside))?;
    } else {
        std::fs::rename(&building, out).map_err(ReleaseError::io(&building))?;
    }
    let s = &planned.plan.shards[shard];
    Ok(ShardSummary {
        part: out.clone(),
        shard,
        shards,
        runs: s.runs.iter().map(|r| (r.index, r.id.clone())).collect(),
        recording_bytes: s.bytes,
    })
}

/// Merges the parts of a sharded build into `out`: the bags, archives and SHA256SUMS that
/// `build` of the same release writes, byte for byte. Reads only the parts (their files are
/// linked or copied into the bags, never moved: a refused or failed merge leaves them whole).
/// A missing, duplicated or foreign part refuses the merge with every problem at once.
pub fn merge(
    parts: &[PathBuf],
    out: &Path,
    progress: &dyn BuildProgress,
) -> Result<BuildSummary, ReleaseError> {
    let mut problems = Vec::new();
    let mut loaded = Vec::new();
    for p in parts {
        match part::load(p) {
            Ok(l) => loaded.push(l),
            Err(problem) => problems.push(problem),
        }
    }
    if problems.is_empty() {
        problems = part::check_set(&loaded);
    }
    if !problems.is_empty() {
        return Err(ReleaseError::Parts { problems });
    }
    let m = part::manifest(&loaded[0])?;
    let staged = part::staged_runs(&loaded)?;
    let staging = fresh_staging(out, &m.bag_name())?;
    assemble(
        &m,
        &staged,
        out,
        &staging,
        payload::Placement::Keep,
        progress,
    )
}

/// Finishes a build from its staged runs (release order): the payload collected and checked,
/// each part's bag hashed and archived in `staging`, then published into `out`.
fn assemble(
    m: &ReleaseManifest,
    staged: &[stage::StagedRun],
    out: &Path,
    staging: &Path,
    placement: payload::Placement,
    progress: &dyn BuildProgress,
) -> Result<BuildSummary, ReleaseError> {
    let started = std::time::Instant::now();
    let timing = |what: &str| {
        tracing::info!(
            "{what}: done after {:.2} s",
            started.elapsed().as_secs_f64()
        )
    };
    let entries = payload::collect(staged, m)?;
    let mut problems = payload::shared_file_conflicts(&entries, staged)?;
    let names: Vec<String> = entries.iter().map(|e| format!("data/{}", e.rel)).collect();
    problems.extend(names::check_paths(names.iter().map(String::as_str)));
    if !problems.is_empty() {
        problems.sort();
        problems.dedup();
        let _ = std::fs::remove_dir_all(staging);
        return Err(refused(&m.path)(problems));
    }
    let parts = payload::parts(m, staged, &entries);
    let uses = payload::file_uses(&parts, &entries);
    let options_sha256 = release_json::options_sha256(m);
    progress.step("hashing and archiving");
    let built: Vec<(payload::Part, PathBuf, PathBuf, PartSummary)> = parts
        .par_iter()
        .map(|part| {
            build_part(
                m,
                part,
                staged,
                &entries,
                &uses,
                staging,
                &options_sha256,
                placement,
                progress,
            )
            .map(|(bag, archive, s)| (part.clone(), bag, archive, s))
        })
        .collect::<Result<_, _>>()?;
    timing("bags hashed and archived");
    progress.step("publishing");
    publish(out, staging, built, staged)
}

/// Builds one part in the staging folder: its bag and its archive.
#[allow(clippy::too_many_arguments)]
fn build_part(
    m: &ReleaseManifest,
    part: &payload::Part,
    staged: &[stage::StagedRun],
    entries: &[payload::Entry],
    uses: &std::collections::HashMap<PathBuf, usize>,
    staging: &Path,
    options_sha256: &str,
    placement: payload::Placement,
    progress: &dyn BuildProgress,
) -> Result<(PathBuf, PathBuf, PartSummary), ReleaseError> {
    let bag_dir = staging.join("bags").join(&part.name);
    std::fs::create_dir_all(&bag_dir).map_err(ReleaseError::io(&bag_dir))?;
    let t0 = std::time::Instant::now();
    let files = payload::materialize(part, entries, uses, &bag_dir, placement)?;
    progress.planned(2 * files.len() as u64);
    let t1 = std::time::Instant::now();
    let hashed = bagit::hash_payload(&files, progress)?;
    let t2 = std::time::Instant::now();
    let part_runs: Vec<&stage::StagedRun> = staged
        .iter()
        .filter(|s| part.runs.contains(&s.run.index))
        .collect();
    let release_json = release_json::release_json(m, part, &part_runs, options_sha256)?;
    let run_meta: Vec<serde_json::Value> = part_runs
        .iter()
        .map(|s| {
            let mut v = s.metadata.clone();
            v["run_id"] = serde_json::json!(s.id);
            v
        })
        .collect();
    let card = croissant::croissant(
        m,
        &part.name,
        &part.layouts,
        &hashed,
        &hash::sha256_hex(&release_json),
        &run_meta,
    );
    let mut card_bytes = serde_json::to_vec_pretty(&card).map_err(|e| ReleaseError::Data {
        path: bag_dir.join("croissant.json"),
        message: e.to_string(),
    })?;
    card_bytes.push(b'\n');
    let info = bagit::BagInfo {
        source_organization: m.creators.iter().find_map(|c| c.affiliation.clone()),
        external_description: m.description.clone(),
        bagging_date: m.date_published.to_string(),
        external_identifier: part.name.clone(),
        software_agent: format!("irispath {}", env!("CARGO_PKG_VERSION")),
        group: (part.count > 1 || m.split != Split::None)
            .then(|| (m.bag_name(), part.index, part.count)),
    };
    let tags = bagit::write_tag_files(
        &bag_dir,
        &hashed,
        &info,
        &[
            ("croissant.json", card_bytes),
            ("release.json", release_json),
        ],
    )?;
    let mut names: Vec<String> = tags.iter().map(|(n, _)| n.clone()).collect();
    names.extend(hashed.iter().map(|h| h.name.clone()));
    let archive_name = archive::archive_name(&part.name, m.compression);
    let archives = staging.join("archives");
    std::fs::create_dir_all(&archives).map_err(ReleaseError::io(&archives))?;
    let archive_path = archives.join(&archive_name);
    let mtime = u64::try_from(m.date_published.unix_seconds()).unwrap_or(0);
    let t3 = std::time::Instant::now();
    let (archive_bytes, archive_sha256) = archive::write_archive(
        &part.name,
        &bag_dir,
        &names,
        &archive_path,
        m.compression,
        mtime,
        progress,
    )?;
    let s = |a: std::time::Instant, b: std::time::Instant| (b - a).as_secs_f64();
    tracing::info!(
        "{}: payload placed in {:.2} s, hashed in {:.2} s, card and tag files in {:.2} s, archived (and hashed) in {:.2} s",
        part.name,
        s(t0, t1),
        s(t1, t2),
        s(t2, t3),
        t3.elapsed().as_secs_f64()
    );
    let summary = PartSummary {
        name: part.name.clone(),
        bag: PathBuf::new(),
        archive: PathBuf::from(&archive_name),
        archive_sha256,
        archive_bytes,
        files: hashed.len(),
        bytes: hashed.iter().map(|h| h.digests.bytes).sum(),
    };
    Ok((bag_dir, archive_path, summary))
}

/// Moves the finished bags and archives into DIST (an older build's are replaced), then writes
/// SHA256SUMS: the last step, so a DIST without it is one whose build did not finish.
fn publish(
    out: &Path,
    staging: &Path,
    built: Vec<(payload::Part, PathBuf, PathBuf, PartSummary)>,
    staged: &[stage::StagedRun],
) -> Result<BuildSummary, ReleaseError> {
    let sums_path = out.join("SHA256SUMS");
    if sums_path.exists() {
        std::fs::remove_file(&sums_path).map_err(ReleaseError::io(&sums_path))?;
    }
    let old = staging.join("replaced");
    std::fs::create_dir_all(&old).map_err(ReleaseError::io(&old))?;
    let mut parts = Vec::new();
    let mut sums = Vec::new();
    for (part, bag_dir, archive_path, mut summary) in built {
        let dest = out.join(&part.name);
        if dest.exists() {
            let aside = old.join(&part.name);
            std::fs::rename(&dest, &aside).map_err(ReleaseError::io(&dest))?;
        }
        std::fs::rename(&bag_dir, &dest).map_err(ReleaseError::io(&bag_dir))?;
        let archive_dest = out.join(&summary.archive);
        std::fs::rename(&archive_path, &archive_dest).map_err(ReleaseError::io(&archive_path))?;
        sums.push((
            summary.archive.display().to_string(),
            summary.archive_sha256.clone(),
        ));
        summary.bag = dest;
        summary.archive = archive_dest;
        parts.push(summary);
    }
    let tmp = staging.join("SHA256SUMS");
    std::fs::write(&tmp, archive::sha256sums(&sums)).map_err(ReleaseError::io(&tmp))?;
    std::fs::rename(&tmp, &sums_path).map_err(ReleaseError::io(&sums_path))?;
    std::fs::remove_dir_all(staging).map_err(ReleaseError::io(staging))?;
    Ok(BuildSummary {
        parts,
        sha256sums: sums_path,
        runs: staged
            .iter()
            .map(|s| (s.id.clone(), s.counts.clone()))
            .collect(),
    })
}
