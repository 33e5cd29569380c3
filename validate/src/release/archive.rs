//! A `.tar` or `.tar.zst` read as one stream, never unpacked: entries checked as they pass,
//! payload hashed by workers, each layout folder's small files kept only until the stream
//! leaves that folder (its validator then runs and they are dropped), each table beside the
//! layouts summarised as it passes (`tables`), and
//! the decompressed bytes capped (a fixed cap until bag-info.txt is read, then its
//! Payload-Oxum plus room for the tag files and headers).

use std::fs::File;
use std::io::{self, BufRead, BufReader, Read};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use super::bagit::{parse_oxum, Bag, BagFile, BAG_INFO, DATA};
use super::hashing::{StreamHasher, CHUNK_BYTES};
use super::layouts::{self, LAYOUTS};
use super::names::{unsafe_name, NameChecks};
use super::report::{check, Problems};
use super::tables::{self, Summaries};
use super::tar_stream::{quote_name, EntryType, TarError, TarStream};
use super::{ReleaseError, ReleaseOptions, MAX_TAG_FILE_BYTES};
use crate::contents::{Contents, FactsBuilder};
use crate::tree::Tree;

const ZSTD_MAGIC: [u8; 4] = [0x28, 0xB5, 0x2F, 0xFD];
/// Room for the tag files, headers and padding beyond Payload-Oxum's octets.
const TAG_ALLOWANCE_BYTES: u64 = 64 << 20;
/// The read buffer under the tar reader (zstd's recommended input size, 128 KiB).
const READ_BUFFER_BYTES: usize = 128 << 10;
/// Room per payload file for its header, pax records and padding.
const PER_FILE_ALLOWANCE_BYTES: u64 = 4096;

/// What reading an archive gave.
pub struct ArchiveRead {
    /// The bag as the BagIt checks see it.
    pub bag: Bag,
    /// The summaries of the tables beside the layouts.
    pub summaries: Summaries,
    /// The layout checks run, each as the stream left its folder (their problems are added).
    pub layout_checks: Vec<String>,
    /// The top folder (the bag's name).
    pub top: Option<String>,
    /// "tar" or "tar.zst".
    pub kind: &'static str,
    /// The stream could not be read to its end (the archive problem says why): what it held
    /// is not known, so the bag is not checked.
    pub stopped: bool,
}

#[derive(Debug)]
struct OverBudget {
    limit: u64,
    after_info: bool,
}

impl std::fmt::Display for OverBudget {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.after_info {
            write!(
                f,
                "decompressed bytes beyond {} (Payload-Oxum plus room for tag files and headers): refused as a bomb",
                self.limit
            )
        } else {
            write!(
                f,
                "decompressed bytes beyond the {}-byte cap before bag-info.txt: refused as a bomb",
                self.limit
            )
        }
    }
}

impl std::error::Error for OverBudget {}

/// Counts what the tar reader gets and refuses to go past the limit.
struct Budget<R> {
    inner: R,
    read: u64,
    limit: Arc<AtomicU64>,
    after_info: Arc<std::sync::atomic::AtomicBool>,
}

impl<R: Read> Read for Budget<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let limit = self.limit.load(Ordering::Relaxed);
        if self.read >= limit {
            // One byte more tells a stream that ends exactly at the limit from one that goes on.
            let mut probe = [0u8; 1];
            if self.inner.read(&mut probe)? == 0 {
                return Ok(0);
            }
            return Err(io::Error::other(OverBudget {
                limit,
                after_info: self.after_info.load(Ordering::Relaxed),
            }));
        }
        let room = (limit - self.read).min(buf.len() as u64) as usize;
        let n = self.inner.read(&mut buf[..room])?;
        self.read += n as u64;
        Ok(n)
    }
}

/// The window a zstd frame header declares (RFC 8878 3.1.1.1), when `head` starts one.
fn zstd_window(head: &[u8]) -> Option<u64> {
    if head.get(..4)? != ZSTD_MAGIC {
        return None;
    }
    let descriptor = *head.get(4)?;
    let single_segment = descriptor & 0x20 != 0;
    if !single_segment {
        let wd = *head.get(5)?;
        let log = 10 + u32::from(wd >> 3);
        let base = 1u64 << log;
        return Some(base + (base / 8) * u64::from(wd & 7));
    }
    let dict_bytes = [0usize, 1, 2, 4][usize::from(descriptor & 3)];
    let size_flag = descriptor >> 6;
    let start = 5 + dict_bytes;
    let size = match size_flag {
        0 => u64::from(*head.get(start)?),
        1 => {
            u64::from(u16::from_le_bytes(
                head.get(start..start + 2)?.try_into().ok()?,
            )) + 256
        }
        2 => u64::from(u32::from_le_bytes(
            head.get(start..start + 4)?.try_into().ok()?,
        )),
        _ => u64::from_le_bytes(head.get(start..start + 8)?.try_into().ok()?),
    };
    Some(size)
}

/// Reads the archive at `path`.
pub fn read_archive(
    path: &Path,
    options: &ReleaseOptions,
    p: &mut Problems,
) -> Result<ArchiveRead, ReleaseError> {
    let file = File::open(path).map_err(|source| ReleaseError::Open {
        path: path.display().to_string(),
        source,
    })?;
    // Small next to a chunk: TarStream's header reads are served from it, while a chunk's data
    // read finds it empty and goes straight from the file into the chunk (a BufReader copies
    // only when it holds bytes or the read is smaller than its capacity).
    let mut buffered = BufReader::with_capacity(READ_BUFFER_BYTES, file);
    let head = buffered
        .fill_buf()
        .map_err(|source| ReleaseError::Open {
            path: path.display().to_string(),
            source,
        })?
        .to_vec();
    let limit = Arc::new(AtomicU64::new(options.max_bytes_before_bag_info));
    let after_info = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let cap = 1u64 << options.zstd_window_log_max;
    let (reader, kind): (Box<dyn Read>, &'static str) = if head.starts_with(&ZSTD_MAGIC) {
        if let Some(window) = zstd_window(&head) {
            if window > cap {
                p.add(
                    check::ARCHIVE,
                    ".",
                    format!("zstd frame window of {window} bytes exceeds the cap of {cap} bytes (window_log_max {}): refused", options.zstd_window_log_max),
                );
                return Ok(ArchiveRead {
                    bag: Bag::default(),
                    summaries: Summaries::new(),
                    layout_checks: Vec::new(),
                    top: None,
                    kind: kind_zst(),
                    stopped: true,
                });
            }
        }
        let mut decoder = zstd::stream::read::Decoder::with_buffer(buffered).map_err(|source| {
            ReleaseError::Open {
                path: path.display().to_string(),
                source,
            }
        })?;
        decoder
            .window_log_max(options.zstd_window_log_max)
            .map_err(|source| ReleaseError::Open {
                path: path.display().to_string(),
                source,
            })?;
        (Box::new(decoder), kind_zst())
    } else {
        (Box::new(buffered), "tar")
    };
    let budget = Budget {
        inner: reader,
        read: 0,
        limit: limit.clone(),
        after_info: after_info.clone(),
    };
    let mut stream = TarStream::new(budget);
    let threads = if options.fast {
        1
    } else {
        rayon::current_num_threads().max(2)
    };
    let mut hasher = (!options.fast).then(|| StreamHasher::new(threads));
    let mut windows = Windows::default();
    let mut names = NameChecks::default();
    let mut top: Option<String> = None;
    let mut bag = Bag::default();
    let mut summaries = Summaries::new();
    let mut sizes: Vec<(String, u64, Option<usize>)> = Vec::new();
    let mut scratch = vec![0u8; CHUNK_BYTES];
    let mut stopped = false;
    loop {
        let entry = match stream.next_entry() {
            Ok(Some(entry)) => entry,
            Ok(None) => break,
            Err(e) => {
                report_tar_error(&e, "", p);
                stopped = true;
                break;
            }
        };
        let raw = entry.name.clone();
        let name = raw
            .trim_start_matches("./")
            .trim_end_matches('/')
            .to_string();
        if let Some(why) = unsafe_name(&raw) {
            p.add(check::ENTRIES, &raw, format!("refused: {why}"));
            continue;
        }
        match entry.kind {
            EntryType::File | EntryType::Dir => {}
            EntryType::SymLink | EntryType::HardLink => {
                p.add(
                    check::ENTRIES,
                    &raw,
                    format!(
                        "refused: {} to {}; a release holds none",
                        entry.kind.describe(),
                        quote_name(entry.link.as_deref().unwrap_or(""))
                    ),
                );
                continue;
            }
            other => {
                p.add(
                    check::ENTRIES,
                    &raw,
                    format!(
                        "refused: {}; a release holds regular files and folders only",
                        other.describe()
                    ),
                );
                continue;
            }
        }
        let (first, rest) = name.split_once('/').unwrap_or((&name, ""));
        match &top {
            None => top = Some(first.to_string()),
            Some(t) if t != first => {
                p.add(
                    check::ENTRIES,
                    &raw,
                    format!("outside the archive's one top folder {}", quote_name(t)),
                );
                continue;
            }
            Some(_) => {}
        }
        if !names.note(&name, p) {
            continue;
        }
        // The layout folder this entry is in: the stream passes each folder in one piece, so a
        // layout is checked (and its kept files dropped) as soon as the stream leaves it.
        let in_window = !options.fast && windows.enter(layout_of(rest), &raw, p);
        if entry.kind == EntryType::Dir {
            if in_window {
                windows.contents().add_dir(rest);
            }
            continue;
        }
        if rest.is_empty() {
            p.add(
                check::ENTRIES,
                &raw,
                "a file at the top level, outside the bag folder",
            );
            continue;
        }
        let id = hasher.as_mut().map(|h| h.start(entry.size));
        let tag = !rest.starts_with(DATA);
        let summary = !options.fast && tables::summarised(rest);
        let mut facts = (in_window || tag || summary).then(|| FactsBuilder::new(rest, entry.size));
        let mut failed = None;
        let mut left = entry.size;
        loop {
            let mut buf = match &hasher {
                Some(h) => h.buffer(left.max(1)),
                None => std::mem::take(&mut scratch),
            };
            let n = match fill(&mut stream, &mut buf) {
                Ok(n) => n,
                Err(e) => {
                    failed = Some(e);
                    0
                }
            };
            if n == 0 {
                if hasher.is_none() {
                    scratch = buf;
                }
                break;
            }
            left = left.saturating_sub(n as u64);
            if let Some(f) = facts.as_mut() {
                f.feed(&buf[..n]);
            }
            match (&hasher, id) {
                (Some(h), Some(id)) => h.feed(id, buf, n),
                _ => scratch = buf,
            }
        }
        if let (Some(h), Some(id)) = (&hasher, id) {
            h.finish(id);
        }
        if let Some(e) = failed {
            report_tar_error(&e, &raw, p);
            stopped = true;
            break;
        }
        let facts = facts.map_or_else(
            || crate::contents::FileFacts {
                size: entry.size,
                ..Default::default()
            },
            FactsBuilder::finish,
        );
        if rest == BAG_INFO {
            if let Some(oxum) = facts.bytes.as_deref().and_then(find_oxum) {
                let (octets, files) = oxum;
                let room = octets
                    .saturating_add(TAG_ALLOWANCE_BYTES)
                    .saturating_add(files.saturating_mul(PER_FILE_ALLOWANCE_BYTES));
                limit.store(stream.offset().saturating_add(room), Ordering::Relaxed);
                after_info.store(true, Ordering::Relaxed);
            }
        }
        sizes.push((rest.to_string(), entry.size, id));
        if tag && entry.size <= MAX_TAG_FILE_BYTES {
            if let Some(bytes) = &facts.bytes {
                bag.tags.insert(rest.to_string(), bytes.clone());
            }
        }
        if summary {
            if let Some(bytes) = &facts.bytes {
                summaries.insert(rest.to_string(), tables::summarise(rest, bytes));
            }
        }
        if in_window {
            windows.contents().add_file(rest, facts);
        }
    }
    let layout_checks = if stopped {
        Vec::new()
    } else {
        windows.finish(p)
    };
    let digests = hasher.map(StreamHasher::join).unwrap_or_default();
    for (rel, size, id) in sizes {
        let digests = id.and_then(|id| digests.get(&id).copied());
        bag.files.insert(rel, BagFile { size, digests });
    }
    Ok(ArchiveRead {
        bag,
        summaries,
        layout_checks,
        top,
        kind,
        stopped,
    })
}

/// Reads the current entry's data into `buf` until it is full or the entry ends.
fn fill<R: Read>(stream: &mut TarStream<R>, buf: &mut [u8]) -> Result<usize, TarError> {
    let mut filled = 0;
    while filled < buf.len() {
        let n = stream.read_data(&mut buf[filled..])?;
        if n == 0 {
            break;
        }
        filled += n;
    }
    Ok(filled)
}

/// The layout folder (index into [`LAYOUTS`]) that the bag path `rel` is in or is.
fn layout_of(rel: &str) -> Option<usize> {
    LAYOUTS.iter().position(|(folder, _)| {
        rel.strip_prefix(folder)
            .is_some_and(|r| r.is_empty() || r.starts_with('/'))
    })
}

/// The layout folders as the stream passes them: the files of the one it is in, and the
/// checks of those it has left.
#[derive(Default)]
struct Windows {
    open: Option<(usize, Contents)>,
    done: Vec<usize>,
    /// Layouts whose entries came in more than one run of the stream (reported once).
    scattered: Vec<usize>,
    checks: Vec<(usize, String)>,
    found: Vec<super::ReleaseProblem>,
}

impl Windows {
    /// Moves to the layout of the next entry (None: outside every layout); whether the entry
    /// is kept for its layout's check.
    fn enter(&mut self, layout: Option<usize>, raw: &str, p: &mut Problems) -> bool {
        if self.open.as_ref().map(|(l, _)| *l) == layout && layout.is_some() {
            return true;
        }
        self.close();
        let Some(layout) = layout else {
            return false;
        };
        if self.done.contains(&layout) {
            if !self.scattered.contains(&layout) {
                self.scattered.push(layout);
                let (folder, name) = LAYOUTS[layout];
                p.add(
                    &format!("{}{name}", check::LAYOUT_PREFIX),
                    raw,
                    format!("the entries of {folder}/ are not together in the archive (this one comes after others outside it): a release archive holds each folder in one piece, and the layout is checked as the stream passes it"),
                );
            }
            return false;
        }
        self.open = Some((layout, Contents::default()));
        true
    }

    fn contents(&mut self) -> &mut Contents {
        &mut self
            .open
            .get_or_insert_with(|| (usize::MAX, Contents::default()))
            .1
    }

    /// Checks the open layout and drops what was kept of it.
    fn close(&mut self) {
        let Some((layout, contents)) = self.open.take() else {
            return;
        };
        if layout >= LAYOUTS.len() {
            return;
        }
        let mut p = Problems::new("");
        let tree = Tree::archive(Arc::new(contents), LAYOUTS[layout].0);
        let name = layouts::check_layout(layout, &tree, &mut p);
        self.found.extend(p.into_vec());
        self.checks.push((layout, name));
        self.done.push(layout);
    }

    /// Closes the last layout; the checks run, in report order.
    fn finish(mut self, p: &mut Problems) -> Vec<String> {
        self.close();
        for found in self.found {
            p.add(&found.check, &found.path, found.message);
        }
        self.checks.sort();
        self.checks.into_iter().map(|(_, name)| name).collect()
    }
}

fn kind_zst() -> &'static str {
    "tar.zst"
}

fn find_oxum(bytes: &[u8]) -> Option<(u64, u64)> {
    let text = std::str::from_utf8(bytes).ok()?;
    text.lines()
        .find_map(|l| l.strip_prefix("Payload-Oxum:"))
        .and_then(|v| parse_oxum(v.trim()))
}

fn report_tar_error(e: &TarError, entry: &str, p: &mut Problems) {
    if let TarError::Io { source, .. } = e {
        if let Some(over) = source
            .get_ref()
            .and_then(|s| s.downcast_ref::<OverBudget>())
        {
            return p.add(check::ARCHIVE, entry, over.to_string());
        }
        return p.add(
            check::ARCHIVE,
            entry,
            format!("the stream cannot be read on: {e}"),
        );
    }
    let what = match e {
        TarError::Truncated { .. } => "truncated",
        TarError::Checksum { .. } => "header checksum",
        TarError::Header { .. } => "header inconsistent",
        TarError::TrailingGarbage { .. } => "trailing garbage",
        TarError::Io { .. } => "unreadable",
    };
    p.add(check::ARCHIVE, entry, format!("{what}: {e}"));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::release::tar_stream::tests::header;

    fn tar(entries: &[(&str, &[u8])]) -> Vec<u8> {
        let mut out = Vec::new();
        for (name, data) in entries {
            let flag = if name.ends_with('/') { b'5' } else { b'0' };
            out.extend(header(name, data.len() as u64, flag));
            out.extend_from_slice(data);
            out.resize(out.len().div_ceil(512) * 512, 0);
        }
        out.resize(out.len() + 1024, 0);
        out
    }

    #[test]
    fn a_layout_folder_in_two_pieces_is_reported_and_tables_are_summarised() {
        let dir = tempfile::tempdir().expect("tmp");
        let path = dir.path().join("b.tar");
        let bytes = tar(&[
            ("b/", b""),
            ("b/data/nuscenes/v1.0-x/scene.json", b"[]"),
            ("b/data/runs/r/run.json", br#"{"run_id": "r"}"#),
            ("b/data/nuscenes/v1.0-x/log.json", b"[]"),
            ("b/release.json", b"{}"),
        ]);
        std::fs::write(&path, bytes).expect("write");
        let mut p = Problems::new("b.tar");
        let read = read_archive(&path, &ReleaseOptions::default(), &mut p).expect("reads");
        let found = p.into_vec();
        assert!(
            found.iter().any(|f| f.check == "layout nuscenes"
                && f.path == "b/data/nuscenes/v1.0-x/log.json"
                && f.message.contains("not together")),
            "{found:?}"
        );
        assert_eq!(read.layout_checks, ["layout nuscenes"]);
        assert_eq!(
            read.summaries.get("data/runs/r/run.json"),
            Some(&tables::Summary::RunJson(Ok(Some("r".into()))))
        );
        assert!(read.bag.tags.contains_key("release.json"));
        assert_eq!(read.bag.files.len(), 4);
    }
}
