//! KITTI odometry, as `pykitti.odometry(base, seq)` reads it: `<root>/sequences/NN/` and
//! `<root>/poses/NN.txt` (plus irispath's `poses/NN_<source>.txt`, one per odometry source).

mod calib;
mod poses;
mod sequence;
mod times;

use std::collections::BTreeMap;
use std::path::Path;

use crate::problem::Findings;
use crate::report::Report;
use crate::tree::{join, Kind, Tree};
use crate::LAYOUT_KITTI_ODOMETRY;

const CHECK_LAYOUT: &str = "kitti-odometry layout";
const SEQUENCES: &str = "sequences";
const POSES: &str = "poses";
const SEQUENCE_DIGITS: usize = 2;
const POSE_EXTENSION: &str = ".txt";

/// One pose file of a sequence: `NN.txt` (source None) or `NN_<source>.txt`.
#[derive(Clone, Debug)]
pub(crate) struct PoseFile {
    /// Its path.
    pub rel: String,
    /// The odometry source named in it, if any.
    pub source: Option<String>,
}

/// Validates a KITTI odometry layout. `root` holds `sequences/` and `poses/`.
pub fn validate_kitti_odometry(root: &Path) -> Report {
    kitti_odometry_in(&Tree::new(root))
}

/// [`validate_kitti_odometry`] of a folder on disk or inside an archive.
pub(crate) fn kitti_odometry_in(tree: &Tree) -> Report {
    let tree = tree.clone();
    let mut findings = Findings::default();
    let sequences = list_sequences(&tree, &mut findings);
    let poses = list_poses(&tree, &mut findings);
    for seq in &sequences {
        let files = poses
            .as_ref()
            .map(|p| p.get(seq).cloned().unwrap_or_default());
        sequence::check_sequence(&tree, seq, files.as_deref(), &mut findings);
    }
    for (seq, files) in poses.iter().flatten() {
        if !sequences.contains(seq) {
            for file in files {
                findings.add(
                    CHECK_LAYOUT,
                    &file.rel,
                    None,
                    format!("a {SEQUENCES}/{seq}/ folder for this pose file"),
                    "none",
                );
            }
        }
    }
    Report::from_findings(LAYOUT_KITTI_ODOMETRY, tree.shown_root(), findings)
}

fn is_sequence(name: &str) -> bool {
    name.len() == SEQUENCE_DIGITS && name.bytes().all(|b| b.is_ascii_digit())
}

fn list_sequences(tree: &Tree, findings: &mut Findings) -> Vec<String> {
    let entries = match tree.list(SEQUENCES) {
        Ok(entries) => entries,
        Err(e) => {
            findings.add(
                CHECK_LAYOUT,
                SEQUENCES,
                None,
                "a sequences/ folder",
                e.to_string(),
            );
            return Vec::new();
        }
    };
    let mut sequences = Vec::new();
    for entry in entries.into_iter().filter(|e| e.kind == Kind::Dir) {
        if is_sequence(&entry.name) {
            sequences.push(entry.name);
        } else {
            findings.add(
                CHECK_LAYOUT,
                &join(SEQUENCES, &entry.name),
                None,
                "sequence folders named NN (2 digits)",
                "a folder of another name",
            );
        }
    }
    if sequences.is_empty() {
        findings.add(
            CHECK_LAYOUT,
            SEQUENCES,
            None,
            "at least one sequence folder NN",
            "none",
        );
    }
    sequences
}

/// The pose files by sequence; None when poses/ cannot be listed (reported once).
fn list_poses(tree: &Tree, findings: &mut Findings) -> Option<BTreeMap<String, Vec<PoseFile>>> {
    let entries = match tree.list(POSES) {
        Ok(entries) => entries,
        Err(e) => {
            findings.add(
                CHECK_LAYOUT,
                POSES,
                None,
                "a poses/ folder (one NN.txt per sequence)",
                e.to_string(),
            );
            return None;
        }
    };
    let mut poses: BTreeMap<String, Vec<PoseFile>> = BTreeMap::new();
    for entry in entries {
        let Some(stem) = entry.name.strip_suffix(POSE_EXTENSION) else {
            continue;
        };
        let rel = join(POSES, &entry.name);
        let parsed = match stem.split_once('_') {
            None => Some((stem, None)),
            Some((seq, source)) if is_source(source) => Some((seq, Some(source.to_string()))),
            Some(_) => None,
        };
        match parsed {
            Some((seq, source)) if is_sequence(seq) && entry.kind == Kind::File => {
                poses
                    .entry(seq.to_string())
                    .or_default()
                    .push(PoseFile { rel, source });
            }
            _ => findings.add(
                CHECK_LAYOUT,
                &rel,
                None,
                "pose files named NN.txt or NN_<source>.txt (source: letters, digits, '_', '-')",
                "another name or not a file",
            ),
        }
    }
    Some(poses)
}

fn is_source(name: &str) -> bool {
    !name.is_empty()
        && name
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}
