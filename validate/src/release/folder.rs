//! A bag folder on disk: every entry walked without following links, payload hashed in parallel
//! across files (one read of each file feeding both hashers), tag files read.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::sync::Arc;

use rayon::prelude::*;

use super::bagit::{Bag, BagFile, DATA};
use super::hashing::hash_reader;
use super::names::NameChecks;
use super::report::{check, Problems};
use super::tables::{self, Summaries};
use super::MAX_TAG_FILE_BYTES;

/// Walks the bag at `root` and reads what the checks need; `fast` leaves out the hashing.
pub fn read_folder(root: &Path, fast: bool, p: &mut Problems) -> Bag {
    let mut sizes = BTreeMap::new();
    let mut names = NameChecks::default();
    walk(root, "", &mut sizes, &mut names, p);
    let files: Vec<(String, u64)> = sizes.into_iter().collect();
    let hashed: Vec<(String, BagFile)> = files
        .par_iter()
        .map(|(rel, size)| {
            let digests = if fast {
                None
            } else {
                fs::File::open(root.join(rel))
                    .and_then(hash_reader)
                    .ok()
                    .map(|(_, d)| d)
            };
            (
                rel.clone(),
                BagFile {
                    size: *size,
                    digests,
                },
            )
        })
        .collect();
    let mut bag = Bag::default();
    for (rel, file) in hashed {
        if !rel.starts_with(DATA) && file.size <= MAX_TAG_FILE_BYTES {
            if let Ok(bytes) = fs::read(root.join(&rel)) {
                bag.tags.insert(rel.clone(), Arc::from(bytes));
            }
        }
        bag.files.insert(rel, file);
    }
    bag
}

fn walk(
    root: &Path,
    rel: &str,
    files: &mut BTreeMap<String, u64>,
    names: &mut NameChecks,
    p: &mut Problems,
) {
    let dir = if rel.is_empty() {
        root.to_path_buf()
    } else {
        root.join(rel)
    };
    let entries = match fs::read_dir(&dir) {
        Ok(entries) => entries,
        Err(e) => return p.add(check::ENTRIES, rel, format!("folder unreadable: {e}")),
    };
    let mut listed: Vec<_> = entries.filter_map(Result::ok).collect();
    listed.sort_by_key(|e| e.file_name());
    for entry in listed {
        let Some(name) = entry.file_name().to_str().map(str::to_string) else {
            p.add(
                check::ENTRIES,
                &format!("{}/{}", rel, entry.file_name().to_string_lossy()),
                "a name that is not UTF-8",
            );
            continue;
        };
        let path = if rel.is_empty() {
            name
        } else {
            format!("{rel}/{name}")
        };
        names.note(&path, p);
        let meta = match fs::symlink_metadata(entry.path()) {
            Ok(meta) => meta,
            Err(e) => {
                p.add(check::ENTRIES, &path, format!("unreadable: {e}"));
                continue;
            }
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            let target = fs::read_link(entry.path())
                .map(|t| t.display().to_string())
                .unwrap_or_default();
            p.add(
                check::ENTRIES,
                &path,
                format!("a symbolic link (to {target:?}); a release holds none"),
            );
        } else if kind.is_dir() {
            walk(root, &path, files, names, p);
        } else if kind.is_file() {
            files.insert(path, meta.len());
        } else {
            p.add(
                check::ENTRIES,
                &path,
                "a device, FIFO or socket; a release holds regular files and folders only",
            );
        }
    }
}

/// The summaries of the bag's tables beside the layouts, read one at a time.
pub fn summarise(root: &Path, bag: &Bag) -> Summaries {
    let mut out = Summaries::new();
    for (rel, file) in &bag.files {
        if !tables::summarised(rel) || file.size > MAX_TAG_FILE_BYTES {
            continue;
        }
        if let Ok(bytes) = fs::read(root.join(rel)) {
            out.insert(rel.clone(), tables::summarise(rel, &bytes));
        }
    }
    out
}
