//! `validate release`: a dataset release (a BagIt bag folder, its `.tar` or `.tar.zst`, or the
//! parts of a split release) checked against BagIt 1.0 (RFC 8493), its Croissant 1.1 card and
//! the layouts inside, written from those specs and sharing nothing with the release builder.
//!
//! Archives are read as one stream and never unpacked ([`tar_stream`]): every entry is checked
//! as it passes (names, types, duplicates, case twins, header consistency), payload bytes are
//! hashed as they stream, each layout is checked as soon as the stream leaves its folder (then
//! what was kept of it is dropped), and the tables beside the layouts are kept as summaries:
//! memory follows the largest layout's small files and the largest table, not the archive.

mod archive;
mod bagit;
mod costmaps;
mod croissant;
mod digest;
mod folder;
mod hashing;
mod junit;
mod layouts;
mod names;
mod report;
mod split;
mod tables;
pub mod tar_stream;

use std::path::{Path, PathBuf};

use crate::tree::Tree;

pub use digest::Sha2Pair;
pub use hashing::{hash_reader, Digests};
pub use junit::to_junit;
pub use report::{check, PartReport, ReleaseProblem, ReleaseReport};

/// The largest tag file read (manifests of very large bags included).
pub(crate) const MAX_TAG_FILE_BYTES: u64 = 1 << 30;
/// Decompressed bytes allowed before bag-info.txt (and its Payload-Oxum) has been read.
pub const DEFAULT_MAX_BYTES_BEFORE_BAG_INFO: u64 = 256 << 20;
/// The largest zstd window accepted: 2^27 = 128 MiB (zstd's own default limit).
pub const DEFAULT_ZSTD_WINDOW_LOG_MAX: u32 = 27;

/// How to validate.
#[derive(Clone, Debug)]
pub struct ReleaseOptions {
    /// Completeness and sizes only: no checksums, no Croissant hashes or columns, no layouts.
    pub fast: bool,
    /// Decompressed bytes allowed before bag-info.txt is read.
    pub max_bytes_before_bag_info: u64,
    /// The largest zstd window, as a power of two.
    pub zstd_window_log_max: u32,
    /// One part of a split release validated on purpose without the others: the parts not
    /// given are a note, not a problem.
    pub part_only: bool,
}

impl Default for ReleaseOptions {
    fn default() -> Self {
        ReleaseOptions {
            fast: false,
            max_bytes_before_bag_info: DEFAULT_MAX_BYTES_BEFORE_BAG_INFO,
            zstd_window_log_max: DEFAULT_ZSTD_WINDOW_LOG_MAX,
            part_only: false,
        }
    }
}

/// Why validation could not run at all (exit code 1), as opposed to problems found (4).
#[derive(Debug, thiserror::Error)]
pub enum ReleaseError {
    /// Nothing at the path.
    #[error("{path}: no such file or folder")]
    Missing {
        /// The path given.
        path: String,
    },
    /// Neither a folder nor a regular file.
    #[error("{path}: neither a bag folder nor an archive file")]
    NotABag {
        /// The path given.
        path: String,
    },
    /// The file could not be opened or its first bytes read.
    #[error("{path}: {source}")]
    Open {
        /// The path given.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// No path given.
    #[error("no release path given")]
    NoPath,
}

/// One part's findings before the parts are compared.
struct Part {
    report: PartReport,
    problems: Vec<ReleaseProblem>,
    info: bagit::BagInfo,
}

/// Validates the release made of `paths` (one bag, or the parts of a split release).
pub fn validate_release(
    paths: &[PathBuf],
    options: &ReleaseOptions,
) -> Result<ReleaseReport, ReleaseError> {
    if paths.is_empty() {
        return Err(ReleaseError::NoPath);
    }
    let mut parts = Vec::new();
    for path in paths {
        parts.push(validate_part(path, options)?);
    }
    let mut problems: Vec<ReleaseProblem> = Vec::new();
    let infos: Vec<(&str, &bagit::BagInfo)> = parts
        .iter()
        .map(|p| (p.report.part.as_str(), &p.info))
        .collect();
    let (split_problems, mut notes) = split::check_split(&infos, options.part_only);
    problems.extend(split_problems);
    let mut reports = Vec::new();
    for part in parts {
        problems.extend(part.problems);
        reports.push(part.report);
    }
    problems.sort();
    problems.dedup();
    notes.sort();
    notes.dedup();
    for report in &mut reports {
        for problem in problems.iter().filter(|p| p.part == report.part) {
            if !report.checks.contains(&problem.check) {
                report.checks.push(problem.check.clone());
            }
        }
    }
    Ok(ReleaseReport {
        valid: problems.is_empty(),
        parts: reports,
        problems,
        notes,
    })
}

fn validate_part(path: &Path, options: &ReleaseOptions) -> Result<Part, ReleaseError> {
    let shown = path.display().to_string();
    let meta = std::fs::metadata(path).map_err(|_| ReleaseError::Missing {
        path: shown.clone(),
    })?;
    let mut p = report::Problems::new(&shown);
    let mut checks: Vec<String> = check::ALWAYS.iter().map(|c| c.to_string()).collect();
    let (bag, summaries, layout_checks, kind, bag_name) = if meta.is_dir() {
        let bag = folder::read_folder(path, options.fast, &mut p);
        let summaries = if options.fast {
            tables::Summaries::new()
        } else {
            folder::summarise(path, &bag)
        };
        let layout_checks = if options.fast {
            Vec::new()
        } else {
            layouts::check_layouts(&Tree::new(path), &mut p)
        };
        let name = path
            .canonicalize()
            .ok()
            .and_then(|c| c.file_name().map(|n| n.to_string_lossy().into_owned()));
        (bag, summaries, layout_checks, "folder".to_string(), name)
    } else if meta.is_file() {
        let read = archive::read_archive(path, options, &mut p)?;
        if read.stopped {
            return Ok(stopped_part(shown, read.kind, read.top, p, options.fast));
        }
        let expected = archive_stem(path);
        if let (Some(top), Some(expected)) = (&read.top, &expected) {
            if top != expected {
                p.add(
                        check::ARCHIVE,
                        top,
                        format!("the top folder should be the bag's name, the archive's name without its extension ({expected:?})"),
                    );
            }
        }
        (
            read.bag,
            read.summaries,
            read.layout_checks,
            read.kind.to_string(),
            read.top,
        )
    } else {
        return Err(ReleaseError::NotABag { path: shown });
    };
    let info = bagit::check_bag(&bag, options.fast, &mut p);
    croissant::check_croissant(&bag, &summaries, options.fast, &mut p);
    tables::check_tables(&bag, &summaries, options.fast, &mut p);
    drop(summaries);
    checks.extend(layout_checks);
    let (payload_files, payload_bytes) = bag.payload();
    Ok(Part {
        report: PartReport {
            part: shown,
            kind,
            bag: bag_name,
            payload_files,
            payload_bytes,
            checks,
            fast: options.fast,
        },
        problems: p.into_vec(),
        info,
    })
}

/// A part whose stream could not be read to its end: only the archive and entry checks ran.
fn stopped_part(
    shown: String,
    kind: &str,
    bag: Option<String>,
    p: report::Problems,
    fast: bool,
) -> Part {
    Part {
        report: PartReport {
            part: shown,
            kind: kind.to_string(),
            bag,
            payload_files: 0,
            payload_bytes: 0,
            checks: vec![check::ARCHIVE.to_string(), check::ENTRIES.to_string()],
            fast,
        },
        problems: p.into_vec(),
        info: bagit::BagInfo::default(),
    }
}

/// The archive's name without `.tar` / `.tar.zst` / `.tzst`.
fn archive_stem(path: &Path) -> Option<String> {
    let name = path.file_name()?.to_str()?;
    [".tar.zst", ".tzst", ".tar"]
        .iter()
        .find_map(|ext| name.strip_suffix(ext))
        .map(str::to_string)
}
