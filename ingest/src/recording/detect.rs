//! What a path is: a ROS1 bag, an MCAP file, a sqlite3 `.db3` (bare, or zstd-compressed), a
//! ROS2 bag folder or its metadata.yaml. Decided by the file's first bytes, not its name.

use super::Loss;
use crate::bag1::{self, Bag1Reader};
use crate::container::{Container, OpenedContainers};
use crate::error::{IngestError, Place, Result};
use crate::mcapfile::{self, McapReader};
use crate::rosbag2::{open_folder, Db3Reader};
use std::io::Read;
use std::path::Path;

/// The kinds of file recognised by their magic bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    Ros1Bag,
    Mcap,
    Sqlite,
    ZstdCompressed,
}

const SQLITE_MAGIC: &[u8] = b"SQLite format 3\0";
const ZSTD_MAGIC: &[u8] = &[0x28, 0xb5, 0x2f, 0xfd];

fn sniff(path: &Path) -> Result<Option<FileKind>> {
    let mut f = std::fs::File::open(path).map_err(|e| IngestError::io(path, e))?;
    let mut head = [0u8; 16];
    let mut n = 0;
    while n < head.len() {
        match f.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) => return Err(IngestError::io(path, e)),
        }
    }
    let head = &head[..n];
    Ok(if head.starts_with(b"#ROSBAG") {
        Some(FileKind::Ros1Bag)
    } else if head.starts_with(mcapfile::MAGIC) {
        Some(FileKind::Mcap)
    } else if head.starts_with(SQLITE_MAGIC) {
        Some(FileKind::Sqlite)
    } else if head.starts_with(ZSTD_MAGIC) {
        Some(FileKind::ZstdCompressed)
    } else {
        None
    })
}

/// Opens one file by its content.
pub fn open_container(path: &Path, salvage: bool) -> Result<(Box<dyn Container>, Vec<Loss>)> {
    match sniff(path)? {
        Some(FileKind::Ros1Bag) => {
            let r = Bag1Reader::open(path, salvage)?;
            let losses = r.losses().to_vec();
            Ok((Box::new(r), losses))
        }
        Some(FileKind::Mcap) => {
            let (r, losses) = McapReader::open(path, salvage, false)?;
            Ok((Box::new(r), losses))
        }
        Some(FileKind::Sqlite) | Some(FileKind::ZstdCompressed) => {
            Ok((Box::new(Db3Reader::open(path, false)?), Vec::new()))
        }
        None => {
            let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
            let what = if size == 0 {
                "a recording, found an empty file".to_string()
            } else {
                format!(
                    "a recording: `{}` (ROS1 bag), MCAP magic, or a sqlite3 header",
                    String::from_utf8_lossy(bag1::MAGIC).trim()
                )
            };
            Err(IngestError::corrupt(path, Place::Byte(0), what))
        }
    }
}

/// Opens a path given by the user: a file, a ROS2 bag folder, or its metadata.yaml. A folder
/// without metadata.yaml opens every recording file directly inside it, in name order.
pub(super) fn open_path(path: &Path, salvage: bool) -> Result<OpenedContainers> {
    if path.is_dir() {
        if path.join("metadata.yaml").is_file() {
            return Ok(open_folder(path, salvage)?.1);
        }
        let mut files: Vec<_> = std::fs::read_dir(path)
            .map_err(|e| IngestError::io(path, e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file())
            .collect();
        files.sort();
        let mut out = Vec::new();
        for f in files {
            if sniff(&f)?.is_some() {
                out.push(open_container(&f, salvage)?);
            }
        }
        if out.is_empty() {
            return Err(IngestError::Usage(format!(
                "{}: no metadata.yaml and no recording files in this folder",
                path.display()
            )));
        }
        return Ok(out);
    }
    if path.file_name().is_some_and(|n| n == "metadata.yaml") {
        let dir = path.parent().unwrap_or(Path::new("."));
        return Ok(open_folder(dir, salvage)?.1);
    }
    // The operating system's own reason (missing, permission denied, ...).
    if let Err(e) = std::fs::metadata(path) {
        return Err(IngestError::io(path, e));
    }
    Ok(vec![open_container(path, salvage)?])
}
