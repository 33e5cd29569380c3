//! The files of an archive as the layout validators see them: read once as a stream, each
//! file kept as what the validators ask of it (its size; the bytes of tables, text and Parquet
//! files; what decoding an image told; what reading its points found), never as a copy of the
//! archive.

use std::collections::BTreeMap;
use std::sync::Arc;

use image::ImageFormat;

use crate::error::ReadError;
use crate::images::{ImageError, ImageFacts, ImageInfo};
use crate::points::{PointFormat, PointScan, PointScanner, KITTI_POINTS, NUSCENES_LIDAR};
use crate::tree::{Entry, Kind};

/// The largest table, text or Parquet file kept in memory.
pub(crate) const MAX_KEPT_FILE_BYTES: u64 = 1 << 30;
/// The most reserved up front for a kept file, whatever its header claims.
const MAX_RESERVED_BYTES: u64 = 16 << 20;
/// The largest image held while it is decoded.
pub(crate) const MAX_IMAGE_FILE_BYTES: u64 = 256 << 20;

/// What is kept of one file.
#[derive(Clone, Debug, Default)]
pub(crate) struct FileFacts {
    /// Its size in bytes.
    pub size: u64,
    /// Its bytes, for the files the validators read whole.
    pub bytes: Option<Arc<[u8]>>,
    /// What decoding it as an image told.
    pub image: Option<ImageFacts>,
    /// What reading it as points of each format found, by the format's description.
    pub points: Vec<(&'static str, PointScan)>,
}

/// What a file's name says must be kept of it while it streams past.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Interest {
    /// Its bytes (tables, text, Parquet, tag files).
    Bytes,
    /// Its image facts.
    Image,
    /// Its point scans.
    Points,
    /// Its size only.
    Size,
}

impl Interest {
    /// What to keep of the file at `path`.
    pub fn of(path: &str) -> Interest {
        let name = path.rsplit('/').next().unwrap_or(path).to_ascii_lowercase();
        let ext = |e: &str| name.ends_with(e);
        if ext(".json") || ext(".txt") || ext(".parquet") || !path.contains('/') {
            Interest::Bytes
        } else if ext(".png") || ext(".jpg") || ext(".jpeg") {
            Interest::Image
        } else if ext(".bin") {
            Interest::Points
        } else {
            Interest::Size
        }
    }
}

/// Gathers the facts of one file from its bytes as they arrive.
#[derive(Debug)]
pub(crate) struct FactsBuilder {
    interest: Interest,
    size: u64,
    buffer: Vec<u8>,
    over: bool,
    scanners: Vec<PointScanner>,
}

impl FactsBuilder {
    /// For a file at `path` of `size` bytes (as its header says).
    pub fn new(path: &str, size: u64) -> Self {
        let interest = Interest::of(path);
        let limit = match interest {
            Interest::Bytes => MAX_KEPT_FILE_BYTES,
            Interest::Image => MAX_IMAGE_FILE_BYTES,
            _ => 0,
        };
        let over = size > limit;
        // The header's size is a claim: reserve at most a little, grow with what arrives.
        let capacity = if over {
            0
        } else {
            size.min(MAX_RESERVED_BYTES) as usize
        };
        let scanners = if interest == Interest::Points {
            vec![
                PointScanner::new(&KITTI_POINTS),
                PointScanner::new(&NUSCENES_LIDAR),
            ]
        } else {
            Vec::new()
        };
        FactsBuilder {
            interest,
            size: 0,
            buffer: Vec::with_capacity(capacity),
            over,
            scanners,
        }
    }

    /// Takes the next bytes.
    pub fn feed(&mut self, bytes: &[u8]) {
        self.size += bytes.len() as u64;
        match self.interest {
            Interest::Bytes | Interest::Image if !self.over => {
                self.buffer.extend_from_slice(bytes);
            }
            Interest::Points => self.scanners.iter_mut().for_each(|s| s.feed(bytes)),
            _ => {}
        }
    }

    /// What is kept.
    pub fn finish(self) -> FileFacts {
        let mut facts = FileFacts {
            size: self.size,
            ..FileFacts::default()
        };
        match self.interest {
            Interest::Bytes if !self.over => facts.bytes = Some(self.buffer.into()),
            Interest::Image if !self.over => facts.image = Some(ImageFacts::of(&self.buffer)),
            Interest::Points => {
                facts.points = self
                    .scanners
                    .into_iter()
                    .map(|s| (s.describe(), s.finish()))
                    .collect()
            }
            _ => {}
        }
        facts
    }
}

/// The files and folders an archive held, by path ('/'-separated, no leading or trailing '/').
#[derive(Debug, Default)]
pub(crate) struct Contents {
    files: BTreeMap<String, FileFacts>,
    dirs: BTreeMap<String, BTreeMap<String, Kind>>,
}

impl Contents {
    /// Records folder `path` and the folders above it.
    pub fn add_dir(&mut self, path: &str) {
        self.dirs.entry(path.to_string()).or_default();
        let mut child = path;
        while !child.is_empty() {
            let (parent, name) = child.rsplit_once('/').unwrap_or(("", child));
            self.dirs
                .entry(parent.to_string())
                .or_default()
                .insert(name.to_string(), Kind::Dir);
            child = parent;
        }
    }

    /// Records file `path`.
    pub fn add_file(&mut self, path: &str, facts: FileFacts) {
        let (parent, name) = path.rsplit_once('/').unwrap_or(("", path));
        self.add_dir(parent);
        self.dirs
            .entry(parent.to_string())
            .or_default()
            .insert(name.to_string(), Kind::File);
        self.files.insert(path.to_string(), facts);
    }

    pub fn kind(&self, path: &str) -> Option<Kind> {
        if self.files.contains_key(path) {
            Some(Kind::File)
        } else if self.dirs.contains_key(path) {
            Some(Kind::Dir)
        } else {
            None
        }
    }

    pub fn list(&self, path: &str) -> Result<Vec<Entry>, ReadError> {
        match self.dirs.get(path) {
            Some(children) => Ok(children
                .iter()
                .map(|(name, kind)| Entry {
                    name: name.clone(),
                    kind: *kind,
                })
                .collect()),
            None if self.files.contains_key(path) => Err(ReadError::NotDir),
            None => Err(ReadError::Missing),
        }
    }

    pub fn size(&self, path: &str) -> Result<u64, ReadError> {
        match self.files.get(path) {
            Some(facts) => Ok(facts.size),
            None if self.dirs.contains_key(path) => Err(ReadError::IsDir),
            None => Err(ReadError::Missing),
        }
    }

    pub fn bytes(&self, path: &str) -> Result<Arc<[u8]>, ReadError> {
        let facts = self.found(path)?;
        match &facts.bytes {
            Some(bytes) => Ok(bytes.clone()),
            None => match Interest::of(path) {
                Interest::Bytes | Interest::Image => Err(ReadError::TooLarge {
                    size: facts.size,
                    limit: MAX_KEPT_FILE_BYTES,
                }),
                _ => Err(ReadError::NotKept),
            },
        }
    }

    pub fn image(&self, path: &str, format: ImageFormat) -> Result<ImageInfo, ImageError> {
        let facts = self.found(path)?;
        match &facts.image {
            Some(image) => image.expect(format),
            None if Interest::of(path) == Interest::Image => Err(ReadError::TooLarge {
                size: facts.size,
                limit: MAX_IMAGE_FILE_BYTES,
            }
            .into()),
            None => {
                // Not named like an image: decode what was kept, as a folder's check would.
                let bytes = self.bytes(path)?;
                ImageFacts::of(&bytes).expect(format)
            }
        }
    }

    pub fn points(&self, path: &str, format: &PointFormat) -> Result<PointScan, ReadError> {
        let facts = self.found(path)?;
        facts
            .points
            .iter()
            .find(|(describe, _)| *describe == format.describe)
            .map(|(_, scan)| scan.clone())
            .ok_or(ReadError::NotKept)
    }

    fn found(&self, path: &str) -> Result<&FileFacts, ReadError> {
        self.files.get(path).ok_or_else(|| {
            if self.dirs.contains_key(path) {
                ReadError::IsDir
            } else {
                ReadError::Missing
            }
        })
    }
}
