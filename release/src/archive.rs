//! The archives of a release: each bag as one pax tar (`<bag>.tar`) or zstd-compressed tar
//! (`<bag>.tar.zst`, level [`ZSTD_LEVEL`], single-threaded, with a content checksum), one top
//! folder named like the bag, entries sorted by the bytes of their names; and `SHA256SUMS` over
//! the archives in `sha256sum -c` format.

use crate::error::ReleaseError;
use crate::hash::hex;
use crate::manifest::Compression;
use crate::progress::BuildProgress;
use crate::tar::TarWriter;
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// zstd level of `.tar.zst` archives (recorded in release.json); frames are written by one
/// thread so the bytes never depend on the machine. The payload is mostly PNG and JPEG: on the
/// synthetic release level 10 made the archive 1% smaller than level 3 for 3.7x the time.
pub const ZSTD_LEVEL: i32 = 3;

/// The archive file name of a bag.
pub fn archive_name(bag: &str, c: Compression) -> String {
    match c {
        Compression::None => format!("{bag}.tar"),
        Compression::Zstd => format!("{bag}.tar.zst"),
    }
}

/// The archive file, hashed (SHA-256) and counted as its bytes are written, so the archive is
/// never read again for SHA256SUMS.
struct Hashed {
    file: std::fs::File,
    sha256: Sha256,
    bytes: u64,
}

impl Write for Hashed {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.file.write(buf)?;
        self.sha256.update(&buf[..n]);
        self.bytes += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// Where the tar stream goes: the file, or a zstd encoder in front of it.
enum Sink {
    Plain(BufWriter<Hashed>),
    Zstd(zstd::stream::Encoder<'static, BufWriter<Hashed>>),
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self {
            Sink::Plain(w) => w.write(buf),
            Sink::Zstd(w) => w.write(buf),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self {
            Sink::Plain(w) => w.flush(),
            Sink::Zstd(w) => w.flush(),
        }
    }
}

impl Sink {
    /// Ends the zstd frame and flushes; returns the file's size and SHA-256 (hex).
    fn finish(self) -> std::io::Result<(u64, String)> {
        let buffered = match self {
            Sink::Plain(w) => w,
            Sink::Zstd(w) => w.finish()?,
        };
        let h = buffered.into_inner().map_err(|e| e.into_error())?;
        Ok((h.bytes, hex(&h.sha256.finalize())))
    }
}

/// One archive entry: its name in the archive and the file on disk (None: a folder).
struct Item {
    name: String,
    path: Option<PathBuf>,
}

/// Writes the bag folder `bag_dir` (named `bag`) whose files are `files` (names relative to
/// the bag) to `out`; `mtime` is the release date at 00:00 UTC. Returns the archive's size and
/// SHA-256 (hex).
pub fn write_archive(
    bag: &str,
    bag_dir: &Path,
    files: &[String],
    out: &Path,
    compression: Compression,
    mtime: u64,
    progress: &dyn BuildProgress,
) -> Result<(u64, String), ReleaseError> {
    let mut dirs: BTreeSet<String> = BTreeSet::new();
    dirs.insert(format!("{bag}/"));
    for f in files {
        let mut acc = bag.to_string();
        let parts: Vec<&str> = f.split('/').collect();
        for p in &parts[..parts.len() - 1] {
            acc.push('/');
            acc.push_str(p);
            dirs.insert(format!("{acc}/"));
        }
    }
    let mut items: Vec<Item> = dirs
        .into_iter()
        .map(|name| Item { name, path: None })
        .chain(files.iter().map(|f| Item {
            name: format!("{bag}/{f}"),
            path: Some(bag_dir.join(f)),
        }))
        .collect();
    items.sort_by(|a, b| a.name.as_bytes().cmp(b.name.as_bytes()));
    let file = std::fs::File::create(out).map_err(ReleaseError::io(out))?;
    let buffered = BufWriter::with_capacity(
        1 << 20,
        Hashed {
            file,
            sha256: Sha256::new(),
            bytes: 0,
        },
    );
    let sink = match compression {
        Compression::None => Sink::Plain(buffered),
        Compression::Zstd => {
            let mut enc =
                zstd::stream::Encoder::new(buffered, ZSTD_LEVEL).map_err(ReleaseError::io(out))?;
            enc.include_checksum(true).map_err(ReleaseError::io(out))?;
            Sink::Zstd(enc)
        }
    };
    let mut tar = TarWriter::new(sink, mtime);
    for item in &items {
        match &item.path {
            None => tar
                .dir(item.name.trim_end_matches('/'))
                .map_err(ReleaseError::io(out))?,
            Some(p) => {
                let mut f = std::fs::File::open(p).map_err(ReleaseError::io(p))?;
                let size = f.metadata().map_err(ReleaseError::io(p))?.len();
                tar.file(&item.name, size, &mut f)
                    .map_err(ReleaseError::io(p))?;
                progress.advance(1);
            }
        }
    }
    let sink = tar.finish().map_err(ReleaseError::io(out))?;
    // Renamed into DIST only when complete; like the layouts' files, not synced to disk.
    sink.finish().map_err(ReleaseError::io(out))
}

/// `SHA256SUMS`: `<hex>  <archive name>` lines sorted by name.
pub fn sha256sums(archives: &[(String, String)]) -> String {
    let mut lines: Vec<&(String, String)> = archives.iter().collect();
    lines.sort_by(|a, b| a.0.cmp(&b.0));
    lines
        .into_iter()
        .map(|(name, hex)| format!("{hex}  {name}\n"))
        .collect()
}
