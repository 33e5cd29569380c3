//! What `validate release` found: per part the checks run and the problems, each with its check
//! and the path (inside the bag, or the archive entry's name).

use std::fmt;

use serde::Serialize;

/// The checks of a part, in report order; each is one JUnit testcase.
pub mod check {
    /// The archive stream: headers, truncation, trailing bytes, decompression caps.
    pub const ARCHIVE: &str = "archive";
    /// Archive or folder entries a release never holds (links, devices, escaping names, twins).
    pub const ENTRIES: &str = "entries";
    /// `bagit.txt`.
    pub const BAGIT_TXT: &str = "bagit.txt";
    /// `bag-info.txt` syntax and labels.
    pub const BAG_INFO: &str = "bag-info.txt";
    /// Payload-Oxum against the payload.
    pub const PAYLOAD_OXUM: &str = "payload-oxum";
    /// Manifest presence, line syntax and encoding.
    pub const MANIFESTS: &str = "manifests";
    /// Every payload file listed and present, nothing unlisted.
    pub const COMPLETENESS: &str = "completeness";
    /// Every payload checksum.
    pub const CHECKSUMS: &str = "checksums";
    /// The tag manifest.
    pub const TAGMANIFEST: &str = "tagmanifest";
    /// croissant.json.
    pub const CROISSANT: &str = "croissant";
    /// The Hive-partitioned tables and run.json files against release.json's runs.
    pub const TABLES: &str = "tables";
    /// The parts of a split release against each other.
    pub const SPLIT: &str = "split";
    /// Prefix of the layout checks ("layout kitti-raw", ...).
    pub const LAYOUT_PREFIX: &str = "layout ";

    /// The checks every part runs (the layout checks are added for the layouts it holds).
    pub const ALWAYS: [&str; 12] = [
        ARCHIVE,
        ENTRIES,
        BAGIT_TXT,
        BAG_INFO,
        PAYLOAD_OXUM,
        MANIFESTS,
        COMPLETENESS,
        CHECKSUMS,
        TAGMANIFEST,
        CROISSANT,
        TABLES,
        SPLIT,
    ];
}

/// One problem.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub struct ReleaseProblem {
    /// The part (the PATH as given).
    pub part: String,
    /// The check that found it (see [`check`]).
    pub check: String,
    /// The file inside the bag, or the archive entry's name ("." for the part itself).
    pub path: String,
    /// What is wrong.
    pub message: String,
}

/// One part: a bag folder or an archive.
#[derive(Clone, Debug, Serialize)]
pub struct PartReport {
    /// The PATH as given.
    pub part: String,
    /// "folder", "tar" or "tar.zst".
    pub kind: String,
    /// The bag's name (its folder, or the archive's top folder).
    pub bag: Option<String>,
    /// Payload files seen.
    pub payload_files: u64,
    /// Payload bytes seen.
    pub payload_bytes: u64,
    /// The checks run, in order.
    pub checks: Vec<String>,
    /// Whether checksums and layouts were left out (`--fast`).
    pub fast: bool,
}

/// Everything `validate release` found.
#[derive(Clone, Debug, Serialize)]
pub struct ReleaseReport {
    /// No problem in any part.
    pub valid: bool,
    /// Every part.
    pub parts: Vec<PartReport>,
    /// Every problem, sorted.
    pub problems: Vec<ReleaseProblem>,
    /// Findings that are not problems (the parts of a split release left out on purpose with
    /// `--part-only`), sorted.
    pub notes: Vec<ReleaseProblem>,
}

impl ReleaseReport {
    /// The problems of `part` found by `check`.
    pub fn problems_of<'a>(
        &'a self,
        part: &'a str,
        check: &'a str,
    ) -> impl Iterator<Item = &'a ReleaseProblem> + 'a {
        self.problems
            .iter()
            .filter(move |p| p.part == part && p.check == check)
    }
}

impl fmt::Display for ReleaseReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for part in &self.parts {
            let count = self.problems.iter().filter(|p| p.part == part.part).count();
            writeln!(
                f,
                "{} ({}, bag {}): {} payload files, {} bytes{}, {} problems",
                part.part,
                part.kind,
                part.bag.as_deref().unwrap_or("?"),
                part.payload_files,
                part.payload_bytes,
                if part.fast {
                    " (fast: completeness and sizes only)"
                } else {
                    ""
                },
                count
            )?;
            for p in self.problems.iter().filter(|p| p.part == part.part) {
                writeln!(f, "  [{}] {}: {}", p.check, p.path, p.message)?;
            }
            for n in self.notes.iter().filter(|n| n.part == part.part) {
                writeln!(f, "  note [{}] {}: {}", n.check, n.path, n.message)?;
            }
        }
        writeln!(
            f,
            "{}",
            if self.valid {
                "release valid"
            } else {
                "release INVALID"
            }
        )
    }
}

/// The problems of one part as they are found.
#[derive(Debug, Default)]
pub(crate) struct Problems {
    part: String,
    list: Vec<ReleaseProblem>,
}

impl Problems {
    pub fn new(part: &str) -> Self {
        Problems {
            part: part.to_string(),
            list: Vec::new(),
        }
    }

    pub fn add(&mut self, check: &str, path: &str, message: impl Into<String>) {
        self.list.push(ReleaseProblem {
            part: self.part.clone(),
            check: check.to_string(),
            path: if path.is_empty() {
                ".".into()
            } else {
                path.to_string()
            },
            message: message.into(),
        });
    }

    pub fn into_vec(self) -> Vec<ReleaseProblem> {
        self.list
    }
}
