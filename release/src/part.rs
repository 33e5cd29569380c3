//! A part of a sharded release: what `release build --shard K/N` writes and `release merge`
//! reads. A part holds everything the merge needs and nothing of the recordings:
//!
//! ```text
//! PART/part.json              this record (format, tool, release identity, shard, runs, files)
//! PART/release.toml           the release manifest, byte for byte
//! PART/runs/run-NNNN/         each run as its stages wrote it (convert/, pairs/, labels/)
//! PART/runs/run-NNNN/run.json the run's metadata and reports
//! ```
//!
//! `part.json` is written last and the folder renamed into place when complete, so a folder
//! holding a `part.json` is a whole part. The merge checks every part against the others (one
//! release, one shard count, each shard once, every run once, every file present with its size)
//! and refuses with every problem at once.

use crate::error::ReleaseError;
use crate::hash::sha256_hex;
use crate::manifest::ReleaseManifest;
use crate::plan::{PlannedRelease, PlannedRun};
use crate::resolve::ReleaseRun;
use crate::stage::{RecordingDigest, RunCounts, StagedRun};
use irispath_converters::Problem;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// `format` of part.json.
pub const FORMAT: &str = "irispath-release-part";
/// `format_version` of part.json.
pub const FORMAT_VERSION: u32 = 1;
/// The record of a part.
pub const RECORD: &str = "part.json";
/// The copy of the release manifest in a part.
pub const MANIFEST: &str = "release.toml";
/// A run's metadata and reports in its folder.
pub const RUN_JSON: &str = "run.json";
/// The largest part.json read (a part of 100 000 runs with their file lists stays far below).
const MAX_RECORD_BYTES: u64 = 1 << 30;

/// Which release a part belongs to.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ReleaseIdentity {
    /// `<name>-<version>`.
    pub bag: String,
    /// SHA-256 of release.toml's bytes.
    pub release_toml_sha256: String,
    /// The options hash of release.json.
    pub options_sha256: String,
    /// Every run of the release, in release order, with its recordings' size.
    pub runs: Vec<PlannedRun>,
    /// SHA-256 of the above (the release's identity, compared between parts).
    pub sha256: String,
}

impl ReleaseIdentity {
    pub fn new(
        bag: String,
        release_toml: &[u8],
        options_sha256: String,
        runs: Vec<PlannedRun>,
    ) -> ReleaseIdentity {
        let release_toml_sha256 = sha256_hex(release_toml);
        let doc = serde_json::json!({
            "bag": bag,
            "release_toml_sha256": release_toml_sha256,
            "options_sha256": options_sha256,
            "runs": runs,
        });
        ReleaseIdentity {
            sha256: sha256_hex(doc.to_string().as_bytes()),
            bag,
            release_toml_sha256,
            options_sha256,
            runs,
        }
    }
}

/// One file a run wrote, relative to its folder.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct PartFile {
    pub path: String,
    pub bytes: u64,
}

/// One run of a part.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PartRun {
    pub index: usize,
    /// The `runs` entry it came from.
    pub key: String,
    /// The run.toml relative to release.toml.
    pub manifest: String,
    pub id: String,
    pub date: String,
    pub metadata: Value,
    pub counts: RunCounts,
    pub recordings: Vec<RecordingDigest>,
    /// Every file of its folder (run.json included), sorted.
    pub files: Vec<PartFile>,
}

/// part.json.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PartRecord {
    pub format: String,
    pub format_version: u32,
    /// The irispath version that built it (a merge needs one version throughout).
    pub tool_version: String,
    pub release: ReleaseIdentity,
    /// 0-based shard index K and count N.
    pub shard: usize,
    pub shards: usize,
    pub runs: Vec<PartRun>,
}

/// The folder of a run in a part.
pub fn run_dir(part: &Path, index: usize) -> PathBuf {
    run_dir_in(&part.join("runs"), index)
}

/// The folder of a run under a staging folder (`run-NNNN`, its release position).
pub fn run_dir_in(dir: &Path, index: usize) -> PathBuf {
    dir.join(format!("run-{index:04}"))
}

/// Where a part is written while it is built: `.NAME.building` beside it, renamed into place
/// when complete.
pub fn building_path(part: &Path) -> PathBuf {
    let name = part
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "part".into());
    part.with_file_name(format!(".{name}.building"))
}

/// The release identity of a plan.
pub fn identity(p: &PlannedRelease, release_toml: &[u8]) -> ReleaseIdentity {
    ReleaseIdentity::new(
        p.manifest.bag_name(),
        release_toml,
        crate::release_json::options_sha256(&p.manifest),
        p.planned.clone(),
    )
}

fn files_of(dir: &Path) -> Result<Vec<PartFile>, ReleaseError> {
    fn walk(dir: &Path, prefix: &str, out: &mut Vec<PartFile>) -> Result<(), ReleaseError> {
        for e in std::fs::read_dir(dir).map_err(ReleaseError::io(dir))? {
            let e = e.map_err(ReleaseError::io(dir))?;
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            let rel = if prefix.is_empty() {
                name
            } else {
                format!("{prefix}/{name}")
            };
            let meta = e.metadata().map_err(ReleaseError::io(&p))?;
            if meta.is_dir() {
                walk(&p, &rel, out)?;
            } else {
                out.push(PartFile {
                    path: rel,
                    bytes: meta.len(),
                });
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, "", &mut out)?;
    out.sort_by(|a, b| a.path.cmp(&b.path));
    Ok(out)
}

/// Writes run.json beside a staged run and describes it for part.json.
pub fn part_run(s: &StagedRun) -> Result<PartRun, ReleaseError> {
    let path = s.dir.join(RUN_JSON);
    std::fs::write(&path, &s.run_json).map_err(ReleaseError::io(&path))?;
    Ok(PartRun {
        index: s.run.index,
        key: s.run.key.clone(),
        manifest: s.manifest_name.clone(),
        id: s.id.clone(),
        date: s.date.clone(),
        metadata: s.metadata.clone(),
        counts: s.counts.clone(),
        recordings: s.recordings.clone(),
        files: files_of(&s.dir)?,
    })
}

/// Writes release.toml and, last, part.json into the part's folder.
pub fn write_record(
    dir: &Path,
    record: &PartRecord,
    release_toml: &[u8],
) -> Result<(), ReleaseError> {
    let m = dir.join(MANIFEST);
    std::fs::write(&m, release_toml).map_err(ReleaseError::io(&m))?;
    let mut bytes = serde_json::to_vec_pretty(record).map_err(|e| ReleaseError::Data {
        path: dir.join(RECORD),
        message: e.to_string(),
    })?;
    bytes.push(b'\n');
    let p = dir.join(RECORD);
    std::fs::write(&p, bytes).map_err(ReleaseError::io(&p))
}

/// A part read back for the merge.
pub struct LoadedPart {
    pub path: PathBuf,
    pub record: PartRecord,
}

/// Reads one part's record; what makes it no part is a problem keyed by its path.
pub fn load(path: &Path) -> Result<LoadedPart, Problem> {
    let key = path.display().to_string();
    let record_path = path.join(RECORD);
    if !path.is_dir() {
        return Err(Problem::new(
            key,
            "a part folder written by `release build --shard` (not found)",
        ));
    }
    let meta = std::fs::metadata(&record_path).map_err(|_| {
        Problem::new(
            key.as_str(),
            format!("a complete part: it has no {RECORD} (a shard whose build did not finish?)"),
        )
    })?;
    if meta.len() > MAX_RECORD_BYTES {
        return Err(Problem::new(
            key.as_str(),
            format!(
                "a {RECORD} of at most {MAX_RECORD_BYTES} bytes, found {}",
                meta.len()
            ),
        ));
    }
    let bytes = std::fs::read(&record_path)
        .map_err(|e| Problem::new(key.as_str(), format!("a readable {RECORD} ({e})")))?;
    let v: Value = serde_json::from_slice(&bytes)
        .map_err(|e| Problem::new(key.as_str(), format!("{RECORD} as JSON ({e})")))?;
    let format = v.get("format").and_then(Value::as_str).unwrap_or("");
    if format != FORMAT {
        return Err(Problem::new(
            key.as_str(),
            format!("{RECORD} of format `{FORMAT}`, found `{format}`"),
        ));
    }
    let version = v.get("format_version").and_then(Value::as_u64).unwrap_or(0);
    if version != u64::from(FORMAT_VERSION) {
        return Err(Problem::new(
            key.as_str(),
            format!("{RECORD} format version {FORMAT_VERSION}, found {version}"),
        ));
    }
    let record: PartRecord = serde_json::from_value(v)
        .map_err(|e| Problem::new(key.as_str(), format!("a {RECORD} of this format ({e})")))?;
    if let Some(why) = record_problem(&record) {
        return Err(Problem::new(
            key.as_str(),
            format!("a consistent {RECORD}: {why}"),
        ));
    }
    Ok(LoadedPart {
        path: path.to_path_buf(),
        record,
    })
}

/// A run id as run.toml allows it (`^[A-Za-z0-9][A-Za-z0-9_.-]{0,63}$`): ids name output paths.
fn valid_run_id(id: &str) -> bool {
    let mut chars = id.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphanumeric())
        && id.len() <= 64
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '-'))
}

/// What makes a parsed part.json unusable before it is compared with the others (part.json is
/// user data: the shard count sizes allocations, run ids name paths).
fn record_problem(r: &PartRecord) -> Option<String> {
    let max = crate::plan::MAX_SHARDS;
    if r.shards == 0 || r.shards > max || r.shard >= r.shards {
        return Some(format!(
            "shard K of N with 0 <= K < N <= {max}, found {}/{}",
            r.shard, r.shards
        ));
    }
    if let Some((i, run)) = r
        .release
        .runs
        .iter()
        .enumerate()
        .find(|(i, run)| run.index != *i)
    {
        return Some(format!(
            "the release's runs numbered 0, 1, ... in order, found {} at position {i}",
            run.index
        ));
    }
    let ids = r.release.runs.iter().map(|x| x.id.as_str());
    let ids = ids.chain(r.runs.iter().map(|x| x.id.as_str()));
    if let Some(bad) = ids.into_iter().find(|id| !valid_run_id(id)) {
        return Some(format!("run ids as run.toml allows them, found `{bad}`"));
    }
    None
}

/// Every problem of a set of parts at once: not one release, not one tool version, not one
/// shard count, a shard twice or missing, a run in the wrong part, a file missing or resized,
/// release.toml changed.
pub fn check_set(parts: &[LoadedPart]) -> Vec<Problem> {
    let mut problems = Vec::new();
    let Some(first) = parts.first() else {
        return vec![Problem::new("(parts)", "at least one part to merge")];
    };
    let key = |p: &LoadedPart| p.path.display().to_string();
    let r0 = &first.record;
    let mut consistent = true;
    for p in &parts[1..] {
        let r = &p.record;
        if r.release.sha256 != r0.release.sha256 {
            consistent = false;
            let what = if r.release.bag != r0.release.bag {
                format!("`{}`", r.release.bag)
            } else {
                format!(
                    "`{}` with other inputs or options (release {})",
                    r.release.bag,
                    short(&r.release.sha256)
                )
            };
            problems.push(Problem::new(
                key(p),
                format!(
                    "a part of the same release as {} (`{}`, release {}), found one of {what}",
                    key(first),
                    r0.release.bag,
                    short(&r0.release.sha256)
                ),
            ));
        } else if r.shards != r0.shards {
            consistent = false;
            problems.push(Problem::new(
                key(p),
                format!(
                    "a part of a plan of {} shards like {}, found shard {}/{}",
                    r0.shards,
                    key(first),
                    r.shard,
                    r.shards
                ),
            ));
        }
        if r.tool_version != r0.tool_version {
            problems.push(Problem::new(
                key(p),
                format!(
                    "a part built by irispath {} like {}, found irispath {}",
                    r0.tool_version,
                    key(first),
                    r.tool_version
                ),
            ));
        }
    }
    if !consistent {
        return problems;
    }
    let n = r0.shards;
    let mut by_shard: Vec<Option<&LoadedPart>> = vec![None; n];
    for p in parts {
        match by_shard.get_mut(p.record.shard) {
            None => problems.push(Problem::new(
                key(p),
                format!("a shard index below {n}, found {}", p.record.shard),
            )),
            Some(Some(other)) => problems.push(Problem::new(
                key(p),
                if same_folder(&other.path, &p.path) {
                    format!("each part once, given twice (shard {}/{n})", p.record.shard)
                } else {
                    format!(
                        "each shard once: shard {}/{n} is also {}",
                        p.record.shard,
                        key(other)
                    )
                },
            )),
            Some(slot) => *slot = Some(p),
        }
    }
    let plan = crate::plan::assign(&r0.release.runs, n);
    for (k, slot) in by_shard.iter().enumerate() {
        let expected: Vec<usize> = plan.shards[k].runs.iter().map(|r| r.index).collect();
        match slot {
            None => {
                let ids: Vec<&str> = plan.shards[k].runs.iter().map(|r| r.id.as_str()).collect();
                problems.push(Problem::new(
                    format!("shard {k}/{n}"),
                    format!(
                        "every shard of the release, shard {k}/{n} is not given (its runs: {})",
                        if ids.is_empty() {
                            "none".to_string()
                        } else {
                            ids.join(", ")
                        }
                    ),
                ));
            }
            Some(p) => {
                let got: Vec<usize> = p.record.runs.iter().map(|r| r.index).collect();
                if got != expected {
                    problems.push(Problem::new(
                        key(p),
                        format!(
                            "the runs the plan gives shard {k}/{n} (release positions {expected:?}), found {got:?}"
                        ),
                    ));
                }
                problems.extend(check_contents(p));
            }
        }
    }
    problems
}

/// The first 12 characters of a release identity (part.json is user data: no byte slicing).
fn short(sha256: &str) -> String {
    sha256.chars().take(12).collect()
}

fn same_folder(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// A part's own files: release.toml unchanged, each run's folder holding what part.json lists.
fn check_contents(p: &LoadedPart) -> Vec<Problem> {
    let mut problems = Vec::new();
    let toml = p.path.join(MANIFEST);
    match std::fs::read(&toml) {
        Err(e) => problems.push(Problem::new(
            toml.display().to_string(),
            format!("the release manifest of the part ({e})"),
        )),
        Ok(b) if sha256_hex(&b) != p.record.release.release_toml_sha256 => {
            problems.push(Problem::new(
                toml.display().to_string(),
                "the release manifest the part was built from (its SHA-256 differs from part.json)",
            ))
        }
        Ok(_) => {}
    }
    for r in &p.record.runs {
        let dir = run_dir(&p.path, r.index);
        for f in &r.files {
            let path = dir.join(&f.path);
            match std::fs::metadata(&path) {
                Err(_) => problems.push(Problem::new(
                    path.display().to_string(),
                    format!("a file of run `{}` listed in part.json (missing)", r.id),
                )),
                Ok(m) if m.len() != f.bytes => problems.push(Problem::new(
                    path.display().to_string(),
                    format!(
                        "{} bytes as part.json lists for run `{}`, found {}",
                        f.bytes,
                        r.id,
                        m.len()
                    ),
                )),
                Ok(_) => {}
            }
        }
    }
    problems
}

/// The release manifest of a checked set of parts.
pub fn manifest(p: &LoadedPart) -> Result<ReleaseManifest, ReleaseError> {
    let path = p.path.join(MANIFEST);
    ReleaseManifest::load(&path).map_err(|problems| ReleaseError::Refused { path, problems })
}

/// The staged runs of a checked set of parts, in release order.
pub fn staged_runs(parts: &[LoadedPart]) -> Result<Vec<StagedRun>, ReleaseError> {
    let mut out = Vec::new();
    for p in parts {
        for r in &p.record.runs {
            let dir = run_dir(&p.path, r.index);
            let rj = dir.join(RUN_JSON);
            let run_json = std::fs::read(&rj).map_err(ReleaseError::io(&rj))?;
            out.push(StagedRun {
                run: ReleaseRun {
                    index: r.index,
                    manifest: PathBuf::from(&r.manifest),
                    key: r.key.clone(),
                },
                manifest_name: r.manifest.clone(),
                id: r.id.clone(),
                dir,
                date: r.date.clone(),
                metadata: r.metadata.clone(),
                counts: r.counts.clone(),
                run_json,
                recordings: r.recordings.clone(),
            });
        }
    }
    out.sort_by_key(|s| s.run.index);
    Ok(out)
}
