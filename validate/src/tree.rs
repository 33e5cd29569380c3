//! The validated folder: paths relative to its root, listings and bounded reads. The root is a
//! folder on disk or a folder inside an archive read as a stream ([`Contents`]): the validators
//! ask the same questions of both and find the same problems.

use std::fs::{self, File};
use std::io::{BufReader, Cursor, Read};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use image::ImageFormat;

use crate::contents::Contents;
use crate::error::ReadError;
use crate::images::{decode_image_file, ImageError, ImageInfo};
use crate::points::{scan_reader, PointFormat, PointScan};

/// What a path is (symbolic links followed).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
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
pub(crate) enum Tree {
    /// A folder on disk.
    Dir(PathBuf),
    /// The folder `prefix` ("" for the top) of files read from an archive.
    Archive {
        /// What the archive held.
        contents: Arc<Contents>,
        /// The folder inside it, no trailing '/'.
        prefix: String,
    },
}

impl Tree {
    pub fn new(root: &Path) -> Self {
        Tree::Dir(root.to_path_buf())
    }

    /// The folder `prefix` of `contents`.
    pub fn archive(contents: Arc<Contents>, prefix: &str) -> Self {
        Tree::Archive {
            contents,
            prefix: prefix.trim_end_matches('/').to_string(),
        }
    }

    fn abs(root: &Path, rel: &str) -> PathBuf {
        if rel.is_empty() {
            root.to_path_buf()
        } else {
            root.join(rel)
        }
    }

    /// The path of `rel` inside the archive.
    fn inner(prefix: &str, rel: &str) -> String {
        join(prefix, rel)
    }

    /// What `rel` is, or None when nothing is there.
    pub fn kind(&self, rel: &str) -> Option<Kind> {
        match self {
            Tree::Dir(root) => fs::metadata(Self::abs(root, rel)).ok().map(|m| kind_of(&m)),
            Tree::Archive { contents, prefix } => contents.kind(&Self::inner(prefix, rel)),
        }
    }

    /// The entries of folder `rel`, sorted by name.
    pub fn list(&self, rel: &str) -> Result<Vec<Entry>, ReadError> {
        let root = match self {
            Tree::Dir(root) => root,
            Tree::Archive { contents, prefix } => {
                return contents.list(&Self::inner(prefix, rel));
            }
        };
        let path = Self::abs(root, rel);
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
        match self {
            Tree::Dir(root) => {
                let meta = fs::metadata(Self::abs(root, rel))?;
                match kind_of(&meta) {
                    Kind::File => Ok(meta.len()),
                    Kind::Dir => Err(ReadError::IsDir),
                    Kind::Other => Err(ReadError::Missing),
                }
            }
            Tree::Archive { contents, prefix } => contents.size(&Self::inner(prefix, rel)),
        }
    }

    /// A reader of file `rel`.
    pub fn reader(&self, rel: &str) -> Result<Box<dyn Read + Send>, ReadError> {
        self.size(rel)?;
        match self {
            Tree::Dir(root) => Ok(Box::new(BufReader::new(File::open(Self::abs(root, rel))?))),
            Tree::Archive { contents, prefix } => {
                let bytes = contents.bytes(&Self::inner(prefix, rel))?;
                Ok(Box::new(Cursor::new(bytes)))
            }
        }
    }

    /// The bytes of file `rel`, refusing files over `limit` bytes.
    pub fn read_bytes(&self, rel: &str, limit: u64) -> Result<Vec<u8>, ReadError> {
        let size = self.size(rel)?;
        if size > limit {
            return Err(ReadError::TooLarge { size, limit });
        }
        let mut bytes = Vec::new();
        self.reader(rel)?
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

    /// Decodes the image `rel`, which must be of `format`.
    pub fn decode_image(&self, rel: &str, format: ImageFormat) -> Result<ImageInfo, ImageError> {
        match self {
            Tree::Dir(root) => decode_image_file(&Self::abs(root, rel), format),
            Tree::Archive { contents, prefix } => contents.image(&Self::inner(prefix, rel), format),
        }
    }

    /// Reads every whole point of the point file `rel` as `format`.
    pub fn scan_points(&self, rel: &str, format: &PointFormat) -> Result<PointScan, ReadError> {
        match self {
            Tree::Dir(_) => scan_reader(self.reader(rel)?, format),
            Tree::Archive { contents, prefix } => {
                contents.points(&Self::inner(prefix, rel), format)
            }
        }
    }

    /// How the root is shown in a report.
    pub fn shown_root(&self) -> String {
        match self {
            Tree::Dir(root) => root.display().to_string(),
            Tree::Archive { prefix, .. } => prefix.clone(),
        }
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
    } else if name.is_empty() {
        dir.to_string()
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
