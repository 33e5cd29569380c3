//! The validated folder: paths relative to its root, listings and bounded reads.

use std::fs::{self, File};
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::error::ReadError;

/// What a path is (symbolic links followed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    /// A regular file.
    File,
    /// A folder.
    Dir,
    /// Anything else (device, socket, broken link).
    Other,
}

/// One entry of a folder listing.
#[derive(Clone, Debug)]
pub(crate) struct Entry {
    /// The name (lossy when it is not UTF-8).
    pub name: String,
    /// What it is.
    pub kind: Kind,
}

/// The validated root; every path below is relative to it, '/'-separated, "" for the root.
#[derive(Clone, Debug)]
pub(crate) struct Tree {
    root: PathBuf,
}

impl Tree {
    pub fn new(root: &Path) -> Self {
        Tree {
            root: root.to_path_buf(),
        }
    }

    /// The path on disk of `rel`.
    pub fn abs(&self, rel: &str) -> PathBuf {
        if rel.is_empty() {
            self.root.clone()
        } else {
            self.root.join(rel)
        }
    }

    /// What `rel` is, or None when nothing is there.
    pub fn kind(&self, rel: &str) -> Option<Kind> {
        fs::metadata(self.abs(rel)).ok().map(|m| kind_of(&m))
    }

    /// The entries of folder `rel`, sorted by name.
    pub fn list(&self, rel: &str) -> Result<Vec<Entry>, ReadError> {
        let path = self.abs(rel);
        let meta = fs::metadata(&path)?;
        if !meta.is_dir() {
            return Err(ReadError::NotDir);
        }
        let mut entries = Vec::new();
        for entry in fs::read_dir(&path)? {
            let entry = entry?;
            let name = entry.file_name().to_string_lossy().into_owned();
            let kind = fs::metadata(entry.path())
                .map(|m| kind_of(&m))
                .unwrap_or(Kind::Other);
            entries.push(Entry { name, kind });
        }
        entries.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(entries)
    }

    /// The size of file `rel`.
    pub fn size(&self, rel: &str) -> Result<u64, ReadError> {
        let meta = fs::metadata(self.abs(rel))?;
        match kind_of(&meta) {
            Kind::File => Ok(meta.len()),
            Kind::Dir => Err(ReadError::IsDir),
            Kind::Other => Err(ReadError::Missing),
        }
    }

    /// Opens file `rel` for reading.
    pub fn open(&self, rel: &str) -> Result<File, ReadError> {
        self.size(rel)?;
        Ok(File::open(self.abs(rel))?)
    }

    /// The bytes of file `rel`, refusing files over `limit` bytes.
    pub fn read_bytes(&self, rel: &str, limit: u64) -> Result<Vec<u8>, ReadError> {
        let size = self.size(rel)?;
        if size > limit {
            return Err(ReadError::TooLarge { size, limit });
        }
        let mut bytes = Vec::new();
        File::open(self.abs(rel))?
            .take(limit.saturating_add(1))
            .read_to_end(&mut bytes)?;
        if bytes.len() as u64 > limit {
            return Err(ReadError::TooLarge {
                size: bytes.len() as u64,
                limit,
            });
        }
        Ok(bytes)
    }

    /// The UTF-8 text of file `rel`, refusing files over `limit` bytes.
    pub fn read_text(&self, rel: &str, limit: u64) -> Result<String, ReadError> {
        String::from_utf8(self.read_bytes(rel, limit)?).map_err(|_| ReadError::NotUtf8)
    }
}

fn kind_of(meta: &fs::Metadata) -> Kind {
    if meta.is_file() {
        Kind::File
    } else if meta.is_dir() {
        Kind::Dir
    } else {
        Kind::Other
    }
}

/// `dir/name`, or `name` when `dir` is the root.
pub(crate) fn join(dir: &str, name: &str) -> String {
    if dir.is_empty() {
        name.to_string()
    } else {
        format!("{dir}/{name}")
    }
}

/// How a relative path is shown in a problem: "." for the root.
pub(crate) fn shown(rel: &str) -> &str {
    if rel.is_empty() {
        crate::problem::ROOT_PATH
    } else {
        rel
    }
}
