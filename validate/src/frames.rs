//! Folders of numbered frame files (`0000000000.png`, `000000.bin`): names, holes, extras.

use std::collections::BTreeMap;

use crate::problem::Findings;
use crate::tree::{join, shown, Kind, Tree};

/// How frame files are named: `digits` zero-padded digits, then `extension` (with its dot).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FrameNaming {
    /// Number of digits.
    pub digits: usize,
    /// Extension including the dot.
    pub extension: &'static str,
}

impl FrameNaming {
    /// The file name of frame `index`.
    pub fn name(&self, index: u64) -> String {
        format!("{index:0width$}{}", self.extension, width = self.digits)
    }

    fn index_of(&self, name: &str) -> Option<u64> {
        let stem = name.strip_suffix(self.extension)?;
        if stem.len() != self.digits || !stem.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        stem.parse().ok()
    }

    fn example(&self) -> String {
        self.name(0)
    }
}

/// The frame files found in one folder, by frame number.
#[derive(Clone, Debug, Default)]
pub(crate) struct FrameFiles {
    names: BTreeMap<u64, String>,
}

impl FrameFiles {
    /// How many frame files there are.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// One past the highest frame number (0 when empty).
    pub fn end(&self) -> u64 {
        self.names.keys().next_back().map_or(0, |last| last + 1)
    }

    /// (frame number, file name), in order.
    pub fn entries(&self) -> Vec<(u64, String)> {
        self.names.iter().map(|(i, n)| (*i, n.clone())).collect()
    }
}

/// Lists the frame files of `dir`, reporting entries that are not frame files of `naming`.
pub(crate) fn list_frames(
    tree: &Tree,
    dir: &str,
    naming: &FrameNaming,
    check: &'static str,
    findings: &mut Findings,
) -> Option<FrameFiles> {
    let entries = match tree.list(dir) {
        Ok(entries) => entries,
        Err(e) => {
            findings.add(
                check,
                shown(dir),
                None,
                "a folder of frame files",
                e.to_string(),
            );
            return None;
        }
    };
    let mut files = FrameFiles::default();
    for entry in entries {
        match (naming.index_of(&entry.name), entry.kind) {
            (Some(index), Kind::File) => {
                files.names.insert(index, entry.name);
            }
            (_, kind) => {
                let what = match kind {
                    Kind::File => "a file of another name",
                    Kind::Dir => "a folder",
                    Kind::Other => "neither file nor folder",
                };
                findings.add(
                    check,
                    &join(dir, &entry.name),
                    None,
                    format!(
                        "only frame files named like {} ({} digits)",
                        naming.example(),
                        naming.digits
                    ),
                    what,
                );
            }
        }
    }
    Some(files)
}

/// Reports frames 0..count missing from `files`, and files beyond them.
pub(crate) fn check_sequence(
    files: &FrameFiles,
    count: u64,
    dir: &str,
    naming: &FrameNaming,
    reference: &str,
    check: &'static str,
    findings: &mut Findings,
) {
    for index in 0..count {
        if !files.names.contains_key(&index) {
            findings.add(
                check,
                &join(dir, &naming.name(index)),
                None,
                format!("frame {index} of the {count} frames of {reference}"),
                "missing",
            );
        }
    }
    for (&index, name) in files.names.range(count..) {
        findings.add(
            check,
            &join(dir, name),
            None,
            format!("no frame beyond {count} frames (as {reference})"),
            format!("frame {index}"),
        );
    }
}
